"""DAQP called directly, warm-started from the previous step's active set."""

from __future__ import annotations

import numpy as np

from .base import Backend, QPResult, failed

__all__ = ["DaqpBackend"]


class DaqpBackend(Backend):
    """DAQP (a dual active-set solver) with simple bounds passed natively.

    The previous solution's active set is passed as ``sense`` (value 1: active inequality), the
    warm start DAQP documents; problems whose size changed start cold.
    """

    name = "daqp"

    def __init__(self) -> None:
        import daqp  # noqa: F401  (fails early when missing)

        self._daqp = daqp
        self._sense: np.ndarray | None = None

    def reset(self) -> None:  # noqa: D102
        self._sense = None

    def solve(self, H, f, G, h, lb, ub, A=None, b=None) -> QPResult:  # noqa: D102
        n = f.shape[0]
        bupper = np.concatenate([np.where(np.isfinite(ub), ub, 1e30), h])
        blower = np.concatenate([np.where(np.isfinite(lb), lb, -1e30), np.full(h.shape[0], -1e30)])
        rows = G
        k = 0
        if A is not None and A.shape[0]:  # equality rows: sense 5 (active, immutable)
            k = A.shape[0]
            rows = np.vstack([G, A]) if G.shape[0] else np.asarray(A, dtype=float)
            bupper = np.concatenate([bupper, b])
            blower = np.concatenate([blower, b])
        sense = self._sense
        if sense is None or sense.shape[0] != bupper.shape[0]:
            sense = np.zeros(bupper.shape[0], dtype=np.int32)
        if k:
            sense = sense.copy()
            sense[-k:] = 5
        try:
            x, _, flag, info = self._daqp.solve(
                np.ascontiguousarray(H),
                f,
                np.ascontiguousarray(rows),
                bupper,
                blower,
                sense,
                primal_tol=1e-10,
            )
        except Exception:  # the extension raises plain exceptions on bad data
            self._sense = None
            return failed(n)
        if flag < 1 or not np.all(np.isfinite(x)):
            self._sense = None
            return failed(n)
        lam = np.asarray(info.get("lam", np.zeros(bupper.shape[0])))
        self._sense = (np.abs(lam) > 0).astype(np.int32)
        return QPResult(np.asarray(x, dtype=float), True, int(info.get("iterations", -1)))
