"""The offset between the local monotonic clock and the vehicle's boot clock (``TIMESYNC``).

A request carries ``tc1 = 0`` and ``ts1`` = our time in nanoseconds; the vehicle answers
with ``tc1`` = its time and our ``ts1`` echoed. With the answer received at local time
``t2``, the vehicle's clock read ``tc1`` at about ``(ts1 + t2) / 2``; the sample with the
shortest round trip among the last few gives the offset (MAVLink timesync protocol).
"""

from __future__ import annotations

from collections import deque

NS = 1_000_000_000


class TimeSync:
    """Estimates ``vehicle_s - local_s`` from TIMESYNC round trips (seconds)."""

    def __init__(self, window: int = 8, max_round_trip_s: float = 0.5):
        self._samples: deque[tuple[float, float]] = deque(maxlen=window)  # (rtt, offset)
        self.max_round_trip_s = max_round_trip_s

    @staticmethod
    def request(local_s: float) -> tuple[int, int]:
        """``(tc1, ts1)`` of a request sent at local time ``local_s``."""
        return 0, round(local_s * NS)

    @staticmethod
    def answer(ts1: int, local_s: float) -> tuple[int, int]:
        """``(tc1, ts1)`` answering a request from the vehicle (our time, its ts1)."""
        return round(local_s * NS), int(ts1)

    def on_reply(self, tc1: int, ts1: int, local_s: float) -> bool:
        """Take a reply to one of our requests; True if it was used."""
        sent_s, vehicle_s = ts1 / NS, tc1 / NS
        rtt = local_s - sent_s
        if not (0.0 <= rtt <= self.max_round_trip_s):
            return False
        self._samples.append((rtt, vehicle_s - 0.5 * (sent_s + local_s)))
        return True

    @property
    def offset_s(self) -> float | None:
        """``vehicle_s - local_s`` from the shortest recent round trip, or None before any."""
        if not self._samples:
            return None
        return min(self._samples)[1]

    def vehicle_time_s(self, local_s: float) -> float | None:
        """The vehicle's boot-clock time (seconds) at local time ``local_s``, or None."""
        off = self.offset_s
        return None if off is None else local_s + off
