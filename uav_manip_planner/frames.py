"""The plane <-> 3D convention shared by the ROS messages and the MCAP log.

The planning plane has x horizontal and y up. In 3D (frame ``world``, z up) a
plane point (x, y) is the point (x, 0, y), and a plane angle theta is a
rotation of -theta about +Y: the plane's counter-clockwise turn then shows as
counter-clockwise when the x-z plane is looked at from -Y (DESIGN.md,
"Conventions"). This module is plain math; ``ros/conversions.py`` and
``recorder.py`` build their messages from it.
"""
from __future__ import annotations

import math
from typing import Sequence, Tuple

Quaternion = Tuple[float, float, float, float]  # (x, y, z, w)

PLANE_TOLERANCE = 1e-6


def point_to_3d(p: Sequence[float]) -> Tuple[float, float, float]:
    """Plane point (x, y) -> 3D point (x, 0, y)."""
    return (float(p[0]), 0.0, float(p[1]))


def point_from_3d(p: Sequence[float]) -> Tuple[float, float]:
    """3D point (x, y3, z) -> plane point (x, z); the y3 offset is dropped."""
    return (float(p[0]), float(p[2]))


def angle_to_quaternion(theta: float) -> Quaternion:
    """Plane angle theta -> unit quaternion (x, y, z, w) of a rotation of -theta about +Y."""
    half = -0.5 * float(theta)
    return (0.0, math.sin(half), 0.0, math.cos(half))


def wrap_angle(theta: float) -> float:
    """Wrap an angle into [-pi, pi)."""
    return (float(theta) + math.pi) % (2.0 * math.pi) - math.pi


def angle_from_quaternion(q: Sequence[float], tol: float = PLANE_TOLERANCE) -> float:
    """Unit quaternion (x, y, z, w) of a rotation about Y -> plane angle in [-pi, pi).

    Raises ValueError with the reason when q is not finite, not of unit norm
    (within ``tol``), or not a rotation about the Y axis (so not in the plane).
    """
    x, y, z, w = (float(v) for v in q)
    if not all(math.isfinite(v) for v in (x, y, z, w)):
        raise ValueError(f"quaternion {tuple(q)} has a non-finite component")
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if abs(norm - 1.0) > 1e-3:
        raise ValueError(f"quaternion {tuple(q)} has norm {norm:.6g}, not 1")
    if abs(x) > tol * 10 or abs(z) > tol * 10:
        raise ValueError(
            f"quaternion {tuple(q)} is not a rotation about Y (x={x:.3g}, z={z:.3g}): the pose leaves the plane")
    return wrap_angle(-2.0 * math.atan2(y, w))


def pose_to_3d(pose: Sequence[float]) -> Tuple[Tuple[float, float, float], Quaternion]:
    """Plane pose (x, y, theta) -> (3D position, quaternion)."""
    return point_to_3d(pose[:2]), angle_to_quaternion(pose[2])


def vector_to_3d(v: Sequence[float]) -> Tuple[float, float, float]:
    """Plane vector (vx, vy) -> 3D vector (vx, 0, vy)."""
    return (float(v[0]), 0.0, float(v[1]))
