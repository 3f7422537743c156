r"""Command acceleration limit: change the velocity command no faster than the servo follows.

A joint servo follows a change of its velocity command with a transient: the oil columns are
re-pressurised and the loop corrects the lag, drawing flow from the valve and the pump on top
of the feed-forward. Limiting the change of command over one period ``dt`` to the servo's
acceleration ``a`` [rad/s^2 or m/s^2] keeps that transient small. With ``\dot q^-`` the last
period's command, the bound is the window

.. math::

    \min\big(\dot q^- - a\,\Delta t,\; \max(-r,\; \dot q^- - s\,\Delta t)\big) \;\le\; \dot q
    \;\le\; \max\big(\dot q^- + a\,\Delta t,\; \min(r,\; \dot q^- + s\,\Delta t)\big),

``r`` the recovery speeds of the position-type limits
(:data:`redundancy.limits.RECOVERY_FRACTION` of the speed limits) and ``s >= a`` the *stop*
acceleration: slowing down toward rest, and the motion back those limits ask for inside a
margin or outside a box, are limited only to ``s`` (the band ``[-r, r]`` is reached at that
rate, and from inside it at once), so the window does not hold a joint to ``a`` where those
limits brake it (their bounds are capped at ``r``). With ``s`` infinite (the default) the
window always contains ``[-r, r]``. A finite ``s``, the servo's identified acceleration limit
(:attr:`redundancy.plant.ServoModel.accel_limit`, what :func:`redundancy.limits.plant_limits`
gives), keeps a joint from stopping within one period: on the hydraulic plant such a stop
(joint 1 from 0.35 to 0.03 rad/s at a corner of the stretched square, rough sea) swung the
second joint to 2.3 times its command through the arm's coupling and took the pump to 1.05
times its capacity. Until the plant has reported (:meth:`observe`) the last command is taken
as zero (the arm starts at rest). The last command comes from the plant each period:
:meth:`CommandAccelLimit.observe` writes it into the parameters the compiled formula
(:func:`accel_box`) reads.

The *strict* window (:meth:`CommandAccelLimit.set_strict`) is ``[\dot q^- - a \Delta t,\;
\dot q^- + a \Delta t]`` alone, for a planner that keeps the position limits itself.
"""

from __future__ import annotations

import numpy as np

from .._jit import njit
from .._validation import as_vector
from ..errors import InvalidInputError
from .base import CompiledBoxLimit, PlantSignals, frozen

__all__ = ["CommandAccelLimit", "accel_box"]

KIND = 7


@njit
def accel_box(p: np.ndarray, dt: float, lo: np.ndarray, hi: np.ndarray) -> None:
    """The module's window; ``p = [a (n), r (n), last command (n), s (n)]`` [SI]."""
    n = lo.shape[0]
    for i in range(n):
        change = p[i] * dt
        stop = p[3 * n + i] * dt
        last = p[2 * n + i]
        lo[i] = min(last - change, max(-p[n + i], last - stop))
        hi[i] = max(last + change, min(p[n + i], last + stop))


class CommandAccelLimit(CompiledBoxLimit):
    """The acceleration window of the module docstring.

    Args:
        accel: ``a`` per joint, scalar or ``(n,)`` [rad/s^2 or m/s^2].
        recovery: ``r``, speeds always allowed, scalar or ``(n,)`` [rad/s or m/s] (default 0).
        n: Number of joints (when ``accel`` is a scalar; default its size).
        name: Label in the resolvers' active-limit report.
        stop_accel: ``s``, the fastest slowing toward rest, scalar or ``(n,)`` [rad/s^2 or
            m/s^2], at least ``accel`` (default ``None``: infinite, a stop within one period).

    Raises:
        InvalidInputError: A non-positive acceleration, a negative recovery speed, or a
            stop acceleration below ``accel``.
    """

    kind = KIND
    observes = True

    def __init__(
        self,
        accel: object,
        recovery: object = 0.0,
        n: int | None = None,
        name: str = "command_accel",
        stop_accel: object = None,
    ) -> None:
        size = int(np.asarray(accel, dtype=float).size) if n is None else int(n)
        self.n = size
        self.accel = frozen(accel, "accel", size)
        if np.any(self.accel <= 0.0):
            raise InvalidInputError("accel", f"accelerations must be > 0, got {self.accel}")
        self.recovery = frozen(recovery, "recovery", size)
        if np.any(self.recovery < 0.0):
            raise InvalidInputError("recovery", f"must be >= 0, got {self.recovery}")
        if stop_accel is None:
            self.stop_accel = np.full(size, np.inf)
            self.stop_accel.flags.writeable = False
        else:
            self.stop_accel = frozen(stop_accel, "stop_accel", size)
        if not np.all(self.stop_accel >= self.accel):
            raise InvalidInputError(
                "stop_accel",
                f"must be at least accel ({self.accel}) per joint, got {self.stop_accel}",
            )
        self.name = name
        self._parameters = np.concatenate(
            [self.accel, self.recovery, np.zeros(size), self.stop_accel]
        )

    @property
    def last_command(self) -> np.ndarray:
        """The last period's velocity command ``(n,)`` [rad/s or m/s] (a copy)."""
        return self._parameters[2 * self.n : 3 * self.n].copy()

    def set_strict(self, strict: bool | np.ndarray) -> None:
        """Strict windows ``[last - a dt, last + a dt]`` for the joints ``strict`` marks.

        ``strict`` is one bool for every joint or ``(n,)`` bools; the other joints keep the
        default window. The strict window has neither the band ``[-r, r]`` nor the stop: a
        planner that keeps the position limits itself (the machine-aware MPC) changes its
        commands no faster than the servo follows, and falls back to the default window
        only where no strict one is feasible. (Written as a recovery speed of minus
        infinity, which the formula of :func:`accel_box` turns into the strict window.)
        """
        mask = np.asarray(strict, dtype=bool)
        if mask.shape not in ((), (self.n,)):
            raise InvalidInputError("strict", f"expected a bool or {self.n} bools, got {strict!r}")
        mask = np.broadcast_to(mask, (self.n,))
        self._parameters[self.n : 2 * self.n] = np.where(mask, -np.inf, self.recovery)

    @property
    def limits_stops(self) -> bool:
        """Whether a stop is limited to :attr:`stop_accel` (finite somewhere) just now."""
        return bool(np.any(np.isfinite(self._parameters[3 * self.n :])))

    def set_stops_limited(self, limited: bool) -> None:
        """Limit stops to :attr:`stop_accel` (the default), or let a joint stop at once.

        With ``False`` the window contains ``[-r, r]`` again (module docstring).

        A stop-limited window can leave a period's problem infeasible (the pump rows ask
        for rest that the window does not reach); the controller then solves again with
        the stop allowed (:class:`redundancy.controller.ResolverController`).
        """
        self._parameters[3 * self.n :] = self.stop_accel if limited else np.inf

    def observe(self, signals: PlantSignals) -> None:
        """Use the reported last command from now on."""
        self._parameters[2 * self.n : 3 * self.n] = as_vector(
            "velocity_command", signals.velocity_command, self.n
        )

    def parameters(self) -> np.ndarray:  # noqa: D102
        return self._parameters
