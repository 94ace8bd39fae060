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

The companion answers with ``TUNNEL`` payload :data:`PAYLOAD_ASSIST` (``<QB``: UAV boot
microseconds, active flag), an :class:`~saliency_landing.interfaces.ports.AssistRequest`.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...config import param, validate
from ...geo import LocalFrame
from ..ports import AssistRequest, AsvState, Message, PositionReport, RelativePoseReport
from .frames import heading_ned_to_yaw_enu, ned_to_enu_vector
from .landing_target import landing_target_for
from .link import MavlinkLink
from .telemetry import Telemetry
from .vehicle_io import VehicleConfig, VehicleIO

PAYLOAD_RELATIVE_POSE = 0xC5A0  #: TUNNEL payload type of a relative pose (local experiment)
PAYLOAD_ASSIST = 0xC5A1  #: TUNNEL payload type of an assistance request
TUNNEL_BYTES = 128
_POSE = struct.Struct("<Q3f3fHf")
_ASSIST = struct.Struct("<QB")
US = 1_000_000


def _padded(data: bytes) -> list[int]:
    return list(data) + [0] * (TUNNEL_BYTES - len(data))


def encode_pose(report: RelativePoseReport, uav_boot_s: float) -> tuple[int, list[int]]:
    """``(payload_length, payload)`` of a relative pose captured at ``uav_boot_s`` (UAV clock)."""
    rel = np.asarray(report.relative_enu_m, dtype=np.float64).ravel()
    vel = np.zeros(3)
    v = np.asarray(report.asv_velocity_enu_mps, dtype=np.float64).ravel()[:3]
    vel[: v.size] = v
    data = _POSE.pack(
        max(0, round(uav_boot_s * US)),
        *(float(a) for a in rel),
        *(float(a) for a in vel),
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


def station_messages(
    messages, *, station_system_id: int, station_component_id: int, us: tuple[int, int]
) -> list[tuple[str, Any]]:
    """The station's messages among ``messages``: ``("pose" | "position", msg)`` pairs.

    ``us`` = (system, component) of the companion: a pose must be addressed to it.
    """
    out = []
    for msg in messages:
        if not _from(msg, station_system_id, station_component_id):
            continue
        kind = msg.get_type()
        if kind == "GLOBAL_POSITION_INT":
            out.append(("position", msg))
        elif (
            kind == "TUNNEL" and _addressed(msg, *us) and msg.payload_type == PAYLOAD_RELATIVE_POSE
        ):
            out.append(("pose", msg))
    return out


def decode_station(
    messages,
    *,
    station_system_id: int,
    station_component_id: int,
    us: tuple[int, int],
    time_origin_s: float,
) -> list[Message]:
    """The ports' messages (pose and position reports) the station sent among ``messages``.

    Times are the UAV boot clock minus ``time_origin_s`` (mission time).
    """
    out: list[Message] = []
    for kind, msg in station_messages(
        messages,
        station_system_id=station_system_id,
        station_component_id=station_component_id,
        us=us,
    ):
        if kind == "pose":
            out.append(decode_pose(msg.payload, time_origin_s=time_origin_s))
        else:
            out.append(
                PositionReport(
                    sent_time_s=msg.time_boot_ms / 1000.0 - time_origin_s,
                    lat_deg=msg.lat * 1e-7,
                    lon_deg=msg.lon * 1e-7,
                    # GLOBAL_POSITION_INT: vx north, vy east, cm/s.
                    velocity_enu_mps=(msg.vy / 100.0, msg.vx / 100.0),
                )
            )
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
        self.sent = {"landing_target": 0, "pose": 0, "position": 0, "unsynced": 0}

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

    def send_pose(self, report: RelativePoseReport, capture_s: float) -> None:
        """The pose to the companion (``TUNNEL``) and to the autopilot (``LANDING_TARGET``)."""
        uav_boot_s = self.uav.vehicle_time_s(capture_s)
        if uav_boot_s is None:
            self.sent["unsynced"] += 1
        else:
            length, payload = encode_pose(report, uav_boot_s)
            ids = self.ids
            self.link.send(
                self.link.mav.tunnel_encode(
                    ids.uav_system_id,
                    ids.companion_component_id,
                    PAYLOAD_RELATIVE_POSE,
                    length,
                    payload,
                )
            )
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
