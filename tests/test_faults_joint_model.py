"""The joint monitor's servo model, its adaptive residual limit, and the braking hold."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from redundancy.controller import Command
from redundancy.faults.joints import (
    CHANGE_MEMORY,
    RESIDUAL_LIMIT,
    RESIDUAL_SAMPLES,
    TRANSIENT_TIME,
    JointMonitor,
)
from redundancy.faults.session import FaultSession

DT = 0.01
RESOLUTION = np.array([8.7e-4, 8.7e-4, 3.6e-4])


def _monitor(bandwidth):
    return JointMonitor(
        np.array([-2.0, -2.0, 0.0]),
        np.array([2.0, 2.0, 0.5]),
        np.array([1.0, 1.0, 0.3]),
        RESOLUTION,
        DT,
        bandwidth,
    )


def _servo_loop(y0, pieces, bandwidth):
    """``dy/dt = u + w (r(t) - y)`` integrated numerically over the pieces (an independent
    reference for the closed form the monitor uses)."""
    y = np.array(y0, dtype=float)
    for span, q_ref, qdot in pieces:
        start = q_ref - qdot * span

        def rhs(t, yy, start=start, qdot=qdot):
            return qdot + bandwidth * (start + qdot * t - yy)

        y = solve_ivp(rhs, (0.0, span), y, rtol=1e-11, atol=1e-13).y[:, -1]
    return y


def test_the_prediction_is_the_servo_loop_with_feed_forward_over_each_piece():
    bandwidth = np.array([15.0, 10.0, 25.0])
    y0 = np.array([0.1, -0.5, 0.2])
    pieces = [  # a reference step between the pieces, as a late command brings
        (0.004, np.array([0.103, -0.498, 0.2005]), np.array([0.4, -0.2, 0.05])),
        (0.006, np.array([0.1, -0.5, 0.201]), np.array([-0.3, 0.1, 0.02])),
    ]
    monitor = _monitor(bandwidth)
    assert np.allclose(monitor.predict(y0, pieces), _servo_loop(y0, pieces, bandwidth), atol=1e-10)
    # one piece by hand: the error r - y decays by exp(-w d) while the reference ramps
    span, q_ref, qdot = pieces[0]
    by_hand = q_ref - (q_ref - qdot * span - y0) * np.exp(-bandwidth * span)
    assert np.allclose(_monitor(bandwidth).predict(y0, pieces[:1]), by_hand, rtol=0, atol=1e-15)


def test_the_kinematic_prediction_integrates_the_commanded_speed():
    y0 = np.array([0.1, -0.5, 0.2])
    pieces = [(0.003, np.full(3, 9.0), np.array([0.4, -0.2, 0.05])),
              (0.007, np.full(3, -9.0), np.array([-0.3, 0.1, 0.02]))]
    expected = y0 + 0.003 * pieces[0][2] + 0.007 * pieces[1][2]
    assert np.allclose(_monitor(None).predict(y0, pieces), expected, atol=1e-15)


def _drift_run(bias, speeds):
    """Readings off the prediction by ``bias`` every period, under commanded ``speeds (K, 3)``;
    the periods at which each joint's residual alarm fires."""
    monitor = _monitor(np.full(3, 15.0))
    q = np.array([0.1, -0.5, 0.2])
    prediction = None
    fired: dict[int, int] = {}
    for k, speed in enumerate(speeds):
        reasons = monitor.check(q, prediction)
        for j, reason in enumerate(reasons):
            if reason:
                assert reason == "residual"
                fired.setdefault(j, k)
        q_ref = q + speed * DT
        prediction = monitor.predict(q, [(DT, q_ref, speed)])
        q = prediction + bias
    return fired


def test_a_steady_drift_past_the_limit_fires_within_the_window():
    bias = 1.2 * np.asarray(RESIDUAL_LIMIT) / RESIDUAL_SAMPLES
    at_rest = np.zeros((3 * CHANGE_MEMORY, 3))
    fired = _drift_run(bias, at_rest)
    assert set(fired) == {0, 1, 2}
    # the first check has no prediction; the sum passes the limit at its 9th or 10th sample
    assert all(RESIDUAL_SAMPLES - 1 <= k <= RESIDUAL_SAMPLES + 1 for k in fired.values())
    assert _drift_run(0.8 * np.asarray(RESIDUAL_LIMIT) / RESIDUAL_SAMPLES, at_rest) == {}
    # setting off from rest widens the limit by TRANSIENT_TIME * |u| (at least the limit
    # here) until that change has left the memory: then the steady drift fires
    speeds = np.tile([0.2, -0.25, 0.08], (3 * CHANGE_MEMORY, 1))
    assert np.all(TRANSIENT_TIME * np.abs(speeds[0]) >= np.asarray(RESIDUAL_LIMIT))
    fired = _drift_run(bias, speeds)
    assert all(CHANGE_MEMORY - 1 <= k <= CHANGE_MEMORY + 1 for k in fired.values())
    assert set(fired) == {0, 1, 2}


def test_the_limit_widens_by_the_transient_time_per_unit_speed_change():
    bias = 1.2 * np.asarray(RESIDUAL_LIMIT) / RESIDUAL_SAMPLES
    # the commanded speed changes by `swing` every period: the allowance over the memory,
    # TRANSIENT_TIME * CHANGE_MEMORY * swing, is half the limit, more than the 20 % the
    # drift is over it
    swing = 0.5 * np.asarray(RESIDUAL_LIMIT) / (TRANSIENT_TIME * CHANGE_MEMORY)
    signs = np.where(np.arange(3 * CHANGE_MEMORY) % 2 == 0, 1.0, -1.0)[:, None]
    assert _drift_run(bias, 0.1 + 0.5 * swing * signs) == {}
    # changes of a fifth of that leave an allowance of a tenth of the limit: it fires
    assert set(_drift_run(bias, 0.1 + 0.1 * swing * signs)) == {0, 1, 2}


def test_a_frozen_reading_is_reported_stale_not_as_a_residual():
    monitor = _monitor(np.full(3, 15.0))
    frozen = np.array([0.1, -0.5, 0.2])
    speed = np.array([0.3, 0.0, 0.0])
    q_ref = frozen.copy()
    prediction, motion = None, None
    seen = []
    for _ in range(30):
        reasons = monitor.check(frozen, prediction, motion)
        seen.append(reasons[0])
        q_ref = q_ref + speed * DT
        prediction, motion = monitor.predict(frozen, [(DT, q_ref, speed)]), speed * DT
    first = next(r for r in seen if r)
    assert first == "stale"


def test_hold_brakes_to_rest_at_the_stated_deceleration_with_a_continuous_reference():
    brake = np.array([5.0, 4.0, 1.0])
    session = FaultSession(
        (), 0, DT, 200, np.full(3, -2.0), np.full(3, 2.0), np.ones(3), RESOLUTION, brake=brake
    )
    speed = np.array([0.3, -0.2, 0.0])
    session.deliver(0, 0.0, Command(speed, np.full(3, 0.3), "MET", 0.0))
    session.alarms[1] = ("joint0:jump",)
    ref, last_speed = np.full(3, 0.3), speed
    for k in range(1, 12):
        out = session.shape(k, k * DT, Command(np.full(3, 2.0), np.full(3, 1.5), "MET", 0.0), ref)
        session.deliver(k, k * DT, out)
        expected = np.sign(last_speed) * np.maximum(np.abs(last_speed) - brake * DT, 0.0)
        assert np.allclose(out.qdot, expected, atol=1e-15)
        assert np.allclose(out.q_ref - out.qdot * DT, ref, atol=1e-15)  # the ramp goes on
        ref, last_speed = out.q_ref, out.qdot
    assert not np.any(last_speed)  # 0.3 / (5 * 0.01) = 6 periods to rest
    # at rest it holds where braking ended: 0.3 + 0.01 * (0.25 + 0.2 + ... + 0.05)
    assert ref[0] == pytest.approx(0.3 + DT * sum(0.3 - 0.05 * i for i in range(1, 7)))
    assert session.status(11, 11 * DT, "MET") == "HOLD"


def test_control_resumes_at_the_braking_rate_and_then_passes_the_command_through():
    from redundancy.faults.session import HOLD_OFF, RECOVERY_TIME

    brake = np.array([5.0, 4.0, 1.0])
    session = FaultSession(
        (), 0, DT, 400, np.full(3, -2.0), np.full(3, 2.0), np.ones(3), RESOLUTION, brake=brake
    )
    session.alarms[1] = ("joint0:jump",)
    wanted = np.array([0.3, -0.3, 0.05])
    k0 = 1 + int(round(HOLD_OFF / DT)) + 1  # the first period after the hold-off
    speeds = []
    for k in range(1, k0 + 40):
        q = np.full(3, 0.1)
        cmd = Command(wanted, q + wanted * DT, "MET", 0.0)  # anchored on the reading
        out = session.shape(k, k * DT, cmd, q)
        session.deliver(k, k * DT, out)
        if k >= k0:
            speeds.append(out.qdot)
            # the shortened speed keeps the command's form: the reference ramps from q
            assert np.allclose(out.q_ref, q + out.qdot * DT, atol=1e-15)
    speeds = np.array(speeds)
    expected = np.clip(np.arange(1, 41)[:, None] * brake * DT, 0.0, np.abs(wanted))
    assert np.allclose(np.abs(speeds), expected, atol=1e-12)
    assert np.array_equal(np.sign(speeds[-1]), np.sign(wanted))
    assert session.status(k0, k0 * DT, "MET") == "RECOVERING"
    # once RECOVERY_TIME has passed the command goes through untouched
    late = k0 + int(round(RECOVERY_TIME / DT)) + 5
    fast = Command(np.full(3, 0.9), np.full(3, 0.5), "MET", 0.0)
    out = session.shape(late, late * DT, fast, np.zeros(3))
    assert np.array_equal(out.qdot, fast.qdot) and np.array_equal(out.q_ref, fast.q_ref)


def _hydraulic(method, path, sea, seed, duration, faults=()):
    from redundancy.episode import Scenario, run_episode

    scenario = Scenario(
        method=method,
        controller="mpc" if method == "mpc" else "reactive",
        plant="hydraulic",
        trajectory=path,
        sea_state=sea,
        seed=seed,
        duration=duration,
        settle=0.5,
        warmup=10.0,
        faults=faults,
    )
    return run_episode(scenario, monitor=True)


def test_the_mpc_setting_off_hard_in_a_rough_sea_raises_no_alarm():
    # the case that made the constant-lag residual raise alarms in its first second (and the
    # instant stop of the old hold mode ring the oil column into more of them)
    result = _hydraulic("mpc", "line-vertical", "rough", 18, 2.0)
    assert result.events == []


def test_a_stuck_valve_is_stopped_by_its_port_block_before_it_leaves_the_limits():
    from redundancy.faults import parse_faults

    faults = tuple(parse_faults("valve-stuck:-0.5/1@1+0.5"))
    result = _hydraulic("qp-dls", "circle", "moderate", 0, 3.0, faults)
    (event,) = [e for e in result.events if e.fault]
    assert event.detector == "valve1:spool" and event.mode == "stop"
    assert 0.0 <= event.detected_at - 1.0 <= 0.02  # the monitor reads at the period's end
    # unblocked the stuck spool drives theta2 at ~1 rad/s into its end stop (0.4 rad away):
    # behind the closed port it moves by a few milliradians only, and never past a limit
    t = result.time
    during = (t >= 1.0) & (t < 1.5)
    q1 = result.q[:, 1]
    assert np.ptp(q1[during]) < 0.02
    assert result.metrics["violation_steps"] == 0 and result.metrics["cmd_violation_steps"] == 0
    assert np.all(result.end_stop_force == 0.0)
    status = np.asarray(result.status)
    assert set(status[during][2:]) == {"STOP"}
    assert event.cleared_at <= 1.5 + 0.5 + 0.02  # the port opens HOLD_OFF after the spool frees
    assert np.all(np.isfinite(result.q))


def test_hold_braking_stops_at_the_hard_box():
    session = FaultSession(
        (), 0, DT, 200, np.full(3, -2.0), np.full(3, 0.31), np.ones(3), RESOLUTION,
        brake=np.full(3, 1.0),
    )
    session.deliver(0, 0.0, Command(np.full(3, 0.3), np.full(3, 0.3), "MET", 0.0))
    session.alarms[1] = ("joint0:jump",)
    for k in range(1, 40):
        out = session.shape(k, k * DT, Command(np.zeros(3), np.zeros(3), "MET", 0.0), np.zeros(3))
        session.deliver(k, k * DT, out)
        assert np.all(out.q_ref <= 0.31)
    assert np.allclose(out.q_ref, 0.31) and not out.qdot.any()
