r"""Evaluation of sums of harmonics, the kernel behind every analytic motion signal.

Every wave and platform signal of :mod:`redundancy.motion` is a linear combination of the same
harmonics ``cos(omega_m t + phi_m)`` and ``sin(omega_m t + phi_m)``. This module evaluates
many such combinations at once:

.. math::
    y_k(t) = \sum_m C_{mk} \cos(\omega_m t + \varphi_m) + S_{mk} \sin(\omega_m t + \varphi_m)

On a uniform time grid (the common case: a sampled simulation) the angle-addition identity
splits ``t = T_b + tau_j`` into block starts and offsets inside a block, so only
``(N / K + K) * M`` sines and cosines are computed and the rest is one matrix product. This is
what makes an hour of 100 Hz, 150-component motion cost a fraction of a second. Arbitrary
time arrays, and short ones, use the direct formula in chunks.

The direct path splits its matrix products so each stays below OpenBLAS's multithreading
threshold (about 2.6e5 multiply-adds). Short calls are what a closed loop makes (a few
sub-steps per control period), and a threaded product that has to wait for a busy core costs
milliseconds instead of tens of microseconds.
"""

from __future__ import annotations

import numpy as np

__all__ = ["harmonic_sum"]

_BLOCK = 256  # samples per block of the uniform-grid path
_CHUNK = 4096  # rows per chunk of the direct path
_UNIFORM_MIN = 2048  # below this many samples the direct path is as fast
_GEMM_LIMIT = 250_000  # multiply-adds per product in the direct path (see the module notes)
_UNIFORM_TOL = 1e-10  # [s] largest deviation from an exact grid accepted by the fast path


def harmonic_sum(
    t: np.ndarray, omega: np.ndarray, phase: np.ndarray, cos_coef: np.ndarray, sin_coef: np.ndarray
) -> np.ndarray:
    """Evaluate ``sum_m C[m] cos(omega_m t + phi_m) + S[m] sin(omega_m t + phi_m)``.

    Args:
        t: ``(N,)`` times [s], finite.
        omega: ``(M,)`` angular frequencies [rad/s].
        phase: ``(M,)`` phases [rad].
        cos_coef: ``(M, K)`` cosine coefficients.
        sin_coef: ``(M, K)`` sine coefficients.

    Returns:
        ``(N, K)`` values.
    """
    n = t.shape[0]
    k = cos_coef.shape[1]
    if omega.shape[0] == 0 or n == 0:
        return np.zeros((n, k))
    coef = np.concatenate([cos_coef, sin_coef], axis=0)  # (2M, K)
    if n >= _UNIFORM_MIN:
        step = (t[-1] - t[0]) / (n - 1)
        grid = t[0] + np.arange(n) * step
        if step > 0.0 and np.max(np.abs(t - grid)) <= _UNIFORM_TOL:
            return _uniform(t[0], step, n, omega, phase, cos_coef, sin_coef)
    out = np.empty((n, k))
    rows = max(1, _GEMM_LIMIT // (coef.shape[0] * k))
    for start in range(0, n, _CHUNK):
        stop = min(start + _CHUNK, n)
        theta = np.multiply.outer(t[start:stop], omega)
        theta += phase
        basis = np.concatenate([np.cos(theta), np.sin(theta)], axis=1)
        for row in range(0, stop - start, rows):  # products below the BLAS threading threshold
            end = min(row + rows, stop - start)
            np.matmul(basis[row:end], coef, out=out[start + row : start + end])
    return out


def _uniform(
    t0: float,
    step: float,
    n: int,
    omega: np.ndarray,
    phase: np.ndarray,
    cos_coef: np.ndarray,
    sin_coef: np.ndarray,
) -> np.ndarray:
    """Uniform-grid path: ``t_n = t0 + (b K + j) step`` and the angle-addition identity."""
    m, k = cos_coef.shape
    n_blocks = -(-n // _BLOCK)
    beta = np.multiply.outer(np.arange(_BLOCK) * step, omega)  # (K, M) offsets in a block
    offsets = np.concatenate([np.cos(beta), np.sin(beta)], axis=1)  # (K, 2M)
    out = np.empty((n_blocks, _BLOCK, k))
    blocks_per_pass = max(1, 2_000_000 // (2 * m * k + 1))
    for b0 in range(0, n_blocks, blocks_per_pass):
        b1 = min(b0 + blocks_per_pass, n_blocks)
        starts = t0 + np.arange(b0, b1) * (_BLOCK * step)
        alpha = np.multiply.outer(starts, omega)
        alpha += phase  # (B, M)
        ca, sa = np.cos(alpha)[:, :, None], np.sin(alpha)[:, :, None]
        u = cos_coef * ca + sin_coef * sa  # (B, M, K): weight of cos(beta)
        v = sin_coef * ca - cos_coef * sa  # weight of sin(beta)
        stacked = np.concatenate([u, v], axis=1)  # (B, 2M, K)
        weights = stacked.transpose(1, 0, 2).reshape(2 * m, (b1 - b0) * k)
        block = offsets @ weights  # (K_block, B * K)
        out[b0:b1] = block.reshape(_BLOCK, b1 - b0, k).transpose(1, 0, 2)
    return out.reshape(-1, k)[:n]
