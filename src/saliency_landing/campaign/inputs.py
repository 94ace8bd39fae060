"""What a scenario and parameters must agree on before a mission flies: checked at load time."""

from __future__ import annotations

from typing import Any

from ..camera import PinholeCamera
from ..config import Params
from ..errors import ConfigError
from ..geo import LocalFrame, grid_from_params


def check_inputs(scenario: Any, params: Params, *, camera: PinholeCamera | None = None) -> None:
    """:class:`ConfigError` naming the parameter when ``params`` cannot fly ``scenario``.

    - The search grid (``search.grid_n`` x ``grid_m`` cells, their side from ``camera`` at
      ``mission.a_h`` when ``search.cell_m = 0``) lies in the UTM domain around home
      (latitudes [-80, 84]), where :class:`~..geo.LocalFrame` converts positions.
    - ``[marker]`` names the marker the scenario's UAV carries (``uav.marker_dictionary``,
      ``uav.marker_size_m``, ``uav.marker_id``; ``marker_id = -1`` takes any): the station
      reads that marker with these settings, and another dictionary or size would never
      see it or misjudge its range.
    """
    sp = params.search
    grid = grid_from_params(sp, camera=camera, altitude_m=params.mission.a_h)
    x0, x1, y0, y1 = grid.extent_m
    frame = LocalFrame(scenario.home.lat, scenario.home.lon)
    bad = frame.box_outside_domain([(x0, y0), (x1, y1)])
    if bad is not None:
        raise ConfigError(
            f"search.grid_n = {sp.grid_n}: the search grid ({grid.n} x {grid.m} cells of "
            f"{grid.cell_m:g} m) reaches latitude {bad[2]:.4f} at ENU ({bad[0]:.0f}, "
            f"{bad[1]:.0f}) m from home.lat = {scenario.home.lat:g}, outside the UTM domain "
            "[-80, 84]; shrink the grid or move home"
        )
    _check_marker(scenario.uav, params)


def _check_marker(uav: Any, params: Params) -> None:
    """:class:`ConfigError` unless ``params.marker`` describes the UAV's marker."""
    mk = params.marker
    pairs = [
        ("dictionary", mk.dictionary, "marker_dictionary", uav.marker_dictionary),
        ("size_m", mk.size_m, "marker_size_m", uav.marker_size_m),
    ]
    if mk.marker_id >= 0:
        pairs.append(("marker_id", mk.marker_id, "marker_id", uav.marker_id))
    for key, value, uav_key, uav_value in pairs:
        if value != uav_value:
            raise ConfigError(
                f"marker.{key} = {value!r}: the scenario's UAV carries a marker with "
                f"uav.{uav_key} = {uav_value!r}; set them alike (the station reads the "
                "UAV's marker with the [marker] settings)"
            )
