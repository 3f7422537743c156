"""Joint position limits through one control period, with a gain and safe recovery."""

from __future__ import annotations

import numpy as np

from .._validation import check_bounds
from .base import (
    BoxLimit,
    as_tuple,
    attribute_arrays,
    check_gain,
    position_bounds,
    position_bounds_batch,
    recovery_tuple,
)

__all__ = ["JointPositionLimit"]


class JointPositionLimit(BoxLimit):
    r"""Keep ``q + qdot dt`` inside ``[lower, upper]`` (pink's ``ConfigurationLimit`` shape).

    .. math::

        g (q_{lo} - q) / \Delta t \le \dot q \le g (q_{hi} - q) / \Delta t

    Args:
        lower: ``(n,)`` lower joint limits [rad or m].
        upper: ``(n,)`` upper joint limits [rad or m].
        gain: Fraction ``(0, 1]`` of the remaining distance allowed in one step.
        recovery: Largest speed [rad/s or m/s] asked for to return from outside the box,
            scalar or ``(n,)``; ``None`` leaves it uncapped (may then contradict a velocity
            limit). :func:`redundancy.limits.default_limits` sets a tenth of the speed limit.
        name: Label in the resolvers' active-limit report.
    """

    def __init__(
        self,
        lower: object,
        upper: object,
        gain: float = 1.0,
        recovery: object = None,
        name: str = "joint_position",
    ) -> None:
        lo = np.asarray(lower, dtype=float)
        self.n = int(lo.size)
        self.lower = as_tuple("lower", lo, self.n)
        self.upper = as_tuple("upper", upper, self.n)
        check_bounds("lower", np.array(self.lower), np.array(self.upper))
        self.gain = check_gain(gain)
        self.recovery = recovery_tuple(recovery, self.n)
        self.name = name

    def _bounds(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        return position_bounds(q, dt, self.lower, self.upper, self.gain, self.recovery)

    def _bounds_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lower, upper, recovery = attribute_arrays(self, ("lower", "upper", "recovery"))
        return position_bounds_batch(Q, dt, lower, upper, self.gain, recovery)
