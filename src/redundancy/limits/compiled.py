"""The compiled formulas of the built-in limits, dispatched by kind, single and batched.

Each built-in limit's formula lives in its own module (:func:`.joint_position.position_box`,
:func:`.joint_velocity.speed_box`, :func:`.valve_flow.valve_box`, :func:`.pump_flow.pump_rows`,
:func:`.joint_damper.damper_box`, :func:`.braking_distance.braking_box`,
:func:`.load_valve_flow.load_valve_box`, :func:`.command_accel.accel_box`,
:func:`.servo_pump_flow.servo_pump_rows`) and reads its
parameters from one flat array (:meth:`Limit.parameters`). This module calls them by kind code,
for one configuration or a batch, and stacks a resolver's whole list of limits into merged
bounds and rows in one pass (:func:`evaluate`). The limits' public
:meth:`~.base.BoxLimit.bounds` and :meth:`~.base.Limit.rows` and the resolvers' compiled step
run these same functions.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .braking_distance import KIND as BRAKING
from .braking_distance import braking_box
from .command_accel import KIND as COMMAND_ACCEL
from .command_accel import accel_box
from .joint_damper import KIND as DAMPER
from .joint_damper import damper_box
from .joint_position import KIND as POSITION_BOX
from .joint_position import position_box
from .joint_velocity import KIND as SPEED
from .joint_velocity import speed_box
from .load_valve_flow import KIND as LOAD_VALVE_FLOW
from .load_valve_flow import load_valve_box
from .pump_flow import KIND as PUMP_FLOW
from .pump_flow import pump_rows
from .servo_pump_flow import KIND as SERVO_PUMP_FLOW
from .servo_pump_flow import servo_pump_rows
from .valve_flow import KIND as VALVE_FLOW
from .valve_flow import valve_box

__all__ = [
    "box_bounds",
    "box_bounds_batch",
    "PackedLimits",
    "evaluate",
    "is_box",
    "row_capacity",
    "row_count",
    "row_values",
    "row_values_batch",
]


@njit
def is_box(kind: int) -> bool:
    """Whether compiled kind ``kind`` bounds each joint separately."""
    return kind != PUMP_FLOW and kind != SERVO_PUMP_FLOW


@njit
def box_bounds(
    kind: int, p: np.ndarray, q: np.ndarray, lever: np.ndarray, dt: float, lo: np.ndarray,
    hi: np.ndarray,
) -> None:
    """Bounds of a box limit of ``kind`` with parameters ``p`` at ``q`` into ``lo``, ``hi``."""
    if kind == POSITION_BOX:
        position_box(p, q, dt, lo, hi)
    elif kind == SPEED:
        speed_box(p, lo, hi)
    elif kind == VALVE_FLOW:
        valve_box(p, lever, lo, hi)
    elif kind == DAMPER:
        damper_box(p, q, lo, hi)
    elif kind == BRAKING:
        braking_box(p, q, dt, lo, hi)
    elif kind == LOAD_VALVE_FLOW:
        load_valve_box(p, lever, lo, hi)
    elif kind == COMMAND_ACCEL:
        accel_box(p, dt, lo, hi)
    else:
        for i in range(q.shape[0]):
            lo[i] = -math.inf
            hi[i] = math.inf


@njit
def row_count(kind: int, p: np.ndarray, n: int) -> int:
    """Rows per configuration of a row limit of ``kind`` (``2 n`` for a box limit)."""
    if kind == PUMP_FLOW:
        return p.shape[0] // n
    if kind == SERVO_PUMP_FLOW:
        return int(p[0])
    return 2 * n


@njit
def row_capacity(kinds: np.ndarray, offsets: np.ndarray, params: np.ndarray, n: int) -> int:
    """Rows per configuration of the row limits among packed limits (box limits give none).

    ``kinds``, ``offsets``, ``params`` as in :class:`PackedLimits`.
    """
    total = 0
    for limit in range(kinds.shape[0]):
        if not is_box(kinds[limit]):
            total += row_count(kinds[limit], params[offsets[limit] : offsets[limit + 1]], n)
    return total


@njit
def row_values(
    kind: int, p: np.ndarray, q: np.ndarray, lever: np.ndarray, dt: float, G: np.ndarray,
    h: np.ndarray,
) -> None:
    """Rows of a limit of ``kind`` at ``q`` into ``G``, ``h`` (a box limit as ``[I; -I]``)."""
    if kind == PUMP_FLOW:
        pump_rows(p, lever, G, h)
        return
    if kind == SERVO_PUMP_FLOW:
        servo_pump_rows(p, lever, G, h)
        return
    n = q.shape[0]
    lo = np.empty(n)
    hi = np.empty(n)
    box_bounds(kind, p, q, lever, dt, lo, hi)
    G[:, :] = 0.0
    for i in range(n):
        G[i, i] = 1.0
        h[i] = hi[i]
        G[n + i, i] = -1.0
        h[n + i] = -lo[i]


@njit
def box_bounds_batch(
    kind: int, p: np.ndarray, Q: np.ndarray, L: np.ndarray, dt: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`box_bounds` at every configuration ``Q (B, n)``, levers ``L``, steps ``dt (B,)``."""
    lo = np.empty(Q.shape)
    hi = np.empty(Q.shape)
    for b in range(Q.shape[0]):
        box_bounds(kind, p, Q[b], L[b], dt[b], lo[b], hi[b])
    return lo, hi


@njit
def row_values_batch(
    kind: int, p: np.ndarray, Q: np.ndarray, L: np.ndarray, dt: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`row_values` at every configuration: ``G (B, k, n)``, ``h (B, k)``."""
    B, n = Q.shape
    k = row_count(kind, p, n)
    G = np.zeros((B, k, n))
    h = np.empty((B, k))
    for b in range(B):
        row_values(kind, p, Q[b], L[b], dt[b], G[b], h[b])
    return G, h


@njit
def evaluate(
    kinds: np.ndarray,
    offsets: np.ndarray,
    params: np.ndarray,
    q: np.ndarray,
    lever: np.ndarray,
    dt: float,
    lo: np.ndarray,
    hi: np.ndarray,
    lo_owner: np.ndarray,
    hi_owner: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    row_owner: np.ndarray,
    scratch: np.ndarray,
) -> int:
    """Stack limits ``l`` (kind ``kinds[l]``, parameters ``params[offsets[l]:offsets[l+1]]``).

    Box limits merge into the tightest bounds ``lo``, ``hi`` (which start as given, e.g.
    ``-inf``/``+inf``), with the index of the limit that sets each side in ``lo_owner``,
    ``hi_owner`` (unchanged where none does); row limits append their rows to ``G``, ``h``
    (capacity: the sum of :func:`row_count`), with their limit index in ``row_owner``. Owner
    arrays may be float (indices are stored exactly) or integer. ``scratch`` holds ``2 n``
    floats.

    Returns:
        The number of rows written.
    """
    n = q.shape[0]
    a = scratch[:n]
    b = scratch[n : 2 * n]
    k = 0
    for limit in range(kinds.shape[0]):
        kind = kinds[limit]
        p = params[offsets[limit] : offsets[limit + 1]]
        if is_box(kind):
            box_bounds(kind, p, q, lever, dt, a, b)
            for i in range(n):
                if a[i] > lo[i]:
                    lo[i] = a[i]
                    lo_owner[i] = limit
                if b[i] < hi[i]:
                    hi[i] = b[i]
                    hi_owner[i] = limit
        else:
            m = row_count(kind, p, n)
            row_values(kind, p, q, lever, dt, G[k : k + m], h[k : k + m])
            for j in range(m):
                row_owner[k + j] = limit
            k += m
    return k


class PackedLimits:
    """Compiled limits laid out for the kernels: kinds, parameter offsets, one parameter array.

    Limit ``l`` has kind ``kinds[l]`` and parameters ``params[offsets[l]:offsets[l + 1]]``
    (the layout :func:`evaluate` and the batched formulas read). The limits whose
    :meth:`~.base.Limit.observe` changes their parameters are copied in again by
    :meth:`refresh`, into ``params`` or into a copy of it the caller keeps elsewhere.

    Args:
        limits: Compiled limits (``kind >= 0``).
    """

    def __init__(self, limits: list) -> None:  # noqa: ANN001 - list[Limit] (import cycle)
        params = [np.ascontiguousarray(lim.parameters(), dtype=float) for lim in limits]
        self.kinds = np.array([lim.kind for lim in limits], dtype=np.int64)
        self.offsets = np.concatenate([[0], np.cumsum([p.size for p in params])]).astype(
            np.int64
        )
        self.params = np.concatenate(params) if params else np.zeros(0)
        self._observing = [
            (lim, int(self.offsets[i]), int(self.offsets[i + 1]))
            for i, lim in enumerate(limits)
            if lim.observes
        ]

    def refresh(self, params: np.ndarray | None = None) -> None:
        """Copy the current parameters of the observing limits into ``params`` (default own)."""
        target = self.params if params is None else params
        for lim, begin, end in self._observing:
            target[begin:end] = lim.parameters()
