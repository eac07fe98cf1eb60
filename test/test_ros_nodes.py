"""The ROS 2 nodes as a user runs them: colcon build, then the installed executables as processes.

A session fixture (test/ros_build.py, through conftest.py) builds the
repository with the venv's colcon into a temp dir and computes the
environment ``install/setup.bash`` would give, plus a random ROS_DOMAIN_ID
and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST so runs never cross-talk. The
planner node and the scenario publisher run with ``--ros-args --params-file
config/planner.yaml`` (scenario/variant overridden with ``-p`` to a case that
plans in ~0.1 s); the test process is an rclpy client.
"""
from __future__ import annotations

import json
import math
import random
import signal
import subprocess
import time
from pathlib import Path as FsPath

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import PolygonStamped, PoseStamped, Quaternion  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from nav_msgs.srv import GetPlan  # noqa: E402
from rcl_interfaces.msg import Parameter as ParameterMsg  # noqa: E402
from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from visualization_msgs.msg import MarkerArray  # noqa: E402

from ros_build import NodeProcess  # noqa: E402
from uav_manip_planner import api, se2  # noqa: E402
from uav_manip_planner.ros import common, conversions as cv  # noqa: E402

REPO = FsPath(__file__).resolve().parents[1]
PARAMS = REPO / "config" / "planner.yaml"
SCENARIO, VARIANT, SEED = "square_with_single_drone", "4", 0   # plans in ~0.1 s
# A request no plan meets but every check before the search passes: across the wall of walled.yaml
# (too high for its drones to lift the square over), so the search runs until its time limit (60 s in
# config/planner.yaml).
WALLED = REPO / "test" / "data" / "walled.yaml"
LONG_START, LONG_GOAL = (0.5, 0.5, 0.0), (4.5, 0.5, 0.0)
QUICK_GOAL = (1.2, 0.5, 0.0)  # on the start's side of the wall: plans at once
NODE = "/uav_manip_planner"
PUB = "/scenario_publisher"
TIME_LIMIT = 60.0   # config/planner.yaml


# --------------------------------------------------------------------------- processes

def _planner_args(*extra):
    return ["--ros-args", "--params-file", str(PARAMS), "-p", f"scenario:={SCENARIO}", "-p",
            f"variant:={VARIANT}", *extra]


@pytest.fixture(scope="module")
def planner(ros_env, tmp_path_factory):
    p = NodeProcess(ros_env, "planner_node", _planner_args(), tmp_path_factory.mktemp("planner"), "planner")
    yield p
    code, dt = p.signal(signal.SIGTERM)
    assert code == 0 and dt < 2.0, (code, dt, p.text())
    p.stop()


@pytest.fixture(scope="module")
def publisher(ros_env, tmp_path_factory):
    p = NodeProcess(ros_env, "scenario_publisher", _planner_args(), tmp_path_factory.mktemp("pub"), "publisher")
    yield p
    code, dt = p.signal(signal.SIGINT)
    assert code == 0 and dt < 2.0, (code, dt, p.text())
    p.stop()


class Client:
    """An rclpy client node in the test process (own context on the run's domain)."""

    def __init__(self, domain: int):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("test_client", context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)
        self._clients = {}

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)

    def client(self, srv_type, name):
        key = (srv_type, name)
        if key not in self._clients:
            self._clients[key] = self.node.create_client(srv_type, name)
        return self._clients[key]

    def wait_service(self, srv_type, name, timeout=20.0):
        assert self.client(srv_type, name).wait_for_service(timeout_sec=timeout), f"no service {name}"

    def call_async(self, srv_type, name, request):
        """The request sent once the service is seen (a test run alone may come before the node is up)."""
        self.wait_service(srv_type, name)
        return self.client(srv_type, name).call_async(request)

    def result(self, future, timeout):
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        assert future.done(), "no answer in time"
        return future.result()

    def call(self, srv_type, name, request, timeout=30.0):
        return self.result(self.call_async(srv_type, name, request), timeout)

    def spin_until(self, cond, timeout):
        end = time.monotonic() + timeout
        while not cond() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)
        return cond()

    def collect(self, msg_type, topic, n=1, timeout=10.0, depth=10):
        """Messages of a transient-local topic received by a new (late) subscription."""
        got = []
        sub = self.node.create_subscription(msg_type, topic, got.append, common.latched_qos(depth))
        try:
            self.spin_until(lambda: len(got) >= n, timeout)
        finally:
            self.node.destroy_subscription(sub)
        return got

    def plan(self, service, start, goal, tolerance=0.0, frame="world", timeout=30.0, node=NODE):
        req = GetPlan.Request(start=cv.pose_stamped_to_msg(start, frame), goal=cv.pose_stamped_to_msg(goal, frame),
                              tolerance=float(tolerance))
        return self.call(GetPlan, f"{node}/{service}", req, timeout).plan

    def get_params(self, names, node=NODE, timeout=5.0):
        res = self.call(GetParameters, f"{node}/get_parameters", GetParameters.Request(names=names), timeout)
        return {n: Parameter.from_parameter_msg(ParameterMsg(name=n, value=v)).value
                for n, v in zip(names, res.values)}

    def set_params(self, values: dict, node=NODE, atomic=False, timeout=10.0):
        msgs = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        if atomic:
            res = self.call(SetParametersAtomically, f"{node}/set_parameters_atomically",
                            SetParametersAtomically.Request(parameters=msgs), timeout)
            return [res.result]
        return self.call(SetParameters, f"{node}/set_parameters", SetParameters.Request(parameters=msgs),
                         timeout).results


@pytest.fixture(scope="module")
def client(ros_env):
    c = Client(ros_env["domain"])
    yield c
    c.close()


@pytest.fixture(scope="module")
def scenario():
    return api.load_scenario(SCENARIO, VARIANT)


@pytest.fixture(scope="module")
def planned(planner, client, scenario):
    """The variant's default request through ``~/plan`` then ``~/drone_0/plan``, and the API's plan."""
    client.wait_service(GetPlan, f"{NODE}/plan")
    statuses = []
    sub = client.node.create_subscription(DiagnosticStatus, f"{NODE}/status", statuses.append,
                                          common.latched_qos(100))
    t0 = time.monotonic()
    obj = client.plan("plan", scenario.start, scenario.goal)
    t_obj = time.monotonic() - t0
    t0 = time.monotonic()
    drone = client.plan("drone_0/plan", scenario.start, scenario.goal)
    t_drone = time.monotonic() - t0
    client.spin_until(lambda: sum(s.message.startswith("request") and "answered" in s.message
                                  for s in statuses) >= 1, 5.0)
    client.node.destroy_subscription(sub)
    ref = api.plan(SCENARIO, VARIANT, planner="default", seed=SEED, time_limit=TIME_LIMIT)
    return {"object": obj, "drone": drone, "ref": ref, "statuses": statuses, "t_obj": t_obj, "t_drone": t_drone}


def _status_values(s: DiagnosticStatus) -> dict:
    return {kv.key: kv.value for kv in s.values}


# --------------------------------------------------------------------------- tests

def test_plan_equals_python_api(planned, scenario):
    """~/plan answers the API's plan (same scenario, variant, seed); ~/drone_0/plan the same waypoints."""
    ref = planned["ref"]
    assert ref.success
    wps = ref.document["waypoints"]
    obj, drone = planned["object"], planned["drone"]
    assert obj.header.frame_id == "world" and drone.header.frame_id == "world"
    assert len(obj.poses) == len(wps) == len(drone.poses)
    poses = cv.path_from_msg(obj, "world")
    want = np.array([w["object_pose"] for w in wps])
    np.testing.assert_allclose(poses[:, :2], want[:, :2], atol=1e-9, rtol=0)
    dth = (poses[:, 2] - want[:, 2] + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(dth, 0.0, atol=1e-9)
    dpos = cv.path_from_msg(drone, "world")[:, :2]
    np.testing.assert_allclose(dpos, np.array([w["drone_positions"][0] for w in wps]), atol=1e-9, rtol=0)
    # stamps: advancing by the waypoints' times (timed plans), identical for waypoint k of both paths
    so, sd = cv.path_stamps_from_msg(obj), cv.path_stamps_from_msg(drone)
    assert so == sd
    times = [w["time"] for w in wps]
    assert all(abs((b - a) - 1e9 * (t1 - t0)) <= 2 for a, b, t0, t1 in zip(so, so[1:], times, times[1:]))
    assert all(ps.header.frame_id == "world" for ps in obj.poses + drone.poses)


def test_drone_within_cable_of_attachment(planned, scenario):
    """Every drone point is within its cable length of the object's attachment point at the same waypoint."""
    poses = cv.path_from_msg(planned["object"])
    dpos = cv.path_from_msg(planned["drone"])[:, :2]
    d = scenario.drones[0]
    assert len(scenario.drones) == 1
    for q, p in zip(poses, dpos):
        c, s = math.cos(q[2]), math.sin(q[2])
        a = q[:2] + np.array([[c, -s], [s, c]]) @ np.asarray(d.attachment, float)
        assert np.linalg.norm(p - a) <= d.cable_length + 1e-6


def test_planned_once_and_status(planned):
    """The drone request is answered from the object request's plan; statuses carry the key values."""
    done = [s for s in planned["statuses"] if _status_values(s).get("state") == "done"]
    answered = [s for s in planned["statuses"] if _status_values(s).get("state") == "answered from cache"]
    assert len(done) == 1 and len(answered) == 1
    v = _status_values(done[0])
    assert done[0].level == DiagnosticStatus.OK and v["success"] == "True" and "goal reached" in done[0].message
    assert float(v["planning_time_s"]) > 0 and int(v["tree_nodes"]) == planned["ref"].document["stats"]["tree_nodes"]
    assert _status_values(answered[0])["planned_by_request"] == v["request_id"]
    assert planned["t_drone"] < 0.5


def test_late_subscribers_get_latched_topics(planned, publisher, client, scenario):
    """New subscriptions receive the planner's and the scenario publisher's transient-local topics."""
    (path,) = client.collect(Path, f"{NODE}/object_path")
    assert len(path.poses) == len(planned["object"].poses)
    assert cv.path_stamps_from_msg(path) == cv.path_stamps_from_msg(planned["object"])
    (dpath,) = client.collect(Path, f"{NODE}/drone_0/path")
    assert len(dpath.poses) == len(path.poses)
    (pm,) = client.collect(MarkerArray, f"{NODE}/plan_markers")
    assert {"plan/object_track", "plan/object", "plan/drone_track"} <= {m.ns for m in pm.markers}
    (tm,) = client.collect(MarkerArray, f"{NODE}/tree_markers")
    nodes = next(m for m in tm.markers if m.ns == "tree/nodes")
    assert len(nodes.points) == planned["ref"].document["stats"]["tree_nodes"]
    st = client.collect(DiagnosticStatus, f"{NODE}/status", n=4, timeout=3.0)
    assert st and st[-1].name == "uav_manip_planner: plan"

    shapes = {s.name: s for s in scenario.environment}
    for name, shape in shapes.items():
        (poly,) = client.collect(PolygonStamped, f"{PUB}/environment/{common.topic_token(name)}")
        assert poly.header.frame_id == "world"
        np.testing.assert_allclose(cv.polygon_from_msg(poly), shape.vertices, atol=1e-6)
    (env,) = client.collect(MarkerArray, f"{PUB}/environment_markers")
    labels = {m.text for m in env.markers if m.text}
    assert {f"{s.name} mu={s.friction:.2f}" for s in scenario.environment} <= labels
    (start,) = client.collect(PoseStamped, f"{PUB}/start")
    (goal,) = client.collect(PoseStamped, f"{PUB}/goal")
    np.testing.assert_allclose(cv.pose_stamped_from_msg(start, "world"), scenario.start, atol=1e-12)
    np.testing.assert_allclose(cv.pose_stamped_from_msg(goal, "world"), scenario.goal, atol=1e-12)
    (om,) = client.collect(MarkerArray, f"{PUB}/object_markers")
    assert {"start", "goal"} <= {m.ns for m in om.markers}
    (dm,) = client.collect(MarkerArray, f"{PUB}/drone_markers")
    assert len([m for m in dm.markers if m.ns == "drones"]) == len(scenario.drones)


def _bad_requests(scenario, n=200, seed=7):
    """n randomised bad requests (start, goal, tolerance, frame, service, kind), each provably bad."""
    rng = random.Random(seed)
    (x0, x1), (y0, y1) = scenario.bounds["x"], scenario.bounds["y"]
    kinds = ["nan", "inf", "quat_nan", "quat_zero", "quat_scale", "quat_off_plane", "off_plane_y", "frame",
             "inside_obstacle", "not_equilibrium", "goal_outside", "tolerance_negative", "tolerance_nan"]
    out = []
    s = math.sqrt(0.5)
    while len(out) < n:
        kind = kinds[len(out) % len(kinds)] if len(out) < len(kinds) else rng.choice(kinds)
        start = cv.pose_stamped_to_msg(scenario.start, "world")
        goal = cv.pose_stamped_to_msg(scenario.goal, "world")
        target = rng.choice([start, goal])
        tol, q = 0.0, None
        if kind == "nan":
            setattr(target.pose.position, rng.choice("xz"), float("nan"))
        elif kind == "inf":
            setattr(target.pose.position, rng.choice("xz"), rng.choice([1, -1]) * float("inf"))
        elif kind == "quat_nan":
            setattr(target.pose.orientation, rng.choice("xyzw"), float("nan"))
        elif kind == "quat_zero":
            target.pose.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)
        elif kind == "quat_scale":
            o = target.pose.orientation
            k = rng.choice([rng.uniform(0.1, 0.9), rng.uniform(1.1, 5.0)])
            target.pose.orientation = Quaternion(x=o.x * k, y=o.y * k, z=o.z * k, w=o.w * k)
        elif kind == "quat_off_plane":
            axis = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)])
            axis[rng.choice([0, 2])] += rng.choice([1, -1])
            axis /= np.linalg.norm(axis)
            a = rng.uniform(0.2, 3.0)
            target.pose.orientation = Quaternion(x=axis[0] * math.sin(a / 2), y=axis[1] * math.sin(a / 2),
                                                 z=axis[2] * math.sin(a / 2), w=math.cos(a / 2))
        elif kind == "off_plane_y":
            target.pose.position.y = rng.choice([1, -1]) * rng.uniform(0.01, 3.0)
        elif kind == "frame":
            target.header.frame_id = rng.choice(["map", "odom", "base_link", "World", "/world"])
        elif kind == "inside_obstacle":
            q = [rng.uniform(x0 + 0.5, x1 - 0.5), rng.uniform(0.0, 0.35), rng.uniform(-0.3, 0.3)]
            start = cv.pose_stamped_to_msg(q, rng.choice(["world", ""]))
        elif kind == "not_equilibrium":
            th = rng.choice([1, -1]) * rng.uniform(0.3, 3.0)
            q = [rng.uniform(x0 + 1.0, x1 - 1.0), rng.uniform(1.5, y1 - 1.0), th]
            start = cv.pose_stamped_to_msg(q, "world")
        elif kind == "goal_outside":
            q = rng.choice([[rng.uniform(x1 + 0.1, x1 + 20), rng.uniform(y0, y1), 0.0],
                            [rng.uniform(x0 - 20, x0 - 0.1), rng.uniform(y0, y1), 0.0],
                            [rng.uniform(x0, x1), rng.uniform(y1 + 0.1, y1 + 20), 0.0]])
            goal = cv.pose_stamped_to_msg(q, "world")
        elif kind == "tolerance_negative":
            tol = -rng.uniform(0.01, 5.0)
        elif kind == "tolerance_nan":
            tol = float("nan")
        if kind in ("inside_obstacle", "not_equilibrium", "goal_outside"):
            with pytest.raises(ValueError):  # the test data is bad by the core's own check
                api.check_request(scenario, cv.pose_stamped_from_msg(start, "world"),
                                  cv.pose_stamped_from_msg(goal, "world"), scenario.goal_radius)
        elif not kind.startswith("tolerance"):
            with pytest.raises(ValueError):
                cv.pose_stamped_from_msg(target, "world")
        out.append((kind, start, goal, tol, rng.choice(["plan", "drone_0/plan"])))
    return out


def test_bad_requests_answered_empty_then_good_request(planner, client, scenario, planned):
    """200 bad requests (NaN/inf, bad quaternions, wrong frame, in an obstacle, no equilibrium, out of
    bounds, bad tolerance): each an empty plan at once with an ERROR status; then a good one succeeds."""
    requests = _bad_requests(scenario)
    statuses = []
    sub = client.node.create_subscription(DiagnosticStatus, f"{NODE}/status", statuses.append,
                                          common.latched_qos(1000))
    client.spin_until(lambda: False, 0.3)
    statuses.clear()
    worst = 0.0
    for kind, start, goal, tol, service in requests:
        t0 = time.monotonic()
        res = client.call(GetPlan, f"{NODE}/{service}", GetPlan.Request(start=start, goal=goal, tolerance=tol),
                          timeout=TIME_LIMIT)
        dt = time.monotonic() - t0
        worst = max(worst, dt)
        assert len(res.plan.poses) == 0, kind
        assert dt < TIME_LIMIT
    assert worst < 2.0, f"slowest rejection {worst:.3f} s"
    client.spin_until(lambda: len(statuses) >= len(requests), 5.0)
    client.node.destroy_subscription(sub)
    rejected = [s for s in statuses if _status_values(s).get("state") == "rejected"]
    assert len(rejected) == len(requests)
    assert all(s.level == DiagnosticStatus.ERROR and _status_values(s)["reason"] for s in rejected)
    reasons = " | ".join(s.message for s in rejected)
    for word in ("non-finite", "norm", "not a rotation about Y", "off the plane", "frame", "overlaps",
                 "equilibrium", "outside the scenario bounds", "tolerance"):
        assert word in reasons, word
    assert planner.alive()
    # a good request (new goal: really planned) afterwards
    goal = scenario.goal - np.array([0.1, 0.0, 0.0])
    path = client.plan("plan", scenario.start, goal, tolerance=0.2)
    assert len(path.poses) > 0
    assert se2.distance(cv.path_from_msg(path)[-1], goal) <= 0.2 + 1e-9


def test_parameters_validated(planner, publisher, client):
    """Parameters are readable; bad values are refused with a reason and the old value stays."""
    got = client.get_params(["scenario", "variant", "planner", "seed", "time_limit", "goal_radius", "frame_id",
                             "record_dir", "waypoint_period"])
    assert str(got.pop("variant")) == VARIANT
    assert got == {"scenario": SCENARIO, "planner": "default", "seed": 0, "time_limit": 60.0, "goal_radius": 0.0,
                   "frame_id": "world", "record_dir": "", "waypoint_period": 0.1}
    bad = [({"time_limit": -1.0}, "time_limit"), ({"time_limit": 0.0}, "time_limit"),
           ({"scenario": "no_such_scenario"}, "no_such_scenario"), ({"variant": "99"}, "99"),
           ({"planner": "fancy"}, "fancy"), ({"frame_id": ""}, "frame_id"), ({"waypoint_period": 0.0}, "waypoint"),
           ({"goal_radius": -0.5}, "goal_radius"), ({"seed": -3}, "seed"), ({"seed": 2**32}, "seed"),
           ({"seed": "three"}, "type")]
    for values, word in bad:
        (res,) = client.set_params(values)
        assert not res.successful and word in res.reason, (values, res.reason)
    assert client.get_params(["time_limit", "scenario"]) == {"time_limit": 60.0, "scenario": SCENARIO}
    (res,) = client.set_params({"seed": 2**32 - 1}, atomic=True)   # the API's and the CLI's whole range
    assert res.successful, res.reason
    (res,) = client.set_params({"seed": 0, "waypoint_period": 0.1}, atomic=True)
    assert res.successful, res.reason
    # the scenario publisher checks its parameters too
    assert str(client.get_params(["variant"], node=PUB)["variant"]) == VARIANT
    for values, word in [({"scenario": "no_such_scenario"}, "no_such_scenario"), ({"frame_id": "a b"}, "frame_id")]:
        (res,) = client.set_params(values, node=PUB)
        assert not res.successful and word in res.reason, (values, res.reason)


def test_record_dir_writes_one_file_per_request(planner, client, scenario, tmp_path):
    """With record_dir set, every planned request leaves one bag folder (cached answers add none)."""
    pytest.importorskip("uav_manip_planner.recorder")
    rec = tmp_path / "runs"
    (res,) = client.set_params({"record_dir": str(rec)})
    assert res.successful, res.reason
    try:
        goals = [scenario.goal + np.array([dx, 0.0, 0.0]) for dx in (-0.3, -0.2, 0.2)]
        for g in goals:
            assert len(client.plan("plan", scenario.start, g).poses) > 0
        assert len(client.plan("drone_0/plan", scenario.start, goals[0]).poses) > 0  # cached: no new file
        files = sorted(rec.glob("*/*.mcap"))
        assert len(files) == len(goals), files
        for f in files:
            assert f.read_bytes()[:8] == b"\x89MCAP0\r\n"
            assert SCENARIO in f.name and f.parent.name == f.stem
            assert sorted(p.name for p in f.parent.iterdir()) == [f.name, "metadata.yaml"]
    finally:
        client.set_params({"record_dir": ""})


def test_the_recorded_status_is_the_published_one(planner, client, scenario, tmp_path):
    """A run's MCAP log records the very status ``~/status`` published for it (level, message, every key
    and value), but for record_file, the log's own path, which only the live status can carry."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    rec = tmp_path / "runs"
    statuses = []
    sub = client.node.create_subscription(DiagnosticStatus, f"{NODE}/status", statuses.append,
                                          common.latched_qos(50))
    (res,) = client.set_params({"record_dir": str(rec)})
    assert res.successful, res.reason
    try:
        goal = scenario.goal + np.array([-0.25, 0.0, 0.0])
        assert len(client.plan("plan", scenario.start, goal).poses) > 0
        (f,) = rec.glob("*/*.mcap")
        # The latched history holds earlier requests' statuses too: this run's is the one naming its log.
        mine = lambda s: _status_values(s).get("record_file") == str(f)  # noqa: E731
        client.spin_until(lambda: any(mine(s) for s in statuses), 5.0)
        live = next(s for s in statuses if mine(s))
        assert _status_values(live)["state"] == "done"
        with open(f, "rb") as fh:
            recorded = [deserialize_message(m.data, DiagnosticStatus)
                        for _, ch, m in make_reader(fh).iter_messages() if ch.topic == f"{NODE}/status"]
        assert len(recorded) == 1
        (r,) = recorded
        assert (r.level, r.name, r.message, r.hardware_id) == (live.level, live.name, live.message, live.hardware_id)
        live_values = _status_values(live)
        assert live_values.pop("record_file") == str(f)
        assert _status_values(r) == live_values
    finally:
        client.node.destroy_subscription(sub)
        client.set_params({"record_dir": ""})


def test_plan_client_executable(ros_env, planner, planned, tmp_path):
    """``plan_client --out`` saves the node's paths for its own scenario variant's start and goal."""
    out = tmp_path / "paths.json"
    proc = subprocess.run([str(ros_env["bin"] / "plan_client"), "--out", str(out)], env=ros_env["env"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    doc = json.loads(out.read_text())
    assert doc["success"] and doc["frame_id"] == "world"
    want = cv.path_from_msg(planned["object"])
    np.testing.assert_allclose([w["pose"] for w in doc["object_path"]], want, atol=1e-12)
    assert len(doc["drone_paths"]["drone_0"]) == len(want)
    assert "waypoints" in proc.stdout
    # given poses, a start in the ground: no plan, exit code 2, the reason printed
    proc = subprocess.run([str(ros_env["bin"] / "plan_client"), "--start", "1.0", "-0.4", "0", "--goal", "4.5",
                           "2.5", "0", "--drones"], env=ros_env["env"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "no plan" in proc.stdout and "start" in proc.stdout
    # --scenario names the poses' world: the node's own says nothing, another one is warned of
    exe = [str(ros_env["bin"] / "plan_client"), "--drones", "--scenario"]
    own = subprocess.run(exe + [SCENARIO, "--variant", VARIANT], env=ros_env["env"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert own.returncode == 0 and "warning" not in own.stderr, own.stdout + own.stderr
    other = subprocess.run(exe + ["square_on_surface", "--variant", "1"], env=ros_env["env"], cwd=tmp_path,
                           capture_output=True, text=True, timeout=60)
    assert "warning" in other.stderr and "square_on_surface variant 1" in other.stderr, other.stderr
    assert f"{SCENARIO} variant {VARIANT}" in other.stderr


def test_busy_node_answers_queues_and_stops_on_sigint(ros_env, client, tmp_path):
    """A long plan runs: parameters are read at once, a second request is refused (queue 0) or queued,
    a duplicate joins the running plan; SIGINT mid-plan exits within 2 s with code 0."""
    node = NodeProcess(ros_env, "planner_node", _planner_args("-r", "__node:=busy_planner", "-p",
                                                              f"scenario:={WALLED}", "-p", "variant:=1"),
                       tmp_path, "busy")
    name = "/busy_planner"
    try:
        client.wait_service(GetPlan, f"{name}/plan")
        statuses = []
        sub = client.node.create_subscription(DiagnosticStatus, f"{name}/status", statuses.append,
                                              common.latched_qos(100))

        def req(start, goal):
            return GetPlan.Request(start=cv.pose_stamped_to_msg(start, "world"),
                                   goal=cv.pose_stamped_to_msg(goal, "world"))

        long_future = client.call_async(GetPlan, f"{name}/plan", req(LONG_START, LONG_GOAL))
        assert client.spin_until(lambda: any(_status_values(s).get("state") == "planning" for s in statuses), 10.0)
        # parameters while planning
        t0 = time.monotonic()
        got = client.get_params(["scenario", "time_limit"], node=name, timeout=5.0)
        assert time.monotonic() - t0 < 1.0 and got["scenario"] == str(WALLED)
        # a bad request while planning: rejected at once
        t0 = time.monotonic()
        bad = client.call(GetPlan, f"{name}/plan", req([float("nan"), 1.0, 0.0], LONG_GOAL), timeout=5.0)
        assert len(bad.plan.poses) == 0 and time.monotonic() - t0 < 1.0
        # queue of 0: a different request is refused at once, with a status
        (res,) = client.set_params({"max_queued_requests": 0}, node=name)
        assert res.successful, res.reason
        t0 = time.monotonic()
        refused = client.call(GetPlan, f"{name}/plan", req(LONG_START, QUICK_GOAL), timeout=5.0)
        assert len(refused.plan.poses) == 0 and time.monotonic() - t0 < 1.0
        assert client.spin_until(lambda: any(_status_values(s).get("state") == "refused" and "busy" in s.message
                                             for s in statuses), 3.0)
        # queue of 4: queued (not answered while the long plan runs); a duplicate of the long one joins it
        client.set_params({"max_queued_requests": 4}, node=name)
        queued = client.call_async(GetPlan, f"{name}/plan", req(LONG_START, QUICK_GOAL))
        dup = client.call_async(GetPlan, f"{name}/drone_0/plan", req(LONG_START, LONG_GOAL))
        assert client.spin_until(lambda: any(_status_values(s).get("state") == "queued" for s in statuses), 3.0)
        client.spin_until(lambda: False, 0.5)  # well into the search
        assert not queued.done() and not dup.done() and not long_future.done()
        assert not any(_status_values(s).get("state") == "done" for s in statuses)
        assert node.alive()
        client.node.destroy_subscription(sub)
        code, dt = node.signal(signal.SIGINT)
        assert code == 0, node.text()
        assert dt < 2.0, f"exit took {dt:.2f} s"
        for f in (long_future, queued, dup):
            f.cancel()
    finally:
        node.stop()


def test_sigterm_mid_plan(ros_env, client, tmp_path):
    """SIGTERM during a long plan: exit code 0 within 2 s."""
    node = NodeProcess(ros_env, "planner_node", _planner_args("-r", "__node:=term_planner", "-p",
                                                              f"scenario:={WALLED}", "-p", "variant:=1"),
                       tmp_path, "term")
    try:
        client.wait_service(GetPlan, "/term_planner/plan")
        future = client.call_async(GetPlan, "/term_planner/plan", GetPlan.Request(
            start=cv.pose_stamped_to_msg(LONG_START, "world"), goal=cv.pose_stamped_to_msg(LONG_GOAL, "")))
        client.spin_until(lambda: False, 1.0)
        assert not future.done() and node.alive()
        code, dt = node.signal(signal.SIGTERM)
        assert code == 0 and dt < 2.0, (code, dt, node.text())
        assert "cancelled" in node.text()
        future.cancel()
    finally:
        node.stop()


def test_scenario_change_rebuilds_drone_interfaces(planner, client):
    """A new scenario (set atomically with its variant) brings its drones' services; a bad pair is refused."""
    (res,) = client.set_params({"scenario": "square_on_surface", "variant": "99"}, atomic=True)
    assert not res.successful and "99" in res.reason
    (res,) = client.set_params({"scenario": "square_on_surface"})  # has no variant 4
    assert not res.successful and "no such variant" in res.reason and "atomically" in res.reason
    (res,) = client.set_params({"scenario": "square_on_surface", "variant": "1"}, atomic=True)
    assert res.successful, res.reason
    try:
        client.wait_service(GetPlan, f"{NODE}/drone_1/plan", timeout=10.0)
        bad = client.plan("drone_1/plan", [0.5, -0.4, 0.0], [4.5, 0.5, 0.0])  # in the ground
        assert len(bad.poses) == 0
    finally:
        (res,) = client.set_params({"scenario": SCENARIO, "variant": VARIANT}, atomic=True)
        assert res.successful, res.reason

    def names():  # servers of the node only (a client of a service makes its name show up graph-wide)
        return {n for n, _ in client.node.get_service_names_and_types_by_node("uav_manip_planner", "/")}

    client.spin_until(lambda: f"{NODE}/drone_1/plan" not in names(), 5.0)
    assert f"{NODE}/drone_1/plan" not in names() and f"{NODE}/drone_0/plan" in names()


def test_recorder_error_is_reported_and_the_answer_kept(ros_env, scenario, tmp_path, monkeypatch):
    """In-process node: a failing recorder gives a WARN status with the error, and the plan is answered."""
    from uav_manip_planner.ros import planner_node
    recorder = pytest.importorskip("uav_manip_planner.recorder")

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(recorder, "record_run", boom)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_env["domain"])
    node = planner_node.PlannerNode(context=ctx, namespace="inproc", parameter_overrides=[
        Parameter("scenario", value=SCENARIO), Parameter("variant", value=VARIANT),
        Parameter("record_dir", value=str(tmp_path / "rec"))])
    seen = []
    publish = node._publish_status

    def spy(level, message, values):
        seen.append((level, message, dict(values)))
        publish(level, message, values)

    monkeypatch.setattr(node, "_publish_status", spy)
    try:
        req = GetPlan.Request(start=cv.pose_stamped_to_msg(scenario.start, "world"),
                              goal=cv.pose_stamped_to_msg(scenario.goal, "world"))
        plan = node.answer(req, timeout=60.0)
        assert len(plan.poses) > 0
        done = [s for s in seen if s[2].get("state") == "done"]
        assert len(done) == 1
        level, message, values = done[0]
        assert level == DiagnosticStatus.WARN and "disk full" in values["record_error"] and "disk full" in message
        assert values["success"] is True
    finally:
        node.stop()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def test_two_drone_paths_follow_the_document(ros_env, monkeypatch):
    """In-process node, api.plan stubbed in the test with a 2-drone document: drone k's service answers
    column k of drone_positions, with the object path's stamps; the second call is not planned again."""
    from types import SimpleNamespace

    from uav_manip_planner.ros import planner_node
    sc = api.load_scenario("square_on_surface", "1")
    assert len(sc.drones) == 2
    n = 6
    poses = [[0.5 + 0.1 * k, 0.5, 0.0] for k in range(n)]
    drones = [[[0.5 + 0.1 * k - 0.4, 1.3], [0.5 + 0.1 * k + 0.4, 1.3 + 0.01 * k]] for k in range(n)]
    doc = {"format": "uav_manip_planner/plan", "request": {"start": poses[0], "goal": poses[-1]},
           "object": {"polygons": [p.tolist() for p in sc.obj.polygons]},
           "drones": [{"name": d.name, "attachment": d.attachment.tolist()} for d in sc.drones],
           "stats": {"planning_time_s": 0.01, "tree_nodes": n},
           "waypoints": [{"object_pose": q, "drone_positions": dp, "thrusts": [[0.0, 9.81]] * 2, "contacts": []}
                         for q, dp in zip(poses, drones)]}
    calls = []

    def fake_plan(scenario, variant, **kwargs):
        calls.append(kwargs)
        return SimpleNamespace(success=True, reason="goal reached", document=doc,
                               tree={"nodes": [{"id": 0, "pose": poses[0], "parent": None}], "path": [0]})

    monkeypatch.setattr(api, "plan", fake_plan)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_env["domain"])
    node = planner_node.PlannerNode(context=ctx, namespace="inproc2", parameter_overrides=[
        Parameter("scenario", value="square_on_surface"), Parameter("variant", value="1")])
    try:
        req = GetPlan.Request(start=cv.pose_stamped_to_msg(sc.start, ""), goal=cv.pose_stamped_to_msg(sc.goal, ""))
        obj = node.answer(req, timeout=60.0)
        d0 = node.answer(req, "drone_0", timeout=60.0)
        d1 = node.answer(req, "drone_1", timeout=60.0)
        assert len(calls) == 1
        np.testing.assert_allclose(cv.path_from_msg(obj), poses, atol=1e-12)
        np.testing.assert_allclose(cv.path_from_msg(d0)[:, :2], [dp[0] for dp in drones], atol=0)
        np.testing.assert_allclose(cv.path_from_msg(d1)[:, :2], [dp[1] for dp in drones], atol=0)
        assert cv.path_stamps_from_msg(obj) == cv.path_stamps_from_msg(d0) == cv.path_stamps_from_msg(d1)
        unknown = node.answer(req, "drone_7", timeout=60.0)
        assert len(unknown.poses) == 0
    finally:
        node.stop()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)



def test_failed_plans_do_not_spoil_later_ones(ros_env, client, tmp_path):
    """One node, fail, succeed, fail, succeed: each answered rightly; a failure's status says "no plan"
    (never a planner error), and ~/object_path carries each answer (empty after a failure)."""
    name = "/walled_planner"
    node = NodeProcess(ros_env, "planner_node", ["--ros-args", "--params-file", str(PARAMS), "-r",
                                                 "__node:=walled_planner", "-p", f"scenario:={WALLED}",
                                                 "-p", "variant:=1", "-p", "time_limit:=1.0"], tmp_path, "walled")
    try:
        client.wait_service(GetPlan, f"{name}/plan")
        statuses, paths = [], []
        subs = [client.node.create_subscription(DiagnosticStatus, f"{name}/status", statuses.append,
                                                common.latched_qos(100)),
                client.node.create_subscription(Path, f"{name}/object_path", paths.append, common.latched_qos())]
        start = (0.5, 0.5, 0.0)
        across, near = (4.5, 0.5, 0.0), (1.2, 0.5, 0.0)
        requests = [(across, False), (near, True), (across + np.array([0.3, 0.0, 0.0]), False),
                    (near + np.array([0.1, 0.0, 0.0]), True)]
        for k, (goal, solvable) in enumerate(requests):
            path = client.plan("plan", start, goal, timeout=30.0, node=name)
            assert (len(path.poses) > 0) == solvable, (k, node.text())
            assert client.spin_until(lambda: sum(_status_values(s).get("state") == "done" for s in statuses) > k,
                                     5.0)
            done = [s for s in statuses if _status_values(s).get("state") == "done"][k]
            v = _status_values(done)
            assert v["success"] == str(solvable), (k, done.message)
            assert ("plan found" if solvable else "no plan") in done.message, done.message
            assert "error" not in done.message, done.message
            assert client.spin_until(lambda: len(paths) > k, 5.0)
            assert len(paths[k].poses) == len(path.poses), k
        assert not any(s.level == DiagnosticStatus.ERROR for s in statuses), [s.message for s in statuses]
        for sub in subs:
            client.node.destroy_subscription(sub)
        assert node.alive()
        assert "severity" not in node.text()
    finally:
        node.stop()
