"""Geodesy and the search grid: local ENU <-> grid cell <-> UTM <-> WGS84 latitude/longitude.

The local frame's origin is the helipad's position at takeoff (``home``). Its x and y
axes are the UTM grid axes of home's zone (easting, northing), so ENU metres are UTM
metres shifted to home; they differ from true east/north only by the meridian
convergence (a fraction of a degree near a zone's central meridian). Every conversion
is forced into home's zone, so points across a zone boundary stay consistent.

Home's zone is the regular 6-degree zone of its longitude. The widened exception zones
of south-west Norway (32V) and Svalbard (31X-37X) are not used: they put home up to 6
degrees from the central meridian, where the ``utm`` package's series lose millimetres
on a round trip (1.7 mm at Bergen, 26 mm at 56 N 3.5 E). Within a regular zone a
round trip ENU -> lat/lon -> ENU over the grid stays well under 1 mm.

The grid (paper Sec. IV) is ``n x m`` square cells of side ``cell_m``, centred on home
(the paper puts its origin there; the helipad may drift in any direction). Home is the
centre of cell ``(n // 2, m // 2)``, so the last known position is a cell centre; for an
even ``n`` the grid therefore reaches half a cell further west than east (-465 m .. +435 m
for 30 cells of 30 m). Cell ``(i, j)`` is 0-based with ``i`` counting east and ``j``
counting north; maps over the grid are arrays of shape ``(n, m)`` indexed ``[i, j]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import utm

from .camera import PinholeCamera, downward_camera
from .config import PAPER_CELL_M, SearchParams, declaration


def _finite(name: str, value) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number or an array of numbers, got {value!r}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def _is_finite_float(value) -> bool:
    """Whether ``value`` is one finite float (Python's or NumPy's float64)."""
    return isinstance(value, float) and math.isfinite(value)


def _is_number(value) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)


def regular_utm_zone(lon_deg: float) -> int:
    """The regular 6-degree UTM zone (1..60) of a longitude in degrees, no exception zones."""
    lon = (float(lon_deg) + 180.0) % 360.0
    return int(lon // 6.0) % 60 + 1


@dataclass(frozen=True)
class LocalFrame:
    """The ENU frame anchored at ``home`` (latitude, longitude in degrees)."""

    home_lat_deg: float
    home_lon_deg: float

    def __post_init__(self):
        lat, lon = self.home_lat_deg, self.home_lon_deg
        if not (_is_number(lat) and math.isfinite(lat) and -80.0 <= lat <= 84.0):
            raise ValueError(f"home_lat_deg must be in [-80, 84] (the UTM domain), got {lat!r}")
        if not (_is_number(lon) and math.isfinite(lon) and -180.0 <= lon <= 180.0):
            raise ValueError(f"home_lon_deg must be in [-180, 180], got {lon!r}")
        zone = regular_utm_zone(lon)
        letter = utm.latitude_to_zone_letter(lat)
        e, n, _, _ = utm.from_latlon(lat, lon, force_zone_number=zone, force_zone_letter=letter)
        object.__setattr__(self, "_origin", (float(e), float(n)))
        object.__setattr__(self, "_zone", (int(zone), str(letter)))

    @property
    def utm_zone(self) -> tuple[int, str]:
        """Home's UTM zone number (the regular 6-degree zone) and latitude band letter."""
        return self._zone  # type: ignore[attr-defined]

    @property
    def utm_origin(self) -> tuple[float, float]:
        """Home's UTM easting and northing, metres."""
        return self._origin  # type: ignore[attr-defined]

    @property
    def convergence_rad(self) -> float:
        """Meridian convergence at home: the angle from true north to grid (ENU) north, radians.

        Positive when grid north lies clockwise (east) of true north, as east of the
        central meridian in the northern hemisphere. An ENU yaw is a true-east-based
        yaw plus this angle: ``yaw_enu = yaw_true + convergence_rad``.
        """
        step = 1e-4 if self.home_lat_deg < 84.0 - 1e-4 else -1e-4  # degrees of latitude
        e0, n0 = self.utm_origin
        e1, n1 = self.latlon_to_utm(self.home_lat_deg + step, self.home_lon_deg)
        sign = 1.0 if step > 0 else -1.0
        # True north's direction in grid coordinates lies -convergence clockwise of grid north.
        return float(-math.atan2(sign * (float(e1) - e0), sign * (float(n1) - n0)))

    def enu_to_utm(self, x_m, y_m):
        """UTM (easting, northing) metres of ENU points (scalars or arrays), in home's zone."""
        x, y = _finite("x_m", x_m), _finite("y_m", y_m)
        e0, n0 = self.utm_origin
        return e0 + x, n0 + y

    def utm_to_enu(self, easting_m, northing_m):
        """ENU metres of UTM points in home's zone."""
        e, n = _finite("easting_m", easting_m), _finite("northing_m", northing_m)
        e0, n0 = self.utm_origin
        return e - e0, n - n0

    def utm_to_latlon(self, easting_m, northing_m):
        """WGS84 (lat, lon) degrees of UTM points in home's zone."""
        zone, letter = self.utm_zone
        lat, lon = utm.to_latlon(
            _finite("easting_m", easting_m),
            _finite("northing_m", northing_m),
            zone,
            letter,
            strict=False,
        )
        return lat, lon

    def latlon_to_utm(self, lat_deg, lon_deg):
        """UTM (easting, northing) metres in home's zone of WGS84 points."""
        lat, lon = _finite("lat_deg", lat_deg), _finite("lon_deg", lon_deg)
        if np.any((lat < -80.0) | (lat > 84.0)):
            raise ValueError(f"lat_deg must be in [-80, 84] (the UTM domain), got {lat_deg!r}")
        if np.any((lon < -180.0) | (lon > 180.0)):
            raise ValueError(f"lon_deg must be in [-180, 180], got {lon_deg!r}")
        zone, letter = self.utm_zone
        e, n, _, _ = utm.from_latlon(lat, lon, force_zone_number=zone, force_zone_letter=letter)
        return e, n

    def enu_to_latlon(self, x_m, y_m):
        """WGS84 (lat, lon) degrees of ENU points."""
        if _is_finite_float(x_m) and _is_finite_float(y_m):
            # one point: the same conversion without the arrays' checks (bit for bit)
            zone, letter = self.utm_zone
            e0, n0 = self.utm_origin
            return utm.to_latlon(e0 + float(x_m), n0 + float(y_m), zone, letter, strict=False)
        return self.utm_to_latlon(*self.enu_to_utm(x_m, y_m))

    def latlon_to_enu(self, lat_deg, lon_deg):
        """ENU metres of WGS84 points."""
        return self.utm_to_enu(*self.latlon_to_utm(lat_deg, lon_deg))

    def outside_domain(self, x_m, y_m) -> tuple[float, float, float] | None:
        """The first ENU point (x, y, its latitude in degrees) outside the UTM domain
        [-80, 84] degrees of latitude (to 1e-6 degree), or None when every point lies inside."""
        x, y = np.broadcast_arrays(_finite("x_m", x_m), _finite("y_m", y_m))
        lat, _ = self.enu_to_latlon(x.ravel(), y.ravel())
        bad = np.flatnonzero(~((lat >= -80.0 - 1e-6) & (lat <= 84.0 + 1e-6)))
        if bad.size == 0:
            return None
        k = int(bad[0])
        return float(x.ravel()[k]), float(y.ravel()[k]), float(lat[k])

    def box_outside_domain(self, points_xy, margin_m: float = 0.0):
        """:meth:`outside_domain` of the box around ENU points ``(N, 2)`` widened by
        ``margin_m`` metres: its corners and the middles of its edges (latitude is
        monotonic along the grid's northing, so these bound it)."""
        pts = _finite("points_xy", points_xy).reshape(-1, 2)
        lo, hi = pts.min(axis=0) - margin_m, pts.max(axis=0) + margin_m
        xs = np.array([lo[0], (lo[0] + hi[0]) / 2, hi[0]])
        ys = np.array([lo[1], (lo[1] + hi[1]) / 2, hi[1]])
        return self.outside_domain(*np.meshgrid(xs, ys))


def sun_direction_enu(elevation_deg: float, azimuth_deg: float) -> np.ndarray:
    """Unit ENU vector (3,) towards the sun from its elevation and compass azimuth, in degrees.

    The azimuth is a compass bearing, clockwise from north: 90 deg is east.
    """
    el, az = math.radians(elevation_deg), math.radians(azimuth_deg)
    return np.array([math.cos(el) * math.sin(az), math.cos(el) * math.cos(az), math.sin(el)])


def cell_size_from_camera(camera: PinholeCamera, altitude_m: float) -> float:
    """Cell side (metres) from the nadir camera's footprint at the search altitude.

    The paper's cells (900 m^2) are "about the footprint" (33 m x 25 m at 30 m). Cells that
    large leave strips between vantage points that no hover sees (5 m between rows of 30 m
    cells under a 25 m footprint), and a 3 m ASV parked in one is never wholly in view.
    The cell side is therefore the footprint's short side, rounded to the nearest 5 m
    (25 m for the paper's camera at a_h = 30 m), and never below 5 m; with the UAV's yaw
    along a grid axis (``MissionParams.search_yaw``) consecutive views then touch.
    """
    w, h = camera.footprint_m(altitude_m)
    return float(max(5.0, 5.0 * round(min(w, h) / 5.0)))


@dataclass(frozen=True)
class GridSpec:
    """An ``n x m`` grid of square cells of side ``cell_m`` metres, centred on the ENU origin.

    The defaults are the paper's grid (Sec. VII): ``SearchParams``' ``grid_n`` x ``grid_m``
    cells of :data:`~saliency_landing.config.PAPER_CELL_M` (900 m^2).
    """

    n: int = declaration(SearchParams, "grid_n").default
    m: int = declaration(SearchParams, "grid_m").default
    cell_m: float = PAPER_CELL_M

    def __post_init__(self):
        for name in ("n", "m"):
            v = getattr(self, name)
            if not (isinstance(v, int | np.integer) and not isinstance(v, bool) and v >= 1):
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        if not (_is_number(self.cell_m) and math.isfinite(self.cell_m) and self.cell_m > 0):
            raise ValueError(f"cell_m must be a finite number > 0, got {self.cell_m!r}")

    @property
    def shape(self) -> tuple[int, int]:
        """``(n, m)``: the shape of a per-cell map indexed ``[i, j]`` (i east, j north)."""
        return (int(self.n), int(self.m))

    @property
    def extent_m(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the grid's outer edges, ENU metres."""
        c = self.cell_m
        x0, y0 = -(self.n // 2 + 0.5) * c, -(self.m // 2 + 0.5) * c
        return (x0, x0 + self.n * c, y0, y0 + self.m * c)

    def cell_to_enu(self, i, j):
        """ENU centre (x, y) metres of cell(s) ``(i, j)`` (indices outside the grid extrapolate)."""
        i, j = np.asarray(i, dtype=np.float64), np.asarray(j, dtype=np.float64)
        x = (i - self.n // 2) * self.cell_m
        y = (j - self.m // 2) * self.cell_m
        if x.ndim == 0:
            return float(x), float(y)
        return x, y

    def enu_to_cell_float(self, x_m, y_m):
        """Continuous cell coordinates of ENU points (cell centres at integers), unclamped."""
        x, y = _finite("x_m", x_m), _finite("y_m", y_m)
        return x / self.cell_m + self.n // 2, y / self.cell_m + self.m // 2

    def contains(self, x_m, y_m) -> bool | np.ndarray:
        """Whether ENU points lie inside the grid's outer edges."""
        x0, x1, y0, y1 = self.extent_m
        x, y = _finite("x_m", x_m), _finite("y_m", y_m)
        inside = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
        return bool(inside) if inside.ndim == 0 else inside

    def enu_to_cell(self, x_m: float, y_m: float) -> tuple[int, int] | None:
        """The cell ``(i, j)`` holding an ENU point (m), or ``None`` outside the grid."""
        if not self.contains(x_m, y_m):
            return None
        fi, fj = self.enu_to_cell_float(x_m, y_m)
        i = min(max(math.floor(float(fi) + 0.5), 0), self.n - 1)
        j = min(max(math.floor(float(fj) + 0.5), 0), self.m - 1)
        return i, j

    def cell_centres(self) -> tuple[np.ndarray, np.ndarray]:
        """ENU x and y of every cell centre, arrays of shape ``(n, m)``."""
        ii, jj = np.meshgrid(np.arange(self.n), np.arange(self.m), indexing="ij")
        return self.cell_to_enu(ii, jj)

    @property
    def home_cell(self) -> tuple[int, int]:
        """The cell whose centre is the ENU origin (home): ``(n // 2, m // 2)``."""
        return (int(self.n) // 2, int(self.m) // 2)

    def has_cell(self, i: int, j: int) -> bool:
        """Whether ``(i, j)`` indexes a cell of the grid (``0 <= i < n`` and ``0 <= j < m``)."""
        return 0 <= i < self.n and 0 <= j < self.m


def grid_from_params(
    params: SearchParams, *, camera: PinholeCamera | None = None, altitude_m: float = 30.0
) -> GridSpec:
    """The search grid of ``params`` (``grid_n`` x ``grid_m`` cells, paper Sec. IV).

    ``params.cell_m = 0`` derives the cell side from ``camera``'s footprint at the search
    altitude ``altitude_m`` (a_h, metres) with :func:`cell_size_from_camera`; the default
    camera is :func:`~saliency_landing.camera.downward_camera`, which gives 25 m cells at
    30 m.
    """
    cell_m = float(params.cell_m)
    if cell_m == 0.0:
        cell_m = cell_size_from_camera(
            camera if camera is not None else downward_camera(), altitude_m
        )
    return GridSpec(int(params.grid_n), int(params.grid_m), cell_m)
