"""``saliency-landing scenarios``: the built-in scenarios, one line each."""

from __future__ import annotations

import argparse
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``scenarios`` command."""
    p = subparsers.add_parser(
        "scenarios",
        help="list the built-in scenarios",
        description="List the built-in scenarios, one line each: the name (for --scenario) "
        "and what it holds.",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print each built-in scenario's name and description."""
    from ..sim.scenario import builtin_scenarios

    items = builtin_scenarios()
    width = max(len(n) for n in items)
    for name, description in items.items():
        print(f"{name:<{width}}  {description}")
    return 0
