"""Shared fixtures of the simulator's tests."""

from __future__ import annotations

import numpy as np
import pytest

from saliency_landing.sim.scenario import Scenario, scenario_from_dict
from saliency_landing.sim.world import World


@pytest.fixture
def make_scenario():
    """``make_scenario(surface={...}, target={...}, ...)``: a validated test scenario."""

    def make(**sections) -> Scenario:
        return scenario_from_dict({"name": "test", **sections})

    return make


@pytest.fixture
def make_world(make_scenario):
    """``make_world(seed=0, **sections)``: a :class:`World` of a test scenario."""

    def make(seed: int = 0, **sections) -> World:
        return World(make_scenario(**sections), np.random.default_rng(seed))

    return make
