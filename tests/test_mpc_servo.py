"""Tests of redundancy.mpc.servo: the servo model in the horizon, its plan and its closed loop."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import redundancy as rd
from redundancy.controller import Observation
from redundancy.errors import InvalidInputError
from redundancy.limits import default_limits, working_box
from redundancy.mpc import (
    HorizonGrid,
    ServoDynamics,
    ServoMPCController,
    ServoObserver,
    ServoPrediction,
    make_mpc,
)

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
DT = 0.01
LOWER, UPPER = working_box(ARM, CYL)
SERVO = ServoDynamics(
    np.array([40.0, 12.0, 55.0]),
    np.array([1.2, 0.6, 2.3]),
    np.array([0.3, 0.7, 0.09]),
    np.array([16.0, 14.0, 14.0]),
    np.array([8.7e-4, 8.7e-4, 3.6e-4]),
)


def _ode(servo: ServoDynamics, s0: np.ndarray, u: np.ndarray, durations: np.ndarray):
    """Integrate r' = u, y'' = w^2 (r - y) + 2 zeta w (u - y') with solve_ivp, per interval."""
    w, z = servo.natural_frequency, servo.damping
    s = s0.copy()
    out = [s.copy()]
    for uk, d in zip(u, durations, strict=True):

        def rhs(_t, x, uk=uk):
            x = x.reshape(3, 3)  # joints x (r, y, ydot)
            acc = w * w * (x[:, 0] - x[:, 1]) + 2 * z * w * (uk - x[:, 2])
            return np.stack([uk, x[:, 2], acc], axis=1).ravel()

        sol = solve_ivp(rhs, (0.0, d), s.ravel(), rtol=1e-11, atol=1e-13)
        s = sol.y[:, -1].reshape(3, 3)
        out.append(s.copy())
    return np.array(out)


def test_condensed_prediction_matches_integrating_the_model_ode():
    grid = HorizonGrid.build(DT, 1.0, 0.1)
    scale = ARM.velocity_limit
    pred = ServoPrediction(SERVO, grid.durations, scale, subsamples=2)
    rng = np.random.default_rng(3)
    s0 = np.stack([LOWER + 0.3, LOWER + 0.28, rng.normal(0, 0.1, 3)], axis=1)
    z = rng.uniform(-1, 1, 3 * grid.intervals)
    u = z.reshape(-1, 3) * scale
    reference = _ode(SERVO, s0, u, grid.durations)
    np.testing.assert_allclose(pred.nodes(s0, z), reference, atol=1e-8)
    # The check points inside the intervals.
    points = np.einsum("pnij,nj->pni", pred.point_s0, s0) + pred.point_z @ z
    for p in range(pred.P):
        k, tau = pred.point_interval[p], pred.point_tau[p]
        expect = _ode(SERVO, reference[k], u[k : k + 1], np.array([tau]))[-1]
        np.testing.assert_allclose(points[p], expect, atol=1e-8)
    # A ramp is followed without lag once the transient has gone (the feed-forward).
    ramp = SERVO.simulate(np.zeros((3, 3)), np.tile([0.1, 0.1, 0.05], (300, 1)), np.full(300, DT))
    np.testing.assert_allclose(ramp[-1, :, 1], ramp[-1, :, 0], atol=1e-6)


def test_observer_recovers_the_speed_of_a_simulated_servo():
    obs = ServoObserver(SERVO, DT, accel_noise=2.0)
    q0 = 0.5 * (LOWER + UPPER)
    obs.reset(q0)
    u = np.tile([0.2, -0.3, 0.05], (80, 1))
    truth = SERVO.simulate(np.stack([q0, q0, np.zeros(3)], 1), u, np.full(80, DT))
    for k in range(80):
        est = obs.update(u[k], truth[k + 1, :, 0], truth[k + 1, :, 1])
    np.testing.assert_allclose(est[:, 2], truth[-1, :, 2], atol=1e-3)
    np.testing.assert_allclose(est[:, 1], truth[-1, :, 1], atol=1e-5)


def test_the_default_observer_does_not_turn_encoder_counts_into_speed():
    """On the model's own motion read through the encoders (quantised), the default observer's
    speed is within 0.005 rad/s rms of the truth; a process noise of 2 gave ~0.05 rad/s, the
    encoder step over one period."""
    t = np.arange(2000) * DT
    u = np.stack([0.2 * np.sin(1.3 * t), 0.3 * np.cos(0.9 * t), 0.05 * np.sin(2.1 * t)], axis=1)
    q0 = 0.5 * (LOWER + UPPER)
    truth = SERVO.simulate(np.stack([q0, q0, np.zeros(3)], 1), u, np.full(len(t), DT))
    resolution = np.array([8.7266e-4, 8.7266e-4, 3.6084e-4])

    def speed_error(observer: ServoObserver) -> np.ndarray:
        observer.reset(q0)
        errors = []
        for k in range(len(t)):
            reading = np.round(truth[k + 1, :, 1] / resolution) * resolution
            estimate = observer.update(u[k], truth[k + 1, :, 0], reading)
            errors.append(estimate[:, 2] - truth[k + 1, :, 2])
        return np.sqrt(np.mean(np.square(errors[100:]), axis=0))

    assert np.all(speed_error(ServoObserver(SERVO, DT)) < 0.005)
    assert np.all(speed_error(ServoObserver(SERVO, DT, accel_noise=2.0)) > 0.01)


def _servo_mpc(**options) -> ServoMPCController:
    return make_mpc("mpc-servo", ARM, CYL, dt=DT, dynamics=SERVO, **options)


def _pulled_to_the_bounds(mpc, servo, seed, steps, spread=(0.05, 0.95)):
    """Drive ``mpc`` toward a random target far outside the reach from a random start, the
    "plant" being the servo model itself; yields each command with the servo state before it
    and after it."""
    rng = np.random.default_rng(seed)
    q = LOWER + rng.uniform(*spread, 3) * (UPPER - LOWER)
    mpc.reset(q)
    target = rng.uniform([-1.5, -0.5], [2.5, 2.5])
    s = np.stack([q, q, np.zeros(3)], axis=1)
    for k in range(steps):
        cmd = mpc.command(Observation(k * DT, DT, s[:, 1], target, np.zeros(2), None, None))
        assert mpc.plan is not None
        after = servo.simulate(s, cmd.qdot[None], np.array([DT]))[-1]
        yield cmd, after
        s = after


@pytest.mark.parametrize("seed", range(6))
def test_the_plan_keeps_the_predicted_actual_positions_inside(seed):
    """Targets far outside the reach pull toward the bounds; the predicted motion stays in."""
    mpc = _servo_mpc()
    for cmd, after in _pulled_to_the_bounds(mpc, SERVO, seed, 30):
        plan = mpc.plan
        solved = mpc.workspace.problem  # presolved: its rows keyed, one key per row
        assert solved.row_keys.shape == solved.h.shape and np.all(np.diff(solved.row_keys) > 0)
        tol = 1e-9
        for series in (plan.q, plan.reference):
            assert np.all(series >= LOWER - tol) and np.all(series <= UPPER + tol)
        # Between the nodes too (the check points), recomputed from the plan's commands.
        z = (plan.qdot / ARM.velocity_limit).ravel()
        pred = mpc.qp.prediction
        points = np.einsum("pnij,nj->pni", pred.point_s0, mpc.observer.state) + pred.point_z @ z
        assert np.all(points[:, :, 1] >= LOWER - tol) and np.all(points[:, :, 1] <= UPPER + tol)
        assert np.all(cmd.q_ref >= LOWER) and np.all(cmd.q_ref <= UPPER)
        # The "plant" is the model itself: the predicted actual motion is the actual one.
        assert np.all(after[:, 1] >= LOWER - 1e-9) and np.all(after[:, 1] <= UPPER + 1e-9)


def test_the_strict_command_window_gives_way_when_only_a_stop_keeps_the_limit():
    """Moving at 0.25 rad/s 1 mrad from the upper bound: the strict window (at most 0.01
    rad/s of change) would carry the joint past it, so the default window's stop is used."""
    from redundancy.limits import CommandAccelLimit, PlantSignals

    window = CommandAccelLimit(np.full(3, 1.0))
    mpc = _servo_mpc(commanded_limits=[window])
    q = 0.5 * (LOWER + UPPER)
    q[0] = UPPER[0] - 1e-3
    mpc.reset(q)
    last = np.array([0.25, 0.0, 0.0])
    signals = PlantSignals(np.full(3, 3e6), np.zeros(3), last)
    target = ARM.forward(q)
    cmd = mpc.command(Observation(0.0, DT, q, target, np.zeros(2), None, None, signals))
    assert cmd.status not in (rd.Status.FAILED, rd.Status.RECOVERING)  # the actual rows kept
    assert cmd.qdot[0] < last[0] - 1.0 * DT  # outside the strict window: it stopped
    assert np.all(cmd.q_ref <= UPPER) and np.all(cmd.q_ref >= LOWER)
    # The window is left as it was made: the default one.
    lo, hi = window.bounds(q, DT)
    assert lo[0][0] == pytest.approx(0.0) and hi[0][0] == pytest.approx(0.26)
    with pytest.raises(InvalidInputError, match="strict_window"):
        _servo_mpc(strict_window=1)


def test_mpc_servo_needs_its_model():
    with pytest.raises(InvalidInputError, match="dynamics"):
        make_mpc("mpc-servo", ARM, CYL)
    with pytest.raises(InvalidInputError, match="mpc-servo"):
        make_mpc(ARM, CYL, dynamics=SERVO)
    with pytest.raises(InvalidInputError, match="rate_limit"):
        ServoDynamics(*(np.full(3, x) for x in (15.0, 0.7, -0.5, 20.0, 1e-3)))
    assert _servo_mpc(limits=default_limits(ARM, CYL)).name == "mpc-servo"


@pytest.fixture(scope="module")
def plant_servo():
    from redundancy.episode.controllers import thesis_servo_dynamics

    return thesis_servo_dynamics()


@pytest.fixture(scope="module")
def held_out_run(plant_servo):
    """Commands ``u (K, 3)`` the model was not fitted on, and the plant's references, true
    positions and speeds ``(K + 1, 3)`` under them."""
    plant = rd.plant.HydraulicPlant.thesis()
    q0 = 0.5 * (LOWER + UPPER)
    plant.reset(q0)
    rng = np.random.default_rng(11)
    draws = rng.uniform(-0.5, 0.5, (8, 3)) * plant_servo.rate_limit
    u = np.repeat(np.stack([draws, -draws], 1).reshape(-1, 3), 15, axis=0)
    r, t = q0.copy(), plant.t
    ref, q, qd = [q0.copy()], [q0.copy()], [np.zeros(3)]
    for uk in u:
        r = r + uk * DT
        sample = plant.advance(t, DT, r, uk)
        t = sample.t
        ref.append(r.copy())
        q.append(np.asarray(sample.q))
        qd.append(np.asarray(sample.qdot))
    return (u, *map(np.array, (ref, q, qd)))


def test_the_model_predicts_the_plant_better_than_the_reference(plant_servo, held_out_run):
    """On the hydraulic plant, a command sequence the model was not fitted on: the model's
    0.5 s predictions from the true state beat taking the reference as the position."""
    u, ref, q, qd = held_out_run
    model_err, ref_err = [], []
    for k0 in range(0, u.shape[0] - 50, 10):
        s0 = np.stack([ref[k0], q[k0], qd[k0]], axis=1)
        p = plant_servo.simulate(s0, u[k0 : k0 + 50], np.full(50, DT))[:, :, 1]
        model_err.append(np.abs(p - q[k0 : k0 + 51]).max(axis=0))
        ref_err.append(np.abs(ref[k0 : k0 + 51] - q[k0 : k0 + 51]).max(axis=0))
    model_err, ref_err = np.mean(model_err, 0), np.mean(ref_err, 0)
    assert np.all(model_err < ref_err), (model_err, ref_err)


def test_the_identified_prediction_error_bounds_held_out_predictions(plant_servo, held_out_run):
    """The margin the MPC adds (ServoDynamics.prediction_error, measured on the fitting
    test) bounds the model's 0.1 s predictions on commands it was not measured on."""
    u, ref, q, qd = held_out_run
    steps = 10  # the fitting test's hold, 0.1 s
    worst = np.zeros(3)
    for k in range(u.shape[0] - steps):
        s0 = np.stack([ref[k], q[k], qd[k]], axis=1)
        ahead = plant_servo.simulate(s0, u[k : k + steps], np.full(steps, DT))[-1, :, 1]
        worst = np.maximum(worst, np.abs(ahead - q[k + steps]))
    error = plant_servo.prediction_error
    assert np.all(error > 0.0)
    assert np.all(worst <= error), (worst, error)
    assert np.argmax(error) == 1  # the second joint, whose hydraulic mode the model lacks


def test_servo_dynamics_rate_limits_default_to_the_rate_limit_both_ways():
    np.testing.assert_array_equal(SERVO.rate_limits, np.tile(SERVO.rate_limit, (2, 1)))
    for bad in ([[0.3, 0.7, 0.09]], [[0.3, 0.7, 0.09], [0.3, 0.0, 0.09]]):
        with pytest.raises(InvalidInputError, match="rate_limits"):
            ServoDynamics(
                SERVO.natural_frequency, SERVO.damping, SERVO.rate_limit, SERVO.accel_limit,
                SERVO.resolution, rate_limits=np.array(bad),
            )


def test_the_plan_moves_each_way_within_that_ways_rate_limit():
    """A servo twice as fast toward its lower bounds: the planned commands use the faster
    way where the targets ask for it and never exceed either way's limit."""
    down = 2.0 * SERVO.rate_limit
    servo = ServoDynamics(
        SERVO.natural_frequency, SERVO.damping, SERVO.rate_limit, SERVO.accel_limit,
        SERVO.resolution, rate_limits=np.stack([down, SERVO.rate_limit]),
    )
    fastest_down = np.zeros(3)
    for seed in range(6):
        mpc = make_mpc("mpc-servo", ARM, CYL, dt=DT, dynamics=servo)
        for _ in _pulled_to_the_bounds(mpc, servo, seed, 40, spread=(0.2, 0.8)):
            planned = mpc.plan.qdot
            assert np.all(planned <= servo.rate_limits[1] + 1e-9)
            assert np.all(planned >= -servo.rate_limits[0] - 1e-9)
            fastest_down = np.maximum(fastest_down, -planned.min(axis=0))
    assert np.any(fastest_down > 1.2 * SERVO.rate_limit), fastest_down


def test_servo_dynamics_refuses_a_negative_prediction_error():
    assert np.all(SERVO.prediction_error == 0.0)
    with pytest.raises(InvalidInputError, match="prediction_error"):
        ServoDynamics(
            SERVO.natural_frequency, SERVO.damping, SERVO.rate_limit, SERVO.accel_limit,
            SERVO.resolution, prediction_error=np.array([0.0, -1e-3, 0.0]),
        )


@pytest.mark.parametrize(
    ("trajectory", "duration"),
    [
        ("circle", 3.0),
        # At its first corner (5.7 s) the plan held the speed limits and then stopped a joint
        # within one period: the servo transients took the pump to 1.13x its capacity.
        ("square-corners", 6.5),
    ],
)
def test_a_short_stretched_hydraulic_episode_keeps_every_limit(
    plant_servo, trajectory, duration
):
    """No actual or commanded position past a limit, the pump within its capacity."""
    from redundancy.episode import Scenario, run_episode

    scenario = Scenario(
        method="mpc-servo",
        controller="mpc-servo",
        plant="hydraulic",
        trajectory=trajectory,
        size="stretched",
        sea_state="still",
        duration=duration,
        settle=1.0,
    )
    result = run_episode(scenario)
    assert result.metrics["violation_steps"] == 0
    assert result.metrics["cmd_violation_steps"] == 0
    assert result.metrics["pump_peak_ratio"] <= 1.0
    q = result.q
    assert np.all(q >= LOWER - 1e-9) and np.all(q <= UPPER + 1e-9)
