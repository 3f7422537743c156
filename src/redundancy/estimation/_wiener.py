r"""Causal and fixed-lag Wiener filters from a spectrum, and their finite two-rate FIR designs.

The optimal linear estimate of a displacement ``z`` from the accelerometer record
``y = z'' + b + n`` (``b`` a random walk, ``n`` white) is the causal Wiener filter, computed here
exactly as in :func:`redundancy.estimation.bounds.causal_bound`, by discrete spectral
factorisation ``P_y = sigma_e^2 |L|^2`` (cepstrum):

.. math:: G(e^{i w}) = \frac{1}{\sigma_e^2 L(e^{iw})}
          \left[ e^{i w h} \frac{P_{zy}(e^{iw})}{\overline{L(e^{iw})}} \right]_+

(``h`` samples of lead; ``h < 0`` a fixed-lag smoother, whose ``[.]_+`` keeps lags down to
``h``). Its error variance is the bound. No rational model of the spectrum is needed, so any
spectrum shape (one or two peaks, any tail) is followed exactly.

The impulse response spans many wave periods, so the estimator applies a finite filter in two
rates (:func:`mixed_fir`): full-rate weights on the newest ``head`` samples, then weights on
``D``-sample moving averages every ``D`` samples (``D dt`` about 2 % of the peak period), so that
one set of weights serves every sample. Truncating the infinite-memory Wiener filter to such a
form is far from optimal when the noise is low (the filter is a double integrator whose
low-frequency edge is sharp); :func:`mixed_fir` instead solves for the optimal weights of the
finite form itself: the normal equations of the features' covariance, with the constraints that
a constant (and for surge/sway a ramp) is rejected exactly, under which the random-walk
disturbance has the stationary generalised covariance ``-q^2 dt |m| / 2``.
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


def _acceleration_spectrum(
    spectrum: Callable[[np.ndarray], np.ndarray], accel_noise: float, dt: float, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """The spectra both filter designs start from, on an ``n``-point FFT grid.

    Returns frequencies [Hz], angular frequencies [rad/s], the heave's two-sided sampled
    spectrum, the acceleration's (``w^4`` times it) and the noise floor (the sensor's variance
    per sample, at least 1e-14 of the acceleration's peak).
    """
    f = np.fft.fftfreq(n, dt)
    w = 2.0 * math.pi * f
    pz = np.asarray(spectrum(np.abs(f)), dtype=float) / (2.0 * dt)
    pz[0] = 0.0
    pa = w**4 * pz
    floor = max(accel_noise**2, 1e-14 * float(pa.max()))
    return f, w, pz, pa, floor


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
    f, w, pz, pa, floor = _acceleration_spectrum(spectrum, accel_noise, dt, n)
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
class MixedFir:
    """Optimal finite filters on full-rate samples and block moving averages.

    The output is ``sum_{i<H} w_i y_{k-i} + sum_{j<T} w_{H+j} m_{k-H-jD}`` with
    ``m_k = (y_k + ... + y_{k-D+1}) / D``: the head covers lags ``0 .. H-1``, tail feature
    ``j`` lags ``H + jD .. H + jD + D - 1``.

    Attributes:
        head: ``H`` [samples].
        block: ``D`` [samples].
        tail: ``T`` [features].
        weights: ``(F, H + T)`` weights of the ``F`` targets.
        error: ``(F,)`` error variances under the design spectrum [target units^2].
        variance: ``(F,)`` target variances under the design spectrum.
    """

    head: int
    block: int
    tail: int
    weights: np.ndarray
    error: np.ndarray
    variance: np.ndarray

    def lag_weights(self) -> np.ndarray:
        """``(F, H + T D)`` equivalent full-rate impulse responses (lag 0 first)."""
        h, d = self.head, self.block
        tail = np.repeat(self.weights[:, h:] / d, d, axis=1)
        return np.concatenate([self.weights[:, :h], tail], axis=1)


def mixed_fir(
    spectrum: Callable[[np.ndarray], np.ndarray],
    accel_noise: float,
    dt: float,
    *,
    head: int,
    block: int,
    tail: int,
    drift: float = 0.0,
    targets: tuple[tuple[int, int], ...] = ((0, 0),),
    moments: int = 1,
) -> MixedFir:
    r"""Optimal :class:`MixedFir` weights from the acceleration record to displacement targets.

    Measurement ``y_k = z''_k + b_k + n_k`` (``n`` white, ``b`` a random walk of density
    ``drift``). With ``F`` the features (samples and block means) and ``t`` a target, the
    weights minimise ``E (t_k - w^T F_k)^2`` subject to ``C w = 0`` (moment 0: a constant is
    rejected; moment 1 with ``moments = 2``: a ramp is rejected):

    .. math:: \begin{bmatrix} \Sigma_F & C^T \\ C & 0 \end{bmatrix}
              \begin{bmatrix} w \\ \lambda \end{bmatrix} =
              \begin{bmatrix} E[F t] \\ 0 \end{bmatrix}, \qquad
              \text{error} = \operatorname{var} t - w^T E[F t]

    with the random walk's generalised covariance ``-drift^2 dt |m| / 2`` in ``Sigma_F``
    (exact when ``sum w = 0``). With a full-rate head over the whole memory and the design
    spectrum equal to the true one, the error tends to the causal bound
    (:func:`redundancy.estimation.bounds.causal_bound`) as the memory grows.

    Args:
        spectrum: One-sided displacement spectrum ``S(f)`` [m^2/Hz].
        accel_noise: White-noise sigma per sample [m/s^2].
        dt: Sample period [s].
        head: Full-rate lags ``H >= 1``.
        block: Block length ``D >= 1`` [samples].
        tail: Number of block features ``T >= 0``.
        drift: Random-walk density of the disturbance [m/s^2/sqrt(s)].
        targets: ``(derivative, lag)`` pairs: derivative 0 (displacement) or 1 (velocity),
            ``lag`` samples of delay: ``lag > 0`` the value ``lag`` samples ago (a fixed-lag
            smoother), ``lag < 0`` the value ``-lag`` samples ahead (a predictor).
        moments: 1 (reject a constant) or 2 (also a ramp).
    """
    h, d, t = int(head), int(block), int(tail)
    span = h + t * d + 2 * d + max(abs(lag) for _, lag in targets)
    n = 1 << max(14, int(math.ceil(math.log2(4 * span))))
    f, w, pz, pa, floor = _acceleration_spectrum(spectrum, accel_noise, dt, n)
    lags = np.arange(-span, span + 1)
    r = np.fft.ifft(pa).real[lags % n]
    r[span] += floor
    r -= 0.5 * drift**2 * dt * np.abs(lags)
    box = np.full(d, 1.0 / d)
    r1 = np.convolve(r, box)  # r1[i] = sum_a r[i - a] / D
    r2 = np.convolve(r1, box)  # r2[i] = sum_{a, b} r[i - a - b] / D^2
    hi = np.arange(h)
    tj = h + d * np.arange(t)
    size = h + t
    # cov(y_{k-i}, y_{k-j}) = r(j - i); cov(y_{k-i}, m_{k-s}) = sum_a r(s + a - i) / D
    a = np.empty((size, size))
    a[:h, :h] = r[span + hi[None, :] - hi[:, None]]
    a[:h, h:] = r1[span + tj[None, :] - hi[:, None] + d - 1]
    a[h:, :h] = a[:h, h:].T
    a[h:, h:] = r2[span + tj[None, :] - tj[:, None] + d - 1]
    rows = [np.ones(size)]
    if moments >= 2:
        rows.append(np.concatenate([hi.astype(float), tj + 0.5 * (d - 1)]))
    c = np.array(rows)
    m = c.shape[0]
    kkt = np.zeros((size + m, size + m))
    kkt[:size, :size] = a
    kkt[:size, size:] = c.T
    kkt[size:, :size] = c
    rhs = np.zeros((size + m, len(targets)))
    variances = []
    cross: dict[int, tuple[np.ndarray, float]] = {}  # per derivative: R, target variance
    for col, (derivative, lag) in enumerate(targets):
        # E[t_k y_{k-m}] = R(m - lag), R = ifft of the cross spectrum (numpy's e^{+iwt})
        if derivative not in cross:
            cross[derivative] = (
                np.fft.ifft((1j * w) ** derivative * (-(w**2)) * pz).real,
                float(np.mean(w ** (2 * derivative) * pz)),
            )
        covariance, variance = cross[derivative]
        rt = covariance[(lags - lag) % n]
        # block means of the cross-covariance: rt1[i] = sum_{a<D} rt[i - a] / D
        sums = np.concatenate(([0.0], np.cumsum(rt)))
        ends = span + tj + d - 1
        rhs[:h, col] = rt[span + hi]
        rhs[h:size, col] = (sums[ends + 1] - sums[ends + 1 - d]) / d
        variances.append(variance)
    sol = np.linalg.solve(kkt, rhs)
    weights = sol[:size].T.copy()
    var = np.array(variances)
    error = np.maximum(var - np.einsum("fi,if->f", weights, rhs[:size]), 0.0)
    return MixedFir(h, d, t, weights, error, var)
