r"""Causal and fixed-lag Wiener filters from a spectrum, realised as two-rate FIR filters.

The optimal linear estimate of a displacement ``z`` from the accelerometer record
``y = z'' + b + n`` (``b`` a random walk, ``n`` white) is the causal Wiener filter, computed here
exactly as in :func:`redundancy.estimation.bounds.causal_bound`, by discrete spectral
factorisation ``P_y = sigma_e^2 |L|^2`` (cepstrum):

.. math:: G(e^{i w}) = \frac{1}{\sigma_e^2 L(e^{iw})}
          \left[ e^{i w h} \frac{P_{zy}(e^{iw})}{\overline{L(e^{iw})}} \right]_+

(``h`` samples of lead; ``h < 0`` a fixed-lag smoother, whose ``[.]_+`` keeps lags down to
``h``). Its error variance is the bound. No rational model of the spectrum is needed, so any
spectrum shape (one or two peaks, any tail) is followed exactly.

The impulse response spans many wave periods (tens to hundreds of seconds), so it is applied in
two rates: a full-rate head over the first ``head`` samples, and a tail on block means of ``D``
samples (``D dt`` about 5 % of the peak period), with tail weights summed over each block, one
set per phase of the current sample within its block (:class:`TwoRateFir`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

FACTOR_POINTS = 2**16  # FFT grid: 655 s of lags at 100 Hz


@dataclass(frozen=True)
class WienerFilters:
    """Impulse responses (full rate, lag 0 first) and their error variances.

    Attributes:
        impulse: ``(F, n)`` impulse responses of the ``F`` requested targets; column ``m`` is the
            weight of ``y_{k-m}`` (``m >= 0``); a smoother's negative lags are folded into
            ``lag`` samples of delay (see :func:`wiener_filters`).
        error: ``(F,)`` error variances [target units^2].
        variance: ``(F,)`` target variances.
    """

    impulse: np.ndarray
    error: np.ndarray
    variance: np.ndarray


def wiener_filters(
    spectrum: Callable[[np.ndarray], np.ndarray],
    accel_noise: float,
    dt: float,
    *,
    drift: float = 0.0,
    targets: tuple[tuple[int, int], ...] = ((0, 0),),
    points: int = FACTOR_POINTS,
) -> WienerFilters:
    """Optimal linear filters from the acceleration record to displacement derivatives.

    Args:
        spectrum: One-sided displacement spectrum ``S(f)`` [m^2/Hz].
        accel_noise: White-noise sigma per sample [m/s^2].
        dt: Sample period [s].
        drift: Random-walk density of the disturbance added to the acceleration
            [m/s^2/sqrt(s)] (bias drift, ``g`` times the attitude random walk).
        targets: ``(derivative, lag)`` pairs: ``derivative`` 0 for displacement, 1 for velocity;
            ``lag >= 0`` samples of delay (0: real time; ``L``: the value ``L`` samples ago,
            a fixed-lag smoother). For a lagged target the impulse response is that of
            ``z_{k-L}`` from ``y_{<=k}``.
        points: FFT size.

    Returns:
        :class:`WienerFilters` (impulse responses truncated to ``points // 2`` lags).
    """
    n = points
    f = np.fft.fftfreq(n, dt)
    w = 2.0 * math.pi * f
    pz = np.asarray(spectrum(np.abs(f)), dtype=float) / (2.0 * dt)
    pz[0] = 0.0
    pa = w**4 * pz
    floor = max(accel_noise**2, 1e-14 * float(pa.max()))
    py = pa + floor
    if drift > 0.0:
        theta = 2.0 * math.pi * np.abs(np.fft.fftfreq(n))
        theta[0] = math.pi / n
        py = py + drift**2 * dt / (4.0 * np.sin(theta / 2.0) ** 2)
    cep = np.fft.ifft(np.log(py)).real
    sigma2 = math.exp(cep[0])
    causal = np.zeros(n)
    causal[1 : n // 2] = cep[1 : n // 2]
    causal[n // 2] = 0.5 * cep[n // 2]
    l_w = np.exp(np.fft.fft(causal))
    impulses = []
    errors = []
    variances = []
    for derivative, lag in targets:
        # z(t) = sum Z e^{+i w t} in numpy's inverse-FFT convention: d/dt -> +i w; y = -w^2 z
        p_ty = (1j * w) ** derivative * (-(w**2)) * pz
        var_t = float(np.mean(w ** (2 * derivative) * pz))
        r = np.fft.ifft(p_ty / np.conj(l_w))  # R_te(m) = E[t_{k+m} e_k]
        plus = np.zeros(n, dtype=complex)
        if lag == 0:
            plus[: n // 2] = r[: n // 2]
            kept = r[: n // 2]
        else:  # t_{k-L}: innovations up to L samples after it count (negative lags of R)
            plus[: n // 2] = r[: n // 2]
            plus[n - lag :] = r[n - lag :]
            kept = np.concatenate([r[n - lag :], r[: n // 2]])
        err = max(var_t - float(np.sum(np.abs(kept) ** 2).real) / sigma2, 0.0)
        g = np.fft.ifft(np.fft.fft(plus) / (sigma2 * l_w)).real
        if lag:
            # filter for t_{k-L}: shift the response by L so that all weights are at lags >= 0
            g = np.roll(g, lag)
        impulses.append(g[: n // 2])
        errors.append(err)
        variances.append(var_t)
    return WienerFilters(np.array(impulses), np.array(errors), np.array(variances))


@dataclass(frozen=True)
class TwoRateFir:
    """A long FIR filter split into a full-rate head and a tail on block means.

    Attributes:
        block: Block length ``D`` [samples].
        head_blocks: Number of whole blocks covered by the head.
        head: ``(F, D, H)`` head weights per phase ``p`` (``H = head_blocks D + D``; the head of
            phase ``p`` covers lags ``0 .. head_blocks D + p - 1``, the rest zero).
        tail: ``(F, D, T)`` tail weights per phase on block means, block ``j`` (``j = 0`` the
            newest complete block outside the head) covering lags
            ``p + (head_blocks + j) D .. p + (head_blocks + j) D + D - 1``.
    """

    block: int
    head_blocks: int
    head: np.ndarray
    tail: np.ndarray


def reject_drift(impulse: np.ndarray, length: int, moments: int = 1) -> np.ndarray:
    """Truncate to ``length`` lags and make the first ``moments`` moments exactly zero.

    The factorisation grid gives the random walk a finite value at zero frequency, so the
    computed filter passes a little of a constant bias (and a ramp). The moments are removed
    with smooth windows over the second half of the memory, whose response at wave frequencies
    is negligible: ``sum_m g_m = 0`` (a constant is rejected), and for ``moments = 2`` also
    ``sum_m m g_m = 0`` (a ramp, the tilt of a constant gyro bias, is rejected).
    """
    g = impulse[:, :length].copy()
    lags = np.arange(length, dtype=float)
    start = length // 2
    u = np.zeros(length)
    u[start:] = np.hanning(length - start + 2)[1:-1]
    basis = [u / u.sum()]
    if moments >= 2:
        v = u * (lags - (lags * u).sum() / u.sum())
        basis.append(v)
    b = np.array(basis)  # (k, length)
    # solve for coefficients c so that the moments of g - c b vanish
    m = np.array([lags**k for k in range(len(basis))])  # (k, length)
    coef = np.linalg.solve(m @ b.T, m @ g.T)  # (k, F)
    return g - coef.T @ b


def two_rate(impulse: np.ndarray, block: int, head_blocks: int, tail_blocks: int) -> TwoRateFir:
    """Split ``(F, n)`` impulse responses into the :class:`TwoRateFir` form."""
    count, n = impulse.shape
    d = int(block)
    size_head = head_blocks * d + d
    need = size_head + (tail_blocks + 1) * d
    g = np.zeros((count, need))
    g[:, : min(n, need)] = impulse[:, : min(n, need)]
    head = np.zeros((count, d, size_head))
    tail = np.zeros((count, d, tail_blocks))
    for p in range(d):
        length = head_blocks * d + p
        head[:, p, :length] = g[:, :length]
        start = length
        for j in range(tail_blocks):
            lo = start + j * d
            tail[:, p, j] = g[:, lo : lo + d].sum(axis=1)
    return TwoRateFir(d, head_blocks, head, tail)
