"""The default planner (report chapter 6): valid plans, bounded drone jumps, cheaper paths."""
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from uav_manip_planner import api, se2
from uav_manip_planner.check import check_plan
from uav_manip_planner.drone_paths import waypoint_friction_use
from uav_manip_planner.contacts import Contact
from uav_manip_planner.path_improvement import _coarse_to_fine
from uav_manip_planner.steering import _TOUCH, _carry_modes, _same_contact
from uav_manip_planner.mechanics import Mechanics, PoseState
from uav_manip_planner.planner import PLANNERS, Node

from conftest import planned

VARIANTS = [("square_with_single_drone", "2"), ("square_with_single_drone", "4"),
            ("slide_square_on_rugged_surface", "1-on-surface"), ("square_on_surface", "3")]


@pytest.mark.parametrize("scenario,variant", VARIANTS)
def test_default_plans_are_valid_and_smooth(scenario, variant):
    r = planned(scenario, variant, "default")
    assert r.success, r.reason
    doc = r.document
    assert doc["planner"] == "default" and check_plan(doc) == []
    pos = np.array([w["drone_positions"] for w in doc["waypoints"]])
    jumps = np.linalg.norm(np.diff(pos, axis=0), axis=2)
    assert jumps.max() <= PLANNERS["default"].max_drone_jump + 1e-9
    assert doc["stats"]["max_drone_jump"] == pytest.approx(jumps.max())


def test_single_drone_carried_level_then_tipped():
    """Variant 5: the report's planner never leaves the start; the default planner carries the
    square level to the table (the only angle one cable holds in the air; level to round-off: a
    landing pose of the tree can be 1e-8 rad off), then tips it."""
    r = planned("square_with_single_drone", "5", "default")
    assert r.success and check_plan(r.document) == []
    airborne = [w for w in r.document["waypoints"]
                if all(c["mode"] == "separate" for c in w["contacts"] if c["type"] == "environment")]
    assert airborne and all(abs(w["object_pose"][2]) < 1e-6 for w in airborne)
    last = r.document["waypoints"][-1]["object_pose"]  # tipped onto its right face (goal angle -pi/2)
    assert abs(last[2] - r.scenario.goal[2]) < r.scenario.goal_radius


def test_sliding_instead_of_lifting_on_the_rugged_surface():
    r = planned("slide_square_on_rugged_surface", "1-on-surface", "default")
    poses = np.array([w["object_pose"] for w in r.document["waypoints"]])
    assert np.allclose(poses[:, 2], 0.0, atol=1e-9) and np.allclose(poses[:, 1], 0.5, atol=0.011)
    # extension to the manifold: the slide goes straight, waypoints step apart, not zig-zag
    length = np.sum(np.linalg.norm(np.diff(poses[:, :2], axis=0), axis=1))
    assert length < 1.1 * np.linalg.norm(poses[-1, :2] - poses[0, :2])


def test_shortcut_never_makes_the_path_dearer():
    opts = api.planner_options("default")
    a = api.plan("square_on_surface", "1", options=opts, seed=2)
    b = api.plan("square_on_surface", "1", options=opts.with_overrides(shortcut=False), seed=2)
    assert a.success and b.success and check_plan(a.document) == []
    cost = lambda r: r.tree_result.nodes[r.tree_result.path[-1]].cost
    assert cost(a) <= cost(b) + 1e-9


def test_default_is_deterministic():
    a = api.plan("square_with_single_drone", "2", planner="default", seed=3)
    b = api.plan("square_with_single_drone", "2", planner="default", seed=3)
    assert a.document["waypoints"] == b.document["waypoints"]


def test_contact_identity_follows_the_feature():
    q0, q1 = np.array([1.0, 0.5, 0.0]), np.array([1.3, 0.5, 0.0])
    corner = Contact("environment", np.array([0.5, -0.5]), np.array([0.0, 1.0]), 0.5, 0.0, 0)
    # a corner sliding on a face: the same body point
    assert _same_contact(corner, q0, Contact("environment", corner.point.copy(), corner.normal, 0.5, 0.0, 0), q1)
    # an environment vertex under the sliding face: the same world point, another body point
    v0 = Contact("environment", np.array([0.0, -0.5]), np.array([0.0, 1.0]), 0.5, 0.0, 1)
    v1 = Contact("environment", np.array([-0.3, -0.5]), np.array([0.0, 1.0]), 0.5, 0.0, 1)
    assert _same_contact(v0, q0, v1, q1)
    assert not _same_contact(v0, q0, Contact("environment", v1.point, v1.normal, 0.5, 0.0, 0), q1)
    sc = api.load_scenario("square_on_surface", "1")
    m = Mechanics(sc)
    flat = m.state([1.0, 0.5, 0.0])
    c, s_ = np.cos(-0.1), np.sin(-0.1)
    centre = np.array([1.5, 0.0]) + np.array([[c, -s_], [s_, c]]) @ np.array([-0.5, 0.5])
    tipped = m.state([centre[0], centre[1], -0.1])  # pivoted about the right corner
    modes = {tuple(np.round(k.point, 3)): mm for k, mm in zip(flat.env, ("separate", "fixed"))}
    assert modes[(0.5, -0.5)] == "fixed"  # the right corner is the second contact
    assert _carry_modes(flat, ("separate", "fixed"), tipped) == ("fixed",)  # the lifted corner is gone
    assert _carry_modes(flat, ("fixed", "fixed"), tipped) is None  # a fixed contact may not be lost
    assert _carry_modes(flat, ("fixed", "fixed"), m.state([1.0, 1.5, 0.0])) is None  # contacts lost


def test_free_tipping_pivots_on_the_table():
    """square_on_surface 2 is free to lift, yet the greedy extension keeps a contact-keeping motion
    among the ones it follows: the square is turned while a corner stays fixed on the table."""
    opts = api.planner_options("default")
    assert opts.contact_motion
    r = api.plan("square_on_surface", "2", options=opts, seed=0)
    assert r.success and check_plan(r.document) == []
    pivots = [w for w in r.document["waypoints"] if abs(w["object_pose"][2]) > 0.1 and any(
        c["type"] == "environment" and c["mode"] == "fixed" for c in w["contacts"])]
    assert pivots
    for w in pivots:  # the fixed corner is on the table (y = 0), the square above it
        fixed = [c for c in w["contacts"] if c["type"] == "environment" and c["mode"] == "fixed"]
        assert all(abs(c["point"][1]) < 0.01 for c in fixed)


def test_a_contact_keeping_motion_is_moved_into_the_followed_ones():
    from uav_manip_planner.manifold_planner import ManifoldRRT
    air = [[0.1, None, False, [("separate", "separate")]], [0.2, None, False, [("separate", "separate")]]]
    pivot = [0.5, None, False, [("fixed", "separate")]]
    groups = air + [pivot]
    ManifoldRRT._keep_contact_motion(groups, 2)
    assert groups[1] is pivot and len(groups) == 3
    groups = [pivot] + air  # already among the first two: unchanged
    ManifoldRRT._keep_contact_motion(groups, 2)
    assert groups[0] is pivot


def test_goal_extension_stops_in_the_air_where_the_tree_already_is():
    """square_with_single_drone 4 is a level carry through the air. A goal-directed extension that
    comes within goal_cover_radius of an existing node in the air stops there (that node's own goal
    extensions have been tried); without the rule it goes on to the goal."""
    from uav_manip_planner.manifold_planner import ManifoldRRT
    from uav_manip_planner.planner import Node
    from uav_manip_planner.scenario import load_scenario
    sc = load_scenario("square_with_single_drone", "4")
    for radius in (PLANNERS["default"].goal_cover_radius, 0.0):
        opts = api.planner_options("default", goal_cover_radius=radius)
        rrt = ManifoldRRT(sc, opts, sc.start, sc.goal, sc.goal_radius, 0, Mechanics(sc))
        mid = 0.5 * (sc.start + sc.goal)
        rrt.add_node(Node(mid + np.array([0.0, 0.05, 0.0]), 0, rrt.nodes[0].modes, None, None, 1.0))
        added = rrt.extend(0, sc.goal)
        end = rrt.nodes[added[-1]].pose
        if radius > 0:
            assert se2.distance(end, mid + np.array([0.0, 0.05, 0.0])) < radius
            assert se2.distance(end, sc.goal) > 1.0
        else:
            assert se2.distance(end, sc.goal) < sc.goal_radius


@pytest.mark.parametrize("scenario", ["square_over_bump", "square_over_hill", "slide_square_on_rugged_surface"])
def test_rest_height_puts_the_object_down_on_the_environment(scenario):
    """ContactDetector.rest_height: at the returned height the object touches (depth 0, a
    contact); 1 cm higher every point within the contact margin is a gap of more than 1 mm
    (4.5 mm on the hill's 2:1 flank); 1 cm lower it overlaps by more than 4 mm; no height where
    nothing is below."""
    from uav_manip_planner.scenario import load_scenario
    sc = load_scenario(scenario, "1")
    det = Mechanics(sc).detector
    rng = np.random.default_rng(5)
    for _ in range(25):
        x, th = rng.uniform(-1.0, 7.0), rng.uniform(-np.pi, np.pi)
        y = det.rest_height(x, th)
        assert det.detect([x, y, th]).max_depth == pytest.approx(0.0, abs=1e-9)
        assert det.detect([x, y, th]).contacts
        assert all(c.depth < -1e-3 for c in det.detect([x, y + 0.01, th]).contacts)
        assert det.detect([x, y - 0.01, th]).max_depth > 0.004
    assert det.rest_height(100.0, 0.0) is None


def test_contact_samples_are_resting_poses():
    """With contact_samples = 1 every sample but the goal rests on the environment; with 0 the
    samples are the report's (uniform in the bounds)."""
    from uav_manip_planner.planner import make_planner
    from uav_manip_planner.scenario import load_scenario
    sc = load_scenario("square_with_single_drone", "5")
    for share in (1.0, 0.0):
        rrt = make_planner(sc, api.planner_options("default", contact_samples=share), sc.start, sc.goal, 0.2, 3)
        rrt.stats.sampled_nodes = 1
        samples = [q for q in (rrt.sample() for _ in range(60)) if not np.array_equal(q, rrt.goal)]
        depths = [rrt.mech.detector.detect(q).max_depth for q in samples]
        touching = [bool(rrt.mech.detector.detect(q).contacts) for q in samples]
        if share:
            assert np.allclose(depths, 0.0, atol=1e-9) and all(touching)
        else:
            assert sum(touching) < len(samples) / 2


def test_effort_pass_lowers_effort_and_keeps_the_path():
    """The effort pass (lighten) changes forces and attachment modes only: the same poses and
    environment modes, a valid plan, drone jumps within the bound, less effort; on the rugged
    surface the second cable goes slack where the first can drag the square alone. (Without
    stable_slides: such a drag on one cable is not stable, and the default planner keeps both
    cables taut there, test_stability.py; and without lighten_jump: the one taut cable left
    swings its drone further than that, test_the_effort_pass_keeps_drone_moves_that_fly.)"""
    docs = {flag: api.plan("slide_square_on_rugged_surface", "1-on-surface", seed=0,
                           options=api.planner_options("default", lighten=flag, stable_slides=False,
                                                       lighten_jump=0.0)).document
            for flag in (False, True)}
    plain, light = docs[False]["waypoints"], docs[True]["waypoints"]
    assert [w["object_pose"] for w in plain] == [w["object_pose"] for w in light]
    env = lambda w: [c["mode"] for c in w["contacts"] if c["type"] == "environment"]
    assert [env(w) for w in plain] == [env(w) for w in light]
    assert check_plan(docs[True]) == []
    assert docs[True]["stats"]["max_drone_jump"] <= PLANNERS["default"].max_drone_jump + 1e-9
    assert docs[True]["stats"]["effort"] < 0.95 * docs[False]["stats"]["effort"]
    slack = [(w, c["drone"]) for w in light for c in w["contacts"] if c["type"] == "attachment" and c["mode"] == "loose"]
    weight = [d["mass"] * docs[True]["gravity"] for d in docs[True]["drones"]]
    assert slack and all(np.allclose(w["thrusts"][j], [0.0, weight[j]], atol=1e-6) for w, j in slack)


def test_the_effort_pass_keeps_drone_moves_that_fly():
    """Tipping the square over its corner (square_on_surface 2): at the top of the tip the forces of
    least thrust swing a cable from pulling forward to holding back, and an effort pass free to
    move a drone up to max_drone_jump puts it on the other side of its hook from one waypoint to
    the next; flown, the square falls on ahead of it. With lighten_jump the passes after the
    search move no drone more than that where the search's own path did not, and the tip flies."""
    from uav_manip_planner import flight

    def moves(doc):  # per waypoint after the first: the largest drone move into it
        pos = np.array([w["drone_positions"] for w in doc["waypoints"]])
        return np.linalg.norm(np.diff(pos, axis=0), axis=2).max(axis=1)
    plan = lambda **kw: api.plan("square_on_surface", "2", seed=0, smooth_drones=False,
                                 options=api.planner_options("default", **kw)).document
    searched, free, kept = plan(lighten=False), plan(lighten_jump=0.0), plan()
    assert PLANNERS["default"].lighten_jump == 0.4
    for doc in (free, kept):
        assert [w["object_pose"] for w in doc["waypoints"]] == [w["object_pose"] for w in searched["waypoints"]]
        assert check_plan(doc) == []
    assert (moves(free) > np.maximum(0.4, moves(searched)) + 1e-9).any()  # the unbounded pass jumps
    assert (moves(kept) <= np.maximum(0.4, moves(searched)) + 1e-9).all()
    assert not flight.fly(free).success and flight.fly(kept).success


def test_samples_in_the_air_are_at_angles_the_drones_can_hold_there():
    """hang_samples: a box hung from two hooks side by side near one corner is held in the air only
    about -45 degrees turned (its centre of mass under the hooks): the samples that stay in the air
    are turned so (within half the angles' spacing), and the search, which spent its nodes sliding
    the box along the ground, finds the carry over the block within 1500 nodes. A square held by
    its two top corners keeps a range of angles, and one cable at the top middle only level."""
    from uav_manip_planner import manifold_planner
    from uav_manip_planner.planner import make_planner
    path = str(Path(__file__).parent / "data" / "box_hung_from_one_corner.yaml")
    sc = api.load_scenario(path, "over-the-block")
    rrt = make_planner(sc, PLANNERS["default"], sc.start, sc.goal, sc.goal_radius, 0)
    held = rrt._held_angles()
    assert held and all(abs(a + math.pi / 4) < 0.2 for a in held), held
    half = math.pi / manifold_planner.HANG_ANGLES
    rrt.stats.sampled_nodes = 1  # past the first sample, the goal
    air = [q for q in (rrt.sample() for _ in range(300)) if not np.array_equal(q, sc.goal) and
           rrt.mech.detector.rest_height(q[0], q[2]) != q[1]]
    assert len(air) > 50 and all(min(abs(se2.wrap(q[2] - a)) for a in held) <= half + 1e-12 for q in air)
    for seed in (0, 1):
        r = api.plan(sc, seed=seed, options=api.planner_options("default", max_nodes=1500))
        assert r.success and check_plan(r.document) == [], (seed, r.reason)
        assert min(w["object_pose"][1] for w in r.document["waypoints"]) >= 0.3 - 0.01  # resting or above
        assert max(w["object_pose"][1] for w in r.document["waypoints"]) > 0.5 + 0.3  # lifted over the block
    square = make_planner(api.load_scenario("square_on_surface", "1"), PLANNERS["default"], sc.start, sc.goal, 0.2, 0)
    assert 0 < len(square._held_angles()) < manifold_planner.HANG_ANGLES
    single = make_planner(api.load_scenario("square_with_single_drone", "5"), PLANNERS["default"], [1.0, 2.0, 0.0],
                          [4.0, 2.0, 0.0], 0.2, 0)
    assert single._held_angles() == [0.0]


def test_goal_connection_weighs_the_angle_by_goal_w_r():
    """The goal connection picks the node closest to the goal by (3.9) with the angle weighted by
    goal_w_r: 0.3 m off is closer than 0.2 rad off at 2, farther at 1."""
    from uav_manip_planner.planner import make_planner
    from uav_manip_planner.scenario import load_scenario
    sc = load_scenario("square_over_bump", "1")
    off_x, off_angle = sc.goal + [0.3, 0.0, 0.0], sc.goal + [0.0, 0.0, 0.2]
    for w, closer in ((2.0, off_x), (1.0, off_angle)):
        rrt = make_planner(sc, api.planner_options("default", goal_w_r=w), sc.start, sc.goal, 0.2, 0)
        assert min((off_x, off_angle), key=rrt.goal_distance) is closer


def _slide_from_the_start():
    """A default planner on square_on_surface 1 and the arguments of a slide from its root
    towards the goal: (planner, state, environment modes, twist)."""
    from uav_manip_planner.planner import make_planner
    sc = api.load_scenario("square_on_surface", "1")
    rrt = make_planner(sc, PLANNERS["default"], sc.start, sc.goal, sc.goal_radius, 0, Mechanics(sc))
    st = rrt.mech.state(rrt.nodes[0].pose)
    env = ("right-slide", "right-slide")
    return rrt, st, env, rrt.mech.solve_velocity(st, env, rrt.steer(st.q, rrt.goal))


def test_a_motion_is_tested_at_the_poses_the_checker_tests():
    """An overlap deeper than max_penetration that only the checker's poses of an edge would see
    (check.SUBSTEPS equal parts of it), between the planner's probes every collision_substep, makes
    the motion not clear: the planner tests those poses too (steering.SWEEP_STEPS). A detector that
    reports 2 cm of overlap only where the square's centre is between 0.61 and 0.615 (the checker's
    pose 5/8 of the slide's step from 0.5 to 0.65, 0.6125; its probes at 0.6 and 0.65) stands in
    for a shape the object's corner cuts between the probes (wall_crossing over seed 16: the box's
    corner 1.1 cm into the wall's top corner between two waypoints)."""
    from uav_manip_planner import check, steering
    from uav_manip_planner.contacts import ContactSet
    assert steering.SWEEP_STEPS == check.SUBSTEPS
    rrt, st, env, v_o = _slide_from_the_start()
    dt = rrt.opt.step / rrt.twist_norm(v_o)  # one step: 0.15 along x, probed every 0.05
    det = rrt.mech.detector
    real, real_depths = det.detect, det.shape_depths
    cut = lambda q: 0.61 < q[0] < 0.615  # noqa: E731

    def detect(q):
        cs = real(q)
        return ContactSet(cs.contacts, 0.02) if cut(q) else cs

    def shape_depths(q):
        return {**real_depths(q), 0: 0.02} if cut(q) else real_depths(q)
    assert rrt._scan(st, v_o, dt) == (None, True)
    det.detect, det.shape_depths = detect, shape_depths
    assert rrt._scan(st, v_o, dt) == (None, False)
    det.detect, det.shape_depths = real, real_depths
    for q in ([0.5, 0.5, 0.0], [0.6, 0.49, 0.1], [0.6, 0.2, 0.0]):
        assert max([0.0] + list(det.shape_depths(q).values())) == real(q).max_depth


def test_extension_stops_before_its_cost_bound():
    """A shortcut attempt (extend_along with max_cost) adds no node whose cost reaches the bound,
    and up to the bound the same nodes as the unbounded extension."""
    rrt, st, env, v_o = _slide_from_the_start()
    free = rrt.extend_along(0, st, env, v_o, rrt.goal, "full")
    assert len(free) >= 4
    poses = [rrt.nodes[i].pose.copy() for i in free]
    bound = rrt.nodes[free[3]].cost
    rrt._truncate(1)
    bounded = rrt.extend_along(0, st, env, v_o, rrt.goal, "full", max_cost=bound)
    assert len(bounded) == 3 and all(rrt.nodes[i].cost < bound for i in bounded)
    assert all(np.array_equal(rrt.nodes[i].pose, p) for i, p in zip(bounded, poses))


def test_a_shortcut_onto_the_goal_needs_its_static_hold():
    """A shortcut that lands on the path's last waypoint (no outgoing edge) is kept only when the
    goal's static hold follows from the new drones: the plan's last waypoint is that hold."""
    rrt, st, env, v_o = _slide_from_the_start()
    slide = rrt.extend_along(0, st, env, v_o, rrt.goal, "full")
    b, size = slide[2], len(rrt.nodes)
    landed = rrt.connect(0, rrt.nodes[b].pose, None)
    assert landed and np.array_equal(rrt.nodes[landed[-1]].pose, rrt.nodes[b].pose)
    rrt._truncate(size)
    rrt.mech.static_hold = lambda *args, **kwargs: None  # a goal nothing can hold
    assert rrt.connect(0, rrt.nodes[b].pose, None) is None and len(rrt.nodes) == size


def test_the_last_hold_keeps_a_pulling_drone_where_its_motion_left_it():
    """ell_bracket slide: the last edge drags the bracket 0.2 m on taut cables; the goal's hold may
    loosen them, but its drones are where that motion leaves them (a cable length from their hooks
    at the goal), not at the edge's start, where they were slack 0.2 m from the load and the flown
    bracket stopped 0.11 short of the plan (over the 0.1 tracking limit). Flown, it passes."""
    from uav_manip_planner import flight
    r = api.plan("ell_bracket", "slide", planner="default", seed=0)
    assert r.success and check_plan(r.document) == []
    wps, drones = r.document["waypoints"], r.document["drones"]
    before, last = wps[-2], wps[-1]
    assert se2.distance(before["object_pose"], last["object_pose"], 1.0) > 0.05  # the last edge moves the load
    q = np.asarray(last["object_pose"])
    rot = np.array([[math.cos(q[2]), -math.sin(q[2])], [math.sin(q[2]), math.cos(q[2])]])
    pulled = [c["drone"] for c in before["contacts"] if c["type"] == "attachment" and c["mode"] == "strained"]
    assert pulled
    for j in pulled:
        hook = q[:2] + rot @ np.asarray(drones[j]["attachment"])
        assert abs(np.linalg.norm(np.asarray(last["drone_positions"][j]) - hook) - drones[j]["cable_length"]) < 1e-5
    report = flight.fly(r.document)
    assert report.success, report.reason


@pytest.mark.parametrize("seed", [0, 1])
def test_a_slide_ends_where_its_support_ends(seed):
    """slot_lowering lower-in: the box is slid along the left block towards the slot and lowered in. Its
    slide ends where its last corner leaves the block (a contact event inside a step): no edge drags a
    corner on past the block's end, which the checker refuses (check._check_support); a step that ran
    on over the gap had the box's contact forces come from nothing and, flown, the box dropped there."""
    r = api.plan("slot_lowering", "lower-in", planner="default", seed=seed)
    assert r.success and check_plan(r.document) == []


def test_no_step_grazes_a_shape_it_has_no_contact_on():
    """A cap put over a post (test/data/cap_onto_post.yaml): a step between two of the planner's probes
    let a leg cut 6.7 mm into the post's corner, within max_penetration (the tolerance of a planned
    contact, not a clearance), with no contact there; flown, the cap caught on the post. Now no edge
    overlaps a shape neither of its waypoints touches by more than the checker's GRAZE_TOL (which
    check_plan tests), and the flight ends at the goal."""
    from uav_manip_planner import flight
    from uav_manip_planner.steering import _GRAZE
    from uav_manip_planner.check import GRAZE_TOL
    assert _GRAZE < GRAZE_TOL
    world = str(Path(__file__).parent / "data" / "cap_onto_post.yaml")
    for seed in (0, 1):
        r = api.plan(world, "put-on", planner="default", seed=seed)
        assert r.success and check_plan(r.document) == [], seed
    report = flight.fly(r.document)
    assert report.goal_reached, report.reason


def test_carried_drones_follow_their_hooks_on_taut_cables_only():
    """Mechanics.carried: a strained cable's drone moves with its hook (turned and moved), its cable's
    direction kept and 1 um inside its length; a loose one stays; no edge, no change."""
    sc = api.load_scenario("square_on_surface", "1")
    mech = Mechanics(sc)
    q0, q1 = np.array([1.0, 0.3, 0.0]), np.array([1.4, 0.5, 0.3])
    s0, s1 = mech.state(q0), mech.state(q1)
    att = np.array([d.attachment for d in sc.drones])
    rot = lambda a: np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    hooks0, hooks1 = q0[:2] + att @ rot(q0[2]).T, q1[:2] + att @ rot(q1[2]).T
    lengths = np.array([d.cable_length for d in sc.drones])
    up = np.array([[-0.6, 0.8], [0.0, 1.0]])
    previous = hooks0 + lengths[:, None] * up
    modes = ("fixed",) * len(s0.env) + ("strained", "loose")
    out = mech.carried(s1, modes, previous, q0)
    np.testing.assert_allclose(out[0], hooks1[0] + (lengths[0] - 1e-6) * up[0], atol=1e-12)
    np.testing.assert_allclose(out[1], previous[1], atol=0)
    assert mech.carried(s1, None, previous, q0) is previous and mech.carried(s1, modes, previous, None) is previous


def test_the_goal_hold_is_within_the_drone_jump():
    """The last waypoint (the goal's static hold) is within max_drone_jump of the waypoint before:
    on square_over_bump 1, seed 6, an unbounded hold moved a strained drone 1.12 m."""
    r = api.plan("square_over_bump", "1", planner="default", seed=6)
    assert r.success and check_plan(r.document) == []
    pos = np.array([w["drone_positions"] for w in r.document["waypoints"]])
    assert np.linalg.norm(pos[-1] - pos[-2], axis=1).max() <= PLANNERS["default"].max_drone_jump + 1e-9
    assert r.document["stats"]["max_drone_jump"] <= PLANNERS["default"].max_drone_jump + 1e-9


def test_tipping_sticks_where_it_can():
    """square_with_single_drone 2: the square is tipped on a table corner that holds (fixed), not one
    that slides, when that motion is nearly as good; friction that holds is within its cone and
    the drone pulls less than with the sliding pivot."""
    sticking = api.plan("square_with_single_drone", "2", planner="default", seed=0)
    sliding = api.plan("square_with_single_drone", "2",  # a sliding pivot on one cable is not stable
                       options=api.planner_options("default", stick_preference=0.0, stable_slides=False), seed=0)
    assert sticking.success and sliding.success and check_plan(sticking.document) == []
    env = lambda w: [c["mode"] for c in w["contacts"] if c["type"] == "environment"]
    first = env(sticking.document["waypoints"][0])
    assert "fixed" in first and not any("slide" in m for m in first)
    assert any("slide" in m for m in env(sliding.document["waypoints"][0]))
    for w in sticking.document["waypoints"]:
        for c in w["contacts"]:
            if c["type"] == "environment" and c["mode"] == "fixed":  # inside the friction cone
                f, n = np.asarray(c["force"]), np.asarray(c["normal"])
                fn = f @ n
                assert fn > 0 and np.linalg.norm(f - fn * n) <= c["mu"] * fn + 1e-9
    assert sticking.document["stats"]["effort"] < 0.9 * sliding.document["stats"]["effort"]


def test_a_creeping_slide_is_one_motion_with_the_pivot():
    """Twists within stick_merge, one sticking (fixed contact) and one sliding, are one motion led
    by the sticking mode, each mode with its own twist; other pairs stay apart."""
    from uav_manip_planner.planner import make_planner
    sc = api.load_scenario("square_with_single_drone", "2")
    rrt = make_planner(sc, PLANNERS["default"], sc.start, sc.goal, sc.goal_radius, 0, Mechanics(sc))
    slide, stick = ("separate", "right-slide"), ("separate", "fixed")
    v_slide = np.array([0.1, 0.05, -0.3])
    v_stick = v_slide + np.array([1e-3, 0.0, 0.0])  # the creeping contact's speed
    groups = [[0.30, v_slide, "full", [slide], {slide: v_slide}]]
    g, lead = rrt._creeping(groups, v_stick, stick, 0.31)
    assert g is groups[0] and lead and np.array_equal(g[1], v_stick) and g[0] == 0.31
    g[3].insert(0, stick)
    g[4][stick] = v_stick
    g2, lead2 = rrt._creeping(groups, v_slide + 5e-4, ("right-slide", "separate"), 0.3)
    assert g2 is groups[0] and not lead2  # a slide joins the sticking motion, behind it
    assert rrt._creeping(groups, v_slide + 0.1, stick, 0.3)[0] is None  # another motion
    lone = [[0.30, v_slide, "full", [slide], {slide: v_slide}]]
    assert rrt._creeping(lone, v_stick, ("left-slide", "separate"), 0.3)[0] is None  # two slides
    # planned, the sticking mode's waypoints carry its own motion: every plan passes the contract
    r = api.plan("square_over_bump", "1", planner="default", seed=1)
    assert r.success and check_plan(r.document) == []


@pytest.mark.parametrize("k", [1, 2, 3, 8, 13, 60])
def test_coarse_to_fine_probes_every_interior_point_once(k):
    order = _coarse_to_fine(k)
    assert sorted(order) == list(range(1, k))
    if k > 3:  # the last first, then the middle
        assert order[0] == k - 1 and order[1] == (k + 1) // 2


def test_a_shortcut_through_the_hill_is_refused_before_it_is_flown():
    """The shortcut pass's geometric check: from the start of square_over_hill 1 the straight
    motion along the ground to the far side passes through the hill (refused by the first
    probes, before any QP: connect adds no node, and the extension along it cannot land there
    either), the one up into the air is free."""
    from uav_manip_planner.planner import make_planner
    sc = api.load_scenario("square_over_hill", "1")
    rrt = make_planner(sc, PLANNERS["default"], sc.start, sc.goal, sc.goal_radius, 0, Mechanics(sc))
    st = rrt.mech.state(rrt.nodes[0].pose)
    far = np.array([5.0, 0.5, 0.0])
    up = np.array([0.5, 2.5, 0.0])
    assert not rrt._straight_free(st, rrt.steer(st.q, far))
    assert rrt._straight_free(st, rrt.steer(st.q, up))
    rrt.add_node(Node(far, 0, None, None, None, 1.0))
    solves = rrt.mech.solver.stats.solves
    assert rrt.connect(0, far, None) is None and len(rrt.nodes) == 2
    assert rrt.mech.solver.stats.solves == solves  # refused by its first probes, before any QP
    env = ("right-slide", "right-slide")
    slide = rrt.extend_along(0, st, env, rrt.mech.solve_velocity(st, env, rrt.steer(st.q, far)), far, "full")
    assert slide and se2.distance(rrt.nodes[slide[-1]].pose, far) > 0.5
    assert rrt.nodes[slide[-1]].pose[0] < 2.6  # stopped at the hill's foot


def test_waypoints_are_a_translation_step_apart_where_the_object_does_not_turn():
    """square_with_single_drone 3 tips the square (turning waypoints at most ``step`` apart) and drags it
    (translations at most ``translation_step`` apart, longer than ``step``); the plan is valid."""
    opt = PLANNERS["default"]
    assert opt.translation_step > opt.step
    r = api.plan("square_with_single_drone", "3", planner="default", seed=0)
    assert r.success and check_plan(r.document) == []
    poses = [np.array(w["object_pose"]) for w in r.document["waypoints"]]
    turns, moves = [], []
    for a, b in zip(poses, poses[1:]):
        (turns if abs(b[2] - a[2]) > 1e-9 else moves).append(se2.distance(a, b, opt.w_r))
    assert turns and max(turns) <= opt.step + 1e-9
    assert moves and max(moves) <= opt.translation_step + 1e-9 and max(moves) > opt.step + 1e-6


def test_a_node_near_a_cheaper_one_is_not_added():
    """merge_radius: a new node within it of a node that costs no more is refused (the tree is
    there already, as cheaply); it is added when it is cheaper, farther away, near a dead end,
    or when its drones are more than a drone jump from the near node's (another placement)."""
    rrt, st, env, v_o = _slide_from_the_start()
    radius = rrt.opt.merge_radius
    assert radius > 0
    slide = rrt.extend_along(0, st, env, v_o, rrt.goal, "full")
    n = rrt.nodes[slide[0]]

    def add(offset, cost, drones=None):
        return rrt.add_node(Node(n.pose + offset, 0, n.modes, drones or n.drones, n.forces, n.cost + cost))

    size = len(rrt.nodes)
    assert add([0.5 * radius, 0, 0], 0.01) is None and len(rrt.nodes) == size
    rrt._fails[slide[0]] = rrt.opt.dead_after
    assert add([0.5 * radius, 0, 0], 0.01) == size  # near a dead end
    rrt._fails[slide[0]] = 0
    moved = replace(n.drones, positions=n.drones.positions + [0.0, 1.5 * rrt.opt.max_drone_jump])
    assert add([-0.5 * radius, 0, 0], 0.02, moved) == size + 1
    assert add([0, 0.5 * radius, 0], -0.01) == size + 2  # cheaper than every node near it
    assert add([0, 2.0 * radius, 0], 0.01) == size + 3  # farther than the radius


BACK_AND_FORTH_SEED = 2
"""square_over_bump 1: of seeds 0-11, the one whose path without merge_radius and the event goals pivots
the square up and back down on the bump (it moves with the search's rules: 0, 3 and 6 before the
contacts lost inside a step ended it)."""


@pytest.mark.parametrize("seed", [0, 1, BACK_AND_FORTH_SEED])
def test_the_bump_is_crossed_without_pivoting_back_and_forth(seed):
    """square_over_bump 1: no waypoint comes back within 0.01 of an earlier one but its neighbour; without
    merge_radius (and the later goal tries, which also remove such paths) BACK_AND_FORTH_SEED's path
    pivots the square up and back down on the bump (a pose visited twice, 1e-3 apart)."""
    r = api.plan("square_over_bump", "1", planner="default", seed=seed)
    assert r.success and check_plan(r.document) == []
    poses = [np.array(w["object_pose"]) for w in r.document["waypoints"]]
    back = [(i, j) for i in range(len(poses)) for j in range(i + 2, len(poses))
            if se2.distance(poses[i], poses[j]) < 0.01]
    assert back == []
    if seed != BACK_AND_FORTH_SEED:
        return
    r0 = api.plan("square_over_bump", "1", options=api.planner_options("default", merge_radius=0.0, event_goals=0),
                  seed=seed)
    poses0 = [np.array(w["object_pose"]) for w in r0.document["waypoints"]]
    assert any(se2.distance(poses0[i], poses0[j]) < 0.01 for i in range(len(poses0))
               for j in range(i + 2, len(poses0)))


def test_goal_tries_from_contact_events_make_the_bump_plan_cheaper():
    """square_over_bump 1, seed 6 (of seeds 0-11 the one where it shows most: 0.69 times the effort;
    seed 11 0.96, the others the same plan): the search's first way to the goal is a dear one;
    goal extensions from the contact events near the goal (landings the greedy goal connection
    gave up at, and the landings those extensions end on) reach it from the cheap branch. The plan
    is valid, ends in the goal region and is cheaper than without the event goals."""
    opt = PLANNERS["default"]
    assert opt.event_goals > 0
    r = api.plan("square_over_bump", "1", planner="default", seed=6)
    r0 = api.plan("square_over_bump", "1", options=api.planner_options("default", event_goals=0), seed=6)
    assert r.success and r0.success and check_plan(r.document) == []
    last = np.array(r.document["waypoints"][-1]["object_pose"])
    req = r.document["request"]
    assert se2.distance(last, np.array(req["goal"]), req["w_r"]) < req["goal_radius"]
    assert r.document["stats"]["effort"] < 0.95 * r0.document["stats"]["effort"]


def test_goal_tries_skip_nodes_already_extended_towards_the_goal():
    """square_with_single_drone 2: every contact event near the goal was extended towards it by the
    search already; the goal tries do not fly those extensions again (the same plan and the same
    QP solves as without them)."""
    r = api.plan("square_with_single_drone", "2", planner="default", seed=0)
    r0 = api.plan("square_with_single_drone", "2", options=api.planner_options("default", event_goals=0), seed=0)
    assert r.document["waypoints"] == r0.document["waypoints"]
    assert r.document["stats"]["qp_solves"] == r0.document["stats"]["qp_solves"]


def test_a_shortcut_flies_past_max_extension_to_its_target():
    """connect (the shortcut pass) lands on a waypoint farther than max_extension away, with
    waypoints at most translation_step apart and the square level (one cable holds it in the air
    only at theta = 0); an extension of the search towards the same pose stops after about
    max_extension of travel."""
    from uav_manip_planner.planner import make_planner
    sc = api.load_scenario("square_with_single_drone", "5")
    opt = PLANNERS["default"]
    rrt = make_planner(sc, opt, sc.start, sc.goal, sc.goal_radius, 0, Mechanics(sc))
    far = sc.start + np.array([2.5, -0.3, 0.0])
    assert se2.distance(sc.start, far, opt.w_r) > 2 * opt.max_extension
    rrt.add_node(Node(far, 0, None, None, None, 100.0))
    landed = rrt.connect(0, far, None)
    assert landed and np.array_equal(rrt.nodes[landed[-1]].pose, far)
    poses = [rrt.nodes[0].pose] + [rrt.nodes[i].pose for i in landed]
    steps = [se2.distance(a, b, opt.w_r) for a, b in zip(poses, poses[1:])]
    assert max(steps) <= opt.translation_step + 1e-9 and all(abs(p[2]) < 1e-9 for p in poses)
    for i in landed:
        assert rrt.mech.static_hold(rrt.mech.state(rrt.nodes[i].pose)) is not None
    rrt._truncate(2)
    st = rrt.mech.state(sc.start)
    search = rrt.extend_along(0, st, (), rrt.steer(st.q, far), far, "full")
    travelled = se2.distance(sc.start, rrt.nodes[search[-1]].pose, opt.w_r)
    assert opt.max_extension <= travelled < opt.max_extension + opt.translation_step + 1e-9


def _off_level(x: float, turn: float) -> np.ndarray:
    """The unit square resting on the table at x, turned by ``turn`` about its bottom right corner,
    which is where a landing stops: just under _TOUCH above the table."""
    gap = 0.999 * _TOUCH
    corner = np.array([x + 0.5, gap])
    return np.array([*(corner + se2.rotation(turn) @ (np.array([x, 0.5 + gap]) - corner)), turn])


def test_a_shortcut_lands_level_then_turns_onto_a_pose_a_little_off_level():
    """One cable holds the square in the air only level, so no direct shortcut reaches a resting
    pose 0.004 rad off level (a corner within the contact margin). _connect_level lands level,
    turned about the pose's deepest contact, then turns about that corner onto the pose; beyond
    ``level_landing`` it does not try."""
    from uav_manip_planner.planner import make_planner
    sc = api.load_scenario("square_with_single_drone", "5")
    opt = PLANNERS["default"]
    rrt = make_planner(sc, opt, sc.start, sc.goal, sc.goal_radius, 0, Mechanics(sc))
    rest = _off_level(3.0, -0.004)
    assert len(rrt.mech.state(rest).env) == 2  # both bottom corners: one touches, one 4 mm up
    rrt.add_node(Node(rest, 0, None, None, None, 100.0))
    assert rrt.connect(0, rest, None) is None and len(rrt.nodes) == 2
    landed = rrt._connect_level(0, 1, None, float("inf"))
    assert landed and se2.distance(rrt.nodes[landed[-1]].pose, rest) < 1e-9
    poses = [rrt.nodes[i].pose for i in landed]
    turning = [k for k, p in enumerate(poses) if abs(p[2]) > 1e-9]
    assert turning == [len(poses) - 1]  # level all the way down, one turn at the end
    touch = poses[-2]
    assert abs(touch[2]) < 1e-9 and len(rrt.mech.state(touch).env) == 2  # landed level on both corners
    corner = lambda q: q[:2] + se2.rotation(q[2]) @ np.array([0.5, -0.5])
    assert np.linalg.norm(corner(touch) - corner(rest)) < 1e-9  # the turn keeps its corner
    for i in landed:
        n = rrt.nodes[i]
        assert n.drones.valid and rrt.mech.static_hold(rrt.mech.state(n.pose)) is not None
    rrt._truncate(1)
    rrt.add_node(Node(_off_level(3.0, -2 * opt.level_landing), 0, None, None, None, 100.0))
    assert rrt._connect_level(0, 1, None, float("inf")) is None and len(rrt.nodes) == 2


def test_shortcut_targets_are_the_end_the_contact_events_then_halvings():
    """From a waypoint, the shortcut pass tries the last waypoint, then the waypoints where the
    contact count changes (the latest first: touch-downs, lift-offs), then halves the gap."""
    from uav_manip_planner.planner import make_planner
    sc = api.load_scenario("square_with_single_drone", "5")
    rrt = make_planner(sc, PLANNERS["default"], sc.start, sc.goal, sc.goal_radius, 0, Mechanics(sc))
    poses = [np.array([1.0 + 0.2 * k, 2.5 - 0.15 * k, 0.0]) for k in range(1, 12)]  # in the air
    poses += [_off_level(3.5 + 0.3 * k, 0.0) for k in range(7)]  # on the table from index 12
    for p in poses:
        rrt.add_node(Node(p, len(rrt.nodes) - 1, None, None, None, 1.0), allow_duplicate=True)
    path = list(range(len(rrt.nodes)))
    touch = 12
    assert not rrt.mech.state(rrt.nodes[touch - 1].pose).env and rrt.mech.state(rrt.nodes[touch].pose).env
    halving = [18, 9, 5, 3, 2]
    assert rrt._shortcut_targets(len(path), 0, rrt._path_profile(path)[1]) == [18, touch] + halving[1:]
    plain = make_planner(sc, PLANNERS["default"].with_overrides(shortcut_events=False), sc.start, sc.goal,
                         sc.goal_radius, 0, Mechanics(sc))
    plain.nodes = rrt.nodes
    assert plain._shortcut_targets(len(path), 0, plain._path_profile(path)[1]) == halving


def test_a_shortcut_onto_a_pose_just_past_one_step_takes_two_equal_steps():
    """A turn onto a pose a little more than one ``step`` away: in steps of ``step`` the last one is
    a sliver, whose separating corner moves less than the velocity problem's margin, and the
    attempt fails; with ``even_steps`` it lands in two equal steps, the corner it turns on held."""
    from uav_manip_planner.planner import make_planner
    sc = api.load_scenario("square_with_single_drone", "2")
    rest = _off_level(1.0, 0.0)
    target = _off_level(1.0, -0.0884)  # one step turns the square 0.0879 rad about its corner
    opt = PLANNERS["default"]
    assert opt.step < se2.distance(rest, target, opt.w_r) < 1.01 * opt.step
    found = {}
    for even in (True, False):
        rrt = make_planner(sc, opt.with_overrides(even_steps=even), rest, sc.goal, sc.goal_radius, 0, Mechanics(sc))
        found[even] = rrt.connect(0, target, None)
        if even:
            poses = [rest] + [rrt.nodes[i].pose for i in found[even]]
    assert found[False] is None and found[True] and len(found[True]) == 2
    assert se2.distance(poses[-1], target, opt.w_r) < 1e-9
    steps = [se2.distance(a, b, opt.w_r) for a, b in zip(poses, poses[1:])]
    assert steps[0] == pytest.approx(steps[1], rel=1e-6) and max(steps) <= opt.step
    corner = lambda q: q[:2] + se2.rotation(q[2]) @ np.array([0.5, -0.5])
    assert all(np.linalg.norm(corner(p) - corner(rest)) < 1e-9 for p in poses)


def test_the_path_lands_on_the_goal_where_its_last_motion_reaches_it():
    """The search stops at the first waypoint within the goal radius; the path then goes on to the goal
    pose itself where a direct extension lands there (square_on_surface 1: a straight slide that
    stops 0.1 short), every waypoint still valid and the goal held."""
    sc = api.load_scenario("square_on_surface", "1")
    short = api.plan(sc, options=PLANNERS["default"].with_overrides(goal_landing=False), seed=0).document
    landed = api.plan(sc, seed=0).document
    end = lambda doc: np.asarray(doc["waypoints"][-1]["object_pose"])  # noqa: E731
    assert se2.distance(end(short), sc.goal) == pytest.approx(0.1, abs=1e-6)
    assert se2.distance(end(landed), sc.goal) < 1e-9
    assert check_plan(landed) == [] and landed["waypoints"][-1]["contacts"][0]["mode"] == "fixed"


def test_sticking_contacts_keep_a_friction_reserve_where_the_forces_allow():
    """The friction reserve (path_improvement._friction_reserve, kept by the smoothing): a pivot of
    square_with_single_drone 5 whose least-norm forces ride the edge of the corner's cone takes
    forces of the same poses and modes that leave a fifth of its friction unused, where there are
    any; where the geometry allows none (the tip's first waypoints, near flat), the use is no more
    than before. The plan stays valid."""
    sc = api.load_scenario("square_with_single_drone", "5")
    plain = api.plan(sc, seed=0, options=PLANNERS["default"].with_overrides(friction_reserve=0.0)).document
    kept = api.plan(sc, seed=0).document
    assert PLANNERS["default"].friction_reserve == 0.2
    assert [w["object_pose"] for w in plain["waypoints"]] == [w["object_pose"] for w in kept["waypoints"]]
    assert [[c["mode"] for c in w["contacts"] if c["type"] == "environment"] for w in plain["waypoints"]] == \
        [[c["mode"] for c in w["contacts"] if c["type"] == "environment"] for w in kept["waypoints"]]
    before = [waypoint_friction_use(w) for w in plain["waypoints"]]
    after = [waypoint_friction_use(w) for w in kept["waypoints"]]
    assert all(a <= max(b, 0.8) + 1e-6 for a, b in zip(after, before))
    over = lambda uses: sum(u > 0.8 + 1e-6 for u in uses)  # noqa: E731
    assert over(after) <= over(before) - 3
    assert check_plan(kept) == []


def test_a_carry_that_ends_above_a_resting_goal_lands_on_it():
    """site_local: the carry reaches the goal radius in the air, 0.11 from a goal that rests on the
    ground. The landing goes down until the object touches the ground at the goal pose: the contact
    event, found by bisection, ends it a few 1e-5 before the exact pose, within 1e-3 (landings
    that had to end exactly on it stayed in the air). The last waypoint rests there with both
    corners fixed, and the stats say how far the plan ends from the goal."""
    sc = api.load_scenario("site_local", "across")
    hover = api.plan(sc, seed=0, options=PLANNERS["default"].with_overrides(goal_landing=False)).document
    landed = api.plan(sc, seed=0).document
    end = lambda doc: np.asarray(doc["waypoints"][-1]["object_pose"])  # noqa: E731
    assert se2.distance(end(hover), sc.goal) > 0.1
    assert [c["type"] for c in hover["waypoints"][-1]["contacts"]] == ["attachment", "attachment"]
    assert se2.distance(end(landed), sc.goal) < 1e-3
    assert landed["stats"]["end_goal_distance"] == pytest.approx(se2.distance(end(landed), sc.goal, 1.0))
    last = landed["waypoints"][-1]["contacts"]
    assert [c["mode"] for c in last if c["type"] == "environment"] == ["fixed", "fixed"]
    assert all(c["force"][1] > 0 for c in last if c["type"] == "environment")
    assert check_plan(landed) == []


SLOT = """
name: slot
environment:
  name: slot
  shapes:
    - {name: ground, friction: 0.5, vertices: [[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]}
    - {name: left, friction: 0.5, vertices: [[-1.5, 0.0], [1.0, 0.0], [1.0, 0.4], [-1.5, 0.4]]}
    - {name: middle, friction: 0.5, vertices: [[2.55, 0.0], [4.3, 0.0], [4.3, 0.4], [2.55, 0.4]]}
object:
  name: beam
  mass: 1.5
  friction: 0.8
  polygons: [[[-0.75, -0.05], [0.75, -0.05], [0.75, 0.05], [-0.75, 0.05]]]
drones:
  - {name: d0, model: standard, attachment: [-0.6, 0.05]}
  - {name: d1, model: standard, attachment: [0.0, 0.05]}
  - {name: d2, model: standard, attachment: [0.6, 0.05]}
bounds: {x: [-1.0, 7.5], y: [0.0, 4.0]}
goal_radius: 0.1
variants:
  into: {start: [3.425, 0.45, 0.0], goal: [1.775, 0.05, 0.0]}
"""


def test_a_load_lowered_onto_its_goal_is_not_lifted_and_set_down_again(tmp_path):
    """A beam lowered into a slot 5 cm wider than it: the descent stops at the floor's contact event,
    1e-5 over the goal; that is a landing (within 1e-3), so the plan ends there, resting on the
    floor, instead of lifting the beam a step and setting it down again onto the same 1e-5."""
    path = tmp_path / "slot.yaml"
    path.write_text(SLOT)
    d = api.plan(str(path), "into", seed=0, time_limit=30).document
    g = d["request"]["goal"]
    dist = [se2.distance(w["object_pose"], g) for w in d["waypoints"]]
    landed = next(i for i, x in enumerate(dist) if x < 1e-3)
    assert landed == len(dist) - 1 and check_plan(d) == []
    last = d["waypoints"][-1]["contacts"]
    assert [c["mode"] for c in last if c["type"] == "environment"] == ["fixed", "fixed"]


def test_the_landing_on_the_goal_goes_on_past_the_goal_radius():
    """square_over_hill 1, seed 0: the path enters the goal radius 0.175 from the goal, more than a
    step away; the landing takes two equal steps from there onto the goal pose, where the search
    itself stops at the first waypoint within the radius."""
    d = api.plan("square_over_hill", "1", seed=0).document
    g, radius = d["request"]["goal"], d["request"]["goal_radius"]
    dist = [se2.distance(w["object_pose"], g) for w in d["waypoints"]]
    inside = [i for i, x in enumerate(dist) if x < radius]
    assert inside == list(range(inside[0], len(dist)))  # once in, the path stays in
    assert dist[inside[0]] > PLANNERS["default"].step and len(inside) >= 3
    assert dist[-1] < 1e-3 and check_plan(d) == []


def test_samples_stay_in_the_air_while_the_tree_is_in_contact_more_than_its_share():
    """balance_samples: a sample is lowered onto the environment with probability contact_samples
    only while at most that share of the tree's edges move in contact; the count of those edges
    follows every node added and removed (a whole search of wall_crossing over, its shortcuts and
    splices included)."""
    from uav_manip_planner.planner import make_planner
    sc = api.load_scenario("wall_crossing", "over")
    opt = PLANNERS["default"]
    rrt = make_planner(sc, opt, sc.start, sc.goal, sc.goal_radius, 0, Mechanics(sc))
    rrt.run(time_limit=10.0)
    assert rrt._in_contact == sum(rrt._moves_in_contact(n) for n in rrt.nodes)

    def lowered(k: int) -> float:
        """The share of k random samples (the goal, the goal bias's, left out) resting on the environment."""
        rrt.stats.sampled_nodes = 1  # past the first sample, the goal
        out = n = 0
        while n < k:
            q = rrt.sample()
            if np.array_equal(q, rrt.goal):
                continue
            n += 1
            rest = rrt.mech.detector.rest_height(q[0], q[2])
            out += rest is not None and abs(q[1] - rest) < 1e-12
        return out / k
    rrt._in_contact = len(rrt.nodes)  # all of the tree in contact: every sample in the air
    assert lowered(200) == 0
    rrt._in_contact = 0  # none: about contact_samples of them on the environment
    assert 0.55 < lowered(200) < 0.85
    assert opt.contact_samples == 0.7 and opt.balance_samples


def test_a_goal_no_direct_landing_reaches_is_set_down_from_above():
    """ramp_to_platform rest-on-ramp: the goal rests on the ramp, turned with it; no direct extension
    from where the path enters the goal radius lands there, so the path goes to the goal's pose one
    step higher and straight down onto the ramp: the last waypoint rests on the goal (within the
    landing's 1e-3), both corners fixed, and the one before it hangs exactly above it."""
    sc = api.load_scenario("ramp_to_platform", "rest-on-ramp")
    d = api.plan(sc, seed=0).document
    above = sc.goal + np.array([0.0, PLANNERS["default"].step, 0.0])
    w = d["waypoints"]
    assert se2.distance(w[-2]["object_pose"], above) < 1e-9
    assert [c["type"] for c in w[-2]["contacts"]] == ["attachment", "attachment"]
    assert se2.distance(w[-1]["object_pose"], sc.goal) < 1e-3
    assert [c["mode"] for c in w[-1]["contacts"] if c["type"] == "environment"] == ["fixed", "fixed"]
    assert check_plan(d) == []


def test_a_goal_no_straight_landing_reaches_is_reached_along_the_contact_manifold(monkeypatch):
    """square_with_single_drone 5, seed 11: the path enters the goal radius 0.15 short of the goal
    with the square leaning on its corner; no straight motion lands on the goal from there (nor
    from above: one cable cannot hold the tipped square in the air). The search's own extension
    towards the goal pivots it flat as it slides, and a direct landing from its end reaches the
    goal (within the landing's 1e-3), the last waypoint held on both corners. Without the moves
    the plan ends where it entered the radius."""
    from uav_manip_planner.path_improvement import PathImprovement
    sc = api.load_scenario("square_with_single_drone", "5")
    options = api.planner_options("default", hang_samples=False)  # the tree of seed 11 as it was found
    d = api.plan(sc, seed=11, options=options).document
    assert se2.distance(d["waypoints"][-1]["object_pose"], sc.goal) < 1e-3
    assert [c["mode"] for c in d["waypoints"][-1]["contacts"] if c["type"] == "environment"] == ["fixed", "fixed"]
    assert check_plan(d) == []
    monkeypatch.setattr(PathImprovement, "_land_in_moves", lambda self, last, deadline: None)
    before = api.plan(sc, seed=11, options=options).document
    assert se2.distance(before["waypoints"][-1]["object_pose"], sc.goal) > 0.1


def test_a_landing_that_comes_close_but_not_onto_the_goal_ends_where_it_came_closest(monkeypatch):
    """square_with_single_drone 5, seed 8: the moves towards the goal end a few mm from it (the last
    touchdown stops at the contact event) and no direct landing goes on from there; the path ends
    at that waypoint, held motionless, instead of 0.12 short of the goal: within 0.01 of it and at
    most half as far as where the path entered the goal radius."""
    sc = api.load_scenario("square_with_single_drone", "5")
    options = api.planner_options("default", hang_samples=False)  # the tree of seed 8 as it was found
    d = api.plan(sc, seed=8, options=options).document
    end = d["stats"]["end_goal_distance"]
    assert 1e-3 < end < 0.01
    assert check_plan(d) == []
    from uav_manip_planner.path_improvement import PathImprovement
    monkeypatch.setattr(PathImprovement, "_land_in_moves", lambda self, last, deadline: None)
    assert api.plan(sc, seed=8, options=options).document["stats"]["end_goal_distance"] > max(0.1, 2 * end)


def test_a_landing_whose_sliding_contact_leaves_its_surface_is_refused():
    """steering._contacts_follow asks of a motion what check_plan asks of consecutive waypoints: a
    square sliding right on the table moves its corners along the table in the slide's direction;
    lifted by 5 cm, moved the other way, or with a fixed corner that moves, it does not. On a
    user's world (test/data/shelf_lower.yaml, seed 2), a landing that went on with the slide down
    a bookcase's front face past its end (the corner 3 cm off the face) made a plan check_plan
    refuses; such a landing is refused, and the plan is valid."""
    from uav_manip_planner.mechanics import Mechanics
    from uav_manip_planner.steering import _contacts_follow
    m = Mechanics(api.load_scenario("square_on_surface", "1"))
    st = m.state([1.0, 0.5, 0.0])
    slide = ("right-slide",) * len(st.env)
    tol = m.scenario.max_penetration
    assert _contacts_follow(st, slide, [1.1, 0.5, 0.0], tol)
    assert not _contacts_follow(st, slide, [1.1, 0.55, 0.0], tol)
    assert not _contacts_follow(st, slide, [0.9, 0.5, 0.0], tol)
    assert not _contacts_follow(st, ("fixed",) * len(st.env), [1.001, 0.5, 0.0], tol)
    assert _contacts_follow(st, ("separate",) * len(st.env), [1.0, 0.6, 0.0], tol)
    path = str(Path(__file__).parent / "data" / "shelf_lower.yaml")
    r = api.plan(path, "down-the-front", seed=2, time_limit=20)
    assert r.success and check_plan(r.document) == []


def test_a_landing_in_moves_goes_on_through_poses_the_tree_already_has(monkeypatch):
    """square_with_single_drone 2, seed 0: the landing's first move towards the goal is one the
    search has made already from the same waypoint; the landing adds it again as its own path and
    goes on to the goal (within 2e-3). Refused as a duplicate, as the search's own extensions are,
    the landing stops there and the plan ends short of the goal."""
    from uav_manip_planner.steering import Steering
    d = api.plan("square_with_single_drone", "2", seed=0).document
    assert d["stats"]["end_goal_distance"] < 2e-3 and check_plan(d) == []
    along = Steering.extend_along

    def no_duplicates(self, *args, **kw):
        if kw.get("reach") is None:  # extend()'s calls (connect passes its own reach)
            kw["allow_duplicate"] = False
        return along(self, *args, **kw)
    monkeypatch.setattr(Steering, "extend_along", no_duplicates)
    assert api.plan("square_with_single_drone", "2", seed=0).document["stats"]["end_goal_distance"] > 2e-3


def test_a_landing_in_moves_may_first_lead_away_from_the_goal():
    """terrain_crossing keep-contact, seed 1 (5 of seeds 0-7 do so): the box comes within 0.25 of
    the goal on the top step's pebbles. Sliding straight on, it would leave a pebble with nothing
    under it (the variant must keep contact); the landing first pivots it until its far corner is
    down on the step, further from the goal (3.9) than before, then slides it on: the plan ends
    within 0.01 of the goal, and every waypoint is valid."""
    d = api.plan("terrain_crossing", "keep-contact", seed=1, time_limit=20).document
    assert check_plan(d) == []
    goal = np.array(d["request"]["goal"])
    far = [se2.distance(w["object_pose"], goal, 2.0) for w in d["waypoints"]]
    near = next(i for i, x in enumerate(far) if x < 0.25)
    assert any(b > a for a, b in zip(far[near:], far[near + 1:]))
    assert d["stats"]["end_goal_distance"] < 0.01


def test_no_motion_puts_a_corner_of_the_object_on_a_corner_of_the_world():
    """A beam set onto a platform: no waypoint has a contact whose point is both a corner of the beam
    and a corner of the platform (within KNIFE_EDGE): the motion stops before such a pose. Seed 0
    reached one (the beam's corner 0.3 mm over the platform's, moving up and right) and flew
    into the platform's side; it now flies to the goal."""
    from uav_manip_planner.flight import fly
    from uav_manip_planner.steering import KNIFE_EDGE
    path = str(Path(__file__).parent / "data" / "beam_onto_platform.yaml")
    doc = api.plan(path, "onto-platform", seed=0, time_limit=20).document
    assert doc["success"] and check_plan(doc) == []
    env = [np.asarray(e["vertices"], float) for e in doc["environment"]]
    for w in doc["waypoints"]:
        q = np.asarray(w["object_pose"], float)
        corners = np.asarray(doc["object"]["polygons"][0], float) @ se2.rotation(q[2]).T + q[:2]
        for c in w["contacts"]:
            if c["type"] == "environment":
                p = np.asarray(c["point"], float)
                assert not (np.hypot(*(corners - p).T).min() <= KNIFE_EDGE and
                            min(np.hypot(*(e - p).T).min() for e in env) <= KNIFE_EDGE), w["object_pose"]
    assert fly(doc).goal_reached


def test_a_shortcut_onto_the_pose_it_starts_from_is_no_motion():
    """A shortcut or landing whose target is where the object already is (an angle of pi and one of
    -pi, a few 1e-12 apart) has no motion to make: connect answers None instead of dividing by a
    step count of zero (a user's triangle turned upside down crashed so in its shortcuts)."""
    from uav_manip_planner.planner import make_planner, mechanics_for
    sc = api.load_scenario("square_with_single_drone", "4")
    opts = api.planner_options("default")
    rrt = make_planner(sc, opts, sc.start, sc.goal, sc.goal_radius, 0, mechanics_for(sc, opts))
    q = rrt.nodes[0].pose.copy()
    for target in (q + [0.0, 0.0, 1e-12], np.array([q[0], q[1], q[2] + 2 * np.pi])):
        assert rrt.connect(0, target, None) is None
    assert len(rrt.nodes) == 1
