"""UAV dynamics at the autopilot level: setpoint tracking, wind, tilt, battery, touchdown.

The model stands in for a PX4/ArduPilot multirotor flying offboard/guided setpoints. It is
not a rigid-body simulation; it reproduces what the mission controller can observe of one:

* **Position loop** (P): ``v_sp = k_p (p_sp - p_est) + v_ff``, limited horizontally to the
  command's ``max_speed_mps`` (or ``max_speed_xy_mps``) and vertically to the climb and
  descent limits. It acts on the autopilot's *estimate* ``p_est = p + nav_error`` (GPS bias,
  glitches), so a GPS error moves the real vehicle, as it does in the field.
* **Velocity loop**: a first-order response ``dv/dt = (v_sp - v) / tau`` with an
  acceleration limit; the loop compensates the rotor drag of its own motion and an
  estimate of the external (wind) acceleration that converges with ``disturbance_tau_s``
  (the role of PX4's velocity integrator). Unsaturated and in still air, position follows
  ``tau p'' + p' + k_p p = k_p p_sp``: with ``k_p tau = 1/4`` (the defaults) it is critically
  damped with ``omega = 2 k_p`` and a 5 % settling time of 4.744 / omega = 2.37 s.
* **Plant**: thrust acceleration plus linear rotor drag on the air-relative velocity,
  ``dv/dt = a_thrust - c_d (v - w)``; the wind ``w`` comes from :class:`WindModel`
  (mean + Ornstein-Uhlenbeck gusts + fault spikes). Tilt is the direction of the thrust
  vector ``(a_x, a_y, a_z + g)``, limited to ``max_tilt_rad``.
* **Yaw**: P on the wrapped yaw error with a rate limit.
* **Motors cut** (DISARM or empty battery): free fall with drag, horizontal velocity kept.
* **Battery**: ``battery_fraction = 1 - airborne time / endurance`` (the scenario's
  ``duration_s``); at 0 the motors stop.

Contact with the surface (riding a deck, touchdown) is :mod:`.contact`'s.

Attitude convention: ``rpy = (roll, pitch, yaw)`` with body axes x forward (heading),
y left, z up and ``R_body_to_world = Rz(yaw) Ry(pitch) Rx(roll)`` (:func:`~.world.rotation_rpy`);
accelerating forward tilts the nose down, which is a *positive* pitch in this FLU frame.
The vehicle's position is the centre of its underside (feet plane), where the marker is.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..config import check, check_nonnegative, check_positive, param, validate
from ..interfaces.ports import AutopilotCommand, CommandKind

GRAVITY_MPS2 = 9.80665


@dataclass(frozen=True)
class MultirotorParams:
    """Autopilot-level multirotor model (defaults near PX4's multicopter position controller)."""

    position_gain_xy: float = param(
        1.0, gt=0, unit="1/s", doc="P gain of the horizontal position loop (MPC_XY_P)"
    )
    position_gain_z: float = param(
        1.0, gt=0, unit="1/s", doc="P gain of the vertical position loop (MPC_Z_P)"
    )
    velocity_tau_s: float = param(0.25, gt=0, unit="s", doc="first-order lag of the velocity loop")
    max_speed_xy_mps: float = param(
        8.0, gt=0, unit="m/s", doc="horizontal limit when a command gives none"
    )
    max_climb_mps: float = param(3.0, gt=0, unit="m/s", doc="climb limit (MPC_Z_VEL_MAX_UP)")
    max_descent_mps: float = param(1.5, gt=0, unit="m/s", doc="descent limit (MPC_Z_VEL_MAX_DN)")
    max_accel_xy_mps2: float = param(
        3.0, gt=0, unit="m/s^2", doc="horizontal acceleration limit (MPC_ACC_HOR)"
    )
    max_accel_up_mps2: float = param(4.0, gt=0, unit="m/s^2", doc="upward acceleration limit")
    max_accel_down_mps2: float = param(
        3.0, gt=0, unit="m/s^2", doc="downward acceleration limit, < g"
    )
    max_tilt_rad: float = param(
        math.radians(35.0),
        gt=0,
        lt=math.pi / 2,
        expect="must be in (0, pi/2)",
        unit="rad",
        doc="limit of the thrust vector's tilt",
    )
    yaw_gain: float = param(2.0, gt=0, unit="1/s", doc="P gain on the yaw error")
    max_yaw_rate_rps: float = param(
        math.radians(45.0), gt=0, unit="rad/s", doc="yaw rate limit (MPC_YAWRAUTO_MAX)"
    )
    drag_xy_per_s: float = param(
        0.35, ge=0, unit="1/s", doc="linear rotor drag on the horizontal airspeed"
    )
    drag_z_per_s: float = param(0.5, ge=0, unit="1/s", doc="linear drag on the vertical speed")
    disturbance_tau_s: float = param(
        1.0, ge=0, unit="s", doc="convergence of the wind-acceleration estimate; 0 = none"
    )
    takeoff_speed_mps: float = param(
        0.2, ge=0, unit="m/s", doc="a landed vehicle lifts off above this climb setpoint"
    )
    takeoff_clearance_m: float = param(
        0.2, ge=0, unit="m", doc="touchdowns count once the feet have been this high"
    )
    crash_speed_mps: float = param(
        4.0, gt=0, unit="m/s", doc="touchdown sink rate above which the landing is a crash"
    )
    max_substep_s: float = param(
        0.02, gt=0, unit="s", doc="integration step (a control tick is split into these)"
    )

    def __post_init__(self):
        validate(self)
        check(
            self.max_accel_down_mps2 < GRAVITY_MPS2,
            "max_accel_down_mps2",
            self.max_accel_down_mps2,
            f"must be < g = {GRAVITY_MPS2}",
        )

    def settling_time_s(self, band: float = 0.05) -> float:
        """Time for an unsaturated position step to stay within ``band`` of its size (s).

        Solves the closed loop ``tau p'' + p' + k_p p = k_p p_sp`` (horizontal gain) for the
        last instant at which the error equals ``band``.
        """
        check(0 < band < 1, "band", band, "must be in (0, 1)")
        return _settling_time(self.position_gain_xy, self.velocity_tau_s, band)


def _step_error(k: float, tau: float, t: float) -> float:
    """Normalised error e(t) = 1 - p(t)/p_sp of ``tau p'' + p' + k p = k p_sp`` from rest."""
    disc = 1.0 - 4.0 * k * tau
    if abs(disc) < 1e-12:  # critically damped
        w = 1.0 / (2.0 * tau)
        return (1.0 + w * t) * math.exp(-w * t)
    if disc > 0:  # two real poles s1, s2 < 0
        r = math.sqrt(disc)
        s1, s2 = (-1.0 + r) / (2 * tau), (-1.0 - r) / (2 * tau)
        return (s2 * math.exp(s1 * t) - s1 * math.exp(s2 * t)) / (s2 - s1)
    sigma, wd = 1.0 / (2 * tau), math.sqrt(-disc) / (2 * tau)
    return math.exp(-sigma * t) * (math.cos(wd * t) + sigma / wd * math.sin(wd * t))


def _settling_time(k: float, tau: float, band: float) -> float:
    # Scan for the last crossing of |e| = band, then bisect it.
    dt = 1e-3 * tau
    t_end = 40.0 * max(tau, 1.0 / k)
    last = 0.0
    t = 0.0
    while t < t_end:
        if abs(_step_error(k, tau, t)) > band:
            last = t
        t += dt
    lo, hi = last, last + dt
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if abs(_step_error(k, tau, mid)) > band:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def step_response(params: MultirotorParams, times_s) -> np.ndarray:
    """Analytic unsaturated still-air horizontal step response ``p(t)/p_sp`` at ``times_s`` (N,)."""
    k, tau = params.position_gain_xy, params.velocity_tau_s
    return np.array([1.0 - _step_error(k, tau, float(t)) for t in np.asarray(times_s).ravel()])


def rpy_from_matrix(R) -> tuple[float, float, float]:
    """(roll, pitch, yaw) radians of a body-to-world rotation ``R`` (3, 3).

    The inverse of :func:`~.world.rotation_rpy`.
    """
    R = np.asarray(R, dtype=np.float64)
    pitch = -math.asin(max(-1.0, min(1.0, float(R[2, 0]))))
    roll = math.atan2(float(R[2, 1]), float(R[2, 2]))
    yaw = math.atan2(float(R[1, 0]), float(R[0, 0]))
    return roll, pitch, yaw


def wrap_angle(a: float) -> float:
    """``a`` wrapped to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


class NormalStream:
    """A Generator's standard normal draws as floats, drawn ``block`` at a time, in order.

    ``Generator.standard_normal(n)`` gives the same numbers as ``n`` single draws, so the
    values handed out are those of drawing each when asked; the Generator runs up to one
    block ahead, so it must have no other user once the stream exists.
    """

    __slots__ = ("_buf", "_i", "_rng", "block")

    def __init__(self, rng: np.random.Generator, block: int = 2048):
        self._rng = rng
        self.block = int(block)
        self._buf: list[float] = []
        self._i = 0

    def take(self, k: int) -> list[float]:
        """The next ``k`` standard normal draws (Python floats)."""
        i = self._i
        j = i + k
        if j > len(self._buf):
            self._buf = self._buf[i:] + self._rng.standard_normal(max(self.block, k)).tolist()
            i, j = 0, k
        self._i = j
        return self._buf[i:j]


# --------------------------------------------------------------------------- wind


class WindModel:
    """Mean wind plus Ornstein-Uhlenbeck gusts plus scripted spikes, horizontal ENU (m/s).

    Each horizontal gust component follows ``dg = -g / tau dt + sigma sqrt(2 / tau) dW``,
    advanced with its exact discretisation ``g <- g phi + sigma sqrt(1 - phi^2) n``,
    ``phi = exp(-dt / tau)``, so its statistics do not depend on the step size. The gust
    starts from its stationary distribution. ``spike`` maps time (s) to an added (2,) wind.
    """

    def __init__(
        self,
        mean_mps,
        gust_std_mps: float,
        gust_tau_s: float,
        rng: np.random.Generator,
        *,
        spike: Callable[[float], tuple[float, float]] | None = None,
    ):
        mean = np.asarray(mean_mps, dtype=np.float64).ravel()
        if mean.shape != (2,) or not np.all(np.isfinite(mean)):
            raise ValueError(f"mean_mps must be 2 finite numbers, got {mean_mps!r}")
        check_nonnegative("gust_std_mps", gust_std_mps, ValueError)
        check_positive("gust_tau_s", gust_tau_s, ValueError)
        self._mean = (float(mean[0]), float(mean[1]))
        self._sigma = float(gust_std_mps)
        self._tau = float(gust_tau_s)
        self._spike = spike
        g = rng.standard_normal(2) * self._sigma
        self._gust = [float(g[0]), float(g[1])]
        self._normals = NormalStream(rng)

    @classmethod
    def from_scenario(cls, wind, rng: np.random.Generator, *, spike=None) -> WindModel:
        """From a scenario's ``[wind]`` table (``mean_mps``, ``gust_std_mps``, ``gust_tau_s``)."""
        return cls(wind.mean_mps, wind.gust_std_mps, wind.gust_tau_s, rng, spike=spike)

    def advance(self, dt: float) -> None:
        """Advance the gust process by ``dt`` seconds."""
        phi = math.exp(-dt / self._tau)
        n0, n1 = self._normals.take(2)
        q = self._sigma * math.sqrt(max(0.0, 1.0 - phi * phi))
        self._gust[0] = self._gust[0] * phi + q * n0
        self._gust[1] = self._gust[1] * phi + q * n1

    def velocity(self, t: float) -> tuple[float, float]:
        """Wind (east, north) m/s at time ``t`` for the current gust state."""
        wx = self._mean[0] + self._gust[0]
        wy = self._mean[1] + self._gust[1]
        if self._spike is not None:
            sx, sy = self._spike(t)
            wx += sx
            wy += sy
        return wx, wy


# --------------------------------------------------------------------------- vehicle


class _Substep:
    """The constants of one substep of ``h`` seconds: the gains and limits of ``prm`` and the
    exact solutions of dv/dt = (v_inf - v) / T over it (v decays by ``phi``, the position
    gains v_inf h + (v - v_inf) T (1 - phi)), for the loop (``tau``), the horizontal drag
    (``phid``) and the vertical drag (``phiz``); ``obs`` the disturbance estimate's gain.
    The model keeps the last one: ``h`` is nearly always the same."""

    __slots__ = (
        "adn", "amax", "aup", "cd", "cdz", "h", "kxy", "kz", "loop", "obs", "phi", "phid", "phiz",
        "pint", "pintd", "pintz", "prm", "tan_tilt", "tau", "vclimb", "vdesc",
    )  # fmt: skip

    def __init__(self, prm: MultirotorParams, h: float):
        self.prm = prm
        self.h = h
        self.tau = tau = prm.velocity_tau_s
        self.kxy, self.kz = prm.position_gain_xy, prm.position_gain_z
        self.cd, self.cdz = cd, cdz = prm.drag_xy_per_s, prm.drag_z_per_s
        self.amax, self.aup = prm.max_accel_xy_mps2, prm.max_accel_up_mps2
        self.adn = prm.max_accel_down_mps2
        self.vclimb, self.vdesc = prm.max_climb_mps, prm.max_descent_mps
        self.tan_tilt = math.tan(prm.max_tilt_rad)
        self.phi = math.exp(-h / tau)
        self.pint = tau * (1.0 - self.phi)
        self.phid = math.exp(-h * cd)
        self.pintd = (1.0 - self.phid) / cd if cd > 0 else h
        self.phiz = math.exp(-h * cdz)
        self.pintz = (1.0 - self.phiz) / cdz if cdz > 0 else h
        self.obs = 1.0 - math.exp(-h / prm.disturbance_tau_s) if prm.disturbance_tau_s > 0 else 0.0
        #: what the powered substeps read, in :meth:`MultirotorModel._integrate`'s order
        self.loop = (
            h, tau, self.phi, self.pint, cd, cdz, self.kxy, self.kz, self.amax, self.aup,
            self.adn, self.obs, self.vclimb, self.vdesc, self.tan_tilt,
        )  # fmt: skip


class MultirotorModel:
    """The UAV as its autopilot flies it; see the module docstring for the equations.

    State is kept in Python floats (a control tick is a few microseconds of arithmetic);
    the ``position_enu`` etc. properties return fresh arrays.
    """

    def __init__(self, params: MultirotorParams | None = None, *, endurance_s: float = 1800.0):
        check_positive("endurance_s", endurance_s, ValueError)
        self.params = params if params is not None else MultirotorParams()
        self.endurance_s = float(endurance_s)
        self._substep: _Substep | None = None  # the constants of the last substep length
        self.reset((0.0, 0.0, 0.0))

    # -- state ---------------------------------------------------------------------------
    def reset(self, position_enu, yaw_rad: float = 0.0, *, landed: bool = True) -> None:
        """Put the vehicle at rest at ``position_enu`` (3,), armed, battery full."""
        p = _vec3("position_enu", position_enu)
        self._p = p
        self._v = [0.0, 0.0, 0.0]
        self._yaw = float(yaw_rad)
        self._roll = 0.0
        self._pitch = 0.0
        self._dist = [0.0, 0.0]  # estimate of the external horizontal acceleration
        self._hold: tuple[float, float, float, float] | None = None
        self.armed = True
        self.landed = bool(landed)
        self.flight_time_s = 0.0

    def place(self, position_enu, velocity_enu, rpy) -> None:
        """Impose the state from outside (riding a deck); clears the wind estimate."""
        self._p = _vec3("position_enu", position_enu)
        self._v = _vec3("velocity_enu", velocity_enu)
        self._roll, self._pitch, self._yaw = (float(a) for a in rpy)
        self._dist = [0.0, 0.0]

    @property
    def position_enu(self) -> np.ndarray:
        """True position (3,) float64, ENU m: the centre of the underside; a fresh array."""
        return np.array(self._p)

    @property
    def velocity_enu(self) -> np.ndarray:
        """True velocity (3,) float64, ENU m/s; a fresh array."""
        return np.array(self._v)

    @property
    def position_xyz(self) -> Sequence[float]:
        """True position (3,) ENU m, the model's own floats: read them, never modify or keep."""
        return self._p

    @property
    def velocity_xyz(self) -> Sequence[float]:
        """True velocity (3,) ENU m/s, the model's own floats: read them, never modify or keep."""
        return self._v

    @property
    def yaw_rad(self) -> float:
        """Heading, rad: the body x axis's angle from east, counter-clockwise."""
        return self._yaw

    @property
    def attitude_rpy(self) -> np.ndarray:
        """(roll, pitch, yaw) (3,) float64, rad, of ``Rz(yaw) Ry(pitch) Rx(roll)``; fresh."""
        return np.array([self._roll, self._pitch, self._yaw])

    @property
    def roll_pitch_yaw(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw) rad as floats, the angles of :attr:`attitude_rpy`."""
        return self._roll, self._pitch, self._yaw

    @property
    def wind_estimate_enu(self) -> tuple[float, float] | None:
        """The autopilot's horizontal wind estimate (east, north) m/s: its external-acceleration
        estimate over the rotor drag, as an autopilot infers the wind from the drag's specific
        force; None on the ground, without drag or without the estimate."""
        cd = self.params.drag_xy_per_s
        if self.landed or cd <= 0 or self.params.disturbance_tau_s <= 0:
            return None
        return self._dist[0] / cd, self._dist[1] / cd

    @property
    def battery_fraction(self) -> float:
        """Remaining energy in [0, 1]: 1 - airborne time / endurance."""
        remaining = self.endurance_s - self.flight_time_s
        return remaining / self.endurance_s if remaining > 1e-9 else 0.0

    @property
    def motors_on(self) -> bool:
        """Whether the motors run: armed and battery left (false after DISARM or empty)."""
        return self.armed and self.endurance_s - self.flight_time_s > 1e-9

    # -- stepping --------------------------------------------------------------------------
    def step(
        self,
        command: AutopilotCommand,
        dt: float,
        wind_enu=(0.0, 0.0),
        nav_error_enu=(0.0, 0.0, 0.0),
        *,
        horizontal_control: bool = True,
    ) -> None:
        """Advance ``dt`` seconds under ``command`` in the horizontal wind ``wind_enu`` (2,) m/s.

        ``nav_error_enu`` (3,) m is the autopilot's position-estimate error (estimate minus
        truth), held over the step. ``horizontal_control=False`` levels the vehicle with no
        horizontal thrust (altitude still held), so it drifts with the wind.
        DISARM cuts the motors for good. A landed vehicle stays put (idle) unless the command
        asks it to climb faster than ``takeoff_speed_mps``.
        """
        if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
        prm = self.params
        if command.kind is CommandKind.DISARM:
            self.armed = False
        wind = (float(wind_enu[0]), float(wind_enu[1]))
        ex, ey, ez = err = (
            float(nav_error_enu[0]),
            float(nav_error_enu[1]),
            float(nav_error_enu[2]),
        )
        mode, sp, ff, yaw_sp, vmax = self._setpoint(command, ex, ey, ez)
        if self.landed:
            if not self.motors_on:
                return
            vz_wanted = ff[2]
            if mode == 0:
                vz_wanted += prm.position_gain_z * (sp[2] - self._p[2] - ez)
            if vz_wanted <= prm.takeoff_speed_mps:
                return  # the landed detector keeps the motors at idle
            self.landed = False
        n = max(1, math.ceil(dt / prm.max_substep_s - 1e-9))
        h = dt / n
        c = self._substep
        if c is None or c.h != h or c.prm is not prm:
            c = self._substep = _Substep(prm, h)
        self._integrate(c, n, mode, sp, ff, vmax, err, wind, yaw_sp, horizontal_control)

    def _integrate(self, c: _Substep, n: int, mode: int, sp, ff, vmax, err, wind, yaw_sp, hc):
        """``n`` substeps of ``c.h`` s towards the setpoint: per powered substep the velocity
        setpoint ``k_p (p_sp - p_est) + v_ff`` (or the command's velocity, mode 1) within
        ``vmax`` and the climb/descent limits, the vertical and horizontal velocity loops
        (``hc``: horizontal control), the disturbance estimate, tilt, yaw and flight time."""
        p, v, dist, prm = self._p, self._v, self._dist, self.params
        h, tau, phi, pint, cd, cdz, kxy, kz, amax, aup, adn, obs, vclimb, vdesc, tan_tilt = c.loop
        wx, wy = wind
        ex, ey, ez = err
        hypot, atan2, cos, sin = math.hypot, math.atan2, math.cos, math.sin
        pi, two_pi = math.pi, 2.0 * math.pi
        yaw_gain, max_rate = prm.yaw_gain, prm.max_yaw_rate_rps
        for _ in range(n):
            if not (self.armed and self.endurance_s - self.flight_time_s > 1e-9):  # motors_on
                self._fall(c, wind)
                continue
            vx, vy, vz = v
            if mode == 1:  # velocity setpoint
                sx, sy, sz = ff
            else:
                sx = kxy * (sp[0] - p[0] - ex) + ff[0]
                sy = kxy * (sp[1] - p[1] - ey) + ff[1]
                sz = kz * (sp[2] - p[2] - ez) + ff[2]
            s = hypot(sx, sy)
            if s > vmax:
                sx, sy = sx * vmax / s, sy * vmax / s
            sz = min(vclimb, max(-vdesc, sz))
            # vertical: the loop compensates gravity and drag exactly
            dz = (sz - vz) / tau
            if -adn <= dz <= aup:
                nvz = sz + (vz - sz) * phi
                p[2] += sz * h + (vz - sz) * pint
            else:
                dz = aup if dz > aup else -adn
                nvz = vz + h * dz
                p[2] += 0.5 * h * (vz + nvz)
            thrust_z = dz + cdz * vz + GRAVITY_MPS2
            if hc:
                dx, dy = (sx - vx) / tau, (sy - vy) / tau
                tx, ty = dx + cd * vx - dist[0], dy + cd * vy - dist[1]
                lim = thrust_z * tan_tilt
                if hypot(dx, dy) <= amax and hypot(tx, ty) <= lim:
                    # unsaturated: dv/dt = (s - v) / tau + (c_d w - estimate), exactly
                    ix = sx + tau * (cd * wx - dist[0])
                    iy = sy + tau * (cd * wy - dist[1])
                    nvx, nvy = ix + (vx - ix) * phi, iy + (vy - iy) * phi
                    p[0] += ix * h + (vx - ix) * pint
                    p[1] += iy * h + (vy - iy) * pint
                else:
                    nvx, nvy, tx, ty = self._saturated(c, dx, dy, lim, wind)
            else:  # level, no horizontal thrust: relaxes to the wind at rate c_d
                tx = ty = 0.0
                nvx, nvy = wx + (vx - wx) * c.phid, wy + (vy - wy) * c.phid
                p[0] += wx * h + (vx - wx) * c.pintd
                p[1] += wy * h + (vy - wy) * c.pintd
            if obs:
                # The IMU-measured external acceleration is the wind's drag c_d w; the
                # estimate (PX4's velocity integrator) converges to it.
                dist[0] += (cd * wx - dist[0]) * obs
                dist[1] += (cd * wy - dist[1]) * obs
            # tilt: body z along the thrust, in the yaw frame, then Ry(pitch) Rx(roll); yaw
            yaw = self._yaw
            cy, sy = cos(yaw), sin(yaw)
            fx = cy * tx + sy * ty
            fy = -sy * tx + cy * ty
            self._pitch = atan2(fx, thrust_z)
            self._roll = atan2(-fy, hypot(fx, thrust_z))
            if yaw_sp is not None:
                rate = yaw_gain * ((yaw_sp - yaw + pi) % two_pi - pi)
                rate = min(max_rate, max(-max_rate, rate))
                self._yaw = (yaw + rate * h + pi) % two_pi - pi
            self.flight_time_s += h
            v[0], v[1], v[2] = nvx, nvy, nvz

    def _fall(self, c: _Substep, wind: tuple[float, float]) -> None:
        """One substep with the motors off: free fall with drag, towards the wind and the
        terminal speed ``-g / c_dz``."""
        p, v, h = self._p, self._v, c.h
        wx, wy = wind
        vx, vy, vz = v
        vt = -GRAVITY_MPS2 / c.cdz if c.cdz > 0 else None
        nvx, nvy = wx + (vx - wx) * c.phid, wy + (vy - wy) * c.phid
        p[0] += wx * h + (vx - wx) * c.pintd
        p[1] += wy * h + (vy - wy) * c.pintd
        if vt is None:
            nvz = vz - GRAVITY_MPS2 * h
            p[2] += vz * h - 0.5 * GRAVITY_MPS2 * h * h
        else:
            nvz = vt + (vz - vt) * c.phiz
            p[2] += vt * h + (vz - vt) * c.pintz
        v[0], v[1], v[2] = nvx, nvy, nvz

    def _saturated(self, c: _Substep, dx: float, dy: float, lim: float, wind):
        """The horizontal loop over one substep when the loop's acceleration ``(dx, dy)``
        m/s^2 exceeds ``amax`` or its thrust the tilt limit ``lim`` m/s^2 (moves ``p``):
        both limited, then trapezoidal; the new velocity (m/s) and the thrust (m/s^2)."""
        p, v, dist, h, cd, amax = self._p, self._v, self._dist, c.h, c.cd, c.amax
        wx, wy = wind
        vx, vy = v[0], v[1]
        a = math.hypot(dx, dy)
        if a > amax:
            dx, dy = dx * amax / a, dy * amax / a
        tx, ty = dx + cd * vx - dist[0], dy + cd * vy - dist[1]
        t = math.hypot(tx, ty)
        if t > lim:
            tx, ty = tx * lim / t, ty * lim / t
        nvx = vx + h * (tx - cd * (vx - wx))
        nvy = vy + h * (ty - cd * (vy - wy))
        p[0] += 0.5 * h * (vx + nvx)
        p[1] += 0.5 * h * (vy + nvy)
        return nvx, nvy, tx, ty

    def _setpoint(self, command: AutopilotCommand, ex: float, ey: float, ez: float):
        """(mode, position setpoint, feed-forward/velocity, yaw setpoint, speed limit)."""
        prm = self.params
        kind = command.kind
        vmax = prm.max_speed_xy_mps
        if command.max_speed_mps is not None:
            ms = command.max_speed_mps
            if not (math.isfinite(ms) and ms > 0):
                raise ValueError(f"command.max_speed_mps must be > 0, got {ms!r}")
            vmax = float(ms)
        yaw_sp = None if command.yaw_rad is None else float(command.yaw_rad)
        if kind is CommandKind.HOLD or kind is CommandKind.DISARM:
            if self._hold is None:
                self._hold = (self._p[0] + ex, self._p[1] + ey, self._p[2] + ez, self._yaw)
            hx, hy, hz, hyaw = self._hold
            return 0, (hx, hy, hz), (0.0, 0.0, 0.0), hyaw if yaw_sp is None else yaw_sp, vmax
        self._hold = None
        if kind is CommandKind.POSITION:
            if command.position_enu_m is None:
                raise ValueError("command.position_enu_m is None for a POSITION command")
            sp = _vec3("command.position_enu_m", command.position_enu_m)
            ff = (
                (0.0, 0.0, 0.0)
                if command.velocity_enu_mps is None
                else _vec3("command.velocity_enu_mps", command.velocity_enu_mps)
            )
            return 0, sp, ff, yaw_sp, vmax
        if kind is CommandKind.VELOCITY:
            if command.velocity_enu_mps is None:
                raise ValueError("command.velocity_enu_mps is None for a VELOCITY command")
            ff = _vec3("command.velocity_enu_mps", command.velocity_enu_mps)
            return 1, (0.0, 0.0, 0.0), ff, yaw_sp, vmax
        raise ValueError(f"command.kind = {kind!r}: unknown command kind")  # pragma: no cover


def _vec3(name: str, value) -> list[float]:
    try:
        x, y, z = value
        x, y, z = float(x), float(y), float(z)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 numbers, got {value!r}") from None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return [x, y, z]
