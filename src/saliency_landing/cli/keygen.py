"""``saliency-landing keygen --out KEY``: a 32-byte MAVLink 2 signing key, mode 0600."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``keygen`` command."""
    p = subparsers.add_parser(
        "keygen",
        help="write a new MAVLink 2 signing key (32 random bytes, mode 0600)",
        description="Write 32 random bytes to KEY, readable by its owner only. Copy the same "
        "file to the UAV's companion computer, the deck station and the autopilots' signing "
        "setup: every link of a mission is signed with it.",
    )
    p.add_argument("--out", required=True, metavar="KEY", help="the key file to write")
    p.add_argument("--force", action="store_true", help="overwrite an existing key file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the key; an existing file is kept unless ``--force``."""
    from ..errors import ConfigError
    from ..interfaces.mavlink import write_key

    out = Path(args.out)
    if out.is_dir():
        raise ConfigError(f"--out = {args.out!r}: is a folder, not a key file")
    if out.exists() and not args.force:
        raise ConfigError(f"--out = {args.out!r}: the file exists (use --force to replace it)")
    try:
        path = write_key(out, overwrite=args.force)
    except OSError as exc:
        raise ConfigError(f"--out = {args.out!r}: cannot write ({exc.strerror})") from None
    print(f"wrote a 32-byte signing key to {path} (mode 0600)")
    return 0
