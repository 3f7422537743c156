"""The thesis's velocity-level methods without limits: pseudo-inverse and damped least squares.

These are the baselines: they meet the task velocity but know nothing of the joint, stroke or
flow limits (fig. 6.9 shows what happens then).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["adaptive_damping", "dls", "pinv"]


def pinv(J: np.ndarray, xdot: np.ndarray, rcond: float = 1e-10) -> np.ndarray:
    """Minimum-norm joint velocity ``J^+ xdot`` with ``J^+ = J^T (J J^T)^{-1}`` (eq. 3.30-3.31).

    At (or numerically at) a singularity, where ``J J^T`` cannot be inverted, the SVD-based
    pseudo-inverse with relative cut-off ``rcond`` is used; the result is then the least-squares
    velocity and the task residual shows what could not be met.

    Args:
        J: ``(m, n)`` task Jacobian.
        xdot: ``(m,)`` task velocity.
        rcond: Relative singular-value cut-off.
    """
    JJt = J @ J.T
    if JJt.shape == (2, 2):
        a, b, d = JJt[0, 0], JJt[0, 1], JJt[1, 1]
        det = a * d - b * b
        if det > rcond * (a + d) ** 2:
            y0 = (d * xdot[0] - b * xdot[1]) / det
            y1 = (a * xdot[1] - b * xdot[0]) / det
            return J[0] * y0 + J[1] * y1
    return np.linalg.pinv(J, rcond=rcond) @ xdot


def adaptive_damping(Jw: np.ndarray, damping: float, mode: str | None, threshold: float) -> float:
    """Damping ``lambda`` [task units] for DLS, fixed or adapted to the distance from singularity.

    * ``None``: ``lambda`` fixed.
    * ``"manipulability"`` (Nakamura and Hanafusa): with ``w = sqrt(det(Jw Jw^T))``,
      ``lambda^2 = lambda_0^2 (1 - w / w_0)^2`` for ``w < w_0``, else 0.
    * ``"singular-value"`` (Chiaverini): with ``sigma`` the smallest singular value of ``Jw``,
      ``lambda^2 = lambda_0^2 (1 - (sigma / epsilon)^2)`` for ``sigma < epsilon``, else 0.

    ``Jw = J W^{-1/2}`` is the Jacobian in weighted joint coordinates (each joint velocity over
    its speed limit by default), so ``w`` and ``sigma`` compare revolute and prismatic joints
    on one scale [m/s].

    Args:
        Jw: ``(m, n)`` weighted Jacobian.
        damping: ``lambda_0``, the largest damping.
        mode: ``None``, ``"manipulability"`` or ``"singular-value"``.
        threshold: ``w_0`` or ``epsilon``.
    """
    if mode is None:
        return damping
    if mode == "manipulability":
        w = math.sqrt(max(float(np.linalg.det(Jw @ Jw.T)), 0.0))
        return damping * (1.0 - w / threshold) if w < threshold else 0.0
    sigma = float(np.linalg.svd(Jw, compute_uv=False)[-1])
    return damping * math.sqrt(1.0 - (sigma / threshold) ** 2) if sigma < threshold else 0.0


def dls(
    J: np.ndarray, xdot: np.ndarray, damping: float, scale: np.ndarray | None = None
) -> np.ndarray:
    """Damped least squares ``J^T (J J^T + lambda^2 I)^{-1} xdot`` (eq. 3.32-3.33).

    With joint weighting the minimised quantity is ``||J qdot - xdot||^2 + lambda^2
    ||W^{1/2} qdot||^2``; ``scale = W^{-1/2}`` (per joint, e.g. the speed limits) gives
    ``qdot = S Jw^T (Jw Jw^T + lambda^2 I)^{-1} xdot`` with ``Jw = J S``.

    Args:
        J: ``(m, n)`` task Jacobian.
        xdot: ``(m,)`` task velocity.
        damping: ``lambda`` >= 0 [task units].
        scale: ``(n,)`` joint scaling ``W^{-1/2}``; ``None`` for none.
    """
    Jw = J if scale is None else J * scale
    A = Jw @ Jw.T + damping**2 * np.eye(J.shape[0])
    try:
        y = np.linalg.solve(A, xdot)
    except np.linalg.LinAlgError:
        y = np.linalg.lstsq(A, xdot, rcond=None)[0]
    qdot = Jw.T @ y
    return qdot if scale is None else qdot * scale
