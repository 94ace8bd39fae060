"""Fixtures of the MAVLink adapter tests: a fake autopilot and a vehicle adapter joined by UDP."""

from __future__ import annotations

import contextlib

import pytest

from saliency_landing.interfaces.mavlink import (
    LinkConfig,
    MavlinkVehicle,
    VehicleConfig,
    open_link,
)

from .fake_autopilot import FakeAutopilot

KEY = bytes(range(32))
FAST = VehicleConfig(offboard_prestream_s=0.3, ack_timeout_s=0.4, connect_timeout_s=5.0)


@contextlib.contextmanager
def flying(flavour: str, *, config: VehicleConfig = FAST, clock=None, idle=None, key: bytes = KEY):
    """A started fake autopilot and a connected vehicle adapter (both closed on exit)."""
    with FakeAutopilot(flavour, key=key) as fake:
        link = open_link(LinkConfig(uri=fake.uri), key=key)
        try:
            vehicle = MavlinkVehicle(link, config, clock=clock, idle=idle)
            vehicle.connect()
            assert vehicle.wait_ready(5.0)
            yield fake, vehicle
        finally:
            link.close()


class ManualClock:
    """A clock the test owns: it moves only when ``advance`` is called (seconds)."""

    def __init__(self, start_s: float = 100.0):
        self.now_s = start_s

    def __call__(self) -> float:
        return self.now_s

    def advance(self, dt_s: float) -> None:
        self.now_s += dt_s


@pytest.fixture(params=["px4", "ardupilot"])
def flavour(request) -> str:
    return request.param
