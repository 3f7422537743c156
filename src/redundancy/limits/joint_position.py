r"""Position boxes through one control period, with a gain and safe recovery.

.. math::

    \max\!\Big(\frac{g (q_{lo} - q)}{\Delta t},\, -r\Big)\ \text{capped at } r
    \;\le\; \dot q \;\le\;
    \frac{g (q_{hi} - q)}{\Delta t}\ \text{raised to at least } -r

keeps ``q + qdot dt`` inside ``[q_lo, q_hi]`` (pink's ``ConfigurationLimit`` shape) with a gain
``0 < g <= 1``; from outside the box the bound that asks for motion back is capped at the
recovery speed ``r``.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from .._validation import as_scalar
from .base import POSITION, CompiledBoxLimit, frozen_box, recovery_speeds

__all__ = ["JointPositionLimit", "PositionLimit", "position_box"]

KIND = 0


@njit
def position_box(p: np.ndarray, q: np.ndarray, dt: float, lo: np.ndarray, hi: np.ndarray) -> None:
    """The module's bounds at ``q`` for a step ``dt``; ``p = [lower, upper, gain, recovery]``."""
    n = q.shape[0]
    scale = p[2 * n] / dt
    for i in range(n):
        r = p[2 * n + 1 + i]
        up = (p[n + i] - q[i]) * scale
        down = (p[i] - q[i]) * scale
        hi[i] = up if up > -r else -r
        lo[i] = down if down < r else r


class PositionLimit(CompiledBoxLimit):
    """Keep ``q + qdot dt`` inside ``[lower, upper]`` (module docstring).

    Args:
        lower: ``(n,)`` lower limits [rad or m].
        upper: ``(n,)`` upper limits [rad or m].
        gain: Fraction ``(0, 1]`` of the remaining distance allowed in one step.
        recovery: Largest speed [rad/s or m/s] asked for to return from outside the box,
            scalar or ``(n,)``; ``None`` leaves it uncapped (it may then contradict a velocity
            limit). :func:`redundancy.limits.default_limits` sets a tenth of the speed limit.
        name: Label in the resolvers' active-limit report.
    """

    level = POSITION
    kind = KIND

    def __init__(
        self,
        lower: object,
        upper: object,
        gain: float = 1.0,
        recovery: object = None,
        name: str = "position",
    ) -> None:
        self.lower, self.upper = frozen_box(lower, upper)
        self.n = n = self.lower.shape[0]
        self.gain = as_scalar("gain", gain, positive=True, high=1.0)
        self.recovery = recovery_speeds(recovery, n)
        self.name = name
        self._parameters = np.concatenate([self.lower, self.upper, [self.gain], self.recovery])

    def parameters(self) -> np.ndarray:  # noqa: D102
        return self._parameters


class JointPositionLimit(PositionLimit):
    """The joint limits of an arm as a :class:`PositionLimit` named ``"joint_position"``."""

    def __init__(
        self,
        lower: object,
        upper: object,
        gain: float = 1.0,
        recovery: object = None,
        name: str = "joint_position",
    ) -> None:
        super().__init__(lower, upper, gain=gain, recovery=recovery, name=name)
