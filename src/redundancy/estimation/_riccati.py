r"""Steady-state Kalman gain by the structure-preserving doubling algorithm, in small steps.

The filter Riccati equation ``P = F P F' - F P h' (h P h' + r)^{-1} h P F' + Q`` (prior
covariance ``P``) is the dual of the control DARE with ``A = F'``, ``B = h'``. The doubling
iteration (Chu, Fan, Lin 2005)

.. math:: W_k = I + G_k H_k, \quad A_{k+1} = A_k W_k^{-1} A_k, \quad
          G_{k+1} = G_k + A_k W_k^{-1} G_k A_k^T, \quad H_{k+1} = H_k + A_k^T H_k W_k^{-1} A_k

from ``A_0 = F'``, ``G_0 = h' h / r``, ``H_0 = Q`` converges quadratically, ``H_k -> P``: step
``k`` covers ``2^k`` Riccati steps. :func:`doubling_steps` is a generator that yields after
each small-matrix operation, so a re-tune can be spread over samples instead of stalling
one sample for a full DARE solve.
"""

from __future__ import annotations

from collections.abc import Generator

import numpy as np
from scipy.linalg import lapack

MAX_DOUBLINGS = 40  # 2^40 Riccati steps: far beyond any filter's memory
TOLERANCE = 1e-12  # relative change of H_k that ends the iteration


def doubling_steps(
    f: np.ndarray, q: np.ndarray, h: np.ndarray, r: float
) -> Generator[None, None, np.ndarray]:
    """Solve the filter Riccati equation, yielding after each small-matrix operation.

    ``W^{-1}`` is applied through one LU factorisation per doubling (LAPACK ``getrf`` /
    ``getrs``, which cost less than ``numpy.linalg`` for small matrices).

    Args:
        f: ``(n, n)`` transition matrix.
        q: ``(n, n)`` process noise covariance.
        h: ``(n,)`` measurement row.
        r: Measurement noise variance.

    Returns:
        (as the generator's value) the ``(n, n)`` steady-state prior covariance ``P``.
    """
    a = f.T.copy()
    g = np.outer(h, h) / r
    yield
    hh = q.copy()
    eye = np.eye(a.shape[0])
    for _ in range(MAX_DOUBLINGS):
        w = eye + g @ hh
        yield
        lu, piv, _ = lapack.dgetrf(w)
        yield
        aw = lapack.dgetrs(lu, piv, a.T, trans=1)[0].T  # A W^{-1}
        yield
        g_next = g + aw @ (g @ a.T)
        yield
        wa = lapack.dgetrs(lu, piv, a)[0]  # W^{-1} A
        yield
        h_next = hh + a.T @ (hh @ wa)
        yield
        a = aw @ a
        yield
        # H_k increases monotonically (in the PSD order) to P, so the trace of the step
        # bounds its norm
        change = h_next.diagonal().sum() - hh.diagonal().sum()
        g, hh = g_next, h_next
        if change <= TOLERANCE * hh.diagonal().sum():
            break
        yield
    yield
    return 0.5 * (hh + hh.T)


def solve(f: np.ndarray, q: np.ndarray, h: np.ndarray, r: float) -> np.ndarray:
    """Run :func:`doubling_steps` to the end and return ``P``."""
    steps = doubling_steps(f, q, h, r)
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value
