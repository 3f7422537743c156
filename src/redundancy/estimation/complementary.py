r"""Roll and pitch from a 3-axis gyro and accelerometer: the thesis complementary filter, improved.

The thesis filter (sec. 4.3) blends the accelerometer's gravity angle (eq. 4.2) with the
integrated gyro rate (eq. 4.3) by a fixed weight ``omega`` (eq. 4.4):

.. math:: \hat\theta_k = \omega \, \theta_{acc,k} + (1 - \omega)
    (\hat\theta_{k-1} + \dot\theta_{gyro,k} \, dt)

With ``omega = dt / (tau + dt)`` it is a first-order low-pass of the accelerometer angle and
a high-pass of the gyro angle, both with time constant ``tau``. In a seaway the platform's
horizontal acceleration tilts the apparent gravity at the wave frequency, which asks for a long
``tau``, and then a gyro bias ``b`` leaves an error ``b tau``. The default filter therefore

* propagates the Z-Y-X Euler angles with the full kinematics of the body rates (not the small-
  angle ``theta' = q``), and
* estimates the gyro bias with an integral term (a second-order, PI complementary filter,
  Mahony-style): ``b' = -e / (tau tau_b)`` on the angle error ``e``, so a long ``tau`` can be
  used without a bias error,
* and, given the IMU's lever arm from the centre of rotation, removes the tangential and
  centripetal accelerations the rotation itself causes at the sensor.

Angles: roll ``phi`` about x, pitch ``theta`` about y, ``R = Rz(yaw) Ry(pitch) Rx(roll)``; the
accelerometer gives specific force ``f = R^T (a + g e_z)``, so at rest
``f = g (-sin theta, sin phi cos theta, cos phi cos theta)``.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import as_scalar, as_vector, check_choice
from ..errors import InvalidInputError
from ._checks import as_sample, as_signal, check_dt, reject_unknown

__all__ = ["ComplementaryFilter", "accelerometer_attitude", "vertical_acceleration"]

GRAVITY = 9.81  # [m/s^2], the value redundancy.motion uses

RATE_HOLD_TIME = 0.1
"""Longest gyro dropout [s] bridged with the last rate; a longer gap holds the angles.

Holding a wave's angular rate integrates it into a growing angle error (0.05 rad/s over a 2 s
dropout leaves 0.1 rad, which the filter then takes its whole time constant to forget, and
which tilts gravity into the heave estimate); holding the angle bounds the error by the
motion during the gap."""


def accelerometer_attitude(accel: object) -> np.ndarray:
    r"""Roll and pitch of the gravity vector seen by an accelerometer (thesis eq. 4.2).

    .. math:: \phi = \operatorname{atan2}(f_y, f_z), \qquad
        \theta = \operatorname{atan2}(-f_x, \sqrt{f_y^2 + f_z^2})

    Args:
        accel: ``(N, 3)`` or ``(3,)`` specific force [m/s^2].

    Returns:
        ``(N, 2)`` or ``(2,)`` roll, pitch [rad].
    """
    f = np.asarray(accel, dtype=float)
    if f.shape[-1:] != (3,) or f.ndim > 2:
        raise InvalidInputError("accel", f"expected shape (3,) or (N, 3), got {f.shape}")
    roll = np.arctan2(f[..., 1], f[..., 2])
    pitch = np.arctan2(-f[..., 0], np.hypot(f[..., 1], f[..., 2]))
    return np.stack([roll, pitch], axis=-1)


def vertical_acceleration(accel: object, attitude: object, gravity: float = GRAVITY) -> np.ndarray:
    r"""World-vertical acceleration from specific force and attitude (thesis eq. 4.1).

    .. math:: a_z = e_z^T R(\phi, \theta) f - g
        = -f_x \sin\theta + f_y \sin\phi \cos\theta + f_z \cos\phi \cos\theta - g

    (yaw does not enter.) NaN samples stay NaN, so dropouts pass on to the heave estimator.

    Args:
        accel: ``(N, 3)`` specific force in the sensor frame [m/s^2].
        attitude: ``(N, 2)`` roll, pitch [rad], e.g. from :class:`ComplementaryFilter`.
        gravity: Gravity [m/s^2].

    Returns:
        ``(N,)`` vertical acceleration [m/s^2], gravity removed.
    """
    f = as_signal("accel", accel, 3)
    att = as_signal("attitude", attitude, 2)
    if att.shape[0] != f.shape[0]:
        raise InvalidInputError("attitude", f"expected {f.shape[0]} rows, got {att.shape[0]}")
    g = as_scalar("gravity", gravity, positive=True)
    r, p = att[:, 0], att[:, 1]
    cp = np.cos(p)
    return -f[:, 0] * np.sin(p) + f[:, 1] * np.sin(r) * cp + f[:, 2] * np.cos(r) * cp - g


def world_acceleration(accel: object, attitude: object, gravity: float = GRAVITY) -> np.ndarray:
    r"""World-frame acceleration from specific force and attitude, yaw taken as zero.

    .. math:: a = R_y(\theta) R_x(\phi) f - g e_z

    Its third column is :func:`vertical_acceleration`; the first (surge direction) feeds a
    horizontal wave-motion estimator the same way heave is estimated.

    Args:
        accel: ``(N, 3)`` specific force in the sensor frame [m/s^2].
        attitude: ``(N, 2)`` roll, pitch [rad].
        gravity: Gravity [m/s^2].

    Returns:
        ``(N, 3)`` acceleration [m/s^2] in the yaw-free world frame, gravity removed.
    """
    f = as_signal("accel", accel, 3)
    att = as_signal("attitude", attitude, 2)
    if att.shape[0] != f.shape[0]:
        raise InvalidInputError("attitude", f"expected {f.shape[0]} rows, got {att.shape[0]}")
    g = as_scalar("gravity", gravity, positive=True)
    r, p = att[:, 0], att[:, 1]
    cr, sr, cp, sp = np.cos(r), np.sin(r), np.cos(p), np.sin(p)
    out = np.empty_like(f)
    out[:, 0] = cp * f[:, 0] + sp * sr * f[:, 1] + sp * cr * f[:, 2]
    out[:, 1] = cr * f[:, 1] - sr * f[:, 2]
    out[:, 2] = -sp * f[:, 0] + cp * sr * f[:, 1] + cp * cr * f[:, 2] - g
    return out


class ComplementaryFilter:
    """Complementary roll/pitch filter: the thesis' (eq. 4.4) and a seaway-ready default.

    Args:
        dt: Sample period [s].
        time_constant: Crossover time constant ``tau`` [s] between gyro and accelerometer.
        weight: The thesis weight ``omega`` of eq. 4.4 (0 < omega < 1); overrides
            ``time_constant`` (``tau = dt (1 - omega) / omega``).
        bias_time_constant: ``tau_b`` [s] of the gyro-bias integrator, or ``None`` for the
            plain first-order filter of the thesis.
        kinematics: ``"euler"`` (full Z-Y-X Euler-rate kinematics) or ``"thesis"`` (each
            angle integrates its own gyro axis, as in eq. 4.3).
        lever_arm: ``(3,)`` sensor position from the centre of rotation in the body frame [m]
            whose rotation-induced acceleration is removed, or ``None``.
        initial: ``(2,)`` initial roll, pitch [rad], or ``None`` to start from the first
            accelerometer sample.

    Raises:
        InvalidInputError: A parameter out of range.
        UnknownOptionError: Unknown keyword arguments.
        UnknownChoiceError: Unknown ``kinematics``.

    Attributes:
        bridged: Whether the last sample had a dropout (NaN) that was bridged.
        bridged_count: Number of bridged samples.
        gyro_bias: ``(2,)`` estimated bias of the x and y gyros [rad/s].
    """

    def __init__(
        self,
        dt: float,
        *,
        time_constant: float = 10.0,
        weight: float | None = None,
        bias_time_constant: float | None = 50.0,
        kinematics: str = "euler",
        lever_arm: object = None,
        initial: object = None,
        **unknown: object,
    ) -> None:
        reject_unknown(
            "ComplementaryFilter",
            unknown,
            (
                "dt",
                "time_constant",
                "weight",
                "bias_time_constant",
                "kinematics",
                "lever_arm",
                "initial",
            ),
        )
        self.dt = check_dt(dt)
        if weight is not None:
            w = as_scalar("weight", weight, positive=True, high=1.0)
            self.time_constant = self.dt * (1.0 - w) / w
        else:
            self.time_constant = as_scalar("time_constant", time_constant, nonnegative=True)
        self.weight = self.dt / (self.time_constant + self.dt)
        if bias_time_constant is None:
            self.bias_time_constant = None
            self._ki = 0.0
        else:
            self.bias_time_constant = as_scalar(
                "bias_time_constant", bias_time_constant, positive=True
            )
            self._ki = self.dt / (max(self.time_constant, self.dt) * self.bias_time_constant)
        self.kinematics = check_choice("kinematics", kinematics, ("euler", "thesis"))
        self.lever_arm = None if lever_arm is None else as_vector("lever_arm", lever_arm, 3).copy()
        self.initial = None if initial is None else as_vector("initial", initial, 2).copy()
        self.reset()

    def reset(self) -> None:
        """Return to the initial state."""
        if self.initial is None:
            self._angles = None
        else:
            self._angles = [float(self.initial[0]), float(self.initial[1])]
        self._bias = [0.0, 0.0]
        self._last_rate = None
        self._gap = 0
        self.bridged = False
        self.bridged_count = 0

    @property
    def gyro_bias(self) -> np.ndarray:
        """``(2,)`` estimated x and y gyro bias [rad/s]."""
        return np.array(self._bias)

    def update(self, gyro: object, accel: object) -> np.ndarray:
        """Process one sample.

        Args:
            gyro: ``(3,)`` body angular rate [rad/s]; NaN entries mark a dropout.
            accel: ``(3,)`` specific force [m/s^2]; NaN entries mark a dropout.

        Returns:
            ``(2,)`` roll, pitch [rad].
        """
        return np.array(self._step(as_sample("gyro", gyro, 3), as_sample("accel", accel, 3)))

    def _step(self, gyro: tuple, accel: tuple) -> tuple[float, float]:
        gx, gy, gz = gyro
        fx, fy, fz = accel
        gyro_ok = math.isfinite(gx + gy + gz)
        accel_ok = math.isfinite(fx + fy + fz)
        self.bridged = not (gyro_ok and accel_ok)
        if self.bridged:
            self.bridged_count += 1
        if self.lever_arm is not None and gyro_ok and accel_ok:
            fx, fy, fz = self._remove_lever_arm(gx, gy, gz, fx, fy, fz)
        if self._angles is None:
            if not accel_ok:
                return (math.nan, math.nan) if not gyro_ok else (0.0, 0.0)
            self._angles = [math.atan2(fy, fz), math.atan2(-fx, math.hypot(fy, fz))]
        roll, pitch = self._angles
        dt = self.dt
        self._gap = 0 if gyro_ok else self._gap + 1
        if not gyro_ok and self._last_rate is not None and self._gap * dt <= RATE_HOLD_TIME:
            # bridge a short gyro dropout with the last rate (zero-order hold); a longer one
            # holds the angles (RATE_HOLD_TIME)
            gx, gy, gz = self._last_rate
            gyro_ok = True
            held = True
        else:
            held = False
        if gyro_ok:
            p = gx - self._bias[0]
            q = gy - self._bias[1]
            r = gz
            if not held:
                self._last_rate = (gx, gy, gz)
            if self.kinematics == "euler":
                sr, cr = math.sin(roll), math.cos(roll)
                tp = math.tan(pitch)
                roll += dt * (p + tp * (q * sr + r * cr))
                pitch += dt * (q * cr - r * sr)
            else:
                roll += dt * p
                pitch += dt * q
        if accel_ok:
            e_roll = math.atan2(fy, fz) - roll
            e_roll = (e_roll + math.pi) % (2.0 * math.pi) - math.pi
            e_pitch = math.atan2(-fx, math.hypot(fy, fz)) - pitch
            w = self.weight if gyro_ok else 1.0
            roll += w * e_roll
            pitch += w * e_pitch
            if gyro_ok and not held and self._ki:
                self._bias[0] -= self._ki * e_roll
                self._bias[1] -= self._ki * e_pitch
        self._angles = [roll, pitch]
        return roll, pitch

    def _remove_lever_arm(self, gx, gy, gz, fx, fy, fz):
        """Remove ``alpha x r + omega x (omega x r)`` (alpha by a backward difference)."""
        rx, ry, rz = self.lever_arm
        if self._last_rate is None:
            ax = ay = az = 0.0
        else:
            lx, ly, lz = self._last_rate
            ax, ay, az = (gx - lx) / self.dt, (gy - ly) / self.dt, (gz - lz) / self.dt
        # omega x r
        cx, cy, cz = gy * rz - gz * ry, gz * rx - gx * rz, gx * ry - gy * rx
        # omega x (omega x r) + alpha x r
        tx = gy * cz - gz * cy + ay * rz - az * ry
        ty = gz * cx - gx * cz + az * rx - ax * rz
        tz = gx * cy - gy * cx + ax * ry - ay * rx
        return fx - tx, fy - ty, fz - tz

    def run(self, gyro: object, accel: object, *, return_flags: bool = False):
        """Process a whole record, continuing from the current state.

        Args:
            gyro: ``(N, 3)`` body angular rate [rad/s].
            accel: ``(N, 3)`` specific force [m/s^2].
            return_flags: Also return the ``(N,)`` boolean mask of bridged samples.

        Returns:
            ``(N, 2)`` roll, pitch [rad], or ``(angles, bridged)`` with ``return_flags``.
        """
        g = as_signal("gyro", gyro, 3)
        f = as_signal("accel", accel, 3)
        if g.shape[0] != f.shape[0]:
            raise InvalidInputError(
                "accel", f"expected {g.shape[0]} rows like gyro, got {f.shape[0]}"
            )
        out = np.empty((g.shape[0], 2))
        flags = np.zeros(g.shape[0], dtype=bool)
        step = self._step
        for i, (gi, fi) in enumerate(zip(g.tolist(), f.tolist(), strict=True)):
            out[i] = step(gi, fi)
            flags[i] = self.bridged
        return (out, flags) if return_flags else out

    def __repr__(self) -> str:
        return (
            f"ComplementaryFilter(dt={self.dt}, time_constant={self.time_constant:.4g}, "
            f"bias_time_constant={self.bias_time_constant}, kinematics={self.kinematics!r})"
        )
