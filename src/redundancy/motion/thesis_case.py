"""The heave-estimation test case of thesis sec. 4.2.

A regular heave of 0.16 Hz seen by a vertical accelerometer with a constant bias of
-0.03 m/s^2 and white Gaussian noise N(0, 0.2) (eq. 4.1 with zero roll and pitch). It is the
case the thesis' spring-damper estimator (k = 0.3, c = 1) was tuned on, kept as a signal
source for the estimators' tests and benchmarks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import as_scalar
from .waves import _seed

__all__ = ["ThesisHeaveCase", "thesis_heave_case"]


@dataclass(frozen=True)
class ThesisHeaveCase:
    """The heave-estimation test case of thesis sec. 4.2.

    Attributes:
        time: ``(N,)`` [s].
        heave: ``(N,)`` true heave ``A sin(2 pi f t)`` [m].
        velocity: ``(N,)`` true heave rate [m/s].
        acc_true: ``(N,)`` true vertical acceleration [m/s^2].
        acc_vertical: ``(N,)`` measured vertical acceleration with gravity removed
            (eq. 4.1 at zero roll and pitch: ``x'' + b + n``) [m/s^2].
        bias: The accelerometer bias ``b`` [m/s^2] (-0.03).
        noise_sigma: Sigma of the white noise ``n`` [m/s^2] (0.2).
        frequency: Wave frequency [Hz] (0.16).
        amplitude: Heave amplitude [m].
        dt: Sample period [s].
    """

    time: np.ndarray
    heave: np.ndarray
    velocity: np.ndarray
    acc_true: np.ndarray
    acc_vertical: np.ndarray
    bias: float
    noise_sigma: float
    frequency: float
    amplitude: float
    dt: float


def thesis_heave_case(
    duration: float = 120.0,
    dt: float = 0.01,
    seed: int = 0,
    *,
    frequency: float = 0.16,
    amplitude: float = 0.15,
    bias: float = -0.03,
    noise_sigma: float = 0.2,
) -> ThesisHeaveCase:
    r"""The thesis' heave test (sec. 4.2): a 0.16 Hz regular heave seen by a biased, noisy sensor.

    .. math:: x(t) = A \sin(2 \pi f t), \qquad a(t) = \ddot x(t) + b + n(t),
              \quad n \sim N(0, \sigma^2)

    The amplitude (0.15 m) is that of the ``"thesis-regular"`` sea state; the thesis gives only
    the frequency, the bias -0.03 m/s^2 and the noise N(0, 0.2) (sigma 0.2 m/s^2 per sample).

    Args:
        duration: Length of the record [s].
        dt: Sample period [s].
        seed: Seed of the noise.
        frequency: Wave frequency [Hz].
        amplitude: Heave amplitude [m].
        bias: Accelerometer bias [m/s^2].
        noise_sigma: White-noise sigma per sample [m/s^2].

    Returns:
        :class:`ThesisHeaveCase`.

    Raises:
        InvalidInputError: Non-positive duration, dt or frequency, negative amplitude or sigma.
    """
    duration = as_scalar("duration", duration, positive=True)
    dt = as_scalar("dt", dt, positive=True)
    seed = _seed(seed)
    frequency = as_scalar("frequency", frequency, positive=True)
    amplitude = as_scalar("amplitude", amplitude, nonnegative=True)
    bias = as_scalar("bias", bias)
    noise_sigma = as_scalar("noise_sigma", noise_sigma, nonnegative=True)
    count = int(math.floor(duration / dt + 1e-9)) + 1
    time = np.arange(count) * dt
    omega = 2.0 * math.pi * frequency
    heave = amplitude * np.sin(omega * time)
    acc_true = -(omega**2) * heave
    noise = np.random.default_rng(seed).normal(0.0, noise_sigma, count)
    return ThesisHeaveCase(
        time=time,
        heave=heave,
        velocity=amplitude * omega * np.cos(omega * time),
        acc_true=acc_true,
        acc_vertical=acc_true + bias + noise,
        bias=bias,
        noise_sigma=noise_sigma,
        frequency=frequency,
        amplitude=amplitude,
        dt=dt,
    )
