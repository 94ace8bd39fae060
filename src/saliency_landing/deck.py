"""The deck station on the ASV: the helipad's marker tracker over MAVLink.

:class:`Deck` steps :class:`~.mission.station.HelipadStation` at the camera's rate with the
deck camera's newest frame (stamped with the local clock at capture) and the ASV's state
from its own autopilot, and sends what the station produces through
:class:`~.interfaces.mavlink.station_link.StationLink`: the relative pose to the UAV's
companion, ``LANDING_TARGET`` to the UAV's autopilot in its own form, and the ASV's
position reports. The local clock (``clock``, monotonic seconds) and ``idle`` (wait up to dt
seconds) are injected: the loop reads time only here, at the edge.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from .interfaces.mavlink.station_link import StationLink
from .interfaces.ports import Frame, RelativePoseReport
from .interfaces.video import FrameFeed
from .mission.station import HelipadStation, StationOutput

STATION_RATE_HZ = 30.0  #: the station's tick rate, as the simulator's


class Deck:
    """The station's loop: link in, frames in, the station's messages out."""

    def __init__(
        self,
        link: StationLink,
        station: HelipadStation,
        feed: FrameFeed | None,
        *,
        rate_hz: float = STATION_RATE_HZ,
        idle: Callable[[float], Any] | None = None,
    ):
        if not (math.isfinite(rate_hz) and 0 < rate_hz <= 200):
            raise ValueError(f"rate_hz = {rate_hz!r}: must be in (0, 200] Hz")
        self.link, self.station, self.feed = link, station, feed
        self.rate_hz = float(rate_hz)
        self.clock = link.clock
        self._idle = idle or link.wait
        self._last_frame_s = -math.inf
        self._next_tick_s: float | None = None
        self.ticks = 0
        self.frames_offered = 0
        self.waiting = 0  #: ticks skipped before the ASV's state and the UAV's TIMESYNC

    def step(self) -> StationOutput | None:
        """One station tick (None while waiting for the ASV and the UAV), then wait for the next."""
        now = self.clock()
        if self._next_tick_s is None:
            self._next_tick_s = now
        self._next_tick_s = max(self._next_tick_s, now) + 1.0 / self.rate_hz
        requests = self.link.poll()
        out = self._tick(now, requests)
        while self.clock() < self._next_tick_s:
            self._idle(self._next_tick_s - self.clock())
        return out

    def _tick(self, now: float, requests: list) -> StationOutput | None:
        asv = self.link.asv_state()
        if asv is None or self.link.uav.vehicle_time_s(now) is None:
            self.waiting += 1  # the reports need the ASV's state and the UAV's clock
            return None
        frame, capture_s = None, None
        got = None if self.feed is None else self.feed.latest()
        if got is not None and got[0] > self._last_frame_s and self.station.camera_active(now):
            capture_s, raw = got
            self._last_frame_s = capture_s
            frame = Frame(time_s=capture_s, image=raw.image, camera=raw.camera)
            self.frames_offered += 1
        out = self.station.step(now, asv, frame, requests)
        self.ticks += 1
        for msg in out.messages:
            at = capture_s if isinstance(msg, RelativePoseReport) else None
            self.link.send(msg, capture_s=at)
        return out

    def run(self, *, until: Callable[[], bool] | None = None) -> dict[str, Any]:
        """Tick until ``until()`` holds (forever without it); return :meth:`summary`."""
        while until is None or not until():
            self.step()
        return self.summary()

    def summary(self) -> dict[str, Any]:
        """The station's counts and its link's counters (the summary's ``mavlink`` block)."""
        return {
            "ticks": self.ticks,
            "station_frames": self.station.frames_processed,
            "poses_sent": self.station.poses_sent,
            "motions_sent": self.station.motions_sent,
            "mavlink": self.link.counters(),
        }
