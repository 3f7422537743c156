"""Cylinder stroke limits, mapped into joint space through the actuator geometry."""

from __future__ import annotations

import numpy as np

from .base import (
    BoxLimit,
    attribute_arrays,
    check_gain,
    position_bounds,
    position_bounds_batch,
    recovery_tuple,
)

__all__ = ["CylinderStrokeLimit"]


class CylinderStrokeLimit(BoxLimit):
    """Keep each cylinder extension inside ``[0, stroke]`` at ``q + qdot dt``.

    Each cylinder length ``c(q_i)`` is monotone over the joint range (eq. 3.3), so the stroke
    box ``c_ret <= c(q_i) <= c_ret + stroke`` is exactly the joint box
    ``[CylinderSet.joint_lower, CylinderSet.joint_upper]``; the rows are those of a position
    limit on that box (no linearisation error). Where the stroke is tighter than the joint
    range (``delta``: 0.20 m of stroke, 0.30 m of joint range) it governs.

    Args:
        cylinders: A :class:`redundancy.actuators.CylinderSet`.
        gain: Fraction ``(0, 1]`` of the remaining stroke allowed in one step.
        recovery: Largest joint speed asked for to come back inside, scalar or ``(n,)``.
        name: Label in the resolvers' active-limit report.
    """

    def __init__(
        self,
        cylinders: object,
        gain: float = 1.0,
        recovery: object = None,
        name: str = "cylinder_stroke",
    ) -> None:
        self.cylinders = cylinders
        self.n = int(cylinders.n)  # type: ignore[attr-defined]
        self.lower = tuple(float(v) for v in cylinders.joint_lower)  # type: ignore[attr-defined]
        self.upper = tuple(float(v) for v in cylinders.joint_upper)  # type: ignore[attr-defined]
        self.gain = check_gain(gain)
        self.recovery = recovery_tuple(recovery, self.n)
        self.name = name

    def _bounds(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        return position_bounds(q, dt, self.lower, self.upper, self.gain, self.recovery)

    def _bounds_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lower, upper, recovery = attribute_arrays(self, ("lower", "upper", "recovery"))
        return position_bounds_batch(Q, dt, lower, upper, self.gain, recovery)
