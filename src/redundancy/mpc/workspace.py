r"""Persistent, warm-started QP workspaces for the horizon QP, one per backend.

Every backend solves the same strictly convex dense QP in the scaled joint velocities ``z``:

.. math::

    \min_z \tfrac12 z^T H z + f^T z \quad\text{s.t.}\quad A z \le b,\;
    lb \le z \le ub .

Each workspace is set up once and then updated and re-solved every control tick, starting from
the previous solution:

* ``"daqp"``: :class:`daqp.Model` (dual active set); ``update`` keeps the previous active set,
  which is the warm start; when the number of rows changed (the presolve of
  :class:`~redundancy.mpc.formulation.HorizonQP` drops unreachable rows) the model is set up
  again from the shifted previous solution (``primal_start``), which warm-starts the active set.
* ``"proxsuite"``: ProxQP dense with box constraints; ``init`` once, then ``update`` and
  ``solve`` from the previous primal and dual iterates.
* ``"osqp"``: OSQP on the dense pattern; ``setup`` once, then ``update`` of the values and a
  warm-started ``solve``.

A failed solve is reported by :attr:`QPOutcome.found` being False; it never raises.
"""

from __future__ import annotations

import importlib.util
import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from .._validation import check_choice

__all__ = ["QPOutcome", "QPWorkspace", "available_mpc_backends", "make_workspace"]

INFINITY = 1e20
"""Stand-in for an absent bound (every backend treats it as unbounded)."""


class QPOutcome(NamedTuple):
    """Result of one horizon-QP solve.

    Attributes:
        x: Solution ``(n,)``; zeros when ``found`` is False.
        found: Whether an optimal solution was found.
        iterations: Solver iterations.
    """

    x: np.ndarray
    found: bool
    iterations: int


class QPWorkspace(ABC):
    """A QP solver that keeps its workspace (and warm start) between calls.

    Args:
        warm_start: Start each solve from the previous one; False rebuilds the workspace each
            call (a cold start, for comparison).
    """

    name = "workspace"
    presolve = False
    """Whether the workspace prefers rows that cannot be reached dropped (a changing row count);
    otherwise every row is kept so that the workspace's dimensions never change."""

    def __init__(self, warm_start: bool = True) -> None:
        self.warm_start = bool(warm_start)
        self._shape: tuple[int, int] | None = None

    def solve(
        self, H: np.ndarray, f: np.ndarray, A: np.ndarray, b: np.ndarray, lb: np.ndarray,
        ub: np.ndarray, guess: np.ndarray | None = None,
    ) -> QPOutcome:
        """Solve the QP of the module docstring; ``guess`` is an initial primal iterate."""
        shape = (int(A.shape[0]), int(H.shape[0]))
        try:
            if not self.warm_start:
                self._shape = shape
                outcome = self._setup_and_solve(H, f, A, b, lb, ub, None)
            elif self._shape != shape:
                self._shape = shape
                outcome = self._setup_and_solve(H, f, A, b, lb, ub, guess)
            else:
                outcome = self._update_and_solve(H, f, A, b, lb, ub, guess)
        except (ValueError, RuntimeError, ArithmeticError):
            self._shape = None
            return QPOutcome(np.zeros(shape[1]), False, -1)
        if outcome.found and not all(map(math.isfinite, outcome.x.tolist())):
            self._shape = None
            return QPOutcome(np.zeros(shape[1]), False, outcome.iterations)
        if not outcome.found:
            self._shape = None  # the next call starts from a fresh workspace
        return outcome

    def reset(self) -> None:
        """Forget the workspace and its warm start."""
        self._shape = None

    @abstractmethod
    def _setup_and_solve(self, H, f, A, b, lb, ub, guess) -> QPOutcome:  # noqa: ANN001
        """Build the workspace for these dimensions and solve."""

    @abstractmethod
    def _update_and_solve(self, H, f, A, b, lb, ub, guess) -> QPOutcome:  # noqa: ANN001
        """Update the data of the existing workspace and solve warm."""


class DaqpWorkspace(QPWorkspace):
    """DAQP through :class:`daqp.Model`: the active set of the last solve warm-starts the next."""

    name = "daqp"
    presolve = True

    def __init__(self, warm_start: bool = True) -> None:
        super().__init__(warm_start)
        import daqp

        self._daqp = daqp
        self._model = None

    def _bounds(self, b, lb, ub):  # noqa: ANN001, ANN202
        upper = np.concatenate([ub, b])
        lower = np.concatenate([lb, np.full(b.shape[0], -INFINITY)])
        return upper, lower

    def _setup_and_solve(self, H, f, A, b, lb, ub, guess) -> QPOutcome:  # noqa: ANN001
        self._model = self._daqp.Model()
        upper, lower = self._bounds(b, lb, ub)
        if guess is not None:
            flag, _ = self._model.setup(H, f, A, upper, lower, primal_start=guess)
        else:
            flag, _ = self._model.setup(H, f, A, upper, lower)
        if flag < 0:
            return QPOutcome(np.zeros(H.shape[0]), False, -1)
        return self._run()

    def _update_and_solve(self, H, f, A, b, lb, ub, guess) -> QPOutcome:  # noqa: ANN001
        upper, lower = self._bounds(b, lb, ub)
        flag = self._model.update(H=H, f=f, A=A, bupper=upper, blower=lower)
        if flag is not None and flag < 0:
            return self._setup_and_solve(H, f, A, b, lb, ub, guess)
        return self._run()

    def _run(self) -> QPOutcome:
        x, _, exitflag, info = self._model.solve()
        found = exitflag > 0
        x = np.asarray(x, dtype=float) if found else np.zeros(self._shape[1])
        return QPOutcome(x, found, int(info.get("iterations", -1)))


class ProxsuiteWorkspace(QPWorkspace):
    """ProxQP dense with box constraints, warm-started from the previous primal-dual iterate."""

    name = "proxsuite"

    def __init__(self, warm_start: bool = True, eps_abs: float = 1e-6) -> None:
        super().__init__(warm_start)
        import proxsuite

        self._proxqp = proxsuite.proxqp
        self._eps = eps_abs
        self._qp = None

    def _setup_and_solve(self, H, f, A, b, lb, ub, guess) -> QPOutcome:  # noqa: ANN001
        n, m = H.shape[0], A.shape[0]
        qp = self._proxqp.dense.QP(n, 0, m, True)
        qp.settings.eps_abs = self._eps
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = 5000
        qp.settings.initial_guess = self._proxqp.InitialGuess.NO_INITIAL_GUESS
        qp.init(H, f, None, None, A, np.full(m, -INFINITY), b, lb, ub)
        self._qp = qp
        qp.solve()
        return self._result()

    def _update_and_solve(self, H, f, A, b, lb, ub, guess) -> QPOutcome:  # noqa: ANN001
        qp = self._qp
        qp.update(H, f, None, None, A, None, b, lb, ub)
        qp.settings.initial_guess = self._proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.solve()
        return self._result()

    def _result(self) -> QPOutcome:
        res = self._qp.results
        found = res.info.status == self._proxqp.QPSolverOutput.PROXQP_SOLVED
        x = np.asarray(res.x, dtype=float).copy() if found else np.zeros(self._shape[1])
        return QPOutcome(x, found, int(res.info.iter))


class OsqpWorkspace(QPWorkspace):
    """OSQP on the dense sparsity pattern, values updated in place, warm-started."""

    name = "osqp"

    def __init__(self, warm_start: bool = True, eps: float = 1e-6) -> None:
        super().__init__(warm_start)
        import osqp
        from scipy import sparse

        self._osqp = osqp
        self._sparse = sparse
        self._eps = eps
        self._solver = None

    def _dense_csc(self, H: np.ndarray, full: np.ndarray):  # noqa: ANN202
        """CSC matrices of triu(H) and ``full`` that store every entry, zeros included.

        Later value updates then keep the same sparsity pattern.
        """
        sparse = self._sparse
        n = H.shape[0]
        m = full.shape[0]
        cols = np.concatenate([np.full(j + 1, j) for j in range(n)])
        rows = np.concatenate([np.arange(j + 1) for j in range(n)])
        self._p_index = (rows, cols)
        p_ptr = np.concatenate([[0], np.cumsum(np.arange(1, n + 1))])
        P = sparse.csc_matrix((H[self._p_index], rows, p_ptr), shape=(n, n))
        a_ptr = np.arange(n + 1) * m
        Amat = sparse.csc_matrix((full.T.ravel(), np.tile(np.arange(m), n), a_ptr), shape=(m, n))
        return P, Amat

    def _setup_and_solve(self, H, f, A, b, lb, ub, guess) -> QPOutcome:  # noqa: ANN001
        full = np.vstack([np.eye(H.shape[0]), A])
        P, Amat = self._dense_csc(H, full)
        lower = np.concatenate([lb, np.full(b.shape[0], -np.inf)])
        upper = np.concatenate([ub, b])
        solver = self._osqp.OSQP()
        solver.setup(P, f, Amat, lower, upper, eps_abs=self._eps, eps_rel=self._eps,
                     polishing=True, verbose=False, warm_starting=True, max_iter=20000)
        self._solver = solver
        return self._run()

    def _update_and_solve(self, H, f, A, b, lb, ub, guess) -> QPOutcome:  # noqa: ANN001
        full = np.vstack([np.eye(H.shape[0]), A])
        lower = np.concatenate([lb, np.full(b.shape[0], -np.inf)])
        upper = np.concatenate([ub, b])
        self._solver.update(Px=H[self._p_index], Ax=full.T.ravel(), q=f, l=lower, u=upper)
        if guess is not None:
            self._solver.warm_start(x=guess)
        return self._run()

    def _run(self) -> QPOutcome:
        res = self._solver.solve(raise_error=False)
        found = res.info.status_val in (1, 2)  # solved, solved inaccurate
        x = np.asarray(res.x, dtype=float) if found else np.zeros(self._shape[1])
        return QPOutcome(x, found, int(res.info.iter))


_BACKENDS: dict[str, tuple[str, type[QPWorkspace]]] = {
    "daqp": ("daqp", DaqpWorkspace),
    "osqp": ("osqp", OsqpWorkspace),
    "proxsuite": ("proxsuite", ProxsuiteWorkspace),
}


def available_mpc_backends() -> list[str]:
    """Names of the horizon-QP backends whose solver package is installed."""
    return sorted(name for name, (module, _) in _BACKENDS.items()
                  if importlib.util.find_spec(module) is not None)


def make_workspace(backend: str, warm_start: bool = True) -> QPWorkspace:
    """A fresh workspace of the named backend.

    Raises:
        UnknownChoiceError: Unknown or uninstalled backend (lists the installed ones).
    """
    check_choice(
        "MPC backend", backend, available_mpc_backends(),
        hint="install the solver package, e.g. `pip install daqp`",
    )
    return _BACKENDS[backend][1](warm_start=warm_start)
