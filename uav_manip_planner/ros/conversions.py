"""Plane <-> ROS message conversions: poses, paths and polygons in, checked; and out.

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

Markers and every topic of a plan are built by :mod:`uav_manip_planner.messages`
(rclpy-free, shared with the MCAP recorder and the live view) and turned
into rclpy messages by :mod:`.topics`.

Stamps are integer nanoseconds (``t0_ns``) so that path k of every path of
one plan carries exactly the same stamp.
"""
from __future__ import annotations

import math
from typing import List, Optional, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Point32, Polygon, PolygonStamped, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Path
from std_msgs.msg import Header

from .. import frames, messages

__all__ = [
    "OFF_PLANE_TOLERANCE", "time_msg", "time_to_ns", "header", "point_to_msg", "point_from_msg",
    "quaternion_to_msg", "angle_from_msg", "pose_to_msg", "pose_from_msg", "pose_stamped_to_msg",
    "pose_stamped_from_msg", "check_frame", "describe_request", "path_stamps_ns", "object_path_to_msg",
    "points_path_to_msg",
    "path_from_msg", "path_stamps_from_msg", "polygon_stamped_to_msg", "polygon_from_msg", "body_to_world",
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


#: The fields of a plan request besides its poses, in the order a description lists them (GetPlan's
#: tolerance, PlanManipulation's others).
REQUEST_FIELDS = ("tolerance", "goal_radius", "planner", "seed", "time_limit")


def describe_request(request) -> str:
    """A GetPlan or PlanManipulation request as exact text (every field, floats by repr), to match a
    status to its request. GetPlan's tolerance is a float32 on the wire: it is written as the
    float32 it becomes, so that the client's request (a Python float, 0.2) and the node's
    (0.20000000298023224) read alike."""
    def pose(ps) -> str:
        p, o = ps.pose.position, ps.pose.orientation
        return f"{ps.header.frame_id!r}:" + ",".join(repr(float(v)) for v in (p.x, p.y, p.z, o.x, o.y, o.z, o.w))
    parts = [f"start={pose(request.start)}", f"goal={pose(request.goal)}"]
    for name in REQUEST_FIELDS:
        if hasattr(request, name):
            value = getattr(request, name)
            value = float(np.float32(value)) if name == "tolerance" else value
            parts.append(f"{name}={value!r}")
    return " ".join(parts)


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


body_to_world = messages.body_to_world
