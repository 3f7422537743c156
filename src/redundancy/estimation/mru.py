r"""A motion reference unit: real-time 6-DOF wave motion from a six-axis IMU, on any sea.

:class:`MotionReferenceUnit` turns gyro and accelerometer samples into roll, pitch, yaw (wave
part) and yaw rate, and heave, surge and sway with their velocities, in a level frame that
follows the heading, plus a delayed (fixed-lag smoothed) heave and model forecasts with their
error variances. It is told nothing about the sea: the noise figures come from the IMU grade
(:func:`redundancy.motion.imu_spec`), the wave frequency, height and kind (irregular sea or
regular wave) are found on line.

Structure (an error-state filter with wave-model states per axis):

* **Strapdown attitude.** A quaternion integrates the bias-corrected gyro, each step turned
  by the mean of its two end samples' rates (the gyros sample the rate at the sample times:
  the newer rate alone leads the attitude by half a period, 0.015-0.038 deg in the moderate sea,
  and its product with the vertical specific force puts a slow error into the levelled
  horizontal acceleration; tactical surge in the lab seas 1.31-1.95x -> 1.09-1.17x its
  bound, roll/pitch 0.015 -> 0.005 deg). Its tilt error
  ``delta theta`` and the gyro-bias error are states of the surge and sway channels, fed back
  after every sample (error-state reset), so the nominal attitude stays exact and the channels
  stay linear. Levelled with the attitude, the accelerometer reads
  ``a_M = R f - g e_z = a - g e_z x delta theta``: horizontally, the platform's acceleration
  plus ``g`` times the tilt error (the coupling that makes surge hard; see
  :func:`redundancy.estimation.bounds.causal_bound` with ``gyro_noise``).
* **Wave channels**, one Kalman filter each, on white noise through the rational JONSWAP
  shaping filter of :mod:`redundancy.estimation.wave_model` scaled to a peak frequency ``f_p``
  and a standard deviation ``sigma``:

  ============ ====================================== ==========================================
  channel      measurement                            extra states
  ============ ====================================== ==========================================
  heave        ``a_Mz = f_p^2 C A^2 x + b_z + n``     accelerometer bias ``b_z`` (random walk)
  surge        ``a_Mx = f_p^2 C A^2 x - g dth_y + n`` tilt error ``dth_y``, gyro-bias error
  sway         ``a_My = f_p^2 C A^2 x + g dth_x + n`` tilt error ``dth_x``, gyro-bias error
  yaw          Euler yaw rate ``f_p C A x + b_r + n`` yaw-rate bias ``b_r``
  pitch        the estimated pitch ``C x + o + n``    offset ``o`` (for the forecast only)
  ============ ====================================== ==========================================

  The wave model has no power at zero frequency, so the slow parts of the measurements (bias,
  gyro drift, the unobservable heading) go to the extra states: the estimated motion is the
  wave motion. The level frame ``M`` has the slow heading (nominal yaw less the wave yaw), and
  surge and sway are reported in the heading-following frame (``M`` turned by the wave yaw).
  A horizontal accelerometer bias is indistinguishable from a tilt (both read ``g x angle``):
  it leaves a roll/pitch error of ``b / g`` that no filter can remove without a heading change.
* **Adaptation.** Every ``check_interval`` each channel re-estimates ``f_p`` and ``sigma`` by
  moment matching: the variance of its estimate and of its rate, plus the filter's own error
  variances (estimate and error are orthogonal), give the spectral mean period
  ``T_z = 2 pi sqrt(var z / var z')`` and so ``f_p``. A bank of constant-Q resonators on the
  vertical acceleration gives the heave spectrum at 28 frequencies from 0.03 to 2.5 Hz (the
  accelerometer noise, known from the grade, subtracted); its peak acquires ``f_p`` from scratch
  anywhere in 1-30 s peak periods, and again when the sea changes.
* **Regular waves.** A line tracker (an extended Kalman filter on a rotating phasor, its
  frequency and the bias, with a memory of thousands of seconds) runs next to the heave
  channel; when its heave and the channel's agree to within their own error variances (a line
  explains the motion), the heave, its rate, delay and forecast come from the line tracker:
  the least-squares fit of a sinusoid of unknown frequency, which approaches the Cramer-Rao
  bound of a regular wave. The tracker starts on the whole recorded acceleration (replayed
  from the Wiener filters' ring); once it has settled it fits the record again, linearised
  along its own estimate (one iterated-EKF pass), and only then is its agreement with the
  broadband estimate measured. Its error is then that of the record's least-squares fit
  (:func:`redundancy.estimation.bounds.line_fit_reference`) to about 10 %. Line mode is also
  entered when the tracker's own innovations are white (its line explains the acceleration to
  the sensor's noise): with a low-noise IMU the broadband channel's reported error is too small
  for the agreement test. In line mode surge and sway are lines too, at the heave line's
  frequency: their levelled accelerations over the record are fitted by least squares to the
  heave line's phasor times a complex gain, plus a constant and a ramp for the slow tilt error.
* **Delayed heave**: the steady-state fixed-lag smoother, ``z_{k-L|k} = z_{k-L|k-L-1} +
  sum_m beta_m nu_{k-L+m} / S``, ``beta_m = c P (Phi_cl^T)^m h`` (``Phi_cl = Phi (I - K h)``),
  for a lag of 0.1-2 s.
* **Forecasts** of heave and surge: the optimal finite predictors of the tracked spectrum on
  the same acceleration record (``mixed_fir`` with a lead as target), at
  ``FORECAST_NODES`` leads per peak period and spline-interpolated between them, with their
  design error variances; they come within a few per cent of the prediction bound. Pitch
  (and heave and surge before the first acquisition): ``C Phi^j x`` with the model's error
  variance ``C (Phi^j P Phi^{jT} + sum_{i<j} Phi^i Q Phi^{iT}) C^T``.
* **Band edge.** Every heave check, the highest frequency at which the record's vertical
  acceleration spectrum still holds the sea's motion is measured (Welch, the grade's noise
  floor subtracted) and the Wiener filters are designed to it: with a low-noise sensor the
  short-lead predictors depend on where the sea's spectrum ends.

* **Real-time heave, surge and sway** (``wiener=True``, the default): the optimal finite
  filters of the tracked spectrum (JONSWAP, no heave above the measured band edge; until it
  is measured, above 12 times the higher of the tracked and the bank's peak) on the
  levelled acceleration, :func:`redundancy.estimation._wiener.mixed_fir`: full-rate weights
  over a quarter period and weights on moving means of 4 % of a period over 14 periods
  (surge and sway: 0.75 of that, :data:`HORIZONTAL_MEMORY`), never longer than the record and
  laid out again when the tracked frequency moves by :data:`RELAYOUT_RATIO`, a constant
  (surge, sway: and a ramp) rejected exactly. Their error is within a few per cent of
  the causal bound for the design spectrum. Surge and sway take the heave's peak frequency,
  and their input is levelled with a second attitude, the gyros integrated and pulled toward
  the unit's over ``LEVEL_TIME``: its tilt error is the gyros' slow drift, which the filters
  reject, where the unit's own attitude carries the tilt channels' wave-frequency corrections
  (moderate sea, surge: legacy 1.16x -> 1.00x its bound, modern 1.31x -> 1.09x, tactical
  1.88x -> 1.75x, measured before the trapezoidal attitude step).

Per-sample cost: five 12-state Kalman filters on block-diagonal transitions, the line tracker,
the resonator bank and the smoother's dot product, compiled by numba (:mod:`redundancy._jit`;
pure Python without it, same numbers).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy import signal
from scipy.interpolate import CubicSpline

from .._validation import as_scalar, as_vector
from ..errors import InvalidInputError
from . import _mru_kernel as kern
from ._checks import as_sample, as_signal, check_dt, reject_unknown
from ._wiener import mixed_fir
from .join import join_profiles
from .wave_model import JONSWAP_FIT, SpectrumModel, jonswap_model

__all__ = ["Forecast", "MotionEstimate", "MotionEstimates", "MotionReferenceUnit"]

GRAVITY = 9.81
BANK_RANGE = (0.03, 2.5)  # [Hz] of the resonator bank
BANK_SIZE = 28
BANK_Q = 4.0
BANK_TIME = 60.0  # [s] averaging time of the bank's powers
ACQUIRE_AFTER = 40.0  # [s] before the bank's first frequency acquisition
REACQUIRE_RATIO = 3.0
"""Bank peak / tracked frequency that counts as a disagreement. With legacy MEMS on a
JONSWAP Tp 7 s sea (seed 2) the bank's peak sat at 1.8-2.0x the sea's (2.1-2.3x the tracked
frequency) for 80 s; at 2.0 that re-acquired the sea at 0.21 Hz (the sea 0.14 Hz) and the
heave error was 40 % over 120-180 s, 7.7 % at 3.0. A change of sea by 3x (a lab sea to a
full-scale one) is still found."""
REACQUIRE_CHECKS = 3  # consecutive disagreements (heave checks) before a re-acquisition
REACQUIRE_PERIODS = 10.0
"""... and at least this many tracked periods of them: the bank's powers average over
``BANK_TIME``, a few periods of a long sea, and scatter by a factor of two there (Pierson-
Moskowitz Tp 20 s: its peak between 0.067 and 0.124 Hz); three checks (30 s) re-acquired
the sea at the wrong frequency twice in 600 s, the heave error 21-152 % for 30 s each time."""
ACCEL_PEAK_RATIO = 1.08  # acceleration-spectrum peak / heave peak of a JONSWAP (gamma 3.3) sea
MAX_STEP = 1.25  # largest factor of one re-tune of the peak frequency (1.5 for the std)
LINE_AFTER = 40.0  # [s] before the line tracker starts
LINE_SETTLE = 60.0  # [s] the line tracker runs before it may be used
LINE_ENTER = 3.0  # line mode when var(z_line - z_bb) < LINE_ENTER (err_line + err_bb)
LINE_LEAVE = 8.0
LINE_MEMORY = 2.0e5  # [s] memory of the line tracker's amplitude and frequency
LINE_WHITE = 1.5
"""Line mode is also entered when the line tracker's mean normalised innovation ``N``
(innovation squared over its predicted variance) is below this: the line then explains the
measured acceleration down to the sensor's noise, whatever the broadband channel reports.
``N`` is 0.92-0.99 on the grid's regular waves with every grade, 160-10000 on its irregular
seas with MEMS grades and 1.9-31 with the thesis test's noisy sensor (seed 1). The unexplained
acceleration power is ``(N - 1) R``; it must also be under :data:`LINE_WHITE_SHARE` of the
line's own (a weak irregular swell under a noisy sensor keeps ``N`` near one without being a
line), or within :data:`LINE_WHITE_FLOOR` of one, the statistic's own scatter."""
LINE_WHITE_SHARE = 0.3
LINE_WHITE_FLOOR = 0.1
LINE_WHITE_TIME = 20.0  # [s] of innovations before that test counts, and their memory
STD_TOLERANCE = 0.08
ANCHOR_TIME = 0.05
"""Time constant [s] over which the forecast's join to the reported estimate fades
(:meth:`MotionReferenceUnit.forecast`)."""
FIR_MEMORY = 300.0  # [s] longest memory of the Wiener filters
LEVEL_TIME = 60.0
"""Time constant [s] of the pull of the surge and sway Wiener filters' levelling attitude (the
gyros integrated) toward the unit's attitude: long against a wave period, so that the tilt
channels' wave-frequency corrections stay out of the levelled horizontal acceleration."""
FORECAST_NODES = 32
"""Leads per peak period at which the Wiener predictors are designed (the forecast between
them is their cubic-spline interpolation: under 0.1 % of the heave at 32 per period)."""
BLOCK_FRACTION = 0.04  # block of the two-rate filters, in peak periods
HEAD_PERIODS = 0.25  # full-rate head of the two-rate filters, in peak periods
MEMORY_PERIODS = 14.0  # memory of the Wiener filters, in peak periods
HORIZONTAL_MEMORY = 0.75
"""Memory of the surge and sway Wiener filters, a fraction of the heave filters'. Their input
is levelled with the gyros, whose slow error (a tilt wander of ~2e-4 rad over tens of seconds
with the tactical grade, which their design's random walk does not describe) a longer memory
lets through: rough sea, tactical, surge 1.29x its bound with the heave's memory (14 periods),
1.19x at 0.75. Chosen on the tuning seas' cells (JONSWAP Tp 4 s, Pierson-Moskowitz Tp 3 s):
worst surge or sway 1.48 / 1.34 / 1.33x at 1 / 0.75 / 0.5, modern MEMS best at 0.75."""
RELAYOUT_RATIO = 1.2
"""Factor between the tracked heave frequency and the one the Wiener filters' layout (block,
head and memory, :data:`BLOCK_FRACTION`, :data:`HEAD_PERIODS`, :data:`MEMORY_PERIODS`) was
sized for past which a re-tune lays them out again. Laid out only at the acquisition, the
filters kept its layout: on the lab rough sea the bank's first peak was 0.78 Hz, moment
matching brought the frequency to 0.40 Hz within 30 s, and the filters' memory stayed at
7 periods instead of 14 (tactical: their design error 1.02x -> 1.10x the causal bound)."""
MODEL_CUT = 12.0
"""[peak frequencies] above which the filters' design spectrum has no heave, until the band
edge is measured (:meth:`MotionReferenceUnit._check_edge`); until the record is long enough
to look for it, of the higher of the tracked and the bank's peak frequency
(:meth:`MotionReferenceUnit._cut`)."""
EDGE_AFTER = 60.0  # [s] of record before the band edge is first measured
EDGE_VISIBLE = 10.0
"""Model acceleration spectrum / sensor noise floor above which the sea's motion at a
frequency would be plainly visible in the record (the bins the band edge is looked for in)."""
EDGE_SEGMENT = 4096  # [samples] shortest Welch segment of the band-edge spectrum
EDGE_MARGIN = 0.03
"""The design edge lies this fraction and two Welch bins above the measured one. The measured
edge scatters by a few bins from record to record (lab calm sea, seeds 1-6: the design edge
at 1 % landed 0.2 % below to 1.7 % above the sea's true edge); below it the predictors fail
(at 1 %: calm, tactical, seed 4, 0.25 s forecast 3.8x its bound, heave 1.26x; held out,
rough, tactical, seed 7: 5.6x and 1.50x, surge 3.1x; at 3 %: 1.03x / 1.05x and 1.08x /
1.05x / 1.11x). The price elsewhere is a 0.25 s forecast 0.03-0.06 of its bound higher
(moderate and rough seas, modern and tactical MEMS, seeds 1-6; tactical also on 7-12),
heave unchanged."""
EDGE_ROUGH = 0.05  # measured / model acceleration spectrum of the rough first edge
EDGE_TOLERANCE = 0.03  # relative change of the band edge that re-designs the Wiener filters
CHANNEL_NAMES = ("heave", "surge", "sway", "yaw", "pitch")
_ORDER = (2, 2, 2, 1, 0)  # measurement derivative per channel
_VALID = (
    "adaptation_time",
    "check_interval",
    "dt",
    "frequency",
    "frequency_range",
    "grade",
    "heave_std",
    "horizon",
    "lag",
    "lever_arm",
    "line_tracking",
    "retune_tolerance",
    "wiener",
)


TILT_NOISE_FLOOR = 0.01
"""Smallest noise [m/s^2] assumed on the levelled horizontal acceleration.

The surge and sway channels carry the tilt and gyro-bias error states, and their measurement,
beyond the sensor's noise, carries the mismatch of wave models not yet tuned. Trusted to a
tactical grade's 0.001 m/s^2, the wave acceleration of the first seconds is taken for tilt and
the attitude diverges (moderate sea, seeds 0 and 2: roll error 104 deg). At 0.01 the legacy
and thesis grades are unaffected (their noise is larger); the modern grade's heave and attitude
move by less than 0.1 %, and the modern and tactical grades' surge and sway come nearer their
bounds (``benchmarks/bench_estimation.py --quick``, moderate: modern surge 1.46x -> 1.39x,
tactical 2.96x -> 2.27x).
"""


class MotionEstimate:
    """The estimator's outputs at one sample (attributes in SI units: m, m/s, rad, rad/s).

    Attributes:
        roll, pitch: Attitude [rad].
        yaw: Wave-frequency yaw about the (slow) heading [rad].
        yaw_rate: Yaw rate [rad/s].
        heave, surge, sway: Displacement of the point of interest in the level,
            heading-following frame [m].
        heave_rate, surge_rate, sway_rate: Their velocities [m/s].
        delayed_heave: Fixed-lag smoothed heave ``lag`` seconds ago [m].
        bridged: Whether this sample was a dropout bridged by the models.
        line_mode: Whether the heave comes from the regular-wave line tracker.
    """

    __slots__ = (
        "bridged",
        "delayed_heave",
        "heave",
        "heave_rate",
        "line_mode",
        "pitch",
        "roll",
        "surge",
        "surge_rate",
        "sway",
        "sway_rate",
        "yaw",
        "yaw_rate",
    )

    def __init__(self, out: list[float]) -> None:
        self.roll = out[kern.O_ROLL]
        self.pitch = out[kern.O_PITCH]
        self.yaw = out[kern.O_YAW]
        self.yaw_rate = out[kern.O_YAW_RATE]
        self.heave = out[kern.O_HEAVE]
        self.surge = out[kern.O_SURGE]
        self.sway = out[kern.O_SWAY]
        self.heave_rate = out[kern.O_HEAVE_RATE]
        self.surge_rate = out[kern.O_SURGE_RATE]
        self.sway_rate = out[kern.O_SWAY_RATE]
        self.delayed_heave = out[kern.O_DELAYED]
        self.bridged = out[kern.O_BRIDGED] != 0.0
        self.line_mode = out[kern.O_LINE] != 0.0

    def __repr__(self) -> str:
        return (
            f"MotionEstimate(roll={self.roll:.5f}, pitch={self.pitch:.5f}, "
            f"heave={self.heave:.5f}, surge={self.surge:.5f}, sway={self.sway:.5f})"
        )


@dataclass(frozen=True)
class MotionEstimates:
    """The estimator's outputs over a record: ``(N,)`` arrays named as :class:`MotionEstimate`."""

    roll: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    heave: np.ndarray
    surge: np.ndarray
    sway: np.ndarray
    heave_rate: np.ndarray
    surge_rate: np.ndarray
    sway_rate: np.ndarray
    delayed_heave: np.ndarray
    bridged: np.ndarray
    line_mode: np.ndarray

    @property
    def attitude(self) -> np.ndarray:
        """``(N, 2)`` roll, pitch [rad], as :meth:`ComplementaryFilter.run` returns."""
        return np.column_stack([self.roll, self.pitch])

    def __len__(self) -> int:
        return int(self.heave.shape[0])


@dataclass(frozen=True)
class Forecast:
    """Model forecast of heave, surge and pitch at ``t + dt .. t + steps dt``.

    Attributes:
        mean: ``(steps, 3)`` heave [m], surge [m], pitch [rad].
        variance: ``(steps, 3)`` their error variances under the model [m^2, m^2, rad^2]
            (channels are independent filters: no cross terms).
    """

    mean: np.ndarray
    variance: np.ndarray

    @property
    def std(self) -> np.ndarray:
        """``(steps, 3)`` error standard deviations."""
        return np.sqrt(self.variance)


ANTI_ALIAS = 0.2  # [1/dt] frequency of the model's anti-alias pole pair (20 Hz at 100 Hz)
ANTI_ALIAS_DAMPING = 0.7


@functools.lru_cache(maxsize=64)
def _model_at(ratio: float) -> SpectrumModel:
    """The JONSWAP model with an anti-alias pole pair at ``ratio`` peak frequencies, balanced.

    The discrete filter samples the continuous model; without the extra pair the model's
    acceleration (falling only as ``f^-2`` above the fit) would fold back from above the
    Nyquist frequency onto the wave band, a disturbance the sampled sea does not have. The
    states are scaled so that the stationary covariance has a unit diagonal per block.
    """
    model = jonswap_model(
        JONSWAP_FIT["frequencies"] + (ratio,),
        JONSWAP_FIT["dampings"] + (ANTI_ALIAS_DAMPING,),
        JONSWAP_FIT["numerator_power"],
    )
    scale = np.ones(model.a.shape[0])
    for j, size in model.blocks:
        scale[j : j + size] = math.sqrt(float(np.mean(np.diag(model.covariance)[j : j + size])))
    return SpectrumModel(
        model.a,
        model.b / scale,
        model.c * scale,
        model.blocks,
        model.covariance / np.outer(scale, scale),
        model.crossing_period,
    )


def _model(frequency: float, dt: float) -> SpectrumModel:
    # quantise the anti-alias ratio so that the cache is hit while the peak frequency settles
    ratio = ANTI_ALIAS / (dt * frequency)
    return _model_at(float(f"{ratio:.3g}"))


def _jonswap_at(frequency: float, std: float, gamma: float = 3.3, cut: float = MODEL_CUT):
    """One-sided JONSWAP displacement spectrum of peak ``frequency`` and deviation ``std``.

    Zero above ``cut`` peak frequencies: the band the filters are designed for.
    """
    from ..motion import jonswap_spectrum

    hs, tp = 4.0 * std, 1.0 / frequency
    high = cut * frequency

    def spectrum(f: np.ndarray) -> np.ndarray:
        f = np.abs(np.asarray(f, dtype=float))
        out = np.zeros_like(f)
        inside = (f > 0.0) & (f <= high)
        out[inside] = jonswap_spectrum(f[inside], hs, tp, gamma)
        return out

    return spectrum


@functools.lru_cache(maxsize=64)
def _design_crossing(cut: float) -> float:
    """Mean period x peak frequency of the filters' design spectrum cut at ``cut`` peaks."""
    grid = np.linspace(1e-3, cut, 200001)
    design = _jonswap_at(1.0, 1.0, cut=cut)(grid)
    return math.sqrt(np.trapezoid(design, grid) / np.trapezoid(grid**2 * design, grid))


def _bank(dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Resonator coefficients ``(K, 3)``, centre frequencies ``(K,)`` and ``int |H|^2 df``."""
    fs = 1.0 / dt
    freqs = np.geomspace(BANK_RANGE[0], min(BANK_RANGE[1], 0.4 * fs), BANK_SIZE)
    coef = np.empty((freqs.size, 3))
    width = np.empty(freqs.size)
    grid = np.linspace(0.0, 0.5 * fs, 200001)
    for i, f in enumerate(freqs):
        b, a = signal.iirpeak(f, BANK_Q, fs=fs)
        coef[i] = (b[0], a[1], a[2])
        _, resp = signal.freqz(b, a, worN=grid, fs=fs)
        width[i] = np.trapezoid(np.abs(resp) ** 2, grid)
    return coef, freqs, width


_FORECAST_FIR = (kern.HEAVE, kern.SURGE)  # channels forecast by Wiener predictors


@dataclass(frozen=True)
class _Predictor:
    """Wiener predictors of one channel at node leads, and their interpolation to every step.

    Attributes:
        weights: ``(K, H + T)`` predictor weights at the ``K`` node leads (on the features of
            :meth:`MotionReferenceUnit._fir_features`).
        spline: ``(S, K + 2)`` cubic-spline weights from the value at lead 0, the values at
            the nodes and the rate at lead 0 [per sample] to leads ``1 .. S`` samples. The
            spline starts with the real-time rate estimate, the derivative of the optimal
            predictor at lead 0 (``d/d tau E[z(t + tau) | past] = E[z'(t) | past]``).
        variance: ``(S,)`` design error variance at leads ``1 .. S`` (linear between nodes).
    """

    weights: np.ndarray
    spline: np.ndarray
    variance: np.ndarray

    @staticmethod
    def design(
        leads: np.ndarray, weights: np.ndarray, error_now: float, errors: np.ndarray, steps: int
    ) -> _Predictor:
        nodes = np.concatenate(([0], leads)).astype(float)
        every = np.arange(1, steps + 1, dtype=float)
        start = ((1, np.zeros(nodes.size)), "not-a-knot")
        values = CubicSpline(nodes, np.eye(nodes.size), bc_type=start)
        slope = CubicSpline(nodes, np.zeros(nodes.size), bc_type=((1, 1.0), "not-a-knot"))
        spline = np.column_stack((values(every), slope(every)))
        variance = np.interp(every, nodes, np.concatenate(([error_now], errors)))
        return _Predictor(weights, spline, variance)

    def forecast(
        self, now: float, rate: float, features: np.ndarray, steps: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Mean and variance at leads ``1 .. steps``.

        From the value ``now``, the ``rate`` now [per sample] and the Wiener features.
        """
        values = np.concatenate(([now], self.weights @ features, [rate]))
        return self.spline[:steps] @ values, self.variance[:steps]


class MotionReferenceUnit:
    """Real-time roll, pitch, yaw rate, heave, surge and sway from a six-axis IMU (module doc).

    Args:
        dt: Sample period [s].
        grade: IMU grade: a name (``"legacy"``, ``"modern"``, ``"tactical"``, ``"thesis"``), an
            :class:`~redundancy.motion.ImuSpec` or an :class:`~redundancy.motion.Imu`; its noise,
            bias and bias-instability figures set the filters' noise models. A spec at another
            rate is converted to ``1 / dt``.
        lever_arm: ``(3,)`` sensor position relative to the point whose motion is wanted, in
            the body frame [m]; by default the grade's mount when ``grade`` is an ``Imu`` (the
            point is then the platform origin), else zero.
        lag: Delay of the fixed-lag smoothed heave [s], 0-2 (rounded to samples).
        horizon: Longest forecast the estimator caches [s].
        frequency: Initial peak-frequency guess [Hz] (replaced by the acquisition).
        heave_std: Initial heave standard-deviation guess [m].
        frequency_range: ``(low, high)`` bounds of the tracked peak frequency [Hz].
        adaptation_time: Averaging time of the adaptation statistics [s].
        check_interval: Time between two adaptation checks of one channel [s].
        retune_tolerance: Relative change of the peak frequency that re-tunes a channel.
        line_tracking: Use the regular-wave line tracker when a line explains the heave.
        wiener: Take heave, surge and sway (and the delayed heave) from the causal Wiener
            filters of the tracked spectrum; ``False``: from the Kalman channels.

    Raises:
        InvalidInputError: A parameter out of range.
        UnknownChoiceError: Unknown grade name.
        UnknownOptionError: Unknown keyword arguments.

    Attributes:
        spec: The IMU spec in use (at the rate ``1 / dt``).
        frequency: ``(5,)`` peak frequency of each channel's model [Hz] (heave, surge, sway,
            yaw, pitch).
        std: ``(5,)`` standard deviation of each channel's model [m, m, m, rad, rad].
        retunes: Number of channel re-tunings.
        acquisitions: Number of frequency acquisitions from the resonator bank.
        bridged_count: Number of bridged (dropout) samples.
        band_edge: Highest frequency of the sea's motion measured in the acceleration
            spectrum, as the Wiener filters are designed to it [Hz] (``None`` until measured;
            the Nyquist frequency when the sea's tail meets the noise first).
    """

    def __init__(
        self,
        dt: float,
        *,
        grade: object = "legacy",
        lever_arm: object = None,
        lag: float = 0.5,
        horizon: float = 3.0,
        frequency: float = 0.2,
        heave_std: float = 0.1,
        frequency_range: object = (0.03, 2.0),
        adaptation_time: float = 120.0,
        check_interval: float = 10.0,
        retune_tolerance: float = 0.03,
        line_tracking: bool = True,
        wiener: bool = True,
        **unknown: object,
    ) -> None:
        from ..motion import Imu, imu_spec

        reject_unknown("MotionReferenceUnit", unknown, _VALID)
        self.dt = check_dt(dt)
        spec = imu_spec(grade)
        if abs(spec.rate * self.dt - 1.0) > 1e-6:
            spec = spec.at_rate(1.0 / self.dt)
        self.spec = spec
        if lever_arm is None:
            lever = np.asarray(grade.mount if isinstance(grade, Imu) else (0.0, 0.0, 0.0))
        else:
            lever = as_vector("lever_arm", lever_arm, 3)
        self.lever_arm = np.array(lever, dtype=float)
        band = as_vector("frequency_range", frequency_range, 2)
        if not 0.0 < band[0] < band[1] < 0.5 / self.dt:
            raise InvalidInputError(
                "frequency_range", f"expected 0 < low < high < Nyquist, got {band}"
            )
        self.frequency_range = (float(band[0]), float(band[1]))
        self.lag = as_scalar("lag", lag, nonnegative=True, high=2.0)
        self._lag_steps = int(round(self.lag / self.dt))
        self.horizon = as_scalar("horizon", horizon, positive=True, high=30.0)
        self._horizon_steps = max(1, int(round(self.horizon / self.dt)))
        self.initial_frequency = as_scalar(
            "frequency", frequency, low=self.frequency_range[0], high=self.frequency_range[1]
        )
        self.initial_std = as_scalar("heave_std", heave_std, positive=True)
        self.adaptation_time = as_scalar("adaptation_time", adaptation_time, positive=True)
        self.check_interval = as_scalar("check_interval", check_interval, positive=True)
        self.retune_tolerance = as_scalar("retune_tolerance", retune_tolerance, positive=True)
        self.line_tracking = bool(line_tracking)
        self.wiener = bool(wiener)
        self._crossing = jonswap_model().crossing_period
        self._bank_coef, self._bank_freq, self._bank_width = _bank(self.dt)
        # one channel is checked every `offset` samples, each every `check_steps`
        self._offset = max(1, int(round(self.check_interval / self.dt / kern.CHANNELS)))
        self._check_steps = self._offset * kern.CHANNELS
        self._stride = max(1, int(round(0.05 / self.dt)))
        self.reset()

    # ------------------------------------------------------------------ noise figures
    @property
    def accel_noise(self) -> float:
        """White accelerometer error per sample, noise and rounding [m/s^2] (from the grade)."""
        return self.spec.accel_sigma

    @property
    def gyro_noise(self) -> float:
        """White gyro error per sample, noise and rounding [rad/s] (from the grade)."""
        return self.spec.gyro_sigma

    def _extras(self, channel: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Transition block, noise, measurement entries and initial covariance of the extras."""
        dt, spec = self.dt, self.spec
        block = np.zeros((2, 2))
        noise = np.zeros(2)
        meas = np.zeros(2)
        start = np.zeros(2)
        gyro_drift = max(spec.gyro_bias_drift, 1e-7)
        accel_drift = max(spec.accel_bias_drift, 2e-6)
        if channel == kern.HEAVE:
            block[0, 0] = 1.0
            noise[0] = accel_drift**2 * dt
            meas[0] = 1.0
            start[0] = max(spec.accel_bias, 0.01) ** 2
        elif channel in (kern.SURGE, kern.SWAY):
            block[:] = ((1.0, -dt), (0.0, 1.0))
            noise[0] = (self.gyro_noise * dt) ** 2 + (accel_drift / GRAVITY) ** 2 * dt
            noise[1] = gyro_drift**2 * dt
            meas[0] = -GRAVITY if channel == kern.SURGE else GRAVITY
            start[0] = 0.05**2
            start[1] = max(spec.gyro_bias, 1e-4) ** 2
        elif channel == kern.YAW:
            block[0, 0] = 1.0
            noise[0] = gyro_drift**2 * dt
            meas[0] = 1.0
            start[0] = max(spec.gyro_bias, 1e-4) ** 2
        else:
            block[0, 0] = 1.0
            noise[0] = 1e-10 * dt
            meas[0] = 1.0
            start[0] = 0.05**2
        return block, noise, meas, start

    def _noise_variance(self, channel: int) -> float:
        if channel in (kern.SURGE, kern.SWAY):
            return max(self.accel_noise, TILT_NOISE_FLOOR) ** 2
        if channel == kern.HEAVE:
            return self.accel_noise**2
        if channel == kern.YAW:
            return self.gyro_noise**2
        return (0.1 * self.gyro_noise) ** 2 + 1e-10

    # ------------------------------------------------------------------ tuning
    def _tune(self, channel: int, frequency: float, std: float) -> None:
        """Set channel ``channel``'s model to peak ``frequency`` [Hz] and ``std``."""
        m = _model(frequency, self.dt)
        wave = kern.WAVE
        scale = frequency * self.dt
        phi = self._phi[channel]
        dense = np.zeros((kern.STATES, kern.STATES))
        for b, (j, _) in enumerate(m.blocks):
            sigma, omega = m.a[j, j], m.a[j + 1, j]
            growth = math.exp(sigma * scale)
            c, s = growth * math.cos(omega * scale), growth * math.sin(omega * scale)
            phi[b] = ((c, -s), (s, c))
            dense[j : j + 2, j : j + 2] = phi[b]
        block, noise, meas, _ = self._extras(channel)
        e = kern.EXTRA
        phi[kern.BLOCKS - 1] = block
        dense[e : e + 2, e : e + 2] = block
        stationary = std * std * m.covariance
        trans = dense[:wave, :wave]
        q = np.zeros((kern.STATES, kern.STATES))
        q[:wave, :wave] = stationary - trans @ stationary @ trans.T
        q[:wave, :wave] = 0.5 * (q[:wave, :wave] + q[:wave, :wave].T)
        q[e, e], q[e + 1, e + 1] = noise
        self._q[channel] = q
        order = _ORDER[channel]
        row = m.c.copy()
        for _ in range(order):
            row = row @ m.a
        h = np.zeros(kern.STATES)
        h[:wave] = frequency**order * row
        h[e : e + 2] = meas
        self._h[channel] = h
        self._rows[channel] = 0.0
        self._rows[channel, 0, :wave] = m.c
        self._rows[channel, 1, :wave] = frequency * (m.c @ m.a)
        self._dense[channel] = dense
        self._unit_cov[channel] = m.covariance
        self.frequency[channel] = frequency
        self.std[channel] = std
        self._forecast_cache = {}  # the model forecast rows, per channel
        if channel <= kern.SWAY and self._fir_enabled:
            self._design_fir(channel)

    # ------------------------------------------------------------------ Wiener filters
    def _fir_drift(self, channel: int) -> float:
        accel = max(self.spec.accel_bias_drift, 2e-6)
        if channel == kern.HEAVE:
            return accel
        return math.hypot(accel, GRAVITY * self.gyro_noise * math.sqrt(self.dt))

    def _design_fir(self, channel: int) -> None:
        """Optimal finite causal (and, for heave, fixed-lag) filters of a channel's spectrum."""
        f, std = self.frequency[channel], self.std[channel]
        targets = (
            ((0, 0), (1, 0), (0, self._lag_steps)) if channel == kern.HEAVE else ((0, 0), (1, 0))
        )
        block, head, tail = self._fir_shape
        if channel != kern.HEAVE:
            memory = HORIZONTAL_MEMORY * self._fir_memory()
            tail = max(1, min(tail, int(math.ceil((memory - head) / block))))
        leads = self._forecast_leads(f) if channel in _FORECAST_FIR else np.zeros(0, int)
        self._design_cut[channel] = cut = self._cut(f)
        fir = mixed_fir(
            _jonswap_at(f, std, cut=cut),
            self.accel_noise,
            self.dt,
            head=head,
            block=block,
            tail=tail,
            drift=self._fir_drift(channel),
            targets=targets + tuple((0, -int(lead)) for lead in leads),
            moments=1 if channel == kern.HEAVE else 2,
        )
        weights = np.zeros((fir.weights.shape[0], self._wts.shape[2]))
        weights[:, : fir.weights.shape[1]] = fir.weights  # the oldest blocks unweighted
        count = len(targets)
        self._fir_error[channel, :count] = fir.error[:count]
        self._wts[channel, :count] = weights[:count]
        self._fpar[channel, kern.F_COUNT] = count
        if leads.size:
            self._predictors[channel] = _Predictor.design(
                leads, weights[count:], fir.error[0], fir.error[count:], self._horizon_steps
            )

    def _cut(self, frequency: float) -> float:
        """The design spectrum's cut in multiples of ``frequency`` (3 significant digits).

        Without a measured band edge, ``MODEL_CUT`` times ``frequency``; before the record
        is long enough to look for the edge, times the higher of ``frequency`` and the
        bank's peak: a design narrower than the sea's band fails with a low-noise sensor (its
        error a few hertz oscillation that also drags the moment matching), one wider loses
        little, and a first frequency can be low (calm lab sea, tactical, seed 12: 0.45 Hz
        at the acquisition, the sea 0.53 Hz, its band to 5.3 Hz: heave 1.27 -> 1.10x its
        bound over 120-600 s). The early design also changes the path of the two-peak seas,
        whose edge is never found: swell + wind sea A 3.4 / 14.8 / 50x -> 3.5 / 17.4 / 63x,
        B modern 11.2 -> 11.9x (legacy / modern / tactical MEMS, seed 1; far from their
        bounds either way).
        """
        if self.band_edge is None:
            early = self.acquisitions > 0 and not self._edge_looked
            peak = self._bank_peak() if early else None
            higher = max(frequency, peak[0]) if peak is not None else frequency
            return float(f"{MODEL_CUT * higher / frequency:.3g}")
        return float(f"{max(self.band_edge / frequency, 1.5):.3g}")

    def _check_edge(self, time: float) -> None:
        """Measure the band edge of the heave motion; re-design the Wiener filters if it moved.

        The edge is the highest frequency at which the record's vertical acceleration
        spectrum (Welch, Blackman-Harris segments of at least ``EDGE_SEGMENT`` samples and
        eight peak periods, the sensor's noise floor from the grade subtracted) still holds
        half its level relative to the tracked model's, among the frequencies above twice
        the peak where the model stands ``EDGE_VISIBLE`` times above the noise floor. The
        level is the median ratio below a rough edge (the last frequency holding
        ``EDGE_ROUGH`` of the model): the model's own level is off by the errors of the
        tracked peak frequency and height. A windowed spectrum is half way down at a sharp
        edge. The design edge lies ``EDGE_MARGIN`` and two Welch bins above it: a
        predictor designed for a band narrower than the sea's extrapolates the band-limited
        part and fails badly (moderate sea, tactical grade, 0.25 s ahead: 2.1x the bound at
        0.2 % below the true edge, 8.6x at 0.6 % below), one designed a little wider loses
        little (1.06x at 1.7 % above, 1.15x at 5 %). When the sea holds its level at every
        such frequency, its tail meets the noise first and there is no edge: the design
        spectrum then runs to the Nyquist frequency. The heave, surge and sway filters (and
        their predictors) use this edge in place of ``MODEL_CUT`` peak frequencies.
        """
        if time < EDGE_AFTER or self.acquisitions == 0 or not self._fir_enabled:
            return
        f_p, std = self.frequency[kern.HEAVE], self.std[kern.HEAVE]
        available = self._recorded()
        segment = EDGE_SEGMENT
        while segment < 8.0 / (f_p * self.dt) and 2 * segment <= available // 2:
            segment *= 2
        if available < 2 * segment:
            return
        self._edge_looked = True
        record = self._recent(kern.HEAVE, available)
        freq, power = signal.welch(
            record,
            fs=1.0 / self.dt,
            window="blackmanharris",
            nperseg=segment,
            detrend="linear",
        )
        floor = 2.0 * self.accel_noise**2 * self.dt
        nyquist = 0.5 / self.dt
        model = (2.0 * math.pi * freq) ** 4 * _jonswap_at(f_p, std, cut=nyquist / f_p)(freq)
        visible = (freq > 2.0 * f_p) & (model > EDGE_VISIBLE * floor)
        if not np.any(visible):
            return
        ratio = np.where(visible, (power - floor) / np.maximum(model, 1e-300), 0.0)
        # the tracked model's level is off by the errors of f_p and sigma (a constant factor
        # on the f^-5 tail): measure the ratio against its own median below a rough edge
        rough = np.flatnonzero(ratio > EDGE_ROUGH)
        if rough.size == 0:
            return
        band = visible & (freq <= freq[rough[-1]])
        level = float(np.median(ratio[band]))
        if not level > 0.0:
            return
        holds = np.flatnonzero(ratio >= 0.5 * level)
        last = float(freq[holds[-1]])
        if last >= float(freq[visible][-1]):
            edge = nyquist
        else:
            edge = last * (1.0 + EDGE_MARGIN) + 2.0 * float(freq[1] - freq[0])
        if self.band_edge is not None and abs(edge / self.band_edge - 1.0) <= EDGE_TOLERANCE:
            return
        self.band_edge = edge
        for channel in (kern.HEAVE, kern.SURGE, kern.SWAY):
            self._design_fir(channel)

    def _forecast_leads(self, frequency: float) -> np.ndarray:
        """Leads [samples] of the Wiener predictors: ``FORECAST_NODES`` a period, to the horizon."""
        stride = max(1, int(1.0 / (FORECAST_NODES * frequency * self.dt)))
        count = -(-self._horizon_steps // stride)
        return stride * np.arange(1, count + 1)

    def _fir_features(self, channel: int) -> np.ndarray:
        """The Wiener filters' input now: ``H`` newest samples, then ``T`` block means."""
        block, head, tail = self._fir_shape
        nh = self._hist.shape[1] // 2
        newest = int(self._fpar[channel, kern.F_POS]) + nh
        base = newest - head
        return np.concatenate(
            (
                self._hist[channel, newest - head + 1 : newest + 1][::-1],
                self._ma[channel, base - (tail - 1) * block : base + 1 : block][::-1],
            )
        )

    def _recorded(self) -> int:
        """Samples in the Wiener filters' full-rate history."""
        return min(self._count, self._hist.shape[1] // 2)

    def _layout_stale(self, frequency: float) -> bool:
        """Whether the filters' layout is to be made again for a heave ``frequency`` [Hz].

        When the frequency has moved by more than :data:`RELAYOUT_RATIO` from the layout's,
        or the layout was cut to a short record that has since grown by that factor.
        """
        ratio = frequency / self._layout_frequency
        if max(ratio, 1.0 / ratio) > RELAYOUT_RATIO:
            return True
        return self._layout_capped and self._recorded() > RELAYOUT_RATIO * self._fir_memory()

    def _fir_memory(self) -> int:
        """Samples the heave filters' layout spans (full-rate head and block tail)."""
        block, head, tail = self._fir_shape
        return head + tail * block

    def _fir_layout(self, frequency: float) -> None:
        """Block length, head and tail sizes for a peak ``frequency``; rebuild the block means."""
        samples = 1.0 / (frequency * self.dt)  # samples per peak period
        block = max(1, int(round(BLOCK_FRACTION * samples)))
        head = max(2 * block, int(round(HEAD_PERIODS * samples)))
        wanted = min(MEMORY_PERIODS * samples, FIR_MEMORY / self.dt)
        # never longer than the record: the history before the first sample is zeros, and a
        # step from zero to the accelerometer's bias, double-integrated over a memory longer
        # than the record, is a transient of metres
        memory = min(wanted, float(self._recorded()))
        tail = max(1, int(math.ceil((memory - head) / block)))
        self._fir_shape = (block, head, tail)
        self._layout_frequency = frequency
        self._layout_capped = memory < wanted
        self._wts = np.zeros((3, 3, head + tail))
        # moving means of the new block length over the full-rate history (ring order kept)
        nh = self._hist.shape[1] // 2
        kernel = np.full(block, 1.0 / block)
        for ch in range(3):
            pos = int(self._fpar[ch, kern.F_POS])
            ordered = np.roll(self._hist[ch, :nh], -(pos + 1))  # oldest first, newest last
            padded = np.concatenate([np.full(block - 1, ordered[0]), ordered])
            means = np.convolve(padded, kernel, mode="valid")
            ring = np.roll(means, pos + 1)
            self._ma[ch, :nh] = ring
            self._ma[ch, nh:] = ring
            self._fpar[ch, kern.F_BLOCK] = block
            self._fpar[ch, kern.F_HEAD] = head
            self._fpar[ch, kern.F_TAIL] = tail

    def reset(self) -> None:
        """Forget everything and start again from the initial guesses."""
        c, s = kern.CHANNELS, kern.STATES
        self._att = np.zeros(kern.ATT_SIZE)
        self._att[kern.A_Q] = 1.0
        self._att[kern.A_QG] = 1.0
        self._x = np.zeros((c, s))
        self._p = np.zeros((c, s, s))
        self._phi = np.zeros((c, kern.BLOCKS, 2, 2))
        self._q = np.zeros((c, s, s))
        self._h = np.zeros((c, s))
        self._r = np.array([self._noise_variance(i) for i in range(c)])
        self._rows = np.zeros((c, 2, s))
        self._dense = np.zeros((c, s, s))
        self._unit_cov = np.zeros((c, kern.WAVE, kern.WAVE))
        self._stats = np.zeros((c + 1, 4))
        history = 1 << int(math.ceil(math.log2((FIR_MEMORY + 10.0) / self.dt)))
        self._hist = np.zeros((3, 2 * history))
        self._ma = np.zeros((3, 2 * history))
        self._fpar = np.zeros((3, kern.F_SIZE))
        self._fout = np.zeros((3, 3))
        self._fir_error = np.zeros((3, 3))
        self._design_cut = np.full(3, MODEL_CUT)  # per Wiener channel, as last designed
        self._predictors: dict[int, _Predictor] = {}
        self.band_edge: float | None = None
        self._edge_looked = False  # the record has been long enough to look for the edge
        self._join_profiles: tuple[np.ndarray, np.ndarray] | None = None
        self._fir_enabled = False
        self._count = 0
        self._fir_layout(self.initial_frequency)
        self._bank_state = np.zeros((self._bank_coef.shape[0], 2))
        self._bank_power = np.zeros(self._bank_coef.shape[0])
        self._line_x = np.zeros(4)
        self._line_p = np.eye(4) * 1e-6
        self._ring = np.zeros((3, int(round(2.0 / self.dt)) + 2))
        self._beta = np.zeros(self._ring.shape[1])
        self._par = np.zeros(kern.PAR_SIZE)
        par = self._par
        par[kern.P_DT] = self.dt
        par[kern.P_G] = GRAVITY
        par[kern.P_STRIDE] = self._stride
        par[kern.P_ALPHA] = min(1.0, self._stride * self.dt / self.adaptation_time)
        par[kern.P_NIS_ALPHA] = self.dt / LINE_WHITE_TIME
        par[kern.P_LAG] = self._lag_steps
        par[kern.P_LEVER : kern.P_LEVER + 3] = self.lever_arm
        par[kern.P_BANK_ALPHA] = min(1.0, self.dt / BANK_TIME)
        par[kern.P_LINE_R] = self.accel_noise**2
        par[kern.P_LEVEL_PULL] = min(1.0, self.dt / LEVEL_TIME)
        self._out = np.zeros(kern.OUT_SIZE)
        self._work = np.zeros(s)
        self._rot = np.zeros((3, 3))
        self.frequency = np.zeros(c)
        self.std = np.zeros(c)
        self.retunes = 0
        self.acquisitions = 0
        self.bridged_count = 0
        self._count = 0
        self._disagree = 0
        self._line_started = -1
        self._line_std = 0.0  # [m] the heave std the line tracker was last started with
        self._line_settled = False
        self._forecast_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        guesses = (
            self.initial_std,
            0.5 * self.initial_std,
            0.3 * self.initial_std,
            0.01,
            0.02,
        )
        for channel, std in enumerate(guesses):
            self._tune(channel, self.initial_frequency, std)
            _, _, _, start = self._extras(channel)
            p = np.zeros((s, s))
            w, e = kern.WAVE, kern.EXTRA
            p[:w, :w] = (3.0 * std) ** 2 * self._unit_cov[channel]
            p[e, e], p[e + 1, e + 1] = start
            self._p[channel] = p
        self._smoother_weights()
        self._fir_enabled = self.wiener
        if self._fir_enabled:
            for channel in (kern.HEAVE, kern.SURGE, kern.SWAY):
                self._design_fir(channel)
        self._par[kern.P_FIR_ON] = 0.0  # from the first acquisition on

    # ------------------------------------------------------------------ adaptation
    def _prior(self, channel: int) -> np.ndarray:
        phi = self._dense[channel]
        return phi @ self._p[channel] @ phi.T + self._q[channel]

    def _smoother_weights(self) -> None:
        """``beta_m = c P (Phi_cl^T)^m h`` of the heave channel for ``m = 0 .. lag``."""
        ch = kern.HEAVE
        phi, h = self._dense[ch], self._h[ch]
        prior = self._prior(ch)
        gain = prior @ h / (h @ prior @ h + self._r[ch])
        closed = phi @ (np.eye(kern.STATES) - np.outer(gain, h))
        cp = self._rows[ch, 0] @ prior
        v = h.copy()
        beta = np.zeros_like(self._beta)
        for m in range(self._lag_steps + 1):
            beta[m] = cp @ v
            v = closed.T @ v
        self._beta[:] = beta

    def _errors(self, channel: int) -> tuple[float, float]:
        if self._fir_enabled and channel <= kern.SWAY:
            return float(self._fir_error[channel, 0]), float(self._fir_error[channel, 1])
        p = self._p[channel]
        c, cv = self._rows[channel, 0], self._rows[channel, 1]
        return float(c @ p @ c), float(cv @ p @ cv)

    def _moments(self, channel: int) -> tuple[float, float] | None:
        """``(f_p, sigma)`` matching the channel's estimate's variance and mean period."""
        err_z, err_v = self._errors(channel)
        col = 2 if (self._fir_enabled and channel <= kern.SWAY) else 0
        var_z = self._stats[channel, col] + err_z
        var_v = self._stats[channel, col + 1] + err_v
        if not (var_z > 0.0 and var_v > 0.0):
            return None
        period = 2.0 * math.pi * math.sqrt(var_z / var_v)
        low, high = self.frequency_range
        if col == 2:  # the filters' own design spectrum: its cut as designed
            crossing = _design_crossing(float(self._design_cut[channel]))
        else:
            crossing = self._crossing
        f = min(max(crossing / period, low), high)
        return f, math.sqrt(var_z)

    def _bank_peak(self) -> tuple[float, float] | None:
        """Peak frequency [Hz] and standard deviation [m] of the heave from the bank.

        The peak is that of the acceleration spectrum (accelerometer noise, known from the
        grade, subtracted), which lies at ``ACCEL_PEAK_RATIO`` peak frequencies for a JONSWAP
        sea; the heave spectrum ``S_a / omega^4`` would amplify any slow disturbance in the
        lowest bins.
        """
        omega4 = (2.0 * math.pi * self._bank_freq) ** 4
        noise = 2.0 * self.accel_noise**2 * self.dt
        s_acc = self._bank_power / self._bank_width - noise
        s_acc = np.where(s_acc > noise, s_acc, 0.0)
        if not np.any(s_acc > 0.0):
            return None
        i = int(np.argmax(s_acc))
        f = float(self._bank_freq[i])
        if 0 < i < s_acc.size - 1 and s_acc[i - 1] > 0.0 and s_acc[i + 1] > 0.0:
            y0, y1, y2 = np.log(s_acc[i - 1 : i + 2])
            denom = y0 - 2.0 * y1 + y2
            if denom < 0.0:
                shift = 0.5 * (y0 - y2) / denom
                ratio = self._bank_freq[1] / self._bank_freq[0]
                f *= ratio ** float(np.clip(shift, -0.5, 0.5))
        f /= ACCEL_PEAK_RATIO
        spacing = np.gradient(self._bank_freq)
        std = math.sqrt(float(np.sum(s_acc / omega4 * spacing)))
        low, high = self.frequency_range
        return min(max(f, low), high), std

    def _check(self, channel: int) -> None:
        """Adaptation check of one channel (and, for heave, acquisition and line mode)."""
        time = self._count * self.dt
        if channel == kern.HEAVE:
            self._check_acquisition(time)
            self._check_edge(time)
            if self.line_tracking:
                self._check_line(time)
        if time < ACQUIRE_AFTER or self.acquisitions == 0:
            return
        moments = self._moments(channel)
        if moments is None:
            return
        f, std = moments
        f = min(max(f, self.frequency[channel] / MAX_STEP), self.frequency[channel] * MAX_STEP)
        if channel in (kern.SURGE, kern.SWAY, kern.PITCH):
            # the horizontal orbital motion has the heave's spectrum shape (deep water), and
            # the heave is the best-measured channel; a period of its own would let the
            # attitude error's slow wander pull the horizontal models down in frequency. The
            # pitch of a head sea follows the same wave train; the moments of the estimated
            # angle are pulled up by the attitude filter's noise (to the 2 Hz cap, where the
            # pitch forecast the MPC follows diverges)
            f = self.frequency[kern.HEAVE]
        std = min(max(std, self.std[channel] / 1.5), self.std[channel] * 1.5)
        moved = abs(f / self.frequency[channel] - 1.0) > self.retune_tolerance
        relayout = channel == kern.HEAVE and self._fir_enabled and self._layout_stale(f)
        if relayout:
            self._fir_layout(f)
            for other in (kern.SURGE, kern.SWAY):  # the heave's by the re-tune below
                self._design_fir(other)
        if relayout or moved or abs(std / self.std[channel] - 1.0) > STD_TOLERANCE:
            self._tune(channel, f, std)
            self.retunes += 1
            if channel == kern.HEAVE:
                self._smoother_weights()

    def _check_acquisition(self, time: float) -> None:
        if time < ACQUIRE_AFTER:
            return
        peak = self._bank_peak()
        if peak is None:
            return
        f, std = peak
        ratio = f / self.frequency[kern.HEAVE]
        first = self.acquisitions == 0
        if first or max(ratio, 1.0 / ratio) > REACQUIRE_RATIO:
            self._disagree += 1
        else:
            self._disagree = 0
        periods = REACQUIRE_PERIODS / (self.frequency[kern.HEAVE] * self.check_interval)
        if first or self._disagree >= max(REACQUIRE_CHECKS, math.ceil(periods)):
            self._disagree = 0
            self.acquisitions += 1
            std = self.std[kern.HEAVE]  # the bank's height is rough; moment matching refines
            self._fir_layout(f)
            for channel in range(kern.CHANNELS):
                self._tune(channel, f, std if channel == kern.HEAVE else self.std[channel])
            self._stats[:] = 0.0
            self._att[kern.A_NSTAT] = 0.0
            self._par[kern.P_FIR_ON] = 1.0 if self._fir_enabled else 0.0
            self._smoother_weights()

    def _start_line(self, time: float) -> None:
        moments = self._moments(kern.HEAVE)
        if moments is None:
            return
        f, std = moments
        self._fit_line(2.0 * math.pi * f / self._crossing, std)
        self._reset_line_agreement()
        self._line_started = self._count
        self._line_settled = False

    def _fit_line(self, omega: float, std: float, refit: bool = False) -> None:
        """Fit the line tracker afresh to the record, linearised at ``omega`` [rad/s].

        ``std`` [m] is the sea's heave standard deviation: the prior of the amplitude and the
        scale of its process noise. A ``refit`` starts from the tracker's own phasor and bias
        (turned back over the record with ``omega``), with the prior's uncertainty.
        """
        self._line_std = std
        x = self._x[kern.HEAVE]
        # A first fit starts the line's phase and amplitude at zero, known to the sea's std:
        # the replay fits them to the recorded accelerations. (Started from the broadband
        # estimate of the moment, the fit inherits that estimate's error: on the thesis wave,
        # seeds 1-8, 3.9-100 %, median 7.7 %, against 1.7-3.6 %, median 2.7 %, from zero.)
        if refit:
            self._line_x[3] = omega
        else:
            self._line_x[:] = (0.0, 0.0, x[kern.EXTRA], omega)
        self._line_p[:] = np.diag(
            [
                (0.5 * std) ** 2,
                (0.5 * std) ** 2,
                self._p[kern.HEAVE, kern.EXTRA, kern.EXTRA],
                (0.05 * omega) ** 2,
            ]
        )
        par = self._par
        par[kern.P_LINE_QU] = std**2 * self.dt / LINE_MEMORY
        par[kern.P_LINE_QB] = self._q[kern.HEAVE, kern.EXTRA, kern.EXTRA]
        par[kern.P_LINE_QW] = (1e-3 * omega) ** 2 * self.dt / LINE_MEMORY
        par[kern.P_LINE_ON] = 1.0
        par[kern.P_LINE_MODE] = 0.0
        par[kern.P_HLINE_ON] = 0.0
        self._replay_line()

    def _replay_line(self) -> None:
        """Start the line tracker on the recorded acceleration rather than from now.

        The start state (zero amplitude and the heave channel's bias, or on a refit the
        tracker's own) is turned back over
        the record with the tracker's frequency and the tracker then runs over the recorded
        vertical accelerations (the ring of the Wiener filters: up to ``FIR_MEMORY``), so that
        a line found after ``LINE_AFTER`` seconds is fitted to all of them.
        """
        available = self._recorded() - 1
        if available <= 0:
            return
        x = self._line_x
        angle = -x[3] * available * self.dt
        c, s = math.cos(angle), math.sin(angle)
        x[0], x[1] = c * x[0] - s * x[1], s * x[0] + c * x[1]
        record = self._recent(kern.HEAVE, available)
        kern.line_replay(x, self._line_p, self._par, np.ascontiguousarray(record), self._work)

    def _recent(self, channel: int, samples: int) -> np.ndarray:
        """The newest ``samples`` inputs of a Wiener channel's ring, oldest first (a view)."""
        newest = int(self._fpar[channel, kern.F_POS]) + self._hist.shape[1] // 2
        return self._hist[channel, newest - samples + 1 : newest + 1]

    def _reset_line_agreement(self) -> None:
        """Restart the line tracker's agreement statistic as a running mean from now."""
        self._stats[kern.CHANNELS] = 0.0
        self._att[kern.A_NLINE] = 0.0

    def _check_line(self, time: float) -> None:
        par = self._par
        if time < LINE_AFTER:
            return
        if par[kern.P_LINE_ON] == 0.0:
            self._start_line(time)
            return
        running = (self._count - self._line_started) * self.dt
        err_bb, _ = self._errors(kern.HEAVE)
        err_line = float(self._line_p[0, 0])
        ratio = self._stats[kern.CHANNELS, 0] / max(err_bb + err_line, 1e-30)
        innovations = self._stats[kern.CHANNELS, 3] * self.dt >= LINE_WHITE_TIME
        u1, u2, _, w = self._line_x
        snr = 0.5 * w**4 * (u1 * u1 + u2 * u2) / max(float(par[kern.P_LINE_R]), 1e-30)
        threshold = min(LINE_WHITE, 1.0 + max(LINE_WHITE_FLOOR, LINE_WHITE_SHARE * snr))
        white = innovations and self._stats[kern.CHANNELS, 2] < threshold
        omega_bb = 2.0 * math.pi * self.frequency[kern.HEAVE] / self._crossing
        drift = abs(self._line_x[3] / omega_bb - 1.0)
        if par[kern.P_LINE_MODE] != 0.0:
            if not white and (ratio > LINE_LEAVE or drift > 0.3):
                par[kern.P_LINE_MODE] = 0.0
                par[kern.P_HLINE_ON] = 0.0
                self._start_line(time)
                return
            self._fit_horizontal_lines()
            return
        if running < LINE_SETTLE:
            return
        if not self._line_settled:
            # Refit the record from the tracker's own estimate: the first fit was linearised
            # at the broadband channel's frequency and at zero amplitude, and an extended
            # Kalman filter keeps the error of its first linearisation. On the thesis wave,
            # seeds 1-24, the error against that of the record's least-squares line fit
            # (bounds.line_fit_reference) goes from 0.73-1.54x to 0.90-1.12x.
            # The agreement is measured from here on: the tracker's convergence so far
            # would hold the ratio up for an averaging time.
            self._fit_line(float(self._line_x[3]), self._line_std, refit=True)
            self._line_settled = True
            self._reset_line_agreement()
            return
        if white or (ratio < LINE_ENTER and drift < 0.2):
            par[kern.P_LINE_MODE] = 1.0
            self._fit_horizontal_lines()
        elif innovations and (running > 3.0 * LINE_SETTLE or drift > 0.2):
            # restarted only once its innovations have been judged: a line whose
            # frequency differs from a broadband channel's that has not converged is kept
            self._start_line(time)

    def _fit_horizontal_lines(self) -> None:
        """Surge and sway of a regular wave: lines at the heave line's frequency.

        Their levelled accelerations over the record (the Wiener filters' ring) are fitted
        by least squares with ``Re((alpha + i beta) (-w^2) z_j) + c + d t_j``, where
        ``z_j`` is the heave line's phasor at sample ``j`` (the present one turned back at
        the line's frequency ``w``) and ``c + d t`` takes the slow tilt error ``g dtheta``;
        the kernel then reports ``Re((alpha + i beta) z)``. The Wiener filters' broadband
        design leaves a regular wave's surge 3.5-55 % wrong (their band lets the tilt error
        through); the fit takes only the wave's own frequency.
        """
        available = self._recorded()
        if available < 2:
            return
        u1, u2, _, w = (float(v) for v in self._line_x)
        lags = np.arange(available - 1, -1, -1) * self.dt  # oldest first, newest 0
        z = (u1 + 1j * u2) * np.exp(-1j * w * lags)
        v = -(w * w) * z
        basis = np.stack([v.real, -v.imag, np.ones(available), lags], axis=1)
        coefficients = []
        for channel in (kern.SURGE, kern.SWAY):
            solution, *_ = np.linalg.lstsq(basis, self._recent(channel, available), rcond=None)
            coefficients.extend(solution[:2])
        if np.all(np.isfinite(coefficients)):
            self._par[kern.P_HLINE : kern.P_HLINE + 4] = coefficients
            self._par[kern.P_HLINE_ON] = 1.0

    def _after(self, done: int) -> None:
        """Adaptation checks due at sample count ``done`` (called after each sample)."""
        if done % self._offset == 0:
            self._check((done // self._offset) % kern.CHANNELS)

    # ------------------------------------------------------------------ filtering
    def _kernel_args(self):
        return (
            self._att,
            self._x,
            self._p,
            self._phi,
            self._q,
            self._h,
            self._r,
            self._rows,
            self._stats,
            self._bank_coef,
            self._bank_state,
            self._bank_power,
            self._line_x,
            self._line_p,
            self._ring,
            self._beta,
            self._par,
            self._hist,
            self._ma,
            self._wts,
            self._fpar,
            self._fout,
        )

    def update(self, gyro: object, accel: object) -> MotionEstimate:
        """Process one IMU sample.

        Args:
            gyro: ``(3,)`` body angular rate [rad/s]; NaN marks a dropout (the last rate is
                held).
            accel: ``(3,)`` specific force [m/s^2]; NaN marks a dropout (the models bridge it).

        Returns:
            :class:`MotionEstimate` at this sample.
        """
        g0, g1, g2 = as_sample("gyro", gyro, 3)
        a0, a1, a2 = as_sample("accel", accel, 3)
        out = self._out
        kern.step(g0, g1, g2, a0, a1, a2, *self._kernel_args(), out, self._work, self._rot)
        self._count += 1
        if out[kern.O_BRIDGED]:
            self.bridged_count += 1
        self._after(self._count)
        return MotionEstimate(out.tolist())

    def run(self, gyro: object, accel: object) -> MotionEstimates:
        """Process a whole record, continuing from the current state (same numbers as update).

        Args:
            gyro: ``(N, 3)`` body angular rate [rad/s]; NaN marks dropouts.
            accel: ``(N, 3)`` specific force [m/s^2]; NaN marks dropouts.

        Returns:
            :class:`MotionEstimates`.
        """
        g = np.ascontiguousarray(as_signal("gyro", gyro, 3))
        f = np.ascontiguousarray(as_signal("accel", accel, 3))
        if g.shape[0] != f.shape[0]:
            raise InvalidInputError(
                "accel", f"expected {g.shape[0]} rows like gyro, got {f.shape[0]}"
            )
        n = g.shape[0]
        outs = np.zeros((n, kern.OUT_SIZE))
        offset = self._offset
        k = 0
        while k < n:
            args = self._kernel_args()  # a re-layout replaces the filter arrays
            # the next sample count at which a check is due
            done = self._count
            to_next = offset - (done % offset)
            end = min(n, k + to_next)
            kern.advance(g[k:end], f[k:end], *args, outs[k:end], self._work, self._rot)
            self._count += end - k
            if end > k:  # the estimate reported now, as after update(): the checks read it
                self._out[:] = outs[end - 1]
            k = end
            if self._count % offset == 0:
                self._after(self._count)
        bridged = outs[:, kern.O_BRIDGED] != 0.0
        self.bridged_count += int(bridged.sum())
        return MotionEstimates(
            roll=outs[:, kern.O_ROLL].copy(),
            pitch=outs[:, kern.O_PITCH].copy(),
            yaw=outs[:, kern.O_YAW].copy(),
            yaw_rate=outs[:, kern.O_YAW_RATE].copy(),
            heave=outs[:, kern.O_HEAVE].copy(),
            surge=outs[:, kern.O_SURGE].copy(),
            sway=outs[:, kern.O_SWAY].copy(),
            heave_rate=outs[:, kern.O_HEAVE_RATE].copy(),
            surge_rate=outs[:, kern.O_SURGE_RATE].copy(),
            sway_rate=outs[:, kern.O_SWAY_RATE].copy(),
            delayed_heave=outs[:, kern.O_DELAYED].copy(),
            bridged=bridged,
            line_mode=outs[:, kern.O_LINE] != 0.0,
        )

    # ------------------------------------------------------------------ state
    @property
    def line_mode(self) -> bool:
        """Whether the heave currently comes from the regular-wave line tracker."""
        return bool(self._par[kern.P_LINE_MODE]) and bool(self._par[kern.P_LINE_ON])

    @property
    def gyro_bias(self) -> np.ndarray:
        """``(3,)`` estimated gyro bias [rad/s]."""
        return self._att[kern.A_BG : kern.A_BG + 3].copy()

    @property
    def accel_bias(self) -> float:
        """Estimated bias of the level-frame vertical acceleration [m/s^2]."""
        return float(self._x[kern.HEAVE, kern.EXTRA])

    @property
    def line_frequency(self) -> float:
        """Frequency of the line tracker [Hz] (meaningful in line mode)."""
        return float(self._line_x[3]) / (2.0 * math.pi)

    def error_std(self) -> dict[str, float]:
        """The filters' own standard deviations of the current heave, surge and sway error [m]."""
        out = {}
        for name, channel in (("heave", kern.HEAVE), ("surge", kern.SURGE), ("sway", kern.SWAY)):
            out[name] = math.sqrt(self._errors(channel)[0])
        if self.line_mode:
            out["heave"] = math.sqrt(float(self._line_p[0, 0]))
        return out

    # ------------------------------------------------------------------ forecast
    def _forecast_rows(self, channel: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """``C Phi^j`` rows (j = 1..steps) and the cumulative model-noise variance."""
        phi, q = self._dense[channel], self._q[channel]
        row = self._rows[channel, 0].copy()
        rows = np.empty((steps, kern.STATES))
        noise = np.empty(steps)
        total = 0.0
        for j in range(steps):
            total += float(row @ q @ row)
            row = row @ phi
            rows[j] = row
            noise[j] = total
        return rows, noise

    def forecast(self, steps: int | None = None) -> Forecast:
        """Heave, surge and pitch forecast at ``t + dt .. t + steps dt`` with error variances.

        Heave and surge (once the Wiener filters run): the optimal finite predictors of the
        tracked spectrum on the same acceleration record as the real-time filters
        (:func:`redundancy.estimation._wiener.mixed_fir` with a lead as target), designed at
        ``FORECAST_NODES`` leads per peak period and spline-interpolated between them, with
        their design error variances; they approach the prediction bound
        (:func:`redundancy.estimation.bounds.causal_bound` with ``lead``). In line mode the
        heave is the line tracker's sinusoid; before the first acquisition, and for pitch,
        the forecast is the wave model's ``C Phi^j x``, its variance the current error
        covariance propagated plus the model noise accumulated over the lead.

        Each is joined to the estimate the unit reports now: the difference between that
        estimate and the source's own value now is added, fading as
        ``exp(-lead / ANCHOR_TIME)``, so the forecast continues the reported motion instead
        of starting off it. Surge is in the level frame ``M`` and the lever-arm terms are
        those of the current attitude.

        Args:
            steps: Number of steps (default and maximum: ``horizon / dt``).
        """
        if steps is None:
            steps = self._horizon_steps
        if (
            isinstance(steps, bool)
            or not isinstance(steps, (int, np.integer))
            or not 1 <= steps <= self._horizon_steps
        ):
            raise InvalidInputError(
                "steps", f"expected an integer in 1..{self._horizon_steps}, got {steps!r}"
            )
        mean = np.empty((steps, 3))
        variance = np.empty((steps, 3))
        now = np.empty(3)  # each source's own value and rate now, for the join
        rate = np.zeros(3)  # pitch: none (its join has no rate term)
        wiener = self._par[kern.P_FIR_ON] != 0.0
        for axis, channel in enumerate((kern.HEAVE, kern.SURGE, kern.PITCH)):
            predictor = self._predictors.get(channel) if wiener else None
            if channel == kern.HEAVE and self.line_mode:
                u1, u2, _, w = self._line_x
                lead = np.arange(1, steps + 1) * self.dt
                c, s = np.cos(w * lead), np.sin(w * lead)
                mean[:, axis] = c * u1 - s * u2
                jac = np.column_stack([c, -s, np.zeros(steps), lead * (-s * u1 - c * u2)])
                variance[:, axis] = np.einsum("ij,jk,ik->i", jac, self._line_p, jac)
                now[axis], rate[axis] = u1, -w * u2
            elif predictor is not None:
                now[axis], rate[axis] = self._fout[channel, 0], self._fout[channel, 1]
                mean[:, axis], variance[:, axis] = predictor.forecast(
                    now[axis], rate[axis] * self.dt, self._fir_features(channel), steps
                )
            else:
                if channel not in self._forecast_cache:
                    self._forecast_cache[channel] = self._forecast_rows(
                        channel, self._horizon_steps
                    )
                rows, noise = self._forecast_cache[channel]
                rows = rows[:steps]
                x = self._x[channel]
                mean[:, axis] = rows @ x
                variance[:, axis] = np.einsum("ij,ij->i", rows @ self._p[channel], rows)
                variance[:, axis] += noise[:steps]
                now[axis] = self._rows[channel, 0] @ x
                if channel != kern.PITCH:
                    rate[axis] = self._rows[channel, 1] @ x
        # the pitch channel forecasts its wave part; add the offset it carries
        mean[:, 2] += self._x[kern.PITCH, kern.EXTRA]
        now[2] += self._x[kern.PITCH, kern.EXTRA]
        mean[:, 0] -= self._out[kern.O_LEVER_Z]
        now[0] -= self._out[kern.O_LEVER_Z]
        self._join(mean, now, rate)
        return Forecast(mean, np.maximum(variance, 0.0))

    def _join(self, mean: np.ndarray, now: np.ndarray, rate: np.ndarray) -> None:
        r"""Join the forecast ``mean (steps, 3)`` to the estimate reported now, in place.

        The forecast's source's own value ``now`` and ``rate`` (lead 0, ``(3,)``) may differ
        from the reported estimate (which the lever-arm terms, the heading-following frame
        and, for the wave models, the Wiener filters shape). The position offset and, for
        heave and surge, the rate offset are joined over :data:`ANCHOR_TIME`
        (:mod:`redundancy.estimation.join`).
        """
        out = self._out
        steps = mean.shape[0]
        offset = np.array([out[kern.O_HEAVE], out[kern.O_SURGE], out[kern.O_PITCH]]) - now
        # pitch: no reported rate to join (its rate is the gyro's), so no rate offset
        rate_offset = np.zeros(3)
        rate_offset[:2] = np.array([out[kern.O_HEAVE_RATE], out[kern.O_SURGE_RATE]]) - rate[:2]
        if self._join_profiles is None:
            position, velocity = join_profiles(self._horizon_steps, self.dt, ANCHOR_TIME)
            self._join_profiles = (position[:, None], velocity[:, None])
        position, velocity = self._join_profiles
        mean += position[:steps] * offset + velocity[:steps] * rate_offset

    def __repr__(self) -> str:
        return (
            f"MotionReferenceUnit(dt={self.dt}, grade={self.spec.name!r}, lag={self.lag}, "
            f"heave f_p={self.frequency[0]:.4g} Hz, line_mode={self.line_mode})"
        )
