"""MCAP log of one planning run, readable by Foxglove and by ``ros2 bag play``.

The file follows the MCAP ``ros2`` profile exactly as rosbag2 (Jazzy) writes
it (DESIGN.md, "MCAP log of a run"):

- schema encoding ``ros2msg``: the ``.msg`` text of the type followed by every
  dependency, each after a line of 80 ``=`` and a ``MSG: pkg/Type`` header;
  the texts are read from the installed interface packages
  (``<prefix>/share/<pkg>/msg/<Type>.msg``);
- message encoding ``cdr`` (serialized with ``mcap_ros2``'s encoder, whose
  output is byte-stable; no rclpy here);
- channel metadata ``offered_qos_profiles`` (YAML, rosbag2 metadata version 9;
  transient local for the latched topics) and ``topic_type_hash``;
- a metadata record ``rosbag2`` with key ``serialized_metadata`` (the bag
  metadata YAML);
- chunked, zstd-compressed, with message indexes and a summary.

Time: message log times and header stamps advance along the plan. Waypoint k
is at ``start_ns + k * step_s``; ``start_ns`` defaults to ``DEFAULT_START_NS``
(1 s after the epoch), so the same document always gives the same file. The
latched topics (environment, paths, tree, status) carry one message at
``start_ns``.

Writing is atomic: the file is written as ``<path>.part`` in the same
directory, fsynced, then renamed over ``path``. On any error the temporary
file is removed and a ``RecorderError`` with the reason is raised: after
``record_run`` there is a finished file or none.

The message-building half (``plan_messages``, ``tree_messages``, ...) is
shared with the live view (``live.py``): it returns ``OutMessage`` tuples of
(topic, schema, time, message dict) that the recorder writes and the live view
sends.
"""
from __future__ import annotations

import datetime as _dt
import functools
import json
import math
import os
import re
import sys
from dataclasses import dataclass
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from . import __version__
from . import files, frames, se2

# --------------------------------------------------------------------------------------------
# Constants
# --------------------------------------------------------------------------------------------

DEFAULT_START_NS = 1_000_000_000
"""Log time of the first message (and of waypoint 0): 1 s after the epoch."""

DEFAULT_FRAME_ID = "world"

MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
PATH = "nav_msgs/msg/Path"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
VECTOR3_STAMPED = "geometry_msgs/msg/Vector3Stamped"
FLOAT64 = "std_msgs/msg/Float64"
DIAGNOSTIC_STATUS = "diagnostic_msgs/msg/DiagnosticStatus"

TOPIC_ENVIRONMENT = "/scenario/environment"
TOPIC_OBJECT_PATH = "/plan/object_path"
TOPIC_OBJECT_POSE = "/plan/object_pose"
TOPIC_STATE = "/plan/state"
TOPIC_TREE = "/plan/tree"
TOPIC_STATUS = "/plan/status"

# visualization_msgs/Marker types and actions
ARROW, CUBE, SPHERE, CYLINDER, LINE_STRIP, LINE_LIST = 0, 1, 2, 3, 4, 5
POINTS, TEXT_VIEW_FACING, TRIANGLE_LIST = 8, 9, 11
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

# rosbag2 QoS (metadata version 9 spelling, rmw_qos_*_to_str)
_INFINITE = {"sec": 9223372036, "nsec": 854775807}
ROSBAG2_METADATA_VERSION = 9
ROS_DISTRO = "jazzy"

MCAP_CHUNK_SIZE = 1024 * 1024

PRIMITIVE_TYPES = frozenset([
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"])


class RecorderError(RuntimeError):
    """Raised when a run cannot be recorded; the message gives the reason."""


@dataclass(frozen=True)
class OutMessage:
    """One message to log or send: its topic, ROS type, log time (ns) and content.

    ``message`` is a plain dict/list tree with the field names of the ROS type,
    as ``mcap_ros2``'s CDR encoder takes it.
    """

    topic: str
    schema: str
    time_ns: int
    message: Dict[str, Any]


@dataclass(frozen=True)
class TopicInfo:
    """A topic of the log: its ROS type and whether it is latched (transient local)."""

    topic: str
    schema: str
    latched: bool


# --------------------------------------------------------------------------------------------
# Message definitions (ros2msg schema text, type hashes)
# --------------------------------------------------------------------------------------------

def interface_prefixes() -> List[str]:
    """Install prefixes searched for ``share/<pkg>/msg/<Type>.msg``, in order.

    ``AMENT_PREFIX_PATH`` entries first, then this Python's prefix (the venv,
    where the ``ros-jazzy-*-msgs`` wheels put their share/ directories), then
    ``/opt/ros/jazzy``.
    """
    prefixes: List[str] = []
    for entry in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if entry:
            prefixes.append(entry)
    prefixes += [sys.prefix, sys.base_prefix, "/opt/ros/" + ROS_DISTRO]
    seen, out = set(), []
    for p in prefixes:
        if p not in seen:
            seen.add(p)
            out.append(p)
    return out


def _split_type(type_name: str) -> Tuple[str, str]:
    """'pkg/msg/Type' or 'pkg/Type' -> ('pkg', 'Type')."""
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise RecorderError(f"not a message type name: {type_name!r} (want pkg/msg/Type)")


def _interface_file(pkg: str, name: str, ext: str) -> Optional[str]:
    for prefix in interface_prefixes():
        path = os.path.join(prefix, "share", pkg, "msg", name + ext)
        if os.path.isfile(path):
            return path
    return None


@functools.lru_cache(maxsize=None)
def _msg_text(pkg: str, name: str) -> str:
    path = _interface_file(pkg, name, ".msg")
    if path is None:
        raise RecorderError(
            f"message definition {pkg}/msg/{name}.msg not found under share/{pkg}/msg/ of "
            f"{os.pathsep.join(interface_prefixes())}: install the ROS 2 interface package "
            f"'{pkg}' (pip: ros-jazzy-common-interfaces) or set AMENT_PREFIX_PATH")
    with open(path, "r", encoding="utf-8") as f:
        return f.read()


def _msg_dependencies(pkg: str, text: str) -> List[str]:
    """Sorted 'pkg/Type' names of the non-primitive field types of a .msg text."""
    deps = set()
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) < 2:
            continue
        field_type, field_name = tokens[0], tokens[1]
        if "=" in field_name or (len(tokens) > 2 and tokens[2].startswith("=")):
            continue  # a constant
        base = re.sub(r"\[.*\]$", "", field_type)
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVE_TYPES:
            continue
        if "/" in base:
            dpkg, dname = _split_type(base)
        elif base == "Header":
            dpkg, dname = "std_msgs", "Header"
        else:
            dpkg, dname = pkg, base
        deps.add(f"{dpkg}/{dname}")
    return sorted(deps)


@functools.lru_cache(maxsize=None)
def schema_text(type_name: str) -> str:
    """Full ros2msg text of a message type, with its dependencies, as rosbag2 writes it.

    The root type's .msg text, then for each dependency not yet written
    (depth first, sorted per type) a separator of 80 '=' characters, a line
    ``MSG: pkg/Type`` and that type's .msg text. Raises RecorderError naming
    the missing .msg file when a definition is not installed.
    """
    pkg, name = _split_type(type_name)
    seen = set()

    def append(dpkg: str, dname: str) -> str:
        text = _msg_text(dpkg, dname)
        out = text
        for dep in _msg_dependencies(dpkg, text):
            if dep in seen:
                continue
            seen.add(dep)
            sub_pkg, sub_name = dep.split("/")
            if not out.endswith("\n"):
                out += "\n"
            out += "=" * 80 + "\n" + f"MSG: {dep}\n" + append(sub_pkg, sub_name)
        return out

    return append(pkg, name)


@functools.lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """The RIHS01 type description hash of a message type ('' if its .json is not installed)."""
    pkg, name = _split_type(type_name)
    path = _interface_file(pkg, name, ".json")
    if path is None:
        return ""
    try:
        with open(path, "r", encoding="utf-8") as f:
            data = json.load(f)
        full = f"{pkg}/msg/{name}"
        for entry in data.get("type_hashes", []):
            if entry.get("type_name") == full:
                return str(entry.get("hash_string", ""))
    except (OSError, ValueError):
        return ""
    return ""


@functools.lru_cache(maxsize=None)
def cdr_encoder(type_name: str) -> Callable[[Any], bytes]:
    """A function encoding a message dict of ``type_name`` to CDR bytes (mcap_ros2)."""
    # serialize_dynamic is mcap_ros2's schema-driven CDR encoder (the one its Writer uses).
    from mcap_ros2._dynamic import serialize_dynamic

    encoders = serialize_dynamic(type_name, schema_text(type_name))
    if type_name not in encoders:
        raise RecorderError(f"cannot build a CDR encoder for {type_name}")
    return encoders[type_name]


# --------------------------------------------------------------------------------------------
# Small message helpers
# --------------------------------------------------------------------------------------------

def stamp(time_ns: int) -> Dict[str, int]:
    """builtin_interfaces/Time of a time in ns."""
    t = int(time_ns)
    return {"sec": t // 1_000_000_000, "nanosec": t % 1_000_000_000}


def header(frame_id: str, time_ns: int) -> Dict[str, Any]:
    return {"stamp": stamp(time_ns), "frame_id": frame_id}


def point(p3: Sequence[float]) -> Dict[str, float]:
    return {"x": float(p3[0]), "y": float(p3[1]), "z": float(p3[2])}


def plane_point(p: Sequence[float]) -> Dict[str, float]:
    """geometry_msgs/Point of a plane point (frames.py convention)."""
    return point(frames.point_to_3d(p))


def plane_pose(q: Sequence[float]) -> Dict[str, Any]:
    """geometry_msgs/Pose of a plane pose (x, y, theta) (frames.py convention)."""
    pos, quat = frames.pose_to_3d(q)
    return {"position": point(pos),
            "orientation": {"x": quat[0], "y": quat[1], "z": quat[2], "w": quat[3]}}


IDENTITY_POSE = {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                 "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}


def rgba(r: float, g: float, b: float, a: float = 1.0) -> Dict[str, float]:
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def friction_color(mu: float, alpha: float = 0.85) -> Dict[str, float]:
    """Colour of a surface by its friction: light blue (mu 0, slippery) to brick red (mu >= 1)."""
    t = min(max(float(mu), 0.0), 1.0)
    low, high = np.array([0.55, 0.75, 0.95]), np.array([0.75, 0.25, 0.15])
    c = (1.0 - t) * low + t * high
    return rgba(c[0], c[1], c[2], alpha)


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


def _polygon_markers(polygon: np.ndarray, frame_id: str, time_ns: int, ns: str, mid: int,
                     fill: Dict[str, float], outline: Dict[str, float],
                     pose: Optional[Dict[str, Any]] = None) -> List[Dict[str, Any]]:
    """A convex polygon as a TRIANGLE_LIST fill (fan) and a closed LINE_STRIP outline.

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
    return [
        marker(frame_id, time_ns, ns + "/fill", mid, TRIANGLE_LIST, pose=pose, color=fill, points=tris),
        marker(frame_id, time_ns, ns + "/outline", mid, LINE_STRIP, pose=pose,
               scale=(LINE_WIDTH, 0.0, 0.0), color=outline, points=pts + [pts[0]]),
    ]


def _topic_name(name: str) -> str:
    """A drone name made safe as a ROS topic name token."""
    safe = re.sub(r"[^A-Za-z0-9_]", "_", str(name))
    if not safe or safe[0].isdigit():
        safe = "d_" + safe
    return safe


def drone_topic(name: str, leaf: str) -> str:
    """'/plan/<drone>/<leaf>'."""
    return f"/plan/{_topic_name(name)}/{leaf}"


def _arr(x: Any, shape_tail: Tuple[int, ...] = ()) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if shape_tail and (a.ndim < 1 or a.shape[-len(shape_tail):] != shape_tail):
        raise RecorderError(f"expected an array of shape (..., {shape_tail}), got {a.shape}")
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


def _centroid(vertices: np.ndarray) -> np.ndarray:
    return np.mean(vertices, axis=0)


# --------------------------------------------------------------------------------------------
# Messages of a run
# --------------------------------------------------------------------------------------------

def topics_of(document: Optional[Dict[str, Any]]) -> List[TopicInfo]:
    """Every topic of a run's log (the drone topics need the document's drones)."""
    topics = [
        TopicInfo(TOPIC_ENVIRONMENT, MARKER_ARRAY, True),
        TopicInfo(TOPIC_OBJECT_PATH, PATH, True),
    ]
    drones = document.get("drones", []) if document else []
    topics += [TopicInfo(drone_topic(d["name"], "path"), PATH, True) for d in drones]
    topics += [
        TopicInfo(TOPIC_TREE, MARKER_ARRAY, True),
        TopicInfo(TOPIC_STATUS, DIAGNOSTIC_STATUS, True),
        TopicInfo(TOPIC_OBJECT_POSE, POSE_STAMPED, False),
        TopicInfo(TOPIC_STATE, MARKER_ARRAY, False),
    ]
    for d in drones:
        topics.append(TopicInfo(drone_topic(d["name"], "thrust"), VECTOR3_STAMPED, False))
        topics.append(TopicInfo(drone_topic(d["name"], "thrust_norm"), FLOAT64, False))
    return topics


def environment_markers(environment: Sequence[Any], frame_id: str, time_ns: int,
                        object_polygons: Optional[Sequence[Any]] = None,
                        start: Optional[Sequence[float]] = None,
                        goal: Optional[Sequence[float]] = None,
                        goal_radius: Optional[float] = None) -> Dict[str, Any]:
    """visualization_msgs/MarkerArray of the environment polygons.

    Each shape: a fill coloured by its friction, an outline and a
    TEXT_VIEW_FACING label ``name mu=...``. With ``object_polygons`` and
    ``start``/``goal``, the object's outline at the start and goal poses too,
    and the goal radius (position part) as a circle. ``environment`` items are
    the plan document's dicts (name, friction, vertices) or objects with those
    attributes (scenario.EnvironmentShape).
    """
    markers = [delete_all(frame_id, time_ns)]
    for i, shape in enumerate(environment):
        name = shape["name"] if isinstance(shape, dict) else shape.name
        mu = float(shape["friction"] if isinstance(shape, dict) else shape.friction)
        verts = _arr(shape["vertices"] if isinstance(shape, dict) else shape.vertices, (2,))
        behind = {"position": {"x": 0.0, "y": BEHIND, "z": 0.0},
                  "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}
        markers += _polygon_markers(verts, frame_id, time_ns, "environment", i,
                                    friction_color(mu), rgba(0.2, 0.2, 0.2), pose=behind)
        c = _centroid(verts)
        markers.append(marker(frame_id, time_ns, "environment/label", i, TEXT_VIEW_FACING,
                              pose=plane_pose((c[0], c[1], 0.0)), scale=(0.0, 0.0, TEXT_HEIGHT),
                              color=rgba(0.05, 0.05, 0.05), text=f"{name} mu={mu:.2f}"))
    if object_polygons is not None:
        for label, q, col in (("start", start, rgba(0.2, 0.4, 0.9, 0.9)),
                              ("goal", goal, rgba(0.1, 0.7, 0.2, 0.9))):
            if q is None:
                continue
            for j, poly in enumerate(object_polygons):
                pts = [plane_point(v) for v in _arr(poly, (2,))]
                markers.append(marker(frame_id, time_ns, label, j, LINE_STRIP, pose=plane_pose(q),
                                      scale=(LINE_WIDTH * 0.7, 0.0, 0.0), color=col,
                                      points=pts + [pts[0]]))
            markers.append(marker(frame_id, time_ns, label + "/label", 0, TEXT_VIEW_FACING,
                                  pose=plane_pose((q[0], q[1], 0.0)), scale=(0.0, 0.0, TEXT_HEIGHT),
                                  color=col, text=label))
        if goal is not None and goal_radius:
            ring = [plane_point((goal[0] + goal_radius * math.cos(a), goal[1] + goal_radius * math.sin(a)))
                    for a in np.linspace(0.0, 2.0 * math.pi, 49)]
            markers.append(marker(frame_id, time_ns, "goal/radius", 0, LINE_STRIP,
                                  scale=(LINE_WIDTH * 0.5, 0.0, 0.0), color=rgba(0.1, 0.7, 0.2, 0.6),
                                  points=ring))
    return {"markers": markers}


def path_message(poses: Sequence[Sequence[float]], frame_id: str, time_ns: int,
                 times_ns: Sequence[int]) -> Dict[str, Any]:
    """nav_msgs/Path of plane poses (x, y, theta) or points (x, y) (orientation identity)."""
    out = []
    for q, t in zip(poses, times_ns):
        pose = plane_pose(q) if len(q) >= 3 else {"position": plane_point(q),
                                                  "orientation": IDENTITY_POSE["orientation"]}
        out.append({"header": header(frame_id, t), "pose": pose})
    return {"header": header(frame_id, time_ns), "poses": out}


def status_message(document: Dict[str, Any]) -> Dict[str, Any]:
    """diagnostic_msgs/DiagnosticStatus of a run: level OK on success, ERROR otherwise."""
    success = bool(document.get("success", False))
    values = [("success", str(success).lower()), ("reason", str(document.get("reason", "")))]
    values.append(("scenario", str(document.get("scenario", ""))))
    values.append(("variant", str(document.get("variant", ""))))
    values.append(("waypoints", str(len(document.get("waypoints", [])))))
    for key, value in (document.get("stats") or {}).items():
        values.append((f"stats.{key}", _fmt(value)))
    for key, value in (document.get("request") or {}).items():
        values.append((f"request.{key}", _fmt(value)))
    return {
        "level": DIAG_OK if success else DIAG_ERROR,
        "name": "uav_manip_planner/plan",
        "message": str(document.get("reason", "")),
        "hardware_id": f"{document.get('scenario', '')}/{document.get('variant', '')}",
        "values": [{"key": k, "value": v} for k, v in values],
    }


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)
    if value is None or isinstance(value, (list, tuple, dict, bool)):
        return json.dumps(value)
    return str(value)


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
        markers += _polygon_markers(_arr(poly, (2,)), frame_id, time_ns, "object", j,
                                    rgba(0.85, 0.85, 0.6, 0.9), rgba(0.3, 0.3, 0.1), pose=pose)
    n_wp = len(document["waypoints"])
    markers.append(marker(frame_id, time_ns, "object/label", 0, TEXT_VIEW_FACING,
                          pose=plane_pose((q[0], q[1] + 0.1, 0.0)), scale=(0.0, 0.0, TEXT_HEIGHT),
                          color=rgba(0.1, 0.1, 0.1), text=f"waypoint {k + 1}/{n_wp}"
                          + (" (quasi-dynamic)" if "quasi_dynamic" in wp else "")))
    positions = _arr(wp.get("drone_positions", []))
    thrusts = _arr(wp.get("thrusts", []))
    for i, p in enumerate(positions):
        name = drones[i]["name"] if i < len(drones) else f"drone_{i}"
        markers.append(marker(frame_id, time_ns, "drones", i, SPHERE, pose=plane_pose((p[0], p[1], 0.0)),
                              scale=(DRONE_DIAMETER,) * 3, color=rgba(0.2, 0.3, 0.8)))
        markers.append(marker(frame_id, time_ns, "drones/label", i, TEXT_VIEW_FACING,
                              pose=plane_pose((p[0], p[1] + DRONE_DIAMETER, 0.0)),
                              scale=(0.0, 0.0, TEXT_HEIGHT), color=rgba(0.2, 0.3, 0.8), text=name))
        if i < len(thrusts):
            tip = p + thrusts[i] * per_newton
            markers.append(marker(frame_id, time_ns, "thrust", i, ARROW,
                                  scale=(0.025, 0.05, 0.06), color=rgba(0.2, 0.3, 0.8, 0.8),
                                  points=[plane_point(p), plane_point(tip)]))
    rot = se2.rotation(q[2])
    env_id = 0
    for contact in wp.get("contacts", []):
        mode = str(contact.get("mode", ""))
        color = MODE_COLORS.get(mode, rgba(0.5, 0.5, 0.5))
        if contact.get("type") == "attachment":
            i = int(contact["drone"])
            if "point" in contact:
                a = _arr(contact["point"], (2,))
            else:
                a = q[:2] + rot @ _arr(drones[i]["attachment"], (2,))
            if i >= len(positions):
                continue
            p = positions[i]
            if mode == "loose":
                markers.append(marker(frame_id, time_ns, "cables", i, LINE_LIST,
                                      scale=(CABLE_WIDTH, 0.0, 0.0), color=color, points=_dashed(a, p)))
            else:
                markers.append(marker(frame_id, time_ns, "cables", i, LINE_LIST,
                                      scale=(CABLE_WIDTH * 1.5, 0.0, 0.0), color=color,
                                      points=[plane_point(a), plane_point(p)]))
            mid = 0.5 * (a + p)
            markers.append(marker(frame_id, time_ns, "cables/label", i, TEXT_VIEW_FACING,
                                  pose=plane_pose((mid[0] + 0.08, mid[1], 0.0)),
                                  scale=(0.0, 0.0, TEXT_HEIGHT * 0.8), color=color, text=mode))
        else:
            pt = _arr(contact["point"], (2,))
            f = _arr(contact.get("force", [0.0, 0.0]), (2,))
            if float(np.linalg.norm(f)) > 1e-9:
                markers.append(marker(frame_id, time_ns, "contact_forces", env_id, ARROW,
                                      scale=(0.025, 0.05, 0.06), color=color,
                                      points=[plane_point(pt), plane_point(pt + f * per_newton)]))
            mu = contact.get("mu")
            label = mode if mu is None else f"{mode} mu={float(mu):.2f}"
            markers.append(marker(frame_id, time_ns, "contacts/label", env_id, TEXT_VIEW_FACING,
                                  pose=plane_pose((pt[0], pt[1] - 0.12, 0.0)),
                                  scale=(0.0, 0.0, TEXT_HEIGHT * 0.8), color=color, text=label))
            markers.append(marker(frame_id, time_ns, "contacts", env_id, SPHERE,
                                  pose=plane_pose((pt[0], pt[1], 0.0)), scale=(0.05, 0.05, 0.05),
                                  color=color))
            env_id += 1
    return {"markers": markers}


def tree_markers(tree: Optional[Dict[str, Any]], frame_id: str, time_ns: int) -> Dict[str, Any]:
    """visualization_msgs/MarkerArray of a planner tree: edges (LINE_LIST), nodes (POINTS), path (LINE_STRIP)."""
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
                              color=rgba(0.45, 0.45, 0.45, 0.7), points=edges))
    if nodes:
        markers.append(marker(frame_id, time_ns, "tree/nodes", 0, POINTS, scale=(0.03, 0.03, 0.0),
                              color=rgba(0.3, 0.3, 0.3, 0.9),
                              points=[plane_point(n["pose"][:2]) for n in nodes]))
    path_ids = [int(i) for i in (tree or {}).get("path", []) if int(i) in by_id]
    if len(path_ids) >= 2:
        markers.append(marker(frame_id, time_ns, "tree/path", 0, LINE_STRIP, scale=(LINE_WIDTH * 1.2, 0.0, 0.0),
                              color=rgba(0.1, 0.7, 0.2, 0.9),
                              points=[plane_point(by_id[i]["pose"][:2]) for i in path_ids]))
    return {"markers": markers}


def tree_messages(tree: Optional[Dict[str, Any]], frame_id: str = DEFAULT_FRAME_ID,
                  time_ns: int = DEFAULT_START_NS) -> List[OutMessage]:
    """The /plan/tree message of a tree JSON."""
    return [OutMessage(TOPIC_TREE, MARKER_ARRAY, int(time_ns), tree_markers(tree, frame_id, time_ns))]


def waypoint_times(n: int, step_s: float, start_ns: int) -> List[int]:
    """Log times (ns) of n waypoints: start_ns + k * step_s."""
    if not (step_s > 0.0 and math.isfinite(step_s)):
        raise RecorderError(f"step_s must be a positive number of seconds, got {step_s!r}")
    step_ns = int(round(step_s * 1e9))
    return [int(start_ns) + k * step_ns for k in range(n)]


def plan_messages(document: Dict[str, Any], tree: Optional[Dict[str, Any]] = None,
                  step_s: float = 0.5, frame_id: str = DEFAULT_FRAME_ID,
                  start_ns: int = DEFAULT_START_NS) -> List[OutMessage]:
    """Every message of a run, sorted by time (stable: latched topics first at start_ns).

    At ``start_ns``: /scenario/environment, /plan/object_path,
    /plan/<drone>/path, /plan/tree, /plan/status. Per waypoint k at
    ``start_ns + k*step_s``: /plan/object_pose, /plan/state,
    /plan/<drone>/thrust (world frame, N) and /plan/<drone>/thrust_norm.
    Raises RecorderError on a malformed document.
    """
    try:
        return _plan_messages(document, tree, step_s, frame_id, int(start_ns))
    except RecorderError:
        raise
    except (KeyError, IndexError, TypeError, ValueError) as e:
        raise RecorderError(f"malformed plan document: {type(e).__name__}: {e}") from e


def _plan_messages(document: Dict[str, Any], tree: Optional[Dict[str, Any]], step_s: float,
                   frame_id: str, start_ns: int) -> List[OutMessage]:
    if not isinstance(document, dict) or document.get("format") != "uav_manip_planner/plan":
        raise RecorderError("not a plan document (format must be 'uav_manip_planner/plan')")
    waypoints = document.get("waypoints", [])
    drones = document.get("drones", [])
    times = waypoint_times(len(waypoints), step_s, start_ns)
    request = document.get("request") or {}
    obj = document.get("object") or {}
    out: List[OutMessage] = [
        OutMessage(TOPIC_ENVIRONMENT, MARKER_ARRAY, start_ns, environment_markers(
            document.get("environment", []), frame_id, start_ns,
            object_polygons=obj.get("polygons"), start=request.get("start"), goal=request.get("goal"),
            goal_radius=request.get("goal_radius"))),
        OutMessage(TOPIC_OBJECT_PATH, PATH, start_ns, path_message(
            [wp["object_pose"] for wp in waypoints], frame_id, start_ns, times)),
    ]
    for i, d in enumerate(drones):
        out.append(OutMessage(drone_topic(d["name"], "path"), PATH, start_ns, path_message(
            [wp["drone_positions"][i] for wp in waypoints], frame_id, start_ns, times)))
    out += tree_messages(tree, frame_id, start_ns)
    out.append(OutMessage(TOPIC_STATUS, DIAGNOSTIC_STATUS, start_ns, status_message(document)))
    for k, (wp, t) in enumerate(zip(waypoints, times)):
        out.append(OutMessage(TOPIC_OBJECT_POSE, POSE_STAMPED, t,
                              {"header": header(frame_id, t), "pose": plane_pose(wp["object_pose"])}))
        out.append(OutMessage(TOPIC_STATE, MARKER_ARRAY, t, state_markers(document, k, frame_id, t)))
        for i, d in enumerate(drones):
            thrust = _arr(wp["thrusts"][i], (2,))
            out.append(OutMessage(drone_topic(d["name"], "thrust"), VECTOR3_STAMPED, t,
                                  {"header": header(frame_id, t),
                                   "vector": point(frames.vector_to_3d(thrust))}))
            out.append(OutMessage(drone_topic(d["name"], "thrust_norm"), FLOAT64, t,
                                  {"data": float(np.linalg.norm(thrust))}))
    out.sort(key=lambda m: m.time_ns)
    return out


# --------------------------------------------------------------------------------------------
# rosbag2 metadata
# --------------------------------------------------------------------------------------------

def qos_profile(latched: bool) -> Dict[str, Any]:
    """One offered QoS profile in rosbag2's metadata-version-9 YAML form."""
    return {
        "history": "keep_last",
        "depth": 1 if latched else 10,
        "reliability": "reliable",
        "durability": "transient_local" if latched else "volatile",
        "deadline": dict(_INFINITE),
        "lifespan": dict(_INFINITE),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(_INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


def _yaml_dump(data: Any) -> str:
    import yaml

    return yaml.safe_dump(data, default_flow_style=False, sort_keys=False)


def offered_qos_yaml(latched: bool) -> str:
    """The channel metadata value ``offered_qos_profiles``: a YAML list of one profile."""
    return _yaml_dump([qos_profile(latched)])


def rosbag2_metadata_yaml(file_name: str, topics: Sequence[TopicInfo], counts: Dict[str, int],
                          first_ns: int, last_ns: int, custom_data: Dict[str, str]) -> str:
    """The ``serialized_metadata`` YAML of the ``rosbag2`` metadata record (BagMetadata, v9)."""
    total = int(sum(counts.values()))
    duration = max(0, int(last_ns) - int(first_ns))
    data = {
        "version": ROSBAG2_METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": int(first_ns)},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.topic, "type": t.schema, "serialization_format": "cdr",
                                "offered_qos_profiles": [qos_profile(t.latched)],
                                "type_description_hash": type_hash(t.schema)},
             "message_count": int(counts.get(t.topic, 0))}
            for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": int(first_ns)},
                   "duration": {"nanoseconds": duration}, "message_count": total}],
        "custom_data": dict(custom_data),
        "ros_distro": ROS_DISTRO,
    }
    return _yaml_dump(data)


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------

def write_messages(stream: Any, messages: Sequence[OutMessage], topics: Sequence[TopicInfo],
                   file_name: str, custom_data: Optional[Dict[str, str]] = None) -> None:
    """Write an MCAP (ros2 profile) of ``messages`` to a binary stream.

    Every topic of ``topics`` gets a channel (also those without messages);
    a message on another topic is an error.
    """
    from mcap.writer import CompressionType, Writer
    from mcap_ros2 import __version__ as mcap_ros2_version
    from mcap.writer import LIBRARY_IDENTIFIER

    writer = Writer(stream, chunk_size=MCAP_CHUNK_SIZE, compression=CompressionType.ZSTD)
    writer.start(profile="ros2",
                 library=f"uav_manip_planner/{__version__} {LIBRARY_IDENTIFIER} mcap-ros2-support/{mcap_ros2_version}")
    schema_ids: Dict[str, int] = {}
    channel_ids: Dict[str, int] = {}
    for t in topics:
        if t.schema not in schema_ids:
            schema_ids[t.schema] = writer.register_schema(t.schema, "ros2msg", schema_text(t.schema).encode("utf-8"))
        channel_ids[t.topic] = writer.register_channel(
            topic=t.topic, message_encoding="cdr", schema_id=schema_ids[t.schema],
            metadata={"offered_qos_profiles": offered_qos_yaml(t.latched),
                      "topic_type_hash": type_hash(t.schema)})
    counts: Dict[str, int] = {t.topic: 0 for t in topics}
    schema_of = {t.topic: t.schema for t in topics}
    for m in messages:
        if m.topic not in channel_ids:
            raise RecorderError(f"message on unknown topic {m.topic}")
        if schema_of[m.topic] != m.schema:
            raise RecorderError(f"topic {m.topic} has type {schema_of[m.topic]}, message is {m.schema}")
        data = cdr_encoder(m.schema)(m.message)
        writer.add_message(channel_id=channel_ids[m.topic], log_time=m.time_ns, publish_time=m.time_ns,
                           sequence=counts[m.topic], data=data)
        counts[m.topic] += 1
    first = min((m.time_ns for m in messages), default=0)
    last = max((m.time_ns for m in messages), default=0)
    writer.add_metadata("rosbag2", {"serialized_metadata": rosbag2_metadata_yaml(
        file_name, topics, counts, first, last, custom_data or {})})
    writer.finish()


def record_run(path: "os.PathLike[str] | str", document: Dict[str, Any], tree: Optional[Dict[str, Any]] = None,
               step_s: float = 0.5, frame_id: str = DEFAULT_FRAME_ID,
               start_ns: int = DEFAULT_START_NS) -> str:
    """Write the MCAP log of one run to ``path``; return the absolute path written.

    ``document`` is the plan JSON (DESIGN.md), ``tree`` the tree JSON
    (docs/api.md) or None. Waypoint k is logged at ``start_ns + k*step_s``.
    Atomic: written to ``<path>.<pid>-<random>.part`` (:func:`files.part_path`;
    a writer killed mid-write leaves it for :func:`files.remove_stale_parts`),
    fsynced, renamed; on any other failure the temporary file is removed and RecorderError is raised with the reason (an
    existing file at ``path`` is then left as it was).
    """
    final = os.path.abspath(os.fspath(path))
    directory = os.path.dirname(final)
    tmp = files.part_path(final)
    try:
        messages = plan_messages(document, tree, step_s=step_s, frame_id=frame_id, start_ns=start_ns)
        topics = topics_of(document)
        custom = {"generator": f"uav_manip_planner {__version__}",
                  "scenario": str(document.get("scenario", "")),
                  "variant": str(document.get("variant", "")),
                  "success": str(bool(document.get("success", False))).lower(),
                  "reason": str(document.get("reason", "")),
                  "step_s": repr(float(step_s)),
                  "frame_id": frame_id}
        os.makedirs(directory, exist_ok=True)
        with open(tmp, "wb") as stream:
            write_messages(stream, messages, topics, os.path.basename(final), custom)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(tmp, final)
        files.fsync_dir(directory)
        return final
    except BaseException as e:
        try:
            os.remove(tmp)
        except FileNotFoundError:
            pass
        except OSError:
            pass
        if isinstance(e, RecorderError):
            raise RecorderError(f"cannot record {final}: {e}") from e
        if isinstance(e, Exception):
            raise RecorderError(f"cannot record {final}: {type(e).__name__}: {e}") from e
        raise


def run_file_name(scenario: str, variant: Any, request_id: Any,
                  when: Optional[_dt.datetime] = None) -> str:
    """File name of one run: ``<UTC time>_<scenario>_v<variant>_req<id>.mcap``.

    E.g. ``20261212T052900Z_square_on_surface_v1_req3.mcap``. ``when``
    defaults to now (naive datetimes are taken as UTC). Characters other than
    letters, digits, '-', '_' and '.' become '_'.
    """
    if when is None:
        when = _dt.datetime.now(_dt.timezone.utc)
    elif when.tzinfo is None:
        when = when.replace(tzinfo=_dt.timezone.utc)
    stamp_text = when.astimezone(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")

    def clean(x: Any) -> str:
        return re.sub(r"[^A-Za-z0-9_.-]", "_", str(x)) or "_"

    return f"{stamp_text}_{clean(scenario)}_v{clean(variant)}_req{clean(request_id)}.mcap"


class RunRecorder:
    """Records each planning request of a node to its own MCAP file in ``record_dir``.

    ``record(document, tree, request_id)`` writes
    ``record_dir/run_file_name(...)`` and returns its path; an empty
    ``record_dir`` disables recording (``record`` returns None).
    """

    def __init__(self, record_dir: str, step_s: float = 0.5, frame_id: str = DEFAULT_FRAME_ID):
        self.record_dir = record_dir
        self.step_s = step_s
        self.frame_id = frame_id

    @property
    def enabled(self) -> bool:
        return bool(self.record_dir)

    def record(self, document: Dict[str, Any], tree: Optional[Dict[str, Any]], request_id: Any,
               when: Optional[_dt.datetime] = None) -> Optional[str]:
        if not self.enabled:
            return None
        name = run_file_name(document.get("scenario", "run"), document.get("variant", ""), request_id, when)
        return record_run(os.path.join(self.record_dir, name), document, tree,
                          step_s=self.step_s, frame_id=self.frame_id)
