"""Limits on the arm's motion, each turning itself into QP rows ``G qdot <= h``.

One module per limit: :mod:`.joint_position` (any position box), :mod:`.joint_velocity`,
:mod:`.cylinder_stroke`, :mod:`.valve_flow`, :mod:`.pump_flow`, :mod:`.joint_damper`, and the
limits that account for the hydraulic machine: :mod:`.braking_distance`, :mod:`.servo_margin`,
:mod:`.load_valve_flow`, :mod:`.servo_pump_flow`, :mod:`.command_accel`; the compiled formulas
are dispatched by :mod:`.compiled`. :func:`default_limits` assembles the standard set for an
arm and its cylinders, :func:`plant_limits` the set that holds on the hydraulic plant. A new
limit is a new :class:`Limit` subclass (see :mod:`.base`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._validation import as_scalar
from .base import (
    POSITION,
    VELOCITY,
    BoxLimit,
    Configuration,
    Constraint,
    Limit,
    PlantSignals,
    as_configuration,
)
from .braking_distance import BrakingDistanceLimit
from .command_accel import CommandAccelLimit
from .cylinder_stroke import CylinderStrokeLimit
from .joint_damper import JointDamperLimit
from .joint_position import JointPositionLimit, PositionLimit
from .joint_velocity import JointVelocityLimit
from .load_valve_flow import LoadValveFlowLimit
from .pump_flow import PumpFlowLimit
from .servo_margin import ServoMarginLimit
from .servo_pump_flow import ServoPumpFlowLimit
from .valve_flow import ValveFlowLimit

if TYPE_CHECKING:
    from ..actuators import CylinderSet
    from ..arm import PlanarArm
    from ..plant import ServoModel

__all__ = [
    "POSITION",
    "RECOVERY_FRACTION",
    "VELOCITY",
    "BoxLimit",
    "BrakingDistanceLimit",
    "CommandAccelLimit",
    "Configuration",
    "Constraint",
    "CylinderStrokeLimit",
    "JointDamperLimit",
    "JointPositionLimit",
    "JointVelocityLimit",
    "Limit",
    "LoadValveFlowLimit",
    "PlantSignals",
    "PositionLimit",
    "PumpFlowLimit",
    "ServoMarginLimit",
    "ServoPumpFlowLimit",
    "ValveFlowLimit",
    "as_configuration",
    "default_limits",
    "plant_limits",
    "working_box",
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


def working_box(arm: PlanarArm, cylinders: CylinderSet) -> tuple[np.ndarray, np.ndarray]:
    """The joint box ``(lower, upper)`` inside both the joint limits and the cylinder strokes."""
    lower = np.maximum(np.asarray(arm.lower, dtype=float), cylinders.joint_lower)
    upper = np.minimum(np.asarray(arm.upper, dtype=float), cylinders.joint_upper)
    return lower, upper


def plant_limits(
    arm: PlanarArm,
    cylinders: CylinderSet,
    servo: ServoModel,
    dt: float,
    *,
    braking_fraction: float = 0.5,
    margin_scale: float = 1.0,
    valve_headroom: float = 0.8,
    pump_headroom: float = 0.85,
    accel: bool = True,
    position_margin: object = 0.0,
    transient_factor: float = 1.0,
    limit_stops: bool = True,
) -> list[Limit]:
    """The limits that hold on the hydraulic machine, from its identified servo model.

    :func:`default_limits` (joint position, joint speed, stroke, nominal valve and pump
    flow), plus: a :class:`ServoMarginLimit` on the working box (:func:`working_box`) with
    the servo's margin at the joint speed limits, a :class:`BrakingDistanceLimit` on the same
    box with ``braking_fraction`` of the identified deceleration and the servo's delay, the
    valve flow at the reported load pressure (:class:`LoadValveFlowLimit`), the pump
    budget with the servos' correction flow (:class:`ServoPumpFlowLimit`) and, with
    ``accel``, the command acceleration window (:class:`CommandAccelLimit`) at the braking
    deceleration, with ``limit_stops`` its stops at the servo's identified acceleration
    limit.

    Args:
        arm: The arm.
        cylinders: Its cylinders.
        servo: The servo model of :func:`redundancy.plant.identify_servo`.
        dt: Control period [s].
        braking_fraction: Fraction ``(0, 1]`` of the identified deceleration to brake with.
        margin_scale: Factor ``>= 1`` on the identified margins.
        valve_headroom: Fraction of each valve's opening left to the feed-forward.
        pump_headroom: Fraction of the pump capacity the feed-forward and the servo reserve
            may use.
        accel: Also limit the change of the velocity command (:class:`CommandAccelLimit`).
        position_margin: Added to the servo margin of the :class:`ServoMarginLimit` (not to
            the braking distance's), scalar or ``(n,)`` [rad or m]: a planner's own model
            error (the machine-aware MPC's :attr:`~redundancy.mpc.ServoDynamics.prediction_error`).
        transient_factor: Factor ``>= 1`` on the servo's identified overshoot in the pump
            rows' allowance for a change of command (:class:`ServoPumpFlowLimit`): the
            transients after a joint reverses overshoot by more than a step response.
        limit_stops: Slow the command toward rest at most at the servo's acceleration limit
            (:class:`CommandAccelLimit`'s ``stop_accel``), for a reactive controller: a stop
            within one period swings the coupled joints past their commands. A planner that
            predicts the servos passes ``False`` (the stop is then allowed at once).

    Raises:
        InvalidInputError: Out-of-range fractions, or a margin larger than a range allows.
    """
    dt = as_scalar("dt", dt, positive=True)
    scale = as_scalar("margin_scale", margin_scale, low=1.0)
    transient = as_scalar("transient_factor", transient_factor, low=1.0)
    lower, upper = working_box(arm, cylinders)
    recovery = RECOVERY_FRACTION * arm.velocity_limit
    margin = scale * servo.margin(arm.velocity_limit, dt)
    braking = servo.braking_accel(braking_fraction)
    stop = np.maximum(servo.accel_limit, braking) if limit_stops else None
    limits: list[Limit] = [
        *default_limits(arm, cylinders),
        ServoMarginLimit(
            lower, upper, margin + np.asarray(position_margin, dtype=float), recovery=recovery
        ),
        BrakingDistanceLimit(
            lower, upper, braking, margin=margin,
            delay=servo.delay, recovery=recovery,
        ),
        LoadValveFlowLimit(cylinders, headroom=valve_headroom),
        ServoPumpFlowLimit(
            cylinders, correction_gain=servo.bandwidth, overshoot=transient * servo.overshoot,
            headroom=pump_headroom,
        ),
    ]
    if accel:
        limits.append(CommandAccelLimit(braking, recovery=recovery, stop_accel=stop))
    return limits
