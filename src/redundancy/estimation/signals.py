r"""Test signals for the motion estimators: continuous-spectrum 6-DOF platform motion, and a grid.

An estimator is only as well tested as its signals. These are built so that no record is a
resolvable sum of lines and the spectrum's tail is not cut short of where the platform's own
motion is:

* :class:`~redundancy.motion.spectral_sea.SeaSpectrum` (re-exported here): a one-sided
  surface-elevation spectrum ``S(f)`` [m^2/Hz] (JONSWAP, Pierson-Moskowitz, a sum of them such
  as swell plus wind sea, or a regular wave's line), a plain callable, so it can be handed to
  :mod:`redundancy.estimation.bounds` as it is.
* :func:`synthesize_motion`: the motion package's one FFT synthesis
  (:class:`~redundancy.motion.spectral_sea.DirectionalSea`: random-amplitude, random-phase
  components at the spacing ``1 / P <= 1 / duration``, the band ``(0, 10)`` peak frequencies by
  default, cos-2s spreading through four directional moment processes) on the sample grid
  itself (record step ``dt``: no interpolation), through the platform's response operators
  (:mod:`redundancy.motion.platform_motion`: heave follows the surface, surge/sway the orbital
  motion, roll/pitch/yaw the slope averaged over the footprint), without the workspace scaling
  of :func:`~redundancy.motion.platform_motion` (full-scale seas keep their size). A regular
  wave stays one line, analytic at every sample. It returns
  :class:`~redundancy.motion.MotionSamples` that :meth:`redundancy.motion.Imu.measure` takes,
  and the pose cross-spectral density of the simulated motion
  (:meth:`SynthesizedMotion.cross_spectrum`, pose order x, y, z, roll, pitch, yaw), the
  spectrum the bounds are computed for.
* :func:`case_grid`: the seas x grades on which the estimators are tuned (``"tune"``) and
  reported (``"held-out"``); nothing is tuned per case.

With the directional moments ``m_b(f) = int A(f, beta) g_b(beta) d beta``,
``g = (1, cos beta, sin beta, sin beta cos beta)``, each pose coordinate is
``Re sum_k sum_b H_jb(f_k) m_b(f_k) e^{i omega_k t}`` with

.. math:: H_z = G_z g_1, \quad H_x = -i G_x g_2, \quad H_y = -i G_y g_3, \quad
          H_\phi = -i G_\phi W k g_3, \quad H_\theta = i G_\theta W k g_2, \quad
          H_\psi = G_\psi W k g_4

``k = omega^2 / g``, ``W = exp(-(k l)^2 / 2)`` (the response operators of
:func:`redundancy.motion.platform_motion`, same default gains), and the cross-spectral density
is ``S(f) H M H^H`` with ``M`` the cos-2s moment matrix.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from .._validation import as_scalar, check_options
from ..errors import InvalidInputError
from ..motion.platform_motion import _GAINS, MotionSamples, _transfer
from ..motion.spectral_sea import DEFAULT_BAND, DirectionalSea, SeaSpectrum

__all__ = [
    "GAINS",
    "GridCase",
    "MotionTruth",
    "SeaSpectrum",
    "SynthesizedMotion",
    "motion_truth",
    "case_grid",
    "synthesize_motion",
]

GAINS: dict[str, float] = dict(_GAINS)
"""Response-operator gains, those :func:`redundancy.motion.platform_motion` uses by default."""

_SYNTH_OPTIONS = ("band", "heading", "neutral_height", "spreading", *GAINS)


def _moments_of(heading: float) -> np.ndarray:
    """``g(beta) = (1, cos beta, sin beta, sin beta cos beta)`` of one direction."""
    c, s = math.cos(heading), math.sin(heading)
    return np.array([1.0, c, s, s * c])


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
        spacing: Component spacing ``1 / P`` [Hz] (``<= 1 / duration``; 0 for a line).
        sea: The :class:`~redundancy.motion.spectral_sea.DirectionalSea` of an irregular sea
            (grid, band, amplitudes), or ``None`` for a regular wave.
    """

    samples: MotionSamples
    spectrum: SeaSpectrum
    heading: float
    spreading: float
    gains: dict[str, float] = field(repr=False)
    neutral_height: float
    spacing: float
    sea: DirectionalSea | None = field(default=None, repr=False)

    def cross_spectrum(self, f: object) -> np.ndarray:
        """``(F, 6, 6)`` one-sided cross-spectral density of the pose deviation [m^2/Hz, ...].

        ``S_ij(f) = S(f) (H M H^H)_ij`` inside the record's band, zero outside (and for a
        regular wave, a line with no density); Hermitian per frequency, real on the diagonal.
        Pose order x, y, z, roll, pitch, yaw.
        """
        freq = np.atleast_1d(np.asarray(f, dtype=float)).reshape(-1)
        if self.sea is None:
            return np.zeros((freq.size, 6, 6), dtype=complex)
        response = _transfer(np.abs(freq), self.gains)  # (F, 6, 4)
        out = response @ self.sea.moments @ np.conj(response.transpose(0, 2, 1))
        return out * self.sea.spectrum(np.abs(freq))[:, None, None]

    def axis_spectrum(self, axis: int) -> Callable[[np.ndarray], np.ndarray]:
        """``S_jj(f)`` [units^2/Hz] of one pose coordinate as a callable (for the bounds)."""
        if isinstance(axis, bool) or not isinstance(axis, (int, np.integer)) or not 0 <= axis < 6:
            raise InvalidInputError("axis", f"expected an integer 0..5, got {axis!r}")
        moments = None if self.sea is None else self.sea.moments

        def spectrum(f: np.ndarray) -> np.ndarray:
            freq = np.abs(np.asarray(f, dtype=float))
            if moments is None:
                return np.zeros(freq.shape)
            row = _transfer(freq.reshape(-1), self.gains)[:, axis, :]  # (F, 4)
            power = np.einsum("fb,bc,fc->f", row, moments, np.conj(row)).real
            return (power * self.sea.spectrum(freq.reshape(-1))).reshape(freq.shape)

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
    """Six-DOF platform motion of a sea on the sample grid (module docstring).

    Args:
        spectrum: The elevation spectrum (a :class:`SeaSpectrum`: irregular or a line).
        duration: Record length [s]; the component spacing is ``<= 1 / duration``.
        dt: Sample period [s], the record step of the synthesis (at least 6 samples per
            period of the upper cut-off).
        seed: Seed of the amplitudes, phases and directional moments.
        **options: ``band`` ((low, high) multiples of the peak frequency, default (0, 10)),
            ``heading`` [rad] (0), ``spreading`` (10; ``inf`` long-crested; a regular wave
            travels along ``heading``), ``neutral_height`` [m] (1.0), and any gain of
            :data:`GAINS`.

    Returns:
        :class:`SynthesizedMotion` with ``floor(duration / dt)`` samples.

    Raises:
        InvalidInputError: Bad duration, dt, seed or options.
        UnknownOptionError: Unknown option.
    """
    check_options("synthesize_motion", options, _SYNTH_OPTIONS)
    if not isinstance(spectrum, SeaSpectrum):
        raise InvalidInputError(
            "spectrum", f"expected a SeaSpectrum, got {type(spectrum).__name__}"
        )
    duration = as_scalar("duration", duration, positive=True)
    dt = as_scalar("dt", dt, positive=True)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError("seed", f"expected a non-negative integer, got {seed!r}")
    gains = dict(GAINS)
    for name in GAINS:
        if name in options:
            gains[name] = as_scalar(name, options[name], nonnegative=True)
    heading = as_scalar("heading", options.get("heading", 0.0))
    spreading = float(options.get("spreading", 10.0))  # type: ignore[arg-type]
    if math.isnan(spreading) or spreading < 0.0:
        raise InvalidInputError("spreading", f"must be >= 0 (or inf), got {spreading}")
    neutral = as_scalar("neutral_height", options.get("neutral_height", 1.0))
    n = int(math.floor(duration / dt + 1e-9))
    if n < 4:
        raise InvalidInputError("duration", f"needs at least 4 samples, got {n}")
    time = np.arange(n) * dt
    sea = None
    if spectrum.is_regular:
        f0, a0 = spectrum.line  # type: ignore[misc]
        w0 = 2.0 * math.pi * f0
        # eta = a sin(w t) = Re(-i a e^{iwt}); one direction, the heading
        c = (_transfer(np.array([f0]), gains)[0] @ _moments_of(heading)) * (-1j * a0)
        e = np.exp(1j * w0 * time)[:, None]
        pose = (c * e).real
        vel = (1j * w0 * c * e).real
        acc = (-(w0**2) * c * e).real
        spacing = 0.0
    else:
        band = options.get("band", DEFAULT_BAND)
        sea = DirectionalSea(
            spectrum, seed, duration, band=band, heading=heading, spreading=spreading, step=dt
        )
        unit = np.einsum("kcb,kb->kc", _transfer(sea.frequencies, gains), sea.amplitudes)
        table = sea.synthesise(unit)[:, :, :n]  # (3, 6, n)
        pose, vel, acc = (np.ascontiguousarray(table[d].T) for d in range(3))
        spacing = sea.spacing
    pose[:, 2] += neutral
    samples = MotionSamples(time, pose, np.ascontiguousarray(vel), np.ascontiguousarray(acc))
    return SynthesizedMotion(samples, spectrum, heading, spreading, gains, neutral, spacing, sea)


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


def case_grid(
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
