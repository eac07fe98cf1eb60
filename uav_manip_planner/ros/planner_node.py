"""Node ``uav_manip_planner`` (executable ``planner_node``): the plan services (DESIGN.md, "ROS 2 interface").

Interface (``~`` is the node's name, ``/uav_manip_planner`` by default):

- service ``~/plan`` (``nav_msgs/srv/GetPlan``): ``start`` and ``goal`` are
  object poses in ``frame_id`` (or an empty frame), ``tolerance`` the goal
  radius (0: the ``goal_radius`` parameter, whose 0 is the scenario
  variant's). The response's ``plan`` is the object's path; empty means no
  plan, the reason is logged and published on ``~/status``.
- service ``~/<drone>/plan`` per drone of the scenario: the same request
  answered with that drone's positions. A request is planned once; its
  result is cached by request content (request poses, goal radius and every
  parameter that changes the answer), so ``~/plan`` and ``~/<drone>/plan``
  with the same request give waypoint k of one plan at the same stamp.
- topics, transient local: ``~/object_path`` and ``~/<drone>/path``
  (``nav_msgs/Path``), ``~/plan_markers`` and ``~/tree_markers``
  (``visualization_msgs/MarkerArray``), ``~/status``
  (``diagnostic_msgs/DiagnosticStatus``, keeps the last 10).

Threading: planning runs in one worker thread; service callbacks (a
reentrant group of a multi-threaded executor) validate the request, then
wait for its job, so the node answers parameter services and bad requests
while it plans. A request identical to a queued or running one joins it;
others are queued up to ``max_queued_requests``, beyond that refused with a
status. SIGINT/SIGTERM abort the running plan (``should_stop``) and the node
exits within 2 s.

No physics here: requests are checked with ``api.check_request`` and planned
with ``api.plan``; :mod:`.conversions` turns the plan document into messages.
"""
from __future__ import annotations

import collections
import itertools
import math
import os
import queue
import sys
import threading
import time
import traceback
from dataclasses import dataclass, field, fields
from functools import partial
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from visualization_msgs.msg import MarkerArray

from . import common, conversions as cv

NODE_NAME = "uav_manip_planner"
STATUS_NAME = "uav_manip_planner: plan"
#: Executor threads. Each waiting plan request holds one; two are kept for parameters and bad requests.
NUM_THREADS = 16
MAX_WAITING = NUM_THREADS - 2
OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


@dataclass(frozen=True)
class Settings:
    """The node's parameters (config/planner.yaml documents each)."""

    scenario: str = "square_on_surface"
    variant: str = "1"
    planner: str = "default"
    seed: int = 0
    time_limit: float = 60.0
    goal_radius: float = 0.0
    frame_id: str = "world"
    record_dir: str = ""
    waypoint_period: float = 0.1
    max_queued_requests: int = 4


def _descriptors() -> Dict[str, Any]:
    c = common
    return {
        "scenario": c.string_descriptor(
            "scenario: a name in the installed scenarios/ (e.g. square_on_surface) or a path to a YAML",
            "an existing scenario; set together with 'variant' when the variant differs"),
        "variant": c.variant_descriptor(),
        "planner": c.string_descriptor("planner options by name", "one of: " + ", ".join(c.api().PLANNERS)),
        "seed": c.integer_descriptor("random seed of the planner (same seed, same plan)", 0, 2**31 - 1),
        "time_limit": c.double_descriptor("planning time limit of one request, s", 0.0, 86400.0, "> 0"),
        "goal_radius": c.double_descriptor(
            "goal radius used when a request's tolerance is 0; 0 = the scenario variant's", 0.0, 1000.0, ">= 0"),
        "frame_id": c.string_descriptor("frame of every published pose and of the requests (empty also accepted)",
                                        "a valid frame name"),
        "record_dir": c.string_descriptor("folder for one MCAP log per planned request; empty: no log"),
        "waypoint_period": c.double_descriptor("seconds between the stamps of consecutive path waypoints",
                                               0.0, 3600.0, "> 0"),
        "max_queued_requests": c.integer_descriptor(
            "plan requests waiting behind the running one before new ones are refused", 0, MAX_WAITING - 1),
    }


@dataclass
class Outcome:
    """The answer to one planned request (or a refusal): paths, markers, status."""

    request_id: int
    success: bool
    reason: str
    object_path: Path
    drone_paths: Dict[str, Path]
    level: bytes = OK
    values: Dict[str, Any] = field(default_factory=dict)
    cacheable: bool = True


@dataclass
class Job:
    """One request to plan: its inputs and, once ``done`` is set, its outcome."""

    request_id: int
    key: Tuple
    settings: Settings
    scenario: Any
    start: np.ndarray
    goal: np.ndarray
    goal_radius: Optional[float]  # None: the scenario's
    drone_tokens: List[str]
    request_text: str = ""
    done: threading.Event = field(default_factory=threading.Event)
    outcome: Optional[Outcome] = None


def _tolerance(value: float) -> float:
    """GetPlan's float32 tolerance -> the shortest decimal that float32 rounds to it (0.2f -> 0.2)."""
    v = float(value)
    if not math.isfinite(v):
        return v
    return float(np.format_float_positional(np.float32(v), unique=True, trim="-"))


class PlannerNode(Node):
    """The planner node; see the module docstring for its interface."""

    def __init__(self, **kwargs) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self._fqn = self.get_fully_qualified_name()
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._request_ids = itertools.count(1)
        self._cache: "collections.OrderedDict[Tuple, Outcome]" = collections.OrderedDict()
        self._cache_size = 16
        self._jobs: Dict[Tuple, Job] = {}      # queued or running, by key
        self._queue: "queue.Queue[Job]" = queue.Queue()
        self._running: Optional[Job] = None
        self._waiting = 0
        self._pending: Optional[Tuple[Settings, Any]] = None
        self._cb = ReentrantCallbackGroup()
        self._drone_services: Dict[str, Any] = {}
        self._drone_publishers: Dict[str, Any] = {}
        self._drone_tokens: List[str] = []

        # parameters: declared, validated together, then guarded by the callbacks
        descr = _descriptors()
        defaults = Settings()
        for f in fields(Settings):
            self.declare_parameter(f.name, getattr(defaults, f.name), descr[f.name])
        values = {f.name: self.get_parameter(f.name).value for f in fields(Settings)}
        settings, scenario = self._validate(values, reload=True)
        self._settings = settings
        self._scenario = scenario
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._post_set_parameters)

        latched = common.latched_qos()
        self._object_path_pub = self.create_publisher(Path, "~/object_path", latched)
        self._plan_markers_pub = self.create_publisher(MarkerArray, "~/plan_markers", latched)
        self._tree_markers_pub = self.create_publisher(MarkerArray, "~/tree_markers", latched)
        self._status_pub = self.create_publisher(DiagnosticStatus, "~/status", common.latched_qos(10))
        self._plan_srv = self.create_service(GetPlan, "~/plan", self._on_plan, callback_group=self._cb)
        self._sync_drones()

        self._worker = threading.Thread(target=self._worker_loop, name="planner", daemon=True)
        self._worker.start()
        self._publish_status(OK, f"ready: scenario {scenario.name} variant {settings.variant}",
                             {"state": "ready", "scenario": scenario.name, "variant": settings.variant,
                              "drones": ",".join(d.name for d in scenario.drones)})
        self.get_logger().info(
            f"ready: scenario {scenario.name!r} variant {settings.variant!r}, drones "
            f"{[d.name for d in scenario.drones]}, services {self.resolve_service_name('~/plan')} and "
            f"{[self.resolve_service_name(f'~/{t}/plan') for t in self._drone_tokens]}")

    # ------------------------------------------------------------------ parameters

    def _validate(self, values: Dict[str, Any], reload: bool) -> Tuple[Settings, Any]:
        """Parameter values -> (Settings, Scenario); ValueError with the reason for a bad value."""
        try:
            s = Settings(scenario=str(values["scenario"]), variant=common.variant_str(values["variant"]),
                         planner=str(values["planner"]), seed=int(values["seed"]),
                         time_limit=float(values["time_limit"]), goal_radius=float(values["goal_radius"]),
                         frame_id=str(values["frame_id"]), record_dir=str(values["record_dir"]),
                         waypoint_period=float(values["waypoint_period"]),
                         max_queued_requests=int(values["max_queued_requests"]))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"bad parameter value: {exc}") from None
        api = common.api()
        try:
            api.planner_options(s.planner)
        except (ValueError, KeyError) as exc:
            raise ValueError(str(exc).strip("'\"")) from None
        common.check_positive("time_limit", s.time_limit)
        common.check_positive("waypoint_period", s.waypoint_period)
        if not (math.isfinite(s.goal_radius) and s.goal_radius >= 0):
            raise ValueError(f"goal_radius must be >= 0 (0: the scenario's), got {s.goal_radius!r}")
        if s.seed < 0:
            raise ValueError(f"seed must be >= 0, got {s.seed}")
        if not 0 <= s.max_queued_requests < MAX_WAITING:
            raise ValueError(f"max_queued_requests must be in [0, {MAX_WAITING - 1}], got {s.max_queued_requests}")
        common.check_frame_id(s.frame_id)
        common.check_record_dir(s.record_dir)
        if not s.scenario:
            raise ValueError("scenario is empty: give a scenario name or a YAML path")
        scenario = self._scenario if not reload else None
        if reload:
            try:
                scenario = api.load_scenario(s.scenario, s.variant)
            except (ValueError, OSError) as exc:  # ScenarioError is a ValueError
                raise ValueError(f"scenario {s.scenario!r} variant {s.variant!r}: {exc}") from None
        return s, scenario

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Validate a parameter change as a whole (the new values with the unchanged ones)."""
        with self._lock:
            values = {f.name: getattr(self._settings, f.name) for f in fields(Settings)}
            changed = {p.name for p in params if p.name in values}
            for p in params:
                if p.name in values:
                    values[p.name] = p.value
            try:
                settings, scenario = self._validate(values, reload=bool(changed & {"scenario", "variant"}))
            except ValueError as exc:
                reason = str(exc)
                if len(changed & {"scenario", "variant"}) == 1 and "no such variant" in reason:
                    reason += " (to change both, set 'scenario' and 'variant' in one set_parameters_atomically call)"
                self.get_logger().warn(f"parameter change refused: {reason}")
                return SetParametersResult(successful=False, reason=reason)
            self._pending = (settings, scenario)
        return SetParametersResult(successful=True)

    def _post_set_parameters(self, params) -> None:
        """Apply a validated change; a new scenario brings its drones' services and topics."""
        with self._lock:
            if self._pending is None:
                return
            settings, scenario = self._pending
            self._pending = None
            new_scenario = scenario is not self._scenario
            self._settings, self._scenario = settings, scenario
            if new_scenario:
                self._sync_drones()
        if new_scenario:
            self.get_logger().info(f"scenario now {scenario.name!r} variant {settings.variant!r}")
            self._publish_status(OK, f"ready: scenario {scenario.name} variant {settings.variant}",
                                 {"state": "ready", "scenario": scenario.name, "variant": settings.variant,
                                  "drones": ",".join(d.name for d in scenario.drones)})

    def _sync_drones(self) -> None:
        """One ``~/<drone>/plan`` service and ``~/<drone>/path`` topic per drone of the current scenario."""
        tokens = common.unique_tokens(d.name for d in self._scenario.drones)
        for tok in list(self._drone_services):
            if tok not in tokens:
                self.destroy_service(self._drone_services.pop(tok))
                self.destroy_publisher(self._drone_publishers.pop(tok))
        for i, tok in enumerate(tokens):
            if tok not in self._drone_services:
                self._drone_publishers[tok] = self.create_publisher(Path, f"~/{tok}/path", common.latched_qos())
                self._drone_services[tok] = self.create_service(
                    GetPlan, f"~/{tok}/plan", partial(self._on_plan, drone=tok), callback_group=self._cb)
        self._drone_tokens = tokens

    # ------------------------------------------------------------------ status

    def _publish_status(self, level: bytes, message: str, values: Dict[str, Any]) -> None:
        if self._stop.is_set():
            return  # the context is going down: nothing can be published any more
        msg = DiagnosticStatus(level=level, name=STATUS_NAME, message=message, hardware_id=NODE_NAME,
                               values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()])
        try:
            self._status_pub.publish(msg)
        except Exception:  # noqa: BLE001 - the context may be shutting down
            pass

    def _now_ns(self) -> int:
        try:
            return self.get_clock().now().nanoseconds
        except Exception:  # noqa: BLE001 - destroyed at shutdown
            return time.time_ns()

    def _empty_path(self, frame_id: str) -> Path:
        return Path(header=cv.header(frame_id, self._now_ns()))

    def _reject(self, request_id: int, reason: str, frame_id: str, drone: Optional[str],
                level: bytes = ERROR, state: str = "rejected", request_text: str = "") -> Path:
        what = "rejected" if state == "rejected" else "refused"
        if self._stop.is_set():
            return self._empty_path(frame_id)
        self.get_logger().warn(f"request {request_id}{' (' + drone + ')' if drone else ''} {what}: {reason}")
        self._publish_status(level, f"request {request_id} {what}: {reason}",
                             {"request_id": request_id, "state": state, "success": False, "reason": reason,
                              "service": drone or "plan", "planning_time_s": 0.0, "tree_nodes": 0,
                              "request": request_text})
        return self._empty_path(frame_id)

    # ------------------------------------------------------------------ services

    def _on_plan(self, request: GetPlan.Request, response: GetPlan.Response, drone: Optional[str] = None):
        """``~/plan`` and ``~/<drone>/plan``: validate, then answer from the cache or the job's result."""
        try:
            response.plan = self._answer(request, drone)
        except Exception as exc:  # noqa: BLE001 - a service callback must never raise
            self.get_logger().error(f"plan request failed: {exc}\n{traceback.format_exc()}")
            response.plan = Path()
        return response

    def _answer(self, request: GetPlan.Request, drone: Optional[str]) -> Path:
        with self._lock:
            request_id = next(self._request_ids)
            settings, scenario = self._settings, self._scenario
            tokens = list(self._drone_tokens)
        frame = settings.frame_id
        text = cv.describe_request(request)
        reject = partial(self._reject, request_id, frame_id=frame, drone=drone, request_text=text)
        if self._stop.is_set():
            return reject("node is shutting down", level=WARN, state="refused")
        if drone is not None and drone not in tokens:
            return reject(f"drone {drone!r} is not in scenario {scenario.name!r}")
        try:
            start = cv.pose_stamped_from_msg(request.start, frame, "start")
            goal = cv.pose_stamped_from_msg(request.goal, frame, "goal")
            tol = _tolerance(request.tolerance)
            if not math.isfinite(tol) or tol < 0:
                raise ValueError(f"tolerance {request.tolerance!r} must be a finite goal radius >= 0 "
                                 f"(0: the goal_radius parameter)")
            radius = tol if tol > 0 else (settings.goal_radius if settings.goal_radius > 0 else None)
            common.api().check_request(scenario, start, goal, radius if radius is not None else scenario.goal_radius)
        except ValueError as exc:
            return reject(str(exc))

        key = (settings.scenario, settings.variant, settings.planner, settings.seed, settings.time_limit,
               settings.frame_id, settings.waypoint_period, tuple(start.tolist()), tuple(goal.tolist()), radius)
        with self._lock:
            cached = self._cache.get(key)
            job = self._jobs.get(key)
            if cached is not None:
                self._cache.move_to_end(key)
            elif self._waiting >= MAX_WAITING:  # each waiting request holds an executor thread
                return reject(f"planner busy: {self._waiting} requests are waiting for plans; call again later",
                              level=WARN, state="refused")
            elif job is None:
                queued = len(self._jobs) - (1 if self._running is not None else 0)
                if queued >= settings.max_queued_requests and self._jobs:
                    return reject(
                        f"planner busy: request {self._running.request_id if self._running else '?'} "
                        f"is planning and {queued} wait (max_queued_requests={settings.max_queued_requests}); "
                        f"call again later", level=WARN, state="refused")
                job = Job(request_id, key, settings, scenario, start, goal, radius, tokens, text)
                self._jobs[key] = job
                position = queued + (1 if self._running is not None else 0)
                self._queue.put(job)
                if position:
                    self._publish_status(OK, f"request {request_id} queued behind {position} request(s)",
                                         {"request_id": request_id, "state": "queued", "position": position,
                                          "request": text})
            if cached is None:
                self._waiting += 1
        if cached is not None:
            return self._reply(request_id, cached, drone, cached.request_id, text)
        try:
            while not job.done.wait(0.05):
                if self._stop.is_set():
                    return reject("node is shutting down", level=WARN, state="refused")
        finally:
            with self._lock:
                self._waiting -= 1
        return self._reply(request_id, job.outcome, drone, job.request_id, text)

    def _reply(self, request_id: int, outcome: Outcome, drone: Optional[str], from_request: int,
               request_text: str) -> Path:
        """The path of ``drone`` (None: the object) from an outcome; a status unless this is the planned request."""
        path = outcome.object_path if drone is None else outcome.drone_paths.get(drone, Path())
        if request_id != from_request:
            values = dict(outcome.values)
            values.update(request_id=request_id, planned_by_request=from_request, service=drone or "plan",
                          state="answered from cache", request=request_text)
            self._publish_status(outcome.level, f"request {request_id}: answered from the plan of request "
                                 f"{from_request}: {outcome.reason}", values)
        return path

    # ------------------------------------------------------------------ planning

    def _worker_loop(self) -> None:
        while not self._stop.is_set():
            try:
                job = self._queue.get(timeout=0.1)
            except queue.Empty:
                continue
            with self._lock:
                self._running = job
            try:
                job.outcome = self._plan(job)
            except Exception as exc:  # noqa: BLE001 - report, never lose the answer
                self.get_logger().error(f"request {job.request_id}: planner error: {exc}\n{traceback.format_exc()}")
                job.outcome = Outcome(job.request_id, False, f"planner error: {exc}",
                                      self._empty_path(job.settings.frame_id), {}, ERROR,
                                      {"request_id": job.request_id, "success": False}, cacheable=False)
                self._publish_status(ERROR, f"request {job.request_id}: planner error: {exc}", job.outcome.values)
            finally:
                with self._lock:
                    self._running = None
                    self._jobs.pop(job.key, None)
                    if job.outcome is not None and job.outcome.cacheable:
                        self._cache[job.key] = job.outcome
                        while len(self._cache) > self._cache_size:
                            self._cache.popitem(last=False)
                job.done.set()

    def _plan(self, job: Job) -> Outcome:
        """Run api.plan for a job, publish its paths and markers, record it, and return the outcome."""
        s, sc = job.settings, job.scenario
        log = self.get_logger()
        log.info(f"request {job.request_id}: planning {sc.name} variant {s.variant} from {job.start.tolist()} "
                 f"to {job.goal.tolist()} (planner {s.planner}, seed {s.seed}, time limit {s.time_limit} s)")
        self._publish_status(OK, f"request {job.request_id}: planning",
                             {"request_id": job.request_id, "state": "planning"})
        last = [time.monotonic()]

        def progress(nodes: int, sampled: int, min_goal_distance: float) -> None:
            now = time.monotonic()
            if now - last[0] >= 1.0:
                last[0] = now
                self._publish_status(OK, f"request {job.request_id}: planning, {nodes} nodes",
                                     {"request_id": job.request_id, "state": "planning", "tree_nodes": nodes,
                                      "sampled_nodes": sampled, "min_goal_distance": min_goal_distance})

        t0 = time.monotonic()
        result = common.api().plan(sc, s.variant, planner=s.planner, seed=s.seed, time_limit=s.time_limit,
                                   start=job.start, goal=job.goal, goal_radius=job.goal_radius,
                                   progress=progress, should_stop=self._stop.is_set)
        wall = time.monotonic() - t0
        doc = result.document or {}
        stats = doc.get("stats", {})
        cancelled = self._stop.is_set() and not result.success
        if cancelled:  # shutting down: the context is gone, report on stderr only
            sys.stderr.write(f"[{self._fqn}] request {job.request_id}: planning cancelled by shutdown "
                             f"after {wall:.2f} s\n")
            empty = Path(header=cv.header(s.frame_id, time.time_ns()))
            return Outcome(job.request_id, False, result.reason, empty, {t: empty for t in job.drone_tokens},
                           WARN, {"request_id": job.request_id, "state": "cancelled"}, cacheable=False)
        t0_ns = self._now_ns()
        waypoints = doc.get("waypoints", []) if result.success else []
        if waypoints:
            poses = np.array([w["object_pose"] for w in waypoints], dtype=float)
            object_path = cv.object_path_to_msg(poses, s.frame_id, t0_ns, s.waypoint_period)
            drone_paths = {}
            for i, tok in enumerate(job.drone_tokens):
                pts = np.array([w["drone_positions"][i] for w in waypoints], dtype=float)
                drone_paths[tok] = cv.points_path_to_msg(pts, s.frame_id, t0_ns, s.waypoint_period)
        else:
            object_path = Path(header=cv.header(s.frame_id, t0_ns))
            drone_paths = {tok: Path(header=cv.header(s.frame_id, t0_ns)) for tok in job.drone_tokens}
        values: Dict[str, Any] = {
            "request_id": job.request_id, "state": "done",
            "success": bool(result.success), "reason": result.reason,
            "planning_time_s": stats.get("planning_time_s", round(wall, 6)),
            "tree_nodes": stats.get("tree_nodes", len((result.tree or {}).get("nodes", []))),
            "sampled_nodes": stats.get("sampled_nodes", ""), "path_nodes": len(waypoints),
            "min_goal_distance": stats.get("min_goal_distance", ""), "scenario": sc.name, "variant": s.variant,
            "planner": s.planner, "seed": s.seed,
            "goal_radius": job.goal_radius if job.goal_radius is not None else sc.goal_radius,
            "request": job.request_text,
        }
        level = OK if result.success else WARN
        try:
            markers = (cv.plan_markers(doc if result.success else
                                       {"request": doc.get("request", {}), "object": doc.get("object", {})},
                                       s.frame_id, t0_ns, s.waypoint_period),
                       cv.tree_markers(result.tree or {}, s.frame_id, t0_ns))
        except Exception as exc:  # noqa: BLE001 - markers are a view; the answer stands
            log.error(f"request {job.request_id}: markers failed: {exc}")
            values["markers_error"] = str(exc)
            markers = None
        if s.record_dir:
            self._record(job, result, values)
            if "record_error" in values:
                level = WARN  # the plan stands; its log is missing
        message = f"request {job.request_id}: {'plan found' if result.success else 'no plan'}: {result.reason}"
        if "record_error" in values:
            message += f" (MCAP log failed: {values['record_error']})"
        line = f"{message} ({values['tree_nodes']} nodes, {len(waypoints)} waypoints, {wall:.2f} s)"
        # rclpy fixes a call site's severity at its first call: one site per severity
        if result.success:
            log.info(line)
        else:
            log.warning(line)
        # the topics carry what the answer says: this plan, or an empty path for no plan
        self._object_path_pub.publish(object_path)
        for tok, path in drone_paths.items():
            pub = self._drone_publishers.get(tok)
            if pub is not None:
                pub.publish(path)
        if markers is not None:
            self._plan_markers_pub.publish(markers[0])
            self._tree_markers_pub.publish(markers[1])
        self._publish_status(level, message, values)
        return Outcome(job.request_id, bool(result.success), result.reason, object_path, drone_paths, level,
                       values)

    def _record(self, job: Job, result, values: Dict[str, Any]) -> None:
        """Write the run's MCAP log; an error is reported in ``values`` and logged, never raised."""
        s = job.settings
        try:
            from .. import recorder  # noqa: WPS433 - optional at import time
            os.makedirs(s.record_dir, exist_ok=True)
            path = os.path.join(s.record_dir, recorder.run_file_name(job.scenario.name, s.variant, job.request_id))
            recorder.record_run(path, result.document, result.tree)
            values["record_file"] = path
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f"request {job.request_id}: MCAP log failed: {exc}\n{traceback.format_exc()}")
            values["record_error"] = f"{type(exc).__name__}: {exc}"

    # ------------------------------------------------------------------ shutdown

    def stop(self, timeout: float = 1.0) -> None:
        """Abort the running plan, release waiting requests, join the worker (at most ``timeout`` s)."""
        self._stop.set()
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                if self._waiting == 0:
                    break
            time.sleep(0.01)
        self._worker.join(max(0.0, end - time.monotonic()))


def main(args=None) -> int:
    """Entry point of ``planner_node``."""
    code = common.run(PlannerNode, args=args, num_threads=NUM_THREADS)
    sys.exit(code)


if __name__ == "__main__":
    main()
