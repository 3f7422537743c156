"""Symmetric joint speed limits."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from .base import BoxLimit, as_tuple

__all__ = ["JointVelocityLimit"]


class JointVelocityLimit(BoxLimit):
    """``|qdot_i| <= v_i`` [rad/s or m/s].

    Args:
        limit: ``(n,)`` positive speed limits.
        name: Label in the resolvers' active-limit report.
    """

    def __init__(self, limit: object, name: str = "joint_velocity") -> None:
        values = np.atleast_1d(np.asarray(limit, dtype=float))
        self.n = int(values.size)
        self.limit = as_tuple("limit", values, self.n)
        if min(self.limit) <= 0.0:
            raise InvalidInputError("limit", f"speed limits must be > 0, got {values}")
        self._lo = [-v for v in self.limit]
        self._hi = list(self.limit)
        self.name = name

    def _bounds(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        return self._lo, self._hi

    def _bounds_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        hi = np.broadcast_to(np.asarray(self.limit), Q.shape).copy()
        return -hi, hi
