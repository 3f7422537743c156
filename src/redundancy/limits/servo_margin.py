r"""Servo margin: keep the position references a servo's overshoot away from each bound.

A joint servo does not stop where its reference stops: it overshoots by a fraction ``OS`` of
the last reference step, its measured position is off by up to the sensor resolution, and
gravity leaves a steady error ``e_ss``. The references are therefore kept inside the box shrunk
on both sides by

.. math::

    m = OS\,v_{max}\,\Delta t + |e_{ss}| + \varepsilon_{sensor},

the margin :func:`redundancy.plant.identify_servo` measures (:attr:`ServoModel.margin`), with
the rows of a :class:`~.joint_position.PositionLimit` on that box.
"""

from __future__ import annotations

from .base import frozen_box, frozen_margin
from .joint_position import PositionLimit

__all__ = ["ServoMarginLimit"]


class ServoMarginLimit(PositionLimit):
    """``lower + m <= q + qdot dt <= upper - m`` (module docstring).

    Args:
        lower: ``(n,)`` lower bounds [rad or m] (the tighter of the joint and stroke limits).
        upper: ``(n,)`` upper bounds.
        margin: ``m`` per joint, scalar or ``(n,)`` [rad or m].
        gain: Fraction ``(0, 1]`` of the remaining distance allowed in one step.
        recovery: Largest speed asked for to come back inside the shrunk box, scalar or
            ``(n,)`` [rad/s or m/s].
        name: Label in the resolvers' active-limit report.

    Raises:
        InvalidInputError: A negative margin, or margins that leave no room between the bounds.
    """

    def __init__(
        self,
        lower: object,
        upper: object,
        margin: object,
        gain: float = 1.0,
        recovery: object = None,
        name: str = "servo_margin",
    ) -> None:
        lo, hi = frozen_box(lower, upper)
        self.margin = m = frozen_margin(margin, lo, hi)
        super().__init__(lo + m, hi - m, gain=gain, recovery=recovery, name=name)
