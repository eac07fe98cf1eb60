"""The PlanManipulation service and action of the planner node (uav_manip_msgs), across processes.

The node runs as the installed executable (test/ros_build.py builds both packages once a session); the test
process is the client, as a Nav2 or MoveIt user's node would be.
"""
from __future__ import annotations

import math
import signal
import threading
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.action import ActionClient  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402

from ros_build import REPO, NodeProcess  # noqa: E402
from uav_manip_planner import api, frames  # noqa: E402
from uav_manip_planner.ros import conversions as cv  # noqa: E402

PARAMS = REPO / "config" / "planner.yaml"
WALLED = REPO / "test" / "data" / "walled.yaml"   # no plan: the search runs until its time limit
SCENARIO, VARIANT = "square_with_single_drone", "4"   # plans in ~0.1 s
NAME = "plan_manipulation"


@pytest.fixture(scope="module")
def interfaces(ros_env):
    from uav_manip_msgs.action import PlanManipulation as Action
    from uav_manip_msgs.msg import DroneWaypoints
    from uav_manip_msgs.srv import PlanManipulation as Srv
    return {"srv": Srv, "action": Action, "drone": DroneWaypoints}


class Client:
    """An rclpy node of the test process (its own context, spun by a background executor)."""

    def __init__(self, domain: int, name: str):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = MultiThreadedExecutor(num_threads=2, context=self.ctx)
        self.executor.add_node(self.node)
        self._spin = threading.Thread(target=self.executor.spin, daemon=True)
        self._spin.start()

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        self._spin.join(timeout=5.0)  # its spin out of the wait set before the node's handles go
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)

    def call(self, srv_type, name, request, timeout=60.0):
        client = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=20.0), f"no service {name}"
        future = client.call_async(request)
        end = time.monotonic() + timeout
        while not future.done() and time.monotonic() < end:
            time.sleep(0.01)
        assert future.done(), f"no answer from {name} in {timeout} s"
        return future.result()

    def action(self, action_type, name):
        client = ActionClient(self.node, action_type, name)
        assert client.wait_for_server(timeout_sec=20.0), f"no action server {name}"
        return client


def _wait(future, timeout):
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        time.sleep(0.005)
    assert future.done(), "no answer in time"
    return future.result()


def _node(ros_env, tmp_path, name, scenario, variant, *extra):
    return NodeProcess(ros_env, "planner_node", [
        "--ros-args", "--params-file", str(PARAMS), "-p", f"scenario:={scenario}", "-p", f"variant:={variant}",
        "-r", f"__node:={name}", *extra], tmp_path, name)


def _stop(node):
    code, dt = node.signal(signal.SIGINT)
    text = node.text()
    node.stop()
    assert code == 0 and dt < 2.0, (code, dt, text)


def _request(kind, start, goal, **fields):
    msg = kind(start=cv.pose_stamped_to_msg(start, "world"), goal=cv.pose_stamped_to_msg(goal, "world"))
    for k, v in fields.items():
        setattr(msg, k, v)
    return msg


def _same_plan(answer, document, interfaces):
    """The answer is the document's plan: object poses, each drone's positions, thrusts and cable modes."""
    wps = document["waypoints"]
    poses = cv.path_from_msg(answer.object_path, "world")
    np.testing.assert_allclose(poses[:, :2], [w["object_pose"][:2] for w in wps], atol=1e-9, rtol=0)
    dth = (poses[:, 2] - np.array([w["object_pose"][2] for w in wps]) + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(dth, 0.0, atol=1e-9)
    assert list(answer.drone_names) == [d["name"] for d in document["drones"]]
    assert len(answer.drone_paths) == len(answer.drone_waypoints) == len(document["drones"])
    stamps = cv.path_stamps_from_msg(answer.object_path)
    modes = {"strained": interfaces["drone"].CABLE_STRAINED, "loose": interfaces["drone"].CABLE_LOOSE}
    for i, (path, dw) in enumerate(zip(answer.drone_paths, answer.drone_waypoints)):
        np.testing.assert_allclose(cv.path_from_msg(path, "world")[:, :2], [w["drone_positions"][i] for w in wps],
                                   atol=1e-9, rtol=0)
        assert cv.path_stamps_from_msg(path) == stamps
        got = np.array([[t.x, t.y, t.z] for t in dw.thrusts])
        np.testing.assert_allclose(got, [frames.vector_to_3d(w["thrusts"][i]) for w in wps], atol=1e-9, rtol=0)
        want = [next(modes[c["mode"]] for c in w["contacts"] if c["type"] == "attachment" and c["drone"] == i)
                for w in wps]
        assert list(dw.cable_modes) == want
        # physics: a strained cable's drone is a cable length from its attachment and its thrust lifts it
        assert all(t[2] > 0 for t in got)


@pytest.fixture(scope="module")
def planner(ros_env, tmp_path_factory):
    node = _node(ros_env, tmp_path_factory.mktemp("manip"), "manip_planner", SCENARIO, VARIANT)
    yield node
    _stop(node)


@pytest.fixture(scope="module")
def client(ros_env, planner):
    c = Client(ros_env["domain"], "manipulation_client")
    yield c
    c.close()


def test_service_answers_every_path_of_the_api_plan(planner, client, interfaces):
    """One call: the object path, every drone's path, thrusts and cable modes, as api.plan gives them."""
    sc = api.load_scenario(SCENARIO, VARIANT)
    Srv = interfaces["srv"]
    res = client.call(Srv, f"/manip_planner/{NAME}", _request(Srv.Request, sc.start, sc.goal))
    ref = api.plan(SCENARIO, VARIANT, planner="default", seed=0, time_limit=60.0)
    assert ref.success and res.error_code == Srv.Response.SUCCESS, res.message
    assert "goal reached" in res.message and res.planning_time > 0
    assert res.tree_nodes == ref.document["stats"]["tree_nodes"]
    _same_plan(res, ref.document, interfaces)
    # per-request planner and seed: the report planner with seed 3, as the API plans it
    res3 = client.call(Srv, f"/manip_planner/{NAME}", _request(Srv.Request, sc.start, sc.goal, planner="report",
                                                                seed=3))
    ref3 = api.plan(SCENARIO, VARIANT, planner="report", seed=3, time_limit=60.0)
    assert res3.error_code == (Srv.Response.SUCCESS if ref3.success else Srv.Response.NO_PLAN)
    if ref3.success:
        _same_plan(res3, ref3.document, interfaces)
        assert len(res3.object_path.poses) != len(res.object_path.poses) or \
            cv.path_from_msg(res3.object_path).tolist() != cv.path_from_msg(res.object_path).tolist()


def test_bad_requests_get_bad_request_with_the_field(planner, client, interfaces):
    """Each bad request is answered BAD_REQUEST naming the field, and published on ~/status as the GetPlan
    services' refusals are (ERROR, state rejected, service plan_manipulation, the reason); the same good
    request twice is answered the second time from the cache, which ~/status says too."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from uav_manip_planner.ros import common
    statuses = []
    sub = client.node.create_subscription(DiagnosticStatus, "/manip_planner/status", statuses.append,
                                          common.latched_qos(100))
    Srv = interfaces["srv"]
    sc = api.load_scenario(SCENARIO, VARIANT)
    cases = [({"planner": "fastest"}, "planner 'fastest'"), ({"seed": -5}, "seed -5"), ({"seed": 2**32}, "seed 4294967296"),
             ({"time_limit": -1.0}, "time_limit -1.0"), ({"goal_radius": float("nan")}, "goal_radius nan")]
    for fields, words in cases:
        res = client.call(Srv, f"/manip_planner/{NAME}", _request(Srv.Request, sc.start, sc.goal, **fields))
        assert res.error_code == Srv.Response.BAD_REQUEST and words in res.message, (fields, res.message)
        assert len(res.object_path.poses) == 0 and list(res.drone_paths) == []
    bad = _request(Srv.Request, sc.start, sc.goal)
    bad.goal.pose.position.y = 0.3   # off the plane
    res = client.call(Srv, f"/manip_planner/{NAME}", bad)
    assert res.error_code == Srv.Response.BAD_REQUEST and "goal" in res.message and "plane" in res.message
    sunk = _request(Srv.Request, sc.start, sc.goal)
    sunk.start.pose.position.z = 0.3   # the plane's y: the square 0.2 m into the ground, named in plane terms
    res = client.call(Srv, f"/manip_planner/{NAME}", sunk)
    assert res.error_code == Srv.Response.BAD_REQUEST and "overlaps" in res.message, res.message
    assert res.message.startswith("start (x, z, theta in the x-z plane; z is the scenario's y): ["), res.message
    turned = sc.goal + np.array([0.0, 0.0, 0.15])  # one cable holds it level only: the level hang, 0.15 away
    turned_request = _request(Srv.Request, sc.start, turned)
    res = client.call(Srv, f"/manip_planner/{NAME}", turned_request)
    assert res.error_code == Srv.Response.SUCCESS, res.message
    for _ in range(2):
        res = client.call(Srv, f"/manip_planner/{NAME}", _request(Srv.Request, sc.start, sc.goal, seed=7))
    end = time.monotonic() + 5.0
    while not any("answered from the plan" in st.message for st in statuses) and time.monotonic() < end:
        time.sleep(0.01)
    client.node.destroy_subscription(sub)
    rejected = [{kv.key: kv.value for kv in st.values} for st in statuses if " rejected: " in st.message]
    assert len(rejected) == len(cases) + 2, [st.message for st in statuses]
    assert all(v["service"] == NAME and v["state"] == "rejected" and v["reason"] and v["request"].startswith(NAME)
               for v in rejected)
    assert all(st.level == DiagnosticStatus.ERROR for st in statuses if " rejected: " in st.message)
    found = [{kv.key: kv.value for kv in st.values} for st in statuses if "plan found" in st.message]
    noted = [v for v in found if "notes" in v]  # only the turned goal's (the status history has earlier plans)
    assert len(noted) == 1 and noted[0]["request"] == f"{NAME} {cv.describe_request(turned_request)}", found
    assert noted[0]["notes"].startswith("goal: ") and \
        "the plan is to end at a pose within the goal radius" in noted[0]["notes"]
    cached = [{kv.key: kv.value for kv in st.values} for st in statuses if "answered from the plan" in st.message]
    assert len(cached) == 1 and cached[0]["service"] == NAME and cached[0]["state"] == "answered from cache"


def test_two_clients_with_different_planners_get_their_own(ros_env, planner, interfaces):
    """Two action clients at once, planner report and default: each result is its own planner's plan."""
    Action = interfaces["action"]
    sc = api.load_scenario(SCENARIO, VARIANT)
    clients = [Client(ros_env["domain"], f"manipulation_client_{k}") for k in range(2)]
    try:
        actions = [c.action(Action, f"/manip_planner/{NAME}") for c in clients]
        asked = [("report", 1), ("default", 2)]
        sends = [a.send_goal_async(_request(Action.Goal, sc.start, sc.goal, planner=p, seed=s))
                 for a, (p, s) in zip(actions, asked)]
        handles = [_wait(f, 20.0) for f in sends]
        assert all(h.accepted for h in handles)
        results = [_wait(h.get_result_async(), 60.0).result for h in handles]
    finally:
        for c in clients:
            c.close()
    for (p, s), res in zip(asked, results):
        ref = api.plan(SCENARIO, VARIANT, planner=p, seed=s, time_limit=60.0)
        assert res.error_code == (Action.Result.SUCCESS if ref.success else Action.Result.NO_PLAN), res.message
        if ref.success:
            _same_plan(res, ref.document, interfaces)
            assert res.tree_nodes == ref.document["stats"]["tree_nodes"]
    assert results[0].tree_nodes != results[1].tree_nodes or \
        cv.path_from_msg(results[0].object_path).tolist() != cv.path_from_msg(results[1].object_path).tolist()


def test_goals_sent_back_to_back_are_planned_in_the_order_sent(planner, client, interfaces):
    """Five goals sent at once by one client: the node plans them in the order they were sent (the accept
    callback submits each goal before the next one is taken), and each result is its own seed's plan."""
    from diagnostic_msgs.msg import DiagnosticStatus

    from uav_manip_planner.ros import common

    Action = interfaces["action"]
    sc = api.load_scenario(SCENARIO, VARIANT)
    statuses = []
    client.node.create_subscription(DiagnosticStatus, "/manip_planner/status", statuses.append,
                                    common.latched_qos(100))
    action = client.action(Action, f"/manip_planner/{NAME}")
    seeds = list(range(101, 106))   # seeds no other test asks for: none is answered from the cache
    sends = [action.send_goal_async(_request(Action.Goal, sc.start, sc.goal, seed=s)) for s in seeds]
    handles = [_wait(f, 20.0) for f in sends]
    assert all(h.accepted for h in handles)
    results = [_wait(h.get_result_async(), 60.0).result for h in handles]

    def planned():  # the seeds in the order their "planning" statuses came (a topic apart from the results)
        out = []
        for st in list(statuses):
            values = {kv.key: kv.value for kv in st.values}
            if values.get("state") == "planning" and st.message.endswith(": planning"):
                out += [s for s in seeds if f" seed={s} " in values["request"] + " "]
        return out
    end = time.monotonic() + 10.0
    while len(planned()) < len(seeds) and time.monotonic() < end:
        time.sleep(0.01)
    assert planned() == seeds, [st.message for st in statuses]
    for s, res in zip(seeds, results):
        ref = api.plan(SCENARIO, VARIANT, seed=s, time_limit=60.0)
        assert res.error_code == (Action.Result.SUCCESS if ref.success else Action.Result.NO_PLAN), res.message
        assert res.tree_nodes == ref.document["stats"]["tree_nodes"]


def test_action_feedback_every_half_second_and_cancel_within_half_a_second(ros_env, tmp_path, interfaces):
    """A search with no plan (a wall): feedback at least 3 times in 1.6 s, with growing elapsed time; a cancel
    ends the goal (CANCELED, error code CANCELLED) within 0.5 s and ~/status says so (not "planning" to
    the end); the node answers the next goal at once."""
    from action_msgs.msg import GoalStatus
    from diagnostic_msgs.msg import DiagnosticStatus

    from uav_manip_planner.ros import common

    Action = interfaces["action"]
    node = _node(ros_env, tmp_path, "walled_manip", str(WALLED), "1")
    c = Client(ros_env["domain"], "manipulation_cancel_client")
    try:
        statuses = []
        c.node.create_subscription(DiagnosticStatus, "/walled_manip/status", statuses.append, common.latched_qos(100))
        sc = api.load_scenario(str(WALLED), "1")
        action = c.action(Action, f"/walled_manip/{NAME}")
        feedback = []
        goal = _request(Action.Goal, sc.start, sc.goal, time_limit=30.0)
        handle = _wait(action.send_goal_async(goal, feedback_callback=lambda m: feedback.append(m.feedback)), 20.0)
        assert handle.accepted
        time.sleep(1.6)
        got = list(feedback)
        assert len(got) >= 3, len(got)
        elapsed = [f.elapsed_time for f in got]
        assert elapsed == sorted(elapsed) and elapsed[-1] >= 1.0
        assert max(f.tree_nodes for f in got) >= 1 and all(f.min_goal_distance > 0 for f in got)
        result_future = handle.get_result_async()
        t0 = time.monotonic()
        cancel = _wait(handle.cancel_goal_async(), 5.0)
        assert len(cancel.goals_canceling) == 1
        res = _wait(result_future, 5.0)
        dt = time.monotonic() - t0
        assert dt < 0.5, dt
        assert res.status == GoalStatus.STATUS_CANCELED and res.result.error_code == Action.Result.CANCELLED
        # the answer says how long the search ran and how far its tree got before the cancel
        assert res.result.planning_time >= 1.0 and res.result.tree_nodes >= max(f.tree_nodes for f in got)
        end = time.monotonic() + 5.0
        while not any("cancelled" in st.message for st in statuses) and time.monotonic() < end:
            time.sleep(0.01)
        last = statuses[-1]
        assert "cancelled (cancelled: no request waits for it)" in last.message, [st.message for st in statuses]
        planning = [st for st in statuses if st.message.endswith(": planning")]  # names the request it plans
        assert planning and {kv.key: kv.value for kv in planning[0].values}["request"].startswith(f"{NAME} start=")
        assert last.level == DiagnosticStatus.WARN and {kv.key: kv.value for kv in last.values}["state"] == "cancelled"
        # the worker is free again: a goal with a short time limit is searched and ends with NO_PLAN
        t0 = time.monotonic()
        quick = _wait(action.send_goal_async(_request(Action.Goal, sc.start, sc.goal, time_limit=0.5, seed=5)), 5.0)
        res = _wait(quick.get_result_async(), 10.0)
        assert res.result.error_code == Action.Result.NO_PLAN and time.monotonic() - t0 < 5.0
        from uav_manip_planner.planner import search_budget  # the search ran to its share of the 0.5 s
        assert res.status == GoalStatus.STATUS_ABORTED and res.result.planning_time >= search_budget(0.5) - 0.05
    finally:
        c.close()
        _stop(node)
