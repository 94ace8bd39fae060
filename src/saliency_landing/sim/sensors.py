"""Navigation sensors: what the autopilots report, built from the truth plus their errors.

The controller and the station only ever see :class:`~..interfaces.ports.VehicleState`
and :class:`~..interfaces.ports.AsvState` built here, never the truth.

* **GPS / navigation estimate** (per horizontal axis): white noise plus a first-order
  Gauss-Markov bias ``b <- b phi + sigma sqrt(1 - phi^2) n``, ``phi = exp(-dt / tau)``
  (exact, so the statistics do not depend on the step), started from its stationary
  distribution, plus the scripted glitches and walks of :class:`~.faults.FaultInjector`.
* **Barometric altitude** (the vertical estimate): white noise plus a Gauss-Markov drift.
* **Range finder** (``altitude_agl_m``): distance to the surface below (deck or water) with
  noise growing with range; beyond ``range_max_m`` the autopilot falls back to the baro
  altitude above the datum.
* **Compass** heading and velocity with white noise.
Latitude/longitude come from the ENU estimate through :class:`~..geo.LocalFrame`, converted
when a reader first asks for them. Each vehicle's draws come from its own Generator in the
order of the steps (:class:`~.dynamics.NormalStream`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import param, validate
from ..geo import LocalFrame
from ..interfaces.ports import AsvState, VehicleState
from .dynamics import NormalStream, wrap_angle


@dataclass(frozen=True)
class SensorParams:
    """Error model of one vehicle's navigation sensors (typical GNSS + baro + lidar + compass)."""

    gps_noise_std_m: float = param(
        0.1, ge=0, unit="m", doc="white noise of the fused horizontal estimate, per axis"
    )
    gps_bias_std_m: float = param(
        0.7, ge=0, unit="m", doc="stationary std of the wandering bias, per axis"
    )
    gps_bias_tau_s: float = param(300.0, gt=0, unit="s", doc="correlation time of the bias")
    baro_noise_std_m: float = param(
        0.05, ge=0, unit="m", doc="white noise of the vertical estimate"
    )
    baro_bias_std_m: float = param(0.3, ge=0, unit="m", doc="stationary std of the baro drift")
    baro_bias_tau_s: float = param(300.0, gt=0, unit="s", doc="correlation time of the baro drift")
    velocity_noise_std_mps: float = param(
        0.05, ge=0, unit="m/s", doc="white noise of the velocity, per axis"
    )
    heading_noise_std_rad: float = param(
        math.radians(1.0), ge=0, unit="rad", doc="white noise of the compass heading"
    )
    attitude_noise_std_rad: float = param(
        math.radians(0.2), ge=0, unit="rad", doc="white noise of the IMU roll and pitch"
    )
    range_max_m: float = param(40.0, gt=0, unit="m", doc="range finder limit")
    range_noise_std_m: float = param(0.02, ge=0, unit="m", doc="range finder noise at zero range")
    range_noise_fraction: float = param(
        0.005, ge=0, unit="m/m", doc="extra range noise per metre of range"
    )

    def __post_init__(self):
        validate(self)


class _Geodetic:
    """``lat_deg`` or ``lon_deg`` of a sensed state: WGS84 degrees of its ENU estimate,
    converted through its :class:`LocalFrame` when first read and then kept in the instance
    (a non-data descriptor, so the kept value wins)."""

    def __set_name__(self, owner, name: str) -> None:
        self._name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        d = obj.__dict__
        frame, x, y = d.pop("_enu_xy")
        lat, lon = frame.enu_to_latlon(x, y)
        d["lat_deg"], d["lon_deg"] = float(lat), float(lon)
        return d[self._name]


class _SensedVehicleState(VehicleState):
    """A :class:`VehicleState` whose ``lat_deg``/``lon_deg`` are converted when first read."""

    lat_deg = _Geodetic()
    lon_deg = _Geodetic()


class _SensedAsvState(AsvState):
    """An :class:`AsvState` whose ``lat_deg``/``lon_deg`` are converted when first read."""

    lat_deg = _Geodetic()
    lon_deg = _Geodetic()


def _sensed(cls, frame: LocalFrame, x: float, y: float, **fields):
    """A ``cls`` state of ``fields`` at ENU ``(x, y)`` m, its latitude and longitude unread."""
    state = object.__new__(cls)
    state.__dict__.update(fields, _enu_xy=(frame, x, y))
    return state


class _Navigation:
    """Shared GPS error process of one vehicle (bias state and one Generator's normals)."""

    def __init__(self, params: SensorParams, rng: np.random.Generator, glitch=None):
        self.params = params
        self._glitch = glitch
        b = rng.standard_normal(3)
        self._bias = [
            float(b[0]) * params.gps_bias_std_m,
            float(b[1]) * params.gps_bias_std_m,
            float(b[2]) * params.baro_bias_std_m,
        ]
        #: the Generator's later draws, shared with the sensors that own it
        self.normals = NormalStream(rng)
        self._decay: tuple[float, tuple[tuple[float, float], ...]] | None = None

    def _decay_over(self, dt: float) -> tuple[tuple[float, float], ...]:
        """Per axis (phi, sigma sqrt(1 - phi^2)) over ``dt`` s, kept for the last ``dt``."""
        last = self._decay
        if last is not None and last[0] == dt:
            return last[1]
        prm = self.params
        out = []
        for sigma, tau in (
            (prm.gps_bias_std_m, prm.gps_bias_tau_s),
            (prm.gps_bias_std_m, prm.gps_bias_tau_s),
            (prm.baro_bias_std_m, prm.baro_bias_tau_s),
        ):
            phi = math.exp(-dt / tau)
            out.append((phi, sigma * math.sqrt(1.0 - phi * phi)))
        self._decay = (dt, tuple(out))
        return self._decay[1]

    def advance(self, dt: float) -> None:
        """Advance the bias processes by ``dt`` seconds."""
        if not (math.isfinite(dt) and dt >= 0):
            raise ValueError(f"dt must be a finite number >= 0, got {dt!r}")
        n = self.normals.take(3)
        b = self._bias
        for k, (phi, q) in enumerate(self._decay_over(dt)):
            b[k] = b[k] * phi + q * n[k]

    @property
    def bias_enu(self) -> np.ndarray:
        """The current bias (3,) m, glitches excluded."""
        return np.array(self._bias)

    def sample_error(self, t: float) -> tuple[float, float, float]:
        """One sample of the position-estimate error (east, north, up) m: bias + noise + glitch."""
        prm = self.params
        n0, n1, n2 = self.normals.take(3)
        ex = self._bias[0] + prm.gps_noise_std_m * n0
        ey = self._bias[1] + prm.gps_noise_std_m * n1
        ez = self._bias[2] + prm.baro_noise_std_m * n2
        if self._glitch is not None:
            gx, gy = self._glitch(t)
            ex += gx
            ey += gy
        return ex, ey, ez


class UavSensors:
    """The UAV autopilot's estimates: GPS/baro position, velocity, compass, range finder.

    ``glitch`` maps time to a horizontal GPS error (m), e.g. ``FaultInjector.gps_glitch_offset``.
    Call :meth:`advance` once per step, then :meth:`measure`; :attr:`nav_error_enu` is the
    error of the last measurement, which the autopilot's position loop acts on.
    """

    def __init__(
        self,
        frame: LocalFrame,
        rng: np.random.Generator,
        params: SensorParams | None = None,
        *,
        glitch=None,
    ):
        self.frame = frame
        self.params = params if params is not None else SensorParams()
        self._nav = _Navigation(self.params, rng, glitch)
        self.nav_error_enu = (0.0, 0.0, 0.0)

    def advance(self, dt: float) -> None:
        """Let the sensor biases wander for ``dt`` seconds."""
        self._nav.advance(dt)

    @property
    def bias_enu(self) -> np.ndarray:
        """The current GPS (east, north) and baro (up) bias (3,) float64, m, glitches excluded."""
        return self._nav.bias_enu

    def measure(
        self,
        t: float,
        position_enu,
        velocity_enu,
        yaw_rad: float,
        height_above_surface_m: float,
        *,
        armed: bool,
        landed: bool,
        battery_fraction: float,
        wind_enu_mps: tuple[float, float] | None = None,
    ) -> VehicleState:
        """The :class:`VehicleState` the autopilot reports at ``t`` for the true state given.

        ``position_enu`` (3,) m and ``velocity_enu`` (3,) m/s are true; ``height_above_surface_m``
        is the true distance from the UAV's underside to the surface below it.
        """
        prm = self.params
        ex, ey, ez = self._nav.sample_error(t)
        self.nav_error_enu = (ex, ey, ez)
        n = self._nav.normals.take(5)
        x = float(position_enu[0]) + ex
        y = float(position_enu[1]) + ey
        z = float(position_enu[2]) + ez
        sv = prm.velocity_noise_std_mps
        vel = np.array(
            [
                float(velocity_enu[0]) + sv * n[0],
                float(velocity_enu[1]) + sv * n[1],
                float(velocity_enu[2]) + sv * n[2],
            ]
        )
        yaw = wrap_angle(float(yaw_rad) + prm.heading_noise_std_rad * n[3])
        d = float(height_above_surface_m)
        if d <= prm.range_max_m:
            sigma = prm.range_noise_std_m + prm.range_noise_fraction * max(d, 0.0)
            agl = max(0.0, d + sigma * n[4])
        else:  # out of range: baro altitude above the datum
            agl = z
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"position estimate must be finite, got {(x, y)!r}")
        return _sensed(
            _SensedVehicleState,
            self.frame,
            x,
            y,
            time_s=float(t),
            position_enu_m=np.array([x, y, z]),
            velocity_enu_mps=vel,
            yaw_rad=yaw,
            altitude_agl_m=agl,
            armed=bool(armed),
            landed=bool(landed),
            battery_fraction=float(battery_fraction),
            wind_enu_mps=None
            if wind_enu_mps is None
            else (float(wind_enu_mps[0]), float(wind_enu_mps[1])),
        )


class AsvSensors:
    """The ASV's own GPS (at the helipad centre) and compass, for its :class:`AsvState`."""

    def __init__(
        self, frame: LocalFrame, rng: np.random.Generator, params: SensorParams | None = None
    ):
        self.frame = frame
        self.params = params if params is not None else SensorParams()
        self._nav = _Navigation(self.params, rng)

    def advance(self, dt: float) -> None:
        """Let the GPS bias wander for ``dt`` seconds."""
        self._nav.advance(dt)

    @property
    def bias_enu(self) -> np.ndarray:
        """The current GPS (east, north) and baro (up) bias (3,) float64, m, glitches excluded."""
        return self._nav.bias_enu

    def measure(
        self,
        t: float,
        helipad_xy,
        heading_rad: float,
        velocity_enu,
        roll_rad: float = 0.0,
        pitch_rad: float = 0.0,
    ) -> AsvState:
        """The :class:`AsvState` at ``t`` from the true helipad position (2,) m, heading (rad),
        velocity (2,) m/s and deck roll/pitch (rad, deck x bow, y port, R = Rz Ry Rx)."""
        prm = self.params
        ex, ey, _ = self._nav.sample_error(t)
        n = self._nav.normals.take(5)
        x, y = float(helipad_xy[0]) + ex, float(helipad_xy[1]) + ey
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"position estimate must be finite, got {(x, y)!r}")
        sv = prm.velocity_noise_std_mps
        vel = np.array([float(velocity_enu[0]) + sv * n[0], float(velocity_enu[1]) + sv * n[1]])
        return _sensed(
            _SensedAsvState,
            self.frame,
            x,
            y,
            time_s=float(t),
            heading_rad=wrap_angle(float(heading_rad) + prm.heading_noise_std_rad * n[2]),
            velocity_enu_mps=vel,
            roll_rad=float(roll_rad) + prm.attitude_noise_std_rad * n[3],
            pitch_rad=float(pitch_rad) + prm.attitude_noise_std_rad * n[4],
        )
