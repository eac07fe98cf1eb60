"""Drone bodies: discs of a radius that keep clear of everything and of each other, also in flight
between waypoints; taut cables that neither cross nor pass through the object or the environment.
The planner's placement (mechanics/bodies.py) and the independent checker (check.py) both hold it."""
import copy
import textwrap

import numpy as np
import pytest

from uav_manip_planner import api, bodies, check, plan_io, se2
from uav_manip_planner import mechanics as mc
from uav_manip_planner.check import check_plan
from uav_manip_planner.scenario import load_scenario

PLANK = textwrap.dedent("""
    name: plank
    environment: plain_surface
    object:
      name: plank
      mass: 1.2
      friction: 1.0
      polygons: [[[-1.0, -0.1], [1.0, -0.1], [1.0, 0.1], [-1.0, 0.1]]]
    drones:
      - {name: d0, model: standard, attachment: [-0.1, 0.1]}
      - {name: d1, model: standard, attachment: [0.1, 0.1]}
      - {name: d2, model: standard, attachment: [0.9, 0.1]}
    bounds: {x: [-1, 6], y: [0, 4]}
    variants:
      "1": {start: [0.5, 1.5, 0.0], goal: [3.0, 1.5, 0.0]}
    """)


@pytest.fixture(scope="module")
def plank(tmp_path_factory):
    path = tmp_path_factory.mktemp("plank") / "plank.yaml"
    path.write_text(PLANK)
    return load_scenario(str(path), "1")


def test_radius_is_in_the_scenario_and_the_plan():
    sc = load_scenario("square_on_surface", "1")
    assert all(d.radius == pytest.approx(0.1) for d in sc.drones)
    r = api.plan("square_with_single_drone", "4", seed=0, time_limit=30)
    assert [d["radius"] for d in r.document["drones"]] == [0.1]


def test_a_plan_with_a_bodiless_drone_is_refused_by_name():
    """A drone's radius of 0 (or less) in a plan document is named, not divided by."""
    doc = api.plan("square_with_single_drone", "4", seed=0, time_limit=30).document
    for bad in (0, -0.1, "0.1", True, float("nan")):
        doc = copy.deepcopy(doc)
        doc["drones"][0]["radius"] = bad
        errs = check_plan(doc)
        assert errs == [f"drones[0] ({doc['drones'][0]['name']}): radius {bad!r}: a drone's body is a disc of "
                        "positive radius"], errs


def test_two_drones_hanging_side_by_side_are_refused(plank):
    """Attachments 0.2 m apart and both cables straight up would put the 0.1 m discs 0.2 m apart:
    touching is allowed, closer is not; pulled apart (the cables fanned out) they are fine."""
    m = mc.Mechanics(plank)
    st = m.state(plank.start)
    modes = ("strained", "strained", "strained")
    lam = m.solve_forces_towards(st, modes, np.array([[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]]))
    ds = m.drones(st, modes, lam)
    assert np.linalg.norm(ds.positions[0] - ds.positions[1]) == pytest.approx(0.2, abs=1e-6)
    assert ds.valid, ds.reason  # exactly touching
    bigger = copy.deepcopy(plank)
    for d in bigger.drones:
        d.radius = 0.12
    mb = mc.Mechanics(bigger)
    ds = mb.drones(mb.state(plank.start), modes, lam)
    assert not ds.valid and "d0 and d1" in ds.reason and "apart" in ds.reason
    fanned = mb.solve_forces_towards(mb.state(plank.start), modes,
                                     np.array([[-0.6, 0.8], [0.6, 0.8], [0.6, 0.8]]))
    ds = mb.drones(mb.state(plank.start), modes, fanned)
    assert ds.valid, ds.reason
    assert np.linalg.norm(ds.positions[0] - ds.positions[1]) >= 0.24


def test_crossing_cables_are_refused(plank):
    m = mc.Mechanics(plank)
    st = m.state(plank.start)
    modes = ("strained", "strained", "strained")
    # d0 pulls up-right, d1 up-left: from attachments 0.2 m apart their cables cross
    lam = m.solve_forces_towards(st, modes, np.array([[0.6, 0.8], [-0.6, 0.8], [0.0, 1.0]]))
    ds = m.drones(st, modes, lam)
    assert not ds.valid and "cross" in ds.reason


def test_a_cable_through_the_environment_is_refused():
    """The square resting under a ledge: a cable pulling straight up would pass through the ledge."""
    sc = load_scenario("square_on_surface", "1")
    sc.environment.append(type(sc.environment[0])(name="ledge", friction=0.5,
                                                  vertices=np.array([[-1.2, 0.9], [0.2, 0.9], [0.2, 1.1],
                                                                     [-1.2, 1.1]])))
    m = mc.Mechanics(sc)
    st = m.state(sc.start)
    modes = ("fixed",) * len(st.env) + ("strained", "strained")
    lam = m.solve_forces_towards(st, modes, np.array([[0.0, 1.0], [0.0, 1.0]]))
    ds = m.drones(st, modes, lam)
    assert not ds.valid and "drone_0" in ds.reason and "through the environment" in ds.reason


def test_a_loose_cable_through_the_environment_is_refused_and_avoided():
    """A loose cable is taken straight: a drone hovering above a shelf over its hook would need its
    cable through the shelf. The planner does not keep a loose drone there, nor hover it there (it
    hovers beside the shelf), and the checker refuses a plan that does."""
    sc = load_scenario("square_on_surface", "1")
    shelf = type(sc.environment[0])(name="shelf", friction=0.5,
                                    vertices=np.array([[-0.6, 1.3], [0.2, 1.3], [0.2, 1.4], [-0.6, 1.4]]))
    sc.environment.append(shelf)
    m = mc.Mechanics(sc)
    st = m.state(sc.start)
    attach = st.q[:2] + np.array([c.point for c in st.att]) @ se2.rotation(st.q[2]).T
    above = np.array([[attach[0][0], 1.6], [attach[1][0], 1.9]])  # drone_0 over the shelf, drone_1 clear
    assert m.bodies.drone_clear(0, above[0], st.q)  # its disc is free: only its cable is not
    reason = m.bodies.placement_problem(st.q, attach, above, [False, True])
    assert reason == "drone_0: its cable passes through the environment"
    modes = ("fixed",) * len(st.env) + ("loose", "strained")
    lam = m.solve_forces(st, modes)
    ds = m.drones(st, modes, lam, previous=above)
    assert not np.allclose(ds.positions[0], above[0])  # not kept above the shelf
    # straight up, the slack place, is under the shelf's cable shadow too: the drone hovers beside
    # the shelf instead (the fan of directions), its disc and its cable clear
    assert ds.valid, ds.reason
    p0 = ds.positions[0]
    assert p0[0] > 0.2 + m.bodies.radii[0] and m.bodies.drone_clear(0, p0, st.q)
    assert not m.bodies.cable_in_environment(attach[0], p0)
    assert np.isclose(np.linalg.norm(p0 - attach[0]), mc.SLACK_FRACTION * sc.drones[0].cable_length)
    moved = copy.deepcopy(sc)
    moved.environment[-1].vertices[:, 0] -= 0.5  # the shelf off to the side: up is free again
    mm = mc.Mechanics(moved)
    ds = mm.drones(mm.state(sc.start), modes, lam, previous=above)
    assert ds.valid, ds.reason
    assert np.allclose(ds.positions[0], above[0])  # kept where it was: its cable is clear now
    # the checker: a plan whose loose drone waits above the shelf
    r = api.plan("square_on_surface", "1", seed=0, time_limit=30)
    doc = copy.deepcopy(r.document)
    doc["environment"].append({"name": "shelf", "friction": 0.5, "vertices": shelf.vertices.tolist()})
    w = doc["waypoints"][0]
    att = next(c for c in w["contacts"] if c["type"] == "attachment" and c["drone"] == 0)
    px, py = att["point"]
    doc["environment"][-1]["vertices"] = [[px - 0.3, py + 0.3], [px + 0.3, py + 0.3], [px + 0.3, py + 0.35],
                                          [px - 0.3, py + 0.35]]
    att["mode"], att["force"] = "loose", [0.0, 0.0]
    w["drone_positions"][0] = [px, py + 0.6]
    assert any("drone_0's cable passes through shelf" in e for e in check_plan(doc))


def test_flight_between_waypoints_keeps_the_bodies_apart(plank):
    m = mc.Mechanics(plank)
    a = np.array([[0.0, 2.0], [1.0, 2.0], [3.0, 2.0]])
    b = np.array([[1.0, 2.0], [0.0, 2.0], [3.0, 2.0]])  # d0 and d1 swap places: they meet half way
    assert not m.flight_ok(a, b)
    assert "d0 and d1" in m.bodies.flight_problem(a, b)
    b_round = np.array([[1.0, 2.0], [0.0, 2.5], [3.0, 2.0]])  # d1 passes 0.25 m above the middle
    assert m.flight_ok(a, b_round)
    assert not m.flight_ok(a, b_round, max_jump=1.0)  # d1 moves 1.12 m
    assert bodies.closest_in_flight(a, a, m.bodies.radii) is None


def square_world(name: str, shape: str, goal: str, extra: str = "") -> str:
    """A scenario file: the package's square, two drones at its top corners, a ground and one more
    environment shape (``shape``: its vertices), the square resting at x 0.5 or 2.0 (``goal`` its
    variant's start and goal); ``extra``: more top-level lines."""
    return textwrap.dedent(f"""
        name: {name}
        environment:
          name: {name}
          shapes:
            - {{name: ground, friction: 0.5, vertices: [[-1, -1], [6, -1], [6, 0], [-1, 0]]}}
            - {{name: {name}, friction: 0.5, vertices: {shape}}}
        object: square
        drones:
          - {{name: d0, model: standard, attachment: [-0.5, 0.5]}}
          - {{name: d1, model: standard, attachment: [0.5, 0.5]}}
        bounds: {{x: [-1, 6], y: [0, 4]}}
        variants:
          "1": {goal}
        """) + extra


WALLED = square_world("wall", "[[2.0, 1.5], [2.3, 1.5], [2.3, 4.0], [2.0, 4.0]]",
                      "{start: [0.5, 0.5, 0.0], goal: [4.0, 0.5, 0.0]}")


def test_a_drone_does_not_fly_through_a_shape_between_waypoints(tmp_path):
    """Both ends clear, the straight flight between them through the wall: refused by the planner's
    flight test and named by the checker; the same ends with a flight below the wall pass."""
    path = tmp_path / "walled.yaml"
    path.write_text(WALLED)
    m = mc.Mechanics(load_scenario(str(path), "1"))
    a = np.array([[1.5, 2.5], [0.0, 3.5]])
    b = np.array([[2.8, 2.5], [0.0, 3.5]])  # d0 from left of the wall to right of it, at its height
    assert m.bodies.drone_clear(0, a[0], np.zeros(3)) and m.bodies.drone_clear(0, b[0], np.zeros(3))
    assert m.bodies.flight_problem(a, b) == "d0 flies through wall on the way"
    assert not m.flight_ok(a, b)
    below = np.array([[2.8, 1.3], [0.0, 3.5]])  # 0.2 m under the wall's foot: the body (0.1) clears it
    assert m.flight_ok(np.array([[1.5, 1.3], [0.0, 3.5]]), below)
    grazing = np.array([[2.8, 1.45], [0.0, 3.5]])  # 0.05 under it: the disc grazes the wall
    assert not m.flight_ok(np.array([[1.5, 1.45], [0.0, 3.5]]), grazing)


def test_a_drone_does_not_pass_through_the_object_on_its_way(plank):
    """The object moves meanwhile: a drone that stays where a turning plank sweeps, or one that flies
    across a plank that rests, is refused when the object's poses are given; one that flies
    around it passes."""
    m = mc.Mechanics(plank)
    far = [[-3.0, 3.0], [-3.0, 4.0]]  # d1, d2 far away and still
    q = np.array([2.0, 1.0, 0.0])
    across = np.array([[2.0, 1.5], *far]), np.array([[2.0, 0.5], *far])  # d0 from above it to under it
    assert m.bodies.drone_clear(0, across[0][0], q) and m.bodies.drone_clear(0, across[1][0], q)
    assert m.flight_ok(*across)  # without the poses: only the environment and the drones
    assert m.bodies.flight_problem(*across, q, q) == "d0 flies through the object on the way"
    around = np.array([[3.3, 1.5], *far]), np.array([[3.3, 0.5], *far])  # past the plank's end (x 3.0)
    assert m.flight_ok(*around, qa=q, qb=q)
    still = np.array([[2.7, 1.5], *far])  # above the plank's right end; the plank turns 1.2 rad up,
    turned = q + np.array([0.0, 0.0, 1.2])  # through where the drone is (at 0.6 rad) and past it
    assert m.bodies.drone_clear(0, still[0], q) and m.bodies.drone_clear(0, still[0], turned)
    assert m.flight_ok(still, still)
    assert not m.flight_ok(still, still, qa=q, qb=turned)


LAMP_START_GOAL = "{start: [2.0, 0.5, 0.0], goal: [2.3, 0.5, 0.0]}"
LAMP = square_world("lamp", "[[1.45, 1.45], [1.65, 1.45], [1.65, 1.55], [1.45, 1.55]]", LAMP_START_GOAL)


def test_a_cable_does_not_sweep_through_a_shape_between_waypoints(tmp_path):
    """A small block above the hook: the cable leans left of it at one waypoint and right of it at the
    next, clear at both, while the drone flies over it; on the way the cable sweeps through the
    block. The planner's flight test refuses it (with the object's poses) and the checker names
    it; leaning left at both ends passes."""
    path = tmp_path / "lamp.yaml"
    path.write_text(LAMP)
    sc = load_scenario(str(path), "1")
    m = mc.Mechanics(sc)
    q = np.array([2.0, 0.5, 0.0])  # hook d0 at (1.5, 1.0)
    a = np.array([[0.9, 1.8], [2.5, 2.0]])  # d0's cable 1 m up-left of its hook, left of the lamp
    b = np.array([[2.1, 1.8], [2.5, 2.0]])  # 1 m up-right: right of the lamp; the drone passes 0.25 m over it
    for pos in (a, b):
        assert m.bodies.placement_problem(q, q[:2] + np.array([[-0.5, 0.5], [0.5, 0.5]]), pos, [True, False]) is None
    assert m.bodies.flight_problem(a, b) is None  # the drones alone fly clear
    assert m.bodies.flight_problem(a, b, q, q) == "d0's cable sweeps through the environment on the way"
    left = np.array([[0.95, 1.835], [2.5, 2.0]])
    assert m.bodies.flight_problem(a, left, q, q) is None
    r = api.plan(str(path), "1", seed=0, time_limit=30)
    assert r.success and check_plan(r.document) == []
    bad = copy.deepcopy(r.document)
    w0, w1 = bad["waypoints"][0], bad["waypoints"][1]
    hook = [next(np.asarray(c["point"]) for c in w["contacts"] if c["type"] == "attachment" and c["drone"] == 0)
            for w in (w0, w1)]
    w0["drone_positions"][0] = list(hook[0] + [-0.6, 0.8])
    w1["drone_positions"][0] = list(hook[1] + [0.6, 0.8])
    sweeps = [e for e in check_plan(bad) if "sweeps" in e]
    assert len(sweeps) == 1 and sweeps[0].startswith("waypoint 0->1: d0's cable sweeps through lamp on the way")


def test_the_flight_past_a_moving_object_is_never_passed_where_it_meets_it(plank):
    """Random straight flights past the plank while it moves along a constant body twist: wherever
    the flight test passes one, the drone's disc is clear of the object at 1000 poses along the
    way (the chord bound never lets a meeting through); and a flight the test refuses does come
    within the radius somewhere (the chord bound only decides when to sample, never refuses)."""
    m = mc.Mechanics(plank)
    b = m.bodies
    rng = np.random.default_rng(12)
    ts = np.linspace(0.0, 1.0, 1001)

    def least_gap(pa, pb, qa, qb):  # the drone centre's least depth in the object grown by g, as g
        v = se2.body_velocity(qa, qb)
        lo = np.inf
        for t in ts:
            q = se2.integrate(qa, v, t)
            p = se2.rotation(q[2]).T @ (pa + t * (pb - pa) - q[:2])
            # HalfPlanes.contains(x, y, g) holds for g >= -min(a x + b y - c): the gap in its terms
            lo = min(lo, max(-min(a * p[0] + bb * p[1] - c for a, bb, c in h.planes) for h in b.obj.planes))
        return lo
    passed = refused = 0
    for _ in range(400):
        qa = np.array([2.0, 1.0, rng.uniform(-0.5, 0.5)])
        qb = qa + rng.normal(0.0, [0.3, 0.3, 0.4])
        pa, pb = rng.uniform([0.5, -0.3], [3.5, 2.3], (2, 2))
        if not (b.drone_clear(0, pa, qa) and b.drone_clear(0, pb, qb)):
            continue
        gap = least_gap(pa, pb, qa, qb)
        if b.flight_clear_of_object(0, pa, pb, qa, qb):
            passed += 1
            assert gap > 0.1
        else:
            refused += 1
            assert gap <= 0.1 + 0.01  # the sampling a quarter radius apart, not the chord bound
    assert passed > 50 and refused > 50


def _checker_on_the_way(sc, a, b, qa, qb):
    """What the independent checker finds on the flight from drone positions a to b while the object
    moves from qa to qb (its flight and cable-sweep tests, as check_plan runs them)."""
    env = [np.asarray(s.vertices, float) for s in sc.environment]
    drones = plan_io.drone_entries(sc)
    polys = [np.asarray(p, float) for p in sc.obj.polygons]
    wa = {"drone_positions": np.asarray(a).tolist(), "object_pose": list(qa)}
    wb = {"drone_positions": np.asarray(b).tolist(), "object_pose": list(qb)}
    boxes, convex = check._Boxes(env), [check._Convex(e) for e in env]
    reach = max(float(np.linalg.norm(p, axis=1).max()) for p in polys)
    names = [s.name for s in sc.environment]
    return (check._check_flight("w", wa, wb, drones, convex, names, boxes, [check._Convex(p) for p in polys], reach)
            + check._check_cable_sweep("w", wa, wb, drones, convex, names, boxes, sc.max_penetration))


def test_the_planner_passes_no_flight_the_checker_refuses(plank, tmp_path):
    """Random flights past a moving plank and across a thin needle, each drone clear of everything
    at both ends: wherever the planner's flight test passes one, the checker (sampling as finely,
    at the same poses) finds nothing on the way; and it refuses the ones the checker names."""
    path = tmp_path / "needle.yaml"  # the lamp made a needle 6 mm thin lying along a cable from d0's hook: a cable
    # sweeping across it at steps of 2 cm (the planner's before) can pass it between two samples
    path.write_text(square_world("lamp", "[[1.3155, 1.4104], [1.1698, 1.7287], [1.1644, 1.7262], [1.31, 1.4079]]",
                                 LAMP_START_GOAL, "max_penetration: 0.002\n"))  # below half the needle's width
    lamp = load_scenario(str(path), "1")
    rng = np.random.default_rng(3)
    counts = {"passed": 0, "refused": 0}
    for sc, around in ((plank, lambda: np.array([2.0, 1.0, rng.uniform(-0.5, 0.5)])),
                       (lamp, lambda: np.array([2.0 + rng.uniform(-0.05, 0.05), 0.5, rng.uniform(-0.1, 0.1)]))):
        m = mc.Mechanics(sc)
        hooks = np.array([d.attachment for d in sc.drones])
        for _ in range(400):
            qa = around()
            qb = qa + rng.normal(0.0, [0.05, 0.02, 0.15])
            ends = []
            for q in (qa, qb):  # taut cables in random directions above the hooks
                world = q[:2] + hooks @ se2.rotation(q[2]).T
                ang = rng.uniform(0.35, 2.8, len(hooks))
                lengths = np.array([d.cable_length for d in sc.drones])
                ends.append(world + lengths[:, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1))
            if any(m.bodies.placement_problem(q, q[:2] + hooks @ se2.rotation(q[2]).T, p, [True] * len(hooks))
                   for q, p in zip((qa, qb), ends)):
                continue
            found = _checker_on_the_way(sc, ends[0], ends[1], qa, qb)
            if m.bodies.flight_problem(ends[0], ends[1], qa, qb) is None:
                counts["passed"] += 1
                assert found == [], (sc.name, qa, qb, ends, found)
            elif found:
                counts["refused"] += 1
    assert counts["passed"] > 50 and counts["refused"] > 20, counts


def test_segment_inside_is_more_than_touching():
    h = bodies.ShapeIndex([np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])]).planes[0]
    assert bodies.segment_inside(h, (-1.0, 0.5), (2.0, 0.5))
    assert not bodies.segment_inside(h, (-1.0, 1.0), (2.0, 1.0))  # along the top face
    assert not bodies.segment_inside(h, (-1.0, 0.0), (1.0, 2.0))  # through a corner only
    assert not bodies.segment_inside(h, (0.5, 1.0), (0.5, 2.0))  # from the face outwards
    assert bodies.segment_inside(h, (0.5, 1.0), (0.5, 0.5))  # from the face inwards


def test_the_shape_grid_answers_as_a_loop_over_every_shape(monkeypatch):
    """The grid of a world of many shapes (and its kept lists per range of cells, also once they are
    started again) finds exactly the shapes whose box meets a query box, and the same points inside,
    as a test of every shape does."""
    from uav_manip_planner.scenario import point_in_polygon
    rng = np.random.default_rng(3)
    polys = []
    for _ in range(60):  # quadrilaterals of 0.05-1.5 m scattered over 12 m x 4 m
        c, w, h = rng.uniform([-2.0, -1.0], [10.0, 3.0]), *rng.uniform(0.05, 1.5, 2)
        polys.append(np.array([c, c + (w, 0.0), c + (w, h), c + (0.0, h)]))
    index = bodies.ShapeIndex(polys)
    assert len(polys) > bodies._FEW  # the grid, not the plain loop
    monkeypatch.setattr(bodies, "RANGES_KEPT", 16)  # the kept lists are started again many times
    boxes = [np.sort(rng.uniform([-3.0, -2.0], [11.0, 4.0], (2, 2)), axis=0) for _ in range(150)]
    boxes += [b + (0.01, 0.0) for b in boxes]  # the same ranges of cells again
    for (x0, y0), (x1, y1) in boxes:
        expected = [i for i, p in enumerate(polys) if p[:, 0].min() <= x1 and p[:, 0].max() >= x0
                    and p[:, 1].min() <= y1 and p[:, 1].max() >= y0]
        assert index.near_indices(x0, y0, x1, y1) == expected
    for x, y in rng.uniform([-3.0, -2.0], [11.0, 4.0], (400, 2)):
        for tol in (0.0, 0.3):
            assert index.contains(x, y, tol) == any(point_in_polygon((x, y), p, tol) for p in polys)


def test_checker_finds_what_the_placement_avoids():
    """A valid two-drone plan edited: a drone moved onto the other, cables crossed, a cable through the
    table: the checker names each."""
    r = api.plan("square_on_surface", "3", seed=0, time_limit=30)
    assert r.success and check_plan(r.document) == []
    doc = r.document
    k = 1
    w = doc["waypoints"][k]
    bad = copy.deepcopy(doc)
    bad["waypoints"][k]["drone_positions"][1] = list(np.add(w["drone_positions"][0], [0.05, 0.0]))
    assert any("apart" in e for e in check_plan(bad))
    # the two drones swap sides between waypoints k and k + 1 (positions only: the crossing in flight)
    bad = copy.deepcopy(doc)
    nxt = bad["waypoints"][k + 1]
    nxt["drone_positions"] = nxt["drone_positions"][::-1]
    assert any("in flight" in e for e in check_plan(bad))
    # crossed cables: each drone placed on the other's side (cable lengths kept)
    bad = copy.deepcopy(doc)
    wb = bad["waypoints"][k]
    att = {c["drone"]: np.asarray(c["point"]) for c in wb["contacts"] if c["type"] == "attachment"}
    for j in (0, 1):
        other = 1 - j
        d = att[other] - att[j]
        wb["drone_positions"][j] = list(att[j] + doc["drones"][j]["cable_length"] *
                                        np.array([d[0], 0.3]) / np.hypot(d[0], 0.3))
    assert any("cross" in e for e in check_plan(bad))
    # a cable through the table: the drone under the table
    bad = copy.deepcopy(doc)
    w0 = bad["waypoints"][0]
    a0 = next(np.asarray(c["point"]) for c in w0["contacts"] if c["type"] == "attachment" and c["drone"] == 0)
    w0["drone_positions"][0] = list(a0 + np.array([0.0, -1.3]))
    errs = check_plan(bad)
    assert any("passes through ground" in e for e in errs) and any("overlaps ground" in e for e in errs)


def test_checker_finds_a_drone_flying_through_a_shape_or_the_object_between_waypoints(tmp_path):
    """Two waypoints whose drones are each clear, joined by a flight through something: the checker
    names the drone, the flight and what it passes through (the wall; the object, which is
    turning meanwhile), and how deep its centre goes."""
    path = tmp_path / "walled.yaml"
    path.write_text(WALLED)
    r = api.plan(str(path), "1", seed=0, start=[0.5, 2.5, 0.0], goal=[0.5, 2.2, 0.0], time_limit=30)
    assert r.success and check_plan(r.document) == [] and len(r.document["waypoints"]) >= 2
    doc = r.document
    bad = copy.deepcopy(doc)
    a, b = bad["waypoints"][0], bad["waypoints"][1]
    a["drone_positions"] = [[1.5, 3.0], a["drone_positions"][1]]
    b["drone_positions"] = [[2.8, 3.0], b["drone_positions"][1]]
    errs = [e for e in check_plan(bad) if "on the way" in e]
    assert errs == ["waypoint 0->1: d0 (radius 0.1) flies through wall on the way (its centre 0.150 m inside it)",
                    "waypoint 0->1: d0's cable sweeps through wall on the way (0.150 m deep)"]
    bad = copy.deepcopy(doc)
    a, b = bad["waypoints"][0], bad["waypoints"][1]
    qa, qb = np.asarray(a["object_pose"]), np.asarray(b["object_pose"])
    a["drone_positions"][0] = list(qa[:2] + [0.0, 0.75])  # above the square ...
    b["drone_positions"][0] = list(qb[:2] + [0.0, -0.75])  # ... to under it (its disc clear at both ends)
    errs = [e for e in check_plan(bad) if "on the way" in e]
    assert len(errs) == 1 and errs[0].startswith("waypoint 0->1: d0 (radius 0.1) flies through the object")


def test_multi_drone_plans_keep_their_bodies_apart(plank):
    """A plank carried by three drones whose two middle hooks are 0.2 m apart: every plan the planner
    returns passes the checker's body checks."""
    for seed in range(3):
        r = api.plan(plank, seed=seed, time_limit=30)
        assert r.success, r.reason
        assert check_plan(r.document) == []
        pos = np.array([w["drone_positions"] for w in r.document["waypoints"]])
        assert np.linalg.norm(pos[:, 0] - pos[:, 1], axis=1).min() >= 0.2 - 1e-9


def test_many_drones_are_checked_all_pairs_at_once_with_the_same_answers(monkeypatch):
    """Beyond a few drones the pair checks run on all pairs at once (numpy); they find the same first
    pair as the loops."""
    rng = np.random.default_rng(0)
    for _ in range(100):
        n = 12
        a, b, r = rng.uniform(0, 3, (n, 2)), rng.uniform(0, 3, (n, 2)), np.full(n, 0.1)
        fast = bodies.closest_pair(a, r), bodies.closest_in_flight(a, b, r)
        monkeypatch.setattr(bodies, "_FEW", 100)
        slow = bodies.closest_pair(a, r), bodies.closest_in_flight(a, b, r)
        monkeypatch.setattr(bodies, "_FEW", 8)
        for f, s in zip(fast, slow):
            assert (f is None) == (s is None) and (f is None or (f[:2] == s[:2] and f[2] == pytest.approx(s[2])))


LEANING = textwrap.dedent("""
    name: leaning
    environment:
      shapes:
        - {name: floor, friction: 0.6, vertices: [[-1.5, -0.5], [5.0, -0.5], [5.0, 0.0], [-1.5, 0.0]]}
        - {name: wall, friction: 0.4, vertices: [[3.0, 0.0], [3.4, 0.0], [3.4, 3.5], [3.0, 3.5]]}
    object:
      name: tall_box
      mass: 1.0
      friction: 1.0
      polygons: [[[-0.2, -0.5], [0.2, -0.5], [0.2, 0.5], [-0.2, 0.5]]]
    drones:
      - {name: d0, model: standard, attachment: [-0.2, 0.5]}
      - {name: d1, model: standard, attachment: [0.2, 0.5]}
    bounds: {x: [-1.0, 3.0], y: [0.0, 3.0]}
    variants:
      stand-up: {start: [2.6407, 0.5383, -0.35], goal: [1.5, 0.5, 0.0]}
    """)


def test_a_hook_on_the_corner_that_touches_a_wall_has_a_cable_clear_of_it(tmp_path):
    """A tall box leaning on a wall, d1's hook on the corner that touches it (inside the wall by a
    few hundredths of a millimetre, as a contact may be): a cable leaving the wall from there is
    clear of it, one going into the wall is not; the loose drone finds room in the fan of
    directions (up and the face's normal point into the wall); the start is held and the plan
    checks valid, and the checker applies the same rule."""
    path = tmp_path / "leaning.yaml"
    path.write_text(LEANING)
    sc = load_scenario(str(path), "stand-up")
    m = mc.Mechanics(sc)
    st = m.state(sc.start)
    attach = st.q[:2] + np.array([c.point for c in st.att]) @ se2.rotation(st.q[2]).T
    wall = m.bodies.env.planes[1]
    assert 0.0 < wall.depth(*attach[1]) < sc.max_penetration
    assert not m.bodies.cable_in_environment(attach[1], attach[1] + [-0.3, 0.8])  # away from the wall
    assert m.bodies.cable_in_environment(attach[1], attach[1] + [0.3, 0.8])  # into it
    modes = ("fixed", "fixed", "strained", "loose")
    ds = m.drones(st, modes, m.solve_forces(st, modes))
    assert ds.valid, ds.reason
    assert ds.positions[1][0] < 3.0 - m.bodies.radii[1]  # beside the wall, not in it
    r = api.plan(sc, "stand-up", seed=0, time_limit=30)
    assert r.success and check_plan(r.document) == []
    doc = copy.deepcopy(r.document)
    w = doc["waypoints"][0]
    a = next(np.asarray(c["point"]) for c in w["contacts"] if c["type"] == "attachment" and c["drone"] == 1)
    w["drone_positions"][1] = list(a + [0.25, 0.9])  # d1 put over the wall: its cable through it
    assert any("d1's cable passes through wall" in e for e in check_plan(doc))


def test_a_drone_that_is_not_clear_is_told_what_it_reaches_into():
    """A refused placement names what the drone's body reaches into: the shape by its name, or the
    object (a user's drone over a gap was told "inside the environment or the object" when it was
    the object)."""
    sc = load_scenario("square_on_surface", "1")
    mech = mc.Mechanics(sc)
    st = mech.state(sc.start)  # the square resting on the table at x = 0.5
    thrust = np.array([0.0, 10.0])
    for pos, what in (([0.5, -0.3], "environment shape 'ground'"), ([0.5, 0.8], "the object"),
                      ([0.5, 1.05], "the object")):  # the last within the radius of the top face
        why, over, _ = mech._limit_violation(0, sc.drones[0], np.array(pos), thrust, st.q)
        assert not over and why.startswith(f"drone_0: position {pos}: its body (radius 0.1 m) reaches into {what}"), why
    assert mech._limit_violation(0, sc.drones[0], np.array([0.5, 2.0]), thrust, st.q)[0] is None
