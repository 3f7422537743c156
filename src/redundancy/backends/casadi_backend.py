"""CasADi's conic (QP) interface, with whichever QP plugin this CasADi ships."""

from __future__ import annotations

import numpy as np

from .base import Backend, QPResult, failed

__all__ = ["CasadiBackend", "casadi_plugin"]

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


class CasadiBackend(Backend):
    """``casadi.conic`` built once per problem size (dense sparsity) and called each step.

    Args:
        plugin: Conic plugin; default the first available of :data:`PLUGINS`.
    """

    name = "casadi"

    def __init__(self, plugin: str | None = None) -> None:
        import casadi

        self._casadi = casadi
        self.plugin = plugin or casadi_plugin()
        if self.plugin is None:
            raise ImportError("no CasADi conic plugin available")
        self._solver = None
        self._shape: tuple[int, int] | None = None

    def reset(self) -> None:  # noqa: D102
        self._solver = None
        self._shape = None

    def _build(self, n: int, m: int):
        ca = self._casadi
        options: dict = {"error_on_fail": False}
        if self.plugin == "qpoases":
            options.update(printLevel="none", sparse=False)
        elif self.plugin == "osqp":
            options.update(
                osqp={"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "polish": True}
            )
        elif self.plugin == "qrqp":
            options.update(print_iter=False, print_header=False)
        spec = {"h": ca.Sparsity.dense(n, n), "a": ca.Sparsity.dense(m, n)}
        return ca.conic("redundancy_qp", self.plugin, spec, options)

    def solve(self, H, f, G, h, lb, ub, A=None, b=None) -> QPResult:  # noqa: D102
        n = f.shape[0]
        rows = G if h.shape[0] else np.zeros((0, n))
        lower = np.full(h.shape[0], -np.inf)
        upper = h
        if A is not None and A.shape[0]:  # equality rows: lba = uba
            rows = np.vstack([rows, A])
            lower = np.concatenate([lower, b])
            upper = np.concatenate([upper, b])
        m = rows.shape[0]
        try:
            if self._solver is None or self._shape != (n, m):
                self._solver, self._shape = self._build(n, m), (n, m)
            out = self._solver(h=H, g=f, a=rows, lba=lower, uba=upper, lbx=lb, ubx=ub)
            x = np.asarray(out["x"], dtype=float).ravel()
            ok = bool(self._solver.stats()["success"])
        except Exception:  # CasADi raises RuntimeError subclasses on solver errors
            self.reset()
            return failed(n)
        if not ok or not np.all(np.isfinite(x)):
            return failed(n)
        return QPResult(x, True, -1)
