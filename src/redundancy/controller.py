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
"""

from __future__ import annotations

import time as _time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from ._validation import as_scalar, as_vector
from .arm import PlanarArm
from .errors import InvalidInputError

__all__ = ["Command", "Controller", "Observation", "ResolverController"]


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
    """

    t: float
    dt: float
    q: np.ndarray
    target: np.ndarray
    target_velocity: np.ndarray
    preview: np.ndarray | None = None
    preview_velocity: np.ndarray | None = None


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


class ResolverController(Controller):
    """Closed-loop task-space control through a redundancy resolver.

    Args:
        method: A name from :func:`redundancy.resolvers.available_methods`.
        arm: The arm; its :meth:`~redundancy.arm.PlanarArm.forward` closes the loop.
        gain: Task-space proportional gain ``K`` [1/s]; ``K dt`` must stay below 1.
        backend: QP backend for the QP methods (``None``: the resolver's default).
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
        **options: object,
    ) -> None:
        from .resolvers import make_resolver  # the resolver registry (redundancy.resolvers)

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
        """Resolve ``xdot = target_velocity + gain (target - forward(q))`` into joint rates."""
        q = obs.q
        if obs.dt * self.gain >= 1.0:
            raise InvalidInputError("gain", f"gain * dt = {obs.dt * self.gain} must be < 1")
        start = _time.perf_counter()
        xdot = obs.target_velocity + self.gain * (obs.target - self.arm.forward(q))
        res = self.resolver.step(q, xdot, obs.dt)
        qdot = np.asarray(res.qdot, dtype=float)
        elapsed = _time.perf_counter() - start
        return Command(qdot=qdot, q_ref=q + qdot * obs.dt, status=res.status, solve_time=elapsed)


def check_observation(obs: Observation, n: int = 3) -> None:
    """Validate an observation's shapes (for controllers used outside the episode runner).

    Raises:
        InvalidInputError: A field has the wrong shape or non-finite entries.
    """
    as_vector("q", obs.q, n)
    as_vector("target", obs.target, 2)
    as_vector("target_velocity", obs.target_velocity, 2)
    as_scalar("dt", obs.dt, positive=True)
