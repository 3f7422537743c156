import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from redundancy.errors import InvalidInputError
from redundancy.motion import ArmMount, platform_motion

MOUNT = ArmMount((0.1, -0.05, 0.2))
RNG = np.random.default_rng(4)
POSES = np.array([0, 0, 1, 0, 0, 0]) + RNG.uniform(-1, 1, (20, 6)) * [0.1, 0.1, 0.2, 0.2, 0.2, 0.5]
POINTS = RNG.uniform([0.5, 0.3], [1.8, 1.6], (20, 2))


def test_neutral_transform_by_hand():
    mount = ArmMount((0.1, 0.0, 0.2))
    pose = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(mount.arm_to_world(pose, [1.0, 0.5]), [1.1, 0.0, 1.7])
    # yawed 90 deg: the arm's X axis points along world y
    yawed = np.array([0.0, 0.0, 1.0, 0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(mount.arm_to_world(yawed, [1.0, 0.5]), [0.0, 1.1, 1.7], atol=1e-15)
    np.testing.assert_allclose(mount.base_origin(pose), [0.1, 0.0, 1.2])


def test_against_scipy_rotation():
    for pose, point in zip(POSES, POINTS, strict=True):
        rot = Rotation.from_euler("ZYX", pose[[5, 4, 3]]).as_matrix()
        local = MOUNT.offset + [point[0], 0.0, point[1]]
        np.testing.assert_allclose(
            MOUNT.arm_to_world(pose, point), pose[:3] + rot @ local, atol=1e-14
        )


def test_roundtrip_and_out_of_plane():
    world = MOUNT.arm_to_world(POSES, POINTS)
    np.testing.assert_allclose(MOUNT.world_to_arm(POSES, world), POINTS, atol=1e-13)
    np.testing.assert_allclose(MOUNT.out_of_plane(POSES, world), 0.0, atol=1e-13)
    # a point displaced along the platform y axis is out of plane by that amount
    rot = Rotation.from_euler("ZYX", POSES[0, [5, 4, 3]]).as_matrix()
    shifted = world[0] + 0.07 * rot[:, 1]
    assert MOUNT.out_of_plane(POSES[0], shifted) == pytest.approx(0.07)
    np.testing.assert_allclose(MOUNT.world_to_arm(POSES[0], shifted), POINTS[0], atol=1e-13)


def test_broadcasting_single_pose_with_many_points():
    batch = MOUNT.arm_to_world(POSES[0], POINTS)
    np.testing.assert_allclose(batch, [MOUNT.arm_to_world(POSES[0], p) for p in POINTS])
    assert MOUNT.world_to_arm(POSES, batch[0]).shape == (20, 2)
    with pytest.raises(InvalidInputError):
        MOUNT.arm_to_world(POSES, POINTS[:5])


def test_velocities_against_finite_differences():
    motion = platform_motion("rough", seed=3)
    t = np.array([3.0, 17.2, 40.9])
    h = 1e-5
    target = lambda tt: np.column_stack([0.3 * np.sin(tt), 0.1 * tt, 1.5 + 0.2 * np.cos(tt)])  # noqa: E731
    target_v = lambda tt: np.column_stack([0.3 * np.cos(tt), 0.1 + 0 * tt, -0.2 * np.sin(tt)])  # noqa: E731
    s = motion.sample(t)
    fd = (
        MOUNT.world_to_arm(motion.sample(t + h).pose, target(t + h))
        - MOUNT.world_to_arm(motion.sample(t - h).pose, target(t - h))
    ) / (2 * h)
    np.testing.assert_allclose(
        MOUNT.world_to_arm_velocity(s.pose, s.velocity, target(t), target_v(t)), fd, atol=1e-8
    )
    arm_p = lambda tt: np.column_stack([1.0 + 0.1 * tt, 0.9 - 0.2 * np.sin(tt)])  # noqa: E731
    arm_v = lambda tt: np.column_stack([0.1 + 0 * tt, -0.2 * np.cos(tt)])  # noqa: E731
    fd = (
        MOUNT.arm_to_world(motion.sample(t + h).pose, arm_p(t + h))
        - MOUNT.arm_to_world(motion.sample(t - h).pose, arm_p(t - h))
    ) / (2 * h)
    np.testing.assert_allclose(
        MOUNT.arm_to_world_velocity(s.pose, s.velocity, arm_p(t), arm_v(t)), fd, atol=1e-8
    )
    single = MOUNT.world_to_arm_velocity(s.pose[0], s.velocity[0], target(t)[0], target_v(t)[0])
    assert single.shape == (2,)
    position, velocity = MOUNT.world_to_arm_motion(s.pose, s.velocity, target(t), target_v(t))
    np.testing.assert_array_equal(position, MOUNT.world_to_arm(s.pose, target(t)))
    np.testing.assert_array_equal(
        velocity, MOUNT.world_to_arm_velocity(s.pose, s.velocity, target(t), target_v(t))
    )


def test_world_fixed_point_seen_from_a_heaving_arm():
    # pure heave: a fixed world point moves down in the arm frame at the heave rate
    pose = np.array([0, 0, 1.1, 0, 0, 0.0])
    rate = np.array([0, 0, 0.3, 0, 0, 0.0])
    np.testing.assert_allclose(
        MOUNT.world_to_arm_velocity(pose, rate, [1.0, 0.0, 2.0], [0, 0, 0]), [0.0, -0.3], atol=1e-15
    )


@pytest.mark.parametrize(
    "call",
    [
        lambda: ArmMount((0.0, 0.0)),
        lambda: MOUNT.arm_to_world(np.zeros(5), [1.0, 1.0]),
        lambda: MOUNT.arm_to_world(np.zeros(6), [1.0, np.nan]),
        lambda: MOUNT.world_to_arm(np.zeros(6), [1.0, 1.0]),
        lambda: MOUNT.world_to_arm(np.zeros((2, 6)), np.zeros((2, 2))),
    ],
)
def test_bad_shapes(call):
    with pytest.raises(InvalidInputError):
        call()


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6),
    st.lists(st.floats(-2.0, 2.0), min_size=2, max_size=2),
    st.lists(st.floats(-0.5, 0.5), min_size=3, max_size=3),
)
def test_roundtrip_property(pose, point, offset):
    mount = ArmMount(offset)
    pose = np.asarray(pose) + [0, 0, 1, 0, 0, 0]
    world = mount.arm_to_world(pose, point)
    np.testing.assert_allclose(mount.world_to_arm(pose, world), point, atol=1e-12)
    assert abs(mount.out_of_plane(pose, world)) < 1e-12
    # distances between arm-frame points are preserved in the world
    other = mount.arm_to_world(pose, np.asarray(point) + [0.3, -0.4])
    assert np.linalg.norm(other - world) == pytest.approx(0.5, rel=1e-12)
