"""The command line against hostile input and kill -9 (docs/reliability.md).

Every bad input: exit code 2, exactly one line on stderr naming the option or file, the value and
why, no traceback, before any planning work (no output folder written). Killed at random moments,
a run leaves its --out folder with one run's complete set, or marked INCOMPLETE, never a file under
a final name that does not read back; the next run removes the stale ``.part`` files.
"""
from __future__ import annotations

import json
import os
import random
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from reliability_cases import bad_scenario_files
from uav_manip_planner import api

BIN = Path(sys.prefix) / "bin"
CLI = str(BIN / "uav-manip-plan")
#: Refusal time limit of a bad input, the process's start included. The aim is 2 s (measured: 0.4-0.8 s,
#: docs/reliability.md); the machine is shared by several test runs, where the start alone took 1.7 s,
#: so the assertion keeps a wide margin: it is there to catch the minute-long parses of old.
REFUSE_S = 10.0
KILLS = int(os.environ.get("RELIABILITY_KILLS", "12"))


def run(*args, timeout=60, **kw):
    t0 = time.monotonic()
    p = subprocess.run([CLI, *args], capture_output=True, text=True, timeout=timeout, **kw)
    return p, time.monotonic() - t0


def assert_one_line_refusal(p, dt, *words):
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert len(lines) == 1 and lines[0].startswith("uav-manip-plan: error: "), p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert dt < REFUSE_S, f"refused after {dt:.2f} s"


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    return bad_scenario_files(tmp_path_factory.mktemp("bad_yaml"))


@pytest.mark.parametrize("name", ["alias_bomb", "deep_flow", "deep_block", "huge_integer", "huge_integer_small",
                                  "big_50MB", "latin1", "utf16", "star_object", "star_environment",
                                  "duplicate_vertex_environment", "duplicate_vertex_object"])
def test_hostile_scenario_file_refused_in_one_line(cases, name, tmp_path):
    path, word = cases[name]
    out = tmp_path / "out"
    p, dt = run(str(path), "--out", str(out))
    assert_one_line_refusal(p, dt, word, str(path))
    assert not out.exists()


def test_pentagram_refused_as_object_and_environment(cases):
    """The star passes the corner-by-corner convexity test (every corner turns left); the winding
    (4 pi of turning) gives it away, for the object and for an environment shape alike."""
    for name, field in (("star_object", "object.polygons[0]"), ("star_environment", "environment.shapes[0]")):
        with pytest.raises(api.ScenarioError, match="crosses itself") as exc:
            api.load_scenario(str(cases[name][0]), "1")
        assert field in str(exc.value)


def _busy_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    return s


@pytest.mark.parametrize("args,words", [
    (["--out", "/proc/x"], ["--out", "/proc/x", "cannot create"]),
    (["--out", "{file}"], ["--out", "not a directory"]),
    (["--out", "{file}/sub"], ["--out", "cannot create"]),
    (["--live", "-1"], ["--live", "-1", "0..65535"]),
    (["--live", "99999"], ["--live", "99999", "0..65535"]),
    (["--live", "{busy}"], ["port", "in use"]),
    (["--seed", "-1"], ["--seed", "-1", "0..4294967295"]),
    (["--seed", "1.5"], ["--seed", "1.5"]),
    (["--time-limit", "nan"], ["--time-limit", "nan"]),
    (["--goal-radius", "3e38"], ["--goal-radius", "3e38", "1000"]),
    (["--qp-backend", "gurobi"], ["--qp-backend", "gurobi", "daqp"]),
    (["--qp-backend", "qpsolvers:nope"], ["--qp-backend", "not installed"]),
    (["--variant", "7"], ["'7'", "no such variant"]),
    (["--planner", "fancy"], ["--planner", "fancy"]),
])
def test_bad_option_refused_before_planning(args, words, tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("x")
    busy = _busy_port()
    try:
        args = [a.format(file=afile, busy=busy.getsockname()[1]) for a in args]
        if "--out" not in args:
            args += ["--out", str(tmp_path / "out")]
        p, dt = run("square_with_single_drone", "--variant", "4", *args)
    finally:
        busy.close()
    assert_one_line_refusal(p, dt, *words)
    assert not (tmp_path / "out").exists()


def test_help_names_the_real_qp_default():
    from uav_manip_planner.planner import PlannerOptions
    p, _ = run("--help")
    assert p.returncode == 0
    text = " ".join(p.stdout.split())
    assert f"{PlannerOptions().qp_backend} (the default)" in text


def test_list_into_a_closed_pipe_is_quiet():
    """``uav-manip-plan --list | head -1``: no BrokenPipe traceback, exit 0."""
    p = subprocess.run(f"'{CLI}' --list | head -1", shell=True, capture_output=True, text=True, timeout=60,
                       executable="/bin/bash")
    assert p.stdout.count("\n") == 1 and p.stderr == "", p.stderr
    p = subprocess.run(f"set -o pipefail; '{CLI}' --list | true", shell=True, capture_output=True, text=True,
                       timeout=60, executable="/bin/bash")
    assert p.returncode == 0 and p.stderr == "", p.stderr


def test_goal_reported_as_given_not_inf():
    sc = api.load_scenario("square_with_single_drone", "4")
    with pytest.raises(ValueError) as exc:
        api.check_request(sc, sc.start, [1e308, 0.5, 0.0], 0.2)
    assert "1e+308" in str(exc.value) and "inf" not in str(exc.value)


# --------------------------------------------------------------------------- kill -9

VARIANTS = ("4", "2")   # alternate runs into one folder differ in every file that names its variant


def _check_folder(out: Path, variants_allowed) -> str:
    """Every file under a final name reads back; the identifiable ones agree on one variant; without
    INCOMPLETE the set is complete. Returns the folder's variant ('' if empty)."""
    from mcap.reader import make_reader
    from PIL import Image
    names = set(os.listdir(out)) if out.exists() else set()
    finals = names & set(api.OUTPUT_FILES)
    seen = set()
    if "plan.json" in finals:
        seen.add(json.loads((out / "plan.json").read_text())["variant"])
    if "tree.json" in finals:
        seen.add(json.loads((out / "tree.json").read_text())["variant"])
    if "summary.txt" in finals:
        first = (out / "summary.txt").read_text().splitlines()[0]
        seen.add(first.split("variant:")[1].split()[0])
    if "plan.png" in finals:
        with Image.open(out / "plan.png") as im:
            im.load()
    if "run.mcap" in finals:
        with open(out / "run.mcap", "rb") as f:
            reader = make_reader(f)
            meta = {m.name: m.metadata for m in reader.iter_metadata()}
            assert sum(1 for _ in reader.iter_messages()) > 0
        info = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
        info = info.get("rosbag2_bagfile_information", info)
        seen.add(info["custom_data"]["variant"])
    assert len(seen) <= 1, (names, seen)          # never two runs' files side by side
    assert seen <= set(variants_allowed), seen
    if api.INCOMPLETE_MARKER not in names and names - {n for n in names if n.endswith(".part")}:
        assert finals == set(api.OUTPUT_FILES), names
    return seen.pop() if seen else ""


def test_kill_9_at_random_moments_leaves_complete_or_marked_folders(tmp_path):
    out = tmp_path / "out"
    rng = random.Random(13)
    args = ["square_with_single_drone", "--out", str(out), "--quiet"]
    t0 = time.monotonic()
    p, _ = run(*args, "--variant", VARIANTS[0])
    full = time.monotonic() - t0
    assert p.returncode == 0, p.stderr
    assert _check_folder(out, VARIANTS) == VARIANTS[0]
    marked = complete = parts = 0
    for i in range(KILLS):
        proc = subprocess.Popen([CLI, *args, "--variant", VARIANTS[(i + 1) % 2]], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.3, 1.1) * full)
        proc.kill()
        proc.wait()
        names = os.listdir(out)
        marked += api.INCOMPLETE_MARKER in names
        complete += api.INCOMPLETE_MARKER not in names
        parts += any(n.endswith(".part") for n in names)
        _check_folder(out, VARIANTS)
    p, _ = run(*args, "--variant", VARIANTS[0])   # the next run: a complete set, the leftovers gone
    assert p.returncode == 0, p.stderr
    names = os.listdir(out)
    assert sorted(names) == sorted(api.OUTPUT_FILES), names
    assert _check_folder(out, VARIANTS) == VARIANTS[0]
    print(f"kill -9 of the CLI: {KILLS} kills, {marked} left INCOMPLETE, {complete} a complete set, "
          f"{parts} left .part files (removed by the next run); one run {full:.2f} s")


def test_ctrl_c_while_planning_is_one_line_and_exit_130(tmp_path):
    """SIGINT during a search that cannot succeed (test/data/walled.yaml): no traceback, exit 130,
    nothing half written."""
    import signal
    from reliability_cases import WALLED
    out = tmp_path / "out"
    proc = subprocess.Popen([CLI, str(WALLED), "--out", str(out), "--time-limit", "60"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    end = time.monotonic() + 30.0
    line = ""
    while "nodes" not in line and time.monotonic() < end:   # the progress line: the search runs
        line += proc.stderr.read(1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and err.strip().splitlines()[-1] == "uav-manip-plan: interrupted"
    assert not [p for p in out.iterdir() if p.name != api.INCOMPLETE_MARKER]
