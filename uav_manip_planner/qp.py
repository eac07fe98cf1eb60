"""Quadratic programs of the form used by (3.21) and (3.25).

    min 1/2 x^T H x + g^T x   s.t.  A x = b,  C x >= l

Backends:
- ``daqp`` (the default, on the hot path): DAQP's dual active-set solver,
  called directly. It proves infeasibility exactly and fast, which matters
  here because most mode combinations are infeasible.
- ``proxsuite``: dense ProxQP, one solver object kept per problem shape and
  updated. Measured on this project's problems: 25-40 us on a feasible QP,
  but up to 4 s to declare a one-variable infeasible problem infeasible
  (DAQP: 5-13 us), so it is capped at ``PROXSUITE_MAX_ITER`` iterations.
- ``qpsolvers:<name>``: any solver qpsolvers knows, for portability and
  cross-checks.
Every result is checked: the solver status, and the constraint residuals
against :data:`FEASIBILITY_TOL`; an unsolved problem returns None.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import numpy as np
from scipy.linalg.lapack import dgesdd as _gesdd

from .errors import InputError

FEASIBILITY_TOL = 1e-6
PROXSUITE_MAX_ITER = 300
BACKENDS = ("daqp", "proxsuite", "qpsolvers:<solver>")


def backend_problem(backend: str) -> Optional[str]:
    """Why ``backend`` names no backend (daqp, proxsuite, qpsolvers:<solver>), or None; whether the
    solver qpsolvers is to use is installed is QPSolver's to say, when it is built."""
    if backend in ("daqp", "proxsuite") or (backend.startswith("qpsolvers:") and len(backend) > len("qpsolvers:")):
        return None
    return "must be 'daqp', 'proxsuite' or 'qpsolvers:<solver>'"


@dataclass
class QPStats:
    """Counts and time of QP solves (the benchmark reports microseconds per QP)."""
    solves: int = 0
    seconds: float = 0.0


@dataclass
class Reduced:
    """Constraints A x = b, C x >= l with the equalities eliminated: x = x0 + N z (N None: no
    equalities, x = z), C x >= l as Cz z >= lz."""
    x0: np.ndarray
    N: Optional[np.ndarray]
    A: Optional[np.ndarray]
    b: Optional[np.ndarray]
    C: Optional[np.ndarray]
    l: Optional[np.ndarray]
    Cz: Optional[np.ndarray]
    lz: Optional[np.ndarray]


@dataclass
class QPSolver:
    """A QP backend with a cache of problem objects by shape."""
    backend: str = "daqp"
    stats: QPStats = field(default_factory=QPStats)
    _cache: Dict[Tuple[int, int, int], object] = field(default_factory=dict, repr=False)

    def __post_init__(self):
        if backend_problem(self.backend):
            raise InputError(f"QP backend {self.backend!r}: use one of {', '.join(BACKENDS)}")
        if self.backend.startswith("qpsolvers:"):
            import qpsolvers
            name = self.backend.split(":", 1)[1]
            if name not in qpsolvers.available_solvers:
                raise InputError(f"QP backend {self.backend!r}: solver not installed "
                                 f"(available: {', '.join(qpsolvers.available_solvers)})")

    def solve(self, H, g, A=None, b=None, C=None, l=None) -> Optional[np.ndarray]:
        """Solve the QP; None when the solver fails or the result violates a constraint.

        The equalities are eliminated first (:meth:`reduce`), then the inequality QP
        in the reduced variables is solved (:meth:`solve_reduced`)."""
        red = self.reduce(A, b, C, l)
        return None if red is None else self.solve_reduced(red, H, g)

    def reduce(self, A, b, C=None, l=None) -> Optional["Reduced"]:
        """Eliminate A x = b: x = x0 + N z with x0 the least-squares solution and N a basis of A's
        null space (SVD). Redundant or contradictory equality rows, which the mode constraints
        produce (collinear contacts, zeroed forces), then cost nothing; an inconsistent system
        gives None (infeasible at once). The result serves any objective (H, g) on the same
        constraints (:meth:`solve_reduced`). Its time counts in the QP time, and an infeasible
        reduction counts as a solve (the QP it was for is answered)."""
        t0 = time.perf_counter()
        red = self._reduce(A, b, C, l)
        self.stats.solves += red is None
        self.stats.seconds += time.perf_counter() - t0
        return red

    @staticmethod
    def _reduce(A, b, C, l) -> Optional["Reduced"]:
        if A is None or A.shape[0] == 0:
            x0, N = None, None
        else:
            u, sv, vt, info = _gesdd(A)  # LAPACK's SVD as numpy's, without its per-call checks
            if info != 0:
                u, sv, vt = np.linalg.svd(A)
            rank = int(np.count_nonzero(sv > 1e-10 * max(1.0, sv[0]))) if len(sv) else 0
            x0 = vt[:rank].T @ ((u[:, :rank].T @ b) / sv[:rank])
            if abs(A @ x0 - b).max() > FEASIBILITY_TOL:
                return None
            N = vt[rank:].T
        if C is None or C.shape[0] == 0:
            return Reduced(x0, N, A, b, None, None, None, None)
        if N is None:
            return Reduced(x0, N, A, b, C, l, C, l)
        return Reduced(x0, N, A, b, C, l, C @ N, l - C @ x0)

    def solve_reduced(self, red: "Reduced", H, g) -> Optional[np.ndarray]:
        """Solve min 1/2 x^T H x + g^T x on constraints already reduced by :meth:`reduce`."""
        t0 = time.perf_counter()
        try:
            return self._finish(red, H, g)
        finally:
            self.stats.solves += 1
            self.stats.seconds += time.perf_counter() - t0

    def _finish(self, red: "Reduced", H, g) -> Optional[np.ndarray]:
        """The inequality QP in z, then the checks of every result: finite, and the original
        equalities and inequalities within FEASIBILITY_TOL."""
        N, x0 = red.N, red.x0
        if N is None:
            x = self._solve(H, g, None, None, red.Cz, red.lz)
        elif N.shape[1] == 0:
            x = x0
        else:
            z = self._solve(N.T @ H @ N, N.T @ (H @ x0 + g), None, None, red.Cz, red.lz)
            x = None if z is None else x0 + N @ z
        if x is None or not np.isfinite(x).all():
            return None
        if red.A is not None and len(red.b) and abs(red.A @ x - red.b).max() > FEASIBILITY_TOL:
            return None
        if red.C is not None and (red.C @ x - red.l).min() < -FEASIBILITY_TOL:
            return None
        return x

    def _solve(self, H, g, A, b, C, l):
        n = H.shape[0]
        ne = 0 if A is None else A.shape[0]
        ni = 0 if C is None else C.shape[0]
        if self.backend == "daqp":
            import daqp
            if ni == 0:
                return np.linalg.solve(H, -g)
            x, _, exitflag, _ = daqp.solve(np.ascontiguousarray(H, float), np.ascontiguousarray(g, float),
                                           np.ascontiguousarray(C, float), np.full(ni, 1e30),
                                           np.ascontiguousarray(l, float))
            return np.asarray(x) if exitflag >= 1 else None
        if self.backend == "proxsuite":
            from proxsuite import proxqp
            key = (n, ne, ni)
            qp = self._cache.get(key)
            u = None if ni == 0 else np.full(ni, np.inf)
            args = (H, g, A if ne else None, b if ne else None, C if ni else None, l if ni else None, u)
            if qp is None:
                qp = proxqp.dense.QP(n, ne, ni)
                qp.settings.eps_abs = 1e-9
                qp.settings.eps_rel = 0.0
                qp.settings.max_iter = PROXSUITE_MAX_ITER
                qp.settings.initial_guess = proxqp.InitialGuess.NO_INITIAL_GUESS
                qp.init(*args)
                self._cache[key] = qp
            else:
                qp.update(*args)
            qp.solve()
            if qp.results.info.status != proxqp.PROXQP_SOLVED:
                return None
            return np.array(qp.results.x)
        import qpsolvers
        solver = self.backend.split(":", 1)[1]
        return qpsolvers.solve_qp(H, g, G=None if ni == 0 else -C, h=None if ni == 0 else -l,
                                  A=A if ne else None, b=b if ne else None, solver=solver)
