"""Tests of the planar arm kinematics against hand-worked values and finite differences."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import redundancy as rd
from redundancy.arm import Joint, PlanarArm

ARM = rd.thesis_arm()
RNG = np.random.default_rng(20110601)


def random_configurations(n, margin=0.0):
    lo, hi = ARM.lower + margin, ARM.upper - margin
    return lo + (hi - lo) * RNG.random((n, 3))


def finite_difference_jacobian(arm, q, eps=1e-6):
    columns = []
    for i in range(arm.n):
        step = np.zeros(arm.n)
        step[i] = eps
        columns.append((arm.forward(q + step) - arm.forward(q - step)) / (2 * eps))
    return np.column_stack(columns)


# ----------------------------------------------------------------------------- thesis arm
def test_thesis_arm_geometry_and_limits():
    assert ARM.names == ("theta1", "theta2", "delta")
    np.testing.assert_allclose(ARM.lower, [math.radians(60), math.radians(-120), 0.05])
    np.testing.assert_allclose(ARM.upper, [math.radians(120), math.radians(-60), 0.35])
    assert ARM.velocity_limit.shape == (3,)
    assert np.all(ARM.velocity_limit > 0)
    assert repr(ARM).startswith("PlanarArm(RRP")


@pytest.mark.parametrize(
    "q, expected",
    [
        # theta1 = 90 deg, theta2 = -90 deg, delta = 0: link 1 straight up, link 2 to the right.
        ((math.pi / 2, -math.pi / 2, 0.0), (1.0, 1.0)),
        # Same with delta = 0.3: link 2 is 1.3 m long.
        ((math.pi / 2, -math.pi / 2, 0.3), (1.3, 1.0)),
        # Stretched straight along X.
        ((0.0, 0.0, 0.2), (2.2, 0.0)),
        # theta1 = 60 deg, theta2 = -60 deg: link 1 at 60 deg, link 2 horizontal.
        ((math.pi / 3, -math.pi / 3, 0.1), (0.5 + 1.1, math.sqrt(3) / 2)),
        # theta1 = 120 deg, theta2 = -120 deg, delta = 0.05.
        ((2 * math.pi / 3, -2 * math.pi / 3, 0.05), (-0.5 + 1.05, math.sqrt(3) / 2)),
    ],
)
def test_forward_hand_worked(q, expected):
    np.testing.assert_allclose(ARM.forward(q), expected, atol=1e-12)


def test_forward_matches_thesis_equation_3_26():
    for q in random_configurations(50):
        t1, t2, d = q
        x = (1.0 + d) * math.cos(t1 + t2) + math.cos(t1)
        y = (1.0 + d) * math.sin(t1 + t2) + math.sin(t1)
        np.testing.assert_allclose(ARM.forward(q), [x, y], atol=1e-12)


def test_forward_batch_equals_single():
    qs = random_configurations(200)
    batch = ARM.forward_batch(qs)
    single = np.array([ARM.forward(q) for q in qs])
    np.testing.assert_allclose(batch, single, atol=1e-13)


def test_frames_chain_is_consistent():
    q = np.array([1.1, -1.3, 0.2])
    frames = ARM.frames(q)
    assert frames.shape == (5, 2)
    np.testing.assert_allclose(frames[0], [0.0, 0.0])
    np.testing.assert_allclose(frames[1], [math.cos(1.1), math.sin(1.1)], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(frames[2] - frames[1]), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(frames[3] - frames[2]), 0.2, atol=1e-12)
    np.testing.assert_allclose(frames[-1], ARM.forward(q), atol=1e-12)


# ----------------------------------------------------------------------------- Jacobian
@pytest.mark.parametrize("q", list(random_configurations(25)))
def test_jacobian_matches_finite_differences(q):
    np.testing.assert_allclose(ARM.jacobian(q), finite_difference_jacobian(ARM, q), atol=1e-8)


def test_jacobian_outside_limits_too():
    # The Jacobian is geometry, not limits: it must hold anywhere.
    for q in RNG.uniform(-4, 4, size=(20, 3)):
        np.testing.assert_allclose(ARM.jacobian(q), finite_difference_jacobian(ARM, q), atol=1e-7)


def test_jacobian_batch_equals_single_and_fd():
    qs = random_configurations(100)
    batch = ARM.jacobian_batch(qs)
    assert batch.shape == (100, 2, 3)
    for q, jac in zip(qs, batch, strict=True):
        np.testing.assert_allclose(jac, ARM.jacobian(q), atol=1e-13)
        np.testing.assert_allclose(jac, finite_difference_jacobian(ARM, q), atol=1e-8)


def test_thesis_equation_3_24_is_the_jacobian_not_its_inverse():
    # Eq. 3.24 (labelled J^-1) with t1 = 30 deg, t2 = -60 deg, L1 = L2 = 1 is the 2x2 J of the
    # fixed-delta arm; its inverse times (0, 1) gives the joint rates, not 3.25's numbers.
    t1, t2 = math.radians(30), math.radians(-60)
    eq_3_24 = np.array(
        [
            [-math.sin(t1 + t2) - math.sin(t1), -math.sin(t1 + t2)],
            [math.cos(t1 + t2) + math.cos(t1), math.cos(t1 + t2)],
        ]
    )
    arm2 = PlanarArm(
        [Joint("t1", "revolute", 1.0, -3.0, 3.0, 1.0), Joint("t2", "revolute", 1.0, -3.0, 3.0, 1.0)]
    )
    np.testing.assert_allclose(arm2.jacobian([t1, t2]), eq_3_24, atol=1e-12)
    rates = np.linalg.solve(eq_3_24, [0.0, 1.0])
    assert not np.allclose(rates, [0.55, 0.9526], atol=1e-2)
    # The tool really moves straight up at 1 m/s with those rates.
    np.testing.assert_allclose(arm2.jacobian([t1, t2]) @ rates, [0.0, 1.0], atol=1e-12)


def test_generic_arm_jacobian_with_four_joints():
    arm = PlanarArm(
        [
            Joint("a", "prismatic", 0.2, 0.0, 0.5, 0.1),
            Joint("b", "revolute", 0.7, -2.0, 2.0, 1.0),
            Joint("c", "revolute", 0.4, -2.0, 2.0, 1.0),
            Joint("d", "prismatic", 0.1, 0.0, 0.3, 0.1),
        ]
    )
    for q in RNG.uniform(-1, 1, size=(10, 4)):
        np.testing.assert_allclose(arm.jacobian(q), finite_difference_jacobian(arm, q), atol=1e-8)
        np.testing.assert_allclose(arm.jacobian_batch(q[None])[0], arm.jacobian(q), atol=1e-13)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-3.0, 3.0),
    st.floats(-3.0, 3.0),
    st.floats(-0.5, 1.0),
)
def test_jacobian_maps_joint_motion_to_tool_motion(t1, t2, d):
    q = np.array([t1, t2, d])
    dq = np.array([1e-6, -2e-6, 1.5e-6])
    predicted = ARM.jacobian(q) @ dq
    actual = ARM.forward(q + dq) - ARM.forward(q)
    np.testing.assert_allclose(actual, predicted, atol=1e-11)


def test_manipulability_is_sqrt_det_jjt():
    q = np.array([1.2, -1.4, 0.2])
    jac = ARM.jacobian(q)
    assert ARM.manipulability(q) == pytest.approx(math.sqrt(np.linalg.det(jac @ jac.T)))


# ----------------------------------------------------------------------------- inverse kinematics
@pytest.mark.parametrize("branch", [-1, 1])
def test_inverse_round_trip_both_branches(branch):
    for q in random_configurations(40):
        q_branch = q.copy()
        q_branch[1] = branch * abs(q[1])
        point = ARM.forward(q_branch)
        solution = ARM.inverse(point, delta=q_branch[2], branch=branch, check_limits=False)
        np.testing.assert_allclose(ARM.forward(solution), point, atol=1e-10)
        assert np.sign(solution[1]) == branch
        angle_error = (solution[:2] - q_branch[:2] + math.pi) % (2 * math.pi) - math.pi
        np.testing.assert_allclose(angle_error, 0.0, atol=1e-8)


def test_inverse_uses_l2_plus_delta():
    # Eq. 3.18 with L2 alone would miss the target whenever delta != 0.
    q = np.array([1.3, -1.2, 0.3])
    solution = ARM.inverse(ARM.forward(q), delta=0.3)
    np.testing.assert_allclose(solution, q, atol=1e-10)


def test_inverse_default_delta_is_mid_range():
    solution = ARM.inverse([1.0, 1.0])
    assert solution[2] == pytest.approx(0.2)
    np.testing.assert_allclose(ARM.forward(solution), [1.0, 1.0], atol=1e-12)


def test_inverse_unreachable_raises_with_target():
    with pytest.raises(rd.UnreachableError) as info:
        ARM.inverse([3.0, 2.0], delta=0.1)
    np.testing.assert_allclose(info.value.target, [3.0, 2.0])
    assert "outside" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_inverse_outside_joint_limits_raises():
    # (0, 0.3) is reachable by the links but only with theta2 far beyond -120 deg.
    with pytest.raises(rd.UnreachableError, match="outside"):
        ARM.inverse([0.0, 0.3], delta=0.1)
    solution = ARM.inverse([0.0, 0.3], delta=0.1, check_limits=False)
    np.testing.assert_allclose(ARM.forward(solution), [0.0, 0.3], atol=1e-10)


def test_inverse_bad_branch():
    with pytest.raises(rd.InvalidInputError, match="branch"):
        ARM.inverse([1.0, 1.0], branch=0)


def test_inverse_needs_rrp_arm():
    arm2 = PlanarArm([Joint("t1", "revolute", 1.0, -3, 3, 1), Joint("t2", "revolute", 1, -3, 3, 1)])
    with pytest.raises(rd.InvalidInputError, match="revolute-revolute-prismatic"):
        arm2.inverse([1.0, 0.5])


# ----------------------------------------------------------------------------- limits, workspace
def test_within_limits_single_and_batch():
    assert ARM.within_limits(ARM.middle)
    assert ARM.within_limits(ARM.lower) and ARM.within_limits(ARM.upper)
    outside = ARM.middle + np.array([0.0, 0.0, 1.0])
    assert not ARM.within_limits(outside)
    flags = ARM.within_limits(np.vstack([ARM.middle, outside, ARM.upper]))
    np.testing.assert_array_equal(flags, [True, False, True])


def test_clip_projects_onto_box():
    clipped = ARM.clip([0.0, 0.0, 1.0])
    np.testing.assert_allclose(clipped, [ARM.lower[0], ARM.upper[1], ARM.upper[2]])


def test_reachable_agrees_with_forward_kinematics():
    inside = ARM.forward_batch(random_configurations(300, margin=0.02))
    assert ARM.reachable(inside).all()
    far = np.array([[3.0, 0.0], [0.0, 0.0], [-1.0, -1.0], [0.5, 0.3]])
    assert not ARM.reachable(far).any()


def test_workspace_map_contains_sampled_points_and_has_plausible_area():
    ws = ARM.workspace(resolution=0.02)
    assert ws.reachable.shape == (ws.y.size, ws.x.size)
    # Every FK sample of an interior configuration falls in a reachable cell (or its neighbour).
    pts = ARM.forward_batch(random_configurations(200, margin=0.03))
    ix = np.clip(np.round((pts[:, 0] - ws.x[0]) / 0.02).astype(int), 0, ws.x.size - 1)
    iy = np.clip(np.round((pts[:, 1] - ws.y[0]) / 0.02).astype(int), 0, ws.y.size - 1)
    assert ws.reachable[iy, ix].mean() > 0.97
    # Area bound: Monte-Carlo estimate of the reachable area by FK sampling histogram.
    # Cells (aligned with the map) hit by dense FK samples; boundary cells are over-counted by
    # the histogram, so it bounds the area from above, and the interior-only count from below.
    dense = ARM.forward_batch(random_configurations(400_000))
    x_edges = np.append(ws.x - 0.01, ws.x[-1] + 0.01)
    y_edges = np.append(ws.y - 0.01, ws.y[-1] + 0.01)
    hist, _, _ = np.histogram2d(dense[:, 1], dense[:, 0], bins=[y_edges, x_edges])
    hit = hist > 0
    interior = hit[1:-1, 1:-1] & hit[:-2, 1:-1] & hit[2:, 1:-1] & hit[1:-1, :-2] & hit[1:-1, 2:]
    cell = 0.02 * 0.02
    assert interior.sum() * cell <= ws.area <= hit.sum() * cell


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "bad", [[1.0, 2.0], [1.0, 2.0, 3.0, 4.0], [[1.0, 2.0, 3.0]], [np.nan, 0.0, 0.1], [np.inf, 0, 0]]
)
def test_forward_rejects_bad_configurations(bad):
    with pytest.raises(rd.InvalidInputError) as info:
        ARM.forward(bad)
    assert info.value.argument == "q"


def test_forward_rejects_non_numeric():
    with pytest.raises(rd.InvalidInputError, match="float"):
        ARM.forward(["a", "b", "c"])


def test_batch_rejects_wrong_width_and_nan():
    with pytest.raises(rd.InvalidInputError, match=r"\(B, 3\)"):
        ARM.forward_batch(np.zeros((4, 2)))
    q = np.zeros((4, 3))
    q[2, 1] = np.nan
    with pytest.raises(rd.InvalidInputError, match="non-finite"):
        ARM.jacobian_batch(q)


def test_joint_limits_in_wrong_order():
    with pytest.raises(rd.InvalidInputError, match="exceeds"):
        Joint("t", "revolute", 1.0, 1.0, -1.0, 1.0)


def test_joint_kind_and_speed_validated():
    with pytest.raises(rd.InvalidInputError, match="revolute"):
        Joint("t", "spherical", 1.0, -1.0, 1.0, 1.0)  # type: ignore[arg-type]
    with pytest.raises(rd.InvalidInputError, match="velocity_limit"):
        Joint("t", "revolute", 1.0, -1.0, 1.0, 0.0)
    with pytest.raises(rd.InvalidInputError, match="at least one"):
        PlanarArm([])
