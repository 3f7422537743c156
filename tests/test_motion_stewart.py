import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from redundancy.errors import (  # noqa: E402
    InvalidInputError,
    NotConvergedError,
    OutsideWorkspaceError,
    UnknownOptionError,
)
from redundancy.motion import (  # noqa: E402
    StewartPlatform,
    draw_joint_layout,
    draw_platform,
    rotation_matrix,
)

SP = StewartPlatform.thesis()
SPAN = np.array([0.1, 0.1, 0.15, 0.1, 0.1, 0.15])


def thesis_joints():
    """Eq. 2.1-2.6 written out, and the App. A.1 leg pairing P1-B6, P2-B1, ..., P6-B5."""
    d = math.radians(5)
    p_ang = [
        0 + d,
        2 * math.pi / 3 - d,
        2 * math.pi / 3 + d,
        4 * math.pi / 3 - d,
        4 * math.pi / 3 + d,
        -d,
    ]
    b_ang = [
        math.pi / 3 + d,
        math.pi - d,
        math.pi + d,
        5 * math.pi / 3 - d,
        5 * math.pi / 3 + d,
        math.pi / 3 - d,
    ]
    p = [(0.5 * math.cos(a), 0.5 * math.sin(a), 0.0) for a in p_ang]
    b = [(1.0 * math.cos(a), 1.0 * math.sin(a), 0.0) for a in b_ang]
    pairs = [(0, 5), (1, 0), (2, 1), (3, 2), (4, 3), (5, 4)]
    return p, b, pairs


def reference_lengths(pose):
    p, b, pairs = thesis_joints()
    rot = Rotation.from_euler("ZYX", [pose[5], pose[4], pose[3]]).as_matrix()
    out = []
    for i, j in pairs:
        top = np.asarray(pose[:3]) + rot @ np.asarray(p[i])
        out.append(math.dist(top, b[j]))
    return np.array(out)


def random_poses(n, seed=0, span=SPAN):
    rng = np.random.default_rng(seed)
    return SP.neutral_pose + rng.uniform(-1, 1, (n, 6)) * span


def test_all_legs_1268_at_neutral():
    np.testing.assert_allclose(SP.inverse(SP.neutral_pose), 1.268, atol=5e-4)
    np.testing.assert_allclose(SP.neutral_lengths, math.sqrt(1.25 - math.cos(math.radians(50)) + 1))


def test_rotation_matches_scipy_zyx():
    for angles in [(0.1, -0.2, 0.3), (-0.5, 0.4, 2.0)]:
        ref = Rotation.from_euler("ZYX", angles[::-1]).as_matrix()
        np.testing.assert_allclose(rotation_matrix(*angles), ref, atol=1e-14)


@pytest.mark.parametrize("seed", range(3))
def test_leg_lengths_against_independent_computation(seed):
    for pose in random_poses(20, seed):
        np.testing.assert_allclose(
            SP.inverse(pose, check=False), reference_lengths(pose), atol=1e-13
        )


def test_batch_equals_single():
    poses = random_poses(50, 7)
    batch = SP.inverse_batch(poses)
    np.testing.assert_allclose(batch, [SP.inverse(p) for p in poses], atol=1e-14)
    np.testing.assert_allclose(
        batch, np.linalg.norm(np.stack([SP.leg_vectors(p) for p in poses]), axis=2), atol=1e-14
    )


def test_forward_inverts_inverse_over_random_poses():
    worst = 0.0
    for pose in random_poses(200, 11):
        found = SP.forward(SP.inverse(pose))
        worst = max(worst, float(np.max(np.abs(found - pose))))
    assert worst < 1e-9


def test_forward_batch_equals_forward_row_by_row():
    poses = random_poses(300, 12)
    lengths = SP.inverse_batch(poses)
    batch = SP.forward_batch(lengths)
    np.testing.assert_allclose(batch, poses, atol=1e-9)
    rows = np.stack([SP.forward(L) for L in lengths[:20]])
    np.testing.assert_allclose(batch[:20], rows, atol=1e-12)
    warm = SP.forward_batch(lengths, guess=poses + 1e-4)
    np.testing.assert_allclose(warm, poses, atol=1e-9)
    np.testing.assert_allclose(SP.forward_batch(lengths[:3], guess=SP.neutral_pose), poses[:3])
    with pytest.raises(OutsideWorkspaceError, match="lengths\\[1\\]"):
        SP.forward_batch(np.vstack([lengths[0], np.full(6, 2.0)]))
    with pytest.raises(InvalidInputError, match="guess"):
        SP.forward_batch(lengths, guess=poses[:5])
    guesses = np.tile(SP.neutral_pose, (3, 1))
    guesses[1] = 0.0  # legs horizontal: a singular Jacobian in that row only
    with pytest.raises(NotConvergedError) as info:
        SP.forward_batch(lengths[:3], guess=guesses)
    assert info.value.last.shape == (6,)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_forward_inverse_roundtrip_property(unit):
    pose = SP.neutral_pose + np.asarray(unit) * SPAN
    np.testing.assert_allclose(SP.forward(SP.inverse(pose)), pose, atol=1e-9)


def test_heave_plus_minus_035_reachable_and_neutral_near_mid_stroke():
    for dz in (-0.35, 0.35):
        pose = SP.neutral_pose + [0, 0, dz, 0, 0, 0]
        assert SP.in_workspace(pose, margin=0.03)
    mid = 0.5 * (SP.min_length + SP.max_length)
    assert abs(SP.neutral_lengths[0] - mid) < 0.02 * SP.stroke


def test_jacobian_against_finite_differences():
    h = 1e-6
    for pose in random_poses(5, 3):
        jac = SP.jacobian(pose)
        fd = np.column_stack(
            [(SP.inverse(pose + h * e) - SP.inverse(pose - h * e)) / (2 * h) for e in np.eye(6)]
        )
        np.testing.assert_allclose(jac, fd, atol=1e-8)
    np.testing.assert_allclose(
        SP.jacobian_batch(random_poses(5, 3)),
        [SP.jacobian(p) for p in random_poses(5, 3)],
        atol=1e-15,
    )


def test_leg_rates_along_a_trajectory():
    def pose_at(t):
        return SP.neutral_pose + np.array(
            [
                0.05 * np.sin(t),
                0.02 * np.cos(2 * t),
                0.1 * np.sin(0.7 * t),
                0.03 * np.sin(t),
                0.05 * np.cos(1.3 * t),
                0.02 * t,
            ]
        )

    h = 1e-6
    for t in (0.3, 1.7):
        rate = (pose_at(t + h) - pose_at(t - h)) / (2 * h)
        fd = (SP.inverse(pose_at(t + h)) - SP.inverse(pose_at(t - h))) / (2 * h)
        np.testing.assert_allclose(SP.leg_rates(pose_at(t), rate), fd, atol=1e-8)
    poses = np.stack([pose_at(t) for t in (0.3, 1.7)])
    rates = np.stack([(pose_at(t + h) - pose_at(t - h)) / (2 * h) for t in (0.3, 1.7)])
    assert SP.leg_rates(poses, rates).shape == (2, 6)


def test_leg_angles_at_neutral():
    azimuth, inclination = SP.leg_angles(SP.neutral_pose)
    np.testing.assert_allclose(inclination, math.acos(1.0 / SP.neutral_lengths[0]), atol=1e-14)
    legs = SP.leg_vectors(SP.neutral_pose)
    np.testing.assert_allclose(azimuth, np.arctan2(legs[:, 1], legs[:, 0]))
    # leg 1 runs from B6 (55 deg, r 1) to P1 (5 deg, r 0.5)
    expected = math.atan2(
        0.5 * math.sin(math.radians(5)) - math.sin(math.radians(55)),
        0.5 * math.cos(math.radians(5)) - math.cos(math.radians(55)),
    )
    assert azimuth[0] == pytest.approx(expected)


def test_outside_workspace_is_a_typed_error():
    far = SP.neutral_pose + [0, 0, 0.6, 0, 0, 0]
    with pytest.raises(OutsideWorkspaceError) as info:
        SP.inverse(far)
    assert "leg" in info.value.reason
    assert not SP.in_workspace(far)
    assert SP.inverse(far, check=False).shape == (6,)
    with pytest.raises(OutsideWorkspaceError):
        SP.inverse_batch(np.vstack([SP.neutral_pose, far]))
    with pytest.raises(OutsideWorkspaceError):
        SP.check_workspace(far)
    with pytest.raises(OutsideWorkspaceError):
        SP.forward(np.full(6, 2.0))
    np.testing.assert_array_equal(SP.in_workspace(np.vstack([SP.neutral_pose, far])), [True, False])
    usage = SP.stroke_usage(far)
    assert usage.max() > 1.0 and np.all(np.abs(SP.stroke_usage(SP.neutral_pose)) < 0.05)


def test_forward_not_converged_carries_the_residual():
    # a guess in the base plane: every leg horizontal, dL/dz = 0, a singular Jacobian
    lengths = SP.inverse(random_poses(1, 4)[0])
    with pytest.raises(NotConvergedError) as info:
        SP.forward(lengths, guess=np.zeros(6))
    assert info.value.residual > 1e-3 and info.value.last.shape == (6,)
    with pytest.raises(NotConvergedError) as info:
        SP.forward(SP.inverse(random_poses(1, 2)[0]), max_iterations=1)
    assert info.value.iterations == 1


@pytest.mark.parametrize("bad", [np.zeros(5), np.full(6, np.nan), np.zeros((2, 6)), "pose"])
def test_bad_pose_shapes(bad):
    with pytest.raises(InvalidInputError):
        SP.inverse(bad)


def test_bad_batch_and_construction():
    with pytest.raises(InvalidInputError):
        SP.inverse_batch(np.zeros((3, 5)))
    with pytest.raises(InvalidInputError):
        StewartPlatform(min_length=1.6, max_length=1.0)
    with pytest.raises(InvalidInputError):
        StewartPlatform(min_length=1.3)  # neutral outside the stroke
    with pytest.raises(UnknownOptionError):
        StewartPlatform.thesis(radius=2.0)
    assert StewartPlatform.thesis(max_length=1.7).max_length == 1.7


def test_drawings():
    ax = draw_platform(SP, SP.neutral_pose + [0.05, 0, 0.1, 0.05, 0.1, 0.2])
    assert len(ax.lines) >= 8
    plt.close("all")
    ax = draw_platform(SP, SP.neutral_pose + [0, 0, 0.7, 0, 0, 0])  # outside: dashed legs
    assert any(line.get_linestyle() == "--" for line in ax.lines)
    ax = draw_joint_layout(SP)
    assert len(ax.lines) >= 5
    plt.close("all")
