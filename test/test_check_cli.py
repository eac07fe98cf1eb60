"""``python -m uav_manip_planner.check``: malformed plans named by their field, the other files still
checked, contacts on no shape, failed plans told as they are (test_cli.py has its exit codes)."""
import json
import subprocess
import sys

import numpy as np

from uav_manip_planner.check import check_plan

from conftest import planned


def _checker(*paths):
    return subprocess.run([sys.executable, "-m", "uav_manip_planner.check", *map(str, paths)], capture_output=True,
                          text=True, timeout=60)


def test_the_checker_names_the_field_of_a_malformed_plan_and_checks_the_others(tmp_path):
    """A plan whose field is missing, malformed or beyond any world is one line on stderr naming the file
    and the field (flight.document_problem), not a traceback; the files after it are still checked;
    exit 2 when no plan has violations, 1 when one has."""
    doc = planned("square_on_surface", "1", "default", 0).document
    good = tmp_path / "good.json"
    good.write_text(json.dumps(doc))

    def pose(value):
        return lambda d: d["waypoints"][7].__setitem__("object_pose", value)

    cases = {"nan": (pose([float("nan"), 0.5, 0.0]), "waypoints[7].object_pose: [nan, 0.5, 0.0]"),
             "huge": (pose([1e308, 0.5, 0.0]), "waypoints[7].object_pose: [1e+308, 0.5, 0.0]"),
             "text": (pose("abc"), "waypoints[7].object_pose: 'abc'"),
             "short": (pose([1.0, 2.0]), "waypoints[7].object_pose: [1.0, 2.0]"),
             "no_drones": (lambda d: d["waypoints"][7].pop("drone_positions"), "waypoints[7].drone_positions: missing"),
             "one_drone": (lambda d: d["waypoints"][7]["drone_positions"].pop(), "waypoints[7].drone_positions: "),
             "extra_drone": (lambda d: d["drones"].append(dict(d["drones"][0])), "waypoints[0].drone_positions: "),
             "no_waypoints": (lambda d: d.pop("waypoints"), "waypoints: missing"),
             "version": (lambda d: d.__setitem__("version", 99), "version: 99: not a version of the plan contract")}
    paths = []
    for name, (change, _) in cases.items():
        bad = json.loads(json.dumps(doc))
        change(bad)
        paths.append(tmp_path / f"{name}.json")
        paths[-1].write_text(json.dumps(bad))
    p = _checker(*paths, good)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.splitlines()
    assert len(lines) == len(cases)
    for line, path, (_, needle) in zip(lines, paths, cases.values()):
        assert line.startswith(f"{path}: {needle}"), (line, needle)
    assert p.stdout.strip() == f"{good}: valid"
    broken = json.loads(json.dumps(doc))
    broken["waypoints"][3]["thrusts"][0] = [0.0, 0.0]
    (tmp_path / "broken.json").write_text(json.dumps(broken))
    p = _checker(paths[0], tmp_path / "broken.json", good)
    assert p.returncode == 1 and "broken.json: " in p.stdout and f"{good}: valid" in p.stdout


def test_the_checker_finds_contacts_on_no_shape(tmp_path):
    """Contacts on shapes the document's environment does not have (it was emptied) are violations."""
    doc = planned("square_on_surface", "1", "default", 0).document
    emptied = json.loads(json.dumps(doc))
    emptied["environment"] = []
    assert any("contact at [0.0, 0.0] is on no environment shape" in e for e in check_plan(emptied))
    (tmp_path / "emptied.json").write_text(json.dumps(emptied))
    p = _checker(tmp_path / "emptied.json")
    assert p.returncode == 1 and "on no environment shape" in p.stdout


def test_the_checker_finds_a_contact_beside_a_shape_not_on_it():
    """The table cut short 4.9 mm before the square's left corner: the corner is within the contact
    margin of the table's corner, but the table is not under it, and a support there holds up a
    point with nothing under it (contacts.ContactDetector._faces leaves such contacts out)."""
    doc = planned("square_on_surface", "1", "default", 0).document
    assert check_plan(doc) == []
    cut = json.loads(json.dumps(doc))
    ground = cut["environment"][0]
    near = [[-1.5, -1.0], [-0.0049, -1.0], [-0.0049, 0.0], [-1.5, 0.0]]
    far = [[0.5, -1.0], [8.0, -1.0], [8.0, 0.0], [0.5, 0.0]]
    cut["environment"] = [dict(ground, name="near", vertices=near), dict(ground, name="far", vertices=far)]
    errs = check_plan(cut)
    assert any(e.startswith("waypoint 0: ") and "contact at [0.0, 0.0] is on no environment shape along its normal "
               "[0.0, 1.0] (a shape is within 0.01 m of it, not under it)" in e for e in errs), errs


def _ground_with_gap(doc, x0, x1):
    """The plan's one ground cut into two shapes with a gap from x0 to x1."""
    cut = json.loads(json.dumps(doc))
    ground = cut["environment"][0]
    left = [[-1.5, -1.0], [x0, -1.0], [x0, 0.0], [-1.5, 0.0]]
    right = [[x1, -1.0], [8.0, -1.0], [8.0, 0.0], [x1, 0.0]]
    cut["environment"] = [dict(ground, name="left", vertices=left), dict(ground, name="right", vertices=right)]
    return cut


def test_the_checker_finds_a_slide_that_loses_its_support_between_waypoints():
    """square_on_surface 1 slides its corners 0.3 m an edge. A 0.1 m gap in the ground inside one edge of
    the left corner (2.1 to 2.4 m; both waypoints' contacts on the ground): the corner crosses nothing,
    and its force comes from nothing there. The right corner's ground point stays under the sliding
    face (the face rests on it) and is no loss; nor is a 6 mm joint the corner slides over."""
    doc = planned("square_on_surface", "1", "default", 0).document
    assert check_plan(doc) == []
    xs = [[c["point"][0] for c in w["contacts"] if c["type"] == "environment"] for w in doc["waypoints"]]
    k = next(i for i, x in enumerate(xs) if abs(min(x) - 2.1) < 1e-6)
    assert abs(min(xs[k + 1]) - 2.4) < 1e-6  # the edge k -> k + 1 slides the left corner over 2.1 to 2.4
    errs = check_plan(_ground_with_gap(doc, 2.2, 2.3))
    assert [e for e in errs if "loses its support" in e] == [
        f"waypoint {k}: right-slide contact at [2.1, 0.0] loses its support 3/8 of the way to the next waypoint "
        "(nothing within 0.01 m of it)"], errs
    assert not any("is on no environment shape" in e for e in errs)  # every waypoint's own contacts are on one
    assert not [e for e in check_plan(_ground_with_gap(doc, 2.247, 2.253)) if "loses its support" in e]


def test_the_checker_finds_the_object_cutting_into_a_shape_it_has_no_contact_on():
    """A spike put where the square, carried sideways and up in the air, has its leading lower corner half
    way between two waypoints: the corner cuts a few millimetres into it there (within max_penetration,
    1 cm) and is clear of it at both waypoints. No waypoint has a contact on it, so the overlap is a
    collision, not a contact's tolerance. A spike reaching 0.3 mm in (below GRAZE_TOL) is let pass."""
    from uav_manip_planner.check import GRAZE_TOL, _interp, _poly_world, penetration
    doc = planned("square_with_single_drone", "4", "default", 0).document
    assert check_plan(doc) == []
    wps = doc["waypoints"]
    k = 5  # a carry, 0.3 m right and 0.037 m up, level
    q0, q1 = np.asarray(wps[k]["object_pose"]), np.asarray(wps[k + 1]["object_pose"])
    assert not any(c["type"] == "environment" for w in wps[k:k + 2] for c in w["contacts"])
    assert q1[0] - q0[0] > 0.2 and 0.0 < q1[1] - q0[1] < 0.1 and q0[2] == q1[2] == 0.0
    mid = _poly_world(doc["object"]["polygons"][0], _interp(q0, q1, 0.5))
    corner = max(mid.tolist(), key=lambda v: v[0] - v[1])  # the leading lower corner

    def with_spike(reach):
        d = json.loads(json.dumps(doc))
        tip = [corner[0] - reach, corner[1] + reach]  # inside the square by reach at the middle of the edge
        spike = [tip, [tip[0] + 0.06, tip[1] - 0.06], [tip[0] + 0.06, tip[1]]]
        d["environment"].append({"name": "spike", "friction": 0.5, "vertices": spike})
        return check_plan(d), penetration(mid, np.asarray(spike))
    errs, depth = with_spike(0.004)
    assert GRAZE_TOL < depth < doc["max_penetration"]
    assert errs == [f"waypoint {k}->{k + 1}: object cuts into spike ({depth:.4f} m, 4/8 of the way), which "
                    "neither waypoint has a contact on"], errs
    errs, depth = with_spike(0.0003)
    assert depth < GRAZE_TOL and errs == []


def test_the_checker_piped_into_a_reader_that_stops_ends_quietly(tmp_path):
    """``check ... | head -1``: the reader goes after one line while the checker still writes (300 plans):
    no traceback, exit 0 (command_line.run)."""
    text = json.dumps(planned("square_with_single_drone", "4", "default", 0).document)
    paths = []
    for k in range(300):
        paths.append(tmp_path / f"plan_{k:03d}.json")
        paths[-1].write_text(text)
    p = subprocess.Popen([sys.executable, "-m", "uav_manip_planner.check", *map(str, paths)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().endswith(": valid\n")
    p.stdout.close()
    err = p.stderr.read()
    assert p.wait(timeout=120) == 0 and "Traceback" not in err and "Error" not in err, err


def test_the_checker_says_a_failed_plan_with_waypoints_has_them(tmp_path):
    """A plan marked failed that has waypoints is said to have them (they are checked), not to have none."""
    doc = planned("square_on_surface", "1", "default", 0).document
    failed = dict(doc, success=False, reason="time limit of 20 s reached")
    (tmp_path / "failed.json").write_text(json.dumps(failed))
    p = _checker(tmp_path / "failed.json")
    n = len(doc["waypoints"])
    assert p.returncode == 0
    assert p.stdout.strip() == (f"{tmp_path / 'failed.json'}: valid (a failed plan with {n} waypoints: "
                                "time limit of 20 s reached)")
