"""Tests of redundancy.resolvers: methods, statuses, errors, backends and the batch path."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy.errors import InvalidInputError, UnknownChoiceError, UnknownOptionError
from redundancy.resolvers import (
    Resolution,
    Status,
    available_backends,
    available_methods,
    make_resolver,
    resolve,
    resolve_batch,
)

DT = 0.01
QP_METHODS = ["qp-pinv", "qp-dls", "qp-condition"]


def box(arm, cylinders):
    return np.maximum(arm.lower, cylinders.joint_lower), np.minimum(
        arm.upper, cylinders.joint_upper
    )


def test_methods_registry():
    assert available_methods() == ["pinv", "dls", "condition", "qp-pinv", "qp-dls", "qp-condition"]
    assert available_backends()[0] == "exact"


def test_pinv_is_the_moore_penrose_solution(arm):
    q = np.array([1.4, -1.7, 0.2])
    xdot = np.array([0.1, -0.2])
    res = resolve("pinv", arm, q, xdot, DT)
    J = arm.jacobian(q)
    np.testing.assert_allclose(res.qdot, np.linalg.pinv(J) @ xdot, atol=1e-12)  # eq. 3.30-3.31
    assert res.status is Status.MET and res.task_residual < 1e-12


def test_dls_formula_eq_3_33(arm):
    q = np.array([1.4, -1.7, 0.2])
    xdot = np.array([0.1, -0.2])
    lam = 0.5  # the thesis's second value in App. A.5
    res = resolve("dls", arm, q, xdot, DT, damping=lam, weights=None)
    J = arm.jacobian(q)
    expected = J.T @ np.linalg.solve(J @ J.T + lam**2 * np.eye(2), xdot)
    np.testing.assert_allclose(res.qdot, expected, atol=1e-12)
    # it minimises eq. 3.32: a perturbation never lowers the cost

    def cost(x):
        return np.sum((J @ x - xdot) ** 2) + lam**2 * np.sum(x**2)

    rng = np.random.default_rng(0)
    for _ in range(20):
        assert cost(res.qdot) <= cost(res.qdot + 1e-3 * rng.normal(size=3))


@pytest.mark.parametrize("mode", ["manipulability", "singular-value"])
def test_adaptive_damping_adapts(mode):
    # A 2x3 task with mixed units; near-singular when the first two columns align.
    good = np.array([[1.0, 0.0, 0.3], [0.0, 1.0, 0.1]])
    bad = np.array([[1.0, 1.0, 1e-4], [1e-3, 1e-3, 0.0]])
    vmax = [1.0, 1.0, 0.2]
    xdot = np.array([0.1, 0.1])
    opts = dict(damping=0.1, adaptive=mode, threshold=0.2, velocity_limit=vmax)
    r_good = resolve("dls", good, np.zeros(3), xdot, DT, **opts)
    r_bad = resolve("dls", bad, np.zeros(3), xdot, DT, **opts)
    fixed_bad = resolve("dls", bad, np.zeros(3), xdot, DT, damping=0.0, velocity_limit=vmax)
    # far from singular: no damping, exact tracking
    assert r_good.task_residual < 1e-9
    # near singular: damping engages and keeps the velocity bounded where undamped explodes
    assert r_bad.task_residual > 1e-3
    assert np.linalg.norm(r_bad.qdot) < 0.01 * np.linalg.norm(fixed_bad.qdot)


def test_condition_reaches_every_reachable_point_and_the_faithful_code_does_not(arm):
    # One position step from the thesis home configuration to each reachable grid point
    # (reachable inside the joint limits, by the independent sampling of arm.reachable).
    xs, ys = np.meshgrid(np.linspace(-0.5, 1.6, 22), np.linspace(0.2, 2.2, 21))
    points = np.c_[xs.ravel(), ys.ravel()]
    points = points[arm.reachable(points, n_delta=301)]
    assert len(points) > 100
    q0 = np.array([np.pi / 2, -np.pi / 2, 0.2])
    errors = {}
    for faithful in (False, True):
        r = make_resolver("condition", arm, faithful=faithful, cylinders=None)
        e = []
        for p in points:
            res = r.step(q0, (p - arm.forward(q0)) / DT, DT)
            e.append(np.linalg.norm(arm.forward(q0 + res.qdot * DT) - p))
        errors[faithful] = np.array(e)
    assert errors[False].max() < 1e-9  # corrected elbow: every reachable point is reached
    assert np.sum(errors[True] > 1e-3) >= 10  # the thesis code misses a good part of them
    assert errors[True].max() > 0.1


def test_condition_holds_delta_when_it_can(arm):
    q = np.array([1.5, -1.6, 0.2])
    res = resolve("condition", arm, q, np.array([0.05, 0.02]), DT)
    assert res.qdot[2] == 0.0 and res.status is Status.MET


@pytest.mark.parametrize("method", QP_METHODS)
def test_qp_meets_a_feasible_task(arm, method):
    q = arm.middle
    xdot = np.array([0.05, -0.03])
    res = resolve(method, arm, q, xdot, DT)
    assert res.status is Status.MET
    assert res.task_residual < 1e-2 * np.linalg.norm(xdot)
    assert res.active_limits == ()


def test_qp_pinv_is_the_weighted_minimum_norm(arm):
    q = arm.middle
    xdot = np.array([0.05, -0.03])
    res = resolve("qp-pinv", arm, q, xdot, DT)
    S = arm.velocity_limit  # default weighting W = diag(1 / v^2): S = W^(-1/2)
    J = arm.jacobian(q)
    expected = S * (np.linalg.pinv(J * S) @ xdot)
    np.testing.assert_allclose(res.qdot, expected, rtol=2e-3, atol=1e-6)


def test_qp_condition_keeps_the_redundant_joint_still(arm):
    q = arm.middle
    xdot = np.array([0.05, -0.03])
    dls = resolve("qp-dls", arm, q, xdot, DT)
    cond = resolve("qp-condition", arm, q, xdot, DT)
    assert abs(cond.qdot[2]) < 0.05 * abs(dls.qdot[2])
    # near a theta1 limit the redundant joint takes over
    q_near = np.array([arm.upper[0] - 0.01, -1.5, 0.2])
    near = resolve("qp-condition", arm, q_near, np.array([-0.15, 0.0]), DT)
    far = resolve("qp-condition", arm, np.array([1.4, -1.5, 0.2]), np.array([-0.15, 0.0]), DT)
    assert abs(near.qdot[2]) > 5 * abs(far.qdot[2])


@pytest.mark.parametrize("method", QP_METHODS)
def test_huge_task_relaxes_the_task_not_the_limits(arm, cylinders, method):
    lo, hi = box(arm, cylinders)
    q = arm.middle
    res = resolve(method, arm, q, np.array([1e3, -2e3]), DT)
    assert res.status is Status.TASK_RELAXED
    assert np.all(np.isfinite(res.qdot))
    assert np.all(np.abs(res.qdot) <= arm.velocity_limit + 1e-9)
    assert np.all(q + res.qdot * DT >= lo - 1e-9) and np.all(q + res.qdot * DT <= hi + 1e-9)
    assert cylinders.pump_flow(q, res.qdot) <= cylinders.supply.pump_flow * (1 + 1e-9)
    assert np.all(
        np.abs(cylinders.valve_flows(q, res.qdot))
        <= cylinders.supply.valve_no_load_flow * (1 + 1e-9)
    )
    assert {a.name for a in res.active_limits}  # something is active, with its margin
    assert all(abs(a.margin) < 1e-6 for a in res.active_limits)


@pytest.mark.parametrize("method", QP_METHODS)
def test_start_outside_recovers(arm, cylinders, method):
    lo, hi = box(arm, cylinders)
    q = np.array([hi[0] + 0.05, lo[1] - 0.05, hi[2] + 0.02])  # outside three limits
    r = make_resolver(method, arm)
    for _ in range(300):
        res = r.step(q, np.zeros(2), DT)
        assert res.status is not Status.FAILED
        q_next = q + res.qdot * DT
        # every step moves back toward the box (never further out)
        assert q_next[0] <= q[0] + 1e-12 and q_next[1] >= q[1] - 1e-12 and q_next[2] <= q[2] + 1e-12
        q = q_next
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)


def test_plain_jacobian_task_without_an_arm():
    # a 1 x 4 task: x = sum of joint positions, with box limits given as arrays
    J = np.ones((1, 4))
    lower, upper = -np.ones(4), np.ones(4)
    vmax = np.full(4, 0.5)
    q = np.array([0.99, 0.0, 0.0, 0.0])
    res = resolve(
        "qp-dls", J, q, np.array([1.0]), DT, lower=lower, upper=upper, velocity_limit=vmax
    )
    assert res.qdot[0] <= (1.0 - 0.99) / DT + 1e-9  # position limit through dt
    assert np.all(np.abs(res.qdot) <= 0.5 + 1e-9)
    assert res.task_residual < 1e-2
    # per-step Jacobian override
    r = make_resolver("qp-pinv", J, lower=lower, upper=upper, velocity_limit=vmax)
    res2 = r.step(np.zeros(4), np.array([0.2]), DT, jacobian=np.array([[2.0, 0.0, 0.0, 0.0]]))
    assert res2.qdot[0] == pytest.approx(0.1, rel=1e-3)
    assert resolve("pinv", J, np.zeros(4), np.array([1.0]), DT).qdot == pytest.approx(
        np.full(4, 0.25)
    )


@pytest.mark.parametrize("backend", available_backends())
def test_every_backend_gives_the_same_step(arm, backend):
    rng = np.random.default_rng(3)
    ref = make_resolver("qp-dls", arm)
    r = make_resolver("qp-dls", arm, backend=backend)
    for _ in range(6):
        q = rng.uniform(arm.lower + 0.01, arm.upper - 0.01)
        xdot = rng.normal(size=2) * rng.choice([0.05, 5.0])
        a, b = ref.step(q, xdot, DT), r.step(q, xdot, DT)
        assert b.status is not Status.FAILED
        np.testing.assert_allclose(b.qdot, a.qdot, atol=1e-5)


def test_singular_jacobian_never_nan():
    J = np.zeros((2, 3))
    for method in ["pinv", "dls", "qp-pinv", "qp-dls"]:
        res = resolve(method, J, np.zeros(3), np.array([0.1, 0.0]), DT, velocity_limit=np.ones(3))
        assert np.all(np.isfinite(res.qdot))
        assert res.status in (Status.TASK_RELAXED, Status.FAILED)


@pytest.mark.parametrize("method", available_methods())
def test_batch_equals_single(arm, method):
    rng = np.random.default_rng(11)
    B = 300
    Q = rng.uniform(arm.lower - 0.02, arm.upper + 0.02, size=(B, 3))
    X = rng.normal(size=(B, 2)) * rng.choice([0.05, 0.5, 50.0], size=(B, 1))
    qdot, status = resolve_batch(method, arm, Q, X, DT)
    r = make_resolver(method, arm)
    ref = [r.step(q, x, DT) for q, x in zip(Q, X, strict=True)]
    np.testing.assert_allclose(qdot, np.array([s.qdot for s in ref]), atol=1e-6)
    assert list(status) == [s.status for s in ref]


def test_batch_plain_jacobian():
    J = np.array([[1.0, 0.5, 0.0], [0.0, 1.0, 1.0]])
    Q = np.zeros((5, 3))
    X = np.linspace(0.0, 3.0, 10).reshape(5, 2)
    opts = dict(lower=-np.ones(3), upper=np.ones(3), velocity_limit=np.ones(3))
    qdot, status = resolve_batch("qp-dls", J, Q, X, DT, **opts)
    for i in range(5):
        np.testing.assert_allclose(
            qdot[i], resolve("qp-dls", J, Q[i], X[i], DT, **opts).qdot, atol=1e-9
        )


def test_resolution_fields(arm):
    res = resolve("qp-dls", arm, arm.middle, np.array([0.01, 0.0]), DT)
    assert isinstance(res, Resolution) and res.ok
    assert res.build_time > 0 and res.solve_time >= 0
    assert "MET" in repr(res)


@pytest.mark.parametrize(
    "call, error",
    [
        (lambda a: resolve("nope", a, a.middle, [0.0, 0.0], DT), UnknownChoiceError),
        (lambda a: resolve("qp-dls", a, a.middle, [0.0, 0.0], DT, dampin=0.1), UnknownOptionError),
        (lambda a: resolve("pinv", a, a.middle, [0.0, 0.0], DT, damping=0.1), UnknownOptionError),
        (lambda a: make_resolver("qp-dls", a, backend="nope"), UnknownChoiceError),
        (lambda a: resolve("qp-dls", a, a.middle[:2], [0.0, 0.0], DT), InvalidInputError),
        (lambda a: resolve("qp-dls", a, a.middle, [np.nan, 0.0], DT), InvalidInputError),
        (lambda a: resolve("qp-dls", a, a.middle, [np.inf, 0.0], DT), InvalidInputError),
        (lambda a: resolve("qp-dls", a, a.middle, [0.0, 0.0], 0.0), InvalidInputError),
        (lambda a: resolve("qp-dls", a, a.middle, [0.0, 0.0], -0.01), InvalidInputError),
        (
            lambda a: resolve("dls", a, a.middle, [0.0, 0.0], DT, adaptive="magic"),
            UnknownChoiceError,
        ),
        (
            lambda a: resolve("condition", np.ones((2, 3)), np.zeros(3), [0.0, 0.0], DT),
            InvalidInputError,
        ),
        (
            lambda a: resolve_batch("qp-dls", a, np.zeros((3, 3)), np.zeros((2, 2)), DT),
            InvalidInputError,
        ),
        (
            lambda a: resolve_batch("qp-dls", a, np.zeros((3, 2)), np.zeros((3, 2)), DT),
            InvalidInputError,
        ),
    ],
)
def test_bad_input_raises_typed_errors(arm, call, error):
    with pytest.raises(error) as info:
        call(arm)
    assert str(info.value)


def test_unknown_method_lists_the_choices(arm):
    with pytest.raises(UnknownChoiceError) as info:
        make_resolver("pseudo", arm)
    assert "qp-dls" in str(info.value)


def test_joint_limit_avoidance_moves_in_the_null_space(arm):
    q = np.array([arm.upper[0] - 0.05, -1.3, 0.25])
    xdot = np.zeros(2)
    plain = resolve("qp-pinv", arm, q, xdot, DT)
    avoid = resolve("qp-pinv", arm, q, xdot, DT, avoidance=1.0)
    assert np.linalg.norm(plain.qdot) < 1e-9
    J = arm.jacobian(q)
    assert np.linalg.norm(J @ avoid.qdot) < 1e-3 * np.linalg.norm(avoid.qdot)  # task kept
    # the motion brings the joints toward the middle of their ranges
    span = arm.upper - arm.lower
    before = np.sum(((q - arm.middle) / span) ** 2)
    after = np.sum(((q + avoid.qdot * DT - arm.middle) / span) ** 2)
    assert after < before


def test_manipulability_gradient_raises_manipulability(arm):
    q = np.array([1.3, -1.9, 0.15])
    res = resolve("qp-pinv", arm, q, np.zeros(2), DT, manipulability=1.0)
    assert arm.manipulability(q + res.qdot * DT) > arm.manipulability(q)


def test_damper_and_custom_limits_single_and_batch(arm, cylinders):
    from redundancy.limits import default_limits

    limits = default_limits(arm, cylinders, damper=True)
    rng = np.random.default_rng(2)
    Q = rng.uniform(arm.lower, arm.upper, size=(200, 3))
    X = rng.normal(size=(200, 2))
    qdot, status = resolve_batch("qp-dls", arm, Q, X, DT, limits=limits)
    r = make_resolver("qp-dls", arm, limits=limits)
    ref = np.array([r.step(q, x, DT).qdot for q, x in zip(Q, X, strict=True)])
    np.testing.assert_allclose(qdot, ref, atol=1e-6)
    # the damper slows the approach: near the upper theta1 limit the speed toward it is small
    q = np.array([arm.upper[0] - 0.002, -1.5, 0.2])
    toward = r.step(q, np.array([-1.0, 0.0]), DT).qdot[0]
    span = arm.upper[0] - arm.lower[0]  # influence 10 %, safety 1 % of the range
    bound = arm.velocity_limit[0] * (0.002 - 0.01 * span) / (0.09 * span)
    assert bound < 0  # inside the safety distance: it must move away
    assert toward <= bound + 1e-9
