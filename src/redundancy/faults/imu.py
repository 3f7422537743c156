r"""IMU faults: what each does to the samples (:func:`inject_imu`), and the IMU monitor.

The injectors act on the episode part of the IMU record (sample ``k`` at episode time
``k dt``), on the samples of ``onset <= t < onset + duration``:

* ``imu-dropout``: every channel NaN;
* ``imu-frozen``: every channel holds the last sample before the onset;
* ``imu-accel-bias`` / ``imu-gyro-bias``: ``size`` added to one accelerometer / gyro axis;
* ``imu-saturation``: the accelerometer clipped to ``+-size`` (a range that collapsed);
* ``imu-spikes``: on one accelerometer axis, ``size`` added to a sample with probability
  :data:`SPIKE_RATE`, from a generator seeded by the scenario's seed.

:class:`ImuMonitor` checks each sample causally (from that sample and earlier ones):

* **missing**: a non-finite channel;
* **frozen**: all six channels equal to the previous sample's for :data:`FROZEN_SAMPLES`
  samples in a row (real samples carry noise of more than half a code, so all six repeating
  three times is below one in 1e6 per sample on every grade, :mod:`tests.test_faults_detect`);
* **out of range**: a specific-force magnitude further than :data:`ACCEL_MARGIN` from ``g``
  or a rate above :data:`GYRO_LIMIT` (a platform compensating waves moves much less);
* **jump**: a channel changing between two samples by more than the motion explains. The
  motion's change per sample is smooth, so the test is against the trend: the step less the
  channel's last good step (a constant-rate extrapolation; for good samples this is the
  second difference, with ``sqrt 6`` sigma of noise), beyond :data:`JUMP_SIGMAS` times that
  noise plus :data:`ACCEL_TREND_LIMIT` (:data:`GYRO_TREND_LIMIT`), the most the motion's own
  step changes in one period. A jump is a step of the sensor's bias unless it comes back: the
  monitor keeps each channel's accumulated jump as an offset and reports the channel bad until
  a jump back brings the offset within half the threshold, or a jump back of at least half the
  offset clears it (a spike clears at the next sample, a bias step when it goes away, even if
  the motion moved meanwhile). A step that jumped is not taken as the trend.

A bad sample is handed to the estimator as a dropout (NaN), which its models bridge
(:mod:`redundancy.estimation`), so a fault never enters the estimator's state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..motion import GRAVITY
from .spec import Fault

__all__ = [
    "ACCEL_MARGIN",
    "ACCEL_TREND_LIMIT",
    "FROZEN_SAMPLES",
    "GYRO_LIMIT",
    "GYRO_TREND_LIMIT",
    "ImuMonitor",
    "ImuReport",
    "JUMP_SIGMAS",
    "SPIKE_RATE",
    "faulted_imu",
    "imu_faults",
    "inject_imu",
    "monitor_imu",
]

SPIKE_RATE = 0.05
"""Probability of a spike per sample during an ``imu-spikes`` fault."""
FROZEN_SAMPLES = 3
"""Samples in a row with all six channels repeating that make the output frozen."""
ACCEL_MARGIN = 0.5 * GRAVITY
"""Largest plausible ``| |f| - g |`` [m/s^2] of the platform's IMU."""
GYRO_LIMIT = 1.0
"""Largest plausible rate per axis [rad/s] (the seas' largest are below 0.2 rad/s)."""
JUMP_SIGMAS = 6.0
"""Jump threshold in standard deviations of the noise of a step less the trend (``sqrt 6``
sigma; a Gaussian passes six of them once in 5e8 samples)."""
ACCEL_TREND_LIMIT = 0.25
"""Largest change of the true specific force's step in one period [m/s^2]: its second
difference at 100 Hz reaches 0.13 on the seas of the benchmark (calm, moderate and rough,
seeds 0-2; the step itself reaches 0.61, more than a MEMS accelerometer's noise)."""
GYRO_TREND_LIMIT = 0.005
"""Largest change of the true rate's step in one period [rad/s] (the seas' second difference
reaches 0.0026 with a tactical gyro, noise included)."""

_SEED_OFFSET = 4243
"""The spikes' generator is seeded with the scenario's seed plus this."""


def inject_imu(
    gyro: np.ndarray, accel: np.ndarray, faults: tuple[Fault, ...], dt: float, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """The episode's IMU samples with the IMU faults applied (module docstring).

    Args:
        gyro: ``(N, 3)`` rates [rad/s], sample ``k`` at episode time ``k dt``.
        accel: ``(N, 3)`` specific forces [m/s^2].
        faults: The episode's faults (those of other groups are ignored).
        dt: Sample period [s].
        seed: The scenario's seed (for the spikes).

    Returns:
        New ``(gyro, accel)`` arrays.
    """
    gyro = np.array(gyro, dtype=float)
    accel = np.array(accel, dtype=float)
    n = gyro.shape[0]
    time = np.arange(n) * dt
    for fault in faults:
        if fault.group != "imu":
            continue
        window = (time >= fault.onset - 1e-9 * dt) & (time < fault.end - 1e-9 * dt)
        if not window.any():
            continue
        first = int(np.argmax(window))
        size, axis = float(fault.size or 0.0), fault.target
        if fault.kind == "imu-dropout":
            gyro[window] = np.nan
            accel[window] = np.nan
        elif fault.kind == "imu-frozen":
            held = max(first - 1, 0)
            gyro[window] = gyro[held]
            accel[window] = accel[held]
        elif fault.kind == "imu-accel-bias":
            accel[window, axis] += size
        elif fault.kind == "imu-gyro-bias":
            gyro[window, axis] += size
        elif fault.kind == "imu-saturation":
            accel[window] = np.clip(accel[window], -size, size)
        elif fault.kind == "imu-spikes":
            rng = np.random.default_rng(int(seed) + _SEED_OFFSET)
            hits = rng.random(n) < SPIKE_RATE
            accel[window & hits, axis] += size
    return gyro, accel


@dataclass(frozen=True)
class ImuReport:
    """What the IMU monitor found over an episode (arrays ``(N,)``, one per sample).

    Attributes:
        bad: Whether the sample was rejected.
        reason: Why: ``""``, ``"missing"``, ``"frozen"``, ``"range"`` or ``"jump"``.
    """

    bad: np.ndarray
    reason: np.ndarray


class ImuMonitor:
    """The per-sample IMU checks (module docstring) for an IMU of known noise.

    Args:
        accel_sigma: Accelerometer noise per sample, quantisation included [m/s^2].
        gyro_sigma: Gyro noise per sample [rad/s].
    """

    def __init__(self, accel_sigma: float, gyro_sigma: float) -> None:
        root6 = math.sqrt(6.0)
        self.threshold = np.array(
            [JUMP_SIGMAS * root6 * gyro_sigma + GYRO_TREND_LIMIT] * 3
            + [JUMP_SIGMAS * root6 * accel_sigma + ACCEL_TREND_LIMIT] * 3
        )
        self.reset()

    def reset(self) -> None:
        """Forget the samples seen."""
        self._last: np.ndarray | None = None
        self._trend: np.ndarray | None = None
        self._offset = np.zeros(6)
        self._repeats = 0

    def check(self, gyro: np.ndarray, accel: np.ndarray) -> str:
        """Check the next sample; returns the reason it is bad, or ``""``."""
        sample = np.concatenate([np.asarray(gyro, dtype=float), np.asarray(accel, dtype=float)])
        if not np.all(np.isfinite(sample)):
            self._last, self._trend, self._repeats = None, None, 0  # no jump test across a gap
            self._offset[:] = 0.0
            return "missing"
        last = self._last
        self._last = sample
        if last is None:
            self._repeats = 0
            return self._range(sample)
        step = sample - last
        if np.array_equal(sample, last):
            self._repeats += 1
            if self._repeats >= FROZEN_SAMPLES - 1:
                self._offset[:] = 0.0  # the first sample after the freeze sets a new reference
                self._trend = None
                return "frozen"
        else:
            if self._repeats >= FROZEN_SAMPLES - 1:  # leaving a freeze: no jump test
                self._repeats = 0
                return self._range(sample)
            self._repeats = 0
        if self._trend is None:  # the first step after a start or a gap sets the trend
            self._trend = step
            return self._range(sample)
        jump = step - self._trend
        jumped = np.abs(jump) > self.threshold
        self._trend = np.where(jumped, self._trend, step)
        for c in np.flatnonzero(jumped):
            offset = self._offset[c]
            if offset != 0.0 and jump[c] * offset < 0.0 and abs(jump[c]) >= 0.5 * abs(offset):
                self._offset[c] = 0.0  # the jump back: the step went away
            else:
                self._offset[c] = offset + jump[c]
        self._offset[np.abs(self._offset) < 0.5 * self.threshold] = 0.0
        if jumped.any() or np.any(self._offset != 0.0):
            return "jump"
        return self._range(sample)

    @staticmethod
    def _range(sample: np.ndarray) -> str:
        force = math.sqrt(float(sample[3] ** 2 + sample[4] ** 2 + sample[5] ** 2))
        if abs(force - GRAVITY) > ACCEL_MARGIN or np.any(np.abs(sample[:3]) > GYRO_LIMIT):
            return "range"
        return ""


def monitor_imu(
    gyro: np.ndarray, accel: np.ndarray, accel_sigma: float, gyro_sigma: float
) -> tuple[np.ndarray, np.ndarray, ImuReport]:
    """Run :class:`ImuMonitor` over a record; the samples the estimator gets, and the report.

    Returns:
        ``(gyro, accel, report)``: copies with every rejected sample NaN (a dropout to the
        estimator), and the per-sample verdicts.
    """
    monitor = ImuMonitor(accel_sigma, gyro_sigma)
    n = gyro.shape[0]
    reasons = np.empty(n, dtype=object)
    gyro_list, accel_list = np.asarray(gyro, dtype=float), np.asarray(accel, dtype=float)
    for k in range(n):
        reasons[k] = monitor.check(gyro_list[k], accel_list[k])
    reason = reasons.astype(str)
    bad = reason != ""
    gated_gyro, gated_accel = gyro_list.copy(), accel_list.copy()
    gated_gyro[bad] = np.nan
    gated_accel[bad] = np.nan
    return gated_gyro, gated_accel, ImuReport(bad, reason)


def faulted_imu(
    gyro: np.ndarray,
    accel: np.ndarray,
    faults: tuple[Fault, ...],
    spec: object,
    dt: float,
    seed: int,
) -> tuple[np.ndarray, np.ndarray, ImuReport]:
    """The episode's IMU samples as the estimator gets them under ``faults``, and the report.

    :func:`inject_imu`, then :func:`monitor_imu` with the noise of the IMU's ``spec``
    (:class:`redundancy.motion.ImuSpec`: ``accel_sigma``, ``gyro_sigma``).
    """
    gyro, accel = inject_imu(gyro, accel, faults, dt, seed)
    return monitor_imu(gyro, accel, float(spec.accel_sigma), float(spec.gyro_sigma))  # type: ignore[attr-defined]


def imu_faults(scenario: object) -> tuple[Fault, ...]:
    """The IMU faults of a scenario (``()`` for none): part of the sensing caches' keys."""
    return tuple(f for f in getattr(scenario, "faults", ()) if f.group == "imu")
