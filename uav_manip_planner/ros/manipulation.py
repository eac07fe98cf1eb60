"""The planner node's ``PlanManipulation`` service and action (package ``uav_manip_msgs``), like Nav2's and MoveIt's.

- service ``~/plan_manipulation`` (``uav_manip_msgs/srv/PlanManipulation``):
  one call answers the object's path and every drone's path, thrusts and
  cable modes, with an error code, a message and the planning time;
- action ``~/plan_manipulation`` (``uav_manip_msgs/action/PlanManipulation``):
  the same goal and result, feedback (tree nodes, sampled nodes, closest
  distance to the goal, elapsed time) every ``FEEDBACK_PERIOD_S``, and cancel.

Each request may choose its ``planner``, ``seed`` and ``time_limit`` (empty,
-1 and 0: the node's parameters) and ``goal_radius`` (0: the node's). The
requests go to the node's one planning worker (:mod:`.jobs`) beside the
``GetPlan`` services: an identical request shares a running job or a cached
answer, different ones queue. The answer's paths are the node's published
ones (:mod:`uav_manip_planner.messages`), so waypoint k has the same stamp on
every path and topic.

Goals are submitted to the worker in the order the node accepts them: the
action server's callbacks (goal, accept, cancel) run one at a time in a
mutually exclusive group, and the accept callback submits the goal before the
next goal is taken; only the wait for the result runs in the execute callback.
Cancelling a goal detaches it from its job within ``POLL_PERIOD_S``; the
search stops when no other request waits for it (``jobs.Ticket.cancel``).
"""
from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import Vector3
from nav_msgs.msg import Path
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.task import Future

from uav_manip_msgs.action import PlanManipulation as PlanAction
from uav_manip_msgs.msg import DroneWaypoints
from uav_manip_msgs.srv import PlanManipulation as PlanService

from .. import frames
from . import common, conversions as cv, jobs

NAME = "plan_manipulation"
FEEDBACK_PERIOD_S = 0.5
POLL_PERIOD_S = 0.05
MAX_TIME_LIMIT_S = 86400.0

Codes = PlanService.Response
CABLE_MODES = {"strained": DroneWaypoints.CABLE_STRAINED, "loose": DroneWaypoints.CABLE_LOOSE}


@dataclass
class _Goal:
    """An accepted action goal and the job ticket it waits on."""

    handle: Any
    ticket: Any
    accepted: float
    last_feedback: float = -math.inf
    cancelled: bool = False
    future: Future = field(default_factory=Future)


def _resolve(future: Future) -> None:
    if not future.done():
        future.set_result(True)


class ManipulationServer:
    """The service and the action on a :class:`.planner_node.PlannerNode`.

    The node provides ``jobs`` (a :class:`.jobs.JobRunner`),
    ``plan_context()`` -> (settings, scenario, drone tokens) and the plan data
    of each finished job in ``outcome.data`` (``object_path``,
    ``drone_paths``, ``document``).
    """

    def __init__(self, node: Any) -> None:
        self._node = node
        self._cb = ReentrantCallbackGroup()
        name = f"{node.get_fully_qualified_name().rstrip('/')}/{NAME}"
        self._goals: Dict[int, _Goal] = {}   # by id() of the goal handle
        self._submitted: Dict[int, Tuple[Optional[Any], Optional[Tuple[int, str]]]] = {}  # accepted, not executed
        self._wake = node.create_guard_condition(lambda: None, callback_group=self._cb)
        self._service = node.create_service(PlanService, name, self._on_service, callback_group=self._cb,
                                            qos_profile=common.service_qos())
        self._action = ActionServer(node, PlanAction, name, execute_callback=self._execute,
                                    goal_callback=lambda goal: GoalResponse.ACCEPT,
                                    handle_accepted_callback=self._accepted,
                                    cancel_callback=lambda handle: CancelResponse.ACCEPT,
                                    callback_group=MutuallyExclusiveCallbackGroup())
        self._timer = node.create_timer(POLL_PERIOD_S, self._poll, callback_group=self._cb)
        self.name = name

    def destroy(self) -> None:
        self._action.destroy()
        self._node.destroy_service(self._service)

    # ------------------------------------------------------------------ requests

    def _submit(self, request) -> Tuple[Optional[Any], Optional[Tuple[int, str]]]:
        """Check a request and submit it: (ticket, None), or (None, (error code, message))."""
        node = self._node
        settings, scenario, tokens = node.plan_context()
        if node.jobs.stopped:
            return None, (Codes.CANCELLED, "node is shutting down")
        request_id = node.jobs.next_request_id()
        text = common.clip(f"{NAME} {cv.describe_request(request)}", 600)

        def refuse(code: int, reason: str, state: str = "rejected"):  # logged and on ~/status, as ~/plan's
            level = DiagnosticStatus.ERROR if state == "rejected" else DiagnosticStatus.WARN
            node.reject(request_id, reason, settings.frame_id, NAME, level=level, state=state, request_text=text)
            return None, (code, reason)
        try:
            for what, ps in (("start", request.start), ("goal", request.goal)):
                common.check_request_frame(f"{what}.header.frame_id", ps.header.frame_id)
            start = cv.pose_stamped_from_msg(request.start, settings.frame_id, "start")
            goal = cv.pose_stamped_from_msg(request.goal, settings.frame_id, "goal")
            planner = request.planner or settings.planner
            common.api().planner_options(planner)
            seed = settings.seed if request.seed == -1 else int(request.seed)
            if not 0 <= seed <= common.api().MAX_SEED:
                raise ValueError(f"seed {request.seed}: must be in 0..{common.api().MAX_SEED} "
                                 "(-1: the node's seed parameter)")
            limit = float(request.time_limit) or settings.time_limit
            if not (math.isfinite(limit) and 0.0 < limit <= MAX_TIME_LIMIT_S):
                raise ValueError(f"time_limit {request.time_limit!r}: must be in (0, {MAX_TIME_LIMIT_S:g}] s "
                                 f"(0: the node's time_limit parameter)")
            radius = float(request.goal_radius)
            jobs.check_goal_radius("goal_radius", radius, "the node's goal_radius parameter")
            radius = radius if radius > 0 else (settings.goal_radius if settings.goal_radius > 0 else None)
            job_request = jobs.make_request(
                scenario, settings.variant, planner, seed, limit, start, goal, radius,
                extra_key=(settings.frame_id, settings.waypoint_period),
                context={"settings": settings, "drone_tokens": tokens}, text=text)
        except (ValueError, KeyError) as exc:
            return refuse(Codes.BAD_REQUEST, common.clip(str(exc).strip("'\""), 400))
        try:
            ticket = node.jobs.submit(job_request, request_id)
        except jobs.Refused as exc:
            if exc.code == "bad_request":
                return refuse(Codes.BAD_REQUEST, exc.reason)
            return refuse(Codes.CANCELLED if exc.code == "shutting_down" else Codes.BUSY, exc.reason, "refused")
        node.report_queued(ticket, text)
        return ticket, None

    def _fill(self, answer, ticket=None, refusal: Optional[Tuple[int, str]] = None):
        """Fill a srv response or an action result from a finished ticket, or from a refusal."""
        settings, scenario, tokens = self._node.plan_context()
        answer.object_path = Path(header=cv.header(settings.frame_id, self._now_ns()))
        if refusal is not None:
            answer.error_code, answer.message = refusal
            return answer
        outcome = ticket.outcome
        if outcome is None:
            answer.error_code, answer.message = Codes.CANCELLED, "cancelled"
            return answer
        data = outcome.data
        doc = data.get("document") or (outcome.result.document if outcome.result is not None else {})
        # a search's stats; a ticket cancelled while its search runs has the search's last progress
        p = ticket.progress
        stats = doc.get("stats") or ({} if p is None else {
            "planning_time_s": p.elapsed_s, "tree_nodes": p.tree_nodes, "sampled_nodes": p.sampled_nodes,
            "min_goal_distance": p.min_goal_distance})
        answer.planning_time = float(stats.get("planning_time_s", outcome.wall_time_s))
        answer.tree_nodes = int(stats.get("tree_nodes", 0))
        answer.sampled_nodes = int(stats.get("sampled_nodes", 0))
        answer.min_goal_distance = float(stats.get("min_goal_distance", math.nan))
        answer.message = outcome.reason
        if outcome.state == "cancelled":
            answer.error_code = Codes.CANCELLED
            return answer
        if outcome.state != jobs.DONE or "document" not in data:
            answer.error_code = Codes.INTERNAL
            return answer
        answer.error_code = Codes.SUCCESS if outcome.success else Codes.NO_PLAN
        self._node.report_answer(ticket, NAME)
        answer.object_path = data["object_path"]
        drones = doc.get("drones", [])
        paths = data["drone_paths"]
        answer.drone_names = [str(d["name"]) for d in drones]
        answer.drone_paths = [paths[tok] for tok in common.unique_tokens(answer.drone_names)]
        answer.drone_waypoints = [self._drone_waypoints(doc, i) for i in range(len(drones))]
        return answer

    @staticmethod
    def _drone_waypoints(doc: Dict[str, Any], i: int) -> DroneWaypoints:
        """Drone i's thrust (world frame, N, through frames.py) and cable mode at every waypoint."""
        out = DroneWaypoints()
        for wp in doc.get("waypoints", []):
            x, y, z = frames.vector_to_3d(wp["thrusts"][i])
            out.thrusts.append(Vector3(x=x, y=y, z=z))
            mode = next((c.get("mode") for c in wp.get("contacts", [])
                         if c.get("type") == "attachment" and int(c.get("drone", -1)) == i), None)
            out.cable_modes.append(CABLE_MODES.get(mode, 0))
        return out

    def _now_ns(self) -> int:
        try:
            return self._node.get_clock().now().nanoseconds
        except Exception:  # noqa: BLE001 - destroyed at shutdown
            return time.time_ns()

    def _wait_future(self, ticket) -> Future:
        future = Future()

        def done(_ticket) -> None:
            _resolve(future)
            try:
                self._wake.trigger()
            except Exception:  # noqa: BLE001 - destroyed at shutdown; the timer wakes it otherwise
                pass
        ticket.add_done_callback(done)
        return future

    # ------------------------------------------------------------------ the service

    async def _on_service(self, request, response):
        try:
            ticket, refusal = self._submit(request)
            if ticket is not None and not ticket.done():
                await self._wait_future(ticket)
            return self._fill(response, ticket, refusal)
        except Exception as exc:  # noqa: BLE001 - a service callback must never raise
            self._node.get_logger().error(f"{NAME} failed: {type(exc).__name__}: {exc}\n{traceback.format_exc()}")
            response.error_code, response.message = Codes.INTERNAL, f"{type(exc).__name__}: {exc}"
            return response

    # ------------------------------------------------------------------ the action

    def _accepted(self, handle) -> None:
        """An accepted goal is submitted here, in the order of acceptance, and then executed."""
        try:
            self._submitted[id(handle)] = self._submit(handle.request)
        except Exception as exc:  # noqa: BLE001 - the execute callback answers it
            self._node.get_logger().error(f"{NAME} goal failed: {type(exc).__name__}: {exc}\n"
                                          f"{traceback.format_exc()}")
            self._submitted[id(handle)] = (None, (Codes.INTERNAL, f"{type(exc).__name__}: {exc}"))
        handle.execute()

    async def _execute(self, handle):
        result = PlanAction.Result()
        try:
            ticket, refusal = self._submitted.pop(id(handle))
            if ticket is None:
                handle.abort()
                return self._fill(result, refusal=refusal)
            goal = _Goal(handle, ticket, time.monotonic())
            self._goals[id(handle)] = goal
            try:
                self._feedback(goal)
                if not ticket.done():
                    await self._wait_future(ticket)
            finally:
                self._goals.pop(id(handle), None)
            self._fill(result, ticket)
            if goal.cancelled and handle.is_cancel_requested:
                result.error_code, result.message = Codes.CANCELLED, "cancelled by the client"
                handle.canceled()
            elif result.error_code == Codes.SUCCESS:
                handle.succeed()
            else:
                handle.abort()
            return result
        except Exception as exc:  # noqa: BLE001 - an execute callback must answer
            self._node.get_logger().error(f"{NAME} goal failed: {type(exc).__name__}: {exc}\n"
                                          f"{traceback.format_exc()}")
            result.error_code, result.message = Codes.INTERNAL, f"{type(exc).__name__}: {exc}"
            try:
                handle.abort()
            except Exception:  # noqa: BLE001 - already terminal
                pass
            return result

    def _feedback(self, goal: _Goal) -> None:
        p = goal.ticket.progress
        elapsed = time.monotonic() - goal.accepted
        msg = PlanAction.Feedback(tree_nodes=int(p.tree_nodes) if p else 0,
                                  sampled_nodes=int(p.sampled_nodes) if p else 0,
                                  min_goal_distance=float(p.min_goal_distance) if p else math.inf,
                                  elapsed_time=elapsed)
        goal.last_feedback = time.monotonic()
        goal.handle.publish_feedback(msg)

    def _poll(self) -> None:
        """Timer: feedback every FEEDBACK_PERIOD_S; a cancel request detaches its goal from its job."""
        now = time.monotonic()
        for goal in list(self._goals.values()):
            try:
                if goal.handle.is_cancel_requested and not goal.cancelled:
                    goal.cancelled = True
                    goal.ticket.cancel("cancelled by the client")
                elif not goal.cancelled and now - goal.last_feedback >= FEEDBACK_PERIOD_S and not goal.ticket.done():
                    self._feedback(goal)
            except Exception as exc:  # noqa: BLE001 - one goal must not stop the others' feedback
                self._node.get_logger().warning(f"{NAME}: feedback failed: {exc}")
