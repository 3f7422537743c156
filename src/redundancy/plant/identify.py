r"""Identify the joint servos of a plant: step and chirp tests, a second-order model, margins.

:func:`identify_servo` runs, on a level fixed base and one joint at a time (the others held):

* a **small step** of ``step`` of the joint's range: its response is fitted (least squares on
  the sampled response) by a second-order system with dead time,

  .. math::

      G(s) = \frac{\omega_n^2\, e^{-s T_d}}{s^2 + 2\zeta\omega_n s + \omega_n^2},

  which gives the natural frequency ``omega_n`` [rad/s], the damping ``zeta`` and the delay
  ``T_d`` [s]; the measured overshoot ``OS`` (largest excess over the step, as a fraction of
  it) and the steady error at the end of the test are kept as measured;
* a **large step** of ``large_step`` of the range each way, which saturates the valve: the
  largest joint speed in each direction is that direction's rate limit (a hydraulic joint
  is not symmetric: the load helps one way and the piston areas differ; on the thesis plant,
  from the middle of the range, 0.33 / 0.80 rad/s and 0.11 m/s up against 0.89 / 2.41 rad/s
  and 0.19 m/s down; these are the steps' peaks: a ramp at the first joint's downward peak
  is followed at ~0.73 of it), the largest acceleration (averaged over ``3`` samples, reached as the
  valve opens fully) of the slower step the acceleration limit of valve and load;
* a **chirp** ``q_0 + A \sin(2\pi (f_0 t + (f_1 - f_0) t^2 / (2 T)))`` tracked with its
  velocity feed-forward: the tracking lag [s] is the time shift of the reference that best
  matches the response (least squares over shifts of one sample), and the RMS tracking
  error over the amplitude is kept.

The responses are recorded every second plant step (2 ms at the default 1 kHz).

From these, :meth:`ServoModel.margin` gives the distance a reference must keep from a bound
(:mod:`redundancy.limits.servo_margin`) and :meth:`ServoModel.braking_accel` the deceleration
of :mod:`redundancy.limits.braking_distance`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _validation as v
from ..errors import InvalidInputError, NotConvergedError
from .plant import HydraulicPlant

__all__ = ["ServoModel", "identify_servo", "second_order_step"]

_SMOOTH = 3
"""Samples the large-step acceleration is averaged over."""
_EVERY = 2
"""Plant steps per recorded sample (the tests are recorded at half the plant rate)."""


@dataclass(frozen=True)
class ServoModel:
    """Identified joint-servo model of the three joints (every array is ``(3,)``).

    Attributes:
        natural_frequency: ``omega_n`` [rad/s].
        damping: ``zeta`` [-].
        delay: Dead time ``T_d`` [s].
        overshoot: Small-step overshoot as a fraction of the step [-] (0 when none).
        steady_error: Small-step error left at the end of the test [rad or m].
        rate_limit: Largest joint speed reached in the slower direction's large step
            [rad/s or m/s]: the speed every direction can reach.
        accel_limit: Largest acceleration reached in the slower direction's large step
            [rad/s^2 or m/s^2].
        lag: Chirp tracking lag [s].
        resolution: Position sensor resolution [rad or m].
        step_fit_error: RMS misfit of the model on the small step, over the step [-].
        chirp_error: RMS chirp tracking error over the chirp amplitude [-].
        bandwidth: Position-loop crossover the servos were designed for [rad/s].
        rate_limits: ``(2, 3)`` largest joint speed reached in the large step toward the
            lower bound (row 0) and toward the upper bound (row 1) [rad/s or m/s], both
            positive; ``None`` (a model built by hand) means :attr:`rate_limit` both ways.
    """

    natural_frequency: np.ndarray
    damping: np.ndarray
    delay: np.ndarray
    overshoot: np.ndarray
    steady_error: np.ndarray
    rate_limit: np.ndarray
    accel_limit: np.ndarray
    lag: np.ndarray
    resolution: np.ndarray
    step_fit_error: np.ndarray
    chirp_error: np.ndarray
    bandwidth: np.ndarray
    rate_limits: np.ndarray | None = None

    def __post_init__(self) -> None:
        limits = (
            np.tile(np.asarray(self.rate_limit, dtype=float), (2, 1))
            if self.rate_limits is None
            else np.array(self.rate_limits, dtype=float)
        )
        if limits.shape != (2, 3) or not np.all(np.isfinite(limits)) or np.any(limits <= 0.0):
            raise InvalidInputError(
                "rate_limits", f"expected (2, 3) finite speeds > 0, got {self.rate_limits!r}"
            )
        limits.flags.writeable = False
        object.__setattr__(self, "rate_limits", limits)

    def margin(self, speed: object, dt: float) -> np.ndarray:
        r"""Distance ``(3,)`` [rad or m] a position reference must keep from a bound.

        .. math::

            m = OS\, v\, \Delta t + |e_{ss}| + \varepsilon

        the overshoot of the last reference step at speed ``v`` over one control period
        ``dt``, the steady error and the sensor resolution ``eps``.

        Args:
            speed: Joint speeds ``v`` [rad/s or m/s], scalar or ``(3,)``.
            dt: Control period [s].
        """
        v_ = np.broadcast_to(np.abs(np.asarray(speed, dtype=float)), (3,))
        return self.overshoot * v_ * float(dt) + np.abs(self.steady_error) + self.resolution

    def braking_accel(self, fraction: float = 0.5) -> np.ndarray:
        r"""Deceleration ``(3,)`` [rad/s^2 or m/s^2] for the braking-distance limit.

        .. math::

            a = \text{fraction} \cdot \min(a_{max},\; \omega_n v_{max})

        what valve and load allow (``a_max``, :attr:`accel_limit`), and at most what the
        servo loop does: it removes a speed error ``v`` at about ``omega_n v``.
        """
        fraction = v.as_scalar("fraction", fraction, positive=True, high=1.0)
        return fraction * np.minimum(self.accel_limit, self.natural_frequency * self.rate_limit)

    def step_response(self, t: object) -> np.ndarray:
        """Unit step response ``(K, 3)`` of the identified model at times ``t`` ``(K,)`` [s]."""
        t = np.asarray(t, dtype=float)
        return np.stack(
            [
                second_order_step(t, self.natural_frequency[i], self.damping[i], self.delay[i])
                for i in range(3)
            ],
            axis=1,
        )


def second_order_step(t: np.ndarray, wn: float, zeta: float, delay: float) -> np.ndarray:
    r"""Unit step response of ``omega_n^2 e^{-s T_d} / (s^2 + 2 zeta omega_n s + omega_n^2)``.

    .. math::

        y(t) = 1 + \frac{p_2 e^{p_1 \tau} - p_1 e^{p_2 \tau}}{p_1 - p_2},\quad
        \tau = \max(t - T_d, 0),\; p_{1,2} = -\zeta\omega_n \pm \omega_n\sqrt{\zeta^2 - 1},

    with ``zeta = 1`` moved by ``1e-6`` (the formula's removable singularity).
    """
    tau = np.maximum(np.asarray(t, dtype=float) - delay, 0.0)
    z = zeta if abs(zeta - 1.0) > 1e-6 else 1.0 + 1e-6
    root = np.sqrt(complex(z * z - 1.0))
    p1, p2 = -z * wn + wn * root, -z * wn - wn * root
    y = 1.0 + (p2 * np.exp(p1 * tau) - p1 * np.exp(p2 * tau)) / (p1 - p2)
    return np.real(y)


def _record(plant: HydraulicPlant, q_ref: np.ndarray, qdot_ref: np.ndarray) -> tuple:
    """Advance :data:`_EVERY` plant steps per reference row; positions and speeds ``(K, 3)``."""
    dt = plant.dt * _EVERY
    q = np.empty_like(q_ref)
    qd = np.empty_like(q_ref)
    t = plant.t
    for k in range(q_ref.shape[0]):
        sample = plant.advance(t, dt, q_ref[k], qdot_ref[k])
        t = sample.t
        q[k] = sample.q
        qd[k] = sample.qdot
    return q, qd


def _fit_step(t: np.ndarray, y: np.ndarray, guess: float) -> tuple[float, float, float, float]:
    """Least-squares ``(wn, zeta, delay)`` of a normalised step response, and its RMS misfit."""
    from scipy.optimize import least_squares

    def residual(x: np.ndarray) -> np.ndarray:
        return second_order_step(t, x[0], x[1], x[2]) - y

    best = None
    for zeta0 in (0.5, 1.0, 2.0):
        fit = least_squares(
            residual,
            x0=[guess, zeta0, 0.005],
            bounds=([0.5, 0.05, 0.0], [500.0, 10.0, 0.1]),
            x_scale=[guess, 1.0, 0.01],
        )
        if best is None or fit.cost < best.cost:
            best = fit
    if best is None or not best.success:
        raise NotConvergedError(
            "identify_servo step-response fit",
            math.sqrt(2.0 * best.cost) if best is not None else math.inf,
            int(best.nfev) if best is not None else 0,
            best.x if best is not None else np.zeros(3),
        )
    wn, zeta, delay = (float(x) for x in best.x)
    return wn, zeta, delay, float(np.sqrt(np.mean(residual(best.x) ** 2)))


def _lag(t: np.ndarray, ref: np.ndarray, y: np.ndarray, dt: float, longest: float) -> float:
    """Shift [s] of ``ref`` that best matches ``y`` (least squares, shifts of ``dt``)."""
    shifts = np.arange(0, int(longest / dt) + 1)
    costs = [np.mean((np.interp(t - s * dt, t, ref) - y) ** 2) for s in shifts]
    return float(shifts[int(np.argmin(costs))] * dt)


def identify_servo(
    plant: HydraulicPlant,
    *,
    q0: object = None,
    step: float = 0.02,
    large_step: float = 0.4,
    duration: float = 0.5,
    chirp: tuple[float, float] = (0.2, 3.0),
    chirp_duration: float = 2.0,
    chirp_amplitude: float = 0.02,
) -> ServoModel:
    """Step and chirp tests on ``plant``'s joint servos (module docstring).

    The plant is reset before each test (its state is lost); its base is held level.

    Args:
        plant: A :class:`redundancy.plant.HydraulicPlant`.
        q0: Configuration (3,) the tests start from; default the middle of each joint's
            working range (the tighter of the joint and stroke limits).
        step: Small step, fraction of each joint's working range [-].
        large_step: Large step, fraction of the range [-] (enough to saturate the valve).
        duration: Length of each step test [s].
        chirp: Start and end frequencies of the chirp [Hz].
        chirp_duration: Length of the chirp [s].
        chirp_amplitude: Chirp amplitude, fraction of the range [-].

    Returns:
        The identified :class:`ServoModel`.

    Raises:
        InvalidInputError: Not a hydraulic plant, or test sizes out of range.
        NotConvergedError: The step-response fit failed.
        IntegrationError: The plant's state left the physical range during a test.
    """
    if not isinstance(plant, HydraulicPlant):
        raise InvalidInputError("plant", f"expected a HydraulicPlant, got {type(plant).__name__}")
    step = v.as_scalar("step", step, positive=True, high=0.2)
    large_step = v.as_scalar("large_step", large_step, positive=True, high=0.45)
    duration = v.as_scalar("duration", duration, positive=True)
    chirp_duration = v.as_scalar("chirp_duration", chirp_duration, positive=True)
    chirp_amplitude = v.as_scalar("chirp_amplitude", chirp_amplitude, positive=True, high=0.2)
    f0, f1 = (v.as_scalar("chirp", f, positive=True) for f in chirp)
    arm, cyl = plant.arm, plant.cylinders
    lower = np.maximum(np.asarray(arm.lower, dtype=float), cyl.joint_lower)
    upper = np.minimum(np.asarray(arm.upper, dtype=float), cyl.joint_upper)
    span = upper - lower
    q0 = 0.5 * (lower + upper) if q0 is None else arm.check_configuration(q0, "q0")
    dt = plant.dt * _EVERY
    n_step = max(int(round(duration / dt)), 10)
    t_step = (np.arange(n_step) + 1) * dt
    zero = np.zeros((n_step, 3))
    params = plant.parameters
    sensors = params.sensors
    resolution = np.array(
        [sensors.encoder_resolution, sensors.encoder_resolution,
         sensors.potentiometer_gain * sensors.adc_lsb]
    )
    bandwidth = float(params.servo.bandwidth)
    out = {name: np.zeros(3) for name in (
        "wn", "zeta", "delay", "os", "ess", "lag", "fit", "chirp")}
    rates = np.zeros((2, 3))  # toward the lower bound, toward the upper bound
    accels = np.zeros((2, 3))
    for j in range(3):
        # Small step (large enough to clear friction and the sensor resolution).
        plant.reset(q0)
        s = step * span[j]
        ref = np.tile(q0, (n_step, 1))
        ref[:, j] += s
        q, _ = _record(plant, ref, zero)
        y = (q[:, j] - q0[j]) / s
        wn, zeta, delay, fit = _fit_step(t_step, y, bandwidth)
        out["wn"][j], out["zeta"][j], out["delay"][j], out["fit"][j] = wn, zeta, delay, fit
        out["os"][j] = max(float(y.max()) - 1.0, 0.0)
        out["ess"][j] = s * (1.0 - float(np.mean(y[-max(n_step // 10, 1):])))
        # Large steps both ways: saturated valve.
        for side, sign in ((0, -1.0), (1, 1.0)):
            start = q0.copy()
            start[j] = lower[j] + (0.5 - sign * 0.5 * large_step) * span[j]
            plant.reset(start)
            ref = np.tile(start, (n_step, 1))
            ref[:, j] += sign * large_step * span[j]
            _, qd = _record(plant, ref, zero)
            speed = qd[:, j]
            rates[side, j] = float(np.max(np.abs(speed)))
            accel = (speed[_SMOOTH:] - speed[:-_SMOOTH]) / (_SMOOTH * dt)
            accels[side, j] = float(np.abs(accel).max())
        # Chirp with velocity feed-forward.
        plant.reset(q0)
        n_chirp = max(int(round(chirp_duration / dt)), 10)
        t = (np.arange(n_chirp) + 1) * dt
        phase = 2.0 * math.pi * (f0 * t + (f1 - f0) * t * t / (2.0 * chirp_duration))
        rate = 2.0 * math.pi * (f0 + (f1 - f0) * t / chirp_duration)
        a = chirp_amplitude * span[j]
        ref = np.tile(q0, (n_chirp, 1))
        ref[:, j] += a * np.sin(phase)
        qdot_ref = np.zeros((n_chirp, 3))
        qdot_ref[:, j] = a * rate * np.cos(phase)
        q, _ = _record(plant, ref, qdot_ref)
        out["lag"][j] = _lag(t, ref[:, j], q[:, j], dt, 0.2)
        out["chirp"][j] = float(np.sqrt(np.mean((q[:, j] - ref[:, j]) ** 2)) / a)
    slower = np.argmin(rates, axis=0)  # the slower way of each joint
    joints = np.arange(3)
    return ServoModel(
        natural_frequency=out["wn"], damping=out["zeta"], delay=out["delay"],
        overshoot=out["os"], steady_error=out["ess"], rate_limit=rates[slower, joints],
        accel_limit=accels[slower, joints], lag=out["lag"], resolution=resolution,
        step_fit_error=out["fit"], chirp_error=out["chirp"],
        bandwidth=np.full(3, bandwidth), rate_limits=rates,
    )

