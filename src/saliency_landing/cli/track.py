"""``saliency-landing track INPUT``: perception on a video file, a folder of images or a camera."""

from __future__ import annotations

import argparse
import contextlib
import sys
from typing import Any

from .common import finite_float, make_out, nonnegative_float


def register(subparsers: Any) -> None:
    """Add the ``track`` command."""
    p = subparsers.add_parser(
        "track",
        help="run perception on a recorded video, a folder of images or a live camera",
        description="Run the mission's perception frame by frame: for the downward camera the "
        "saliency, the objects of interest and their values, the helipad detector and, with a "
        "flight log, ground positions; for the upward camera the marker's pose. Writes "
        "OUT/frames.jsonl (a line a frame), OUT/track.mp4 (annotated, H.264) and "
        "OUT/summary.json.",
    )
    p.add_argument(
        "input",
        metavar="INPUT",
        help="a video file (anything FFmpeg reads), a folder of images (sorted by name), or a "
        "camera: a device index, /dev/video*, an rtsp:// (or other stream) URL, a GStreamer "
        "pipeline",
    )
    p.add_argument("--out", default="track", help="output folder (default: %(default)s)")
    p.add_argument(
        "--camera",
        choices=("down", "up"),
        default="down",
        help="the UAV's downward camera or the deck's upward camera (default: %(default)s)",
    )
    alt = p.add_mutually_exclusive_group()
    alt.add_argument(
        "--altitude",
        type=nonnegative_float,
        default=None,
        help="camera height above the surface, m, for every frame",
    )
    alt.add_argument(
        "--log",
        default=None,
        help="the flight's PX4 ULog (.ulg) or ArduPilot DataFlash (.bin): altitude above home, "
        "position and attitude at each frame",
    )
    p.add_argument(
        "--log-offset",
        type=finite_float,
        default=0.0,
        help="log time = video time + S, seconds (default: %(default)s)",
    )
    p.add_argument(
        "--fps",
        type=finite_float,
        default=None,
        help="frame rate of a folder of images (default 30)",
    )
    p.add_argument("--calibration", default=None, help="the camera's OpenCV calibration file")
    p.add_argument("--params", default=None, help="TOML file overriding the default parameters")
    p.add_argument(
        "--template",
        default=None,
        help="a top-down image of the helipad (its square filling the image); its side is "
        "helipad.size_m",
    )
    mem = p.add_mutually_exclusive_group()
    mem.add_argument(
        "--learn",
        action="store_true",
        help="learn the helipad's appearance from a takeoff recording: writes OUT/appearance.npz",
    )
    mem.add_argument("--appearance", default=None, help="a learned appearance.npz to use")
    p.add_argument("--record", default=None, help="also write an MCAP recording (FILE.mcap)")
    p.add_argument("--quiet", action="store_true", help="no progress bar, print nothing")
    p.set_defaults(func=run)


def _camera_for(args: argparse.Namespace):
    """``(width, height) -> camera``: the calibration's (checked) or the paper's camera."""
    from ..calibration import load_calibration
    from ..track import calibrated_camera, default_camera

    if args.calibration is None:
        return lambda w, h: default_camera(args.camera, w, h)
    camera = load_calibration(args.calibration)
    return lambda w, h: calibrated_camera(args.camera, camera, args.calibration, w, h)


def _options(args: argparse.Namespace, input_name: str):
    """The :class:`~saliency_landing.track.TrackOptions` of the command line."""
    from ..config import load_params
    from ..errors import ConfigError
    from ..interfaces.flightlog import AlignedLog, read_flight_log
    from ..perception.helipad import HelipadTemplate
    from ..perception.saliency import SaliencyModel
    from ..track import TrackOptions, load_appearance

    params = load_params(args.params)
    if args.altitude is not None and args.altitude <= 0:
        raise ConfigError(f"--altitude = {args.altitude:g}: must be > 0 m")
    if args.log is None and args.log_offset != 0:
        raise ConfigError(f"--log-offset = {args.log_offset:g}: needs --log FILE")
    log = None
    if args.log is not None:
        log = AlignedLog(read_flight_log(args.log), args.log_offset)
    template = None
    if args.template is not None:
        template = HelipadTemplate.load(args.template, params.helipad.size_m)
    memory = None
    if args.appearance is not None:
        memory = load_appearance(args.appearance, SaliencyModel(params.saliency).map_names)
    return TrackOptions(
        camera=args.camera,
        altitude_m=args.altitude,
        log=log,
        params=params,
        template=template,
        appearance=memory,
        learn=args.learn,
        progress=not args.quiet and sys.stderr.isatty(),
        input_name=input_name,
    )


def run(args: argparse.Namespace) -> int:
    """Check the inputs, run the pipeline, print a line of what it found."""
    import dataclasses

    from ..interfaces.video import open_source
    from ..track import run_track

    options = _options(args, args.input)
    source = open_source(args.input, _camera_for(args), fps=args.fps)
    out_dir = make_out(args.out)
    with contextlib.ExitStack() as stack:
        stack.enter_context(source)
        if args.record is not None:
            from ..interfaces.recording import McapRecorder

            frame = options.log.log.frame if options.log is not None else None
            origin = (frame.home_lat_deg, frame.home_lon_deg) if frame else (0.0, 0.0)
            recorder = stack.enter_context(McapRecorder(args.record, origin_latlon=origin))
            options = dataclasses.replace(options, recorder=recorder)
        s = run_track(source, out_dir, options)
    if not args.quiet:
        found = (
            f"helipad in {s['helipad_frames']}/{s['frames']} frames, objects in "
            f"{s['object_frames']}"
            if args.camera == "down"
            else f"marker in {s['marker_frames']}/{s['frames']} frames"
        )
        print(f"{s['input']}: {s['frames']} frames ({s['frames_per_s']} frames/s); {found}")
        print(f"  wrote {', '.join(s['outputs'])} to {out_dir}/")
    return 0
