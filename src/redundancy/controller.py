r"""The controller interface of a closed-loop episode, and the reactive resolver controller.

A controller is called once per control period with an :class:`Observation` (measured joints,
the arm-frame target and its velocity, optionally a preview of future targets) and answers with
a :class:`Command` (joint velocity and position references). Reactive resolvers and the MPC
(:mod:`redundancy.mpc`) both implement :class:`Controller`, so the episode runner treats them
alike.

:class:`ResolverController` closes the task-space loop around a redundancy resolver
(thesis sec. 5.3, fig. 5.8-5.9, with a proportional correction of the tool error):

.. math::

    \dot x = \dot x^*(t) + K\,(x^*(t) - f(q)), \qquad
    \dot q = \mathrm{resolve}(q, \dot x, \Delta t), \qquad q_{ref} = q + \dot q\,\Delta t .

:class:`CommandGuard` makes any command safe to send: the position reference inside the hard
position box (joint limits and strokes) and the velocity reference inside the speed limits,
whatever the measured state; from a state outside the box, the fastest admissible way back
(status :attr:`~redundancy.resolvers.Status.RECOVERING`). :class:`ResolverController` applies
one when given a box, and :class:`GuardedController` wraps any other controller with one.
"""

from __future__ import annotations

import time as _time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from ._jit import njit
from ._validation import as_scalar, as_vector, check_bounds
from .arm import PlanarArm
from .errors import InvalidInputError

if TYPE_CHECKING:
    from .resolvers.result import Resolution

__all__ = [
    "Command",
    "CommandGuard",
    "Controller",
    "GuardedController",
    "Observation",
    "ResolverController",
]


@dataclass(frozen=True)
class Observation:
    """What a controller sees at one control instant.

    Attributes:
        t: Time [s].
        dt: Control period [s].
        q: Measured joint positions ``(3,)`` [rad, rad, m].
        target: Tool target at ``t`` in the arm base frame ``(2,)`` [m].
        target_velocity: Its time derivative ``(2,)`` [m/s].
        preview: Arm-frame targets at ``t + dt, ..., t + H dt``, ``(H, 2)`` [m], or ``None``.
        preview_velocity: Their velocities ``(H, 2)`` [m/s], or ``None``.
        signals: What the machine reported at the end of the last period (load pressures,
            servo errors: :class:`redundancy.limits.PlantSignals`), or ``None`` (kinematic
            plant, first period).
    """

    t: float
    dt: float
    q: np.ndarray
    target: np.ndarray
    target_velocity: np.ndarray
    preview: np.ndarray | None = None
    preview_velocity: np.ndarray | None = None
    signals: Any = None


@dataclass(frozen=True)
class Command:
    """A controller's answer for one control period.

    Attributes:
        qdot: Joint velocity reference ``(3,)`` [rad/s, rad/s, m/s].
        q_ref: Joint position reference for ``t + dt`` ``(3,)`` [rad, rad, m].
        status: The resolver's :class:`redundancy.resolvers.Status`.
        solve_time: Wall time spent computing the command [s].
    """

    qdot: np.ndarray
    q_ref: np.ndarray
    status: Any
    solve_time: float


class Controller(ABC):
    """A joint-reference controller called once per control period.

    Attributes:
        name: Short name used in results tables (e.g. ``"qp-dls"``, ``"mpc"``).
        horizon: Number of preview steps it wants in :attr:`Observation.preview` (0: none).
    """

    name: str = "controller"
    horizon: int = 0

    @abstractmethod
    def reset(self, q0: np.ndarray) -> None:
        """Forget all internal state and start from configuration ``q0``."""

    @abstractmethod
    def command(self, obs: Observation) -> Command:
        """Compute the joint references for the period starting at ``obs.t``."""


class CommandGuard:
    r"""Keep commands inside the hard limits for any measured state.

    With the hard box ``[lower, upper]`` (joint limits and strokes) and speed limits ``v``,
    for each joint ``i`` with measured position ``q_i``:

    * inside the box: ``qdot_i`` is clipped to ``[-v_i, v_i]`` and the reference
      ``q_ref,i = clip(q_i + qdot_i dt, lower_i, upper_i)``, its speed then
      ``(q_ref,i - q_i) / dt``;
    * outside (after an overshoot or a disturbance): the fastest admissible way back, the
      reference on the nearest bound and the velocity ``v_back,i`` toward it, where
      ``v_back`` is the smallest of ``v`` and the return-direction bounds of the
      velocity-level box limits given (valve flow), so the return never asks for more than
      the machine may deliver.

    Args:
        lower: ``(n,)`` hard lower bounds [rad or m].
        upper: ``(n,)`` hard upper bounds.
        speed: ``(n,)`` speed limits [rad/s or m/s].
        limits: Velocity-level :class:`redundancy.limits.BoxLimit` objects whose bounds also
            cap the return speed (e.g. valve flow), or ``None``.

    Raises:
        InvalidInputError: Mis-shaped or inverted bounds, non-positive speeds.
    """

    def __init__(
        self, lower: object, upper: object, speed: object, limits: list | None = None
    ) -> None:
        from .limits import VELOCITY, BoxLimit  # limits import nothing of this module

        self.lower = as_vector("lower", lower, np.size(lower)).copy()
        n = self.lower.shape[0]
        self.upper = as_vector("upper", upper, n).copy()
        check_bounds("lower", self.lower, self.upper)
        self.speed = as_vector("speed", np.broadcast_to(np.asarray(speed, float), (n,)), n).copy()
        if np.any(self.speed <= 0.0):
            raise InvalidInputError("speed", f"speed limits must be > 0, got {self.speed}")
        self.limits = [
            lim for lim in (limits or []) if isinstance(lim, BoxLimit) and lim.level == VELOCITY
        ]

    def observe(self, signals: Any) -> None:
        """Pass the machine's latest signals to the limits that cap the return speed."""
        for lim in self.limits:
            lim.observe(signals)

    def _return_speed(self, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Largest admissible speeds down and up ``(n,)`` at ``q`` (both >= 0)."""
        down, up = self.speed.copy(), self.speed.copy()
        for lim in self.limits:
            lo, hi = lim.bounds(q, dt)
            down = np.minimum(down, np.maximum(-lo[0], 0.0))
            up = np.minimum(up, np.maximum(hi[0], 0.0))
        return down, up

    def apply(
        self, q: np.ndarray, qdot: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray, bool]:
        """``(qdot, q_ref, recovering)``: the guarded command for measured ``q``.

        ``recovering`` is True when some joint was outside the box.
        """
        q, qdot = np.asarray(q, dtype=float), np.asarray(qdot, dtype=float)
        v, q_ref = np.empty_like(q), np.empty_like(q)
        if not _guarded(q, qdot, float(dt), self.lower, self.upper, self.speed, v, q_ref):
            return v, q_ref, False
        below = q < self.lower
        above = q > self.upper
        down, up = self._return_speed(q, dt)
        v = np.where(below, up, np.where(above, -down, v))
        q_ref = np.where(below, self.lower, np.where(above, self.upper, q_ref))
        return v, q_ref, True


@njit
def _guarded(
    q: np.ndarray,
    qdot: np.ndarray,
    dt: float,
    lower: np.ndarray,
    upper: np.ndarray,
    speed: np.ndarray,
    v: np.ndarray,
    q_ref: np.ndarray,
) -> bool:
    """The guard inside the box: ``v``, ``q_ref`` of :meth:`CommandGuard.apply` for ``q``.

    Returns whether some joint is outside the box (the caller then takes the way back).
    """
    outside = False
    for i in range(q.shape[0]):
        rate = min(max(qdot[i], -speed[i]), speed[i])
        q_ref[i] = min(max(q[i] + rate * dt, lower[i]), upper[i])
        v[i] = (q_ref[i] - q[i]) / dt
        if q[i] < lower[i] or q[i] > upper[i]:
            outside = True
    return outside


class GuardedController(Controller):
    """Any controller whose commands pass through a :class:`CommandGuard`.

    Args:
        inner: The controller to wrap (its ``name`` and ``horizon`` are kept).
        guard: The guard.
    """

    def __init__(self, inner: Controller, guard: CommandGuard) -> None:
        self.inner = inner
        self.guard = guard
        self.name = inner.name
        self.horizon = inner.horizon

    def reset(self, q0: np.ndarray) -> None:  # noqa: D102
        self.inner.reset(q0)

    def command(self, obs: Observation) -> Command:
        """The inner command, guarded; status ``RECOVERING`` when the state was outside."""
        from .resolvers import Status

        cmd = self.inner.command(obs)
        start = _time.perf_counter()
        if obs.signals is not None:
            self.guard.observe(obs.signals)
        qdot, q_ref, recovering = self.guard.apply(
            np.asarray(obs.q, dtype=float), np.asarray(cmd.qdot, dtype=float), obs.dt
        )
        elapsed = cmd.solve_time + _time.perf_counter() - start
        status = Status.RECOVERING if recovering else cmd.status
        return Command(qdot=qdot, q_ref=q_ref, status=status, solve_time=elapsed)


class ResolverController(Controller):
    """Closed-loop task-space control through a redundancy resolver.

    Args:
        method: A name from :func:`redundancy.resolvers.available_methods`.
        arm: The arm; its :meth:`~redundancy.arm.PlanarArm.forward` closes the loop.
        gain: Task-space proportional gain ``K`` [1/s]; ``K dt`` must stay below 1.
        backend: QP backend for the QP methods (``None``: the resolver's default).
        guard: A :class:`CommandGuard` every command passes through, or ``None``.
        **options: Passed to :func:`redundancy.resolvers.make_resolver`.

    Raises:
        UnknownChoiceError: Unknown method or backend (raised by the resolver registry).
        InvalidInputError: Negative gain.
    """

    def __init__(
        self,
        method: str,
        arm: PlanarArm,
        gain: float = 5.0,
        backend: str | None = None,
        guard: CommandGuard | None = None,
        **options: object,
    ) -> None:
        from .resolvers import make_resolver  # the resolver registry (redundancy.resolvers)

        if guard is not None and not isinstance(guard, CommandGuard):
            raise InvalidInputError("guard", f"expected a CommandGuard or None, got {guard!r}")
        self.guard = guard

        self.name = method
        self.arm = arm
        self.gain = as_scalar("gain", gain, nonnegative=True)
        kwargs = dict(options)
        if backend is not None:
            kwargs["backend"] = backend
        self.resolver = make_resolver(method, arm, **cast(dict[str, Any], kwargs))

    def reset(self, q0: np.ndarray) -> None:
        """Reset the resolver's warm start."""
        self.arm.check_configuration(q0, "q0")
        self.resolver.reset()

    def command(self, obs: Observation) -> Command:
        """Resolve ``xdot = target_velocity + gain (target - forward(q))`` into joint rates.

        A step the resolver cannot solve (``FAILED``) with stop-limited command windows among
        its limits is solved once more with the stops allowed (:meth:`_with_stops_allowed`).
        """
        from .resolvers import Status

        q = obs.q
        if obs.dt * self.gain >= 1.0:
            raise InvalidInputError("gain", f"gain * dt = {obs.dt * self.gain} must be < 1")
        start = _time.perf_counter()
        if obs.signals is not None:
            for limit in self.resolver.limits:
                limit.observe(obs.signals)
            if self.guard is not None:
                self.guard.observe(obs.signals)
        xdot = obs.target_velocity + self.gain * (obs.target - self.arm.forward(q))
        res = self.resolver.step(q, xdot, obs.dt)
        if res.status is Status.FAILED:
            res = self._with_stops_allowed(q, xdot, obs.dt, res)
        qdot = np.asarray(res.qdot, dtype=float)
        status = res.status
        if self.guard is None:
            q_ref = q + qdot * obs.dt
        else:
            qdot, q_ref, recovering = self.guard.apply(q, qdot, obs.dt)
            if recovering:
                status = Status.RECOVERING
        elapsed = _time.perf_counter() - start
        return Command(qdot=qdot, q_ref=q_ref, status=status, solve_time=elapsed)

    def _with_stops_allowed(
        self, q: np.ndarray, xdot: np.ndarray, dt: float, failed: Resolution
    ) -> Resolution:
        """The step again with the command windows' stops allowed within one period.

        Every stop-limited :class:`~redundancy.limits.CommandAccelLimit` among the limits is
        relaxed (:meth:`~redundancy.limits.CommandAccelLimit.set_stops_limited`) for this
        solve and restored after; with none, ``failed`` is returned as it is.
        """
        from .limits import CommandAccelLimit

        windows = [
            lim for lim in self.resolver.limits
            if isinstance(lim, CommandAccelLimit) and lim.limits_stops
        ]
        if not windows:
            return failed
        for window in windows:
            window.set_stops_limited(False)
        try:
            return self.resolver.step(q, xdot, dt)
        finally:
            for window in windows:
                window.set_stops_limited(True)


def check_observation(obs: Observation, n: int = 3) -> None:
    """Validate an observation's shapes (for controllers used outside the episode runner).

    Raises:
        InvalidInputError: A field has the wrong shape or non-finite entries.
    """
    as_vector("q", obs.q, n)
    as_vector("target", obs.target, 2)
    as_vector("target_velocity", obs.target_velocity, 2)
    as_scalar("dt", obs.dt, positive=True)
