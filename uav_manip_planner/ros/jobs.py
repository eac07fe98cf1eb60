"""Plan jobs of the planner node: requests checked, queued, planned one at a time, answers cached.

No rclpy here: the node's services (``GetPlan`` now, an action and a service
of ``uav_manip_msgs`` later) turn their messages into a :class:`PlanRequest`
and hand it to one :class:`JobRunner`; they get a :class:`Ticket` back and
answer from its :class:`Outcome`.

    runner = JobRunner(on_start=..., on_progress=..., on_finish=..., max_queued=4)
    request = make_request(scenario, variant, planner, seed, time_limit, start, goal, goal_radius)
    try:
        ticket = runner.submit(request)          # Refused: why, and when to retry
    except Refused as exc: ...
    ticket.add_done_callback(fn)                 # fn(ticket), from the worker thread (at once if done)
    ticket.add_progress_callback(fn)             # fn(ticket, Progress), from the worker thread
    ticket.wait(timeout); ticket.done(); ticket.outcome; ticket.progress; ticket.cancel()

Rules: one worker thread plans; a request identical to a queued or running
one (same :meth:`PlanRequest.key`) joins that job, and one identical to a
cached answer is answered from the cache at once; others queue up to
``max_queued`` behind the running one and are refused beyond, with the time
within which the running job ends (its time limit). Cancelling a ticket
detaches it; a job is cancelled (dequeued, or its search told to stop) when
no ticket waits for it any more. :meth:`JobRunner.stop` cancels everything.
"""
from __future__ import annotations

import collections
import itertools
import math
import threading
import time
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Tuple

import numpy as np

from ..errors import InputError
from ..scenario import MAX_GOAL_RADIUS  # the largest goal radius a request or the goal_radius parameter asks for

#: Requests waiting for answers at once (tickets of queued or running jobs) before new ones are refused.
MAX_WAITING = 1000

QUEUED, RUNNING, DONE = "queued", "running", "done"
REJECTED = "rejected"   # an outcome: the core refused the request before searching


class Refused(Exception):
    """A request that was not queued: ``reason`` says why, ``retry_after_s`` when to call again
    (None: the request itself is bad, do not retry it as it is), ``code`` one of
    ``bad_request``, ``busy``, ``shutting_down``."""

    def __init__(self, reason: str, retry_after_s: Optional[float] = None, code: str = "bad_request"):
        super().__init__(reason)
        self.reason = reason
        self.retry_after_s = retry_after_s
        self.code = code


@dataclass(frozen=True)
class PlanRequest:
    """Everything ``api.plan`` needs for one request, checked by :func:`make_request`.

    ``extra_key`` holds further settings that change the answer (frame,
    stamps) so that they are part of the cache key; ``context`` travels with
    the job to the hooks and is not part of the key; ``text`` describes the
    request in statuses.
    """

    scenario: Any
    variant: str
    planner: str
    seed: int
    time_limit: float
    start: np.ndarray
    goal: np.ndarray
    goal_radius: Optional[float]  # None: the scenario variant's
    extra_key: Tuple = ()
    context: Any = None
    text: str = ""

    def key(self) -> Tuple:
        """The cache key: the request's content and every setting that changes the answer."""
        return (self.scenario.source, self.scenario.name, self.variant, self.planner, self.seed, self.time_limit,
                tuple(self.start.tolist()), tuple(self.goal.tolist()), self.goal_radius, self.extra_key)

    @property
    def effective_goal_radius(self) -> float:
        return self.goal_radius if self.goal_radius is not None else float(self.scenario.goal_radius)


def check_goal_radius(name: str, value: float, zero_means: str) -> None:
    """ValueError unless 0 <= value <= MAX_GOAL_RADIUS (finite); ``zero_means`` says what 0 stands for."""
    if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 <= value <= MAX_GOAL_RADIUS):
        raise ValueError(f"{name} {value!r}: must be a finite goal radius in [0, {MAX_GOAL_RADIUS:g}] "
                         f"(0: {zero_means})")


#: What a refusal calls the poses of a ROS request: in the plane's coordinates, not the message's 3D, whose
#: z the scenario (its bounds, the rest of the message) calls y.
PLANE_NAMES = {w: f"{w} (x, z, theta in the x-z plane; z is the scenario's y)" for w in ("start", "goal")}


def make_request(scenario, variant: str, planner: str, seed: int, time_limit: float, start, goal,
                 goal_radius: Optional[float], extra_key: Tuple = (), context: Any = None,
                 text: str = "") -> PlanRequest:
    """A checked request; ValueError naming the field, the value and why (``api.check_request``)."""
    from .. import api  # noqa: WPS433 - the core, imported when first needed
    if goal_radius is not None:
        check_goal_radius("goal_radius", goal_radius, "the scenario's")
        if goal_radius == 0:
            goal_radius = None
    start_q = np.asarray(start, dtype=float).reshape(-1)
    goal_q = np.asarray(goal, dtype=float).reshape(-1)
    radius = goal_radius if goal_radius is not None else float(scenario.goal_radius)
    api.check_request(scenario, start_q, goal_q, radius,
                      options=api.options_for(scenario, api.planner_options(planner)), time_limit=time_limit,
                      names=PLANE_NAMES)
    return PlanRequest(scenario, str(variant), planner, int(seed), float(time_limit), start_q, goal_q,
                       goal_radius, tuple(extra_key), context, text)


@dataclass(frozen=True)
class Progress:
    """The latest progress of a running search."""

    tree_nodes: int
    sampled_nodes: int
    min_goal_distance: float
    elapsed_s: float


@dataclass
class Outcome:
    """How a job ended: ``state`` is ``done`` (searched: ``success`` says whether a plan was found),
    ``rejected`` (the core refused the request before searching; ``reason`` says why), ``cancelled``
    or ``error`` (an internal failure; ``reason`` has it). ``result`` is the
    ``api.PlanResult`` (None unless done); ``data`` what the ``on_finish`` hook attached (e.g.
    messages); ``request_id`` the request that was planned."""

    request_id: int
    state: str
    success: bool
    reason: str
    result: Any = None
    wall_time_s: float = 0.0
    data: Dict[str, Any] = field(default_factory=dict)

    @property
    def cacheable(self) -> bool:
        return self.state in (DONE, REJECTED)


class Job:
    """One planning run, shared by every ticket of an identical request."""

    def __init__(self, request_id: int, request: PlanRequest):
        self.request_id = request_id
        self.request = request
        self.key = request.key()
        self.state = QUEUED
        self.outcome: Optional[Outcome] = None
        self.progress: Optional[Progress] = None
        self.started: Optional[float] = None
        self.tickets: List["Ticket"] = []
        self.cancel_event = threading.Event()
        self.done_event = threading.Event()

    def should_stop(self) -> bool:
        return self.cancel_event.is_set()


class Ticket:
    """One request's view of a job: wait for it, read its outcome and progress, or cancel it."""

    def __init__(self, runner: "JobRunner", request_id: int, job: Optional[Job], outcome: Optional[Outcome] = None):
        self._runner = runner
        self.request_id = request_id
        self.job = job
        #: True when answered from the cache (no job: ``outcome`` is set at once)
        self.from_cache = job is None
        self._outcome = outcome
        self._cancelled = False
        self._done_callbacks: List[Callable[["Ticket"], None]] = []
        self._progress_callbacks: List[Callable[["Ticket", Progress], None]] = []
        self._event = threading.Event()
        if outcome is not None:
            self._event.set()

    @property
    def planned_by(self) -> int:
        """The request id whose search gives this answer."""
        if self._outcome is not None:
            return self._outcome.request_id
        return self.job.request_id if self.job is not None else self.request_id

    def done(self) -> bool:
        return self._event.is_set()

    def wait(self, timeout: Optional[float] = None) -> bool:
        """Block until done (at most ``timeout`` s); True when done."""
        return self._event.wait(timeout)

    @property
    def outcome(self) -> Optional[Outcome]:
        """The outcome once done (a ``cancelled`` one for a cancelled ticket), else None."""
        return self._outcome if self._event.is_set() else None

    @property
    def progress(self) -> Optional[Progress]:
        return self.job.progress if self.job is not None else None

    @property
    def position(self) -> int:
        """Jobs ahead of this one (0: running or done)."""
        return self._runner.position(self.job) if self.job is not None else 0

    def cancel(self, reason: str = "cancelled by the client") -> bool:
        """Stop waiting; the job stops when no other ticket waits for it. False when already done."""
        return self._runner.cancel(self, reason)

    def add_done_callback(self, fn: Callable[["Ticket"], None]) -> None:
        """``fn(ticket)`` once done: from the worker thread, or at once when already done."""
        with self._runner.lock:
            if not self._event.is_set():
                self._done_callbacks.append(fn)
                return
        fn(self)

    def add_progress_callback(self, fn: Callable[["Ticket", Progress], None]) -> None:
        """``fn(ticket, progress)`` on each progress report of the search (worker thread)."""
        with self._runner.lock:
            self._progress_callbacks.append(fn)

    def _finish(self, outcome: Outcome) -> List[Callable]:
        """Set the outcome (under the runner's lock); return the callbacks to call outside it."""
        if self._event.is_set():
            return []
        self._outcome = outcome
        self._event.set()
        callbacks, self._done_callbacks = self._done_callbacks, []
        self._progress_callbacks = []
        return [_later(fn, self) for fn in callbacks]


def _later(fn, *args):
    """``fn(*args)`` to be called later (outside the runner's lock)."""
    return lambda: fn(*args)


def _call_all(callbacks: List[Callable[[], None]], log: Callable[[str], None]) -> None:
    for cb in callbacks:
        try:
            cb()
        except Exception as exc:  # noqa: BLE001 - one bad callback must not lose the others' answers
            log(f"callback failed: {type(exc).__name__}: {exc}")


class JobRunner:
    """The queue, the worker thread and the answer cache; see the module docstring.

    Hooks (each optional, called in the worker thread; an exception in one
    is logged and turns the outcome into an ``error``): ``on_start(job)``,
    ``on_progress(job, progress)``, ``on_finish(job, outcome)`` (may fill
    ``outcome.data`` and change ``outcome.reason``); ``log(text)`` reports
    internal errors.
    """

    def __init__(self, *, on_start: Optional[Callable] = None, on_progress: Optional[Callable] = None,
                 on_finish: Optional[Callable] = None, log: Optional[Callable[[str], None]] = None,
                 max_queued: int = 4, max_waiting: int = MAX_WAITING, cache_size: int = 16):
        self.lock = threading.RLock()
        self._on_start, self._on_progress, self._on_finish = on_start, on_progress, on_finish
        self._log = log or (lambda text: None)
        self.max_queued = int(max_queued)
        self.max_waiting = int(max_waiting)
        self._cache: "collections.OrderedDict[Tuple, Outcome]" = collections.OrderedDict()
        self._cache_size = cache_size
        self._jobs: Dict[Tuple, Job] = {}          # queued or running, by key
        self._queue: "collections.deque[Job]" = collections.deque()
        self._running: Optional[Job] = None
        self._wake = threading.Condition(self.lock)
        self._stopped = False
        self._ids = itertools.count(1)
        self._worker = threading.Thread(target=self._loop, name="planner", daemon=True)
        self._worker.start()

    # ------------------------------------------------------------------ requests

    def next_request_id(self) -> int:
        """A new request id (every request gets one, refused ones too)."""
        with self.lock:
            return next(self._ids)

    @property
    def stopped(self) -> bool:
        return self._stopped

    def waiting(self) -> int:
        """Tickets waiting for a queued or running job."""
        with self.lock:
            return sum(len(j.tickets) for j in self._jobs.values())

    def queued(self) -> int:
        with self.lock:
            return len(self._queue)

    @property
    def running(self) -> Optional[Job]:
        return self._running

    def position(self, job: Job) -> int:
        with self.lock:
            try:
                return list(self._queue).index(job) + (1 if self._running is not None else 0)
            except ValueError:
                return 0

    def retry_after_s(self) -> float:
        """Seconds within which the running job ends (its time limit less the time it has run)."""
        with self.lock:
            job = self._running
            if job is None or job.started is None:
                return 1.0
            left = job.request.time_limit - (time.monotonic() - job.started)
            return max(0.5, math.ceil(left * 10) / 10)

    def submit(self, request: PlanRequest, request_id: Optional[int] = None) -> Ticket:
        """Queue ``request`` (or join an identical job, or answer from the cache); Refused when full."""
        rid = self.next_request_id() if request_id is None else request_id
        key = request.key()
        with self.lock:
            if self._stopped:
                raise Refused("node is shutting down", None, "shutting_down")
            cached = self._cache.get(key)
            if cached is not None:
                self._cache.move_to_end(key)
                return Ticket(self, rid, None, cached)
            waiting = sum(len(j.tickets) for j in self._jobs.values())
            if waiting >= self.max_waiting:
                raise Refused(f"planner busy: {waiting} requests wait for answers (at most {self.max_waiting}); "
                              f"call again in {self.retry_after_s():g} s", self.retry_after_s(), "busy")
            job = self._jobs.get(key)
            if job is None:
                if len(self._queue) >= self.max_queued and self._jobs:
                    running = self._running.request_id if self._running is not None else "?"
                    wait = self.retry_after_s()
                    raise Refused(f"planner busy: request {running} is planning and {len(self._queue)} wait "
                                  f"(max_queued_requests={self.max_queued}); call again in {wait:g} s",
                                  wait, "busy")
                job = Job(rid, request)
                self._jobs[key] = job
                self._queue.append(job)
                self._wake.notify_all()
            ticket = Ticket(self, rid, job)
            job.tickets.append(ticket)
            return ticket

    def cancel(self, ticket: Ticket, reason: str) -> bool:
        callbacks: List[Callable] = []
        with self.lock:
            if ticket.done():
                return False
            job = ticket.job
            outcome = Outcome(job.request_id if job else ticket.request_id, "cancelled", False, reason)
            callbacks += ticket._finish(outcome)
            if job is not None and ticket in job.tickets:
                job.tickets.remove(ticket)
                if not job.tickets:
                    if job.state == QUEUED:
                        self._queue.remove(job)
                        self._jobs.pop(job.key, None)
                        job.state, job.outcome = DONE, outcome
                        job.done_event.set()
                    else:
                        job.cancel_event.set()
        _call_all(callbacks, self._log)
        return True

    def set_max_queued(self, n: int) -> None:
        with self.lock:
            self.max_queued = int(n)

    # ------------------------------------------------------------------ worker

    def _loop(self) -> None:
        while True:
            with self.lock:
                while not self._queue and not self._stopped:
                    self._wake.wait(0.5)
                if self._stopped:
                    return
                job = self._queue.popleft()
                job.state, job.started = RUNNING, time.monotonic()
                self._running = job
            outcome = self._run(job)
            callbacks: List[Callable] = []
            with self.lock:
                self._running = None
                self._jobs.pop(job.key, None)
                job.state, job.outcome = DONE, outcome
                if outcome.cacheable:
                    self._cache[job.key] = outcome
                    while len(self._cache) > self._cache_size:
                        self._cache.popitem(last=False)
                for t in job.tickets:
                    callbacks += t._finish(outcome)
                job.tickets = []
                job.done_event.set()
            _call_all(callbacks, self._log)

    def _run(self, job: Job) -> Outcome:
        from .. import api  # noqa: WPS433 - looked up per run (tests replace api.plan)
        req = job.request
        t0 = time.monotonic()

        def progress(nodes: int, sampled: int, min_goal_distance: float) -> None:
            p = Progress(int(nodes), int(sampled), float(min_goal_distance), time.monotonic() - t0)
            job.progress = p
            with self.lock:
                callbacks = [_later(fn, t, p) for t in job.tickets for fn in t._progress_callbacks]
            if self._on_progress is not None:
                callbacks.append(_later(self._on_progress, job, p))
            _call_all(callbacks, self._log)

        try:
            if self._on_start is not None:
                self._on_start(job)
            result = api.plan(req.scenario, req.variant, planner=req.planner, seed=req.seed,
                              time_limit=req.time_limit, start=req.start, goal=req.goal,
                              goal_radius=req.goal_radius, progress=progress, should_stop=job.should_stop)
            wall = time.monotonic() - t0
            if job.should_stop() and not result.success:
                why = "node is shutting down" if self._stopped else "cancelled: no request waits for it"
                outcome = Outcome(job.request_id, "cancelled", False, why, result, wall)
            else:
                outcome = Outcome(job.request_id, DONE, bool(result.success), str(result.reason), result, wall)
        except InputError as exc:  # refused by the core's own checks before its search (else a bug: below)
            outcome = Outcome(job.request_id, REJECTED, False, str(exc), None, time.monotonic() - t0)
        except Exception as exc:  # noqa: BLE001 - reported as the outcome, never lost
            self._log(f"request {job.request_id}: internal error: {type(exc).__name__}: {exc}\n"
                      f"{traceback.format_exc()}")
            outcome = Outcome(job.request_id, "error", False, f"internal error: {type(exc).__name__}: {exc}",
                              None, time.monotonic() - t0)
        if self._on_finish is not None:
            try:
                self._on_finish(job, outcome)
            except Exception as exc:  # noqa: BLE001
                self._log(f"request {job.request_id}: internal error after planning: {type(exc).__name__}: "
                          f"{exc}\n{traceback.format_exc()}")
                outcome = Outcome(job.request_id, "error", False,
                                  f"internal error: {type(exc).__name__}: {exc}", outcome.result, outcome.wall_time_s)
        return outcome

    # ------------------------------------------------------------------ shutdown

    def stop(self, timeout: float = 1.0) -> None:
        """Refuse new requests, cancel the queued and running jobs (their tickets get ``cancelled``
        outcomes), and join the worker for at most ``timeout`` s."""
        callbacks: List[Callable] = []
        with self.lock:
            self._stopped = True
            for job in list(self._jobs.values()):
                job.cancel_event.set()
                outcome = Outcome(job.request_id, "cancelled", False, "node is shutting down")
                for t in job.tickets:
                    callbacks += t._finish(outcome)
            self._queue.clear()
            self._wake.notify_all()
        _call_all(callbacks, self._log)
        self._worker.join(timeout)
