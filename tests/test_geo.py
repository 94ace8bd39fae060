import math

import numpy as np
import pytest

from saliency_landing.camera import downward_camera
from saliency_landing.config import SearchParams
from saliency_landing.geo import (
    GridSpec,
    LocalFrame,
    cell_size_from_camera,
    grid_from_params,
    regular_utm_zone,
)

PAPER_HOME = (38.6606, -9.2034)  # the built-in scenario's home (Lisbon coast)

# Homes where UTM is delicate: zone edges (3 deg from the central meridian) at low and high
# latitude, the equator inside the grid, the date line inside the grid, the southern
# hemisphere, and Bergen, inside Norway's widened exception zone 32V.
HOMES = [
    PAPER_HOME,
    (0.0001, 0.0001),
    (60.0, 0.0001),
    (45.0, -3.0001),
    (-33.9, 18.4),
    (-79.99, 179.999),
    (83.99, -179.999),
    (60.39, 5.32),
    (78.0, 9.5),
]


def _grid_points(grid: GridSpec, per_cell: int = 2):
    """Points every half cell across the whole grid, outer edges included."""
    x0, x1, y0, y1 = grid.extent_m
    xs = np.linspace(x0, x1, per_cell * grid.n + 1)
    ys = np.linspace(y0, y1, per_cell * grid.m + 1)
    return np.meshgrid(xs, ys, indexing="ij")


@pytest.mark.parametrize("home", HOMES)
def test_enu_latlon_round_trip_within_a_millimetre_over_the_grid(home):
    frame = LocalFrame(*home)
    x, y = _grid_points(GridSpec())
    lat, lon = frame.enu_to_latlon(x, y)
    x2, y2 = frame.latlon_to_enu(lat, lon)
    assert np.max(np.hypot(x2 - x, y2 - y)) < 1e-3


@pytest.mark.parametrize("home", HOMES)
def test_one_point_converts_bit_for_bit_as_through_utm(home):
    # A single point takes a shortcut past the arrays' checks; it must give the very same
    # floats as the general ENU -> UTM -> lat/lon path, for Python and NumPy floats alike.
    frame = LocalFrame(*home)
    rng = np.random.default_rng(5)
    for x, y in rng.uniform(-800.0, 800.0, (200, 2)):
        want = frame.utm_to_latlon(*frame.enu_to_utm(np.asarray(x), np.asarray(y)))
        for point in ((float(x), float(y)), (np.float64(x), np.float64(y))):
            got = frame.enu_to_latlon(*point)
            assert [float(v) for v in got] == [float(v) for v in want]
            assert all(isinstance(v, np.float64) for v in got)
    lat, lon = frame.enu_to_latlon(0.0, 0.0)
    assert lat == pytest.approx(home[0], abs=1e-8)  # ~1 mm
    assert (lon - home[1] + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("home", HOMES)
def test_latlon_enu_round_trip(home):
    frame = LocalFrame(*home)
    x, y = _grid_points(GridSpec(), per_cell=1)
    lat, lon = frame.enu_to_latlon(x, y)
    lat2, lon2 = frame.enu_to_latlon(*frame.latlon_to_enu(lat, lon))
    # In metres on the ground (1 deg of latitude ~ 111.3 km); the utm package's inverse
    # series lose up to ~1.2 mm this way round near 80 degrees of latitude.
    dlon = (lon2 - lon + 180.0) % 360.0 - 180.0
    north_m = (lat2 - lat) * 111_320.0
    east_m = dlon * 111_320.0 * np.cos(np.radians(lat))
    assert np.max(np.hypot(north_m, east_m)) < 2e-3


def test_home_is_the_origin():
    frame = LocalFrame(*PAPER_HOME)
    lat, lon = frame.enu_to_latlon(0.0, 0.0)
    assert (lat, lon) == pytest.approx(PAPER_HOME, abs=1e-8)
    assert frame.latlon_to_enu(*PAPER_HOME) == pytest.approx((0.0, 0.0), abs=1e-6)


@pytest.mark.parametrize(
    ("lat", "lon", "zone", "easting", "northing", "tol_m", "source"),
    [
        # GeographicLib's GeoConvert(1) manual: 33.3 44.4 is "38n 444140.54 3684706.36".
        (33.3, 44.4, (38, "S"), 444140.54, 3684706.36, 0.01, "GeoConvert"),
        # Wikipedia, "Universal Transverse Mercator": the CN Tower is 17T 630084 4833438.
        (43.6425667, -79.387139, (17, "T"), 630084.0, 4833438.0, 1.0, "CN Tower"),
        # AGI STK Connect "Convert MapGridPoint" example: 33.5 74.75 is 43S 476779 3706747.
        (33.5, 74.75, (43, "S"), 476779.0, 3706747.0, 0.5, "STK"),
        # On a central meridian: easting 500 km; on the equator: northing 0.
        (0.0, 3.0, (31, "N"), 500000.0, 0.0, 1e-6, "origin of zone 31"),
        # Southern hemisphere: false northing 10 000 km at the equator.
        (-1e-9, -177.0, (1, "M"), 500000.0, 10_000_000.0, 1e-3, "false northing"),
        # 45 N on a central meridian: k0 x the WGS84 meridian arc, 0.9996 x 4 984 944.378 m.
        (45.0, 9.0, (32, "T"), 500000.0, 0.9996 * 4_984_944.378, 1e-2, "meridian arc"),
    ],
)
def test_utm_against_published_reference_points(lat, lon, zone, easting, northing, tol_m, source):
    frame = LocalFrame(lat, lon)
    assert frame.utm_zone == zone, source
    e, n = frame.utm_origin
    assert abs(e - easting) <= tol_m, source
    assert abs(n - northing) <= tol_m, source
    # The frame's own conversions agree with its origin.
    assert frame.latlon_to_utm(lat, lon) == pytest.approx((e, n), abs=1e-6)
    assert frame.utm_to_latlon(e, n) == pytest.approx((lat, lon), abs=1e-8)


def test_enu_is_utm_shifted_to_home():
    frame = LocalFrame(33.3, 44.4)
    e0, n0 = frame.utm_origin
    assert frame.enu_to_utm(120.0, -45.0) == pytest.approx((e0 + 120.0, n0 - 45.0), abs=1e-9)
    assert frame.utm_to_enu(e0 - 7.0, n0 + 3.5) == pytest.approx((-7.0, 3.5), abs=1e-9)


def test_exception_zones_are_not_used():
    # Bergen lies in the widened zone 32V (central meridian 9 E); the frame uses the
    # regular zone 31 (central meridian 3 E) to stay within 3 degrees of it.
    assert LocalFrame(60.39, 5.32).utm_zone == (31, "V")
    assert LocalFrame(78.0, 9.5).utm_zone == (32, "X")
    assert [regular_utm_zone(lon) for lon in (-180.0, -177.0, -0.0001, 0.0, 5.999, 6.0, 180.0)] == [
        1,
        1,
        30,
        31,
        31,
        32,
        1,
    ]


def test_points_across_the_zone_boundary_stay_in_homes_zone():
    frame = LocalFrame(38.0, -6.0005)  # zone 29, 44 m west of the boundary with zone 30
    assert frame.utm_zone == (29, "S")
    lat, lon = frame.enu_to_latlon(400.0, 0.0)
    assert lon > -6.0  # the point is in zone 30 ...
    assert frame.latlon_to_enu(lat, lon) == pytest.approx((400.0, 0.0), abs=1e-3)  # ... still exact


def test_enu_axes_point_east_and_north():
    frame = LocalFrame(*PAPER_HOME)
    lat0, lon0 = PAPER_HOME
    lat_n, lon_n = frame.enu_to_latlon(0.0, 450.0)
    lat_e, lon_e = frame.enu_to_latlon(450.0, 0.0)
    m_per_deg_lat = 111_030.0  # WGS84 meridian radius of curvature at 38.66 N, per degree
    m_per_deg_lon = 111_320.0 * math.cos(math.radians(lat0))
    assert (lat_n - lat0) * m_per_deg_lat == pytest.approx(450.0, rel=2e-3)
    assert (lon_e - lon0) * m_per_deg_lon == pytest.approx(450.0, rel=2e-3)
    # Grid north is the convergence (here -0.127 deg) clockwise of true north.
    gamma = frame.convergence_rad
    assert (lon_n - lon0) * m_per_deg_lon == pytest.approx(450.0 * math.sin(gamma), rel=1e-2)
    # Going east, the parallel also curves poleward away from the straight grid line.
    sag_m = 450.0**2 * math.tan(math.radians(lat0)) / (2 * 6_371_000.0)
    expected = -450.0 * math.sin(gamma) - sag_m
    assert (lat_e - lat0) * m_per_deg_lat == pytest.approx(expected, rel=1e-2)


@pytest.mark.parametrize(
    ("lat", "lon"), [(38.6606, -9.2034), (40.0, -6.0001), (-40.0, -6.0001), (60.39, 5.32)]
)
def test_convergence_matches_the_spherical_formula(lat, lon):
    frame = LocalFrame(lat, lon)
    central = -183.0 + 6.0 * frame.utm_zone[0]
    expected = math.atan(math.tan(math.radians(lon - central)) * math.sin(math.radians(lat)))
    assert frame.convergence_rad == pytest.approx(expected, abs=2e-5)
    # A point due true north of home has ENU yaw 90 deg + convergence.
    x, y = frame.latlon_to_enu(lat + 0.003, lon)
    assert math.atan2(y, x) == pytest.approx(math.pi / 2 + frame.convergence_rad, abs=1e-5)


# --------------------------------------------------------------------------- the grid


def test_paper_grid_is_centred_on_home():
    grid = GridSpec()
    assert grid.shape == (30, 30) and grid.home_cell == (15, 15)
    assert grid.extent_m == (-465.0, 435.0, -465.0, 435.0)
    assert grid.cell_to_enu(15, 15) == (0.0, 0.0)
    assert grid.cell_to_enu(0, 29) == (-450.0, 420.0)
    odd = GridSpec(5, 3, 10.0)
    assert odd.extent_m == (-25.0, 25.0, -15.0, 15.0) and odd.home_cell == (2, 1)


def test_cell_enu_round_trip_over_every_cell():
    grid = GridSpec(30, 20, 30.0)
    x, y = grid.cell_centres()
    for i in range(grid.n):
        for j in range(grid.m):
            assert grid.cell_to_enu(i, j) == (x[i, j], y[i, j])
            assert grid.enu_to_cell(x[i, j], y[i, j]) == (i, j)
            # Anywhere inside the cell's square maps to it.
            assert grid.enu_to_cell(x[i, j] + 14.9, y[i, j] - 14.9) == (i, j)
            assert grid.enu_to_cell(x[i, j] - 15.0, y[i, j] - 15.0) == (i, j)  # lower-left edge
    fi, fj = grid.enu_to_cell_float(x, y)
    ii, jj = np.meshgrid(np.arange(30), np.arange(20), indexing="ij")
    assert np.array_equal(fi, ii) and np.array_equal(fj, jj)


def test_points_outside_the_grid_are_none_not_clamped():
    grid = GridSpec()
    x0, x1, y0, y1 = grid.extent_m
    assert grid.enu_to_cell(x0, y0) == (0, 0)
    assert grid.enu_to_cell(x1 - 1e-9, y1 - 1e-9) == (29, 29)
    for point in [(x1, 0.0), (0.0, y1), (x0 - 1e-6, 0.0), (0.0, y0 - 0.01), (5000.0, -5000.0)]:
        assert grid.enu_to_cell(*point) is None
        assert grid.contains(*point) is False
    # Continuous coordinates are not clamped either.
    assert grid.enu_to_cell_float(-1000.0, 600.0) == pytest.approx((15 - 1000 / 30, 15 + 20.0))
    inside = grid.contains(np.array([0.0, x1, -465.0]), np.array([0.0, 0.0, 434.9]))
    assert inside.tolist() == [True, False, True]
    assert grid.has_cell(29, 0) and not grid.has_cell(30, 0) and not grid.has_cell(0, -1)


def test_cell_size_from_the_camera_footprint():
    camera = downward_camera()
    w, h = camera.footprint_m(30.0)
    assert (w, h) == pytest.approx((33.0, 24.7), abs=0.2)  # the paper's 33 m x 25 m
    assert cell_size_from_camera(camera, 30.0) == 25.0  # the footprint's short side
    # Generally: the nearest multiple of 5 m to the footprint's short side.
    for altitude in (10.0, 20.0, 45.0, 60.0, 100.0):
        side = min(camera.footprint_m(altitude))
        cell = cell_size_from_camera(camera, altitude)
        assert cell % 5 == 0 and abs(cell - side) <= 2.5
    assert grid_from_params(SearchParams()) == GridSpec(30, 30, 25.0)
    # GridSpec() is the paper's grid: SearchParams' 30 x 30 cells of 900 m^2.
    assert GridSpec() == GridSpec(SearchParams().grid_n, SearchParams().grid_m, 30.0)
    assert GridSpec().cell_m ** 2 == 900.0 and GridSpec().shape == (30, 30)
    assert grid_from_params(SearchParams(grid_n=8, grid_m=6, cell_m=12.5)) == GridSpec(8, 6, 12.5)
    assert grid_from_params(SearchParams(), altitude_m=60.0).cell_m == cell_size_from_camera(
        camera, 60.0
    )


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: GridSpec(0, 30), "n must be an integer >= 1, got 0"),
        (lambda: GridSpec(30, 0), "m must be an integer >= 1, got 0"),
        (lambda: GridSpec(2.5, 30), "n must be an integer >= 1, got 2.5"),
        (lambda: GridSpec(True, 30), "n must be an integer >= 1, got True"),
        (lambda: GridSpec(30, 30, 0.0), "cell_m must be a finite number > 0, got 0.0"),
        (lambda: GridSpec(30, 30, math.nan), "cell_m must be a finite number > 0, got nan"),
        (lambda: GridSpec(30, 30, "30"), "cell_m must be a finite number > 0, got '30'"),
        (
            lambda: LocalFrame(85.0, 0.0),
            "home_lat_deg must be in [-80, 84] (the UTM domain), got 85.0",
        ),
        (
            lambda: LocalFrame(math.nan, 0.0),
            "home_lat_deg must be in [-80, 84] (the UTM domain), got nan",
        ),
        (lambda: LocalFrame(0.0, 181.0), "home_lon_deg must be in [-180, 180], got 181.0"),
        (lambda: GridSpec().enu_to_cell(math.nan, 0.0), "x_m must be finite, got nan"),
        (lambda: GridSpec().contains(0.0, math.inf), "y_m must be finite, got inf"),
        (
            lambda: GridSpec().enu_to_cell("a", 0.0),
            "x_m must be a number or an array of numbers, got 'a'",
        ),
        (
            lambda: LocalFrame(*PAPER_HOME).enu_to_latlon(math.nan, 0.0),
            "x_m must be finite, got nan",
        ),
        (
            lambda: LocalFrame(*PAPER_HOME).enu_to_latlon(0.0, -math.inf),
            "y_m must be finite, got -inf",
        ),
        (
            lambda: LocalFrame(*PAPER_HOME).latlon_to_enu(95.0, 0.0),
            "lat_deg must be in [-80, 84] (the UTM domain), got 95.0",
        ),
        (
            lambda: LocalFrame(*PAPER_HOME).latlon_to_enu(38.0, -190.0),
            "lon_deg must be in [-180, 180], got -190.0",
        ),
        (
            lambda: LocalFrame(*PAPER_HOME).utm_to_latlon(500000.0, math.nan),
            "northing_m must be finite, got nan",
        ),
    ],
)
def test_bad_input_names_the_argument_and_value(build, message):
    with pytest.raises(ValueError) as info:
        build()
    assert str(info.value) == message


def test_one_pixel_grounds_bit_for_bit_as_an_array_of_pixels():
    # The nadir camera's single-pixel shortcut (the objects' ground points) against the
    # general path, which a list of points takes.
    cam = downward_camera()
    rng = np.random.default_rng(9)
    for _ in range(300):
        u, v = rng.uniform(-50.0, 700.0), rng.uniform(-50.0, 530.0)
        kw = dict(
            altitude_m=float(rng.uniform(0.5, 60.0)),
            position_enu=rng.uniform(-500.0, 500.0, 3),
            yaw_rad=float(rng.uniform(-7.0, 7.0)),
        )
        want = cam.pixel_to_ground([[u, v]], **kw)
        for pixel in (np.array([u, v]), np.array([[u, v]])):
            got = cam.pixel_to_ground(pixel, **kw)
            assert got.shape == (1, 2) and got.tolist() == want.tolist()
        # and it is the inverse of ground_to_pixel
        back = cam.ground_to_pixel(
            want,
            altitude_m=kw["altitude_m"],
            position_enu=kw["position_enu"][:2],
            yaw_rad=kw["yaw_rad"],
        )
        assert back[0] == pytest.approx((u, v), abs=1e-6)
    with pytest.raises(ValueError, match=r"pixels must be finite, got \[\[nan, 1.0\]\]"):
        cam.pixel_to_ground(np.array([math.nan, 1.0]), altitude_m=10.0)
