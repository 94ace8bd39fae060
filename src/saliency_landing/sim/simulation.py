"""The simulator: ``Simulation.reset(seed)`` and ``step(command, dt)``.

One :class:`Simulation` serves the ports a real system has (:mod:`..interfaces.ports`): the
UAV side gets a :class:`~..interfaces.ports.VehicleState` from its sensors and, when asked, a
down-camera :class:`~..interfaces.ports.Frame`; the ASV side gets an
:class:`~..interfaces.ports.AsvState` and, when asked, an up-camera image; both talk over a
lossy :class:`~.comms.Link`. The :class:`GroundTruth` record is for evaluation only; the
controller must never see it.

Randomness: ``reset(seed)`` splits ``numpy.random.SeedSequence(seed)`` into independent
streams (:data:`STREAMS`) for the world, the wind, each vehicle's sensors, the link, the
scripted faults, each camera's frame faults, each camera's render noise and the link's
bursty loss, so rendering an extra frame or sending an extra packet changes nothing else
(streams are only ever appended, so a run without the later faults draws as it always
did). Same scenario, same seed and same calls give bit-identical observations. There is
no wall clock anywhere.

A step runs in this order: dynamics (the autopilot acts on its last navigation estimate)
-> contact/touchdown -> wind and sensor biases advance -> time advances -> sensors,
optional renders and frame faults, truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..camera import FisheyeCamera, PinholeCamera
from ..interfaces.ports import (
    AsvState,
    AutopilotCommand,
    Frame,
    MissionPlan,
    PositionReport,
    VehicleState,
)
from .comms import Link, LinkParams
from .contact import ContactModel, Touchdown
from .dynamics import MultirotorModel, MultirotorParams, WindModel, rpy_from_matrix
from .faults import FaultInjector
from .scenario import Scenario
from .sensors import AsvSensors, SensorParams, UavSensors
from .world import Pose2D, World

if TYPE_CHECKING:
    from .render import DownCameraRenderer, DownTruth, UpCameraRenderer, UpTruth

_MIN_CAMERA_HEIGHT_M = 0.06  # the down renderer needs the camera above the datum

#: Names of the independent random streams spawned from a run's seed, in spawn order.
STREAMS = (
    "world",
    "wind",
    "uav_sensors",
    "asv_sensors",
    "link",
    "faults",
    "frame_faults_down",
    "frame_faults_up",
    "render_down",
    "render_up",
    "link_burst",
)


@dataclass(frozen=True, eq=False)
class GroundTruth:
    """What really happened at ``time_s`` (for evaluation and figures, never the controller)."""

    time_s: float
    uav_position_enu: np.ndarray  #: (3,) m, centre of the UAV's underside (where the marker is)
    uav_velocity_enu: np.ndarray  #: (3,) m/s
    uav_attitude_rpy: np.ndarray  #: (3,) rad, R = Rz(yaw) Ry(pitch) Rx(roll), body x fwd, y left
    target_pose: Pose2D
    helipad_enu: np.ndarray  #: (3,) m, helipad centre incl. deck height and heave
    decoy_poses: list[Pose2D]
    down: DownTruth | None  #: what the down camera saw, when it rendered this step
    up: UpTruth | None  #: what the up camera saw, when it rendered this step
    touchdown: Touchdown | None  #: the touchdown, once it has happened
    wind_enu: np.ndarray  #: (2,) m/s, wind acting during the last step
    battery_fraction: float
    armed: bool = True
    landed: bool = True  #: resting on a surface (deck before takeoff, or after touchdown)
    surface_below: str = "target"  #: SurfaceHit.kind under the UAV
    height_above_surface_m: float = 0.0
    nav_error_enu: np.ndarray | None = None  #: (3,) m, the UAV's estimate minus the truth
    down_fault: str | None = None  #: frame fault applied to this step's down frame
    up_fault: str | None = None  #: also ``"lost"`` / ``"glare"`` (landing faults)
    marker_occluded: bool = False
    landing_anchor_s: float | None = None  #: the landing faults' time origin, once seen


@dataclass(frozen=True, eq=False)
class UavObservation:
    """What the UAV's controller gets: its autopilot's state and maybe a down-camera frame."""

    time_s: float
    state: VehicleState
    #: the down camera's HxWx3 uint8 BGR image with its time and camera model; None when
    #: not rendered or dropped
    frame: Frame | None


@dataclass(frozen=True, eq=False)
class AsvObservation:
    """What the ASV's station gets: its navigation state and maybe an up-camera frame."""

    time_s: float
    state: AsvState
    frame: Frame | None  #: the up camera's frame (HxWx3 uint8 BGR), None when not rendered


@dataclass(frozen=True, eq=False)
class StepOutput:
    """One step's observations for both sides, and the truth."""

    uav: UavObservation
    asv: AsvObservation
    truth: GroundTruth

    @property
    def time_s(self) -> float:
        return self.truth.time_s


class Simulation:
    """A scenario's world, UAV, ASV, link and faults, stepped by the caller.

    ``vehicle``, ``uav_sensors``, ``asv_sensors`` and ``link`` override the default
    models' parameters. Call :meth:`reset` before :meth:`step`. :attr:`done` becomes true
    at touchdown or when ``scenario.duration_s`` is over; stepping on is allowed (the UAV
    stays where it came down).
    """

    def __init__(
        self,
        scenario: Scenario,
        *,
        down_camera: PinholeCamera | None = None,
        up_camera: FisheyeCamera | None = None,
        vehicle: MultirotorParams | None = None,
        uav_sensors: SensorParams | None = None,
        asv_sensors: SensorParams | None = None,
        link: LinkParams | None = None,
    ):
        if not isinstance(scenario, Scenario):
            raise ValueError(f"scenario must be a Scenario, got {type(scenario).__name__}")
        self.scenario = scenario
        self.down_camera = down_camera
        self.up_camera = up_camera
        self.vehicle_params = vehicle if vehicle is not None else MultirotorParams()
        self.uav_sensor_params = uav_sensors if uav_sensors is not None else SensorParams()
        self.asv_sensor_params = asv_sensors if asv_sensors is not None else SensorParams()
        self.link_params = link if link is not None else LinkParams()
        self.world: World | None = None
        self.seed: int | None = None
        self.time_s = 0.0
        self.done = False
        self.touchdown: Touchdown | None = None
        self._last: StepOutput | None = None

    # -- the contract --------------------------------------------------------------------
    def reset(self, seed: int, *, render_down: bool = False, render_up: bool = False) -> StepOutput:
        """Start a run: the UAV armed on the helipad (moving with the deck) at t = 0."""
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
        sc = self.scenario
        self.seed = int(seed)
        children = np.random.SeedSequence(self.seed).spawn(len(STREAMS))
        rng = {name: np.random.default_rng(s) for name, s in zip(STREAMS, children, strict=True)}
        self._rng = rng
        self.world = World(sc, rng["world"])
        self._faults = FaultInjector(
            sc.faults,
            rng["faults"],
            frame_rngs={"down": rng["frame_faults_down"], "up": rng["frame_faults_up"]},
            burst_rng=rng["link_burst"],
        )
        self._wind = WindModel.from_scenario(sc.wind, rng["wind"], spike=self._faults.gust_spike)
        self._uav_sensors = UavSensors(
            self.world.frame,
            rng["uav_sensors"],
            self.uav_sensor_params,
            glitch=self._faults.gps_glitch_offset,
        )
        self._asv_sensors = AsvSensors(self.world.frame, rng["asv_sensors"], self.asv_sensor_params)
        self._link = Link(sc.comms, self._faults, rng["link"], self.link_params)
        self._model = MultirotorModel(self.vehicle_params, endurance_s=sc.duration_s)
        self._contact = ContactModel(self.world, self.vehicle_params)
        self._contact.start_on_helipad(self._model, 0.0)
        self._down: DownCameraRenderer | None = None
        self._up: UpCameraRenderer | None = None
        self._wind_now = self._wind.velocity(0.0)
        self.time_s = 0.0
        self._time_carry = 0.0
        self.done = False
        self.touchdown = None
        self._last = self._observe(render_down, render_up)
        return self._last

    def step(
        self,
        command: AutopilotCommand,
        dt: float,
        *,
        render_down: bool = False,
        render_up: bool = False,
    ) -> StepOutput:
        """Fly ``command`` for ``dt`` seconds; render the down/up frames only if asked.

        Frames go through the scenario's frame faults (dropped frames are ``None``). There
        is no down frame once the UAV is down in the water.
        """
        if self.world is None:
            raise RuntimeError("Simulation.step() before reset(seed)")
        if not isinstance(command, AutopilotCommand):
            raise ValueError(f"command must be an AutopilotCommand, got {command!r}")
        if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt must be a finite number > 0, got {dt!r}")
        t0 = self.time_s
        # Compensated (Kahan) sum: 18000 steps of 0.1 s end on 1800.0, not 1799.9999999997.
        y = dt - self._time_carry
        t1 = t0 + y
        self._time_carry = (t1 - t0) - y
        self._wind_now = self._wind.velocity(t0)
        self._model.step(command, dt, self._wind_now, self._uav_sensors.nav_error_enu)
        touchdown = self._contact.update(self._model, t0, t1)
        if touchdown is not None and self.touchdown is None:
            self.touchdown = touchdown
        self._wind.advance(dt)
        self._uav_sensors.advance(dt)
        self._asv_sensors.advance(dt)
        self.time_s = t1
        if self.touchdown is not None or t1 >= self.scenario.duration_s - 1e-9:
            self.done = True
        self._last = self._observe(render_down, render_up)
        return self._last

    def send(self, sender: str, message) -> bool:
        """Send ``message`` from ``"uav"`` or ``"asv"`` now, over the current true distance.

        The target's ``reports_position`` applies to :class:`PositionReport`: ``"never"``
        drops them all, ``"takeoff-only"`` lets them through only before
        ``depart_after_s``, ``"in-range"`` leaves them to the link. False when lost.
        """
        if self._last is None:
            raise RuntimeError("Simulation.send() before reset(seed)")
        if isinstance(message, PositionReport):
            policy = self.scenario.target.reports_position
            if policy == "never":
                return False
            if policy == "takeoff-only" and self.time_s >= self.scenario.target.depart_after_s:
                return False
        truth = self._last.truth
        distance = float(np.linalg.norm(truth.uav_position_enu - truth.helipad_enu))
        return self._link.send(sender, message, self.time_s, distance)

    def receive(self, receiver: str) -> list:
        """Messages that have reached ``"uav"`` or ``"asv"`` by now, oldest first."""
        if self._last is None:
            raise RuntimeError("Simulation.receive() before reset(seed)")
        return self._link.receive(receiver, self.time_s)

    # -- helpers -------------------------------------------------------------------------
    @property
    def link(self) -> Link:
        """The run's link (for its delivery statistics)."""
        return self._link

    @property
    def last(self) -> StepOutput | None:
        """The latest :class:`StepOutput` (of :meth:`reset` or :meth:`step`)."""
        return self._last

    def _renderers(self) -> tuple[DownCameraRenderer, UpCameraRenderer]:
        # Built on first use: a dynamics-only run never pays for textures.
        if self._down is None:
            from .render import DownCameraRenderer, UpCameraRenderer

            uav = self.scenario.uav
            self._down = DownCameraRenderer(self.world, self.down_camera)
            self._up = UpCameraRenderer(
                self.world,
                self.up_camera,
                marker_size_m=uav.marker_size_m,
                marker_id=uav.marker_id,
                dictionary=uav.marker_dictionary,
            )
        return self._down, self._up

    def _observe(self, render_down: bool, render_up: bool) -> StepOutput:
        t = self.time_s
        world, model, contact = self.world, self._model, self._contact
        p, v, rpy = model.position_enu, model.velocity_enu, model.attitude_rpy
        state = self._uav_sensors.measure(
            t,
            model.position_xyz,
            model.velocity_xyz,
            model.yaw_rad,
            contact.height_above_surface_m,
            armed=model.armed,
            landed=model.landed,
            battery_fraction=model.battery_fraction,
            wind_enu_mps=model.wind_estimate_enu,
        )
        pose = world.target_pose(t)
        centre, R = world.helipad_pose(t)
        deck_roll, deck_pitch, _ = rpy_from_matrix(R)
        asv_state = self._asv_sensors.measure(
            t, centre[:2], pose.heading_rad, world.target_velocity(t), deck_roll, deck_pitch
        )
        down_frame = up_frame = None
        down_truth = up_truth = None
        down_fault = up_fault = None
        occluded = self._faults.marker_occluded(t)
        if render_down or render_up:
            down_r, up_r = self._renderers()
            # A UAV down in the water has its camera awash: no frame.
            if render_down and p[2] > _MIN_CAMERA_HEIGHT_M:
                img, down_truth = down_r.render(t, p, model.yaw_rad, v, self._rng["render_down"])
                img, fault = self._faults.apply_frame_faults("down", img)
                down_frame = None if img is None else Frame(t, img, down_r.camera)
                down_fault = None if fault is None else fault.kind
            if render_up:
                img, up_truth = up_r.render(t, p, rpy, self._rng["render_up"], occluded=occluded)
                img, up_fault = self._faults.apply_up_faults(t, img, up_truth.marker_visible)
                up_frame = None if img is None else Frame(t, img, up_r.camera)
        truth = GroundTruth(
            time_s=t,
            uav_position_enu=p,
            uav_velocity_enu=v,
            uav_attitude_rpy=rpy,
            target_pose=pose,
            helipad_enu=centre,
            decoy_poses=world.decoy_poses(t),
            down=down_truth,
            up=up_truth,
            touchdown=self.touchdown,
            wind_enu=np.array(self._wind_now),
            battery_fraction=model.battery_fraction,
            armed=model.armed,
            landed=model.landed,
            surface_below=contact.surface_kind,
            height_above_surface_m=contact.height_above_surface_m,
            nav_error_enu=np.array(self._uav_sensors.nav_error_enu),
            down_fault=down_fault,
            up_fault=up_fault,
            marker_occluded=occluded,
            landing_anchor_s=self._faults.landing_anchor_s,
        )
        return StepOutput(
            uav=UavObservation(t, state, down_frame),
            asv=AsvObservation(t, asv_state, up_frame),
            truth=truth,
        )


# --------------------------------------------------------------------------- missions
# Binding the pure controller and station to the simulator at the paper's rates.

CONTROL_EVERY = 3  #: the controller runs every third 30 Hz station tick (10 Hz)
STATION_DT_S = 1.0 / 30.0


def mission_plan(scenario: Scenario) -> MissionPlan:
    """What the UAV is told before takeoff: home, its task and its budget. Never the ASV's route."""
    return MissionPlan(
        home_lat_deg=scenario.home.lat,
        home_lon_deg=scenario.home.lon,
        remote_site_enu_m=tuple(float(v) for v in scenario.uav.remote_site),
        task_s=float(scenario.uav.task_s),
        budget_s=float(scenario.duration_s),
        cruise_speed_mps=float(scenario.uav.speed_mps),
        sun_elevation_deg=float(scenario.surface.sun_elevation_deg),
        sun_azimuth_deg=float(scenario.surface.sun_azimuth_deg),
    )
