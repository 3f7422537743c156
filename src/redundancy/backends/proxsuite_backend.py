"""ProxQP (proxsuite) called directly with a persistent, warm-started dense workspace."""

from __future__ import annotations

import numpy as np

from .base import Backend, QPResult, failed

__all__ = ["ProxsuiteBackend"]


class ProxsuiteBackend(Backend):
    """proxsuite's dense ProxQP; the workspace is built once per problem size and updated.

    Later solves start from the previous primal and dual solution
    (``WARM_START_WITH_PREVIOUS_RESULT``).

    Args:
        eps_abs: Absolute accuracy of the solution.
    """

    name = "proxsuite"

    def __init__(self, eps_abs: float = 1e-9) -> None:
        import proxsuite

        self._proxsuite = proxsuite
        self._qp = None
        self._shape: tuple[int, int, int] | None = None
        self.eps_abs = eps_abs

    def reset(self) -> None:  # noqa: D102
        self._qp = None
        self._shape = None

    def solve(self, H, f, G, h, lb, ub, A=None, b=None) -> QPResult:  # noqa: D102
        warm = self._qp is not None
        result = self._solve(H, f, G, h, lb, ub, A, b)
        if not result.found and warm:  # a warm start can stall: retry once from cold
            self.reset()
            result = self._solve(H, f, G, h, lb, ub, A, b)
        return result

    def _solve(self, H, f, G, h, lb, ub, A=None, b=None) -> QPResult:
        n, m = f.shape[0], h.shape[0]
        dense = self._proxsuite.proxqp.dense
        lower = np.full(m, -1e20)
        l_box = np.where(np.isfinite(lb), lb, -1e20)
        u_box = np.where(np.isfinite(ub), ub, 1e20)
        if A is None or A.shape[0] == 0:
            no_eq, no_b = np.zeros((0, n)), np.zeros(0)
        else:
            no_eq, no_b = np.ascontiguousarray(A, dtype=float), np.asarray(b, dtype=float)
        k = no_eq.shape[0]
        try:
            if self._qp is None or self._shape != (n, k, m):
                qp = dense.QP(n, k, m, True)
                qp.settings.eps_abs = self.eps_abs
                qp.settings.eps_rel = 0.0
                qp.settings.verbose = False
                qp.settings.max_iter = 10000
                qp.init(H, f, no_eq, no_b, G, lower, h, l_box, u_box)
                qp.solve()
                # Warm start only once a previous result exists (proxsuite 0.8 crashes otherwise).
                qp.settings.initial_guess = (
                    self._proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
                )
                self._qp, self._shape = qp, (n, k, m)
            else:
                qp = self._qp
                qp.update(H, f, no_eq, no_b, G, lower, h, l_box, u_box)
                qp.solve()
        except Exception:  # the extension raises plain exceptions on bad data
            self.reset()
            return failed(n)
        x = np.array(qp.results.x)
        solved = qp.results.info.status == self._proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
        if not solved or not np.all(np.isfinite(x)):
            self.reset()
            return failed(n)
        return QPResult(x, True, int(qp.results.info.iter))
