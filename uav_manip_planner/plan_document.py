"""What a plan document (DESIGN.md, "Plan document") must hold before a tool reads it.

The flight check (flight.py, ``uav-manip-fly``) and the plan checker (check.py) read documents a
user may have written or edited: :func:`document_problem` names the first field that is missing,
malformed or beyond any world the planner takes, as "path: value: why", so that neither tool
builds a physics world from it or trips over it. The format and version constants are the
writer's (plan_io.py).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import fields
from typing import Any, Optional

import numpy as np

from . import timing
from .scenario import (ATT_MODES, ENV_MODES, MAX_FORCE, MAX_FRICTION, MAX_GOAL_RADIUS, MAX_GRAVITY, MAX_LENGTH,
                       MAX_MASS, MAX_RATE, ScenarioError, _polygon, _show)

FORMAT = "uav_manip_planner/plan"
VERSION = 1
VERSION_QUASI_DYNAMIC = 2

MAX_COORDINATE = 1e6
"""m (and rad for an angle): a plan's coordinates are at most this in magnitude, far beyond any world the
planner takes (scenario.MAX_LENGTH, 1e4 m) and near enough that distances, areas and times stay exact in
floats (a pose of 1e308 overflows them)."""


def _numbers(value, shape) -> bool:
    """value is a number, or nested lists of numbers of that shape (None in shape: any length): finite,
    not a bool or a string (JSON's "1.5" is text)."""
    if not shape:
        if not isinstance(value, numbers.Real) or isinstance(value, (bool, np.bool_)):
            return False
        try:
            return math.isfinite(value)
        except OverflowError:  # an integer beyond any float
            return False
    return isinstance(value, (list, tuple, np.ndarray)) and (shape[0] is None or len(value) == shape[0]) and \
        all(_numbers(v, shape[1:]) for v in value)


def _field_problem(holder, path: str, key: str, shape=(), what: str = "a number", lo=None, lo_open=False,
                   hi=None, optional=False, why: str = "") -> Optional[str]:
    """holder[key] as the field ``path``: present (unless ``optional``), numbers of ``shape`` (``what``
    in words), a scalar within lo (excluded with lo_open; ``why``: the reason for lo) and hi, every
    coordinate of a vector within MAX_COORDINATE; the problem as "path: value: why", or None."""
    if key not in holder:
        return None if optional else f"{path}: missing"
    v = holder[key]
    if not _numbers(v, shape):
        return f"{path}: {_show(v)}: must be {what}"
    if shape and np.abs(np.asarray(v, float)).max(initial=0.0) > MAX_COORDINATE:
        return f"{path}: {_show(v)}: a coordinate beyond {MAX_COORDINATE:g} m"
    if lo is not None and (v < lo or (lo_open and v <= lo)):
        return f"{path}: {_show(v)}: must be {'>' if lo_open else '>='} {lo:g}{f' ({why})' if why else ''}"
    if hi is not None and v > hi:
        return f"{path}: {_show(v)}: must be at most {hi:g}"
    return None


def _first(problems) -> Optional[str]:
    """The first of the problems (strings or None) that is one, or None."""
    return next((p for p in problems if p), None)


def _polygon_problem(value, path: str) -> Optional[str]:
    """A polygon as the scenario file's (scenario._polygon: at least 3 distinct vertices, convex, of
    positive area, within scenario.MAX_LENGTH), as "path: value: why", or None."""
    try:
        _polygon(value, "plan", path)
    except ScenarioError as e:
        return str(e).split(": ", 1)[1]
    return None


def document_problem(doc: Any, to_fly: bool = True) -> Optional[str]:
    """The first field of a plan document that the flight or the checker (check.py) reads and that is
    missing, malformed or no world has, as "path: value: what is wrong"
    (waypoints[5].drone_positions: missing), or None.

    Checked: the format and the version (the writer's, plan_io's; a document without one is taken as
    version 1), every number finite and within the planner's world (scenario.MAX_*: gravity,
    masses, inertia, frictions, cable lengths, radii, thrust and tilt limits, speeds; coordinates
    within MAX_COORDINATE), the object's and the environment's polygons as in a scenario file, the
    drones' positions and thrusts one per drone, every contact's type, mode, point and force (a
    cable's drone one of them), the optional times, stops and quasi-dynamic steps. ``to_fly``: also
    what the flight alone asks: waypoints to fly, drones of positive mass (bodies in pymunk) and,
    where every waypoint has a time, times from 0 that increase (the checker reports those as
    violations of the plan contract instead)."""
    if not isinstance(doc, dict):
        return f"{_show(doc)}: not a plan document (a JSON object of format {FORMAT})"
    if doc.get("format") != FORMAT:
        return f"format: {_show(doc.get('format'))}: not a plan document ({FORMAT})"
    versions = (VERSION, VERSION_QUASI_DYNAMIC)
    if "version" in doc and not (type(doc["version"]) is int and doc["version"] in versions):
        return (f"version: {_show(doc['version'])}: not a version of the plan contract "
                f"({' or '.join(map(str, versions))})")
    wps = doc.get("waypoints")
    if not isinstance(wps, list):
        return "waypoints: missing" if "waypoints" not in doc else f"waypoints: {_show(wps)}: must be a list"
    if to_fly and not wps:
        return "waypoints: []: nothing to fly (a failed plan)"
    parts = {k: doc.get(k) for k in ("object", "request")}
    for k, v in parts.items():
        if not isinstance(v, dict):
            return f"{k}: missing" if k not in doc else f"{k}: {_show(v)}: must be a JSON object"
    obj, req = parts["object"], parts["request"]
    problem = _first((
        _field_problem(doc, "gravity", "gravity", lo=0.0, lo_open=True, hi=MAX_GRAVITY),
        _field_problem(obj, "object.mass", "mass", lo=0.0, lo_open=True, hi=MAX_MASS),
        _field_problem(obj, "object.com", "com", (2,), "two numbers"),
        _field_problem(obj, "object.inertia", "inertia", lo=0.0, lo_open=True),
        _field_problem(obj, "object.friction", "friction", lo=0.0, hi=MAX_FRICTION),
        _field_problem(doc, "max_penetration", "max_penetration", lo=0.0, hi=MAX_LENGTH),
        _field_problem(req, "request.start", "start", (3,), "three numbers (x, y, theta)"),
        _field_problem(req, "request.goal", "goal", (3,), "three numbers (x, y, theta)"),
        _field_problem(req, "request.goal_radius", "goal_radius", lo=0.0, lo_open=True, hi=MAX_GOAL_RADIUS),
        _field_problem(req, "request.w_r", "w_r", lo=0.0, optional=True)))
    if problem:
        return problem
    if not isinstance(doc.get("success"), bool):
        return "success: missing" if "success" not in doc else \
            f"success: {_show(doc['success'])}: must be true or false"
    if req.get("timing") is not None:
        try:
            timing.ObjectLimits(**req["timing"])
        except TypeError:
            names = ", ".join(f.name for f in fields(timing.ObjectLimits))
            return f"request.timing: {_show(req['timing'])}: must give numbers for some of {names}"
        except ValueError as e:
            return f"request.{e}"
    polys = obj.get("polygons")
    if not isinstance(polys, list) or not polys:
        return "object.polygons: missing" if "polygons" not in obj else \
            f"object.polygons: {_show(polys)}: must be a list of polygons"
    problem = _first(_polygon_problem(p, f"object.polygons[{i}]") for i, p in enumerate(polys))
    if problem:
        return problem
    env = doc.get("environment")
    if not isinstance(env, list):
        return "environment: missing" if "environment" not in doc else f"environment: {_show(env)}: must be a list"
    for i, e in enumerate(env):
        where = f"environment[{i}]"
        if not isinstance(e, dict) or not isinstance(e.get("name"), str):
            return f"{where}: {_show(e)}: must be a shape with a name, a friction and vertices"
        problem = _field_problem(e, f"{where}.friction", "friction", lo=0.0, hi=MAX_FRICTION) or \
            ("vertices" not in e and f"{where}.vertices: missing") or \
            _polygon_problem(e["vertices"], f"{where}.vertices")
        if problem:
            return problem
    drones = doc.get("drones")
    if not isinstance(drones, list) or not drones:
        return "drones: missing or empty"
    n = len(drones)
    for j, d in enumerate(drones):
        where = f"drones[{j}]"
        if not isinstance(d, dict) or not isinstance(d.get("name"), str):
            return f"{where}: {_show(d)}: must be a drone with a name"
        problem = _first((
            _field_problem(d, f"{where}.attachment", "attachment", (2,), "two numbers"),
            _field_problem(d, f"{where}.mass", "mass", lo=0.0, lo_open=to_fly, hi=MAX_MASS,
                           why="the flight simulates each drone as a body of its mass"),
            _field_problem(d, f"{where}.max_thrust", "max_thrust", lo=0.0, lo_open=True, hi=MAX_FORCE),
            _field_problem(d, f"{where}.max_tilt", "max_tilt", lo=0.0, lo_open=True, hi=0.5 * math.pi),
            _field_problem(d, f"{where}.cable_length", "cable_length", lo=0.0, lo_open=True, hi=MAX_LENGTH),
            _field_problem(d, f"{where}.radius", "radius", lo=0.0, lo_open=True, hi=MAX_LENGTH, optional=True),
            _field_problem(d, f"{where}.max_speed", "max_speed", lo=0.0, lo_open=True, hi=MAX_RATE, optional=True),
            _field_problem(d, f"{where}.max_acceleration", "max_acceleration", lo=0.0, lo_open=True, hi=MAX_RATE,
                           optional=True)))
        if problem:
            return problem
    for k, w in enumerate(wps):
        problem = _waypoint_problem(w, f"waypoints[{k}]", n)
        if problem:
            return problem
    if to_fly and all("time" in w for w in wps):
        if wps[0]["time"] != 0:
            return f"waypoints[0].time: {_show(wps[0]['time'])}: must be 0 (times are from the first waypoint)"
        for k in range(1, len(wps)):
            if not wps[k]["time"] > wps[k - 1]["time"]:
                return (f"waypoints[{k}].time: {_show(wps[k]['time'])}: must be after waypoints[{k - 1}].time "
                        f"({_show(wps[k - 1]['time'])})")
    return None


def _waypoint_problem(w, where: str, n: int) -> Optional[str]:
    """document_problem's checks of one waypoint (``n`` drones)."""
    if not isinstance(w, dict):
        return f"{where}: {_show(w)}: must be a JSON object"
    per_drone = f"{n} pairs of numbers, one per drone"
    problem = _first((
        _field_problem(w, f"{where}.object_pose", "object_pose", (3,), "three numbers (x, y, theta)"),
        _field_problem(w, f"{where}.drone_positions", "drone_positions", (n, 2), per_drone),
        _field_problem(w, f"{where}.thrusts", "thrusts", (n, 2), per_drone),
        _field_problem(w, f"{where}.time", "time", optional=True)))
    if problem:
        return problem
    if "stop" in w and not isinstance(w["stop"], (bool, np.bool_)):
        return f"{where}.stop: {_show(w['stop'])}: must be true or false"
    qd = w.get("quasi_dynamic")
    if qd is not None:
        if not isinstance(qd, dict):
            return f"{where}.quasi_dynamic: {_show(qd)}: must be a JSON object (velocity, time_step)"
        problem = _field_problem(qd, f"{where}.quasi_dynamic.velocity", "velocity", (3,), "three numbers") or \
            _field_problem(qd, f"{where}.quasi_dynamic.time_step", "time_step")
        if problem:
            return problem
    contacts = w.get("contacts")
    if not isinstance(contacts, list):
        return f"{where}.contacts: {'missing' if 'contacts' not in w else 'must be a list'}"
    for i, c in enumerate(contacts):
        at = f"{where}.contacts[{i}]"
        kind = c.get("type") if isinstance(c, dict) else None
        if kind not in ("environment", "attachment"):
            return f"{at}: {_show(c)}: must be a contact of type environment or attachment"
        modes = ENV_MODES if kind == "environment" else ATT_MODES
        if c.get("mode") not in modes:
            return f"{at}.mode: {_show(c.get('mode'))}: must be one of {', '.join(modes)} ({kind} contact)"
        problem = _first((
            _field_problem(c, f"{at}.point", "point", (2,), "two numbers"),
            _field_problem(c, f"{at}.force", "force", (2,), "two numbers")))
        if problem:
            return problem
        if kind == "environment":
            problem = _field_problem(c, f"{at}.normal", "normal", (2,), "two numbers") or \
                _field_problem(c, f"{at}.mu", "mu", lo=0.0)
        elif not (type(c.get("drone")) is int and 0 <= c["drone"] < n):
            problem = f"{at}.drone: {_show(c.get('drone'))}: must be a drone's index, 0 to {n - 1}"
        if problem:
            return problem
    return None
