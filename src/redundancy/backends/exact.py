r"""The project's own QP solver: an exact dual active-set method for tiny dense problems.

This is the dual method of Goldfarb and Idnani (1983) in its range-space form. It starts at the
unconstrained minimum ``x0 = -H^{-1} f`` and repeatedly adds the most violated row ``p``,
moving the primal point and the multipliers along

.. math::

    z = (H^{-1} - H^{-1} N^T M^{-1} N H^{-1}) g_p,\quad r = M^{-1} N H^{-1} g_p,\quad
    M = N H^{-1} N^T,

with ``N`` the active rows; a partial step drops the active row whose multiplier reaches zero.
It terminates in a finite number of steps at the exact optimum of a strictly convex QP, or
proves it infeasible. With ``n = 3`` joints and at most a few active rows each step is a few
``3 x 3`` products, so a solve costs microseconds and needs no tolerances beyond round-off.

:func:`solve_batch` runs the same iteration vectorised over a batch of problems (all of the
same size), each problem following its own active-set path.
"""

from __future__ import annotations

import math

import numpy as np

from .base import Backend, QPResult, failed, stack_bounds

__all__ = ["ExactBackend", "solve_batch", "solve_qp", "solve_small"]

FEASIBILITY_TOL = 1e-10
"""A row counts as violated when ``g^T x - h`` exceeds this (relative to ``1 + |h|``)."""


def solve_qp(
    Hinv: np.ndarray,
    x0: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    max_iter: int = 50,
    A: np.ndarray | None = None,
    b: np.ndarray | None = None,
) -> QPResult:
    """Solve ``min 1/2 x^T H x + f^T x  s.t.  G x <= h, A x = b`` given ``H^{-1}``, ``-H^{-1} f``.

    Equality rows start in the active set (the equality-constrained minimum is the dual
    method's starting point) and are never dropped; their multipliers are free in sign.

    Args:
        Hinv: ``(n, n)`` inverse of the positive definite Hessian.
        x0: ``(n,)`` unconstrained minimiser.
        G: ``(m, n)`` rows.
        h: ``(m,)`` right-hand sides.
        max_iter: Largest number of active-set changes.
        A: Optional ``(k, n)`` equality rows, full row rank.
        b: Their ``(k,)`` right-hand sides.

    Returns:
        The optimum, or ``found=False`` with zeros when the rows are infeasible (or the
        equality rows rank-deficient) or the iteration limit is hit.
    """
    n = x0.shape[0]
    x = x0.copy()
    me = 0 if A is None or A.shape[0] == 0 else A.shape[0]
    active: list[int] = []
    u = np.zeros(0)
    if me:
        A = np.asarray(A, dtype=float)
        HA = A @ Hinv
        M = HA @ A.T
        if not np.all(np.isfinite(M)) or np.linalg.cond(M) > 1e12:
            return failed(n)
        u = np.linalg.solve(M, A @ x - b)
        x = x - u @ HA
        G = np.vstack([A, G]) if G.shape[0] else A
        h = np.concatenate([b, h]) if h.shape[0] else np.asarray(b, dtype=float)
        active = list(range(me))
    if G.shape[0] == me:
        return QPResult(x, True, 0)
    tol = FEASIBILITY_TOL * (1.0 + np.abs(h))
    HG = G @ Hinv  # rows g_j^T H^{-1}
    iterations = 0
    while True:
        s = G @ x - h
        viol = s - tol
        viol[active] = -np.inf  # active rows hold with equality up to round-off
        p = int(np.argmax(viol))
        if viol[p] <= 0.0:
            return QPResult(x, True, iterations)
        gp = G[p]
        up = 0.0
        while True:
            iterations += 1
            if iterations > max_iter:
                return failed(n)
            hp = HG[p]
            if active:
                N = G[active]
                M = HG[active] @ N.T
                try:
                    r = np.linalg.solve(M, HG[active] @ gp)
                except np.linalg.LinAlgError:
                    return failed(n)
                z = hp - r @ HG[active] if len(active) < n else np.zeros(n)
            else:
                r = u
                z = hp
            curvature = float(gp @ z)
            step_full = s[p] / curvature if curvature > 1e-14 * float(gp @ hp) else np.inf
            step_part = np.inf
            k = -1
            for j in range(me, len(active)):
                if r[j] > 1e-14:
                    t = u[j] / r[j]
                    if t < step_part:
                        step_part, k = t, j
            step = min(step_full, step_part)
            if not np.isfinite(step):
                return failed(n)
            if np.isfinite(step_full):
                x = x - step * z
                s = G @ x - h
            if active:
                u = u - step * r
            up += step
            if step_full <= step_part:
                active.append(p)
                u = np.append(u, up)
                break
            del active[k]
            u = np.delete(u, k)


def _gauss(M: list[list[float]], b: list[float]) -> list[float] | None:
    """Solve a small dense system by Gaussian elimination with partial pivoting."""
    k = len(b)
    if k == 1:
        return [b[0] / M[0][0]] if M[0][0] != 0.0 else None
    A = [row[:] + [v] for row, v in zip(M, b, strict=True)]
    for c in range(k):
        piv = max(range(c, k), key=lambda r: abs(A[r][c]))
        if abs(A[piv][c]) < 1e-300:
            return None
        A[c], A[piv] = A[piv], A[c]
        pc = A[c]
        for r in range(c + 1, k):
            factor = A[r][c] / pc[c]
            if factor != 0.0:
                Ar = A[r]
                for j in range(c, k + 1):
                    Ar[j] -= factor * pc[j]
    out = [0.0] * k
    for r in range(k - 1, -1, -1):
        acc = A[r][k]
        for j in range(r + 1, k):
            acc -= A[r][j] * out[j]
        out[r] = acc / A[r][r]
    return out


def solve_small(
    Hinv: list[list[float]],
    x0: list[float],
    G: list[list[float]],
    h: list[float],
    max_iter: int = 50,
) -> tuple[list[float], bool, int]:
    """:func:`solve_qp` in plain Python floats: faster than NumPy for ``n <= 4`` and few rows.

    Args:
        Hinv: ``n x n`` inverse Hessian as nested lists.
        x0: Unconstrained minimiser.
        G: ``m`` rows of length ``n``.
        h: ``m`` right-hand sides.
        max_iter: Largest number of active-set changes.

    Returns:
        ``(x, found, iterations)``; ``x`` is zeros when not found.
    """
    n = len(x0)
    x = list(x0)
    cols = list(zip(*Hinv, strict=True))
    HG: dict[int, list[float]] = {}
    if n == 3:

        def dot(a: list[float], b: list[float]) -> float:
            return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    else:

        def dot(a: list[float], b: list[float]) -> float:
            return sum(u * v for u, v in zip(a, b, strict=True))

    def hg(j: int) -> list[float]:
        row = HG.get(j)
        if row is None:
            g = G[j]
            row = HG[j] = [dot(g, col) for col in cols]
        return row

    active: list[int] = []
    u: list[float] = []
    iterations = 0
    while True:
        p = -1
        worst = 0.0
        for j, (g, hj) in enumerate(zip(G, h, strict=True)):
            v = dot(g, x) - hj
            if v > worst and v > FEASIBILITY_TOL * (1.0 + abs(hj)) and j not in active:
                worst, p = v, j
        if p < 0:
            return x, True, iterations
        gp = G[p]
        sp = worst
        up = 0.0
        while True:
            iterations += 1
            if iterations > max_iter:
                return [0.0] * n, False, iterations
            hp = hg(p)
            if active:
                rows = [hg(a) for a in active]
                M = [[dot(ra, G[c]) for c in active] for ra in rows]
                r = _gauss(M, [dot(ra, gp) for ra in rows])
                if r is None:
                    return [0.0] * n, False, iterations
                if len(active) >= n:  # no primal freedom left (exactly)
                    z = [0.0] * n
                else:
                    z = list(hp)
                    for rj, ra in zip(r, rows, strict=True):
                        for i in range(n):
                            z[i] -= rj * ra[i]
            else:
                r = []
                z = hp
            curvature = dot(gp, z)
            scale = dot(gp, hp)
            step_full = sp / curvature if curvature > 1e-14 * scale else math.inf
            step_part = math.inf
            k = -1
            for j, (rj, uj) in enumerate(zip(r, u, strict=True)):
                if rj > 1e-14 and uj / rj < step_part:
                    step_part, k = uj / rj, j
            step = step_full if step_full < step_part else step_part
            if step == math.inf:
                return [0.0] * n, False, iterations
            if step_full != math.inf:
                x = [a - step * b for a, b in zip(x, z, strict=True)]
                sp = dot(gp, x) - h[p]
            u = [a - step * b for a, b in zip(u, r, strict=True)]
            up += step
            if step_full <= step_part:
                active.append(p)
                u.append(up)
                break
            del active[k]
            del u[k]


def inverse3(M: np.ndarray) -> np.ndarray:
    """Batched inverse of ``(B, 3, 3)`` matrices by cofactors (faster than LAPACK per matrix).

    A singular matrix gives non-finite entries (no warning); callers check the result.
    """
    a, b, c = M[:, 0, 0], M[:, 0, 1], M[:, 0, 2]
    d, e, f = M[:, 1, 0], M[:, 1, 1], M[:, 1, 2]
    g, h, i = M[:, 2, 0], M[:, 2, 1], M[:, 2, 2]
    A, B, C = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * A + b * B + c * C
    inv = np.empty_like(M)
    inv[:, 0, 0], inv[:, 1, 0], inv[:, 2, 0] = A, B, C
    inv[:, 0, 1], inv[:, 1, 1], inv[:, 2, 1] = c * h - b * i, a * i - c * g, b * g - a * h
    inv[:, 0, 2], inv[:, 1, 2], inv[:, 2, 2] = b * f - c * e, c * d - a * f, a * e - b * d
    with np.errstate(divide="ignore", invalid="ignore"):
        return inv / det[:, None, None]


def _solve3(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched solve of ``(B, 3, 3)`` systems through :func:`inverse3`."""
    return np.einsum("bij,bj->bi", inverse3(M), b)


def solve_batch(
    Hinv: np.ndarray, x0: np.ndarray, G: np.ndarray, h: np.ndarray, max_iter: int = 50
) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``B`` QPs of the same size at once with the method of :func:`solve_qp`.

    Args:
        Hinv: ``(B, n, n)`` inverse Hessians.
        x0: ``(B, n)`` unconstrained minimisers.
        G: ``(B, m, n)`` rows.
        h: ``(B, m)`` right-hand sides.
        max_iter: Largest number of active-set changes per problem.

    Returns:
        ``x (B, n)`` (zeros where not found) and ``found (B,)`` booleans.
    """
    B, m, n = G.shape
    x = x0.copy()
    found = np.zeros(B, dtype=bool)
    if m == 0:
        return x, np.ones(B, dtype=bool)
    tol = FEASIBILITY_TOL * (1.0 + np.abs(h))
    HG = np.einsum("bmn,bnk->bmk", G, Hinv)
    slots = np.full((B, n), -1)  # active row index per slot, -1 empty
    u = np.zeros((B, n))
    pending = np.full(B, -1)  # row being added, -1 none
    up = np.zeros(B)
    todo = np.arange(B)
    solve = _solve3 if n == 3 else (lambda M, b: np.linalg.solve(M, b[..., None])[..., 0])
    for _ in range(max_iter + 1):
        if todo.size == 0:
            break
        # Problems without a pending row pick the most violated one (or finish).
        pick = todo[pending[todo] < 0]
        if pick.size:
            s = np.einsum("bmn,bn->bm", G[pick], x[pick]) - h[pick] - tol[pick]
            sl = slots[pick]
            rows_idx = np.broadcast_to(np.arange(pick.size)[:, None], sl.shape)
            s[rows_idx[sl >= 0], sl[sl >= 0]] = -np.inf
            p = np.argmax(s, axis=1)
            done = s[np.arange(pick.size), p] <= 0.0
            found[pick[done]] = True
            pending[pick[~done]] = p[~done]
            up[pick[~done]] = 0.0
            todo = todo[pending[todo] >= 0]
            if todo.size == 0:
                break
        b = todo
        p = pending[b]
        gp = G[b, p]
        hp = HG[b, p]
        sl = slots[b]
        empty = sl < 0
        idx = np.where(empty, 0, sl)
        N = np.where(empty[..., None], 0.0, G[b[:, None], idx])
        HN = np.where(empty[..., None], 0.0, HG[b[:, None], idx])
        M = np.einsum("bin,bjn->bij", HN, N)
        M[:, np.arange(n), np.arange(n)] += empty
        rhs = np.einsum("bin,bn->bi", HN, gp)
        r = solve(M, rhs)
        r = r + solve(M, rhs - np.einsum("bij,bj->bi", M, r))  # one refinement step
        r = np.where(empty, 0.0, r)
        z = hp - np.einsum("bi,bin->bn", r, HN)
        z[~np.any(empty, axis=1)] = 0.0  # n active rows: no primal freedom left (exactly)
        curvature = np.einsum("bn,bn->b", gp, z)
        sp = np.einsum("bn,bn->b", gp, x[b]) - h[b, p]
        scale = np.einsum("bn,bn->b", gp, hp)
        full_ok = curvature > 1e-14 * scale
        with np.errstate(divide="ignore", invalid="ignore"):
            step_full = np.where(full_ok, sp / np.where(full_ok, curvature, 1.0), np.inf)
            ratio = np.where(r > 1e-14, u[b] / np.where(r > 1e-14, r, 1.0), np.inf)
        k = np.argmin(ratio, axis=1)
        step_part = ratio[np.arange(b.size), k]
        step = np.minimum(step_full, step_part)
        bad = ~np.isfinite(step) | ~np.all(np.isfinite(r), axis=1)
        step = np.where(bad, 0.0, step)
        move = np.isfinite(step_full) & ~bad
        x[b] = x[b] - np.where(move, step, 0.0)[:, None] * z
        u[b] = u[b] - step[:, None] * r
        up[b] = up[b] + step
        add = (step_full <= step_part) & ~bad
        drop = ~add & ~bad
        # Add: first empty slot takes the pending row.
        ab = b[add]
        first = np.argmax(slots[ab] < 0, axis=1)
        slots[ab, first] = pending[ab]
        u[ab, first] = up[ab]
        pending[ab] = -1
        # Drop: slot k leaves the active set.
        db = b[drop]
        slots[db, k[drop]] = -1
        u[db, k[drop]] = 0.0
        # Failures: leave with zeros.
        fb = b[bad]
        pending[fb] = -1
        todo = np.setdiff1d(todo, fb, assume_unique=True)
        x[fb] = 0.0
    x[~found] = 0.0
    return x, found


class ExactBackend(Backend):
    """The dual active-set solver of this module, as a resolver backend (``"exact"``)."""

    name = "exact"

    def solve(self, H, f, G, h, lb, ub, A=None, b=None) -> QPResult:  # noqa: D102
        Hinv = np.linalg.inv(H)
        rows, rhs = stack_bounds(G, h, lb, ub)
        return solve_qp(Hinv, -Hinv @ f, rows, rhs, A=A, b=b)
