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

    def solve(self, H, f, G, h, lb, ub) -> QPResult:  # noqa: D102
        n = f.shape[0]
        bupper = np.concatenate([np.where(np.isfinite(ub), ub, 1e30), h])
        blower = np.concatenate([np.where(np.isfinite(lb), lb, -1e30), np.full(h.shape[0], -1e30)])
        sense = self._sense
        if sense is None or sense.shape[0] != bupper.shape[0]:
            sense = np.zeros(bupper.shape[0], dtype=np.int32)
        try:
            x, _, flag, info = self._daqp.solve(
                np.ascontiguousarray(H), f, np.ascontiguousarray(G), bupper, blower, sense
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
