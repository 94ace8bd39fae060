# The module draws on the Agg canvas itself (no pyplot), so no backend needs selecting.
import matplotlib.image
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from saliency_landing.geo import GridSpec
from saliency_landing.search import (
    MAP_NAMES,
    GlobalSearch,
    plot_search_maps,
    rollout,
    search_maps_figure,
)

N, M = 12, 8  # not square, so a transposed map would show


def _planted(cells):
    """Snapshot whose map k is 0 except a 1 at cells[k]."""
    snap = {}
    for key, cell in zip(MAP_NAMES, cells, strict=True):
        arr = np.zeros((N, M))
        arr[cell] = 1.0
        snap[key] = arr
    return snap


def _pixel(pixels, ax, i, j):
    """RGB of the rendered pixel at data point (i, j) of ``ax``."""
    x, y = ax.transData.transform((i, j))
    return pixels[round(pixels.shape[0] - y), round(x)]


ROW0 = [(1, 1), (10, 2), (3, 6), (11, 7), (6, 0)]
ROW1 = [(0, 7), (5, 5), (11, 0), (2, 3), (9, 4)]


def test_each_panel_shows_its_map_east_right_north_up():
    fig = search_maps_figure([_planted(ROW0), _planted(ROW1)], titles=["onset", "later"])
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    pixels = np.asarray(canvas.buffer_rgba())[..., :3].astype(int)
    axes = fig.axes
    assert len(axes) == 10
    assert [ax.get_title() for ax in axes[:5]] == ["$G_v$", "$G_a$", "$G_p$", "$G_l$", r"$\Psi$"]
    assert axes[0].get_ylabel() == "onset" and axes[5].get_ylabel() == "later"
    for row, cells in enumerate([ROW0, ROW1]):
        for col, (i, j) in enumerate(cells):
            ax = axes[row * 5 + col]
            # The planted cell (i east, j north) is drawn white at data point (i, j) ...
            assert _pixel(pixels, ax, i, j).min() > 250
            # ... and the mirror cells (a transposed or flipped map) are black.
            for mi, mj in [(N - 1 - i, j), (i, M - 1 - j)]:
                if (mi, mj) != (i, j):
                    assert _pixel(pixels, ax, mi, mj).max() < 5


def test_markers_sit_on_the_given_cells():
    fig = search_maps_figure(
        [_planted(ROW0), _planted(ROW1)],
        uav_cells=[(2.5, 3.0), None],
        vantage_cells=[(4, 5), (7, 1)],
    )
    first, second = fig.axes[0], fig.axes[5]
    marks = [(line.get_marker(), tuple(np.ravel(line.get_xydata()))) for line in first.lines]
    assert marks == [("^", (2.5, 3.0)), ("s", (4.0, 5.0))]
    assert [tuple(np.ravel(line.get_xydata())) for line in second.lines] == [(7.0, 1.0)]


def test_plot_search_maps_writes_a_png_of_a_real_search(tmp_path):
    search = GlobalSearch(GridSpec(), rng=np.random.default_rng(3))
    search.report((0.0, 0.0))
    run = rollout(search, start_enu_m=(0.0, 0.0), n_sites=12, snapshot_sites=(0, 11), dwell_s=5.0)
    snaps = run.snapshots
    assert [s.site for s in snaps] == [0, 11]
    assert [s.vantage_cell for s in snaps] == [run.cells[0], run.cells[11]]
    # The snapshot's utility peaks at the chosen cell, as Fig. 8's brightest pixel.
    for s in snaps:
        assert np.unravel_index(np.argmax(s.maps["Psi"]), (30, 30)) == s.vantage_cell
    out = plot_search_maps(
        [s.maps for s in snaps],
        tmp_path / "figures" / "fig8.png",
        titles=[f"site {s.site + 1}" for s in snaps],
        uav_cells=[s.uav_cell for s in snaps],
        vantage_cells=[s.vantage_cell for s in snaps],
        dpi=50,
    )
    assert out == tmp_path / "figures" / "fig8.png"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(out)
    fig = search_maps_figure([s.maps for s in snaps])
    w_in, h_in = fig.get_size_inches()
    assert image.shape[:2] == (round(h_in * 50), round(w_in * 50))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"snapshots": []}, "snapshots must hold at least one mapping of maps, got none"),
        (
            {"snapshots": [{k: np.zeros((3, 3)) for k in MAP_NAMES if k != "G_l"}]},
            "snapshots[0] has no map 'G_l' (keys: ['G_a', 'G_p', 'G_v', 'Psi'])",
        ),
        (
            {"snapshots": [_planted(ROW0)], "titles": ["a", "b"]},
            "titles must have one entry per snapshot (1), got 2",
        ),
        (
            {"snapshots": [_planted(ROW0), {k: np.zeros((4, 4)) for k in MAP_NAMES}]},
            "snapshots[1]['G_v'] must be a 2-D map of shape (12, 8), got shape (4, 4)",
        ),
    ],
)
def test_bad_snapshots(kwargs, message):
    with pytest.raises(ValueError) as info:
        search_maps_figure(**kwargs)
    assert str(info.value) == message


def test_path_must_be_png(tmp_path):
    with pytest.raises(ValueError) as info:
        plot_search_maps([_planted(ROW0)], tmp_path / "fig8.jpg")
    assert str(info.value) == f"path must name a .png file, got {str(tmp_path / 'fig8.jpg')!r}"
