"""The thesis's condition-based algorithm (App. A.6), corrected, with a faithful mode.

The algorithm works on positions: for the next tool point ``P`` it holds the redundant joint
``delta`` and solves the two-link inverse kinematics; a joint that leaves its range is clamped
at the limit and ``delta`` (with the remaining angle) is recomputed so the tool still reaches
``P``. As a velocity-level method it aims at ``P = f(q) + xdot dt`` and returns
``qdot = (q_next - q) / dt``.

The thesis code (``faithful=True``) differs from that intent in three ways reproduced here:
it starts ``delta`` at ``|P| - 1.5`` clipped to ``[0.1, 0.35]`` instead of holding it, clamps
``theta2`` without re-solving, and on clamping ``theta1`` recomputes ``delta`` from
``sqrt((X - 1)^2 + Y^2)`` (lower clamp) or ``sqrt(X^2 + (Y - 1)^2)`` (upper clamp), i.e. as if
the elbow sat at ``(1, 0)`` or ``(0, 1)``; the elbow is at ``(L1 cos theta1, L1 sin theta1)``.
The ``acos`` arguments are clipped to ``[-1, 1]`` so the faithful mode stays finite where the
MATLAB code would turn complex.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["condition_faithful", "condition_step"]


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _acos(value: float) -> float:
    return math.acos(min(1.0, max(-1.0, value)))


def _two_link(x: float, y: float, l1: float, r: float) -> tuple[float, float] | None:
    """``(theta1, theta2)`` with ``theta2 <= 0`` reaching ``(x, y)`` with links ``l1``, ``r``."""
    c2 = (x * x + y * y - l1 * l1 - r * r) / (2.0 * l1 * r)
    if abs(c2) > 1.0:
        return None
    t2 = -math.acos(c2)
    a = l1 + r * math.cos(t2)
    b = r * math.sin(t2)
    return math.atan2(a * y - b * x, a * x + b * y), t2


def condition_step(
    point: tuple[float, float],
    q: tuple[float, float, float],
    lengths: tuple[float, float],
    lower: tuple[float, float, float],
    upper: tuple[float, float, float],
) -> np.ndarray:
    """Next configuration reaching ``point`` by the A.6 algorithm as intended.

    Candidates, in order of preference: ``delta`` held at its current value; then each
    revolute joint clamped at either limit with the other two joints solved exactly (elbow
    at ``(L1 cos theta1, L1 sin theta1)``; for ``theta2`` clamped, ``L2 + delta`` from the
    cosine rule). The feasible candidate with the least ``delta`` displacement wins; if none is
    feasible the candidate closest to ``point`` after clipping into the limits is returned.

    Args:
        point: Tool target ``(X, Y)`` [m].
        q: Current configuration.
        lengths: ``(L1, L2)`` [m].
        lower: Joint lower limits.
        upper: Joint upper limits.
    """
    x, y = point
    l1, l2 = lengths
    candidates: list[tuple[float, float, float]] = []
    held = _two_link(x, y, l1, l2 + q[2])
    if held is not None:
        candidates.append((held[0], held[1], q[2]))
    for t1 in (lower[0], upper[0]):
        ex, ey = l1 * math.cos(t1), l1 * math.sin(t1)
        r = math.hypot(x - ex, y - ey)
        candidates.append((t1, _wrap(math.atan2(y - ey, x - ex) - t1), r - l2))
    for t2 in (lower[1], upper[1]):
        # |P|^2 = L1^2 + R^2 + 2 L1 R cos t2  ->  R = -L1 cos t2 + sqrt(|P|^2 - L1^2 sin^2 t2)
        disc = x * x + y * y - (l1 * math.sin(t2)) ** 2
        if disc < 0.0:
            continue
        R = -l1 * math.cos(t2) + math.sqrt(disc)
        a = l1 + R * math.cos(t2)
        b = R * math.sin(t2)
        candidates.append((math.atan2(a * y - b * x, a * x + b * y), t2, R - l2))
    tol = 1e-12
    feasible = [
        c
        for c in candidates
        if all(lo - tol <= v <= hi + tol for v, lo, hi in zip(c, lower, upper, strict=True))
    ]
    if feasible:
        best = min(feasible, key=lambda c: abs(c[2] - q[2]))
        return np.array(best)

    def error(c: tuple[float, float, float]) -> float:
        t1, t2, d = (min(max(v, lo), hi) for v, lo, hi in zip(c, lower, upper, strict=True))
        r = l2 + d
        return math.hypot(
            r * math.cos(t1 + t2) + l1 * math.cos(t1) - x,
            r * math.sin(t1 + t2) + l1 * math.sin(t1) - y,
        )

    pool = candidates or [tuple(q)]
    best = min(pool, key=error)
    return np.clip(np.array(best), lower, upper)


def condition_faithful(
    point: tuple[float, float],
    lengths: tuple[float, float],
    lower: tuple[float, float, float],
    upper: tuple[float, float, float],
) -> np.ndarray:
    """Next configuration exactly as the A.6 MATLAB code computes it (see the module notes)."""
    x, y = point
    l1, l2 = lengths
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
    return np.array([t1, t2, J])
