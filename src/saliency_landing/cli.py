"""The command line: ``saliency-landing simulate | scenarios | campaign | compare | tune``."""

from __future__ import annotations

import argparse
import sys

from .errors import SaliencyLandingError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="saliency-landing",
        description="Return a UAV to the helipad on its ASV and land it there (simulated).",
    )
    parser.add_subparsers(dest="command", required=True)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except SaliencyLandingError as exc:
        print(f"saliency-landing: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
