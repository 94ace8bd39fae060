"""The simulator served over MAVLink 2: the UAV's autopilot, the ASV's autopilot, the radio.

:class:`ServedVehicle` stands behind two links, as a SITL vehicle does:

* **the UAV link** (to the companion computer): the simulated UAV's autopilot, system 1
  component 1, as PX4 or ArduPilot Copter would be (``HEARTBEAT`` with its autopilot type and
  custom modes, the streams at the intervals ``MAV_CMD_SET_MESSAGE_INTERVAL`` asks for,
  ``COMMAND_ACK`` for every command, the OFFBOARD / GUIDED handshakes, setpoints from
  ``SET_POSITION_TARGET_LOCAL_NED``, speed limits from ``MAV_CMD_DO_CHANGE_SPEED``, and
  ``LANDING_TARGET`` intake);
* **the station link** (to the deck station): the ASV's autopilot, system 2 component 1
  (``GLOBAL_POSITION_INT`` and ``ATTITUDE``), and the UAV's autopilot as the station hears it
  over the radio (its ``HEARTBEAT``, ``LOCAL_POSITION_NED``, ``ATTITUDE`` and ``TIMESYNC``);
* **the radio** between the companion and the station: their packets pass, signatures intact,
  through the simulator's lossy, delayed UAV-ASV link (:meth:`Simulation.send
  <saliency_landing.sim.simulation.Simulation.send>`), one port message a radio packet as in
  process, so loss and latency draw the same random numbers.

ENU exists on the simulator's side, NED on the wire: the autopilot's local NED origin is the
ENU origin (the helipad at takeoff), rotated by the meridian convergence of the scenario's home.
Nothing is sent on a link before an accepted packet arrived on it (the served side learns its
peer as a UDP server does). Time is the injected ``clock`` (seconds); the autopilot's boot
clock reads ``clock() + boot_s``.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..interfaces.mavlink.autopilots import (
    ARDUPILOT,
    MAV_AUTOPILOT_ARDUPILOTMEGA,
    MAV_AUTOPILOT_PX4,
    MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
    MAV_MODE_FLAG_SAFETY_ARMED,
    PX4,
    CopterMode,
    Flavour,
    Px4AutoSub,
    Px4Main,
    copter_mode,
    px4_mode,
)
from ..interfaces.mavlink.commands import MavCmd, MavResult
from ..interfaces.mavlink.frames import LocalNedFrame
from ..interfaces.mavlink.link import MavlinkLink
from ..interfaces.mavlink.setpoints import command_from_target, target_from_message
from ..interfaces.mavlink.station_link import (
    PAYLOAD_ASSIST,
    PAYLOAD_ASV_PLAN,
    PAYLOAD_CURRENT,
    PAYLOAD_DECK_MOTION,
    PAYLOAD_RELATIVE_POSE,
    decode_assist,
    decode_plan_chunk,
    decode_pose,
)
from ..interfaces.mavlink.vehicle import FORCE_DISARM_MAGIC, SPEED_DEFAULT, SPEED_NO_CHANGE
from ..interfaces.ports import AutopilotCommand, CommandKind, PositionReport
from ..sim.simulation import Simulation
from .radio import LandingTargetScore, Radio
from .streams import (
    MSG_ATTITUDE,
    MSG_BATTERY_STATUS,
    MSG_EXTENDED_SYS_STATE,
    MSG_GLOBAL_POSITION_INT,
    MSG_GPS_RAW_INT,
    MSG_HOME_POSITION,
    MSG_LOCAL_POSITION_NED,
    Snapshot,
    asv_messages,
    uav_message,
)

MAV_TYPE_QUADROTOR, MAV_TYPE_SURFACE_BOAT = 2, 11
MAV_STATE_STANDBY, MAV_STATE_ACTIVE = 3, 4
NS, US = 1_000_000_000, 1_000_000
#: the streams (message id -> interval, s) before anyone asks
DEFAULT_INTERVALS_S = {
    MSG_ATTITUDE: 0.25,
    MSG_LOCAL_POSITION_NED: 0.25,
    MSG_GLOBAL_POSITION_INT: 0.25,
    MSG_GPS_RAW_INT: 1.0,
    MSG_BATTERY_STATUS: 1.0,
    MSG_HOME_POSITION: 1.0,
    MSG_EXTENDED_SYS_STATE: 1.0,
}
#: what the station hears of the UAV's autopilot over the radio at every step
RADIO_TELEMETRY = (MSG_LOCAL_POSITION_NED, MSG_ATTITUDE)
OFFBOARD_TIMEOUT_S = 0.5  #: PX4: OFFBOARD needs a setpoint this recent, and loses it after
GUIDED_VELOCITY_TIMEOUT_S = 3.0  #: ArduPilot: a velocity target stops after this
LAND_SPEED_MPS = 0.7


@dataclass(frozen=True)
class ServedIds:
    """The MAVLink ids on the served network (system, component)."""

    uav: tuple[int, int] = (1, 1)  #: the UAV's autopilot (served)
    companion: tuple[int, int] = (1, 191)  #: the UAV's companion computer
    asv: tuple[int, int] = (2, 1)  #: the ASV's autopilot (served)
    station: tuple[int, int] = (2, 191)  #: the deck station


class _Autopilots:
    """The served autopilots' state and telemetry (see :class:`ServedVehicle`)."""

    def __init__(
        self,
        sim: Simulation,
        flavour: Flavour | str,
        uav_link: MavlinkLink,
        station_link: MavlinkLink,
        *,
        clock: Callable[[], float],
        ids: ServedIds | None = None,
        boot_s: float = 100.0,
    ):
        if sim.last is None:
            raise ValueError("sim: call Simulation.reset(seed) before serving it")
        self.sim, self.clock, self.boot_s = sim, clock, float(boot_s)
        self.flavour = Flavour(flavour)
        self.profile = PX4 if self.flavour is Flavour.PX4 else ARDUPILOT
        self.ids = ids or ServedIds()
        self.links = {"uav": uav_link, "asv": station_link}
        self.written: Counter[str] = Counter()  #: packets written per link
        geo = sim.world.frame
        self.frame = LocalNedFrame(np.zeros(3), geo.convergence_rad)
        lat, lon = round(sim.scenario.home.lat * 1e7), round(sim.scenario.home.lon * 1e7)
        hx, hy = geo.latlon_to_enu(lat * 1e-7, lon * 1e-7)
        #: HOME_POSITION: lat, lon (1e-7 deg) and local NED (3,) m
        self._home = (lat, lon, self.frame.enu_to_ned_position([float(hx), float(hy), 0.0]))
        self.armed = False
        self.custom_mode = (
            px4_mode(Px4Main.POSCTL).custom_mode
            if self.flavour is Flavour.PX4
            else int(CopterMode.STABILIZE)
        )
        self.speed_limit_mps: float | None = None
        self._command = AutopilotCommand.hold()
        self._intervals = dict(DEFAULT_INTERVALS_S)
        self._due: dict[int, float] = {}
        self._next_heartbeat = {"uav": -math.inf, "asv": -math.inf}
        self.heartbeat_stop_s: float | None = None  #: local time the UAV's heartbeat stops
        self.setpoints = 0
        self.last_setpoint_s: float | None = None  #: local time of the latest setpoint
        self.commands: Counter[str] = Counter()
        self.radio = Radio(sim)
        self.scores = LandingTargetScore()
        flavour_px4 = self.flavour is Flavour.PX4
        self._autopilot = MAV_AUTOPILOT_PX4 if flavour_px4 else MAV_AUTOPILOT_ARDUPILOTMEGA

    # ----------------------------------------------------------------- sending

    def _peer(self, name: str) -> bool:
        return sum(self.links[name].received_from.values()) > 0

    def _send(self, name: str, message: Any) -> None:
        if self._peer(name):
            self.links[name].send(message)
            self.written[name] += 1

    def _forward(self, name: str, packet: bytes) -> None:
        if self._peer(name):
            self.links[name].forward(packet)
            self.written[name] += 1

    def boot_ms(self) -> int:
        """The UAV autopilot's ``time_boot_ms`` now."""
        return round((self.clock() + self.boot_s) * 1000) & 0xFFFFFFFF

    # ----------------------------------------------------------------- telemetry

    def publish(self, *, force: bool = False) -> None:
        """Send what is due at ``clock()`` from the simulator's latest output: the UAV's
        heartbeat and the streams asked for (``force``: all now), the UAV's position and
        attitude as the station hears them, the ASV's position and attitude."""
        now = self.clock()
        snap = Snapshot.of(self.sim.last, self.frame, self.boot_ms())
        self.scores.remember(now, snap)
        if self._heartbeat_on(now) and (force or now >= self._next_heartbeat["uav"] - 1e-6):
            self._heartbeat()
        uav_mav = self.links["uav"].mav
        for msg_id, interval in self._intervals.items():
            due = interval > 0 and (force or now + 1e-6 >= self._due.get(msg_id, -math.inf))
            if not due and msg_id not in RADIO_TELEMETRY:
                continue
            msg = uav_message(msg_id, snap, uav_mav, self._home)
            if msg is None:
                continue
            if due:
                last = self._due.get(msg_id, -math.inf)
                nxt = last + interval if math.isfinite(last) else now + interval
                self._due[msg_id] = nxt if nxt > now + 1e-6 else now + interval
                self._send("uav", msg)
                packet = bytes(msg.get_msgbuf()) if self._peer("uav") else None
            else:
                packet = None
            if msg_id in RADIO_TELEMETRY:
                self._forward("asv", packet or self.links["uav"].pack(msg))
        self._asv(now, snap, force)

    def _heartbeat_on(self, now: float) -> bool:
        return self.heartbeat_stop_s is None or now < self.heartbeat_stop_s

    def _heartbeat(self) -> None:
        armed = self.armed and self.sim.last.truth.armed
        base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
        status = MAV_STATE_ACTIVE if armed else MAV_STATE_STANDBY
        mav = self.links["uav"].mav
        msg = mav.heartbeat_encode(
            MAV_TYPE_QUADROTOR, self._autopilot, base, self.custom_mode, status
        )
        self._send("uav", msg)
        packet = bytes(msg.get_msgbuf()) if self._peer("uav") else self.links["uav"].pack(msg)
        self._forward("asv", packet)
        self._next_heartbeat["uav"] = self.clock() + 1.0

    def _asv(self, now: float, snap: Snapshot, force: bool) -> None:
        mav = self.links["asv"].mav
        if force or now >= self._next_heartbeat["asv"] - 1e-6:
            base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            boat = mav.heartbeat_encode(
                MAV_TYPE_SURFACE_BOAT, self._autopilot, base, 0, MAV_STATE_ACTIVE
            )
            self._send("asv", boat)
            self._next_heartbeat["asv"] = now + 1.0
        for msg in asv_messages(snap, mav):
            self._send("asv", msg)


class ServedVehicle(_Autopilots):
    """The simulator's two autopilots and its radio on a UAV link and a station link.

    ``sim`` is a reset :class:`~saliency_landing.sim.simulation.Simulation`; ``flavour`` is
    "px4" or "ardupilot"; ``uav_link`` and ``station_link`` are the served ends (system ids
    of ``ids.uav`` and ``ids.asv``). Each step: :meth:`serve` (or :meth:`take` per link),
    :meth:`publish`, :meth:`relay`, then fly :meth:`command`.
    """

    # ----------------------------------------------------------------- intake

    def serve(self) -> None:
        """Read and answer everything waiting on both links (non-blocking)."""
        self.take("uav")
        self.take("asv")

    def take(self, name: str, *, expect_from: MavlinkLink | None = None) -> None:
        """Handle the messages waiting on link ``name``; with ``expect_from`` (the peer's
        link, lock-step), first wait until every packet that link sent has arrived."""
        link = self.links[name]
        if expect_from is not None:
            source = self.ids.companion if name == "uav" else self.ids.station
            total = expect_from.total_sent
            if not link.prefetch(lambda: link.received_from[source] >= total):
                raise TimeoutError(f"lock-step: {total} packets from {source} never arrived")
        batch: list[tuple[Any, list[tuple[Any, bytes]]]] = []
        for msg in link.receive():
            if name == "uav":
                self._from_companion(msg)
            else:
                self._from_station(msg, batch)

    def _for_uav(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.ids.uav[0]) and tc in (0, self.ids.uav[1])

    def _from_companion(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "COMMAND_LONG" and self._for_uav(msg):
            result = self._execute(msg)
            ack = self.links["uav"].mav.command_ack_encode(
                int(msg.command), int(result), 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
            )
            self._send("uav", ack)
        elif kind == "SET_POSITION_TARGET_LOCAL_NED" and self._for_uav(msg):
            self._setpoint(msg)
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            self._send("uav", self._timesync(msg))
        elif kind == "LANDING_TARGET":
            self.scores.add(msg, self.clock())
        elif kind == "TUNNEL" and msg.payload_type == PAYLOAD_ASSIST:
            if (msg.target_system, msg.target_component) == self.ids.station:
                packet = bytes(msg.get_msgbuf())
                self.radio.send("uav", decode_assist(msg.payload), [(msg, packet)])

    def _from_station(self, msg: Any, batch: list) -> None:
        kind = msg.get_type()
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind == "TIMESYNC" and msg.tc1 == 0:
            self._forward("asv", self.links["uav"].pack(self._timesync(msg)))
            return
        if src != self.ids.station:
            return
        packet = bytes(msg.get_msgbuf())
        if kind == "TUNNEL" and msg.payload_type == PAYLOAD_RELATIVE_POSE:
            group = [(msg, packet)]
            batch.append(("pose", group))
            self.radio.send("asv", decode_pose(msg.payload), group)
        elif kind == "LANDING_TARGET":
            if batch and batch[-1][0] == "pose":
                batch[-1][1].append((msg, packet))  # the same radio packet as its pose
            else:
                self.radio.counts["landing_target_without_pose"] += 1
        elif kind == "GLOBAL_POSITION_INT":
            report = PositionReport(msg.time_boot_ms / 1000.0, msg.lat * 1e-7, msg.lon * 1e-7)
            self.radio.send("asv", report, [(msg, packet)])
            batch.append(("position", None))
        elif kind == "TUNNEL" and msg.payload_type == PAYLOAD_ASV_PLAN:
            chunk = decode_plan_chunk(msg.payload)
            if chunk.index > 0 and batch and batch[-1][0] == ("plan", chunk.key):
                batch[-1][1].append((msg, packet))  # one plan, all its chunks: one radio packet
            else:
                group = [(msg, packet)]
                batch.append((("plan", chunk.key), group))
                self.radio.send("asv", chunk, group)
        elif kind == "TUNNEL" and msg.payload_type == PAYLOAD_CURRENT:
            self.radio.send("asv", ("current", packet), [(msg, packet)])
            batch.append(("current", None))
        elif kind == "TUNNEL" and msg.payload_type == PAYLOAD_DECK_MOTION:
            self.radio.send("asv", ("motion", packet), [(msg, packet)])
            batch.append(("motion", None))

    def _timesync(self, msg: Any) -> Any:
        boot_ns = round((self.clock() + self.boot_s) * NS)
        return self.links["uav"].mav.timesync_encode(boot_ns, int(msg.ts1))

    # ----------------------------------------------------------------- the radio

    def relay(self, receiver: str) -> None:
        """Deliver what the radio has brought ``receiver`` ("uav" or "asv") by now; the UAV's
        autopilot reads the LANDING_TARGETs among it."""
        for msg, packet in self.radio.receive(receiver):
            self._forward(receiver, packet)
            if receiver == "uav" and msg.get_type() == "LANDING_TARGET":
                self.scores.add(msg, self.clock())

    # ----------------------------------------------------------------- commands

    def _execute(self, msg: Any) -> MavResult:
        cmd = int(msg.command)
        self.commands[_command_name(cmd)] += 1
        st = self.sim.last.uav.state
        if cmd == MavCmd.SET_MESSAGE_INTERVAL:
            interval_us = float(msg.param2)
            msg_id = int(msg.param1)
            if interval_us == 0:
                self._intervals[msg_id] = DEFAULT_INTERVALS_S.get(msg_id, 1.0)
            else:
                self._intervals[msg_id] = -1.0 if interval_us < 0 else interval_us / US
            self._due.pop(msg_id, None)
            return MavResult.ACCEPTED
        if cmd == MavCmd.DO_SET_MODE:
            return self._set_mode(int(msg.param2), int(msg.param3))
        if cmd == MavCmd.COMPONENT_ARM_DISARM:
            if msg.param1 == 1.0:
                self.armed = True
            elif not st.landed and int(msg.param2) != FORCE_DISARM_MAGIC:
                return MavResult.DENIED
            else:
                self.armed = False
                self._command = AutopilotCommand(CommandKind.DISARM, camera_on=False)
            self._heartbeat_now()
            return MavResult.ACCEPTED
        if cmd == MavCmd.NAV_TAKEOFF:
            if not self.armed or not self.profile.control_mode.matches(self.custom_mode):
                return MavResult.DENIED
            above = np.array([st.position_enu_m[0], st.position_enu_m[1], float(msg.param7)])
            self._command = AutopilotCommand(CommandKind.POSITION, position_enu_m=above)
            return MavResult.ACCEPTED
        if cmd == MavCmd.NAV_LAND:
            self.custom_mode = self.profile.land_mode.custom_mode
            self._command = AutopilotCommand(
                CommandKind.VELOCITY, velocity_enu_mps=np.array([0.0, 0.0, -LAND_SPEED_MPS])
            )
            self._heartbeat_now()
            return MavResult.ACCEPTED
        if cmd == MavCmd.DO_CHANGE_SPEED:
            speed = float(msg.param2)
            if speed == SPEED_DEFAULT:
                self.speed_limit_mps = None
            elif speed > 0:
                self.speed_limit_mps = speed
            elif speed != SPEED_NO_CHANGE:
                return MavResult.DENIED
            return MavResult.ACCEPTED
        return MavResult.UNSUPPORTED

    def _set_mode(self, main: int, sub: int) -> MavResult:
        if self.flavour is Flavour.PX4:
            if main == Px4Main.OFFBOARD and not self._fresh_setpoint(OFFBOARD_TIMEOUT_S):
                return MavResult.DENIED  # PX4 wants the setpoint stream first
            if main not in set(Px4Main):
                return MavResult.DENIED
            self.custom_mode = px4_mode(
                Px4Main(main), sub if main == Px4Main.AUTO else 0
            ).custom_mode
        else:
            if main not in set(CopterMode):
                return MavResult.DENIED
            self.custom_mode = copter_mode(CopterMode(main)).custom_mode
        self._heartbeat_now()
        return MavResult.ACCEPTED

    def _heartbeat_now(self) -> None:
        if self._heartbeat_on(self.clock()):
            self._heartbeat()

    def _fresh_setpoint(self, age_s: float) -> bool:
        return self.last_setpoint_s is not None and self.clock() - self.last_setpoint_s <= age_s

    def _setpoint(self, msg: Any) -> None:
        try:
            target = target_from_message(msg)
            command = command_from_target(target, self.frame, max_speed_mps=self.speed_limit_mps)
        except ValueError:
            self.commands["setpoint_refused"] += 1
            return
        self.setpoints += 1
        self.last_setpoint_s = self.clock()
        if self.armed and self.profile.control_mode.matches(self.custom_mode):
            self._command = command

    @property
    def in_control_mode(self) -> bool:
        """Whether the autopilot is in the mode setpoints fly in (OFFBOARD / GUIDED)."""
        return self.profile.control_mode.matches(self.custom_mode)

    def command(self) -> AutopilotCommand:
        """What the autopilot flies over the next simulator step (its failsafes applied)."""
        cmd = self._command
        if cmd.kind is CommandKind.DISARM or not self.in_control_mode:
            return cmd
        if self.flavour is Flavour.PX4 and not self._fresh_setpoint(OFFBOARD_TIMEOUT_S):
            # PX4's offboard loss: hold position (AUTO.LOITER)
            self.custom_mode = px4_mode(Px4Main.AUTO, Px4AutoSub.LOITER).custom_mode
            self._command = AutopilotCommand.hold()
            self._heartbeat_now()
        elif cmd.kind is CommandKind.VELOCITY and not self._fresh_setpoint(
            GUIDED_VELOCITY_TIMEOUT_S
        ):
            self._command = AutopilotCommand.hold()  # ArduPilot's GUIDED velocity timeout
        return self._command

    def counters(self) -> dict[str, Any]:
        """Both links' counters and what the autopilots and the radio handled."""
        return {
            "uav_link": self.links["uav"].counters(),
            "station_link": self.links["asv"].counters(),
            "commands": dict(sorted(self.commands.items())),
            "setpoints": self.setpoints,
            "radio": dict(sorted(self.radio.counts.items())),
            "landing_target": self.scores.summary(),
        }


def _command_name(command: int) -> str:
    try:
        return MavCmd(command).name
    except ValueError:
        return str(command)
