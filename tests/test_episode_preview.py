"""The episode's targets and MPC previews against the path and the poses, sample by sample."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy.episode import Scenario
from redundancy.episode.base_motion import true_base_motion
from redundancy.episode.loop import MOUNT_OFFSET
from redundancy.episode.preview import episode_targets
from redundancy.episode.sensing import sense_base
from redundancy.errors import InvalidInputError
from redundancy.motion import ArmMount
from redundancy.trajectories import make_trajectory


def _episode(horizon):
    scenario = Scenario(
        method="mpc", controller="mpc", trajectory="circle", sea_state="moderate",
        duration=2.0, settle=0.5, warmup=10.0,  # the estimators need not converge here
    )
    n, dt = scenario.steps, scenario.dt
    truth = true_base_motion(scenario.sea_state, scenario.seed, dt, n, scenario.warmup)
    sensed = sense_base(truth, scenario, horizon=horizon)
    path = make_trajectory("circle", "nominal")
    return path, np.arange(n) * dt, truth, sensed


def test_the_oracle_preview_is_the_path_seen_through_the_true_future_poses():
    horizon = 20
    path, time, truth, sensed = _episode(horizon)
    mount = ArmMount(offset=MOUNT_OFFSET)
    targets = episode_targets(
        path, time, truth, sensed, mount, horizon=horizon, preview="mpc-oracle"
    )
    dt, neutral = truth.dt, truth.neutral
    for k in (0, 37, 150):
        for j in (0, 9, horizon - 1):
            at = time[k] + (j + 1) * dt
            sample = path.sample(np.array([at]))
            world = mount.arm_to_world(neutral, sample.position[0])
            pose = truth.pose[k + j + 1]
            np.testing.assert_allclose(
                targets.preview[k, j], mount.world_to_arm(pose, world), atol=1e-12
            )
    np.testing.assert_allclose(
        targets.target, mount.world_to_arm(sensed.pose, targets.reference_world), atol=1e-15
    )


def test_targets_need_evenly_spaced_control_instants():
    path, time, truth, sensed = _episode(0)
    time = time.copy()
    time[5] += 0.3 * truth.dt
    with pytest.raises(InvalidInputError, match="time"):
        episode_targets(path, time, truth, sensed, ArmMount(offset=MOUNT_OFFSET))
