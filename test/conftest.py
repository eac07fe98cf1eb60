"""Shared fixtures: plans produced once per session and re-checked by the contract tests; the colcon
build of both ROS packages and its environment (test/ros_build.py), once per session."""
import functools
import os
import sys

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from ros_build import ros_env, ros_install  # noqa: E402,F401  (session fixtures)

from uav_manip_planner import api


@functools.lru_cache(maxsize=None)
def planned(scenario: str, variant: str, planner: str = "report", seed: int = 0):
    """A plan of the suite (cached: several tests look at the same run)."""
    return api.plan(scenario, variant, planner=planner, seed=seed, time_limit=120.0)


def front_corner_modes(state, mode: str):
    """Modes at a pose of a square on a table: its front (rightmost) contact in ``mode``, the others
    separate, every cable strained."""
    front = max(range(len(state.env)), key=lambda i: state.env[i].point[0])
    return tuple(mode if i == front else "separate" for i in range(len(state.env))) + ("strained",) * len(state.att)


@pytest.fixture
def plan_of():
    return planned
