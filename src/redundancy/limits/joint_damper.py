r"""Two-sided velocity damper: slow down the approach to each joint limit.

The damper of Faverjon and Tournassoud, on both sides of each joint range: with ``d`` the
distance to a limit, ``d_i`` the influence and ``d_s`` the safety distance, the speed toward that
limit is bounded once ``d < d_i``:

.. math::

    \dot q_{\text{toward}} \le \xi \frac{d - d_s}{d_i - d_s} .

Both the lower and the upper side are kept (robotics-toolbox's NEO keeps one). Inside the
safety distance the bound asks for motion away, capped at ``recovery``.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..errors import InvalidInputError
from .base import CompiledBoxLimit, frozen, frozen_box, recovery_speeds

__all__ = ["JointDamperLimit", "damper_box"]

KIND = 4


@njit
def damper_box(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
    """The damper's bounds; ``p = [lower, upper, influence, safety, gain, recovery]``."""
    n = q.shape[0]
    for i in range(n):
        lower, upper = p[i], p[n + i]
        di, ds = p[2 * n + i], p[3 * n + i]
        xi, r = p[4 * n + i], p[5 * n + i]
        up = upper - q[i]
        down = q[i] - lower
        hi[i] = max(xi * (up - ds) / (di - ds), -r) if up < di else math.inf
        lo[i] = -max(xi * (down - ds) / (di - ds), -r) if down < di else -math.inf


class JointDamperLimit(CompiledBoxLimit):
    """The velocity damper of the module docstring.

    Args:
        lower: ``(n,)`` lower joint limits [rad or m].
        upper: ``(n,)`` upper joint limits.
        gain: ``xi``, the approach speed at the edge of the influence zone, scalar or ``(n,)``
            [rad/s or m/s].
        influence: Influence distance, scalar or ``(n,)``; default 10 % of each range.
        safety: Safety distance (< influence); default 1 % of each range.
        recovery: Largest speed asked for away from a limit, scalar or ``(n,)``.
        name: Label in the resolvers' active-limit report.
    """

    kind = KIND

    def __init__(
        self,
        lower: object,
        upper: object,
        gain: object,
        influence: object = None,
        safety: object = None,
        recovery: object = None,
        name: str = "joint_damper",
    ) -> None:
        self.lower, self.upper = frozen_box(lower, upper)
        self.n = n = self.lower.shape[0]
        span = self.upper - self.lower
        self.influence = frozen(0.1 * span if influence is None else influence, "influence", n)
        self.safety = frozen(0.01 * span if safety is None else safety, "safety", n)
        if np.any(self.safety < 0) or np.any(self.safety >= self.influence):
            raise InvalidInputError("safety", "need 0 <= safety < influence for every joint")
        self.gain = frozen(gain, "gain", n)
        if np.any(self.gain <= 0):
            raise InvalidInputError("gain", f"approach speeds must be > 0, got {self.gain}")
        self.recovery = recovery_speeds(recovery, n)
        self.name = name
        self._parameters = np.concatenate(
            [self.lower, self.upper, self.influence, self.safety, self.gain, self.recovery]
        )

    def parameters(self) -> np.ndarray:  # noqa: D102
        return self._parameters
