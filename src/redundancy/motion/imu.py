r"""Inertial measurement unit on the top platform: specific force and angular rate.

The sensor sits at ``mount`` (a point in the top-platform frame) with its axes along the
platform axes. With ``p`` the platform position, ``R`` its orientation, ``omega`` and ``alpha``
the body angular velocity and acceleration (from the Euler-angle rates, see
:mod:`redundancy.motion.rotation`), the true signals in the sensor frame are

.. math::
    f = R^T (\ddot p + g e_z) + \alpha \times r + \omega \times (\omega \times r), \qquad
    \omega_{\text{gyro}} = \omega

so a sensor at rest reads ``+g`` along its up axis and zero rate. The measured signals add a
constant bias and white Gaussian noise, then saturate at the range and are quantised to the
output resolution (eq. 4.1: ``a = x'' + g cos(phi) cos(theta) + b + n`` on the vertical axis).

ADIS16350 defaults: +-10 g and +-300 deg/s ranges and 14-bit outputs (thesis sec. 4.2), with
the data sheet's 2.522 mg/LSB and 0.07326 (deg/s)/LSB two's-complement scale factors; 100 Hz
output rate. The noise model is that of an ADIS-class sensor after its on-chip averaging (the
unfiltered data-sheet figures are higher): accelerometer white noise 0.05 m/s^2 and gyro noise
0.2 deg/s, 1 sigma per sample at 100 Hz; the per-sample sigma scales with
``sqrt(rate / 100 Hz)`` at other rates (constant noise density). Biases are drawn once per
device from N(0, 0.02 m/s^2) and N(0, 0.1 deg/s) per axis, or given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validation import as_scalar, as_vector, check_options
from ..errors import InvalidInputError
from .platform_motion import MotionSamples, PlatformMotion, _time_array
from .waves import GRAVITY, _seed

__all__ = ["Imu", "ImuData"]

_REFERENCE_RATE = 100.0  # [Hz] at which the noise sigmas are specified
_ADIS16350 = {
    "accel_range": 10.0 * GRAVITY,
    "gyro_range": math.radians(300.0),
    "accel_lsb": 2.522e-3 * GRAVITY,
    "gyro_lsb": math.radians(0.07326),
    "bits": 14,
    "accel_noise": 0.05,
    "gyro_noise": math.radians(0.2),
    "accel_bias_sigma": 0.02,
    "gyro_bias_sigma": math.radians(0.1),
    "accel_bias": None,
    "gyro_bias": None,
}


@dataclass(frozen=True)
class ImuData:
    """IMU samples and the true quantities they measure.

    Attributes:
        time: ``(N,)`` [s].
        accel: ``(N, 3)`` measured specific force in the sensor frame [m/s^2].
        gyro: ``(N, 3)`` measured angular rate in the sensor frame [rad/s].
        true_attitude: ``(N, 2)`` true roll and pitch of the platform [rad].
        true_heave: ``(N,)`` true vertical displacement of the sensor from its neutral
            height [m] (equal to the platform heave for a sensor at the platform origin).
        true_vertical_acc: ``(N,)`` true vertical (world z) acceleration of the sensor [m/s^2],
            gravity excluded.
        true_accel: ``(N, 3)`` noise-free specific force [m/s^2].
        true_gyro: ``(N, 3)`` noise-free angular rate [rad/s].
        accel_bias: ``(3,)`` accelerometer bias used [m/s^2].
        gyro_bias: ``(3,)`` gyro bias used [rad/s].
    """

    time: np.ndarray
    accel: np.ndarray
    gyro: np.ndarray
    true_attitude: np.ndarray
    true_heave: np.ndarray
    true_vertical_acc: np.ndarray
    true_accel: np.ndarray
    true_gyro: np.ndarray
    accel_bias: np.ndarray
    gyro_bias: np.ndarray

    def __len__(self) -> int:
        return int(self.time.shape[0])


def _digitise(values: np.ndarray, full_range: float, lsb: float, bits: int) -> np.ndarray:
    """Saturate at ``+-full_range`` and round to ``lsb`` within the signed ``bits`` code."""
    if lsb == 0.0:  # quantisation disabled: saturation only
        return np.clip(values, -full_range, full_range)
    limit = min(math.floor(full_range / lsb), 2 ** (bits - 1) - 1) * lsb  # a whole code
    clipped = np.clip(values, -limit, limit)
    return np.round(clipped / lsb) * lsb


def _cross(a: tuple, b: tuple) -> tuple:
    """Cross product of vectors given as component tuples (arrays or scalars)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _sensor_kinematics(
    motion: MotionSamples, mount: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Specific force, body rate, height and vertical acceleration of the sensor point.

    With ``w = alpha x r + omega x (omega x r)`` (body frame), the sensor's world acceleration
    is ``p'' + R w``, so ``f = R^T (p'' + g e_z) + w`` and the vertical acceleration is
    ``z'' + (R w)_z``; its height is ``z + (R r)_z``.

    Returns:
        ``force (N, 3), omega (N, 3), height (N,), vertical_acc (N,)``.
    """
    pose, vel, acc = motion.pose, motion.velocity, motion.acceleration
    angles = (pose[:, 3], pose[:, 4], pose[:, 5])
    cr, sr = np.cos(angles[0]), np.sin(angles[0])
    cp, sp = np.cos(angles[1]), np.sin(angles[1])
    cy, sy = np.cos(angles[2]), np.sin(angles[2])
    dr, dp, dy = vel[:, 3], vel[:, 4], vel[:, 5]
    ar, ap, ay = acc[:, 3], acc[:, 4], acc[:, 5]
    omega = np.empty((pose.shape[0], 3))
    omega[:, 0] = dr - dy * sp
    omega[:, 1] = dp * cr + dy * sr * cp
    omega[:, 2] = -dp * sr + dy * cr * cp
    # rows of R = Rz Ry Rx
    r0 = (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr)
    r1 = (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr)
    r2 = (-sp, cp * sr, cp * cr)
    ax, ay_, az = acc[:, 0], acc[:, 1], acc[:, 2] + GRAVITY
    force = np.empty((pose.shape[0], 3))
    for j in range(3):  # column j of R dotted with the inertial acceleration
        force[:, j] = r0[j] * ax + r1[j] * ay_ + r2[j] * az
    r = (float(mount[0]), float(mount[1]), float(mount[2]))
    if r == (0.0, 0.0, 0.0):  # a sensor at the platform origin: no lever-arm terms
        return force, omega, pose[:, 2].copy(), acc[:, 2].copy()
    alpha = (
        ar - ay * sp - dy * cp * dp,
        ap * cr - dp * sr * dr + ay * sr * cp + dy * (cr * cp * dr - sr * sp * dp),
        -ap * sr - dp * cr * dr + ay * cr * cp - dy * (sr * cp * dr + cr * sp * dp),
    )
    om = (omega[:, 0], omega[:, 1], omega[:, 2])
    a_r = _cross(alpha, r)
    o_o_r = _cross(om, _cross(om, r))
    w = tuple(a_r[i] + o_o_r[i] for i in range(3))
    for j in range(3):
        force[:, j] += w[j]
    height = pose[:, 2] + r2[0] * r[0] + r2[1] * r[1] + r2[2] * r[2]
    vertical_acc = acc[:, 2] + r2[0] * w[0] + r2[1] * w[1] + r2[2] * w[2]
    return force, omega, np.asarray(height, dtype=float), np.asarray(vertical_acc, dtype=float)


class Imu:
    """A six-axis IMU (three accelerometers, three gyros) mounted on the top platform.

    Build the thesis' sensor with :meth:`adis16350`.

    Args:
        rate: Output rate [Hz]; the noise sigmas refer to this rate.
        seed: Non-negative integer seed of the biases and noise.
        mount: ``(3,)`` sensor position in the top-platform frame [m].
        accel_range: Accelerometer saturation [m/s^2].
        gyro_range: Gyro saturation [rad/s].
        accel_lsb: Accelerometer resolution [m/s^2]; 0 disables quantisation.
        gyro_lsb: Gyro resolution [rad/s]; 0 disables quantisation.
        bits: Output word length [bit]; saturation also happens at the largest code.
        accel_noise: Accelerometer white-noise sigma per sample at ``rate`` [m/s^2].
        gyro_noise: Gyro white-noise sigma per sample at ``rate`` [rad/s].
        accel_bias: ``(3,)`` accelerometer bias [m/s^2], or None to draw it from the seed.
        gyro_bias: ``(3,)`` gyro bias [rad/s], or None to draw it from the seed.
        accel_bias_sigma: Sigma of the drawn accelerometer bias [m/s^2].
        gyro_bias_sigma: Sigma of the drawn gyro bias [rad/s].
    """

    def __init__(
        self,
        rate: float = 100.0,
        seed: int = 0,
        mount: object = (0.0, 0.0, 0.0),
        *,
        accel_range: float,
        gyro_range: float,
        accel_lsb: float,
        gyro_lsb: float,
        bits: int,
        accel_noise: float,
        gyro_noise: float,
        accel_bias: object = None,
        gyro_bias: object = None,
        accel_bias_sigma: float = 0.0,
        gyro_bias_sigma: float = 0.0,
    ) -> None:
        self.rate = as_scalar("rate", rate, positive=True)
        self.seed = _seed(seed)
        self.mount = as_vector("mount", mount, 3).copy()
        self.accel_range = as_scalar("accel_range", accel_range, positive=True)
        self.gyro_range = as_scalar("gyro_range", gyro_range, positive=True)
        self.accel_lsb = as_scalar("accel_lsb", accel_lsb, nonnegative=True)
        self.gyro_lsb = as_scalar("gyro_lsb", gyro_lsb, nonnegative=True)
        if isinstance(bits, bool) or not isinstance(bits, (int, np.integer)) or not 2 <= bits <= 32:
            raise InvalidInputError("bits", f"expected an integer in 2..32, got {bits!r}")
        self.bits = int(bits)
        self.accel_noise = as_scalar("accel_noise", accel_noise, nonnegative=True)
        self.gyro_noise = as_scalar("gyro_noise", gyro_noise, nonnegative=True)
        sig_a = as_scalar("accel_bias_sigma", accel_bias_sigma, nonnegative=True)
        sig_g = as_scalar("gyro_bias_sigma", gyro_bias_sigma, nonnegative=True)
        bias_rng = np.random.default_rng([self.seed, 1])
        drawn_a, drawn_g = (
            bias_rng.normal(0.0, 1.0, 3) * sig_a,
            bias_rng.normal(0.0, 1.0, 3) * sig_g,
        )
        self.accel_bias = (
            drawn_a if accel_bias is None else as_vector("accel_bias", accel_bias, 3).copy()
        )
        self.gyro_bias = (
            drawn_g if gyro_bias is None else as_vector("gyro_bias", gyro_bias, 3).copy()
        )

    @classmethod
    def adis16350(
        cls,
        rate: float = 100.0,
        seed: int = 0,
        mount: object = (0.0, 0.0, 0.0),
        **overrides: object,
    ) -> Imu:
        """An ADIS16350-like IMU (thesis sec. 4.2); see the module docstring for the defaults.

        The white-noise sigmas are given at 100 Hz and scaled by ``sqrt(rate / 100)``, i.e. the
        noise density is that of the device whatever the rate, unless overridden.

        Args:
            rate: Output rate [Hz].
            seed: Seed of the biases and noise.
            mount: ``(3,)`` position in the top-platform frame [m].
            **overrides: Any constructor keyword (``accel_noise``, ``accel_bias``, ...).

        Raises:
            UnknownOptionError: An unknown keyword.
        """
        check_options("Imu.adis16350", overrides, _ADIS16350)
        rate = as_scalar("rate", rate, positive=True)
        params = dict(_ADIS16350)
        factor = math.sqrt(rate / _REFERENCE_RATE)
        params["accel_noise"] *= factor
        params["gyro_noise"] *= factor
        params.update(overrides)
        return cls(rate, seed, mount, **params)

    def __repr__(self) -> str:
        return (
            f"Imu(rate={self.rate}, seed={self.seed}, mount={self.mount.tolist()}, "
            f"accel_noise={self.accel_noise:.4g}, gyro_noise={self.gyro_noise:.4g})"
        )

    def times(self, duration: float, start: float = 0.0) -> np.ndarray:
        """Sample times ``start + k / rate`` covering ``[start, start + duration)`` [s]."""
        duration = as_scalar("duration", duration, nonnegative=True)
        start = as_scalar("start", start)
        return start + np.arange(int(math.floor(duration * self.rate + 1e-9))) / self.rate

    def true_signals(self, motion: MotionSamples) -> tuple[np.ndarray, np.ndarray]:
        """Noise-free specific force and angular rate in the sensor frame.

        Args:
            motion: Sampled platform motion.

        Returns:
            ``(specific_force (N, 3) [m/s^2], rate (N, 3) [rad/s])``.
        """
        force, omega, _, _ = _sensor_kinematics(motion, self.mount)
        return force, omega

    def measure(
        self,
        motion: PlatformMotion | MotionSamples,
        t: object = None,
        neutral_height: float | None = None,
    ) -> ImuData:
        """Simulate the IMU's samples along a platform motion.

        Args:
            motion: A :class:`PlatformMotion` (sampled at ``t``) or :class:`MotionSamples`
                (used as given; ``t`` must then be omitted).
            t: ``(N,)`` sample times [s], usually :meth:`times`.
            neutral_height: Platform height [m] from which ``true_heave`` is measured; by
                default the motion's own, or 1.0 m (the thesis platform) for samples.

        Returns:
            :class:`ImuData`. The noise is drawn from the IMU's seed, so the same call gives
            the same data.

        Raises:
            InvalidInputError: Bad ``t`` or ``motion``, or samples not spaced ``1 / rate``
                (within 1 %): the noise sigmas are per sample at the IMU's rate.
        """
        if isinstance(motion, PlatformMotion):
            if t is None:
                raise InvalidInputError("t", "sample times are needed to measure a PlatformMotion")
            samples = motion.sample(_time_array(t))
            neutral = motion.neutral_height if neutral_height is None else neutral_height
        elif isinstance(motion, MotionSamples):
            if t is not None:
                raise InvalidInputError("t", "must be omitted when motion is already sampled")
            samples = motion
            neutral = 1.0 if neutral_height is None else neutral_height
        else:
            raise InvalidInputError(
                "motion", f"expected PlatformMotion or MotionSamples, got {type(motion).__name__}"
            )
        n = samples.time.shape[0]
        if n >= 2:
            spacing = float(np.median(np.diff(samples.time)))
            if abs(spacing * self.rate - 1.0) > 0.01:
                raise InvalidInputError(
                    "t",
                    f"samples are {spacing:.6g} s apart but the IMU samples at {self.rate:g} Hz; "
                    "use imu.times(duration) or an IMU of the matching rate",
                )
        force, omega, height, vertical_acc = _sensor_kinematics(samples, self.mount)
        rng = np.random.default_rng([self.seed, 2])
        noise = rng.standard_normal((n, 6))
        accel = noise[:, :3] * self.accel_noise
        accel += force
        accel += self.accel_bias
        gyro = noise[:, 3:] * self.gyro_noise
        gyro += omega
        gyro += self.gyro_bias
        accel = _digitise(accel, self.accel_range, self.accel_lsb, self.bits)
        gyro = _digitise(gyro, self.gyro_range, self.gyro_lsb, self.bits)
        reference = as_scalar("neutral_height", neutral) + self.mount[2]  # sensor at neutral
        return ImuData(
            time=samples.time.copy(),
            accel=accel,
            gyro=gyro,
            true_attitude=samples.pose[:, 3:5].copy(),
            true_heave=height - reference,
            true_vertical_acc=vertical_acc,
            true_accel=force,
            true_gyro=omega,
            accel_bias=self.accel_bias.copy(),
            gyro_bias=self.gyro_bias.copy(),
        )
