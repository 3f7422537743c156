r"""The Stewart platform's own pose measurement: leg-length encoders through forward kinematics.

The lab's motion platform knows its pose from the six leg-length sensors its controller
servoes on. The model, per controller tick ``t_j = j / rate`` (``j = 0, 1, ...``):

1. the true pose gives the leg lengths ``L = StewartPlatform.inverse(pose)`` (eq. 2.10);
2. each encoder adds white noise of standard deviation ``noise`` and quantises to its
   resolution ``q``: ``L_m = q round((L + n) / q)``;
3. the controller solves the forward kinematics ``StewartPlatform.forward(L_m)`` (Newton,
   warm-started from the previous tick's pose; converged to 1e-12 m, so the start does not
   change the result);
4. the velocity is the causal Savitzky-Golay derivative of the last ``window`` poses: the slope
   at the newest tick of the least-squares quadratic through them (``scipy.signal.
   savgol_coeffs``), exact for motion that is quadratic over the window (no lag), with a
   noise gain :attr:`PlatformSensor.velocity_gain` (``sqrt(sum c_i^2)``, 155 /s for 20 ticks
   at 1 kHz: 0.5 mm/s for 3 um of pose noise);
5. the reading is published ``latency`` ticks later and held until the next tick.

So the reading available at time ``t`` describes the platform at ``t_k = (floor(t rate) -
latency) / rate``: a delay of ``latency / rate`` plus the hold.

Default parameters (documented choices, orders of magnitude of public datasheets, not a claim
about one product): magnetostrictive or optical linear encoders with a resolution of 2 um and
2 um RMS noise (a repeatability of about +-0.001 % of a 650 mm stroke); a platform controller
at 1 kHz, the usual rate of a hydraulic motion system's servo loop; a latency of 2 ticks (2 ms:
one tick to sample and solve, one to pass the pose to the arm's controller); a 20-tick (20 ms)
velocity window. The pose error is then ``J^-1 (n + e_q)`` with ``e_q`` uniform in ``+-q/2``
(:meth:`PlatformSensor.pose_covariance`): 1-3 um and urad RMS, against centimetres of heave.
The velocity error in the moderate sea is 0.3-0.6 mm/s (mrad/s) RMS, 0.3-0.5 % of the
in-plane rates: the encoder noise through the differentiator and the quadratic's error over
its window on the short waves of the tail, in about equal parts.

Use: ``PlatformSensor(...).measure(motion, t)`` for the readings at given times (an episode's
control times: motion time, >= 0), or ``update(true_pose)`` once per tick inside a loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_coeffs

from .._validation import as_scalar, as_vector
from ..errors import InvalidInputError
from .stewart import StewartPlatform

__all__ = ["PlatformReading", "PlatformSensor", "PlatformSensorData"]

_ON_TICK = 1e-9  # relative position (in ticks) below which a time counts as a tick time


@dataclass(frozen=True)
class PlatformReading:
    """One reading of the platform sensor.

    Attributes:
        pose: ``(6,)`` measured pose (x, y, z, roll, pitch, yaw) [m, rad].
        velocity: ``(6,)`` its causal time derivative [m/s, rad/s] (Euler-angle rates).
        lengths: ``(6,)`` the quantised leg lengths the pose was solved from [m].
        tick: Index of the controller tick whose lengths these are.
    """

    pose: np.ndarray
    velocity: np.ndarray
    lengths: np.ndarray
    tick: int


@dataclass(frozen=True)
class PlatformSensorData:
    """Readings of the platform sensor at given times.

    Attributes:
        time: ``(N,)`` times the readings were asked for [s].
        pose: ``(N, 6)`` measured poses [m, rad].
        velocity: ``(N, 6)`` measured pose rates [m/s, rad/s].
        lengths: ``(N, 6)`` quantised leg lengths each pose was solved from [m].
        sample_time: ``(N,)`` time of the tick whose lengths each reading holds [s]
            (``time`` minus the latency and the hold).
    """

    time: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    lengths: np.ndarray
    sample_time: np.ndarray

    def __len__(self) -> int:
        return int(self.time.shape[0])


class PlatformSensor:
    """Pose and velocity of the platform from its leg-length encoders (see the module notes).

    Args:
        platform: The :class:`StewartPlatform` (default ``StewartPlatform.thesis()``).
        rate: Platform controller rate [Hz], > 0 (default 1000).
        latency: Ticks between sampling the legs and the reading being available, >= 0
            (default 2).
        resolution: Encoder quantum ``q`` [m], >= 0 (0: no quantisation; default 2e-6).
        noise: Encoder white noise, standard deviation per tick [m], >= 0 (default 2e-6).
        window: Ticks in the velocity differentiator, >= 3 (default 20).
        seed: Non-negative integer seed of the encoder noise.

    Example:
        >>> sensor = PlatformSensor()                       # doctest: +SKIP
        >>> data = sensor.measure(motion, t)                # batch, any times t >= 0
        >>> reading = sensor.update(true_pose)              # streaming, one call per tick
    """

    def __init__(
        self,
        platform: StewartPlatform | None = None,
        rate: float = 1000.0,
        latency: int = 2,
        resolution: float = 2e-6,
        noise: float = 2e-6,
        window: int = 20,
        seed: int = 0,
    ) -> None:
        if platform is None:
            platform = StewartPlatform.thesis()
        elif not isinstance(platform, StewartPlatform):
            raise InvalidInputError(
                "platform", f"expected a StewartPlatform, got {type(platform).__name__}"
            )
        self.platform = platform
        self.rate = as_scalar("rate", rate, positive=True)
        self.dt = 1.0 / self.rate
        self.latency = _count("latency", latency, 0)
        self.resolution = as_scalar("resolution", resolution, nonnegative=True)
        self.noise = as_scalar("noise", noise, nonnegative=True)
        self.window = _count("window", window, 3)
        self.seed = _count("seed", seed, 0)
        # slope at the newest of `window` samples of the least-squares quadratic, oldest first
        self._slope = savgol_coeffs(
            self.window, 2, deriv=1, delta=self.dt, pos=self.window - 1, use="dot"
        )
        self.reset()

    def __repr__(self) -> str:
        return (
            f"PlatformSensor(rate={self.rate:g} Hz, latency={self.latency}, "
            f"resolution={self.resolution:g} m, noise={self.noise:g} m, window={self.window}, "
            f"seed={self.seed})"
        )

    @property
    def delay(self) -> float:
        """Delay of a reading at a tick time: ``latency / rate`` [s] (plus the hold between)."""
        return self.latency * self.dt

    @property
    def velocity_gain(self) -> float:
        """Noise gain ``sqrt(sum c_i^2)`` of the differentiator [1/s] (velocity / pose noise)."""
        return float(np.sqrt(np.sum(self._slope**2)))

    def pose_covariance(self, pose: object) -> np.ndarray:
        r"""Covariance of the pose error at ``pose`` from the encoders, through the FK Jacobian.

        .. math:: \Sigma = J^{-1} \left(\sigma^2 + \frac{q^2}{12}\right) J^{-T},
                  \qquad J = \frac{\partial L}{\partial \text{pose}}

        (quantisation error uniform in ``+-q/2``, independent of the noise).

        Args:
            pose: ``(6,)`` pose [m, rad].

        Returns:
            ``(6, 6)`` [m^2, m rad, rad^2].
        """
        inverse = np.linalg.inv(self.platform.jacobian(pose))
        return (self.noise**2 + self.resolution**2 / 12.0) * inverse @ inverse.T

    def error_bound(self, pose: object) -> np.ndarray:
        """Largest pose error from quantisation alone, ``sum_i |J^-1_ci| q / 2`` [m, rad] (6,)."""
        inverse = np.linalg.inv(self.platform.jacobian(pose))
        return np.abs(inverse).sum(axis=1) * 0.5 * self.resolution

    # ------------------------------------------------------------------ model

    def _measured_lengths(self, poses: np.ndarray, noise: np.ndarray) -> np.ndarray:
        lengths = self.platform.inverse_batch(poses) + self.noise * noise
        if self.resolution > 0.0:
            lengths = self.resolution * np.round(lengths / self.resolution)
        return lengths

    # ------------------------------------------------------------------ streaming

    def reset(self) -> None:
        """Start again at tick 0 (noise stream, history and warm start)."""
        self._rng = np.random.default_rng([self.seed, 11])
        self._tick = 0
        size = self.latency + self.window  # ring buffer of the ticks a reading needs
        self._poses = np.zeros((size, 6))
        self._lengths = np.zeros((size, 6))
        self._guess = self.platform.neutral_pose

    def update(self, pose: object) -> PlatformReading:
        """One controller tick: sample the legs at the true ``pose`` and publish a reading.

        Call it once per tick (``rate``), from tick 0. Before ``latency`` ticks have passed,
        and for the velocity window's first ticks, the missing history is tick 0's (as if the
        platform had been at rest there).

        Args:
            pose: ``(6,)`` true pose at this tick [m, rad].

        Returns:
            The reading available after this tick ``j``: the pose of tick ``j - latency``.

        Raises:
            InvalidInputError: Bad pose.
            OutsideWorkspaceError: A leg outside its stroke.
        """
        true = as_vector("pose", pose, 6)
        lengths = self._measured_lengths(true[None, :], self._rng.standard_normal((1, 6)))[0]
        solved = self.platform.forward(lengths, guess=self._guess)
        self._guess = solved
        size = self._poses.shape[0]
        tick = self._tick
        self._poses[tick % size] = solved
        self._lengths[tick % size] = lengths
        self._tick += 1
        published = max(tick - self.latency, 0)
        window = np.maximum(np.arange(published - self.window + 1, published + 1), 0) % size
        slot = published % size
        return PlatformReading(
            self._poses[slot].copy(),
            self._slope @ self._poses[window],
            self._lengths[slot].copy(),
            published,
        )

    # ------------------------------------------------------------------ batch

    def measure(self, motion: object, t: object) -> PlatformSensorData:
        """The readings a streaming sensor started at time 0 would hold at the times ``t``.

        Only the ticks the readings need are solved (the noise stream is drawn from tick 0,
        so a reading does not depend on which others are asked for). The result equals
        :meth:`update` called at every tick from 0, to the FK tolerance.

        Args:
            motion: The true motion: anything with ``sample(t) -> MotionSamples`` (e.g. a
                :class:`~redundancy.motion.PlatformMotion`).
            t: ``(N,)`` times [s], finite, >= 0.

        Returns:
            :class:`PlatformSensorData`.

        Raises:
            InvalidInputError: Bad ``motion`` or times.
            OutsideWorkspaceError: A leg outside its stroke.
        """
        if not callable(getattr(motion, "sample", None)):
            raise InvalidInputError("motion", "needs a sample(t) method returning MotionSamples")
        times = np.atleast_1d(np.asarray(t, dtype=float)) if not isinstance(t, str) else None
        if times is None or times.ndim != 1 or not np.all(np.isfinite(times)):
            raise InvalidInputError("t", f"expected a 1-D array of finite times, got {t!r}")
        if times.size and times.min() < 0.0:
            raise InvalidInputError(
                "t", f"times must be >= 0 (the sensor starts at 0), got {times.min():g} s"
            )
        if times.size == 0:
            empty = np.zeros((0, 6))
            return PlatformSensorData(times, empty, empty.copy(), empty.copy(), times.copy())
        ticks = np.floor(times * self.rate + _ON_TICK).astype(np.int64)  # latest tick <= t
        published = np.maximum(ticks - self.latency, 0)
        window = published[:, None] + np.arange(-self.window + 1, 1)  # (N, W)
        np.maximum(window, 0, out=window)
        needed, inverse = np.unique(window, return_inverse=True)
        inverse = inverse.reshape(window.shape)
        noise = np.random.default_rng([self.seed, 11]).standard_normal((int(needed[-1]) + 1, 6))
        samples = motion.sample(needed * self.dt)  # type: ignore[attr-defined]
        true = np.asarray(samples.pose, dtype=float)
        lengths = self._measured_lengths(true, noise[needed])
        # each row converges to the unique solution near the true pose to 1e-12 m, as the
        # streaming sensor's warm start does; starting at the true pose only saves iterations
        poses = self.platform.forward_batch(lengths, guess=true)
        velocity = np.einsum("w,nwc->nc", self._slope, poses[inverse])
        newest = inverse[:, -1]
        return PlatformSensorData(
            times.copy(), poses[newest], velocity, lengths[newest], published * self.dt
        )


def _count(name: str, value: object, low: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise InvalidInputError(name, f"expected an integer >= {low}, got {value!r}")
    if value < low:
        raise InvalidInputError(name, f"expected an integer >= {low}, got {value}")
    return int(value)
