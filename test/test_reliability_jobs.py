"""The planner node's job machinery (uav_manip_planner/ros/jobs.py, no rclpy): queue, joins, cache,
refusals with a retry time, cancel, progress, shutdown. ``api.plan`` is replaced by a search the test
controls (it reports progress and ends when told, or when told to stop)."""
from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import numpy as np
import pytest

from uav_manip_planner import api
from uav_manip_planner.ros import jobs

SCENARIO = api.load_scenario("square_with_single_drone", "4")


class FakeSearch:
    """Stands in for api.plan: each call waits until ``release()`` (or its should_stop), reporting progress."""

    def __init__(self):
        self.calls = []
        self.started = threading.Event()
        self._release = threading.Event()

    def release(self):
        self._release.set()

    def __call__(self, scenario, variant, **kw):
        self.calls.append(kw)
        self.started.set()
        k = 0
        while not self._release.is_set():
            if kw["should_stop"]():
                return SimpleNamespace(success=False, reason="stopped", document={}, tree={})
            kw["progress"](k, 2 * k, 1.0 / (k + 1))
            k += 1
            time.sleep(0.01)
        return SimpleNamespace(success=True, reason="goal reached", document={"goal": kw["goal"].tolist()}, tree={})


@pytest.fixture
def search(monkeypatch):
    s = FakeSearch()
    monkeypatch.setattr(api, "plan", s)
    yield s
    s.release()


def request(dx=0.0, time_limit=5.0):
    goal = SCENARIO.goal - np.array([dx, 0.0, 0.0])
    return jobs.make_request(SCENARIO, "4", "default", 0, time_limit, SCENARIO.start, goal, None)


def test_identical_requests_join_and_are_cached(search):
    runner = jobs.JobRunner()
    try:
        a, b = runner.submit(request()), runner.submit(request())
        assert a.job is b.job and not a.done()
        done = []
        b.add_done_callback(done.append)
        search.release()
        assert a.wait(5.0) and b.wait(5.0)
        assert done == [b] and len(search.calls) == 1
        assert a.outcome is b.outcome and a.outcome.state == jobs.DONE and a.outcome.success
        assert b.planned_by == a.request_id != b.request_id
        c = runner.submit(request())          # from the cache: done at once, no new search
        assert c.from_cache and c.done() and c.outcome is a.outcome and len(search.calls) == 1
        late = []
        c.add_done_callback(late.append)      # already done: called at once
        assert late == [c]
    finally:
        runner.stop()


def test_full_queue_refuses_with_a_retry_time(search):
    runner = jobs.JobRunner(max_queued=1)
    try:
        running = runner.submit(request(0.0, time_limit=7.0))
        assert search.started.wait(5.0)
        queued = runner.submit(request(0.1))
        assert queued.position == 1 and running.position == 0
        with pytest.raises(jobs.Refused) as exc:
            runner.submit(request(0.2))
        assert exc.value.code == "busy" and "max_queued_requests=1" in exc.value.reason
        assert 0.5 <= exc.value.retry_after_s <= 7.0 and "call again in" in exc.value.reason
        search.release()
        assert queued.wait(5.0) and queued.outcome.success
    finally:
        runner.stop()


def test_cancel_detaches_and_stops_a_job_nobody_waits_for(search):
    runner = jobs.JobRunner()
    try:
        a, b = runner.submit(request()), runner.submit(request())
        assert search.started.wait(5.0)
        queued = runner.submit(request(0.3))
        assert queued.cancel() and queued.outcome.state == "cancelled"
        assert runner.queued() == 0                     # dequeued: never searched
        assert a.cancel() and not a.job.should_stop()   # b still waits: the search goes on
        assert b.cancel() and b.job.should_stop()       # nobody waits: told to stop
        assert not b.cancel()                           # already done
        assert b.job.done_event.wait(5.0)
        assert b.job.outcome.state == "cancelled" and len(search.calls) == 1
        nxt = runner.submit(request())                  # a cancelled search is not cached
        assert not nxt.from_cache
    finally:
        runner.stop()


def test_progress_reaches_tickets_and_hooks(search):
    seen_hook, seen_ticket = [], []
    runner = jobs.JobRunner(on_progress=lambda job, p: seen_hook.append(p))
    try:
        t = runner.submit(request())
        t.add_progress_callback(lambda ticket, p: seen_ticket.append((ticket, p)))
        deadline = time.monotonic() + 5.0
        while len(seen_ticket) < 3 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert len(seen_ticket) >= 3 and seen_ticket[0][0] is t
        nodes = [p.tree_nodes for _, p in seen_ticket]
        assert nodes == sorted(nodes) and t.progress.tree_nodes >= nodes[-1]
        assert seen_hook and seen_hook[0].elapsed_s >= 0
    finally:
        runner.stop()


def test_hook_failure_is_an_error_outcome_and_the_runner_goes_on(search):
    calls = []

    def on_finish(job, outcome):
        calls.append(outcome.state)
        if len(calls) == 1:
            raise RuntimeError("boom")

    logged = []
    runner = jobs.JobRunner(on_finish=on_finish, log=logged.append)
    try:
        search.release()
        t = runner.submit(request())
        assert t.wait(5.0)
        assert t.outcome.state == "error" and "boom" in t.outcome.reason and any("boom" in x for x in logged)
        again = runner.submit(request())       # an error is not cached: planned again, now fine
        assert not again.from_cache and again.wait(5.0) and again.outcome.state == jobs.DONE
    finally:
        runner.stop()


def test_stop_answers_every_waiting_ticket(search):
    runner = jobs.JobRunner(max_queued=3)
    tickets = [runner.submit(request(dx)) for dx in (0.0, 0.1, 0.2)]
    assert search.started.wait(5.0)
    t0 = time.monotonic()
    runner.stop(timeout=2.0)
    assert time.monotonic() - t0 < 2.0
    assert all(t.done() and t.outcome.state == "cancelled" for t in tickets)
    with pytest.raises(jobs.Refused) as exc:
        runner.submit(request())
    assert exc.value.code == "shutting_down"


@pytest.mark.parametrize("radius,word", [(-0.1, "goal_radius"), (float("nan"), "goal_radius"),
                                         (3e38, "1000"), (jobs.MAX_GOAL_RADIUS * 1.01, "1000")])
def test_goal_radius_bounded(radius, word):
    with pytest.raises(ValueError, match=word):
        jobs.make_request(SCENARIO, "4", "default", 0, 5.0, SCENARIO.start, SCENARIO.goal, radius)


def test_a_request_the_core_refuses_is_a_rejected_outcome(monkeypatch):
    """api.plan refusing before its search (InputError) is an answer, not an internal error; any other
    ValueError out of it (numpy's, inside the search) is one, not the request's fault."""
    calls = []

    def refuse(scenario, variant, **kw):
        calls.append(kw)
        raise api.InputError("goal: [4.5, 2.5, 0.0]: held by no mode")

    monkeypatch.setattr(api, "plan", refuse)
    runner = jobs.JobRunner()
    try:
        t = runner.submit(request())
        assert t.wait(5.0)
        assert t.outcome.state == jobs.REJECTED and "held by no mode" in t.outcome.reason
        again = runner.submit(request())
        assert again.from_cache and len(calls) == 1

        def broken(scenario, variant, **kw):
            raise ValueError("zero-size array to reduction operation maximum which has no identity")
        monkeypatch.setattr(api, "plan", broken)
        t = runner.submit(request(dx=0.1))  # another request: not the cached refusal
        assert t.wait(5.0)
        assert t.outcome.state == "error" and t.outcome.reason.startswith("internal error: ValueError: zero-size")
    finally:
        runner.stop()
