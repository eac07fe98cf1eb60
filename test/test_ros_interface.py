"""The ROS interface as a ROS user meets it: the interface package, the launch file, package.xml, and a live
planner node whose topics are those of its own recordings.

Built once a session by ``ros_install`` (test/ros_build.py): both packages with colcon from this checkout.
"""
from __future__ import annotations

import ast
import os
import re
import signal
import sys
import time
import types
import xml.etree.ElementTree as ET
from pathlib import Path as FsPath

import numpy as np
import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from nav_msgs.srv import GetPlan  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from ros_build import REPO, NodeProcess  # noqa: E402
from uav_manip_planner import api, messages  # noqa: E402
from uav_manip_planner.ros import conversions as cv  # noqa: E402
from uav_manip_planner.ros.topics import importable, message_class  # noqa: E402

PARAMS = REPO / "config" / "planner.yaml"
SCENARIO, VARIANT = "square_with_single_drone", "4"   # plans in ~0.1 s


class Client:
    """An rclpy node of the test process on the run's domain."""

    def __init__(self, domain: int, name: str = "interface_test_client"):
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.executor = SingleThreadedExecutor(context=self.ctx)
        self.executor.add_node(self.node)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)

    def spin_until(self, cond, timeout):
        end = time.monotonic() + timeout
        while not cond() and time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.02)
        return cond()

    def call(self, srv_type, name, request, timeout=30.0):
        client = self.node.create_client(srv_type, name)
        assert client.wait_for_service(timeout_sec=20.0), f"no service {name}"
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        assert future.done(), f"no answer from {name} in {timeout} s"
        return future.result()


# --------------------------------------------------------------------------- the interface package

def test_interface_package_has_the_srv_and_the_action(ros_env):
    """The built uav_manip_msgs: srv request == action goal, srv response == action result, named error codes."""
    from uav_manip_msgs.action import PlanManipulation as Action
    from uav_manip_msgs.msg import DroneWaypoints
    from uav_manip_msgs.srv import PlanManipulation as Srv

    request = Srv.Request.get_fields_and_field_types()
    assert request == Action.Goal.get_fields_and_field_types()
    assert {"start": "geometry_msgs/PoseStamped", "goal": "geometry_msgs/PoseStamped", "goal_radius": "double",
            "planner": "string", "seed": "int64", "time_limit": "double"}.items() <= request.items()
    response = Srv.Response.get_fields_and_field_types()
    assert response == Action.Result.get_fields_and_field_types()
    assert {"error_code": "uint8", "message": "string", "planning_time": "double", "object_path": "nav_msgs/Path",
            "drone_names": "sequence<string>", "drone_paths": "sequence<nav_msgs/Path>",
            "drone_waypoints": "sequence<uav_manip_msgs/DroneWaypoints>"}.items() <= response.items()
    codes = [getattr(Srv.Response, n) for n in ("SUCCESS", "NO_PLAN", "BAD_REQUEST", "BUSY", "CANCELLED", "INTERNAL")]
    assert codes == [getattr(Action.Result, n) for n in ("SUCCESS", "NO_PLAN", "BAD_REQUEST", "BUSY", "CANCELLED",
                                                        "INTERNAL")]
    assert len(set(codes)) == 6 and Srv.Response.SUCCESS == 0
    assert {"tree_nodes", "sampled_nodes", "min_goal_distance", "elapsed_time"} <= \
        set(Action.Feedback.get_fields_and_field_types())
    empty = Srv.Request()   # an empty request means "the node's parameters"
    assert (empty.seed, empty.planner, empty.time_limit, empty.goal_radius) == (-1, "", 0.0, 0.0)
    assert DroneWaypoints.CABLE_STRAINED != DroneWaypoints.CABLE_LOOSE
    share = ros_env["install"] / "uav_manip_msgs" / "share" / "uav_manip_msgs"
    assert (share / "srv" / "PlanManipulation.srv").is_file()
    assert (share / "action" / "PlanManipulation.action").is_file()


# --------------------------------------------------------------------------- package.xml

#: Third-party modules imported by the package -> the package.xml key that provides them.
IMPORT_KEYS = {
    "numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml", "matplotlib": "python3-matplotlib",
    "proxsuite": "proxsuite", "qpsolvers": "python3-qpsolvers-pip", "mcap": "mcap-ros2-support",
    "mcap_ros2": "mcap-ros2-support", "rclpy": "rclpy", "ament_index_python": "ament_index_python",
    "uav_manip_msgs": "uav_manip_msgs", "builtin_interfaces": "builtin_interfaces",
    "rcl_interfaces": "rcl_interfaces", "std_msgs": "std_msgs", "geometry_msgs": "geometry_msgs",
    "nav_msgs": "nav_msgs", "visualization_msgs": "visualization_msgs", "diagnostic_msgs": "diagnostic_msgs",
    "trajectory_msgs": "trajectory_msgs", "tf2_msgs": "tf2_msgs",
}
#: Modules without a rosdep key: docs/ros.md installs them with pip.
PIP_ONLY = {"pymunk", "daqp", "foxglove", "ray"}


def _imports(folder: FsPath):
    """Top-level names of every absolute import under folder."""
    out = set()
    for py in folder.rglob("*.py"):
        for node in ast.walk(ast.parse(py.read_text())):
            if isinstance(node, ast.Import):
                out |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                out.add(node.module.split(".")[0])
    return out


def test_package_xml_declares_every_dependency():
    """Every third-party module the package imports is declared (rosdep key), or is pip-only and in docs/ros.md."""
    root = ET.parse(REPO / "package.xml").getroot()
    declared = {e.text for e in root if e.tag in ("exec_depend", "depend", "test_depend")}
    assert root.find("license").text == "BSD-3-Clause" and root.find("license").get("file") == "LICENSE"
    assert "BSD 3-Clause License" in (REPO / "LICENSE").read_text()
    third_party = _imports(REPO / "uav_manip_planner") - set(sys.stdlib_module_names) - {"uav_manip_planner"}
    unknown = third_party - set(IMPORT_KEYS) - PIP_ONLY
    assert not unknown, f"imports without a package.xml key in this test's table: {sorted(unknown)}"
    missing = {m: IMPORT_KEYS[m] for m in third_party & set(IMPORT_KEYS) if IMPORT_KEYS[m] not in declared}
    assert not missing, f"package.xml does not declare {missing}"
    assert {"launch", "launch_ros"} <= declared   # the launch file's
    assert {"python3-pytest", "python3-rosbags-pip", "python3-websockets"} <= declared  # the tests'
    ros_md = (REPO / "docs" / "ros.md").read_text()
    pip_names = {"pymunk": "pymunk", "daqp": "daqp", "foxglove": "foxglove-sdk", "ray": "ray"}
    for module in third_party & PIP_ONLY:
        assert re.search(rf"pip install[^\n]*\b{re.escape(pip_names[module])}\b", ros_md), module
    msgs = ET.parse(REPO / "uav_manip_msgs" / "package.xml").getroot()
    assert {e.text for e in msgs if e.tag == "depend"} == {"geometry_msgs", "nav_msgs", "action_msgs"}
    assert msgs.find("member_of_group").text == "rosidl_interface_packages"


# --------------------------------------------------------------------------- the launch file

def _stub_launch_modules(monkeypatch):
    """Minimal stand-ins for launch and launch_ros (no wheels on the index) recording what a launch file builds."""
    class Record:
        def __init__(self, *args, **kwargs):
            self.args, self.kwargs = args, kwargs

    mods = {}
    for name, attrs in {"launch": ["LaunchDescription"], "launch.actions": ["DeclareLaunchArgument"],
                        "launch.substitutions": ["LaunchConfiguration", "PathJoinSubstitution"],
                        "launch_ros": [], "launch_ros.actions": ["Node"],
                        "launch_ros.parameter_descriptions": ["ParameterValue"],
                        "launch_ros.substitutions": ["FindPackageShare"]}.items():
        mod = types.ModuleType(name)
        for attr in attrs:
            setattr(mod, attr, type(attr, (Record,), {}))
        mods[name] = mod
        monkeypatch.setitem(sys.modules, name, mod)
    return mods


def _resolve(value, install: FsPath):
    """A stub substitution as the text launch would give (LaunchConfiguration -> its name in braces)."""
    kind = type(value).__name__
    if kind == "PathJoinSubstitution":
        return os.path.join(*[_resolve(v, install) for v in value.args[0]])
    if kind == "FindPackageShare":
        return str(install / value.args[0] / "share" / value.args[0])
    if kind == "LaunchConfiguration":
        return "{" + value.args[0] + "}"
    if kind == "ParameterValue":
        assert value.kwargs.get("value_type") is str   # variant "1" stays a string, record_dir "" too
        return _resolve(value.args[0], install)
    return value


def test_launch_file_starts_the_installed_nodes_with_the_installed_config(ros_install, monkeypatch):
    """launch/planner.launch.py is installed and names installed executables, the installed planner.yaml and the
    arguments scenario, variant, record_dir (launch itself has no wheel here: its classes are stubbed)."""
    launch_file = ros_install / "uav_manip_planner" / "share" / "uav_manip_planner" / "launch" / "planner.launch.py"
    assert launch_file.is_file()
    _stub_launch_modules(monkeypatch)
    namespace: dict = {}
    exec(compile(launch_file.read_text(), str(launch_file), "exec"), namespace)  # noqa: S102 - our own file
    description = namespace["generate_launch_description"]()
    entities = description.args[0]
    args = {e.args[0]: e.kwargs.get("default_value") for e in entities if type(e).__name__ == "DeclareLaunchArgument"}
    assert args == {"scenario": "square_on_surface", "variant": "1", "record_dir": ""}
    nodes = {e.kwargs["executable"]: e.kwargs for e in entities if type(e).__name__ == "Node"}
    assert set(nodes) == {"planner_node", "scenario_publisher"}
    config = yaml.safe_load(PARAMS.read_text())
    for exe, kw in nodes.items():
        assert kw["package"] == "uav_manip_planner"
        assert (ros_install / "uav_manip_planner" / "lib" / "uav_manip_planner" / exe).is_file()
        params = [_resolve(p, ros_install) if not isinstance(p, dict) else {k: _resolve(v, ros_install)
                                                                             for k, v in p.items()}
                  for p in kw["parameters"]]
        assert FsPath(params[0]).is_file() and params[0].endswith("share/uav_manip_planner/config/planner.yaml")
        assert kw["name"] in config   # the parameter file has a section for the node's name
        overrides = {k: v for p in params[1:] for k, v in p.items()}
        want = {"scenario": "{scenario}", "variant": "{variant}"}
        if exe == "planner_node":
            want["record_dir"] = "{record_dir}"
        assert overrides == want


def test_every_scenario_file_is_installed(ros_install):
    """colcon installs every scenario file of the source tree, each suite in its own folder (a node started
    from the install finds the worlds beyond the report by name as the command line does)."""
    src = REPO / "scenarios"
    share = ros_install / "uav_manip_planner" / "share" / "uav_manip_planner" / "scenarios"
    want = sorted(str(p.relative_to(src)) for p in src.rglob("*.yaml"))
    assert any(w.startswith("worlds/") for w in want)
    assert sorted(str(p.relative_to(share)) for p in share.rglob("*.yaml")) == want


# --------------------------------------------------------------------------- live topics == recorded topics

def test_live_topics_equal_the_topics_of_the_nodes_recording(ros_env, tmp_path):
    """A planner node (frame_id map, waypoint_period 0.2 s for untimed plans, record_dir) publishes the topics,
    types and stamps of the bag it records; the per-waypoint topics are played at their stamps (the waypoints'
    times); the recording carries real stamps."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    rec = tmp_path / "runs"
    node = NodeProcess(ros_env, "planner_node", [
        "--ros-args", "--params-file", str(PARAMS), "-p", f"scenario:={SCENARIO}", "-p", f"variant:={VARIANT}",
        "-p", "frame_id:=map", "-p", "waypoint_period:=0.2", "-p", f"record_dir:={rec}",
        "-r", "__node:=live_planner"], tmp_path, "live_planner")
    client = Client(ros_env["domain"])
    fqn = "/live_planner"
    try:
        sc = api.load_scenario(SCENARIO, VARIANT)
        poses = []
        client.node.create_subscription(message_class(messages.POSE_STAMPED), f"{fqn}/object_pose",
                                        poses.append, 10)
        before = time.time_ns()
        req = GetPlan.Request(start=cv.pose_stamped_to_msg(sc.start, "map"),
                              goal=cv.pose_stamped_to_msg(sc.goal, "map"))
        path = client.call(GetPlan, f"{fqn}/plan", req).plan
        after = time.time_ns()
        n = len(path.poses)
        assert n > 1 and path.header.frame_id == "map"
        stamps = cv.path_stamps_from_msg(path)
        # timed plans: the stamps advance by the waypoints' times (the API's plan, config's seed 0)
        times = [w["time"] for w in api.plan(SCENARIO, VARIANT, seed=0).document["waypoints"]]
        assert len(times) == n
        assert before <= stamps[0] <= after
        assert all(abs((b - a) - 1e9 * (t1 - t0)) <= 2 for a, b, t0, t1 in zip(stamps, stamps[1:], times, times[1:]))
        # the live node's publishers (names and types) ...
        wanted = {t.topic: t.schema for t in messages.topics_of({"drones": [{"name": d.name} for d in sc.drones]},
                                                                 fqn)}
        live = {}

        def graph_complete():
            live.clear()
            for name, kinds in client.node.get_publisher_names_and_types_by_node("live_planner", "/"):
                live[name] = kinds[0]
            return all(t in live for t in wanted if importable(wanted[t]))
        assert client.spin_until(graph_complete, 10.0), (sorted(live), node.text())
        # the node's own topics: not ROS's (/rosout, /parameter_events) nor an action's (<name>/_action/...)
        live = {t: k for t, k in live.items() if t not in ("/rosout", "/parameter_events") and "/_action/" not in t}
        # ... are the recording's channels (types not installed here, tf2_msgs, are recorded but not published)
        (bag,) = list(rec.iterdir())
        (mcap_file,) = list(bag.glob("*.mcap"))
        assert (bag / "metadata.yaml").is_file()
        with open(mcap_file, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            recorded = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
            decoded = [(c.topic, m.log_time, ros) for _, c, m, ros in reader.iter_decoded_messages()]
        assert recorded == wanted
        # the folder is a bag rosbags opens (from metadata.yaml) and reads every message of
        from rosbags.rosbag2 import Reader
        from rosbags.typesys import Stores, get_typestore
        store = get_typestore(Stores.ROS2_JAZZY)
        with Reader(bag) as reader:
            assert reader.message_count == len(decoded)
            assert sum(1 for c, _, raw in reader.messages() if store.deserialize_cdr(raw, c.msgtype)) == len(decoded)
        assert live == {t: k for t, k in wanted.items() if importable(k)}
        if not importable(messages.TF_MESSAGE):
            assert messages.TOPIC_TF in recorded and messages.TOPIC_TF not in live
        # the same stamps live and recorded, in the node's frame
        (rec_path,) = [ros for topic, _, ros in decoded if topic == f"{fqn}/object_path"]
        assert cv.path_stamps_from_msg(rec_path) == stamps
        np.testing.assert_allclose(cv.path_from_msg(rec_path, "map"), cv.path_from_msg(path, "map"), atol=0)
        rec_poses = [(t, ros) for topic, t, ros in decoded if topic == f"{fqn}/object_pose"]
        assert [t for t, _ in rec_poses] == stamps
        assert all(ros.header.frame_id == "map" for _, ros in rec_poses)
        tf = [ros for topic, _, ros in decoded if topic == messages.TOPIC_TF]
        assert len(tf) == n and all({t.child_frame_id for t in m.transforms} == {"object", sc.drones[0].name}
                                    for m in tf)
        # the per-waypoint topics are played live at their stamps
        assert client.spin_until(lambda: len(poses) >= n, 5.0 + (stamps[-1] - stamps[0]) / 1e9), len(poses)
        assert [cv.time_to_ns(p.header.stamp) for p in poses[:n]] == stamps
    finally:
        client.close()
        code, dt = node.signal(signal.SIGINT)
        node.stop()
    assert code == 0, node.text()
