"""The thesis's condition-based algorithm (App. A.6), corrected, with a faithful mode.

The algorithm works on positions: for the next tool point ``P`` it holds the redundant joint
``delta`` and solves the two-link inverse kinematics; a joint that leaves its range is clamped
at the limit and ``delta`` (with the remaining angle) is recomputed so the tool still reaches
``P``. As a velocity-level method it aims at ``P = f(q) + xdot dt`` and returns
``qdot = (q_next - q) / dt``. A joint that starts outside its position box (after an overshoot
or a disturbance) gets the recovery velocity of the limits instead, inside its speed limit, as
in the QP methods; inside the box the algorithm's own step is kept.

The thesis code (``faithful=True``) differs from that intent in three ways reproduced here:
it starts ``delta`` at ``|P| - 1.5`` clipped to ``[0.1, 0.35]`` instead of holding it, clamps
``theta2`` without re-solving, and on clamping ``theta1`` recomputes ``delta`` from
``sqrt((X - 1)^2 + Y^2)`` (lower clamp) or ``sqrt(X^2 + (Y - 1)^2)`` (upper clamp), i.e. as if
the elbow sat at ``(1, 0)`` or ``(0, 1)``; the elbow is at ``(L1 cos theta1, L1 sin theta1)``.
The ``acos`` arguments are clipped to ``[-1, 1]`` so the faithful mode stays finite where the
MATLAB code would turn complex. Written for :func:`redundancy._jit.njit`.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit

__all__ = ["condition_faithful", "condition_step"]

_FEASIBLE = 1e-12
"""A candidate counts as inside the limits within this tolerance [rad, m]."""


@njit
def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@njit
def _acos(value: float) -> float:
    return math.acos(min(1.0, max(-1.0, value)))


@njit
def _clip(value: float, low: float, high: float) -> float:
    return low if value < low else (high if value > high else value)


@njit
def _reach_error(c: np.ndarray, x: float, y: float, l1: float, l2: float,
                 lower: np.ndarray, upper: np.ndarray) -> float:
    """Tool error [m] of candidate ``c`` after clipping it into the limits."""
    t1 = _clip(c[0], lower[0], upper[0])
    t2 = _clip(c[1], lower[1], upper[1])
    r = l2 + _clip(c[2], lower[2], upper[2])
    return math.hypot(r * math.cos(t1 + t2) + l1 * math.cos(t1) - x,
                      r * math.sin(t1 + t2) + l1 * math.sin(t1) - y)


@njit
def condition_step(
    x: float, y: float, q: np.ndarray, l1: float, l2: float, lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    """Next configuration reaching ``(x, y)`` by the A.6 algorithm as intended.

    Candidates, in order of preference: ``delta`` held at its current value; then each
    revolute joint clamped at either limit with the other two joints solved exactly (elbow
    at ``(L1 cos theta1, L1 sin theta1)``; for ``theta2`` clamped, ``L2 + delta`` from the
    cosine rule). The feasible candidate with the least ``delta`` displacement wins; if none is
    feasible the candidate closest to the target after clipping into the limits is returned,
    clipped.

    Args:
        x: Tool target X [m].
        y: Tool target Y [m].
        q: Current configuration ``(theta1, theta2, delta)``.
        l1: First link [m].
        l2: Second link without ``delta`` [m].
        lower: Joint lower limits (3,).
        upper: Joint upper limits (3,).
    """
    cand = np.empty((5, 3))
    count = 0
    # delta held: two-link IK with the elbow-down branch (theta2 <= 0).
    r = l2 + q[2]
    c2 = (x * x + y * y - l1 * l1 - r * r) / (2.0 * l1 * r)
    if abs(c2) <= 1.0:
        t2 = -math.acos(c2)
        a = l1 + r * math.cos(t2)
        b = r * math.sin(t2)
        cand[count, 0] = math.atan2(a * y - b * x, a * x + b * y)
        cand[count, 1] = t2
        cand[count, 2] = q[2]
        count += 1
    for side in range(2):
        t1 = lower[0] if side == 0 else upper[0]
        ex, ey = l1 * math.cos(t1), l1 * math.sin(t1)
        cand[count, 0] = t1
        cand[count, 1] = _wrap(math.atan2(y - ey, x - ex) - t1)
        cand[count, 2] = math.hypot(x - ex, y - ey) - l2
        count += 1
    for side in range(2):
        t2 = lower[1] if side == 0 else upper[1]
        # |P|^2 = L1^2 + R^2 + 2 L1 R cos t2  ->  R = -L1 cos t2 + sqrt(|P|^2 - L1^2 sin^2 t2)
        disc = x * x + y * y - (l1 * math.sin(t2)) ** 2
        if disc < 0.0:
            continue
        R = -l1 * math.cos(t2) + math.sqrt(disc)
        a = l1 + R * math.cos(t2)
        b = R * math.sin(t2)
        cand[count, 0] = math.atan2(a * y - b * x, a * x + b * y)
        cand[count, 1] = t2
        cand[count, 2] = R - l2
        count += 1
    best = -1
    best_move = math.inf
    for i in range(count):
        inside = True
        for j in range(3):
            if cand[i, j] < lower[j] - _FEASIBLE or cand[i, j] > upper[j] + _FEASIBLE:
                inside = False
        move = abs(cand[i, 2] - q[2])
        if inside and move < best_move:
            best, best_move = i, move
    out = np.empty(3)
    if best >= 0:
        out[:] = cand[best]
        return out
    best_error = math.inf
    out[:] = q
    for i in range(count):
        error = _reach_error(cand[i], x, y, l1, l2, lower, upper)
        if error < best_error:
            best_error = error
            out[:] = cand[i]
    for j in range(3):
        out[j] = _clip(out[j], lower[j], upper[j])
    return out


@njit
def condition_faithful(
    x: float, y: float, l1: float, l2: float, lower: np.ndarray, upper: np.ndarray
) -> np.ndarray:
    """Next configuration exactly as the A.6 MATLAB code computes it (see the module notes)."""
    d = math.sqrt(x * x + y * y)
    J = min(max(d - 1.5, 0.1), 0.35)
    t2 = -_acos((x * x + y * y - l1 * l1 - (l2 + J) ** 2) / (2.0 * l1 * (l2 + J)))
    t2 = min(max(t2, lower[1]), upper[1])
    A = l1 + (l2 + J) * math.cos(t2)
    B = (l2 + J) * math.sin(t2)
    if abs(A) < 1e-300 or abs(B) < 1e-300:
        t1 = math.atan2(y, x)
    else:
        s1 = (y - (B / A) * x) / (A + B * B / A)
        c1 = (y + (A / B) * x) / (B + A * A / B)
        t1 = math.atan2(s1, c1)
    if t1 < lower[0]:
        t1 = lower[0]
        J = math.sqrt((x - 1.0) ** 2 + y * y) - l2
        t2 = -_acos((x * x + y * y - l1 * l1 - (l2 + J) ** 2) / (2.0 * l1 * (l2 + J)))
    elif t1 > upper[0]:
        t1 = upper[0]
        J = math.sqrt(x * x + (y - 1.0) ** 2) - l2
        t2 = -_acos((x * x + y * y - l1 * l1 - (l2 + J) ** 2) / (2.0 * l1 * (l2 + J)))
    out = np.empty(3)
    out[0], out[1], out[2] = t1, t2, J
    return out
