import json
import os
import subprocess
import sys

import pytest

from uav_manip_planner import api
from uav_manip_planner.check import check_plan

BIN = os.path.join(sys.prefix, "bin")


def run(*args, timeout=120):
    return subprocess.run([os.path.join(BIN, args[0]), *args[1:]], capture_output=True, text=True, timeout=timeout)


def test_list_prints_every_pair():
    p = run("uav-manip-plan", "--list")
    assert p.returncode == 0
    assert [tuple(line.split()) for line in p.stdout.splitlines()] == api.list_variants()


def test_plan_writes_every_output_and_one_line(tmp_path):
    out = tmp_path / "run"
    p = run("uav-manip-plan", "square_with_single_drone", "--variant", "4", "--seed", "1", "--out", str(out))
    assert p.returncode == 0, p.stderr
    lines = p.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("success") and str(out) in lines[0]
    mask = os.umask(0o022)
    os.umask(mask)
    for name in ("plan.json", "tree.json", "summary.txt", "plan.png", "run.mcap"):
        st = (out / name).stat()
        assert st.st_size > 0, name
        assert st.st_mode & 0o777 == 0o666 & ~mask, (name, oct(st.st_mode))  # as a plain open() makes it
    assert not list(out.glob("*.part")) and not list(out.glob("tmp*"))
    doc = json.loads((out / "plan.json").read_text())
    assert doc["success"] and doc["request"]["seed"] == 1 and check_plan(doc) == []
    # the CLI's plan is the Python API's plan
    same = api.plan("square_with_single_drone", "4", seed=1, time_limit=300.0)
    assert same.document["waypoints"] == doc["waypoints"]
    assert "nodes in tree" in (out / "summary.txt").read_text()
    assert (out / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_world_without_shapes_plans_and_pictures_its_motion(tmp_path):
    """A carry in empty space (environment: shapes: []): every output written, nothing said on stderr,
    and the picture's view holds the object at every waypoint and every drone."""
    from uav_manip_planner import plot
    world = tmp_path / "void.yaml"
    world.write_text(
        "name: void\nenvironment: {name: nothing, shapes: []}\nobject: square\n"
        "drones:\n  - {name: d0, model: standard, attachment: [-0.5, 0.5]}\n"
        "  - {name: d1, model: standard, attachment: [0.5, 0.5]}\n"
        "bounds: {x: [-1, 6], y: [-2, 4]}\nvariants:\n  \"1\": {start: [0.5, 0.5, 0.0], goal: [3.0, -1.0, 0.0]}\n")
    out = tmp_path / "run"
    p = run("uav-manip-plan", str(world), "--variant", "1", "--out", str(out))
    assert p.returncode == 0 and "warning" not in p.stderr, p.stderr
    assert sorted(f.name for f in out.iterdir()) == ["metadata.yaml", "plan.json", "plan.png", "run.mcap",
                                                      "summary.txt", "tree.json"]
    doc = json.loads((out / "plan.json").read_text())
    (x0, x1), (y0, y1) = plot.view(doc)
    for w in doc["waypoints"]:
        pts = [w["object_pose"][:2]] + w["drone_positions"]
        assert all(x0 < x < x1 and y0 < y < y1 for x, y in pts)


def test_no_plan_exits_1_and_still_writes_the_plan(tmp_path):
    out = tmp_path / "fail"
    # the report's planner never leaves the start of this variant (its section 5.5.5)
    p = run("uav-manip-plan", "square_with_single_drone", "--variant", "5", "--planner", "report",
            "--time-limit", "1", "--out", str(out), "--no-mcap")
    assert p.returncode == 1, p.stderr
    doc = json.loads((out / "plan.json").read_text())
    assert doc["success"] is False and "time limit" in doc["reason"] and doc["waypoints"] == []


@pytest.mark.parametrize("args,needle", [
    (["no_such_scenario"], "no_such_scenario"),
    (["square_on_surface", "--variant", "7"], "'7'"),
    (["square_on_surface", "--time-limit", "-3"], "--time-limit"),
    ([], "scenario is required"),
    (["square_on_surface", "--out", ""], "--out: '': an empty path"),
])
def test_bad_input_exits_2_with_the_reason(args, needle, tmp_path):
    p = run("uav-manip-plan", *args, "--out", str(tmp_path / "x"))
    assert p.returncode == 2 and needle in p.stderr, p.stderr


def test_benchmark_tables_side_by_side(tmp_path):
    out = tmp_path / "bench"
    p = run("uav-manip-bench", "--seeds", "2", "--planner", "report", "--variants", "square_with_single_drone:4",
            "--out", str(out), timeout=300)
    assert p.returncode == 0, p.stderr
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["rows"]
    assert [(r["seed"], r["planner"]) for r in rows] == [(0, "report"), (1, "report")]
    for r in rows:
        assert r["valid"] and os.path.exists(out / r["plan_file"])
        for key in ("scenario", "variant", "planner", "seed", "success", "planning_time_s", "tree_nodes",
                    "path_nodes", "sampled_nodes", "min_goal_distance", "plan_file"):
            assert key in r
    md = (out / "summary.md").read_text()
    assert "| square_with_single_drone | 4 | report (paper) | 5/5 | 4.44 |" in md
    assert f"| square_with_single_drone | 4 | report | {sum(r['success'] for r in rows)}/2 |" in md
    assert (out / "summary.png").exists()
    assert "[2/2" in p.stderr  # progress
    bad = run("uav-manip-bench", "--planner", "nope", "--out", str(out))
    assert bad.returncode == 2 and "nope" in bad.stderr


def test_speed_up_and_effort_change_use_the_seeds_both_solve():
    from uav_manip_planner.benchmark import summarize

    def row(planner, seed, ok, t, effort):
        return {"scenario": "s", "variant": "1", "planner": planner, "seed": seed, "success": ok,
                "planning_time_s": t, "tree_nodes": 10, "path_nodes": 5, "sampled_nodes": 3,
                "min_goal_distance": 0.1, "valid": True, "qp_solves": 100, "qp_time_s": 0.004,
                "effort": effort if ok else None, "drone_path_length": 2.0}
    rows = [row("a", 0, True, 1.0, 10.0), row("a", 1, False, 20.0, None),
            row("b", 0, True, 0.5, 8.0), row("b", 1, True, 0.1, 100.0)]
    compared = summarize(rows, ["a", "b"]).split("## Planners compared")[1]
    line = next(l for l in compared.splitlines() if l.startswith("| s | 1 | b | 2/2 |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[8] == "2.0x (1)"  # seed 1 is not compared: a did not solve it
    assert cells[9] == "54" and cells[10] == "-20% (1)"


def test_a_refused_request_leaves_no_folder_behind(tmp_path):
    """A request refused before any search writes nothing: the --out folder the run created is gone again
    (a folder that was there before stays)."""
    out = tmp_path / "refused"
    p = run("uav-manip-plan", "too_heavy_crate", "--variant", "lift", "--out", str(out))
    assert p.returncode == 2 and "88.3 N" in p.stderr, p.stderr
    assert not out.exists()
    out.mkdir()
    p = run("uav-manip-plan", "too_heavy_crate", "--variant", "lift", "--out", str(out))
    assert p.returncode == 2 and out.is_dir()


@pytest.mark.parametrize("name", ["../../escaped", "/tmp/absolute"])
def test_the_default_results_folder_stays_under_results(tmp_path, name):
    """The default --out folder is named after the scenario and variant, which a file may name
    anything: a name with path separators or dots still names a folder in results/, not one
    outside it."""
    work = tmp_path / "a" / "b"
    work.mkdir(parents=True)
    text = open(api.load_scenario("square_with_single_drone", "4").source).read()
    (work / "world.yaml").write_text(text.replace("name: square_with_single_drone", f"name: {name}", 1))
    p = subprocess.run([os.path.join(BIN, "uav-manip-plan"), "world.yaml", "--variant", "4", "--no-mcap"],
                       capture_output=True, text=True, timeout=120, cwd=work)
    assert p.returncode == 0, p.stderr
    made = [f for f in tmp_path.rglob("plan.json")]
    assert len(made) == 1 and made[0].parent.parent == work / "results", made
    assert not os.path.exists("/tmp/absolute-4-default-0")


def test_a_bug_in_the_search_is_an_internal_error_not_bad_input(tmp_path, monkeypatch, capsys):
    """A ValueError out of numpy inside the search is the planner's bug: exit 3 and "internal error",
    not exit 2 as if the user's input were wrong; a refusal of the input (InputError) stays exit 2."""
    from uav_manip_planner import cli

    def broken(*args, **kwargs):
        raise ValueError("zero-size array to reduction operation maximum which has no identity")
    monkeypatch.setattr(api, "plan", broken)
    status = cli.main(["square_with_single_drone", "--variant", "4", "--out", str(tmp_path / "a"), "--no-mcap"])
    err = capsys.readouterr().err
    assert status == 3 and "internal error: ValueError: zero-size array" in err, err

    def refused(*args, **kwargs):
        raise api.InputError("goal: [1.0, 2.0, 0.0]: not held")
    monkeypatch.setattr(api, "plan", refused)
    status = cli.main(["square_with_single_drone", "--variant", "4", "--out", str(tmp_path / "b"), "--no-mcap"])
    err = capsys.readouterr().err
    assert status == 2 and "error: goal: [1.0, 2.0, 0.0]: not held" in err, err


def test_the_checker_command_line(tmp_path):
    """python -m uav_manip_planner.check: usage without a plan, a readable error for a missing or foreign
    file (exit 2, the other plans still checked), exit 1 for violations, 0 when every plan is valid."""
    check = [sys.executable, "-m", "uav_manip_planner.check"]
    p = subprocess.run(check, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "usage:" in p.stderr and "Traceback" not in p.stderr
    doc = api.plan("square_with_single_drone", "4", seed=0).document
    good, broken, foreign = tmp_path / "good.json", tmp_path / "broken.json", tmp_path / "foreign.json"
    good.write_text(json.dumps(doc))
    doc["waypoints"][3]["thrusts"][0] = [0.0, 0.0]  # the drone no longer holds the object there
    broken.write_text(json.dumps(doc))
    foreign.write_text("[1, 2]")
    p = subprocess.run(check + [str(good)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and p.stdout.strip() == f"{good}: valid"
    p = subprocess.run(check + [str(broken), str(good)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and f"{broken}: " in p.stdout and "violations" in p.stdout and f"{good}: valid" in p.stdout
    p = subprocess.run(check + [str(tmp_path / "missing.json"), str(foreign), str(good)], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2 and "cannot read" in p.stderr and "not a plan document" in p.stderr
    assert f"{good}: valid" in p.stdout and "Traceback" not in p.stderr
