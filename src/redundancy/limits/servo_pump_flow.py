r"""Pump budget that leaves room for the flow the joint servos add to the feed-forward.

The pump rows of :mod:`.pump_flow` bound the flow of the commanded joint velocity. On the
machine each joint servo adds a correction on top: a position loop of bandwidth ``w_c``
[1/s] drives a joint with error ``e`` at about ``w_c e`` more than its feed-forward, which
draws up to

.. math::

    Q_{servo} = \sum_i \max(A_1 - A_2,\, A_2)\, \Big|\frac{dc_i}{dq_i}\Big|\, w_c\, |e_i|

from the pump (extending takes ``(A_1 - A_2) v``, retracting ``A_2 |v|``, sec. 3.3). And a
servo answers a change of its velocity command from ``\dot q^-`` (the last period's) to
``\dot q`` with an overshoot ``OS`` of the change, so the joints briefly move at
``\dot q + OS (\dot q - \dot q^-)``. With ``G`` the rows of :mod:`.pump_flow` (flow over
capacity per sign pattern), the feed-forward keeps ``headroom`` of the capacity less the
reserve at that peak:

.. math::

    (1 + OS)\, G \dot q \le
    \max\!\Big(\text{headroom} - \frac{Q_{servo}}{Q_{pump}} + OS\, G \dot q^-,\; 0\Big) .

The right-hand side is never negative, so standing still always satisfies the rows. The servo
errors and the last command come from the plant each period: :meth:`ServoPumpFlowLimit.observe`
writes them into the parameters the compiled formula (:func:`servo_pump_rows`) reads.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._jit import njit
from .._validation import as_scalar, as_vector
from ..errors import InvalidInputError
from .base import PlantSignals
from .pump_flow import PumpFlowLimit

if TYPE_CHECKING:
    from ..actuators import CylinderSet

__all__ = ["ServoPumpFlowLimit", "servo_pump_rows"]

KIND = 8


@njit
def servo_pump_rows(p: np.ndarray, lever: np.ndarray, G: np.ndarray, h: np.ndarray) -> None:
    """The module's rows at levers ``lever (n,)``.

    ``p = [k, G_0 (k n), max(A_1 - A_2, A_2) (n), w_c (n), |e| (n), last command (n),
    headroom, OS, Q_pump]``, ``G_0`` the pump rows per unit lever [s/m].
    """
    n = lever.shape[0]
    k = int(p[0])
    at = 1 + k * n
    reserve = 0.0
    for i in range(n):
        reserve += p[at + i] * abs(lever[i]) * p[at + n + i] * p[at + 2 * n + i]
    last = at + 3 * n
    headroom, overshoot, budget = p[last + n], p[last + n + 1], p[last + n + 2]
    base = headroom - reserve / budget
    for j in range(k):
        peak = 0.0
        for i in range(n):
            g = p[1 + j * n + i] * lever[i]
            peak += g * p[last + i]
            G[j, i] = (1.0 + overshoot) * g
        h[j] = max(base + overshoot * peak, 0.0)


class ServoPumpFlowLimit(PumpFlowLimit):
    """The pump rows with a reserve for the servos' corrections (module docstring).

    Args:
        cylinders: A :class:`redundancy.actuators.CylinderSet`.
        correction_gain: ``w_c``, the servos' position-loop bandwidth [1/s], scalar or ``(n,)``.
        overshoot: ``OS``, the servos' overshoot fraction [-], scalar or ``(n,)``.
        headroom: Fraction ``(0, 1]`` of the capacity the feed-forward and reserve may use.
        budget: Pump capacity [m^3/s]; defaults to the supply's pump flow.
        name: Label in the resolvers' active-limit report.

    Raises:
        InvalidInputError: Non-positive gain or budget, a headroom outside ``(0, 1]``.
    """

    kind = KIND
    observes = True

    def __init__(
        self,
        cylinders: CylinderSet,
        correction_gain: object = 15.0,
        overshoot: object = 0.0,
        headroom: float = 0.95,
        budget: float | None = None,
        name: str = "servo_pump_flow",
    ) -> None:
        super().__init__(cylinders, budget=budget, name=name)
        gain = np.broadcast_to(np.asarray(correction_gain, dtype=float), (self.n,)).copy()
        as_vector("correction_gain", gain, self.n)
        if np.any(gain <= 0.0):
            raise InvalidInputError("correction_gain", f"must be > 0, got {gain}")
        self.correction_gain = gain
        os_ = np.broadcast_to(np.asarray(overshoot, dtype=float), (self.n,)).copy()
        as_vector("overshoot", os_, self.n)
        if np.any(os_ < 0.0):
            raise InvalidInputError("overshoot", f"must be >= 0, got {os_}")
        self.overshoot = float(np.max(os_))
        self.headroom = as_scalar("headroom", headroom, positive=True, high=1.0)
        a1 = np.asarray(cylinders.piston_area, dtype=float) * np.ones(self.n)
        a2 = np.asarray(cylinders.annulus_area, dtype=float) * np.ones(self.n)
        self._worst = np.maximum(a1 - a2, a2)
        k = self.coefficients.shape[0]
        self._at = 1 + k * self.n  # where the per-joint parameters start
        self._parameters = np.concatenate([
            [float(k)], self.coefficients.ravel(), self._worst, gain, np.zeros(2 * self.n),
            [self.headroom, self.overshoot, self.budget],
        ])

    @property
    def error(self) -> np.ndarray:
        """Servo error magnitudes ``(n,)`` [rad or m] the reserve uses (last reported; a copy)."""
        return self._parameters[self._at + 2 * self.n : self._at + 3 * self.n].copy()

    @property
    def last_command(self) -> np.ndarray:
        """The last period's velocity command ``(n,)`` [rad/s or m/s] (a copy)."""
        return self._parameters[self._at + 3 * self.n : self._at + 4 * self.n].copy()

    def observe(self, signals: PlantSignals) -> None:
        """Use the reported servo errors and last command from now on."""
        n, at = self.n, self._at
        error = as_vector("tracking_error", signals.tracking_error, n)
        command = as_vector("velocity_command", signals.velocity_command, n)
        self._parameters[at + 2 * n : at + 3 * n] = np.abs(error)
        self._parameters[at + 3 * n : at + 4 * n] = command

    def reserve(self, levers: np.ndarray) -> np.ndarray:
        """Servo correction flow ``(B,)`` [m^3/s] at levers ``(B, n)``."""
        speed = self.correction_gain * np.abs(self.error)
        return np.sum(self._worst * np.abs(levers) * speed, axis=1)
