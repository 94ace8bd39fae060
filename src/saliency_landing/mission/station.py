"""The ASV side (Sec. VI): the helipad station tracks the UAV's marker, reports the relative pose.

Pure logic: called with (time s, the ASV's navigation state, an optional upward-camera
frame, received messages) and returns messages to send. It runs at 30 Hz; its camera
is only processed while the UAV asks for assistance (an :class:`AssistRequest` in the
last ``assist_timeout_s``), which is when the marker can be in view.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from ..camera import CAM_FROM_DECK, FisheyeCamera
from ..interfaces.ports import (
    AssistRequest,
    AsvPlan,
    AsvState,
    CurrentForecast,
    DeckMotionReport,
    Frame,
    Message,
    PositionReport,
    RelativePoseReport,
)
from ..perception.frames import torn_row
from ..perception.marker import MarkerPose, MarkerPoseEstimator


def world_from_deck(roll_rad: float, pitch_rad: float, heading_rad: float) -> np.ndarray:
    """Deck (x bow, y port, z up) to ENU (3, 3) rotation, ``Rz(heading) Ry(pitch) Rx(roll)``."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    ch, sh = math.cos(heading_rad), math.sin(heading_rad)
    rz = np.array([[ch, -sh, 0.0], [sh, ch, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def camera_to_enu(position_cam_m: np.ndarray, asv: AsvState) -> np.ndarray:
    """A (3,) vector in the deck camera's frame (OpenCV axes), in ENU by the deck's attitude."""
    r = world_from_deck(asv.roll_rad, asv.pitch_rad, asv.heading_rad) @ CAM_FROM_DECK.T
    return r @ np.asarray(position_cam_m, dtype=np.float64)


def _ground_velocity(asv: AsvState) -> tuple[float, float] | None:
    """The ASV's (east, north) velocity over ground, m/s, or None when it is not finite."""
    v = np.asarray(asv.velocity_enu_mps, dtype=np.float64).ravel()
    if v.size < 2 or not np.all(np.isfinite(v[:2])):
        return None
    return (float(v[0]), float(v[1]))


def _velocity3(asv: AsvState) -> np.ndarray:
    """The ASV's (3,) ENU velocity, m/s (a missing vertical as 0)."""
    v = np.asarray(asv.velocity_enu_mps, dtype=np.float64).ravel()[:3]
    out = np.zeros(3)
    out[: v.size] = v
    return out


@dataclass
class StationOutput:
    """What one station step produced."""

    messages: list[Message] = field(default_factory=list)
    pose: MarkerPose | None = None  #: the marker pose found in this step's frame, if any


class HelipadStation:
    """The helipad's station on the ASV: position reports and marker-based relative pose.

    ``marker_size_m`` is the side of the UAV's marker; only poses of ``marker_id`` are
    reported. A :class:`PositionReport` goes out at the first step ``report_period_s``
    seconds or more after the last one (none with ``share_position`` false; without its
    velocity with ``share_velocity`` false); the camera is processed until
    ``assist_timeout_s`` seconds after the latest active :class:`AssistRequest` (an
    inactive one stops it). A ``plan`` (:class:`AsvPlan`) and a ``forecast``
    (:class:`CurrentForecast`) go out at the first step and again every ``plan_period_s``
    (the link may lose any one of them), stamped with the time they are sent. While it
    assists, a gap of ``motion_period_s`` or more since its last pose is filled by a
    :class:`DeckMotionReport` of the deck's velocity (the deck may get under way while the
    camera has lost the UAV), at the first step ``motion_period_s`` or more after the last
    pose or deck motion.
    """

    def __init__(
        self,
        camera: FisheyeCamera,
        *,
        marker_size_m: float,
        marker_id: int = 0,
        dictionary: str = "DICT_4X4_50",
        report_period_s: float = 1.0,
        assist_timeout_s: float = 5.0,
        estimator: MarkerPoseEstimator | None = None,
        share_position: bool = True,
        share_velocity: bool = True,
        plan: AsvPlan | None = None,
        forecast: CurrentForecast | None = None,
        plan_period_s: float = 10.0,
        motion_period_s: float = 0.2,
    ):
        if not (math.isfinite(report_period_s) and report_period_s > 0):
            raise ValueError(f"report_period_s must be > 0, got {report_period_s!r}")
        if not (math.isfinite(motion_period_s) and motion_period_s > 0):
            raise ValueError(f"motion_period_s = {motion_period_s!r}: must be > 0 (s)")
        if not (math.isfinite(plan_period_s) and plan_period_s > 0):
            raise ValueError(f"plan_period_s = {plan_period_s!r}: must be > 0 (s)")
        if plan is not None and not isinstance(plan, AsvPlan):
            raise ValueError(f"plan = {plan!r}: must be an AsvPlan or None")
        if forecast is not None and not isinstance(forecast, CurrentForecast):
            raise ValueError(f"forecast = {forecast!r}: must be a CurrentForecast or None")
        self.share_position = bool(share_position)
        self.share_velocity = bool(share_velocity)
        self.shared = tuple(m for m in (plan, forecast) if m is not None)
        self.plan_period_s = float(plan_period_s)
        self._last_plan_s = -math.inf
        self.marker_id = int(marker_id)
        self.estimator = estimator or MarkerPoseEstimator(camera, marker_size_m, dictionary)
        self.report_period_s = float(report_period_s)
        self.assist_timeout_s = float(assist_timeout_s)
        self._last_report_s = -math.inf
        self._assist_until_s = -math.inf
        self.frames_processed = 0
        self.frames_torn = 0  #: upward frames refused as torn (perception.frames.torn_row)
        self.poses_sent = 0
        self.motion_period_s = float(motion_period_s)
        self._last_deck_report_s = -math.inf  # the last pose or deck motion sent
        self.motions_sent = 0

    def camera_active(self, time_s: float) -> bool:
        """Whether the station wants upward-camera frames at ``time_s``."""
        return time_s <= self._assist_until_s

    def step(
        self, time_s: float, asv: AsvState, frame: Frame | None, messages: list
    ) -> StationOutput:
        """One station tick at ``time_s``: read ``messages``, report the position and the pose.

        ``frame`` is the upward camera's :class:`Frame` (an ``HxWx3`` BGR or ``HxW`` grey
        uint8 image), or None. A marker pose becomes a :class:`RelativePoseReport` with its
        position in ENU metres relative to the camera (:func:`camera_to_enu`).
        """
        out = StationOutput()
        for msg in messages:
            if isinstance(msg, AssistRequest):
                self._assist_until_s = time_s + self.assist_timeout_s if msg.active else -math.inf
        if self.share_position and time_s - self._last_report_s >= self.report_period_s:
            out.messages.append(
                PositionReport(
                    sent_time_s=time_s,
                    lat_deg=asv.lat_deg,
                    lon_deg=asv.lon_deg,
                    velocity_enu_mps=_ground_velocity(asv) if self.share_velocity else None,
                )
            )
            self._last_report_s = time_s
        if self.shared and time_s - self._last_plan_s >= self.plan_period_s:
            out.messages.extend(dataclasses.replace(m, sent_time_s=time_s) for m in self.shared)
            self._last_plan_s = time_s
        if not self.camera_active(time_s):
            return out
        if frame is not None:
            if torn_row(frame.image) is not None:  # a slipped read-out: its marker is bent
                self.frames_torn += 1
            else:
                self._track(time_s, asv, frame, out)
        if time_s - self._last_deck_report_s >= self.motion_period_s:
            vel = _velocity3(asv)
            if np.all(np.isfinite(vel)):
                out.messages.append(DeckMotionReport(time_s, vel))
                self._last_deck_report_s = time_s
                self.motions_sent += 1
        return out

    def _track(self, time_s: float, asv: AsvState, frame: Frame, out: StationOutput) -> None:
        """The marker's pose in ``frame``, as a :class:`RelativePoseReport` into ``out``."""
        self.frames_processed += 1
        pose = self.estimator.estimate(frame.image)
        if pose is None or pose.marker_id != self.marker_id:
            return
        out.pose = pose
        out.messages.append(
            RelativePoseReport(
                sent_time_s=time_s,
                relative_enu_m=camera_to_enu(pose.position_m, asv),
                marker_id=pose.marker_id,
                reprojection_error_px=float(pose.reprojection_error_px),
                asv_velocity_enu_mps=_velocity3(asv),
            )
        )
        self.poses_sent += 1
        self._last_deck_report_s = time_s
