"""The simulated world: the target ASV on its route, its deck motion, the decoys, the surface.

The target follows its route at its true speed (the planned one times a factor drawn once)
with unplanned stops, once or looping, or drifts with the surface current and the wind's
leeway (the AP98 model, Allen and Plourde 1999); see ``docs/scenarios.md``.

Frames and conventions: local ENU metres with the origin at the helipad's
position at takeoff, z up from the sea datum (or the ground); headings ENU,
counter-clockwise from east. A platform's deck frame has x to the bow, y to port and
z up; :func:`rotation_rpy` turns it (or a UAV's body frame, x forward, y left, z up)
into ENU with ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``. With that convention a positive
roll lifts the port side and a positive pitch lowers the bow.

The world is pure kinematics. Its appearance (textures, sprites) is synthesised by
:mod:`saliency_landing.sim.render` from :attr:`World.appearance_seed`, drawn here at
construction, so the same scenario and seed always give the same pixels while a
dynamics-only simulation never pays for textures.

Sea states follow the WMO code (0 calm-glassy ... 5 rough). For each one
:data:`SEA_STATES` holds a representative wind speed, significant wave height and peak
period, the deck motion of a small (3 m) ASV, the Cox-Munk mean-square wave slope that
spreads the sun's glint, and Monahan's whitecap cover W = 3.84e-6 U^3.41.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from ..geo import LocalFrame, sun_direction_enu
from ..interfaces.ports import Surface
from .scenario import Decoy, Scenario, hull_outline, hull_shape

__all__ = [
    "SEA_STATES",
    "Pose2D",
    "SeaState",
    "SurfaceHit",
    "World",
    "hull_outline",
    "rotation_rpy",
    "sea_state_params",
]


@dataclass(frozen=True)
class SeaState:
    """Representative physical figures of one WMO sea state."""

    state: int
    wind_mps: float  #: wind speed 10 m above the sea
    significant_height_m: float  #: Hs = 4 x the heave standard deviation of the waves
    peak_period_s: float
    roll_std_rad: float  #: deck roll of a 3 m ASV
    pitch_std_rad: float

    @property
    def slope_variance(self) -> float:
        """Cox & Munk (1954) mean-square surface slope for a clean sea: 0.003 + 5.12e-3 U."""
        return 0.003 + 5.12e-3 * self.wind_mps

    @property
    def whitecap_fraction(self) -> float:
        """Monahan & O'Muircheartaigh (1980) whitecap cover, 3.84e-6 U^3.41 (0 below 3 m/s)."""
        return 0.0 if self.wind_mps < 3.0 else 3.84e-6 * self.wind_mps**3.41

    @property
    def heave_std_m(self) -> float:
        """A small craft follows the waves: heave std = Hs / 4."""
        return self.significant_height_m / 4.0

    @property
    def peak_wavelength_m(self) -> float:
        """Deep-water wavelength of the peak period, g T^2 / (2 pi)."""
        return 9.81 * self.peak_period_s**2 / (2 * math.pi)


_DEG = math.pi / 180
#: WMO sea states 0..5 (immutable).
SEA_STATES: tuple[SeaState, ...] = (
    SeaState(0, 0.5, 0.0, 1.0, 0.0, 0.0),
    SeaState(1, 2.5, 0.05, 1.5, 0.5 * _DEG, 0.3 * _DEG),
    SeaState(2, 4.5, 0.3, 3.0, 2.0 * _DEG, 1.2 * _DEG),
    SeaState(3, 7.0, 0.9, 5.0, 4.0 * _DEG, 2.5 * _DEG),
    SeaState(4, 9.5, 1.9, 6.5, 7.0 * _DEG, 4.5 * _DEG),
    SeaState(5, 12.5, 3.2, 8.0, 10.0 * _DEG, 6.5 * _DEG),
)


def sea_state_params(state: int) -> SeaState:
    """The :class:`SeaState` of WMO code ``state`` (0..5)."""
    if not (isinstance(state, int | np.integer) and 0 <= state <= 5):
        raise ValueError(f"state must be an integer in 0..5, got {state!r}")
    return SEA_STATES[int(state)]


def rotation_rpy(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """Body/deck (x forward, y left, z up) -> ENU rotation ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``."""
    cr, sr = math.cos(roll_rad), math.sin(roll_rad)
    cp, sp = math.cos(pitch_rad), math.sin(pitch_rad)
    cy, sy = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


@dataclass(frozen=True)
class Pose2D:
    """A horizontal pose: ENU position (m) and heading (rad, counter-clockwise from east)."""

    x: float
    y: float
    heading_rad: float


@dataclass(frozen=True)
class SurfaceHit:
    """What lies under a horizontal position.

    ``kind`` is a :class:`~..interfaces.ports.Surface` (target, decoy, water or ground);
    ``height_m`` is the top of that surface above the datum (deck top including heave and
    tilt); on the target, ``helipad_offset_m`` is the horizontal distance to the helipad's
    centre.
    ``decoy_index`` says which decoy (index into ``scenario.decoys``).
    """

    kind: Surface
    height_m: float
    helipad_offset_m: float | None = None
    decoy_index: int | None = None


def _check_time(t: float) -> float:
    if type(t) is float and math.isfinite(t):  # the common case, checked first
        return t
    if not (isinstance(t, int | float | np.floating) and math.isfinite(t)):
        raise ValueError(f"t must be a finite number of seconds, got {t!r}")
    return float(t)


class _DeckMotion:
    """Roll, pitch and heave as sums of three sinusoids with random phases (deterministic in t).

    Roll rings near the hull's natural period (2.5 s); pitch and heave follow the waves'
    peak period. The amplitudes give the sea state's standard deviations.
    """

    def __init__(self, rng: np.random.Generator, sea: SeaState | None):
        jitter = rng.uniform(0.8, 1.25, size=(3, 3))
        self._phase = rng.uniform(0.0, 2 * math.pi, size=(3, 3))
        base = np.array([1 / 2.5, 1 / 1.0, 1 / 1.0])
        if sea is not None:
            base[1:] = 1 / sea.peak_period_s
            std = np.array([sea.roll_std_rad, sea.pitch_std_rad, sea.heave_std_m])
        else:
            std = np.zeros(3)
        self._omega = 2 * math.pi * base[:, None] * jitter  # (3 dofs, 3 components)
        self._amp = (std * math.sqrt(2 / 3))[:, None] * np.ones((1, 3))
        self._still = not np.any(std)
        # Scalar copies: three small sums are cheaper in plain floats than in numpy.
        self._terms = [
            [(float(a), float(w), float(p)) for a, w, p in zip(*rows, strict=True)]
            for rows in zip(self._amp, self._omega, self._phase, strict=True)
        ]
        self._last: tuple[float, tuple[float, float, float]] | None = None

    def __call__(self, t: float) -> tuple[float, float, float]:
        if self._still:
            return 0.0, 0.0, 0.0
        last = self._last
        if last is not None and last[0] == t:
            return last[1]
        sin = math.sin
        v = []
        for (a0, w0, p0), (a1, w1, p1), (a2, w2, p2) in self._terms:
            v.append(a0 * sin(w0 * t + p0) + a1 * sin(w1 * t + p1) + a2 * sin(w2 * t + p2))
        v = (v[0], v[1], v[2])
        self._last = (t, v)
        return v


class World:
    """The target's route and deck motion, the decoys and the surface of one scenario.

    ``rng`` is used only here, at construction: deck-motion phases and the appearance
    seed. Everything else is a deterministic function of time.
    """

    def __init__(self, scenario: Scenario, rng: np.random.Generator):
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario must be a Scenario, got {type(scenario).__name__}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        self.scenario = scenario
        self.frame = LocalFrame(scenario.home.lat, scenario.home.lon)
        surface = scenario.surface
        self.is_sea = surface.kind == "sea"
        self.sea = sea_state_params(surface.sea_state) if self.is_sea else None
        self.hull_shape = hull_shape(surface.kind)
        #: Unit ENU vector towards the sun (azimuth is a compass bearing).
        self.sun_direction_enu = sun_direction_enu(
            surface.sun_elevation_deg, surface.sun_azimuth_deg
        )
        wind = np.asarray(scenario.wind.mean_mps, dtype=np.float64)
        #: Direction the waves travel (downwind), ENU rad; east in calm air.
        self.wave_direction_rad = float(math.atan2(wind[1], wind[0])) if np.any(wind) else 0.0

        target = scenario.target
        self._route = np.asarray(target.route, dtype=np.float64)
        legs = self._route
        if target.loop and len(target.route) > 1 and target.route[-1] != target.route[0]:
            legs = np.vstack([legs, legs[:1]])  # the leg back to the first waypoint
        seg = np.diff(legs, axis=0)
        lengths = np.hypot(seg[:, 0], seg[:, 1]) if len(seg) else np.zeros(0)
        keep = lengths > 1e-9  # zero-length legs carry no heading
        self._leg_start = legs[:-1][keep]
        self._leg_dir = (seg[keep] / lengths[keep, None]) if np.any(keep) else np.zeros((0, 2))
        self._leg_len = lengths[keep]
        self._leg_s0 = np.concatenate([[0.0], np.cumsum(self._leg_len)])[:-1]
        self._leg_heading = np.arctan2(self._leg_dir[:, 1], self._leg_dir[:, 0])
        # Plain-float copies for the lookups every frame (bisect on a few legs beats numpy).
        self._legs_s0 = self._leg_s0.tolist()
        self._legs_len = self._leg_len.tolist()
        self._legs_heading = self._leg_heading.tolist()
        self._legs_line = [
            (float(p[0]), float(p[1]), float(d[0]), float(d[1]))
            for p, d in zip(self._leg_start, self._leg_dir, strict=True)
        ]
        #: Length of the target's route (one lap of it when it loops), metres.
        self.route_length_m = float(self._leg_len.sum())
        if target.heading_deg is not None:
            self._heading0 = math.radians(target.heading_deg)
        elif len(self._leg_heading):
            self._heading0 = float(self._leg_heading[0])
        else:
            self._heading0 = 0.0
        moving = target.speed_mps > 0 and self.route_length_m > 0 and target.motion == "route"
        self._moving = moving

        sea = self.sea if self.is_sea else None
        self._target_motion = _DeckMotion(rng, sea)
        self._decoy_motion = [_DeckMotion(rng, sea) for _ in scenario.decoys]
        #: Seed of the scene's textures and sprites (see :mod:`saliency_landing.sim.render`).
        self.appearance_seed = int(rng.integers(0, 2**63 - 1))
        self._target_outline = hull_outline(target.length_m, target.width_m, self.hull_shape)
        self._decoy_outline = [
            hull_outline(d.length_m, d.width_m, self.hull_shape) if d.kind == "asv" else None
            for d in scenario.decoys
        ]
        # Bounding circles of the planforms (with a margin), for early rejections.
        self._target_reach = _reach(self._target_outline)
        self._decoy_reach = [
            _reach(o) if o is not None else float(d.radius_m) + 1e-9
            for o, d in zip(self._decoy_outline, scenario.decoys, strict=True)
        ]
        self._pose_last = self._pad_last = None  # target_pose's and helipad_pose's last answers
        self._decoy_poses = [_decoy_pose(d) for d in scenario.decoys]  # constant in time
        #: (t0 s, x0 m, y0 m, course rad, speed at t0 m/s) once under way (:meth:`observe_uav`)
        self._underway: tuple[float, float, float, float, float] | None = None
        self._uav_was_high = False  # the UAV has flown 2 x underway_below_m above the deck
        # The truth of its motion, drawn last: its true speed and stops, or its drift.
        self._clock = _RouteClock(target, moving, self.route_length_m, scenario.duration_s, rng)
        #: the true speed along the route (m/s) and the stops ((start s, duration s), in order)
        self.target_speed_mps, self.target_stops = self._clock.speed_mps, self._clock.stops
        #: Time the target reaches its last waypoint (its departure time if it never moves;
        #: never when it loops or drifts).
        self.target_arrival_s = self._clock.arrival_s if target.motion == "route" else math.inf
        self._drift = None if target.motion != "adrift" else _Drift(scenario, rng)

    # ------------------------------------------------------------------ target

    def _arc_length(self, t: float) -> float:
        return self._clock.arc_length(t)

    def _leg_at(self, s: float) -> int:
        """Index of the leg holding arc length ``s`` (the first before the route, the last
        after it)."""
        k = bisect.bisect_right(self._legs_s0, s) - 1
        return min(max(k, 0), len(self._legs_s0) - 1)

    def _heading_at(self, s: float, k: int | None = None) -> float:
        """Leg heading at arc length ``s`` (on leg ``k`` if the caller has it), blended over
        1 m either side of each turn."""
        h = self._legs_heading
        if not self._moving:
            return self._heading0
        if k is None:
            k = self._leg_at(s)
        heading = h[k]
        for v in (k, k + 1):  # the turns at the start and end of leg k
            if v <= 0 or v >= len(h):
                continue
            w = min(1.0, self._legs_len[v - 1] / 2, self._legs_len[v] / 2)
            s_turn = self._legs_s0[v]
            if abs(s - s_turn) < w:
                a, b = h[v - 1], h[v]
                diff = (b - a + math.pi) % (2 * math.pi) - math.pi
                heading = a + diff * (s - s_turn + w) / (2 * w)
        return heading

    def observe_uav(self, t: float, position_enu) -> None:
        """Let the target get under way when the UAV ``position_enu`` (3,) m comes in to land.

        With ``target.underway_speed_mps`` > 0, the first time ``t`` (s) at which the UAV,
        having flown ``2 underway_below_m`` or more above the deck, is back below
        ``underway_below_m`` within ``underway_within_m`` of the helipad, the target leaves
        its route (:meth:`target_pose`). Deterministic in t, the seed and the UAV's path.
        """
        target = self.scenario.target
        if target.underway_speed_mps <= 0 or self._underway is not None:
            return
        t = _check_time(t)
        centre, _ = self.helipad_pose(t)
        height = float(position_enu[2]) - float(centre[2])
        if height >= 2 * target.underway_below_m:
            self._uav_was_high = True
            return
        near = math.hypot(position_enu[0] - centre[0], position_enu[1] - centre[1])
        if not (self._uav_was_high and height < target.underway_below_m):
            return
        if near > target.underway_within_m:
            return
        pose = self.target_pose(t)
        v = self.target_velocity(t)
        if target.underway_course_deg is None:
            course = pose.heading_rad
        else:
            course = math.radians(target.underway_course_deg)
        v0 = max(0.0, float(v[0]) * math.cos(course) + float(v[1]) * math.sin(course))
        self._underway = (t, pose.x, pose.y, course, v0)
        self._pose_last = None

    @property
    def underway_since_s(self) -> float | None:
        """When the target got under way (:meth:`observe_uav`), or None."""
        return None if self._underway is None else self._underway[0]

    def _underway_run(self, t: float) -> tuple[float, float]:
        """Distance (m) run since getting under way and the speed (m/s) at ``t``: from its
        speed then to ``underway_speed_mps`` at ``underway_accel_mps2``, then steady."""
        t0, _, _, _, v0 = self._underway
        target = self.scenario.target
        vmax, acc = target.underway_speed_mps, target.underway_accel_mps2
        dt = max(0.0, t - t0)
        ramp = abs(vmax - v0) / acc
        a = acc if vmax >= v0 else -acc
        if dt <= ramp:
            return v0 * dt + 0.5 * a * dt * dt, v0 + a * dt
        return v0 * ramp + 0.5 * a * ramp * ramp + vmax * (dt - ramp), vmax

    def target_pose(self, t: float) -> Pose2D:
        """The target's pose at time ``t`` (s): at home until ``depart_after_s``, then along
        the route at ``speed_mps``, holding at the last waypoint; once under way
        (:meth:`observe_uav`), straight along its course (it turns onto it at once)."""
        t = _check_time(t)
        last = self._pose_last  # the renderers, dynamics and runner ask for the same t
        if last is not None and last[0] == t:
            return last[1]
        uw = self._underway
        if uw is not None and t >= uw[0]:
            run, _ = self._underway_run(t)
            course = uw[3]
            pose = Pose2D(uw[1] + run * math.cos(course), uw[2] + run * math.sin(course), course)
            self._pose_last = (t, pose)
            return pose
        s = self._arc_length(t)
        if self._drift is not None:
            x, y = self._drift.position(t)
            pose = Pose2D(x, y, self._heading0)
        elif not self._moving:
            x, y = self._route[0]
            pose = Pose2D(float(x), float(y), self._heading0)
        else:
            k = self._leg_at(s)
            x, y, dx, dy = self._legs_line[k]
            ds = s - self._legs_s0[k]
            pose = Pose2D(x + dx * ds, y + dy * ds, self._heading_at(s, k))
        self._pose_last = (t, pose)
        return pose

    def target_velocity(self, t: float) -> np.ndarray:
        """The target's ENU ground velocity ``(2,)`` m/s at time ``t``."""
        t = _check_time(t)
        target = self.scenario.target
        uw = self._underway
        if uw is not None and t >= uw[0]:
            _, speed = self._underway_run(t)
            return np.array([speed * math.cos(uw[3]), speed * math.sin(uw[3])])
        if self._drift is not None:
            return self._drift.velocity(t)
        if not self._moving or t <= target.depart_after_s or t >= self.target_arrival_s:
            return np.zeros(2)
        if self._clock.stopped(t):
            return np.zeros(2)
        _, _, dx, dy = self._legs_line[self._leg_at(self._arc_length(t))]
        speed = self.target_speed_mps
        return np.array([speed * dx, speed * dy])

    @property
    def target_drift_velocity_mps(self) -> np.ndarray | None:
        """Adrift: the drift's velocity ``(2,)`` m/s ENU without its crosswind part (current
        plus downwind leeway); None on a route."""
        return None if self._drift is None else self._drift.mean_velocity.copy()

    def deck_motion(self, t: float) -> tuple[float, float, float]:
        """The target deck's roll and pitch (rad) and heave (m) at ``t``; zero on grass and
        in sea state 0, growing with the sea state."""
        return self._target_motion(_check_time(t))

    def helipad_pose(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The helipad's centre ``(3,)`` ENU m (deck height + heave) and the deck -> ENU
        rotation ``(3, 3)`` (roll, pitch, heading) at ``t``. The deck camera sits there."""
        pose = self.target_pose(t)
        last = self._pad_last  # the same t (and pose) is asked for several times a step
        if last is None or last[0] != t or last[1] is not pose:
            roll, pitch, heave = self.deck_motion(t)
            centre = np.array([pose.x, pose.y, self.scenario.target.deck_height_m + heave])
            last = self._pad_last = (t, pose, centre, rotation_rpy(roll, pitch, pose.heading_rad))
        return last[2].copy(), last[3].copy()

    # ------------------------------------------------------------------ decoys

    def decoy_poses(self, t: float) -> list[Pose2D]:
        """Horizontal poses of the decoys (moored or drifting in place: constant in time)."""
        _check_time(t)
        return list(self._decoy_poses)

    def decoy_pose3d(self, index: int, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Decoy ``index``'s top centre ``(3,)`` ENU m and its rotation ``(3, 3)`` at ``t``.

        ASVs and buoys roll, pitch and heave like the target; debris lies flat.
        """
        d = self._decoy(index)
        roll, pitch, heave = self._decoy_motion[index](_check_time(t))
        if d.kind == "debris":
            roll = pitch = 0.0
        centre = np.array([d.position[0], d.position[1], (d.deck_height_m or 0.0) + heave])
        return centre, rotation_rpy(roll, pitch, math.radians(d.heading_deg))

    def _decoy(self, index: int) -> Decoy:
        n = len(self.scenario.decoys)
        if not (isinstance(index, int | np.integer) and 0 <= index < n):
            raise ValueError(f"index must be a decoy index in 0..{n - 1}, got {index!r}")
        return self.scenario.decoys[int(index)]

    def target_outline(self) -> np.ndarray:
        """The target's hull planform ``(N, 2)`` in its deck frame (see :func:`hull_outline`)."""
        return self._target_outline.copy()

    # ------------------------------------------------------------------ surface

    def surface_under(self, t: float, x: float, y: float) -> SurfaceHit:
        """What is under the ENU point ``(x, y)`` at ``t``: the target's deck, a decoy, or
        the water / ground at the datum (z = 0)."""
        t = _check_time(t)
        if not (math.isfinite(x) and math.isfinite(y)):
            raise ValueError(f"(x, y) must be finite, got {(x, y)!r}")
        x, y = float(x), float(y)
        pose = self.target_pose(t)
        # Bounding circles first: far from every platform (most calls) costs a few hypots.
        if math.hypot(x - pose.x, y - pose.y) <= self._target_reach:
            centre, R = self.helipad_pose(t)
            if _inside(self._target_outline, x, y, centre, R):
                return SurfaceHit(
                    Surface.TARGET,
                    _plane_height(centre, R, x, y),
                    float(np.hypot(x - centre[0], y - centre[1])),
                )
        for k, d in enumerate(self.scenario.decoys):
            # Decoys stay in place horizontally (decoy_pose3d): their circle is fixed.
            if math.hypot(x - d.position[0], y - d.position[1]) > self._decoy_reach[k]:
                continue
            c, Rd = self.decoy_pose3d(k, t)
            if d.kind == "asv":
                hit = _inside(self._decoy_outline[k], x, y, c, Rd)
            else:
                hit = float(np.hypot(x - c[0], y - c[1])) <= d.radius_m
            if hit:
                return SurfaceHit(Surface.DECOY, _plane_height(c, Rd, x, y), None, k)
        return SurfaceHit(Surface.WATER if self.is_sea else Surface.GROUND, 0.0)


class _RouteClock:
    """Where along its route the target is at a time: its true speed (``speed_mps`` x a
    factor drawn once in [1 - speed_error, 1 + speed_error]) and its unplanned stops (each
    after a time under way drawn uniformly over the run, or over the mission when it loops,
    lasting U(stop_s)); nothing is drawn without them."""

    def __init__(self, target, moving: bool, length_m: float, duration_s: float, rng):
        self.depart_s, self.length_m = target.depart_after_s, length_m
        self.moving, self.loop = moving, target.loop
        self.speed_mps = target.speed_mps
        if target.speed_error > 0:
            e = target.speed_error
            self.speed_mps = target.speed_mps * float(rng.uniform(1 - e, 1 + e))
        run_s = length_m / self.speed_mps if moving else 0.0
        self.stops: list[tuple[float, float]] = []
        if moving and target.stops[1] > 0:
            n = int(rng.integers(target.stops[0], target.stops[1] + 1))
            under_way = np.sort(rng.uniform(0.0, duration_s if self.loop else run_s, n))
            lengths = rng.uniform(*target.stop_s, n)
            begin = self.depart_s + under_way + np.r_[0.0, np.cumsum(lengths)[:-1]]
            self.stops = [(float(a), float(d)) for a, d in zip(begin, lengths, strict=True)]
        self.arrival_s = self.depart_s + run_s + sum(d for _, d in self.stops)
        if self.loop and moving:
            self.arrival_s = math.inf

    def stopped(self, t: float) -> bool:
        """Whether ``t`` falls in a stop."""
        return any(a <= t < a + d for a, d in self.stops)

    def arc_length(self, t: float) -> float:
        """Distance (m) along the route at ``t``: the true speed x the time under way (since
        departure, less the stops), wrapped each lap when it loops."""
        if not self.moving or t <= self.depart_s:
            return 0.0
        elapsed = t - self.depart_s
        for start, length in self.stops:
            elapsed -= min(max(t - start, 0.0), length)
        s = self.speed_mps * elapsed
        return s % self.length_m if self.loop else min(self.length_m, s)


class _Drift:
    """An ASV adrift from ``depart_after_s`` on (from its first waypoint): the surface
    current plus the wind's leeway, AP98 (Allen and Plourde 1999): downwind
    ``slope U + offset + e_d`` and crosswind ``slope U + offset + e_c`` m/s for the mean wind
    speed U, the errors normal with the leeway's sigmas, drawn once; the crosswind part to
    the left or right of downwind (drawn), changing side at exponential times."""

    def __init__(self, scenario: Scenario, rng: np.random.Generator):
        target, lw = scenario.target, scenario.target.leeway
        self.t0 = target.depart_after_s
        self.start = np.asarray(target.route[0], dtype=np.float64)
        wind = np.asarray(scenario.wind.mean_mps, dtype=np.float64)
        u = float(np.hypot(*wind))
        down = wind / u if u > 0 else np.zeros(2)
        e_down, e_cross = rng.standard_normal(2)
        downwind = lw.downwind_slope * u + lw.downwind_offset_mps + lw.downwind_sigma_mps * e_down
        crosswind = (
            lw.crosswind_slope * u + lw.crosswind_offset_mps + lw.crosswind_sigma_mps * e_cross
        )
        side = 1.0 if rng.uniform() < 0.5 else -1.0  # +1: left of downwind
        current = np.asarray(scenario.environment.current_mps, dtype=np.float64)
        self.mean_velocity = current + downwind * down
        self.cross_velocity = crosswind * np.array([-down[1], down[0]])
        # The crosswind side at t0 and after each jibe (exponential waiting times).
        self.jibes: list[float] = []
        if lw.jibe_rate_per_s > 0:
            t, end = self.t0, self.t0 + scenario.duration_s
            while (t := t + float(rng.exponential(1.0 / lw.jibe_rate_per_s))) < end:
                self.jibes.append(t)
        self.side0 = side

    def _side_time(self, t: float) -> tuple[float, float]:
        """The signed time (s) spent on the left less the right since t0, and the side now."""
        total, side, last = 0.0, self.side0, self.t0
        for j in self.jibes:
            if j >= t:
                break
            total += side * (j - last)
            side, last = -side, j
        return total + side * (t - last), side

    def position(self, t: float) -> tuple[float, float]:
        """ENU position (m) at ``t`` (at its start before ``t0``)."""
        dt = max(0.0, t - self.t0)
        signed, _ = self._side_time(max(t, self.t0))
        p = self.start + self.mean_velocity * dt + self.cross_velocity * signed
        return float(p[0]), float(p[1])

    def velocity(self, t: float) -> np.ndarray:
        """ENU velocity ``(2,)`` m/s at ``t`` (zero before ``t0``)."""
        if t <= self.t0:
            return np.zeros(2)
        _, side = self._side_time(t)
        return self.mean_velocity + side * self.cross_velocity


def _decoy_pose(d: Decoy) -> Pose2D:
    """A decoy's horizontal pose (it stays in place)."""
    return Pose2D(float(d.position[0]), float(d.position[1]), math.radians(d.heading_deg))


def _reach(outline: np.ndarray) -> float:
    """Radius of a circle about the platform's centre that holds its planform."""
    return float(np.max(np.hypot(outline[:, 0], outline[:, 1]))) + 1e-9


def _inside(outline: np.ndarray, x: float, y: float, centre: np.ndarray, R: np.ndarray) -> bool:
    """Whether the ENU point ``(x, y)`` lies over the convex planform ``outline`` (deck frame)."""
    heading = math.atan2(R[1, 0], R[0, 0])
    c, s = math.cos(heading), math.sin(heading)
    dx, dy = x - float(centre[0]), y - float(centre[1])
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    pts = outline.tolist()
    x0, y0 = pts[-1]
    for x1, y1 in pts:  # each edge (x0, y0) -> (x1, y1): the point must be on its left
        if (x1 - x0) * (ly - y0) - (y1 - y0) * (lx - x0) < -1e-12:
            return False
        x0, y0 = x1, y1
    return True


def _plane_height(centre: np.ndarray, R: np.ndarray, x: float, y: float) -> float:
    """Height of the tilted plane through ``centre`` with normal ``R[:, 2]`` above ``(x, y)``."""
    n = R[:, 2]
    return float(centre[2] - (n[0] * (x - centre[0]) + n[1] * (y - centre[1])) / n[2])
