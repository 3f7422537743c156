r"""The arm's base frame on the top platform, and transforms between it and the world.

The arm base sits at ``offset`` in the top-platform frame. The arm moves in the platform's x-z
plane: the arm's X axis is the platform x axis and its Y axis the platform z axis, so an
arm-frame point ``(X, Y)`` is the platform-frame point ``offset + (X, 0, Y)``. With the
platform pose ``(p, R)``:

.. math::
    p_w = p + R (o + X e_x + Y e_z), \qquad
    (X, s, Y) = R^T (p_w - p) - o

where ``s`` is the out-of-plane (platform y) part a planar arm cannot reach. Along the motion,
with the body angular velocity ``omega`` (from the Euler-angle rates),

.. math:: \frac{d}{dt} R^T (p_w - p) = -\omega \times R^T (p_w - p) + R^T (v_w - \dot p)
"""

from __future__ import annotations

import numpy as np

from .._validation import as_batch, as_vector
from ..errors import InvalidInputError
from .rotation import body_rates, rotation_matrix_batch

__all__ = ["ArmMount"]


def _rows(name: str, value: object, width: int) -> tuple[np.ndarray, bool]:
    """``(N, width)`` array and whether the input was a single row."""
    if np.ndim(value) == 1:
        return as_vector(name, value, width)[None, :], True
    return as_batch(name, value, width), False


def _broadcast(*arrays: tuple[np.ndarray, bool], names: tuple[str, ...]) -> tuple[list, bool]:
    single = all(flag for _, flag in arrays)
    sizes = {a.shape[0] for a, flag in arrays if not flag}
    if len(sizes) > 1:
        shapes = ", ".join(f"{n} {a.shape}" for n, (a, _) in zip(names, arrays, strict=True))
        raise InvalidInputError(names[0], f"batch sizes differ: {shapes}")
    return [a for a, _ in arrays], single


class ArmMount:
    """Placement of the arm base on the top platform.

    Args:
        offset: ``(3,)`` arm-base origin in the top-platform frame [m].
    """

    def __init__(self, offset: object = (0.0, 0.0, 0.0)) -> None:
        self.offset = as_vector("offset", offset, 3).copy()

    def __repr__(self) -> str:
        return f"ArmMount(offset={self.offset.tolist()})"

    @staticmethod
    def _rotation(poses: np.ndarray) -> np.ndarray:
        return rotation_matrix_batch(poses[:, 3], poses[:, 4], poses[:, 5])

    def base_origin(self, pose: object) -> np.ndarray:
        """World position of the arm-base origin ``p + R offset`` [m], ``(3,)`` or ``(N, 3)``."""
        poses, single = _rows("pose", pose, 6)
        out = poses[:, :3] + self._rotation(poses) @ self.offset
        return out[0] if single else out

    def arm_to_world(self, pose: object, p_arm: object) -> np.ndarray:
        """World point of an arm-frame point.

        Args:
            pose: ``(6,)`` or ``(N, 6)`` platform pose [m, rad].
            p_arm: ``(2,)`` or ``(N, 2)`` arm-frame point (X, Y) [m].

        Returns:
            ``(3,)`` or ``(N, 3)`` world point [m].
        """
        (poses, points), single = _broadcast(
            _rows("pose", pose, 6), _rows("p_arm", p_arm, 2), names=("pose", "p_arm")
        )
        local = np.empty((points.shape[0], 3))
        local[:, 0] = points[:, 0] + self.offset[0]
        local[:, 1] = self.offset[1]
        local[:, 2] = points[:, 1] + self.offset[2]
        out = poses[:, :3] + np.einsum("nij,nj->ni", self._rotation(poses), local)
        return out[0] if single else out

    def _local(self, pose: object, p_world: object) -> tuple[np.ndarray, bool]:
        (poses, points), single = _broadcast(
            _rows("pose", pose, 6), _rows("p_world", p_world, 3), names=("pose", "p_world")
        )
        local = np.einsum("nji,nj->ni", self._rotation(poses), points - poses[:, :3]) - self.offset
        return local, single

    def world_to_arm(self, pose: object, p_world: object) -> np.ndarray:
        """Arm-frame (X, Y) of a world point; the out-of-plane part is dropped.

        Args:
            pose: ``(6,)`` or ``(N, 6)`` platform pose [m, rad].
            p_world: ``(3,)`` or ``(N, 3)`` world point [m].

        Returns:
            ``(2,)`` or ``(N, 2)`` [m].
        """
        local, single = self._local(pose, p_world)
        out = local[:, [0, 2]]
        return out[0] if single else out

    def out_of_plane(self, pose: object, p_world: object) -> float | np.ndarray:
        """Distance of a world point from the arm's plane along the platform y axis [m]."""
        local, single = self._local(pose, p_world)
        return float(local[0, 1]) if single else local[:, 1]

    def world_to_arm_velocity(
        self, pose: object, pose_rate: object, p_world: object, v_world: object
    ) -> np.ndarray:
        """Rate of change of :meth:`world_to_arm` for a world point moving at ``v_world``.

        Args:
            pose: ``(6,)`` or ``(N, 6)`` platform pose [m, rad].
            pose_rate: Same shape: time derivative of the pose vector [m/s, rad/s].
            p_world: ``(3,)`` or ``(N, 3)`` world point [m].
            v_world: ``(3,)`` or ``(N, 3)`` its world velocity [m/s].

        Returns:
            ``(2,)`` or ``(N, 2)`` arm-frame velocity (dX/dt, dY/dt) [m/s].
        """
        return self.world_to_arm_motion(pose, pose_rate, p_world, v_world)[1]

    def world_to_arm_motion(
        self, pose: object, pose_rate: object, p_world: object, v_world: object
    ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`world_to_arm` and :meth:`world_to_arm_velocity` together, one rotation each.

        Args:
            pose: ``(6,)`` or ``(N, 6)`` platform pose [m, rad].
            pose_rate: Same shape: time derivative of the pose vector [m/s, rad/s].
            p_world: ``(3,)`` or ``(N, 3)`` world point [m].
            v_world: ``(3,)`` or ``(N, 3)`` its world velocity [m/s].

        Returns:
            The arm-frame point and its velocity, each ``(2,)`` or ``(N, 2)`` [m, m/s].
        """
        (poses, rates, points, velocities), single = _broadcast(
            _rows("pose", pose, 6),
            _rows("pose_rate", pose_rate, 6),
            _rows("p_world", p_world, 3),
            _rows("v_world", v_world, 3),
            names=("pose", "pose_rate", "p_world", "v_world"),
        )
        n = max(poses.shape[0], rates.shape[0], points.shape[0], velocities.shape[0])
        poses, rates = np.broadcast_to(poses, (n, 6)), np.broadcast_to(rates, (n, 6))
        rot = self._rotation(poses)
        omega = body_rates(poses[:, 3:], rates[:, 3:])
        relative = np.einsum("nji,nj->ni", rot, points - poses[:, :3])
        rate = np.einsum("nji,nj->ni", rot, velocities - rates[:, :3]) - np.cross(omega, relative)
        position = (relative - self.offset)[:, [0, 2]]
        velocity = rate[:, [0, 2]]
        return (position[0], velocity[0]) if single else (position, velocity)

    def arm_to_world_velocity(
        self, pose: object, pose_rate: object, p_arm: object, v_arm: object
    ) -> np.ndarray:
        r"""World velocity of a point moving at ``v_arm`` in the arm frame.

        .. math:: v_w = \dot p + R (\omega \times r + \dot r), \quad r = o + X e_x + Y e_z

        Args:
            pose: ``(6,)`` or ``(N, 6)`` platform pose [m, rad].
            pose_rate: Same shape: time derivative of the pose vector [m/s, rad/s].
            p_arm: ``(2,)`` or ``(N, 2)`` arm-frame point [m].
            v_arm: ``(2,)`` or ``(N, 2)`` its arm-frame velocity [m/s].

        Returns:
            ``(3,)`` or ``(N, 3)`` world velocity [m/s].
        """
        (poses, rates, points, velocities), single = _broadcast(
            _rows("pose", pose, 6),
            _rows("pose_rate", pose_rate, 6),
            _rows("p_arm", p_arm, 2),
            _rows("v_arm", v_arm, 2),
            names=("pose", "pose_rate", "p_arm", "v_arm"),
        )
        n = max(poses.shape[0], rates.shape[0], points.shape[0], velocities.shape[0])
        poses, rates = np.broadcast_to(poses, (n, 6)), np.broadcast_to(rates, (n, 6))
        local = np.zeros((n, 3)) + self.offset
        local[:, 0] += points[:, 0]
        local[:, 2] += points[:, 1]
        local_rate = np.zeros((n, 3))
        local_rate[:, 0] = velocities[:, 0]
        local_rate[:, 2] = velocities[:, 1]
        omega = body_rates(poses[:, 3:], rates[:, 3:])
        moving = np.cross(omega, local) + local_rate
        out = rates[:, :3] + np.einsum("nij,nj->ni", self._rotation(poses), moving)
        return out[0] if single else out
