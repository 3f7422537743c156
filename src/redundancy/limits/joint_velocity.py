"""Symmetric joint speed limits: ``|qdot_i| <= v_i``."""

from __future__ import annotations

import numpy as np

from .._jit import njit
from ..errors import InvalidInputError
from .base import CompiledBoxLimit, frozen

__all__ = ["JointVelocityLimit", "speed_box"]

KIND = 1


@njit
def speed_box(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
    """``-v <= qdot <= v`` with ``p = v`` [rad/s or m/s]."""
    for i in range(p.shape[0]):
        hi[i] = p[i]
        lo[i] = -p[i]


class JointVelocityLimit(CompiledBoxLimit):
    """``|qdot_i| <= v_i`` [rad/s or m/s].

    Args:
        limit: ``(n,)`` positive speed limits.
        name: Label in the resolvers' active-limit report.
    """

    kind = KIND
    varies = False

    def __init__(self, limit: object, name: str = "joint_velocity") -> None:
        values = np.atleast_1d(np.asarray(limit, dtype=float))
        self.n = int(values.size)
        self.limit = frozen(values, "limit", self.n)
        if np.any(self.limit <= 0.0):
            raise InvalidInputError("limit", f"speed limits must be > 0, got {values}")
        self.name = name

    def parameters(self) -> np.ndarray:  # noqa: D102
        return self.limit
