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
- service and action ``~/plan_manipulation`` (``uav_manip_msgs``, when
  installed; :mod:`.manipulation`): every drone path, thrust and cable mode
  in one answer, error codes, per-request planner, seed and time limit;
  the action with feedback and cancel. Same worker, queue and cache.
- topics: those of :mod:`uav_manip_planner.messages` with the node's name as
  prefix (paths, drone trajectory, markers, ``/tf`` and ``/tf_static``,
  published by :class:`.topics.PlanTopics`: the latched ones at once, the
  per-waypoint ones played at their stamps), the same messages its MCAP
  logs record; ``~/status`` (``diagnostic_msgs/DiagnosticStatus``, keeps the
  last STATUS_DEPTH = 100).

Threading: planning runs in one worker thread (:mod:`.jobs`); the plan
services are coroutines: a request is checked at once and then awaits its
job without holding an executor thread, so every request is answered (a
plan, or a prompt refusal on ``~/status`` saying why and when to retry) and
the node answers parameter services and bad requests while it plans. The
plan services keep up to ``SERVICE_QUEUE_DEPTH`` requests in their queues
(docs/reliability.md). A request identical to a queued or running one joins
it; others are queued up to ``max_queued_requests``, beyond that refused
with a status. SIGINT/SIGTERM abort the running plan and the node exits
within 2 s.

No physics here: requests are checked with ``api.check_request`` and planned
with ``api.plan``; :mod:`.conversions` turns the plan document into messages.
"""
from __future__ import annotations

import math
import sys
import threading
import time
import traceback
from dataclasses import dataclass, fields
from functools import partial
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.task import Future

from .. import messages
from . import common, conversions as cv, jobs
from .topics import PlanTopics, from_dict, to_ros

NODE_NAME = "uav_manip_planner"
STATUS_DEPTH = 100  # statuses ~/status keeps for reliable delivery and late subscribers
STATUS_NAME = "uav_manip_planner: plan"
#: Executor threads (waiting plan requests hold none).
NUM_THREADS = 4
#: The largest max_queued_requests.
MAX_QUEUED = 64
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
        "seed": c.integer_descriptor("random seed of the planner (same seed, same plan)", 0,
                                   c.api().MAX_SEED),
        "time_limit": c.double_descriptor("planning time limit of one request, s", 0.0, 86400.0, "> 0"),
        "goal_radius": c.double_descriptor(
            "goal radius used when a request's tolerance is 0; 0 = the scenario variant's", 0.0,
            jobs.MAX_GOAL_RADIUS, ">= 0"),
        "frame_id": c.string_descriptor("frame of every published pose and of the requests (empty also accepted)",
                                        "a valid frame name"),
        "record_dir": c.string_descriptor("folder for one MCAP log per planned request; empty: no log"),
        "waypoint_period": c.double_descriptor("seconds between the stamps of consecutive path waypoints",
                                               0.0, 3600.0, "> 0"),
        "max_queued_requests": c.integer_descriptor(
            "plan requests waiting behind the running one before new ones are refused", 0, MAX_QUEUED),
    }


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
        self._lock = threading.RLock()       # guards settings, scenario and the drone interfaces
        self._pending: Optional[Tuple[Settings, Any]] = None
        self._cb = ReentrantCallbackGroup()
        self._drone_services: Dict[str, Any] = {}
        self._drone_tokens: List[str] = []
        self._last_progress: Dict[int, float] = {}   # request id -> time of its last progress status

        # parameters: declared, validated together, then guarded by the callbacks
        descr = _descriptors()
        defaults = Settings()
        for f in fields(Settings):
            self.declare_parameter(f.name, getattr(defaults, f.name), descr[f.name])
        values = {f.name: self.get_parameter(f.name).value for f in fields(Settings)}
        settings, scenario = self._validate(values, reload=True)
        self._settings = settings
        self._scenario = scenario
        if settings.record_dir:
            from .. import recorder  # noqa: WPS433
            recorder.clean_record_dir(settings.record_dir)  # of a node killed while it wrote
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._post_set_parameters)

        self._status_topic = messages.topic(messages.STATUS, self._fqn)
        self._topics = PlanTopics(self, self._fqn, exclude=[self._status_topic])
        # deep enough for a burst of requests (each gives up to three statuses) to reach a subscriber whole
        self._status_pub = self.create_publisher(DiagnosticStatus, "~/status", common.latched_qos(STATUS_DEPTH))
        # waiting requests are coroutines woken by this guard condition (and the timer, should a wake be missed)
        self._wake = self.create_guard_condition(lambda: None, callback_group=self._cb)
        self._wake_timer = self.create_timer(0.25, lambda: None, callback_group=self._cb)
        self.jobs = jobs.JobRunner(on_start=self._job_started, on_progress=self._job_progress,
                                   on_finish=self._job_finished, log=self._log_error,
                                   max_queued=settings.max_queued_requests)
        self._plan_srv = self.create_service(GetPlan, "~/plan", self._on_plan, callback_group=self._cb,
                                             qos_profile=common.service_qos())
        self._sync_drones()
        self._manipulation = self._serve_manipulation()
        self._name_watch = common.watch_duplicate_name(
            self, on_duplicate=lambda message: self._publish_status(ERROR, message, {"state": "duplicate name"}))

        self._publish_status(OK, f"ready: scenario {scenario.name} variant {settings.variant}",
                             {"state": "ready", "scenario": scenario.name, "variant": settings.variant,
                              "drones": ",".join(d.name for d in scenario.drones)})
        self.get_logger().info(
            f"ready: scenario {scenario.name!r} variant {settings.variant!r}, drones "
            f"{[d.name for d in scenario.drones]}, services {self.resolve_service_name('~/plan')} and "
            f"{[self.resolve_service_name(f'~/{t}/plan') for t in self._drone_tokens]}"
            + (f", service and action {self._manipulation.name}" if self._manipulation is not None else ""))

    def _serve_manipulation(self):
        """The PlanManipulation service and action (:mod:`.manipulation`); None without ``uav_manip_msgs``."""
        try:
            from .manipulation import ManipulationServer
            return ManipulationServer(self)
        except Exception as exc:  # noqa: BLE001 - ImportError, or its type support not found
            self.get_logger().warning(f"no ~/plan_manipulation service and action: uav_manip_msgs not usable "
                                      f"({type(exc).__name__}: {exc}); the GetPlan services are served")
            return None

    def plan_context(self) -> Tuple[Settings, Any, List[str]]:
        """The current settings, scenario and drone tokens (for requests of other interfaces)."""
        with self._lock:
            return self._settings, self._scenario, list(self._drone_tokens)

    def _log_error(self, text: str) -> None:
        try:
            self.get_logger().error(text)
        except Exception:  # noqa: BLE001 - the context may be gone at shutdown
            sys.stderr.write(f"[{self._fqn}] {text}\n")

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
        jobs.check_goal_radius("goal_radius", s.goal_radius, "the scenario's")
        if not 0 <= s.seed <= common.api().MAX_SEED:
            raise ValueError(f"seed must be in 0..{common.api().MAX_SEED}, got {s.seed}")
        if not 0 <= s.max_queued_requests <= MAX_QUEUED:
            raise ValueError(f"max_queued_requests must be in [0, {MAX_QUEUED}], got {s.max_queued_requests}")
        common.check_frame_id(s.frame_id)
        common.check_record_dir(s.record_dir)
        if not s.scenario:
            raise ValueError("scenario is empty: give a scenario name or a YAML path")
        scenario = self._scenario if not reload else None
        if reload:
            try:
                scenario = api.load_scenario(s.scenario, s.variant)
            except (ValueError, OSError) as exc:  # ScenarioError is a ValueError
                raise ValueError(f"scenario {common.clip(s.scenario)!r} variant {common.clip(s.variant)!r}: "
                                 f"{exc}") from None
        return s, scenario

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Validate a parameter change as a whole (the new values with the unchanged ones).

        A new scenario is loaded here without holding the node's lock, so the
        plan services keep answering meanwhile (scenario files are bounded:
        ``scenario.MAX_FILE_BYTES``)."""
        with self._lock:
            values = {f.name: getattr(self._settings, f.name) for f in fields(Settings)}
        changed = {p.name for p in params if p.name in values}
        for p in params:
            if p.name in values:
                values[p.name] = p.value
        try:
            settings, scenario = self._validate(values, reload=bool(changed & {"scenario", "variant"}))
        except Exception as exc:  # noqa: BLE001 - a bad value; or a bug, which must not stop the executor
            if isinstance(exc, ValueError):
                reason = " ".join(str(exc).split())
            else:
                self._log_error(f"parameter check failed: {type(exc).__name__}: {exc}\n{traceback.format_exc()}")
                reason = (f"internal error while checking the parameters: {type(exc).__name__}: "
                          f"{common.clip(exc, 200)}")
            if len(changed & {"scenario", "variant"}) == 1 and "no such variant" in reason:
                reason += " (to change both, set 'scenario' and 'variant' in one set_parameters_atomically call)"
            self.get_logger().warn(f"parameter change refused: {reason}")
            return SetParametersResult(successful=False, reason=reason)
        with self._lock:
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
            self.jobs.set_max_queued(settings.max_queued_requests)
            if new_scenario:
                self._sync_drones()
        if new_scenario:
            self.get_logger().info(f"scenario now {scenario.name!r} variant {settings.variant!r}")
            self._publish_status(OK, f"ready: scenario {scenario.name} variant {settings.variant}",
                                 {"state": "ready", "scenario": scenario.name, "variant": settings.variant,
                                  "drones": ",".join(d.name for d in scenario.drones)})

    def _sync_drones(self) -> None:
        """One ``~/<drone>/plan`` service and the drone topics per drone of the current scenario."""
        tokens = common.unique_tokens(d.name for d in self._scenario.drones)
        self._topics.sync([d.name for d in self._scenario.drones])
        for tok in list(self._drone_services):
            if tok not in tokens:
                self.destroy_service(self._drone_services.pop(tok))
        for tok in tokens:
            if tok not in self._drone_services:
                self._drone_services[tok] = self.create_service(
                    GetPlan, f"~/{tok}/plan", partial(self._on_plan, drone=tok), callback_group=self._cb,
                    qos_profile=common.service_qos())
        self._drone_tokens = tokens

    # ------------------------------------------------------------------ status

    def _status(self, level: bytes, message: str, values: Dict[str, Any]) -> Dict[str, Any]:
        """The node's DiagnosticStatus in the messages module's dict form: what ``~/status`` publishes
        (:meth:`_publish_status`) and what a run's MCAP log records, from this one builder."""
        return {"level": level[0] if isinstance(level, bytes) else int(level), "name": STATUS_NAME,
                "message": message, "hardware_id": self._fqn,
                "values": [{"key": str(k), "value": str(v)} for k, v in values.items()]}

    def _publish_status(self, level: bytes, message: str, values: Dict[str, Any]) -> None:
        msg = from_dict(messages.DIAGNOSTIC_STATUS, self._status(level, message, values))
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

    def reject(self, request_id: int, reason: str, frame_id: str, drone: Optional[str],
               level: bytes = ERROR, state: str = "rejected", request_text: str = "",
               retry_after_s: Optional[float] = None) -> Path:
        """Log and publish the refusal of a request (``drone``: which service, None for ``~/plan``),
        for every service alike; the empty path a GetPlan answer then carries."""
        what = "rejected" if state == "rejected" else "refused"
        if self.jobs.stopped:
            return self._empty_path(frame_id)
        self.get_logger().warn(f"request {request_id}{' (' + drone + ')' if drone else ''} {what}: {reason}")
        values = {"request_id": request_id, "state": state, "success": False, "reason": reason,
                  "service": drone or "plan", "planning_time_s": 0.0, "tree_nodes": 0, "request": request_text}
        if retry_after_s is not None:
            values["retry_after_s"] = retry_after_s
        self._publish_status(level, f"request {request_id} {what}: {reason}", values)
        return self._empty_path(frame_id)

    # ------------------------------------------------------------------ services

    async def _on_plan(self, request: GetPlan.Request, response: GetPlan.Response, drone: Optional[str] = None):
        """``~/plan`` and ``~/<drone>/plan``: check, submit, then await the job without holding a thread."""
        try:
            ticket, answer = self._submit(request, drone)
            if ticket is not None:
                if not ticket.done():
                    future = Future()
                    ticket.add_done_callback(lambda _t: self._resolve(future))
                    await future
                answer = self._reply(ticket, drone)
            response.plan = answer
        except Exception as exc:  # noqa: BLE001 - a service callback must never raise
            self._log_error(f"plan request failed: {type(exc).__name__}: {exc}\n{traceback.format_exc()}")
            response.plan = Path()
        return response

    def _resolve(self, future: Future) -> None:
        """Worker thread: a waiting request's job is done; wake the executor to resume it."""
        future.set_result(True)
        try:
            self._wake.trigger()
        except Exception:  # noqa: BLE001 - destroyed at shutdown; the timer wakes it otherwise
            pass

    def answer(self, request: GetPlan.Request, drone: Optional[str] = None, timeout: Optional[float] = None) -> Path:
        """The answer to ``request`` on ``~/plan`` (``drone`` None) or ``~/<drone>/plan``, blocking
        (for in-process use: the services do the same without blocking)."""
        ticket, answer = self._submit(request, drone)
        if ticket is None:
            return answer
        if not ticket.wait(timeout):
            ticket.cancel("no answer within the caller's timeout")
        return self._reply(ticket, drone)

    def _submit(self, request: GetPlan.Request, drone: Optional[str]):
        """Check a request and submit it: (ticket, None), or (None, empty path) after a refusal."""
        request_id = self.jobs.next_request_id()
        with self._lock:
            settings, scenario = self._settings, self._scenario
            tokens = list(self._drone_tokens)
        frame = settings.frame_id
        text = common.clip(cv.describe_request(request), 600)
        reject = partial(self.reject, request_id, frame_id=frame, drone=drone, request_text=text)
        if self.jobs.stopped:
            return None, reject("node is shutting down", level=WARN, state="refused")
        if drone is not None and drone not in tokens:
            return None, reject(f"drone {drone!r} is not in scenario {scenario.name!r}")
        try:
            for what, ps in (("start", request.start), ("goal", request.goal)):
                common.check_request_frame(f"{what}.header.frame_id", ps.header.frame_id)
            start = cv.pose_stamped_from_msg(request.start, frame, "start")
            goal = cv.pose_stamped_from_msg(request.goal, frame, "goal")
            tol = _tolerance(request.tolerance)
            jobs.check_goal_radius("tolerance", tol, "the goal_radius parameter")
            radius = tol if tol > 0 else (settings.goal_radius if settings.goal_radius > 0 else None)
            job_request = jobs.make_request(
                scenario, settings.variant, settings.planner, settings.seed, settings.time_limit, start, goal,
                radius, extra_key=(settings.frame_id, settings.waypoint_period),
                context={"settings": settings, "drone_tokens": tokens}, text=text)
        except ValueError as exc:
            return None, reject(common.clip(str(exc), 400))
        try:
            ticket = self.jobs.submit(job_request, request_id)
        except jobs.Refused as exc:
            state = "rejected" if exc.code == "bad_request" else "refused"
            return None, reject(exc.reason, level=WARN if state == "refused" else ERROR, state=state,
                                retry_after_s=exc.retry_after_s)
        self.report_queued(ticket, text)
        return ticket, None

    def report_queued(self, ticket: "jobs.Ticket", text: str) -> None:
        """Publish that a newly submitted request waits behind others (for every service alike)."""
        if not ticket.from_cache and ticket.planned_by == ticket.request_id:
            position = ticket.position
            if position:
                self._publish_status(OK, f"request {ticket.request_id} queued behind {position} request(s)",
                                     {"request_id": ticket.request_id, "state": "queued", "position": position,
                                      "request": text})

    def _reply(self, ticket: "jobs.Ticket", drone: Optional[str]) -> Path:
        """The path of ``drone`` (None: the object) from a ticket's outcome; a status unless this is
        the planned request."""
        outcome = ticket.outcome
        data = outcome.data if outcome is not None else {}
        frame = self._settings.frame_id
        if outcome is None or "object_path" not in data:
            return self._empty_path(frame)
        path = data["object_path"] if drone is None else data["drone_paths"].get(drone, Path())
        self.report_answer(ticket, drone or "plan")
        return path

    def report_answer(self, ticket: "jobs.Ticket", service: str) -> None:
        """Publish the status of a request answered from another request's plan (the same request
        planned once: joined or cached), for every service alike; the planned request's own status
        is published when its search ends (:meth:`_job_finished`)."""
        outcome = ticket.outcome
        if outcome is None or ticket.request_id == outcome.request_id or outcome.state != jobs.DONE:
            return
        data = outcome.data
        values = dict(data.get("values", {}))
        values.update(request_id=ticket.request_id, planned_by_request=outcome.request_id, service=service,
                      state="answered from cache",
                      request=(ticket.job.request.text if ticket.job is not None else values.get("request", "")))
        self._publish_status(data.get("level", OK), f"request {ticket.request_id}: answered from the plan "
                             f"of request {outcome.request_id}: {outcome.reason}", values)

    # ------------------------------------------------------------------ planning (worker thread)

    def _job_started(self, job: "jobs.Job") -> None:
        r, s = job.request, job.request.context["settings"]
        self.get_logger().info(
            f"request {job.request_id}: planning {r.scenario.name} variant {r.variant} from {r.start.tolist()} "
            f"to {r.goal.tolist()} (planner {r.planner}, seed {r.seed}, time limit {r.time_limit} s)")
        self._publish_status(OK, f"request {job.request_id}: planning",
                             {"request_id": job.request_id, "state": "planning", "request": r.text})
        self._last_progress[job.request_id] = time.monotonic()

    def _job_progress(self, job: "jobs.Job", p: "jobs.Progress") -> None:
        now = time.monotonic()
        if now - self._last_progress.get(job.request_id, 0.0) >= 1.0:
            self._last_progress[job.request_id] = now
            self._publish_status(OK, f"request {job.request_id}: planning, {p.tree_nodes} nodes",
                                 {"request_id": job.request_id, "state": "planning", "tree_nodes": p.tree_nodes,
                                  "sampled_nodes": p.sampled_nodes, "min_goal_distance": p.min_goal_distance})

    def _job_finished(self, job: "jobs.Job", outcome: "jobs.Outcome") -> None:
        """Build the answer's paths, publish them with the markers, record the MCAP log, log and
        publish the status; everything goes into ``outcome.data``."""
        req = job.request
        s, tokens = req.context["settings"], req.context["drone_tokens"]
        self._last_progress.pop(job.request_id, None)
        if outcome.state == "cancelled":
            if self.jobs.stopped:  # shutting down: the context may be gone, report on stderr only
                sys.stderr.write(f"[{self._fqn}] request {job.request_id}: planning cancelled ({outcome.reason}) "
                                 f"after {outcome.wall_time_s:.2f} s\n")
                return
            message = f"request {job.request_id}: cancelled ({outcome.reason}) after {outcome.wall_time_s:.2f} s"
            self.get_logger().info(message)
            self._publish_status(WARN, message, {"request_id": job.request_id, "state": "cancelled", "success": False,
                                                 "reason": outcome.reason, "request": req.text})
            return
        if outcome.state in ("error", jobs.REJECTED):
            values = {"request_id": job.request_id, "state": outcome.state, "success": False,
                      "reason": common.clip(outcome.reason, 400), "request": req.text}
            what = "rejected: " if outcome.state == jobs.REJECTED else ""
            self._publish_status(ERROR, f"request {job.request_id} {what}{common.clip(outcome.reason, 400)}", values)
            return
        result, sc, log = outcome.result, req.scenario, self.get_logger()
        doc = result.document or {}
        stats = doc.get("stats", {})
        wall = outcome.wall_time_s
        t0_ns = self._now_ns()
        waypoints = doc.get("waypoints", []) if result.success else []
        values: Dict[str, Any] = {
            "request_id": job.request_id, "state": "done",
            "success": bool(result.success), "reason": result.reason,
            "planning_time_s": stats.get("planning_time_s", round(wall, 6)),
            "tree_nodes": stats.get("tree_nodes", len((result.tree or {}).get("nodes", []))),
            "sampled_nodes": stats.get("sampled_nodes", ""), "path_nodes": len(waypoints),
            "min_goal_distance": stats.get("min_goal_distance", ""), "scenario": sc.name, "variant": req.variant,
            "planner": req.planner, "seed": req.seed, "goal_radius": req.effective_goal_radius,
            "request": req.text,
        }
        if doc.get("request", {}).get("notes"):  # a goal planned to a pose within its radius instead (api.plan)
            values["notes"] = " | ".join(doc["request"]["notes"])
        level = OK if result.success else WARN
        message = f"request {job.request_id}: {'plan found' if result.success else 'no plan'}: {result.reason}"
        # every topic's message from one builder, the status included: published below, recorded in the
        # MCAP, and the answer's paths (the log's own file, or why it failed, is added to the live status only)
        shown = dict(doc, waypoints=waypoints)
        status = self._status(level, message, values)
        msgs = messages.plan_messages(shown, result.tree, step_s=s.waypoint_period, frame_id=s.frame_id,
                                      start_ns=t0_ns, prefix=self._fqn, status=status)
        latched = {m.topic: m for m in msgs if m.time_ns == t0_ns}
        object_path = to_ros(latched[messages.topic(messages.OBJECT_PATH, self._fqn)])
        drone_paths = {tok: to_ros(latched[messages.drone_topic(tok, "path", self._fqn)]) for tok in tokens}
        if s.record_dir:
            self._record(job, shown, result.tree, t0_ns, values, status)
            if "record_error" in values:
                level = WARN  # the plan stands; its log is missing
                message += f" (MCAP log failed: {values['record_error']})"
        line = (f"{message} ({values['tree_nodes']} nodes, {len(waypoints)} waypoints, search "
                f"{values['planning_time_s']:.2f} s, whole request {wall:.2f} s)")
        # rclpy fixes a call site's severity at its first call: one site per severity
        if result.success:
            log.info(line)
        else:
            log.warning(line)
        # the topics carry what the answer says: this plan, or empty paths for no plan
        self._topics.publish(msgs)
        self._publish_status(level, message, values)
        outcome.data.update(object_path=object_path, drone_paths=drone_paths, level=level, values=values,
                            messages=msgs, document=shown)

    def _record(self, job: "jobs.Job", document: Dict[str, Any], tree: Optional[Dict[str, Any]], t0_ns: int,
                values: Dict[str, Any], status: Dict[str, Any]) -> None:
        """Write the run's bag (the messages just published, ``status`` the one ``~/status`` gets); an
        error is reported in ``values``, never raised."""
        s = job.request.context["settings"]
        try:
            from .. import recorder  # noqa: WPS433 - optional at import time
            runs = recorder.RunRecorder(s.record_dir, step_s=s.waypoint_period, frame_id=s.frame_id,
                                        prefix=self._fqn)
            values["record_file"] = runs.record(document, tree, job.request_id, start_ns=t0_ns, status=status)
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f"request {job.request_id}: MCAP log failed: {exc}\n{traceback.format_exc()}")
            values["record_error"] = f"{type(exc).__name__}: {exc}"

    # ------------------------------------------------------------------ shutdown

    def stop(self, timeout: float = 1.0) -> None:
        """Refuse new requests, abort the running plan, answer the waiting ones, join the worker."""
        self.jobs.stop(timeout)
        self._topics.close()


def main(args=None) -> int:
    """Entry point of ``planner_node``."""
    code = common.run(PlannerNode, args=args, num_threads=NUM_THREADS)
    sys.exit(code)


if __name__ == "__main__":
    main()
