"""The radio between the UAV and the ASV, and the LANDING_TARGETs the UAV's autopilot gets.

:class:`Radio` carries packets through the simulator's lossy, delayed UAV-ASV link
(:class:`~saliency_landing.sim.comms.Link`): one port message (a pose, a position report, an
assistance request) is one radio packet, as in process, so loss and latency draw the same
random numbers; the MAVLink packets that carry it travel with it, signatures intact.
:class:`LandingTargetScore` scores each ``LANDING_TARGET`` against the simulator's truth at the
frame's capture.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from typing import Any

import numpy as np

from ..interfaces.mavlink.frames import body_frd_to_ned_matrix
from ..interfaces.mavlink.landing_target import MAV_FRAME_BODY_FRD, MAV_FRAME_LOCAL_NED
from .streams import Snapshot

US = 1_000_000


class Radio:
    """Port messages on the simulator's link, each with the MAVLink packets that carry it."""

    def __init__(self, sim):
        self.sim = sim
        self._air: dict[int, tuple[Any, list[tuple[Any, bytes]]]] = {}
        self.counts: Counter[str] = Counter()

    def send(self, sender: str, message: Any, packets: list[tuple[Any, bytes]]) -> None:
        """Put ``message`` (from "uav" or "asv") on the air; ``packets`` = (msg, bytes) pairs,
        to which later packets of the same radio frame may still be appended."""
        self.counts[f"{sender}_sent"] += 1
        if self.sim.send(sender, message):
            self._air[id(message)] = (message, packets)
        else:
            self.counts[f"{sender}_lost"] += 1

    def receive(self, receiver: str) -> list[tuple[Any, bytes]]:
        """The packets the link has delivered to ``receiver`` by now, oldest first."""
        out: list[tuple[Any, bytes]] = []
        for message in self.sim.receive(receiver):
            entry = self._air.pop(id(message), None)
            if entry is not None:
                out += entry[1]
                self.counts[f"delivered_to_{receiver}"] += 1
        return out


class LandingTargetScore:
    """The LANDING_TARGETs received, each scored by its UAV-to-target vector's error (m)."""

    def __init__(self, span: int = 240):
        self._history: deque[tuple[int, Snapshot]] = deque(maxlen=span)
        self.received: list[dict[str, float]] = []

    def remember(self, local_s: float, snap: Snapshot) -> None:
        """Keep the snapshot of local time ``local_s`` (the station stamps frames with it)."""
        key = round(local_s * US)
        if not self._history or self._history[-1][0] != key:
            self._history.append((key, snap))

    def add(self, msg: Any, local_s: float) -> None:
        """Score one LANDING_TARGET received at local time ``local_s``: MAV_FRAME_LOCAL_NED
        minus the UAV's position then, or MAV_FRAME_BODY_FRD rotated by its attitude then,
        against the true UAV-to-deck-camera vector at the capture (``time_usec``)."""
        key = int(msg.time_usec)
        snap = next((s for k, s in reversed(self._history) if k == key), None)
        entry = {"time_s": local_s, "frame": int(msg.frame), "error_m": math.nan}
        if snap is not None and msg.position_valid:
            xyz = np.array([msg.x, msg.y, msg.z], dtype=np.float64)
            vec = None
            if int(msg.frame) == MAV_FRAME_LOCAL_NED:
                vec = xyz - snap.position_ned_m
            elif int(msg.frame) == MAV_FRAME_BODY_FRD:
                vec = body_frd_to_ned_matrix(*snap.attitude_frd_rad) @ xyz
            if vec is not None:
                entry["error_m"] = float(np.linalg.norm(vec - snap.truth_to_deck_ned_m))
        self.received.append(entry)

    def summary(self) -> dict[str, Any]:
        """Count, frames, rate (Hz, first to last) and error (m: median, p95, max)."""
        lts = self.received
        if not lts:
            return {"received": 0}
        span = lts[-1]["time_s"] - lts[0]["time_s"]
        errors = [e["error_m"] for e in lts if math.isfinite(e["error_m"])]
        out: dict[str, Any] = {
            "received": len(lts),
            "frames": sorted({e["frame"] for e in lts}),
            "rate_hz": round((len(lts) - 1) / span, 2) if span > 0 else None,
            "scored": len(errors),
        }
        if errors:
            out["error_m"] = {
                "median": round(float(np.median(errors)), 4),
                "p95": round(float(np.percentile(errors, 95)), 4),
                "max": round(float(max(errors)), 4),
            }
        return out
