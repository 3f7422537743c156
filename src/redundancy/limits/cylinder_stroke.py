"""Cylinder stroke limits, mapped into joint space through the actuator geometry."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .joint_position import PositionLimit

if TYPE_CHECKING:
    from ..actuators import CylinderSet

__all__ = ["CylinderStrokeLimit"]


class CylinderStrokeLimit(PositionLimit):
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
        cylinders: CylinderSet,
        gain: float = 1.0,
        recovery: object = None,
        name: str = "cylinder_stroke",
    ) -> None:
        super().__init__(
            cylinders.joint_lower, cylinders.joint_upper, gain=gain, recovery=recovery, name=name
        )
        self.cylinders = cylinders
