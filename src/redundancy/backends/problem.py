r"""The one QP every backend solves, its result, the solve limits and the tolerance table.

.. math::

    \min_x \tfrac12 x^T H x + f^T x \quad \text{s.t.}\quad G x \le h,\;
    A x = b,\; lb \le x \le ub ,

with ``H`` symmetric positive definite. An absent bound is ``-inf``/``+inf`` (the one infinity
of the project: :data:`INFINITY`); a row with ``h = +inf`` is inactive. Each backend translates
that to its solver's own convention (DAQP's ``1e30``, ProxQP's ``1e20``, ...) at its boundary.

Every solve is bounded by :class:`SolveLimits` (an iteration cap and a wall-time budget) and
returns a :class:`QPSolution` whose :attr:`QPSolution.status` says what happened; a backend
never raises on a solver failure and never returns NaN.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from .._jit import njit
from .._linalg import dot
from .._validation import as_scalar
from ..errors import InvalidInputError

__all__ = [
    "INFINITY",
    "TOLERANCES",
    "QPProblem",
    "QPSolution",
    "QPStatus",
    "SolveLimits",
    "Tolerances",
]

INFINITY = math.inf
"""An absent bound or an inactive row (``h = +inf``). Backends translate it."""


@dataclass(frozen=True)
class Tolerances:
    """The project's numerical tolerances, in one place.

    Attributes:
        feasibility: The own solver counts a row ``g^T x <= h`` as violated when
            ``g^T x - h > feasibility (1 + |h|)``.
        solver: Primal accuracy asked of the external active-set solvers (DAQP ``primal_tol``,
            qpOASES through CasADi).
        proximal: Accuracy asked of ProxQP (``eps_abs``) on problems of more than
            :attr:`small` variables (smaller ones get :attr:`solver`). A proximal method pays
            for every digit; beyond 1e-8 its warm start stops helping on the MPC's horizon
            QPs, and the verification holds the hard limits to :attr:`verify` whatever its
            accuracy.
        admm: Accuracy asked of OSQP (``eps_abs`` = ``eps_rel``), with polishing, which
            recovers the active-set solution; ADMM converges linearly, so each digit costs a
            constant number of iterations.
        small: Problems with at most this many variables (the resolvers') are solved to
            :attr:`solver` by every backend and checked for termination every iteration.
        stationarity: A solution whose KKT stationarity residual ``||H x + f + z_box + G^T z
            + A^T y||_inf`` exceeds this times ``1 + ||H x||_inf + ||f||_inf`` is not optimal
            (a solver that reports success at a wrong point), or where a positive multiplier
            sits on a row with more slack than that, the layer re-solves exactly.
        verify: Largest violation of a bound or row a returned solution may have, relative to
            ``1 + |right-hand side|`` (:meth:`QPProblem.violation`); beyond it the layer
            repairs the solution (projection onto the bounds, then the exact solver) or
            reports failure. Hard limits are rows and bounds, so no command leaves a hard limit
            by more than this (a resolver's position bound of ``(q_max - q) / dt`` is kept to
            1e-9 of itself: the position after the step to about 1e-11 rad or m).
        dual: A bound or row counts as active when its multiplier exceeds this [cost units].
        singular: Relative pivot below which a matrix counts as singular in the own solver.
    """

    feasibility: float = 1e-10
    solver: float = 1e-10
    proximal: float = 1e-8
    admm: float = 1e-7
    small: int = 12
    stationarity: float = 1e-5
    verify: float = 1e-9
    dual: float = 1e-10
    singular: float = 1e-13


TOLERANCES = Tolerances()
"""The tolerance table used by every backend."""


class QPStatus(enum.Enum):
    """What one QP solve found.

    Attributes:
        SOLVED: An optimal solution (verified against the bounds and rows).
        INFEASIBLE: The constraints admit no point (or the equality rows are dependent).
        ITERATION_LIMIT: The iteration cap was reached first.
        TIME_LIMIT: The wall-time budget was exceeded.
        FAILED: The solver failed otherwise (bad data, numerical breakdown, an exception).
    """

    SOLVED = "solved"
    INFEASIBLE = "infeasible"
    ITERATION_LIMIT = "iteration_limit"
    TIME_LIMIT = "time_limit"
    FAILED = "failed"


@dataclass(frozen=True)
class SolveLimits:
    """Bounds on one solve.

    Attributes:
        max_iter: Iteration cap passed to the solver (active-set changes, ADMM or proximal
            iterations, by solver).
        time_budget: Wall-time budget of one solve [s]. Solvers that take a time limit get it;
            every solve is timed and one that overruns is reported as
            :attr:`QPStatus.TIME_LIMIT` (its answer is not used). The default, 50 ms (five
            periods of the episodes' 100 Hz control), guards against a solver that does not
            return; normal solves take microseconds to a millisecond, so it does not trip on a
            loaded machine. A controller with a hard real-time deadline sets its own (e.g. half
            its period).
    """

    max_iter: int = 1000
    time_budget: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.max_iter, (int, np.integer)) or self.max_iter < 1:
            raise InvalidInputError("max_iter", f"expected an integer >= 1, got {self.max_iter!r}")
        as_scalar("time_budget", self.time_budget, positive=True)


@dataclass
class QPProblem:
    """One QP (module docstring); arrays are float64 and C-contiguous.

    Attributes:
        H: ``(n, n)`` symmetric positive definite Hessian.
        f: ``(n,)`` linear cost.
        G: ``(k, n)`` inequality rows (``k`` may be 0).
        h: ``(k,)`` their right-hand sides (``+inf``: inactive).
        A: ``(me, n)`` equality rows (``me`` may be 0).
        b: ``(me,)`` their right-hand sides.
        lb: ``(n,)`` lower bounds (``-inf``: none).
        ub: ``(n,)`` upper bounds (``+inf``: none).
        row_keys: ``(k,)`` increasing integer identity of each inequality row, or ``None``.
            A caller whose row set changes between solves of one workspace (a presolve that
            drops the rows no point inside the bounds can reach) names the rows the same way
            every time; a workspace then carries its warm start over to the rows it has seen
            (:meth:`~redundancy.backends.Workspace.update`) instead of starting cold.
    """

    H: np.ndarray
    f: np.ndarray
    G: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    h: np.ndarray = field(default_factory=lambda: np.zeros(0))
    A: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    b: np.ndarray = field(default_factory=lambda: np.zeros(0))
    lb: np.ndarray = None  # type: ignore[assignment]  # None: no bounds; an array after init
    ub: np.ndarray = None  # type: ignore[assignment]
    row_keys: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.H = np.ascontiguousarray(self.H, dtype=float)
        self.f = np.ascontiguousarray(self.f, dtype=float).ravel()
        n = self.f.shape[0]
        if self.H.shape != (n, n):
            raise InvalidInputError("H", f"expected shape ({n}, {n}), got {self.H.shape}")
        self.G = _rows("G", self.G, n)
        self.h = np.ascontiguousarray(self.h, dtype=float).ravel()
        self.A = _rows("A", self.A, n)
        self.b = np.ascontiguousarray(self.b, dtype=float).ravel()
        if self.h.shape[0] != self.G.shape[0]:
            raise InvalidInputError("h", f"expected {self.G.shape[0]} entries, got {self.h.shape}")
        if self.b.shape[0] != self.A.shape[0]:
            raise InvalidInputError("b", f"expected {self.A.shape[0]} entries, got {self.b.shape}")
        self.lb = np.full(n, -INFINITY) if self.lb is None else _vector("lb", self.lb, n)
        self.ub = np.full(n, INFINITY) if self.ub is None else _vector("ub", self.ub, n)
        for name in ("H", "f", "G", "A", "b"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise InvalidInputError(name, "has non-finite entries")
        if np.any(np.isnan(self.h)) or np.any(self.h == -INFINITY):
            raise InvalidInputError("h", "entries must be finite or +inf")
        if self.row_keys is not None:
            keys = np.ascontiguousarray(self.row_keys).ravel()
            if keys.dtype.kind not in "iu" or keys.shape[0] != self.G.shape[0]:
                raise InvalidInputError(
                    "row_keys", f"expected {self.G.shape[0]} integers, got {keys.dtype} "
                    f"{keys.shape}"
                )
            if np.any(np.diff(keys) <= 0):
                raise InvalidInputError("row_keys", "must be strictly increasing")
            self.row_keys = keys.astype(np.int64)

    @property
    def n(self) -> int:
        """Number of variables."""
        return int(self.f.shape[0])

    @classmethod
    def prepared(
        cls,
        H: np.ndarray,
        f: np.ndarray,
        G: np.ndarray,
        h: np.ndarray,
        A: np.ndarray,
        b: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
        row_keys: np.ndarray | None = None,
    ) -> QPProblem:
        """A problem from arrays the caller formed in this class's conventions, unchecked.

        For a caller that builds the same QP every control period from its own, already
        checked data (the MPC's horizon): float64 C-contiguous arrays of the documented shapes,
        finite except ``h = +inf`` and absent bounds. Nothing is checked or copied; a
        workspace still verifies every solution against these arrays.
        """
        problem = cls.__new__(cls)
        problem.H, problem.f, problem.G, problem.h = H, f, G, h
        problem.A, problem.b, problem.lb, problem.ub = A, b, lb, ub
        problem.row_keys = row_keys
        return problem

    def violation(self, x: np.ndarray) -> float:
        """Largest violation of ``x`` over bounds, rows and equalities (0 when feasible).

        Each is relative to ``1 + |right-hand side|``.
        """
        return float(_violation(
            self.G, self.h, self.A, self.b, self.lb, self.ub, np.asarray(x, dtype=float)
        ))

    def check(
        self, x: np.ndarray, z: np.ndarray, y: np.ndarray, z_box: np.ndarray
    ) -> tuple[bool, float, bool]:
        """Whether ``x`` is finite, its violation, and the KKT conditions with the multipliers.

        Returns ``(finite, violation, stationary)``. Stationarity:
        ``||H x + f + z_box + G^T z + A^T y||_inf`` within :attr:`Tolerances.stationarity`
        times ``1 + ||H x||_inf + ||f||_inf``, and complementarity (no multiplier above that
        on a row or bound with more slack than that). Multipliers of the wrong length (a
        solver that does not report them) are not checked; a non-finite ``x`` is neither.
        """
        x = np.asarray(x, dtype=float)
        if not _all_finite(x):
            return False, math.inf, False
        if z.shape[0] != self.h.shape[0] or y.shape[0] != self.b.shape[0] or (
            z_box.shape[0] != self.n
        ):
            return True, self.violation(x), True
        worst, stationary = _check(
            self.H, self.f, self.G, self.h, self.A, self.b, self.lb, self.ub, x, z, y, z_box,
            TOLERANCES.stationarity,
        )
        return True, float(worst), bool(stationary)


@njit
def _all_finite(x: np.ndarray) -> bool:
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@njit
def _violation(
    G: np.ndarray, h: np.ndarray, A: np.ndarray, b: np.ndarray, lb: np.ndarray, ub: np.ndarray,
    x: np.ndarray,
) -> float:
    """:meth:`QPProblem.violation`: relative to ``1 + |rhs|``; infinite bounds never violate."""
    worst = 0.0
    for i in range(x.shape[0]):
        if math.isfinite(lb[i]):
            worst = max(worst, (lb[i] - x[i]) / (1.0 + abs(lb[i])))
        if math.isfinite(ub[i]):
            worst = max(worst, (x[i] - ub[i]) / (1.0 + abs(ub[i])))
    for r in range(G.shape[0]):
        if math.isfinite(h[r]):
            worst = max(worst, (dot(G[r], x) - h[r]) / (1.0 + abs(h[r])))
    for r in range(A.shape[0]):
        worst = max(worst, abs(dot(A[r], x) - b[r]) / (1.0 + abs(b[r])))
    return worst if worst == worst else 0.0  # NaN (non-finite x) is the caller's to reject


@njit
def _check(
    H: np.ndarray, f: np.ndarray, G: np.ndarray, h: np.ndarray, A: np.ndarray, b: np.ndarray,
    lb: np.ndarray, ub: np.ndarray, x: np.ndarray, z: np.ndarray, y: np.ndarray,
    z_box: np.ndarray, stationarity: float,
) -> tuple[float, bool]:
    """:meth:`QPProblem.check` (violation, KKT conditions) in one pass over the data."""
    n = x.shape[0]
    residual = np.empty(n)
    for i in range(n):
        residual[i] = dot(H[i], x)
    scale = 0.0
    for i in range(n):
        scale = max(scale, abs(residual[i]), abs(f[i]))
        residual[i] += f[i] + z_box[i]
    for r in range(G.shape[0]):
        if z[r] != 0.0:
            for i in range(n):
                residual[i] += z[r] * G[r, i]
    for r in range(A.shape[0]):
        if y[r] != 0.0:
            for i in range(n):
                residual[i] += y[r] * A[r, i]
    tol = stationarity * (1.0 + scale)
    stationary = True
    for i in range(n):
        if abs(residual[i]) > tol:
            stationary = False
    for r in range(G.shape[0]):  # a multiplier on a row with slack (any, on an absent row)
        slack = h[r] - dot(G[r], x) if math.isfinite(h[r]) else math.inf
        if min(z[r], slack) > tol:
            stationary = False
    for i in range(n):
        slack = ub[i] - x[i] if math.isfinite(ub[i]) else math.inf
        if min(max(z_box[i], 0.0), slack) > tol:
            stationary = False
        slack = x[i] - lb[i] if math.isfinite(lb[i]) else math.inf
        if min(max(-z_box[i], 0.0), slack) > tol:
            stationary = False
    return _violation(G, h, A, b, lb, ub, x), stationary


def _rows(name: str, value: object, n: int) -> np.ndarray:
    array = np.ascontiguousarray(value, dtype=float)
    if array.size == 0:
        return np.zeros((0, n))
    if array.ndim != 2 or array.shape[1] != n:
        raise InvalidInputError(name, f"expected shape (k, {n}), got {array.shape}")
    return array


def _vector(name: str, value: object, n: int) -> np.ndarray:
    array = np.ascontiguousarray(value, dtype=float).ravel()
    if array.shape != (n,):
        raise InvalidInputError(name, f"expected {n} entries, got {array.shape}")
    if np.any(np.isnan(array)):
        raise InvalidInputError(name, "has NaN entries")
    return array


@dataclass(frozen=True)
class QPSolution:
    """The outcome of one solve.

    Attributes:
        x: ``(n,)`` solution; zeros unless :attr:`status` is ``SOLVED``.
        status: A :class:`QPStatus`.
        iterations: Solver iterations (-1 when the solver does not say).
        z: ``(k,)`` multipliers of the rows ``G x <= h`` (>= 0; zero when unknown).
        y: ``(me,)`` multipliers of the equality rows.
        z_box: ``(n,)`` multipliers of the bounds: > 0 at an upper bound, < 0 at a lower one.
        setup_time: Time to set up or update the workspace [s].
        solve_time: Time in the solver [s].
        message: Why a solve did not succeed, or what repair was applied ("" when clean).
    """

    x: np.ndarray
    status: QPStatus
    iterations: int = -1
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    y: np.ndarray = field(default_factory=lambda: np.zeros(0))
    z_box: np.ndarray = field(default_factory=lambda: np.zeros(0))
    setup_time: float = 0.0
    solve_time: float = 0.0
    message: str = ""

    @property
    def found(self) -> bool:
        """Whether an optimal solution was found."""
        return self.status is QPStatus.SOLVED
