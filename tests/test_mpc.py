"""Tests of redundancy.mpc: the CasADi model, the horizon QP, the workspaces and the controller."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import redundancy as rd
from redundancy.backends import QPProblem, SolveLimits, make_workspace
from redundancy.controller import Controller, Observation
from redundancy.errors import InvalidInputError, UnknownChoiceError, UnknownOptionError
from redundancy.limits import (
    Constraint,
    JointPositionLimit,
    JointVelocityLimit,
    Limit,
    default_limits,
)
from redundancy.mpc import (
    VARIANTS,
    HorizonGrid,
    HorizonKinematics,
    MPCController,
    ServoDynamics,
    make_mpc,
)
from redundancy.resolvers import Status

GENEROUS = SolveLimits(time_budget=10.0)  # no test here is about the time budget


def patient_mpc(*args: object, **options: object) -> MPCController:
    """:func:`make_mpc` with a generous solve budget.

    On a loaded machine the default 50 ms can pass, and the plan is then (rightly) FAILED,
    which these tests are not about.
    """
    options.setdefault("solve_limits", GENEROUS)
    return make_mpc(*args, **options)


ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
DT = 0.01
LOWER = np.maximum(ARM.lower, CYL.joint_lower)
UPPER = np.minimum(ARM.upper, CYL.joint_upper)
BACKENDS = [b for b in ("daqp", "proxsuite", "osqp", "exact") if b in rd.available_backends()]


def circle(t: np.ndarray | float, centre=(1.25, 1.05), radius=0.08, freq=0.25) -> np.ndarray:
    """A reachable circle in the arm frame, (N, 2) or (2,)."""
    w = 2 * math.pi * freq
    t = np.asarray(t, dtype=float)
    return np.stack([centre[0] + radius * np.sin(w * t), centre[1] + radius * np.cos(w * t)], -1)


def observe(controller: MPCController, t: float, q: np.ndarray, path) -> Observation:
    """An observation with the exact preview of ``path``."""
    steps = t + DT * np.arange(1, controller.horizon + 1)
    return Observation(t, DT, q, path(t), np.zeros(2), path(steps), None)


def run_kinematic(controller: MPCController, q: np.ndarray, path, ticks: int):
    """Integrate the commands exactly; return tool errors at t + dt and the statuses."""
    errors, statuses = [], []
    for k in range(ticks):
        t = k * DT
        cmd = controller.command(observe(controller, t, q, path))
        assert np.all(np.isfinite(cmd.qdot)) and np.allclose(cmd.q_ref, q + cmd.qdot * DT)
        q = q + cmd.qdot * DT
        errors.append(float(np.linalg.norm(ARM.forward(q) - path(t + DT))))
        statuses.append(cmd.status)
    return np.array(errors), statuses, q


# ---------------------------------------------------------------------------- model
@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3))
def test_casadi_model_matches_arm_and_finite_differences(values):
    q = np.array(values)
    q[2] = abs(q[2]) * 0.1
    model = HorizonKinematics(ARM, 1)
    point, jac = model.evaluate(q[None])
    np.testing.assert_allclose(point[0], ARM.forward(q), atol=1e-12)
    eps = 1e-6
    fd = np.column_stack(
        [(ARM.forward(q + eps * e) - ARM.forward(q - eps * e)) / (2 * eps) for e in np.eye(3)]
    )
    np.testing.assert_allclose(jac[0], fd, atol=1e-7)


def test_casadi_model_evaluates_a_batch_of_nodes():
    Q = ARM.middle + np.random.default_rng(1).normal(0, 0.1, (7, 3))
    points, jac = HorizonKinematics(ARM, 7).evaluate(Q)
    np.testing.assert_allclose(points, ARM.forward_batch(Q), atol=1e-12)
    np.testing.assert_allclose(jac, ARM.jacobian_batch(Q), atol=1e-12)


# ---------------------------------------------------------------------------- grid
@pytest.mark.parametrize(
    "dt, horizon, step", [(0.01, 1.0, 0.1), (0.01, 1.0, 0.05), (0.02, 0.5, 0.2)]
)
def test_grid_starts_with_the_period_and_covers_the_horizon(dt, horizon, step):
    grid = HorizonGrid.build(dt, horizon, step)
    assert grid.durations[0] == dt
    assert math.isclose(grid.times[-1], horizon, rel_tol=1e-12)
    assert np.all(grid.durations[1:] <= step + 1e-12)
    assert grid.intervals == 1 + math.ceil((horizon - dt) / step - 1e-9)


def test_grid_rejects_a_horizon_shorter_than_the_period():
    with pytest.raises(InvalidInputError):
        HorizonGrid.build(0.01, 0.005, 0.1)


# ---------------------------------------------------------------------------- tracking
def test_perfect_preview_tracks_a_reachable_path_to_solver_tolerance():
    mpc = patient_mpc(ARM, CYL)  # daqp: an exact active-set solution
    q0 = ARM.inverse(circle(0.0), delta=0.2)
    mpc.reset(q0)
    errors, statuses, _ = run_kinematic(mpc, q0, circle, 150)
    assert errors[5:].max() < 1e-6
    assert statuses[-1] is Status.MET
    assert not mpc.plan.active  # no hard limit is active anywhere in the plan


def test_planned_positions_integrate_the_planned_velocities():
    mpc = patient_mpc(ARM, CYL)
    q0 = ARM.inverse(circle(0.0), delta=0.2)
    mpc.reset(q0)
    mpc.command(observe(mpc, 0.0, q0, circle))
    plan = mpc.plan
    d = np.diff(plan.times)
    np.testing.assert_allclose(plan.q[1:], plan.q[:-1] + d[:, None] * plan.qdot, atol=1e-12)
    np.testing.assert_allclose(plan.q[0], q0)


def test_preview_is_interpolated_onto_the_nodes_and_held_beyond_its_end():
    mpc = patient_mpc(ARM, CYL)
    q0 = ARM.inverse([1.2, 1.0], delta=0.2)
    mpc.reset(q0)
    start = ARM.forward(q0)
    v = np.array([0.05, -0.02])
    short = 30  # samples: 0.3 s of a 1 s horizon

    def line(t):
        return start + np.multiply.outer(np.asarray(t), v)

    preview = line(DT * np.arange(1, short + 1))
    mpc.command(Observation(0.0, DT, q0, start, v, preview, None))
    node_t = mpc.plan.times[1:]
    expected = line(np.minimum(node_t, short * DT))
    np.testing.assert_allclose(mpc.plan.target, expected, atol=1e-12)


@pytest.mark.parametrize("shift", [0.0, DT, 0.037, 0.5, 0.95])
def test_the_last_plan_is_shifted_by_linear_interpolation_and_extended_past_its_end(shift):
    mpc = patient_mpc(ARM, CYL)
    q0 = ARM.inverse(circle(0.0), delta=0.2)
    mpc.reset(q0)
    mpc.command(observe(mpc, 0.0, q0, circle))
    plan = mpc.plan
    old = plan.times - plan.t
    at = shift + old
    expected = np.column_stack(
        [np.interp(at, old, plan.q[:, j]) for j in range(ARM.n)]
    ) + np.maximum(at - old[-1], 0.0)[:, None] * plan.qdot[-1]
    np.testing.assert_allclose(
        mpc._anchored(plan.t + shift, plan.q, expected[0]), expected, atol=1e-12
    )
    offset = np.array([0.01, -0.02, 0.003])  # anchored elsewhere: the whole series moves
    np.testing.assert_allclose(
        mpc._anchored(plan.t + shift, plan.q, expected[0] + offset), expected + offset,
        atol=1e-12,
    )
    assert mpc._anchored(plan.t - 0.001, plan.q, q0) is None
    assert mpc._anchored(plan.t + old[-1] + 0.001, plan.q, q0) is None


def test_no_preview_holds_the_current_target():
    mpc = patient_mpc(ARM, CYL)
    q0 = ARM.inverse([1.2, 1.0], delta=0.2)
    mpc.reset(q0)
    target = ARM.forward(q0) + [0.002, 0.0]
    mpc.command(Observation(0.0, DT, q0, target, np.zeros(2), None, None))
    err = ARM.forward(q0) - target
    shaped = target + np.outer(np.exp(-mpc.feedback_gain * mpc.plan.times[1:]), err)
    np.testing.assert_allclose(mpc.plan.target, shaped, atol=1e-12)


# ---------------------------------------------------------------------------- hard limits
def _check_plan_inside(mpc: MPCController, q0: np.ndarray, limits) -> None:
    plan = mpc.plan
    tol = 1e-9
    assert np.all(plan.q[1:] >= LOWER - tol) and np.all(plan.q[1:] <= UPPER + tol)
    assert np.all(np.abs(plan.qdot) <= ARM.velocity_limit * (1 + 1e-9))
    # The commanded interval satisfies every limit's rows exactly (valve and pump flow too).
    for limit in limits:
        rows = limit.rows(q0, DT)
        G, h = rows.G[0], rows.h[0]
        assert np.all(G @ plan.qdot[0] <= h + 1e-9 * (1 + np.abs(h))), limit.name


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3),
    st.floats(-1.5, 2.5),
    st.floats(-0.5, 2.5),
)
# Joints 1 and 2 at their lower limits, target out of reach: daqp's warm start leaves a limit
# by 4e-9 on a horizon QP (Hessian condition ~5e8) the exact solver cannot solve to 1e-9 either;
# daqp started cold can, and the repair falls back to it.
@example(fractions=[1e-05, 0.0, 0.37890625], tx=0.0, ty=0.0)
def test_the_plan_never_leaves_the_hard_limits(fractions, tx, ty):
    q0 = LOWER + np.array(fractions) * (UPPER - LOWER)
    mpc = patient_mpc(ARM, CYL)
    mpc.reset(q0)
    limits = default_limits(ARM, CYL)
    target = np.array([tx, ty])  # anywhere: often unreachable, often far
    q = q0
    for k in range(4):
        cmd = mpc.command(Observation(k * DT, DT, q, target, np.zeros(2), None, None))
        assert cmd.status is not Status.FAILED
        _check_plan_inside(mpc, q, limits)
        q = cmd.q_ref


def test_a_fast_path_is_held_inside_the_speed_and_flow_limits():
    fast = lambda t: circle(t, radius=0.25, freq=1.2)  # noqa: E731  (~1.9 m/s: too fast)
    mpc = patient_mpc(ARM, CYL)
    q0 = ARM.inverse(fast(0.0), delta=0.2)
    mpc.reset(q0)
    limits = default_limits(ARM, CYL)
    q = q0
    statuses = []
    for k in range(60):
        cmd = mpc.command(observe(mpc, k * DT, q, fast))
        _check_plan_inside(mpc, q, limits)
        statuses.append(cmd.status)
        q = cmd.q_ref
    assert Status.TASK_RELAXED in statuses


def test_a_daqp_success_flag_other_than_1_is_a_verified_plan_not_a_failure():
    # On this cold start (found by benchmarks/bench_mpc.py's random problems) daqp 0.11
    # returns exit flag 4 with the exact solver's optimum; it used to be read as FAILED.
    q = np.array([1.5401494280757355, -1.5144816111165993, 0.18864264753253496])
    target = np.array([-1.2781506867371122, 0.46084577052935805])  # out of reach
    mpc = patient_mpc(ARM, CYL, backend="daqp")
    mpc.reset(q)
    cmd = mpc.command(Observation(0.0, DT, q, target, np.zeros(2), None, None))
    assert cmd.status is Status.TASK_RELAXED
    exact = make_workspace("exact").solve_problem(mpc.workspace.problem)
    np.testing.assert_allclose(mpc.workspace.last.x, exact.x, atol=1e-8)


def test_unreachable_target_gives_the_relaxed_status():
    mpc = patient_mpc(ARM, CYL)
    q0 = ARM.inverse([1.2, 1.0], delta=0.2)
    mpc.reset(q0)
    far = np.array([3.5, 0.0])  # beyond the arm's reach
    q = q0
    for k in range(5):
        cmd = mpc.command(Observation(k * DT, DT, q, far, np.zeros(2), None, None))
        assert cmd.status is Status.TASK_RELAXED
        q = cmd.q_ref
    assert np.all(np.isfinite(q))


def test_a_limit_met_target_near_the_stroke_end_is_limited_not_relaxed():
    # delta at its stroke end; the task can be met by the revolute joints alone, so the
    # redundancy absorbs the limit while the posture term pushes delta into it.
    q0 = np.array([math.radians(90), math.radians(-90), CYL.joint_upper[2]])
    mpc = patient_mpc(ARM, CYL, posture=0.0)
    mpc.reset(q0)
    target = ARM.forward(q0) + [0.0, 0.0]
    statuses = []
    q = q0
    v = np.array([0.1, 0.0])
    for k in range(20):
        t = k * DT
        goal = lambda s: target + np.multiply.outer(np.asarray(s), v)  # noqa: E731
        steps = t + DT * np.arange(1, mpc.horizon + 1)
        cmd = mpc.command(Observation(t, DT, q, goal(t), v, goal(steps), None))
        statuses.append(cmd.status)
        q = cmd.q_ref
    assert q[2] <= CYL.joint_upper[2] + 1e-9
    assert Status.TASK_RELAXED not in statuses[3:]


class Contradiction(Limit):
    """Rows no velocity satisfies: qdot_0 <= -1 and -qdot_0 <= -1."""

    name = "contradiction"
    n = 3

    def rows(self, state, dt):
        B = self.configuration(state).batch
        G = np.broadcast_to(np.array([[1.0, 0, 0], [-1.0, 0, 0]]), (B, 2, 3))
        return Constraint(G.copy(), np.full((B, 2), -1.0))


@pytest.mark.parametrize("backend", BACKENDS)
def test_an_infeasible_problem_fails_safely(backend):
    limits = [JointVelocityLimit(ARM.velocity_limit), Contradiction()]
    mpc = patient_mpc(ARM, limits=limits, backend=backend)
    q0 = ARM.inverse([1.2, 1.0], delta=0.2)
    mpc.reset(q0)
    cmd = mpc.command(Observation(0.0, DT, q0, ARM.forward(q0), np.zeros(2), None, None))
    assert cmd.status is Status.FAILED
    np.testing.assert_array_equal(cmd.qdot, np.zeros(3))
    np.testing.assert_array_equal(cmd.q_ref, q0)
    assert mpc.plan is None


# ---------------------------------------------------------------------------- warm start
def _recorded_problems(ticks: int = 40):
    """The horizon QPs of a run with active limits (a fast path), as solved by the controller."""
    fast = lambda t: circle(t, radius=0.25, freq=1.0)  # noqa: E731
    mpc = patient_mpc(ARM, CYL, backend="daqp")
    problems = []
    solve = mpc.workspace.solve_problem

    def record(problem):
        problems.append(problem)
        return solve(problem)

    mpc.workspace.solve_problem = record
    q = ARM.inverse(fast(0.0), delta=0.2)
    mpc.reset(q)
    for k in range(ticks):
        q = mpc.command(observe(mpc, k * DT, q, fast)).q_ref
    return problems[3:]  # after the cold start's SQP iterations


@pytest.mark.parametrize("backend", BACKENDS)
def test_warm_start_reduces_iterations(backend):
    problems = _recorded_problems()
    generous = SolveLimits(time_budget=5.0)  # iterations are counted here, not time
    warm, cold = make_workspace(backend, generous), make_workspace(backend, generous)
    it_warm = it_cold = 0
    for problem in problems:
        a = warm.solve_problem(problem)
        cold.reset()
        c = cold.solve_problem(problem)
        assert a.found and c.found
        np.testing.assert_allclose(a.x, c.x, atol=1e-6 if backend == "daqp" else 1e-3)
        it_warm += a.iterations
        it_cold += c.iterations
    assert it_warm < it_cold


def test_backends_agree_on_the_same_problem():
    problem = _recorded_problems(12)[-1]
    assert isinstance(problem, QPProblem)
    generous = SolveLimits(time_budget=5.0)
    xs = {name: make_workspace(name, generous).solve_problem(problem).x for name in BACKENDS}
    for name, x in xs.items():
        np.testing.assert_allclose(x, xs["daqp"], atol=1e-3, err_msg=name)


# ---------------------------------------------------------------------------- factory and API
def test_make_mpc_accepts_both_call_forms_and_every_variant():
    servo = ServoDynamics(*(np.full(3, x) for x in (15.0, 0.7, 0.5, 20.0, 1e-3)))
    for variant in VARIANTS:
        extra = {"dynamics": servo} if variant == "mpc-servo" else {}
        a = make_mpc(ARM, CYL, variant=variant, **extra)
        b = make_mpc(variant, ARM, cylinders=CYL, dt=DT, **extra)
        assert isinstance(a, Controller) and a.name == b.name == variant
        assert a.horizon == b.horizon == 100  # 1 s of preview at 100 Hz
    assert make_mpc(ARM, horizon=0.5, dt=0.02).horizon == 25


@pytest.mark.parametrize(
    "call, error",
    [
        (lambda: make_mpc(ARM, CYL, colour="red"), UnknownOptionError),
        (lambda: make_mpc("mpc-psychic", ARM), UnknownChoiceError),
        (lambda: make_mpc(ARM, backend="gurobi"), UnknownChoiceError),
        (lambda: make_mpc(ARM, horizon=-1.0), InvalidInputError),
        (lambda: make_mpc(ARM, iterations=0), InvalidInputError),
        (lambda: make_mpc(ARM, tracking=0.0), InvalidInputError),
        (lambda: make_mpc(), InvalidInputError),
        (lambda: make_mpc(ARM, limits=[object()]), InvalidInputError),
    ],
)
def test_bad_arguments_raise_typed_errors(call, error):
    with pytest.raises(error):
        call()


def test_bad_observation_raises():
    mpc = patient_mpc(ARM, CYL)
    q0 = ARM.middle
    with pytest.raises(InvalidInputError):
        mpc.command(Observation(0.0, DT, q0[:2], np.zeros(2), np.zeros(2)))
    with pytest.raises(InvalidInputError):
        mpc.command(Observation(0.0, DT, q0, np.zeros(2), np.zeros(2), np.zeros((5, 3)), None))


def test_another_period_rebuilds_the_horizon():
    mpc = patient_mpc(ARM, CYL)
    q0 = ARM.inverse(circle(0.0), delta=0.2)
    mpc.reset(q0)
    cmd = mpc.command(Observation(0.0, 0.02, q0, circle(0.0), np.zeros(2), None, None))
    assert mpc.grid.durations[0] == 0.02 and mpc.horizon == 50
    np.testing.assert_allclose(cmd.q_ref, q0 + 0.02 * cmd.qdot)


def test_only_position_limits_become_coupled_rows():
    mpc = patient_mpc(ARM, CYL)
    assert [lim.name for lim in mpc.qp.coupled] == ["joint_position", "cylinder_stroke"]
    assert [lim.name for lim in mpc.qp.fixed] == ["joint_velocity", "valve_flow"]
    assert [lim.name for lim in mpc.qp.general] == ["pump_flow"]


def test_joint_limits_only_arm_runs_without_cylinders():
    limits = [JointPositionLimit(ARM.lower, ARM.upper), JointVelocityLimit(ARM.velocity_limit)]
    mpc = patient_mpc(ARM, limits=limits)
    q0 = ARM.inverse(circle(0.0), delta=0.2)
    mpc.reset(q0)
    errors, _, _ = run_kinematic(mpc, q0, circle, 40)
    assert errors[5:].max() < 2e-5


def test_closed_loop_episode_through_the_runner():
    sim = pytest.importorskip("redundancy.sim")
    scenario = sim.Scenario(
        controller="mpc-oracle", plant="kinematic", trajectory="circle", sea_state="still",
        duration=2.0, settle=0.5,
    )
    result = sim.run_episode(scenario)
    assert result.metrics["violation_steps"] == 0
    assert result.metrics["failed_steps"] == 0
    assert result.metrics["rms_error_m"] < 1e-4


def test_oracle_preview_is_not_mixed_with_an_estimated_current_target():
    # The oracle's preview is the true path; obs.target carries a constant estimator error.
    mpc = patient_mpc(ARM, CYL, variant="mpc-oracle")
    q = ARM.inverse(circle(0.0), delta=0.2)
    mpc.reset(q)
    offset = np.array([0.01, -0.02])
    errors = []
    for k in range(60):
        t = k * DT
        steps = t + DT * np.arange(1, mpc.horizon + 1)
        cmd = mpc.command(Observation(t, DT, q, circle(t) + offset, np.zeros(2), circle(steps)))
        q = cmd.q_ref
        errors.append(np.linalg.norm(ARM.forward(q) - circle(t + DT)))
    assert max(errors[5:]) < 1e-4
