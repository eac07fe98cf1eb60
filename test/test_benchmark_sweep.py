"""The benchmark's unit of speed (qp_unit), its speed table, the progress bar, and the sweep on both
backends (a local process pool and Ray), which must give the same rows."""
import io
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from uav_manip_planner import benchmark, qp_unit, sweep

BENCH = os.path.join(sys.prefix, "bin", "uav-manip-bench")


def test_unit_problem_is_the_stated_qp_and_daqp_solves_it_exactly():
    p = qp_unit.unit_problem()
    assert p.H.shape == (8, 8) and p.A.shape == (3, 8) and p.bupper.shape == p.blower.shape == (8,)
    assert np.all(np.linalg.eigvalsh(p.H) > 0) and np.allclose(p.H, p.H.T)
    assert list(p.sense) == [0] * 5 + [5] * 3
    x, _, exitflag, _ = p.solve()
    x = np.asarray(x)
    assert exitflag == 1
    lower, upper, b = p.blower[:5], p.bupper[:5], p.bupper[5:]
    assert np.allclose(p.A @ x, b, atol=1e-9)
    assert np.all(x[:5] >= lower - 1e-9) and np.all(x[:5] <= upper + 1e-9)
    active = np.isclose(x[:5], lower, atol=1e-9) | np.isclose(x[:5], upper, atol=1e-9)
    assert active.any()  # the unconstrained minimum is outside the bounds
    # KKT: with the active bounds and the equalities as equalities, x is the equality-constrained optimum
    E = np.vstack([p.A, np.eye(8)[:5][active]])
    e = np.concatenate([b, np.where(np.isclose(x[:5], lower, atol=1e-9), lower, upper)[active]])
    kkt = np.block([[p.H, E.T], [E, np.zeros((len(E), len(E)))]])
    sol = np.linalg.solve(kkt, np.concatenate([-p.f, e]))
    assert np.allclose(sol[:8], x, atol=1e-7)
    mult = sol[8 + 3:]  # bound multipliers: a lower bound pushes up, an upper bound down
    at_lower = np.isclose(x[:5], lower, atol=1e-9)[active]
    assert np.all(np.where(at_lower, -mult, mult) >= -1e-7)


def test_bare_qp_seconds_is_the_least_batch_over_its_solves():
    ticks = iter([0.0, 5.0, 10.0, 13.0, 20.0, 24.0])  # batches of 5, 3 and 4 clock seconds
    assert qp_unit.bare_qp_seconds(batches=3, solves=10, clock=lambda: next(ticks)) == pytest.approx(0.3)
    real = qp_unit.bare_qp_seconds(batches=2, solves=200)
    assert 1e-7 < real < 1e-3  # one 8-variable solve: microseconds
    with pytest.raises(ValueError, match="batches 0"):
        qp_unit.bare_qp_seconds(batches=0)


def _row(scenario, variant, planner, seed, cpu, unit, solves, ok=True):
    return {"scenario": scenario, "variant": variant, "planner": planner, "seed": seed, "success": ok,
            "cpu_time_s": cpu, "bare_qp_s": unit, "qp_solves": solves}


def test_speed_summary_divides_each_run_by_its_own_process_unit():
    rows = [_row("s", "1", "a", 0, 0.01, 1e-6, 100), _row("s", "1", "a", 1, 0.04, 2e-6, 0, ok=False),
            _row("s", "1", "a", 2, 0.03, 1e-5, 1000), _row("t", "2", "a", 0, 1.0, 1e-6, 10)]
    speed = benchmark.speed_summary(rows, ["a", "b"])
    assert [(s["scenario"], s["variant"], s["planner"], s["runs"], s["successes"]) for s in speed] == [
        ("s", "1", "a", 3, 2), ("t", "2", "a", 1, 1)]
    s = speed[0]
    assert s["bare_qp_units"] == pytest.approx(10000)          # median of 10000, 20000, 3000
    assert s["per_qp_solve"] == pytest.approx((100 + 3) / 2)   # runs without QP solves left out
    assert s["median_cpu_time_s"] == pytest.approx(0.03) and s["bare_qp_us"] == pytest.approx(2.0)
    table = benchmark.speed_table(speed)
    assert "| s | 1 | a | 2/3 | 2.00 | 0.03 | 100 | 10000 | 51.5 |" in table
    assert "| t | 2 | a | 1/1 | 1.00 | 1 | 10 | 1000000 | 1e+05 |" in table


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_a_worker_warms_up_once_before_it_times_anything(tmp_path, monkeypatch):
    """run_one makes the untimed warm-up plan once per process, before the unit of speed is measured
    and the first run is timed; later runs go straight to their own plan."""
    from uav_manip_planner import api
    calls = []
    real_plan = api.plan

    def plan(*args, **kw):
        first = args[0]  # a scenario name and variant, or the Scenario a run loaded
        calls.append(tuple(args[:2]) if isinstance(first, str) else (first.name, first.variant))
        return real_plan(*args, **kw)
    monkeypatch.setattr(api, "plan", plan)
    monkeypatch.setattr(benchmark, "_warm", False)
    monkeypatch.setattr(qp_unit, "_cached", None)
    order = []
    real_unit = qp_unit.bare_qp_seconds
    monkeypatch.setattr(qp_unit, "bare_qp_seconds", lambda *a, **k: (order.append(len(calls)), real_unit(*a, **k))[1])
    job = {"scenario": "square_with_single_drone", "variant": "4", "planner": "default", "time_limit": 30.0,
           "out": str(tmp_path), "fly": False}
    rows = [benchmark.run_one({**job, "seed": s}) for s in (0, 1)]
    assert calls == [benchmark.WARM_UP, ("square_with_single_drone", "4"), ("square_with_single_drone", "4")]
    assert order == [1]  # the unit measured after the warm-up, once
    assert all(r["success"] and r["valid"] for r in rows)


def test_progress_bar_lines_and_terminal_redraw():
    log = io.StringIO()
    bar = sweep.ProgressBar(4, stream=log, width=8)
    for i in range(4):
        bar.advance(f"run {i}", warning="INVALID PLAN: x" if i == 1 else "")
    lines = log.getvalue().splitlines()
    assert len(lines) == 4 and lines[0].startswith("[1/4") and "|##------| run 0" in lines[0]
    assert "|########| run 3" in lines[3] and lines[1].endswith("INVALID PLAN: x")
    tty = _Tty()
    bar = sweep.ProgressBar(2, stream=tty, width=4)
    bar.advance("a", warning="INVALID PLAN: y")
    bar.advance("b")
    text = tty.getvalue()
    assert text.count("\n") == 2 and "\r\x1b[KINVALID PLAN: y\n" in text and text.endswith("|####| b\n")


def test_address_errors_are_clear_and_fast():
    with pytest.raises(ValueError, match="HOST:PORT"):
        sweep.check_address("nonsense")
    with pytest.raises(ConnectionError, match="no Ray cluster answers"):
        sweep.check_address("127.0.0.1:1", timeout=2.0)
    with pytest.raises(ValueError, match="only with backend 'ray'"):
        sweep.run_jobs(benchmark.run_one, [], backend="pool", address="127.0.0.1:1")
    p = subprocess.run([BENCH, "--backend", "ray", "--address", "127.0.0.1:1", "--seeds", "1"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "no Ray cluster answers" in p.stderr, p.stderr


def _mark_or_fail(job):
    """A worker for the pool test: job 1 raises; the others leave a file saying they ran, and take
    0.1 s as a plan would (an instant job could run them all before the failure is read)."""
    if job["n"] == 1:
        raise ValueError("job one refuses")
    time.sleep(0.1)
    open(os.path.join(job["dir"], str(job["n"])), "w").close()
    return {"n": job["n"]}


def test_a_failing_run_ends_the_pool_sweep_naming_the_run(tmp_path):
    jobs = [{"n": n, "dir": str(tmp_path), "out": "x"} for n in range(40)]
    with pytest.raises(sweep.JobError, match=r"run n=1, dir=.*: ValueError: job one refuses") as err:
        list(sweep.run_jobs(_mark_or_fail, jobs, backend="pool", processes=1))
    assert err.value.job is jobs[1]
    assert len(os.listdir(tmp_path)) < 10  # the jobs not yet started were cancelled


VARIANTS = ["square_on_surface:3", "square_with_single_drone:4"]
SAME = ("scenario", "variant", "planner", "seed", "success", "reason", "tree_nodes", "sampled_nodes", "path_nodes",
        "min_goal_distance", "qp_solves", "valid", "plan_file")
# A Ray cluster of one machine, on 127.0.0.1, kept up until its standard input closes.
CLUSTER = """
import sys, ray
ctx = ray.init(address="local", num_cpus=2, include_dashboard=False, object_store_memory=100 * 2 ** 20)
print(ctx.address_info["gcs_address"], flush=True)
sys.stdin.read()
ray.shutdown()
"""


def _start_sweep(out, *extra, env=None):
    return subprocess.Popen([BENCH, "--seeds", "2", "--planner", "default", "--variants", *VARIANTS, "--jobs", "2",
                             "--time-limit", "120", "--out", str(out), *extra],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)


def _result(proc, out):
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "[4/4" in err and "|" + "#" * 24 + "|" in err  # the progress bar
    summary = json.loads((out / "summary.json").read_text())
    plans = {r["plan_file"]: json.loads((out / r["plan_file"]).read_text()) for r in summary["rows"]}
    return summary, plans


def test_pool_and_ray_sweeps_give_the_same_rows(tmp_path):
    """The local pool, a local Ray of the benchmark's own and an existing Ray cluster (by address):
    the same rows and plans, but for timings. The sweeps run at the same time to save the Ray start-ups."""
    env = {**os.environ, **sweep.LOCAL_RAY_ENV}
    cluster = subprocess.Popen([sys.executable, "-c", CLUSTER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True, env=env)
    procs = []
    try:
        procs.append(_start_sweep(tmp_path / "pool"))
        procs.append(_start_sweep(tmp_path / "ray", "--backend", "ray"))
        address = cluster.stdout.readline().strip()
        assert address.startswith("127.0.0.1:"), address
        procs.append(_start_sweep(tmp_path / "cluster", "--backend", "ray", "--address", address, env=env))
        (pool, pool_plans), (local, local_plans), (remote, remote_plans) = [
            _result(p, tmp_path / name) for p, name in zip(procs, ("pool", "ray", "cluster"))]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
        cluster.stdin.close()
        try:
            cluster.wait(timeout=60)
        except subprocess.TimeoutExpired:
            cluster.kill()
    assert [(r["scenario"], r["variant"], r["seed"]) for r in pool["rows"]] == [
        ("square_on_surface", "3", 0), ("square_on_surface", "3", 1),
        ("square_with_single_drone", "4", 0), ("square_with_single_drone", "4", 1)]
    assert all(r["success"] and r["valid"] for r in pool["rows"])
    assert (pool["backend"], local["backend"], remote["backend"]) == ("pool", "ray", "ray")
    for other, plans in ((local, local_plans), (remote, remote_plans)):
        assert [{k: r[k] for k in SAME} for r in other["rows"]] == [{k: r[k] for k in SAME} for r in pool["rows"]]
        for name, doc in pool_plans.items():  # the plan files came back from the Ray workers whole
            assert plans[name]["waypoints"] == doc["waypoints"]
        assert [(s["scenario"], s["variant"], s["runs"], s["successes"], s["median_qp_solves"])
                for s in other["speed"]] == [(s["scenario"], s["variant"], s["runs"], s["successes"],
                                              s["median_qp_solves"]) for s in pool["speed"]]
    for summary in (pool, local, remote):
        for r in summary["rows"]:
            assert r["cpu_time_s"] > 0 and 1e-7 < r["bare_qp_s"] < 1e-3
            # api.plan's CPU time includes its QP solves, each at least about a bare solve
            assert r["cpu_time_s"] > r["qp_solves"] * r["bare_qp_s"]


def test_choose_variants_keeps_the_order_named_without_repeats():
    every = [("a", "1"), ("a", "2"), ("b", "1")]
    assert benchmark.choose_variants(None, every) == every
    assert benchmark.choose_variants(["b", "a:2", "a"], every) == [("b", "1"), ("a", "2"), ("a", "1")]
    with pytest.raises(ValueError, match="'a:3'"):
        benchmark.choose_variants(["a:3"], every)


def test_the_refusal_table_names_the_scenario_file_not_where_it_lies():
    reason = ("/somewhere/scenarios/worlds/too_heavy_crate.yaml: variants.lift.goal: [3.0, 1.5, 0.0]: "
              "not in static equilibrium in the air")
    rows = [{"scenario": "too_heavy_crate", "variant": "lift", "planner": "default", "expect": "refused",
             "refused": True, "success": False, "reason": reason, "wall_time_s": 0.01}]
    table = benchmark.refusals(rows)
    assert "| too_heavy_crate.yaml: variants.lift.goal: [3.0, 1.5, 0.0]: not in static equilibrium" in table
    assert "/somewhere" not in table
