"""One simulated mission over MAVLink 2: every state, command and station message on UDP.

:func:`run_mission_mavlink` flies the mission :func:`~saliency_landing.runner.run_mission`
flies, with the same controller, station, rates and random streams, but the controller sits
behind a :class:`~saliency_landing.interfaces.mavlink.MavlinkVehicle` on the UAV link
(127.0.0.1, port ``P``), the station behind a
:class:`~saliency_landing.interfaces.mavlink.station_link.StationLink` on the station link
(port ``P + 1``), and the simulator behind a :class:`~.served.ServedVehicle` that answers on
both as PX4 or ArduPilot would. Camera frames reach the controller and the station through
:class:`SimCamera`, a :class:`~saliency_landing.interfaces.video.FrameFeed` as a real camera's.

Lock-step: the simulated clock drives every side (:class:`LockstepClock`), and each side waits
until every packet the other sent has arrived before it reads (``MavlinkLink.prefetch``), so
the run is deterministic. Before the first step the vehicle and the station connect, the
streams are requested and the autopilot's own handshake runs (PX4: setpoints, OFFBOARD, arm;
ArduPilot: GUIDED, arm, ``MAV_CMD_NAV_TAKEOFF``) with the simulator held at t = 0.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..camera import FisheyeCamera, PinholeCamera
from ..config import Params
from ..errors import ConfigError
from ..geo import LocalFrame
from ..interfaces.mavlink import LinkConfig, MavlinkVehicle, VehicleConfig, open_link
from ..interfaces.mavlink.link import MavlinkLink
from ..interfaces.mavlink.station_link import (
    PAYLOAD_ASSIST,
    StationDecoder,
    StationIds,
    StationLink,
    encode_assist,
)
from ..interfaces.ports import AssistRequest, AutopilotCommand, Frame, Outcome, RelativePoseReport
from ..mission.phases import Phase
from ..runner import (
    MissionLog,
    MissionResult,
    advance_bar,
    cameras_next_step,
    compose,
    mission_result,
    mission_summary,
    progress_bar,
    world_outcome,
)
from ..sim.scenario import Scenario
from ..sim.simulation import CONTROL_EVERY, STATION_DT_S
from .served import ServedIds, ServedVehicle

DEFAULT_PORT_BASE = 14550  #: the UAV link's port; the station link's is the next one
PREFLIGHT_DT_S = 0.02  #: the clock's step while the handshake waits
AFTER_STOP_S = 3.0  #: flown on after a safety stop, to see that no setpoint follows
REJECTIONS = ("rejected_unsigned", "rejected_wrong_key", "rejected_replayed")


class LockstepClock:
    """The local clock of every side: it moves only when the lock-step driver moves it (s)."""

    def __init__(self, start_s: float = 0.0):
        self.now_s = float(start_s)

    def __call__(self) -> float:
        return self.now_s

    def advance(self, dt_s: float) -> None:
        self.now_s += dt_s


class SimCamera:
    """A :class:`~saliency_landing.interfaces.video.FrameFeed` of simulator frames: the newest
    frame with the local time it was captured."""

    def __init__(self):
        self._latest: tuple[float, Frame] | None = None
        self.frames = 0

    def push(self, capture_s: float, frame: Frame) -> None:
        self._latest = (capture_s, frame)
        self.frames += 1

    def latest(self) -> tuple[float, Frame] | None:
        return self._latest


@dataclass
class _Ends:
    """The four link ends: the served UAV and ASV side, the companion's and the station's."""

    served_uav: MavlinkLink
    served_asv: MavlinkLink
    companion: MavlinkLink
    station: MavlinkLink

    def close(self) -> None:
        for link in (self.companion, self.station, self.served_uav, self.served_asv):
            link.close()


def _open_ends(port_base: int, key: bytes | None, clock: LockstepClock, ids: ServedIds) -> _Ends:
    insecure = key is None

    def end(uri: str, sysid: int, compid: int, link_id: int) -> MavlinkLink:
        cfg = LinkConfig(
            uri=uri, system_id=sysid, component_id=compid, link_id=link_id, insecure=insecure
        )
        return open_link(cfg, key=key, clock=clock)

    uav_port, asv_port = port_base, port_base + 1
    served_uav = bind(end, f"127.0.0.1:{uav_port}", ids.uav, 1)
    try:
        served_asv = bind(end, f"127.0.0.1:{asv_port}", ids.asv, 2)
    except Exception:
        served_uav.close()
        raise
    companion = end(f"udpout:127.0.0.1:{uav_port}", *ids.companion, 3)
    station = end(f"udpout:127.0.0.1:{asv_port}", *ids.station, 4)
    return _Ends(served_uav, served_asv, companion, station)


def bind(end: Callable[..., MavlinkLink], address: str, ids: tuple[int, int], link_id: int):
    """A served link listening on ``address`` (HOST:PORT); ConfigError when it cannot bind."""
    try:
        return end(f"udpin:{address}", *ids, link_id)
    except OSError as exc:
        raise ConfigError(f"port = {address!r}: cannot listen there ({exc.strerror})") from None


def _await(link: MavlinkLink, sources, total: Callable[[], int]) -> None:
    """Wait until ``link`` has every packet its peer wrote (from ``sources``)."""
    if not link.prefetch(lambda: sum(link.received_from[s] for s in sources) >= total()):
        raise TimeoutError(f"lock-step: {total()} packets from {sources} never arrived")


class _Mission:
    """The lock-step mission's sides and the steps they take (see the module docstring)."""

    def __init__(self, sim, ctrl, station, ends: _Ends, clock, flavour, ids: ServedIds):
        self.sim, self.ctrl, self.station, self.ends, self.clock = sim, ctrl, station, ends, clock
        self.ids = ids
        self.served = ServedVehicle(sim, flavour, ends.served_uav, ends.served_asv, clock=clock)
        self.in_flight = False
        self._stall = 0
        config = VehicleConfig(
            telemetry_rate_hz=10.0,
            status_rate_hz=2.0,
            setpoint_rate_hz=10.0,
            offboard_prestream_s=0.2,
            connect_timeout_s=30.0,
        )
        plan = ctrl.plan
        self.vehicle = MavlinkVehicle(
            ends.companion,
            config,
            geo_frame=LocalFrame(plan.home_lat_deg, plan.home_lon_deg),
            clock=clock,
            idle=self._idle,
        )
        station_ids = StationIds(
            uav_system_id=ids.uav[0],
            uav_component_id=ids.uav[1],
            companion_component_id=ids.companion[1],
            asv_system_id=ids.asv[0],
            asv_component_id=ids.asv[1],
        )
        self.station_link = StationLink(ends.station, station_ids, clock=clock, idle=self._idle)
        self.down, self.up = SimCamera(), SimCamera()
        self.launch_s = 0.0
        self.inbox: list = []
        self.station_decoder = StationDecoder(
            station_system_id=ids.station[0], station_component_id=ids.station[1], us=ids.companion
        )
        self.frame_to_setpoint_s: list[float] = []
        self._last_down_s = self._last_up_s = -math.inf

    # ----------------------------------------------------------------- waiting

    def _idle(self, dt: float) -> None:
        """How the vehicle adapter waits: the served side answers; before the flight the
        clock moves on, in flight it stays (an answer is all that is awaited)."""
        served = self.served
        if self.in_flight:
            served.take("uav", expect_from=self.ends.companion)
            self._stall += 1
            if self._stall > 20000:
                raise TimeoutError("lock-step: the vehicle adapter waits for an answer in vain")
            self.ends.companion.wait(0.0005)
            return
        served.serve()
        served.publish()
        self.station_link.poll()
        self.clock.advance(dt)
        self.ends.companion.wait(0.001)

    def _station_ready(self) -> bool:
        sl = self.station_link
        return (
            sl.asv_state() is not None
            and sl.uav.vehicle_time_s() is not None
            and sl.uav.profile is not None
            and sl.uav.telemetry.get("LOCAL_POSITION_NED") is not None
        )

    def preflight(self, takeoff_altitude_m: float) -> None:
        """Connect both sides, request the streams, run the autopilot's handshake (t = 0)."""
        v = self.vehicle
        v.poll()
        self.station_link.poll()
        v.connect()
        if not v.wait_ready(10.0):
            raise TimeoutError("lock-step: the served vehicle sent no position, home, attitude")
        v.takeoff(takeoff_altitude_m)
        if not v.wait_for(lambda: self._station_ready() and v.vehicle_time_s() is not None, 10.0):
            raise TimeoutError("lock-step: the station never saw the ASV and the UAV")
        self.launch_s = math.ceil(self.clock()) + 1.0
        self.clock.now_s = self.launch_s
        self.in_flight = True

    # ----------------------------------------------------------------- one step

    @property
    def time_origin_s(self) -> float:
        """The UAV autopilot's boot time at mission time 0, seconds."""
        return self.launch_s + self.served.boot_s

    def station_tick(self, t: float, force: bool = False):
        """Publish the world at ``t``, deliver the radio to the station, step the station."""
        served, sl, ids = self.served, self.station_link, self.ids
        served.publish(force=force)
        served.relay("asv")
        sources = (ids.uav, ids.asv, ids.companion)
        _await(self.ends.station, sources, lambda: served.written["asv"])
        requests = sl.poll()
        asv = sl.asv_state()
        frame, capture = None, None
        got = self.up.latest()
        if got is not None and got[0] > self._last_up_s:
            capture, raw = got
            self._last_up_s = capture
            frame = raw
        out = self.station.step(t, asv, frame, requests)
        for msg in out.messages:
            sl.send(msg, capture_s=capture if isinstance(msg, RelativePoseReport) else None)
        served.take("asv", expect_from=self.ends.station)
        return out

    def control_tick(self, t: float):
        """Deliver the radio to the companion, step the controller, apply its command."""
        served, v, ids = self.served, self.vehicle, self.ids
        served.relay("uav")
        _await(self.ends.companion, (ids.uav, ids.station), lambda: served.written["uav"])
        self._stall = 0
        messages = v.poll()
        self.inbox += self.station_decoder.decode(messages, time_origin_s=self.time_origin_s)
        state = v.state(time_origin_s=self.time_origin_s)
        taken = time.perf_counter()
        frame = self._down_frame()
        inbox, self.inbox = self.inbox, []
        c = self.ctrl.step(t, state, frame, inbox)
        for msg in c.messages:
            if isinstance(msg, AssistRequest):
                self._send_assist(msg)
        if v.safety_stop is None:
            v.apply(c.command)
        served.take("uav", expect_from=self.ends.companion)
        if frame is not None:  # wall time from the frame to its setpoint at the autopilot
            self.frame_to_setpoint_s.append(time.perf_counter() - taken)
        return c

    def _down_frame(self) -> Frame | None:
        got = self.down.latest()
        if got is None or got[0] <= self._last_down_s:
            return None
        capture, raw = got
        self._last_down_s = capture
        boot_s = self.vehicle.vehicle_time_s(capture)
        return Frame(time_s=boot_s - self.time_origin_s, image=raw.image, camera=raw.camera)

    def _send_assist(self, request: AssistRequest) -> None:
        v, station = self.vehicle, self.ids.station
        length, payload = encode_assist(request, v.vehicle_time_s())
        v.link.send(v.link.mav.tunnel_encode(*station, PAYLOAD_ASSIST, length, payload))

    def step_world(self, command: AutopilotCommand, render_down: bool, render_up: bool):
        """Fly the autopilot's command one step; the cameras' frames into their feeds."""
        out = self.sim.step(
            self.served.command(), STATION_DT_S, render_down=render_down, render_up=render_up
        )
        self.clock.now_s = self.launch_s + self.sim.time_s
        if out.uav.frame is not None:
            self.down.push(self.clock(), out.uav.frame)
        if out.asv.frame is not None:
            self.up.push(self.clock(), out.asv.frame)
        return out

    def after_stop(self) -> int:
        """Fly on ``AFTER_STOP_S`` under the autopilot's failsafe, the companion listening;
        the setpoints that arrived meanwhile."""
        before = self.served.setpoints
        for _ in range(round(AFTER_STOP_S / STATION_DT_S)):
            self.step_world(AutopilotCommand.hold(), False, False)
            self.served.publish()
            sources = (self.ids.uav, self.ids.station)
            _await(self.ends.companion, sources, lambda: self.served.written["uav"])
            self.vehicle.poll()
            self.served.take("uav", expect_from=self.ends.companion)
        return self.served.setpoints - before

    # ----------------------------------------------------------------- counters

    def counters(self, port_base: int, signed: bool) -> dict[str, Any]:
        """The summary's ``mavlink`` block: each end's messages per type and rejections."""
        ends = {
            "companion": self.vehicle.counters(),
            "station": self.station_link.counters(),
            "served": self.served.counters(),
        }
        links = [
            ends["companion"],
            ends["station"],
            ends["served"]["uav_link"],
            ends["served"]["station_link"],
        ]
        return {
            "autopilot": str(self.served.flavour),
            "ports": {"uav": port_base, "station": port_base + 1},
            "signed": signed,
            "rejected": {r.removeprefix("rejected_"): sum(x[r] for x in links) for r in REJECTIONS},
            "landing_target": self.served.scores.summary(),
            "frame_to_setpoint_ms": _latency_ms(self.frame_to_setpoint_s),
            **ends,
        }


def _latency_ms(samples_s: list[float]) -> dict[str, Any]:
    """Median and p95 (ms) of wall-time samples (s), and their number."""
    if not samples_s:
        return {"frames": 0}
    ms = np.asarray(samples_s) * 1000.0
    return {
        "frames": len(samples_s),
        "median": round(float(np.median(ms)), 2),
        "p95": round(float(np.percentile(ms, 95)), 2),
    }


def run_mission_mavlink(
    scenario: Scenario,
    *,
    seed: int,
    params: Params | None = None,
    search: str | None = None,
    autopilot: str = "px4",
    port_base: int = DEFAULT_PORT_BASE,
    key: bytes | None = None,
    progress: bool = False,
    snapshots: bool = True,
    cameras: tuple[PinholeCamera, FisheyeCamera] | None = None,
    heartbeat_stop_s: float | None = None,
    takeoff_altitude_m: float = 1.5,
) -> MissionResult:
    """Fly one mission with every message on MAVLink 2 over local UDP (see the module).

    ``autopilot`` is "px4" or "ardupilot"; ``key`` the 32-byte signing key (None: unsigned
    links); ``port_base`` the UAV link's port (the station's is ``port_base + 1``);
    ``heartbeat_stop_s`` silences the UAV autopilot's heartbeat from that mission time on.
    The summary is :func:`~saliency_landing.runner.run_mission`'s with a ``mavlink`` block.
    """
    if not (isinstance(port_base, int) and 1024 <= port_base <= 65534):
        raise ValueError(f"port_base = {port_base!r}: must be an integer in [1024, 65534]")
    wall0 = time.perf_counter()
    sim, ctrl, station = compose(scenario, seed, params or Params(), search, cameras=cameras)
    out = sim.reset(seed)
    clock, ids = LockstepClock(), ServedIds()
    ends = _open_ends(port_base, key, clock, ids)
    try:
        m = _Mission(sim, ctrl, station, ends, clock, autopilot, ids)
        m.preflight(takeoff_altitude_m)
        if heartbeat_stop_s is not None:
            m.served.heartbeat_stop_s = m.launch_s + float(heartbeat_stop_s)
        rec, outcome, after = _fly(m, scenario, out, progress, snapshots)
        summary = mission_summary(scenario, seed, ctrl, station, sim, rec, outcome, sim.touchdown)
        summary["mavlink"] = m.counters(port_base, key is not None)
        stop = m.vehicle.safety_stop
        if stop is not None:
            summary["abort_reason"] = f"safety stop: {stop.reason} ({stop.detail})"
            summary["mavlink"]["safety_stop_time_s"] = round(stop.local_time_s - m.launch_s, 3)
            summary["mavlink"]["setpoints_after_stop"] = after
    finally:
        ends.close()
    summary["wall_time_s"] = round(time.perf_counter() - wall0, 3)
    return mission_result(summary, rec, ctrl)


def _fly(m: _Mission, scenario: Scenario, out, progress: bool, snapshots: bool):
    """The lock-step loop (:func:`~saliency_landing.runner.run_mission`'s, over MAVLink)."""
    sim, ctrl, station = m.sim, m.ctrl, m.station
    rec = MissionLog(snapshots)
    command = AutopilotCommand.hold()
    outcome, after = None, 0
    bar = progress_bar(scenario) if progress else None
    tick, last_phase, last_wall = 0, ctrl.phase, time.perf_counter()
    while True:
        t = sim.time_s
        m.station_tick(t, force=tick == 0)
        if tick % CONTROL_EVERY == 0:
            c = m.control_tick(t)
            command = c.command
            rec.control(t, out, ctrl, c)
            if ctrl.phase == Phase.ABORT and out.truth.touchdown is None:
                outcome = (Outcome.ABORTED, None)
            if m.vehicle.safety_stop is not None:
                outcome = (Outcome.ABORTED, None)
                after = m.after_stop()
        now = time.perf_counter()
        rec.tick(last_phase, ctrl.phase, now - last_wall)
        last_wall, last_phase = now, ctrl.phase
        if outcome is not None:
            break
        render_down, render_up = cameras_next_step(command, tick, station, t)
        out = m.step_world(command, render_down, render_up)
        tick += 1
        advance_bar(bar, tick, ctrl.phase)
        if (outcome := world_outcome(out, sim, ctrl)) is not None:
            break
    if bar is not None:
        bar.close()
    return rec, outcome, after
