r"""Irregular seas as continuous-spectrum records: FFT synthesis of a directional Gaussian sea.

A record of length ``T`` is synthesised on the Fourier grid of its FFT period ``P >= T``
(``P = n h``, ``n`` a fast FFT length, ``h`` the record step): component ``k`` sits at
``f_k = k / P``, so the spacing ``1 / P`` is never wider than ``1 / T`` and no estimator that sees
the record can resolve its lines (the usual random-amplitude, random-phase synthesis: its
amplitudes are complex Gaussian, so over its length the record has the statistics of the
stationary Gaussian sea, to the averaging of the spectrum over each bin). The signal is
periodic with period ``P``: its end joins its start smoothly, and nothing inside ``[0, T]``
repeats. A record is one realisation per seed *and* length: the same seed with another
length gives another grid, another sea.

Spectrum and cut-off. The elevation spectrum is any one-sided :class:`SeaSpectrum`: JONSWAP
(Pierson-Moskowitz for gamma = 1), or a sum of them such as swell plus wind sea, at lab or full
scale (a JONSWAP :class:`~redundancy.motion.SeaState` is turned into one). It is kept between
``band = (low, high)`` multiples of the peak frequency (of a sum: ``low`` times the lowest and
``high`` times the highest peak frequency of its parts), default ``(0, 10)``: the whole
``f^-5`` tail up to ``10 f_p``. Why that upper cut, and why the record carries it explicitly:

* the elevation variance above ``10 f_p`` is ``1.25 A_gamma (f_p / f_c)^4 = 8e-5`` of ``m0``
  (``S ~ 5/16 H_s^2 f_p^4 f^-5`` there), 0.9 % of the heave RMS: nothing a controller cares about;
* at the lab scale ``10 f_p`` is 3.9-5.3 Hz, waves 6-10 cm long under a 1 m platform (a floater
  does not follow them), and the upper end of what a hydraulic motion platform reproduces;
* but the acceleration spectrum of an ``f^-5`` tail falls only as ``f^-1``, so every octave of
  tail adds the same acceleration variance: the accelerometer sees the tail up to the cut, and
  estimation bounds depend on where it is. It is therefore part of the spectrum the motion
  reports (:meth:`PlatformMotion.cross_spectrum`) rather than an accident of the synthesis, and
  ``band=(0.6, 4.0)`` reproduces the band-limited sea of earlier versions for comparison.

Energies. Component ``k`` carries the energy of its bin ``[f_k - 1/(2P), f_k + 1/(2P)]``
clipped to the band, integrated by 4-point Gauss-Legendre quadrature, so the record's expected
periodogram is the target averaged over each bin and its total variance is the band integral.

Directional spreading (cos-2s about ``heading``, as before). The platform responds to each
direction ``beta`` through functions of ``g(beta) = (1, cos beta, sin beta, sin beta cos
beta)`` only (see :mod:`redundancy.motion.platform_motion`), so a short-crested Gaussian sea
``A(f, beta)`` of spectrum ``S(f) D(beta)`` enters through four moment processes ``int A(f,
beta) g(beta) dbeta``. They are jointly Gaussian with covariance ``S(f) df M``,

.. math:: M = \int g(\beta) g(\beta)^T D(\beta)\, d\beta, \qquad
          D(\beta) \propto \cos^{2s}\frac{\beta - \beta_0}{2}

which :func:`spreading_moments` gives in closed form from the Fourier coefficients of the
cos-2s law, ``E cos(n theta) = prod_{j<n} (s - j) / (s + 1 + j)``. Each component draws the four
complex amplitudes ``C_k = sqrt(E_k) F (xi_k + i zeta_k)``, ``F F^T = M``, ``xi, zeta ~ N(0, I)``:
``E[C_k C_k^H] = 2 E_k M``, Rayleigh amplitudes and uniform phases. Any linear response ``x_c =
sum_b H_cb(f) (moment b)`` then has the one-sided cross-spectral density ``S(f) H M H^H``.

Derivatives. Velocity and acceleration come from the same amplitudes times ``i omega`` and
``-omega^2``, through the same inverse FFT, so on the record grid they are the exact derivatives
of the pose's trigonometric interpolant; between samples
:class:`~redundancy.motion.record.HermiteRecord` interpolates (quintic Hermite).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import fft

from .._validation import as_scalar
from ..errors import InvalidInputError
from .sea_states import SeaState
from .waves import jonswap_spectrum

__all__ = [
    "DEFAULT_BAND",
    "DEFAULT_DURATION",
    "DirectionalSea",
    "SeaSpectrum",
    "record_step",
    "sea_spectrum",
    "spreading_moments",
]

DEFAULT_BAND = (0.0, 10.0)
"""Default band of an irregular sea, multiples of the peak frequency (see the module notes)."""

DEFAULT_DURATION = 3600.0
"""Default record length [s]: one hour, the usual length of a stationary sea state."""

SAMPLES_PER_PERIOD = 8
"""Record samples per period at the upper cut-off, at least, of the default record step."""

_MIN_SAMPLES_PER_PERIOD = 6  # coarsest record step accepted (see record_step)
_GRID = 0.01  # [s] default record steps are 0.01 * 2^k or 0.01 / m: 100 Hz times fall on sub-steps
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)


@dataclass(frozen=True)
class SeaSpectrum:
    r"""A one-sided surface-elevation spectrum: a sum of JONSWAP / PM parts, or a regular line.

    Build it with :meth:`jonswap`, :meth:`pierson_moskowitz`, :meth:`regular`,
    :func:`sea_spectrum` (from a sea state) or ``a + b`` (e.g. swell plus wind sea). Calling it
    gives the density, so it can be handed to :mod:`redundancy.estimation.bounds` as it is.

    .. math:: S(f) = \sum_j S_J(f; H_{s,j}, T_{p,j}, \gamma_j)

    with ``S_J`` :func:`~redundancy.motion.jonswap_spectrum`.

    Attributes:
        name: Label.
        parts: ``(hs [m], tp [s], gamma [-])`` of each JONSWAP part (gamma 1: PM).
        line: ``(frequency [Hz], amplitude [m])`` of a regular wave, or ``None``.
    """

    name: str
    parts: tuple[tuple[float, float, float], ...] = ()
    line: tuple[float, float] | None = None

    @classmethod
    def jonswap(cls, hs: float, tp: float, gamma: float = 3.3, name: str = "") -> SeaSpectrum:
        """JONSWAP sea of significant height ``hs`` [m] and peak period ``tp`` [s]."""
        hs = as_scalar("hs", hs, positive=True)
        tp = as_scalar("tp", tp, positive=True)
        gamma = as_scalar("gamma", gamma, low=1.0)
        return cls(name or f"JONSWAP Hs {hs:g} Tp {tp:g} g {gamma:g}", ((hs, tp, gamma),))

    @classmethod
    def pierson_moskowitz(cls, hs: float, tp: float, name: str = "") -> SeaSpectrum:
        """Pierson-Moskowitz (fully developed) sea: JONSWAP with gamma 1."""
        return cls.jonswap(hs, tp, 1.0, name or f"PM Hs {hs:g} Tp {tp:g}")

    @classmethod
    def regular(cls, frequency: float, amplitude: float, name: str = "") -> SeaSpectrum:
        """A regular wave ``amplitude sin(2 pi frequency t)`` (a line, no continuous part)."""
        f = as_scalar("frequency", frequency, positive=True)
        a = as_scalar("amplitude", amplitude, positive=True)
        return cls(name or f"regular {f:g} Hz {a:g} m", (), (f, a))

    def __add__(self, other: SeaSpectrum) -> SeaSpectrum:
        if not isinstance(other, SeaSpectrum):
            return NotImplemented
        if self.line is not None or other.line is not None:
            raise InvalidInputError("other", "a regular wave cannot be added to a sea")
        return SeaSpectrum(f"{self.name} + {other.name}", self.parts + other.parts)

    @property
    def is_regular(self) -> bool:
        """Whether this is a line (regular wave)."""
        return self.line is not None

    @property
    def variance(self) -> float:
        """Elevation variance [m^2] (``Hs^2 / 16`` summed, or ``a^2 / 2``)."""
        if self.line is not None:
            return 0.5 * self.line[1] ** 2
        return sum(hs * hs / 16.0 for hs, _, _ in self.parts)

    @property
    def peak_frequency(self) -> float:
        """Frequency [Hz] of the largest spectral peak (or of the line)."""
        if self.line is not None:
            return self.line[0]
        candidates = np.array([1.0 / tp for _, tp, _ in self.parts])
        return float(candidates[np.argmax(self(candidates))])

    def cutoff(self, band: tuple[float, float]) -> tuple[float, float]:
        """``(low, high)`` [Hz]: ``band[0]`` times the lowest, ``band[1]`` the highest peak."""
        if self.line is not None:
            raise InvalidInputError("spectrum", "a regular wave has no band")
        peaks = [1.0 / tp for _, tp, _ in self.parts]
        return band[0] * min(peaks), band[1] * max(peaks)

    def __call__(self, f: object) -> np.ndarray:
        """``S(f)`` [m^2/Hz] at frequencies ``f`` [Hz] (zero for a regular wave)."""
        freq = np.abs(np.asarray(f, dtype=float))
        out = np.zeros_like(freq)
        for hs, tp, gamma in self.parts:
            out = out + jonswap_spectrum(freq, hs, tp, gamma)
        return out


def sea_spectrum(state: SeaState | SeaSpectrum) -> SeaSpectrum:
    """The :class:`SeaSpectrum` of an irregular sea (a JONSWAP state with ``hs > 0``).

    Raises:
        InvalidInputError: A regular, still or zero-height state, or a regular line.
    """
    if isinstance(state, SeaSpectrum):
        if state.is_regular or not state.parts:
            raise InvalidInputError("state", f"expected an irregular sea, got {state.name!r}")
        return state
    if not isinstance(state, SeaState) or state.kind != "jonswap" or state.hs <= 0.0:
        raise InvalidInputError("state", f"expected a JONSWAP sea with hs > 0, got {state!r}")
    return SeaSpectrum(state.name, ((state.hs, state.tp, state.gamma),))


def record_step(high: float, step: float | None = None) -> float:
    """The record step for an upper cut-off ``high`` [Hz].

    By default the largest ``0.01 * 2^k`` s (``k >= 0``), or else ``0.01 / m`` s (``m`` a
    positive integer), with at least :data:`SAMPLES_PER_PERIOD` samples per period of ``high``:
    20 ms for every lab sea (cut-offs 3.9-5.3 Hz, 9.5-12.6 samples per period). 100 Hz and
    1 kHz sample times are then exact sub-multiples of the step (the fast even-grid path of
    :class:`~redundancy.motion.record.HermiteRecord`). The quintic Hermite interpolation error
    at 8 samples per period is 5e-6 of a harmonic's amplitude, 2e-5 of its rate and 2e-4 of its
    acceleration, and falls as the 6th, 5th and 4th power of the frequency below the cut
    (1e-11, 2e-10 and 2e-8 at the peak of a lab sea): only the tail's acceleration sees it,
    some 1e-4 of the record's acceleration RMS, far below any accelerometer's noise.
    A coarser grid costs less (an hour of the lab sea's record is one FFT of 180,000 points
    per channel and derivative) and the interpolation from it is as fast.

    Args:
        high: Highest frequency of the record [Hz], > 0.
        step: A requested step [s], or ``None``.

    Returns:
        The step [s].

    Raises:
        InvalidInputError: ``step`` gives fewer than 6 samples per period of ``high``.
    """
    if step is None:
        longest = 1.0 / (SAMPLES_PER_PERIOD * high)
        if longest >= _GRID:
            return _GRID * 2.0 ** math.floor(math.log2(longest / _GRID) + 1e-12)
        return _GRID / math.ceil(_GRID / longest - 1e-12)
    step = as_scalar("record_step", step, positive=True)
    if step * high * _MIN_SAMPLES_PER_PERIOD > 1.0 + 1e-12:
        raise InvalidInputError(
            "record_step",
            f"{step:g} s gives {1.0 / (step * high):.2f} samples per period of the upper "
            f"cut-off {high:.4g} Hz; at least {_MIN_SAMPLES_PER_PERIOD} are needed",
        )
    return step


def spreading_moments(spreading: float, heading: float = 0.0) -> np.ndarray:
    r"""Second moments of ``g = (1, cos b, sin b, sin b cos b)`` under cos-2s spreading.

    .. math:: M = E[g(\beta) g(\beta)^T], \quad \beta = \beta_0 + \theta, \quad
              E\cos n\theta = \prod_{j=0}^{n-1} \frac{s - j}{s + 1 + j}, \quad E\sin n\theta = 0

    with the products of ``g`` written as sums of ``cos(n beta)``, ``sin(n beta)``, ``n <= 4``.

    Args:
        spreading: Exponent ``s`` of ``D ~ cos^(2s)(theta / 2)`` [-], >= 0 (0: uniform over
            all directions; ``inf``: long-crested).
        heading: Mean direction ``beta_0`` [rad] from the platform x axis.

    Returns:
        ``(4, 4)`` symmetric positive semi-definite matrix [-].
    """
    s = float(spreading)
    if math.isinf(s):
        coefficient = np.ones(5)
    else:
        coefficient = np.array(
            [math.prod((s - j) / (s + 1 + j) for j in range(n)) for n in range(5)]
        )
    n = np.arange(5)
    c = coefficient * np.cos(n * heading)  # E cos(n beta)
    z = coefficient * np.sin(n * heading)  # E sin(n beta)
    m = np.empty((4, 4))
    m[0] = [1.0, c[1], z[1], 0.5 * z[2]]
    m[1, 1] = 0.5 + 0.5 * c[2]
    m[1, 2] = 0.5 * z[2]
    m[1, 3] = 0.25 * (z[3] + z[1])
    m[2, 2] = 0.5 - 0.5 * c[2]
    m[2, 3] = 0.25 * (c[1] - c[3])
    m[3, 3] = 0.125 * (1.0 - c[4])
    upper = np.triu_indices(4, 1)
    m[(upper[1], upper[0])] = m[upper]
    return m


def _factor(matrix: np.ndarray) -> np.ndarray:
    """``F`` with ``F F^T = matrix`` for a symmetric positive semi-definite matrix."""
    values, vectors = np.linalg.eigh(matrix)
    return vectors * np.sqrt(np.clip(values, 0.0, None))


class DirectionalSea:
    """One seeded record of a short-crested irregular sea: its grid, spectrum and amplitudes.

    Args:
        state: A JONSWAP :class:`SeaState` or any irregular :class:`SeaSpectrum` (JONSWAP,
            PM, sums such as swell plus wind sea; lab or full scale).
        seed: Non-negative integer seed.
        duration: Record length ``T`` [s], > 0.
        band: ``(low, high)`` multiples of the peak frequency (:meth:`SeaSpectrum.cutoff`),
            ``0 <= low < 1 < high``.
        heading: Mean wave direction from the platform x axis [rad].
        spreading: cos-2s exponent [-], >= 0 or ``inf``.
        step: Record step [s], or ``None`` for :func:`record_step`'s default.

    Attributes:
        state: The sea as given.
        density: Its :class:`SeaSpectrum` (uncut).
        low, high: The band [Hz].
        step: Record step ``h`` [s].
        points: FFT length ``n`` (a fast length with ``n h >= T``).
        period: ``P = n h >= T`` [s], the period of the synthesised signal.
        spacing: Component spacing ``1 / P`` [Hz] (``<= 1 / T``).
        frequencies: ``(K,)`` component frequencies ``k / P``, ``k = 1..K`` [Hz].
        energies: ``(K,)`` elevation variance of each bin [m^2].
        moments: ``(4, 4)`` directional moment matrix :func:`spreading_moments`.
        amplitudes: ``(K, 4)`` complex amplitudes of the four moment processes [m].
    """

    def __init__(
        self,
        state: SeaState,
        seed: int,
        duration: float,
        band: tuple[float, float] = DEFAULT_BAND,
        heading: float = 0.0,
        spreading: float = 10.0,
        step: float | None = None,
    ) -> None:
        self.state = state
        self.density = sea_spectrum(state)
        self.seed = int(seed)
        self.duration = float(duration)
        self.heading = float(heading)
        self.spreading = float(spreading)
        self.low, self.high = self.density.cutoff(band)
        self.step = record_step(self.high, step)
        self.points = fft.next_fast_len(max(2, math.ceil(self.duration / self.step - 1e-9)), True)
        self.period = self.points * self.step
        self.spacing = 1.0 / self.period
        count = math.floor(self.high / self.spacing + 0.5)  # bins starting below the cut
        self.frequencies = self.spacing * np.arange(1, count + 1)
        self.energies = self._bin_energies()
        self.moments = spreading_moments(self.spreading, self.heading)
        rng = np.random.default_rng(self.seed)
        draws = rng.standard_normal((count, 2, 4))
        unit = (draws[:, 0] + 1j * draws[:, 1]) @ _factor(self.moments).T
        self.amplitudes = np.sqrt(self.energies)[:, None] * unit
        for array in (self.frequencies, self.energies, self.amplitudes):
            array.flags.writeable = False

    def _bin_energies(self) -> np.ndarray:
        lower = np.clip(self.frequencies - 0.5 * self.spacing, self.low, self.high)
        upper = np.clip(self.frequencies + 0.5 * self.spacing, self.low, self.high)
        half = 0.5 * (upper - lower)
        nodes = (0.5 * (upper + lower))[:, None] + half[:, None] * _GAUSS_NODES
        return half * (self.density(nodes) @ _GAUSS_WEIGHTS)

    def spectrum(self, f: np.ndarray) -> np.ndarray:
        """Elevation spectrum ``S(f)`` [m^2/Hz] of the record: the density in the band, else 0."""
        f = np.asarray(f, dtype=float)
        inside = (f >= self.low) & (f <= self.high) & (f > 0.0)
        out = np.zeros(f.shape)
        out[inside] = self.density(f[inside])
        return out

    def synthesise(self, lines: np.ndarray) -> np.ndarray:
        r"""Samples of the signals with one-sided complex amplitudes ``lines`` at the components.

        .. math:: x_c(t_m) = \mathrm{Re} \sum_k L_{kc} e^{2 \pi i f_k t_m}, \quad
                  \dot x_c = \mathrm{Re} \sum_k i \omega_k L_{kc} e^{\dots}, \quad
                  \ddot x_c = -\mathrm{Re} \sum_k \omega_k^2 L_{kc} e^{\dots}

        on ``t_m = m h``, ``m = 0 .. n - 1``, by one inverse real FFT of length ``n`` per
        signal and derivative.

        Args:
            lines: ``(K, C)`` complex amplitudes.

        Returns:
            ``(3, C, n)`` values, rates and accelerations, channel-major.
        """
        count, channels = lines.shape
        omega = 2.0 * np.pi * self.frequencies
        spectrum = np.zeros((3, channels, self.points // 2 + 1), dtype=complex)
        scaled = (0.5 * self.points) * lines.T  # irfft: x_m = (2 / n) Re sum_k X_k e^(...)
        spectrum[0, :, 1 : count + 1] = scaled
        spectrum[1, :, 1 : count + 1] = scaled * (1j * omega)
        spectrum[2, :, 1 : count + 1] = scaled * -(omega**2)
        return fft.irfft(spectrum, n=self.points, axis=-1)
