"""The benchmark's unit of speed: the CPU time of one bare DAQP solve, timed in the calling process.

A plan's CPU time divided by this unit says how many bare QP solves the plan
costs; divided by (its QP solves x this unit) it says how much more the plan
costs than its QPs would if each were one bare solver call. Both ratios carry
over between machines and loads better than seconds do, since the unit is
measured in the same process, next to the plans it divides.

The problem solved (:func:`unit_problem`) has the size of the force QP (3.21)
of two drones and two contacts: 8 variables, 3 equality rows, 5 simple bounds.
It is handed to ``daqp.solve`` in DAQP's own form, with no layer of this
project in between: ``blower <= [x[:5]; A x] <= bupper``, the first 5 entries
of the bounds being the simple bounds on x[0..4] (DAQP reads entries beyond
the rows of A as simple bounds) and the last 3 the rows of A with
``bupper == blower == b`` and ``sense == 5`` (DAQP's equality flag).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

N_VARIABLES = 8
N_EQUALITIES = 3
N_BOUNDS = 5
BATCHES = 5
SOLVES_PER_BATCH = 2000
_EQUALITY = 5  # DAQP's sense flag: active and immutable
_cached: Optional[float] = None


@dataclass(frozen=True)
class UnitProblem:
    """min 1/2 x^T H x + f^T x  s.t.  lower <= x[:5] <= upper,  A x = b, in DAQP's arrays."""
    H: np.ndarray       # 8 x 8, symmetric positive definite
    f: np.ndarray       # 8
    A: np.ndarray       # 3 x 8, the equality rows
    bupper: np.ndarray  # 5 upper bounds on x[0..4], then b
    blower: np.ndarray  # 5 lower bounds on x[0..4], then b
    sense: np.ndarray   # 5 zeros (inequalities), then 3 equality flags

    def solve(self):
        """One bare DAQP call: (x, fval, exitflag, info) as ``daqp.solve`` returns them."""
        import daqp
        return daqp.solve(self.H, self.f, self.A, self.bupper, self.blower, self.sense)


def unit_problem() -> UnitProblem:
    """The fixed problem the unit times: feasible, with the unconstrained minimum outside the bounds
    (so the active set is not empty at the solution). Deterministic: the same arrays every call."""
    rng = np.random.default_rng(16)
    m = rng.standard_normal((N_VARIABLES, N_VARIABLES))
    H = m @ m.T + N_VARIABLES * np.eye(N_VARIABLES)
    f = 20.0 * rng.standard_normal(N_VARIABLES)
    A = rng.standard_normal((N_EQUALITIES, N_VARIABLES))
    b = rng.standard_normal(N_EQUALITIES)
    lower, upper = np.zeros(N_BOUNDS), np.full(N_BOUNDS, 1.0)
    sense = np.concatenate([np.zeros(N_BOUNDS), np.full(N_EQUALITIES, _EQUALITY)]).astype(np.intc)
    return UnitProblem(np.ascontiguousarray(H), np.ascontiguousarray(f), np.ascontiguousarray(A),
                       np.concatenate([upper, b]), np.concatenate([lower, b]), sense)


def bare_qp_seconds(batches: int = BATCHES, solves: int = SOLVES_PER_BATCH,
                    clock: Callable[[], float] = time.process_time) -> float:
    """CPU seconds of one bare DAQP solve of :func:`unit_problem`: the least, over ``batches``
    batches, of a batch's CPU time (``clock``, the process's CPU time by default) divided by its
    ``solves`` solves. The arrays are built once, outside the timing; each solve is one
    ``daqp.solve`` call on them. Raises RuntimeError when DAQP does not solve the problem."""
    if batches < 1 or solves < 1:
        raise ValueError(f"batches {batches}, solves {solves}: both must be >= 1")
    p = unit_problem()
    import daqp
    exitflag = p.solve()[2]
    if exitflag != 1:
        raise RuntimeError(f"the unit problem: DAQP exit flag {exitflag} (expected 1, solved)")
    H, f, A, bu, bl, sense = p.H, p.f, p.A, p.bupper, p.blower, p.sense
    solve = daqp.solve
    best = float("inf")
    for _ in range(batches):
        t0 = clock()
        for _ in range(solves):
            solve(H, f, A, bu, bl, sense)
        best = min(best, clock() - t0)
    return best / solves


def process_unit() -> float:
    """:func:`bare_qp_seconds` measured once per process (the first call) and reused, so that every
    plan a benchmark worker runs is divided by the unit of its own process."""
    global _cached
    if _cached is None:
        _cached = bare_qp_seconds()
    return _cached
