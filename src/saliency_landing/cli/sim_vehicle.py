"""``saliency-landing sim-vehicle``: the simulator served as a PX4 or ArduPilot vehicle.

The simulated UAV's autopilot listens on the UAV link (``--listen udp:HOST:PORT``) and the
ASV's autopilot on the station link (``PORT + 1``), so that ``saliency-landing uav`` and
``saliency-landing station`` run against the simulator without hardware.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from typing import Any

from .common import UsageError, nonnegative_float, nonnegative_int

_LISTEN = re.compile(r"^udp:([A-Za-z0-9.-]+):(\d+)$")


def register(subparsers: Any) -> None:
    """Add the ``sim-vehicle`` command."""
    p = subparsers.add_parser(
        "sim-vehicle",
        help="serve the simulator as a PX4 or ArduPilot vehicle over MAVLink 2",
        description="Serve a scenario's UAV autopilot on the UAV link (--listen udp:HOST:PORT) "
        "and its ASV's autopilot on the station link (PORT+1) over signed MAVLink 2, as the "
        "named autopilot would: heartbeat and custom modes, command acks, the requested "
        "streams, the OFFBOARD/GUIDED handshake, SET_POSITION_TARGET_LOCAL_NED setpoints and "
        "LANDING_TARGET intake. The simulator runs in real time until touchdown, the "
        "scenario's end, --duration or Ctrl-C. Cameras are not served.",
    )
    p.add_argument("--scenario", default="paper-moving-asv", help="a built-in scenario or TOML")
    p.add_argument("--seed", type=nonnegative_int, default=1, help="random seed (default 1)")
    p.add_argument("--autopilot", choices=("px4", "ardupilot"), default="px4")
    p.add_argument(
        "--listen",
        default="udp:127.0.0.1:14550",
        metavar="udp:HOST:PORT",
        help="the UAV link's address; the station link listens on PORT+1 (default %(default)s)",
    )
    sec = p.add_mutually_exclusive_group(required=True)
    sec.add_argument("--signing-key", metavar="FILE", help="the 32-byte key (keygen)")
    sec.add_argument("--insecure", action="store_true", help="accept unsigned messages")
    p.add_argument(
        "--duration", type=nonnegative_float, default=None, help="stop after this many seconds"
    )
    p.set_defaults(func=run)


def parse_listen(text: str) -> tuple[str, int]:
    """``(host, port)`` of ``udp:HOST:PORT``; a UsageError naming the option otherwise."""
    m = _LISTEN.match(text)
    if m is None or not 1 <= int(m.group(2)) <= 65534:
        raise UsageError(f"--listen = {text!r}: expected udp:HOST:PORT with PORT in [1, 65534]")
    return m.group(1), int(m.group(2))


def run(args: argparse.Namespace) -> int:
    """Check the options, serve the vehicle, print what it handled."""
    from ..mavsim.realtime import serve
    from ..sim.scenario import load_scenario
    from .uav import link_security

    host, port = parse_listen(args.listen)
    scenario = load_scenario(args.scenario)
    key = link_security(args)
    print(
        f"sim-vehicle: {scenario.name} (seed {args.seed}) as {args.autopilot}: UAV link "
        f"udp:{host}:{port}, station link udp:{host}:{port + 1}",
        file=sys.stderr,
    )
    counters = serve(
        scenario,
        seed=args.seed,
        autopilot=args.autopilot,
        host=host,
        port=port,
        key=key,
        duration_s=args.duration,
    )
    print(json.dumps(counters, indent=2, default=str))
    return 0
