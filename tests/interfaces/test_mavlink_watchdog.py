"""The watchdog: each reason to stop, from planted telemetry and an injected clock."""

from __future__ import annotations

import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as v20

from saliency_landing.interfaces.mavlink import SafetyReason, Watchdog
from saliency_landing.interfaces.mavlink.autopilots import CopterMode, copter_mode
from saliency_landing.interfaces.mavlink.telemetry import Telemetry
from saliency_landing.interfaces.ports import AutopilotCommand, CommandKind

from .conftest import ManualClock, flying
from .spoofer import heartbeat_packet, send_to

GUIDED = copter_mode(CopterMode.GUIDED)


class _Sink:
    def write(self, data: bytes) -> None:
        pass


def _msg(build, system_id: int = 1):
    mav = v20.MAVLink(_Sink(), srcSystem=system_id, srcComponent=1)
    msg = build(mav)
    msg.pack(mav)
    return msg


def _healthy(t: Telemetry, now: float, *, mode: int = 4, fix: int = 3, boot_ms: int = 1000):
    t.update(_msg(lambda m: m.heartbeat_encode(2, 3, 129, mode, 4)), now)
    t.update(_msg(lambda m: m.local_position_ned_encode(boot_ms, 0, 0, -5, 0, 0, 0)), now)
    t.update(_msg(lambda m: m.gps_raw_int_encode(0, fix, 0, 0, 0, 0, 0, 0, 0, 9)), now)


def _check(t: Telemetry, now: float, mode=GUIDED):
    return Watchdog().check(now, t, control_mode=mode, control_since_s=0.0)


def test_all_fresh_and_ours_is_no_stop():
    t = Telemetry(1)
    _healthy(t, 10.0)
    assert _check(t, 10.99) is None


@pytest.mark.parametrize(("now", "reason"), [(11.99, None), (12.0, SafetyReason.HEARTBEAT_LOST)])
def test_a_heartbeat_silent_for_two_seconds(now, reason):
    t = Telemetry(1)
    _healthy(t, 10.0)
    t.update(_msg(lambda m: m.local_position_ned_encode(1900, 0, 0, -5, 0, 0, 0)), now)
    stop = _check(t, now)
    assert (stop and stop.reason) == reason


def test_a_position_older_than_one_second():
    t = Telemetry(1)
    _healthy(t, 10.0)
    t.update(_msg(lambda m: m.heartbeat_encode(2, 3, 129, 4, 4)), 11.2)
    assert _check(t, 11.2).reason is SafetyReason.POSITION_STALE
    assert _check(t, 11.2).detail == "last position 1.20 s ago"


def test_a_position_behind_the_vehicle_clock_is_stale():
    t = Telemetry(1)
    _healthy(t, 10.0, boot_ms=1000)
    t.update(_msg(lambda m: m.attitude_encode(2500, 0, 0, 0, 0, 0, 0)), 10.0)
    assert _check(t, 10.0).detail == "position 1.50 s behind"


def test_gps_fix_lost():
    t = Telemetry(1)
    _healthy(t, 10.0, fix=2)
    assert _check(t, 10.1).reason is SafetyReason.GPS_FIX_LOST


def test_mode_changed_and_rc_override_and_disarm():
    t = Telemetry(1)
    _healthy(t, 10.0, mode=int(CopterMode.LOITER))
    assert _check(t, 10.0).reason is SafetyReason.MODE_CHANGED
    t = Telemetry(1)
    _healthy(t, 10.0)
    t.update(_msg(lambda m: m.rc_channels_override_encode(1, 1, *[1500] * 8), system_id=255), 10.0)
    assert _check(t, 10.0).reason is SafetyReason.RC_OVERRIDE
    t = Telemetry(1)
    _healthy(t, 10.0)
    t.update(_msg(lambda m: m.heartbeat_encode(2, 3, 1, 4, 4)), 10.0)
    assert _check(t, 10.0).reason is SafetyReason.DISARMED


def test_the_stop_is_latched():
    t, dog = Telemetry(1), Watchdog()
    _healthy(t, 10.0, fix=1)
    first = dog.check(10.0, t, control_mode=GUIDED, control_since_s=0.0)
    _healthy(t, 10.5)
    assert dog.check(10.5, t, control_mode=GUIDED, control_since_s=0.0) is first


def test_messages_from_another_system_are_not_telemetry():
    t = Telemetry(1)
    assert not t.update(_msg(lambda m: m.heartbeat_encode(2, 3, 129, 4, 4), system_id=2), 1.0)
    assert t.get("HEARTBEAT") is None


def test_a_stopped_heartbeat_stops_the_setpoints_within_two_seconds():
    clock = ManualClock()
    step_s = 0.02

    def idle(dt_s: float) -> None:
        time.sleep(min(dt_s, step_s))
        clock.advance(step_s)

    with flying("ardupilot", clock=clock, idle=idle) as (fake, vehicle):
        vehicle.takeoff(2.0)
        vehicle.apply(AutopilotCommand(CommandKind.VELOCITY, velocity_enu_mps=np.zeros(3)))
        # unsigned spoofed heartbeats keep coming: they must not count as the vehicle's
        spoof = heartbeat_packet(custom_mode=int(CopterMode.GUIDED))
        fake.send_heartbeat = False
        send_to(vehicle.link.local_address, spoof)
        assert vehicle.wait_for(lambda: vehicle.safety_stop is not None, 10.0)
        stop = vehicle.safety_stop
        assert vehicle.link.counters()["rejected_unsigned"] == 1
        assert stop.reason is SafetyReason.HEARTBEAT_LOST
        silent_s = stop.local_time_s - vehicle.telemetry.received_s("HEARTBEAT")
        assert 2.0 <= silent_s <= 2.0 + step_s + 1e-9
        assert not vehicle.streaming
        sent = vehicle.setpoints_sent
        vehicle.spin(0.2)
        assert vehicle.setpoints_sent == sent
