"""Six-DOF platform motion from a sea state through simple response operators.

A wave of complex elevation amplitude ``A`` at frequency ``f`` travelling in direction ``beta``
from the platform x axis (deep-water wave number ``k = (2 pi f)^2 / g``) moves the platform
through first-order response operators (RAOs) with constant gains: the quasi-static response
of a small floater, which follows the surface, tilts with its slope and is pushed along by the
orbital motion (the lab seas span 0.16-5 Hz, wavelengths of 60 m down to 6 cm). Measured from
the neutral pose, each coordinate is ``Re(H A e^(i 2 pi f t))`` with

============ ============================================================ ====================
coordinate   response ``H``                                                default gain
============ ============================================================ ====================
heave z      ``G_z``: follows the surface                                  ``heave_gain`` 1.0
surge x      ``-i G_x cos(beta)``: orbital displacement                    ``surge_gain`` 0.5
sway y       ``-i G_y sin(beta)``                                          ``sway_gain`` 0.5
roll         ``-i G_r W k sin(beta)``: ``G_r W d eta/dy`` (90 deg behind)  ``roll_gain`` 0.5
pitch        ``i G_p W k cos(beta)``: ``-G_p W d eta/dx``                  ``pitch_gain`` 0.5
yaw          ``G_psi W k sin(beta) cos(beta)``                             ``yaw_gain`` 0.2
============ ============================================================ ====================

(for a wave ``eta = a cos(theta)``: surge ``G_x a cos(beta) sin(theta)``, pitch ``-G_p W a k
cos(beta) sin(theta)``; positive pitch turns the x axis down, so the platform aligns with a
surface rising along x with negative pitch.) ``W = exp(-(k l)^2 / 2)`` is the slope averaged
over the floater's footprint with a Gaussian weight of standard deviation ``l``
(``averaging_length``, default 0.25 m, a footprint of about +-0.5 m): short waves tilt a body
less than their slope, and without it the rotation rates (spectrum ~ ``f`` under an ``f^-5``
tail) would be set by the cut-off. At the peak of the lab seas ``W`` is 0.96-0.99; it does not
act on heave, surge or sway, so the heave RAO is exactly ``heave_gain``.

Irregular (JONSWAP) seas are continuous-spectrum records (:mod:`.spectral_sea`): the responses
are applied in the frequency domain to the record's directional amplitudes, pose, velocity and
acceleration come from one inverse FFT each on the record grid (20 ms for the lab seas), and the
motion is the quintic Hermite interpolant of those samples (:class:`.record.HermiteRecord`:
consistent pose, velocity and acceleration). Against the spectral truth (the record's lines
summed exactly) the interpolation error between samples is at most 7e-9 of the RMS for the
pose, 3e-7 for the velocity and 1.5e-5 for the acceleration (calm sea, whose cut-off has the
fewest samples per period; tested); at the samples it is rounding. The record covers
``[0, duration]``; a time outside it is an :class:`~redundancy.errors.InvalidInputError`.
:meth:`PlatformMotion.cross_spectrum` is the one-sided cross-spectral density the record is a
sample of (band, responses, spreading and workspace scaling included), the input of
:mod:`redundancy.estimation.bounds`. With the default head sea (heading 0, cos-2s spreading
s = 10) surge, heave and pitch dominate; sway, roll and yaw come from the directional spread
only and are several times smaller; they are out of the arm's plane and reported separately.

A regular state (``"thesis-regular"``) is the thesis' test motion, one line on purpose: a
regular heave (sec. 4.2, the 0.16 Hz wave), analytic at every ``t``. Its gains other than
``heave_gain`` default to zero; pass e.g. ``surge_gain=0.5, pitch_gain=0.5`` for the full
response of a regular wave. Still water is the neutral pose.

Workspace: the motion is checked over ``[0, duration]`` (an irregular sea on its record grid, a
regular wave on 16 samples per period) and every leg is kept ``stroke_margin`` inside its
stroke. When the sea state would leave the workspace, the wave-induced motion is scaled down by
the largest factor ``scale <= 1`` that fits (found by bisection), ``limited`` is set and
``report`` says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import as_scalar, check_options
from ..errors import InvalidInputError, OutsideWorkspaceError
from ._harmonics import harmonic_sum
from .record import HermiteRecord
from .sea_states import SeaState, sea_state
from .spectral_sea import DEFAULT_BAND, DEFAULT_DURATION, DirectionalSea
from .stewart import StewartPlatform
from .waves import GRAVITY, WaveComponents, _frequencies, _seed, wave_components

__all__ = ["MotionSamples", "PlatformMotion", "platform_motion"]

_GAINS = {
    "heave_gain": 1.0,
    "surge_gain": 0.5,
    "sway_gain": 0.5,
    "roll_gain": 0.5,
    "pitch_gain": 0.5,
    "yaw_gain": 0.2,
    "averaging_length": 0.25,
}
_BLOCK = 8192  # poses per block of the workspace check
_SCREEN = 4  # a record's workspace check looks at every 4th sample first (see _peak_excursion)
_REGULAR_ZERO = ("surge_gain", "sway_gain", "roll_gain", "pitch_gain", "yaw_gain")
_SEA_OPTIONS = ("band", "heading", "record_step", "spreading")
_OPTIONS = (
    tuple(_GAINS)
    + _SEA_OPTIONS
    + (
        "duration",
        "limit",
        "neutral_height",
        "platform",
        "stroke_margin",
    )
)


@dataclass(frozen=True)
class MotionSamples:
    """Platform motion sampled at given times.

    Attributes:
        time: ``(N,)`` [s].
        pose: ``(N, 6)`` (x, y, z, roll, pitch, yaw) [m, rad].
        velocity: ``(N, 6)`` time derivative of the pose vector [m/s, rad/s] (Euler-angle rates,
            not the body angular velocity).
        acceleration: ``(N, 6)`` second time derivative of the pose vector [m/s^2, rad/s^2].
    """

    time: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    def __len__(self) -> int:
        return int(self.time.shape[0])


def _transfer(f: np.ndarray, gains: dict[str, float]) -> np.ndarray:
    """``(F, 6, 4)`` responses of the pose to the moments ``(1, cos b, sin b, sin b cos b) A``."""
    k = (2.0 * np.pi * f) ** 2 / GRAVITY
    slope = k * np.exp(-0.5 * (k * gains["averaging_length"]) ** 2)
    out = np.zeros(f.shape + (6, 4), dtype=complex)
    out[..., 0, 1] = -1j * gains["surge_gain"]
    out[..., 1, 2] = -1j * gains["sway_gain"]
    out[..., 2, 0] = gains["heave_gain"]
    out[..., 3, 2] = -1j * gains["roll_gain"] * slope
    out[..., 4, 1] = 1j * gains["pitch_gain"] * slope
    out[..., 5, 3] = gains["yaw_gain"] * slope
    return out


def _direction_moments(directions: np.ndarray) -> np.ndarray:
    """``(M, 4)`` values of ``(1, cos b, sin b, sin b cos b)``."""
    c, s = np.cos(directions), np.sin(directions)
    return np.stack([np.ones_like(c), c, s, s * c], axis=1)


class PlatformMotion:
    """6-DOF motion of the top platform; build it with :func:`platform_motion`.

    Attributes:
        state: The :class:`SeaState`.
        seed: The random seed of the sea.
        sea: The :class:`~redundancy.motion.spectral_sea.DirectionalSea` of an irregular sea
            (its grid, spacing, band and amplitudes), else ``None``.
        components: The :class:`WaveComponents` of a regular wave or still water, else ``None``.
        platform: The :class:`StewartPlatform` whose workspace bounds the motion.
        neutral_height: Height of the neutral pose [m]; heave is ``z - neutral_height``.
        gains: The response-operator gains and the slope averaging length [m].
        duration: Length of the motion [s]: an irregular sea's record covers ``[0, duration]``,
            and the leg strokes were checked over it.
        scale: Factor (<= 1) applied to the wave-induced motion to fit the leg strokes.
        limited: Whether ``scale < 1``.
        stroke_margin: Distance kept from each end of the leg stroke [m].
        stroke_usage: Largest normalised leg excursion ``|L - mid| / (stroke / 2)`` over the
            checked horizon after scaling [-] (1 = a stroke end).
        rms: ``(6,)`` RMS of each pose coordinate about the neutral pose [m, rad], from the
            line powers (for a record: its exact RMS over its FFT period).
        report: Human-readable summary (sea state, spectrum and record, scaling, RMS of each
            coordinate, in-plane and out-of-plane separately).
    """

    def __init__(
        self,
        state: SeaState,
        seed: int,
        platform: StewartPlatform,
        neutral_height: float,
        gains: dict[str, float],
        duration: float,
        stroke_margin: float,
        limit: bool,
        sea_options: dict[str, object],
    ) -> None:
        self.state = state
        self.seed = seed
        self.platform = platform
        self.neutral_height = neutral_height
        self.gains = dict(gains)
        self.duration = duration
        self.stroke_margin = stroke_margin
        self._neutral = np.array([0.0, 0.0, neutral_height, 0.0, 0.0, 0.0])
        self._record: HermiteRecord | None = None
        self.sea: DirectionalSea | None = None
        self.components: WaveComponents | None = None
        if state.kind == "jonswap" and state.hs > 0.0:
            self.sea = DirectionalSea(state, seed, max(duration, 1e-3), **sea_options)
            response = _transfer(self.sea.frequencies, self.gains)
            self._frequencies = self.sea.frequencies
            unit = np.einsum("kcb,kb->kc", response, self.sea.amplitudes)
            table = self.sea.synthesise(unit)  # (3, 6, n): the unscaled deviation
            deviation = table[0].T  # the whole period, which covers [0, duration]
            rate = table[1].T
        else:
            self.components = wave_components(state, seed, heading=sea_options["heading"])
            comp = self.components
            self._frequencies = comp.frequencies
            moments = _direction_moments(comp.directions)
            response = _transfer(comp.frequencies, self.gains)
            unit = np.einsum("kcb,kb->kc", response, moments)
            unit *= (comp.amplitudes * np.exp(1j * comp.phases))[:, None]
            deviation = self._line_values(unit, self._check_grid())
            rate = None
        self.scale, self._usage_unscaled, self.stroke_usage = self._fit(deviation, limit, rate)
        self._lines = self.scale * unit
        self._lines.flags.writeable = False
        self._omega = 2.0 * np.pi * self._frequencies
        self._zero_phase = np.zeros_like(self._omega)
        self._cos_all, self._sin_all = self._line_coefficients(self._lines)
        if self.sea is not None:
            table *= self.scale
            table[0] += self._neutral[:, None]
            self._record = HermiteRecord(
                0.0,
                self.sea.step,
                table,
                end=duration,
                name=f"record of {state.name!r}",
                periodic=True,
            )
        self.limited = self.scale < 1.0
        self.rms = np.sqrt(0.5 * np.sum(np.abs(self._lines) ** 2, axis=0))
        self.report = self._report()

    # ------------------------------------------------------------------ model

    def _line_coefficients(self, lines: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cosine and sine coefficients ``(K, 18)`` of pose, velocity and acceleration.

        ``Re(L e^(i w t)) = Re(L) cos(w t) - Im(L) sin(w t)``; derivative ``n`` has ``L (i w)^n``.
        """
        omega = 2.0 * np.pi * self._frequencies
        derived = np.concatenate([lines * ((1j * omega) ** n)[:, None] for n in range(3)], axis=1)
        return derived.real, -derived.imag

    def _line_values(self, lines: np.ndarray, t: np.ndarray) -> np.ndarray:
        """``(N, 6)`` values of ``Re sum_k L_k exp(i w_k t)`` (analytic)."""
        cos_coef, sin_coef = self._line_coefficients(lines)
        omega = 2.0 * np.pi * self._frequencies
        return harmonic_sum(t, omega, np.zeros_like(omega), cos_coef[:, :6], sin_coef[:, :6])

    def _excursion(self, poses: np.ndarray) -> np.ndarray:
        """Per-pose largest leg excursion from mid-stroke ``max |L - mid|`` [m].

        In blocks of poses: the temporaries stay small and are reused (an hour of poses at
        once spends more time faulting in fresh memory than computing).
        """
        sp = self.platform
        mid = 0.5 * (sp.min_length + sp.max_length)
        out = np.empty(poses.shape[0])
        for start in range(0, poses.shape[0], _BLOCK):
            lengths = sp._lengths(poses[start : start + _BLOCK])
            lengths -= mid
            np.abs(lengths, out=lengths)
            np.max(lengths, axis=1, out=out[start : start + _BLOCK])
        return out

    def _usage(self, poses: np.ndarray) -> np.ndarray:
        """Per-pose largest leg excursion relative to the margin-shrunk half stroke [-]."""
        return self._excursion(poses) / (0.5 * self.platform.stroke - self.stroke_margin)

    def _check_grid(self) -> np.ndarray:
        if len(self._frequencies) == 0 or self.duration == 0.0:
            return np.zeros(0)
        step = 1.0 / (16.0 * float(self._frequencies.max()))
        count = int(math.ceil(self.duration / step)) + 1
        return np.linspace(0.0, self.duration, count)

    def _peak_excursion(self, deviation: np.ndarray, rate: np.ndarray | None) -> float:
        """Largest leg excursion from mid-stroke over all rows of ``deviation`` [m].

        With the pose rates of consecutive record samples, every 4th sample is checked first:
        a leg changes by at most ``|p'| + r (|roll'| + |pitch'| + |yaw'|)`` per second (``r`` the
        platform-joint radius; ``|omega| <=`` the sum of the Euler rates), so only samples
        near a checked one within that slack of the largest can hold the peak, and only they
        are checked too. The result is the exact maximum over all samples.
        """
        every = _SCREEN
        if rate is None or deviation.shape[0] < 16 * every or self.sea is None:
            return float(self._excursion(self._neutral + deviation).max())
        coarse = self._excursion(self._neutral + deviation[::every])
        radius = float(np.max(np.linalg.norm(self.platform.platform_anchors, axis=1)))
        linear = np.sqrt(rate[:, 0] ** 2 + rate[:, 1] ** 2 + rate[:, 2] ** 2)
        angular = np.abs(rate[:, 3]) + np.abs(rate[:, 4]) + np.abs(rate[:, 5])
        slack = float(np.max(linear + radius * angular)) * (every // 2) * self.sea.step
        peak = float(coarse.max())
        near = np.flatnonzero(coarse + slack >= peak) * every
        rows = np.unique((near[:, None] + np.arange(-(every // 2), every // 2 + 1)).ravel())
        rows = rows[(rows >= 0) & (rows < deviation.shape[0])]
        return max(peak, float(self._excursion(self._neutral + deviation[rows]).max()))

    def _fit(
        self, deviation: np.ndarray, limit: bool, rate: np.ndarray | None = None
    ) -> tuple[float, float, float]:
        """Largest scale in (0, 1] keeping every checked pose inside the shrunk stroke.

        Args:
            deviation: ``(N, 6)`` unscaled wave-induced pose deviations to check.
            limit: Scale down (True) or raise (False) when they leave the workspace.
            rate: ``(N, 6)`` their rates, when they are consecutive record samples.

        Returns:
            The scale, and the largest leg excursion relative to the half stroke of the
            unscaled and of the scaled motion [-].
        """
        half = 0.5 * self.platform.stroke
        if deviation.shape[0] == 0:
            worst = float(self._excursion(self._neutral[None, :])[0]) / half
            return 1.0, worst, worst
        peak = self._peak_excursion(deviation, rate)
        worst = peak / half
        if peak <= half - self.stroke_margin:
            return 1.0, worst, worst
        excursion = self._excursion(self._neutral + deviation)
        usage = excursion / (half - self.stroke_margin)
        if not limit:
            row = int(np.argmax(usage))
            when = row * self.sea.step if self.sea is not None else self._check_grid()[row]
            raise OutsideWorkspaceError(
                self._neutral + deviation[row],
                f"sea state {self.state.name!r} (seed {self.seed}) needs {worst:.3f} of the leg "
                f"half-stroke (t = {when:.3f} s), more than the {self.stroke_margin} m margin "
                "allows; pass limit=True to scale it down",
            )
        # bisection on the poses that are closest to a limit, then a full re-check; a pose
        # that fails the re-check joins the candidates and the bisection restarts below it
        candidates = np.argsort(usage)[-4096:]
        low, high = 0.0, 1.0
        while True:
            sub = deviation[candidates]
            for _ in range(48):
                mid = 0.5 * (low + high)
                if self._usage(self._neutral + mid * sub).max() <= 1.0:
                    low = mid
                else:
                    high = mid
            full = self._usage(self._neutral + low * deviation)
            if full.max() <= 1.0:
                return low, worst, float(full.max()) * (half - self.stroke_margin) / half
            candidates = np.union1d(candidates, np.flatnonzero(full > 1.0))
            low, high = 0.0, low

    def _report(self) -> str:
        state = self.state
        if state.kind == "jonswap" and self.sea is not None:
            sea = self.sea
            fp = 1.0 / state.tp
            what = (
                f"JONSWAP Hs {state.hs:.3f} m, Tp {state.tp:.3f} s, gamma {state.gamma}; "
                f"continuous spectrum {sea.low / fp:g}-{sea.high / fp:g} f_p "
                f"({sea.low:.3g}-{sea.high:.3g} Hz), {len(sea.frequencies):,} components "
                f"{sea.spacing * 1e3:.3g} mHz apart (FFT period {sea.period:g} s), record step "
                f"{sea.step * 1e3:g} ms"
            )
        elif state.kind == "regular":
            what = f"regular wave {state.frequency:.4g} Hz, amplitude {state.amplitude:.3f} m"
        elif state.kind == "jonswap":
            what = "JONSWAP with Hs 0: still water"
        else:
            what = "still water"
        lines = [f"sea state {state.name!r}: {what}; seed {self.seed}"]
        if self.limited:
            lines.append(
                f"LIMITED: wave motion scaled by {self.scale:.4f} to keep the legs "
                f"{self.stroke_margin * 1000:.0f} mm inside their stroke over {self.duration:g} s "
                f"(unscaled it needed {self._usage_unscaled:.3f} of the half-stroke; now "
                f"{self.stroke_usage:.3f})"
            )
        else:
            lines.append(
                f"inside the leg strokes over {self.duration:g} s without scaling "
                f"(largest excursion {self.stroke_usage:.3f} of the half-stroke)"
            )
        rms = self.rms
        deg = np.degrees(rms)
        lines.append(
            f"in-plane RMS: surge {rms[0]:.4f} m, heave {rms[2]:.4f} m, pitch {deg[4]:.3f} deg"
        )
        lines.append(
            f"out-of-plane RMS: sway {rms[1]:.4f} m, roll {deg[3]:.3f} deg, yaw {deg[5]:.3f} deg"
        )
        return "\n".join(lines)

    # ------------------------------------------------------------------ public

    def __repr__(self) -> str:
        return (
            f"PlatformMotion(state={self.state.name!r}, seed={self.seed}, "
            f"duration={self.duration:g}, scale={self.scale:.4f}, limited={self.limited})"
        )

    def sample(self, t: object) -> MotionSamples:
        """Pose, velocity and acceleration at the times ``t``.

        An irregular sea is interpolated from its record (exact at the record's samples, to
        rounding; see :mod:`.record` for the error between them) and is defined on
        ``[0, duration]``; a regular wave and still water are analytic at every ``t``. Times on
        the record grid, and evenly spaced times whose step divides the record step (a 1 kHz
        grid), take fast paths.

        Args:
            t: ``(N,)`` times [s] (a scalar gives ``N = 1``), finite.

        Returns:
            :class:`MotionSamples` with ``(N, 6)`` arrays.

        Raises:
            InvalidInputError: Non-finite times, more than one dimension, or (irregular sea) a
                time outside ``[0, duration]``.
        """
        times = _time_array(t)
        if self._record is not None:
            pose, velocity, acceleration = self._record.evaluate(times)
            return MotionSamples(times, pose, velocity, acceleration)
        values = harmonic_sum(times, self._omega, self._zero_phase, self._cos_all, self._sin_all)
        pose = values[:, 0:6] + self._neutral
        velocity = np.ascontiguousarray(values[:, 6:12])
        return MotionSamples(times, pose, velocity, np.ascontiguousarray(values[:, 12:18]))

    def __call__(self, t: object) -> MotionSamples:
        """Same as :meth:`sample`, so the motion can be passed wherever a base callable is taken."""
        return self.sample(t)

    def heave(self, t: object) -> np.ndarray:
        """Heave ``z - neutral_height`` [m] at the times ``t`` (as :meth:`sample`)."""
        return self.sample(t).pose[:, 2] - self.neutral_height

    def lines(self) -> tuple[np.ndarray, np.ndarray]:
        """The motion as spectral lines: ``pose(t) - neutral = Re sum_k L_k exp(2 pi i f_k t)``.

        For an irregular sea these are the record's FFT components (its exact content over the
        FFT period, scaling included); for a regular wave its one line; none for still water.

        Returns:
            ``(f (K,) [Hz], L (K, 6) complex [m, rad])`` (read-only).
        """
        return self._frequencies, self._lines

    def cross_spectrum(self, f: object) -> np.ndarray:
        r"""One-sided cross-spectral density of the pose the motion is a sample of.

        .. math:: S(f) = s^2\, S_\eta(f)\, H(f) M H(f)^H, \qquad
                  S_{ij}(f) = \lim_{T \to \infty} \frac{2}{T} E[X_i(f) X_j(f)^*], \quad
                  X_i(f) = \int_0^T x_i(t) e^{-2 \pi i f t} dt

        with ``S_eta`` the JONSWAP elevation spectrum inside the record's band (zero outside),
        ``H`` the ``(6, 4)`` responses to the directional moments (module table), ``M`` the
        cos-2s moment matrix (:func:`~redundancy.motion.spectral_sea.spreading_moments`) and
        ``s`` the workspace scale. The record's components carry the bin integrals of ``S_eta``
        (spacing ``sea.spacing``), so its expected periodogram is this density averaged over
        each bin; ``Re S_ij`` integrates to the covariance of coordinates ``i`` and ``j``. The
        velocity and acceleration spectra are ``(2 pi f)^2 S`` and ``(2 pi f)^4 S``.

        Args:
            f: Frequencies [Hz], any shape, >= 0.

        Returns:
            ``f.shape + (6, 6)`` complex, Hermitian in the last two axes, in pose coordinates
            (x, y, z, roll, pitch, yaw) [m^2/Hz, m rad/Hz, rad^2/Hz].

        Raises:
            InvalidInputError: Negative or non-finite frequencies, or a regular wave (a line:
                use :meth:`lines`).
        """
        freq = _frequencies(f)
        if self.state.kind == "regular":
            raise InvalidInputError(
                "f", "a regular wave is a single spectral line with no density; use lines()"
            )
        if self.sea is None:
            return np.zeros(freq.shape + (6, 6), dtype=complex)
        flat = freq.reshape(-1)
        response = _transfer(flat, self.gains)
        density = (self.scale**2) * self.sea.spectrum(flat)
        out = response @ self.sea.moments @ np.conj(response.transpose(0, 2, 1))
        out *= density[:, None, None]
        return out.reshape(freq.shape + (6, 6))

    def heave_spectrum(self, f: object) -> np.ndarray:
        """One-sided heave spectral density [m^2/Hz] at ``f`` [Hz] (:meth:`cross_spectrum`)."""
        return self.cross_spectrum(f)[..., 2, 2].real


def _time_array(t: object) -> np.ndarray:
    try:
        times = np.atleast_1d(np.asarray(t, dtype=float))
    except (TypeError, ValueError):
        raise InvalidInputError("t", f"cannot be read as a float array: {t!r}") from None
    if times.ndim != 1:
        raise InvalidInputError("t", f"expected a 1-D array, got shape {times.shape}")
    if not np.all(np.isfinite(times)):
        raise InvalidInputError("t", "has non-finite entries")
    return times


def _band(value: object) -> tuple[float, float]:
    try:
        low, high = (float(b) for b in value)  # type: ignore[union-attr]
    except (TypeError, ValueError):
        raise InvalidInputError("band", f"expected (low, high), got {value!r}") from None
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low < 1.0 < high):
        raise InvalidInputError("band", f"need 0 <= low < 1 < high (finite), got {value!r}")
    return low, high


def platform_motion(state: str | SeaState, seed: int = 0, **options: object) -> PlatformMotion:
    """Platform motion of a sea state, kept inside the Stewart platform's leg strokes.

    Args:
        state: A :class:`SeaState` or a name of :data:`SEA_STATES`.
        seed: Non-negative integer seed of the sea (a record depends on the seed and on its
            length: the same seed with another ``duration`` is another realisation).
        **options: ``duration`` [s] of the motion (default 3600: an irregular sea's record
            covers ``[0, duration]``, so an episode needs warm-up + its length + the MPC
            horizon; the leg strokes are checked over it); response gains ``heave_gain``
            (1.0), ``surge_gain`` (0.5), ``sway_gain`` (0.5), ``roll_gain`` (0.5),
            ``pitch_gain`` (0.5), ``yaw_gain`` (0.2) [-] (for a regular state all but
            ``heave_gain`` default to 0) and the slope ``averaging_length`` [m] (0.25); sea
            options ``band`` ((low, high) multiples of the peak frequency, default (0, 10), see
            :mod:`.spectral_sea`), ``heading`` (mean wave direction from the platform x axis
            [rad], default 0), ``spreading`` (cos-2s exponent s [-], default 10, a directional
            standard deviation of about 25 deg; ``inf`` for long-crested waves),
            ``record_step`` [s] (default 20 ms for the lab seas, see
            :func:`~redundancy.motion.spectral_sea.record_step`); ``platform`` (default
            ``StewartPlatform.thesis()``); ``neutral_height`` [m] (default the platform's);
            ``stroke_margin`` [m] kept from each stroke end (default 0.01); ``limit`` (default
            True: scale an oversized sea down; False: raise).

    Returns:
        The :class:`PlatformMotion`.

    Raises:
        UnknownChoiceError: Unknown sea-state name.
        UnknownOptionError: Unknown keyword.
        InvalidInputError: Bad option values.
        OutsideWorkspaceError: ``limit=False`` and the sea leaves the workspace, or the neutral
            pose itself is outside it.
    """
    check_options("platform_motion", options, _OPTIONS)
    state = sea_state(state)
    seed = _seed(seed)
    gains = {}
    for name, default in _GAINS.items():
        if state.kind == "regular" and name in _REGULAR_ZERO:
            default = 0.0  # a regular state is the thesis' pure-heave test motion
        gains[name] = as_scalar(name, options.get(name, default), nonnegative=True)
    platform = options.get("platform")
    if platform is None:
        platform = StewartPlatform.thesis()
    elif not isinstance(platform, StewartPlatform):
        raise InvalidInputError(
            "platform", f"expected a StewartPlatform, got {type(platform).__name__}"
        )
    neutral_height = as_scalar(
        "neutral_height", options.get("neutral_height", platform.neutral_height), positive=True
    )
    duration = as_scalar("duration", options.get("duration", DEFAULT_DURATION), nonnegative=True)
    margin = as_scalar("stroke_margin", options.get("stroke_margin", 0.01), nonnegative=True)
    if margin >= 0.5 * platform.stroke:
        raise InvalidInputError("stroke_margin", f"must be below half the stroke, got {margin}")
    limit = options.get("limit", True)
    if not isinstance(limit, (bool, np.bool_)):
        raise InvalidInputError("limit", f"expected a bool, got {limit!r}")
    sea_options = {
        "band": _band(options.get("band", DEFAULT_BAND)),
        "heading": as_scalar("heading", options.get("heading", 0.0)),
        "spreading": _spreading(options.get("spreading", 10.0)),
        "step": options.get("record_step"),
    }
    neutral = np.array([0.0, 0.0, neutral_height, 0.0, 0.0, 0.0])
    if not platform.in_workspace(neutral, margin=margin):
        raise OutsideWorkspaceError(neutral, "the neutral pose is outside the leg strokes")
    return PlatformMotion(
        state, seed, platform, neutral_height, gains, duration, margin, bool(limit), sea_options
    )


def _spreading(value: object) -> float:
    try:
        spreading = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInputError("spreading", f"expected a number, got {value!r}") from None
    if math.isnan(spreading) or spreading < 0.0:
        raise InvalidInputError("spreading", f"must be >= 0 (or inf), got {spreading}")
    return spreading
