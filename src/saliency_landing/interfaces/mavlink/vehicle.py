"""The vehicle adapter: a PX4 or ArduPilot vehicle flown through the ports over MAVLink 2.

:class:`MavlinkVehicle` adds the commands to :class:`~.vehicle_io.VehicleIO`: stream rates
(``MAV_CMD_SET_MESSAGE_INTERVAL``), mode changes confirmed by ``HEARTBEAT``, arm, take off,
setpoints from :class:`~saliency_landing.interfaces.ports.AutopilotCommand`, land and disarm,
each through the handshake of the autopilot named by ``HEARTBEAT.autopilot``
(:mod:`.autopilots`) and with its ``COMMAND_ACK`` checked (:mod:`.commands`).

The caller loops: ``vehicle.poll()`` at >= ``setpoint_rate_hz`` (it re-sends the last
setpoint), ``vehicle.state()`` for the ports' state, ``vehicle.apply(command)`` for a new
setpoint; ``vehicle.safety_stop`` says why commanding stopped.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from ...errors import SaliencyLandingError
from ..ports import AutopilotCommand, CommandKind
from .autopilots import Mode
from .commands import CommandFailed, CommandResult, MavCmd, run_command
from .setpoints import target_from_command
from .vehicle_io import VehicleIO

LOG = logging.getLogger(__name__)
FORCE_DISARM_MAGIC = 21196  #: param2 of COMPONENT_ARM_DISARM that disarms in flight
FAST_STREAMS = {"ATTITUDE": 30, "LOCAL_POSITION_NED": 32, "GLOBAL_POSITION_INT": 33}
SLOW_STREAMS = {
    "GPS_RAW_INT": 24,
    "BATTERY_STATUS": 147,
    "HOME_POSITION": 242,
    "EXTENDED_SYS_STATE": 245,
}


class VehicleNotReady(SaliencyLandingError):
    """The vehicle is not in a state the request needs (no heartbeat, no home, stopped)."""


SPEED_TYPE_GROUND = 1  #: DO_CHANGE_SPEED param1: ground speed
SPEED_DEFAULT = -2.0  #: DO_CHANGE_SPEED param2: back to the vehicle's default speed
SPEED_NO_CHANGE = -1.0


class MavlinkVehicle(VehicleIO):
    """One vehicle: connect, then arm / take off / stream setpoints / land / disarm."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.speed_limit_mps: float | None = None  #: the last speed limit the vehicle accepted
        self.speed_commands = True  #: False once the vehicle refused DO_CHANGE_SPEED

    # ----------------------------------------------------------------- connection

    def connect(self) -> None:
        """Wait for the vehicle's heartbeat (its autopilot picks the profile), request streams."""
        if not self.wait_for(lambda: self.profile is not None, self.config.connect_timeout_s):
            raise VehicleNotReady(
                f"no HEARTBEAT from system {self.config.target_system} "
                f"within {self.config.connect_timeout_s} s"
            )
        self.request_streams()

    def request_streams(self) -> list[CommandResult]:
        """Ask for the fast and slow telemetry streams at the configured rates (acks checked)."""
        results = []
        for rate, streams in (
            (self.config.telemetry_rate_hz, FAST_STREAMS),
            (self.config.status_rate_hz, SLOW_STREAMS),
        ):
            interval_us = 1e6 / rate
            for msg_id in streams.values():
                results.append(self.command(MavCmd.SET_MESSAGE_INTERVAL, msg_id, interval_us))
        return results

    def wait_ready(self, timeout_s: float) -> bool:
        """Poll until a full VehicleState (home, position, attitude) exists; False on timeout."""
        return self.wait_for(lambda: self.state() is not None, timeout_s)

    # ----------------------------------------------------------------- commands

    def command(self, command: int, *params: float) -> CommandResult:
        """Send ``COMMAND_LONG`` (up to 7 params; missing ones are 0) until acknowledged.

        Raises :class:`~.commands.CommandFailed` with the command, result code and attempts.
        """
        values = [float(p) for p in params] + [0.0] * (7 - len(params))
        cfg = self.config

        def send(confirmation: int) -> None:
            self.link.send(
                self.link.mav.command_long_encode(
                    cfg.target_system, cfg.target_component, int(command), confirmation, *values
                )
            )

        return run_command(
            send, lambda d: self._next_ack(int(command), d), self.clock, int(command), self.policy
        )

    def _next_ack(self, command: int, deadline_s: float) -> Any:
        while True:
            while self._acks:
                ack = self._acks.popleft()
                if int(ack.command) == command:
                    return ack
            now = self.clock()
            if now >= deadline_s:
                return None
            self._idle(min(deadline_s - now, 0.5 / self.config.setpoint_rate_hz))
            self.poll()

    def set_mode(self, mode: Mode) -> CommandResult:
        """``MAV_CMD_DO_SET_MODE`` to ``mode``, acked and then seen in a HEARTBEAT."""
        result = self.command(MavCmd.DO_SET_MODE, *mode.set_mode_params())
        seen = self.wait_for(
            lambda: (
                self.telemetry.custom_mode is not None and mode.matches(self.telemetry.custom_mode)
            ),
            self.config.mode_confirm_timeout_s,
        )
        if not seen:
            raise CommandFailed(MavCmd.DO_SET_MODE, 0, result.attempts, f"{mode.name} not shown")
        return result

    def arm(self) -> CommandResult:
        """Arm (``MAV_CMD_COMPONENT_ARM_DISARM`` param1 = 1), then wait for the armed heartbeat."""
        result = self.command(MavCmd.COMPONENT_ARM_DISARM, 1.0)
        if not self.wait_for(lambda: self.telemetry.armed, self.config.mode_confirm_timeout_s):
            raise CommandFailed(MavCmd.COMPONENT_ARM_DISARM, 0, result.attempts, "not armed")
        return result

    def disarm(self, *, force: bool = False) -> CommandResult:
        """Stop the setpoints and disarm; ``force`` disarms in flight (touchdown on a deck)."""
        self._target = None
        self.control_mode = None
        return self.command(MavCmd.COMPONENT_ARM_DISARM, 0.0, FORCE_DISARM_MAGIC if force else 0)

    def _profile(self):
        if self.profile is None:
            raise VehicleNotReady("no HEARTBEAT yet: call connect() first")
        if self.safety_stop is not None:
            raise VehicleNotReady(f"commanding stopped: {self.safety_stop.reason}")
        return self.profile

    def take_control(self, first: AutopilotCommand) -> None:
        """Fly ``first`` in the control mode, in the air (PX4 OFFBOARD after a stream; GUIDED)."""
        profile = self._profile()
        self._enter_control_mode(profile, first)
        self._claim(profile.control_mode)

    def _enter_control_mode(self, profile, first: AutopilotCommand | None) -> None:
        if first is not None:
            self._set_target(first)
        if profile.prestream_setpoints:
            self.spin(self.config.offboard_prestream_s)
        self.set_mode(profile.control_mode)

    def _claim(self, mode: Mode) -> None:
        self.control_mode = mode
        self._control_since_s = self.clock()

    def takeoff(self, altitude_m: float, *, yaw_rad: float | None = None) -> None:
        """Arm and climb to ``altitude_m`` above home, over the current position.

        PX4: a position setpoint streamed, OFFBOARD, arm. ArduPilot: GUIDED, arm,
        ``MAV_CMD_NAV_TAKEOFF`` (param7 = altitude above home); no setpoint streams until
        :meth:`apply` gives one.
        """
        if not (math.isfinite(altitude_m) and altitude_m > 0):
            raise ValueError(f"altitude_m = {altitude_m!r}: must be a finite number > 0")
        profile = self._profile()
        state = self.state()
        if state is None:
            raise VehicleNotReady("no position and home yet: call wait_ready() first")
        above = np.array([state.position_enu_m[0], state.position_enu_m[1], altitude_m])
        yaw = state.yaw_rad if yaw_rad is None else yaw_rad
        first = None
        if not profile.takeoff_command:
            first = AutopilotCommand(CommandKind.POSITION, position_enu_m=above, yaw_rad=yaw)
        self._enter_control_mode(profile, first)
        self.arm()
        self._claim(profile.control_mode)
        if profile.takeoff_command:
            self.command(MavCmd.NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, altitude_m)

    def apply(self, command: AutopilotCommand) -> bool:
        """Make ``command`` the current setpoint (DISARM disarms); False once stopped."""
        if self.safety_stop is not None:
            return False
        if command.kind is CommandKind.DISARM:
            self.disarm(force=not self.telemetry.landed)
            return True
        self._change_speed(command.max_speed_mps)
        self._set_target(command)
        self._send_setpoint(self.clock())
        return True

    def _change_speed(self, speed_mps: float | None) -> None:
        """``MAV_CMD_DO_CHANGE_SPEED`` when the horizontal speed limit changes (None: the
        vehicle's default); a vehicle that refuses it is not asked again."""
        if not self.speed_commands or speed_mps == self.speed_limit_mps:
            return
        value = SPEED_DEFAULT if speed_mps is None else float(speed_mps)
        try:
            self.command(MavCmd.DO_CHANGE_SPEED, SPEED_TYPE_GROUND, value, SPEED_NO_CHANGE)
        except CommandFailed as exc:
            LOG.warning("speed limits are not sent: %s", exc)
            self.speed_commands = False
            return
        self.speed_limit_mps = speed_mps

    def _set_target(self, command: AutopilotCommand) -> None:
        frame = self.frame
        if frame is None:
            raise VehicleNotReady("no HOME_POSITION yet: the ENU frame is unknown")
        hold = None
        if command.kind is CommandKind.HOLD:
            state = self.state()
            hold = None if state is None else state.position_enu_m
        self._target = target_from_command(command, frame, hold_position_enu_m=hold)

    def land(self) -> CommandResult:
        """Stop the setpoints and land where the vehicle is (``MAV_CMD_NAV_LAND``).

        Once the land mode shows, the vehicle is released: the autopilot lands and disarms
        on its own, and the pilot may take over.
        """
        profile = self._profile()
        self.release()  # our mode is about to change: not a pilot taking over
        nan = math.nan
        result = self.command(MavCmd.NAV_LAND, 0, 0, 0, nan, nan, nan, nan)
        confirmed = self.wait_for(
            lambda: (
                self.telemetry.custom_mode is not None
                and profile.land_mode.matches(self.telemetry.custom_mode)
            ),
            self.config.mode_confirm_timeout_s,
        )
        if not confirmed:
            raise CommandFailed(MavCmd.NAV_LAND, 0, result.attempts, "land mode not shown")
        return result

    def release(self) -> None:
        """Stop streaming and stop watching the mode: the vehicle is no longer ours."""
        self._target = None
        self.control_mode = None
