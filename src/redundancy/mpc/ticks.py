r"""The compiled per-tick steps of :class:`~redundancy.mpc.controller.MPCController`.

What a control tick does around its QP, each in one pass without temporaries:

* :func:`node_targets`: the preview interpolated onto the horizon's nodes, with the measured
  tool error shaped to decay along the horizon;
* :func:`shifted_plan`: the last plan moved to this tick's node times and anchored at the
  measured joints (the linearisation trajectory);
* :func:`planned_positions`: the positions at the nodes of a solution.

They are the only implementation: without numba they run as the same Python.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

__all__ = ["node_targets", "planned_positions", "shifted_plan"]


@njit
def node_targets(
    weights: np.ndarray,
    current: np.ndarray,
    preview: np.ndarray,
    decay: np.ndarray,
    error: np.ndarray,
    out: np.ndarray,
) -> bool:
    r"""The targets at nodes ``1..N``: ``out[k] = W[k] [current; preview] + decay_k error``.

    ``weights (N, H + 1)`` interpolate the samples ``current`` (now) and ``preview (H, 2)``
    onto the node times; ``decay (N,)`` is ``exp(-K tau_k)`` and ``error (2,)`` the measured
    tool error, so the nodes track ``p^*_k + e_0 \exp(-K \tau_k)``. Returns False (and leaves
    ``out (N, 2)`` undefined) when the preview has a non-finite entry.
    """
    H = preview.shape[0]
    for i in range(H):
        if not (math.isfinite(preview[i, 0]) and math.isfinite(preview[i, 1])):
            return False
    for k in range(weights.shape[0]):
        for a in range(2):
            value = weights[k, 0] * current[a]
            for i in range(H):
                value += weights[k, i + 1] * preview[i, a]
            out[k, a] = value + decay[k] * error[a]
    return True


@njit
def shifted_plan(
    weights: np.ndarray,
    beyond: np.ndarray,
    series: np.ndarray,
    last_rate: np.ndarray,
    start: np.ndarray,
) -> np.ndarray:
    """A plan's node series ``series (N + 1, n)`` at new node times, offset to begin at ``start``.

    ``weights (N + 1, N + 1)`` interpolate the old nodes at the new times, and ``beyond (N + 1,)``
    is how far each new time lies past the old plan's end, where the series is extended with
    the old plan's last rate ``last_rate (n,)``.
    """
    rows, n = weights.shape[0], series.shape[1]
    out = np.empty((rows, n))
    for k in range(rows):
        for j in range(n):
            value = beyond[k] * last_rate[j]
            for i in range(series.shape[0]):
                value += weights[k, i] * series[i, j]
            out[k, j] = value
    offset = start - out[0]
    for k in range(rows):
        for j in range(n):
            out[k, j] += offset[j]
    return out


@njit
def planned_positions(q0: np.ndarray, TV: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Positions ``(N + 1, n)`` at the nodes, ``q0`` first: ``q_{k+1} = q_0 + (T V z)_k``."""
    n = q0.shape[0]
    N = TV.shape[0] // n
    out = np.empty((N + 1, n))
    out[0] = q0
    for p in range(TV.shape[0]):
        value = 0.0
        for s in range(TV.shape[1]):
            value += TV[p, s] * z[s]
        out[1 + p // n, p % n] = q0[p % n] + value
    return out
