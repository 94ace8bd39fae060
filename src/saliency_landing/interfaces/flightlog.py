"""Flight logs as time series: a PX4 ULog (pyulog) or an ArduPilot DataFlash ``.bin`` (pymavlink).

What is read, in the project's conventions (ENU world, FLU body, seconds of log time, the
autopilot's time since boot):

* **altitude** ``altitude_m``: height above the home (take-off) point, metres, up. PX4:
  ``-(vehicle_local_position.z - home_position.z)`` (``home_position`` absent: above the
  local origin). ArduPilot: ``POS.RelHomeAlt``, else ``CTUN.Alt``, else ``BARO.Alt``.
* **position** ``lat_deg``/``lon_deg`` (WGS84) and ``position_enu_m`` (2,), ENU metres through
  :class:`~saliency_landing.geo.LocalFrame` of the home point (PX4 ``home_position``,
  else the first fix; ArduPilot the first ``POS`` or ``GPS`` sample). PX4:
  ``vehicle_global_position.lat/lon``; ArduPilot ``POS.Lat/Lng``, else ``GPS.Lat/Lng``.
* **attitude** ``roll_rad``, ``pitch_rad``, ``yaw_rad``: the body (x forward, y left, z up)
  in ENU, ``R = Rz(yaw) Ry(pitch) Rx(roll)``. From the autopilot's NED/FRD Euler angles:
  roll is kept, pitch changes sign, ``yaw = pi/2 - yaw_ned + convergence`` (the UTM grid's
  meridian convergence at home, so the yaw is in the grid ENU frame). PX4:
  ``vehicle_attitude.q``; ArduPilot: ``ATT.Roll/Pitch/Yaw`` (degrees).

:meth:`FlightLog.at` interpolates linearly (yaw unwrapped) at a log time;
:class:`AlignedLog` maps video time to log time (``log = video + offset``). A log without
altitude, or a time outside the log's span, raises :class:`~saliency_landing.errors.ConfigError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..geo import LocalFrame

_ULOG_MAGIC = b"ULog\x01\x12\x35"
_DATAFLASH_MAGIC = b"\xa3\x95"


@dataclass(frozen=True, eq=False)
class Series:
    """Samples ``values`` (N, K) at increasing times ``time_s`` (N,) seconds."""

    time_s: np.ndarray
    values: np.ndarray

    @classmethod
    def of(cls, time_s, values) -> Series | None:
        """Finite samples sorted by time (duplicates dropped), or None when none is left."""
        t = np.asarray(time_s, dtype=np.float64).ravel()
        v = np.asarray(values, dtype=np.float64).reshape(t.size, -1)
        keep = np.isfinite(t) & np.all(np.isfinite(v), axis=1)
        t, v = t[keep], v[keep]
        if t.size == 0:
            return None
        order = np.argsort(t, kind="stable")
        t, v = t[order], v[order]
        unique = np.concatenate([[True], np.diff(t) > 0])
        return cls(t[unique], v[unique])

    def at(self, time_s: float) -> np.ndarray:
        """The values (K,) linearly interpolated at ``time_s`` (clamped to the ends)."""
        return np.array([np.interp(time_s, self.time_s, col) for col in self.values.T])


@dataclass(frozen=True)
class LogSample:
    """The vehicle at one time: altitude, position and attitude (None where the log has none)."""

    time_s: float  #: log time, s
    altitude_m: float  #: above the home point, m
    position_enu_m: tuple[float, float] | None = None
    lat_deg: float | None = None
    lon_deg: float | None = None
    roll_rad: float | None = None
    pitch_rad: float | None = None
    yaw_rad: float | None = None  #: ENU, counter-clockwise from east

    def to_json(self) -> dict:
        """A JSON-ready dict of the fields (floats rounded to mm / 1e-7 deg / 1e-4 rad)."""

        def r(v, n):
            return None if v is None else round(float(v), n)

        return {
            "log_time_s": r(self.time_s, 4),
            "altitude_m": r(self.altitude_m, 3),
            "position_enu_m": None
            if self.position_enu_m is None
            else [r(v, 3) for v in self.position_enu_m],
            "lat_deg": r(self.lat_deg, 7),
            "lon_deg": r(self.lon_deg, 7),
            "roll_rad": r(self.roll_rad, 4),
            "pitch_rad": r(self.pitch_rad, 4),
            "yaw_rad": r(self.yaw_rad, 4),
        }


def wrap_angle(a: float) -> float:
    """``a`` (rad) wrapped to (-pi, pi]."""
    return float(math.pi - (math.pi - a) % (2 * math.pi))


def enu_from_ned_euler(roll, pitch, yaw, convergence_rad: float = 0.0):
    """ENU/FLU ``(roll, pitch, yaw)`` rad from NED/FRD Euler angles (rad, arrays or scalars)."""
    return (
        np.asarray(roll, np.float64),
        -np.asarray(pitch, np.float64),
        np.pi / 2 - np.asarray(yaw, np.float64) + convergence_rad,
    )


def euler_from_quaternion(q) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ZYX Euler ``(roll, pitch, yaw)`` rad of unit quaternions ``q`` (N, 4) = (w, x, y, z)."""
    q = np.asarray(q, np.float64).reshape(-1, 4)
    w, x, y, z = q.T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


class FlightLog:
    """A flight log's altitude, position and attitude series (see the module docstring).

    ``altitude`` (N, 1) m; ``latlon`` (N, 2) deg and ``enu`` (N, 2) m, or None; ``attitude``
    (N, 3) rad (roll, pitch, yaw unwrapped), or None. ``frame`` is the ENU frame of home.
    """

    def __init__(
        self,
        path: str,
        altitude: Series | None,
        latlon: Series | None = None,
        attitude: Series | None = None,
        home_latlon: tuple[float, float] | None = None,
    ):
        self.path = path
        if altitude is None:
            raise ConfigError(f"--log = {path!r}: the log holds no altitude")
        self.altitude = altitude
        self.latlon = latlon
        self.frame: LocalFrame | None = None
        self.enu: Series | None = None
        if latlon is not None:
            home = home_latlon if home_latlon is not None else tuple(latlon.values[0])
            self.frame = LocalFrame(float(home[0]), float(home[1]))
            x, y = self.frame.latlon_to_enu(latlon.values[:, 0], latlon.values[:, 1])
            self.enu = Series(latlon.time_s, np.stack([x, y], axis=1))
        self.attitude = attitude

    @property
    def span_s(self) -> tuple[float, float]:
        """First and last altitude sample times, s of log time."""
        return float(self.altitude.time_s[0]), float(self.altitude.time_s[-1])

    def at(self, time_s: float) -> LogSample:
        """The vehicle at log time ``time_s`` s; ``ConfigError`` outside :attr:`span_s`."""
        t0, t1 = self.span_s
        if not (t0 <= time_s <= t1):
            raise ConfigError(
                f"log time = {time_s:.3f} s: outside the log {self.path!r} ({t0:.3f} .. {t1:.3f} s)"
            )
        fields: dict = {"time_s": float(time_s), "altitude_m": float(self.altitude.at(time_s)[0])}
        if self.latlon is not None and self.enu is not None:
            lat, lon = self.latlon.at(time_s)
            x, y = self.enu.at(time_s)
            fields.update(lat_deg=float(lat), lon_deg=float(lon), position_enu_m=(x, y))
        if self.attitude is not None:
            roll, pitch, yaw = self.attitude.at(time_s)
            fields.update(roll_rad=float(roll), pitch_rad=float(pitch), yaw_rad=wrap_angle(yaw))
        return LogSample(**fields)


# --------------------------------------------------------------------------- PX4 ULog


def _ulog_dataset(ulog, name: str):
    try:
        return ulog.get_dataset(name).data
    except (KeyError, IndexError, ValueError):
        return None


def read_ulog(path: str | Path) -> FlightLog:
    """A PX4 ULog's series (see the module docstring); ``ConfigError`` naming the file."""
    from pyulog import ULog

    name = str(path)
    topics = ["vehicle_local_position", "vehicle_global_position", "vehicle_attitude"]
    try:
        ulog = ULog(name, message_name_filter_list=[*topics, "home_position"])
    except Exception as exc:  # pyulog raises bare Exceptions on a malformed file
        raise ConfigError(f"--log = {name!r}: cannot be read as a PX4 ULog ({exc})") from None
    local = _ulog_dataset(ulog, "vehicle_local_position")
    home = _ulog_dataset(ulog, "home_position")
    altitude = None
    if local is not None and "z" in local:
        z0 = float(home["z"][-1]) if home is not None and "z" in home else 0.0
        altitude = Series.of(local["timestamp"] * 1e-6, -(local["z"].astype(np.float64) - z0))
    glob = _ulog_dataset(ulog, "vehicle_global_position")
    latlon = None
    if glob is not None and "lat" in glob and "lon" in glob:
        latlon = Series.of(glob["timestamp"] * 1e-6, np.stack([glob["lat"], glob["lon"]], axis=1))
    home_ll = None
    if home is not None and "lat" in home and "lon" in home:
        home_ll = (float(home["lat"][-1]), float(home["lon"][-1]))
    attitude = None
    att = _ulog_dataset(ulog, "vehicle_attitude")
    if att is not None and all(f"q[{i}]" in att for i in range(4)):
        q = np.stack([att[f"q[{i}]"] for i in range(4)], axis=1)
        attitude = (att["timestamp"] * 1e-6, euler_from_quaternion(q))
    return _assemble(name, altitude, latlon, attitude, home_ll)


def _assemble(name, altitude, latlon, attitude, home_ll) -> FlightLog:
    """The :class:`FlightLog` of raw series; ``attitude`` is (times, (roll, pitch, yaw) NED)."""
    log = FlightLog(name, altitude, latlon, None, home_ll)
    if attitude is not None:
        times, (roll, pitch, yaw) = attitude
        conv = log.frame.convergence_rad if log.frame is not None else 0.0
        r, p, y = enu_from_ned_euler(roll, pitch, yaw, conv)
        series = Series.of(times, np.stack([r, p, np.unwrap(y)], axis=1))
        log.attitude = series
    return log


# --------------------------------------------------------------------------- ArduPilot DataFlash


def read_dataflash(path: str | Path) -> FlightLog:
    """An ArduPilot DataFlash ``.bin``'s series (see the module docstring)."""
    from pymavlink import DFReader

    name = str(path)
    wanted = ["POS", "CTUN", "BARO", "GPS", "ATT"]
    rows: dict[str, list] = {k: [] for k in wanted}
    try:
        reader = DFReader.DFReader_binary(name, zero_time_base=False)
        while True:
            m = reader.recv_match(type=wanted)
            if m is None:
                break
            rows[m.get_type()].append(m.to_dict())
    except Exception as exc:  # DFReader raises bare Exceptions on a malformed file
        raise ConfigError(f"--log = {name!r}: cannot be read as a DataFlash log ({exc})") from None

    def series(kind: str, *fields: str) -> Series | None:
        got = [r for r in rows[kind] if "TimeUS" in r and all(f in r for f in fields)]
        if not got:
            return None
        t = np.array([r["TimeUS"] for r in got], np.float64) * 1e-6
        return Series.of(t, np.array([[r[f] for f in fields] for r in got], np.float64))

    altitude = series("POS", "RelHomeAlt") or series("CTUN", "Alt") or series("BARO", "Alt")
    latlon = series("POS", "Lat", "Lng") or series("GPS", "Lat", "Lng")
    if latlon is not None:  # a GPS without a fix logs zeros
        fix = np.any(latlon.values != 0.0, axis=1)
        latlon = Series(latlon.time_s[fix], latlon.values[fix]) if fix.any() else None
    att = series("ATT", "Roll", "Pitch", "Yaw")
    attitude = None
    if att is not None:
        roll, pitch, yaw = np.radians(att.values).T
        attitude = (att.time_s, (roll, pitch, yaw))
    return _assemble(name, altitude, latlon, attitude, None)


def read_flight_log(path: str | Path) -> FlightLog:
    """The log at ``path``: a ULog (``.ulg`` or its magic bytes) or a DataFlash ``.bin``."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"--log = {str(p)!r}: no such file")
    with p.open("rb") as fh:
        head = fh.read(8)
    if head.startswith(_ULOG_MAGIC):
        return read_ulog(p)
    if head.startswith(_DATAFLASH_MAGIC):
        return read_dataflash(p)
    raise ConfigError(
        f"--log = {str(p)!r}: neither a PX4 ULog nor an ArduPilot DataFlash log "
        f"(starts with {head[:4]!r})"
    )


@dataclass(frozen=True, eq=False)
class AlignedLog:
    """A log aligned with a video: log time = video time + ``offset_s``."""

    log: FlightLog
    offset_s: float = 0.0

    def check_span(self, first_s: float, last_s: float | None) -> None:
        """``ConfigError`` naming the offset unless video times ``first_s``..``last_s`` (s)
        fall inside the log (``last_s`` None: only the first is checked)."""
        t0, t1 = self.log.span_s
        for what, t in (("starts", first_s), ("ends", last_s)):
            if t is None:
                continue
            lt = t + self.offset_s
            if not (t0 <= lt <= t1):
                raise ConfigError(
                    f"--log-offset = {self.offset_s:g}: the video {what} at {t:.3f} s = log time "
                    f"{lt:.3f} s, outside the log {self.log.path!r} ({t0:.3f} .. {t1:.3f} s)"
                )

    def at(self, video_time_s: float) -> LogSample:
        """The vehicle at video time ``video_time_s`` s; ``ConfigError`` outside the log."""
        t0, t1 = self.log.span_s
        lt = video_time_s + self.offset_s
        if not (t0 <= lt <= t1):
            raise ConfigError(
                f"--log-offset = {self.offset_s:g}: the frame at {video_time_s:.3f} s = log time "
                f"{lt:.3f} s, outside the log {self.log.path!r} ({t0:.3f} .. {t1:.3f} s)"
            )
        return self.log.at(lt)
