"""Tests of redundancy.limits: each limit's rows against an independent evaluation."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy.errors import InvalidInputError
from redundancy.limits import (
    BoxLimit,
    Configuration,
    Constraint,
    CylinderStrokeLimit,
    JointDamperLimit,
    JointPositionLimit,
    JointVelocityLimit,
    PumpFlowLimit,
    ValveFlowLimit,
    default_limits,
)

DT = 0.01


def _inside(constraint: Constraint, qdot: np.ndarray, tol: float = 1e-12) -> bool:
    """Whether ``qdot`` satisfies the rows of a single configuration (a batch of one)."""
    assert constraint.G.shape[0] == 1
    return bool(np.all(constraint.G[0] @ qdot <= constraint.h[0] + tol))


def bounds1(lim, q, dt=DT):
    """The bounds of one configuration ``q`` (the batch of one, unwrapped)."""
    lo, hi = lim.bounds(q, dt)
    assert lo.shape == hi.shape == (1, lim.n)
    return lo[0], hi[0]


def test_joint_position_rows_are_the_box_after_one_step(arm):
    lim = JointPositionLimit(arm.lower, arm.upper)
    rng = np.random.default_rng(1)
    for _ in range(200):
        q = rng.uniform(arm.lower, arm.upper)
        qdot = rng.normal(scale=5.0, size=3)
        inside = bool(
            np.all(q + qdot * DT >= arm.lower - 1e-12)
            and np.all(q + qdot * DT <= arm.upper + 1e-12)
        )
        assert _inside(lim.rows(q, DT), qdot) == inside


def test_joint_position_gain_scales_the_remaining_distance(arm):
    lim = JointPositionLimit(arm.lower, arm.upper, gain=0.5)
    q = arm.middle
    lo, hi = bounds1(lim, q)
    np.testing.assert_allclose(hi, 0.5 * (arm.upper - q) / DT)
    np.testing.assert_allclose(lo, 0.5 * (arm.lower - q) / DT)


def test_position_outside_recovers_toward_the_box_at_the_capped_rate(arm):
    recovery = 0.1 * arm.velocity_limit
    lim = JointPositionLimit(arm.lower, arm.upper, recovery=recovery)
    q = arm.upper + np.array([0.2, 0.2, 0.05])  # far above every upper limit
    lo, hi = bounds1(lim, q)
    np.testing.assert_allclose(hi, -recovery)  # must move back down, but no faster than asked
    assert np.all(lo <= hi)
    # and it never contradicts the velocity limit
    vlo, vhi = bounds1(JointVelocityLimit(arm.velocity_limit), q)
    assert np.all(np.maximum(lo, vlo) <= np.minimum(hi, vhi))


def test_velocity_limit_rows(arm):
    lim = JointVelocityLimit(arm.velocity_limit)
    c = lim.rows(arm.middle, DT)
    assert c.G.shape == (1, 6, 3)
    assert _inside(c, arm.velocity_limit) and not _inside(c, arm.velocity_limit * 1.001)
    with pytest.raises(InvalidInputError):
        JointVelocityLimit([1.0, 0.0, 1.0])


def test_stroke_limit_matches_the_cylinder_extensions(arm, cylinders):
    lim = CylinderStrokeLimit(cylinders)
    rng = np.random.default_rng(2)
    for _ in range(50):
        q = rng.uniform(cylinders.joint_lower + 1e-3, cylinders.joint_upper - 1e-3)
        lo, hi = bounds1(lim, q)
        for i in range(3):
            for bound, end in ((hi[i], "upper"), (lo[i], "lower")):
                q_end = q.copy()
                q_end[i] += bound * DT
                x = cylinders.extensions(q_end)[i]  # independent: the cosine-rule geometry
                assert min(abs(x), abs(x - cylinders.stroke[i])) < 1e-9, (i, end, x)


def test_stroke_governs_delta(arm, cylinders):
    # delta: 0.05..0.35 m joint range but 0.10..0.30 m of stroke
    q = np.array([arm.middle[0], arm.middle[1], 0.299])
    _, hi_joint = bounds1(JointPositionLimit(arm.lower, arm.upper), q)
    _, hi_stroke = bounds1(CylinderStrokeLimit(cylinders), q)
    assert hi_stroke[2] == pytest.approx(0.001 / DT)
    assert hi_stroke[2] < hi_joint[2]


def test_valve_limit_against_actuator_flows(arm, cylinders):
    lim = ValveFlowLimit(cylinders)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(arm.lower, arm.upper)
        lo, hi = bounds1(lim, q)
        flows = cylinders.valve_flows(q, hi)  # independent: CylinderSet's own flow formula
        np.testing.assert_allclose(np.abs(flows), cylinders.supply.valve_no_load_flow, rtol=1e-12)
        np.testing.assert_allclose(lo, -hi)


def test_pump_rows_equal_the_convex_pump_flow(arm, cylinders):
    lim = PumpFlowLimit(cylinders)
    rng = np.random.default_rng(4)
    for _ in range(200):
        q = rng.uniform(arm.lower, arm.upper)
        qdot = rng.normal(scale=0.3, size=3)
        c = lim.rows(q, DT)
        assert c.G.shape == (1, 8, 3)
        expected = cylinders.pump_flow(q, qdot) / cylinders.supply.pump_flow
        assert np.max(c.G[0] @ qdot) == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert lim.fraction(q, qdot)[0] == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_pump_budget_option(cylinders):
    lim = PumpFlowLimit(cylinders, budget=cylinders.supply.pump_flow / 2)
    q = np.array([1.5, -1.5, 0.2])
    qdot = np.array([0.1, 0.0, 0.0])
    full = PumpFlowLimit(cylinders).fraction(q, qdot)[0]
    assert lim.fraction(q, qdot)[0] == pytest.approx(2 * full)
    with pytest.raises(InvalidInputError):
        PumpFlowLimit(cylinders, budget=0.0)


def test_damper_both_sides(arm):
    lim = JointDamperLimit(arm.lower, arm.upper, gain=arm.velocity_limit, recovery=0.05)
    span = arm.upper - arm.lower
    lo, hi = bounds1(lim, arm.middle)  # far from both limits: inactive
    assert np.all(np.isinf(lo)) and np.all(np.isinf(hi))
    assert lim.rows(arm.middle, DT).inactive
    # halfway through the upper influence zone: half the approach speed (ds = 1 %, di = 10 %)
    q = arm.upper - 0.055 * span
    lo, hi = bounds1(lim, q)
    np.testing.assert_allclose(hi, arm.velocity_limit * (0.055 - 0.01) / (0.1 - 0.01))
    assert np.all(np.isinf(lo))
    q = arm.lower + 0.055 * span  # the lower side too (NEO keeps only one)
    lo, hi = bounds1(lim, q)
    np.testing.assert_allclose(lo, -arm.velocity_limit * (0.055 - 0.01) / (0.1 - 0.01))
    q = arm.upper - 0.001 * span  # inside the safety distance: move away, capped
    _, hi = bounds1(lim, q)
    assert np.all(hi < 0) and np.all(hi >= -0.05)
    with pytest.raises(InvalidInputError):
        JointDamperLimit(arm.lower, arm.upper, gain=1.0, influence=0.1, safety=0.2)


def test_a_batch_equals_its_configurations_one_by_one(arm, cylinders):
    rng = np.random.default_rng(5)
    Q = rng.uniform(arm.lower - 0.05, arm.upper + 0.05, size=(40, 3))
    steps = rng.uniform(0.001, 0.1, size=40)
    config = Configuration.of(Q, cylinders)  # the levers, computed once for every limit
    for lim in default_limits(arm, cylinders, damper=True):
        batch = lim.rows(config, steps)
        for b, q in enumerate(Q):
            single = lim.rows(q, steps[b])
            np.testing.assert_array_equal(batch.G[b], single.G[0])
            np.testing.assert_array_equal(batch.h[b], single.h[0])
        if isinstance(lim, BoxLimit):  # its rows are the box [I; -I] <= [hi; -lo]
            lo, hi = lim.bounds(config, steps)
            np.testing.assert_array_equal(batch.h, np.concatenate([hi, -lo], axis=1))


def test_levels_are_declared(arm, cylinders):
    levels = {lim.name: lim.level for lim in default_limits(arm, cylinders, damper=True)}
    assert levels == {
        "joint_position": "position",
        "joint_velocity": "velocity",
        "cylinder_stroke": "position",
        "valve_flow": "velocity",
        "pump_flow": "velocity",
        "joint_damper": "velocity",
    }
    # position-level bounds depend on the step as g (q_lim - q) / dt; velocity-level do not
    q = arm.middle
    for lim in default_limits(arm, cylinders, damper=True):
        a, b = lim.rows(q, DT).h, lim.rows(q, 2 * DT).h
        assert (lim.level == "position") == (not np.array_equal(a, b)), lim.name


def test_a_user_box_limit_in_python_gets_rows_from_its_bounds(arm):
    class Half(BoxLimit):
        name, n = "half", 3

        def bounds(self, state, dt):
            config = self.configuration(state)
            hi = np.broadcast_to(0.5 * arm.velocity_limit, config.q.shape)
            return -hi, hi

    rows = Half().rows(np.tile(arm.middle, (2, 1)), DT)
    assert rows.G.shape == (2, 6, 3)
    half = 0.5 * arm.velocity_limit
    np.testing.assert_array_equal(rows.h[1], np.concatenate([half, half]))  # [hi; -lo]


@pytest.mark.parametrize("dt", [0.0, -1.0, np.nan, [0.01, 0.01]])
def test_bad_steps(arm, dt):
    with pytest.raises(InvalidInputError):
        JointPositionLimit(arm.lower, arm.upper).rows(np.tile(arm.middle, (3, 1)), dt)


def test_default_limits(arm, cylinders):
    names = [lim.name for lim in default_limits(arm, cylinders)]
    assert names == [
        "joint_position",
        "joint_velocity",
        "cylinder_stroke",
        "valve_flow",
        "pump_flow",
    ]
    assert [lim.name for lim in default_limits(arm)] == ["joint_position", "joint_velocity"]
    assert default_limits(arm, cylinders, damper=True)[-1].name == "joint_damper"


@pytest.mark.parametrize(
    "q, dt",
    [([0.0, 0.0], DT), ([np.nan, 0.0, 0.1], DT), ([1.0, -1.0, 0.1], 0.0), ([1.0, -1.0, 0.1], -1.0)],
)
def test_bad_inputs(arm, q, dt):
    with pytest.raises(InvalidInputError):
        JointPositionLimit(arm.lower, arm.upper).rows(q, dt)


def test_bad_construction(arm):
    with pytest.raises(InvalidInputError):
        JointPositionLimit(arm.upper, arm.lower)
    with pytest.raises(InvalidInputError):
        JointPositionLimit(arm.lower, arm.upper, gain=1.5)
    with pytest.raises(InvalidInputError):
        JointPositionLimit(arm.lower, arm.upper, recovery=-1.0)
