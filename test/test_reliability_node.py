"""The planner node against floods, hostile scenario files, duplicate names and kill -9, across
processes: the node is the colcon-installed ``planner_node`` and this process an rclpy client
(docs/reliability.md). Every request gets an answer: a plan, or an empty plan with a status that
says why (and, for a busy node, when to call again)."""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path as FsPath

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from nav_msgs.srv import GetPlan  # noqa: E402

from reliability_cases import bad_scenario_files  # noqa: E402
# ros_install and ros_env are fixtures (colcon build of the package, the run's environment)
from test_ros_nodes import (LONG_START, PARAMS, QUICK_GOAL, SCENARIO, VARIANT, WALLED,  # noqa: E402
                            Client, NodeProcess, _bad_requests, _status_values)  # noqa: F401
from uav_manip_planner import api  # noqa: E402
from uav_manip_planner.ros import common, conversions as cv  # noqa: E402

REFUSE_S = 4.0   # the 2 s, with a margin for a shared machine (the figures: docs/reliability.md)
KILLS = int(os.environ.get("RELIABILITY_NODE_KILLS", "8"))


def _args(scenario, variant, *extra):
    return ["--ros-args", "--params-file", str(PARAMS), "-p", f"scenario:={scenario}", "-p", f"variant:={variant}",
            *extra]


@pytest.fixture(scope="module")
def client(ros_env):
    c = Client(ros_env["domain"])
    yield c
    c.close()


class Statuses:
    """Every ~/status message of a node, as received."""

    def __init__(self, client, node):
        self.items = []
        self._client = client
        self._sub = client.node.create_subscription(DiagnosticStatus, f"{node}/status", self.items.append,
                                                    common.latched_qos(1000))

    def close(self):
        self._client.node.destroy_subscription(self._sub)

    def about(self, text):
        return [s for s in self.items if _status_values(s).get("request") == text]


def deep_client(client, name):
    """A GetPlan client whose response queue holds every outstanding answer."""
    return client.node.create_client(GetPlan, name, qos_profile=common.service_qos())


def request(start, goal, tolerance=0.0, frame="world"):
    return GetPlan.Request(start=cv.pose_stamped_to_msg(start, frame), goal=cv.pose_stamped_to_msg(goal, frame),
                           tolerance=float(tolerance))


def rss_mb(pid):
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise AssertionError("no VmRSS")


def spin_all(client, futures, timeout):
    end = time.monotonic() + timeout
    while not all(f.done() for f in futures) and time.monotonic() < end:
        client.executor.spin_once(timeout_sec=0.02)
    return sum(f.done() for f in futures)


# --------------------------------------------------------------------------- every request answered

def _planner_with_client(ros_env, client, tmp_path, tag: str):
    """A planner node ``/<tag>_planner`` of the test scenario and a deep-queued client of its ~/plan,
    once the service is there (the node stopped again if it never comes)."""
    node = NodeProcess(ros_env, "planner_node", _args(SCENARIO, VARIANT, "-r", f"__node:={tag}_planner"), tmp_path,
                       tag)
    cli = deep_client(client, f"/{tag}_planner/plan")
    if not cli.wait_for_service(timeout_sec=20.0):
        node.stop()
        raise AssertionError(f"no service /{tag}_planner/plan")
    return node, cli


def test_30_simultaneous_valid_requests_all_answered(ros_env, client, tmp_path):
    """30 different valid requests at once: each answered, a plan or a prompt 'busy' refusal whose
    status says when to call again; then 30 identical ones at once: one search, 30 equal plans."""
    name = "/burst_planner"
    node, cli = _planner_with_client(ros_env, client, tmp_path, "burst")
    try:
        st = Statuses(client, name)
        sc = api.load_scenario(SCENARIO, VARIANT)
        reqs = [request(sc.start, sc.goal - np.array([0.02 * k, 0.0, 0.0])) for k in range(30)]
        t0 = time.monotonic()
        futures = [cli.call_async(r) for r in reqs]
        assert spin_all(client, futures, 120.0) == 30, node.text()
        elapsed = time.monotonic() - t0
        planned = [len(f.result().plan.poses) > 0 for f in futures]
        texts = [common.clip(cv.describe_request(r), 600) for r in reqs]
        def final(ok, text):  # a request's last status: "queued" may come first, and alone for a while
            return ("done" if ok else "refused") in {_status_values(s).get("state") for s in st.about(text)}
        client.spin_until(lambda: all(final(ok, t) for ok, t in zip(planned, texts)), 10.0)
        refused = 0
        for ok, text in zip(planned, texts):
            states = {_status_values(s).get("state") for s in st.about(text)}
            if ok:
                assert "done" in states, states
            else:
                refused += 1
                (s,) = [s for s in st.about(text) if _status_values(s).get("state") == "refused"]
                assert "busy" in s.message and "call again in" in s.message
                assert float(_status_values(s)["retry_after_s"]) > 0
        assert sum(planned) >= 5   # the running one and the four queued (max_queued_requests 4)
        # 30 identical requests: one search, the same plan 30 times
        same = request(sc.start, sc.goal - np.array([0.7, 0.0, 0.0]))
        st.items.clear()
        futures = [cli.call_async(same) for _ in range(30)]
        assert spin_all(client, futures, 120.0) == 30
        paths = [cv.path_from_msg(f.result().plan) for f in futures]
        assert len(paths[0]) > 0 and all(np.array_equal(p, paths[0]) for p in paths)
        client.spin_until(lambda: sum(_status_values(s).get("state") == "done" for s in st.items) >= 1, 3.0)
        assert sum(_status_values(s).get("state") == "done" for s in st.items) == 1
        st.close()
        assert node.alive()
        print(f"30 simultaneous: {sum(planned)} planned, {refused} refused busy, all answered in {elapsed:.2f} s")
    finally:
        node.stop()


def _garbage(scenario, n, seed):
    """n bad requests: the 13 kinds of test_ros_nodes plus huge values, long frames, huge tolerances."""
    out = [GetPlan.Request(start=s, goal=g, tolerance=t) for _k, s, g, t, _srv in _bad_requests(scenario, n, seed)]
    rng = random.Random(seed)
    for i in range(0, n, 7):
        r = out[i]
        kind = i % 3
        if kind == 0:
            r.start.header.frame_id = "f" * rng.randrange(300, 5000)
        elif kind == 1:
            r.goal.pose.position.x = rng.choice([1e308, -1e308, 3e38])
        else:
            r.tolerance = rng.choice([3e38, 1e6, 1001.0])
    return out


def test_1000_garbage_requests_100_outstanding_all_answered_memory_flat(ros_env, client, tmp_path):
    """Three rounds of 1000 bad requests, at most 100 outstanding: every one answered (an empty plan),
    the node's memory flat between rounds, and a good request planned afterwards."""
    node, cli = _planner_with_client(ros_env, client, tmp_path, "flood")
    try:
        sc = api.load_scenario(SCENARIO, VARIANT)
        rss, rates = [], []
        for rnd in range(3):
            garbage = _garbage(sc, 1000, seed=rnd)
            pending, answered, sent = [], 0, 0
            t0 = time.monotonic()
            end = t0 + 180.0
            while (sent < len(garbage) or pending) and time.monotonic() < end:
                while sent < len(garbage) and len(pending) < 100:
                    pending.append(cli.call_async(garbage[sent]))
                    sent += 1
                client.executor.spin_once(timeout_sec=0.02)
                done = [f for f in pending if f.done()]
                for f in done:
                    assert len(f.result().plan.poses) == 0
                answered += len(done)
                pending = [f for f in pending if not f.done()]
            assert answered == 1000, f"round {rnd}: {answered} of 1000 answered\n{node.text()[-2000:]}"
            rates.append(1000 / (time.monotonic() - t0))
            rss.append(rss_mb(node.proc.pid))
        assert node.alive()
        assert rss[2] - rss[1] < 8.0, rss     # flat: no growth with the number of requests served
        good = cli.call_async(request(sc.start, sc.goal - np.array([0.15, 0.0, 0.0])))
        assert spin_all(client, [good], 60.0) == 1 and len(good.result().plan.poses) > 0
        assert "Traceback" not in node.text()
        long_lines = [ln for ln in node.text().splitlines() if len(ln) > 2000]
        assert not long_lines, long_lines[0][:300]
        print(f"garbage flood: 3 x 1000 answered, {', '.join(f'{r:.0f}' for r in rates)} requests/s, "
              f"node RSS {', '.join(f'{m:.1f}' for m in rss)} MB")
    finally:
        node.stop()


def test_request_tolerance_and_frame_bounded(ros_env, client, tmp_path):
    """A 3e38 tolerance is refused (not a one-waypoint 'goal reached'); a 5000-character frame id is
    refused with the frame clipped in the status and the log."""
    name = "/bounds_planner"
    node, cli = _planner_with_client(ros_env, client, tmp_path, "bounds")
    try:
        st = Statuses(client, name)
        sc = api.load_scenario(SCENARIO, VARIANT)
        huge = request(sc.start, sc.goal, tolerance=float(np.float32(3e38)))  # as float32 carries it
        longf = request(sc.start, sc.goal, frame="w" * 5000)
        for r, words in ((huge, ("tolerance", "1000")), (longf, ("frame_id", "longer than 256"))):
            f = cli.call_async(r)
            assert spin_all(client, [f], 10.0) == 1 and len(f.result().plan.poses) == 0
            text = common.clip(cv.describe_request(r), 600)
            assert client.spin_until(lambda: st.about(text), 5.0), [s.message[:200] for s in st.items]
            s = st.about(text)[-1]
            assert _status_values(s)["state"] == "rejected" and all(w in s.message for w in words), s.message
            assert len(s.message) < 500
        st.close()
        assert not [ln for ln in node.text().splitlines() if len(ln) > 1500]
    finally:
        node.stop()


# --------------------------------------------------------------------------- hostile scenario files

def test_hostile_scenario_parameter_refused_while_services_answer(ros_env, client, tmp_path):
    """Each hostile file set as the ``scenario`` parameter: refused in one line within the limit; a
    plan request sent with each is answered meanwhile; a large valid file is loaded outside the
    node's lock (plan requests answered during its load)."""
    name = "/yaml_planner"
    node = NodeProcess(ros_env, "planner_node", _args(WALLED, "1", "-r", "__node:=yaml_planner"), tmp_path, "yaml")
    try:
        cli = deep_client(client, f"{name}/plan")
        assert cli.wait_for_service(timeout_sec=20.0)
        near = request(LONG_START, QUICK_GOAL)
        first = cli.call_async(near)
        assert spin_all(client, [first], 60.0) == 1 and len(first.result().plan.poses) > 0
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        setp = client.node.create_client(SetParameters, f"{name}/set_parameters")
        assert setp.wait_for_service(timeout_sec=10.0)

        def set_scenario(path):
            msg = Parameter("scenario", value=str(path)).to_parameter_msg()
            return setp.call_async(SetParameters.Request(parameters=[msg]))

        worst_refusal = worst_plan = 0.0
        for case, (path, word) in bad_scenario_files(tmp_path).items():
            t0 = time.monotonic()
            fs, fp = set_scenario(path), cli.call_async(near)
            times = {}
            while len(times) < 2 and time.monotonic() - t0 < 30.0:
                client.executor.spin_once(timeout_sec=0.01)
                for key, f in (("set", fs), ("plan", fp)):
                    if f.done() and key not in times:
                        times[key] = time.monotonic() - t0
            assert len(times) == 2, (case, times)
            (res,) = fs.result().results
            assert not res.successful and word in res.reason and "\n" not in res.reason, (case, res.reason)
            assert len(fp.result().plan.poses) > 0
            worst_refusal, worst_plan = max(worst_refusal, times["set"]), max(worst_plan, times["plan"])
            assert times["set"] < REFUSE_S and times["plan"] < REFUSE_S, (case, times)
        # record_dir where no file can be written (os.access says yes there as root): refused
        for bad in ("/proc/x", "/sys/kernel", str(WALLED)):
            msg = Parameter("record_dir", value=bad).to_parameter_msg()
            f = setp.call_async(SetParameters.Request(parameters=[msg]))
            assert spin_all(client, [f], 10.0) == 1
            (res,) = f.result().results
            assert not res.successful and "record_dir" in res.reason and bad in res.reason, res.reason
        # a large valid scenario (just under the file limit) loads while plan requests are answered
        big = tmp_path / "large_valid.yaml"
        base = WALLED.read_text()
        filler = "description: [" + ", ".join(["[1.5, 2.5]"] * ((60_000 - len(base)) // 12)) + "]\n"
        big.write_text(base + filler)
        t0 = time.monotonic()
        fs = set_scenario(big)
        plan_times = []
        while not fs.done() and time.monotonic() - t0 < 60.0:
            t1 = time.monotonic()
            fp = cli.call_async(near)
            assert spin_all(client, [fp], 10.0) == 1
            plan_times.append(time.monotonic() - t1)
        load = time.monotonic() - t0
        (res,) = fs.result().results
        assert res.successful, res.reason
        assert plan_times and max(plan_times) < 1.0, plan_times
        assert node.alive()
        print(f"scenario parameter: hostile files refused within {worst_refusal:.3f} s, plan answers meanwhile "
              f"within {worst_plan:.3f} s; a 60 kB file loaded in {load:.2f} s with {len(plan_times)} plan "
              f"answers during it (slowest {max(plan_times):.3f} s)")
    finally:
        node.stop()


# --------------------------------------------------------------------------- names, crashes

def test_two_nodes_with_one_name_warn(ros_env, client, tmp_path):
    nodes = [NodeProcess(ros_env, "planner_node", _args(SCENARIO, VARIANT, "-r", "__node:=twin"), tmp_path, f"twin{i}")
             for i in range(2)]
    try:
        end = time.monotonic() + 20.0
        while time.monotonic() < end and not all("another node named /twin" in n.text() for n in nodes):
            time.sleep(0.2)
        for n in nodes:
            assert "another node named /twin" in n.text(), n.text()
            assert "__node:=NAME" in n.text()
    finally:
        for n in nodes:
            n.stop()


def test_crashed_executor_exits_with_code_1(ros_env, tmp_path):
    """A callback that raises takes the executor down: the process says why and exits 1, not 0."""
    script = tmp_path / "crash.py"
    script.write_text(textwrap.dedent("""
        from rclpy.node import Node
        from uav_manip_planner.ros import common

        class Crashing(Node):
            def __init__(self):
                super().__init__("crashing")
                self.create_timer(0.2, self.boom)

            def boom(self):
                raise MemoryError("out of memory in a callback")

        raise SystemExit(common.run(Crashing))
    """))
    p = subprocess.run([sys.executable, str(script)], env=ros_env["env"], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 1, (p.returncode, p.stderr)
    assert "executor stopped: MemoryError: out of memory in a callback" in p.stderr


# --------------------------------------------------------------------------- kill -9 while recording

def _read_back(path: FsPath) -> int:
    from mcap.reader import make_reader
    with open(path, "rb") as f:
        reader = make_reader(f)
        return sum(1 for _ in reader.iter_messages())


def _answered_once(client, cli, req, tries: int = 6, wait_s: float = 10.0) -> bool:
    """Send req until one answer comes (at most ``tries`` times, ``wait_s`` each): a request sent while
    the client's and the new service's endpoints are still matching can be lost by the transport
    (wait_for_service sees the service on the graph before that), which is not the node's doing."""
    for _ in range(tries):
        if spin_all(client, [cli.call_async(req)], wait_s) == 1:
            return True
    return False


def test_kill_9_of_a_recording_node_leaves_only_readable_logs(ros_env, client, tmp_path):
    """A node with record_dir planning back-to-back requests, killed with SIGKILL at random moments:
    every .mcap reads back; .part files of a killed node (and its empty bag folders) are removed by the next
    node."""
    rec = tmp_path / "rec"
    rng = random.Random(7)
    sc = api.load_scenario(SCENARIO, VARIANT)
    stale_seen = 0
    files_seen = 0
    for i in range(KILLS + 1):
        # a name per node: a killed node's service stays on the graph until its lease ends, and a client
        # that took it for the new one would send before the new one is matched
        node = NodeProcess(ros_env, "planner_node", _args(SCENARIO, VARIANT, "-r", f"__node:=rec_planner{i}", "-p",
                                                          f"record_dir:={rec}", "-p", f"seed:={i}"),
                           tmp_path, f"rec{i}")
        try:
            cli = deep_client(client, f"/rec_planner{i}/plan")
            assert cli.wait_for_service(timeout_sec=20.0)
            assert not list(rec.glob("**/*.part")), "stale .part files survived a node start"
            assert all(any(d.iterdir()) for d in rec.iterdir() if d.is_dir()), "an empty bag folder survived"
            if i == KILLS:  # the last node: left to finish, once a first answer shows the requests reach it
                assert _answered_once(client, cli, request(sc.start, sc.goal)), \
                    f"the last node never answered (alive: {node.alive()}); its log ends:\n{node.text()[-3000:]}"
            futures = [cli.call_async(request(sc.start, sc.goal - np.array([0.05 * k, 0.0, 0.0])))
                       for k in range(5)]
            if i == KILLS:
                assert spin_all(client, futures, 60.0) == 5
                break
            client.spin_until(lambda: False, rng.uniform(0.0, 1.0))
            node.proc.send_signal(signal.SIGKILL)
            node.proc.wait(10)
            for f in futures:
                f.cancel()
        finally:
            node.stop()
        stale_seen += len(list(rec.glob("**/*.part")))
        for f in rec.glob("*/*.mcap"):   # one bag folder a request
            assert _read_back(f) > 0, f
        files_seen = len(list(rec.glob("*/*.mcap")))
    logs = list(rec.glob("*/*.mcap"))
    assert logs and all(_read_back(f) > 0 for f in logs)
    assert not list(rec.glob("**/*.part"))
    print(f"kill -9 of a recording node: {KILLS} kills, {len(logs)} logs all readable "
          f"({files_seen} before the last run), {stale_seen} .part files left by kills, all removed")


def test_plan_client_refuses_an_unusable_out_before_calling(ros_env, tmp_path):
    """``plan_client --out`` at a place no file can be written: exit 1 with one line, before any call
    (no planner node runs: a call would wait for the service)."""
    for bad in ("/proc/x/paths.json", str(tmp_path)):
        t0 = time.monotonic()
        p = subprocess.run([str(ros_env["bin"] / "plan_client"), "--start", "0.5", "2", "0", "--goal", "4.5", "2.5",
                            "0", "--drones", "--out", bad], env=ros_env["env"], capture_output=True, text=True,
                           timeout=60)
        assert p.returncode == 1 and "--out" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert time.monotonic() - t0 < 10.0
