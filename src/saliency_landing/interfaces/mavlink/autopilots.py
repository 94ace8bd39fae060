"""Each autopilot's modes and handshake facts, chosen from ``HEARTBEAT.autopilot``.

* PX4 (``MAV_AUTOPILOT_PX4`` = 12): ``custom_mode`` packs the main mode in bits 16-23 and
  the sub mode in bits 24-31 (``px4_custom_mode.h``: main MANUAL=1, ALTCTL, POSCTL, AUTO=4,
  ACRO, OFFBOARD=6; AUTO sub READY=1, TAKEOFF, LOITER=3, MISSION, RTL, LAND=6).
  ``MAV_CMD_DO_SET_MODE`` takes param1 = base mode with ``MAV_MODE_FLAG_CUSTOM_MODE_ENABLED``,
  param2 = main mode, param3 = sub mode. Offboard needs a setpoint stream before and during
  the mode; takeoff is a position setpoint above the vehicle, flown in OFFBOARD.
* ArduPilot Copter (``MAV_AUTOPILOT_ARDUPILOTMEGA`` = 3): ``custom_mode`` is the mode number
  (STABILIZE=0, ALT_HOLD=2, AUTO=3, GUIDED=4, LOITER=5, RTL=6, LAND=9, BRAKE=17);
  ``MAV_CMD_DO_SET_MODE`` takes param2 = the number. Takeoff is ``MAV_CMD_NAV_TAKEOFF`` in
  GUIDED with param7 = the altitude above home in metres; setpoints follow once it is done.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128


class Flavour(enum.StrEnum):
    """The autopilot families the adapter knows."""

    PX4 = "px4"
    ARDUPILOT = "ardupilot"


class Px4Main(enum.IntEnum):
    """PX4 main modes (``px4_custom_mode.h``)."""

    MANUAL = 1
    ALTCTL = 2
    POSCTL = 3
    AUTO = 4
    ACRO = 5
    OFFBOARD = 6


class Px4AutoSub(enum.IntEnum):
    """PX4 AUTO sub modes (``px4_custom_mode.h``)."""

    READY = 1
    TAKEOFF = 2
    LOITER = 3
    MISSION = 4
    RTL = 5
    LAND = 6


class CopterMode(enum.IntEnum):
    """ArduPilot Copter mode numbers (``ArduCopter/mode.h``)."""

    STABILIZE = 0
    ALT_HOLD = 2
    AUTO = 3
    GUIDED = 4
    LOITER = 5
    RTL = 6
    LAND = 9
    POSHOLD = 16
    BRAKE = 17


@dataclass(frozen=True)
class Mode:
    """One autopilot mode: its family, name and the ``custom_mode`` it reports."""

    flavour: Flavour
    name: str
    custom_mode: int

    def set_mode_params(self) -> tuple[float, float, float]:
        """``MAV_CMD_DO_SET_MODE`` param1..3 that select this mode."""
        if self.flavour is Flavour.PX4:
            main = (self.custom_mode >> 16) & 0xFF
            sub = (self.custom_mode >> 24) & 0xFF
            return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(main), float(sub)
        return float(MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(self.custom_mode), 0.0

    def matches(self, custom_mode: int) -> bool:
        """Whether a HEARTBEAT's ``custom_mode`` reports this mode."""
        if self.flavour is Flavour.PX4:
            main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
            want_main, want_sub = (self.custom_mode >> 16) & 0xFF, (self.custom_mode >> 24) & 0xFF
            return main == want_main and (want_main != Px4Main.AUTO or sub == want_sub)
        return custom_mode == self.custom_mode


def px4_mode(main: Px4Main, sub: int = 0) -> Mode:
    """A PX4 mode from its main and sub mode."""
    name = main.name if main != Px4Main.AUTO else f"AUTO.{Px4AutoSub(sub).name}"
    return Mode(Flavour.PX4, name, (int(main) << 16) | (int(sub) << 24))


def copter_mode(mode: CopterMode) -> Mode:
    """An ArduPilot Copter mode from its number."""
    return Mode(Flavour.ARDUPILOT, mode.name, int(mode))


@dataclass(frozen=True)
class AutopilotProfile:
    """What the adapter does differently per autopilot."""

    flavour: Flavour
    control_mode: Mode  #: the mode our setpoints fly in (OFFBOARD / GUIDED)
    land_mode: Mode  #: the mode ``MAV_CMD_NAV_LAND`` puts the vehicle in
    prestream_setpoints: bool  #: setpoints must stream before the control mode is accepted
    takeoff_command: bool  #: takeoff is ``MAV_CMD_NAV_TAKEOFF`` (else a setpoint)

    def mode_name(self, custom_mode: int) -> str:
        """A readable name of a reported ``custom_mode``."""
        if self.flavour is Flavour.PX4:
            main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
            try:
                return px4_mode(Px4Main(main), sub if main == Px4Main.AUTO else 0).name
            except ValueError:
                return f"PX4 main {main} sub {sub}"
        try:
            return CopterMode(custom_mode).name
        except ValueError:
            return f"mode {custom_mode}"


PX4 = AutopilotProfile(
    Flavour.PX4,
    control_mode=px4_mode(Px4Main.OFFBOARD),
    land_mode=px4_mode(Px4Main.AUTO, Px4AutoSub.LAND),
    prestream_setpoints=True,
    takeoff_command=False,
)
ARDUPILOT = AutopilotProfile(
    Flavour.ARDUPILOT,
    control_mode=copter_mode(CopterMode.GUIDED),
    land_mode=copter_mode(CopterMode.LAND),
    prestream_setpoints=False,
    takeoff_command=True,
)


def profile_for(autopilot: int) -> AutopilotProfile:
    """The profile of a ``HEARTBEAT.autopilot`` value; ValueError for an unsupported one."""
    if autopilot == MAV_AUTOPILOT_PX4:
        return PX4
    if autopilot == MAV_AUTOPILOT_ARDUPILOTMEGA:
        return ARDUPILOT
    raise ValueError(f"autopilot = {autopilot!r}: must be 3 (ArduPilot) or 12 (PX4)")
