"""``saliency-landing station``: the deck camera's marker tracker on the ASV, over MAVLink.

It sends the relative pose to the UAV's companion, ``LANDING_TARGET`` to the UAV's autopilot
in the form that autopilot reads, the ASV's position reports and, with ``--plan`` and
``--current``, the ASV's plan and the current forecast; the connection string, ids, rates
and files are checked before anything is sent. Runs until ``--duration`` or
Ctrl-C, then writes ``OUT/summary.json`` with the link's counters.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

from .common import UsageError, integer, make_out, nonnegative_float
from .uav import (
    add_link_options,
    check_range,
    link_config,
    link_security,
    open_camera,
    write_outputs,
)


def register(subparsers: Any) -> None:
    """Add the ``station`` command."""
    p = subparsers.add_parser(
        "station",
        help="run the deck station: track the UAV's marker, assist its landing over MAVLink",
        description="Track the ArUco marker under the UAV with the deck's upward camera while "
        "the UAV asks for assistance; send the relative pose to its companion computer, "
        "LANDING_TARGET to its autopilot (PX4: MAV_FRAME_LOCAL_NED, ArduPilot: "
        "MAV_FRAME_BODY_FRD) and the ASV's position from its own autopilot.",
    )
    add_link_options(
        p, sysid_default=2, sysid_help="the station's system id, the ASV's (default 2)"
    )
    p.add_argument("--uav-sysid", type=integer, required=True, help="the UAV's system id")
    p.add_argument(
        "--asv-component",
        type=integer,
        default=1,
        help="the ASV autopilot's component id on --sysid (default 1)",
    )
    p.add_argument(
        "--marker-size",
        type=nonnegative_float,
        default=0.3,
        help="the side of the UAV's marker, m (default 0.3)",
    )
    p.add_argument("--marker-id", type=integer, default=0, help="the UAV's marker id (0)")
    p.add_argument("--marker-dictionary", default="DICT_4X4_50", help="ArUco dictionary")
    p.add_argument(
        "--rate", type=nonnegative_float, default=30.0, help="station ticks per second (default 30)"
    )
    p.add_argument(
        "--duration",
        type=nonnegative_float,
        default=None,
        help="stop after this many seconds (default: run until Ctrl-C)",
    )
    p.add_argument(
        "--plan",
        metavar="FILE.toml",
        default=None,
        help="share the ASV's plan with the UAV (sent at the start and every 10 s): a TOML "
        "file with waypoints = [[lat, lon], ...] (degrees), speed_mps (planned speed over "
        "ground), start_time_s (when the ASV leaves the first waypoint, seconds after this "
        "station starts, on its own clock; the UAV reads it on its mission clock through its "
        "autopilot's boot clock; default 0) and loop = true | false; or adrift = true (no "
        "waypoints, no speed: it drifts from start_time_s on)",
    )
    p.add_argument(
        "--current",
        metavar="EAST,NORTH[,SIGMA]",
        default=None,
        help="share the current forecast with the UAV (sent with the plan): the surface "
        "current east and north, m/s (where the water flows to), and its 1-sigma error per "
        "axis, m/s (omitted: not stated)",
    )
    p.set_defaults(func=run, out="station")


PLAN_KEYS = ("waypoints", "speed_mps", "start_time_s", "loop", "adrift")


def _number(name: str, value: Any, *, low: float | None = None) -> float:
    """``value`` as a finite float (>= ``low``); a UsageError naming ``name`` otherwise."""
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    if not ok or (low is not None and value < low):
        bound = "" if low is None else f" >= {low:g}"
        raise UsageError(f"{name} = {value!r}: must be a finite number{bound}")
    return float(value)


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise UsageError(f"{name} = {value!r}: must be true or false")
    return value


def _waypoint(name: str, value: Any) -> tuple[float, float]:
    """One ``[lat, lon]`` pair in degrees, on the globe."""
    if not (isinstance(value, list) and len(value) == 2):
        raise UsageError(f"{name} = {value!r}: must be [lat, lon] in degrees")
    lat, lon = (_number(name, v) for v in value)
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise UsageError(f"{name} = {value!r}: lat must be in [-90, 90], lon in [-180, 180] deg")
    return lat, lon


def plan_from_dict(data: dict[str, Any], *, name: str = "--plan"):
    """The :class:`~..interfaces.ports.AsvPlan` of a ``--plan`` table, ``start_time_s`` as
    given (seconds after the station starts); a UsageError naming ``name`` and the key."""
    from ..interfaces.mavlink.station_link import PLAN_MAX_CHUNKS, PLAN_WAYPOINTS_PER_CHUNK
    from ..interfaces.ports import AsvPlan

    for key in data:
        if key not in PLAN_KEYS:
            raise UsageError(f"{name}: {key} = {data[key]!r}: unknown key (one of {PLAN_KEYS})")
    adrift = _flag(f"{name}: adrift", data.get("adrift", False))
    loop = _flag(f"{name}: loop", data.get("loop", False))
    start_s = _number(f"{name}: start_time_s", data.get("start_time_s", 0.0))
    if adrift:
        for key in ("waypoints", "speed_mps", "loop"):
            if key in data:
                raise UsageError(f"{name}: {key} = {data[key]!r}: not with adrift = true")
        return AsvPlan(sent_time_s=0.0, adrift=True, start_time_s=start_s)
    for key in ("waypoints", "speed_mps"):
        if key not in data:
            raise UsageError(f"{name}: {key}: missing (a route needs it, or adrift = true)")
    points = data["waypoints"]
    most = PLAN_MAX_CHUNKS * PLAN_WAYPOINTS_PER_CHUNK
    if not (isinstance(points, list) and 1 <= len(points) <= most):
        raise UsageError(f"{name}: waypoints = {points!r}: must be 1 to {most} [lat, lon] pairs")
    route = tuple(_waypoint(f"{name}: waypoints[{i}]", p) for i, p in enumerate(points))
    speed = _number(f"{name}: speed_mps", data["speed_mps"], low=0.0)
    return AsvPlan(
        sent_time_s=0.0,
        waypoints_latlon_deg=route,
        speed_mps=speed,
        start_time_s=start_s,
        loop=loop,
    )


def read_plan(path: str):
    """The plan of the TOML file ``path`` (:func:`plan_from_dict`)."""
    try:
        data = tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise UsageError(f"--plan = {path!r}: cannot read ({exc.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise UsageError(f"--plan = {path!r}: not TOML ({exc})") from None
    return plan_from_dict(data, name=f"--plan {path}")


def parse_current(text: str):
    """The :class:`~..interfaces.ports.CurrentForecast` of ``EAST,NORTH[,SIGMA]`` (m/s)."""
    from ..interfaces.ports import CurrentForecast

    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise UsageError(f"--current = {text!r}: must be EAST,NORTH[,SIGMA], finite numbers (m/s)")
    if len(values) == 3 and values[2] < 0:
        raise UsageError(f"--current = {text!r}: SIGMA = {values[2]:g}: must be >= 0 m/s")
    sigma = values[2] if len(values) == 3 else None
    return CurrentForecast(sent_time_s=0.0, current_enu_mps=(values[0], values[1]), sigma_mps=sigma)


def _configs(args: argparse.Namespace):
    from ..errors import ConfigError
    from ..interfaces.mavlink.station_link import StationIds

    link = link_config(args)
    check_range("--uav-sysid", args.uav_sysid, 1, 255)
    check_range("--asv-component", args.asv_component, 1, 255)
    try:
        ids = StationIds(
            uav_system_id=args.uav_sysid,
            asv_system_id=args.sysid,
            asv_component_id=args.asv_component,
        )
    except ConfigError as exc:
        raise UsageError(str(exc)) from None
    if args.uav_sysid == args.sysid:
        raise UsageError(f"--uav-sysid = {args.uav_sysid}: must differ from --sysid")
    if args.asv_component == link.component_id:
        raise UsageError(f"--asv-component = {args.asv_component}: is the station's own id")
    check_range("--rate", args.rate, 0, 200, low_open=True)
    if not args.marker_size > 0:
        raise UsageError(f"--marker-size = {args.marker_size:g}: must be > 0 m")
    plan = None if args.plan is None else read_plan(args.plan)
    forecast = None if args.current is None else parse_current(args.current)
    return link, ids, plan, forecast


def run(args: argparse.Namespace) -> int:
    """Check everything, connect, track until the end; print what was sent."""
    from ..deck import Deck
    from ..interfaces.mavlink import open_link
    from ..interfaces.mavlink.station_link import StationLink
    from ..interfaces.video import LatestFrame
    from ..mission.station import HelipadStation

    link_cfg, ids, plan, forecast = _configs(args)
    key = link_security(args)
    source, camera = open_camera(args, "up")
    out_dir = make_out(args.out)
    feed = LatestFrame(source)
    link = open_link(link_cfg, key=key)
    station_link = StationLink(link, ids)
    if plan is not None:  # its start, from seconds after now to the station's clock
        plan = dataclasses.replace(plan, start_time_s=station_link.clock() + plan.start_time_s)
    station = HelipadStation(
        camera,
        marker_size_m=args.marker_size,
        marker_id=args.marker_id,
        dictionary=args.marker_dictionary,
        plan=plan,
        forecast=forecast,
    )
    deck = Deck(station_link, station, feed, rate_hz=args.rate)
    end_s = math.inf if args.duration is None else deck.clock() + args.duration
    try:
        feed.start()
        deck.run(until=lambda: deck.clock() >= end_s)
    except KeyboardInterrupt:
        write_outputs(out_dir, deck.summary(), [])
        raise
    finally:
        feed.stop()
        source.close()
        link.close()
    summary = deck.summary()
    write_outputs(out_dir, summary, [])
    sent = summary["mavlink"]["station_sent"]
    print(
        f"station: {summary['station_frames']} frames, {sent['pose']} poses, "
        f"{sent['landing_target']} LANDING_TARGET, {sent['position']} positions, "
        f"{sent['plan']} plans, {sent['current']} current forecasts sent"
    )
    print(f"  wrote summary.json to {out_dir}/")
    return 0
