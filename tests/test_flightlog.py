"""Flight logs read into time series: PX4 ULog and ArduPilot DataFlash files written here.

The two writers below follow the formats' documentation. ULog: a 16-byte header (magic
``ULog\\x01\\x12\\x35``, version, uint64 start time in us), then messages ``uint16 size,
uint8 type, payload``: flag bits ``B`` (8 compat + 8 incompat bytes + 3 uint64 appended
offsets), formats ``F`` (``name:type field;...``), subscriptions ``A`` (uint8 multi id,
uint16 msg id, name) and data ``D`` (uint16 msg id, packed fields). DataFlash: records
``0xA3 0x95 type payload``; ``FMT`` (type 128) records declare each type's length (header
included), name, format characters and column names.
"""

from __future__ import annotations

import math
import re
import struct
from pathlib import Path

import numpy as np
import pytest

from saliency_landing.errors import ConfigError
from saliency_landing.geo import LocalFrame
from saliency_landing.interfaces.flightlog import (
    AlignedLog,
    euler_from_quaternion,
    read_flight_log,
)

_ULOG_TYPES = {"uint64_t": "Q", "float": "f", "double": "d", "uint8_t": "B", "bool": "B"}


def _ulog_message(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def write_ulog(path: Path, topics: dict[str, tuple[list[tuple[str, str]], list[tuple]]]) -> Path:
    """A ULog at ``path`` with ``topics``: name -> (fields [(type, name)], rows of values).

    The first field must be ``("uint64_t", "timestamp")`` (microseconds); a type may be an
    array such as ``"float[4]"``, whose row value is a sequence.
    """
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))
    out += _ulog_message(b"B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    for name, (fields, _) in topics.items():
        text = name + ":" + "".join(f"{t} {f};" for t, f in fields)
        out += _ulog_message(b"F", text.encode())
    records = []
    for msg_id, (name, (fields, rows)) in enumerate(topics.items()):
        out += _ulog_message(b"A", struct.pack("<BH", 0, msg_id) + name.encode())
        fmt = "<"
        for t, _ in fields:
            base, _, count = t.partition("[")
            fmt += (count.rstrip("]") if count else "") + _ULOG_TYPES[base]
        for row in rows:
            flat = []
            for v in row:
                flat.extend(v if isinstance(v, list | tuple) else [v])
            records.append((row[0], msg_id, struct.pack(fmt, *flat)))
    for _, msg_id, data in sorted(records, key=lambda r: r[0]):
        out += _ulog_message(b"D", struct.pack("<H", msg_id) + data)
    Path(path).write_bytes(bytes(out))
    return Path(path)


#: DataFlash format characters -> struct codes (L: int32 degrees * 1e7, c/C: int16/uint16 * 100).
_DF_TYPES = {"Q": "Q", "f": "f", "L": "i", "c": "h", "C": "H", "B": "B", "i": "i"}
_DF_SCALE = {"L": 1e7, "c": 100.0, "C": 100.0}


def write_dataflash(path: Path, messages: dict[str, tuple[str, str, list[tuple]]]) -> Path:
    """A DataFlash ``.bin`` at ``path``: name -> (format chars, "Col1,Col2,...", rows).

    Row values are in the units the reader gives back (degrees, metres): the writer scales
    ``L`` by 1e7 and ``c``/``C`` by 100, as the format defines.
    """
    out = bytearray()
    for k, (name, (fmt, columns, _)) in enumerate(messages.items()):
        size = 3 + struct.calcsize("<" + "".join(_DF_TYPES[c] for c in fmt))
        out += bytes([0xA3, 0x95, 128]) + struct.pack(
            "<BB4s16s64s", 200 + k, size, name.encode(), fmt.encode(), columns.encode()
        )
    for k, (_name, (fmt, _, rows)) in enumerate(messages.items()):
        codes = "<" + "".join(_DF_TYPES[c] for c in fmt)
        for row in rows:
            vals = [
                round(v * _DF_SCALE[c]) if c in _DF_SCALE else v
                for c, v in zip(fmt, row, strict=True)
            ]
            out += bytes([0xA3, 0x95, 200 + k]) + struct.pack(codes, *vals)
    Path(path).write_bytes(bytes(out))
    return Path(path)


HOME = (38.6606, -9.2034)
LOCAL_POSITION = [("uint64_t", "timestamp"), ("float", "x"), ("float", "y"), ("float", "z")]
GLOBAL_POSITION = [("uint64_t", "timestamp"), ("double", "lat"), ("double", "lon")]
HOME_POSITION = [("uint64_t", "timestamp"), ("double", "lat"), ("double", "lon"), ("float", "z")]
ATTITUDE = [("uint64_t", "timestamp"), ("float[4]", "q")]


def quaternion_from_euler(roll, pitch, yaw):
    """(w, x, y, z) of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]


def px4_flight(times_s, *, north, east, altitude, yaw_ned, roll=0.1, pitch=0.2, home_z=0.5):
    """ULog topics of a flight: NED local position (origin ``home_z`` above home), its fixes,
    the home position at HOME, and the attitude; each argument a function of time (s)."""
    frame = LocalFrame(*HOME)
    local, glob, att = [], [], []
    for t in times_s:
        us = round(t * 1e6)
        local.append((us, north(t), east(t), home_z - altitude(t)))
        lat, lon = frame.enu_to_latlon(east(t), north(t))
        glob.append((us, float(lat), float(lon)))
        att.append((us, quaternion_from_euler(roll, pitch, yaw_ned(t))))
    return {
        "vehicle_local_position": (LOCAL_POSITION, local),
        "vehicle_global_position": (GLOBAL_POSITION, glob),
        "home_position": (HOME_POSITION, [(round(times_s[0] * 1e6), *HOME, home_z)]),
        "vehicle_attitude": (ATTITUDE, att),
    }


def test_ulog_altitude_position_attitude_in_enu(tmp_path):
    times = np.arange(1.0, 5.0001, 0.1)
    topics = px4_flight(
        times,
        north=lambda t: 2 * t,
        east=lambda t: -t,
        altitude=lambda t: 3 + 2 * t,
        yaw_ned=lambda t: 0.3 + 0.1 * t,
    )
    log = read_flight_log(write_ulog(tmp_path / "flight.ulg", topics))
    assert log.span_s == pytest.approx((1.0, 5.0))
    s = log.at(2.35)
    assert s.altitude_m == pytest.approx(3 + 2 * 2.35, abs=1e-5)
    assert s.position_enu_m == pytest.approx((-2.35, 4.7), abs=1e-3)
    assert (s.lat_deg, s.lon_deg) == pytest.approx(LocalFrame(*HOME).enu_to_latlon(-2.35, 4.7))
    conv = LocalFrame(*HOME).convergence_rad
    assert s.roll_rad == pytest.approx(0.1, abs=1e-5)
    assert s.pitch_rad == pytest.approx(-0.2, abs=1e-5)  # nose up is negative about FLU's y
    assert s.yaw_rad == pytest.approx(math.pi / 2 - (0.3 + 0.235) + conv, abs=1e-5)


def test_quaternion_to_euler_round_trip():
    rpy = np.array([[0.1, -0.4, 2.9], [-1.0, 0.3, -3.0], [0.0, 0.0, 0.0]])
    q = [quaternion_from_euler(*r) for r in rpy]
    assert np.stack(euler_from_quaternion(q), axis=1) == pytest.approx(rpy, abs=1e-12)


POS = ("QLLfff", "TimeUS,Lat,Lng,Alt,RelHomeAlt,RelOriginAlt")
ATT = ("QccccCC", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw")


def test_dataflash_series_and_yaw_across_north(tmp_path):
    frame = LocalFrame(*HOME)
    pos = []
    for k in range(5):  # 1 m/s east, from HOME, climbing 1 m/s
        lat, lon = frame.enu_to_latlon(float(k), 0.0)
        pos.append((k * 1_000_000, float(lat), float(lon), 50.0 + k, 10.0 + k, 0.0))
    att = [
        (0, 0, 5.0, 0, -3.0, 0, 358.0),
        (2_000_000, 0, 5.0, 0, -3.0, 0, 2.0),  # through north: 358 -> 362 degrees
        (4_000_000, 0, 5.0, 0, -3.0, 0, 6.0),
    ]
    path = write_dataflash(tmp_path / "flight.bin", {"POS": (*POS, pos), "ATT": (*ATT, att)})
    log = read_flight_log(path)
    s = log.at(1.5)
    assert s.altitude_m == pytest.approx(11.5, abs=1e-5)  # RelHomeAlt: above home
    assert s.position_enu_m == pytest.approx((1.5, 0.0), abs=0.02)  # origin: the first fix
    assert s.roll_rad == pytest.approx(math.radians(5.0))
    assert s.pitch_rad == pytest.approx(math.radians(3.0))
    yaw_ned = math.radians(361.0)  # 1.5 s of 2 from 358 to 362 degrees, unwrapped
    expected = math.pi / 2 - yaw_ned + frame.convergence_rad
    assert s.yaw_rad == pytest.approx(math.remainder(expected, 2 * math.pi), abs=1e-4)


def test_log_without_altitude_is_refused(tmp_path):
    topics = {"vehicle_attitude": (ATTITUDE, [(0, [1.0, 0.0, 0.0, 0.0])])}
    path = write_ulog(tmp_path / "att.ulg", topics)
    with pytest.raises(ConfigError) as exc:
        read_flight_log(path)
    assert str(exc.value) == f"--log = {str(path)!r}: the log holds no altitude"


def test_not_a_log_is_refused(tmp_path):
    path = tmp_path / "notes.bin"
    path.write_bytes(b"hello world")
    with pytest.raises(ConfigError, match="neither a PX4 ULog nor an ArduPilot DataFlash log"):
        read_flight_log(path)
    with pytest.raises(ConfigError, match="no such file"):
        read_flight_log(tmp_path / "missing.ulg")


def test_offset_outside_the_log_is_refused(tmp_path):
    times = np.arange(0.0, 10.0001, 0.5)
    topics = px4_flight(
        times, north=lambda t: 0.0, east=lambda t: 0.0, altitude=lambda t: t, yaw_ned=lambda t: 0
    )
    path = str(write_ulog(tmp_path / "f.ulg", topics))
    aligned = AlignedLog(read_flight_log(path), offset_s=8.0)
    aligned.check_span(0.0, 2.0)  # log 8 .. 10 s: inside
    assert aligned.at(1.0).altitude_m == pytest.approx(9.0, abs=1e-5)
    with pytest.raises(ConfigError) as exc:
        aligned.check_span(0.0, 3.0)
    assert str(exc.value) == (
        f"--log-offset = 8: the video ends at 3.000 s = log time 11.000 s, outside the log "
        f"{path!r} (0.000 .. 10.000 s)"
    )
    with pytest.raises(ConfigError, match=re.escape("--log-offset = 8: the frame at 2.500 s")):
        aligned.at(2.5)
