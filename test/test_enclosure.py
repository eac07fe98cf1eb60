"""A goal walled off from the start is refused before any search (enclosure.py); the test never
refuses what a disc inside the object could reach."""
import copy
import time
from pathlib import Path

import numpy as np
import pytest

from uav_manip_planner import api, enclosure
from uav_manip_planner.scenario import list_variants, load_scenario

ROOM = str(Path(__file__).parent / "data" / "sealed_room.yaml")


def _flood(grid):
    """8-connected parts of a boolean grid by a plain flood (the reference for enclosure._label)."""
    ref = np.zeros(grid.shape, int)
    n = 0
    for seed in zip(*np.nonzero(grid)):
        if ref[seed]:
            continue
        n += 1
        ref[seed] = n
        stack = [seed]
        while stack:
            i, j = stack.pop()
            for u in (i - 1, i, i + 1):
                for v in (j - 1, j, j + 1):
                    if 0 <= u < grid.shape[0] and 0 <= v < grid.shape[1] and grid[u, v] and not ref[u, v]:
                        ref[u, v] = n
                        stack.append((u, v))
    return ref


def test_the_run_labels_are_the_8_connected_parts():
    rng = np.random.default_rng(0)
    for _ in range(200):
        grid = rng.random((int(rng.integers(1, 25)), int(rng.integers(1, 25)))) < rng.uniform(0.3, 0.8)
        labels, ref = enclosure._label(grid), _flood(grid)
        assert (labels[~grid] == 0).all()
        pairs = set(zip(labels[grid].tolist(), ref[grid].tolist()))
        assert len(pairs) == len(set(labels[grid].tolist())) == len(set(ref[grid].tolist()))


def test_a_goal_in_a_sealed_room_is_refused_at_once_and_one_beside_it_is_not():
    t0 = time.process_time()
    with pytest.raises(ValueError) as e:
        api.plan(ROOM, "into-room", seed=0, time_limit=30)
    assert time.process_time() - t0 < 1.0
    msg = str(e.value)
    assert "variants.into-room.goal: [4.5, 0.3, 0.0]: walled off from the start" in msg, msg
    assert "a disc of radius 0.300 m" in msg
    sc = load_scenario(ROOM, "beside-room")
    assert enclosure.enclosed(sc, sc.start, sc.goal, sc.goal_radius) is None
    api.check_request(sc, sc.start, sc.goal, sc.goal_radius)


@pytest.mark.parametrize("door,walled", [(0.7, False), (0.4, True)])
def test_a_door_lets_in_what_fits_through_it(door, walled):
    """The same room with a door in its left wall: one taller than the box's inscribed disc (0.6 m
    across) opens the room to the test; one well below it keeps it walled off (the square does not
    fit through it at any angle: it contains that disc; the grid's cells make the test pass doors a
    little narrower than the disc, never refuse wider ones)."""
    sc = copy.deepcopy(load_scenario(ROOM, "into-room"))
    wall = next(s for s in sc.environment if s.name == "left_wall")
    wall.vertices = np.array([[3.0, door], [3.2, door], [3.2, 3.0], [3.0, 3.0]])
    assert (enclosure.enclosed(sc, sc.start, sc.goal, sc.goal_radius) is not None) == walled


def test_no_variant_of_the_suites_is_walled_off():
    for name, variant in list_variants():
        sc = load_scenario(name, variant)
        if sc.expect == "plan":
            assert enclosure.enclosed(sc, sc.start, sc.goal, sc.goal_radius) is None, (name, variant)


def test_the_disc_is_inside_the_object():
    for name, variant in list_variants():
        sc = load_scenario(name, variant)
        centre, r = enclosure.inscribed_disc(sc)
        assert r > 0
        angles = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        rim = centre + 0.999 * r * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        from uav_manip_planner.scenario import point_in_polygon
        assert all(any(point_in_polygon(p, poly) for poly in sc.obj.polygons) for p in rim), name
