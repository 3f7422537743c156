r"""Error bounds for heave from a noisy accelerometer: non-causal Wiener and causal (real-time).

The heave ``z`` is a stationary process of one-sided spectrum ``S(f)`` [m^2/Hz]; the
accelerometer measures ``y_k = z''(k dt) + b_k + n_k`` every ``dt``, with ``n`` white noise of
standard deviation ``accel_noise`` per sample and ``b`` a random walk of density ``bias_drift``
[m/s^2/sqrt(s)] (a constant unknown bias, ``bias_drift = 0``, costs nothing in the steady state).

* :func:`wiener_bound` is the non-causal limit of DESIGN.md,
  ``sqrt(int S N / (S + N) df / int S df)`` with ``N = 2 sigma^2 dt / (2 pi f)^4``: the error of
  the best estimate that may use the whole record, future included.
* :func:`causal_bound` is the limit of any real-time (causal) estimator: the error of the causal
  Wiener filter, equal to the steady-state Kalman filter of an exact model of the spectrum. It
  is computed without fitting a model, by discrete spectral factorisation (the cepstral method,
  Kolmogorov): with ``P_y(w) = sigma_e^2 |L(e^{iw})|^2``, ``L`` monic and minimum phase, the
  innovations ``e = L^{-1}(q) y`` are white and

  .. math:: E|z_{k+h} - \hat z_{k+h|k}|^2 = R_z(0) - \frac{1}{\sigma_e^2}
            \sum_{j \ge 0} R_{ze}(h + j)^2, \qquad P_{ze}(w) = P_{zy}(w) / \overline{L(e^{iw})}

  ``h = lead / dt`` samples ahead (``lead = 0``: estimation; ``lead > 0``: heave predicted from
  the accelerometer, the end-to-end limit of an estimator followed by a predictor).
* :func:`fixed_lag_bound` is :func:`causal_bound` with a negative lead: the delayed heave of a
  fixed-lag smoother (``-lead`` samples of the future used), between the causal and the
  non-causal bounds. With ``gyro_noise`` the same bounds hold for surge and sway, whose
  level-frame acceleration carries ``g`` times the (random-walk) attitude error.
* :func:`prediction_bound` is the error of the best linear predictor of the heave from its own
  past observed with white noise of standard deviation ``heave_noise`` [m] per sample.
* :func:`line_fit_reference` is the reference of one record of a regular wave: at each time,
  the least-squares fit of a sinusoid of unknown frequency plus a constant bias to the whole
  acceleration record so far, the efficient real-time estimate (it reaches the Cramer-Rao bound
  as the record grows). A single record's error scatters around the ensemble bound (the
  thesis wave, seeds 1-16: 1.5-3.6 % against 2.4 %); an estimator is judged on the same
  record against this fit.

All bounds are relative: error RMS / heave RMS [-]. A sea is given by name (``"moderate"``), as a
:class:`~redundancy.motion.SeaState`, or as a callable ``S(f)`` [m^2/Hz]; a JONSWAP state is cut to
the band its time series uses (``band`` multiples of the peak frequency, as
:func:`redundancy.motion.wave_components`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .._validation import as_scalar, as_vector, check_options
from ..errors import InvalidInputError

__all__ = [
    "causal_bound",
    "fixed_lag_bound",
    "heave_spectrum",
    "line_fit_reference",
    "prediction_bound",
    "wiener_bound",
]

DEFAULT_POINTS = 2**17  # FFT grid of the factorisation: 655 s of lags at 100 Hz (4 digits)


def heave_spectrum(sea: object, band: object = (0.6, 4.0)) -> Callable[[np.ndarray], np.ndarray]:
    """The one-sided heave spectrum ``S(f)`` [m^2/Hz] of a sea, as a function of ``f`` [Hz].

    Args:
        sea: Sea-state name, :class:`~redundancy.motion.SeaState` (JONSWAP; heave follows the
            surface with gain 1, as in :func:`redundancy.motion.platform_motion`) or a callable
            ``S(f)``, returned unchanged.
        band: ``(low, high)`` multiples of the peak frequency outside which a JONSWAP spectrum
            is zero, or ``None`` for the untruncated spectrum.

    Raises:
        InvalidInputError: Not a JONSWAP state, or a bad band.
        UnknownChoiceError: Unknown sea-state name.
    """
    if callable(sea):
        return sea
    from ..motion import jonswap_spectrum, sea_state

    state = sea_state(sea)  # type: ignore[arg-type]
    if state.kind != "jonswap":
        raise InvalidInputError("sea", f"expected a JONSWAP sea state, got kind {state.kind!r}")
    fp = 1.0 / state.tp
    if band is None:
        low, high = 0.0, math.inf
    else:
        low, high = (float(b) * fp for b in as_vector("band", band, 2))
        if not 0.0 <= low < high:
            raise InvalidInputError("band", f"expected 0 <= low < high, got {band!r}")

    def spectrum(f: np.ndarray) -> np.ndarray:
        f = np.asarray(f, dtype=float)
        inside = (f >= low) & (f <= high) & (f > 0.0)
        out = np.zeros_like(f)
        out[inside] = jonswap_spectrum(f[inside], state.hs, state.tp, state.gamma)
        return out

    return spectrum


def _grid(dt: float, points: int) -> tuple[np.ndarray, np.ndarray]:
    """FFT frequencies ``f`` [Hz] (signed) and ``|omega|`` [rad/s] of a ``points``-sample grid."""
    f = np.fft.fftfreq(points, dt)
    return f, 2.0 * math.pi * np.abs(f)


def _heave_density(
    sea: object, band: object, dt: float, points: int
) -> tuple[np.ndarray, np.ndarray]:
    """Discrete two-sided heave spectrum ``S(|f|) / (2 dt)`` on the grid, and ``|omega|``."""
    f, w = _grid(dt, points)
    s = np.asarray(heave_spectrum(sea, band)(np.abs(f)), dtype=float)
    if s.shape != f.shape or not np.all(np.isfinite(s)) or np.any(s < 0.0):
        raise InvalidInputError("sea", "the spectrum must be finite and non-negative")
    if not np.any(s > 0.0):
        raise InvalidInputError("sea", "the spectrum is zero below the Nyquist frequency")
    return s / (2.0 * dt), w


def _points(points: object) -> int:
    if isinstance(points, bool) or not isinstance(points, (int, np.integer)) or points < 1024:
        raise InvalidInputError("points", f"expected an integer >= 1024, got {points!r}")
    return int(points)


def wiener_bound(
    sea: object,
    accel_noise: float,
    dt: float = 0.01,
    *,
    band: object = (0.6, 4.0),
    points: int = DEFAULT_POINTS,
) -> float:
    r"""Non-causal (smoothing) Wiener bound of heave from acceleration (DESIGN.md).

    .. math:: \epsilon = \sqrt{\int S N / (S + N)\, df \,/ \int S\, df}, \qquad
              N = 2 \sigma^2 dt / (2 \pi f)^4

    Args:
        sea: Sea-state name, SeaState or callable ``S(f)`` [m^2/Hz].
        accel_noise: Accelerometer white-noise sigma per sample [m/s^2].
        dt: Sample period [s].
        band: Band of a JONSWAP state (see :func:`heave_spectrum`).
        points: FFT grid size.

    Returns:
        Error RMS / heave RMS [-].
    """
    dt = as_scalar("dt", dt, positive=True)
    sigma = as_scalar("accel_noise", accel_noise, nonnegative=True)
    p_z, w = _heave_density(sea, band, dt, _points(points))
    noise = np.full_like(p_z, np.inf)
    nonzero = w > 0.0
    noise[nonzero] = sigma**2 / w[nonzero] ** 4
    with np.errstate(invalid="ignore", divide="ignore"):
        error = np.where(p_z > 0.0, p_z * noise / (p_z + noise), 0.0)
        error = np.where(np.isinf(noise), p_z, error)
    return float(math.sqrt(error.sum() / p_z.sum()))


def _causal_error(p_y: np.ndarray, p_zy: np.ndarray, r_z0: float, lead: int) -> float:
    """Causal Wiener error variance of ``z_{k+lead}`` from ``y_{<=k}`` on an FFT grid."""
    n = p_y.size
    cep = np.fft.ifft(np.log(p_y)).real
    sigma2 = math.exp(cep[0])
    causal = np.zeros(n)
    causal[1 : n // 2] = cep[1 : n // 2]
    causal[n // 2] = 0.5 * cep[n // 2]
    l_w = np.exp(np.fft.fft(causal))  # L(e^{iw}) = exp(sum_{m>=1} c_m e^{-iwm})
    r_ze = np.fft.ifft(p_zy / np.conj(l_w)).real  # R_ze(m) = E[z_{k+m} e_k]
    if lead >= 0:
        tail = r_ze[lead : n // 2]
    else:  # fixed-lag smoothing: innovations up to -lead samples after z_k also count
        tail = np.concatenate([r_ze[n + lead :], r_ze[: n // 2]])
    return max(r_z0 - float(tail @ tail) / sigma2, 0.0)


def causal_bound(
    sea: object,
    accel_noise: float,
    dt: float = 0.01,
    *,
    bias_drift: float = 0.0,
    lead: float = 0.0,
    gyro_noise: float = 0.0,
    gravity: float = 9.81,
    band: object = (0.6, 4.0),
    points: int = DEFAULT_POINTS,
) -> float:
    r"""Causal (real-time) bound of heave from acceleration: the causal Wiener / Kalman error.

    The same bound holds for any displacement measured through its acceleration: surge or sway
    from the level-frame horizontal accelerometer, whose reading also carries ``g`` times the
    attitude error. An attitude kept by integrating a gyro of white noise ``gyro_noise`` per
    sample has an error that is a random walk (increment ``gyro_noise dt`` per sample), so the
    horizontal channel sees an extra random walk of density ``g gyro_noise sqrt(dt)``
    [m/s^2/sqrt(s)] on top of the accelerometer's bias drift; with ``gyro_noise > 0`` that
    attitude-coupling term is included. (A constant gyro bias costs nothing in the steady
    state, like a constant accelerometer bias.)

    .. math:: y_k = \ddot z_k + b_k + g\,\delta\theta_k + n_k, \qquad
              b_{k+1} - b_k \sim N(0, q_b^2 dt), \quad
              \delta\theta_{k+1} - \delta\theta_k \sim N(0, \sigma_g^2 dt^2)

    Args:
        sea: Sea-state name, SeaState or callable ``S(f)`` [m^2/Hz] (e.g. a pose coordinate's
            spectrum from :meth:`redundancy.estimation.signals.SynthesizedMotion.axis_spectrum`).
        accel_noise: Accelerometer white-noise sigma per sample [m/s^2]; 0 gives 0 error for
            ``lead = 0`` (up to the grid's round-off).
        dt: Sample period [s].
        bias_drift: Random-walk density of the accelerometer bias [m/s^2/sqrt(s)].
        lead: Time ahead [s] of the estimated heave (0: the current heave; > 0: prediction
            from the accelerometer; < 0: fixed-lag smoothing, the heave ``-lead`` seconds ago
            from the record up to now; see :func:`fixed_lag_bound`).
        gyro_noise: Gyro white-noise sigma per sample [rad/s] of the attitude the
            acceleration was levelled with (0: the heave channel, where it enters only to
            second order).
        gravity: Gravity [m/s^2].
        band: Band of a JONSWAP state (see :func:`heave_spectrum`).
        points: FFT grid size (the factorisation's lag range is ``points dt / 2``).

    Returns:
        Error RMS / heave RMS [-].
    """
    dt = as_scalar("dt", dt, positive=True)
    sigma = as_scalar("accel_noise", accel_noise, nonnegative=True)
    drift = as_scalar("bias_drift", bias_drift, nonnegative=True)
    tilt = as_scalar("gyro_noise", gyro_noise, nonnegative=True)
    g = as_scalar("gravity", gravity, positive=True)
    drift = math.hypot(drift, g * tilt * math.sqrt(dt))
    steps = int(round(as_scalar("lead", lead) / dt))
    n = _points(points)
    p_z, w = _heave_density(sea, band, dt, n)
    p_a = w**4 * p_z
    # a floor far below any sensor keeps log(P_y) finite when the noise is zero
    floor = max(sigma**2, 1e-14 * float(p_a.max()))
    p_y = p_a + floor
    if drift > 0.0:
        # random walk: P_b = q^2 dt / |1 - e^{-iw}|^2; the DC bin takes the value half a bin off
        theta = 2.0 * np.pi * np.abs(np.fft.fftfreq(n))
        theta[0] = np.pi / n
        p_y = p_y + drift**2 * dt / (4.0 * np.sin(theta / 2.0) ** 2)
    r_z0 = float(p_z.mean())  # (1 / 2 pi) int P_z dw on the grid
    p_zy = -(w**2) * p_z
    return float(math.sqrt(_causal_error(p_y, p_zy, r_z0, steps) / r_z0))


def fixed_lag_bound(
    sea: object,
    accel_noise: float,
    lag: float,
    dt: float = 0.01,
    **options: object,
) -> float:
    """Fixed-lag ("delayed heave") bound: the heave ``lag`` seconds ago from the record up to now.

    The best linear estimate of ``z(t - lag)`` from the acceleration up to ``t``; ``lag = 0`` is
    :func:`causal_bound`, ``lag -> inf`` the non-causal :func:`wiener_bound`.

    Args:
        sea: Sea-state name, SeaState or callable ``S(f)`` [m^2/Hz].
        accel_noise: Accelerometer white-noise sigma per sample [m/s^2].
        lag: Delay [s], >= 0.
        dt: Sample period [s].
        **options: ``bias_drift``, ``gyro_noise``, ``gravity``, ``band``, ``points`` as for
            :func:`causal_bound`.

    Returns:
        Error RMS / heave RMS [-].
    """
    lag = as_scalar("lag", lag, nonnegative=True)
    check_options(
        "fixed_lag_bound", options, ("bias_drift", "gyro_noise", "gravity", "band", "points")
    )
    return causal_bound(sea, accel_noise, dt, lead=-lag, **options)  # type: ignore[arg-type]


def prediction_bound(
    sea: object,
    horizons: object,
    dt: float = 0.01,
    *,
    heave_noise: float = 1e-3,
    band: object = (0.6, 4.0),
    points: int = DEFAULT_POINTS,
) -> np.ndarray:
    """Best linear prediction of heave from its own past observed with white noise.

    A band-limited spectrum is deterministic in theory (perfectly predictable from a perfect
    record); the noise ``heave_noise`` [m] per sample on the observed heave makes the bound
    physical. For prediction from the accelerometer itself use :func:`causal_bound` with
    ``lead``.

    Args:
        sea: Sea-state name, SeaState or callable ``S(f)`` [m^2/Hz].
        horizons: Prediction times ahead [s], each ``>= 0``.
        dt: Sample period [s].
        heave_noise: White-noise sigma of the observed heave per sample [m], > 0.
        band: Band of a JONSWAP state (see :func:`heave_spectrum`).
        points: FFT grid size.

    Returns:
        ``(len(horizons),)`` error RMS / heave RMS [-].
    """
    dt = as_scalar("dt", dt, positive=True)
    noise = as_scalar("heave_noise", heave_noise, positive=True)
    leads = np.atleast_1d(np.asarray(horizons, dtype=float))
    if leads.ndim != 1 or not np.all(np.isfinite(leads)) or np.any(leads < 0.0):
        raise InvalidInputError("horizons", f"expected times >= 0 [s], got {horizons!r}")
    p_z, _ = _heave_density(sea, band, dt, _points(points))
    r_z0 = float(p_z.mean())
    p_y = p_z + noise**2
    return np.array(
        [math.sqrt(_causal_error(p_y, p_z, r_z0, int(round(h / dt))) / r_z0) for h in leads]
    )


def line_fit_reference(
    vertical_accel: object, dt: float, times: object, frequencies: object
) -> np.ndarray:
    r"""Heave at ``times`` from the causal least-squares fit of a regular wave to the record.

    At each time ``t`` the record ``y_k`` (``k dt <= t``) is fitted by
    ``a cos(w k dt) + b sin(w k dt) + c`` for every ``w = 2 pi f`` of the grid ``frequencies``;
    the fit with the smallest residual gives the heave ``z(t) = -(a cos w t + b sin w t) / w^2``
    (the acceleration's sinusoid integrated twice). It is the maximum-likelihood estimate of a
    sinusoid of unknown amplitude, phase and frequency and a constant bias in white noise,
    using all of the past and none of the future: the reference a real-time estimator of a
    regular wave is held against on the same record. The grid must resolve the frequency to
    well under ``1 / t`` (its likelihood peak is about that wide).

    Args:
        vertical_accel: ``(N,)`` vertical acceleration [m/s^2] sampled every ``dt``, gravity
            removed or not (the constant absorbs it).
        dt: Sample period [s], > 0.
        times: Times [s] at which to estimate, each within the record and after its first
            three samples.
        frequencies: Candidate wave frequencies [Hz], > 0.

    Returns:
        ``(len(times),)`` heave estimates [m].
    """
    y = as_vector("vertical_accel", vertical_accel)
    dt = as_scalar("dt", dt, positive=True)
    t_out = np.atleast_1d(np.asarray(times, dtype=float))
    index = np.rint(t_out / dt).astype(np.int64)
    if t_out.ndim != 1 or np.any(index < 3) or np.any(index >= y.size):
        raise InvalidInputError(
            "times", f"expected times in [{3 * dt}, {(y.size - 1) * dt}] s, got {times!r}"
        )
    grid = np.atleast_1d(np.asarray(frequencies, dtype=float))
    if grid.ndim != 1 or grid.size == 0 or not np.all(np.isfinite(grid)) or np.any(grid <= 0):
        raise InvalidInputError(
            "frequencies", f"expected frequencies > 0 [Hz], got {frequencies!r}"
        )
    t = np.arange(y.size) * dt
    energy = np.cumsum(y * y)[index]
    at = t[index]
    best = np.full(index.size, np.inf)
    heave = np.zeros(index.size)
    for f in grid:
        w = 2.0 * math.pi * f
        basis = np.stack([np.cos(w * t), np.sin(w * t), np.ones_like(t)])
        gram = np.cumsum(basis[:, None, :] * basis[None, :, :], axis=2)[:, :, index]
        moment = np.cumsum(basis * y, axis=1)[:, index]
        theta = np.linalg.solve(gram.transpose(2, 0, 1), moment.T[:, :, None])[:, :, 0]
        residual = energy - np.einsum("ki,ik->k", theta, moment)
        better = residual < best
        best[better] = residual[better]
        z = -(theta[:, 0] * np.cos(w * at) + theta[:, 1] * np.sin(w * at)) / (w * w)
        heave[better] = z[better]
    return heave
