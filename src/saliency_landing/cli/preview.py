"""``saliency-landing preview``: PNG frames of a scenario from the down and up cameras."""

from __future__ import annotations

import argparse
from typing import Any

from .common import make_out, nonnegative_float, nonnegative_int


def register(subparsers: Any) -> None:
    """Add the ``preview`` command."""
    p = subparsers.add_parser(
        "preview",
        help="write preview frames of a scenario from the down and up cameras",
        description="Render a scenario without flying it and write PNG files to OUT: the "
        "downward camera above the helipad at 30, 15 and 4 m and 30 m above each decoy, and "
        "the deck's upward camera with the UAV 3, 2 and 1 m above it. Prints the paths.",
    )
    p.add_argument(
        "--scenario",
        default="quick",
        metavar="NAME|FILE",
        help="a built-in scenario name (see 'saliency-landing scenarios') or a TOML file "
        "(default: %(default)s)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="folder for the PNG files")
    p.add_argument(
        "--seed",
        type=nonnegative_int,
        default=0,
        metavar="N",
        help="seed of the world's randomness (default: %(default)s)",
    )
    p.add_argument(
        "--time",
        type=nonnegative_float,
        default=0.0,
        metavar="S",
        help="mission time in seconds: where the ASV and the decoys are (default: %(default)s)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the frames and print one path a line."""
    from ..sim.render import save_preview
    from ..sim.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    out = make_out(args.out)
    for path in save_preview(scenario, out, seed=args.seed, time_s=args.time):
        print(path)
    return 0
