"""Kinematics of the 6-DOF Stewart platform of the thesis (sec. 2.3, App. A.1-A.2).

Geometry (eq. 2.1-2.6): the six platform joints lie on a circle of radius 0.5 m at
0 / 120 / 240 deg +- 5 deg in the top-platform frame; the six base joints on a circle of
radius 1.0 m at 60 / 180 / 300 deg +- 5 deg in the base plane ``z = 0``. Leg ``n`` joins
platform joint ``P_n`` to base joint ``B_(n-1)`` (``B_6`` for ``P_1``), the pairing of the App.
A.1 code, so each leg spans the 50 deg between neighbouring joint pairs. At the neutral pose
``(0, 0, 1.0, 0, 0, 0)`` every leg is 1.268 m long.

Leg stroke (not given by the thesis, chosen here): 0.95 m to 1.60 m. The neutral length
1.268 m is 7 mm below mid-stroke (1.275 m), and pure heave of +-0.35 m needs 1.015-1.559 m,
leaving 65 mm and 41 mm of stroke for the pitch and surge that come with it.

Pose: ``(x, y, z, roll, pitch, yaw)`` [m, rad] of the top-platform frame in the world (base)
frame, ``R = Rz(yaw) Ry(pitch) Rx(roll)``. (The App. A.1 code's default ``yaw = 90 deg`` is the
identity orientation of its Denavit-Hartenberg chain, which puts ``P_1`` at 5 deg as eq. 2.1
does; here the neutral orientation is simply zero roll, pitch and yaw.) The thesis builds the
platform joints through a Denavit-Hartenberg chain (eq. 2.8-2.9, App. A.2); here they are
``p + R P_n`` directly.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import as_batch, as_scalar, as_vector, check_options
from ..errors import InvalidInputError, NotConvergedError, OutsideWorkspaceError
from .rotation import rotation_matrix_batch

__all__ = ["StewartPlatform"]

_PLATFORM_ANGLES = (0.0, 120.0, 120.0, 240.0, 240.0, 0.0)  # eq. 2.1-2.6, +offset / -offset
_PLATFORM_SIGNS = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0)
_BASE_ANGLES = (60.0, 180.0, 180.0, 300.0, 300.0, 60.0)
_BASE_SIGNS = (1.0, -1.0, 1.0, -1.0, 1.0, -1.0)
_PAIRING = (5, 0, 1, 2, 3, 4)  # leg n: platform joint n with base joint _PAIRING[n] (App. A.1)


def _circle_joints(radius: float, angles: tuple, signs: tuple, offset_deg: float) -> np.ndarray:
    phi = np.radians(np.asarray(angles) + np.asarray(signs) * offset_deg)
    return np.column_stack([radius * np.cos(phi), radius * np.sin(phi), np.zeros(6)])


class StewartPlatform:
    """A 6-6 Stewart platform with spherical/universal joints and prismatic legs.

    Args:
        platform_radius: Radius of the platform-joint circle [m].
        base_radius: Radius of the base-joint circle [m].
        platform_offset: Half the angle between the two joints of a platform pair [rad].
        base_offset: Half the angle between the two joints of a base pair [rad].
        neutral_height: Height of the platform frame above the base at the neutral pose [m].
        min_length: Shortest leg length (fully retracted) [m].
        max_length: Longest leg length (fully extended) [m].

    Attributes:
        platform_joints: ``(6, 3)`` platform joints ``P_1..P_6`` in the platform frame [m].
        base_joints: ``(6, 3)`` base joints ``B_1..B_6`` in the world frame [m].
        platform_anchors: ``(6, 3)`` the platform joint of each leg (leg order) [m].
        base_anchors: ``(6, 3)`` the base joint of each leg (leg order) [m].
        pairing: Index of the base joint of each leg.
    """

    def __init__(
        self,
        platform_radius: float = 0.5,
        base_radius: float = 1.0,
        platform_offset: float = math.radians(5.0),
        base_offset: float = math.radians(5.0),
        neutral_height: float = 1.0,
        min_length: float = 0.95,
        max_length: float = 1.60,
    ) -> None:
        self.platform_radius = as_scalar("platform_radius", platform_radius, positive=True)
        self.base_radius = as_scalar("base_radius", base_radius, positive=True)
        self.platform_offset = as_scalar("platform_offset", platform_offset, low=0.0, high=1.0)
        self.base_offset = as_scalar("base_offset", base_offset, low=0.0, high=1.0)
        self.neutral_height = as_scalar("neutral_height", neutral_height, positive=True)
        self.min_length = as_scalar("min_length", min_length, positive=True)
        self.max_length = as_scalar("max_length", max_length, positive=True)
        if self.max_length <= self.min_length:
            raise InvalidInputError(
                "max_length", f"must exceed min_length {self.min_length}, got {self.max_length}"
            )
        self.platform_joints = _circle_joints(
            self.platform_radius,
            _PLATFORM_ANGLES,
            _PLATFORM_SIGNS,
            math.degrees(self.platform_offset),
        )
        self.base_joints = _circle_joints(
            self.base_radius, _BASE_ANGLES, _BASE_SIGNS, math.degrees(self.base_offset)
        )
        self.pairing = _PAIRING
        self.platform_anchors = self.platform_joints.copy()
        self.base_anchors = self.base_joints[list(_PAIRING)].copy()
        neutral = self._lengths(self.neutral_pose[None, :])[0]
        if np.any(neutral < self.min_length) or np.any(neutral > self.max_length):
            raise InvalidInputError(
                "neutral_height",
                f"neutral leg lengths {neutral.round(4)} are outside the stroke "
                f"[{self.min_length}, {self.max_length}] m",
            )

    @classmethod
    def thesis(cls, **overrides: float) -> StewartPlatform:
        """The thesis platform (App. A.2) with the leg stroke chosen for this project.

        Args:
            **overrides: Any constructor argument, e.g. ``max_length=1.7``.

        Raises:
            UnknownOptionError: An unknown keyword.
        """
        valid = (
            "platform_radius",
            "base_radius",
            "platform_offset",
            "base_offset",
            "neutral_height",
            "min_length",
            "max_length",
        )
        check_options("StewartPlatform.thesis", overrides, valid)
        return cls(**overrides)

    def __repr__(self) -> str:
        return (
            f"StewartPlatform(platform_radius={self.platform_radius}, base_radius="
            f"{self.base_radius}, neutral_height={self.neutral_height}, stroke=[{self.min_length}, "
            f"{self.max_length}] m)"
        )

    # ------------------------------------------------------------------ geometry

    @property
    def neutral_pose(self) -> np.ndarray:
        """The neutral pose ``(0, 0, neutral_height, 0, 0, 0)`` [m, rad]."""
        return np.array([0.0, 0.0, self.neutral_height, 0.0, 0.0, 0.0])

    @property
    def neutral_lengths(self) -> np.ndarray:
        """Leg lengths at the neutral pose [m]."""
        return self._lengths(self.neutral_pose[None, :])[0]

    @property
    def stroke(self) -> float:
        """Leg stroke ``max_length - min_length`` [m]."""
        return self.max_length - self.min_length

    def _leg_vectors(self, poses: np.ndarray) -> np.ndarray:
        """``(N, 6, 3)`` base-to-platform joint vectors (unchecked)."""
        rot = rotation_matrix_batch(poses[:, 3], poses[:, 4], poses[:, 5])
        joints = np.einsum("nij,lj->nli", rot, self.platform_anchors)
        return joints + poses[:, None, :3] - self.base_anchors[None, :, :]

    def _lengths(self, poses: np.ndarray) -> np.ndarray:
        """``(N, 6)`` leg lengths, eq. 2.10, vectorised over poses (unchecked)."""
        roll, pitch, yaw = poses[:, 3], poses[:, 4], poses[:, 5]
        cr, sr = np.cos(roll), np.sin(roll)
        cp, sp = np.cos(pitch), np.sin(pitch)
        cy, sy = np.cos(yaw), np.sin(yaw)
        # the platform joints have z = 0, so only the first two columns of R enter
        r00, r10, r20 = cy * cp, sy * cp, -sp
        r01 = cy * sp * sr - sy * cr
        r11 = sy * sp * sr + cy * cr
        r21 = cp * sr
        ax, ay = self.platform_anchors[:, 0], self.platform_anchors[:, 1]
        bx, by = self.base_anchors[:, 0], self.base_anchors[:, 1]
        lx = np.multiply.outer(r00, ax)
        lx += np.multiply.outer(r01, ay)
        lx += poses[:, 0:1] - bx
        ly = np.multiply.outer(r10, ax)
        ly += np.multiply.outer(r11, ay)
        ly += poses[:, 1:2] - by
        lz = np.multiply.outer(r20, ax)
        lz += np.multiply.outer(r21, ay)
        lz += poses[:, 2:3]
        lx *= lx
        ly *= ly
        lz *= lz
        lx += ly
        lx += lz
        return np.sqrt(lx, out=lx)

    def _check_lengths(self, lengths: np.ndarray, poses: np.ndarray, name: str) -> None:
        low = lengths < self.min_length
        high = lengths > self.max_length
        if low.any() or high.any():
            row, leg = np.argwhere(low | high)[0]
            value = lengths[row, leg]
            side = (
                f"< min {self.min_length}"
                if value < self.min_length
                else f"> max {self.max_length}"
            )
            raise OutsideWorkspaceError(
                poses[row],
                f"{name}[{row}]: leg {leg + 1} length {value:.6f} m {side} m",
            )

    # ------------------------------------------------------------------ inverse kinematics

    def inverse(self, pose: object, check: bool = True) -> np.ndarray:
        r"""Leg lengths of one pose (eq. 2.10).

        .. math:: L_n = \lVert p + R P_n - B_n \rVert

        Args:
            pose: ``(6,)`` pose (x, y, z, roll, pitch, yaw) [m, rad].
            check: Raise when a leg is outside its stroke.

        Returns:
            ``(6,)`` leg lengths [m].

        Raises:
            InvalidInputError: Wrong shape or non-finite entries.
            OutsideWorkspaceError: ``check`` and a leg outside ``[min_length, max_length]``.
        """
        poses = as_vector("pose", pose, 6)[None, :]
        lengths = self._lengths(poses)
        if check:
            self._check_lengths(lengths, poses, "pose")
        return lengths[0]

    def inverse_batch(self, poses: object, check: bool = True) -> np.ndarray:
        """Leg lengths of ``(N, 6)`` poses, vectorised (eq. 2.10).

        Args:
            poses: ``(N, 6)`` poses [m, rad].
            check: Raise when any leg of any pose is outside its stroke.

        Returns:
            ``(N, 6)`` leg lengths [m].

        Raises:
            InvalidInputError: Wrong shape or non-finite entries.
            OutsideWorkspaceError: ``check`` and some leg outside its stroke.
        """
        array = as_batch("poses", poses, 6)
        lengths = self._lengths(array)
        if check:
            self._check_lengths(lengths, array, "poses")
        return lengths

    def leg_vectors(self, pose: object) -> np.ndarray:
        """``(6, 3)`` vectors from each base joint to its platform joint, in the world [m]."""
        return self._leg_vectors(as_vector("pose", pose, 6)[None, :])[0]

    def joint_positions(self, pose: object) -> tuple[np.ndarray, np.ndarray]:
        """World positions of the joints of each leg.

        Returns:
            ``(platform (6, 3), base (6, 3))`` [m], in leg order.
        """
        array = as_vector("pose", pose, 6)[None, :]
        legs = self._leg_vectors(array)[0]
        return legs + self.base_anchors, self.base_anchors.copy()

    def leg_angles(self, pose: object) -> tuple[np.ndarray, np.ndarray]:
        r"""Leg directions (eq. 2.12-2.13).

        .. math:: \varphi_n = \operatorname{atan2}(P_y - B_y, P_x - B_x), \qquad
                  \psi_n = \arccos\frac{P_z - B_z}{L_n}

        (``atan2`` replaces the thesis' ``tan^-1`` so the azimuth has the right quadrant.)

        Returns:
            ``(azimuth (6,), inclination from vertical (6,))`` [rad].
        """
        legs = self.leg_vectors(pose)
        length = np.linalg.norm(legs, axis=1)
        return np.arctan2(legs[:, 1], legs[:, 0]), np.arccos(np.clip(legs[:, 2] / length, -1, 1))

    def jacobian_batch(self, poses: object) -> np.ndarray:
        r"""Analytic IK Jacobians ``dL / dpose`` of ``(N, 6)`` poses.

        .. math:: \frac{\partial L_n}{\partial p} = u_n^T, \qquad
                  \frac{\partial L_n}{\partial \eta_k} = u_n^T \frac{\partial R}{\partial
                  \eta_k} P_n, \qquad u_n = \frac{p + R P_n - B_n}{L_n}

        Returns:
            ``(N, 6, 6)``: row = leg, column = pose coordinate (x, y, z, roll, pitch, yaw).
        """
        array = as_batch("poses", poses, 6)
        return self._jacobian(array)

    def _jacobian(self, poses: np.ndarray) -> np.ndarray:
        # the platform joints have z = 0, so only the first two columns c0, c1 of R and of its
        # derivatives enter: dR/droll = R [e_x]x (c0 -> 0, c1 -> c2), dR/dyaw = [e_z]x R, and
        # dR/dpitch = Rz dRy/dpitch Rx
        roll, pitch, yaw = poses[:, 3:4], poses[:, 4:5], poses[:, 5:6]
        cr, sr = np.cos(roll), np.sin(roll)
        cp, sp = np.cos(pitch), np.sin(pitch)
        cy, sy = np.cos(yaw), np.sin(yaw)
        ax, ay = self.platform_anchors[:, 0], self.platform_anchors[:, 1]
        c0 = (cy * cp, sy * cp, -sp)
        c1 = (cy * sp * sr - sy * cr, sy * sp * sr + cy * cr, cp * sr)
        c2 = (cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr)
        leg = [
            c0[i] * ax + c1[i] * ay + (poses[:, i : i + 1] - self.base_anchors[:, i])
            for i in range(3)
        ]
        length = np.sqrt(leg[0] ** 2 + leg[1] ** 2 + leg[2] ** 2)
        u = [component / length for component in leg]
        d_roll = [c2[i] * ay for i in range(3)]
        d_pitch = [
            -cy * sp * ax + cy * cp * sr * ay,
            -sy * sp * ax + sy * cp * sr * ay,
            -cp * ax - sp * sr * ay,
        ]
        moved = [c0[i] * ax + c1[i] * ay for i in range(2)]
        d_yaw = [-moved[1], moved[0]]
        out = np.empty((poses.shape[0], 6, 6))
        out[:, :, 0], out[:, :, 1], out[:, :, 2] = u
        out[:, :, 3] = u[0] * d_roll[0] + u[1] * d_roll[1] + u[2] * d_roll[2]
        out[:, :, 4] = u[0] * d_pitch[0] + u[1] * d_pitch[1] + u[2] * d_pitch[2]
        out[:, :, 5] = u[0] * d_yaw[0] + u[1] * d_yaw[1]
        return out

    def jacobian(self, pose: object) -> np.ndarray:
        """``(6, 6)`` analytic IK Jacobian ``dL / dpose`` of one pose (:meth:`jacobian_batch`)."""
        return self._jacobian(as_vector("pose", pose, 6)[None, :])[0]

    def leg_rates(self, pose: object, pose_rate: object) -> np.ndarray:
        """Leg velocities ``dL/dt = J(pose) d(pose)/dt`` [m/s].

        Args:
            pose: ``(6,)`` or ``(N, 6)`` poses [m, rad].
            pose_rate: Same shape: time derivative of the pose vector [m/s, rad/s].

        Returns:
            ``(6,)`` or ``(N, 6)`` leg rates [m/s].
        """
        if np.ndim(pose) == 1:
            jac = self.jacobian(pose)
            return jac @ as_vector("pose_rate", pose_rate, 6)
        jac = self.jacobian_batch(pose)
        rates = as_batch("pose_rate", pose_rate, 6)
        if rates.shape != (jac.shape[0], 6):
            raise InvalidInputError(
                "pose_rate", f"expected shape {(jac.shape[0], 6)}, got {rates.shape}"
            )
        return np.einsum("nij,nj->ni", jac, rates)

    # ------------------------------------------------------------------ workspace

    def stroke_usage(self, poses: object) -> np.ndarray:
        """Normalised leg position ``(L - mid) / (stroke / 2)``: within [-1, 1] inside the stroke.

        Args:
            poses: ``(6,)`` or ``(N, 6)`` poses.

        Returns:
            ``(6,)`` or ``(N, 6)`` [-].
        """
        single = np.ndim(poses) == 1
        array = as_vector("pose", poses, 6)[None, :] if single else as_batch("poses", poses, 6)
        mid = 0.5 * (self.min_length + self.max_length)
        usage = (self._lengths(array) - mid) / (0.5 * self.stroke)
        return usage[0] if single else usage

    def in_workspace(self, poses: object, margin: float = 0.0) -> bool | np.ndarray:
        """Whether every leg is inside its stroke shrunk by ``margin`` [m] at both ends.

        Returns:
            A bool for one ``(6,)`` pose, a ``(N,)`` bool array for ``(N, 6)`` poses.
        """
        margin = as_scalar("margin", margin, nonnegative=True)
        single = np.ndim(poses) == 1
        array = as_vector("pose", poses, 6)[None, :] if single else as_batch("poses", poses, 6)
        lengths = self._lengths(array)
        inside = np.all(
            (lengths >= self.min_length + margin) & (lengths <= self.max_length - margin), axis=1
        )
        return bool(inside[0]) if single else inside

    def check_workspace(self, poses: object) -> None:
        """Raise :class:`OutsideWorkspaceError` naming the first leg outside its stroke.

        Args:
            poses: ``(6,)`` or ``(N, 6)`` poses.
        """
        if np.ndim(poses) == 1:
            self.inverse(poses, check=True)
        else:
            self.inverse_batch(poses, check=True)

    # ------------------------------------------------------------------ forward kinematics

    def forward(
        self,
        lengths: object,
        guess: object = None,
        tol: float = 1e-12,
        max_iterations: int = 50,
    ) -> np.ndarray:
        """Pose from leg lengths by Newton-Raphson with the analytic IK Jacobian.

        .. math:: x_{k+1} = x_k - J(x_k)^{-1} (L(x_k) - L^*)

        Args:
            lengths: ``(6,)`` leg lengths [m], inside the stroke.
            guess: ``(6,)`` starting pose; the neutral pose by default.
            tol: Convergence tolerance on the largest leg-length residual [m].
            max_iterations: Iteration limit.

        Returns:
            ``(6,)`` pose [m, rad].

        Raises:
            InvalidInputError: Wrong shape or non-finite lengths or guess.
            OutsideWorkspaceError: A length outside the stroke.
            NotConvergedError: No convergence (carries the residual and the last iterate).
        """
        target = as_vector("lengths", lengths, 6)
        tol = as_scalar("tol", tol, positive=True)
        out_of_stroke = (target < self.min_length) | (target > self.max_length)
        if out_of_stroke.any():
            leg = int(np.flatnonzero(out_of_stroke)[0])
            raise OutsideWorkspaceError(
                target,
                f"leg {leg + 1} length {target[leg]:.6f} m outside the stroke "
                f"[{self.min_length}, {self.max_length}] m",
            )
        x = self.neutral_pose if guess is None else as_vector("guess", guess, 6).copy()
        residual = np.inf
        for iteration in range(int(max_iterations) + 1):
            error = self._lengths(x[None, :])[0] - target
            residual = float(np.max(np.abs(error)))
            if residual <= tol:
                return x
            if iteration == max_iterations:
                break
            jac = self._jacobian(x[None, :])[0]
            try:
                step = np.linalg.solve(jac, error)
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(step)):
                break
            x = x - step
        raise NotConvergedError("Stewart forward kinematics", residual, iteration, x)

    def forward_batch(
        self,
        lengths: object,
        guess: object = None,
        tol: float = 1e-12,
        max_iterations: int = 50,
    ) -> np.ndarray:
        """Poses from ``(N, 6)`` leg lengths: :meth:`forward`'s Newton iteration, vectorised.

        Every row iterates from its own guess until its largest leg-length residual is below
        ``tol``; converged rows stop (the result of a row does not depend on the others).

        Args:
            lengths: ``(N, 6)`` leg lengths [m], inside the stroke.
            guess: ``(6,)`` or ``(N, 6)`` starting poses; the neutral pose by default.
            tol: Convergence tolerance on the largest leg-length residual [m].
            max_iterations: Iteration limit.

        Returns:
            ``(N, 6)`` poses [m, rad].

        Raises:
            InvalidInputError: Wrong shapes or non-finite lengths or guesses.
            OutsideWorkspaceError: A length outside the stroke.
            NotConvergedError: Some row did not converge (carries the worst residual and its
                last iterate).
        """
        target = as_batch("lengths", lengths, 6)
        tol = as_scalar("tol", tol, positive=True)
        out_of_stroke = (target < self.min_length) | (target > self.max_length)
        if out_of_stroke.any():
            row, leg = np.argwhere(out_of_stroke)[0]
            raise OutsideWorkspaceError(
                target[row],
                f"lengths[{row}]: leg {leg + 1} length {target[row, leg]:.6f} m outside the "
                f"stroke [{self.min_length}, {self.max_length}] m",
            )
        count = target.shape[0]
        if guess is None:
            x = np.tile(self.neutral_pose, (count, 1))
        elif np.ndim(guess) == 1:
            x = np.tile(as_vector("guess", guess, 6), (count, 1))
        else:
            x = as_batch("guess", guess, 6).copy()
            if x.shape[0] != count:
                raise InvalidInputError("guess", f"expected shape ({count}, 6), got {x.shape}")
        active = np.arange(count)
        residual = np.zeros(count)
        for iteration in range(int(max_iterations) + 1):
            error = self._lengths(x[active]) - target[active]
            residual[active] = np.max(np.abs(error), axis=1)
            keep = residual[active] > tol
            active, error = active[keep], error[keep]
            if active.size == 0:
                return x
            if iteration == max_iterations:
                break
            jac = self._jacobian(x[active])
            try:
                step = np.linalg.solve(jac, error[:, :, None])[:, :, 0]
            except np.linalg.LinAlgError:  # some row singular: find it, then give up
                step = np.stack([_solve_or_nan(j, e) for j, e in zip(jac, error, strict=True)])
            if not np.all(np.isfinite(step)):
                bad = ~np.all(np.isfinite(step), axis=1)
                residual[active[bad]] = np.inf
                break
            x[active] -= step
        worst = int(active[np.argmax(residual[active])]) if active.size else 0
        raise NotConvergedError(
            "Stewart forward kinematics (batch)", float(residual[worst]), iteration, x[worst]
        )


def _solve_or_nan(matrix: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.solve(matrix, rhs)
    except np.linalg.LinAlgError:
        return np.full(rhs.shape, np.nan)
