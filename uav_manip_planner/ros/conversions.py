"""Plane <-> ROS message conversions, and the marker builders of the nodes.

The convention (DESIGN.md, "Conventions") is owned by
:mod:`uav_manip_planner.frames`: a plane point (x, y) is the 3D point
(x, 0, y) of frame ``world`` (z up), a plane angle theta is a rotation of
-theta about +Y. This module only moves numbers between numpy arrays and
messages with that math, and validates what comes in:

- ``*_from_msg`` functions raise ``ValueError`` with the reason for a
  non-finite coordinate, a point off the plane (3D y not 0), a zero or
  non-unit quaternion, or a quaternion that is not a rotation about Y
  (:func:`uav_manip_planner.frames.angle_from_quaternion`), or a frame other
  than the expected one.
- ``*_to_msg`` functions build messages from plane values.

Stamps are integer nanoseconds (``t0_ns``) so that path k of every path of
one plan carries exactly the same stamp.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, List, Mapping, Optional, Sequence, Tuple

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Point32, Polygon, PolygonStamped, Pose, PoseStamped, Quaternion, Vector3
from nav_msgs.msg import Path
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from .. import frames, se2

__all__ = [
    "OFF_PLANE_TOLERANCE", "Rgba", "time_msg", "time_to_ns", "header", "point_to_msg", "point_from_msg",
    "quaternion_to_msg", "angle_from_msg", "pose_to_msg", "pose_from_msg", "pose_stamped_to_msg",
    "pose_stamped_from_msg", "check_frame", "describe_request", "path_stamps_ns", "object_path_to_msg",
    "points_path_to_msg",
    "path_from_msg", "path_stamps_from_msg", "polygon_stamped_to_msg", "polygon_from_msg", "body_to_world",
    "friction_color", "line_strip_marker", "line_list_marker", "polygon_fill_marker", "text_marker",
    "sphere_list_marker", "arrow_marker", "delete_all_marker", "environment_markers", "object_markers",
    "plan_markers", "tree_markers",
]

#: Largest |y| of a 3D point (metres) still taken as lying in the plane y = 0.
OFF_PLANE_TOLERANCE = 1e-6


# --------------------------------------------------------------------------- stamps and headers

def time_msg(ns: int) -> Time:
    """Integer nanoseconds -> builtin_interfaces/Time."""
    ns = int(ns)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def time_to_ns(t: Time) -> int:
    """builtin_interfaces/Time -> integer nanoseconds."""
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


def header(frame_id: str, stamp_ns: int = 0) -> Header:
    """std_msgs/Header with ``frame_id`` and a stamp in nanoseconds."""
    return Header(frame_id=str(frame_id), stamp=time_msg(stamp_ns))


def path_stamps_ns(t0_ns: int, n: int, period: float) -> List[int]:
    """Stamps of n path waypoints: t0 + k * period (s), k = 0..n-1, in nanoseconds."""
    step = float(period) * 1e9
    return [int(t0_ns) + int(round(k * step)) for k in range(int(n))]


# --------------------------------------------------------------------------- points and poses

def _finite(values: Sequence[float], what: str) -> None:
    if not all(math.isfinite(float(v)) for v in values):
        raise ValueError(f"{what} {tuple(float(v) for v in values)} has a non-finite coordinate")


def point_to_msg(p: Sequence[float]) -> Point:
    """Plane point (x, y) -> geometry_msgs/Point (x, 0, y)."""
    x, y3, z = frames.point_to_3d(p)
    return Point(x=x, y=y3, z=z)


def point_from_msg(msg, what: str = "point") -> np.ndarray:
    """geometry_msgs/Point (or Point32) -> plane point (x, y) as a numpy (2,) array.

    Raises ValueError when a coordinate is not finite or the point is off the
    plane (|3D y| > OFF_PLANE_TOLERANCE: the plane's "up" is the 3D z axis).
    """
    xyz = (float(msg.x), float(msg.y), float(msg.z))
    _finite(xyz, what)
    if abs(xyz[1]) > OFF_PLANE_TOLERANCE:
        raise ValueError(
            f"{what} {xyz} is off the plane: its y must be 0 (the plane is the x-z plane of the frame, "
            f"z up; plane y is 3D z)")
    return np.array(frames.point_from_3d(xyz))


def quaternion_to_msg(theta: float) -> Quaternion:
    """Plane angle -> geometry_msgs/Quaternion (rotation of -theta about +Y)."""
    x, y, z, w = frames.angle_to_quaternion(theta)
    return Quaternion(x=x, y=y, z=z, w=w)


def angle_from_msg(q: Quaternion) -> float:
    """geometry_msgs/Quaternion -> plane angle in [-pi, pi).

    Raises ValueError (from :func:`frames.angle_from_quaternion`) for a
    non-finite, zero or non-unit quaternion, or one that leaves the plane.
    """
    return frames.angle_from_quaternion((q.x, q.y, q.z, q.w))


def pose_to_msg(q: Sequence[float]) -> Pose:
    """Plane pose (x, y, theta) -> geometry_msgs/Pose."""
    return Pose(position=point_to_msg(q[:2]), orientation=quaternion_to_msg(q[2]))


def pose_from_msg(msg: Pose, what: str = "pose") -> np.ndarray:
    """geometry_msgs/Pose -> plane pose (x, y, theta) as a numpy (3,) array; ValueError with the reason."""
    xy = point_from_msg(msg.position, what=f"{what} position")
    try:
        theta = angle_from_msg(msg.orientation)
    except ValueError as exc:
        raise ValueError(f"{what} orientation: {exc}") from None
    return np.array([xy[0], xy[1], theta])


def check_frame(frame: str, frame_id: str, what: str = "pose") -> None:
    """Raise ValueError unless ``frame`` is empty or equal to ``frame_id``."""
    if frame not in ("", frame_id):
        raise ValueError(f"{what} is in frame '{frame}', expected '{frame_id}' (or empty)")


def pose_stamped_to_msg(q: Sequence[float], frame_id: str, stamp_ns: int = 0) -> PoseStamped:
    """Plane pose -> geometry_msgs/PoseStamped."""
    return PoseStamped(header=header(frame_id, stamp_ns), pose=pose_to_msg(q))


def pose_stamped_from_msg(msg: PoseStamped, frame_id: str, what: str = "pose") -> np.ndarray:
    """geometry_msgs/PoseStamped in ``frame_id`` (or an empty frame) -> plane pose; ValueError with the reason."""
    check_frame(msg.header.frame_id, frame_id, what)
    return pose_from_msg(msg.pose, what)


# --------------------------------------------------------------------------- paths

def object_path_to_msg(poses: np.ndarray, frame_id: str, t0_ns: int, period: float) -> Path:
    """Object poses (n, 3) -> nav_msgs/Path; waypoint k stamped t0 + k * period."""
    poses = np.asarray(poses, dtype=float).reshape(-1, 3)
    stamps = path_stamps_ns(t0_ns, len(poses), period)
    return Path(header=header(frame_id, t0_ns),
                poses=[pose_stamped_to_msg(q, frame_id, s) for q, s in zip(poses, stamps)])


def points_path_to_msg(points: np.ndarray, frame_id: str, t0_ns: int, period: float) -> Path:
    """Plane points (n, 2) (a drone's positions) -> nav_msgs/Path with identity orientations."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    stamps = path_stamps_ns(t0_ns, len(points), period)
    return Path(header=header(frame_id, t0_ns),
                poses=[PoseStamped(header=header(frame_id, s), pose=Pose(position=point_to_msg(p),
                                                                         orientation=quaternion_to_msg(0.0)))
                       for p, s in zip(points, stamps)])


def path_from_msg(msg: Path, frame_id: Optional[str] = None) -> np.ndarray:
    """nav_msgs/Path -> plane poses (n, 3); ValueError for an invalid pose or (if given) a wrong frame."""
    if frame_id is not None:
        check_frame(msg.header.frame_id, frame_id, "path")
    out = np.zeros((len(msg.poses), 3))
    for k, ps in enumerate(msg.poses):
        out[k] = pose_from_msg(ps.pose, what=f"path pose {k}")
    return out


def path_stamps_from_msg(msg: Path) -> List[int]:
    """Stamps (ns) of the poses of a nav_msgs/Path."""
    return [time_to_ns(ps.header.stamp) for ps in msg.poses]


def describe_request(request) -> str:
    """A GetPlan request as exact text (every field, floats by repr), to match a status to its request."""
    def pose(ps) -> str:
        p, o = ps.pose.position, ps.pose.orientation
        return f"{ps.header.frame_id!r}:" + ",".join(repr(float(v)) for v in (p.x, p.y, p.z, o.x, o.y, o.z, o.w))
    return f"start={pose(request.start)} goal={pose(request.goal)} tolerance={float(request.tolerance)!r}"


# --------------------------------------------------------------------------- polygons

def polygon_stamped_to_msg(vertices: np.ndarray, frame_id: str, stamp_ns: int = 0) -> PolygonStamped:
    """World-frame plane polygon (k, 2) -> geometry_msgs/PolygonStamped (Point32 (x, 0, y))."""
    pts = []
    for v in np.asarray(vertices, dtype=float).reshape(-1, 2):
        x, y3, z = frames.point_to_3d(v)
        pts.append(Point32(x=x, y=y3, z=z))
    return PolygonStamped(header=header(frame_id, stamp_ns), polygon=Polygon(points=pts))


def polygon_from_msg(msg: PolygonStamped) -> np.ndarray:
    """geometry_msgs/PolygonStamped -> plane vertices (k, 2) (float32 precision)."""
    return np.array([point_from_msg(p, "polygon vertex") for p in msg.polygon.points]).reshape(-1, 2)


def body_to_world(pose: Sequence[float], points: np.ndarray) -> np.ndarray:
    """Body-frame plane points (k, 2) -> world frame at object pose q (se2.pose_to_matrix, (3.1))."""
    g = se2.pose_to_matrix(pose)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return pts @ g[:2, :2].T + g[:2, 2]


# --------------------------------------------------------------------------- markers

@dataclass(frozen=True)
class Rgba:
    """A colour, components in [0, 1]."""

    r: float
    g: float
    b: float
    a: float = 1.0

    def msg(self) -> ColorRGBA:
        """std_msgs/ColorRGBA."""
        return ColorRGBA(r=float(self.r), g=float(self.g), b=float(self.b), a=float(self.a))

    def with_alpha(self, a: float) -> "Rgba":
        """The same colour with another alpha."""
        return Rgba(self.r, self.g, self.b, a)


START_COLOR = Rgba(0.1, 0.7, 0.2, 0.9)
GOAL_COLOR = Rgba(0.85, 0.1, 0.1, 0.9)
OBJECT_COLOR = Rgba(0.95, 0.6, 0.1, 0.35)
PATH_COLOR = Rgba(0.95, 0.6, 0.1, 1.0)
DRONE_COLOR = Rgba(0.2, 0.3, 0.9, 1.0)
CABLE_COLOR = Rgba(0.3, 0.3, 0.3, 0.5)
FORCE_COLOR = Rgba(0.8, 0.0, 0.8, 0.8)
TREE_COLOR = Rgba(0.5, 0.5, 0.5, 0.5)
TEXT_COLOR = Rgba(1.0, 1.0, 1.0, 1.0)

_LOW_FRICTION = Rgba(0.55, 0.8, 1.0, 0.8)   # ice blue
_HIGH_FRICTION = Rgba(0.55, 0.3, 0.1, 0.8)  # rough brown


def friction_color(mu: float, mu_max: float = 1.0) -> Rgba:
    """Colour of a surface by its friction coefficient: ice blue at 0 to brown at ``mu_max`` and above."""
    t = 0.0 if mu_max <= 0 else min(max(float(mu) / float(mu_max), 0.0), 1.0)
    lo, hi = _LOW_FRICTION, _HIGH_FRICTION
    return Rgba(lo.r + t * (hi.r - lo.r), lo.g + t * (hi.g - lo.g), lo.b + t * (hi.b - lo.b), lo.a)


def _marker(kind: int, ns: str, mid: int, frame_id: str, stamp_ns: int, color: Rgba,
            scale: Tuple[float, float, float]) -> Marker:
    m = Marker(header=header(frame_id, stamp_ns), ns=ns, id=int(mid), type=kind, action=Marker.ADD)
    m.pose.orientation.w = 1.0
    m.scale = Vector3(x=float(scale[0]), y=float(scale[1]), z=float(scale[2]))
    m.color = color.msg()
    m.lifetime = Duration(sec=0, nanosec=0)
    return m


def line_strip_marker(points: np.ndarray, ns: str, mid: int, frame_id: str, stamp_ns: int, color: Rgba,
                      width: float = 0.02, closed: bool = False) -> Marker:
    """LINE_STRIP through plane points (k, 2); ``closed`` repeats the first point."""
    pts = [point_to_msg(p) for p in np.asarray(points, dtype=float).reshape(-1, 2)]
    if closed and pts:
        pts.append(pts[0])
    m = _marker(Marker.LINE_STRIP, ns, mid, frame_id, stamp_ns, color, (width, 0.0, 0.0))
    m.points = pts
    return m


def line_list_marker(segments: np.ndarray, ns: str, mid: int, frame_id: str, stamp_ns: int, color: Rgba,
                     width: float = 0.01) -> Marker:
    """LINE_LIST of plane segments (m, 2, 2)."""
    m = _marker(Marker.LINE_LIST, ns, mid, frame_id, stamp_ns, color, (width, 0.0, 0.0))
    m.points = [point_to_msg(p) for p in np.asarray(segments, dtype=float).reshape(-1, 2)]
    return m


def polygon_fill_marker(vertices: np.ndarray, ns: str, mid: int, frame_id: str, stamp_ns: int,
                        color: Rgba) -> Marker:
    """TRIANGLE_LIST filling a convex plane polygon (k, 2) (a triangle fan)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    m = _marker(Marker.TRIANGLE_LIST, ns, mid, frame_id, stamp_ns, color, (1.0, 1.0, 1.0))
    pts = []
    for i in range(1, len(v) - 1):
        pts += [point_to_msg(v[0]), point_to_msg(v[i]), point_to_msg(v[i + 1])]
    m.points = pts
    return m


def text_marker(position: Sequence[float], text: str, ns: str, mid: int, frame_id: str, stamp_ns: int,
                color: Rgba = TEXT_COLOR, height: float = 0.12) -> Marker:
    """TEXT_VIEW_FACING at a plane point."""
    m = _marker(Marker.TEXT_VIEW_FACING, ns, mid, frame_id, stamp_ns, color, (0.0, 0.0, height))
    m.pose.position = point_to_msg(position)
    m.text = str(text)
    return m


def sphere_list_marker(points: np.ndarray, ns: str, mid: int, frame_id: str, stamp_ns: int, color: Rgba,
                       diameter: float = 0.1) -> Marker:
    """SPHERE_LIST at plane points (k, 2)."""
    m = _marker(Marker.SPHERE_LIST, ns, mid, frame_id, stamp_ns, color, (diameter, diameter, diameter))
    m.points = [point_to_msg(p) for p in np.asarray(points, dtype=float).reshape(-1, 2)]
    return m


def arrow_marker(start: Sequence[float], end: Sequence[float], ns: str, mid: int, frame_id: str, stamp_ns: int,
                 color: Rgba, shaft: float = 0.02) -> Marker:
    """ARROW from plane point ``start`` to ``end``."""
    m = _marker(Marker.ARROW, ns, mid, frame_id, stamp_ns, color, (shaft, 2.0 * shaft, 3.0 * shaft))
    m.points = [point_to_msg(start), point_to_msg(end)]
    return m


def delete_all_marker(frame_id: str, stamp_ns: int = 0) -> Marker:
    """DELETEALL: clears the markers of earlier messages (first in every MarkerArray published here)."""
    m = Marker(header=header(frame_id, stamp_ns), action=Marker.DELETEALL)
    m.pose.orientation.w = 1.0
    return m


def _centroid(v: np.ndarray) -> np.ndarray:
    return np.asarray(v, dtype=float).reshape(-1, 2).mean(axis=0)


def environment_markers(shapes: Iterable, frame_id: str, stamp_ns: int = 0, mu_max: float = 1.0) -> MarkerArray:
    """Environment shapes (objects with ``name``, ``friction``, world ``vertices`` (k, 2)) -> MarkerArray.

    Per shape: a filled polygon coloured by friction (:func:`friction_color`),
    its outline, and a text label "name mu=...".
    """
    markers = [delete_all_marker(frame_id, stamp_ns)]
    for i, shape in enumerate(shapes):
        v = np.asarray(shape.vertices, dtype=float).reshape(-1, 2)
        color = friction_color(shape.friction, mu_max)
        markers.append(polygon_fill_marker(v, "environment", i, frame_id, stamp_ns, color))
        markers.append(line_strip_marker(v, "environment_outline", i, frame_id, stamp_ns,
                                         color.with_alpha(1.0), width=0.01, closed=True))
        markers.append(text_marker(_centroid(v), f"{shape.name} mu={float(shape.friction):.3g}",
                                   "environment_label", i, frame_id, stamp_ns))
    return MarkerArray(markers=markers)


def object_markers(polygons: Sequence[np.ndarray], pose: Sequence[float], ns: str, mid0: int, frame_id: str,
                   stamp_ns: int, color: Rgba, label: Optional[str] = None) -> List[Marker]:
    """Outlines of the object's body-frame polygons at plane pose q, and an optional label at q."""
    out = []
    for j, poly in enumerate(polygons):
        out.append(line_strip_marker(body_to_world(pose, poly), ns, mid0 + j, frame_id, stamp_ns, color,
                                     width=0.02, closed=True))
    if label:
        out.append(text_marker(pose[:2], label, ns + "_label", mid0, frame_id, stamp_ns, color.with_alpha(1.0)))
    return out


def _world_polygons_segments(polygons: Sequence[np.ndarray], pose: Sequence[float]) -> List[np.ndarray]:
    segs = []
    for poly in polygons:
        w = body_to_world(pose, poly)
        segs.extend(np.stack([w, np.roll(w, -1, axis=0)], axis=1))
    return segs


def plan_markers(document: Mapping, frame_id: str, t0_ns: int = 0, period: float = 0.1,
                 force_scale: float = 0.02) -> MarkerArray:
    """Markers of a plan document (DESIGN.md "Plan document"): all waypoints of one plan.

    Namespaces: ``object_path`` (reference point track), ``object`` (outline at
    every waypoint, faint), ``object_start``/``object_goal`` (the request's
    poses), ``drone_path`` (one strip per drone), ``drones`` (at the last
    waypoint), ``cables`` and ``contact_forces`` (at every waypoint; forces
    scaled by ``force_scale`` m/N). All stamped ``t0_ns``.
    """
    markers = [delete_all_marker(frame_id, t0_ns)]
    polygons = [np.asarray(p, dtype=float) for p in document.get("object", {}).get("polygons", [])]
    waypoints = document.get("waypoints", [])
    request = document.get("request", {})
    for name, key, color in (("object_start", "start", START_COLOR), ("object_goal", "goal", GOAL_COLOR)):
        if key in request:
            markers += object_markers(polygons, request[key], name, 0, frame_id, t0_ns, color, label=key)
    if not waypoints:
        return MarkerArray(markers=markers)
    poses = np.array([w["object_pose"] for w in waypoints], dtype=float)
    markers.append(line_strip_marker(poses[:, :2], "object_path", 0, frame_id, t0_ns, PATH_COLOR, width=0.02))
    segs = [s for q in poses for s in _world_polygons_segments(polygons, q)]
    if segs:
        markers.append(line_list_marker(np.array(segs), "object", 0, frame_id, t0_ns, OBJECT_COLOR, width=0.005))
    drones = document.get("drones", [])
    drone_xy = [np.array(w.get("drone_positions", []), dtype=float).reshape(-1, 2) for w in waypoints]
    cables: List[np.ndarray] = []
    forces: List[np.ndarray] = []
    for q, w, dp in zip(poses, waypoints, drone_xy):
        for i, d in enumerate(drones[:len(dp)]):
            a = body_to_world(q, np.asarray(d["attachment"], dtype=float))[0]
            cables.append(np.array([a, dp[i]]))
        for c in w.get("contacts", []):
            if c.get("type") == "environment" and "force" in c:
                p = np.asarray(c["point"], dtype=float)
                forces.append(np.array([p, p + force_scale * np.asarray(c["force"], dtype=float)]))
    for i, d in enumerate(drones):
        track = np.array([dp[i] for dp in drone_xy if len(dp) > i])
        if len(track):
            markers.append(line_strip_marker(track, "drone_path", i, frame_id, t0_ns, DRONE_COLOR, width=0.015))
            markers.append(text_marker(track[-1] + np.array([0.0, 0.15]), d.get("name", f"drone_{i}"),
                                       "drone_label", i, frame_id, t0_ns, DRONE_COLOR))
    last = drone_xy[-1]
    if len(last):
        markers.append(sphere_list_marker(last, "drones", 0, frame_id, t0_ns, DRONE_COLOR, diameter=0.12))
    if cables:
        markers.append(line_list_marker(np.array(cables), "cables", 0, frame_id, t0_ns, CABLE_COLOR, width=0.004))
    if forces:
        markers.append(line_list_marker(np.array(forces), "contact_forces", 0, frame_id, t0_ns, FORCE_COLOR,
                                        width=0.006))
    return MarkerArray(markers=markers)


def tree_markers(tree: Mapping, frame_id: str, stamp_ns: int = 0) -> MarkerArray:
    """Markers of a tree JSON (docs/api.md): ``tree_edges`` (parent -> child of the reference point),
    ``tree_nodes`` (points) and ``tree_path`` (the extracted path's nodes)."""
    markers = [delete_all_marker(frame_id, stamp_ns)]
    nodes = tree.get("nodes", [])
    if not nodes:
        return MarkerArray(markers=markers)
    by_id = {n["id"]: np.asarray(n["pose"], dtype=float) for n in nodes}
    pts = np.array([by_id[n["id"]][:2] for n in nodes])
    edges = [np.array([by_id[n["parent"]][:2], by_id[n["id"]][:2]]) for n in nodes
             if n.get("parent") is not None and n["parent"] in by_id]
    if edges:
        markers.append(line_list_marker(np.array(edges), "tree_edges", 0, frame_id, stamp_ns, TREE_COLOR,
                                        width=0.003))
    m = _marker(Marker.POINTS, "tree_nodes", 0, frame_id, stamp_ns, TREE_COLOR.with_alpha(0.8), (0.02, 0.02, 0.0))
    m.points = [point_to_msg(p) for p in pts]
    markers.append(m)
    path = [by_id[i][:2] for i in tree.get("path", []) if i in by_id]
    if path:
        markers.append(line_strip_marker(np.array(path), "tree_path", 0, frame_id, stamp_ns, PATH_COLOR, width=0.01))
    return MarkerArray(markers=markers)
