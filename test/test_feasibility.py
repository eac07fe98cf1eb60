"""Requests no plan can meet are refused before any search, at once, with a reason that says what to
change (feasibility.py); every feasible variant passes the same checks."""
import copy
import math
import time

import numpy as np
import pytest

from uav_manip_planner import api, feasibility, se2
from uav_manip_planner.mechanics import Mechanics
from uav_manip_planner.scenario import list_variants, load_scenario

REFUSED = [(s, v) for s, v in list_variants() if load_scenario(s, v).expect == "refused"]
FEASIBLE = [(s, v) for s, v in list_variants() if load_scenario(s, v).expect == "plan"]


def test_the_suite_has_impossible_requests_of_each_kind():
    assert len(REFUSED) >= 4
    assert len(FEASIBLE) >= 12 + 13


@pytest.mark.parametrize("name,variant", REFUSED)
def test_impossible_requests_are_refused_at_once(name, variant):
    t0 = time.process_time()
    with pytest.raises(ValueError) as e:
        api.plan(name, variant, time_limit=60)
    assert time.process_time() - t0 < 5.0  # the benchmark reports the times; 1 s on a quiet machine
    msg = str(e.value)
    where = f"{load_scenario(name, variant).source}: variants.{variant}."  # the poses came from the file
    assert msg.startswith((where + "start:", where + "goal:", "drones:")), msg
    if msg.startswith(where + "goal:"):  # the same goal given with the request is called so
        with pytest.raises(ValueError, match=r"^goal: "):
            api.plan(name, variant, time_limit=60, goal=load_scenario(name, variant).goal)


def test_a_load_too_heavy_to_lift_says_how_much_thrust_is_missing():
    with pytest.raises(ValueError, match=r"goal: .*object 8 kg \+ drones 1 kg need 88\.3 N; 2 drones give at most "
                                         r"40\.0 N"):
        api.plan("too_heavy_crate", "lift")
    one = load_scenario("square_with_single_drone", "4")
    one.obj.mass = 3.0  # 29.4 N of load and 4.9 N of drone on a 20 N drone
    assert feasibility.air_thrust_problem(one) == "object 3 kg + drones 0.5 kg need 34.3 N; 1 drone gives at most 20.0 N"


def test_a_goal_no_mode_holds_is_refused_and_one_within_reach_is_not():
    sc = load_scenario("square_with_single_drone", "4")
    turned = sc.goal + np.array([0.0, 0.0, 0.5])  # one cable cannot hold the square turned in the air
    with pytest.raises(ValueError, match=r"goal: .*nor is any pose within the goal radius"):
        api.check_request(sc, sc.start, turned, sc.goal_radius)
    nearly = sc.goal + np.array([0.0, 0.0, 0.15])  # the level hang is within the radius 0.2 of it
    api.check_request(sc, sc.start, nearly, sc.goal_radius)


def test_a_goal_in_the_table_with_held_poses_near_it_is_planned_and_noted():
    """A goal 5 cm into the table: no plan ends there, but poses within its radius rest on the table;
    the request is planned and the plan document (its request), the summary and the status say
    why it ends away from the goal. A goal that is itself held has no note."""
    r = api.plan("square_on_surface", "1", goal=[4.5, 0.45, 0.0], seed=0, time_limit=30)
    note = ("goal: [4.5, 0.45, 0.0]: the object overlaps environment shape 'ground' by 0.0500 m (more than "
            "0.01 m); the plan is to end at a pose within the goal radius 0.2 instead")
    assert r.success and r.document["request"]["notes"] == [note]
    assert r.document["stats"]["end_goal_distance"] >= 0.05 - 1e-9
    from uav_manip_planner import messages, plan_io
    assert f"note: {note}" in plan_io.summary_text(r.document).splitlines()
    assert any(v["key"] == "request.notes" and note in v["value"] for v in messages.status_message(r.document)["values"])
    sc = load_scenario("square_on_surface", "1")
    assert api.check_request(sc, sc.start, sc.goal, sc.goal_radius) == []


def test_a_drone_that_cannot_hover_is_named_where_its_thrust_is_written(tmp_path):
    """A 3 N drone of 0.5 kg: named by the scenario file's drone entry when its max_thrust is there,
    by the drone model in the library beside the file when it takes the thrust from there; its mass
    is named where it is written too (a 100 kg drone of the file with the model's 20 N)."""
    path = tmp_path / "weak.yaml"
    text = open(load_scenario("square_on_surface", "1").source).read()
    path.write_text(text.replace("{name: drone_1, model: standard,", "{name: drone_1, model: standard, max_thrust: 3,"))
    sc = load_scenario(str(path), "1")
    with pytest.raises(ValueError, match=rf"^{path}: drones\[1\]\.max_thrust: 3 N: below the own "
                                         r"weight of drone 'drone_1', 4\.905 N \(\S*library\.yaml: "
                                         r"drone_models\.standard\.mass: 0\.5 kg, gravity 9\.81 m/s\^2\): it cannot hover"):
        api.check_request(sc, sc.start, sc.goal, sc.goal_radius)
    path.write_text(text.replace("{name: drone_1, model: standard,", "{name: drone_1, model: standard, mass: 100,"))
    sc = load_scenario(str(path), "1")  # the model's thrust, the file's mass: both named where written
    with pytest.raises(ValueError, match=r"drone_models\.standard\.max_thrust: 20 N: below the own weight of drone "
                                         rf"'drone_1', 981 N \({path}: drones\[1\]\.mass: 100 kg, gravity 9\.81"):
        api.check_request(sc, sc.start, sc.goal, sc.goal_radius)
    (tmp_path / "library.yaml").write_text("drone_models:\n  weak: {mass: 0.5, max_thrust: 3.0, max_tilt: 0.7, "
                                           "cable_length: 1.0}\n")
    path.write_text(text.replace("{name: drone_1, model: standard,", "{name: drone_1, model: weak,"))
    sc = load_scenario(str(path), "1")
    with pytest.raises(ValueError, match=rf"^{tmp_path / 'library.yaml'}: drone_models\.weak\.max_thrust: 3 N: "
                                         r"below the own weight of drone 'drone_1'"):
        api.check_request(sc, sc.start, sc.goal, sc.goal_radius)


OFF_CENTRE = """
name: off_centre
environment: plain_surface
object:
  name: box
  mass: 1.2
  friction: 1.0
  polygons:
    - [[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]]
drones:
  - {name: d0, model: standard, attachment: [0.1, 0.2]}
  - {name: d1, model: standard, attachment: [0.4, 0.2]}
bounds: {x: [-1.0, 7.0], y: [0.0, 4.0]}
variants:
  level:
    start: [0.5, 0.2, 0.0]
    goal: [4.0, 2.0, 0.0]
"""


def test_a_pose_in_the_air_the_hooks_cannot_hold_says_the_angles_they_can(tmp_path):
    """A box whose two hooks are both right of its centre of mass (x = 0.1 and 0.4 on its top, 0.2 above
    it): in the air two cables hold it only turned so that the centre of mass is between the hooks'
    verticals, atan(0.1 / 0.2) = 0.4636 to atan(0.4 / 0.2) = 1.1071 rad; a level goal is refused
    naming that range, not with "no contact mode holds it"."""
    path = tmp_path / "off_centre.yaml"
    path.write_text(OFF_CENTRE)
    sc = api.load_scenario(str(path), "level")
    held = feasibility.held_angles(Mechanics(sc))
    assert min(held) == pytest.approx(math.atan(0.5)) and max(held) == pytest.approx(math.atan(2.0))
    assert all(math.atan(0.5) - 1e-9 <= a <= math.atan(2.0) + 1e-9 for a in held)
    with pytest.raises(ValueError, match=r"variants.level.goal: \[4.0, 2.0, 0.0\]: not in static equilibrium in "
                       r"the air: the drones hold the object in the air only turned to 0.46 to 1.11 rad, not "
                       r"0.0000 rad \(0.46 rad from the nearest\)"):
        api.plan(str(path), "level", seed=0, time_limit=5.0)


def test_a_start_no_motion_leaves():
    """A heavy box on a sticky table: the table holds it at rest, but the drones can neither lift it,
    tip it nor drag it."""
    sc = copy.deepcopy(load_scenario("square_on_surface", "1"))
    sc.obj.mass = 12.0
    sc.environment[0].friction = 1.5
    with pytest.raises(ValueError, match=r"start: .*no motion leaves it") as e:
        api.check_request(sc, sc.start, sc.goal, sc.goal_radius)
    assert "within the variant's limits" not in str(e.value)  # the variant limits nothing


def test_a_start_the_variant_itself_holds_still_names_its_limits():
    """The square on the table with only the fixed mode allowed and contact required: nothing can move
    it, and the refusal names the variant's env_modes and require_contact as what to change."""
    sc = copy.deepcopy(load_scenario("square_on_surface", "1"))
    sc.env_modes, sc.require_contact = ("fixed",), True
    with pytest.raises(ValueError) as e:
        api.check_request(sc, sc.start, sc.goal, sc.goal_radius)
    assert ("no motion leaves it within the variant's limits (env_modes allows only fixed; require_contact "
            "keeps the object touching; change them to allow more)") in str(e.value), str(e.value)


@pytest.mark.parametrize("name,variant", FEASIBLE)
def test_every_feasible_variant_passes_the_checks(name, variant):
    sc = load_scenario(name, variant)
    api.check_request(sc, sc.start, sc.goal, sc.goal_radius)


@pytest.mark.parametrize("name,variant,limit", [("walled", "1", 2.0), ("plank_six_drones", "bridge", 2.0),
                                                ("terrain_crossing", "keep-contact", 1.5)])
def test_the_time_limit_bounds_the_whole_request(name, variant, limit):
    """A search that runs to its time limit answers within it (5%): the checks before the search and
    the plan's documents included."""
    target = str(__import__("pathlib").Path(__file__).parent / "data" / "walled.yaml") if name == "walled" else name
    t0 = time.perf_counter()
    r = api.plan(target, variant, seed=0, time_limit=limit)
    wall = time.perf_counter() - t0
    if not r.success:
        assert "time limit" in r.reason
    assert wall <= 1.05 * limit + 0.02, wall


def test_the_search_leaves_a_share_and_a_reserve_of_the_time_limit():
    """The search may use 97% of a request's time limit and stops at least 0.1 s before it, within
    half of the limit: the documents of a large tree need tens of ms whatever the limit."""
    from uav_manip_planner.planner import search_budget
    assert search_budget(10.0) == pytest.approx(9.7)
    assert search_budget(1.5) == pytest.approx(1.4)
    assert search_budget(0.1) == pytest.approx(0.05)
    assert all(0.5 * t <= search_budget(t) < t for t in (0.01, 0.2, 1.0, 3.3, 100.0))


def test_a_goal_against_a_wall_the_drones_cannot_hang_at_is_kept_for_the_poses_beside_it():
    """A user's T slid into a corner (test/data/tee_corner_bar.yaml): at the goal the right drone's
    attachment is on the wall's face, and the least-norm forces put the drone inside the wall, so
    the goal itself is not held. A pose beside it, resting on the floor a little off the wall, is:
    the request is not refused, and the plan ends within the goal radius, valid."""
    from pathlib import Path
    from uav_manip_planner import api
    from uav_manip_planner.check import check_plan
    path = str(Path(__file__).parent / "data" / "tee_corner_bar.yaml")
    sc = api.load_scenario(path, "slide-into-corner")
    mech = Mechanics(sc)
    assert "not in static equilibrium" in feasibility.pose_problem(mech, sc.goal)
    modes = ("fixed",) * len(mech.state(sc.goal).env) + ("strained", "strained")
    st = mech.state(sc.goal)
    assert "reaches into environment shape 'wall'" in mech.drones(st, modes, mech.solve_forces(st, modes)).reason
    beside = [q for q in feasibility.goal_candidates(mech, sc.goal, 0.2, 1.0)
              if abs(q[2] - sc.goal[2]) < 1e-12 and abs(q[1] - sc.goal[1]) < 1e-9 and q[0] < sc.goal[0]]
    assert any(feasibility.pose_problem(mech, q) is None for q in beside)
    r = api.plan(path, "slide-into-corner", seed=0, time_limit=20)
    assert r.success and check_plan(r.document) == []
    assert r.document["stats"]["end_goal_distance"] < 0.2


def _held_clear(mech, st):
    """The static hold at the state: its forces balance the object (3.20), and every drone and
    cable is clear of the environment. Returns its drones."""
    modes, lam, ds = mech.static_hold(st)
    assert np.linalg.norm(st.G @ lam + st.F_e) < 1e-6
    assert ds.valid, ds.reason
    attach = st.q[:2] + np.array([c.point for c in st.att]) @ se2.rotation(st.q[2]).T
    for j in range(len(st.att)):
        assert mech.bodies.drone_clear(j, ds.positions[j], st.q)
        assert not mech.bodies.cable_in_environment(attach[j], ds.positions[j])
    return ds


def test_drones_under_a_shelf_both_lean_their_cables_out_from_under_it():
    """A box resting under an overhang (test/data/overhang_corridor.yaml, its middle): straight up
    neither drone has room, and leaning one cable alone leaves the other under the shelf. Both
    leaned at once, the box is held: the forces balance it (3.20), both drones and both cables are
    clear of the shelf, and the request is not refused (it was, with one cable leaned at most). The
    two taut cables that drag it are valid only leaned."""
    from pathlib import Path
    from uav_manip_planner import api
    path = str(Path(__file__).parent / "data" / "overhang_corridor.yaml")
    sc = api.load_scenario(path, "park-under")
    mech = Mechanics(sc, lean_cables=True)
    st = mech.state(sc.goal)
    ds = _held_clear(mech, st)
    assert all(abs(p[0] - 3.0) > 0.6 for p in ds.positions)  # outside the shelf (x 2.4 to 3.6)
    taut = ("fixed", "fixed", "strained", "strained")  # the cables that drag it
    assert not Mechanics(sc).hold_forces(st, taut)[1].valid  # without leaning: the drones under the shelf
    lam, ds = mech.hold_forces(st, taut)
    assert ds.valid and np.linalg.norm(st.G @ lam + st.F_e) < 1e-6
    assert all(abs(p[0] - 3.0) > 0.6 for p in ds.positions)
    api.check_request(sc, sc.start, sc.goal, sc.goal_radius, mech, api.planner_options("default"))


def test_a_box_near_the_shelfs_end_is_held_by_cables_leaned_beyond_half_a_radian(monkeypatch):
    """The box resting under the overhang near its right end (x = 3.3; the shelf spans 2.4 to 3.6):
    the right drone's cable must pass under the shelf's corner, further off its least-norm direction
    than 0.5 rad. With the leaning's wider angles it is held, forces balanced (3.20), both drones and
    cables clear of the shelf; with angles up to 0.5 rad the two taut cables that drag it find no
    valid drones (loose drones hover beside the box, mechanics.SLACK_FAN)."""
    from pathlib import Path
    from uav_manip_planner import api, mechanics
    sc = api.load_scenario(str(Path(__file__).parent / "data" / "overhang_corridor.yaml"), "drag-through")
    q = np.array([3.3, 0.2, 0.0])
    mech = Mechanics(sc, lean_cables=True)
    assert max(abs(a) for a in mechanics.LEAN_ANGLES) > 0.5
    _held_clear(mech, mech.state(q))
    taut = ("fixed", "fixed", "strained", "strained")  # the cables that drag it
    assert mech.hold_forces(mech.state(q), taut)[1].valid
    monkeypatch.setattr(mechanics, "LEAN_ANGLES", tuple(a for a in mechanics.LEAN_ANGLES if abs(a) <= 0.5))
    narrow = Mechanics(sc, lean_cables=True)
    assert not narrow.hold_forces(narrow.state(q), taut)[1].valid


def test_a_drone_with_no_room_where_its_cable_points_leans_its_cable():
    """The same T in the corner (test/data/tee_corner_bar.yaml), held by the default planner's
    mechanics (lean_cables): the right drone, which the least-norm forces put inside the wall,
    hangs from a cable leaned off the wall, the floor's friction taking the sideways pull; the
    forces hold the T (3.20), the drone is clear of the wall, and a start in the corner, refused
    without the leaning, plans and is valid."""
    from pathlib import Path
    from uav_manip_planner import api, mechanics as mc
    from uav_manip_planner.check import check_plan
    path = str(Path(__file__).parent / "data" / "tee_corner_bar.yaml")
    sc = api.load_scenario(path, "pull-out-of-corner")
    assert "not in static equilibrium" in feasibility.pose_problem(Mechanics(sc), sc.start)
    mech = Mechanics(sc, lean_cables=True)
    st = mech.state(sc.start)
    modes, lam, ds = mech.static_hold(st)
    assert np.linalg.norm(st.G @ lam + st.F_e) < 1e-6
    assert ds.valid and ds.positions[1][0] < 4.0 - sc.drones[1].radius
    up = ds.cable_forces[1] / np.linalg.norm(ds.cable_forces[1])
    assert up[0] < -0.05  # leaned away from the wall (the least-norm cable leans into it)
    assert api.planner_options("default").lean_cables and not api.planner_options("report").lean_cables
    with pytest.raises(ValueError, match="not in static equilibrium"):
        api.plan(path, "pull-out-of-corner", seed=0, options=api.planner_options("default", lean_cables=False))
    r = api.plan(path, "pull-out-of-corner", seed=0, time_limit=20)
    assert r.success and check_plan(r.document) == []


def test_a_pose_where_no_drone_has_room_says_what_to_change(tmp_path):
    """A box parked in a closed cell (walls touching both sides, a ceiling 0.15 m over it): the floor
    holds it, but no drone fits anywhere its cable reaches, loose or taut. The goal is refused
    with the drone that had no room and what to change."""
    import textwrap
    path = tmp_path / "cell.yaml"
    path.write_text(textwrap.dedent("""
        name: cell
        environment:
          shapes:
            - {name: floor, friction: 0.5, vertices: [[-2, -0.5], [6, -0.5], [6, 0], [-2, 0]]}
            - {name: left_wall, friction: 0.5, vertices: [[2.0, 0], [2.7, 0], [2.7, 0.55], [2.0, 0.55]]}
            - {name: right_wall, friction: 0.5, vertices: [[3.3, 0], [4.0, 0], [4.0, 0.55], [3.3, 0.55]]}
            - {name: ceiling, friction: 0.5, vertices: [[1.0, 0.55], [5.0, 0.55], [5.0, 2.5], [1.0, 2.5]]}
        object:
          name: box
          mass: 0.5
          friction: 1.0
          polygons: [[[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]]]
        drones:
          - {name: d0, model: standard, attachment: [-0.3, 0.2]}
          - {name: d1, model: standard, attachment: [0.3, 0.2]}
        bounds: {x: [-1.0, 5.0], y: [0.0, 3.0]}
        variants:
          park: {start: [0.0, 0.2, 0.0], goal: [3.0, 0.2, 0.0]}
        """))
    with pytest.raises(ValueError) as e:
        api.plan(str(path), "park", seed=0, time_limit=10)
    msg = str(e.value)
    assert "variants.park.goal" in msg and "not in static equilibrium" in msg, msg
    assert "no drone had room where its cable must pull from: a hook elsewhere on the object" in msg, msg
