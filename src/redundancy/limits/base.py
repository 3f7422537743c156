"""Common shape of every limit: a :class:`Limit` turns itself into QP rows ``G qdot <= h``.

A limit is evaluated at the current configuration ``q`` for one control period ``dt`` [s] and
returns a :class:`Constraint` on the joint velocity ``qdot``. Limits that bound each joint
separately (most of them) are :class:`BoxLimit` subclasses: they give per-joint velocity bounds
``lo <= qdot <= hi``, which the resolvers merge cheaply and solvers handle as simple bounds.

:meth:`Limit.rows_batch` and :meth:`BoxLimit.bounds_batch` evaluate a whole batch of
configurations at once, each with its own step length (every node of an MPC horizon, say), and
equal the per-configuration calls. The base classes loop over the scalar methods, so a user
limit that implements only ``_rows`` or ``_bounds`` has them too; the built-in limits override
them with vectorised numpy doing the scalar path's floating-point operations element by element.

Position-type limits (joint and stroke boxes, the damper) follow one recovery rule: from a
state outside the box they only ask for motion back toward it, at most ``recovery`` [units/s],
so that they never contradict the velocity and flow limits and never make the QP infeasible.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from .._validation import as_batch, as_scalar, as_vector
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
    "step_batch",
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

    def rows_batch(self, Q: object, dt: object) -> tuple[np.ndarray, np.ndarray]:
        """Rows at every configuration of a batch: ``G (B, k, n)``, ``h (B, k)``.

        Entry ``b`` holds the rows of :meth:`rows` at ``Q[b]`` for a step of ``dt[b]``, in the
        same order. A configuration with fewer rows than ``k`` is padded with inactive rows
        ``h = +inf`` (``G`` zero, or for a :class:`BoxLimit` the unbounded side); :meth:`rows`
        omits those, so ``rows(Q[b], dt[b])`` equals the rows of entry ``b`` with finite ``h``.

        Args:
            Q: ``(B, n)`` configurations [rad, m].
            dt: Step length [s], a scalar for every configuration or ``(B,)``.

        Raises:
            InvalidInputError: Bad ``Q`` shape, non-finite values or a step ``<= 0``.
        """
        Q = as_batch("Q", Q, self.n)
        return self._rows_batch(Q, step_batch(dt, Q.shape[0]))

    def _rows_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`rows_batch` without input checks; ``dt`` a float or ``(B,)``.

        The default evaluates :meth:`_rows` per configuration (so every limit has a batch
        form); the built-in limits override it with vectorised numpy.
        """
        steps = np.broadcast_to(np.asarray(dt, dtype=float), (Q.shape[0],)).tolist()
        parts = [self._rows(q, d) for q, d in zip(Q, steps, strict=True)]
        k = max((int(c.h.shape[0]) for c in parts), default=0)
        G = np.zeros((Q.shape[0], k, self.n))
        h = np.full((Q.shape[0], k), math.inf)
        for b, c in enumerate(parts):
            m = int(c.h.shape[0])
            G[b, :m] = c.G
            h[b, :m] = c.h
        return G, h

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

    def bounds_batch(self, Q: object, dt: object) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`bounds` at every configuration of a batch: ``lo``, ``hi`` each ``(B, n)``.

        Args:
            Q: ``(B, n)`` configurations [rad, m].
            dt: Step length [s], a scalar for every configuration or ``(B,)``.

        Raises:
            InvalidInputError: Bad ``Q`` shape, non-finite values or a step ``<= 0``.
        """
        Q = as_batch("Q", Q, self.n)
        return self._bounds_batch(Q, step_batch(dt, Q.shape[0]))

    def _bounds_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`bounds_batch` without input checks; ``dt`` a float or ``(B,)``.

        The default evaluates :meth:`_bounds` per configuration; override to vectorise.
        """
        steps = np.broadcast_to(np.asarray(dt, dtype=float), (Q.shape[0],)).tolist()
        parts = [self._bounds(q, d) for q, d in zip(Q.tolist(), steps, strict=True)]
        if not parts:
            return np.zeros((0, self.n)), np.zeros((0, self.n))
        return np.array([p[0] for p in parts], float), np.array([p[1] for p in parts], float)

    def _rows(self, q: np.ndarray, dt: float) -> Constraint:
        lo, hi = self._bounds(q.tolist(), dt)
        eye = np.eye(self.n)
        G = np.vstack([eye, -eye])
        h = np.concatenate([hi, -np.asarray(lo)])
        keep = np.isfinite(h)
        return Constraint(G[keep], h[keep])

    def _rows_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """All ``2 n`` box rows ``[I; -I]``, ``[hi; -lo]`` per configuration; ``+inf`` unbounded."""
        lo, hi = self._bounds_batch(Q, dt)
        eye = np.eye(self.n)
        G = np.broadcast_to(np.vstack([eye, -eye]), (Q.shape[0], 2 * self.n, self.n)).copy()
        h = np.concatenate([hi, -lo], axis=1)
        h[~np.isfinite(h)] = math.inf
        return G, h


def step_batch(dt: object, count: int) -> float | np.ndarray:
    """A positive step length [s] as a float, or ``(count,)`` positive steps as an array.

    Raises:
        InvalidInputError: A step that is not finite and positive, or a wrong length.
    """
    if np.ndim(dt) == 0:
        return as_scalar("dt", dt, positive=True)
    steps = as_vector("dt", dt, count)
    if not np.all(steps > 0.0):
        raise InvalidInputError("dt", f"steps must be > 0, got min {steps.min()}")
    return steps


def _column(dt: float | np.ndarray) -> float | np.ndarray:
    """A float step as it is; ``(B,)`` steps as a ``(B, 1)`` column to broadcast over joints."""
    return dt[:, None] if isinstance(dt, np.ndarray) else dt


def position_bounds(
    q: list[float],
    dt: float,
    lower: tuple[float, ...],
    upper: tuple[float, ...],
    gain: float,
    recovery: tuple[float, ...],
) -> tuple[list[float], list[float]]:
    r"""Velocity bounds that keep ``q + qdot dt`` inside ``[lower, upper]``.

    .. math::

        \frac{g (q_{lo} - q)}{\Delta t} \le \dot q \le \frac{g (q_{hi} - q)}{\Delta t},

    with gain ``0 < g <= 1``. From outside the box the bound that asks for motion back is
    capped at ``recovery`` [units/s], so it never exceeds what the velocity limit allows.
    """
    lo, hi = [], []
    scale = gain / dt
    for qi, a, b, r in zip(q, lower, upper, recovery, strict=True):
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
    dt: float | np.ndarray,
    lower: tuple[float, ...] | np.ndarray,
    upper: tuple[float, ...] | np.ndarray,
    gain: float,
    recovery: tuple[float, ...] | np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`position_bounds` for a batch ``Q (B, n)``, with ``dt`` a float or ``(B,)`` [s].

    Element by element the same floating-point operations as :func:`position_bounds`. The
    limits pass ``lower``, ``upper`` and ``recovery`` as arrays (no conversion per call).
    """
    scale = gain / _column(dt)
    r = np.asarray(recovery)
    hi = np.maximum((np.asarray(upper) - Q) * scale, -r)
    lo = np.minimum((np.asarray(lower) - Q) * scale, r)
    return lo, hi


def attribute_arrays(limit: object, names: tuple[str, ...]) -> tuple:
    """The named attributes of ``limit`` as float arrays, converted once per attribute value.

    The batch forms use these instead of converting the tuples on every call; replacing an
    attribute (the cache is keyed on the identity of each value) converts it again.
    """
    source = tuple(getattr(limit, name) for name in names)
    cache = getattr(limit, "_attribute_arrays", None)
    if (
        cache is None
        or cache[0] != names
        or any(a is not b for a, b in zip(cache[1], source, strict=True))
    ):
        cache = (names, source, tuple(np.asarray(v, dtype=float) for v in source))
        limit._attribute_arrays = cache  # type: ignore[attr-defined]
    return cache[2]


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
        self.geometry = _rate_geometry(cylinders)
        """Per cylinder ``(a, b, alpha, sign)`` of a revolute one, ``None`` for a linear one."""
        self._q: list[float] | None = None
        self._value: list[float] = []
        revolute = [i for i, g in enumerate(self.geometry) if g is not None]
        contiguous = revolute == list(range(revolute[0], revolute[-1] + 1)) if revolute else True
        # A slice (a view, cheaper than fancy indexing) when the revolute joints are adjacent.
        self._revolute: slice | np.ndarray = (
            slice(revolute[0], revolute[-1] + 1)
            if revolute and contiguous
            else np.array(revolute, dtype=int)
        )
        self._any_revolute = bool(revolute)
        a, b, alpha, sign = (
            np.array([self.geometry[i][j] for i in revolute], dtype=float) for j in range(4)
        )
        # The scalar functions' operations, term by term: (a a + b b) - (2 a b) cos(gamma),
        # (sign a b) sin(gamma) / c.
        self._sign, self._alpha = sign, alpha
        self._aa_bb = a * a + b * b
        self._two_ab = 2.0 * a * b
        self._sign_ab = sign * a * b
        self._batch: tuple[tuple[tuple[int, ...], bytes], np.ndarray] | None = None

    def __call__(self, q: list[float]) -> list[float]:
        """``dc/dq`` of each cylinder at ``q`` (a list) [m/rad or m/m]."""
        if q != self._q:
            self._value = [rate(qi) for qi, rate in zip(q, self.functions, strict=True)]
            self._q = list(q)
        return self._value

    def batch(self, Q: np.ndarray) -> np.ndarray:
        """``dc/dq`` ``(B, n)`` at a batch ``Q (B, n)``: :meth:`__call__` per row, vectorised.

        The same floating-point operations as the scalar functions, element by element.
        Memoised on the last batch (the valve and pump limits evaluate the same nodes); the
        result is read-only.
        """
        key = (Q.shape, np.ascontiguousarray(Q, dtype=float).tobytes())
        last = self._batch  # one attribute: a consistent (key, value) pair
        if last is not None and last[0] == key:
            return last[1]
        out = np.ones(Q.shape)
        if self._any_revolute:
            gamma = self._sign * Q[:, self._revolute] + self._alpha
            c = np.sqrt(self._aa_bb - self._two_ab * np.cos(gamma))
            out[:, self._revolute] = self._sign_ab * np.sin(gamma) / c
        out.flags.writeable = False
        self._batch = (key, out)
        return out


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


def _rate_geometry(cylinders: object) -> tuple:
    """``(a, b, alpha, sign)`` of each revolute cylinder of a ``CylinderSet``; None if linear."""
    return tuple(
        (float(c.a), float(c.b), float(c.alpha), float(c.sign)) if hasattr(c, "alpha") else None
        for c in cylinders.cylinders  # type: ignore[attr-defined]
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
