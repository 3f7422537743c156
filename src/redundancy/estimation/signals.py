r"""Test signals for the motion estimators: continuous-spectrum seas, 6-DOF platform motion, a grid.

An estimator is only as well tested as its signals. These are built so that no record is a
resolvable sum of lines and the spectrum's tail is not cut:

* :class:`SeaSpectrum`: a one-sided surface-elevation spectrum ``S(f)`` [m^2/Hz] (JONSWAP,
  Pierson-Moskowitz, a sum of them such as swell plus wind sea, or a regular wave's line), a
  plain callable, so it can be handed to :mod:`redundancy.estimation.bounds` as it is.
* :func:`synthesize_motion`: random-amplitude, random-phase FFT synthesis over the whole record
  (component spacing ``1 / duration``, every bin from ``1 / duration`` to the Nyquist frequency,
  so the full ``f^-5`` tail), each frequency travelling in a direction drawn from a cos-2s
  spreading function, through the response operators of :mod:`redundancy.motion.platform_motion`
  (heave follows the surface, surge/sway the orbital motion, roll/pitch/yaw the slope averaged
  over the footprint). It returns :class:`~redundancy.motion.MotionSamples` that
  :meth:`redundancy.motion.Imu.measure` takes, and the pose cross-spectral density
  ``S_ij(f)`` of the simulated motion (:meth:`SynthesizedMotion.cross_spectrum`, pose order
  x, y, z, roll, pitch, yaw), the spectrum the bounds are computed for.
* :func:`test_grid`: the seas x grades x seeds on which the estimators are tuned (``"tune"``) and
  reported (``"held-out"``); nothing is tuned per case.

With complex amplitudes ``A_k`` (circular Gaussian, ``E|A_k|^2 = 2 S(f_k) df``) the elevation is
``eta(t) = Re sum_k A_k e^{i omega_k t}`` and each pose coordinate ``j`` is
``Re sum_k H_j(f_k, beta_k) A_k e^{i omega_k t}`` with

.. math:: H_z = G_z, \quad H_x = -i G_x \cos\beta, \quad H_y = -i G_y \sin\beta, \quad
          H_\phi = -i G_\phi W k \sin\beta, \quad H_\theta = i G_\theta W k \cos\beta, \quad
          H_\psi = G_\psi W k \sin\beta \cos\beta

``k = omega^2 / g``, ``W = exp(-(k l)^2 / 2)`` (the response operators of
:func:`redundancy.motion.platform_motion`, same default gains).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .._validation import as_scalar, check_options
from ..errors import InvalidInputError

__all__ = [
    "GridCase",
    "MotionTruth",
    "SeaSpectrum",
    "SynthesizedMotion",
    "motion_truth",
    "synthesize_motion",
    "test_grid",
]

GRAVITY = 9.81
GAINS = {
    "heave_gain": 1.0,
    "surge_gain": 0.5,
    "sway_gain": 0.5,
    "roll_gain": 0.5,
    "pitch_gain": 0.5,
    "yaw_gain": 0.2,
    "averaging_length": 0.25,
}
"""Response-operator gains, as :func:`redundancy.motion.platform_motion` uses by default."""


@dataclass(frozen=True)
class SeaSpectrum:
    """A one-sided surface-elevation spectrum: a sum of JONSWAP / PM parts, or a regular line.

    Build it with :meth:`jonswap`, :meth:`pierson_moskowitz`, :meth:`regular` or ``a + b``
    (e.g. swell plus wind sea).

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
        f = np.geomspace(1e-3, 10.0, 4000)
        return float(f[np.argmax(self(f))])

    def __call__(self, f: object) -> np.ndarray:
        """``S(f)`` [m^2/Hz] at frequencies ``f`` [Hz] (zero for a regular wave)."""
        from ..motion import jonswap_spectrum

        freq = np.asarray(f, dtype=float)
        out = np.zeros_like(freq)
        for hs, tp, gamma in self.parts:
            out = out + jonswap_spectrum(np.abs(freq), hs, tp, gamma)
        return out


def _spread(rng: np.random.Generator, count: int, spreading: float) -> np.ndarray:
    """Directions from ``D(beta) ~ cos^(2s)(beta / 2)`` by inverse-CDF sampling."""
    if math.isinf(spreading):
        return np.zeros(count)
    grid = np.linspace(-math.pi, math.pi, 4097)
    pdf = np.cos(grid / 2.0) ** (2.0 * spreading)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (pdf[1:] + pdf[:-1]))])
    return np.interp(rng.uniform(size=count), cdf / cdf[-1], grid)


def _responses(f: np.ndarray, beta: np.ndarray, gains: dict[str, float]) -> np.ndarray:
    """``(6, ...)`` complex response operators of the pose to the elevation (module docstring)."""
    k = (2.0 * math.pi * f) ** 2 / GRAVITY
    wk = k * np.exp(-0.5 * (k * gains["averaging_length"]) ** 2)
    cb, sb = np.cos(beta), np.sin(beta)
    one = np.ones(np.broadcast(f, beta).shape)
    return np.stack(
        [
            -1j * gains["surge_gain"] * cb * one,
            -1j * gains["sway_gain"] * sb * one,
            gains["heave_gain"] * one + 0j,
            -1j * gains["roll_gain"] * wk * sb,
            1j * gains["pitch_gain"] * wk * cb,
            gains["yaw_gain"] * wk * sb * cb + 0j,
        ]
    )


@dataclass(frozen=True)
class SynthesizedMotion:
    """A synthesised platform-motion record and the spectrum it was drawn from.

    Attributes:
        samples: :class:`~redundancy.motion.MotionSamples` (pose about the neutral height).
        spectrum: The elevation spectrum.
        heading: Mean wave direction from the platform x axis [rad].
        spreading: cos-2s exponent ``s`` [-] (``inf``: long-crested).
        gains: Response-operator gains.
        neutral_height: Height of the neutral pose [m].
        spacing: Component spacing ``1 / duration`` [Hz].
    """

    samples: object
    spectrum: SeaSpectrum
    heading: float
    spreading: float
    gains: dict[str, float] = field(repr=False)
    neutral_height: float
    spacing: float

    def cross_spectrum(self, f: object) -> np.ndarray:
        """``(F, 6, 6)`` one-sided cross-spectral density of the pose deviation [m^2/Hz, ...].

        ``S_ij(f) = S(f) E_beta[H_i H_j^*]`` over the spreading function; Hermitian per
        frequency, real on the diagonal. Pose order x, y, z, roll, pitch, yaw.
        """
        freq = np.atleast_1d(np.asarray(f, dtype=float))
        if math.isinf(self.spreading):
            beta = np.array([self.heading])
            weight = np.ones(1)
        else:
            beta = np.linspace(-math.pi, math.pi, 721)
            weight = np.cos(beta / 2.0) ** (2.0 * self.spreading)
            weight /= weight.sum()
            beta = beta + self.heading
        h = _responses(freq[:, None], beta[None, :], self.gains)  # (6, F, B)
        cross = np.einsum("ifb,jfb,b->fij", h, np.conj(h), weight)
        return cross * self.spectrum(freq)[:, None, None]

    def axis_spectrum(self, axis: int) -> Callable[[np.ndarray], np.ndarray]:
        """``S_jj(f)`` of one pose coordinate as a callable (for the bounds)."""
        if not 0 <= axis < 6:
            raise InvalidInputError("axis", f"expected 0..5, got {axis!r}")

        if math.isinf(self.spreading):
            beta = np.array([self.heading])
            weight = np.ones(1)
        else:
            beta = np.linspace(-math.pi, math.pi, 721)
            weight = np.cos(beta / 2.0) ** (2.0 * self.spreading)
            weight /= weight.sum()
            beta = beta + self.heading
        # |H_j|^2 = (frequency part)^2 (direction part)^2: average the direction part once
        unit = _responses(np.ones(1), beta, {**self.gains, "averaging_length": 0.0})[:, :]
        direction = np.abs(unit) ** 2 @ weight  # (6,) at k = omega^2 / g of f = 1 Hz
        k1 = (2.0 * math.pi) ** 2 / GRAVITY

        def spectrum(f: np.ndarray) -> np.ndarray:
            freq = np.abs(np.asarray(f, dtype=float))
            out = self.spectrum(freq) * direction[axis]
            if axis >= 3:  # slope responses scale with (W k)^2
                k = (2.0 * math.pi * freq) ** 2 / GRAVITY
                wk = k * np.exp(-0.5 * (k * self.gains["averaging_length"]) ** 2)
                out = out * (wk / k1) ** 2
            return out

        return spectrum

    def heave_spectrum(self, f: object) -> np.ndarray:
        """Heave spectrum ``S_zz(f)`` [m^2/Hz]."""
        return self.axis_spectrum(2)(f)


def synthesize_motion(
    spectrum: SeaSpectrum,
    duration: float,
    dt: float = 0.01,
    seed: int = 0,
    **options: object,
) -> SynthesizedMotion:
    """Six-DOF platform motion from a sea spectrum by FFT synthesis (module docstring).

    Args:
        spectrum: The elevation spectrum (a :class:`SeaSpectrum`).
        duration: Record length [s]; the component spacing is ``1 / duration``.
        dt: Sample period [s].
        seed: Seed of amplitudes, phases and directions.
        **options: ``heading`` [rad] (0), ``spreading`` (10; ``inf`` long-crested; a regular
            wave defaults to ``inf``), ``neutral_height`` [m] (1.0), and any gain of
            :data:`GAINS`.

    Returns:
        :class:`SynthesizedMotion`.

    Raises:
        InvalidInputError: Bad duration, dt or options.
        UnknownOptionError: Unknown option.
    """
    from ..motion import MotionSamples

    check_options("synthesize_motion", options, ("heading", "spreading", "neutral_height", *GAINS))
    duration = as_scalar("duration", duration, positive=True)
    dt = as_scalar("dt", dt, positive=True)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError("seed", f"expected a non-negative integer, got {seed!r}")
    gains = dict(GAINS)
    for name in GAINS:
        if name in options:
            gains[name] = as_scalar(name, options[name], nonnegative=True)
    heading = as_scalar("heading", options.get("heading", 0.0))
    default_spread = math.inf if spectrum.is_regular else 10.0
    spreading = float(options.get("spreading", default_spread))  # type: ignore[arg-type]
    if math.isnan(spreading) or spreading < 0.0:
        raise InvalidInputError("spreading", f"must be >= 0 (or inf), got {spreading}")
    neutral = as_scalar("neutral_height", options.get("neutral_height", 1.0))
    n = int(math.floor(duration / dt + 1e-9))
    if n < 4:
        raise InvalidInputError("duration", f"needs at least 4 samples, got {n}")
    time = np.arange(n) * dt
    rng = np.random.default_rng([int(seed), 11])
    if spectrum.is_regular:
        f0, a0 = spectrum.line  # type: ignore[misc]
        w0 = 2.0 * math.pi * f0
        h = _responses(np.array([f0]), np.array([heading]), gains)[:, 0]
        # eta = a sin(w t) = Re(-i a e^{iwt})
        c = h * (-1j * a0)
        e = np.exp(1j * w0 * time)
        pose = (c[None, :] * e[:, None]).real
        vel = (1j * w0 * c[None, :] * e[:, None]).real
        acc = (-(w0**2) * c[None, :] * e[:, None]).real
    else:
        record = n * dt
        m = n // 2 + 1
        f = np.arange(m) / record
        df = 1.0 / record
        s = spectrum(f)
        s[0] = 0.0
        if n % 2 == 0:
            s[-1] = 0.0
        amplitude = np.sqrt(s * df) * (rng.standard_normal(m) + 1j * rng.standard_normal(m))
        beta = heading + _spread(rng, m, spreading)
        h = _responses(f, beta, gains)  # (6, m)
        w = 2.0 * math.pi * f
        coef = h * amplitude[None, :]
        # x(t_n) = Re sum_k C_k e^{i w_k t_n}; irfft(c, n) = (1/n) sum c_k e^{...} (Hermitian)
        scale = n / 2.0
        pose = np.fft.irfft(coef * scale, n, axis=1).T
        vel = np.fft.irfft(1j * w * coef * scale, n, axis=1).T
        acc = np.fft.irfft(-(w**2) * coef * scale, n, axis=1).T
    pose = pose.copy()
    pose[:, 2] += neutral
    samples = MotionSamples(time, pose, np.ascontiguousarray(vel), np.ascontiguousarray(acc))
    return SynthesizedMotion(samples, spectrum, heading, spreading, gains, neutral, 1.0 / (n * dt))


@dataclass(frozen=True)
class MotionTruth:
    """True motion in the quantities a motion reference unit reports.

    Attributes:
        roll, pitch, yaw: ``(N,)`` [rad].
        heave: ``(N,)`` ``z - neutral`` [m].
        surge, sway: ``(N,)`` horizontal displacement in the level frame turned by the yaw
            (heading-following) [m].
        heave_rate, surge_rate, sway_rate: ``(N,)`` their rates [m/s] (world-frame velocity
            turned by the yaw).
    """

    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    heave: np.ndarray
    surge: np.ndarray
    sway: np.ndarray
    heave_rate: np.ndarray
    surge_rate: np.ndarray
    sway_rate: np.ndarray


def motion_truth(samples: object, neutral_height: float = 1.0) -> MotionTruth:
    """The :class:`MotionTruth` of platform-origin motion samples (``MotionSamples``)."""
    pose = np.asarray(samples.pose, dtype=float)  # type: ignore[attr-defined]
    vel = np.asarray(samples.velocity, dtype=float)  # type: ignore[attr-defined]
    c, s = np.cos(pose[:, 5]), np.sin(pose[:, 5])
    return MotionTruth(
        roll=pose[:, 3].copy(),
        pitch=pose[:, 4].copy(),
        yaw=pose[:, 5].copy(),
        heave=pose[:, 2] - neutral_height,
        surge=c * pose[:, 0] + s * pose[:, 1],
        sway=-s * pose[:, 0] + c * pose[:, 1],
        heave_rate=vel[:, 2].copy(),
        surge_rate=c * vel[:, 0] + s * vel[:, 1],
        sway_rate=-s * vel[:, 0] + c * vel[:, 1],
    )


@dataclass(frozen=True)
class GridCase:
    """One cell of the estimator test grid.

    Attributes:
        name: Label of the sea.
        spectrum: Elevation spectrum.
        grade: IMU grade name.
        split: ``"tune"`` (defaults were chosen looking at these) or ``"held-out"``.
        kind: ``"jonswap"``, ``"pm"``, ``"bimodal"`` or ``"regular"``.
        heading: Mean wave direction [rad].
    """

    name: str
    spectrum: SeaSpectrum
    grade: str
    split: str
    kind: str
    heading: float = 0.0


_LAB = {"calm": (0.10, 1.90), "moderate": (0.20, 2.21), "rough": (0.25, 2.53)}


def _seas() -> list[tuple[str, SeaSpectrum, str, str]]:
    """``(name, spectrum, split, kind)`` of the grid's seas."""
    seas: list[tuple[str, SeaSpectrum, str, str]] = []
    for name, (hs, tp) in _LAB.items():
        seas.append((name, SeaSpectrum.jonswap(hs, tp, name=name), "held-out", "jonswap"))
    seas += [
        ("jonswap-tp1.2", SeaSpectrum.jonswap(0.05, 1.2), "tune", "jonswap"),
        ("jonswap-tp4", SeaSpectrum.jonswap(0.4, 4.0), "tune", "jonswap"),
        ("jonswap-tp12", SeaSpectrum.jonswap(2.0, 12.0), "tune", "jonswap"),
        ("jonswap-g5-tp7", SeaSpectrum.jonswap(1.5, 7.0, 5.0), "held-out", "jonswap"),
        ("pm-tp3", SeaSpectrum.pierson_moskowitz(0.3, 3.0), "tune", "pm"),
        ("pm-tp1", SeaSpectrum.pierson_moskowitz(0.03, 1.0), "held-out", "pm"),
        ("pm-tp8", SeaSpectrum.pierson_moskowitz(1.5, 8.0), "held-out", "pm"),
        ("pm-tp20", SeaSpectrum.pierson_moskowitz(3.0, 20.0), "held-out", "pm"),
        (
            "swell+wind-a",
            SeaSpectrum.jonswap(1.0, 14.0, 5.0) + SeaSpectrum.jonswap(1.5, 6.0),
            "tune",
            "bimodal",
        ),
        (
            "swell+wind-b",
            SeaSpectrum.jonswap(0.12, 4.0, 5.0) + SeaSpectrum.jonswap(0.15, 1.8),
            "held-out",
            "bimodal",
        ),
        ("regular-0.1", SeaSpectrum.regular(0.1, 0.5), "tune", "regular"),
        ("regular-0.5", SeaSpectrum.regular(0.5, 0.05), "tune", "regular"),
        ("regular-0.05", SeaSpectrum.regular(0.05, 1.0), "held-out", "regular"),
        ("regular-0.3", SeaSpectrum.regular(0.3, 0.1), "held-out", "regular"),
        ("regular-1.0", SeaSpectrum.regular(1.0, 0.02), "held-out", "regular"),
    ]
    return seas


def test_grid(
    grades: Sequence[str] = ("legacy", "modern", "tactical"), split: str | None = None
) -> list[GridCase]:
    """The estimator test grid: every sea of the grid with every grade.

    Lab seas (calm, moderate, rough: DESIGN.md) and full-scale seas, peak periods 1-20 s,
    JONSWAP (gamma 3.3 and 5), Pierson-Moskowitz, swell plus wind sea, regular waves
    0.05-1 Hz. Gyro biases of the legacy grade reach 0.005 rad/s. ``split`` selects the tuning
    or held-out half; the lab JONSWAP seas, on which DESIGN.md's figures are quoted, are
    held out.

    Args:
        grades: IMU grade names.
        split: ``"tune"``, ``"held-out"`` or ``None`` (both).
    """
    if split not in (None, "tune", "held-out"):
        raise InvalidInputError("split", f"expected 'tune', 'held-out' or None, got {split!r}")
    return [
        GridCase(name, spectrum, grade, part, kind)
        for name, spectrum, part, kind in _seas()
        for grade in grades
        if split is None or part == split
    ]


test_grid.__test__ = False  # type: ignore[attr-defined]  # not a pytest test
