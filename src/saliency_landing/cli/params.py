"""``saliency-landing params``: every parameter as TOML, the defaults or the paper's."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import UsageError


def register(subparsers: Any) -> None:
    """Add the ``params`` command."""
    p = subparsers.add_parser(
        "params",
        help="print the parameters as TOML (the defaults, or the paper's settings)",
        description="Print every parameter as TOML: the defaults, or with --paper the "
        "paper's settings (config.Params.paper()). The output is a file for --params; "
        "--out FILE writes it there instead of printing it.",
    )
    p.add_argument("--paper", action="store_true", help="the paper's settings")
    p.add_argument("--out", default=None, metavar="FILE", help="write the TOML to FILE")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print (or write) the parameters."""
    from ..config import Params, dump_params_toml

    if args.paper:
        head, params = "the paper's settings", Params.paper()
    else:
        head, params = "the defaults", Params()
    text = f"# saliency-landing parameters: {head}\n" + dump_params_toml(params)
    if args.out is None:
        print(text, end="")
        return 0
    path = Path(args.out)
    try:
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise UsageError(f"--out {str(path)!r}: cannot write ({exc.strerror})") from None
    print(f"wrote {path}")
    return 0
