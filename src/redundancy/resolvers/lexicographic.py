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

import numpy as np

from .._jit import dual
from .._linalg import matvec, norm, rmatvec, transpose_product
from ..backends.bridge import qp_solve

__all__ = ["PROX_ITERATIONS", "PROX_WEIGHT", "lexicographic"]

PROX_ITERATIONS = 50
"""Largest number of proximal iterations of level 1."""
PROX_WEIGHT = 1e-4
"""Proximal weight ``mu`` relative to ``trace(J^T J) / trace(D)``: small enough that the task
error converges by about that factor per iteration, large enough to keep ``H`` well conditioned."""
EXACT = 1e-9
"""The task counts as met when ``||J x - xdot*|| <= EXACT (1 + ||xdot*||)``."""


@dual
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
) -> tuple[np.ndarray, bool, int, int, np.ndarray, np.ndarray, np.ndarray]:
    """The two-level step of the module docstring.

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

    Returns:
        ``(x, met, code, iterations, z_box, z, active)``: ``code`` 0 when a solution was found
        (else ``x`` is zero), ``met`` whether the task is met exactly, multipliers of the final
        solve and its active rows (the next warm start).
    """
    n = d.shape[0]
    H2 = np.zeros((n, n))
    f2 = np.empty(n)
    for i in range(n):
        H2[i, i] = d[i]
        f2[i] = -d[i] * xs[i]
    tol = EXACT * (1.0 + norm(xdot))
    x, code, iterations, z_box, z, y, active = qp_solve(
        workspace, H2, f2, lb, ub, G, h, J, xdot, warm, max_iter
    )
    if code == 0 and norm(matvec(J, x) - xdot) <= tol:
        return x, True, code, iterations, z_box, z, active
    # Level 1: proximal point on ||J x - xdot||^2, each iteration strictly convex.
    JtJ = transpose_product(J)
    trace = 0.0
    total = 0.0
    for i in range(n):
        trace += JtJ[i, i]
        total += d[i]
    mu = PROX_WEIGHT * max(trace / total, 1e-12)
    H1 = JtJ.copy()
    for i in range(n):
        H1[i, i] += mu * d[i]
    Jt_xdot = rmatvec(J, xdot)
    none_A = np.zeros((0, n))
    none_b = np.zeros(0)
    xk = np.minimum(np.maximum(np.zeros(n), lb), ub)
    found = False
    start = active
    for _ in range(PROX_ITERATIONS):
        f1 = -Jt_xdot - mu * d * xk
        x1, code1, it1, zb1, z1, y1, start = qp_solve(
            workspace, H1, f1, lb, ub, G, h, none_A, none_b, start, max_iter
        )
        iterations += it1
        if code1 != 0:
            code = code1
            break
        moved = norm(matvec(J, x1 - xk))
        xk = x1
        z_box, z, active = zb1, z1, start
        found = True
        if moved <= 1e-13 * (1.0 + norm(xdot)):
            break
    if not found:
        return np.zeros(n), False, code, iterations, np.zeros(n), np.zeros(h.shape[0]), active
    target = matvec(J, xk)
    if norm(target - xdot) <= tol:  # singular J, but the task is reachable: met
        met = True
    else:
        met = False
    x2, code2, it2, zb2, z2, y2, active2 = qp_solve(
        workspace, H2, f2, lb, ub, G, h, J, target, active, max_iter
    )
    iterations += it2
    if code2 == 0 and norm(matvec(J, x2) - xdot) <= norm(target - xdot) + tol:
        return x2, met, 0, iterations, zb2, z2, active2
    return xk, met, 0, iterations, z_box, z, active
