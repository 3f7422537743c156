"""``resolve_batch``: the resolvers vectorised over a leading batch axis.

Every problem of the batch is the one :meth:`Resolver.step` would solve, formed with array
operations over the batch; the QP methods go through the vectorised exact dual active-set
solver (:func:`redundancy.backends.exact.solve_batch`), which only iterates on the problems
whose unconstrained optimum violates a limit. The results agree with the single-problem path
to round-off. ``condition`` (a sequence of scalar geometric decisions) and the task-exact
``qp-pinv`` and ``qp-condition`` (a closed-form line step with clipping on the thesis arm) are
evaluated problem by problem through the single path.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_batch, as_scalar
from ..backends.exact import inverse3, solve_batch
from .resolver import TASK_SCALE_CAP, Resolver
from .result import Status

__all__ = ["resolve_batch"]

_BIG = 1e30


def _status_codes(
    residual: np.ndarray, norm: np.ndarray, tol: float, active: np.ndarray, found: np.ndarray
):
    relaxed = residual > tol * norm + 1e-9
    status = np.where(relaxed, 2, np.where(active, 1, 0))
    status = np.where(found, status, 3)
    table = np.array([Status.MET, Status.LIMITED, Status.TASK_RELAXED, Status.FAILED], dtype=object)
    return table[status]


def resolve_batch(
    method: str, arm: object, Q: object, XDOT: object, dt: float, **options: object
) -> tuple[np.ndarray, np.ndarray]:
    """Resolve ``B`` problems at once.

    Args:
        method: A name from :func:`available_methods`.
        arm: A :class:`redundancy.arm.PlanarArm`, or an ``(m, n)`` Jacobian shared by all.
        Q: ``(B, n)`` configurations.
        XDOT: ``(B, m)`` task velocities.
        dt: Step [s].
        **options: As for :func:`make_resolver` (``backend`` is ignored: the batch path uses
            the vectorised exact solver).

    Returns:
        ``qdot (B, n)`` and ``status (B,)``, an object array of :class:`Status` members.

    Raises:
        InvalidInputError: Bad shapes, non-finite entries or ``dt <= 0``.
        UnknownChoiceError, UnknownOptionError: As for :func:`make_resolver`.
    """
    options.pop("backend", None)
    resolver = Resolver(method, arm, **options)
    n, m = resolver.n, resolver.m
    Q = as_batch("Q", Q, n)
    XDOT = as_batch("XDOT", XDOT, m)
    if XDOT.shape[0] != Q.shape[0]:
        raise _mismatch(Q, XDOT)
    dt = as_scalar("dt", dt, positive=True)
    B = Q.shape[0]
    kind = resolver.spec.kind
    kernel = resolver._kernel
    if kernel is not None:
        # The compiled task-exact step over the batch; the rare rest through the single path.
        X, code = kernel.batch(Q, XDOT, dt)
        status = np.array([Status.MET, Status.FAILED, Status.LIMITED], dtype=object)[code]
        for i in np.flatnonzero(code == 1):
            res = resolver.step(Q[i], XDOT[i], dt)
            X[i] = res.qdot
            status[i] = res.status
        return X, status
    if kind == "condition" or (kind == "qp" and resolver._lex):
        # Sequences of scalar decisions (A.6; the task-exact line and its clipping): problem by
        # problem, through the single path (a few microseconds each on the thesis arm).
        out = [resolver.step(q, x, dt) for q, x in zip(Q, XDOT, strict=True)]
        return np.array([r.qdot for r in out]).reshape(B, n), np.array(
            [r.status for r in out], dtype=object
        )
    if kind == "qp" and resolver.arm is not None and resolver.arm._rrp:
        return _qp_rrp(resolver, Q, XDOT, dt)
    if resolver.arm is not None:
        J = resolver.arm.jacobian_batch(Q)
    else:
        J = np.broadcast_to(resolver._jac_fixed, (B, m, n))
    if kind == "condition":
        out = [resolver.step(q, x, dt) for q, x in zip(Q, XDOT, strict=True)]
        return np.array([r.qdot for r in out]).reshape(B, n), np.array(
            [r.status for r in out], dtype=object
        )
    if kind == "classic":
        return _classic(resolver, J, XDOT)
    return _qp(resolver, Q, J, XDOT, dt)


def _mismatch(Q: np.ndarray, XDOT: np.ndarray):
    from ..errors import InvalidInputError

    return InvalidInputError("XDOT", f"expected {Q.shape[0]} rows like Q, got {XDOT.shape[0]}")


def _classic(resolver: Resolver, J: np.ndarray, XDOT: np.ndarray):
    B, m, n = J.shape
    scale = resolver._scale
    if resolver.method == "pinv":
        Jw = J * scale if resolver._weighted else J
        lam2 = np.zeros(B)
        rcond = resolver.rcond
    else:
        Jw = J * scale
        lam2 = np.full(B, resolver.damping**2)
        mode, lam0, thr = resolver.adaptive, resolver.damping, resolver.threshold
        if mode == "manipulability":
            w = np.sqrt(np.maximum(np.linalg.det(Jw @ Jw.transpose(0, 2, 1)), 0.0))
            lam2 = np.where(w < thr, (lam0 * (1.0 - w / thr)) ** 2, 0.0)
        elif mode == "singular-value":
            sigma = np.linalg.svd(Jw, compute_uv=False)[:, -1]
            lam2 = np.where(sigma < thr, lam0**2 * (1.0 - (sigma / thr) ** 2), 0.0)
        rcond = 0.0
    A = Jw @ Jw.transpose(0, 2, 1) + lam2[:, None, None] * np.eye(m)
    if m == 2:
        a, b, d = A[:, 0, 0], A[:, 0, 1], A[:, 1, 1]
        det = a * d - b * b
        ok = det > max(rcond, 1e-300) * (a + d) ** 2 if resolver.method == "pinv" else det > 0.0
        safe = np.where(ok, det, 1.0)
        y0 = (d * XDOT[:, 0] - b * XDOT[:, 1]) / safe
        y1 = (a * XDOT[:, 1] - b * XDOT[:, 0]) / safe
        x = Jw[:, 0, :] * y0[:, None] + Jw[:, 1, :] * y1[:, None]
        bad = np.flatnonzero(~ok)
        for i in bad:  # singular: the single path's SVD fallback
            x[i] = (
                np.linalg.pinv(Jw[i], rcond=max(rcond, 1e-15)) @ XDOT[i]
                if resolver.method == "pinv"
                else Jw[i].T @ np.linalg.lstsq(A[i], XDOT[i], rcond=None)[0]
            )
    else:
        x = np.einsum("bmn,bm->bn", Jw, np.linalg.solve(A, XDOT[..., None])[..., 0])
    if resolver.method != "pinv" or resolver._weighted:
        x = x * scale
    e = np.einsum("bmn,bn->bm", J, x) - XDOT
    residual = np.sqrt(np.einsum("bm,bm->b", e, e))
    norm = np.sqrt(np.einsum("bm,bm->b", XDOT, XDOT))
    found = np.all(np.isfinite(x), axis=1)
    x[~found] = 0.0
    return x, _status_codes(residual, norm, resolver.task_tolerance, np.zeros(B, bool), found)


def _qp(resolver: Resolver, Q: np.ndarray, J: np.ndarray, XDOT: np.ndarray, dt: float):
    B, m, n = J.shape
    lo = np.full((B, n), -np.inf)
    hi = np.full((B, n), np.inf)
    for lim in resolver._fused.box:
        a, b = lim._bounds_batch(Q, dt)
        lo = np.maximum(lo, a)
        hi = np.minimum(hi, b)
    rows = [lim._rows_batch(Q, dt) for lim in resolver._fused.rows]
    rho = resolver.task_weight
    if resolver._condition:
        d = np.array([resolver._condition_weights(q) for q in Q.tolist()])
    else:
        d = np.broadcast_to(resolver._d, (B, n))
    H = rho * np.einsum("bmi,bmj->bij", J, J)
    H[:, np.arange(n), np.arange(n)] += d
    XS = XDOT
    if resolver._vmax is not None:
        cap = TASK_SCALE_CAP * np.linalg.norm(
            np.einsum("bmn,n->bm", np.abs(J), np.asarray(resolver._vmax)), axis=1
        )
        speed = np.linalg.norm(XDOT, axis=1)
        XS = XDOT * np.where(speed > cap, cap / np.where(speed > 0, speed, 1.0), 1.0)[:, None]
    f = -rho * np.einsum("bmi,bm->bi", J, XS)
    if resolver.avoidance > 0.0 or resolver.manipulability_gain > 0.0:
        xs = np.array([resolver._secondary(q) for q in Q])
        f = f - d * xs
    Hinv = inverse3(H) if n == 3 else np.linalg.inv(H)
    x = -np.einsum("bij,bj->bi", Hinv, f)
    found = np.ones(B, dtype=bool)
    viol = np.any(x > hi, axis=1) | np.any(x < lo, axis=1)
    for G, h in rows:
        viol |= np.any(np.einsum("bkn,bn->bk", G, x) > h, axis=1)
    crossed = np.any(lo > hi, axis=1)
    found[crossed] = False
    x[crossed] = 0.0
    idx = np.flatnonzero(viol & ~crossed)
    eye = np.eye(n)
    if idx.size:
        Gs = [np.broadcast_to(eye, (idx.size, n, n)), np.broadcast_to(-eye, (idx.size, n, n))]
        hs = [np.minimum(hi[idx], _BIG), np.minimum(-lo[idx], _BIG)]
        for G, h in rows:
            Gs.append(G[idx])
            hs.append(h[idx])
        xs_, ok = solve_batch(
            Hinv[idx], x[idx], np.concatenate(Gs, axis=1), np.concatenate(hs, axis=1)
        )
        x[idx] = np.clip(xs_, lo[idx], hi[idx])  # round-off beyond a bound (see _clip)
        found[idx] = ok
        x[idx[~ok]] = 0.0
    atol = resolver.active_tolerance
    active = np.any(hi - x <= atol * (1.0 + np.abs(hi)), axis=1) | np.any(
        x - lo <= atol * (1.0 + np.abs(lo)), axis=1
    )
    for G, h in rows:
        active |= np.any(h - np.einsum("bkn,bn->bk", G, x) <= atol * (1.0 + np.abs(h)), axis=1)
    e = np.einsum("bmn,bn->bm", J, x) - XDOT
    residual = np.sqrt(np.einsum("bm,bm->b", e, e))
    norm = np.sqrt(np.einsum("bm,bm->b", XDOT, XDOT))
    return x, _status_codes(residual, norm, resolver.task_tolerance, active, found)


def _levers3(cylinders: object, Q: np.ndarray) -> list[np.ndarray]:
    """``dc/dq`` per cylinder as ``(B,)`` arrays (eq. 3.4), without intermediate copies."""
    out = []
    for i, cyl in enumerate(cylinders.cylinders):  # type: ignore[attr-defined]
        if hasattr(cyl, "alpha"):
            gamma = cyl.sign * Q[:, i] + cyl.alpha
            c = np.sqrt(cyl.a * cyl.a + cyl.b * cyl.b - 2.0 * cyl.a * cyl.b * np.cos(gamma))
            out.append((cyl.sign * cyl.a * cyl.b) * np.sin(gamma) / c)
        else:
            out.append(np.ones(Q.shape[0]))
    return out


def _qp_rrp(resolver: Resolver, Q: np.ndarray, XDOT: np.ndarray, dt: float):
    """The QP batch for the thesis arm (3 joints, 2-D task) in structure-of-arrays form.

    Same problem and solver as :func:`_qp`; the Jacobian, cost, bounds and the pump check are
    written out per component, which is several times faster than generic ``einsum`` over tiny
    inner dimensions. Only the problems whose unconstrained optimum violates a limit go to the
    vectorised active-set solver.
    """
    B = Q.shape[0]
    fused = resolver._fused
    arm = resolver.arm
    l1, l2, l3 = arm._length  # type: ignore[union-attr]
    t1, t2, dd = Q[:, 0], Q[:, 1], Q[:, 2]
    c1, s1 = np.cos(t1), np.sin(t1)
    t12 = t1 + t2
    c12, s12 = np.cos(t12), np.sin(t12)
    r = (l2 + l3) + dd
    a1 = -r * s12
    b1 = r * c12
    a2, b2 = c12, s12
    a0 = a1 - l1 * s1
    b0 = b1 + l1 * c1
    u0, u1 = XDOT[:, 0], XDOT[:, 1]
    if resolver._vmax is not None:  # as the single path: direction-preserving scaling
        v0, v1, v2 = resolver._vmax
        reach = np.sqrt(
            (np.abs(a0) * v0 + np.abs(a1) * v1 + np.abs(a2) * v2) ** 2
            + (np.abs(b0) * v0 + np.abs(b1) * v1 + np.abs(b2) * v2) ** 2
        )
        cap = TASK_SCALE_CAP * reach
        speed = np.sqrt(u0 * u0 + u1 * u1)
        factor = np.where(speed > cap, cap / np.where(speed > 0, speed, 1.0), 1.0)
        su0, su1 = u0 * factor, u1 * factor
    else:
        su0, su1 = u0, u1
    rho = resolver.task_weight
    if resolver._condition:
        d = np.array([resolver._condition_weights(q) for q in Q.tolist()])
        d0, d1, d2 = d[:, 0], d[:, 1], d[:, 2]
    else:
        d0, d1, d2 = resolver._dl
    h00 = rho * (a0 * a0 + b0 * b0) + d0
    h11 = rho * (a1 * a1 + b1 * b1) + d1
    h22 = rho * (a2 * a2 + b2 * b2) + d2
    h01 = rho * (a0 * a1 + b0 * b1)
    h02 = rho * (a0 * a2 + b0 * b2)
    h12 = rho * (a1 * a2 + b1 * b2)
    f0 = -rho * (a0 * su0 + b0 * su1)
    f1 = -rho * (a1 * su0 + b1 * su1)
    f2 = -rho * (a2 * su0 + b2 * su1)
    if resolver.avoidance > 0.0 or resolver.manipulability_gain > 0.0:
        xs = np.array([resolver._secondary(q) for q in Q])
        f0, f1, f2 = f0 - d0 * xs[:, 0], f1 - d1 * xs[:, 1], f2 - d2 * xs[:, 2]
    c00 = h11 * h22 - h12 * h12
    c01 = h02 * h12 - h01 * h22
    c02 = h01 * h12 - h02 * h11
    k = 1.0 / (h00 * c00 + h01 * c01 + h02 * c02)
    c00 *= k
    c01 *= k
    c02 *= k
    c11 = (h00 * h22 - h02 * h02) * k
    c12 = (h01 * h02 - h00 * h12) * k
    c22 = (h00 * h11 - h01 * h01) * k
    x = np.empty((B, 3))
    x[:, 0] = -(c00 * f0 + c01 * f1 + c02 * f2)
    x[:, 1] = -(c01 * f0 + c11 * f1 + c12 * f2)
    x[:, 2] = -(c02 * f0 + c12 * f1 + c22 * f2)
    # Merged bounds, as FusedLimits.bounds.
    lo = np.broadcast_to(np.array(fused.static_lo), (B, 3)).copy()
    hi = np.broadcast_to(np.array(fused.static_hi), (B, 3)).copy()
    for blo, bhi, gain, rec in fused.position_boxes:
        s = gain / dt
        rr = np.array(rec)
        np.minimum(hi, np.maximum((np.array(bhi) - Q) * s, -rr), out=hi)
        np.maximum(lo, np.minimum((np.array(blo) - Q) * s, rr), out=lo)
    levers = None
    for valve in fused._valves:
        levers = levers or _levers3(valve.cylinders, Q)
        for i, (area, lever) in enumerate(zip(valve._area, levers, strict=True)):
            with np.errstate(divide="ignore"):
                v = valve.flow / np.abs(area * lever)
            np.minimum(hi[:, i], v, out=hi[:, i])
            np.maximum(lo[:, i], -v, out=lo[:, i])
    for lim in fused._other:
        a, b = lim._bounds_batch(Q, dt)
        np.maximum(lo, a, out=lo)
        np.minimum(hi, b, out=hi)
    viol = ((x > hi) | (x < lo)).any(axis=1)
    pump_fraction = []
    for pump in fused.pumps:
        lv = (
            levers
            if levers is not None and pump.cylinders is fused._valves[0].cylinders
            else _levers3(pump.cylinders, Q)
        )
        total = np.zeros(B)
        for i in range(3):
            v = lv[i] * x[:, i]
            total += np.where(v >= 0.0, pump._up[i] * v, pump._down[i] * v)
        pump_fraction.append((pump, lv, total))
        viol |= total > 1.0
    other = [lim._rows_batch(Q, dt) for lim in fused.other_rows]
    for G, h in other:
        viol |= (np.einsum("bkn,bn->bk", G, x) > h).any(axis=1)
    found = np.ones(B, dtype=bool)
    crossed = (lo > hi).any(axis=1)
    found[crossed] = False
    x[crossed] = 0.0
    idx = np.flatnonzero(viol & ~crossed)
    if idx.size:
        Hinv = np.empty((idx.size, 3, 3))
        Hinv[:, 0, 0], Hinv[:, 0, 1], Hinv[:, 0, 2] = c00[idx], c01[idx], c02[idx]
        Hinv[:, 1, 0], Hinv[:, 1, 1], Hinv[:, 1, 2] = c01[idx], c11[idx], c12[idx]
        Hinv[:, 2, 0], Hinv[:, 2, 1], Hinv[:, 2, 2] = c02[idx], c12[idx], c22[idx]
        eye = np.eye(3)
        Gs = [np.broadcast_to(eye, (idx.size, 3, 3)), np.broadcast_to(-eye, (idx.size, 3, 3))]
        hs = [np.minimum(hi[idx], _BIG), np.minimum(-lo[idx], _BIG)]
        for pump, lv, _ in pump_fraction:
            L = np.stack([lv[i][idx] for i in range(3)], axis=1)
            Gs.append(pump.coefficients[None, :, :] * L[:, None, :])
            hs.append(np.ones((idx.size, pump.coefficients.shape[0])))
        for G, h in other:
            Gs.append(G[idx])
            hs.append(h[idx])
        xs_, ok = solve_batch(Hinv, x[idx], np.concatenate(Gs, axis=1), np.concatenate(hs, axis=1))
        x[idx] = np.clip(xs_, lo[idx], hi[idx])  # round-off beyond a bound (see _clip)
        found[idx] = ok
        x[idx[~ok]] = 0.0
    atol = resolver.active_tolerance
    active = ((hi - x <= atol * (1.0 + np.abs(hi))) | (x - lo <= atol * (1.0 + np.abs(lo)))).any(
        axis=1
    )
    for pump, lv, _ in pump_fraction:
        total = np.zeros(B)
        for i in range(3):
            v = lv[i] * x[:, i]
            total += np.where(v >= 0.0, pump._up[i] * v, pump._down[i] * v)
        active |= total >= 1.0 - atol
    for G, h in other:
        active |= (h - np.einsum("bkn,bn->bk", G, x) <= atol * (1.0 + np.abs(h))).any(axis=1)
    e0 = a0 * x[:, 0] + a1 * x[:, 1] + a2 * x[:, 2] - u0
    e1 = b0 * x[:, 0] + b1 * x[:, 1] + b2 * x[:, 2] - u1
    residual = np.sqrt(e0 * e0 + e1 * e1)
    norm = np.sqrt(u0 * u0 + u1 * u1)
    return x, _status_codes(residual, norm, resolver.task_tolerance, active, found)
