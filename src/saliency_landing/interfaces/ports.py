"""The ports: the typed contract between the pure core and a world (simulator or real robots).

* :class:`VehicleState` is what an autopilot reports (estimates, never ground truth).
* :class:`AutopilotCommand` is what the controller asks of the autopilot.
* :class:`AsvState` is what the ASV's own navigation reports to its station.
* :class:`Frame` is one camera image with its timestamp and the camera that took it.
* :class:`PositionReport` and :class:`RelativePoseReport` travel over the lossy
  UAV-ASV link, and :class:`DeckMotionReport` fills the gaps in the poses while the station
  assists; :class:`AssistRequest` asks the station to start its camera;
  :class:`AsvPlan` and :class:`CurrentForecast` tell the UAV what the ASV knows of its
  own motion.
* :class:`MissionPlan` is what the planner tells the UAV before takeoff.
* :class:`Outcome` and :class:`Surface` say how a mission ended and where it touched down.

The in-process simulator (:mod:`saliency_landing.sim`) is one implementation of these
ports; the mission logic (:mod:`saliency_landing.mission`) depends on them alone.

All positions are local ENU metres (origin = helipad at takeoff) unless the name says
latitude/longitude; times are seconds of mission time.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from ..camera import FisheyeCamera, PinholeCamera
from ..geo import sun_direction_enu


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
    #: the autopilot's wind estimate (east, north) m/s while flying (PX4 WIND_COV, ArduPilot
    #: WIND); None when it has none
    wind_enu_mps: tuple[float, float] | None = None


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
    """The ASV's GPS position (and, when known, its velocity over ground), sent over the link
    when the scenario allows it."""

    sent_time_s: float
    lat_deg: float
    lon_deg: float
    #: velocity over ground, (east, north) m/s geographic (true north); None = not known
    velocity_enu_mps: tuple[float, float] | None = None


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


@dataclass(frozen=True, eq=False)
class DeckMotionReport:
    """ASV -> UAV, while the station assists a landing and has no marker pose to send (its
    camera lost, the marker hidden or out of view): the deck's velocity over ground, so the
    UAV can keep over a deck that moves off while it cannot see the UAV."""

    sent_time_s: float
    asv_velocity_enu_mps: np.ndarray  #: (3,) m/s ENU


@dataclass(frozen=True)
class AssistRequest:
    """UAV -> ASV: start (or stop) tracking the marker with the upward camera."""

    sent_time_s: float
    active: bool = True


@dataclass(frozen=True)
class AsvPlan:
    """ASV -> UAV: the ASV's own plan, its route and planned speed, or that it is adrift.

    Waypoints are geodetic, like a :class:`PositionReport`'s position. The ASV leaves the
    first waypoint at mission time ``start_time_s`` (adrift: starts drifting then) and
    follows the legs at ``speed_mps`` over ground; with ``loop`` it goes on from the last
    waypoint back to the first, again and again. Its real speed, delays and stops are not
    part of the plan.
    """

    sent_time_s: float
    adrift: bool = False
    #: the route's waypoints, ((lat, lon), ...) degrees; empty when adrift
    waypoints_latlon_deg: tuple[tuple[float, float], ...] = ()
    speed_mps: float = 0.0  #: planned speed over ground along the route
    start_time_s: float = 0.0  #: mission time it leaves the first waypoint (or goes adrift)
    loop: bool = False

    def __post_init__(self):
        if not (math.isfinite(self.speed_mps) and self.speed_mps >= 0):
            raise ValueError(f"speed_mps = {self.speed_mps!r}: must be a finite number >= 0")
        if not math.isfinite(self.start_time_s):
            raise ValueError(f"start_time_s = {self.start_time_s!r}: must be finite")
        if not self.adrift and len(self.waypoints_latlon_deg) < 1:
            raise ValueError("waypoints_latlon_deg = (): a route needs at least one waypoint")


@dataclass(frozen=True)
class CurrentForecast:
    """ASV -> UAV: the surface current the ASV's operator was given (a forecast, with error).

    ``current_enu_mps`` is (east, north) m/s, the direction the water flows to;
    ``sigma_mps`` the forecast's stated 1-sigma error per axis (None: not stated).
    """

    sent_time_s: float
    current_enu_mps: tuple[float, float]
    sigma_mps: float | None = None


Message = (
    PositionReport
    | RelativePoseReport
    | DeckMotionReport
    | AssistRequest
    | AsvPlan
    | CurrentForecast
)


@dataclass(frozen=True, eq=False)
class Frame:
    """One camera image, stamped with the vehicle's clock, and the camera model that took it."""

    time_s: float
    image: np.ndarray  #: HxWx3 uint8 BGR
    camera: PinholeCamera | FisheyeCamera


@dataclass(frozen=True)
class MissionPlan:
    """What the mission planner tells the UAV before takeoff (never the helipad's future)."""

    home_lat_deg: float
    home_lon_deg: float
    remote_site_enu_m: tuple[float, float]
    task_s: float
    budget_s: float
    cruise_speed_mps: float = 5.0
    #: the sun's position during the mission (the planner's ephemeris for the mission's place
    #: and time), to tell objects in its glint; None when unknown
    sun_elevation_deg: float | None = None
    sun_azimuth_deg: float | None = None  #: compass bearing, clockwise from north

    def __post_init__(self):
        for name in ("task_s", "budget_s", "cruise_speed_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.cruise_speed_mps <= 0:
            raise ValueError(f"cruise_speed_mps must be > 0, got {self.cruise_speed_mps!r}")
        if (self.sun_elevation_deg is None) != (self.sun_azimuth_deg is None):
            raise ValueError(
                "sun_elevation_deg and sun_azimuth_deg are given together or not at all"
            )
        if self.sun_elevation_deg is not None:
            el, az = self.sun_elevation_deg, self.sun_azimuth_deg
            if not (math.isfinite(el) and 0 < el <= 90):
                raise ValueError(f"sun_elevation_deg must be in (0, 90], got {el!r}")
            if not math.isfinite(az):
                raise ValueError(f"sun_azimuth_deg must be finite, got {az!r}")

    @property
    def sun_enu(self) -> np.ndarray | None:
        """Unit vector towards the sun (ENU), or None."""
        if self.sun_elevation_deg is None:
            return None
        return sun_direction_enu(self.sun_elevation_deg, self.sun_azimuth_deg)


class Outcome(enum.StrEnum):
    """How a mission ended (a summary's ``outcome``; a StrEnum, so it serialises as its value)."""

    LANDED = "landed"  #: touched down softly on a deck
    ABORTED = "aborted"  #: the controller gave up (time or battery budget, search exhausted)
    TIMEOUT = "timeout"  #: the scenario's time ran out in the air
    CRASHED = "crashed"  #: touched down too hard, on the water or on the ground
    ERROR = "error"  #: the mission raised (campaigns record it and go on)


class Surface(enum.StrEnum):
    """What the UAV touched down on (a summary's ``landed_on``; serialises as its value)."""

    TARGET = "target"  #: the helipad's ASV
    DECOY = "decoy"  #: another vessel
    WATER = "water"
    GROUND = "ground"


class EventKind(enum.StrEnum):
    """What a mission event reports (the ``event`` of an ``events.jsonl`` line)."""

    GLINT = "glint"  #: the glint's radius is learned
    VANTAGE_POINT = "vantage_point"  #: the global search chose a vantage point
    OBJECT = "object"  #: an object of interest seen often enough to be tracked
    SIGHTING = "sighting"  #: an object seen clear but unconfirmed, told to the search (eq. 4)
    GONE = "gone"  #: a candidate well in view but no longer seen
    CONFIRM_HOP = "confirm_hop"  #: a hop towards an object short of its baseline
    DATUM_LOOK = "datum_look"  #: a look at the glint-hidden side of the last known position
    RETRY = "retry"  #: a soft-rejected candidate to inspect once more
    REJECTED = "rejected"  #: an inspection rejected its candidate
    ACQUIRED = "acquired"  #: the close-in found its candidate again in the image
    LOST_OBJECT = "lost_object"  #: the close-in did not find its candidate again
    TRACK_LOST = "track_lost"  #: CamShift lost the candidate (close-in phase 1)
    TRACK_REJECTED = "track_rejected"  #: the track jumped off the candidate
    PHASE2 = "phase2"  #: the close-in reached a_m: the moment detector takes over
    FRAME_REJECTED = "frame_rejected"  #: a blank or over-exposed frame was not used
    #: the autopilot's position estimate jumped (a GPS glitch, or its end): the inspection's
    #: ground positions moved with it
    NAV_JUMP = "nav_jump"


class AbortReason(enum.Enum):
    """Why the controller gave up (the cause behind a summary's ``abort_reason`` text)."""

    TIME_BUDGET = "time budget"  #: not enough time left to get home with the reserve
    BATTERY = "battery"  #: the battery below the share the way home needs
    SEARCH_EXHAUSTED = "search exhausted"  #: ``max_sites`` vantage points searched
    LANDING = "landing"  #: the deck camera lost the marker on every landing attempt
