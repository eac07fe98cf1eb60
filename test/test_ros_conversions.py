"""uav_manip_planner.ros.conversions: plane <-> ROS messages (no ROS graph needed)."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("geometry_msgs.msg")

from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion  # noqa: E402
from visualization_msgs.msg import Marker  # noqa: E402

from uav_manip_planner import frames  # noqa: E402
from uav_manip_planner.ros import conversions as cv  # noqa: E402


def _rotate(q, v):
    """Rotate 3-vector v by unit quaternion q = (x, y, z, w)."""
    x, y, z, w = q
    u = np.array([x, y, z])
    v = np.asarray(v, float)
    return 2.0 * u.dot(v) * u + (w * w - u.dot(u)) * v + 2.0 * w * np.cross(u, v)


def test_point_round_trip():
    rng = np.random.default_rng(1)
    for p in rng.uniform(-100, 100, size=(50, 2)):
        msg = cv.point_to_msg(p)
        assert msg.y == 0.0 and msg.x == p[0] and msg.z == p[1]
        np.testing.assert_array_equal(cv.point_from_msg(msg), p)


def test_pose_round_trip_and_convention():
    rng = np.random.default_rng(2)
    poses = np.column_stack([rng.uniform(-5, 5, 200), rng.uniform(-5, 5, 200), rng.uniform(-math.pi, math.pi, 200)])
    poses = np.vstack([poses, [[0, 0, -math.pi], [1, 2, 0.0], [0, 0, math.pi - 1e-12], [0, 0, 1e-12]]])
    for q in poses:
        msg = cv.pose_to_msg(q)
        back = cv.pose_from_msg(msg)
        np.testing.assert_allclose(back[:2], q[:2], atol=0, rtol=0)
        assert abs(frames.wrap_angle(back[2] - q[2])) < 1e-12
        assert -math.pi <= back[2] < math.pi
        # the body x axis turns counter-clockwise in the plane: 3D x towards 3D z (= plane y)
        quat = (msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w)
        np.testing.assert_allclose(_rotate(quat, [1, 0, 0]), [math.cos(q[2]), 0, math.sin(q[2])], atol=1e-12)
        np.testing.assert_allclose(_rotate(quat, [0, 1, 0]), [0, 1, 0], atol=1e-12)


def test_negated_quaternion_is_the_same_angle():
    msg = cv.pose_to_msg([0.0, 0.0, 0.7])
    o = msg.orientation
    neg = Quaternion(x=-o.x, y=-o.y, z=-o.z, w=-o.w)
    assert abs(cv.angle_from_msg(neg) - 0.7) < 1e-12


def _pose(x=0.0, y3=0.0, z=0.0, q=(0.0, 0.0, 0.0, 1.0)):
    return Pose(position=Point(x=x, y=y3, z=z), orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))


s = math.sqrt(0.5)


@pytest.mark.parametrize("pose, words", [
    (_pose(x=float("nan")), "non-finite"),
    (_pose(z=float("inf")), "non-finite"),
    (_pose(x=-float("inf")), "non-finite"),
    (_pose(y3=0.3), "off the plane"),
    (_pose(q=(0.0, float("nan"), 0.0, 1.0)), "non-finite"),
    (_pose(q=(0.0, 0.0, 0.0, float("inf"))), "non-finite"),
    (_pose(q=(0.0, 0.0, 0.0, 0.0)), "norm"),
    (_pose(q=(0.0, 0.0, 0.0, 2.0)), "norm"),
    (_pose(q=(0.0, 0.5, 0.0, 0.5)), "norm"),
    (_pose(q=(0.0, 0.0, s, s)), "not a rotation about Y"),
    (_pose(q=(s, 0.0, 0.0, s)), "not a rotation about Y"),
    (_pose(q=(0.01, s, 0.0, s)), "norm|not a rotation about Y"),
])
def test_bad_poses_are_rejected_with_reason(pose, words):
    with pytest.raises(ValueError, match=words):
        cv.pose_from_msg(pose, what="start")
    try:
        cv.pose_from_msg(pose, what="start")
    except ValueError as exc:
        assert str(exc).startswith("start")


def test_frame_check():
    ps = cv.pose_stamped_to_msg([1.0, 2.0, 0.5], "world", 5)
    np.testing.assert_allclose(cv.pose_stamped_from_msg(ps, "world"), [1.0, 2.0, 0.5], atol=1e-12)
    ps.header.frame_id = ""
    np.testing.assert_allclose(cv.pose_stamped_from_msg(ps, "world"), [1.0, 2.0, 0.5], atol=1e-12)
    ps.header.frame_id = "map"
    with pytest.raises(ValueError, match="frame 'map', expected 'world'"):
        cv.pose_stamped_from_msg(ps, "world", "goal")
    assert isinstance(ps, PoseStamped)


def test_paths_share_stamps_and_round_trip():
    rng = np.random.default_rng(3)
    poses = np.column_stack([rng.uniform(-1, 1, (7, 2)), rng.uniform(-3, 3, 7)])
    drone = rng.uniform(-1, 1, (7, 2))
    t0 = 1_700_000_000 * 10**9 + 123
    obj = cv.object_path_to_msg(poses, "world", t0, 0.1)
    dr = cv.points_path_to_msg(drone, "world", t0, 0.1)
    assert obj.header.frame_id == dr.header.frame_id == "world"
    so, sd = cv.path_stamps_from_msg(obj), cv.path_stamps_from_msg(dr)
    assert so == sd
    assert so[0] == t0 and all(b - a == 100_000_000 for a, b in zip(so, so[1:]))
    back = cv.path_from_msg(obj, "world")
    np.testing.assert_allclose(back[:, :2], poses[:, :2], atol=0)
    np.testing.assert_allclose(np.vectorize(frames.wrap_angle)(back[:, 2] - poses[:, 2]), 0, atol=1e-12)
    np.testing.assert_allclose(cv.path_from_msg(dr)[:, :2], drone, atol=0)
    np.testing.assert_allclose(cv.path_from_msg(dr)[:, 2], 0, atol=0)
    assert cv.time_to_ns(cv.time_msg(t0)) == t0
    assert len(cv.object_path_to_msg(np.zeros((0, 3)), "world", 0, 0.1).poses) == 0


def test_polygon_round_trip_and_body_to_world():
    v = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.5], [0.0, 0.5]])
    msg = cv.polygon_stamped_to_msg(v, "world", 0)
    assert [p.y for p in msg.polygon.points] == [0.0] * 4
    np.testing.assert_allclose(cv.polygon_from_msg(msg), v, atol=1e-7)
    w = cv.body_to_world([1.0, 2.0, math.pi / 2], np.array([[1.0, 0.0], [0.0, 1.0]]))
    np.testing.assert_allclose(w, [[1.0, 3.0], [0.0, 2.0]], atol=1e-12)


def test_markers_from_the_shared_builder():
    """The nodes' markers are messages.py's dicts as rclpy messages: same namespaces, colours, points."""
    from uav_manip_planner import messages
    from uav_manip_planner.ros.topics import from_dict

    shapes = [SimpleNamespace(name="ground", friction=0.5, vertices=np.array([[-2, -1], [2, -1], [2, 0], [-2, 0.0]])),
              SimpleNamespace(name="ice", friction=0.05, vertices=np.array([[3, 0], [4, 0], [4, 1.0]]))]
    arr = from_dict(messages.MARKER_ARRAY, messages.environment_markers(shapes, "map", 7))
    assert arr.markers[0].action == Marker.DELETEALL
    labels = [m.text for m in arr.markers if m.type == Marker.TEXT_VIEW_FACING]
    assert labels == ["ground mu=0.50", "ice mu=0.05"]
    fills = [m for m in arr.markers if m.type == Marker.TRIANGLE_LIST]
    assert len(fills[0].points) == 6 and len(fills[1].points) == 3
    assert (fills[0].color.r, fills[0].color.b) != (fills[1].color.r, fills[1].color.b)
    assert all(m.header.frame_id == "map" and m.header.stamp.nanosec == 7 for m in arr.markers)
    assert all(p.y == 0.0 for m in arr.markers for p in m.points)

    square = [[[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]]
    doc = {"object": {"polygons": square},
           "drones": [{"name": "drone_0", "attachment": [0.0, 0.1], "cable_length": 1.0}],
           "waypoints": [{"object_pose": [0.1 * k, 0.1, 0.0], "drone_positions": [[0.1 * k, 1.1]]}
                         for k in range(11)]}
    pm = from_dict(messages.MARKER_ARRAY, messages.plan_markers(doc, "world", 0))
    assert {m.ns for m in pm.markers} == {"", "plan/object_track", "plan/object", "plan/drone_track",
                                          "plan/drone_label"}
    track = next(m for m in pm.markers if m.ns == "plan/drone_track")
    assert [(p.x, p.z) for p in track.points] == [pytest.approx((0.1 * k, 1.1)) for k in range(11)]
    outline = next(m for m in pm.markers if m.ns == "plan/object")
    assert len(outline.points) == 2 * 4 * 11   # four edges of the square at every waypoint
    assert len(from_dict(messages.MARKER_ARRAY, messages.plan_markers({}, "world", 0)).markers) == 1

    tree = {"nodes": [{"id": 0, "pose": [0, 0, 0], "parent": None}, {"id": 1, "pose": [1, 0, 0], "parent": 0},
                      {"id": 2, "pose": [1, 1, 0], "parent": 1}], "path": [0, 1, 2]}
    tm = from_dict(messages.MARKER_ARRAY, messages.tree_markers(tree, "world", 0))
    edges = next(m for m in tm.markers if m.ns == "tree/edges")
    assert len(edges.points) == 4
    assert len(next(m for m in tm.markers if m.ns == "tree/nodes").points) == 3


def test_every_plan_message_converts_to_rclpy():
    """Each message of a run turns into its rclpy type with the same content (the trajectory too)."""
    import sys
    from pathlib import Path

    from uav_manip_planner import messages
    from uav_manip_planner.ros.topics import importable, to_ros

    sys.path.insert(0, str(Path(__file__).parent))
    from recorder_fixtures import handmade_document

    doc = handmade_document()
    msgs = messages.plan_messages(doc, None, step_s=0.2, frame_id="map", start_ns=5 * 10**9)
    converted = [(m, to_ros(m)) for m in msgs if importable(m.schema)]
    assert {m.schema for m, _ in converted} >= {messages.PATH, messages.MULTI_DOF_TRAJECTORY, messages.MARKER_ARRAY}
    for m, ros in converted:
        assert type(ros).__name__ == m.schema.split("/")[-1]
    traj = next(ros for m, ros in converted if m.schema == messages.MULTI_DOF_TRAJECTORY)
    assert list(traj.joint_names) == [d["name"] for d in doc["drones"]]
    assert [p.time_from_start.nanosec + p.time_from_start.sec * 10**9 for p in traj.points] == \
        [k * 200_000_000 for k in range(len(doc["waypoints"]))]
    for p, wp in zip(traj.points, doc["waypoints"]):
        got = [(t.translation.x, t.translation.y, t.translation.z) for t in p.transforms]
        assert got == [pytest.approx(frames.point_to_3d(x)) for x in wp["drone_positions"]]
    path = next(ros for m, ros in converted if m.topic == messages.topic(messages.OBJECT_PATH))
    np.testing.assert_allclose(cv.path_from_msg(path, "map")[:, :2], [wp["object_pose"][:2] for wp in doc["waypoints"]],
                               atol=1e-12)
    assert cv.path_stamps_from_msg(path) == [5 * 10**9 + k * 200_000_000 for k in range(len(doc["waypoints"]))]


def test_names_and_parameter_checks():
    from uav_manip_planner.ros import common
    assert common.topic_token("drone_0") == "drone_0"
    assert common.topic_token("left wall-2") == "left_wall_2"
    assert common.topic_token("2nd") == "_2nd"
    assert common.unique_tokens(["a b", "a-b", "c"]) == ["a_b", "a_b_", "c"]
    assert common.variant_str(4) == "4" and common.variant_str("2-on-surface") == "2-on-surface"
    assert common.variant_str(3.0) == "3"
    with pytest.raises(ValueError):
        common.variant_str(True)
    common.check_frame_id("world")
    common.check_frame_id("robot_1/base")
    for bad in ("", "/world", "a b", "1map"):
        with pytest.raises(ValueError, match="frame_id"):
            common.check_frame_id(bad)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="time_limit"):
            common.check_positive("time_limit", bad)
    common.check_record_dir("")
    with pytest.raises(ValueError, match="not a directory"):
        common.check_record_dir(__file__)
    q = common.latched_qos(3)
    assert q.depth == 3 and q.durability.name == "TRANSIENT_LOCAL"


def test_describe_request_is_exact():
    from nav_msgs.srv import GetPlan
    a = GetPlan.Request(start=cv.pose_stamped_to_msg([0.1, 0.2, 0.3], "world"),
                        goal=cv.pose_stamped_to_msg([1, 2, 3], ""), tolerance=0.2)
    b = GetPlan.Request(start=cv.pose_stamped_to_msg([0.1, 0.2, 0.3 + 1e-15], "world"),
                        goal=cv.pose_stamped_to_msg([1, 2, 3], ""), tolerance=0.2)
    assert cv.describe_request(a) == cv.describe_request(a) != cv.describe_request(b)
    assert "'world'" in cv.describe_request(a) and "nan" in cv.describe_request(
        GetPlan.Request(tolerance=float("nan")))


def test_describe_request_reads_the_tolerance_as_the_wire_does():
    """The client's request holds the tolerance as a Python float (0.2), the node's as the float32 it
    crossed the wire as (0.20000000298...): both describe alike, so a client finds its status."""
    from nav_msgs.srv import GetPlan
    start, goal = cv.pose_stamped_to_msg([0.5, 0.5, 0.0], "world"), cv.pose_stamped_to_msg([1.5, 0.5, -1.5708], "world")
    sent = GetPlan.Request(start=start, goal=goal, tolerance=0.2)
    received = GetPlan.Request(start=start, goal=goal, tolerance=float(np.float32(0.2)))
    assert cv.describe_request(sent) == cv.describe_request(received)
    assert cv.describe_request(sent) != cv.describe_request(GetPlan.Request(start=start, goal=goal, tolerance=0.25))


def test_float32_tolerance_read_as_its_decimal():
    from uav_manip_planner.ros.planner_node import _tolerance
    assert _tolerance(float(np.float32(0.2))) == 0.2
    assert _tolerance(float(np.float32(0.15))) == 0.15
    assert _tolerance(0.0) == 0.0 and math.isnan(_tolerance(float("nan")))
