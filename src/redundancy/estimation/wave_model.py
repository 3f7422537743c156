r"""Rational (state-space) models of a heave spectrum, for the Kalman heave estimator.

A Kalman filter is the causal optimum only for a finite-dimensional model, so the wave spectrum
is approximated by white noise through a rational shaping filter

.. math:: G(s) = K \frac{s^k}{\prod_{i=1}^{m} (s^2 + 2 \zeta_i \omega_i s + \omega_i^2)}

whose ``|G(i 2 pi f)|^2`` is fitted to the log of the normalised JONSWAP spectrum (peak 1 Hz,
unit variance) by :func:`fit_jonswap_model`. A sea of peak frequency ``f_p`` and standard
deviation ``sigma_z`` is then the same model with ``s -> s / f_p`` and the noise scaled by
``sigma_z sqrt(f_p)``: in the state space ``x' = f_p A x + sigma_z sqrt(f_p) B w``, ``z = C x``,
whose stationary state covariance ``sigma_z^2 P`` does not depend on ``f_p``. That makes
re-tuning to a new peak frequency cheap (no Lyapunov equation).

The model is brought to a block-diagonal real modal form (2 x 2 blocks of complex pole pairs)
so that the per-sample transition costs 4 products per block. :func:`oscillator_model` gives the
narrow single-resonance model used for a regular wave, which has a repeated pole and is kept as
one dense block.

The low-frequency flank matters most: there the accelerometer noise seen in position
(``~ f^-4``) meets the steep JONSWAP flank ``exp(-1.25 (f_p / f)^4)``. The numerator ``s^k``
(``k = 7`` for five pole pairs: ``|G|^2 ~ f^14``) makes the model's flank steep; the relative
degree ``2 m - k >= 3`` keeps the heave acceleration ``C A^2 x`` a function of the state, so
the accelerometer is a direct measurement of the state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize, signal

from ..errors import InvalidInputError

__all__ = [
    "JONSWAP_FIT",
    "SpectrumModel",
    "fit_jonswap_model",
    "jonswap_model",
    "model_spectrum",
    "oscillator_model",
]

JONSWAP_FIT = {
    "gamma": 3.3,
    "numerator_power": 7,
    # natural frequencies [peak frequencies] and damping ratios of the five pole pairs, from
    # fit_jonswap_model(pairs=5, numerator_power=7, gamma=3.3)
    "frequencies": (0.68097, 0.86498, 1.04206, 1.6779, 3.4175),
    "dampings": (0.06095, 0.1198, 0.09888, 0.22563, 0.30551),
}
"""Fitted shape of the normalised JONSWAP (gamma 3.3) heave spectrum."""


@dataclass(frozen=True)
class SpectrumModel:
    """Continuous-time shaping filter of a heave spectrum, normalised to a 1 Hz peak, unit variance.

    Attributes:
        a: ``(n, n)`` block-diagonal state matrix at a 1 Hz peak [1/s].
        b: ``(n,)`` noise input (unit-density white noise) [-].
        c: ``(n,)`` output row: heave ``z = c x`` [m per state unit].
        blocks: ``(start, size)`` of the diagonal blocks of ``a``.
        covariance: ``(n, n)`` stationary state covariance of the unit-variance model.
        crossing_period: Mean zero-crossing period ``2 pi sqrt(var z / var z')`` at a 1 Hz
            peak [s]; scales as ``1 / f_p``.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    blocks: tuple[tuple[int, int], ...]
    covariance: np.ndarray
    crossing_period: float


def _finish(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, blocks: tuple[tuple[int, int], ...]
) -> SpectrumModel:
    """Normalise a realisation to unit output variance and record its covariance."""
    unit = linalg.solve_continuous_lyapunov(a, -np.outer(b, b))
    variance = float(c @ unit @ c)
    b = b / math.sqrt(variance)
    unit = unit / variance
    unit = 0.5 * (unit + unit.T)
    rate = float(c @ a @ unit @ a.T @ c)
    return SpectrumModel(a, b, c, blocks, unit, 2.0 * math.pi * math.sqrt(1.0 / rate))


def _modal(frequencies: np.ndarray, dampings: np.ndarray, numerator_power: int) -> SpectrumModel:
    """Real modal realisation of ``s^k / prod(s^2 + 2 zeta w s + w^2)`` from its residues.

    Each pole pair ``p = sigma +- i omega`` becomes the block ``[[sigma, -omega], [omega, sigma]]``
    driven through ``(1, 0)``, with output ``(2 Re r, -2 Im r)``, ``r`` the residue at ``p``.
    """
    w = 2.0 * math.pi * frequencies
    poles = -dampings * w + 1j * w * np.sqrt(1.0 - dampings**2)
    everything = np.concatenate([poles, np.conj(poles)])
    if (
        np.min(np.abs(everything[:, None] - everything[None, :]) + np.eye(everything.size))
        < 1e-9 * np.abs(poles).max()
    ):
        raise InvalidInputError("frequencies", "the pole pairs must be distinct")
    m = poles.size
    a = np.zeros((2 * m, 2 * m))
    b = np.zeros(2 * m)
    c = np.zeros(2 * m)
    for i, p in enumerate(poles):
        others = np.delete(everything, i)
        r = p**numerator_power / np.prod(p - others)
        j = 2 * i
        a[j : j + 2, j : j + 2] = ((p.real, -p.imag), (p.imag, p.real))
        b[j] = 1.0
        c[j : j + 2] = (2.0 * r.real, -2.0 * r.imag)
    return _finish(a, b, c, tuple((2 * i, 2) for i in range(m)))


def jonswap_model(
    frequencies: object = JONSWAP_FIT["frequencies"],
    dampings: object = JONSWAP_FIT["dampings"],
    numerator_power: int = JONSWAP_FIT["numerator_power"],  # type: ignore[assignment]
) -> SpectrumModel:
    """The rational JONSWAP model in real modal form (default: the stored fit :data:`JONSWAP_FIT`).

    Args:
        frequencies: Natural frequencies of the pole pairs, in peak frequencies [-].
        dampings: Their damping ratios [-].
        numerator_power: ``k`` in ``s^k``; needs ``2 m - k >= 3``.

    Raises:
        InvalidInputError: Relative degree below 3, or poles not distinct complex pairs.
    """
    freqs = np.asarray(frequencies, dtype=float)
    damps = np.asarray(dampings, dtype=float)
    if (
        freqs.shape != damps.shape
        or freqs.ndim != 1
        or np.any(freqs <= 0)
        or np.any(damps <= 0)
        or np.any(damps >= 1)
    ):
        raise InvalidInputError(
            "dampings", "expected matching positive frequencies and dampings in (0, 1)"
        )
    if 2 * freqs.size - int(numerator_power) < 3 or numerator_power < 0:
        raise InvalidInputError("numerator_power", f"need 0 <= k <= 2 m - 3, got {numerator_power}")
    return _modal(freqs, damps, int(numerator_power))


def oscillator_model(damping: float) -> SpectrumModel:
    """Narrow single-resonance model ``G(s) = s / (s^2 + 2 zeta w s + w^2)^2`` at 1 Hz (one block).

    Suits a regular wave (a line spectrum): its spectrum is concentrated within ``+-zeta`` of
    the resonance; relative degree 3.
    """
    if not 0.0 < damping < 1.0:
        raise InvalidInputError("damping", f"expected 0 < damping < 1, got {damping!r}")
    w = 2.0 * math.pi
    quad = [1.0, 2.0 * damping * w, w * w]
    a, b, c, _ = signal.tf2ss(np.array([1.0, 0.0]), np.polymul(quad, quad))
    return _finish(a, b.ravel(), c.ravel(), ((0, 4),))


def model_spectrum(
    model: SpectrumModel, f: np.ndarray, peak: float = 1.0, std: float = 1.0
) -> np.ndarray:
    """One-sided spectrum ``S(f)`` [m^2/Hz] of the model scaled to ``peak`` [Hz] and ``std`` [m]."""
    s = 2j * math.pi * np.ravel(np.asarray(f, dtype=float)) / peak
    n = model.a.shape[0]
    g = np.linalg.solve(
        s[:, None, None] * np.eye(n) - model.a, np.broadcast_to(model.b, (s.size, n))[..., None]
    )
    g = g[..., 0] @ model.c
    # two-sided density |G|^2 per rad/s of unit-density noise -> one-sided per Hz
    return (2.0 * 2.0 * math.pi * np.abs(g) ** 2 * std**2 / (2.0 * math.pi * peak)).reshape(
        np.shape(f)
    )


def fit_jonswap_model(
    pairs: int = 5,
    numerator_power: int = 7,
    gamma: float = 3.3,
    *,
    band: tuple[float, float] = (0.45, 4.0),
    floor: float = 1e-5,
    starts: int = 6,
) -> tuple[np.ndarray, np.ndarray]:
    """Fit the pole pairs of ``G(s)`` to the normalised JONSWAP spectrum in the log domain.

    Minimises ``sum (log(|G|^2 + floor S_max) - log(max(S, floor S_max)))^2`` over ``band``
    (multiples of the peak frequency, geometrically spaced) from ``starts`` seeded random
    starting points, by :func:`scipy.optimize.least_squares`.

    Returns:
        ``(frequencies, dampings)`` of the pole pairs, sorted by frequency [peak frequencies],
        [-].
    """
    from ..motion import jonswap_spectrum

    f = np.geomspace(band[0], band[1], 600)
    w = 2.0 * math.pi * f
    target = jonswap_spectrum(f, 4.0, 1.0, gamma)
    level = floor * float(target.max())
    log_target = np.log(np.maximum(target, level))

    def gain(p: np.ndarray) -> np.ndarray:
        wn = np.exp(p[:pairs])
        ze = np.exp(p[pairs : 2 * pairs])
        s = 1j * w
        g = np.exp(p[-1]) * s**numerator_power
        for a, b in zip(wn, ze, strict=True):
            g = g / (s * s + 2.0 * b * a * s + a * a)
        return g

    def residual(p: np.ndarray) -> np.ndarray:
        return np.log(np.abs(gain(p)) ** 2 + level) - log_target

    if starts < 1:
        raise InvalidInputError("starts", f"expected at least one start, got {starts!r}")
    best = optimize.least_squares(residual, np.zeros(2 * pairs + 1), max_nfev=1)
    for trial in range(starts):
        rng = np.random.default_rng(trial)
        p0 = np.concatenate(
            [
                np.log(2.0 * math.pi * np.sort(rng.uniform(0.8, 1.6, pairs))),
                np.log(rng.uniform(0.05, 0.4, pairs)),
                [0.0],
            ]
        )
        p0[-1] = 0.5 * log_target.max() - np.log(np.abs(gain(p0)).max())
        result = optimize.least_squares(residual, p0)
        if trial == 0 or result.cost < best.cost:
            best = result
    freqs = np.exp(best.x[:pairs]) / (2.0 * math.pi)
    damps = np.exp(best.x[pairs : 2 * pairs])
    order = np.argsort(freqs)
    return freqs[order], damps[order]
