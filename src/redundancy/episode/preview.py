"""Targets of an episode in the arm frame: now, and previewed over an MPC's horizon.

The reference is given in the world (the trajectory mapped through the arm mount at the
neutral pose); the controller gets it in the arm frame through the pose it believes, with its
rate (:meth:`redundancy.motion.ArmMount.world_to_arm_velocity`). An MPC also gets the targets
at ``t + dt .. t + H dt``, through one of three base previews:

* ``"mpc"``: the sensing source's forecast (:attr:`SensedBase.forecast`: for an IMU, the
  motion reference unit's heave, surge and pitch forecasts with the other axes held; for the
  platform encoders, AR predictions of the same axes; for the oracle, the true future);
* ``"mpc-nopred"``: the sensed pose held over the horizon, at rest;
* ``"mpc-oracle"``: the true future motion, whatever the sensing (the current target still
  goes through the sensed pose).

All previews of an episode are computed at once, as ``(N, H, 2)`` tables, before the loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError
from ..motion import ArmMount
from ..trajectories import Trajectory
from .base_motion import BaseTruth
from .sensing import SensedBase
from .sensing.oracle import true_future
from .sensing.sensed import held_forecast

__all__ = ["PREVIEW_SOURCES", "Targets", "episode_targets"]

PREVIEW_SOURCES: tuple[str, ...] = ("mpc", "mpc-nopred", "mpc-oracle")
"""Base previews, named after the MPC variant that uses each."""


@dataclass(frozen=True)
class Targets:
    """What the controller is asked to track, on the control grid.

    Attributes:
        reference_world: World-frame reference ``p*_world(t_k)`` ``(N, 3)`` [m].
        target: Arm-frame target through the sensed pose ``(N, 2)`` [m].
        target_velocity: Its rate ``(N, 2)`` [m/s].
        preview: Arm-frame targets at ``t_k + dt .. t_k + H dt``, ``(N, H, 2)`` [m], or
            ``None`` without a horizon.
        preview_velocity: Their rates ``(N, H, 2)`` [m/s], or ``None``.
    """

    reference_world: np.ndarray
    target: np.ndarray
    target_velocity: np.ndarray
    preview: np.ndarray | None
    preview_velocity: np.ndarray | None


def _world_reference(
    path: Trajectory, times: np.ndarray, neutral: np.ndarray, mount: ArmMount
) -> tuple[np.ndarray, np.ndarray]:
    """World-frame reference point and velocity at ``times`` (the path at the neutral pose)."""
    ref = path.sample(times)
    # One pose for every sample: the mount broadcasts it (one rotation, not one per sample).
    position = np.asarray(mount.arm_to_world(neutral, ref.position))
    velocity = np.asarray(mount.arm_to_world(neutral, ref.velocity)) - np.asarray(
        mount.arm_to_world(neutral, np.zeros((times.shape[0], 2)))
    )
    return position, velocity


def _preview_poses(
    source: str, truth: BaseTruth, sensed: SensedBase, horizon: int
) -> tuple[np.ndarray, np.ndarray]:
    """Base poses and rates ``(N, H, 6)`` the preview of ``source`` assumes."""
    n = truth.pose.shape[0]
    if truth.still:
        return np.broadcast_to(truth.neutral, (n, horizon, 6)), np.zeros((n, horizon, 6))
    if source == "mpc-oracle":
        return true_future(truth, horizon)
    if source == "mpc":
        if sensed.horizon < horizon:
            raise InvalidInputError(
                "horizon", f"the sensing forecast has {sensed.horizon} steps, {horizon} wanted"
            )
        return sensed.forecast[:, :horizon], sensed.forecast_rate[:, :horizon]
    return held_forecast(sensed.pose, horizon)


def episode_targets(
    path: Trajectory,
    time: np.ndarray,
    truth: BaseTruth,
    sensed: SensedBase,
    mount: ArmMount,
    *,
    horizon: int = 0,
    preview: str = "mpc",
) -> Targets:
    """The targets of an episode, and its preview over ``horizon`` steps.

    Args:
        path: The trajectory (arm frame at the neutral pose).
        time: Control instants ``(N,)`` [s], every ``truth.dt``.
        truth: True base motion (the oracle preview and the neutral pose).
        sensed: Sensed base motion.
        mount: The arm mount.
        horizon: Preview steps (0: none).
        preview: One of :data:`PREVIEW_SOURCES`.
    """
    neutral = truth.neutral
    n, dt = time.shape[0], truth.dt
    if n > 1 and np.max(np.abs(np.diff(time) - dt)) > 1e-9 * dt:
        raise InvalidInputError("time", f"expected control instants every {dt} s")
    # The world reference on the control grid extended by the horizon: the preview's instants
    # t_k + j dt are its samples k + j, so the path is evaluated once per instant.
    grid = time[0] + dt * np.arange(n + max(horizon, 0))
    grid_world, grid_velocity = _world_reference(path, grid, neutral, mount)
    ref_world, vel_world = grid_world[:n], grid_velocity[:n]
    target, target_velocity = (
        np.asarray(a)
        for a in mount.world_to_arm_motion(sensed.pose, sensed.rate, ref_world, vel_world)
    )
    if horizon <= 0:
        return Targets(ref_world, target, target_velocity, None, None)
    ahead = (np.arange(n)[:, None] + np.arange(1, horizon + 1)[None, :]).ravel()
    poses, rates = _preview_poses(preview, truth, sensed, horizon)
    poses, rates = poses.reshape(-1, 6), rates.reshape(-1, 6)
    preview_target, preview_velocity = (
        np.asarray(a)
        for a in mount.world_to_arm_motion(poses, rates, grid_world[ahead], grid_velocity[ahead])
    )
    return Targets(
        ref_world,
        target,
        target_velocity,
        preview_target.reshape(n, horizon, 2),
        preview_velocity.reshape(n, horizon, 2),
    )
