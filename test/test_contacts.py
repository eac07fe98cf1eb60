"""Contacts on worlds made of many pieces: one contact per point of the object, with the friction of
the shape it presses on, and a face on a segmented surface touching at its two ends only."""
import copy
import math

import numpy as np
import pymunk
import pytest

from uav_manip_planner.contacts import ContactDetector
from uav_manip_planner.scenario import EnvironmentShape, load_scenario


def segmented(n: int, x0: float = -1.5, x1: float = 8.0, frictions=(0.3, 0.8)):
    """square_on_surface on a ground of n abutting segments, alternating frictions."""
    sc = copy.deepcopy(load_scenario("square_on_surface", "1"))
    xs = np.linspace(x0, x1, n + 1)
    sc.environment = [EnvironmentShape(f"seg{i}", frictions[i % len(frictions)],
                                       np.array([[a, -1.0], [b, -1.0], [b, 0.0], [a, 0.0]]))
                      for i, (a, b) in enumerate(zip(xs, xs[1:]))]
    return sc, xs


@pytest.mark.parametrize("n", [1, 16, 64])
def test_a_face_on_a_segmented_ground_touches_at_its_corners(n):
    sc, xs = segmented(n)
    det = ContactDetector(sc)
    for x in (0.5, 2.37, 4.111):
        cs = det.detect([x, 0.5, 0.0])
        pts = sorted(c.point[0] for c in cs.contacts)
        assert len(pts) == 2 and pts == pytest.approx([-0.5, 0.5], abs=1e-6), (n, x, pts)
        for c in cs.contacts:  # the friction of the piece under the corner
            wx = x + c.point[0]
            piece = int(np.searchsorted(xs, wx) - 1)
            assert c.mu == pytest.approx(sc.obj.friction * sc.environment[piece].friction), (n, x)


def test_a_corner_on_a_seam_is_one_contact_with_the_lower_friction():
    sc, xs = segmented(16)
    det = ContactDetector(sc)
    seam = xs[5]
    cs = det.detect([seam + 0.5, 0.5, 0.0])  # the left corner exactly on the seam
    left = [c for c in cs.contacts if c.point[0] < 0]
    assert len(left) == 1 and left[0].mu == pytest.approx(0.3)
    cs = det.detect([seam + 0.5 + 0.003, 0.5, 0.0])  # just right of it: on the piece right of the seam
    left = [c for c in cs.contacts if c.point[0] < 0]
    right_piece = sc.environment[5].friction
    assert len(left) == 1 and left[0].mu == pytest.approx(right_piece)


def test_a_turned_square_on_a_segmented_ground_keeps_its_one_corner():
    sc, _ = segmented(64)
    det = ContactDetector(sc)
    h = det.rest_height(3.0, 0.4)
    cs = det.detect([3.0, h, 0.4])
    assert len(cs.contacts) == 1 and cs.max_depth <= sc.max_penetration


@pytest.mark.parametrize("variant,field", [("start-centred", "start"), ("goal-centred", "goal")])
def test_an_overlap_with_coinciding_centres_is_found(variant, field):
    """Where the object's centre and a shape's coincide, the collision library gives no normal and no
    depth; the separating axes still measure the overlap, and the request is refused for it."""
    from pathlib import Path

    from uav_manip_planner import api
    path = str(Path(__file__).parent / "data" / "hidden_block.yaml")
    sc = load_scenario(path, variant)
    q = sc.start if field == "start" else sc.goal
    cs = ContactDetector(sc).detect(q)
    assert cs.max_depth == pytest.approx(0.25, abs=1e-9)  # least push apart: vertically, 0.2 + 0.05
    assert all(np.linalg.norm(c.normal) == pytest.approx(1.0) for c in cs.contacts)
    with pytest.raises(ValueError, match=rf"{field}: .*overlaps environment shape 'block' by 0.2500 m"):
        api.check_request(sc, sc.start, sc.goal, sc.goal_radius)


@pytest.mark.parametrize("name,variant", [("terrain_crossing", "free"), ("segmented_ground", "slide"),
                                          ("tee_onto_ledge", "lift"), ("square_over_bump", "1")])
def test_direct_collisions_are_those_of_a_space_query(name, variant):
    """ContactDetector collides the object's polygons with the environment shapes its bounding box meets,
    by chipmunk's cpShapesCollide: the same shapes and contact points as pymunk's Space.shape_query
    (which calls that routine for every shape its own index finds), resting and in the air."""
    sc = load_scenario(name, variant)
    det = ContactDetector(sc)
    space = pymunk.Space()  # the same geometry in a space of its own, for its query
    env = {}
    for i, shape in enumerate(sc.environment):
        poly = pymunk.Poly(space.static_body, [tuple(v) for v in shape.vertices])
        space.add(poly)
        env[poly] = i
    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    shapes = [pymunk.Poly(body, [tuple(v) for v in p], radius=det.margin) for p in sc.obj.polygons]
    space.add(body, *shapes)
    rng = np.random.default_rng(3)
    (x0, x1), (y0, _) = sc.bounds["x"], sc.bounds["y"]
    touching = 0
    for _ in range(150):
        x, th = rng.uniform(x0, x1), rng.uniform(-math.pi, math.pi)
        rest = det.rest_height(x, th)
        y = (rest if rest is not None else y0 + 0.5) + rng.choice([0.0, 1e-4, -1e-3, 0.02])
        det.body.position, det.body.angle = (x, y), th
        body.position, body.angle = (x, y), th
        space.reindex_shapes_for_body(body)
        for k, shape in enumerate(shapes):
            direct = {i: cps for i, cps in det._collisions(k)}
            queried = {env[info.shape]: info.contact_point_set for info in space.shape_query(shape)
                       if info.shape in env}
            assert set(direct) == set(queried)
            for i, cps in direct.items():
                ref = queried[i]
                assert (cps.normal.x, cps.normal.y) == tuple(ref.normal) and cps.count == len(ref.points)
                for a, b in zip(cps.points[0:cps.count], ref.points):
                    assert ((a.pointA.x, a.pointA.y), a.distance) == (tuple(b.point_a), b.distance)
            touching += bool(direct)
    assert touching > 50  # most poses meet the environment


def _described(cs):
    return [(c.point.round(12).tolist(), c.normal.round(12).tolist(), c.mu, c.shape, round(c.depth, 12))
            for c in cs.contacts], round(cs.max_depth, 12)


def test_detectors_of_one_world_share_its_chipmunk_shapes_and_answer_as_their_own():
    """Two detectors of one world in one thread share its chipmunk shapes (built once: a node's
    requests and a benchmark's runs in a world of many shapes); detections interleaved between
    them, at other poses each, are those of a detector built in another thread, which has its own."""
    import threading
    sc = load_scenario("terrain_crossing", "free")
    a, b = ContactDetector(sc), ContactDetector(sc)
    assert a.body is b.body and a._shapes_c == b._shapes_c
    rng = np.random.default_rng(5)
    poses = []
    for _ in range(80):
        x, th = rng.uniform(-1.0, 9.0), rng.uniform(-math.pi, math.pi)
        poses.append((x, a.rest_height(x, th) or 0.5, th))
    shared = [_described((a if i % 2 else b)._detect(*q)) for i, q in enumerate(poses)]
    own = {}

    def in_another_thread():
        c = ContactDetector(sc)
        own["body"] = c.body
        own["found"] = [_described(c._detect(*q)) for q in poses]
    t = threading.Thread(target=in_another_thread)
    t.start()
    t.join()
    assert own["body"] is not a.body
    assert shared == own["found"]
    assert sum(bool(found) for found, _ in shared) > 40  # most of the poses rest on the terrain
    # a scenario changed after its detectors were built: a new detector sees the change, the old
    # ones keep the geometry they were built on
    ground = next(i for i, sh in enumerate(sc.environment) if sh.name == "ground_0")
    sc.environment[ground].vertices[:, 1] -= 0.5  # ground_0 half a metre lower
    q = (0.0, 0.3, 0.0)  # resting on ground_0 as it was
    moved = ContactDetector(sc)
    assert moved.body is not a.body
    assert ground in {c.shape for c in a._detect(*q).contacts}
    assert ground not in {c.shape for c in moved._detect(*q).contacts}


@pytest.mark.parametrize("short", [0.0049, 0.001, 1e-5])
def test_a_corner_short_of_a_table_is_not_held_up_by_it(short):
    """A square slid off one table towards another, level with both tops: its corner a few millimetres
    short of the far table's corner is within the detection margin of it, and chipmunk gives that
    pair the far top's normal; a support there would hold up a point with nothing under it. No
    contact on the far table then, the near table's edge under the face kept (a cantilever, as
    it is), and once the corner is over the far table, its contact there."""
    sc = copy.deepcopy(load_scenario("square_on_surface", "1"))
    sc.environment = [EnvironmentShape("near", 0.5, np.array([[-2.0, -1.0], [2.0, -1.0], [2.0, 0.0], [-2.0, 0.0]])),
                      EnvironmentShape("far", 0.5, np.array([[2.6, -1.0], [6.0, -1.0], [6.0, 0.0], [2.6, 0.0]]))]
    det = ContactDetector(sc)
    x = 2.1 - short  # the square's right corner at 2.6 - short
    cs = det.detect([x, 0.5, 0.0])
    assert {sc.environment[c.shape].name for c in cs.contacts} == {"near"}
    assert sorted(round(float(c.point[0]), 6) for c in cs.contacts) == pytest.approx([-0.5, 2.0 - x], abs=1e-6)
    over = det.detect([2.1 + 0.01, 0.5, 0.0])  # the corner 1 cm over the far table
    assert {sc.environment[c.shape].name for c in over.contacts} == {"near", "far"}


def test_the_depth_alone_is_the_detections_depth():
    """ContactDetector.shape_depths (the planner's tests between its probes) gives detect's max_depth,
    shape by shape, without its contacts: on poses resting, sunk, turned and in the air."""
    sc = load_scenario("terrain_crossing", "free")
    det, fresh = ContactDetector(sc), ContactDetector(sc)
    rng = np.random.default_rng(5)
    deep = 0
    for _ in range(300):
        x, th = rng.uniform(-1.0, 9.0), rng.uniform(-math.pi, math.pi)
        rest = det.rest_height(x, th)
        q = [x, (rest if rest is not None else 1.0) + rng.choice([0.0, -0.003, -0.02, -0.2, 0.05]), th]
        d = max([0.0] + list(fresh.shape_depths(q).values()))  # before any detection of the pose
        assert d == det.detect(q).max_depth
        deep += d > 0.01
    assert deep > 50
