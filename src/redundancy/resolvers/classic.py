r"""The thesis's velocity-level methods without limits: pseudo-inverse and damped least squares.

These are the baselines: they meet the task velocity but know nothing of the joint, stroke or
flow limits (fig. 6.9 shows what happens then). With the joint weighting ``W`` (by default
``diag(1 / v_max^2)``) both work in weighted coordinates: ``Jw = J S`` with ``S = W^{-1/2}``.

* pseudo-inverse (eq. 3.30-3.31): ``qdot = S Jw^T (Jw Jw^T)^{-1} xdot``, the minimum
  ``||qdot||_W`` meeting the task; at (or numerically at) a singularity, where the ratio of the
  smallest to the largest singular value of ``Jw`` is below ``rcond``, the SVD pseudo-inverse
  with that cut-off gives the least-squares velocity instead;
* damped least squares (eq. 3.32-3.33): ``qdot = S Jw^T (Jw Jw^T + lambda^2 I)^{-1} xdot``,
  minimising ``||J qdot - xdot||^2 + lambda^2 ||qdot||_W^2``, with ``lambda`` fixed or adapted
  to the distance from a singularity (:func:`adaptive_damping`).

Written for :func:`redundancy._jit.njit`.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import njit
from .._linalg import rmatvec, transpose_product

__all__ = ["adaptive_damping", "damped_least_squares", "pseudo_inverse"]

FIXED, MANIPULABILITY, SINGULAR_VALUE = 0, 1, 2
"""Damping modes of :func:`adaptive_damping`."""


@njit
def _extreme_eigenvalues(M: np.ndarray) -> tuple[float, float]:
    """Smallest and largest eigenvalue of a symmetric ``M`` (closed form for 1 x 1, 2 x 2)."""
    m = M.shape[0]
    if m == 1:
        return M[0, 0], M[0, 0]
    if m == 2:
        mean = 0.5 * (M[0, 0] + M[1, 1])
        half = 0.5 * (M[0, 0] - M[1, 1])
        radius = math.sqrt(half * half + M[0, 1] * M[0, 1])
        return mean - radius, mean + radius
    values = np.linalg.eigvalsh(M)
    return values[0], values[m - 1]


@njit
def _solve_symmetric(M: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``M^{-1} rhs`` for a small symmetric positive definite ``M`` (Cholesky)."""
    m = M.shape[0]
    L = np.zeros((m, m))
    for j in range(m):
        s = M[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        L[j, j] = math.sqrt(s) if s > 0.0 else 0.0
        for i in range(j + 1, m):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j] if L[j, j] > 0.0 else 0.0
    y = np.empty(m)
    for i in range(m):
        s = rhs[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s / L[i, i] if L[i, i] > 0.0 else 0.0
    out = np.empty(m)
    for i in range(m - 1, -1, -1):
        s = y[i]
        for k in range(i + 1, m):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i] if L[i, i] > 0.0 else 0.0
    return out


@njit
def pseudo_inverse(J: np.ndarray, xdot: np.ndarray, scale: np.ndarray, rcond: float) -> np.ndarray:
    """Minimum ``||qdot||_W`` velocity meeting ``J qdot = xdot`` (module docstring).

    Args:
        J: ``(m, n)`` task Jacobian.
        xdot: ``(m,)`` task velocity.
        scale: ``(n,)`` ``S = W^{-1/2}`` (ones for the plain pseudo-inverse).
        rcond: Relative singular-value cut-off.
    """
    Jw = J * scale
    M = transpose_product(Jw.T)  # Jw Jw^T (m x m)
    low, high = _extreme_eigenvalues(M)
    if high > 0.0 and low > rcond * rcond * high:
        y = _solve_symmetric(M, xdot)
        return rmatvec(Jw, y) * scale
    return (np.linalg.pinv(Jw, rcond) @ xdot) * scale


@njit
def adaptive_damping(Jw: np.ndarray, damping: float, mode: int, threshold: float) -> float:
    """Damping ``lambda`` [task units] for DLS, fixed or adapted to the distance from singularity.

    * :data:`FIXED`: ``lambda`` fixed.
    * :data:`MANIPULABILITY` (Nakamura and Hanafusa): with ``w = sqrt(det(Jw Jw^T))``,
      ``lambda = lambda_0 (1 - w / w_0)`` for ``w < w_0``, else 0.
    * :data:`SINGULAR_VALUE` (Chiaverini): with ``sigma`` the smallest singular value of ``Jw``,
      ``lambda^2 = lambda_0^2 (1 - (sigma / epsilon)^2)`` for ``sigma < epsilon``, else 0.

    ``Jw = J W^{-1/2}`` is the Jacobian in weighted joint coordinates (each joint velocity over
    its speed limit by default), so ``w`` and ``sigma`` compare revolute and prismatic joints
    on one scale [m/s].

    Args:
        Jw: ``(m, n)`` weighted Jacobian.
        damping: ``lambda_0``, the largest damping.
        mode: :data:`FIXED`, :data:`MANIPULABILITY` or :data:`SINGULAR_VALUE`.
        threshold: ``w_0`` or ``epsilon``.
    """
    if mode == FIXED:
        return damping
    M = transpose_product(Jw.T)  # Jw Jw^T (m x m)
    if mode == MANIPULABILITY:
        w = math.sqrt(max(np.linalg.det(M), 0.0))
        return damping * (1.0 - w / threshold) if w < threshold else 0.0
    low, _ = _extreme_eigenvalues(M)
    sigma = math.sqrt(max(low, 0.0))
    return damping * math.sqrt(1.0 - (sigma / threshold) ** 2) if sigma < threshold else 0.0


@njit
def damped_least_squares(
    J: np.ndarray, xdot: np.ndarray, damping: float, scale: np.ndarray
) -> np.ndarray:
    """Damped least squares velocity (module docstring), ``damping = lambda >= 0``."""
    Jw = J * scale
    M = transpose_product(Jw.T)  # Jw Jw^T (m x m)
    for i in range(M.shape[0]):
        M[i, i] += damping * damping
    low, high = _extreme_eigenvalues(M)
    if high > 0.0 and low > 1e-12 * high:
        return rmatvec(Jw, _solve_symmetric(M, xdot)) * scale
    return (np.linalg.pinv(Jw) @ xdot) * scale
