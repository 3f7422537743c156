"""CasADi's conic (QP) interface, with whichever QP plugin this CasADi ships.

The conic solver is built once per problem size (dense sparsity) and called each solve.
qpOASES writes banners and warnings ("Premature homotopy termination") from native code even
with ``printLevel = none``; the layer silences the process's output around the call
(:func:`~redundancy.backends.workspace.quiet_output`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .problem import TOLERANCES, QPProblem, QPStatus
from .workspace import RawSolution, Workspace

__all__ = ["CasadiWorkspace", "casadi_plugin"]

PLUGINS = ("qpoases", "osqp", "qrqp")
"""Plugins tried in order of preference."""


def casadi_plugin() -> str | None:
    """The first conic plugin in :data:`PLUGINS` that this CasADi can load, or ``None``."""
    try:
        import casadi
    except ImportError:
        return None
    for plugin in PLUGINS:
        if casadi.has_conic(plugin):
            return plugin
    return None


class CasadiWorkspace(Workspace):
    """``casadi.conic`` (module docstring).

    Args:
        limits: Iteration cap (qpOASES working-set recalculations, ``nWSR``) and time budget.
        plugin: Conic plugin; default the first available of :data:`PLUGINS`.
    """

    name = "casadi"
    warm_starts = False
    prints = True

    def __init__(self, limits=None, plugin: str | None = None) -> None:  # noqa: ANN001
        super().__init__(limits)
        import casadi

        self._casadi = casadi
        self.plugin = plugin or casadi_plugin()
        if self.plugin is None:
            raise ImportError("no CasADi conic plugin available")
        self._solver: Any = None

    def _setup(self, problem: QPProblem) -> None:
        ca = self._casadi
        n, m = problem.n, problem.h.shape[0] + problem.b.shape[0]
        options: dict = {"error_on_fail": False}
        if self.plugin == "qpoases":
            options.update(printLevel="none", sparse=False, nWSR=int(self.limits.max_iter))
        elif self.plugin == "osqp":
            options.update(osqp={"verbose": False, "eps_abs": TOLERANCES.admm,
                                 "eps_rel": TOLERANCES.admm, "polishing": True,
                                 "max_iter": int(self.limits.max_iter)})
        elif self.plugin == "qrqp":
            options.update(print_iter=False, print_header=False,
                           max_iter=int(self.limits.max_iter))
        spec = {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity.dense(m, n)}
        self._solver = ca.conic("redundancy_qp", self.plugin, spec, options)
        # The plugin initialises on its first call (loading, banners): do it here, in the
        # set-up, so that no solve's time budget counts it.
        self._solver(h=np.eye(n), g=np.zeros(n), a=np.zeros((m, n)), lba=-np.ones(m),
                     uba=np.ones(m), lbx=-np.ones(n), ubx=np.ones(n))

    def _update(self, problem: QPProblem) -> None:
        pass

    def _solve(self) -> RawSolution:
        p = self._problem
        assert p is not None and self._solver is not None
        n, k = p.n, p.h.shape[0]
        rows = np.vstack([p.G, p.A])
        lower = np.concatenate([np.full(k, -np.inf), p.b])
        upper = np.concatenate([p.h, p.b])
        out = self._solver(h=p.H, g=p.f, a=rows, lba=lower, uba=upper, lbx=p.lb, ubx=p.ub)
        ok = bool(self._solver.stats()["success"])
        x = np.asarray(out["x"], dtype=float).ravel()
        lam_a = np.asarray(out["lam_a"], dtype=float).ravel()
        lam_x = np.asarray(out["lam_x"], dtype=float).ravel()
        status = QPStatus.SOLVED if ok else QPStatus.FAILED
        return x, status, -1, np.maximum(lam_a[:k], 0.0), lam_a[k:], lam_x[:n]
