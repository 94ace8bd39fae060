"""The deck station's MAVLink side, and how its reports travel to the UAV's companion.

Three streams leave the station (Sec. VI of the paper: the helipad assists the landing):

* **The relative pose, to the companion**: a ``TUNNEL`` message addressed to the UAV's
  onboard computer (``target_system`` = the UAV, ``target_component`` = 191), payload type
  :data:`PAYLOAD_RELATIVE_POSE` (a local-experiment code, >= 32768), little-endian
  ``<Q3f3fHf``: the frame's capture time on the UAV autopilot's boot clock (microseconds,
  through TIMESYNC with it), ``relative_enu_m`` (3 x float32, m), ``asv_velocity_enu_mps``
  (3 x float32, m/s), the marker id (uint16) and the reprojection error (float32, px).
  ``TUNNEL`` is addressed, so routers deliver it to the companion alone, and it carries the
  whole report; ``LANDING_TARGET`` has no target fields (every autopilot on the network
  would read it) and no room for the deck's velocity.
* **LANDING_TARGET, to the UAV's autopilot**, in the form it reads (:mod:`.landing_target`),
  stamped with the station's clock at the frame's capture (the autopilot's TIMESYNC with
  the station maps it), at the camera's rate.
* **The ASV's position**: the latest ``GLOBAL_POSITION_INT`` of the ASV's autopilot
  (position and velocity) sent again from the station's own id, its ``time_boot_ms`` the
  sample's receipt on the UAV's boot clock, so the companion reads it as a
  :class:`~saliency_landing.interfaces.ports.PositionReport` in mission time.

* **The ASV's plan, to the companion**: ``TUNNEL`` payload :data:`PAYLOAD_ASV_PLAN`, an
  :class:`~saliency_landing.interfaces.ports.AsvPlan` in one or more chunks, each ``<QqHBBBdHB``
  (32 bytes) then its waypoints: the send time and the time the ASV leaves the first waypoint
  (or goes adrift) on the UAV autopilot's boot clock (uint64 and int64 microseconds), the
  plan's sequence number (uint16, one a copy sent), the chunk's index and the chunk count
  (uint8 each), flags (uint8: bit 0 adrift, bit 1 loop, the others 0), the planned speed
  (float64, m/s), the route's waypoint count (uint16) and this chunk's (uint8); then up to
  :data:`PLAN_WAYPOINTS_PER_CHUNK` waypoints ``<ii`` (lat, lon, degE7), chunk ``i`` holding
  waypoints ``12 i`` to ``12 i + 11``. The count is ``max(1, ceil(waypoints / 12))``; every
  chunk repeats the header, and :class:`PlanAssembler` yields the plan once all chunks of one
  copy have arrived (a copy missing a chunk is dropped: the station sends a new one every
  ``plan_period_s``).
* **The current forecast, to the companion**: ``TUNNEL`` payload :data:`PAYLOAD_CURRENT`,
  ``<Qddd``: the send time on the UAV's boot clock (uint64 microseconds), the current east and
  north (float64, m/s) and its stated 1-sigma error (float64, m/s; NaN: not stated), a
  :class:`~saliency_landing.interfaces.ports.CurrentForecast`.

* **The deck's motion, to the companion**, while the station assists and has no pose to
  send: ``TUNNEL`` payload :data:`PAYLOAD_DECK_MOTION`, ``<Q3f``: the send time on the UAV's
  boot clock (uint64 microseconds) and the ASV's velocity over ground (3 x float32, ENU m/s),
  a :class:`~saliency_landing.interfaces.ports.DeckMotionReport`.

The companion answers with ``TUNNEL`` payload :data:`PAYLOAD_ASSIST` (``<QB``: UAV boot
microseconds, active flag), an :class:`~saliency_landing.interfaces.ports.AssistRequest`.
A payload that does not decode to a valid message (bad counts, NaN, a latitude or longitude
out of range) is dropped and counted by :class:`StationDecoder`, never raised.
"""

from __future__ import annotations

import math
import struct
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...config import param, validate
from ...geo import LocalFrame
from ..ports import (
    AssistRequest,
    AsvPlan,
    AsvState,
    CurrentForecast,
    DeckMotionReport,
    Message,
    PositionReport,
    RelativePoseReport,
)
from .frames import heading_ned_to_yaw_enu, ned_to_enu_vector
from .landing_target import landing_target_for
from .link import MavlinkLink
from .telemetry import Telemetry
from .vehicle_io import VehicleConfig, VehicleIO

PAYLOAD_RELATIVE_POSE = 0xC5A0  #: TUNNEL payload type of a relative pose (local experiment)
PAYLOAD_ASSIST = 0xC5A1  #: TUNNEL payload type of an assistance request
PAYLOAD_ASV_PLAN = 0xC5A2  #: TUNNEL payload type of one chunk of the ASV's plan
PAYLOAD_CURRENT = 0xC5A3  #: TUNNEL payload type of a current forecast
PAYLOAD_DECK_MOTION = 0xC5A4  #: TUNNEL payload type of the deck's velocity between poses
TUNNEL_BYTES = 128
_POSE = struct.Struct("<Q3f3fHf")
_ASSIST = struct.Struct("<QB")
_PLAN = struct.Struct("<QqHBBBdHB")
_WAYPOINT = struct.Struct("<ii")
_CURRENT = struct.Struct("<Qddd")
_MOTION = struct.Struct("<Q3f")
PLAN_WAYPOINTS_PER_CHUNK = (TUNNEL_BYTES - _PLAN.size) // _WAYPOINT.size  #: 12
PLAN_MAX_CHUNKS = 255  #: the chunk count is a uint8
_ADRIFT, _LOOP = 1, 2  #: the plan's flag bits
US = 1_000_000
DEG_E7 = 10_000_000


def _padded(data: bytes) -> list[int]:
    return list(data) + [0] * (TUNNEL_BYTES - len(data))


def _floats3(vector) -> list[float]:
    """A velocity's first three components as floats, a missing vertical as 0."""
    v = [float(a) for a in np.asarray(vector, dtype=np.float64).ravel()[:3]]
    return v + [0.0] * (3 - len(v))


def encode_pose(report: RelativePoseReport, uav_boot_s: float) -> tuple[int, list[int]]:
    """``(payload_length, payload)`` of a relative pose captured at ``uav_boot_s`` (UAV clock)."""
    rel = np.asarray(report.relative_enu_m, dtype=np.float64).ravel()
    data = _POSE.pack(
        max(0, round(uav_boot_s * US)),
        *(float(a) for a in rel),
        *_floats3(report.asv_velocity_enu_mps),
        int(report.marker_id),
        float(report.reprojection_error_px),
    )
    return len(data), _padded(data)


def decode_pose(payload, *, time_origin_s: float = 0.0) -> RelativePoseReport:
    """The :class:`RelativePoseReport` of a pose payload; ``sent_time_s`` in mission time."""
    boot_us, rx, ry, rz, vx, vy, vz, marker, err = _POSE.unpack(bytes(payload[: _POSE.size]))
    return RelativePoseReport(
        sent_time_s=boot_us / US - time_origin_s,
        relative_enu_m=np.array([rx, ry, rz], dtype=np.float64),
        marker_id=int(marker),
        reprojection_error_px=float(err),
        asv_velocity_enu_mps=np.array([vx, vy, vz], dtype=np.float64),
    )


def encode_assist(request: AssistRequest, uav_boot_s: float) -> tuple[int, list[int]]:
    """``(payload_length, payload)`` of an assistance request sent at ``uav_boot_s``."""
    data = _ASSIST.pack(max(0, round(uav_boot_s * US)), int(bool(request.active)))
    return len(data), _padded(data)


def decode_assist(payload, *, time_origin_s: float = 0.0) -> AssistRequest:
    """The :class:`AssistRequest` of an assistance payload."""
    boot_us, active = _ASSIST.unpack(bytes(payload[: _ASSIST.size]))
    return AssistRequest(sent_time_s=boot_us / US - time_origin_s, active=bool(active))


def _chunk_count(waypoints: int) -> int:
    return max(1, -(-waypoints // PLAN_WAYPOINTS_PER_CHUNK))


def _deg_e7(value: float, limit: float, name: str) -> int:
    if not (math.isfinite(value) and -limit <= value <= limit):
        raise ValueError(f"{name} = {value!r}: must be a finite number in [-{limit:g}, {limit:g}]")
    return round(value * DEG_E7)


def encode_plan(
    plan: AsvPlan, *, sequence: int, uav_boot_s: float, start_boot_s: float
) -> list[tuple[int, list[int]]]:
    """The ``(payload_length, payload)`` chunks of ``plan``, copy ``sequence`` (mod 65536).

    ``uav_boot_s`` is the send time and ``start_boot_s`` the plan's start, both on the UAV
    autopilot's boot clock (s). Raises ValueError for a waypoint off the globe or a route
    longer than ``PLAN_MAX_CHUNKS`` chunks.
    """
    points = [
        (_deg_e7(float(lat), 90.0, "lat_deg"), _deg_e7(float(lon), 180.0, "lon_deg"))
        for lat, lon in plan.waypoints_latlon_deg
    ]
    count = _chunk_count(len(points))
    if count > PLAN_MAX_CHUNKS:
        most = PLAN_MAX_CHUNKS * PLAN_WAYPOINTS_PER_CHUNK
        raise ValueError(f"waypoints_latlon_deg: {len(points)} waypoints: at most {most}")
    flags = (_ADRIFT if plan.adrift else 0) | (_LOOP if plan.loop else 0)
    sent_us, start_us = max(0, round(uav_boot_s * US)), round(start_boot_s * US)
    out = []
    for index in range(count):
        part = points[index * PLAN_WAYPOINTS_PER_CHUNK : (index + 1) * PLAN_WAYPOINTS_PER_CHUNK]
        data = _PLAN.pack(
            sent_us,
            start_us,
            sequence & 0xFFFF,
            index,
            count,
            flags,
            float(plan.speed_mps),
            len(points),
            len(part),
        ) + b"".join(_WAYPOINT.pack(lat, lon) for lat, lon in part)
        out.append((len(data), _padded(data)))
    return out


@dataclass(frozen=True)
class PlanChunk:
    """One decoded chunk of a plan payload; ``key`` names the copy it belongs to."""

    key: tuple  #: (sequence, count, sent µs, start µs, flags, speed, waypoint count)
    index: int
    count: int
    waypoints_latlon_deg: tuple[tuple[float, float], ...]


def decode_plan_chunk(payload) -> PlanChunk:
    """The :class:`PlanChunk` of a plan payload (128 bytes); ValueError naming the field
    when it is not a valid chunk."""
    data = bytes(payload)
    if len(data) < _PLAN.size:
        raise ValueError(f"payload = {len(data)} bytes: a plan chunk needs {_PLAN.size}")
    sent_us, start_us, seq, index, count, flags, speed, total, n = _PLAN.unpack_from(data)
    if flags & ~(_ADRIFT | _LOOP):
        raise ValueError(f"flags = {flags:#x}: only bits 0 (adrift) and 1 (loop) are defined")
    if not (math.isfinite(speed) and speed >= 0):
        raise ValueError(f"speed_mps = {speed!r}: must be a finite number >= 0")
    if count != _chunk_count(total):
        raise ValueError(f"chunk_count = {count}: {total} waypoints need {_chunk_count(total)}")
    if index >= count:
        raise ValueError(f"chunk_index = {index}: must be < chunk_count = {count}")
    expected = min(PLAN_WAYPOINTS_PER_CHUNK, total - index * PLAN_WAYPOINTS_PER_CHUNK)
    if n != expected:
        raise ValueError(f"chunk_waypoints = {n}: chunk {index} of {total} holds {expected}")
    points = []
    for i in range(n):
        lat, lon = _WAYPOINT.unpack_from(data, _PLAN.size + i * _WAYPOINT.size)
        if not (abs(lat) <= 90 * DEG_E7 and abs(lon) <= 180 * DEG_E7):
            raise ValueError(f"waypoint = ({lat}, {lon}) degE7: off the globe")
        points.append((lat / DEG_E7, lon / DEG_E7))
    key = (seq, count, sent_us, start_us, flags, speed, total)
    return PlanChunk(key, index, count, tuple(points))


class PlanAssembler:
    """Plan chunks in, whole plans out: one :class:`AsvPlan` a copy, once all its chunks arrived.

    A chunk of a new copy abandons an unfinished one (counted ``incomplete``); a chunk seen
    before is ``duplicate``; one that does not decode, or disagrees with its copy's earlier
    chunk at the same index, is ``bad`` (a disagreement drops the copy); ``complete`` counts
    the plans yielded.
    """

    def __init__(self):
        self._key: tuple | None = None
        self._parts: dict[int, tuple] = {}
        self._done: tuple | None = None
        self.counts: Counter[str] = Counter()

    def add(self, payload, *, time_origin_s: float = 0.0) -> AsvPlan | None:
        """Take one plan payload; the plan (times in mission time) when it completes a copy."""
        try:
            chunk = decode_plan_chunk(payload)
        except ValueError:
            self.counts["bad"] += 1
            return None
        if chunk.key == self._done:
            self.counts["duplicate"] += 1
            return None
        if chunk.key != self._key:
            if self._parts:
                self.counts["incomplete"] += 1
            self._key, self._parts = chunk.key, {}
        seen = self._parts.get(chunk.index)
        if seen is not None:
            if seen == chunk.waypoints_latlon_deg:
                self.counts["duplicate"] += 1
            else:
                self.counts["bad"] += 1
                self._key, self._parts = None, {}
            return None
        self._parts[chunk.index] = chunk.waypoints_latlon_deg
        if len(self._parts) < chunk.count:
            return None
        self._done, self._key = chunk.key, None
        points = tuple(p for i in range(chunk.count) for p in self._parts[i])
        self._parts = {}
        _, _, sent_us, start_us, flags, speed, _ = chunk.key
        try:
            plan = AsvPlan(
                sent_time_s=sent_us / US - time_origin_s,
                adrift=bool(flags & _ADRIFT),
                waypoints_latlon_deg=points,
                speed_mps=speed,
                start_time_s=start_us / US - time_origin_s,
                loop=bool(flags & _LOOP),
            )
        except ValueError:
            self.counts["bad"] += 1
            return None
        self.counts["complete"] += 1
        return plan


def encode_current(forecast: CurrentForecast, uav_boot_s: float) -> tuple[int, list[int]]:
    """``(payload_length, payload)`` of a current forecast sent at ``uav_boot_s`` (UAV clock)."""
    east, north = (float(v) for v in forecast.current_enu_mps)
    sigma = math.nan if forecast.sigma_mps is None else float(forecast.sigma_mps)
    data = _CURRENT.pack(max(0, round(uav_boot_s * US)), east, north, sigma)
    return len(data), _padded(data)


def decode_current(payload, *, time_origin_s: float = 0.0) -> CurrentForecast:
    """The :class:`CurrentForecast` of a current payload (NaN sigma: None); ValueError when
    the current is not finite or the sigma is negative or infinite."""
    boot_us, east, north, sigma = _CURRENT.unpack(bytes(payload[: _CURRENT.size]))
    if not (math.isfinite(east) and math.isfinite(north)):
        raise ValueError(f"current_enu_mps = ({east!r}, {north!r}): must be finite")
    if not (math.isnan(sigma) or (math.isfinite(sigma) and sigma >= 0)):
        raise ValueError(f"sigma_mps = {sigma!r}: must be a finite number >= 0 (NaN: none)")
    return CurrentForecast(
        sent_time_s=boot_us / US - time_origin_s,
        current_enu_mps=(east, north),
        sigma_mps=None if math.isnan(sigma) else sigma,
    )


def encode_motion(report: DeckMotionReport, uav_boot_s: float) -> tuple[int, list[int]]:
    """``(payload_length, payload)`` of a deck motion sent at ``uav_boot_s`` (UAV clock)."""
    data = _MOTION.pack(max(0, round(uav_boot_s * US)), *_floats3(report.asv_velocity_enu_mps))
    return len(data), _padded(data)


def decode_motion(payload, *, time_origin_s: float = 0.0) -> DeckMotionReport:
    """The :class:`DeckMotionReport` of a deck motion payload; ValueError when its velocity is
    not finite."""
    boot_us, vx, vy, vz = _MOTION.unpack(bytes(payload[: _MOTION.size]))
    if not all(math.isfinite(v) for v in (vx, vy, vz)):
        raise ValueError(f"asv_velocity_enu_mps = ({vx!r}, {vy!r}, {vz!r}): must be finite")
    return DeckMotionReport(
        sent_time_s=boot_us / US - time_origin_s,
        asv_velocity_enu_mps=np.array([vx, vy, vz], dtype=np.float64),
    )


def _addressed(msg: Any, system_id: int, component_id: int) -> bool:
    return msg.target_system == system_id and msg.target_component == component_id


def _from(msg: Any, system_id: int, component_id: int) -> bool:
    return msg.get_srcSystem() == system_id and msg.get_srcComponent() == component_id


@dataclass(frozen=True)
class StationIds:
    """Who is who on the station's network (MAVLink system and component ids)."""

    uav_system_id: int = param(1, ge=1, le=255, doc="the UAV's autopilot system id")
    uav_component_id: int = param(1, ge=1, le=255, doc="the UAV's autopilot component id")
    companion_component_id: int = param(191, ge=1, le=255, doc="the UAV's onboard computer")
    asv_system_id: int = param(2, ge=1, le=255, doc="the ASV's autopilot system id")
    asv_component_id: int = param(1, ge=1, le=255, doc="the ASV's autopilot component id")

    def __post_init__(self):
        validate(self)


_TUNNEL_KINDS = {
    PAYLOAD_RELATIVE_POSE: "pose",
    PAYLOAD_ASV_PLAN: "plan",
    PAYLOAD_CURRENT: "current",
    PAYLOAD_DECK_MOTION: "motion",
}


def station_messages(
    messages, *, station_system_id: int, station_component_id: int, us: tuple[int, int]
) -> list[tuple[str, Any]]:
    """The station's messages among ``messages``: ``("pose" | "plan" | "current" | "motion" |
    "position", msg)`` pairs.

    ``us`` = (system, component) of the companion: a ``TUNNEL`` must be addressed to it.
    """
    out = []
    for msg in messages:
        if not _from(msg, station_system_id, station_component_id):
            continue
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            out.append(("position", msg))
        elif kind == "TUNNEL" and _addressed(msg, *us) and msg.payload_type in _TUNNEL_KINDS:
            out.append((_TUNNEL_KINDS[msg.payload_type], msg))
    return out


def _position_report(msg: Any, time_origin_s: float) -> PositionReport:
    return PositionReport(
        sent_time_s=msg.time_boot_ms / 1000.0 - time_origin_s,
        lat_deg=msg.lat * 1e-7,
        lon_deg=msg.lon * 1e-7,
        # GLOBAL_POSITION_INT: vx north, vy east, cm/s.
        velocity_enu_mps=(msg.vy / 100.0, msg.vx / 100.0),
    )


class StationDecoder:
    """The companion's reader of the station's traffic: poses, positions, forecasts and the
    plans whose chunks (:class:`PlanAssembler`) have all arrived, across calls.

    ``us`` = (system, component) of the companion. ``counts`` holds the plans reassembled
    (``plan_complete``) and the payloads dropped (``plan_bad``, ``plan_incomplete``,
    ``plan_duplicate``, ``current_bad``, ``motion_bad``).
    """

    def __init__(self, *, station_system_id: int, station_component_id: int, us: tuple[int, int]):
        self.station = (int(station_system_id), int(station_component_id))
        self.us = (int(us[0]), int(us[1]))
        self.plans = PlanAssembler()
        self._current_bad = 0
        self._motion_bad = 0

    @property
    def counts(self) -> dict[str, int]:
        """The plans reassembled and the payloads dropped, by reason."""
        out = {f"plan_{k}": v for k, v in sorted(self.plans.counts.items())}
        out["current_bad"] = self._current_bad
        out["motion_bad"] = self._motion_bad
        return out

    def decode(self, messages, *, time_origin_s: float) -> list[Message]:
        """The ports' messages the station sent among ``messages``, in their order (a plan at
        its last chunk). Times are the UAV boot clock minus ``time_origin_s`` (mission time)."""
        out: list[Message] = []
        for kind, msg in station_messages(
            messages,
            station_system_id=self.station[0],
            station_component_id=self.station[1],
            us=self.us,
        ):
            if kind == "pose":
                out.append(decode_pose(msg.payload, time_origin_s=time_origin_s))
            elif kind == "plan":
                plan = self.plans.add(msg.payload, time_origin_s=time_origin_s)
                if plan is not None:
                    out.append(plan)
            elif kind == "current":
                try:
                    out.append(decode_current(msg.payload, time_origin_s=time_origin_s))
                except ValueError:
                    self._current_bad += 1
            elif kind == "motion":
                try:
                    out.append(decode_motion(msg.payload, time_origin_s=time_origin_s))
                except ValueError:
                    self._motion_bad += 1
            else:
                out.append(_position_report(msg, time_origin_s))
        return out


class StationLink:
    """The deck station on a MAVLink 2 link: the UAV's and the ASV's telemetry in, reports out.

    ``link`` reaches the UAV (autopilot and companion) and the ASV's autopilot. The UAV's
    telemetry, TIMESYNC and our HEARTBEAT are :class:`~.vehicle_io.VehicleIO`'s (it never
    commands the UAV); ``clock`` is the local monotonic clock, seconds.
    """

    def __init__(
        self,
        link: MavlinkLink,
        ids: StationIds | None = None,
        *,
        clock: Callable[[], float] | None = None,
        idle: Callable[[float], Any] | None = None,
    ):
        self.ids = ids or StationIds()
        cfg = VehicleConfig(
            target_system=self.ids.uav_system_id, target_component=self.ids.uav_component_id
        )
        self.uav = VehicleIO(link, cfg, clock=clock, idle=idle)
        self.link = link
        self.clock = self.uav.clock
        self.asv = Telemetry(self.ids.asv_system_id, self.ids.asv_component_id)
        self._convergence: float | None = None
        kinds = ("landing_target", "pose", "position", "plan", "plan_chunks", "current", "motion")
        self.sent = dict.fromkeys((*kinds, "unsynced"), 0)
        self._plan_sequence = 0

    def poll(self) -> list[Message]:
        """Read the link (non-blocking); return the assistance requests addressed to us."""
        now = self.clock()
        out: list[Message] = []
        us = (self.link.config.system_id, self.link.config.component_id)
        companion = (self.ids.uav_system_id, self.ids.companion_component_id)
        for msg in self.uav.poll():
            self.asv.update(msg, now)
            if (
                msg.get_type() == "TUNNEL"
                and _from(msg, *companion)
                and _addressed(msg, *us)
                and msg.payload_type == PAYLOAD_ASSIST
            ):
                out.append(decode_assist(msg.payload))
        return out

    def wait(self, timeout_s: float) -> None:
        """Block up to ``timeout_s`` seconds for incoming data."""
        self.link.wait(timeout_s)

    @property
    def convergence_rad(self) -> float:
        """The grid-to-true-north angle at the ASV's first fix (0 before one)."""
        if self._convergence is None:
            glob = self.asv.get("GLOBAL_POSITION_INT")
            if glob is None:
                return 0.0
            self._convergence = LocalFrame(glob["lat"] * 1e-7, glob["lon"] * 1e-7).convergence_rad
        return self._convergence

    def asv_state(self) -> AsvState | None:
        """The ASV's navigation state (ENU) from its autopilot, or None until it reported."""
        glob, att = self.asv.get("GLOBAL_POSITION_INT"), self.asv.get("ATTITUDE")
        if glob is None or att is None:
            return None
        c = self.convergence_rad
        vel_ned = np.array([glob["vx"], glob["vy"], glob["vz"]], dtype=np.float64) / 100.0
        return AsvState(
            time_s=float(self.asv.received_s("GLOBAL_POSITION_INT")),
            lat_deg=glob["lat"] * 1e-7,
            lon_deg=glob["lon"] * 1e-7,
            heading_rad=heading_ned_to_yaw_enu(float(att["yaw"]), convergence_rad=c),
            velocity_enu_mps=ned_to_enu_vector(vel_ned, convergence_rad=c),
            roll_rad=float(att["roll"]),
            pitch_rad=-float(att["pitch"]),  # FRD nose-up is the deck's bow-up (-y rotation)
        )

    def send(self, message: Message, *, capture_s: float | None = None) -> None:
        """Send one of the station's messages; ``capture_s`` = local time of a pose's frame."""
        if isinstance(message, RelativePoseReport):
            at = self.clock() if capture_s is None else capture_s
            self.send_pose(message, at)
        elif isinstance(message, PositionReport):
            self.send_position()
        elif isinstance(message, AsvPlan):
            self.send_plan(message)
        elif isinstance(message, CurrentForecast):
            self.send_current(message)
        elif isinstance(message, DeckMotionReport):
            self.send_motion(message)

    def _tunnel(self, payload_type: int, length: int, payload: list[int]) -> None:
        ids = self.ids
        self.link.send(
            self.link.mav.tunnel_encode(
                ids.uav_system_id, ids.companion_component_id, payload_type, length, payload
            )
        )

    def send_plan(self, plan: AsvPlan) -> bool:
        """The plan's chunks to the companion, sent now; its ``start_time_s`` travels as the
        same interval after the send as after ``plan.sent_time_s`` (one clock). False before
        the UAV's TIMESYNC."""
        uav_boot_s = self._uav_boot_s(self.clock())
        if uav_boot_s is None:
            return False
        start_boot_s = uav_boot_s + (plan.start_time_s - plan.sent_time_s)
        chunks = encode_plan(
            plan, sequence=self._plan_sequence, uav_boot_s=uav_boot_s, start_boot_s=start_boot_s
        )
        self._plan_sequence = (self._plan_sequence + 1) & 0xFFFF
        for length, payload in chunks:
            self._tunnel(PAYLOAD_ASV_PLAN, length, payload)
        self.sent["plan"] += 1
        self.sent["plan_chunks"] += len(chunks)
        return True

    def _uav_boot_s(self, local_s: float) -> float | None:
        """``local_s`` on the UAV's boot clock; None (counted as ``unsynced``) before its
        TIMESYNC."""
        uav_boot_s = self.uav.vehicle_time_s(local_s)
        if uav_boot_s is None:
            self.sent["unsynced"] += 1
        return uav_boot_s

    def _send_now(self, kind: str, payload_type: int, encode, message) -> bool:
        """``message`` to the companion, encoded by ``encode(message, uav_boot_s)``, sent now and
        counted as ``kind``; False before the UAV's TIMESYNC."""
        uav_boot_s = self._uav_boot_s(self.clock())
        if uav_boot_s is None:
            return False
        self._tunnel(payload_type, *encode(message, uav_boot_s))
        self.sent[kind] += 1
        return True

    def send_current(self, forecast: CurrentForecast) -> bool:
        """The current forecast to the companion, sent now; False before the UAV's TIMESYNC."""
        return self._send_now("current", PAYLOAD_CURRENT, encode_current, forecast)

    def send_motion(self, report: DeckMotionReport) -> bool:
        """The deck's motion to the companion, sent now; False before the UAV's TIMESYNC."""
        return self._send_now("motion", PAYLOAD_DECK_MOTION, encode_motion, report)

    def send_pose(self, report: RelativePoseReport, capture_s: float) -> None:
        """The pose to the companion (``TUNNEL``) and to the autopilot (``LANDING_TARGET``)."""
        uav_boot_s = self._uav_boot_s(capture_s)
        if uav_boot_s is not None:
            self._tunnel(PAYLOAD_RELATIVE_POSE, *encode_pose(report, uav_boot_s))
            self.sent["pose"] += 1
        self.send_landing_target(report, capture_s)

    def send_landing_target(self, report: RelativePoseReport, capture_s: float) -> bool:
        """``LANDING_TARGET`` in the UAV autopilot's form; False until its telemetry is known."""
        t = self.uav.telemetry
        local, attitude = t.get("LOCAL_POSITION_NED"), t.attitude_rad()
        if self.uav.profile is None or local is None or attitude is None:
            return False
        target = landing_target_for(
            self.uav.profile.flavour,
            report.relative_enu_m,
            uav_position_ned_m=[local["x"], local["y"], local["z"]],
            attitude_rpy_rad=attitude,
            convergence_rad=self.convergence_rad,
        )
        time_usec = max(0, round(capture_s * US))
        self.link.send(
            self.link.mav.landing_target_encode(*target.encode_args(time_usec, report.marker_id))
        )
        self.sent["landing_target"] += 1
        return True

    def send_position(self) -> bool:
        """The ASV's latest ``GLOBAL_POSITION_INT`` from our id, on the UAV's boot clock."""
        sample = self.asv.samples.get("GLOBAL_POSITION_INT")
        if sample is None:
            return False
        uav_boot_s = self.uav.vehicle_time_s(sample.received_s)
        if uav_boot_s is None:
            self.sent["unsynced"] += 1
            return False
        g = sample.fields
        self.link.send(
            self.link.mav.global_position_int_encode(
                max(0, round(uav_boot_s * 1000)) & 0xFFFFFFFF,
                g["lat"],
                g["lon"],
                g["alt"],
                g["relative_alt"],
                g["vx"],
                g["vy"],
                g["vz"],
                g["hdg"],
            )
        )
        self.sent["position"] += 1
        return True

    def counters(self) -> dict[str, Any]:
        """The link's counters with the station's messages sent."""
        out = self.link.counters()
        out["station_sent"] = dict(self.sent)
        return out
