"""Every ROS message of a planning run, built once, as plain dicts: one set of topics for the node and the logs.

The planner node publishes these messages (``ros/topics.py`` turns each dict
into its rclpy message through the same CDR bytes), the recorder writes them
into each run's MCAP and the live view sends them to Foxglove: same topic
names, types, marker namespaces and colours everywhere (DESIGN.md, "ROS 2
interface" and "MCAP log of a run"). No rclpy here.

Topics (``P`` is the planner node's fully qualified name, ``/uav_manip_planner``
unless remapped; ``<drone>`` a drone name made a ROS name token):

===========================  ===================================  ================
topic                        type                                  when
===========================  ===================================  ================
``P/environment_markers``    visualization_msgs/MarkerArray        latched
``P/object_path``            nav_msgs/Path                         latched
``P/<drone>/path``           nav_msgs/Path                         latched
``P/drone_trajectory``       trajectory_msgs/MultiDOFJointTrajectory  latched
``P/plan_markers``           visualization_msgs/MarkerArray        latched
``P/tree_markers``           visualization_msgs/MarkerArray        latched
``P/status``                 diagnostic_msgs/DiagnosticStatus      latched
``/tf_static``               tf2_msgs/TFMessage                    latched
``P/object_pose``            geometry_msgs/PoseStamped             per waypoint
``P/state_markers``          visualization_msgs/MarkerArray        per waypoint
``P/<drone>/thrust``         geometry_msgs/Vector3Stamped          per waypoint
``P/<drone>/thrust_norm``    std_msgs/Float64                      per waypoint
``/tf``                      tf2_msgs/TFMessage                    per waypoint
===========================  ===================================  ================

Time: latched messages are stamped ``start_ns``; waypoint k at ``start_ns +
time_k`` where ``time_k`` is the waypoint's ``"time"`` (s from the first
waypoint) or, without one, ``k * step_s``.

TF: ``/tf`` carries ``frame_id -> object`` (the object's body frame: the
plane pose through frames.py) and ``frame_id -> <drone>`` (each drone's
position, no rotation) at every waypoint; ``/tf_static`` carries
``object -> <drone>_attachment`` (each cable's attachment point in the body
frame) and ``frame_id -> start``, ``frame_id -> goal`` (the request's poses).
"""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import frames, se2

# --------------------------------------------------------------------------------------------
# Names
# --------------------------------------------------------------------------------------------

DEFAULT_START_NS = 1_000_000_000
"""Log time of the first message (and of waypoint 0) when no start is given: 1 s after the epoch."""

DEFAULT_FRAME_ID = "world"
DEFAULT_PREFIX = "/uav_manip_planner"
"""Topic prefix: the planner node's fully qualified name."""

OBJECT_FRAME = "object"

MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
PATH = "nav_msgs/msg/Path"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"
FLOAT64 = "std_msgs/msg/Float64"
DIAGNOSTIC_STATUS = "diagnostic_msgs/msg/DiagnosticStatus"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
MULTI_DOF_TRAJECTORY = "trajectory_msgs/msg/MultiDOFJointTrajectory"

# leaves of the topic names below the prefix
ENVIRONMENT = "environment_markers"
OBJECT_PATH = "object_path"
DRONE_TRAJECTORY = "drone_trajectory"
PLAN_MARKERS = "plan_markers"
TREE_MARKERS = "tree_markers"
STATUS = "status"
OBJECT_POSE = "object_pose"
STATE_MARKERS = "state_markers"
TOPIC_TF = "/tf"
TOPIC_TF_STATIC = "/tf_static"

# visualization_msgs/Marker types and actions
ARROW, CUBE, SPHERE, CYLINDER, LINE_STRIP, LINE_LIST = 0, 1, 2, 3, 4, 5
SPHERE_LIST, POINTS, TEXT_VIEW_FACING, TRIANGLE_LIST = 7, 8, 9, 11
ADD, DELETEALL = 0, 3

# diagnostic_msgs/DiagnosticStatus levels
DIAG_OK, DIAG_WARN, DIAG_ERROR = 0, 1, 2

# Drawing sizes (m) and scales
LINE_WIDTH = 0.02
CABLE_WIDTH = 0.015
DRONE_DIAMETER = 0.18
TEXT_HEIGHT = 0.12
FORCE_ARROW_PER_WEIGHT = 0.6   # arrow length (m) of a force equal to the object's weight
DASH_LENGTH = 0.06             # loose cables are drawn dashed
BEHIND = 0.01                  # environment fill drawn this far behind the plane (+Y, away from a -Y camera)


class MessageError(ValueError):
    """A plan document or tree the messages cannot be built from; the message says why."""


@dataclass(frozen=True)
class OutMessage:
    """One message to publish, log or send: its topic, ROS type, log time (ns) and content.

    ``message`` is a plain dict/list tree with the field names of the ROS type,
    as ``mcap_ros2``'s CDR encoder takes it.
    """

    topic: str
    schema: str
    time_ns: int
    message: Dict[str, Any]


@dataclass(frozen=True)
class TopicInfo:
    """A topic: its ROS type and whether it is latched (transient local, depth 1)."""

    topic: str
    schema: str
    latched: bool


def name_token(name: str) -> str:
    """A scenario name (drone, shape) -> a valid ROS name token: other characters become '_'."""
    tok = re.sub(r"[^A-Za-z0-9_]", "_", str(name)) or "_"
    if tok[0].isdigit():
        tok = "_" + tok
    return tok


def drone_tokens(names: Sequence[str]) -> List[str]:
    """Drone names -> distinct ROS name tokens (:func:`name_token`; a repeated token gets '_' appended)."""
    out: List[str] = []
    for name in names:
        tok = name_token(name)
        while tok in out:
            tok += "_"
        out.append(tok)
    return out


def topic(leaf: str, prefix: str = DEFAULT_PREFIX) -> str:
    """``prefix/leaf``."""
    return prefix.rstrip("/") + "/" + leaf


def drone_topic(token: str, leaf: str, prefix: str = DEFAULT_PREFIX) -> str:
    """``prefix/<drone token>/leaf``."""
    return topic(f"{token}/{leaf}", prefix)


def _drone_names(document: Optional[Dict[str, Any]]) -> List[str]:
    return [str(d["name"]) for d in (document or {}).get("drones", [])]


def topics_of(document: Optional[Dict[str, Any]], prefix: str = DEFAULT_PREFIX) -> List[TopicInfo]:
    """Every topic of a run (the drone topics need the document's drones; None: the others)."""
    tokens = drone_tokens(_drone_names(document))
    topics = [TopicInfo(topic(ENVIRONMENT, prefix), MARKER_ARRAY, True),
              TopicInfo(topic(OBJECT_PATH, prefix), PATH, True)]
    topics += [TopicInfo(drone_topic(t, "path", prefix), PATH, True) for t in tokens]
    topics += [
        TopicInfo(topic(DRONE_TRAJECTORY, prefix), MULTI_DOF_TRAJECTORY, True),
        TopicInfo(topic(PLAN_MARKERS, prefix), MARKER_ARRAY, True),
        TopicInfo(topic(TREE_MARKERS, prefix), MARKER_ARRAY, True),
        TopicInfo(topic(STATUS, prefix), DIAGNOSTIC_STATUS, True),
        TopicInfo(TOPIC_TF_STATIC, TF_MESSAGE, True),
        TopicInfo(topic(OBJECT_POSE, prefix), POSE_STAMPED, False),
        TopicInfo(topic(STATE_MARKERS, prefix), MARKER_ARRAY, False),
    ]
    for t in tokens:
        topics.append(TopicInfo(drone_topic(t, "thrust", prefix), VECTOR3_STAMPED, False))
        topics.append(TopicInfo(drone_topic(t, "thrust_norm", prefix), FLOAT64, False))
    topics.append(TopicInfo(TOPIC_TF, TF_MESSAGE, False))
    return topics


# --------------------------------------------------------------------------------------------
# Small message helpers
# --------------------------------------------------------------------------------------------

def stamp(time_ns: int) -> Dict[str, int]:
    """builtin_interfaces/Time of a time in ns."""
    t = int(time_ns)
    return {"sec": t // 1_000_000_000, "nanosec": t % 1_000_000_000}


def duration(time_ns: int) -> Dict[str, int]:
    """builtin_interfaces/Duration of a non-negative time in ns."""
    return stamp(time_ns)


def header(frame_id: str, time_ns: int) -> Dict[str, Any]:
    return {"stamp": stamp(time_ns), "frame_id": frame_id}


def point(p3: Sequence[float]) -> Dict[str, float]:
    return {"x": float(p3[0]), "y": float(p3[1]), "z": float(p3[2])}


def plane_point(p: Sequence[float]) -> Dict[str, float]:
    """geometry_msgs/Point of a plane point (frames.py convention)."""
    return point(frames.point_to_3d(p))


def _quaternion(q: Sequence[float]) -> Dict[str, float]:
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


IDENTITY_ROTATION = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
IDENTITY_POSE = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": IDENTITY_ROTATION}


def plane_pose(q: Sequence[float]) -> Dict[str, Any]:
    """geometry_msgs/Pose of a plane pose (x, y, theta), or of a point (x, y) with no rotation."""
    if len(q) < 3:
        return {"position": plane_point(q), "orientation": dict(IDENTITY_ROTATION)}
    pos, quat = frames.pose_to_3d(q)
    return {"position": point(pos), "orientation": _quaternion(quat)}


def plane_transform(q: Sequence[float]) -> Dict[str, Any]:
    """geometry_msgs/Transform of a plane pose (x, y, theta) or point (x, y)."""
    pose = plane_pose(q)
    return {"translation": pose["position"], "rotation": pose["orientation"]}


def rgba(r: float, g: float, b: float, a: float = 1.0) -> Dict[str, float]:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def friction_color(mu: float, alpha: float = 0.85) -> Dict[str, float]:
    """Colour of a surface by its friction: light blue (mu 0, slippery) to brick red (mu >= 1)."""
    t = min(max(float(mu), 0.0), 1.0)
    low, high = np.array([0.55, 0.75, 0.95]), np.array([0.75, 0.25, 0.15])
    c = (1.0 - t) * low + t * high
    return rgba(c[0], c[1], c[2], alpha)


START_COLOR = rgba(0.2, 0.4, 0.9, 0.9)
GOAL_COLOR = rgba(0.1, 0.7, 0.2, 0.9)
OBJECT_FILL = rgba(0.85, 0.85, 0.6, 0.9)
OBJECT_OUTLINE = rgba(0.3, 0.3, 0.1)
OBJECT_TRACK = rgba(0.69, 0.48, 0.0, 0.9)
DRONE_COLOR = rgba(0.2, 0.3, 0.8)
TREE_EDGES = rgba(0.45, 0.45, 0.45, 0.7)
TREE_NODES = rgba(0.3, 0.3, 0.3, 0.9)
TREE_PATH = rgba(0.1, 0.7, 0.2, 0.9)
TEXT_COLOR = rgba(0.05, 0.05, 0.05)

MODE_COLORS = {
    "fixed": rgba(0.1, 0.6, 0.1),
    "left-slide": rgba(0.9, 0.5, 0.0),
    "right-slide": rgba(0.9, 0.5, 0.0),
    "separate": rgba(0.5, 0.5, 0.5),
    "strained": rgba(0.1, 0.1, 0.1),
    "loose": rgba(0.8, 0.2, 0.6),
}


def marker(frame_id: str, time_ns: int, ns: str, mid: int, mtype: int, *,
           pose: Optional[Dict[str, Any]] = None, scale: Sequence[float] = (1.0, 1.0, 1.0),
           color: Optional[Dict[str, float]] = None, points: Optional[List[Dict[str, float]]] = None,
           text: str = "") -> Dict[str, Any]:
    """A visualization_msgs/Marker dict with every field the renderers use set explicitly."""
    return {
        "header": header(frame_id, time_ns),
        "ns": ns,
        "id": int(mid),
        "type": int(mtype),
        "action": ADD,
        "pose": pose if pose is not None else IDENTITY_POSE,
        "scale": {"x": float(scale[0]), "y": float(scale[1]), "z": float(scale[2])},
        "color": color if color is not None else rgba(1.0, 1.0, 1.0),
        "lifetime": {"sec": 0, "nanosec": 0},
        "frame_locked": False,
        "points": points if points is not None else [],
        "colors": [],
        "text": text,
        "mesh_resource": "",
        "mesh_use_embedded_materials": False,
    }


def delete_all(frame_id: str, time_ns: int) -> Dict[str, Any]:
    """A DELETEALL marker: put first in a MarkerArray so it replaces the topic's previous markers."""
    m = marker(frame_id, time_ns, "", 0, ARROW)
    m["action"] = DELETEALL
    return m


def text_marker(frame_id: str, time_ns: int, ns: str, mid: int, at: Sequence[float], text: str,
                color: Dict[str, float] = TEXT_COLOR, height: float = TEXT_HEIGHT) -> Dict[str, Any]:
    """TEXT_VIEW_FACING at a plane point."""
    return marker(frame_id, time_ns, ns, mid, TEXT_VIEW_FACING, pose=plane_pose((at[0], at[1])),
                  scale=(0.0, 0.0, height), color=color, text=text)


def _polygon_markers(polygon: np.ndarray, frame_id: str, time_ns: int, ns: str, mid: int,
                     fill: Dict[str, float], outline: Dict[str, float],
                     pose: Optional[Dict[str, Any]] = None) -> List[Dict[str, Any]]:
    """A convex polygon as a TRIANGLE_LIST fill (fan, ``ns/fill``) and a closed LINE_STRIP outline (``ns``).

    Vertices are put counter-clockwise so the triangles face a camera on -Y.
    """
    poly = np.asarray(polygon, dtype=float)
    x, y = poly[:, 0], poly[:, 1]
    if float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) < 0.0:
        poly = poly[::-1]
    pts = [plane_point(v) for v in poly]
    tris: List[Dict[str, float]] = []
    for i in range(1, len(pts) - 1):
        tris += [pts[0], pts[i], pts[i + 1]]
    return [marker(frame_id, time_ns, ns + "/fill", mid, TRIANGLE_LIST, pose=pose, color=fill, points=tris),
            marker(frame_id, time_ns, ns, mid, LINE_STRIP, pose=pose, scale=(LINE_WIDTH, 0.0, 0.0),
                   color=outline, points=pts + [pts[0]])]


def _arr(x: Any, shape_tail: Tuple[int, ...] = ()) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if shape_tail and (a.ndim < 1 or a.shape[-len(shape_tail):] != shape_tail):
        raise MessageError(f"expected an array of shape (..., {shape_tail}), got {a.shape}")
    return a


def _dashed(a: np.ndarray, b: np.ndarray, dash: float = DASH_LENGTH) -> List[Dict[str, float]]:
    """LINE_LIST points of a dashed segment a -> b (plane points)."""
    length = float(np.linalg.norm(b - a))
    n = max(1, int(length / (2.0 * dash)))
    pts: List[Dict[str, float]] = []
    for i in range(n):
        t0, t1 = (2 * i) / (2 * n), (2 * i + 1) / (2 * n)
        pts += [plane_point(a + t0 * (b - a)), plane_point(a + t1 * (b - a))]
    return pts


def _field(item: Any, name: str) -> Any:
    """A field of a plan-document dict or of a scenario dataclass."""
    return item[name] if isinstance(item, dict) else getattr(item, name)


def body_to_world(q: Sequence[float], points: Any) -> np.ndarray:
    """Body-frame plane points (k, 2) -> world frame at object pose q (se2.pose_to_matrix, (3.1))."""
    g = se2.pose_to_matrix(np.asarray(q, dtype=float))
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return pts @ g[:2, :2].T + g[:2, 2]


# --------------------------------------------------------------------------------------------
# The scene: environment, start and goal, drones
# --------------------------------------------------------------------------------------------

def object_outline_markers(polygons: Sequence[Any], q: Sequence[float], label: str, color: Dict[str, float],
                           frame_id: str, time_ns: int) -> List[Dict[str, Any]]:
    """The object's body-frame polygons outlined at pose q (namespace ``label``) and a text ``label``."""
    out = []
    for j, poly in enumerate(polygons):
        pts = [plane_point(v) for v in _arr(poly, (2,))]
        out.append(marker(frame_id, time_ns, label, j, LINE_STRIP, pose=plane_pose(q),
                          scale=(LINE_WIDTH * 0.7, 0.0, 0.0), color=color, points=pts + [pts[0]]))
    out.append(text_marker(frame_id, time_ns, label + "/label", 0, q, label, color))
    return out


def environment_markers(environment: Sequence[Any], frame_id: str, time_ns: int,
                        object_polygons: Optional[Sequence[Any]] = None,
                        start: Optional[Sequence[float]] = None,
                        goal: Optional[Sequence[float]] = None,
                        goal_radius: Optional[float] = None) -> Dict[str, Any]:
    """visualization_msgs/MarkerArray of the environment polygons (and the request's start and goal).

    Each shape: a fill coloured by its friction (``environment/fill``), an
    outline (``environment``) and a label ``name mu=...``
    (``environment/label``). With ``object_polygons`` and ``start``/``goal``,
    the object's outline at the start (``start``, blue) and goal (``goal``,
    green) poses, and the goal radius (position part) as a circle
    (``goal/radius``). ``environment`` items are the plan document's dicts
    (name, friction, vertices) or objects with those attributes
    (scenario.EnvironmentShape).
    """
    markers = [delete_all(frame_id, time_ns)]
    behind = {"position": {"x": 0.0, "y": BEHIND, "z": 0.0}, "orientation": IDENTITY_ROTATION}
    for i, shape in enumerate(environment):
        name, mu = _field(shape, "name"), float(_field(shape, "friction"))
        verts = _arr(_field(shape, "vertices"), (2,))
        markers += _polygon_markers(verts, frame_id, time_ns, "environment", i,
                                    friction_color(mu), rgba(0.2, 0.2, 0.2), pose=behind)
        markers.append(text_marker(frame_id, time_ns, "environment/label", i, np.mean(verts, axis=0),
                                   f"{name} mu={mu:.2f}"))
    if object_polygons is not None:
        for label, q, col in (("start", start, START_COLOR), ("goal", goal, GOAL_COLOR)):
            if q is not None:
                markers += object_outline_markers(object_polygons, q, label, col, frame_id, time_ns)
        if goal is not None and goal_radius:
            ring = [plane_point((goal[0] + goal_radius * math.cos(a), goal[1] + goal_radius * math.sin(a)))
                    for a in np.linspace(0.0, 2.0 * math.pi, 49)]
            markers.append(marker(frame_id, time_ns, "goal/radius", 0, LINE_STRIP,
                                  scale=(LINE_WIDTH * 0.5, 0.0, 0.0), color=GOAL_COLOR, points=ring))
    return {"markers": markers}


def drone_markers_at(positions: Sequence[Sequence[float]], names: Sequence[str], frame_id: str, time_ns: int,
                     labels: Optional[Sequence[str]] = None) -> List[Dict[str, Any]]:
    """Drones as spheres (``drones``) with their names (``drones/label``), at plane positions."""
    out = []
    for i, p in enumerate(positions):
        out.append(marker(frame_id, time_ns, "drones", i, SPHERE, pose=plane_pose((p[0], p[1])),
                          scale=(DRONE_DIAMETER,) * 3, color=DRONE_COLOR))
        out.append(text_marker(frame_id, time_ns, "drones/label", i, (p[0], p[1] + DRONE_DIAMETER),
                               (labels or names)[i], DRONE_COLOR))
    return out


def cable_marker(i: int, a: np.ndarray, p: np.ndarray, mode: str, frame_id: str, time_ns: int) -> List[Dict[str, Any]]:
    """Cable i from attachment a to drone p: strained solid dark, loose dashed magenta; labelled with its mode."""
    color = MODE_COLORS.get(mode, MODE_COLORS["strained"])
    if mode == "loose":
        line = marker(frame_id, time_ns, "cables", i, LINE_LIST, scale=(CABLE_WIDTH, 0.0, 0.0), color=color,
                      points=_dashed(a, p))
    else:
        line = marker(frame_id, time_ns, "cables", i, LINE_LIST, scale=(CABLE_WIDTH * 1.5, 0.0, 0.0), color=color,
                      points=[plane_point(a), plane_point(p)])
    mid = 0.5 * (a + p)
    return [line, text_marker(frame_id, time_ns, "cables/label", i, (mid[0] + 0.08, mid[1]), mode, color,
                              TEXT_HEIGHT * 0.8)]


def scenario_drone_markers(scenario: Any, frame_id: str, time_ns: int) -> Dict[str, Any]:
    """The scenario's drones drawn a cable length straight above their attachments at the start pose.

    A schematic of the set-up (the planned positions are the planner's
    paths): drones, their labels with max thrust and cable length, and the
    cables (strained style).
    """
    markers = [delete_all(frame_id, time_ns)]
    drones = list(scenario.drones)
    attach = [body_to_world(scenario.start, d.attachment)[0] for d in drones]
    above = [a + np.array([0.0, float(d.cable_length)]) for a, d in zip(attach, drones)]
    labels = [f"{d.name} (max {float(d.max_thrust):.3g} N, cable {float(d.cable_length):.3g} m)" for d in drones]
    markers += drone_markers_at(above, [d.name for d in drones], frame_id, time_ns, labels)
    for i, (a, p) in enumerate(zip(attach, above)):
        markers += cable_marker(i, a, p, "strained", frame_id, time_ns)
    return {"markers": markers}


def start_goal_markers(scenario: Any, frame_id: str, time_ns: int) -> Dict[str, Any]:
    """The object's outline at the scenario's start and goal poses (namespaces ``start`` and ``goal``)."""
    polys = list(scenario.obj.polygons)
    return {"markers": [delete_all(frame_id, time_ns)]
            + object_outline_markers(polys, scenario.start, "start", START_COLOR, frame_id, time_ns)
            + object_outline_markers(polys, scenario.goal, "goal", GOAL_COLOR, frame_id, time_ns)}


# --------------------------------------------------------------------------------------------
# Paths, status, trajectory, TF
# --------------------------------------------------------------------------------------------

def path_message(poses: Sequence[Sequence[float]], frame_id: str, time_ns: int,
                 times_ns: Sequence[int]) -> Dict[str, Any]:
    """nav_msgs/Path of plane poses (x, y, theta) or points (x, y) (orientation identity)."""
    return {"header": header(frame_id, time_ns),
            "poses": [{"header": header(frame_id, t), "pose": plane_pose(q)} for q, t in zip(poses, times_ns)]}


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)
    if value is None or isinstance(value, (list, tuple, dict, bool)):
        return json.dumps(value)
    return str(value)


def status_message(document: Dict[str, Any], name: str = "uav_manip_planner: plan",
                   values: Optional[Dict[str, Any]] = None) -> Dict[str, Any]:
    """diagnostic_msgs/DiagnosticStatus of a run: level OK on success, ERROR otherwise.

    ``values``: more key/values after those of the document (success,
    reason, scenario, variant, waypoints, stats.*, request.*).
    """
    success = bool(document.get("success", False))
    pairs = [("success", str(success).lower()), ("reason", str(document.get("reason", ""))),
             ("scenario", str(document.get("scenario", ""))), ("variant", str(document.get("variant", ""))),
             ("waypoints", str(len(document.get("waypoints", []))))]
    pairs += [(f"stats.{k}", _fmt(v)) for k, v in (document.get("stats") or {}).items()]
    pairs += [(f"request.{k}", _fmt(v)) for k, v in (document.get("request") or {}).items()]
    pairs += [(str(k), _fmt(v)) for k, v in (values or {}).items()]
    return {
        "level": DIAG_OK if success else DIAG_ERROR,
        "name": name,
        "message": str(document.get("reason", "")),
        "hardware_id": f"{document.get('scenario', '')}/{document.get('variant', '')}",
        "values": [{"key": k, "value": v} for k, v in pairs],
    }


def transform_stamped(parent: str, child: str, time_ns: int, q: Sequence[float]) -> Dict[str, Any]:
    """geometry_msgs/TransformStamped parent -> child of a plane pose or point."""
    return {"header": header(parent, time_ns), "child_frame_id": child, "transform": plane_transform(q)}


def tf_message(document: Dict[str, Any], k: int, frame_id: str, time_ns: int) -> Dict[str, Any]:
    """tf2_msgs/TFMessage of waypoint k: ``frame_id -> object`` and ``frame_id -> <drone>`` for every drone."""
    wp = document["waypoints"][k]
    tokens = drone_tokens(_drone_names(document))
    transforms = [transform_stamped(frame_id, OBJECT_FRAME, time_ns, _arr(wp["object_pose"], (3,)))]
    positions = _arr(wp["drone_positions"], (2,)) if tokens else []
    for tok, p in zip(tokens, positions):
        transforms.append(transform_stamped(frame_id, tok, time_ns, p))
    return {"transforms": transforms}


def tf_static_message(document: Dict[str, Any], frame_id: str, time_ns: int) -> Dict[str, Any]:
    """tf2_msgs/TFMessage of the static frames: each cable's attachment on the object, the request's start and goal."""
    tokens = drone_tokens(_drone_names(document))
    transforms = [transform_stamped(OBJECT_FRAME, f"{tok}_attachment", time_ns, _arr(d["attachment"], (2,)))
                  for tok, d in zip(tokens, document.get("drones", []))]
    request = document.get("request") or {}
    for key in ("start", "goal"):
        if request.get(key) is not None:
            transforms.append(transform_stamped(frame_id, key, time_ns, _arr(request[key], (3,))))
    return {"transforms": transforms}


def trajectory_message(document: Dict[str, Any], frame_id: str, start_ns: int,
                       times_ns: Sequence[int]) -> Dict[str, Any]:
    """trajectory_msgs/MultiDOFJointTrajectory of the drones: a joint per drone, a point per waypoint.

    Point k holds each drone's position (no rotation) and its
    ``time_from_start`` (waypoint k's time); velocities and accelerations are
    left empty (the plan is quasi-static: the planner gives no rates).
    """
    names = _drone_names(document)
    points = []
    for wp, t in zip(document.get("waypoints", []), times_ns):
        positions = _arr(wp["drone_positions"], (2,)) if names else []
        points.append({"transforms": [plane_transform(p) for p in positions], "velocities": [],
                       "accelerations": [], "time_from_start": duration(int(t) - int(start_ns))})
    return {"header": header(frame_id, start_ns), "joint_names": names, "points": points}


# --------------------------------------------------------------------------------------------
# Markers of a plan and of a tree
# --------------------------------------------------------------------------------------------

def state_markers(document: Dict[str, Any], k: int, frame_id: str, time_ns: int) -> Dict[str, Any]:
    """visualization_msgs/MarkerArray of waypoint k.

    DELETEALL first (the array replaces the previous waypoint's), the object
    polygon(s) at the waypoint pose, drones as spheres, cables from attachment
    to drone (strained: solid dark; loose: dashed magenta), thrust arrows at the
    drones, environment contact forces as arrows coloured by mode, and text
    labels with each contact's mode; the waypoint label says "quasi-dynamic"
    where the forces set the object moving (plan version 2).
    """
    wp = document["waypoints"][k]
    q = _arr(wp["object_pose"], (3,))
    drones = document.get("drones", [])
    obj = document.get("object", {})
    gravity = float(document.get("gravity", 9.81))
    weight = max(float(obj.get("mass", 1.0)) * gravity, 1e-9)
    per_newton = FORCE_ARROW_PER_WEIGHT / weight
    markers = [delete_all(frame_id, time_ns)]
    pose = plane_pose(q)
    for j, poly in enumerate(obj.get("polygons", [])):
        markers += _polygon_markers(_arr(poly, (2,)), frame_id, time_ns, "object", j, OBJECT_FILL, OBJECT_OUTLINE,
                                    pose=pose)
    n_wp = len(document["waypoints"])
    markers.append(text_marker(frame_id, time_ns, "object/label", 0, (q[0], q[1] + 0.1),
                               f"waypoint {k + 1}/{n_wp}" + (" (quasi-dynamic)" if "quasi_dynamic" in wp else "")))
    positions = _arr(wp.get("drone_positions", []))
    thrusts = _arr(wp.get("thrusts", []))
    names = [drones[i]["name"] if i < len(drones) else f"drone_{i}" for i in range(len(positions))]
    markers += drone_markers_at(positions, names, frame_id, time_ns)
    for i, p in enumerate(positions):
        if i < len(thrusts):
            markers.append(marker(frame_id, time_ns, "thrust", i, ARROW, scale=(0.025, 0.05, 0.06),
                                  color=rgba(0.2, 0.3, 0.8, 0.8),
                                  points=[plane_point(p), plane_point(p + thrusts[i] * per_newton)]))
    rot = se2.rotation(q[2])
    env_id = 0
    for contact in wp.get("contacts", []):
        mode = str(contact.get("mode", ""))
        color = MODE_COLORS.get(mode, rgba(0.5, 0.5, 0.5))
        if contact.get("type") == "attachment":
            i = int(contact["drone"])
            if i >= len(positions):
                continue
            if "point" in contact:
                a = _arr(contact["point"], (2,))
            else:
                a = q[:2] + rot @ _arr(drones[i]["attachment"], (2,))
            markers += cable_marker(i, a, positions[i], mode, frame_id, time_ns)
        else:
            pt = _arr(contact["point"], (2,))
            f = _arr(contact.get("force", [0.0, 0.0]), (2,))
            if float(np.linalg.norm(f)) > 1e-9:
                markers.append(marker(frame_id, time_ns, "contact_forces", env_id, ARROW,
                                      scale=(0.025, 0.05, 0.06), color=color,
                                      points=[plane_point(pt), plane_point(pt + f * per_newton)]))
            mu = contact.get("mu")
            label = mode if mu is None else f"{mode} mu={float(mu):.2f}"
            markers.append(text_marker(frame_id, time_ns, "contacts/label", env_id, (pt[0], pt[1] - 0.12), label,
                                       color, TEXT_HEIGHT * 0.8))
            markers.append(marker(frame_id, time_ns, "contacts", env_id, SPHERE, pose=plane_pose((pt[0], pt[1])),
                                  scale=(0.05, 0.05, 0.05), color=color))
            env_id += 1
    return {"markers": markers}


def plan_markers(document: Dict[str, Any], frame_id: str, time_ns: int) -> Dict[str, Any]:
    """visualization_msgs/MarkerArray of a whole plan at once (for a view without playback).

    The object's reference-point track (``plan/object_track``), its outline
    at every waypoint, faint (``plan/object``), each drone's track
    (``plan/drone_track``, id = drone index) with its name at the end
    (``plan/drone_label``). Empty (only DELETEALL) for a plan without waypoints.
    """
    markers = [delete_all(frame_id, time_ns)]
    waypoints = document.get("waypoints", [])
    if not waypoints:
        return {"markers": markers}
    poses = _arr([wp["object_pose"] for wp in waypoints], (3,))
    markers.append(marker(frame_id, time_ns, "plan/object_track", 0, LINE_STRIP, scale=(LINE_WIDTH, 0.0, 0.0),
                          color=OBJECT_TRACK, points=[plane_point(q[:2]) for q in poses]))
    segments: List[Dict[str, float]] = []
    for poly in (document.get("object") or {}).get("polygons", []):
        for q in poses:
            w = body_to_world(q, poly)
            for a, b in zip(w, np.roll(w, -1, axis=0)):
                segments += [plane_point(a), plane_point(b)]
    if segments:
        markers.append(marker(frame_id, time_ns, "plan/object", 0, LINE_LIST, scale=(LINE_WIDTH * 0.25, 0.0, 0.0),
                              color=rgba(0.3, 0.3, 0.1, 0.3), points=segments))
    for i, d in enumerate(document.get("drones", [])):
        track = [wp["drone_positions"][i] for wp in waypoints]
        markers.append(marker(frame_id, time_ns, "plan/drone_track", i, LINE_STRIP,
                              scale=(LINE_WIDTH * 0.75, 0.0, 0.0), color=DRONE_COLOR,
                              points=[plane_point(p) for p in track]))
        markers.append(text_marker(frame_id, time_ns, "plan/drone_label", i,
                                   (track[-1][0], track[-1][1] + DRONE_DIAMETER), str(d["name"]), DRONE_COLOR))
    return {"markers": markers}


def tree_markers(tree: Optional[Dict[str, Any]], frame_id: str, time_ns: int) -> Dict[str, Any]:
    """visualization_msgs/MarkerArray of a planner tree: edges (``tree/edges``, LINE_LIST), nodes
    (``tree/nodes``, POINTS), the extracted path (``tree/path``, LINE_STRIP)."""
    markers = [delete_all(frame_id, time_ns)]
    nodes = (tree or {}).get("nodes", [])
    by_id = {int(n["id"]): n for n in nodes}
    edges: List[Dict[str, float]] = []
    for n in nodes:
        parent = n.get("parent")
        if parent is None or int(parent) not in by_id:
            continue
        edges += [plane_point(by_id[int(parent)]["pose"][:2]), plane_point(n["pose"][:2])]
    if edges:
        markers.append(marker(frame_id, time_ns, "tree/edges", 0, LINE_LIST, scale=(LINE_WIDTH * 0.4, 0.0, 0.0),
                              color=TREE_EDGES, points=edges))
    if nodes:
        markers.append(marker(frame_id, time_ns, "tree/nodes", 0, POINTS, scale=(0.03, 0.03, 0.0),
                              color=TREE_NODES, points=[plane_point(n["pose"][:2]) for n in nodes]))
    path_ids = [int(i) for i in (tree or {}).get("path", []) if int(i) in by_id]
    if len(path_ids) >= 2:
        markers.append(marker(frame_id, time_ns, "tree/path", 0, LINE_STRIP, scale=(LINE_WIDTH * 1.2, 0.0, 0.0),
                              color=TREE_PATH, points=[plane_point(by_id[i]["pose"][:2]) for i in path_ids]))
    return {"markers": markers}


def tree_messages(tree: Optional[Dict[str, Any]], frame_id: str = DEFAULT_FRAME_ID,
                  time_ns: int = DEFAULT_START_NS, prefix: str = DEFAULT_PREFIX) -> List[OutMessage]:
    """The tree_markers message of a tree JSON."""
    return [OutMessage(topic(TREE_MARKERS, prefix), MARKER_ARRAY, int(time_ns), tree_markers(tree, frame_id, time_ns))]


# --------------------------------------------------------------------------------------------
# Every message of a run
# --------------------------------------------------------------------------------------------

def waypoint_times(waypoints: Sequence[Dict[str, Any]], step_s: float, start_ns: int) -> List[int]:
    """Log times (ns) of the waypoints: ``start_ns + time_k``, time_k = the waypoint's "time" or k * step_s.

    Raises MessageError for a step that is not a positive number, or times
    that are not finite or go backwards.
    """
    if not (isinstance(step_s, (int, float)) and step_s > 0.0 and math.isfinite(step_s)):
        raise MessageError(f"step_s must be a positive number of seconds, got {step_s!r}")
    out, last = [], -math.inf
    for k, wp in enumerate(waypoints):
        t = wp.get("time", k * float(step_s))
        if not (isinstance(t, (int, float)) and math.isfinite(t) and t >= last and t >= 0.0):
            raise MessageError(f"waypoint {k} 'time' {t!r} must be a finite number of seconds >= 0, "
                               f"not before waypoint {k - 1}'s ({last!r})")
        last = t
        out.append(int(start_ns) + int(round(float(t) * 1e9)))
    return out


def plan_messages(document: Dict[str, Any], tree: Optional[Dict[str, Any]] = None,
                  step_s: float = 0.5, frame_id: str = DEFAULT_FRAME_ID,
                  start_ns: int = DEFAULT_START_NS, prefix: str = DEFAULT_PREFIX,
                  status: Optional[Dict[str, Any]] = None) -> List[OutMessage]:
    """Every message of a run, sorted by time (stable: latched topics first at start_ns).

    The topics of :func:`topics_of` (module docstring). ``status``: the
    DiagnosticStatus dict to publish (default :func:`status_message` of the
    document). Raises MessageError on a malformed document.
    """
    try:
        return _plan_messages(document, tree, step_s, frame_id, int(start_ns), prefix, status)
    except MessageError:
        raise
    except (KeyError, IndexError, TypeError, ValueError) as e:
        raise MessageError(f"malformed plan document: {type(e).__name__}: {e}") from e


def _plan_messages(document: Dict[str, Any], tree: Optional[Dict[str, Any]], step_s: float, frame_id: str,
                   start_ns: int, prefix: str, status: Optional[Dict[str, Any]]) -> List[OutMessage]:
    if not isinstance(document, dict) or document.get("format") != "uav_manip_planner/plan":
        raise MessageError("not a plan document (format must be 'uav_manip_planner/plan')")
    waypoints = document.get("waypoints", [])
    drones = document.get("drones", [])
    tokens = drone_tokens(_drone_names(document))
    times = waypoint_times(waypoints, step_s, start_ns)
    request = document.get("request") or {}
    obj = document.get("object") or {}
    out: List[OutMessage] = [
        OutMessage(topic(ENVIRONMENT, prefix), MARKER_ARRAY, start_ns, environment_markers(
            document.get("environment", []), frame_id, start_ns,
            object_polygons=obj.get("polygons"), start=request.get("start"), goal=request.get("goal"),
            goal_radius=request.get("goal_radius"))),
        OutMessage(topic(OBJECT_PATH, prefix), PATH, start_ns, path_message(
            [wp["object_pose"] for wp in waypoints], frame_id, start_ns, times)),
    ]
    for i, tok in enumerate(tokens):
        out.append(OutMessage(drone_topic(tok, "path", prefix), PATH, start_ns, path_message(
            [wp["drone_positions"][i] for wp in waypoints], frame_id, start_ns, times)))
    out += [
        OutMessage(topic(DRONE_TRAJECTORY, prefix), MULTI_DOF_TRAJECTORY, start_ns,
                   trajectory_message(document, frame_id, start_ns, times)),
        OutMessage(topic(PLAN_MARKERS, prefix), MARKER_ARRAY, start_ns, plan_markers(document, frame_id, start_ns)),
    ]
    out += tree_messages(tree, frame_id, start_ns, prefix)
    out.append(OutMessage(topic(STATUS, prefix), DIAGNOSTIC_STATUS, start_ns,
                          status if status is not None else status_message(document)))
    out.append(OutMessage(TOPIC_TF_STATIC, TF_MESSAGE, start_ns, tf_static_message(document, frame_id, start_ns)))
    for k, (wp, t) in enumerate(zip(waypoints, times)):
        out.append(OutMessage(topic(OBJECT_POSE, prefix), POSE_STAMPED, t,
                              {"header": header(frame_id, t), "pose": plane_pose(_arr(wp["object_pose"], (3,)))}))
        out.append(OutMessage(topic(STATE_MARKERS, prefix), MARKER_ARRAY, t, state_markers(document, k, frame_id, t)))
        for i, tok in enumerate(tokens[:len(drones)]):
            thrust = _arr(wp["thrusts"][i], (2,))
            out.append(OutMessage(drone_topic(tok, "thrust", prefix), VECTOR3_STAMPED, t,
                                  {"header": header(frame_id, t), "vector": point(frames.vector_to_3d(thrust))}))
            out.append(OutMessage(drone_topic(tok, "thrust_norm", prefix), FLOAT64, t,
                                  {"data": float(np.linalg.norm(thrust))}))
        out.append(OutMessage(TOPIC_TF, TF_MESSAGE, t, tf_message(document, k, frame_id, t)))
    out.sort(key=lambda m: m.time_ns)
    return out
