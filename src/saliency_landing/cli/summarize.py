"""``saliency-landing summarize``: one table row a campaign folder, from its JSON files."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..campaign.compare import folder_of, number, percent
from ..errors import ConfigError

#: Column headers of the table.
COLUMNS = (
    "campaign",
    "scenario",
    "seed",
    "search",
    "missions",
    "success",
    "decoy / water landings",
    "time to find median (s)",
    "time to find p95 (s)",
    "landing error median (m)",
    "detector rate",
)


def register(subparsers: Any) -> None:
    """Add the ``summarize`` command."""
    p = subparsers.add_parser(
        "summarize",
        help="tabulate campaign folders (one row each), for results tables",
        description="Print one row a campaign folder, read from its campaign.json and "
        "run.json: the folder, scenario, seed, search, missions, success rate, decoy and "
        "water landings, median and p95 time to find, median landing error, detector rate. "
        "A compare folder "
        "gives a row for each strategy's campaign.",
    )
    p.add_argument("folders", nargs="+", metavar="DIR", help="campaign or compare folders")
    p.add_argument("--markdown", action="store_true", help="a Markdown table")
    p.set_defaults(func=run)


def _read_json(folder: Path, name: str) -> Any:
    """``folder/name`` parsed; :class:`ConfigError` naming the folder if it cannot be."""
    try:
        return json.loads((folder / name).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"folder = {str(folder)!r}: no {name} there") from None
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError(f"folder = {str(folder)!r}: cannot read {name} ({exc})") from None


def campaign_folders(folder: Path) -> list[Path]:
    """``folder`` if it holds a campaign, else the strategies' campaigns of a compare folder."""
    if not folder.is_dir():
        raise ConfigError(f"folder = {str(folder)!r}: not a folder")
    if (folder / "campaign.json").is_file() or not (folder / "compare.json").is_file():
        return [folder]
    stored = _read_json(folder, "compare.json")
    try:
        return [folder / folder_of(str(row["strategy"])) for row in stored["strategies"]]
    except (KeyError, TypeError):
        raise ConfigError(f"folder = {str(folder)!r}: compare.json lists no strategies") from None


def summary_row(folder: Path) -> tuple[str, ...]:
    """The table cells of the campaign in ``folder`` (see :data:`COLUMNS`)."""
    s, manifest = _read_json(folder, "campaign.json"), _read_json(folder, "run.json")
    try:
        return (
            str(folder),
            str(manifest["scenario"]),
            str(manifest["seed"]),
            str(manifest["search"]),
            str(s["missions"]),
            percent(s["success_rate"]),
            f"{s['decoy_landings']} / {s['water_landings']}",
            number(s["time_to_find_s"]["median"]),
            number(s["time_to_find_s"]["p95"]),
            number(s["landing_error_m"]["median"], 2),
            percent(s["detector_rate"]),
        )
    except (KeyError, TypeError) as exc:
        raise ConfigError(
            f"folder = {str(folder)!r}: run.json or campaign.json lacks {exc} "
            "(not a campaign folder)"
        ) from None


def format_table(rows: Sequence[Sequence[str]], *, markdown: bool = False) -> str:
    """The rows under :data:`COLUMNS`: aligned plain text, or a Markdown table."""
    if markdown:
        lines = ["| " + " | ".join(COLUMNS) + " |", "|---|---|---:|---|" + "---:|" * 7]
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        return "\n".join(lines) + "\n"
    table = [COLUMNS, *rows]
    widths = [max(len(r[k]) for r in table) for k in range(len(COLUMNS))]
    return "".join(
        "  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() + "\n"
        for row in table
    )


def run(args: argparse.Namespace) -> int:
    """Print the table of the folders."""
    folders = [f for given in args.folders for f in campaign_folders(Path(given))]
    rows = [summary_row(f) for f in folders]
    print(format_table(rows, markdown=args.markdown), end="")
    return 0
