"""Limits on the arm's motion, each turning itself into QP rows ``G qdot <= h``.

One module per limit: :mod:`.joint_position` (any position box), :mod:`.joint_velocity`,
:mod:`.cylinder_stroke`, :mod:`.valve_flow`, :mod:`.pump_flow`, :mod:`.joint_damper`; their
compiled formulas are dispatched by :mod:`.compiled`. :func:`default_limits` assembles the
standard set for an arm and its cylinders. A new limit is a new :class:`Limit` subclass (see
:mod:`.base`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .base import (
    POSITION,
    VELOCITY,
    BoxLimit,
    Configuration,
    Constraint,
    Limit,
    as_configuration,
)
from .cylinder_stroke import CylinderStrokeLimit
from .joint_damper import JointDamperLimit
from .joint_position import JointPositionLimit, PositionLimit
from .joint_velocity import JointVelocityLimit
from .pump_flow import PumpFlowLimit
from .valve_flow import ValveFlowLimit

if TYPE_CHECKING:
    from ..actuators import CylinderSet
    from ..arm import PlanarArm

__all__ = [
    "POSITION",
    "RECOVERY_FRACTION",
    "VELOCITY",
    "BoxLimit",
    "Configuration",
    "Constraint",
    "CylinderStrokeLimit",
    "JointDamperLimit",
    "JointPositionLimit",
    "JointVelocityLimit",
    "Limit",
    "PositionLimit",
    "PumpFlowLimit",
    "ValveFlowLimit",
    "as_configuration",
    "default_limits",
]

RECOVERY_FRACTION = 0.1
"""Recovery speed from outside a position box, as a fraction of each joint's speed limit.

At a tenth of the thesis arm's speed limits the three joints together need under 3 L/min of
pump flow and stay below each valve's limit, so recovery never contradicts the flow limits.
"""


def default_limits(
    arm: PlanarArm, cylinders: CylinderSet | None = None, damper: bool = False
) -> list[Limit]:
    """The standard limits of an arm and its cylinders.

    Joint position and joint velocity; with cylinders also stroke, valve and pump flow;
    optionally the joint damper.

    Args:
        arm: A :class:`redundancy.arm.PlanarArm`.
        cylinders: A :class:`redundancy.actuators.CylinderSet` for the same joints, or ``None``.
        damper: Also add a :class:`JointDamperLimit` on the joint limits.
    """
    recovery = RECOVERY_FRACTION * arm.velocity_limit
    limits: list[Limit] = [
        JointPositionLimit(arm.lower, arm.upper, recovery=recovery),
        JointVelocityLimit(arm.velocity_limit),
    ]
    if cylinders is not None:
        limits += [
            CylinderStrokeLimit(cylinders, recovery=recovery),
            ValveFlowLimit(cylinders),
            PumpFlowLimit(cylinders),
        ]
    if damper:
        limits.append(
            JointDamperLimit(arm.lower, arm.upper, gain=arm.velocity_limit, recovery=recovery)
        )
    return limits
