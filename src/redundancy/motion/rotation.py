"""Z-Y-X Euler angles of the platform pose and their kinematics.

The platform orientation is ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (the thesis' roll, pitch and
yaw of sec. 2.3, composed in the order fixed by the project's array conventions). The pose
vector is ``(x, y, z, roll, pitch, yaw)`` [m, rad]; its time derivative holds the Euler-angle
rates, which differ from the body angular velocity. This module converts between them, in a
vectorised form used by the Stewart platform, the mount transform and the IMU model.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "body_rates",
    "body_rates_derivative",
    "rotation_matrix",
    "rotation_matrix_batch",
]


def rotation_matrix_batch(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    r"""Return ``Rz(yaw) Ry(pitch) Rx(roll)`` for arrays of angles.

    .. math:: R = R_z(\psi) R_y(\theta) R_x(\phi)

    Args:
        roll: Roll angles [rad], any shape ``S``.
        pitch: Pitch angles [rad], shape ``S``.
        yaw: Yaw angles [rad], shape ``S``.

    Returns:
        Rotation matrices, shape ``S + (3, 3)``; column ``j`` is platform axis ``j`` in the world.
    """
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    out = np.empty(np.shape(roll) + (3, 3))
    out[..., 0, 0] = cy * cp
    out[..., 0, 1] = cy * sp * sr - sy * cr
    out[..., 0, 2] = cy * sp * cr + sy * sr
    out[..., 1, 0] = sy * cp
    out[..., 1, 1] = sy * sp * sr + cy * cr
    out[..., 1, 2] = sy * sp * cr - cy * sr
    out[..., 2, 0] = -sp
    out[..., 2, 1] = cp * sr
    out[..., 2, 2] = cp * cr
    return out


def rotation_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Return the ``(3, 3)`` rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` [-] of one orientation."""
    return rotation_matrix_batch(np.asarray(roll), np.asarray(pitch), np.asarray(yaw))


def body_rates(angles: np.ndarray, angle_rates: np.ndarray) -> np.ndarray:
    r"""Body-frame angular velocity from Z-Y-X Euler angles and their rates.

    .. math::
        \omega_b = \begin{bmatrix} \dot\phi - \dot\psi \sin\theta \\
        \dot\theta \cos\phi + \dot\psi \sin\phi \cos\theta \\
        -\dot\theta \sin\phi + \dot\psi \cos\phi \cos\theta \end{bmatrix}

    Args:
        angles: ``(..., 3)`` roll, pitch, yaw [rad].
        angle_rates: ``(..., 3)`` their time derivatives [rad/s].

    Returns:
        ``(..., 3)`` angular velocity in the platform (body) frame [rad/s].
    """
    r, p = angles[..., 0], angles[..., 1]
    dr, dp, dy = angle_rates[..., 0], angle_rates[..., 1], angle_rates[..., 2]
    cr, sr, cp, sp = np.cos(r), np.sin(r), np.cos(p), np.sin(p)
    out = np.empty(np.broadcast_shapes(angles.shape, angle_rates.shape))
    out[..., 0] = dr - dy * sp
    out[..., 1] = dp * cr + dy * sr * cp
    out[..., 2] = -dp * sr + dy * cr * cp
    return out


def body_rates_derivative(
    angles: np.ndarray, angle_rates: np.ndarray, angle_accelerations: np.ndarray
) -> np.ndarray:
    """Body-frame angular acceleration, the exact time derivative of :func:`body_rates`.

    Args:
        angles: ``(..., 3)`` roll, pitch, yaw [rad].
        angle_rates: ``(..., 3)`` first derivatives [rad/s].
        angle_accelerations: ``(..., 3)`` second derivatives [rad/s^2].

    Returns:
        ``(..., 3)`` angular acceleration in the body frame [rad/s^2].
    """
    r, p = angles[..., 0], angles[..., 1]
    dr, dp, dy = angle_rates[..., 0], angle_rates[..., 1], angle_rates[..., 2]
    ar, ap, ay = (
        angle_accelerations[..., 0],
        angle_accelerations[..., 1],
        angle_accelerations[..., 2],
    )
    cr, sr, cp, sp = np.cos(r), np.sin(r), np.cos(p), np.sin(p)
    out = np.empty(np.broadcast_shapes(angles.shape, angle_rates.shape, angle_accelerations.shape))
    out[..., 0] = ar - ay * sp - dy * cp * dp
    out[..., 1] = ap * cr - dp * sr * dr + ay * sr * cp + dy * (cr * cp * dr - sr * sp * dp)
    out[..., 2] = -ap * sr - dp * cr * dr + ay * cr * cp - dy * (sr * cp * dr + cr * sp * dp)
    return out
