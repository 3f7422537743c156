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

Grades (:data:`IMU_GRADES`, :meth:`Imu.grade`): the four sensor classes of DESIGN.md, each an
:class:`ImuSpec` (white noise, turn-on bias, in-run bias instability, quantisation, range, rate,
noise band, lever arm). The estimators read their noise figures from the same spec
(``grade=`` argument), so a sensor is described once. The turn-on bias of a grade is drawn per
axis uniformly in ``+-bias`` from the seed ("up to" in DESIGN.md); the in-run bias instability
is a first-order Gauss-Markov process of standard deviation ``bias_instability`` and correlation
time ``bias_correlation_time`` added on top, whose equivalent random-walk density over times
short against the correlation time is ``instability sqrt(2 / tau)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

import numpy as np
from scipy import signal

from .._validation import as_scalar, as_vector, check_choice, check_options
from ..errors import InvalidInputError
from .platform_motion import MotionSamples, PlatformMotion, _time_array
from .waves import GRAVITY, _seed

__all__ = ["IMU_GRADES", "Imu", "ImuData", "ImuSpec", "imu_spec"]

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


@dataclass(frozen=True)
class ImuSpec:
    """A documented IMU parameter set: what a sensor grade is, for the simulator and the estimators.

    Every noise figure is a standard deviation per sample at ``rate`` of white noise in the band
    ``0 .. bandwidth`` (the anti-alias band; ``rate / 2`` for a sensor that averages its internal
    samples down to the output rate), so its one-sided density is ``sigma / sqrt(bandwidth)``.

    Attributes:
        name: Grade name.
        description: What the figures stand for.
        rate: Output rate [Hz].
        bandwidth: Anti-alias (noise) band [Hz], ``<= rate / 2``; below ``rate / 2`` the sensor
            also low-passes the true signals (second-order Butterworth).
        accel_noise: Accelerometer white-noise sigma per sample [m/s^2].
        gyro_noise: Gyro white-noise sigma per sample [rad/s].
        accel_bias: Largest turn-on accelerometer bias per axis [m/s^2] (drawn uniformly in
            ``+-accel_bias``), unless ``accel_bias_value`` fixes it.
        gyro_bias: Largest turn-on gyro bias per axis [rad/s].
        accel_bias_instability: Sigma of the in-run accelerometer bias variation [m/s^2].
        gyro_bias_instability: Sigma of the in-run gyro bias variation [rad/s].
        bias_correlation_time: Correlation time of the in-run bias variation [s].
        accel_range: Accelerometer saturation [m/s^2].
        gyro_range: Gyro saturation [rad/s].
        accel_lsb: Accelerometer resolution [m/s^2] (0: not quantised).
        gyro_lsb: Gyro resolution [rad/s].
        bits: Output word length [bit].
        mount: ``(3,)`` default lever arm: sensor position in the top-platform frame [m].
        accel_bias_value: ``(3,)`` fixed accelerometer bias [m/s^2] instead of a drawn one, or
            ``None``.
    """

    name: str
    description: str
    rate: float
    bandwidth: float
    accel_noise: float
    gyro_noise: float
    accel_bias: float
    gyro_bias: float
    accel_bias_instability: float
    gyro_bias_instability: float
    bias_correlation_time: float
    accel_range: float
    gyro_range: float
    accel_lsb: float
    gyro_lsb: float
    bits: int
    mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    accel_bias_value: tuple[float, float, float] | None = field(default=None)

    @property
    def accel_density(self) -> float:
        """Accelerometer white-noise density [m/s^2/sqrt(Hz)], one-sided."""
        return self.accel_noise / math.sqrt(self.bandwidth)

    @property
    def gyro_density(self) -> float:
        """Gyro white-noise density (angle random walk) [rad/s/sqrt(Hz)], one-sided."""
        return self.gyro_noise / math.sqrt(self.bandwidth)

    @property
    def accel_bias_drift(self) -> float:
        """Random-walk density equivalent to the accelerometer bias instability [m/s^2/sqrt(s)]."""
        return self.accel_bias_instability * math.sqrt(2.0 / self.bias_correlation_time)

    @property
    def gyro_bias_drift(self) -> float:
        """Random-walk density equivalent to the gyro bias instability [rad/s/sqrt(s)]."""
        return self.gyro_bias_instability * math.sqrt(2.0 / self.bias_correlation_time)

    @property
    def accel_quantisation(self) -> float:
        """Standard deviation of the accelerometer rounding, ``lsb / sqrt(12)`` [m/s^2]."""
        return self.accel_lsb / math.sqrt(12.0)

    @property
    def gyro_quantisation(self) -> float:
        """Standard deviation of the gyro rounding, ``lsb / sqrt(12)`` [rad/s]."""
        return self.gyro_lsb / math.sqrt(12.0)

    @property
    def accel_sigma(self) -> float:
        """Total white accelerometer error per sample, noise and rounding [m/s^2]."""
        return math.hypot(self.accel_noise, self.accel_quantisation)

    @property
    def gyro_sigma(self) -> float:
        """Total white gyro error per sample, noise and rounding [rad/s]."""
        return math.hypot(self.gyro_noise, self.gyro_quantisation)

    def at_rate(self, rate: float) -> ImuSpec:
        """The same sensor read at another output rate: same noise density, band ``rate / 2``."""
        rate = as_scalar("rate", rate, positive=True)
        factor = math.sqrt(rate / self.rate)
        return replace(
            self,
            rate=rate,
            bandwidth=rate / 2.0,
            accel_noise=self.accel_noise * factor,
            gyro_noise=self.gyro_noise * factor,
        )


_G = GRAVITY
IMU_GRADES: dict[str, ImuSpec] = {
    "thesis": ImuSpec(
        name="thesis",
        description=(
            "thesis sec. 4.2 heave test: accelerometer noise N(0, 0.2) per 100 Hz sample and "
            "a -0.03 m/s^2 bias on the vertical axis; gyro as the legacy grade (thesis: none)"
        ),
        rate=100.0,
        bandwidth=50.0,
        accel_noise=0.2,
        gyro_noise=0.01,
        accel_bias=0.03,
        gyro_bias=0.005,
        accel_bias_instability=0.0,
        gyro_bias_instability=0.0,
        bias_correlation_time=300.0,
        accel_range=10.0 * _G,
        gyro_range=math.radians(300.0),
        accel_lsb=0.0,
        gyro_lsb=0.0,
        bits=14,
        accel_bias_value=(0.0, 0.0, -0.03),
    ),
    "legacy": ImuSpec(
        name="legacy",
        description=(
            "legacy MEMS, ADIS16350-like, samples not averaged: +-10 g, +-300 deg/s, 14 bit "
            "(2.522 mg, 0.07326 deg/s per LSB); bias instability 0.2 mg, 0.015 deg/s"
        ),
        rate=100.0,
        bandwidth=50.0,
        accel_noise=0.05,
        gyro_noise=0.01,
        accel_bias=0.03,
        gyro_bias=0.005,
        accel_bias_instability=2e-3,
        gyro_bias_instability=math.radians(0.015),
        bias_correlation_time=300.0,
        accel_range=10.0 * _G,
        gyro_range=math.radians(300.0),
        accel_lsb=2.522e-3 * _G,
        gyro_lsb=math.radians(0.07326),
        bits=14,
    ),
    "modern": ImuSpec(
        name="modern",
        description=(
            "modern MEMS (ADIS1647x-class): +-8 g, +-500 deg/s, 32-bit output (1.25 mg and "
            "0.1 deg/s per 16-bit LSB, 16 fraction bits); bias instability 3.6 ug, 2.5 deg/h"
        ),
        rate=100.0,
        bandwidth=50.0,
        accel_noise=0.005,
        gyro_noise=0.001,
        accel_bias=0.005,
        gyro_bias=0.0005,
        accel_bias_instability=3.6e-6 * _G,
        gyro_bias_instability=math.radians(2.5 / 3600.0),
        bias_correlation_time=300.0,
        accel_range=8.0 * _G,
        gyro_range=math.radians(500.0),
        accel_lsb=1.25e-3 * _G / 65536.0,
        gyro_lsb=math.radians(0.1) / 65536.0,
        bits=32,
    ),
    "tactical": ImuSpec(
        name="tactical",
        description=(
            "tactical (ADIS16495-class, ARW 0.09 deg/sqrt(h)): +-8 g, +-125 deg/s, 32-bit output "
            "(0.25 mg and 0.00625 deg/s per 16-bit LSB); bias instability 3.2 ug, 0.8 deg/h"
        ),
        rate=100.0,
        bandwidth=50.0,
        accel_noise=0.001,
        gyro_noise=0.0002,
        accel_bias=0.001,
        gyro_bias=0.00005,
        accel_bias_instability=3.2e-6 * _G,
        gyro_bias_instability=math.radians(0.8 / 3600.0),
        bias_correlation_time=300.0,
        accel_range=8.0 * _G,
        gyro_range=math.radians(125.0),
        accel_lsb=0.25e-3 * _G / 65536.0,
        gyro_lsb=math.radians(0.00625) / 65536.0,
        bits=32,
    ),
}
"""The IMU grades of DESIGN.md at 100 Hz (orders of magnitude from public datasheets)."""


def imu_spec(grade: object) -> ImuSpec:
    """The :class:`ImuSpec` a ``grade`` argument stands for.

    Args:
        grade: A grade name of :data:`IMU_GRADES`, an :class:`ImuSpec`, or an :class:`Imu`
            (its own figures).

    Raises:
        UnknownChoiceError: Unknown grade name.
        InvalidInputError: Anything else.
    """
    if isinstance(grade, ImuSpec):
        return grade
    if isinstance(grade, Imu):
        return grade.spec
    if isinstance(grade, str):
        return IMU_GRADES[check_choice("IMU grade", grade, IMU_GRADES)]
    raise InvalidInputError(
        "grade", f"expected a grade name, ImuSpec or Imu, got {type(grade).__name__}"
    )


def _digitise(values: np.ndarray, full_range: float, lsb: float, bits: int) -> np.ndarray:
    """Saturate at ``+-full_range`` and round to ``lsb`` within the signed ``bits`` code."""
    if lsb == 0.0:  # quantisation disabled: saturation only
        return np.clip(values, -full_range, full_range)
    limit = min(math.floor(full_range / lsb), 2 ** (bits - 1) - 1) * lsb  # a whole code
    clipped = np.clip(values, -limit, limit)
    return np.round(clipped / lsb) * lsb


def _gauss_markov(white: np.ndarray, start: np.ndarray, dt: float, tau: float) -> np.ndarray:
    r"""Unit-variance first-order Gauss-Markov processes (columns), started stationary.

    .. math:: b_{k+1} = e^{-dt / \tau} b_k + \sqrt{1 - e^{-2 dt / \tau}}\, w_k

    Args:
        white: ``(N, m)`` unit white noise ``w``.
        start: ``(m,)`` unit normal draw of the state before the first sample.
        dt: Sample period [s].
        tau: Correlation time [s].
    """
    rho = math.exp(-dt / tau)
    gain = math.sqrt(1.0 - rho * rho)
    out, _ = signal.lfilter([gain], [1.0, -rho], white, axis=0, zi=(rho * start)[None, :])
    return out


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
        accel_bias_instability: Sigma of the in-run (Gauss-Markov) accelerometer bias [m/s^2].
        gyro_bias_instability: Sigma of the in-run (Gauss-Markov) gyro bias [rad/s].
        bias_correlation_time: Correlation time of the in-run bias [s].
        bandwidth: Anti-alias band [Hz] (default ``rate / 2``: no filtering of the signals).
        name: Grade name (``"custom"`` unless built by :meth:`grade`).

    Attributes:
        spec: The :class:`ImuSpec` of this sensor, as the estimators read it (``grade=imu``).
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
        accel_bias_instability: float = 0.0,
        gyro_bias_instability: float = 0.0,
        bias_correlation_time: float = 300.0,
        bandwidth: float | None = None,
        name: str = "custom",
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
        self.accel_bias_instability = as_scalar(
            "accel_bias_instability", accel_bias_instability, nonnegative=True
        )
        self.gyro_bias_instability = as_scalar(
            "gyro_bias_instability", gyro_bias_instability, nonnegative=True
        )
        self.bias_correlation_time = as_scalar(
            "bias_correlation_time", bias_correlation_time, positive=True
        )
        nyquist = 0.5 * self.rate
        self.bandwidth = (
            nyquist
            if bandwidth is None
            else as_scalar("bandwidth", bandwidth, positive=True, high=nyquist)
        )
        self.name = str(name)
        self.spec = ImuSpec(
            name=self.name,
            description=f"{self.name} IMU at {self.rate:g} Hz",
            rate=self.rate,
            bandwidth=self.bandwidth,
            accel_noise=self.accel_noise,
            gyro_noise=self.gyro_noise,
            accel_bias=float(np.max(np.abs(self.accel_bias))),
            gyro_bias=float(np.max(np.abs(self.gyro_bias))),
            accel_bias_instability=self.accel_bias_instability,
            gyro_bias_instability=self.gyro_bias_instability,
            bias_correlation_time=self.bias_correlation_time,
            accel_range=self.accel_range,
            gyro_range=self.gyro_range,
            accel_lsb=self.accel_lsb,
            gyro_lsb=self.gyro_lsb,
            bits=self.bits,
            mount=tuple(float(m) for m in self.mount),
        )

    @classmethod
    def grade(
        cls,
        name: str | ImuSpec,
        seed: int = 0,
        *,
        rate: float | None = None,
        mount: object = None,
        **overrides: object,
    ) -> Imu:
        """An IMU of one of the grades of DESIGN.md (:data:`IMU_GRADES`), or of a given spec.

        The turn-on biases are drawn per axis uniformly in ``+-spec.accel_bias`` and
        ``+-spec.gyro_bias`` from the seed (a grade with ``accel_bias_value`` uses that), and
        the in-run instability is added by :meth:`measure`. The returned sensor's ``spec`` is
        the grade's, with the drawn biases' bounds, the rate and any override applied, so an
        estimator given ``grade=imu`` (or the grade name) uses the same figures.

        Args:
            name: ``"thesis"``, ``"legacy"``, ``"modern"``, ``"tactical"``, or an
                :class:`ImuSpec`.
            seed: Seed of the biases and noise.
            rate: Output rate [Hz] (default the grade's, 100 Hz); the noise density is kept.
            mount: ``(3,)`` lever arm: position in the top-platform frame [m] (default the
                spec's).
            **overrides: Fields of :class:`ImuSpec` (``accel_noise``, ``gyro_bias``, ...), or
                ``accel_bias_vector`` / ``gyro_bias_vector`` ``(3,)`` to fix the biases.

        Raises:
            UnknownChoiceError: Unknown grade name.
            UnknownOptionError: Unknown override.
        """
        spec = imu_spec(name)
        if rate is not None:
            spec = spec.at_rate(rate)
        names = {f.name for f in fields(ImuSpec)} - {"name", "description", "rate"}
        check_options("Imu.grade", overrides, names | {"accel_bias_vector", "gyro_bias_vector"})
        accel_vector = overrides.pop("accel_bias_vector", None)
        gyro_vector = overrides.pop("gyro_bias_vector", None)
        if overrides:
            spec = replace(spec, **overrides)  # type: ignore[arg-type]
        if mount is not None:
            spec = replace(spec, mount=tuple(float(m) for m in as_vector("mount", mount, 3)))
        seed = _seed(seed)
        rng = np.random.default_rng([seed, 3])
        drawn_a = rng.uniform(-1.0, 1.0, 3) * spec.accel_bias
        drawn_g = rng.uniform(-1.0, 1.0, 3) * spec.gyro_bias
        if spec.accel_bias_value is not None:
            drawn_a = np.asarray(spec.accel_bias_value, dtype=float)
        accel_bias = drawn_a if accel_vector is None else as_vector("accel_bias", accel_vector, 3)
        gyro_bias = drawn_g if gyro_vector is None else as_vector("gyro_bias", gyro_vector, 3)
        imu = cls(
            spec.rate,
            seed,
            spec.mount,
            accel_range=spec.accel_range,
            gyro_range=spec.gyro_range,
            accel_lsb=spec.accel_lsb,
            gyro_lsb=spec.gyro_lsb,
            bits=spec.bits,
            accel_noise=spec.accel_noise,
            gyro_noise=spec.gyro_noise,
            accel_bias=accel_bias,
            gyro_bias=gyro_bias,
            accel_bias_instability=spec.accel_bias_instability,
            gyro_bias_instability=spec.gyro_bias_instability,
            bias_correlation_time=spec.bias_correlation_time,
            bandwidth=spec.bandwidth,
            name=spec.name,
        )
        imu.spec = spec
        return imu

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
            f"accel_noise={self.accel_noise:.4g}, gyro_noise={self.gyro_noise:.4g}, "
            f"name={self.name!r})"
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
        sensed_force, sensed_omega = force, omega
        if self.bandwidth < 0.5 * self.rate and n:
            sos = signal.butter(2, self.bandwidth, fs=self.rate, output="sos")
            both = np.concatenate([force, omega], axis=1)
            zi = signal.sosfilt_zi(sos)[:, :, None] * both[0][None, None, :]
            both = signal.sosfilt(sos, both, axis=0, zi=zi)[0]
            sensed_force, sensed_omega = both[:, :3], both[:, 3:]
        accel = noise[:, :3] * self.accel_noise
        accel += sensed_force
        accel += self.accel_bias
        gyro = noise[:, 3:] * self.gyro_noise
        gyro += sensed_omega
        gyro += self.gyro_bias
        if (self.accel_bias_instability > 0.0 or self.gyro_bias_instability > 0.0) and n:
            drift_rng = np.random.default_rng([self.seed, 4])
            drift = _gauss_markov(
                drift_rng.standard_normal((n, 6)),
                drift_rng.standard_normal(6),
                1.0 / self.rate,
                self.bias_correlation_time,
            )
            accel += drift[:, :3] * self.accel_bias_instability
            gyro += drift[:, 3:] * self.gyro_bias_instability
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
