r"""Task-exact (lexicographic) steps: meet the task exactly whenever the limits allow it.

``qp-pinv`` and ``qp-condition`` solve a two-level hierarchy in the joint velocity ``x``, with
the limits ``lb <= x <= ub``, ``G x <= h`` hard at both levels:

1. the smallest task error, ``y* = J x*`` with ``x* in argmin ||J x - xdot*||``;
2. among those, the weighted minimum norm ``min ||x - x_s||_D^2  s.t.  J x = y*``.

When the task is feasible, ``y* = xdot*`` and the first solve, level 2 with the equality rows
``J x = xdot*``, already succeeds: the task is met to round-off, never traded against the norm
(eq. 3.30-3.31 with limits). Otherwise (the equality rows are infeasible inside the limits, or
``J`` is singular) level 1 is solved by proximal-point iterations

.. math::

    x_{k+1} = \arg\min_x \tfrac12\|J x - \dot x^*\|^2 + \tfrac{\mu}{2}\|x - x_k\|_D^2
    \quad\text{s.t. the limits},

each a strictly convex QP warm-started from the previous one's active set, until ``J x``
stops moving; then level 2 with ``J x = y*``. If that last solve fails by round-off (``y*`` on
a vertex of the achievable set), the level-1 point is kept: it meets ``y*`` inside the limits.

The driver calls :func:`redundancy.backends.bridge.qp_solve` and is a
:func:`redundancy._jit.dual` function: compiled (inside the resolvers' compiled step) with the
project's solver, interpreted with any other backend, from this one source.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import dual, njit
from .._linalg import norm, residual_norm
from ..backends.bridge import qp_scratch_size, qp_solve

__all__ = [
    "PROX_CONVERGED",
    "PROX_FLOOR",
    "PROX_ITERATIONS",
    "PROX_WEIGHT",
    "lexicographic",
    "lexicographic_scratch_size",
]

PROX_ITERATIONS = 50
"""Largest number of proximal iterations of level 1."""
PROX_WEIGHT = 1e-4
"""Proximal weight ``mu`` relative to ``trace(J^T J) / trace(D)``: small enough that the task
error converges by about that factor per iteration, large enough to keep ``H`` well conditioned."""
EXACT = 1e-9
"""The task counts as met when ``||J x - xdot*|| <= EXACT (1 + ||xdot*||)``."""
PROX_CONVERGED = 1e-13
"""Level 1 has converged when an iteration moves ``J x`` by at most this times
``1 + ||xdot*||``."""
PROX_FLOOR = 1e-10
"""Below this move of ``J x`` (times ``1 + ||xdot*||``), an iteration that does not halve the
previous move has reached the round-off floor of the solves and ends level 1 too: there the
iterate only drifts by the same round-off every iteration (about ``2e-13`` on the thesis arm),
and the remaining iterations up to :data:`PROX_ITERATIONS` would change nothing."""


@njit
def lexicographic_scratch_size(n: int, m: int, k: int) -> tuple[int, int]:
    """Floats and integers of scratch :func:`lexicographic` needs (its only memory)."""
    floats, ints = qp_scratch_size(n, m, k)
    return 2 * n * n + 7 * n + k + m + floats, 2 * (n + k) + ints


@dual(inline="always")
def lexicographic(
    workspace: object,
    J: np.ndarray,
    xdot: np.ndarray,
    d: np.ndarray,
    xs: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    warm: np.ndarray,
    max_iter: int,
    x: np.ndarray,
    z_box: np.ndarray,
    z: np.ndarray,
    work: np.ndarray,
    iwork: np.ndarray,
) -> tuple[bool, int, int, np.ndarray]:
    """The two-level step of the module docstring, into ``x``, ``z_box``, ``z``.

    Args:
        workspace: The backend (``0`` compiled: the exact solver).
        J: ``(m, n)`` task Jacobian.
        xdot: ``(m,)`` task velocity.
        d: ``(n,)`` diagonal of ``D`` (> 0).
        xs: ``(n,)`` secondary velocity ``x_s``.
        lb: ``(n,)`` lower velocity bounds.
        ub: ``(n,)`` upper velocity bounds.
        G: ``(k, n)`` limit rows.
        h: ``(k,)`` their right-hand sides.
        warm: The exact solver's warm start (stacked-row indices).
        max_iter: Iteration cap of each solve.
        x: ``(n,)`` output: the joint velocity (zero unless a solution was found).
        z_box: ``(n,)`` output: the final solve's bound multipliers.
        z: ``(k,)`` output: its row multipliers.
        work: Float scratch of at least :func:`lexicographic_scratch_size` floats.
        iwork: Integer scratch of at least :func:`lexicographic_scratch_size` integers.

    Returns:
        ``(met, code, iterations, active)``: whether the task is met exactly, ``code`` 0 when
        a solution was found, the solver iterations, and the final solve's active rows (the
        next warm start, a view of ``iwork``).
    """
    n = d.shape[0]
    m = J.shape[0]
    k = h.shape[0]
    o = 0
    H2 = work[o : o + n * n].reshape((n, n))
    o += n * n
    H1 = work[o : o + n * n].reshape((n, n))
    o += n * n
    f2, f1, Jt_xdot, xk = work[o : o + n], work[o + n : o + 2 * n], work[o + 2 * n : o + 3 * n], \
        work[o + 3 * n : o + 4 * n]
    x1, zb1 = work[o + 4 * n : o + 5 * n], work[o + 5 * n : o + 6 * n]
    moved_by = work[o + 6 * n : o + 7 * n]
    o += 7 * n
    z1 = work[o : o + k]
    target = work[o + k : o + k + m]
    o += k + m
    rest = work[o:]
    kept = iwork[: n + k]  # the level-1 answer's active set
    solver = iwork[n + k :]  # the next solve's: its first n + k entries hold its answer
    for i in range(n):
        for j in range(n):
            H2[i, j] = 0.0
        H2[i, i] = d[i]
        f2[i] = -d[i] * xs[i]
    tol = EXACT * (1.0 + norm(xdot))
    code, iterations, active = qp_solve(
        workspace, H2, f2, lb, ub, G, h, J, xdot, warm, max_iter, x, z_box, z, rest, solver
    )
    if code == 0 and residual_norm(J, x, xdot) <= tol:
        return True, code, iterations, active
    # Level 1: proximal point on ||J x - xdot||^2, each iteration strictly convex.
    trace = 0.0
    total = 0.0
    for i in range(n):
        for j in range(n):
            s = 0.0
            for r in range(m):
                s += J[r, i] * J[r, j]
            H1[i, j] = s
        trace += H1[i, i]
        total += d[i]
        s = 0.0
        for r in range(m):
            s += J[r, i] * xdot[r]
        Jt_xdot[i] = s
    mu = PROX_WEIGHT * max(trace / total, 1e-12)
    for i in range(n):
        H1[i, i] += mu * d[i]
        xk[i] = min(max(0.0, lb[i]), ub[i])
    none_A = J[:0]
    none_b = xdot[:0]
    found = False
    count = 0
    start = active
    scale = 1.0 + norm(xdot)
    previous = math.inf
    for _ in range(PROX_ITERATIONS):
        for i in range(n):
            f1[i] = -Jt_xdot[i] - mu * d[i] * xk[i]
        code1, it1, start = qp_solve(
            workspace, H1, f1, lb, ub, G, h, none_A, none_b, start, max_iter, x1, zb1, z1, rest,
            solver,
        )
        iterations += it1
        if code1 != 0:
            code = code1
            break
        for i in range(n):
            moved_by[i] = x1[i] - xk[i]
            xk[i] = x1[i]
        for i in range(n):
            z_box[i] = zb1[i]
        for j in range(k):
            z[j] = z1[j]
        count = start.shape[0]
        for j in range(count):
            kept[j] = start[j]
        found = True
        moved = residual_norm(J, moved_by, xdot[:0])
        if moved <= PROX_CONVERGED * scale or (
            moved <= PROX_FLOOR * scale and moved > 0.5 * previous
        ):
            break
        previous = moved
    if not found:
        for i in range(n):
            x[i] = 0.0
            z_box[i] = 0.0
        for j in range(k):
            z[j] = 0.0
        return False, code, iterations, kept[:0]
    for r in range(m):
        s = 0.0
        for i in range(n):
            s += J[r, i] * xk[i]
        target[r] = s
    reached = 0.0
    for r in range(m):
        reached += (target[r] - xdot[r]) ** 2
    reached = math.sqrt(reached)
    met = reached <= tol  # singular J, but the task is reachable: met
    code2, it2, active2 = qp_solve(
        workspace, H2, f2, lb, ub, G, h, J, target, kept[:count], max_iter, x1, zb1, z1, rest,
        solver,
    )
    iterations += it2
    if code2 == 0 and residual_norm(J, x1, xdot) <= reached + tol:
        for i in range(n):
            x[i] = x1[i]
            z_box[i] = zb1[i]
        for j in range(k):
            z[j] = z1[j]
        return met, 0, iterations, active2
    for i in range(n):
        x[i] = xk[i]
    return met, 0, iterations, kept[:count]
