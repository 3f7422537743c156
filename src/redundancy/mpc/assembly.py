r"""The compiled assembly of the condensed horizon QP (:class:`~.formulation.HorizonQP`).

:meth:`HorizonQP.build <redundancy.mpc.formulation.HorizonQP.build>` evaluates the limits at
the horizon's nodes through their public, batched methods, then hands the node-wise values
to these functions, which form the QP in one pass each, without temporaries:

* :func:`tracking_cost`: the linearised tool-point rows ``M z + c`` and the cost ``H``, ``f``
  (the module docstring of :mod:`.formulation`);
* :func:`node_bounds`: the compiled box limits at every node (the other limits are
  evaluated through their methods);
* :func:`merge_bounds`: the tightest velocity-level box bound of every variable, scaled;
* :func:`position_rows`: the rows of the position-level box limits, their bounds linearised
  about the nodes with the forward-difference sensitivity;
* :func:`node_rows`: the rows of a general row limit, each on one node's variables
  (:func:`packed_node_rows`: of the compiled ones, evaluated in the same call);
* :func:`absent_as_infinite`: the QP's stand-ins for absent bounds as infinities, for the
  solver layer;
* :func:`commanded_at_bound`: whether a solution has a limit at its bound on the commanded
  interval (the MPC's status).

Each writes into arrays the caller allocates and returns the number of rows written; with
``presolve`` the rows that no ``z`` inside the simple bounds can reach are left out (exact).
They are the only implementation: without numba they run as the same Python.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .._linalg import dot
from ..limits.compiled import box_bounds, row_count, row_values

__all__ = [
    "absent_as_infinite",
    "actual_position_rows",
    "commanded_at_bound",
    "merge_bounds",
    "node_bounds",
    "node_rows",
    "packed_node_rows",
    "position_rows",
    "tracking_cost",
]


@njit
def node_bounds(
    kinds: np.ndarray,
    offsets: np.ndarray,
    params: np.ndarray,
    Q: np.ndarray,
    levers: np.ndarray,
    steps: np.ndarray,
    out: np.ndarray,
) -> None:
    """The bounds of compiled box limits at configurations ``Q (B, n)``, in one call.

    Limit ``l`` has kind ``kinds[l]`` and parameters ``params[offsets[l]:offsets[l + 1]]``
    (:mod:`redundancy.limits.compiled`); ``levers (B, n)`` and ``steps (B,)`` go with the
    configurations. ``out (L, 2, B, n)`` receives the upper bounds in ``out[l, 0]`` and the
    lower ones in ``out[l, 1]``.
    """
    for limit in range(kinds.shape[0]):
        p = params[offsets[limit] : offsets[limit + 1]]
        for row in range(Q.shape[0]):
            box_bounds(
                kinds[limit], p, Q[row], levers[row], steps[row], out[limit, 1, row],
                out[limit, 0, row],
            )


@njit
def tracking_cost(
    points: np.ndarray,
    jac: np.ndarray,
    q0: np.ndarray,
    qbar: np.ndarray,
    targets: np.ndarray,
    scale: np.ndarray,
    lower: np.ndarray,
    w2: np.ndarray,
    H0: np.ndarray,
    posture_map: np.ndarray,
    posture_offset: np.ndarray,
    smoothness: float,
    z_prev: np.ndarray,
    H: np.ndarray,
    f: np.ndarray,
    M: np.ndarray,
    c: np.ndarray,
) -> None:
    r"""The tracking rows and the cost of the horizon QP, into ``H``, ``f``, ``M``, ``c``.

    With the tool points ``points (N, 2)`` and Jacobians ``jac (N, 2, n)`` at the nodes
    ``qbar[1:]`` of ``qbar (N + 1, n)``, the speed scale ``scale (n,)`` and the interval
    matrix ``lower (N, N)`` (``lower[k, r] = d_r`` for ``r <= k``):

    .. math::

        M_{(k,a),(r,j)} = J_{k,a j} V_j \,\mathrm{lower}_{k r}, \quad
        c_{k,a} = p_{k,a} + \textstyle\sum_j J_{k,aj}(q_{0,j} - \bar q_{k+1,j}) - p^*_{k,a},

        H = H_0 + M^T W M, \qquad f = M^T W c \quad (W = \mathrm{diag}(w2)).

    ``H0`` holds the constant terms (effort, smoothness, posture); their linear parts are
    added to ``f``: the posture's, affine in the measured joints, as
    ``posture_map (nN, n) @ q0 - posture_offset (nN,)``, and the smoothness term's on the
    first interval, ``-smoothness * z_prev (n,)`` (``z_prev`` the last scaled command).
    """
    N, n = jac.shape[0], jac.shape[2]
    nN = n * N
    M[:, :] = 0.0
    for k in range(N):
        for a in range(2):
            row = 2 * k + a
            value = points[k, a] - targets[k, a]
            for j in range(n):
                value += jac[k, a, j] * (q0[j] - qbar[k + 1, j])
            c[row] = value
            for r in range(k + 1):
                d = lower[k, r]
                for j in range(n):
                    M[row, r * n + j] = jac[k, a, j] * scale[j] * d
    rows = 2 * N
    for p in range(nN):
        total = 0.0
        for row in range(rows):
            total += M[row, p] * w2[row] * c[row]
        for j in range(n):
            total += posture_map[p, j] * q0[j]
        f[p] = total - posture_offset[p]
        if p < n:
            f[p] -= smoothness * z_prev[p]
        for s in range(p, nN):
            value = 0.0
            for row in range(rows):
                value += M[row, p] * w2[row] * M[row, s]
            H[p, s] = H0[p, s] + value
            H[s, p] = H[p, s]


@njit
def merge_bounds(
    lo: np.ndarray,
    hi: np.ndarray,
    scale: np.ndarray,
    infinity: float,
    lb: np.ndarray,
    ub: np.ndarray,
    owner: np.ndarray,
) -> None:
    """The tightest of the box bounds ``lo``, ``hi`` ``(L, nN)`` in the scaled variables.

    ``lb = max_l lo / scale``, ``ub = max(min_l hi / scale, lb)``, each clipped to
    ``+-infinity``; ``owner (2, nN)`` receives the limit setting each (the first on a tie).
    """
    L, nN = lo.shape
    for p in range(nN):
        low, high = lo[0, p], hi[0, p]
        low_owner, high_owner = 0, 0
        for limit in range(1, L):
            if lo[limit, p] > low:
                low, low_owner = lo[limit, p], limit
            if hi[limit, p] < high:
                high, high_owner = hi[limit, p], limit
        low = max(low / scale[p], -infinity)
        high = min(high / scale[p], infinity)
        lb[p] = low
        ub[p] = max(high, low)
        owner[0, p] = low_owner
        owner[1, p] = high_owner


@njit
def position_rows(
    values: np.ndarray,
    q0: np.ndarray,
    lin: np.ndarray,
    TV: np.ndarray,
    scale: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    step: float,
    infinity: float,
    presolve: bool,
    A: np.ndarray,
    b: np.ndarray,
    limit_of: np.ndarray,
    node_of: np.ndarray,
    index_of: np.ndarray,
    key_of: np.ndarray,
) -> int:
    r"""Rows of the position-level box limits, upper then lower side of each; returns the count.

    ``values (L, 2, 2, nN)`` are each limit's bounds (side 0 the upper, 1 the lower) at the
    nodes ``lin (N, n)`` (copy 0) and at the nodes with every joint moved by ``step`` (copy
    1), for each node's interval. With ``s`` the sensitivity of the bound ``hi`` of variable
    ``p`` and ``T_p`` the row of ``TV (nN, nN)`` giving node ``p``'s position from ``z``:

    .. math::

        V_p z_p - s\,T_p z \le hi + s\,(q_0 - \bar q)_p, \qquad
        s\,T_p z - V_p z_p \le -lo - s\,(q_0 - \bar q)_p,

    (``T_p`` is zero at ``p``: a node's position does not depend on its own interval). A
    bound that is not finite, or whose sensitivity is not, gives a row at ``+infinity``.
    Row ``m`` is written to ``A[m]``, ``b[m]`` with its limit in ``limit_of[m]``, its
    variable's node and joint in ``node_of[m]``, ``index_of[m]``, and in ``key_of[m]`` its
    identity ``(2 limit + side) nN + p``, the same whichever rows are kept (it carries a
    solver's warm start over a presolve, :attr:`~redundancy.backends.QPProblem.row_keys`).

    With ``presolve`` two kinds of rows are left out, both exactly (the set of ``z`` within
    ``lb, ub`` that satisfy the rows is unchanged):

    * a row no ``z`` within ``lb, ub`` can reach (``TV >= 0``, so its reach is closed-form);
    * a row implied by another limit's row on the same side and variable. Two such rows
      differ only in their coefficient ``c`` of ``T_p`` and their right-hand side ``r``; row
      ``a`` implies row ``b`` within the bounds when ``max (c_b - c_a) T_p z <= r_b - r_a``
      there (the same closed-form reach), asked with a margin for round-off. The test is
      transitive and no two rows pass it both ways, so dropping every row implied by
      another leaves rows that imply all the dropped ones.
    """
    L, nN = values.shape[0], values.shape[3]
    n = lin.shape[1]
    coefs = np.empty((L, 2, nN))
    rhss = np.empty((L, 2, nN))
    keep = np.ones((L, 2, nN), dtype=np.bool_)
    half = np.zeros(nN)  # reach of T_p z over the bounds: half-width and mid-point terms
    mid = np.zeros(nN)
    if presolve:
        for p in range(nN):
            for s in range(nN):
                half[p] += TV[p, s] * (0.5 * (ub[s] - lb[s]))
                mid[p] += TV[p, s] * (0.5 * (ub[s] + lb[s]))
    for limit in range(L):
        for side in range(2):
            sign = 1.0 if side == 0 else -1.0
            for p in range(nN):
                bound = values[limit, side, 0, p]
                sens = (values[limit, side, 1, p] - bound) / step
                if not (math.isfinite(bound) and math.isfinite(sens)):
                    bound, sens = sign * infinity, 0.0
                coef = -sign * sens  # multiplies the row TV_p
                dq = q0[p % n] - lin[p // n, p % n]
                rhs = sign * bound - coef * dq
                coefs[limit, side, p] = coef
                rhss[limit, side, p] = rhs
                if presolve:
                    corner = scale[p] * ub[p] if side == 0 else -scale[p] * lb[p]
                    reach = corner + abs(coef) * half[p] + coef * mid[p]
                    if not rhs < reach + 1e-9 * (1.0 + abs(rhs)):
                        keep[limit, side, p] = False
    if presolve and L > 1:
        for side in range(2):
            for p in range(nN):
                for i in range(L):
                    if not keep[i, side, p]:
                        continue
                    for j in range(L):
                        if j != i and _implies(coefs, rhss, half, mid, j, i, side, p):
                            keep[i, side, p] = False
                            break
    m = 0
    for limit in range(L):
        for side in range(2):
            sign = 1.0 if side == 0 else -1.0
            for p in range(nN):
                if not keep[limit, side, p]:
                    continue
                coef = coefs[limit, side, p]
                for s in range(nN):
                    A[m, s] = coef * TV[p, s]
                A[m, p] = sign * scale[p]
                b[m] = rhss[limit, side, p]
                limit_of[m] = limit
                node_of[m] = p // n
                index_of[m] = p % n
                key_of[m] = (2 * limit + side) * nN + p
                m += 1
    return m


@njit
def _implies(
    coefs: np.ndarray,
    rhss: np.ndarray,
    half: np.ndarray,
    mid: np.ndarray,
    a: int,
    b: int,
    side: int,
    p: int,
) -> bool:
    """Whether limit ``a``'s row implies limit ``b``'s within the bounds.

    Both rows are on the same side and variable ``p`` (:func:`position_rows`); the margin
    must exceed a round-off allowance.
    """
    delta = coefs[b, side, p] - coefs[a, side, p]
    gap = rhss[b, side, p] - rhss[a, side, p]
    return abs(delta) * half[p] + delta * mid[p] <= gap - 1e-12 * (1.0 + abs(rhss[b, side, p]))


@njit
def node_rows(
    G: np.ndarray,
    h: np.ndarray,
    scale: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    infinity: float,
    presolve: bool,
    start: int,
    key_start: int,
    A: np.ndarray,
    b: np.ndarray,
    node_of: np.ndarray,
    index_of: np.ndarray,
    key_of: np.ndarray,
) -> int:
    """Rows ``G_r V u_r <= h_r`` of a row limit at each node ``r``; returns the next free row.

    ``G (N, k, n)``, ``h (N, k)`` are the limit's rows at each node for its interval. Row
    ``(r, j)`` is written at ``start`` onwards, node-major, on node ``r``'s variables only,
    with the identity ``key_start + r k + j`` in ``key_of`` (:func:`position_rows`); ``h``
    is clipped to ``infinity``. With ``presolve`` a row no ``z`` within ``lb, ub`` can reach
    is left out.
    """
    N, k, _ = G.shape
    m = start
    for r in range(N):
        for j in range(k):
            m = _node_row(
                G[r, j], h[r, j], r, j, key_start + r * k + j, scale, lb, ub, infinity,
                presolve, m, A, b, node_of, index_of, key_of,
            )
    return m


@njit
def packed_node_rows(
    kinds: np.ndarray,
    offsets: np.ndarray,
    params: np.ndarray,
    Q: np.ndarray,
    levers: np.ndarray,
    steps: np.ndarray,
    scale: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    infinity: float,
    presolve: bool,
    start: int,
    key_start: int,
    label_start: int,
    A: np.ndarray,
    b: np.ndarray,
    limit_of: np.ndarray,
    node_of: np.ndarray,
    index_of: np.ndarray,
    key_of: np.ndarray,
) -> tuple[int, int]:
    """:func:`node_rows` of compiled row limits, their rows evaluated here, in one call.

    Limit ``l`` (kind ``kinds[l]``, parameters ``params[offsets[l]:offsets[l + 1]]``, the
    layout of :class:`~redundancy.limits.compiled.PackedLimits`) is evaluated at the nodes
    ``Q (B, n)`` with levers ``levers`` and steps ``steps (B,)``
    (:func:`~redundancy.limits.compiled.row_values`) and written as :func:`node_rows`
    does, with ``label_start + l`` in ``limit_of``; the keys run on from ``key_start``, each
    limit taking ``B k`` of them. Returns the next free row and the next key.
    """
    n = Q.shape[1]
    m, key = start, key_start
    for limit in range(kinds.shape[0]):
        p = params[offsets[limit] : offsets[limit + 1]]
        k = row_count(kinds[limit], p, n)
        G = np.empty((k, n))
        h = np.empty(k)
        for r in range(Q.shape[0]):
            G[:, :] = 0.0
            row_values(kinds[limit], p, Q[r], levers[r], steps[r], G, h)
            for j in range(k):
                written = _node_row(
                    G[j], h[j], r, j, key + r * k + j, scale, lb, ub, infinity, presolve, m,
                    A, b, node_of, index_of, key_of,
                )
                if written > m:
                    limit_of[m] = label_start + limit
                m = written
        key += Q.shape[0] * k
    return m, key


@njit
def _node_row(
    g: np.ndarray,
    h: float,
    r: int,
    j: int,
    key: int,
    scale: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    infinity: float,
    presolve: bool,
    m: int,
    A: np.ndarray,
    b: np.ndarray,
    node_of: np.ndarray,
    index_of: np.ndarray,
    key_of: np.ndarray,
) -> int:
    """Row ``j`` of node ``r`` (``g (n,)``, ``h``) written at ``m``; returns the next free row.

    The row is left out when the presolve drops it (:func:`node_rows`).
    """
    n = g.shape[0]
    rhs = min(h, infinity)
    if presolve:
        reach = 0.0
        for i in range(n):
            coef = g[i] * scale[i]
            p = r * n + i
            reach += abs(coef) * (0.5 * (ub[p] - lb[p])) + coef * (0.5 * (ub[p] + lb[p]))
        if not rhs < reach + 1e-9 * (1.0 + abs(rhs)):
            return m
    A[m, :] = 0.0
    for i in range(n):
        A[m, r * n + i] = g[i] * scale[i]
    b[m] = rhs
    node_of[m] = r
    index_of[m] = j
    key_of[m] = key
    return m + 1


@njit
def actual_position_rows(
    values: np.ndarray,
    lin: np.ndarray,
    start: np.ndarray,
    mean: np.ndarray,
    start_z: np.ndarray,
    mean_z: np.ndarray,
    step: float,
    infinity: float,
    A: np.ndarray,
    b: np.ndarray,
) -> None:
    r"""The position-level limits on the predicted actual motion at the check points.

    For the machine-aware MPC (:class:`~redundancy.mpc.servo.ServoHorizonQP`):
    ``values (L, 2, 2, P, n)`` are the limits' bounds (side 0 upper, 1 lower) at the points'
    linearisation ``lin (P, n)`` (copy 0) and moved by ``step`` (copy 1), for a step of each
    point's offset. Per side, point and joint the tightest limit at ``lin`` (the first on a
    tie; its bound and slope ``s``) gives, with the actual interval start ``y_k = start +
    start_z z`` and mean speed ``\bar v = mean + mean_z z`` (affine in ``z``),

    .. math::

        \pm\left(\bar v - s\,(y_k - \bar y)\right) \le \pm\,bound ,

    written as row ``(side, point, joint)`` of ``A (2 P n, nz)``, ``b`` (clipped to
    ``infinity``; ``+infinity`` with no finite bound).
    """
    L, P, n = values.shape[0], lin.shape[0], lin.shape[1]
    nz = start_z.shape[2]
    row = 0
    for side in range(2):
        sign = 1.0 if side == 0 else -1.0
        for p in range(P):
            for j in range(n):
                rhs, slope = infinity, 0.0
                for limit in range(L):
                    bound = values[limit, side, 0, p, j]
                    sens = (values[limit, side, 1, p, j] - bound) / step
                    if math.isfinite(bound) and math.isfinite(sens) and sign * bound < rhs:
                        rhs, slope = sign * bound, sens
                for s in range(nz):
                    A[row, s] = sign * (mean_z[p, j, s] - slope * start_z[p, j, s])
                value = rhs - sign * (mean[p, j] - slope * (start[p, j] - lin[p, j]))
                b[row] = min(value, infinity)
                row += 1


@njit
def commanded_at_bound(
    A: np.ndarray,
    b: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    z: np.ndarray,
    row_node: np.ndarray,
    n: int,
    bounds: bool,
    tolerance: float,
) -> bool:
    """Whether a limit of the commanded interval is at its bound at the solution ``z``.

    That is: a row of node 0 (``row_node == 0``), or with ``bounds`` a simple bound of its
    ``n`` variables, has a margin (``b - A z``, ``z - lb``, ``ub - z``) at most ``tolerance``.
    """
    for r in range(A.shape[0]):
        if row_node[r] == 0 and b[r] - dot(A[r], z) <= tolerance:
            return True
    if bounds:
        for i in range(n):
            if z[i] - lb[i] <= tolerance or ub[i] - z[i] <= tolerance:
                return True
    return False


@njit
def absent_as_infinite(
    h: np.ndarray, lb: np.ndarray, ub: np.ndarray, infinity: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Copies of ``h``, ``lb``, ``ub`` with the stand-ins of absent bounds as infinities.

    A right-hand side or bound at (or beyond) ``+-infinity`` becomes ``+-inf``.
    """
    h_out, lb_out, ub_out = h.copy(), lb.copy(), ub.copy()
    for r in range(h.shape[0]):
        if h[r] >= infinity:
            h_out[r] = math.inf
    for i in range(lb.shape[0]):
        if lb[i] <= -infinity:
            lb_out[i] = -math.inf
        if ub[i] >= infinity:
            ub_out[i] = math.inf
    return h_out, lb_out, ub_out
