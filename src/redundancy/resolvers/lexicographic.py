"""Task-exact (lexicographic) QP steps: meet the task exactly when the limits allow it.

``qp-pinv`` and ``qp-condition`` solve a two-level hierarchy in the joint velocity ``x``:

1. the smallest task error inside the limits, ``y* = J x*`` with
   ``x* in argmin ||J x - xdot*||  s.t.  lo <= x <= hi, G x <= h``;
2. among those, the (weighted) minimum norm
   ``min ||x - x_s||_D^2  s.t.  J x = y*,  lo <= x <= hi,  G x <= h``.

When the task is feasible, ``y* = xdot*`` and level 1 is the equality ``J x = xdot*``: the task
is met to round-off, never traded against the norm (eq. 3.30-3.31 with limits).

For an ``m x n`` task with ``n - m = 1`` and ``J`` of full rank (the thesis arm) both levels
have a closed form. The solutions of ``J x = y`` are the line ``x = P y + s n`` with
``P = D^-1 J^T (J D^-1 J^T)^-1`` (the D-weighted pseudo-inverse) and ``n`` spanning the null
space of ``J``; every limit row ``g^T x <= h`` becomes ``s c <= h - g^T P y`` with
``c = g^T n``, an interval on the scalar ``s``. Level 2 is then ``s`` clipped into that interval,
from ``s_0 = n^T D (x_s - P y) / n^T D n``. When the interval is empty, level 1 is the nearest
point to ``xdot*`` of the polygon ``{y : the interval is not empty}``, whose rows come from
eliminating ``s`` (Fourier-Motzkin: every row with ``c = 0`` and every pair with ``c`` of
opposite signs); that is a tiny QP with identity Hessian, solved by the exact dual active-set
solver.

Any other task (or a singular ``J``) takes the general path, on any backend: level 2 with the
equality rows ``J x = xdot*``; if infeasible, level 1 by proximal-point iterations (each a
strictly convex QP), then level 2 with ``J x = y*``.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..backends.exact import FEASIBILITY_TOL as FEAS
from ..backends.exact import solve_small

__all__ = ["line_step3", "lexicographic_step"]

SINGULAR = 1e-10
"""``J`` counts as singular when ``|n|^2 = det(J J^T)`` is below this times ``|a|^2 |b|^2``."""

PARALLEL = 1e-12
"""A row counts as parallel to the line (``c = 0``) when ``|c| <= PARALLEL |g| |n|``."""

PROX_ITERATIONS = 60
PROX_WEIGHT = 1e-4
"""Proximal weight of the general level 1, relative to ``trace(J^T J) / trace(D)``."""


def _interval(
    xp: list[float], nv: list[float], lo: list[float], hi: list[float], rows: list
) -> tuple[float, float]:
    """``[s_lo, s_hi]`` of the line ``x = xp + s nv`` inside the bounds and rows (may be empty)."""
    slo, shi = -math.inf, math.inf
    for i in (0, 1, 2):
        c = nv[i]
        p = xp[i]
        if c > 0.0:
            t = (hi[i] - p) / c
            if t < shi:
                shi = t
            t = (lo[i] - p) / c
            if t > slo:
                slo = t
        elif c < 0.0:
            t = (lo[i] - p) / c
            if t < shi:
                shi = t
            t = (hi[i] - p) / c
            if t > slo:
                slo = t
        elif p > hi[i] or p < lo[i]:
            return math.inf, -math.inf
    n0, n1, n2 = nv
    p0, p1, p2 = xp
    for g, hj in rows:
        g0, g1, g2 = g
        c = g0 * n0 + g1 * n1 + g2 * n2
        r = hj - (g0 * p0 + g1 * p1 + g2 * p2)
        if c > 0.0:
            t = r / c
            if t < shi:
                shi = t
        elif c < 0.0:
            t = r / c
            if t > slo:
                slo = t
        elif r < 0.0:
            return math.inf, -math.inf
    return slo, shi


def line_step3(
    a: tuple[float, float, float],
    b: tuple[float, float, float],
    u: tuple[float, float],
    d: list[float],
    xs: list[float] | None,
    lo: list[float],
    hi: list[float],
    rows: list,
) -> tuple[list[float], bool] | None:
    """The two-level step of the module docstring for a ``2 x 3`` task, in plain floats.

    Args:
        a: First Jacobian row.
        b: Second Jacobian row.
        u: Task velocity ``xdot*`` [m/s].
        d: Diagonal of the level-2 weight ``D`` (> 0).
        xs: Secondary velocity ``x_s`` or ``None`` (zero).
        lo: Per-joint lower velocity bounds (``lo <= hi``).
        hi: Per-joint upper velocity bounds.
        rows: Other limit rows as ``(g, h)`` pairs meaning ``g^T x <= h``.

    Returns:
        ``(x, met)``: the joint velocity and whether the task is met exactly; ``None`` when
        ``J`` is singular (the caller takes the general path) or the limits are empty.
    """
    a0, a1, a2 = a
    b0, b1, b2 = b
    n0 = a1 * b2 - a2 * b1
    n1 = a2 * b0 - a0 * b2
    n2 = a0 * b1 - a1 * b0
    nn = n0 * n0 + n1 * n1 + n2 * n2
    if not nn > SINGULAR * (a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2):
        return None
    # P = D^-1 J^T (J D^-1 J^T)^-1: columns pa, pb.
    w0, w1, w2 = 1.0 / d[0], 1.0 / d[1], 1.0 / d[2]
    wa0, wa1, wa2 = w0 * a0, w1 * a1, w2 * a2
    wb0, wb1, wb2 = w0 * b0, w1 * b1, w2 * b2
    m00 = a0 * wa0 + a1 * wa1 + a2 * wa2
    m01 = a0 * wb0 + a1 * wb1 + a2 * wb2
    m11 = b0 * wb0 + b1 * wb1 + b2 * wb2
    k = 1.0 / (m00 * m11 - m01 * m01)
    i00, i01, i11 = m11 * k, -m01 * k, m00 * k
    pa = [wa0 * i00 + wb0 * i01, wa1 * i00 + wb1 * i01, wa2 * i00 + wb2 * i01]
    pb = [wa0 * i01 + wb0 * i11, wa1 * i01 + wb1 * i11, wa2 * i01 + wb2 * i11]
    nv = [n0, n1, n2]
    # n^T D n; n^T D P y = n^T J^T (.) y = 0, so s_0 depends on x_s only.
    ndn = d[0] * n0 * n0 + d[1] * n1 * n1 + d[2] * n2 * n2
    s0 = 0.0 if xs is None else (d[0] * n0 * xs[0] + d[1] * n1 * xs[1] + d[2] * n2 * xs[2]) / ndn
    u0, u1 = u
    xp = [pa[0] * u0 + pb[0] * u1, pa[1] * u0 + pb[1] * u1, pa[2] * u0 + pb[2] * u1]
    slo, shi = _interval(xp, nv, lo, hi, rows)
    met = slo <= shi
    if not met:
        y = _task_projection(pa, pb, nv, u, lo, hi, rows)
        if y is None:
            return None
        y0, y1 = y
        xp = [pa[0] * y0 + pb[0] * y1, pa[1] * y0 + pb[1] * y1, pa[2] * y0 + pb[2] * y1]
        slo, shi = _interval(xp, nv, lo, hi, rows)
        if slo > shi:  # the polygon's vertex, empty only by round-off: its middle
            s0 = 0.5 * (slo + shi)
            slo = shi = s0
    s = shi if s0 > shi else (slo if s0 < slo else s0)
    x = [xp[0] + s * n0, xp[1] + s * n1, xp[2] + s * n2]
    if not met and _violated(x, lo, hi, rows):
        x = _restore(x, d, lo, hi, rows)
    return x, met


def _violated(x: list[float], lo: list[float], hi: list[float], rows: list) -> bool:
    """Whether ``x`` leaves a bound or row by more than round-off (1e-12 relative)."""
    for i in (0, 1, 2):
        if x[i] > hi[i] + 1e-12 * (1.0 + abs(hi[i])) or x[i] < lo[i] - 1e-12 * (1.0 + abs(lo[i])):
            return True
    for g, hj in rows:
        if g[0] * x[0] + g[1] * x[1] + g[2] * x[2] > hj + 1e-12 * (1.0 + abs(hj)):
            return True
    return False


def _restore(x: list[float], d: list[float], lo: list[float], hi: list[float], rows: list):
    """The D-nearest point to ``x`` inside the limits (exact dual active set).

    The relaxed answer sits on a vertex of the achievable task polygon; where two eliminated
    rows are nearly parallel, that vertex carries round-off that may leave a limit by ~1e-9.
    This moves ``x`` back by as much, which changes the task error by as much.
    """
    G: list[list[float]] = []
    h: list[float] = []
    for i in (0, 1, 2):
        e = [0.0, 0.0, 0.0]
        e[i] = 1.0
        if hi[i] < math.inf:
            G.append(e)
            h.append(hi[i])
        if lo[i] > -math.inf:
            G.append([-v for v in e])
            h.append(-lo[i])
    for g, hj in rows:
        G.append(list(g))
        h.append(hj)
    Hinv = [[1.0 / d[0], 0.0, 0.0], [0.0, 1.0 / d[1], 0.0], [0.0, 0.0, 1.0 / d[2]]]
    y, found, _ = solve_small(Hinv, list(x), G, h)
    return y if found else x


def _task_projection(
    pa: list[float],
    pb: list[float],
    nv: list[float],
    u: tuple[float, float],
    lo: list[float],
    hi: list[float],
    rows: list,
) -> tuple[float, float] | None:
    """Level 1 for ``n - m = 1``: the achievable task velocity ``y*`` nearest to ``u``.

    Each row ``g^T (P y + s n) <= h`` is ``p^T y + c s <= h`` with ``p = P^T g``; eliminating
    ``s`` leaves the rows with ``c = 0`` and, for every pair ``c_i > 0 > c_j``,
    ``(p_i / c_i - p_j / c_j)^T y <= h_i / c_i - h_j / c_j``.
    """
    n0, n1, n2 = nv
    nnorm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    all_rows = []
    for i in (0, 1, 2):
        if hi[i] < math.inf:
            e = [0.0, 0.0, 0.0]
            e[i] = 1.0
            all_rows.append((e, hi[i]))
        if lo[i] > -math.inf:
            e = [0.0, 0.0, 0.0]
            e[i] = -1.0
            all_rows.append((e, -lo[i]))
    all_rows += rows
    keep_G: list[list[float]] = []
    keep_h: list[float] = []
    up: list[tuple[float, float, float]] = []
    down: list[tuple[float, float, float]] = []
    for g, hj in all_rows:
        g0, g1, g2 = g
        c = g0 * n0 + g1 * n1 + g2 * n2
        p0 = g0 * pa[0] + g1 * pa[1] + g2 * pa[2]
        p1 = g0 * pb[0] + g1 * pb[1] + g2 * pb[2]
        if abs(c) <= PARALLEL * math.sqrt(g0 * g0 + g1 * g1 + g2 * g2) * nnorm:
            keep_G.append([p0, p1])
            keep_h.append(hj)
        elif c > 0.0:
            up.append((p0 / c, p1 / c, hj / c))
        else:
            down.append((p0 / c, p1 / c, hj / c))
    for q0, q1, qh in up:
        for r0, r1, rh in down:
            g0, g1, gh = q0 - r0, q1 - r1, qh - rh
            scale = abs(g0) + abs(g1)
            if scale > 0.0:
                keep_G.append([g0 / scale, g1 / scale])
                keep_h.append(gh / scale)
            elif gh < 0.0:
                return None
    return _nearest2(u[0], u[1], keep_G, keep_h)


def _nearest2(
    u0: float, u1: float, G: list[list[float]], h: list[float], max_iter: int = 200
) -> tuple[float, float] | None:
    """The point of ``{y : G y <= h}`` nearest to ``u`` (2-D), or ``None`` if it is empty.

    The dual active-set method of :func:`redundancy.backends.exact.solve_small` with
    ``H = I`` written out for two dimensions (at most two active rows), which is what the
    relaxed step spends its time in.
    """
    y0, y1 = u0, u1
    act: list[int] = []
    mult: list[float] = []
    rows = [(g[0], g[1], hj, FEAS * (1.0 + abs(hj))) for g, hj in zip(G, h, strict=True)]
    iterations = 0
    while True:
        p = -1
        worst = 0.0
        for j, (g0, g1, hj, tol) in enumerate(rows):
            v = g0 * y0 + g1 * y1 - hj
            if v > tol and v > worst and j not in act:
                worst, p = v, j
        if p < 0:
            return y0, y1
        p0, p1, hp, _ = rows[p]
        sp = worst
        up = 0.0
        while True:
            iterations += 1
            if iterations > max_iter:
                return None
            k = len(act)
            if k == 0:
                r: list[float] = []
                z0, z1 = p0, p1
            elif k == 1:
                a0, a1 = rows[act[0]][0], rows[act[0]][1]
                r = [(a0 * p0 + a1 * p1) / (a0 * a0 + a1 * a1)]
                z0, z1 = p0 - r[0] * a0, p1 - r[0] * a1
            else:
                a0, a1 = rows[act[0]][0], rows[act[0]][1]
                b0, b1 = rows[act[1]][0], rows[act[1]][1]
                det = a0 * b1 - a1 * b0  # N = [a; b]: r = N^-T g_p
                if det == 0.0:
                    return None
                r = [(p0 * b1 - p1 * b0) / det, (a0 * p1 - a1 * p0) / det]
                z0 = z1 = 0.0
            curvature = p0 * z0 + p1 * z1
            step_full = sp / curvature if curvature > 1e-14 * (p0 * p0 + p1 * p1) else math.inf
            step_part = math.inf
            kk = -1
            for j in range(k):
                if r[j] > 1e-14 and mult[j] / r[j] < step_part:
                    step_part, kk = mult[j] / r[j], j
            step = step_full if step_full < step_part else step_part
            if step == math.inf:
                return None
            if step_full != math.inf:
                y0 -= step * z0
                y1 -= step * z1
                sp = p0 * y0 + p1 * y1 - hp
            for j in range(k):
                mult[j] -= step * r[j]
            up += step
            if step_full <= step_part:
                act.append(p)
                mult.append(up)
                break
            del act[kk]
            del mult[kk]


Solve = Callable[..., tuple[np.ndarray, bool]]


def lexicographic_step(
    solve: Solve,
    J: np.ndarray,
    xdot: np.ndarray,
    d: np.ndarray,
    xs: np.ndarray | None,
    G: np.ndarray,
    h: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
) -> tuple[np.ndarray, bool, bool]:
    """The two-level step of the module docstring for any ``m x n`` task, on any QP backend.

    Args:
        solve: ``solve(H, f, G, h, lb, ub, A, b) -> (x, found)`` (a backend).
        J: ``(m, n)`` task Jacobian.
        xdot: ``(m,)`` task velocity.
        d: ``(n,)`` diagonal of the level-2 weight ``D``.
        xs: Secondary velocity ``x_s`` or ``None``.
        G: ``(k, n)`` limit rows.
        h: ``(k,)`` right-hand sides.
        lo: ``(n,)`` lower velocity bounds.
        hi: ``(n,)`` upper velocity bounds.

    Returns:
        ``(x, met, found)``: the velocity, whether the task is met exactly and whether the
        solves succeeded (``x`` is zero when not).
    """
    n = d.shape[0]
    H2 = np.diag(d)
    f2 = np.zeros(n) if xs is None else -d * xs
    tol = 1e-9 * (1.0 + float(np.linalg.norm(xdot)))
    x, found = solve(H2, f2, G, h, lo, hi, J, xdot)
    if found and float(np.linalg.norm(J @ x - xdot)) <= tol:
        return x, True, True
    # Level 1: proximal point iterations on ||J x - xdot||^2, each strictly convex.
    JtJ = J.T @ J
    mu = PROX_WEIGHT * max(float(np.trace(JtJ)) / float(np.sum(d)), 1e-12)
    H1 = JtJ + mu * H2
    x = np.clip(np.zeros(n), lo, hi)
    best = None
    for _ in range(PROX_ITERATIONS):
        x_new, found = solve(H1, -(J.T @ xdot) - mu * d * x, G, h, lo, hi, None, None)
        if not found:
            break
        step = float(np.linalg.norm(x_new - x))
        x, best = x_new, x_new
        if step <= 1e-13 * (1.0 + float(np.linalg.norm(x))):
            break
    if best is None:
        return np.zeros(n), False, False
    y = J @ best
    x2, found = solve(H2, f2, G, h, lo, hi, J, y)
    err1 = float(np.linalg.norm(y - xdot))
    if found and float(np.linalg.norm(J @ x2 - xdot)) <= err1 + tol:
        return x2, False, True
    return best, False, True
