"""``saliency-landing helipad`` and ``marker``: print the deck's helipad and the UAV's marker."""

from __future__ import annotations

import argparse
from typing import Any

from .common import integer

PAGE_HELP = (
    "The page is the smallest ISO A page from A4 to A0 (portrait or landscape) that holds "
    "the pattern, the ruler and the caption inside an 8 mm margin; a larger one is a custom "
    "page of exactly that size. Print at 100 % / actual size (no 'fit to page') and check "
    "the 10 cm ruler."
)


def _output_options(p: argparse.ArgumentParser, default_size_m: float) -> None:
    """The options both commands share: ``--size-m``, ``--out``, ``--dpi``."""
    p.add_argument(
        "--size-m",
        type=float,
        default=default_size_m,
        metavar="M",
        help="printed side of the black square, metres (default: %(default)s)",
    )
    p.add_argument("--out", required=True, metavar="FILE", help="the file to write: .pdf or .png")
    p.add_argument(
        "--dpi",
        type=integer,
        default=300,
        metavar="N",
        help="dots per inch of a PNG and of the pattern's raster in a PDF (default: "
        "%(default)s); a 1 m helipad at 300 dpi is a PNG 12000 pixels across",
    )


def register(subparsers: Any) -> None:
    """Add the ``helipad`` and ``marker`` commands."""
    from ..config import MarkerParams

    defaults = MarkerParams()
    p = subparsers.add_parser(
        "helipad",
        help="print the helipad at scale (PDF or PNG) with a 10 cm ruler",
        description="Write the default helipad (black square, white ring, white H) at its "
        "true size to a PDF or PNG, with a 10 cm ruler and a caption. " + PAGE_HELP,
    )
    _output_options(p, 1.0)
    p.set_defaults(func=run_helipad)
    p = subparsers.add_parser(
        "marker",
        help="print the UAV's ArUco marker at scale (PDF or PNG) with a 10 cm ruler",
        description="Write the ArUco marker that goes under the UAV at its true size to a "
        "PDF or PNG, with a white quiet zone one module wide (corner marks to cut along), "
        "its id, dictionary and size written below it, and a 10 cm ruler. " + PAGE_HELP,
    )
    p.add_argument(
        "--id",
        dest="marker_id",
        type=integer,
        required=True,
        metavar="N",
        help="the marker's id in the dictionary",
    )
    p.add_argument(
        "--dictionary",
        default=defaults.dictionary,
        metavar="DICT",
        help="a cv2.aruco predefined dictionary (default: the configured %(default)s)",
    )
    _output_options(p, defaults.size_m)
    p.set_defaults(func=run_marker)


def run_helipad(args: argparse.Namespace) -> int:
    """Write the helipad sheet and print its path and page."""
    from ..printouts import check_output, helipad_sheet, save_sheet

    fmt = check_output(args.out).suffix.lower()[1:]
    sheet = helipad_sheet(args.size_m, dpi=args.dpi, fmt=fmt)
    print(f"{save_sheet(sheet, args.out)}: {sheet.page.describe()}; print at 100 % / actual size")
    return 0


def run_marker(args: argparse.Namespace) -> int:
    """Write the marker sheet and print its path and page."""
    from ..printouts import check_output, marker_sheet, save_sheet

    check_output(args.out)
    sheet = marker_sheet(args.marker_id, args.size_m, dictionary=args.dictionary, dpi=args.dpi)
    print(f"{save_sheet(sheet, args.out)}: {sheet.page.describe()}; print at 100 % / actual size")
    return 0
