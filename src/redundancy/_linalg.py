"""Small dense linear algebra for the compiled kernels, as explicit loops.

Inside compiled code numpy's ``@`` calls BLAS, whose per-call overhead (about a microsecond)
dwarfs the arithmetic of the resolvers' ``2 x 3`` and ``3 x 3`` products; these loops are the
same operations without it. Written for :func:`redundancy._jit.njit`.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit

__all__ = ["dot", "matvec", "norm", "residual_norm", "rmatvec", "transpose_product"]


@njit
def dot(a: np.ndarray, b: np.ndarray) -> float:
    """``a^T b``."""
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit
def norm(a: np.ndarray) -> float:
    """Euclidean norm ``||a||``."""
    return math.sqrt(dot(a, a))


@njit
def residual_norm(A: np.ndarray, x: np.ndarray, b: np.ndarray) -> float:
    """``||A x - b||`` (``||A x||`` for an empty ``b``), without forming ``A x``."""
    total = 0.0
    for r in range(A.shape[0]):
        e = -b[r] if b.shape[0] > 0 else 0.0
        for j in range(A.shape[1]):
            e += A[r, j] * x[j]
        total += e * e
    return math.sqrt(total)


@njit
def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A x``."""
    m, n = A.shape
    out = np.zeros(m)
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += A[i, j] * x[j]
        out[i] = s
    return out


@njit
def rmatvec(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``A^T y``."""
    m, n = A.shape
    out = np.zeros(n)
    for i in range(m):
        yi = y[i]
        for j in range(n):
            out[j] += A[i, j] * yi
    return out


@njit
def transpose_product(A: np.ndarray) -> np.ndarray:
    """``A^T A``."""
    m, n = A.shape
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(i, n):
            s = 0.0
            for r in range(m):
                s += A[r, i] * A[r, j]
            out[i, j] = s
            out[j, i] = s
    return out
