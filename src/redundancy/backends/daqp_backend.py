"""DAQP (a dual active-set solver), warm-started from the previous active set.

The warm start is DAQP's own: every bound and row active at the previous solution is passed
as active in ``sense``, at its lower side when its multiplier is negative (DAQP's constants
``ACTIVE = 1``, ``LOWER = 2``, so ``3`` for a lower bound and ``1`` for an upper one);
equality rows are ``ACTIVE | IMMUTABLE = 5``. Re-solving the same problem then takes one
iteration; when rows come and go between solves (a presolve), the rows are matched by their
keys (:attr:`~redundancy.backends.QPProblem.row_keys`) and keep theirs. Absent bounds are
DAQP's infinity, ``1e30``.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from .problem import TOLERANCES, QPProblem, QPStatus
from .workspace import RawSolution, Workspace

__all__ = ["DaqpWorkspace"]

DAQP_INF = 1e30
"""DAQP's infinity (``DAQP_INF`` in its ``constants.h``)."""
ACTIVE, LOWER, IMMUTABLE = 1, 2, 4
"""DAQP's constraint masks (``DAQP_ACTIVE``, ``DAQP_LOWER``, ``DAQP_IMMUTABLE``)."""
_STATUS = {-1: QPStatus.INFEASIBLE, -4: QPStatus.ITERATION_LIMIT, -7: QPStatus.TIME_LIMIT}
"""DAQP's failure exit flags with a status of their own (others are FAILED). Every positive
flag is a success (1 optimal, 2 soft optimal; daqp 0.11 also returns 4 on some of the MPC's
horizon QPs, with a point that is the exact solver's to 1e-10): it is SOLVED, and the layer
verifies the point against every bound, row and the KKT conditions as for any backend."""


def _compile_once() -> None:
    """Compile (or load from the cache) the kernels below before any timed solve.

    :func:`warm_senses` runs inside the solve that the time budget measures; its first call
    in a process would otherwise be its compilation or cache load.
    """
    global _COMPILED
    if not _COMPILED:
        keys, empty = np.arange(2, dtype=np.int64), np.zeros(0)
        warm_senses(np.zeros(2))
        daqp_bounds(np.zeros(1), np.ones(1), empty, empty, np.empty(1), np.empty(1))
        carried_senses(np.zeros(3, dtype=np.int32), keys, keys, 0)
        _COMPILED = True


_COMPILED = False


class DaqpWorkspace(Workspace):
    """``daqp.solve`` with simple bounds passed natively and the active set carried over."""

    name = "daqp"

    def __init__(self, limits=None) -> None:  # noqa: ANN001
        super().__init__(limits)
        import daqp

        self._daqp = daqp
        _compile_once()
        self._sense: np.ndarray | None = None
        self._upper, self._lower = np.zeros(0), np.zeros(0)

    def _reset(self) -> None:
        self._sense = None

    def _setup(self, problem: QPProblem) -> None:
        self._update(problem)

    def _carry(self, old: np.ndarray, new: np.ndarray) -> bool:
        sense = self._sense
        if sense is None:
            return True  # nothing to carry: the next solve starts cold either way
        self._sense = carried_senses(sense, old, new, self._me)
        return True

    def _update(self, problem: QPProblem) -> None:
        n, k, me = problem.n, problem.h.shape[0], problem.b.shape[0]
        if me == 0:
            self._rows = problem.G  # C-contiguous float64 (QPProblem's convention)
        else:
            self._rows = np.ascontiguousarray(np.vstack([problem.G, problem.A]))
        total = n + k + me
        if self._upper.shape[0] != total:
            self._upper, self._lower = np.empty(total), np.empty(total)
        daqp_bounds(problem.lb, problem.ub, problem.h, problem.b, self._upper, self._lower)
        self._me = me

    def _solve(self) -> RawSolution:
        p = self._problem
        assert p is not None
        n, k, me = p.n, p.h.shape[0], self._me
        total = n + k + me
        sense = self._sense
        if sense is None or sense.shape[0] != total:
            sense = np.zeros(total, dtype=np.int32)
        else:
            sense = sense.copy()
        if me:
            sense[n + k :] = ACTIVE | IMMUTABLE
        x, _, flag, info = self._daqp.solve(
            p.H, p.f, self._rows, self._upper, self._lower, sense,
            primal_tol=TOLERANCES.solver, iter_limit=int(self.limits.max_iter),
            time_limit=float(self.limits.time_budget),
        )
        status = QPStatus.SOLVED if flag > 0 else _STATUS.get(int(flag), QPStatus.FAILED)
        lam = np.asarray(info.get("lam", np.zeros(total)), dtype=float)
        if status is QPStatus.SOLVED:
            self._sense = warm_senses(lam)
        return (np.asarray(x, dtype=float), status, int(info.get("iterations", -1)),
                np.maximum(lam[n : n + k], 0.0), lam[n + k :], lam[:n])


@njit
def daqp_bounds(
    lb: np.ndarray,
    ub: np.ndarray,
    h: np.ndarray,
    b: np.ndarray,
    upper: np.ndarray,
    lower: np.ndarray,
) -> None:
    """DAQP's ``bupper``, ``blower`` ``(n + k + me,)`` from a problem's bounds and rows.

    The simple bounds first, then the rows ``G x <= h`` (no lower side), then the equalities
    ``A x = b``; infinities as DAQP's.
    """
    n, k = lb.shape[0], h.shape[0]
    for i in range(n):
        upper[i] = min(ub[i], DAQP_INF)
        lower[i] = max(lb[i], -DAQP_INF)
    for r in range(k):
        upper[n + r] = min(h[r], DAQP_INF)
        lower[n + r] = -DAQP_INF
    for r in range(b.shape[0]):
        upper[n + k + r] = b[r]
        lower[n + k + r] = b[r]


@njit
def warm_senses(lam: np.ndarray) -> np.ndarray:
    """DAQP's ``sense`` for a warm start from the multipliers ``lam`` of a solution.

    Every constraint with a multiplier is active (``ACTIVE``), at its lower side when the
    multiplier is negative (``ACTIVE | LOWER``).
    """
    sense = np.zeros(lam.shape[0], dtype=np.int32)
    for i in range(lam.shape[0]):
        if lam[i] > 0.0:
            sense[i] = ACTIVE
        elif lam[i] < 0.0:
            sense[i] = ACTIVE | LOWER
    return sense


@njit
def carried_senses(sense: np.ndarray, old: np.ndarray, new: np.ndarray, me: int) -> np.ndarray:
    """The warm start ``sense`` moved from rows keyed ``old`` to rows keyed ``new``.

    Both key vectors are increasing. The bounds keep their senses, a row kept keeps its own,
    a new row starts inactive, and the ``me`` equalities follow (zero:
    :meth:`DaqpWorkspace._solve` marks them).
    """
    k, m = old.shape[0], new.shape[0]
    n = sense.shape[0] - k - me
    out = np.zeros(n + m + me, dtype=np.int32)
    out[:n] = sense[:n]
    i = 0
    for j in range(m):
        while i < k and old[i] < new[j]:
            i += 1
        if i < k and old[i] == new[j]:
            out[n + j] = sense[n + i]
    return out
