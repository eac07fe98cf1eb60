"""Shared fixtures: plans produced once per session and re-checked by the contract tests."""
import functools

import pytest

from uav_manip_planner import api


@functools.lru_cache(maxsize=None)
def planned(scenario: str, variant: str, planner: str = "report", seed: int = 0):
    """A plan of the suite (cached: several tests look at the same run)."""
    return api.plan(scenario, variant, planner=planner, seed=seed, time_limit=120.0)


@pytest.fixture
def plan_of():
    return planned
