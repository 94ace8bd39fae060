"""The command line: ``saliency-landing COMMAND``, one module a command.

``simulate``, ``replay``, ``scenarios``, ``preview``, ``params``, ``campaign``, ``compare``,
``tune``, ``summarize``, ``helipad`` and ``marker`` (printouts at scale), ``track``
(perception on recorded or live imagery), and the field commands: ``uav`` (the mission on a
PX4 or ArduPilot vehicle's companion computer), ``station`` (the deck camera's tracker on the
ASV), ``sim-vehicle`` (the simulator served as a PX4 or ArduPilot vehicle for them) and
``keygen`` (their MAVLink 2 signing key). Bad input (a malformed scenario or
parameter file, an unknown scenario, a bad option) prints one line naming the value, with no
traceback, and exits with code 2; Ctrl-C exits with 130.
"""

from __future__ import annotations

import sys

from ..errors import SaliencyLandingError
from . import (
    campaign,
    keygen,
    params,
    preview,
    printouts,
    replay,
    scenarios,
    sim_vehicle,
    simulate,
    station,
    summarize,
    track,
    uav,
)
from .common import Parser, exit_code

#: The command modules, in the order ``--help`` lists them; each has ``register(subparsers)``.
COMMANDS = (
    simulate,
    replay,
    scenarios,
    preview,
    params,
    campaign,
    summarize,
    printouts,
    track,
    uav,
    station,
    sim_vehicle,
    keygen,
)


def build_parser() -> Parser:
    """The ``saliency-landing`` parser with every command; each sets ``func(args) -> code``."""
    parser = Parser(
        prog="saliency-landing",
        description="Return a UAV to the helipad on its ASV and land it there: simulate one "
        "mission, run Monte Carlo campaigns, compare search strategies, tune the paper's "
        "parameters, tabulate the results.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one command; return its exit code (2 for bad input, 130 on Ctrl-C)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a bad argument (2, already printed)
        return int(exc.code or 0)
    try:
        return int(args.func(args) or 0)
    except SaliencyLandingError as exc:
        print(f"saliency-landing: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        print("saliency-landing: interrupted", file=sys.stderr)
        return exit_code(exc)


__all__ = ["build_parser", "main"]
