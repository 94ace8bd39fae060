"""Printed helipad and marker sheets: true size on paper, the right page, a detectable marker."""

import re

import cv2
import numpy as np
import pytest

from saliency_landing.cli import main
from saliency_landing.config import MarkerParams
from saliency_landing.errors import ConfigError
from saliency_landing.printouts import (
    MARGIN_M,
    Page,
    helipad_sheet,
    marker_sheet,
    page_for,
    save_helipad,
    save_marker,
)

# The built-in pad's documented geometry, in units of its side.
RING_OUTER, RING_WIDTH = 0.45, 0.05

INCH_M = 0.0254
PT_PER_M = 72 / INCH_M


def _px(length_m: float, dpi: int) -> float:
    return length_m / INCH_M * dpi


def _dark_boxes(path) -> np.ndarray:
    """``(n, 5)`` x, y, w, h, area of the dark (< 128) connected regions of a PNG."""
    grey = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    mask = (grey < 128).astype(np.uint8)
    _, _, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    return stats[1:]


def _pad_and_ruler(path):
    """The pad's bounding box (largest box) and the ruler's (widest region below the pad)."""
    boxes = _dark_boxes(path)
    pad = boxes[np.argmax(boxes[:, 2] * boxes[:, 3])]
    below = boxes[boxes[:, 1] > pad[1] + pad[3]]
    ruler = below[np.argmax(below[:, 2])]
    return pad, ruler


# --------------------------------------------------------------------------- pages


@pytest.mark.parametrize(
    ("width_m", "height_m", "page"),
    [
        (0.20, 0.25, Page("A4", 0.210, 0.297)),
        (0.29, 0.20, Page("A4", 0.297, 0.210)),
        (0.211, 0.20, Page("A4", 0.297, 0.210)),
        (0.30, 0.30, Page("A2", 0.420, 0.594)),
        (0.40, 0.29, Page("A3", 0.420, 0.297)),
        (0.841, 1.189, Page("A0", 0.841, 1.189)),
        (1.0205, 1.1, Page("custom", 1.021, 1.1)),
    ],
)
def test_the_page_is_the_smallest_iso_a_that_fits(width_m, height_m, page):
    assert page_for(width_m, height_m) == page


def test_pages_describe_themselves():
    assert Page("A4", 0.210, 0.297).describe() == "A4 portrait, 210 x 297 mm"
    assert Page("A3", 0.420, 0.297).describe() == "A3 landscape, 420 x 297 mm"
    assert Page("custom", 1.021, 1.1).describe() == "custom, 1021 x 1100 mm"


# --------------------------------------------------------------------------- helipad


@pytest.mark.parametrize(("size_m", "dpi"), [(0.10, 200), (0.15, 120)])
def test_the_helipad_png_is_true_size(tmp_path, size_m, dpi):
    path = save_helipad(tmp_path / "pad.png", size_m, dpi=dpi)
    pad, ruler = _pad_and_ruler(path)
    side = _px(size_m, dpi)
    assert pad[2] == pytest.approx(side, rel=0.01)
    assert pad[3] == pytest.approx(side, rel=0.01)
    assert abs(pad[2] - side) <= 1  # the PNG's raster is its pixel grid
    assert ruler[2] == pytest.approx(_px(0.10, dpi), rel=0.01)
    # the white ring along the pad's middle row: outer and inner radius as documented
    grey = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    row = grey[pad[1] + pad[3] // 2, pad[0] : pad[0] + pad[2]] >= 128
    white = np.flatnonzero(row)
    outer_d = white[-1] - white[0] + 1
    assert outer_d / 2 == pytest.approx(RING_OUTER * side, rel=0.01)
    first_run = np.argmax(~row[white[0] :])  # width of the ring's first white run
    assert RING_OUTER * side - first_run == pytest.approx(
        (RING_OUTER - RING_WIDTH) * side, rel=0.01
    )


def test_the_helipad_pdf_page_holds_the_pad_and_margins(tmp_path):
    path = save_helipad(tmp_path / "pad.pdf", 0.3, dpi=50)
    data = path.read_bytes()
    assert data.startswith(b"%PDF")
    box = re.search(rb"/MediaBox \[ ?0 0 ([\d.]+) ([\d.]+) ?\]", data)
    width_pt, height_pt = float(box.group(1)), float(box.group(2))
    assert width_pt >= (0.3 + 2 * MARGIN_M) * PT_PER_M
    assert height_pt >= (0.3 + 2 * MARGIN_M) * PT_PER_M
    # 0.32 m across does not fit A3 portrait, and with ruler and caption not A3 landscape
    assert (width_pt, height_pt) == pytest.approx((0.420 * PT_PER_M, 0.594 * PT_PER_M))
    # the pad is embedded as one raster of at least 600 pixels (590 at 50 dpi, raised)
    assert re.findall(rb"/Width (\d+)", data) == [b"600"]


@pytest.mark.parametrize("fmt", ["pdf", "png"])
def test_the_pad_raster_spans_its_size_in_metres(fmt):
    sheet = helipad_sheet(0.4, dpi=40, fmt=fmt)
    extents = np.array([image.get_extent() for image in sheet.figure.axes[0].images])
    left, right = extents[:, 0].min(), extents[:, 1].max()
    bottom, top = extents[:, 2].min(), extents[:, 3].max()
    pixel_m = INCH_M / 40
    assert right - left == pytest.approx(0.4, abs=pixel_m / 2)
    assert top - bottom == pytest.approx(0.4, abs=pixel_m / 2)
    assert 0 < left and right < sheet.page.width_m and 0 < bottom and top < sheet.page.height_m


def test_a_pad_wider_than_a0_gets_a_custom_page():
    sheet = helipad_sheet(0.9, dpi=10)
    assert sheet.page.name == "custom"
    assert sheet.page.width_m == pytest.approx(0.9 + 2 * MARGIN_M)
    width_in, height_in = sheet.figure.get_size_inches()
    assert width_in * INCH_M == pytest.approx(sheet.page.width_m)
    assert height_in * INCH_M == pytest.approx(sheet.page.height_m)
    assert sheet.page.height_m > 0.9 + 2 * MARGIN_M  # the ruler and caption are below


# --------------------------------------------------------------------------- marker


@pytest.mark.parametrize(
    ("marker_id", "dictionary", "size_m", "dpi"),
    [(7, None, 0.05, 150), (42, "DICT_5X5_100", 0.08, 100)],
)
def test_the_marker_png_is_detected_at_true_size(tmp_path, marker_id, dictionary, size_m, dpi):
    path = save_marker(tmp_path / "m.png", marker_id, size_m, dictionary=dictionary, dpi=dpi)
    grey = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    name = dictionary or MarkerParams().dictionary
    aruco = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    detector = cv2.aruco.ArucoDetector(aruco, cv2.aruco.DetectorParameters())
    corners, ids, _ = detector.detectMarkers(grey)
    assert ids is not None and ids.ravel().tolist() == [marker_id]
    quad = corners[0].reshape(4, 2)
    sides = np.linalg.norm(quad - np.roll(quad, 1, axis=0), axis=1)
    assert sides.mean() == pytest.approx(_px(size_m, dpi), rel=0.01)


def test_the_marker_pdf_is_a_pdf(tmp_path):
    data = save_marker(tmp_path / "m.pdf", 3, 0.3, dpi=50).read_bytes()
    assert data.startswith(b"%PDF")
    box = re.search(rb"/MediaBox \[ ?0 0 ([\d.]+) ([\d.]+) ?\]", data)
    assert float(box.group(1)) >= (0.3 + 2 * MARGIN_M) * PT_PER_M


def test_the_marker_sheet_defaults_to_the_configured_dictionary():
    sheet = marker_sheet(7, 0.05, dpi=50)
    texts = [t.get_text() for t in sheet.figure.axes[0].texts]
    assert f"ArUco marker id 7, dictionary {MarkerParams().dictionary}" in texts
    assert any(t.startswith("Side 50.0 mm") for t in texts)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: marker_sheet(50, 0.1), "marker_id = 50: must be in 0..49 for DICT_4X4_50"),
        (lambda: marker_sheet(-1, 0.1), "marker_id = -1: must be in 0..49 for DICT_4X4_50"),
        (
            lambda: marker_sheet(1, 0.1, dictionary="DICT_9X9_1"),
            "dictionary = 'DICT_9X9_1': not a cv2.aruco predefined dictionary",
        ),
        (lambda: marker_sheet(1, 0.0), "size_m = 0.0: must be > 0"),
        (lambda: helipad_sheet(-0.5), "size_m = -0.5: must be > 0"),
        (lambda: helipad_sheet(1.0, dpi=0), "dpi = 0: must be an integer > 0"),
        (lambda: helipad_sheet(1.0, fmt="svg"), "fmt = 'svg': must be 'pdf' or 'png'"),
        (lambda: save_helipad("pad.svg", 1.0), "out = 'pad.svg': must end in .pdf or .png"),
    ],
)
def test_bad_values_are_refused_naming_them(call, message):
    with pytest.raises(ConfigError) as exc:
        call()
    assert str(exc.value) == message


# --------------------------------------------------------------------------- command line


def test_cli_helipad_writes_the_png(tmp_path, capsys):
    out = tmp_path / "pad.png"
    assert main(["helipad", "--size-m", "0.1", "--dpi", "100", "--out", str(out)]) == 0
    assert capsys.readouterr().out == (
        f"{out}: A4 portrait, 210 x 297 mm; print at 100 % / actual size\n"
    )
    pad, _ = _pad_and_ruler(out)
    assert pad[2] == pytest.approx(_px(0.1, 100), rel=0.01)


def test_cli_marker_writes_the_configured_dictionarys_marker(tmp_path, capsys):
    out = tmp_path / "marker.png"
    assert main(["marker", "--id", "9", "--size-m", "0.05", "--dpi", "120", "--out", str(out)]) == 0
    assert capsys.readouterr().out.startswith(f"{out}: A4 portrait")
    aruco = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, MarkerParams().dictionary))
    _, ids, _ = cv2.aruco.ArucoDetector(aruco).detectMarkers(cv2.imread(str(out), 0))
    assert ids.ravel().tolist() == [9]


@pytest.mark.parametrize("command", ["helipad", "marker"])
def test_cli_help_says_which_page(command, capsys):
    assert main([command, "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "smallest ISO A page from A4 to A0" in out
    assert "custom page" in out
    assert f"inside an {MARGIN_M * 1000:.0f} mm margin" in out
    assert "Print at 100 % / actual size" in out
    assert "--dpi N" in out and "--size-m M" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["marker", "--id", "50"], "marker_id = 50: must be in 0..49 for DICT_4X4_50"),
        (
            ["marker", "--id", "1", "--dictionary", "DICT_NOPE"],
            "dictionary = 'DICT_NOPE': not a cv2.aruco predefined dictionary",
        ),
        (["marker", "--id", "1", "--size-m", "-0.3"], "size_m = -0.3: must be > 0"),
        (["helipad", "--size-m", "0"], "size_m = 0.0: must be > 0"),
        (["helipad", "--dpi", "-5"], "dpi = -5: must be an integer > 0"),
        (["marker", "--id", "1", "--dpi", "0"], "dpi = 0: must be an integer > 0"),
    ],
)
def test_cli_bad_values_are_one_line_and_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "sheet.pdf"
    assert main([*argv, "--out", str(out)]) == 2
    assert capsys.readouterr().err == f"saliency-landing: error: {message}\n"
    assert not out.exists()


@pytest.mark.parametrize("command", [["helipad"], ["marker", "--id", "1"]])
def test_cli_refuses_other_suffixes(tmp_path, capsys, command):
    out = tmp_path / "sheet.jpg"
    assert main([*command, "--out", str(out)]) == 2
    expected = f"saliency-landing: error: out = {str(out)!r}: must end in .pdf or .png\n"
    assert capsys.readouterr().err == expected
    assert not out.exists()
