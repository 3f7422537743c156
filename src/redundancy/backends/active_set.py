r"""The project's own QP solver: an exact dual active-set method for small dense problems.

This is the dual method of Goldfarb and Idnani (1983) in its range-space form, for

.. math::

    \min_x \tfrac12 x^T H x + f^T x \quad\text{s.t.}\quad A x = b,\;
    lb \le x \le ub,\; G x \le h ,

with ``H`` positive definite. It starts at the equality-constrained minimum (or at the minimum
on a warm-start active set that is dual feasible) and repeatedly adds the most violated row
``p``, moving the primal point and the multipliers ``u`` of the active rows ``N`` along

.. math::

    z = H^{-1} c_p - H^{-1} N^T r,\quad r = M^{-1} N H^{-1} c_p,\quad M = N H^{-1} N^T;

a partial step drops the active row whose multiplier reaches zero first. It terminates in a
finite number of steps at the exact optimum of a strictly convex QP, or proves it infeasible.
With the resolvers' three joints and a few active rows each step is a handful of ``3 x 3``
products, so a solve takes well under a microsecond compiled.

Bounds are constraints of their own (``x_i <= ub_i``, ``-x_i <= -lb_i``), handled without
forming their rows; an infinite bound or a row with ``h = +inf`` never binds. The functions
are written for :func:`redundancy._jit.njit`: one source, compiled or interpreted. The small
helpers the loops call are inlined by numba (``inline="always"``): compiled as functions of
their own, each call of one that branches on the kind of constraint paid two atomic
reference-count updates per array argument, more than its arithmetic (inlined, in three runs
alternating with the outlined version: qp-pinv's hard-workload p99 29 us against 34-40 us and
the batch about 15 % faster, the timing of ``benchmarks/bench_resolvers.py``; the same results
to the bit).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .problem import TOLERANCES

__all__ = [
    "FAILED",
    "INFEASIBLE",
    "ITERATION_LIMIT",
    "SOLVED",
    "active_constraints",
    "active_into",
    "cholesky_inverse",
    "scratch",
    "scratch_size",
    "solve_dense",
]

SOLVED = 0
INFEASIBLE = 1
ITERATION_LIMIT = 2
FAILED = 3
"""Status codes of :func:`solve_dense` (mapped to :class:`~redundancy.backends.QPStatus`)."""

_FEAS = TOLERANCES.feasibility
_SINGULAR = TOLERANCES.singular
_CURVATURE = 1e-14
"""A full step needs ``c_p^T z > 1e-14 c_p^T H^{-1} c_p`` (else the row is dependent)."""


@njit
def cholesky_inverse(H: np.ndarray, out: np.ndarray, work: np.ndarray) -> bool:
    """Write ``H^{-1}`` of a symmetric positive definite ``H`` into ``out``; False if not SPD.

    ``work`` is scratch of at least ``2 n^2`` floats.
    """
    n = H.shape[0]
    diagonal = True
    for i in range(n):
        for j in range(n):
            if i != j and H[i, j] != 0.0:
                diagonal = False
    if diagonal:
        for i in range(n):
            if not H[i, i] > 0.0:
                return False
            for j in range(n):
                out[i, j] = 1.0 / H[i, i] if i == j else 0.0
        return True
    L = work[: n * n].reshape((n, n))
    Li = work[n * n : 2 * n * n].reshape((n, n))
    for i in range(n):
        for j in range(n):
            L[i, j] = 0.0
            Li[i, j] = 0.0
    if not _cholesky(H, n, L):
        return False
    # inv(L) by forward substitution, then H^-1 = inv(L)^T inv(L).
    for i in range(n):
        Li[i, i] = 1.0 / L[i, i]
        for j in range(i):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * Li[k, j]
            Li[i, j] = s / L[i, i]
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            for k in range(j, n):
                s += Li[k, i] * Li[k, j]
            out[i, j] = s
            out[j, i] = s
    return True


@njit(inline="always")
def _cholesky(M: np.ndarray, k: int, L: np.ndarray) -> bool:
    """Lower Cholesky factor of the leading ``k x k`` block of SPD ``M`` into ``L``.

    Returns False when a pivot is below :data:`_SINGULAR` times the largest diagonal entry
    (``M`` singular to working precision, or not positive definite).
    """
    scale = 0.0
    for i in range(k):
        scale = max(scale, abs(M[i, i]))
    for j in range(k):
        s = M[j, j]
        for t in range(j):
            s -= L[j, t] * L[j, t]
        if not s > _SINGULAR * scale:
            return False
        L[j, j] = math.sqrt(s)
        for i in range(j + 1, k):
            s = M[i, j]
            for t in range(j):
                s -= L[i, t] * L[j, t]
            L[i, j] = s / L[j, j]
    return True


@njit(inline="always")
def _solve_spd(M: np.ndarray, k: int, V: np.ndarray, L: np.ndarray) -> bool:
    """Solve the leading ``k x k`` SPD system ``M V[1] = V[2]`` by Cholesky (into ``V[1]``).

    ``L`` is scratch of at least ``k x k``; returns False if ``M`` is singular.
    """
    if not _cholesky(M, k, L):
        return False
    for i in range(k):  # forward: L y = V[2] (y kept in V[1])
        s = V[2, i]
        for t in range(i):
            s -= L[i, t] * V[1, t]
        V[1, i] = s / L[i, i]
    for i in range(k - 1, -1, -1):  # backward: L^T V[1] = y
        s = V[1, i]
        for t in range(i + 1, k):
            s -= L[t, i] * V[1, t]
        V[1, i] = s / L[i, i]
    return True


@njit(inline="always")
def _dot_vector(lb: np.ndarray, G: np.ndarray, A: np.ndarray, c: int, v: np.ndarray) -> float:
    """``c^T v`` for constraint ``c`` (numbered: equalities, upper, lower bounds, rows)."""
    n = lb.shape[0]
    me = A.shape[0]
    if c < me:
        s = 0.0
        for i in range(n):
            s += A[c, i] * v[i]
        return s
    j = c - me
    if j < n:
        return v[j]
    if j < 2 * n:
        return -v[j - n]
    j -= 2 * n
    s = 0.0
    for i in range(n):
        s += G[j, i] * v[i]
    return s


@njit(inline="always")
def _dot(lb: np.ndarray, G: np.ndarray, A: np.ndarray, c: int, V: np.ndarray, r: int) -> float:
    """``c^T V[r]`` for constraint ``c`` and row ``r`` of a matrix ``V``."""
    n = lb.shape[0]
    me = A.shape[0]
    if c < me:
        s = 0.0
        for i in range(n):
            s += A[c, i] * V[r, i]
        return s
    j = c - me
    if j < n:
        return V[r, j]
    if j < 2 * n:
        return -V[r, j - n]
    j -= 2 * n
    s = 0.0
    for i in range(n):
        s += G[j, i] * V[r, i]
    return s


@njit(inline="always")
def _rhs(lb: np.ndarray, ub: np.ndarray, h: np.ndarray, b: np.ndarray, c: int) -> float:
    """Right-hand side of constraint ``c`` (``+inf`` for an absent bound or inactive row)."""
    n = lb.shape[0]
    me = b.shape[0]
    if c < me:
        return b[c]
    j = c - me
    if j < n:
        return ub[j]
    if j < 2 * n:
        return -lb[j - n]
    return h[j - 2 * n]


@njit(inline="always")
def _fill(
    Hinv: np.ndarray, lb: np.ndarray, G: np.ndarray, A: np.ndarray, c: int, HR: np.ndarray,
    flags: np.ndarray,
) -> None:
    """``HR[c] = c^T H^{-1}`` of constraint ``c``, computed on first use (``flags[0, c]``)."""
    if flags[0, c]:
        return
    for i in range(lb.shape[0]):  # H^-1 is symmetric: column i is row i
        HR[c, i] = _dot(lb, G, A, c, Hinv, i)
    flags[0, c] = 1


@njit
def scratch_size(n: int, me: int, k: int) -> tuple[int, int]:
    """Floats and integers of scratch :func:`solve_dense` needs.

    For ``n`` variables, ``me`` equality rows and ``k`` inequality rows; a solve allocates
    nothing else.
    """
    total = me + 2 * n + k
    cap = n + me + 1
    return 3 * n * n + total * n + 3 * n + 3 * cap + 2 * cap * cap, 3 * total


@njit
def scratch(n: int, me: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Fresh ``(work, iwork)`` scratch of :func:`scratch_size` for :func:`solve_dense`."""
    floats, ints = scratch_size(n, me, k)
    return np.empty(floats), np.empty(ints, dtype=np.int64)


@njit
def solve_dense(
    H: np.ndarray,
    f: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    warm: np.ndarray,
    max_iter: int,
    x: np.ndarray,
    z_box: np.ndarray,
    z: np.ndarray,
    y: np.ndarray,
    work: np.ndarray,
    iwork: np.ndarray,
) -> tuple[int, int]:
    """Solve ``min 1/2 x'Hx + f'x  s.t.  A x = b, lb <= x <= ub, G x <= h``.

    Constraints are numbered: the ``me`` equality rows, then the ``n`` upper bounds, the ``n``
    lower bounds and the ``k`` rows (an infinite bound or ``h = +inf`` never binds).

    Args:
        H: ``(n, n)`` positive definite Hessian.
        f: ``(n,)`` linear cost.
        lb: ``(n,)`` lower bounds (``-inf``: none).
        ub: ``(n,)`` upper bounds (``+inf``: none).
        G: ``(k, n)`` inequality rows.
        h: ``(k,)`` their right-hand sides.
        A: ``(me, n)`` equality rows (independent).
        b: ``(me,)`` their right-hand sides.
        warm: Inequality constraints (numbered from 0 after the equalities) to start active: a
            warm start, ``[]`` for a cold start. Those whose multiplier comes out negative, or
            a dependent set, fall back gracefully.
        max_iter: Largest number of active-set changes.
        x: ``(n,)`` output: the solution (zeros unless solved).
        z_box: ``(n,)`` output: bound multipliers, > 0 at an upper and < 0 at a lower bound.
        z: ``(k,)`` output: row multipliers (>= 0).
        y: ``(me,)`` output: equality multipliers.
        work: Float scratch of at least :func:`scratch_size` floats (the solve allocates
            nothing: at the resolvers' sizes an allocation costs more than an active-set
            iteration).
        iwork: Integer scratch of at least :func:`scratch_size` integers.

    Returns:
        ``(status, iterations)``: status :data:`SOLVED`, :data:`INFEASIBLE`,
        :data:`ITERATION_LIMIT` or :data:`FAILED`; iterations counts active-set changes.
    """
    n = f.shape[0]
    k_rows = h.shape[0]
    me = b.shape[0]
    total = me + 2 * n + k_rows
    cap = n + me + 1
    for i in range(n):
        z_box[i] = 0.0
    for i in range(k_rows):
        z[i] = 0.0
    for i in range(me):
        y[i] = 0.0
    # Scratch, carved from ``work`` (no views are made in the loops below: each costs
    # reference counting).
    o = 0
    Hinv = work[o : o + n * n].reshape((n, n))
    o += n * n
    HR = work[o : o + total * n].reshape((total, n))  # rows c^T H^-1, filled on first use
    o += total * n
    x0 = work[o : o + n]  # the unconstrained minimum
    step = work[o + n : o + 2 * n]  # the primal step direction
    xk = work[o + 2 * n : o + 3 * n]  # the iterate
    o += 3 * n
    vectors = work[o : o + 3 * cap].reshape((3, cap))  # multipliers u, dual step r, rhs
    o += 3 * cap
    M = work[o : o + cap * cap].reshape((cap, cap))
    o += cap * cap
    L = work[o : o + cap * cap].reshape((cap, cap))
    o += cap * cap
    flags = iwork[: 3 * total].reshape((3, total))  # done (HR filled), on (active), act (list)
    for i in range(3 * total):
        iwork[i] = 0
    if not cholesky_inverse(H, Hinv, work[o:]):
        x[:] = 0.0
        return FAILED, 0
    for i in range(n):
        s = 0.0
        for j in range(n):
            s -= Hinv[i, j] * f[j]
        x0[i] = s
    k = 0
    for i in range(me):
        flags[2, k] = i
        k += 1
    # Warm start: the warm rows join the equalities if the minimum on them is dual feasible.
    nw = 0
    for w in range(warm.shape[0]):
        c = me + warm[w]
        if me <= c < total and k < n and math.isfinite(_rhs(lb, ub, h, b, c)):
            flags[2, k] = c
            k += 1
            nw += 1
    while True:
        if k == 0:
            for i in range(n):
                xk[i] = x0[i]
            break
        for i in range(k):
            _fill(Hinv, lb, G, A, flags[2, i], HR, flags)
        for i in range(k):
            for j in range(i, k):
                M[i, j] = M[j, i] = _dot(lb, G, A, flags[2, i], HR, flags[2, j])
            vectors[2, i] = _dot_vector(lb, G, A, flags[2, i], x0) - _rhs(lb, ub, h, b, flags[2, i])
        if not _solve_spd(M, k, vectors, L):
            if nw == 0:
                x[:] = 0.0
                return INFEASIBLE, 0  # dependent equality rows
            k = me  # dependent warm set: start cold
            nw = 0
            continue
        worst = -1
        most = 0.0
        for i in range(me, k):
            if vectors[1, i] < most:
                most = vectors[1, i]
                worst = i
        if worst < 0:
            for i in range(n):
                s = x0[i]
                for j in range(k):
                    s -= vectors[1, j] * HR[flags[2, j], i]
                xk[i] = s
            for j in range(k):
                vectors[0, j] = vectors[1, j]
            break
        for i in range(worst, k - 1):  # drop the most negative warm row and try again
            flags[2, i] = flags[2, i + 1]
        k -= 1
        nw -= 1
    iterations = 0
    while True:
        # The most violated inequality not in the active set (bounds, then rows).
        for i in range(k):
            flags[1, flags[2, i]] = 1
        p = -1
        worst_v = 0.0
        for i in range(n):
            v = xk[i] - ub[i]
            if v > _FEAS * (1.0 + abs(ub[i])) and v > worst_v and flags[1, me + i] == 0:
                worst_v, p = v, me + i
            v = lb[i] - xk[i]
            if v > _FEAS * (1.0 + abs(lb[i])) and v > worst_v and flags[1, me + n + i] == 0:
                worst_v, p = v, me + n + i
        for j in range(k_rows):
            v = -h[j]
            for i in range(n):
                v += G[j, i] * xk[i]
            if v > _FEAS * (1.0 + abs(h[j])) and v > worst_v and flags[1, me + 2 * n + j] == 0:
                worst_v, p = v, me + 2 * n + j
        for i in range(k):
            flags[1, flags[2, i]] = 0
        if p < 0:
            break
        _fill(Hinv, lb, G, A, p, HR, flags)
        dp = _rhs(lb, ub, h, b, p)
        sp = worst_v
        up = 0.0
        while True:
            iterations += 1
            if iterations > max_iter:
                x[:] = 0.0
                return ITERATION_LIMIT, iterations
            if k > 0:
                for i in range(k):
                    for j in range(i, k):
                        M[i, j] = M[j, i] = _dot(lb, G, A, flags[2, i], HR, flags[2, j])
                    vectors[2, i] = _dot(lb, G, A, flags[2, i], HR, p)
                if not _solve_spd(M, k, vectors, L):
                    x[:] = 0.0
                    return FAILED, iterations
            for i in range(n):
                if k >= n:
                    step[i] = 0.0
                else:
                    s = HR[p, i]
                    for j in range(k):
                        s -= vectors[1, j] * HR[flags[2, j], i]
                    step[i] = s
            curvature = _dot_vector(lb, G, A, p, step)
            scale = _dot(lb, G, A, p, HR, p)
            t_full = sp / curvature if curvature > _CURVATURE * scale else math.inf
            t_part = math.inf
            drop = -1
            for j in range(me, k):
                if vectors[1, j] > 1e-14 and vectors[0, j] / vectors[1, j] < t_part:
                    t_part = vectors[0, j] / vectors[1, j]
                    drop = j
            t = t_full if t_full < t_part else t_part
            if t == math.inf:
                x[:] = 0.0
                return INFEASIBLE, iterations
            if t_full < math.inf:
                for i in range(n):
                    xk[i] -= t * step[i]
                sp = _dot_vector(lb, G, A, p, xk) - dp
            for j in range(k):
                vectors[0, j] -= t * vectors[1, j]
            up += t
            if t_full <= t_part:
                flags[2, k] = p
                vectors[0, k] = up
                k += 1
                break
            for i in range(drop, k - 1):
                flags[2, i] = flags[2, i + 1]
                vectors[0, i] = vectors[0, i + 1]
            k -= 1
    # Refinement: the incremental steps leave the active rows satisfied only to the round-off
    # of H's conditioning; two projections onto their affine set in the H^-1 metric restore
    # them (x -= H^-1 N^T M^-1 (N x - b_N)).
    for _ in range(2):
        if k == 0:
            break
        for i in range(k):
            for j in range(i, k):
                M[i, j] = M[j, i] = _dot(lb, G, A, flags[2, i], HR, flags[2, j])
            vectors[2, i] = _dot_vector(lb, G, A, flags[2, i], xk) - _rhs(lb, ub, h, b,
                                                                            flags[2, i])
        if not _solve_spd(M, k, vectors, L):
            break
        for i in range(n):
            s = 0.0
            for j in range(k):
                s += vectors[1, j] * HR[flags[2, j], i]
            xk[i] -= s
    for i in range(n):
        x[i] = xk[i]
    for j in range(k):
        c = flags[2, j]
        if c < me:
            y[c] = vectors[0, j]
            continue
        value = vectors[0, j] if vectors[0, j] > 0.0 else 0.0
        i = c - me
        if i < n:
            z_box[i] += value
        elif i < 2 * n:
            z_box[i - n] -= value
        else:
            z[i - 2 * n] = value
    return SOLVED, iterations


@njit
def active_constraints(z_box: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The inequality constraints with a positive multiplier: the next warm start.

    Numbered as :func:`solve_dense`'s ``warm``: upper bounds, lower bounds, rows.
    """
    out = np.empty(z_box.shape[0] + z.shape[0], dtype=np.int64)
    return out[: active_into(z_box, z, out)]


@njit
def active_into(z_box: np.ndarray, z: np.ndarray, out: np.ndarray) -> int:
    """:func:`active_constraints` written into ``out`` (``n + k`` long); returns their count."""
    n = z_box.shape[0]
    c = 0
    for i in range(n):
        if z_box[i] > 0.0:
            out[c] = i
            c += 1
        elif z_box[i] < 0.0:
            out[c] = n + i
            c += 1
    for j in range(z.shape[0]):
        if z[j] > 0.0:
            out[c] = 2 * n + j
            c += 1
    return c
