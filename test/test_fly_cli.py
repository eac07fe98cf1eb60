"""``uav-manip-fly`` and ``uav-manip-plan --fly``, run as the commands they are."""
import copy
import json
import os
import subprocess
import sys

from mcap.reader import make_reader

from uav_manip_planner import messages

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
