"""Printable sheets at scale: the helipad for the ASV's deck and the ArUco marker under the UAV.

The helipad is the pattern the moment detector looks for (Sec. V-C; 1 m across by default, as
in Sec. VII); the marker is the one the deck camera's pose estimator reads (Sec. VI).

Every length is in metres on paper. A sheet is a :class:`matplotlib.figure.Figure` whose size
is the page and whose one axes spans it with data units of metres, so a pattern placed with
``extent`` in metres prints at its true size when printed at 100 % ("actual size"). The page
is the smallest ISO A page from A4 to A0, portrait or landscape, that holds the pattern, a
10 cm ruler and the caption within :data:`MARGIN_M`; a larger one is a custom page of exactly
that size (whole millimetres). In a PNG the helipad's raster is the PNG's own pixel grid;
in a PDF it is embedded once at the dpi's resolution (clipped to [MIN_PAD_PX, MAX_PAD_PX]).
matplotlib is imported lazily and no pyplot state is touched.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .config import MarkerParams
from .config.declare import check, check_positive
from .errors import ConfigError
from .perception.helipad import HelipadTemplate, helipad_pattern
from .perception.marker import aruco_dictionary

INCH_M = 0.0254  #: one inch, metres
POINT_M = INCH_M / 72  #: one typographic point, metres
MARGIN_M = 0.008  #: white border kept free on every side of the page (printers' margin), m
GAP_M = 0.008  #: space between the pattern, the ruler and the caption, m
RULER_M = 0.10  #: length of the ruler, m
RULER_TICK_M = 0.01  #: ruler tick spacing, m
RULER_LINE_M = 0.0004  #: thickness of the ruler's baseline and ticks, m
RULER_TICK_LONG_M = 0.005  #: length of the ticks at 0, 5 and 10 cm, m
RULER_TICK_SHORT_M = 0.003  #: length of the other ticks, m
LABEL_PT = 7.0  #: size of the ruler's numbers, points
CAPTION_PT = 8.0  #: size of the caption's text, points
LINE_SPACING = 1.5  #: caption baseline-to-baseline distance in units of CAPTION_PT
LABEL_ROW = 1.6  #: height of the ruler's row of numbers in units of LABEL_PT
MAX_PAD_PX = 8192  #: most pixels across the helipad raster in a PDF (bounds memory)
MIN_PAD_PX = 600  #: fewest pixels across the helipad raster in a PDF
PNG_BAND_ROWS = 512  #: rows of the helipad raster drawn at once in a PNG (bounds memory)
MIN_MARKER_PX = 600  #: fewest pixels across the marker raster (whole modules each)
SUFFIXES = (".pdf", ".png")  #: the output formats

#: ISO 216 A series, (short side, long side) in metres, smallest first.
ISO_A = (
    ("A4", 0.210, 0.297),
    ("A3", 0.297, 0.420),
    ("A2", 0.420, 0.594),
    ("A1", 0.594, 0.841),
    ("A0", 0.841, 1.189),
)


@dataclass(frozen=True)
class Page:
    """A sheet of paper: ``name`` is ``"A4"`` ... ``"A0"`` or ``"custom"``; sides in metres."""

    name: str
    width_m: float
    height_m: float

    def describe(self) -> str:
        """E.g. ``"A4 portrait, 210 x 297 mm"`` or ``"custom, 1020 x 1130 mm"``."""
        w, h = round(self.width_m * 1000), round(self.height_m * 1000)
        if self.name == "custom":
            return f"custom, {w} x {h} mm"
        return f"{self.name} {'landscape' if w > h else 'portrait'}, {w} x {h} mm"


@dataclass(frozen=True, eq=False)
class Sheet:
    """A page ready to save: the figure (``figsize`` = the page in inches) and its page."""

    figure: Any  #: matplotlib.figure.Figure, one axes in metres spanning the page
    page: Page
    dpi: int  #: raster resolution of the pattern and of a PNG, dots per inch


def page_for(width_m: float, height_m: float) -> Page:
    """The smallest ISO A page (A4..A0, either orientation) holding ``width_m x height_m`` m.

    Content larger than A0 gets a custom page of exactly that size, rounded up to whole mm.
    """
    for name, short, long in ISO_A:
        if width_m <= short and height_m <= long:
            return Page(name, short, long)
        if width_m <= long and height_m <= short:
            return Page(name, long, short)
    mm = lambda v: math.ceil(round(v * 1000, 6)) / 1000  # noqa: E731
    return Page("custom", mm(width_m), mm(height_m))


# --------------------------------------------------------------------------- validation


def check_dpi(dpi: int) -> int:
    """``dpi`` if it is an integer > 0, else :class:`ConfigError` ``dpi = N: must be ...``."""
    ok = isinstance(dpi, int | np.integer) and not isinstance(dpi, bool) and dpi > 0
    check(ok, "dpi", dpi, "must be an integer > 0")
    return int(dpi)


def check_output(path: str | Path) -> Path:
    """``path`` as a :class:`Path` if it ends in .pdf or .png (any case), else ConfigError."""
    out = Path(path)
    check(out.suffix.lower() in SUFFIXES, "out", str(out), "must end in .pdf or .png")
    return out


def check_marker(marker_id: int, dictionary: str) -> Any:
    """The ``cv2.aruco`` dictionary named ``dictionary`` if ``marker_id`` is one of its ids."""
    try:
        aruco = aruco_dictionary(dictionary)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    size = int(aruco.bytesList.shape[0])
    ok = isinstance(marker_id, int | np.integer) and not isinstance(marker_id, bool)
    check(
        ok and 0 <= marker_id < size,
        "marker_id",
        marker_id,
        f"must be in 0..{size - 1} for {dictionary}",
    )
    return aruco


# --------------------------------------------------------------------------- drawing


def _text_width_m(lines: list[str], size_pt: float) -> float:
    """Widest of ``lines`` set in matplotlib's default font at ``size_pt``, metres."""
    from matplotlib.textpath import TextPath

    return max(TextPath((0, 0), t, size=size_pt).get_extents().width for t in lines) * POINT_M


def _blocks_height_m(caption: list[str]) -> float:
    """Height below the pattern: gap, ruler with its numbers, gap, caption lines, m."""
    ruler = RULER_TICK_LONG_M + LABEL_ROW * LABEL_PT * POINT_M
    return GAP_M + ruler + GAP_M + len(caption) * LINE_SPACING * CAPTION_PT * POINT_M


def _new_sheet(item_w_m: float, item_h_m: float, caption: list[str], dpi: int):
    """A page for an item ``item_w_m x item_h_m`` m with ruler and caption below it.

    Returns ``(sheet, x0, y0)``: the item's bottom-left corner on the page, metres, snapped to
    whole pixels at ``dpi`` so a PNG's pattern edges fall on pixel edges.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    content_w = max(item_w_m, RULER_M + 0.01, _text_width_m(caption, CAPTION_PT))
    content_h = item_h_m + _blocks_height_m(caption)
    page = page_for(content_w + 2 * MARGIN_M, content_h + 2 * MARGIN_M)
    fig = Figure(figsize=(page.width_m / INCH_M, page.height_m / INCH_M), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    ax.set_xlim(0.0, page.width_m)
    ax.set_ylim(0.0, page.height_m)
    px_m = INCH_M / dpi
    snap = lambda v: round(v / px_m) * px_m  # noqa: E731
    left = snap((page.width_m - content_w) / 2)
    top = snap((page.height_m + content_h) / 2)
    return Sheet(fig, page, dpi), left, top - item_h_m


def _draw_ruler(ax, x0_m: float, top_m: float) -> float:
    """Draw the 10 cm ruler with its top at ``top_m``, left end at ``x0_m``; returns its bottom.

    The black baseline and ticks span exactly ``[x0_m, x0_m + RULER_M]``: the end ticks lie
    inside that span, so the ruler's inked length is its nominal length.
    """
    from matplotlib.patches import Rectangle

    base_y = top_m - RULER_TICK_LONG_M
    ax.add_patch(Rectangle((x0_m, base_y), RULER_M, RULER_LINE_M, lw=0, fc="black"))
    n = round(RULER_M / RULER_TICK_M)
    for k in range(n + 1):
        centre = x0_m + k * RULER_TICK_M
        x = min(max(centre - RULER_LINE_M / 2, x0_m), x0_m + RULER_M - RULER_LINE_M)
        length = RULER_TICK_LONG_M if k % 5 == 0 else RULER_TICK_SHORT_M
        ax.add_patch(Rectangle((x, base_y), RULER_LINE_M, length, lw=0, fc="black"))
        label = f"{k}" if k < n else f"{k} cm"
        ax.text(centre, base_y - 0.001, label, fontsize=LABEL_PT, ha="center", va="top")
    return base_y - LABEL_ROW * LABEL_PT * POINT_M


def _draw_caption(ax, x0_m: float, top_m: float, caption: list[str]) -> None:
    """Write ``caption`` one line under another from ``top_m`` down, left-aligned at ``x0_m``."""
    step = LINE_SPACING * CAPTION_PT * POINT_M
    for k, line in enumerate(caption):
        ax.text(x0_m, top_m - k * step, line, fontsize=CAPTION_PT, ha="left", va="top")


def _place(
    ax, image: np.ndarray, x0_m: float, y0_m: float, side_m: float, *, band_rows: int = 0
) -> None:
    """Show ``image`` (2-D uint8 square, 0 black, 255 white) on the square ``side_m`` m whose
    bottom-left corner is ``(x0_m, y0_m)`` m.

    ``band_rows > 0`` draws it as horizontal bands of that many rows, which bounds
    matplotlib's resampling memory for a large raster; the bands' edges must then fall on
    output pixel edges (``side_m / len(image)`` one output pixel) or they show as seams.
    """
    n = image.shape[0]
    band = band_rows if band_rows > 0 else n
    row_m = side_m / n
    top = y0_m + side_m
    for r in range(0, n, band):
        rows = image[r : r + band]
        ax.imshow(
            rows,
            cmap="gray",
            vmin=0,
            vmax=255,
            extent=(x0_m, x0_m + side_m, top - (r + len(rows)) * row_m, top - r * row_m),
            interpolation="none",
            aspect="auto",
        )


def _limits(sheet: Sheet) -> None:
    """Set the axes back to the page, ``(0, 0)`` to its size in metres (imshow widens them)."""
    ax = sheet.figure.axes[0]
    ax.set_xlim(0.0, sheet.page.width_m)
    ax.set_ylim(0.0, sheet.page.height_m)


# --------------------------------------------------------------------------- sheets


def helipad_raster_px(size_m: float, dpi: int, fmt: str = "pdf") -> int:
    """Pixels across the helipad raster of side ``size_m`` m at ``dpi`` dots per inch.

    For ``fmt = "png"`` the PNG's own pixels (the raster is its pixel grid); for ``"pdf"``
    that number clipped to [MIN_PAD_PX, MAX_PAD_PX].
    """
    n = max(1, round(size_m / INCH_M * dpi))
    return n if fmt == "png" else int(min(max(n, MIN_PAD_PX), MAX_PAD_PX))


def helipad_sheet(size_m: float, *, dpi: int = 300, fmt: str = "pdf") -> Sheet:
    """The default helipad (black square of side ``size_m`` m, white ring and H) at scale.

    The pattern is :func:`~saliency_landing.perception.helipad.helipad_pattern` (the geometry
    in the caption from :meth:`HelipadTemplate.default`) rasterised at
    :func:`helipad_raster_px` pixels and placed with ``extent`` so its square is ``size_m`` m
    on paper; below it a 10 cm ruler and a caption (size, ring, "print at 100 %"). ``fmt``
    is the format it will be saved in: for ``"png"`` the raster is the PNG's pixel grid at
    ``dpi`` (the side is then ``size_m`` to within half a pixel), drawn in bands.
    """
    check_positive("size_m", size_m)
    dpi = check_dpi(dpi)
    check(fmt in ("pdf", "png"), "fmt", fmt, "must be 'pdf' or 'png'")
    n = helipad_raster_px(size_m, dpi, fmt)
    pad = HelipadTemplate.default(size_m)
    ring_d = 2 * pad.ring_outer_m
    caption = [
        f"Helipad: black square {size_m * 1000:.0f} x {size_m * 1000:.0f} mm, "
        f"white ring {ring_d * 1000:.0f} mm across (outer), "
        f"{pad.ring_width * size_m * 1000:.0f} mm wide",
        "Print at 100 % / actual size (no 'fit to page'); check that the ruler is 10 cm.",
    ]
    sheet, x0, y0 = _new_sheet(size_m, size_m, caption, dpi)
    ax = sheet.figure.axes[0]
    image = helipad_pattern(max(n, 4), supersample=max(1, min(4, 2 * MAX_PAD_PX // n)))
    if fmt == "png":  # whole output pixels, top edge where the layout put it
        side = n * INCH_M / dpi
        _place(ax, image, x0, y0 + size_m - side, side, band_rows=PNG_BAND_ROWS)
    else:
        _place(ax, image, x0, y0, size_m)
    bottom = _draw_ruler(ax, x0, y0 - GAP_M)
    _draw_caption(ax, x0, bottom - GAP_M, caption)
    _limits(sheet)
    return sheet


def marker_sheet(
    marker_id: int, size_m: float, *, dictionary: str | None = None, dpi: int = 300
) -> Sheet:
    """The UAV's ArUco marker ``marker_id`` of ``dictionary``, side ``size_m`` m, at scale.

    ``size_m`` is the outer black square (the marker's border bits included), as
    ``MarkerParams.size_m``; ``dictionary`` defaults to ``MarkerParams().dictionary``. A white
    quiet zone one module wide surrounds it, bounded by grey corner marks to cut along; below
    it a 10 cm ruler and its id, dictionary and size.
    """
    if dictionary is None:
        dictionary = MarkerParams().dictionary
    aruco = check_marker(marker_id, dictionary)
    check_positive("size_m", size_m)
    dpi = check_dpi(dpi)
    import cv2

    cells = int(aruco.markerSize) + 2
    module = size_m / cells
    side_px = cells * math.ceil(MIN_MARKER_PX / cells)
    image = cv2.aruco.generateImageMarker(aruco, int(marker_id), side_px, borderBits=1)
    caption = [
        f"ArUco marker id {int(marker_id)}, dictionary {dictionary}",
        f"Side {size_m * 1000:.1f} mm (outer black edge); white quiet zone "
        f"{module * 1000:.1f} mm: cut at the corner marks",
        "Print at 100 % / actual size (no 'fit to page'); check that the ruler is 10 cm.",
    ]
    quiet = module + RULER_LINE_M  # one module of white inside the corner marks
    outer = size_m + 2 * quiet
    sheet, x0, y0 = _new_sheet(outer, outer, caption, dpi)
    ax = sheet.figure.axes[0]
    _place(ax, image, x0 + quiet, y0 + quiet, size_m)
    _corner_marks(ax, x0, y0, outer, min(module, 0.01))
    bottom = _draw_ruler(ax, x0, y0 - GAP_M)
    _draw_caption(ax, x0, bottom - GAP_M, caption)
    _limits(sheet)
    return sheet


def _corner_marks(ax, x0_m: float, y0_m: float, side_m: float, arm_m: float) -> None:
    """Grey L-shaped marks ``arm_m`` m long just inside the corners of the square ``side_m``
    m whose bottom-left corner is ``(x0_m, y0_m)``: the line to cut along."""
    w = RULER_LINE_M
    for cx, sx in ((x0_m, 1), (x0_m + side_m, -1)):
        for cy, sy in ((y0_m, 1), (y0_m + side_m, -1)):
            xs = [cx + sx * arm_m, cx + sx * w / 2, cx + sx * w / 2]
            ys = [cy + sy * w / 2, cy + sy * w / 2, cy + sy * arm_m]
            ax.plot(xs, ys, color="0.6", lw=w / POINT_M, solid_capstyle="butt")


# --------------------------------------------------------------------------- saving


def save_sheet(sheet: Sheet, path: str | Path) -> Path:
    """Write ``sheet`` as PDF or PNG (by ``path``'s suffix) at its dpi; returns the path."""
    out = check_output(path)
    fig = sheet.figure
    if out.suffix.lower() == ".pdf":
        from matplotlib.backends.backend_pdf import FigureCanvasPdf

        FigureCanvasPdf(fig)
        fig.savefig(out, format="pdf", dpi=sheet.dpi, metadata={"CreationDate": None})
    else:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
        fig.savefig(out, format="png", dpi=sheet.dpi, facecolor="white")
    return out


def save_helipad(path: str | Path, size_m: float, *, dpi: int = 300) -> Path:
    """Print the default helipad of side ``size_m`` m to ``path`` (.pdf or .png); see
    :func:`helipad_sheet`. Returns ``path``."""
    fmt = check_output(path).suffix.lower()[1:]
    return save_sheet(helipad_sheet(size_m, dpi=dpi, fmt=fmt), path)


def save_marker(
    path: str | Path,
    marker_id: int,
    size_m: float,
    *,
    dictionary: str | None = None,
    dpi: int = 300,
) -> Path:
    """Print ArUco marker ``marker_id`` of side ``size_m`` m to ``path`` (.pdf or .png); see
    :func:`marker_sheet`. Returns ``path``."""
    check_output(path)
    return save_sheet(marker_sheet(marker_id, size_m, dictionary=dictionary, dpi=dpi), path)
