"""A small fake autopilot on a local UDP socket, answering like PX4 or ArduPilot Copter.

It runs in a thread: HEARTBEAT (with its autopilot type and mode), the telemetry streams,
COMMAND_ACK for every command it handles, mode changes, arming, a first-order position
response to SET_POSITION_TARGET_LOCAL_NED, takeoff and landing. Tests switch off its
heartbeat, refuse or drop commands, and change its mode as a pilot would.
"""

from __future__ import annotations

import math
import threading
import time
from collections import Counter, deque

import numpy as np

from saliency_landing.interfaces.mavlink import LinkConfig, open_link
from saliency_landing.interfaces.mavlink.autopilots import (
    ARDUPILOT,
    MAV_AUTOPILOT_ARDUPILOTMEGA,
    MAV_AUTOPILOT_PX4,
    PX4,
    CopterMode,
    Px4Main,
    px4_mode,
)

HOME_LAT_DEG, HOME_LON_DEG = 38.6606, -9.2034
HOME_NED_M = np.array([1.5, -2.0, -0.25])  #: home in the EKF's local frame
MAV_RESULT_ACCEPTED, MAV_RESULT_DENIED, MAV_RESULT_FAILED = 0, 2, 4


class FakeAutopilot:
    """A PX4 (``flavour="px4"``) or ArduPilot (``"ardupilot"``) vehicle, system 1 component 1."""

    def __init__(self, flavour: str = "px4", *, key: bytes | None = None, speed_mps: float = 8.0):
        self.flavour = flavour
        self.profile = PX4 if flavour == "px4" else ARDUPILOT
        config = LinkConfig(
            uri="udpin:127.0.0.1:0", system_id=1, component_id=1, link_id=7, insecure=key is None
        )
        self.link = open_link(config, key=key)
        self.port = self.link.local_address[1]
        self.speed_mps = speed_mps
        self.position_ned = HOME_NED_M.copy()
        self.velocity_ned = np.zeros(3)
        self.yaw_ned = 0.3
        self.target_ned: np.ndarray | None = None
        self.target_velocity: np.ndarray | None = None
        self.armed = False
        self.custom_mode = px4_mode(Px4Main.POSCTL).custom_mode if flavour == "px4" else 0
        self.send_heartbeat = True
        self.refuse: set[int] = set()  #: commands answered MAV_RESULT_DENIED
        self.drop: Counter[int] = Counter()  #: command -> how many sends to ignore
        self.commands: Counter[int] = Counter()  #: command -> sends received
        self.confirmations: dict[int, list[int]] = {}
        self.intervals_us: dict[int, float] = {}
        self.setpoints = 0
        self.last_setpoint_s = -1.0
        self.sent_buffers: deque[bytes] = deque(maxlen=200)
        self._boot = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> FakeAutopilot:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.link.close()

    @property
    def uri(self) -> str:
        return f"udpout:127.0.0.1:{self.port}"

    def boot_ms(self) -> int:
        return int((time.monotonic() - self._boot) * 1000)

    # ----------------------------------------------------------------- loop

    def _run(self) -> None:
        period, next_hb, last = 0.02, 0.0, time.monotonic()
        while not self._stop.is_set():
            self.link.wait(period / 2)
            for msg in self.link.receive():
                self._handle(msg)
            now = time.monotonic()
            self._step(now - last)
            last = now
            if now >= next_hb:
                next_hb = now + 0.1
                if self.send_heartbeat:
                    self._heartbeat()
                self._status()
            self._streams()
            time.sleep(period / 2)

    def _send(self, msg) -> None:
        self.link.send(msg)
        self.sent_buffers.append(bytes(msg.get_msgbuf()))

    def _heartbeat(self) -> None:
        autopilot = MAV_AUTOPILOT_PX4 if self.flavour == "px4" else MAV_AUTOPILOT_ARDUPILOTMEGA
        base = 1 | (128 if self.armed else 0)
        self._send(self.link.mav.heartbeat_encode(2, autopilot, base, self.custom_mode, 4))

    def _status(self) -> None:
        mav = self.link.mav
        lat, lon = int(HOME_LAT_DEG * 1e7), int(HOME_LON_DEG * 1e7)
        x, y, z = (float(v) for v in HOME_NED_M)
        self._send(mav.home_position_encode(lat, lon, 10000, x, y, z, [1, 0, 0, 0], 0, 0, 0))
        self._send(mav.gps_raw_int_encode(0, 3, lat, lon, 10000, 80, 120, 0, 0, 12))
        self._send(mav.battery_status_encode(0, 0, 0, 0, [4000] * 10, 0, 0, 0, 87))
        landed = 2 if self.position_ned[2] < HOME_NED_M[2] - 0.05 else 1
        self._send(mav.extended_sys_state_encode(0, landed))

    def _streams(self) -> None:
        mav, t = self.link.mav, self.boot_ms()
        p, v = self.position_ned, self.velocity_ned
        self._send(mav.local_position_ned_encode(t, *(float(a) for a in p), *(float(a) for a in v)))
        self._send(mav.attitude_encode(t, 0.0, 0.0, self.yaw_ned, 0, 0, 0))
        rel_mm = int(-(p[2] - HOME_NED_M[2]) * 1000)
        lat, lon = int(HOME_LAT_DEG * 1e7), int(HOME_LON_DEG * 1e7)
        hdg = int(math.degrees(self.yaw_ned) % 360 * 100)
        self._send(mav.global_position_int_encode(t, lat, lon, 10000, rel_mm, 0, 0, 0, hdg))

    def _step(self, dt: float) -> None:
        if not self.armed:
            self.velocity_ned = np.zeros(3)
            return
        if self.profile.land_mode.matches(self.custom_mode):
            goal = np.array([*self.position_ned[:2], HOME_NED_M[2]])
        else:
            goal = self.target_ned
        if goal is None and self.target_velocity is not None:
            goal = self.position_ned + self.target_velocity * 0.5
        if goal is None:
            return
        delta = goal - self.position_ned
        dist = float(np.linalg.norm(delta))
        step = min(dist, self.speed_mps * dt)
        move = delta / dist * step if dist > 1e-9 else np.zeros(3)
        self.velocity_ned = move / dt if dt > 0 else np.zeros(3)
        self.position_ned = self.position_ned + move
        if self.profile.land_mode.matches(self.custom_mode) and dist < 1e-3:
            self.armed = False

    # ----------------------------------------------------------------- handlers

    def _handle(self, msg) -> None:
        kind = msg.get_type()
        if kind == "COMMAND_LONG":
            self._command(msg)
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            self.setpoints += 1
            self.last_setpoint_s = time.monotonic()
            mask = msg.type_mask
            self.target_ned = None if mask & 7 else np.array([msg.x, msg.y, msg.z])
            self.target_velocity = None if mask & 56 else np.array([msg.vx, msg.vy, msg.vz])
            if not mask & 1024:
                self.yaw_ned = msg.yaw
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            ns = int((time.monotonic() - self._boot) * 1e9)
            self._send(self.link.mav.timesync_encode(ns, msg.ts1))

    def _ack(self, command: int, result: int) -> None:
        self._send(self.link.mav.command_ack_encode(command, result, 0, 0, 1, 191))

    def _command(self, msg) -> None:
        cmd = int(msg.command)
        self.commands[cmd] += 1
        self.confirmations.setdefault(cmd, []).append(int(msg.confirmation))
        if self.drop[cmd] > 0:
            self.drop[cmd] -= 1
            return
        if cmd in self.refuse:
            return self._ack(cmd, MAV_RESULT_DENIED)
        self._ack(cmd, self._execute(cmd, msg))

    def _execute(self, cmd: int, msg) -> int:
        if cmd == 511:
            self.intervals_us[int(msg.param1)] = msg.param2
        elif cmd == 176:
            return self._set_mode(int(msg.param2), int(msg.param3))
        elif cmd == 400:
            self.armed = msg.param1 == 1.0
        elif cmd == 22:
            if self.flavour == "px4" or not self.armed:
                return MAV_RESULT_FAILED
            self.target_ned = np.array([*self.position_ned[:2], HOME_NED_M[2] - msg.param7])
        elif cmd == 21:
            self.custom_mode = self.profile.land_mode.custom_mode
        else:
            return 3
        return MAV_RESULT_ACCEPTED

    def _set_mode(self, main: int, sub: int) -> int:
        if self.flavour == "px4":
            if main == Px4Main.OFFBOARD and time.monotonic() - self.last_setpoint_s > 0.5:
                return MAV_RESULT_DENIED  # PX4 wants a setpoint stream first
            self.custom_mode = (main << 16) | (sub << 24)
        else:
            self.custom_mode = main
        return MAV_RESULT_ACCEPTED

    def pilot_takes_over(self) -> None:
        """Switch mode as a pilot's RC switch would (PX4 POSCTL, ArduPilot LOITER)."""
        if self.flavour == "px4":
            self.custom_mode = px4_mode(Px4Main.POSCTL).custom_mode
        else:
            self.custom_mode = int(CopterMode.LOITER)
