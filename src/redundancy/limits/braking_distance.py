r"""Braking-distance speed limit: approach each bound no faster than the machine can stop.

A joint servo cannot stop at once: after a command changes it keeps moving for a dead time
``tau`` [s] (the servo's delay plus the command's hold over one control period ``dt``), and then
decelerates at most at ``a`` [rad/s^2 or m/s^2], the smaller of what the valve can deliver and
what the servo loop asks for (:func:`redundancy.plant.identify_servo`). A joint moving at
``v`` toward a bound therefore covers

.. math::

    s(v) = v\,\tau + \frac{v^2}{2 a}

before it is at rest. Keeping ``s(v)`` within the distance ``d`` left to the bound, less a
margin ``m`` for the servo's overshoot and measurement error, and solving the quadratic for
``v >= 0``:

.. math::

    v \le v_b(d) = a \left( \sqrt{\tau^2 + \frac{2 (d - m)}{a}} - \tau \right),

which is the continuous-time bound ``sqrt(2 a d)`` when ``tau = 0`` and ``m = 0``. Beyond the
margin (``d < m``) the bound asks for motion away from the limit, ``v <= (d - m) / tau``,
capped at the recovery speed ``r``, so it never contradicts the speed and flow limits.
Both sides of each joint range are kept.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from ..errors import InvalidInputError
from .base import CompiledBoxLimit, frozen, frozen_box, frozen_margin, recovery_speeds

__all__ = ["BrakingDistanceLimit", "braking_box", "braking_speed"]

KIND = 5


@njit
def braking_speed(distance: float, accel: float, tau: float, recovery: float) -> float:
    """Largest speed [units/s] toward a bound ``distance`` away (margin already taken off).

    ``a (sqrt(tau^2 + 2 d / a) - tau)`` for ``d >= 0``; ``max(d / tau, -recovery)`` below.
    """
    if distance >= 0.0:
        return accel * (math.sqrt(tau * tau + 2.0 * distance / accel) - tau)
    return max(distance / tau, -recovery)


@njit
def braking_box(p: np.ndarray, q: np.ndarray, dt: float, lo: np.ndarray, hi: np.ndarray) -> None:
    """The module's bounds; ``p = [lower, upper, accel, margin, delay, recovery]``."""
    n = q.shape[0]
    for i in range(n):
        lower, upper = p[i], p[n + i]
        a, m = p[2 * n + i], p[3 * n + i]
        tau = p[4 * n + i] + dt
        r = p[5 * n + i]
        hi[i] = braking_speed(upper - q[i] - m, a, tau, r)
        lo[i] = -braking_speed(q[i] - lower - m, a, tau, r)


class BrakingDistanceLimit(CompiledBoxLimit):
    """The braking-distance bound of the module docstring on both sides of a position box.

    Args:
        lower: ``(n,)`` lower bounds [rad or m] (the tighter of the joint and stroke limits).
        upper: ``(n,)`` upper bounds.
        accel: Braking deceleration ``a`` per joint, scalar or ``(n,)`` [rad/s^2 or m/s^2].
        margin: Distance ``m`` kept from each bound, scalar or ``(n,)`` [rad or m].
        delay: Servo dead time, scalar or ``(n,)`` [s]; one control period is added to it.
        recovery: Largest speed asked for away from a bound once inside the margin, scalar or
            ``(n,)`` [rad/s or m/s]; ``None`` leaves it uncapped.
        name: Label in the resolvers' active-limit report.

    Raises:
        InvalidInputError: Non-positive deceleration, a negative margin or delay, or margins
            that leave no room between the bounds.
    """

    kind = KIND

    def __init__(
        self,
        lower: object,
        upper: object,
        accel: object,
        margin: object = 0.0,
        delay: object = 0.0,
        recovery: object = None,
        name: str = "braking_distance",
    ) -> None:
        self.lower, self.upper = frozen_box(lower, upper)
        self.n = n = self.lower.shape[0]
        self.accel = frozen(accel, "accel", n)
        if np.any(self.accel <= 0.0):
            raise InvalidInputError("accel", f"decelerations must be > 0, got {self.accel}")
        self.margin = frozen_margin(margin, self.lower, self.upper)
        self.delay = frozen(delay, "delay", n)
        if np.any(self.delay < 0.0):
            raise InvalidInputError("delay", f"delays must be >= 0, got {self.delay}")
        self.recovery = recovery_speeds(recovery, n)
        self.name = name
        self._parameters = np.concatenate(
            [self.lower, self.upper, self.accel, self.margin, self.delay, self.recovery]
        )

    def parameters(self) -> np.ndarray:  # noqa: D102
        return self._parameters

    def stopping_distance(self, speed: object, dt: float) -> np.ndarray:
        r"""Distance ``v tau + v^2 / (2 a)`` [rad or m] the joints need to stop from ``speed``.

        Args:
            speed: ``(n,)`` joint speeds [rad/s or m/s] (their magnitude is used).
            dt: Control period [s] (added to the delay).
        """
        v = np.abs(np.asarray(speed, dtype=float))
        tau = self.delay + float(dt)
        return v * tau + v * v / (2.0 * self.accel)
