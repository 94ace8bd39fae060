"""The vehicle adapter against a fake PX4 / ArduPilot: state, handshakes, acks, setpoints."""

from __future__ import annotations

import math

import numpy as np
import pytest

from saliency_landing.interfaces.mavlink import CommandFailed, Flavour, MavCmd, MavResult
from saliency_landing.interfaces.mavlink.autopilots import Px4Main
from saliency_landing.interfaces.ports import AutopilotCommand, CommandKind

from .conftest import flying
from .fake_autopilot import HOME_NED_M


def test_the_profile_follows_the_heartbeat_autopilot(flavour):
    with flying(flavour) as (_fake, vehicle):
        assert vehicle.profile.flavour is Flavour(flavour)


def test_streams_are_requested_at_the_configured_intervals():
    with flying("px4") as (fake, vehicle):
        rate_fast, rate_slow = vehicle.config.telemetry_rate_hz, vehicle.config.status_rate_hz
        assert fake.intervals_us == {
            30: 1e6 / rate_fast,
            32: 1e6 / rate_fast,
            33: 1e6 / rate_fast,
            24: 1e6 / rate_slow,
            147: 1e6 / rate_slow,
            242: 1e6 / rate_slow,
            245: 1e6 / rate_slow,
        }


def test_state_is_enu_relative_to_home(flavour):
    with flying(flavour) as (_fake, vehicle):
        state = vehicle.state()
        # the fake sits at home: ENU origin; its yaw 0.3 rad from north is pi/2 - 0.3 in ENU
        np.testing.assert_allclose(state.position_enu_m, [0, 0, 0], atol=1e-6)
        assert state.yaw_rad == pytest.approx(math.pi / 2 - 0.3, abs=1e-6)
        assert state.battery_fraction == pytest.approx(0.87)
        assert state.lat_deg == pytest.approx(38.6606, abs=1e-7)
        assert not state.armed and state.landed


def test_takeoff_setpoints_and_land(flavour):
    with flying(flavour) as (fake, vehicle):
        vehicle.takeoff(5.0)
        assert fake.armed
        assert vehicle.control_mode.matches(fake.custom_mode)
        target = np.array([3.0, -4.0, 5.0])  # ENU: 3 m east, 4 m south, 5 m up
        vehicle.apply(AutopilotCommand(CommandKind.POSITION, position_enu_m=target, yaw_rad=0.0))
        reached = vehicle.wait_for(
            lambda: np.linalg.norm(vehicle.state().position_enu_m - target) < 0.05, 8.0
        )
        assert reached, vehicle.state().position_enu_m
        # NED: north -4, east 3, down -5, from home
        expected_ned = HOME_NED_M + np.array([-4.0, 3.0, -5.0])
        np.testing.assert_allclose(fake.position_ned, expected_ned, atol=0.05)
        assert fake.yaw_ned == pytest.approx(math.pi / 2)  # ENU yaw 0 = east
        assert fake.setpoints > 10
        vehicle.land()
        assert fake.custom_mode == vehicle.profile.land_mode.custom_mode
        assert not vehicle.streaming
        assert vehicle.wait_for(lambda: not fake.armed, 8.0)
        assert vehicle.safety_stop is None


def test_px4_prestreams_setpoints_before_offboard():
    with flying("px4") as (fake, vehicle):
        fake.refuse.add(int(MavCmd.COMPONENT_ARM_DISARM))
        with pytest.raises(CommandFailed):
            vehicle.takeoff(3.0)
        # OFFBOARD was accepted: the fake denies it without a setpoint stream
        assert (fake.custom_mode >> 16) & 0xFF == Px4Main.OFFBOARD
        assert fake.setpoints >= 3


def test_setpoints_are_resent_at_the_stream_rate():
    with flying("ardupilot") as (_fake, vehicle):
        vehicle.takeoff(2.0)
        hold = AutopilotCommand(CommandKind.VELOCITY, velocity_enu_mps=np.zeros(3))
        vehicle.apply(hold)
        before = vehicle.setpoints_sent
        vehicle.spin(0.5)
        # at 20 Hz, 0.5 s of polling re-sends about 10 setpoints (never fewer than 5)
        assert vehicle.setpoints_sent - before >= 5


def test_lost_acks_are_retried_with_the_confirmation_count():
    with flying("ardupilot") as (fake, vehicle):
        fake.drop[int(MavCmd.DO_SET_MODE)] = 2
        result = vehicle.set_mode(vehicle.profile.control_mode)
        assert result.attempts == 3
        assert fake.confirmations[int(MavCmd.DO_SET_MODE)] == [0, 1, 2]


def test_a_refused_command_is_a_typed_failure():
    with flying("ardupilot") as (fake, vehicle):
        fake.refuse.add(int(MavCmd.COMPONENT_ARM_DISARM))
        with pytest.raises(CommandFailed) as info:
            vehicle.arm()
        err = info.value
        assert (err.command, err.result, err.attempts) == (400, MavResult.DENIED, 1)
        assert str(err) == (
            "MAV_CMD_COMPONENT_ARM_DISARM failed: MAV_RESULT_DENIED after 1 attempt"
        )


def test_no_ack_at_all_fails_after_every_attempt():
    with flying("px4") as (fake, vehicle):
        fake.drop[int(MavCmd.NAV_LAND)] = 99
        with pytest.raises(CommandFailed) as info:
            vehicle.land()
        assert (info.value.result, info.value.attempts) == (None, vehicle.config.command_attempts)
        assert fake.commands[int(MavCmd.NAV_LAND)] == vehicle.config.command_attempts


def test_the_pilot_changing_mode_stops_the_setpoints(flavour):
    with flying(flavour) as (fake, vehicle):
        vehicle.takeoff(3.0)
        vehicle.apply(AutopilotCommand(CommandKind.VELOCITY, velocity_enu_mps=np.zeros(3)))
        fake.pilot_takes_over()
        assert vehicle.wait_for(lambda: vehicle.safety_stop is not None, 3.0)
        assert vehicle.safety_stop.reason == "mode changed"
        assert not vehicle.streaming
        sent = fake.setpoints
        vehicle.spin(0.3)
        assert fake.setpoints == sent
        assert not vehicle.apply(AutopilotCommand.hold())


def test_timesync_maps_local_time_onto_the_vehicle_clock():
    with flying("px4") as (fake, vehicle):
        assert vehicle.wait_for(lambda: vehicle.vehicle_time_s() is not None, 3.0)
        # the fake's clock is its boot time; a local round trip is well under 50 ms
        assert vehicle.vehicle_time_s() == pytest.approx(fake.boot_ms() / 1000, abs=0.05)
