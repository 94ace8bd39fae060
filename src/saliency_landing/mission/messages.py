"""What crosses the ports between the world (simulator or real robots) and the pure logic.

* :class:`VehicleState` is what an autopilot reports (estimates, never ground truth).
* :class:`AutopilotCommand` is what the controller asks of the autopilot.
* :class:`AsvState` is what the ASV's own navigation reports to its station.
* :class:`PositionReport` and :class:`RelativePoseReport` travel over the lossy
  UAV-ASV link; :class:`AssistRequest` asks the station to start its camera.

All positions are local ENU metres (origin = helipad at takeoff) unless the name says
latitude/longitude; times are seconds of mission time.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class VehicleState:
    """The UAV's state as its autopilot estimates it (GPS/IMU fused, with their errors)."""

    time_s: float
    position_enu_m: np.ndarray  #: (3,) x east, y north, z = altitude above the home datum
    velocity_enu_mps: np.ndarray  #: (3,)
    yaw_rad: float  #: ENU heading, counter-clockwise from east
    lat_deg: float
    lon_deg: float
    altitude_agl_m: float  #: height above the surface below (range finder / baro)
    armed: bool = True
    landed: bool = False  #: the autopilot's landed detector
    battery_fraction: float = 1.0  #: remaining energy, 1 = full


class CommandKind(enum.Enum):
    """The autopilot modes the controller uses (offboard/guided setpoints, land, disarm)."""

    POSITION = "position"  #: track position_enu_m (optionally with velocity feed-forward)
    VELOCITY = "velocity"  #: track velocity_enu_mps
    DISARM = "disarm"  #: cut the motors (touchdown)
    HOLD = "hold"  #: hold the current position


@dataclass(frozen=True, eq=False)
class AutopilotCommand:
    """A setpoint for the autopilot's position controller."""

    kind: CommandKind
    position_enu_m: np.ndarray | None = None  #: (3,) target position; z is altitude above the datum
    velocity_enu_mps: np.ndarray | None = None  #: (3,) velocity, or feed-forward with POSITION
    yaw_rad: float | None = None
    max_speed_mps: float | None = None  #: horizontal speed limit for this setpoint
    camera_on: bool = True  #: whether the down-camera frames are wanted next tick

    @staticmethod
    def hold() -> AutopilotCommand:
        return AutopilotCommand(CommandKind.HOLD)


@dataclass(frozen=True, eq=False)
class AsvState:
    """What the ASV's navigation gives its station: GPS position and compass heading."""

    time_s: float
    lat_deg: float
    lon_deg: float
    heading_rad: float  #: ENU heading of the bow
    velocity_enu_mps: np.ndarray  #: (2,) or (3,) ground velocity estimate
    roll_rad: float = 0.0  #: deck attitude from the ASV's IMU (the deck camera tilts with it)
    pitch_rad: float = 0.0


@dataclass(frozen=True)
class PositionReport:
    """The ASV's GPS position, sent over the link when the scenario allows it."""

    sent_time_s: float
    lat_deg: float
    lon_deg: float


@dataclass(frozen=True, eq=False)
class RelativePoseReport:
    """The UAV marker's position relative to the helipad centre, from the upward camera.

    ``relative_enu_m`` is (3,): the marker minus the camera, rotated into ENU with the
    ASV's heading (the deck camera looks straight up). ``asv_velocity_enu_mps`` lets
    the UAV match the deck's motion.
    """

    sent_time_s: float
    relative_enu_m: np.ndarray
    marker_id: int
    reprojection_error_px: float
    asv_velocity_enu_mps: np.ndarray


@dataclass(frozen=True)
class AssistRequest:
    """UAV -> ASV: start (or stop) tracking the marker with the upward camera."""

    sent_time_s: float
    active: bool = True


Message = PositionReport | RelativePoseReport | AssistRequest
