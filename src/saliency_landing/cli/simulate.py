"""``saliency-landing simulate``: fly one mission in the built-in simulator."""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..search.patterns import STRATEGIES
from .common import UsageError, integer, make_out, nonnegative_int


def register(subparsers: Any) -> None:
    """Add the ``simulate`` command."""
    p = subparsers.add_parser(
        "simulate",
        help="fly one mission in the built-in simulator and write a summary, events and figures",
        description="Fly one mission: take off and learn the helipad, fly the task, come back, "
        "search, inspect, decide and land with the station's help. Writes OUT/summary.json, "
        "OUT/events.jsonl and OUT/figures/*.png.",
    )
    p.add_argument(
        "--scenario",
        default="paper-moving-asv",
        help="a built-in scenario name (see 'saliency-landing scenarios') or a TOML file "
        "(default: %(default)s)",
    )
    p.add_argument(
        "--seed", type=nonnegative_int, default=1, help="random seed (default: %(default)s)"
    )
    p.add_argument(
        "--out", default="out", help="output folder, created if needed (default: %(default)s)"
    )
    p.add_argument("--params", default=None, help="TOML file overriding the default parameters")
    p.add_argument(
        "--search",
        choices=STRATEGIES,
        default=None,
        help="global search strategy (default: params search.strategy, the paper's utility grid)",
    )
    p.add_argument(
        "--record",
        metavar="FILE.mcap",
        default=None,
        help="also write the mission to an MCAP file for Foxglove: both cameras, poses and "
        "transforms in ENU with the geodetic origin, saliency, detections, search maps, logs",
    )
    p.add_argument(
        "--calibration",
        metavar="FILE",
        default=None,
        help="the UAV's downward camera from an OpenCV/ROS calibration file (pinhole model)",
    )
    p.add_argument(
        "--deck-calibration",
        metavar="FILE",
        default=None,
        help="the deck's upward camera from an OpenCV/ROS calibration file (fisheye model)",
    )
    p.add_argument(
        "--mavlink",
        action="store_true",
        help="fly over MAVLink 2: every state, command and station message crosses signed UDP "
        "links on 127.0.0.1 (UAV link on --mavlink-port-base, station link on the next port), "
        "in lock-step with the simulator; summary.json gains a 'mavlink' block",
    )
    p.add_argument(
        "--mavlink-port-base",
        type=integer,
        default=14550,
        metavar="P",
        help="the UAV link's UDP port; the station link uses P+1 (default: %(default)s)",
    )
    p.add_argument(
        "--autopilot",
        choices=("px4", "ardupilot"),
        default="px4",
        help="the autopilot the simulator serves with --mavlink (default: %(default)s)",
    )
    p.add_argument("--no-figures", action="store_true", help="skip the figures (faster)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Fly the mission, write its files, print what happened."""
    from ..config import load_params
    from ..runner import run_mission
    from ..sim.scenario import load_scenario

    if args.mavlink:
        check_mavlink_options(args)
    scenario = load_scenario(args.scenario)
    params = load_params(args.params)
    cameras = mission_cameras(args.calibration, args.deck_calibration)
    from ..campaign import check_inputs

    check_inputs(scenario, params, camera=cameras[0] if cameras else None)
    out_dir = make_out(args.out)
    show_progress = sys.stderr.isatty() and not args.quiet
    common = dict(seed=args.seed, params=params, search=args.search, cameras=cameras)
    if args.mavlink:
        import secrets

        from ..mavsim import run_mission_mavlink

        result = run_mission_mavlink(
            scenario,
            **common,
            progress=show_progress,
            autopilot=args.autopilot,
            port_base=args.mavlink_port_base,
            key=secrets.token_bytes(32),  # a fresh key signs both links of this run
        )
        write_and_print(result, out_dir, args)
        return 0
    fly = functools.partial(run_mission, scenario, **common, progress=show_progress)
    if args.record is None:
        result = fly()
    else:
        from ..interfaces.recording import McapRecorder

        origin = (scenario.home.lat, scenario.home.lon)
        with McapRecorder(args.record, origin_latlon=origin) as recorder:
            result = fly(recorder=recorder)
    write_and_print(result, out_dir, args)
    return 0


def check_mavlink_options(args: argparse.Namespace) -> None:
    """A :class:`UsageError` for options ``--mavlink`` cannot take."""
    if args.record is not None:
        raise UsageError(f"--record = {args.record!r}: not available with --mavlink")
    port = args.mavlink_port_base
    if not 1024 <= port <= 65534:
        raise UsageError(f"--mavlink-port-base = {port}: must be in [1024, 65534]")


def mission_cameras(down_file: str | None, up_file: str | None) -> tuple | None:
    """``(downward, upward)`` cameras from calibration files (None: the built-in one), or
    None when neither file is given; ``ConfigError`` naming the option and file otherwise."""
    if down_file is None and up_file is None:
        return None
    from ..calibration import load_calibration
    from ..camera import FisheyeCamera, PinholeCamera, downward_camera, upward_camera

    down = downward_camera() if down_file is None else load_calibration(down_file)
    up = upward_camera() if up_file is None else load_calibration(up_file)
    if not isinstance(down, PinholeCamera):
        raise ConfigError(
            f"calibration = {down_file!r}: is a fisheye model; the downward camera must be "
            "a pinhole model (the simulator renders the nadir camera through a pinhole)"
        )
    if not isinstance(up, FisheyeCamera):
        raise ConfigError(
            f"deck-calibration = {up_file!r}: is a pinhole model; the deck's upward camera "
            "must be a fisheye model (equidistant)"
        )
    return down, up


def write_and_print(result: Any, out_dir: Path, args: argparse.Namespace) -> None:
    """Write a mission's summary, events and (unless ``--no-figures``) figures to ``out_dir``
    and, unless ``--quiet``, print its outcome in three lines."""
    from ..report import write_mission_outputs

    written = write_mission_outputs(result, out_dir, figures=not args.no_figures)
    s = result.summary
    if args.quiet:
        return
    err = "n/a" if s["landing_error_m"] is None else f"{s['landing_error_m']:.3f} m"
    found = "never" if s["time_to_find_s"] is None else f"{s['time_to_find_s']:.0f} s"
    det = s["detector"]
    rate = f"{det['hits']}/{det['frames']}" if det["frames"] else "not run on the helipad"
    print(
        f"{s['scenario']} (seed {s['seed']}, search {s['search']}): {s['outcome']}"
        + (f" on {s['landed_on']}" if s["landed_on"] else "")
        + (f" ({s['abort_reason']})" if s.get("abort_reason") else "")
    )
    print(
        f"  landing error {err}; helipad found at {found} after {s['sites_visited']} vantage "
        f"points and {s['inspections']} inspections; detector hits {rate}"
    )
    print(
        f"  {s['mission_time_s']:.0f} s of mission in {s['wall_time_s']:.1f} s wall "
        f"({s['mission_time_s'] / max(s['wall_time_s'], 1e-9):.0f}x real time)"
    )
    print(f"  wrote {len(written)} files to {out_dir}/ (summary.json, events.jsonl, figures/)")
    if getattr(args, "record", None):
        print(f"  recorded the mission to {args.record} (MCAP with Foxglove schemas)")
    if "mavlink" in s:
        mav = s["mavlink"]
        rej = ", ".join(f"{k} {v}" for k, v in mav["rejected"].items())
        print(
            f"  over MAVLink ({mav['autopilot']}, UDP ports {mav['ports']['uav']} and "
            f"{mav['ports']['station']}): rejected {rej}"
        )
