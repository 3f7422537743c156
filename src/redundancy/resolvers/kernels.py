r"""Every resolution method, once: build the problem, solve it, judge it; single and batched.

:func:`step` is the whole of one resolution step of any method, for any arm or plain
Jacobian: :func:`prepare` forms the Jacobian, the cylinder levers, the merged limit bounds and
rows (:func:`redundancy.limits.compiled.evaluate`), the scaled task and the secondary velocity;
then the method's own part runs (:mod:`.classic`, :mod:`.condition`, :mod:`.lexicographic`, or
the damped least-squares QP below); :func:`status_of` judges the answer. :func:`step_batch` is
a loop over :func:`solve_step`. Everything here is written for :func:`redundancy._jit.njit`:
the default backend runs :data:`step_compiled`; another backend runs the same :func:`step`
interpreted (the drivers that solve QPs are :func:`redundancy._jit.dual`; the rest stays
compiled), its solves going through that backend's workspace.

The resolver's constant data travel as one tuple (``spec``, built by
:class:`~redundancy.resolvers.resolver.Resolver`):

``(revolute, lengths, geometry, kinds, offsets, params, weights, mid, box_lo, box_hi, vmax,
options)``

* ``revolute``, ``lengths``: the arm (empty for a plain Jacobian task);
* ``geometry``: cylinder geometry for the levers (``(0, 5)`` without cylinders);
* ``kinds``, ``offsets``, ``params``: the compiled limits (:mod:`redundancy.limits.compiled`);
* ``weights``: the joint weighting ``W`` (diagonal); ``mid``: the joint-box centre;
* ``box_lo``, ``box_hi``: the position box (joint and stroke limits intersected);
* ``vmax``: the static speed limits (for the task scaling of :data:`TASK_SCALE_CAP`);
* ``options``: the method's scalar options, indexed by the ``O_*`` constants.

qp-dls is damped least squares with hard limits (eq. 3.32-3.33):

.. math::

    \min_x \tfrac12 \rho \|J x - \dot x^*\|^2 + \tfrac12 \lambda^2 \|x - x_s\|_W^2
    \quad\text{s.t.}\quad lb \le x \le ub,\; G x \le h ;

qp-pinv and qp-condition are task-exact (:mod:`.lexicographic`) with ``D = W`` and with the
condition weights of :func:`condition_weights` respectively.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import dual, njit
from .._linalg import dot, residual_norm
from ..actuators import cylinder_levers
from ..arm import tool_jacobian, tool_point
from ..backends.bridge import qp_scratch_size, qp_solve
from ..backends.problem import TOLERANCES
from ..limits.compiled import evaluate, row_capacity
from .classic import adaptive_damping, damped_least_squares, pseudo_inverse
from .condition import condition_faithful, condition_step
from .lexicographic import lexicographic, lexicographic_scratch_size

__all__ = [
    "FAILED",
    "LIMITED",
    "MET",
    "TASK_RELAXED",
    "TASK_SCALE_CAP",
    "active_entries",
    "condition_weights",
    "prepare",
    "qp_terms",
    "no_extra",
    "out_buffer",
    "pack",
    "row_capacity",
    "scratch_size",
    "solve_step",
    "status_of",
    "step",
    "step_batch",
    "step_compiled",
    "unpack",
]

MET, LIMITED, TASK_RELAXED, FAILED = 0, 1, 2, 3
"""Status codes (:class:`~redundancy.resolvers.result.Status` in the same order)."""

PINV, DLS, CONDITION, QP_PINV, QP_DLS, QP_CONDITION = 0, 1, 2, 3, 4, 5
"""Method codes (:data:`redundancy.resolvers.registry.METHODS` order)."""

(
    O_METHOD,
    O_TASK_WEIGHT,
    O_DAMPING,
    O_ADAPTIVE,
    O_THRESHOLD,
    O_RCOND,
    O_TASK_TOLERANCE,
    O_AVOIDANCE,
    O_MANIPULABILITY,
    O_REDUNDANT_WEIGHT,
    O_REDUNDANT_JOINT,
    O_INFLUENCE,
    O_FAITHFUL,
    O_MAX_ITER,
) = range(14)
OPTION_COUNT = 14

TASK_SCALE_CAP = 10.0
"""Task velocities faster than this many times the joints' reach (``sum_i |J_ri| v_i`` per task
row, at the speed limits) are first scaled down along their direction, as in Drake's DiffIK.
Such a task is unreachable anyway and the answer hardly changes, but the QP stays well
conditioned (a 1e6 m/s request otherwise costs round-off in the limit rows)."""

ABSOLUTE_TOLERANCE = 1e-9
"""Added to ``task_tolerance * ||xdot||`` when judging the residual [m/s]."""

_DUAL = TOLERANCES.dual
_GRADIENT_STEP = 1e-6
"""Central-difference step of the manipulability gradient [rad, m]."""


@njit
def scratch_size(n: int, m: int, k: int) -> tuple[int, int]:
    """Floats and integers of scratch one :func:`solve_step` needs with ``k`` rows.

    A step allocates nothing else on the QP methods' path: at these sizes an allocation costs
    about as much as an active-set iteration.
    """
    lex_floats, lex_ints = lexicographic_scratch_size(n, m, k)
    qp_floats, qp_ints = qp_scratch_size(n, 0, k)
    own = 4 * n + m + n * n + 2 * n
    return own + max(lex_floats, qp_floats), max(lex_ints, qp_ints)


@njit
def _norm(v: np.ndarray) -> float:
    s = 0.0
    for i in range(v.shape[0]):
        s += v[i] * v[i]
    return math.sqrt(s)


@njit
def _manipulability(revolute: np.ndarray, lengths: np.ndarray, q: np.ndarray) -> float:
    J = np.empty((2, q.shape[0]))
    tool_jacobian(revolute, lengths, q, J)
    a, b, c = dot(J[0], J[0]), dot(J[0], J[1]), dot(J[1], J[1])
    return math.sqrt(max(a * c - b * b, 0.0))


@njit
def condition_weights(
    weights: np.ndarray, q: np.ndarray, box_lo: np.ndarray, box_hi: np.ndarray,
    redundant: int, strength: float, influence: float, out: np.ndarray,
) -> np.ndarray:
    r"""The weights ``D`` of qp-condition at ``q``: the intent of App. A.6 as a weighting.

    With ``p_i = clip(1 - d_i / (influence\, span_i), 0, 1)`` the proximity of joint ``i`` to
    its nearer limit (``d_i`` the distance), each other joint's weight grows as
    ``W_i (1 + strength p_i^2)`` and the redundant joint's shrinks from
    ``W_r (1 + strength)`` to ``W_r`` as the worst proximity goes to one: the redundant joint
    stays still until another joint nears a limit, then takes the motion over. Written into
    ``out`` (and returned).
    """
    n = q.shape[0]
    d = out
    for i in range(n):
        d[i] = weights[i]
    worst = 0.0
    for i in range(n):
        if i == redundant:
            continue
        span = box_hi[i] - box_lo[i]
        dist = min(q[i] - box_lo[i], box_hi[i] - q[i])
        p = max(0.0, 1.0 - dist / (influence * span)) if span > 0.0 else 1.0
        p = min(p, 1.0)
        d[i] *= 1.0 + strength * p * p
        worst = max(worst, p)
    d[redundant] *= 1.0 + strength * (1.0 - worst) ** 2
    return d


@njit
def prepare(
    spec: tuple,
    q: np.ndarray,
    xdot: np.ndarray,
    dt: float,
    extra: np.ndarray,
    J: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    owner: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    row_owner: np.ndarray,
    work: np.ndarray,
) -> tuple:
    """Everything a step needs at ``q``, written into the given arrays; returns ``(u, xs, k)``.

    Fills the task Jacobian ``J`` (the arm's, or the one in ``extra``), the merged velocity
    bounds ``lo``, ``hi`` with the limit owning each side in ``owner`` (lower sides first, then
    upper; ``-1`` where none), and the first ``k`` rows of ``G``, ``h`` with their limits in
    ``row_owner``. ``extra`` is the packed input of :func:`no_extra`: a given Jacobian and the
    bounds and rows of the limits written in Python (their owners numbered after the compiled
    limits). Returns the task ``u`` after the reach scaling, the secondary velocity ``xs`` (views
    of ``work``, which needs ``4 n + m`` floats) and the number of rows.
    """
    revolute, lengths, geometry, kinds, offsets, params, weights, mid, box_lo, box_hi, vmax, o = (
        spec
    )
    n = q.shape[0]
    m = xdot.shape[0]
    # extra = [use_given, k_extra, J (m n), lo (n), hi (n), owner (2 n), G (k n), h (k), owners (k)]
    k_extra = int(extra[1])
    if extra[0] > 0.5 or revolute.shape[0] == 0:
        for r in range(m):
            for i in range(n):
                J[r, i] = extra[2 + r * n + i]
    else:
        tool_jacobian(revolute, lengths, q, J)
    e = 2 + m * n
    for i in range(n):
        lo[i] = extra[e + i]
        hi[i] = extra[e + n + i]
        owner[i] = extra[e + 2 * n + i]
        owner[n + i] = extra[e + 3 * n + i]
    lever = work[:n]
    u = work[n : n + m]
    xs = work[n + m : 2 * n + m]
    if geometry.shape[0] == n:
        cylinder_levers(geometry, q, lever)
    else:
        lever[:] = 1.0
    k = evaluate(kinds, offsets, params, q, lever, dt, lo, hi, owner[:n], owner[n:], G, h,
                 row_owner, work[2 * n + m : 4 * n + m])
    e += 4 * n
    for j in range(k_extra):
        for i in range(n):
            G[k + j, i] = extra[e + j * n + i]
        h[k + j] = extra[e + k_extra * n + j]
        row_owner[k + j] = extra[e + k_extra * (n + 1) + j]
    k += k_extra
    # Task scaling: a task far beyond the joints' reach is scaled along its direction.
    for r in range(m):
        u[r] = xdot[r]
    finite = True
    for i in range(n):
        if not math.isfinite(vmax[i]):
            finite = False
    if finite:
        reach = 0.0
        for r in range(m):
            s = 0.0
            for i in range(n):
                s += abs(J[r, i]) * vmax[i]
            reach += s * s
        cap = TASK_SCALE_CAP * math.sqrt(reach)
        speed = _norm(xdot)
        if speed > cap > 0.0:
            for r in range(m):
                u[r] = xdot[r] * (cap / speed)
    xs[:] = 0.0
    if o[O_AVOIDANCE] > 0.0:
        for i in range(n):
            xs[i] = -o[O_AVOIDANCE] * (q[i] - mid[i])
    if o[O_MANIPULABILITY] > 0.0 and revolute.shape[0] == n:
        for i in range(n):
            qp = q.copy()
            qm = q.copy()
            qp[i] += _GRADIENT_STEP
            qm[i] -= _GRADIENT_STEP
            grad = (_manipulability(revolute, lengths, qp) - _manipulability(revolute, lengths, qm))
            xs[i] += o[O_MANIPULABILITY] * grad / (2.0 * _GRADIENT_STEP) / weights[i]
    return u, xs, k


@njit
def qp_terms(
    spec: tuple, q: np.ndarray, J: np.ndarray, u: np.ndarray, xs: np.ndarray, work: np.ndarray
) -> tuple:
    """The QP cost of a QP method: ``(H, f, D, exact)``, views of ``work`` (``n^2 + 2 n``).

    ``exact`` is True for the task-exact methods (then ``H = D``, ``f = -D x_s`` is level 2 of
    :mod:`.lexicographic`, whose equality rows are ``J x = u``); for qp-dls
    ``H = rho J^T J + lambda^2 W`` and ``f = -rho J^T u - lambda^2 W x_s``.
    """
    weights, box_lo, box_hi, o = spec[6], spec[8], spec[9], spec[11]
    method = int(o[O_METHOD])
    n = q.shape[0]
    H = work[: n * n].reshape((n, n))
    f = work[n * n : n * n + n]
    D = work[n * n + n : n * n + 2 * n]
    if method == QP_CONDITION:
        condition_weights(
            weights, q, box_lo, box_hi, int(o[O_REDUNDANT_JOINT]), o[O_REDUNDANT_WEIGHT],
            o[O_INFLUENCE], D,
        )
    elif method == QP_DLS:
        for i in range(n):
            D[i] = weights[i] * (o[O_DAMPING] * o[O_DAMPING])
    else:
        for i in range(n):
            D[i] = weights[i]
    exact = method != QP_DLS
    rho = o[O_TASK_WEIGHT] if not exact else 0.0
    for i in range(n):
        g = 0.0
        for r in range(J.shape[0]):
            g += J[r, i] * u[r]
        for j in range(i, n):
            s = 0.0
            if not exact:
                for r in range(J.shape[0]):
                    s += J[r, i] * J[r, j]
            H[i, j] = rho * s
            H[j, i] = rho * s
        H[i, i] += D[i]
        f[i] = -rho * g - D[i] * xs[i]
    return H, f, D, exact


@njit
def status_of(met: bool, active: bool, found: bool) -> int:
    """The status of a step: the one rule for every method.

    FAILED without an answer; TASK_RELAXED when the task is not met; else LIMITED with a limit
    active, MET without.
    """
    if not found:
        return FAILED
    if not met:
        return TASK_RELAXED
    return LIMITED if active else MET


@njit
def _met_by_residual(residual: float, xdot: np.ndarray, tolerance: float) -> bool:
    return residual <= tolerance * _norm(xdot) + ABSOLUTE_TOLERANCE


@dual
def solve_step(
    workspace: object,
    spec: tuple,
    q: np.ndarray,
    xdot: np.ndarray,
    dt: float,
    extra: np.ndarray,
    warm: np.ndarray,
    J: np.ndarray,
    x: np.ndarray,
    z_box: np.ndarray,
    z: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    owner: np.ndarray,
    G: np.ndarray,
    h: np.ndarray,
    row_owner: np.ndarray,
    work: np.ndarray,
    iwork: np.ndarray,
) -> tuple:
    """One resolution step of the method in ``spec`` (module docstring), into the given arrays.

    ``J``, ``lo`` ... ``row_owner`` are filled as by :func:`prepare`; ``x`` gets the joint
    velocity (zero when FAILED), ``z_box`` and ``z`` the multipliers of the bounds (> 0 upper,
    < 0 lower) and of the rows. ``work`` and ``iwork`` are scratch of :func:`scratch_size`.

    Returns:
        ``(status, residual, iterations, k, active)``: status code, task residual
        ``||J x - xdot||`` [m/s] (for condition, the tool-point miss of the step over ``dt``),
        solver iterations, the number of rows and the active constraints (the next warm start).
    """
    o = spec[11]
    method = int(o[O_METHOD])
    n = q.shape[0]
    m = xdot.shape[0]
    u, xs, k = prepare(spec, q, xdot, dt, extra, J, lo, hi, owner, G, h, row_owner, work)
    terms = work[4 * n + m : 4 * n + m + n * n + 2 * n]
    rest = work[4 * n + m + n * n + 2 * n :]
    for i in range(n):
        x[i] = 0.0
        z_box[i] = 0.0
    for j in range(k):
        z[j] = 0.0
    none = iwork[:0]
    tolerance = o[O_TASK_TOLERANCE]
    if method == PINV or method == DLS:
        scale = 1.0 / np.sqrt(spec[6])
        if method == PINV:
            v = pseudo_inverse(J, u, scale, o[O_RCOND])
        else:
            lam = adaptive_damping(J * scale, o[O_DAMPING], int(o[O_ADAPTIVE]), o[O_THRESHOLD])
            v = damped_least_squares(J, u, lam, scale)
        for i in range(n):
            if not math.isfinite(v[i]):
                return FAILED, _norm(xdot), 0, k, none
        for i in range(n):
            x[i] = v[i]
        residual = residual_norm(J, x, xdot)
        status = status_of(_met_by_residual(residual, xdot, tolerance), False, True)
        return status, residual, 0, k, none
    if method == CONDITION:
        revolute, lengths, box_lo, box_hi = spec[0], spec[1], spec[8], spec[9]
        p = np.empty(2)
        tool_point(revolute, lengths, q, p)
        tx = p[0] + xdot[0] * dt  # a position-level method: the target itself, never scaled
        ty = p[1] + xdot[1] * dt
        l1 = lengths[0]
        l2 = lengths[1] + lengths[2]
        if o[O_FAITHFUL] > 0.5:
            q_next = condition_faithful(tx, ty, l1, l2, box_lo, box_hi)
        else:
            q_next = condition_step(tx, ty, q, l1, l2, box_lo, box_hi)
        hit = False
        for i in range(n):
            x[i] = (q_next[i] - q[i]) / dt
            # A joint outside its position box (after an overshoot or a disturbance) comes back
            # at the recovery speed of the limits, inside the speed limit, as in the QP methods;
            # inside the box the thesis algorithm's own step is kept.
            if q[i] < box_lo[i] or q[i] > box_hi[i]:
                if x[i] > hi[i]:
                    x[i] = hi[i]
                    hit = True
                elif x[i] < lo[i]:
                    x[i] = lo[i]
                    hit = True
        reached = np.empty(2)
        tool_point(revolute, lengths, q + x * dt, reached)
        residual = math.hypot(reached[0] - tx, reached[1] - ty) / dt
        for i in range(n):
            if min(q[i] + x[i] * dt - box_lo[i], box_hi[i] - q[i] - x[i] * dt) <= 1e-9:
                hit = True
        status = status_of(_met_by_residual(residual, xdot, tolerance), hit, True)
        return status, residual, 0, k, none
    for i in range(n):
        if lo[i] > hi[i]:  # contradictory limits: no velocity satisfies them
            return FAILED, _norm(xdot), 0, k, none
    H, f, D, exact = qp_terms(spec, q, J, u, xs, terms)
    max_iter = int(o[O_MAX_ITER])
    Gk = G[:k]
    hk = h[:k]
    zk = z[:k]
    if exact:
        met, code, iterations, active = lexicographic(
            workspace, J, u, D, xs, lo, hi, Gk, hk, warm, max_iter, x, z_box, zk, rest, iwork
        )
    else:
        code, iterations, active = qp_solve(
            workspace, H, f, lo, hi, Gk, hk, J[:0], u[:0], warm, max_iter, x, z_box, zk, rest,
            iwork,
        )
        met = True
    if code != 0:
        for i in range(n):
            x[i] = 0.0
            z_box[i] = 0.0
        for j in range(k):
            z[j] = 0.0
        return FAILED, _norm(xdot), iterations, k, none
    binding = False
    for i in range(n):  # remove round-off beyond a bound: q + x dt stays inside a position box
        x[i] = hi[i] if x[i] > hi[i] else (lo[i] if x[i] < lo[i] else x[i])
        if abs(z_box[i]) > _DUAL:
            binding = True
    for j in range(k):
        if z[j] > _DUAL:
            binding = True
    residual = residual_norm(J, x, xdot)
    if not exact:
        met = _met_by_residual(residual, xdot, tolerance)
    else:
        for r in range(m):  # a task beyond ten times the reach was scaled: not met
            if u[r] != xdot[r]:
                met = False
    return status_of(met, binding, True), residual, iterations, k, active


# ---------------------------------------------------------------------- packed data
# Crossing from Python into compiled code costs about half a microsecond per array argument,
# so the step's constant data, inputs and outputs cross as a few flat arrays. ``pack`` lays
# them out (one place), ``unpack`` and the ``OUT_*`` offsets read them back (one place).

HEADER = 12
"""Integer header of ``ints``: n, m, compiled limits L, their rows, then reserved."""
(
    OUT_STATUS,
    OUT_RESIDUAL,
    OUT_ITERATIONS,
    OUT_WARM_COUNT,
    OUT_ROWS,
    OUT_CAPACITY,
    OUT_ACTIVE_COUNT,
) = range(7)
OUT_HEADER = 7


def pack(
    n: int,
    m: int,
    revolute: np.ndarray,
    lengths: np.ndarray,
    geometry: np.ndarray,
    kinds: np.ndarray,
    param_offsets: np.ndarray,
    params: np.ndarray,
    weights: np.ndarray,
    mid: np.ndarray,
    box_lo: np.ndarray,
    box_hi: np.ndarray,
    vmax: np.ndarray,
    options: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Lay out a resolver's constant data as ``(data float64, ints int64)`` for :func:`step`.

    ``revolute``/``lengths`` may be empty (a plain Jacobian task) and ``geometry`` ``(0, 5)``
    (no cylinder levers); see the module docstring for the meaning of each part.
    """
    L = int(kinds.shape[0])
    ints = np.zeros(HEADER + L + L + 1, dtype=np.int64)
    ints[0], ints[1], ints[2] = n, m, L
    ints[3] = row_capacity(kinds, param_offsets, params, n)
    ints[4] = revolute.shape[0]
    ints[5] = geometry.shape[0]
    ints[6] = params.shape[0]
    ints[HEADER : HEADER + L] = kinds
    ints[HEADER + L :] = param_offsets
    parts = [
        np.zeros(n) if revolute.shape[0] == 0 else revolute,
        np.zeros(n) if lengths.shape[0] == 0 else lengths,
        np.zeros(5 * n) if geometry.shape[0] == 0 else geometry.ravel(),
        weights, mid, box_lo, box_hi, vmax, options, params,
    ]
    data = np.ascontiguousarray(np.concatenate([np.asarray(p, dtype=float) for p in parts]))
    return data, ints


def params_start(n: int) -> int:
    """Index in :func:`pack`'s ``data`` where the limits' parameters begin."""
    return 12 * n + OPTION_COUNT


@njit
def unpack(data: np.ndarray, ints: np.ndarray) -> tuple:
    """The ``spec`` tuple of :func:`solve_step` as views into ``data`` and ``ints``."""
    n, L = ints[0], ints[2]
    has_arm, has_geometry, P = ints[4], ints[5], ints[6]
    kinds = ints[HEADER : HEADER + L]
    offsets = ints[HEADER + L : HEADER + L + L + 1]
    revolute = data[0:n] if has_arm else data[0:0]
    lengths = data[n : 2 * n] if has_arm else data[0:0]
    geometry = data[2 * n : 7 * n].reshape((n, 5)) if has_geometry else np.zeros((0, 5))
    weights = data[7 * n : 8 * n]
    mid = data[8 * n : 9 * n]
    box_lo = data[9 * n : 10 * n]
    box_hi = data[10 * n : 11 * n]
    vmax = data[11 * n : 12 * n]
    options = data[12 * n : 12 * n + OPTION_COUNT]
    params = data[12 * n + OPTION_COUNT : 12 * n + OPTION_COUNT + P]
    return (revolute, lengths, geometry, kinds, offsets, params, weights, mid, box_lo, box_hi,
            vmax, options)


def extra_size(n: int, m: int, k: int) -> int:
    """Length of the ``extra`` input of :func:`step` with ``k`` Python-limit rows."""
    return 2 + m * n + 4 * n + k * (n + 2)


def no_extra(n: int, m: int, J: np.ndarray | None = None) -> np.ndarray:
    """The ``extra`` input with no Python limits (and the given Jacobian ``J``, if any).

    Layout: ``[use_given, k, J (m n), lo (n), hi (n), owners (2 n), G (k n), h (k),
    row owners (k)]``.
    """
    extra = np.zeros(extra_size(n, m, 0))
    if J is not None:
        extra[0] = 1.0
        extra[2 : 2 + m * n] = J.ravel()
    extra[2 + m * n : 2 + m * n + n] = -math.inf
    extra[2 + m * n + n : 2 + m * n + 2 * n] = math.inf
    extra[2 + m * n + 2 * n : 2 + m * n + 4 * n] = -1.0
    return extra


def out_size(n: int, m: int, capacity: int) -> int:
    """Length of the ``out`` buffer of :func:`step` for ``capacity`` rows."""
    warm = 2 * n + capacity
    return OUT_HEADER + m * n + 6 * n + capacity * (n + 3) + warm + 3 * warm


def out_buffer(n: int, m: int, capacity: int) -> np.ndarray:
    """A fresh ``out`` buffer of :func:`step` (no warm start yet)."""
    out = np.zeros(out_size(n, m, capacity))
    out[OUT_CAPACITY] = capacity
    return out


@njit
def out_views(out: np.ndarray, n: int, m: int) -> tuple:
    """Views of ``out``: ``(J, x, z_box, lo, hi, owner, z, h, row_owner, G, warm, active)``.

    ``owner`` holds the lower sides' owners, then the upper sides'; owners are limit indices
    (``-1`` none) stored as floats. ``active`` ``(2 n + K, 3)`` holds the last step's active
    limits (:func:`active_entries`; ``out[OUT_ACTIVE_COUNT]`` of them).
    """
    K = int(out[OUT_CAPACITY])
    o = OUT_HEADER
    J = out[o : o + m * n].reshape((m, n))
    o += m * n
    x = out[o : o + n]
    z_box = out[o + n : o + 2 * n]
    lo = out[o + 2 * n : o + 3 * n]
    hi = out[o + 3 * n : o + 4 * n]
    owner = out[o + 4 * n : o + 6 * n]
    o += 6 * n
    z = out[o : o + K]
    h = out[o + K : o + 2 * K]
    row_owner = out[o + 2 * K : o + 3 * K]
    G = out[o + 3 * K : o + 3 * K + K * n].reshape((K, n))
    o += 3 * K + K * n
    warm = out[o : o + 2 * n + K]
    o += 2 * n + K
    active = out[o : o + 3 * (2 * n + K)].reshape((2 * n + K, 3))
    return J, x, z_box, lo, hi, owner, z, h, row_owner, G, warm, active


def step(
    workspace: object, data: np.ndarray, ints: np.ndarray, q: np.ndarray, xdot: np.ndarray,
    dt: float, extra: np.ndarray, out: np.ndarray,
) -> int:
    """One resolution step (:func:`solve_step`) on packed data; results written into ``out``.

    ``out`` also carries the exact solver's warm start from one step to the next (the active
    constraints of the last step; ``out[OUT_WARM_COUNT] = 0`` starts cold).

    Returns:
        The status code, or ``-1`` if ``q``, ``xdot`` or ``dt`` is not finite (or ``dt <= 0``):
        the caller raises the typed error.
    """
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return -1
    for i in range(xdot.shape[0]):
        if not math.isfinite(xdot[i]):
            return -1
    if not (dt > 0.0 and math.isfinite(dt)):
        return -1
    n, m = ints[0], ints[1]
    spec = unpack(data, ints)
    J, x, z_box, lo, hi, owner, z, h, row_owner, G, warm_o, entries = out_views(out, n, m)
    count = int(out[OUT_WARM_COUNT])
    floats, ints = scratch_size(n, m, int(out[OUT_CAPACITY]))
    work = np.empty(floats)
    iwork = np.empty(ints + count, dtype=np.int64)
    warm = iwork[ints:]  # apart from the solver's scratch: read while that is written
    for i in range(count):
        warm[i] = int(warm_o[i])
    status, residual, iterations, k, active = solve_step(
        workspace, spec, q, xdot, dt, extra, warm, J, x, z_box, z, lo, hi, owner, G, h, row_owner,
        work, iwork[:ints],
    )
    out[OUT_STATUS] = status
    out[OUT_RESIDUAL] = residual
    out[OUT_ITERATIONS] = iterations
    out[OUT_ROWS] = k
    count = min(active.shape[0], warm_o.shape[0])
    for i in range(count):
        warm_o[i] = active[i]
    out[OUT_WARM_COUNT] = count
    named = 0
    if status == LIMITED or status == TASK_RELAXED:
        named = active_entries(
            int(spec[11][O_METHOD]) >= QP_PINV, x, z_box, lo, hi, owner, z, h, row_owner, G, k,
            entries,
        )
    out[OUT_ACTIVE_COUNT] = named
    return status


@njit
def active_entries(
    by_dual: bool, x: np.ndarray, z_box: np.ndarray, lo: np.ndarray, hi: np.ndarray,
    owner: np.ndarray, z: np.ndarray, h: np.ndarray, row_owner: np.ndarray, G: np.ndarray,
    k: int, entries: np.ndarray,
) -> int:
    """The active limits of a step as ``(limit, index, margin)`` rows of ``entries``; their count.

    A QP method's limit is active when its multiplier exceeds the dual tolerance (a bound of
    joint ``i``: ``index = i``; a row: ``index`` counts that limit's rows from 0). The other
    methods have no multipliers: a bound they meet (to ``1e-12`` relative) is active. The
    margin is ``h - g^T x`` (``hi - x`` or ``x - lo`` for a bound), in the limit's unit. Sides
    without an owning limit are left out. Order: per joint the upper then the lower bound,
    then the rows.
    """
    n = x.shape[0]
    count = 0
    for i in range(n):
        if by_dual:
            upper = z_box[i] > _DUAL
            lower = z_box[i] < -_DUAL
        else:
            upper = abs(x[i] - hi[i]) <= 1e-12 * (1.0 + abs(hi[i]))
            lower = abs(x[i] - lo[i]) <= 1e-12 * (1.0 + abs(lo[i]))
        if upper and owner[n + i] >= 0.0:
            entries[count, 0] = owner[n + i]
            entries[count, 1] = i
            entries[count, 2] = hi[i] - x[i]
            count += 1
        if lower and owner[i] >= 0.0:
            entries[count, 0] = owner[i]
            entries[count, 1] = i
            entries[count, 2] = x[i] - lo[i]
            count += 1
    if not by_dual:
        return count
    for j in range(k):
        if not z[j] > _DUAL:
            continue
        first = j  # the limit's first row: its rows are contiguous
        while first > 0 and row_owner[first - 1] == row_owner[j]:
            first -= 1
        margin = h[j]
        for i in range(n):
            margin -= G[j, i] * x[i]
        entries[count, 0] = row_owner[j]
        entries[count, 1] = j - first
        entries[count, 2] = margin
        count += 1
    return count


step_compiled = njit(step)
""":func:`step` compiled, with the project's solver (``workspace = 0``): the default path."""


@njit
def step_batch(
    data: np.ndarray, ints: np.ndarray, Q: np.ndarray, XDOT: np.ndarray, dt: float,
    extra: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`solve_step` (exact solver, cold) at every row of ``Q``, ``XDOT``: ``(X, status)``.

    ``extra`` is :func:`no_extra` (with the task's fixed Jacobian when it has no arm).
    """
    B = Q.shape[0]
    n, m = ints[0], ints[1]
    spec = unpack(data, ints)
    K = int(ints[3])
    X = np.empty((B, n))
    status = np.empty(B, dtype=np.int64)
    J = np.empty((m, n))
    z_box = np.empty(n)
    z = np.empty(K)
    lo = np.empty(n)
    hi = np.empty(n)
    owner = np.empty(2 * n)
    G = np.zeros((K, n))
    h = np.empty(K)
    row_owner = np.empty(K)
    floats, ints = scratch_size(n, m, K)
    work = np.empty(floats)
    iwork = np.empty(ints, dtype=np.int64)
    cold = iwork[:0]
    exact = np.int64(0)
    for b in range(B):
        status[b], _, _, _, _ = solve_step(
            exact, spec, Q[b], XDOT[b], dt, extra, cold, J, X[b], z_box, z, lo, hi, owner, G, h,
            row_owner, work, iwork,
        )
    return X, status
