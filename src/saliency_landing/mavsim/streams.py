"""The served autopilots' telemetry: the simulator's output as MAVLink messages (NED, FRD).

:class:`Snapshot` converts one :class:`~saliency_landing.sim.simulation.StepOutput` once
(the UAV's estimate and attitude, the ASV's position and attitude) into the autopilot's
local NED frame; :func:`uav_message` and :func:`asv_messages` encode it. The UAV's body
attitude turns from FLU (roll, pitch nose-down positive) into FRD (pitch nose-up positive);
the UAV's position, velocity, yaw, GPS fix and battery are the autopilot's estimates
(``StepOutput.uav.state``), its roll and pitch the simulator's (no estimate exists).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..interfaces.mavlink.frames import LocalNedFrame, enu_to_ned_vector

MSG_ATTITUDE, MSG_LOCAL_POSITION_NED, MSG_GLOBAL_POSITION_INT = 30, 32, 33
MSG_GPS_RAW_INT, MSG_BATTERY_STATUS, MSG_HOME_POSITION, MSG_EXTENDED_SYS_STATE = 24, 147, 242, 245
MAV_LANDED_STATE_ON_GROUND, MAV_LANDED_STATE_IN_AIR = 1, 2
GPS_FIX_3D = 3


def _cms(values) -> list[int]:
    """Metres per second as int16 centimetres per second."""
    return [max(-32768, min(32767, round(float(v) * 100.0))) for v in values]


def _cdeg(heading_rad: float) -> int:
    """A heading (radians) as centidegrees in [0, 36000)."""
    return round(math.degrees(heading_rad) % 360.0 * 100) % 36000


@dataclass(frozen=True, eq=False)
class Snapshot:
    """One simulator output in the autopilots' frames (metres, m/s, radians; NED, FRD)."""

    boot_ms: int
    position_ned_m: np.ndarray  #: (3,) the UAV's estimate
    velocity_ned_mps: np.ndarray  #: (3,)
    attitude_frd_rad: tuple[float, float, float]  #: (roll, pitch, yaw) of the UAV
    truth_to_deck_ned_m: np.ndarray  #: (3,) true vector from the UAV's marker to the deck camera
    state: Any  #: the UAV's VehicleState
    asv: Any  #: the ASV's AsvState
    asv_velocity_ned_mps: np.ndarray  #: (3,)
    asv_attitude_frd_rad: tuple[float, float, float]

    @staticmethod
    def of(out, frame: LocalNedFrame, boot_ms: int) -> Snapshot:
        """The snapshot of ``out`` (a StepOutput) at the autopilot's ``boot_ms``."""
        st, truth, a = out.uav.state, out.truth, out.asv.state
        c = frame.convergence_rad
        roll, pitch, _ = (float(v) for v in truth.uav_attitude_rpy)
        both = np.stack(
            [np.asarray(st.velocity_enu_mps, float), truth.helipad_enu - truth.uav_position_enu]
        )
        vel_ned, rel_ned = enu_to_ned_vector(both, convergence_rad=c)
        v = np.zeros(3)
        av = np.asarray(a.velocity_enu_mps, dtype=np.float64).ravel()[:3]
        v[: av.size] = av
        return Snapshot(
            boot_ms=boot_ms,
            position_ned_m=frame.enu_to_ned_position(st.position_enu_m),
            velocity_ned_mps=vel_ned,
            attitude_frd_rad=(roll, -pitch, frame.yaw_enu_to_ned(st.yaw_rad)),
            truth_to_deck_ned_m=rel_ned,
            state=st,
            asv=a,
            asv_velocity_ned_mps=enu_to_ned_vector(v, convergence_rad=c),
            asv_attitude_frd_rad=(
                float(a.roll_rad),
                -float(a.pitch_rad),
                frame.yaw_enu_to_ned(a.heading_rad),
            ),
        )


def uav_message(msg_id: int, snap: Snapshot, mav: Any, home: tuple[int, int, np.ndarray]):
    """The UAV autopilot's message ``msg_id`` (a stream's id), or None for an unknown id.

    ``home`` = (lat 1e-7 deg, lon 1e-7 deg, local NED (3,) m) of ``HOME_POSITION``.
    """
    st, t = snap.state, snap.boot_ms
    if msg_id == MSG_LOCAL_POSITION_NED:
        p, v = snap.position_ned_m, snap.velocity_ned_mps
        return mav.local_position_ned_encode(t, *map(float, p), *map(float, v))
    if msg_id == MSG_ATTITUDE:
        return mav.attitude_encode(t, *snap.attitude_frd_rad, 0.0, 0.0, 0.0)
    lat, lon = round(st.lat_deg * 1e7), round(st.lon_deg * 1e7)
    alt_mm = round(float(st.position_enu_m[2]) * 1000)
    if msg_id == MSG_GLOBAL_POSITION_INT:
        agl_mm = round(st.altitude_agl_m * 1000)
        hdg = _cdeg(snap.attitude_frd_rad[2])
        vel = _cms(snap.velocity_ned_mps)
        return mav.global_position_int_encode(t, lat, lon, alt_mm, agl_mm, *vel, hdg)
    if msg_id == MSG_HOME_POSITION:
        h_lat, h_lon, h_ned = home
        return mav.home_position_encode(h_lat, h_lon, 0, *map(float, h_ned), [1, 0, 0, 0], 0, 0, 0)
    if msg_id == MSG_GPS_RAW_INT:
        return mav.gps_raw_int_encode(t * 1000, GPS_FIX_3D, lat, lon, alt_mm, 80, 120, 0, 0, 12)
    if msg_id == MSG_BATTERY_STATUS:
        pct = max(0, min(100, round(st.battery_fraction * 100)))
        return mav.battery_status_encode(0, 0, 0, 0, [4000] * 10, 0, 0, 0, pct)
    if msg_id == MSG_EXTENDED_SYS_STATE:
        landed = MAV_LANDED_STATE_ON_GROUND if st.landed else MAV_LANDED_STATE_IN_AIR
        return mav.extended_sys_state_encode(0, landed)
    return None


def asv_messages(snap: Snapshot, mav: Any) -> list:
    """The ASV autopilot's ``GLOBAL_POSITION_INT`` and ``ATTITUDE`` (its GPS and compass)."""
    a, t = snap.asv, snap.boot_ms
    roll, pitch, yaw = snap.asv_attitude_frd_rad
    vel = _cms(snap.asv_velocity_ned_mps)
    lat, lon = round(a.lat_deg * 1e7), round(a.lon_deg * 1e7)
    return [
        mav.global_position_int_encode(t, lat, lon, 0, 0, *vel, _cdeg(yaw)),
        mav.attitude_encode(t, roll, pitch, yaw, 0.0, 0.0, 0.0),
    ]
