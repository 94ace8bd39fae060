"""The simulator served as a MAVLink vehicle: setpoint converters, handshakes, intake, spoofing."""

from __future__ import annotations

import socket

import numpy as np
import pytest

from saliency_landing.interfaces.mavlink import LinkConfig, MavlinkVehicle, VehicleConfig, open_link
from saliency_landing.interfaces.mavlink.autopilots import ARDUPILOT, PX4
from saliency_landing.interfaces.mavlink.frames import LocalNedFrame
from saliency_landing.interfaces.mavlink.setpoints import (
    IGNORE_POSITION,
    LocalNedTarget,
    command_from_target,
    target_from_command,
)
from saliency_landing.interfaces.ports import AutopilotCommand, CommandKind
from saliency_landing.mavsim import LockstepClock, ServedVehicle
from saliency_landing.sim.scenario import load_scenario
from saliency_landing.sim.simulation import Simulation

from .spoofer import free_port_pair, spoof_packets

KEY = bytes(range(32))
FRAME = LocalNedFrame(np.array([1.0, -2.0, 0.5]), convergence_rad=0.01)


def test_position_setpoint_round_trip():
    cmd = AutopilotCommand(
        CommandKind.POSITION,
        position_enu_m=np.array([30.0, -12.5, 8.0]),
        velocity_enu_mps=np.array([0.4, -0.3, 0.1]),
        yaw_rad=1.2,
    )
    back = command_from_target(target_from_command(cmd, FRAME), FRAME, max_speed_mps=3.0)
    assert back.kind is CommandKind.POSITION
    np.testing.assert_allclose(back.position_enu_m, [30.0, -12.5, 8.0], atol=1e-12)
    np.testing.assert_allclose(back.velocity_enu_mps, [0.4, -0.3, 0.1], atol=1e-12)
    assert back.yaw_rad == pytest.approx(1.2, abs=1e-12)
    assert back.max_speed_mps == 3.0


def test_velocity_setpoint_without_yaw_round_trip():
    cmd = AutopilotCommand(CommandKind.VELOCITY, velocity_enu_mps=np.array([1.0, 2.0, -0.5]))
    target = target_from_command(cmd, FRAME)
    back = command_from_target(target, FRAME)
    assert back.kind is CommandKind.VELOCITY and back.yaw_rad is None
    assert back.position_enu_m is None
    np.testing.assert_allclose(back.velocity_enu_mps, [1.0, 2.0, -0.5], atol=1e-12)


def test_setpoint_ignoring_position_and_velocity_is_refused():
    target = LocalNedTarget(IGNORE_POSITION | 8 | 16 | 32, np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match="ignores both the position and the velocity"):
        command_from_target(target, FRAME)


class Bench:
    """A served quick-scenario vehicle and a vehicle adapter on it, on a lock-step clock."""

    def __init__(self, flavour: str, port: int):
        self.sim = Simulation(load_scenario("quick"))
        self.sim.reset(1)
        self.clock = LockstepClock()

        def end(uri, sysid, compid, link_id):
            cfg = LinkConfig(uri=uri, system_id=sysid, component_id=compid, link_id=link_id)
            return open_link(cfg, key=KEY, clock=self.clock)

        self.port = port
        self.links = [
            end(f"udpin:127.0.0.1:{port}", 1, 1, 1),
            end(f"udpin:127.0.0.1:{port + 1}", 2, 1, 2),
            end(f"udpout:127.0.0.1:{port}", 1, 191, 3),
        ]
        self.served = ServedVehicle(self.sim, flavour, *self.links[:2], clock=self.clock)
        config = VehicleConfig(offboard_prestream_s=0.2, ack_timeout_s=0.3)
        self.vehicle = MavlinkVehicle(
            self.links[2], config, geo_frame=self.sim.world.frame, clock=self.clock, idle=self.idle
        )

    def idle(self, dt: float) -> None:
        self.links[2].wait(0.002)
        self.served.serve()
        self.served.publish()
        self.clock.advance(dt)

    def close(self) -> None:
        for link in self.links:
            link.close()


@pytest.fixture
def bench(flavour):
    b = Bench(flavour, free_port_pair())
    try:
        yield b
    finally:
        b.close()


def test_handshake_as_the_named_autopilot(bench, flavour):
    v = bench.vehicle
    v.connect()
    assert v.profile is (PX4 if flavour == "px4" else ARDUPILOT)
    assert v.wait_ready(5.0)
    v.takeoff(2.0)
    assert bench.served.armed and bench.served.in_control_mode
    assert v.profile.control_mode.matches(v.telemetry.custom_mode) and v.telemetry.armed
    # the streams run at the rates asked for (ATTITUDE: 20 Hz, HOME_POSITION: 2 Hz)
    assert bench.served.commands["SET_MESSAGE_INTERVAL"] == 7
    if flavour == "ardupilot":
        assert bench.served.commands["NAV_TAKEOFF"] == 1
        cmd = bench.served.command()
        assert cmd.kind is CommandKind.POSITION and cmd.position_enu_m[2] == pytest.approx(2.0)
    else:
        assert bench.served.commands["NAV_TAKEOFF"] == 0


def test_setpoints_and_speed_limit_reach_the_simulator(bench):
    v = bench.vehicle
    v.connect()
    assert v.wait_ready(5.0)
    v.takeoff(2.0)
    goal = AutopilotCommand(
        CommandKind.POSITION,
        position_enu_m=np.array([12.0, -7.0, 9.0]),
        yaw_rad=0.5,
        max_speed_mps=3.5,
    )
    v.apply(goal)
    bench.idle(0.0)
    cmd = bench.served.command()
    assert cmd.kind is CommandKind.POSITION and cmd.max_speed_mps == 3.5
    # the same ENU on both sides (the mission's geo frame): float32 on the wire
    np.testing.assert_allclose(cmd.position_enu_m, goal.position_enu_m, atol=1e-4)
    assert cmd.yaw_rad == pytest.approx(0.5, abs=1e-6)


def test_px4_refuses_offboard_without_a_setpoint_stream():
    bench = Bench("px4", free_port_pair())
    try:
        _refuses_offboard(bench)
    finally:
        bench.close()


def _refuses_offboard(bench):
    v = bench.vehicle
    v.connect()
    assert v.wait_ready(5.0)
    from saliency_landing.interfaces.mavlink import CommandFailed

    with pytest.raises(CommandFailed, match="MAV_CMD_DO_SET_MODE failed: MAV_RESULT_DENIED"):
        v.set_mode(PX4.control_mode)


def test_spoofed_setpoints_and_landing_targets_change_nothing(bench):
    v = bench.vehicle
    v.connect()
    assert v.wait_ready(5.0)
    v.takeoff(2.0)
    before = bench.served.command()
    packets = spoof_packets(None) + spoof_packets(bytes(32))
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        for port in (bench.port, bench.port + 1):
            for packet in packets:
                sock.sendto(packet, ("127.0.0.1", port))
    bench.links[0].wait(0.2)
    bench.links[1].wait(0.2)
    for _ in range(5):
        bench.idle(0.0)
    after = bench.served.command()
    assert after is before
    assert bench.served.scores.summary() == {"received": 0}
    counts = [link.counters() for link in bench.links[:2]]
    assert [c["rejected_unsigned"] for c in counts] == [2, 2]
    assert [c["rejected_wrong_key"] for c in counts] == [2, 2]
