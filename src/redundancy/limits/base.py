"""Common shape of every limit: a :class:`Limit` turns itself into QP rows ``G qdot <= h``.

A limit is evaluated at the current configuration ``q`` for one control period ``dt`` [s] and
returns a :class:`Constraint` on the joint velocity ``qdot``. Limits that bound each joint
separately (most of them) are :class:`BoxLimit` subclasses: they give per-joint velocity bounds
``lo <= qdot <= hi``, which the resolvers merge cheaply and solvers handle as simple bounds.

Position-type limits (joint and stroke boxes, the damper) follow one recovery rule: from a
state outside the box they only ask for motion back toward it, at most ``recovery`` [units/s],
so that they never contradict the velocity and flow limits and never make the QP infeasible.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from .._validation import as_scalar, as_vector
from ..errors import InvalidInputError

__all__ = [
    "BoxLimit",
    "Constraint",
    "Limit",
    "Levers",
    "lever_batch",
    "levers_of",
    "position_bounds",
    "position_bounds_batch",
]


class Constraint(NamedTuple):
    """Linear inequality rows ``G qdot <= h`` on the joint velocity.

    Attributes:
        G: ``(k, n)`` row matrix.
        h: ``(k,)`` right-hand side [rad/s, m/s or the row's own unit].
    """

    G: np.ndarray
    h: np.ndarray

    @property
    def inactive(self) -> bool:
        """True when there are no rows."""
        return self.h.shape[0] == 0


class Limit(ABC):
    """A limit on the motion of an ``n``-joint arm that becomes QP rows each control period.

    Attributes:
        name: Label used in :attr:`Resolution.active_limits`.
        n: Number of joints.
    """

    name: str = "limit"
    n: int = 0

    def rows(self, q: object, dt: float) -> Constraint:
        """Rows ``G qdot <= h`` at configuration ``q`` for a step of ``dt`` [s].

        Raises:
            InvalidInputError: Bad ``q`` shape, non-finite values or ``dt <= 0``.
        """
        q = as_vector("q", q, self.n)
        dt = as_scalar("dt", dt, positive=True)
        return self._rows(q, dt)

    @abstractmethod
    def _rows(self, q: np.ndarray, dt: float) -> Constraint:
        """:meth:`rows` without input checks."""

    def _rows_batch(self, Q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Rows for a batch ``Q (B, n)``: ``G (B, k, n)``, ``h (B, k)``; override to vectorise.

        The default evaluates :meth:`_rows` per configuration, so it requires a constant row
        count.
        """
        parts = [self._rows(q, dt) for q in Q]
        return np.stack([c.G for c in parts]), np.stack([c.h for c in parts])

    def _row_lists(self, q: list[float], dt: float) -> tuple[list[list[float]], list[float]]:
        """Rows as Python lists, for the scalar hot path; override where it pays."""
        c = self._rows(np.array(q), dt)
        return c.G.tolist(), c.h.tolist()


class BoxLimit(Limit):
    """A limit that bounds each joint velocity separately: ``lo <= qdot <= hi``."""

    def bounds(self, q: object, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Per-joint velocity bounds ``(lo, hi)`` [rad/s or m/s]; ``inf`` where unbounded."""
        q = as_vector("q", q, self.n)
        dt = as_scalar("dt", dt, positive=True)
        lo, hi = self._bounds(q.tolist(), dt)
        return np.array(lo), np.array(hi)

    @abstractmethod
    def _bounds(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        """Bounds as Python lists, from ``q`` as a list; the resolvers' hot path."""

    def _bounds_batch(self, Q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Bounds ``(lo, hi)`` each ``(B, n)`` for a batch ``Q (B, n)``; override to vectorise."""
        parts = [self._bounds(q, dt) for q in Q.tolist()]
        return np.array([p[0] for p in parts]), np.array([p[1] for p in parts])

    def _rows(self, q: np.ndarray, dt: float) -> Constraint:
        lo, hi = self._bounds(q.tolist(), dt)
        eye = np.eye(self.n)
        G = np.vstack([eye, -eye])
        h = np.concatenate([hi, -np.asarray(lo)])
        keep = np.isfinite(h)
        return Constraint(G[keep], h[keep])


def position_bounds(
    q: list[float],
    dt: float,
    lower: tuple[float, ...],
    upper: tuple[float, ...],
    gain: float,
    recovery: tuple[float, ...],
) -> tuple[list[float], list[float]]:
    """Velocity bounds that keep ``q + qdot dt`` inside ``[lower, upper]``.

    .. math::

        \\frac{g (q_{lo} - q)}{\\Delta t} \\le \\dot q \\le \\frac{g (q_{hi} - q)}{\\Delta t},

    with gain ``0 < g <= 1``. From outside the box the bound that asks for motion back is
    capped at ``recovery`` [units/s], so it never exceeds what the velocity limit allows.
    """
    lo, hi = [], []
    scale = gain / dt
    for qi, a, b, r in zip(q, lower, upper, recovery, strict=False):
        up = (b - qi) * scale
        down = (a - qi) * scale
        if up < -r:
            up = -r
        if down > r:
            down = r
        lo.append(down)
        hi.append(up)
    return lo, hi


def position_bounds_batch(
    Q: np.ndarray,
    dt: float,
    lower: tuple[float, ...],
    upper: tuple[float, ...],
    gain: float,
    recovery: tuple[float, ...],
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`position_bounds` for a batch ``Q (B, n)``."""
    scale = gain / dt
    r = np.asarray(recovery)
    hi = np.maximum((np.asarray(upper) - Q) * scale, -r)
    lo = np.minimum((np.asarray(lower) - Q) * scale, r)
    return lo, hi


def check_gain(gain: float) -> float:
    """Return a position gain in ``(0, 1]``."""
    return as_scalar("gain", gain, positive=True, high=1.0)


def as_tuple(name: str, value: object, n: int) -> tuple[float, ...]:
    """A finite vector as a tuple of floats (for the scalar hot paths)."""
    return tuple(float(v) for v in as_vector(name, value, n))


def recovery_tuple(recovery: object, n: int) -> tuple[float, ...]:
    """Recovery speeds [units/s] as a tuple; ``None`` means uncapped (``inf``).

    Raises:
        InvalidInputError: A negative or non-finite speed.
    """
    if recovery is None:
        return (math.inf,) * n
    values = as_tuple("recovery", np.broadcast_to(np.asarray(recovery, dtype=float), (n,)), n)
    if min(values) < 0.0:
        raise InvalidInputError("recovery", f"recovery speeds must be >= 0, got {values}")
    return values


_LEVER_CACHE: dict[int, Levers] = {}


class Levers:
    """``dc/dq`` of every cylinder of a ``CylinderSet`` (eq. 3.4), memoised on the last ``q``.

    Equal to ``CylinderSet.length_rates`` but in plain floats, without per-call array
    conversions; the valve and pump limits of one resolver share one instance, so each
    control step evaluates the levers once.
    """

    def __init__(self, cylinders: object) -> None:
        self.functions = _rate_functions(cylinders)
        self._q: list[float] | None = None
        self._value: list[float] = []

    def __call__(self, q: list[float]) -> list[float]:
        """``dc/dq`` of each cylinder at ``q`` (a list) [m/rad or m/m]."""
        if q != self._q:
            self._value = [rate(qi) for qi, rate in zip(q, self.functions, strict=False)]
            self._q = list(q)
        return self._value


def levers_of(cylinders: object) -> Levers:
    """The shared :class:`Levers` of ``cylinders``."""
    key = id(cylinders)
    entry = _LEVER_CACHE.get(key)
    if entry is None or entry.owner is not cylinders:
        entry = Levers(cylinders)
        entry.owner = cylinders  # type: ignore[attr-defined]
        _LEVER_CACHE[key] = entry
    return entry


def lever_batch(cylinders: object, Q: np.ndarray) -> np.ndarray:
    """``dc/dq`` of every cylinder for a batch ``Q (B, n)``, shape ``(B, n)`` (eq. 3.4)."""
    return np.stack(
        [
            np.broadcast_to(c.length_rate(Q[:, i]), Q[:, i].shape)
            for i, c in enumerate(cylinders.cylinders)
        ],  # type: ignore[attr-defined]
        axis=1,
    )


def _rate_functions(cylinders: object) -> tuple:
    """Scalar ``dc/dq`` functions of each cylinder of a ``CylinderSet`` (eq. 3.4)."""
    functions = []
    for cyl in cylinders.cylinders:  # type: ignore[attr-defined]
        if hasattr(cyl, "alpha"):
            a, b, alpha, sign = float(cyl.a), float(cyl.b), float(cyl.alpha), float(cyl.sign)

            def rate(q: float, a=a, b=b, alpha=alpha, sign=sign) -> float:
                gamma = sign * q + alpha
                c = math.sqrt(a * a + b * b - 2.0 * a * b * math.cos(gamma))
                return sign * a * b * math.sin(gamma) / c

        else:

            def rate(q: float) -> float:
                return 1.0

        functions.append(rate)
    return tuple(functions)
