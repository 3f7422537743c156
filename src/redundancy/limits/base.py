"""Common shape of every limit: a :class:`Limit` turns itself into QP rows ``G qdot <= h``.

A limit is evaluated at a batch of configurations (a single configuration is a batch of one)
for a step of ``dt`` [s] each, and bounds the joint velocity ``qdot``:

* :meth:`Limit.rows` gives :class:`Constraint` rows ``G (B, k, n)``, ``h (B, k)``;
* a :class:`BoxLimit` bounds each joint separately, :meth:`BoxLimit.bounds` giving
  ``lower (B, n) <= qdot <= upper (B, n)`` (``inf`` where unbounded); its rows are ``[I; -I]``.

Each limit declares its :attr:`Limit.level`: ``"position"`` when it keeps the position reached
after the step inside a box (its velocity bounds are affine in ``q`` with slope ``-gain / dt``,
so a planner can impose it on planned positions exactly), ``"velocity"`` when it bounds the
velocity at a configuration (speed, flow). Per-step quantities that several limits share (the
cylinder levers ``dc/dq``) are computed once by the caller and passed in a
:class:`Configuration`, as pink passes its ``Configuration`` to its limits.

The built-in limits are *compiled* (:mod:`.compiled`): their formulas are written once for
:func:`redundancy._jit.njit` and serve both this public interface and the resolvers' compiled
step. A limit written by a user subclasses :class:`BoxLimit` (implementing :meth:`bounds`) or
:class:`Limit` (implementing :meth:`rows`) in plain Python; the resolvers evaluate it each step
and hand its rows to the same solver.

Position-type limits follow one recovery rule: from a state outside the box they only ask for
motion back toward it, at most ``recovery`` [units/s], so that they never contradict the
velocity and flow limits and never make the QP infeasible.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import numpy as np

from .._validation import as_batch, as_scalar, as_vector, check_bounds
from ..errors import InvalidInputError

if TYPE_CHECKING:
    from ..actuators import CylinderSet

__all__ = [
    "POSITION",
    "VELOCITY",
    "BoxLimit",
    "CompiledBoxLimit",
    "CompiledRowLimit",
    "Configuration",
    "Constraint",
    "Limit",
    "PlantSignals",
    "as_configuration",
    "as_steps",
    "frozen",
    "recovery_speeds",
]

POSITION = "position"
VELOCITY = "velocity"
PYTHON = -1
"""Kind of a limit evaluated in Python (no compiled formula)."""


@dataclass(frozen=True)
class Configuration:
    """A batch of configurations and the per-step quantities limits share.

    Attributes:
        q: ``(B, n)`` joint positions [rad, m].
        levers: ``(B, n)`` cylinder levers ``dc_i/dq_i`` [m/rad or m/m] (eq. 3.4), or ``None``
            when no limit needs them.
    """

    q: np.ndarray
    levers: np.ndarray | None = None

    @classmethod
    def of(cls, q: object, cylinders: CylinderSet | None = None) -> Configuration:
        """The configuration(s) ``q`` (``(n,)`` or ``(B, n)``), with levers of ``cylinders``."""
        array = np.asarray(q, dtype=float)
        n = array.shape[-1] if array.ndim else 1
        Q = as_batch("q", array.reshape(1, -1) if array.ndim == 1 else array, n)
        levers = None if cylinders is None else cylinders.length_rates_batch(Q)
        return cls(Q, levers)

    @property
    def batch(self) -> int:
        """Number of configurations ``B``."""
        return int(self.q.shape[0])


def as_configuration(state: object, n: int) -> Configuration:
    """``state`` as a :class:`Configuration` of ``n`` joints (arrays are wrapped, checked).

    Raises:
        InvalidInputError: Wrong shape or non-finite entries.
    """
    if isinstance(state, Configuration):
        if state.q.ndim != 2 or state.q.shape[1] != n:
            raise InvalidInputError("state", f"expected configurations of {n} joints")
        return state
    array = np.asarray(state, dtype=float)
    if array.ndim == 1:
        return Configuration(as_vector("q", array, n).reshape(1, n))
    return Configuration(as_batch("q", array, n))


def as_steps(dt: object, count: int) -> np.ndarray:
    """Step lengths [s]: a positive scalar for every configuration, or ``(count,)`` of them.

    Raises:
        InvalidInputError: A step that is not finite and positive, or a wrong length.
    """
    if np.ndim(dt) == 0:  # type: ignore[arg-type]
        return np.full(count, as_scalar("dt", dt, positive=True))
    steps = as_vector("dt", dt, count)
    if not np.all(steps > 0.0):
        raise InvalidInputError("dt", f"steps must be > 0, got min {steps.min()}")
    return steps


class Constraint(NamedTuple):
    """Linear inequality rows ``G qdot <= h`` at a batch of configurations.

    Attributes:
        G: ``(B, k, n)`` row matrices.
        h: ``(B, k)`` right-hand sides [rad/s, m/s or the row's own unit]; ``+inf`` marks a
            row that does not bind at that configuration.
    """

    G: np.ndarray
    h: np.ndarray

    @property
    def inactive(self) -> bool:
        """True when no row binds anywhere (no rows, or every ``h`` infinite)."""
        return not bool(np.any(np.isfinite(self.h)))


class PlantSignals(NamedTuple):
    """What the machine reports each control period, for limits that depend on it.

    Attributes:
        p_piston: ``(n,)`` piston-side pressures the plant reports [Pa].
        tracking_error: ``(n,)`` last position reference minus the measured position
            [rad or m]: what the joint servos are still correcting.
        velocity_command: ``(n,)`` the joint velocity commanded for the last period
            [rad/s or m/s].
    """

    p_piston: np.ndarray
    tracking_error: np.ndarray
    velocity_command: np.ndarray


class Limit(ABC):
    """A limit on the motion of an ``n``-joint arm that becomes QP rows each control period.

    Attributes:
        name: Label used in :attr:`redundancy.resolvers.Resolution.active_limits`.
        n: Number of joints.
        level: ``"position"`` or ``"velocity"`` (module docstring).
        kind: Code of the compiled formula (:mod:`.compiled`), ``-1`` for a Python limit.
        uses_levers: Whether the limit needs the cylinder levers of the configuration.
        varies: Whether the rows depend on the configuration or the step.
        observes: Whether :meth:`observe` changes :meth:`parameters`.
    """

    name: str = "limit"
    n: int = 0
    level: ClassVar[str] = VELOCITY
    kind: ClassVar[int] = PYTHON
    uses_levers: ClassVar[bool] = False
    varies: ClassVar[bool] = True
    """Whether the rows depend on the configuration or the step (False: constant)."""
    observes: ClassVar[bool] = False
    """Whether :meth:`observe` changes :meth:`parameters` (a compiled caller that keeps a copy
    of them, like a resolver, refreshes it every step)."""

    def parameters(self) -> np.ndarray:
        """The flat float array the compiled formula reads (empty for a Python limit)."""
        return np.zeros(0)

    def observe(self, signals: PlantSignals) -> None:  # noqa: B027 - optional hook
        """Take the machine's latest :class:`PlantSignals` (a no-op unless the limit uses them).

        Limits whose rows depend on measured plant signals (load pressure, servo error) keep
        the last ones here and use them in :meth:`rows` until the next call.
        """

    def configuration(self, state: object) -> Configuration:
        """``state`` checked, with the levers this limit needs filled in."""
        config = as_configuration(state, self.n)
        if self.uses_levers and config.levers is None:
            cylinders = getattr(self, "cylinders", None)
            if cylinders is None:
                raise InvalidInputError("state", f"{self.name} needs the cylinder levers")
            config = Configuration(config.q, cylinders.length_rates_batch(config.q))
        return config

    @abstractmethod
    def rows(self, state: object, dt: object) -> Constraint:
        """Rows ``G qdot <= h`` at each configuration of ``state`` for steps ``dt`` [s].

        Args:
            state: A :class:`Configuration`, or configurations ``(n,)`` / ``(B, n)``.
            dt: Step length [s], a scalar or one per configuration.

        Raises:
            InvalidInputError: Bad shapes, non-finite values or a step ``<= 0``.
        """

    def rows_at(self, config: Configuration, steps: np.ndarray) -> Constraint:
        """:meth:`rows` for inputs the caller has checked, without checking them again.

        ``config.q`` is ``(B, n)`` and finite, ``config.levers`` is filled when the limit
        :attr:`uses_levers`, ``steps`` is ``(B,)`` and positive. Callers that evaluate limits
        every control period on arrays they built (the MPC's horizon) use it; the default
        calls :meth:`rows`, compiled limits run their formula directly.
        """
        return self.rows(config, steps)


class BoxLimit(Limit):
    """A limit that bounds each joint velocity separately: ``lower <= qdot <= upper``."""

    @abstractmethod
    def bounds(self, state: object, dt: object) -> tuple[np.ndarray, np.ndarray]:
        """Per-joint velocity bounds ``(lower, upper)``, each ``(B, n)``; ``inf`` if unbounded.

        Args:
            state: A :class:`Configuration`, or configurations ``(n,)`` / ``(B, n)``.
            dt: Step length [s], a scalar or one per configuration.

        Raises:
            InvalidInputError: Bad shapes, non-finite values or a step ``<= 0``.
        """

    def bounds_at(self, config: Configuration, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`bounds` for checked inputs, without checking them again (:meth:`rows_at`)."""
        return self.bounds(config, steps)

    def rows(self, state: object, dt: object) -> Constraint:
        """The ``2 n`` box rows ``[I; -I]``, ``[upper; -lower]`` at each configuration."""
        lower, upper = self.bounds(state, dt)
        eye = np.eye(self.n)
        B = lower.shape[0]
        G = np.broadcast_to(np.vstack([eye, -eye]), (B, 2 * self.n, self.n)).copy()
        return Constraint(G, np.concatenate([upper, -lower], axis=1))


class CompiledBoxLimit(BoxLimit):
    """A box limit whose formula is compiled (:mod:`.compiled`); :meth:`bounds` runs it."""

    def bounds(self, state: object, dt: object) -> tuple[np.ndarray, np.ndarray]:  # noqa: D102
        config = self.configuration(state)
        return self.bounds_at(config, as_steps(dt, config.batch))

    def bounds_at(  # noqa: D102
        self, config: Configuration, steps: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        if self.kind < 0:  # a subclass written in Python: its own bounds()
            return super().bounds_at(config, steps)
        levers = config.levers if config.levers is not None else np.ones_like(config.q)
        return _box_bounds_batch(self.kind, self.parameters(), config.q, levers, steps)


class CompiledRowLimit(Limit):
    """A row limit whose formula is compiled (:mod:`.compiled`); :meth:`rows` runs it."""

    def rows(self, state: object, dt: object) -> Constraint:  # noqa: D102
        config = self.configuration(state)
        return self.rows_at(config, as_steps(dt, config.batch))

    def rows_at(self, config: Configuration, steps: np.ndarray) -> Constraint:  # noqa: D102
        if self.kind < 0:  # a subclass written in Python: its own rows()
            return super().rows_at(config, steps)
        levers = config.levers if config.levers is not None else np.ones_like(config.q)
        G, h = _row_values_batch(self.kind, self.parameters(), config.q, levers, steps)
        return Constraint(G, h)


def frozen(values: object, name: str, n: int) -> np.ndarray:
    """A finite ``(n,)`` float array (a scalar is broadcast), made read-only."""
    array = as_vector(name, np.broadcast_to(np.asarray(values, dtype=float), (n,)), n).copy()
    array.flags.writeable = False
    return array


def frozen_box(lower: object, upper: object) -> tuple[np.ndarray, np.ndarray]:
    """``(lower, upper)`` as :func:`frozen` ``(n,)`` arrays, ``n`` the size of ``lower``.

    Raises:
        InvalidInputError: A non-finite entry, a wrong size, or ``lower > upper`` somewhere.
    """
    n = int(np.asarray(lower, dtype=float).size)
    lo, hi = frozen(lower, "lower", n), frozen(upper, "upper", n)
    check_bounds("lower", lo, hi)
    return lo, hi


def frozen_margin(margin: object, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """A :func:`frozen` margin inside the box: ``0 <= margin < (upper - lower) / 2`` per joint.

    Raises:
        InvalidInputError: A margin outside that range.
    """
    m = frozen(margin, "margin", lower.shape[0])
    if np.any(m < 0.0) or np.any(2.0 * m >= upper - lower):
        raise InvalidInputError("margin", f"need 0 <= margin < half of each range, got {m}")
    return m


def recovery_speeds(recovery: object, n: int) -> np.ndarray:
    """Recovery speeds [units/s], read-only; ``None`` means uncapped (``inf``).

    Raises:
        InvalidInputError: A negative or NaN speed.
    """
    if recovery is None:
        values = np.full(n, np.inf)
    else:
        values = np.broadcast_to(np.asarray(recovery, dtype=float), (n,)).copy()
        if np.any(np.isnan(values)) or np.any(values < 0.0):
            raise InvalidInputError("recovery", f"recovery speeds must be >= 0, got {values}")
    values.flags.writeable = False
    return values


def _box_bounds_batch(*args: object) -> tuple[np.ndarray, np.ndarray]:
    from .compiled import box_bounds_batch  # the formulas' modules import this one

    return box_bounds_batch(*args)  # type: ignore[no-any-return]


def _row_values_batch(*args: object) -> tuple[np.ndarray, np.ndarray]:
    from .compiled import row_values_batch

    return row_values_batch(*args)  # type: ignore[no-any-return]
