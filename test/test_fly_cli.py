"""``uav-manip-fly`` and ``uav-manip-plan --fly``, run as the commands they are."""
import copy
import json
import os
import subprocess
import sys

import pytest
from mcap.reader import make_reader

from uav_manip_planner import messages

from conftest import planned

BIN = os.path.join(sys.prefix, "bin")


def run(*args, timeout=180):
    return subprocess.run([os.path.join(BIN, args[0]), *args[1:]], capture_output=True, text=True, timeout=timeout)


def _topics(path):
    with open(path, "rb") as f:
        s = make_reader(f).get_summary()
    names = {c.id: c.topic for c in s.channels.values()}
    return {names[k]: v for k, v in s.statistics.channel_message_counts.items()}


def test_plan_and_fly_writes_the_flight_beside_the_plan(tmp_path):
    out = tmp_path / "run"
    p = run("uav-manip-plan", "square_on_surface", "--variant", "3", "--fly", "--quiet", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "flight passed" in p.stderr
    for name in ("plan.json", "flight.json", "flight.png", "summary.txt", "run.mcap"):
        assert (out / name).stat().st_size > 0, name
    flown = json.loads((out / "flight.json").read_text())
    assert flown["success"] and flown["goal_reached"] and flown["max_pose_error"] < 0.1
    summary = (out / "summary.txt").read_text()
    assert "scenario: square_on_surface" in summary and "flight: passed" in summary
    topics = _topics(out / "run.mcap")
    doc = json.loads((out / "plan.json").read_text())
    assert topics[messages.topic(messages.OBJECT_POSE)] == len(doc["waypoints"])
    # the flight at 20 Hz over the plan's duration and the hold after it
    assert topics["/sim/object_pose"] >= 20 * doc["waypoints"][-1]["time"]
    for d in doc["drones"]:
        assert topics[f"/sim/{d['name']}/pose"] == topics["/sim/object_pose"]
        assert topics[f"/sim/{d['name']}/cable_tension"] == topics["/sim/object_pose"]


def test_fly_exit_codes(tmp_path):
    out = tmp_path / "run"
    assert run("uav-manip-plan", "square_on_surface", "--variant", "3", "--quiet", "--out", str(out)).returncode == 0
    doc = json.loads((out / "plan.json").read_text())
    wrong = copy.deepcopy(doc)
    for w in wrong["waypoints"]:
        w["thrusts"] = [[0.5 * x for x in t] for t in w["thrusts"]]
    (tmp_path / "halved.json").write_text(json.dumps(wrong))
    p = run("uav-manip-fly", str(tmp_path / "halved.json"), "--no-mcap", "--out", str(tmp_path / "halved"))
    assert p.returncode == 1 and p.stdout.startswith("flight failed"), p.stdout + p.stderr
    assert not json.loads((tmp_path / "halved" / "flight.json").read_text())["success"]
    p = run("uav-manip-fly", str(out / "plan.json"))
    assert p.returncode == 0 and p.stdout.startswith("flight passed"), p.stdout + p.stderr
    assert "/sim/state" in _topics(out / "run.mcap")
    assert messages.topic(messages.TREE_MARKERS) in _topics(out / "run.mcap")
    (tmp_path / "bad.json").write_text("{")
    p = run("uav-manip-fly", str(tmp_path / "bad.json"))
    assert p.returncode == 2 and "bad.json" in p.stderr
    p = run("uav-manip-fly", str(out / "plan.json"), "--rate", "100", "--no-mcap")
    assert p.returncode == 2 and "at least 240 Hz" in p.stderr


@pytest.fixture(scope="module")
def plan_doc():
    """square_on_surface 1: slid along the table, 15 waypoints."""
    return planned("square_on_surface", "1", "default", 0).document


def _refused(p, *needles):
    """The run was refused as bad input: exit 2, one line on stderr holding every needle, nothing flown."""
    assert p.returncode == 2, p.stdout + p.stderr
    assert len(p.stderr.splitlines()) == 1 and "Traceback" not in p.stderr, p.stderr
    assert all(n in p.stderr for n in needles), (needles, p.stderr)
    assert p.stdout == ""


def _set(path, value):
    """A change of the document: the field at path (keys and indices) set to value."""
    def change(doc):
        for key in path[:-1]:
            doc = doc[key]
        doc[path[-1]] = value
    return change


def _times_back(doc):
    doc["waypoints"][7]["time"] = doc["waypoints"][5]["time"]


@pytest.mark.parametrize("change, needle", [
    (_set(("object", "mass"), -1), "object.mass: -1: must be > 0"),  # chipmunk aborted the process
    (_set(("object", "inertia"), 0.0), "object.inertia: 0.0"),
    (_set(("object", "polygons", 0), [[0.0, 0.0], [1.0, 0.0]]), "object.polygons[0]"),
    (_set(("gravity",), 0), "gravity: 0: must be > 0"),
    (_set(("drones", 1, "mass"), 0.0), "drones[1].mass: 0.0"),
    (_set(("drones", 0, "cable_length"), -1.0), "drones[0].cable_length: -1.0"),
    (_set(("drones", 0, "max_thrust"), 0.0), "drones[0].max_thrust: 0.0"),
    (_set(("drones", 0, "radius"), "big"), "drones[0].radius: 'big'"),
    (_set(("environment", 0, "friction"), -0.5), "environment[0].friction: -0.5"),
    (_set(("waypoints", 7, "object_pose"), [1e308, 0.5, 0.0]), "waypoints[7].object_pose: [1e+308, 0.5, 0.0]"),
    (_set(("waypoints", 7, "time"), "soon"), "waypoints[7].time: 'soon': must be a number"),
    (_times_back, "waypoints[7].time"),
    (_set(("version",), 99), "version: 99"),
])
def test_fly_refuses_a_plan_the_flight_cannot_take_naming_the_field(tmp_path, plan_doc, change, needle):
    """Every number the physics world and the reference take from the document is checked before the
    flight (and before pymunk, which aborts the process on a negative mass)."""
    doc = copy.deepcopy(plan_doc)
    change(doc)
    (tmp_path / "plan.json").write_text(json.dumps(doc))
    p = run("uav-manip-fly", str(tmp_path / "plan.json"), "--no-mcap", timeout=60)
    _refused(p, f"{tmp_path / 'plan.json'}: {needle}")
    assert not (tmp_path / "flight.json").exists()


def test_fly_refuses_what_is_no_plan_document_and_a_bad_tree_beside_it(tmp_path, plan_doc):
    (tmp_path / "list.json").write_text("[1, 2]")
    _refused(run("uav-manip-fly", str(tmp_path / "list.json"), timeout=60), "list.json: [1, 2]: not a plan document")
    (tmp_path / "plan.json").write_text(json.dumps(plan_doc))
    for tree, needle in (('{"nodes": [', "Expecting value"), ("[1, 2]", "not a tree document"),
                         ('{"format": "uav_manip_planner/tree", "nodes": [{"id": 0}]}', "malformed")):
        (tmp_path / "tree.json").write_text(tree)
        _refused(run("uav-manip-fly", str(tmp_path / "plan.json"), timeout=60), "tree.json: ", needle, "--no-mcap")
        assert not (tmp_path / "flight.json").exists()
    p = run("uav-manip-fly", str(tmp_path / "plan.json"), "--no-mcap")  # the tree goes only into run.mcap
    assert p.returncode == 0 and p.stdout.startswith("flight passed"), p.stdout + p.stderr


def test_fly_refuses_an_unusable_out_before_flying(tmp_path, plan_doc):
    (tmp_path / "plan.json").write_text(json.dumps(plan_doc))
    (tmp_path / "a_file").write_text("")
    for out, needle in ((tmp_path / "a_file", "exists and is not a directory"),
                        (tmp_path / "a_file" / "below", "cannot create the folder"),
                        ("/proc/x", "cannot create the folder")):
        p = run("uav-manip-fly", str(tmp_path / "plan.json"), "--out", str(out), "--settle", "60", timeout=30)
        _refused(p, f"--out '{out}'", needle)  # a flight with a minute's hold would outlast the timeout
        assert not (tmp_path / "flight.json").exists()
    p = run("uav-manip-fly", str(tmp_path / "plan.json"), "--out", "", "--settle", "60", timeout=30)
    assert p.returncode == 2 and "--out: '': an empty path" in p.stderr, p.stderr  # not the plan's folder unasked
    assert not (tmp_path / "flight.json").exists()


def test_fly_bounds_rate_and_settle(tmp_path, plan_doc):
    (tmp_path / "plan.json").write_text(json.dumps(plan_doc))
    for args, needle in ((("--rate", "1e7"), "--rate: 1e7: must be a finite number of at most 10000 Hz"),
                         (("--settle", "1e6"), "--settle: 1e6: must be a finite number of at most 60 s"),
                         (("--rate", "nan"), "--rate: nan"), (("--settle", "-1"), "settle_s: -1.0")):
        _refused(run("uav-manip-fly", str(tmp_path / "plan.json"), *args, "--no-mcap", timeout=30), needle)
    shown = " ".join(run("uav-manip-fly", "--help").stdout.split())
    assert "at least 240, at most 10000)" in shown and "at most 60)" in shown
