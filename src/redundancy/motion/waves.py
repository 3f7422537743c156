r"""Wave spectra, Froude scaling, and waves as sums of harmonic lines.

:func:`jonswap_spectrum` and :func:`pierson_moskowitz_spectrum` are the elevation spectra;
:func:`froude_scale` converts between full and lab scale. A regular wave is a line on purpose
(the thesis' test wave): :class:`WaveComponents` holds harmonic lines with analytic elevation
and derivatives,

.. math:: \eta(t) = \sum_{i=1}^{M} a_i \cos(2 \pi f_i t + \varphi_i)

and :func:`wave_components` gives those of a regular wave or of still water. An irregular sea
is not a few hundred lines (an estimator that tracks them beats the bounds of a real sea): it
is a continuous-spectrum record, :mod:`redundancy.motion.spectral_sea`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import as_scalar, check_choice, check_options
from ..errors import InvalidInputError
from ._harmonics import harmonic_sum
from .sea_states import SeaState, sea_state

__all__ = [
    "GRAVITY",
    "WaveComponents",
    "froude_scale",
    "jonswap_spectrum",
    "pierson_moskowitz_spectrum",
    "wave_components",
]

GRAVITY = 9.81
"""Standard gravity used throughout the motion package [m/s^2]."""

_FROUDE_EXPONENTS = {
    "acceleration": 0.0,
    "angle": 0.0,
    "force": 3.0,
    "frequency": -0.5,
    "length": 1.0,
    "mass": 3.0,
    "power": 3.5,
    "time": 0.5,
    "velocity": 0.5,
}


def _frequencies(f: object) -> np.ndarray:
    try:
        array = np.asarray(f, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("f", f"cannot be read as a float array: {f!r}") from None
    if not np.all(np.isfinite(array)):
        raise InvalidInputError("f", "has non-finite entries")
    if np.any(array < 0.0):
        raise InvalidInputError("f", "frequencies must be >= 0 [Hz]")
    return array


def pierson_moskowitz_spectrum(f: object, hs: float, tp: float) -> np.ndarray:
    r"""Pierson-Moskowitz (fully developed sea) spectrum in the Hs-Tp form of DNV-RP-C205.

    .. math:: S_{PM}(f) = \frac{5}{16} H_s^2 f_p^4 f^{-5} \exp\left(-\frac{5}{4}
              \left(\frac{f_p}{f}\right)^4\right), \qquad f_p = 1 / T_p

    Its zeroth moment is exactly ``Hs^2 / 16``.

    Args:
        f: Frequencies [Hz], any shape, >= 0.
        hs: Significant wave height [m], >= 0.
        tp: Peak period [s], > 0.

    Returns:
        Spectral density [m^2/Hz], same shape as ``f`` (zero at ``f = 0``).

    Raises:
        InvalidInputError: Negative or non-finite ``f``, ``hs < 0``, ``tp <= 0``.
    """
    freq = _frequencies(f)
    hs = as_scalar("hs", hs, nonnegative=True)
    tp = as_scalar("tp", tp, positive=True)
    fp = 1.0 / tp
    out = np.zeros_like(freq)
    pos = freq > 0.0
    # fp^4 f^-5 = (fp / f)^5 / fp, in log form so that f -> 0 (even subnormal) gives 0
    log_ratio = math.log(fp) - np.log(freq[pos])
    with np.errstate(over="ignore"):
        out[pos] = (
            5.0 / 16.0 * hs**2 / fp * np.exp(5.0 * log_ratio - 1.25 * np.exp(4.0 * log_ratio))
        )
    return out


def jonswap_spectrum(f: object, hs: float, tp: float, gamma: float = 3.3) -> np.ndarray:
    r"""JONSWAP spectrum in the standard IEC 61400-3 / DNV-RP-C205 form.

    .. math:: S_J(f) = A_\gamma S_{PM}(f)\, \gamma^{\exp\left(-\frac{(f - f_p)^2}
              {2 \sigma^2 f_p^2}\right)}, \quad A_\gamma = 1 - 0.287 \ln\gamma, \quad
              \sigma = \begin{cases} 0.07 & f \le f_p \\ 0.09 & f > f_p \end{cases}

    ``A_gamma`` keeps the zeroth moment at ``Hs^2 / 16``: within 0.3 % for gamma 1-5 (0.24 % at
    3.3), 1.8 % at gamma 7.

    Args:
        f: Frequencies [Hz], any shape, >= 0.
        hs: Significant wave height [m], >= 0.
        tp: Peak period [s], > 0.
        gamma: Peak-enhancement factor [-], >= 1 (1 gives Pierson-Moskowitz).

    Returns:
        Spectral density [m^2/Hz], same shape as ``f``.

    Raises:
        InvalidInputError: Negative or non-finite ``f``, ``hs < 0``, ``tp <= 0``, ``gamma < 1``.
    """
    gamma = as_scalar("gamma", gamma, low=1.0)
    base = pierson_moskowitz_spectrum(f, hs, tp)
    freq = np.asarray(f, dtype=float)
    fp = 1.0 / float(tp)
    sigma = np.where(freq <= fp, 0.07, 0.09)
    with np.errstate(over="ignore"):  # f -> inf: the exponent -> -inf, the factor -> 1
        peak = np.exp(-((freq - fp) ** 2) / (2.0 * sigma**2 * fp**2))
    return (1.0 - 0.287 * math.log(gamma)) * base * gamma**peak


def froude_scale(
    value: object, quantity: str = "length", ratio: float = 10.0, to: str = "lab"
) -> object:
    """Convert between full scale and model (lab) scale by Froude similarity.

    A quantity of dimension ``L^e`` under Froude scaling (equal Froude number, equal density,
    same gravity) scales as ``ratio^e``: lengths ``e = 1``, times and velocities ``1/2``,
    frequencies ``-1/2``, accelerations and angles ``0``, masses and forces ``3``, power
    ``7/2``. ``to="lab"`` divides by ``ratio^e``; ``to="full"`` multiplies.

    Args:
        value: A number, an array, or a :class:`SeaState` (then ``hs``, ``tp``, ``amplitude``
            and ``frequency`` are scaled and ``quantity`` is ignored).
        quantity: One of acceleration, angle, force, frequency, length, mass, power, time,
            velocity.
        ratio: Geometric scale ratio full / model [-], > 0 (10 for the project's 1:10 seas).
        to: ``"lab"`` (full -> model) or ``"full"`` (model -> full).

    Returns:
        The scaled value, of the same type.

    Raises:
        UnknownChoiceError: Unknown ``quantity`` or ``to``.
        InvalidInputError: ``ratio <= 0`` or a non-finite value.
    """
    ratio = as_scalar("ratio", ratio, positive=True)
    check_choice("scaling direction", to, ("lab", "full"))
    sign = -1.0 if to == "lab" else 1.0
    if isinstance(value, SeaState):
        length = ratio**sign
        time = ratio ** (0.5 * sign)
        if value.kind == "regular":
            return SeaState(
                value.name,
                "regular",
                gamma=value.gamma,
                amplitude=value.amplitude * length,
                frequency=value.frequency / time,
            )
        if value.kind == "still":
            return value
        return SeaState(value.name, value.kind, value.hs * length, value.tp * time, value.gamma)
    check_choice("Froude quantity", quantity, _FROUDE_EXPONENTS)
    factor = ratio ** (sign * _FROUDE_EXPONENTS[quantity])
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("value", f"cannot be read as a number: {value!r}") from None
    if not np.all(np.isfinite(array)):
        raise InvalidInputError("value", "has non-finite entries")
    if array.ndim == 0:
        return float(array) * factor
    return array * factor


@dataclass(frozen=True)
class WaveComponents:
    """Harmonic components of a wave field, with analytic elevation and derivatives.

    The elevation at the platform origin is ``eta(t) = sum_i a_i cos(omega_i t + phi_i)``;
    component ``i`` travels in direction ``directions[i]`` (measured from the world x axis
    towards y) with the deep-water wave number ``k_i = omega_i^2 / g``.

    Attributes:
        frequencies: ``(M,)`` [Hz], >= 0.
        amplitudes: ``(M,)`` [m], >= 0.
        phases: ``(M,)`` [rad].
        directions: ``(M,)`` propagation directions [rad]; all zero (along x) when omitted.

    Raises:
        InvalidInputError: Arrays of different lengths, not 1-D, non-finite, or negative
            frequencies or amplitudes.
    """

    frequencies: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray
    directions: np.ndarray | None = None

    def __post_init__(self) -> None:
        count = np.shape(self.frequencies)[0] if np.ndim(self.frequencies) == 1 else -1
        names = ("frequencies", "amplitudes", "phases", "directions")
        for name in names:
            value = getattr(self, name)
            if value is None:
                value = np.zeros(max(count, 0))
            array = np.array(value, dtype=float)  # a private copy: the dataclass is frozen
            if array.ndim != 1 or array.shape[0] != count:
                raise InvalidInputError(
                    name, f"expected a 1-D array matching frequencies ({count},), got {array.shape}"
                )
            if not np.all(np.isfinite(array)):
                raise InvalidInputError(name, "has non-finite entries")
            if name in ("frequencies", "amplitudes") and np.any(array < 0.0):
                raise InvalidInputError(name, "must be >= 0")
            array.flags.writeable = False
            object.__setattr__(self, name, array)

    @property
    def omega(self) -> np.ndarray:
        """Angular frequencies ``2 pi f`` [rad/s]."""
        return 2.0 * np.pi * self.frequencies

    @property
    def wavenumbers(self) -> np.ndarray:
        """Deep-water wave numbers ``omega^2 / g`` [rad/m]."""
        return self.omega**2 / GRAVITY

    @property
    def m0(self) -> float:
        """Variance of the elevation ``sum a_i^2 / 2`` [m^2]."""
        return float(np.sum(self.amplitudes**2) / 2.0)

    @property
    def hs(self) -> float:
        """Significant wave height of the components ``4 sqrt(m0)`` [m]."""
        return 4.0 * math.sqrt(self.m0)

    def __len__(self) -> int:
        return int(self.frequencies.shape[0])

    def _evaluate(self, t: object, order: int) -> np.ndarray | float:
        times = _times(t)
        omega = self.omega
        scale = self.amplitudes * omega**order
        zeros = np.zeros_like(scale)
        # derivative of cos: order 1 -> -sin, order 2 -> -cos
        cos_coef, sin_coef = {0: (scale, zeros), 1: (zeros, -scale), 2: (-scale, zeros)}[order]
        values = harmonic_sum(
            times.reshape(-1), omega, self.phases, cos_coef[:, None], sin_coef[:, None]
        )[:, 0]
        if np.ndim(t) == 0:
            return float(values[0])
        return values.reshape(times.shape)

    def elevation(self, t: object) -> np.ndarray | float:
        """Wave elevation ``eta(t)`` [m] at the origin, for a scalar or an array of times [s]."""
        return self._evaluate(t, 0)

    def velocity(self, t: object) -> np.ndarray | float:
        """Vertical velocity of the surface ``d eta / dt`` [m/s] (analytic)."""
        return self._evaluate(t, 1)

    def acceleration(self, t: object) -> np.ndarray | float:
        """Vertical acceleration of the surface ``d^2 eta / dt^2`` [m/s^2] (analytic)."""
        return self._evaluate(t, 2)


def _times(t: object) -> np.ndarray:
    try:
        times = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError("t", f"cannot be read as a float array: {t!r}") from None
    if not np.all(np.isfinite(times)):
        raise InvalidInputError("t", "has non-finite entries")
    return times


def _seed(seed: object) -> int:
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError("seed", f"expected a non-negative integer, got {seed!r}")
    return int(seed)


_OPTIONS = ("heading",)


def wave_components(state: str | SeaState, seed: int = 0, **options: object) -> WaveComponents:
    """Harmonic lines of a regular wave (one) or of still water (none).

    A regular state gives ``eta = a sin(2 pi f t)`` (the thesis' sec. 4.2 test wave; the seed is
    not used), travelling along ``heading``.

    Args:
        state: A :class:`SeaState` or the name of one of :data:`SEA_STATES`.
        seed: Non-negative integer seed (checked, unused: a regular wave has no random part).
        **options: ``heading`` (propagation direction from the platform x axis [rad], default 0).

    Returns:
        The :class:`WaveComponents`.

    Raises:
        UnknownChoiceError: Unknown sea-state name.
        UnknownOptionError: Unknown keyword.
        InvalidInputError: Bad seed or option value, or an irregular sea (its record comes from
            :func:`~redundancy.motion.platform_motion` or
            :class:`~redundancy.motion.spectral_sea.DirectionalSea`).
    """
    check_options("wave_components", options, _OPTIONS)
    state = sea_state(state)
    _seed(seed)
    heading = as_scalar("heading", options.get("heading", 0.0))
    if state.kind == "still" or state.hs == 0.0:
        empty = np.zeros(0)
        return WaveComponents(empty, empty.copy(), empty.copy(), empty.copy())
    if state.kind == "regular":
        one = np.ones(1)
        return WaveComponents(
            state.frequency * one, state.amplitude * one, -0.5 * np.pi * one, heading * one
        )
    raise InvalidInputError(
        "state",
        f"{state.name!r} is an irregular sea: a continuous-spectrum record, not a set of lines "
        "(use platform_motion or spectral_sea.DirectionalSea)",
    )
