"""The monitors fire on their faults within 0.5 s, stay quiet without, and the degraded modes."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy.controller import Command
from redundancy.episode.base_motion import true_base_motion
from redundancy.episode.sensing.sensed import freeze
from redundancy.faults import Fault
from redundancy.faults.imu import ImuReport, faulted_imu, inject_imu, monitor_imu
from redundancy.faults.joints import JointMonitor, JointSensorFaults
from redundancy.faults.session import FADE_TIME, SLOW_MARGIN, FaultSession
from redundancy.motion import Imu

DT = 0.01


@pytest.fixture(scope="module")
def imu_records():
    """60 s IMU records on four seas and two sensors (after 30 s of motion)."""
    out = []
    for sea, seed in [("moderate", 0), ("rough", 1), ("calm", 2), ("still", 3)]:
        truth = true_base_motion(sea, seed, DT, 6000, 30.0)
        for imu in (
            Imu.adis16350(rate=100.0, seed=seed),
            Imu.grade("tactical", seed=seed, rate=100.0),
        ):
            if truth.motion_source is None:
                continue
            data = imu.measure(truth.motion_source, 30.0 + np.arange(6000) * DT)
            out.append((sea, imu, data))
    return out


def test_imu_monitor_raises_no_alarm_on_fault_free_records(imu_records):
    # the tactical grade in the moderate sea steps its vertical specific force by 0.49 m/s^2
    # in one sample: the jump test measures steps against the trend, not against zero
    for sea, imu, data in imu_records:
        *_, report = monitor_imu(data.gyro, data.accel, imu.spec.accel_sigma, imu.spec.gyro_sigma)
        assert not report.bad.any(), (sea, imu.name, report.reason[report.bad][:3])


@pytest.mark.parametrize(
    ("kind", "size"),
    [
        ("imu-dropout", None),
        ("imu-frozen", None),
        pytest.param(
            "imu-accel-bias",
            1.0,
            marks=pytest.mark.xfail(
                strict=True, reason="known shortfall: a 1 m/s^2 step is seen only when it clears"
            ),
        ),
        pytest.param(
            "imu-gyro-bias",
            0.05,
            marks=pytest.mark.xfail(
                strict=True, reason="known shortfall: 0.05 rad/s is at the jump threshold"
            ),
        ),
        ("imu-accel-bias", 3.0),
        ("imu-gyro-bias", 0.2),
        ("imu-saturation", 5.0),
        ("imu-spikes", 5.0),
    ],
)
def test_imu_faults_are_detected_within_half_a_second_and_clear(imu_records, kind, size):
    _, imu, data = imu_records[0]
    fault = Fault(kind, onset=20.0, duration=3.0, size=size)
    _, _, report = faulted_imu(data.gyro, data.accel, (fault,), imu.spec, DT, seed=0)
    time = np.arange(len(report.bad)) * DT
    alarms = time[report.bad]
    assert alarms.size and 20.0 - 1e-9 <= alarms[0] <= 20.5
    assert not report.bad[time < 20.0 - 1e-9].any()
    assert not report.bad[time > 23.6].any()  # cleared after the fault


@pytest.mark.parametrize(
    ("kind", "size", "target"),
    [("imu-accel-bias", 0.5, 2), ("imu-accel-bias", -0.5, 0), ("imu-gyro-bias", 0.02, 1)],
)
def test_a_tactical_imu_catches_steps_a_mems_one_cannot_while_the_sea_moves_it(
    imu_records, kind, size, target
):
    # the moderate sea steps the vertical specific force by up to 0.49 m/s^2 per sample, more
    # than these bias steps: only a test against the motion's trend can see them
    sea, imu, data = imu_records[1]
    assert (sea, imu.name) == ("moderate", "tactical")
    fault = Fault(kind, onset=20.0, duration=3.0, size=size, target=target)
    _, _, report = faulted_imu(data.gyro, data.accel, (fault,), imu.spec, DT, seed=0)
    time = np.arange(len(report.bad)) * DT
    alarms = time[report.bad]
    assert alarms.size and 20.0 - 1e-9 <= alarms[0] <= 20.5
    assert not report.bad[time < 20.0 - 1e-9].any()
    assert not report.bad[time > 23.6].any()


def test_rejected_imu_samples_reach_the_estimator_as_dropouts(imu_records):
    _, imu, data = imu_records[0]
    fault = Fault("imu-accel-bias", onset=10.0, duration=1.0, size=3.0)
    gyro, accel = inject_imu(data.gyro, data.accel, (fault,), DT, 0)
    g, a, report = monitor_imu(gyro, accel, imu.spec.accel_sigma, imu.spec.gyro_sigma)
    assert np.isnan(a[report.bad]).all() and np.array_equal(a[~report.bad], accel[~report.bad])


def _joint_run(faults, steps=600):
    """A kinematic joint loop following a smooth command, its readings checked."""
    monitor = JointMonitor(
        np.array([-2.0, -2.0, 0.0]),
        np.array([2.0, 2.0, 0.5]),
        np.array([1.0, 1.0, 0.3]),
        np.array([8.7e-4, 8.7e-4, 3.6e-4]),
        DT,
        None,
    )
    inject = JointSensorFaults(faults, seed=0)
    q, prediction, motion, first = np.array([0.1, -0.5, 0.2]), None, None, {}
    for k in range(steps):
        t = k * DT
        reading = inject.apply(t, np.round(q / 8.7e-4) * 8.7e-4)
        reasons = monitor.check(reading, prediction, motion)
        for j, r in enumerate(reasons):
            if r:
                first.setdefault(j, (t, r))
        qdot = np.array([0.3 * np.cos(t), 0.2 * np.sin(2 * t), 0.0])
        prediction, motion = monitor.predict(reading, [(DT, q + qdot * DT, qdot)]), qdot * DT
        q = q + qdot * DT
    return first


def test_joint_monitor_is_quiet_without_faults():
    assert _joint_run(()) == {}


@pytest.mark.parametrize(
    ("fault", "reason"),
    [
        (Fault("joint-jump", 2.0, 1.0, size=0.05, target=0), "jump"),
        (Fault("joint-stuck", 2.0, 1.0, target=0), "stale"),
        (Fault("joint-noise", 2.0, 1.0, size=0.01, target=1), ("jump", "residual")),
        (Fault("joint-jump", 2.0, 1.0, size=-0.8, target=1), "jump"),
    ],
)
def test_joint_faults_are_detected_within_half_a_second(fault, reason):
    first = _joint_run((fault,))
    t, found = first[fault.target]
    assert 2.0 <= t <= 2.5 and found in reason
    assert set(first) == {fault.target}


def _session(plant=None):
    return FaultSession(
        (),
        0,
        DT,
        100,
        np.array([-2.0, -2.0, 0.0]),
        np.array([2.0, 2.0, 0.5]),
        np.array([1.0, 1.0, 0.3]),
        np.array([8.7e-4, 8.7e-4, 3.6e-4]),
        plant=plant,
    )


def test_hold_mode_freezes_the_reference_at_zero_speed():
    session = _session()
    cmd = Command(qdot=np.ones(3), q_ref=np.full(3, 0.3), status="MET", solve_time=0.0)
    session.deliver(0, 0.0, cmd)
    session.alarms[1] = ("joint0:jump",)
    held = session.shape(1, DT, Command(np.full(3, 2.0), np.full(3, 0.5), "MET", 0.0), np.zeros(3))
    assert np.array_equal(held.q_ref, np.full(3, 0.3)) and not held.qdot.any()
    assert session.status(1, DT, "MET") == "HOLD"
    later = session.shape(
        80, 0.8 + DT, Command(np.ones(3), np.full(3, 0.5), "MET", 0.0), np.zeros(3)
    )
    assert np.array_equal(later.q_ref, np.full(3, 0.5))  # hold-off over: back to control
    assert session.status(80, 0.8 + DT, "MET") == "RECOVERING"


def test_slow_mode_scales_speeds_by_the_root_of_the_supply():
    from redundancy.faults.hydraulics import SupplyMonitor

    session = _session()
    session.supply = SupplyMonitor(70e5)
    session.after_plant(0, 0.49 * 70e5)
    cmd = Command(
        qdot=np.array([1.0, -1.0, 0.5]),
        q_ref=np.array([0.01, -0.01, 0.005]),
        status="MET",
        solve_time=0.0,
    )
    slow = session.shape(1, DT, cmd, np.zeros(3))
    scale = SLOW_MARGIN * 0.7
    assert np.allclose(slow.qdot, scale * cmd.qdot)
    assert np.allclose(slow.q_ref, scale * cmd.qdot * DT)  # q_ref - (1 - s) qdot dt
    assert session.status(1, DT, "MET") == "SLOW"


def test_fade_mode_freezes_the_estimate_and_fades_it_to_neutral_then_back():
    n = 1000
    session = FaultSession((), 0, DT, n, -np.ones(3), np.ones(3), np.ones(3), np.ones(3) * 1e-3)
    neutral = np.zeros(6)
    live = np.zeros((n, 6))
    live[:, 2] = 0.2 * np.sin(np.arange(n) * DT)
    bad = np.zeros(n, dtype=bool)
    bad[200:300] = True
    sensed = freeze(
        "imu-baseline", live, np.zeros((n, 6)), np.zeros((n, 0, 6)), np.zeros((n, 0, 6))
    )
    sensed = type(sensed)(
        *[getattr(sensed, f) for f in ("source", "pose", "rate", "forecast", "forecast_rate")],
        imu_report=ImuReport(bad, np.where(bad, "missing", "")),
    )
    out = session.sensing(sensed, neutral)
    z = out.pose[:, 2]
    assert np.array_equal(z[:200], live[:200, 2])
    assert z[200] == pytest.approx(live[199, 2] * np.exp(0.0))  # frozen at the last good value
    decay = np.exp(-3.0 * 0.5 / FADE_TIME)
    assert z[250] == pytest.approx(live[199, 2] * decay)  # fading to neutral
    end = 300 + 50 + int(FADE_TIME / DT) + 1
    assert np.array_equal(z[end:], live[end:, 2])  # blended back in, then live
    assert np.all(np.abs(np.diff(z)) < 0.01)  # no jump anywhere


class _RecordingPlant:
    """The parts of a hydraulic plant a session touches, recording its step-value changes."""

    supply_pressure = 70e5
    dt = 1e-3

    def __init__(self):
        from types import SimpleNamespace

        self.model = SimpleNamespace(parameter_names=(), parameters=[])
        self.changes = []

    def set_step_values(self, values):
        self.changes.append(dict(values))


def test_stop_mode_blocks_the_stuck_valves_port_holds_and_reopens_after_the_hold_off():
    from redundancy.faults.hydraulics import SPOOL_ALARM
    from redundancy.faults.session import HOLD_OFF

    plant = _RecordingPlant()
    session = _session(plant)
    stuck = np.array([0.0, 0.5, 0.0])
    moving = Command(qdot=np.ones(3), q_ref=np.full(3, 0.01), status="MET", solve_time=0.0)
    blocked_at = None
    for k in range(100):
        t = k * DT
        out = session.shape(k, t, moving, np.zeros(3))
        session.deliver(k, t, out)
        session.before_plant(t)
        if plant.changes and blocked_at is None:
            blocked_at = k
        session.after_plant(k, 70e5, stuck if 10 <= k < 30 else np.zeros(3))
    assert session.alarms[11] == ("valve1:spool",) and session.alarms[10] == ()
    assert blocked_at == 11 and session.modes[11] == "stop"
    assert plant.changes[0] == {"port_blocked[0]": 0.0, "port_blocked[1]": 1.0,
                                "port_blocked[2]": 0.0}
    # the last alarm is at period 30; the port opens once HOLD_OFF has passed after it
    reopen = 30 + int(round(HOLD_OFF / DT)) + 1
    assert plant.changes[1] == {f"port_blocked[{j}]": 0.0 for j in range(3)}
    assert all(session.modes[k] == "stop" for k in range(11, reopen))
    assert session.modes[reopen] == ""
    # a deviation at the alarm threshold is a working valve
    session.after_plant(50, 70e5, np.full(3, SPOOL_ALARM))
    assert session.alarms[51] == ()


def test_a_nan_spool_reading_raises_the_valve_alarm():
    from redundancy.faults.hydraulics import ValveMonitor

    assert ValveMonitor().check(np.array([0.0, np.nan, 0.05])).tolist() == [False, True, False]


def _kinematic_loop(faults, steps, speed):
    """A kinematic closed loop through a session: the joints move at the delivered speed."""
    session = FaultSession(
        tuple(faults), 0, DT, steps, np.array([-2.0, -2.0, 0.0]), np.array([2.0, 2.0, 0.5]),
        np.array([1.0, 1.0, 0.3]), np.array([8.7e-4, 8.7e-4, 3.6e-4]),
    )
    q = np.array([0.1, -0.5, 0.2])
    rows = []
    for k in range(steps):
        t = k * DT
        reading = np.round(q / 8.7e-4) * 8.7e-4
        q_obs = session.observe(k, t, reading)
        out = session.shape(k, t, Command(speed, q_obs + speed * DT, "MET", 0.0), q_obs)
        segments = session.deliver(k, t, out)
        rows.append((q.copy(), q_obs.copy(), segments, session.status(k, t, "MET")))
        for span, _, rate in segments:
            q = q + rate * span
        session.expect(q_obs)
    return session, rows


def test_substitute_mode_runs_control_on_the_prediction_while_the_reading_is_frozen():
    from redundancy.faults.joints import STALE_PERIODS

    speed = np.array([0.3, 0.0, 0.0])
    session, rows = _kinematic_loop([Fault("joint-stuck", 0.5, 0.5, target=0)], 250, speed)
    first = next(k for k, m in enumerate(session.modes) if m)
    assert session.modes[first] == "substitute" and "joint0:stale" in session.alarms[first]
    assert 50 < first <= 50 + STALE_PERIODS + 1
    for k in range(first, 100):
        q_true, q_obs, _, status = rows[k]
        assert status == "SUBSTITUTE"
        # the kinematic model is exact: the substitute is the true position within a step
        assert abs(q_obs[0] - q_true[0]) <= 8.7e-4
    # control went on: the joint kept moving at the commanded speed through the fault
    assert rows[99][0][0] - rows[49][0][0] == pytest.approx(50 * DT * 0.3, abs=1e-9)
    assert session.modes[160] == "" and rows[249][3] == "MET"


def test_watchdog_mode_holds_the_stale_commands_position_and_recovers():
    speed = np.array([0.2, -0.1, 0.0])
    session, rows = _kinematic_loop([Fault("overrun", 0.5, 0.3, size=1.0)], 250, speed)
    late = [k for k in range(150) if "late:deadline" in session.alarms[k]]
    assert late[0] == 50 and late[-1] == 79
    for k in late:
        _, _, segments, status = rows[k]
        assert status == "WATCHDOG" and session.modes[k] == "watchdog"
        assert not np.any(segments[-1][2])  # the servos hold, they do not ramp on
    # the command held is the previous period's (one period late): its position reference
    q_obs_before = rows[late[1] - 1][1]
    assert np.allclose(rows[late[1]][2][-1][1], q_obs_before + speed * DT)
    assert rows[100][3] == "RECOVERING" and rows[249][3] == "MET"
    assert np.array_equal(rows[249][2][-1][2], speed)


def test_jitter_is_reported_and_the_command_still_applied():
    speed = np.array([0.2, 0.0, 0.0])
    session, rows = _kinematic_loop([Fault("jitter", 0.5, 0.5, size=0.9)], 250, speed)
    jittered = [k for k in range(250) if "jitter:delay" in session.alarms[k]]
    assert jittered and all(50 <= k < 100 for k in jittered)
    assert all(session.modes[k] == "jitter" for k in jittered)
    # every piece of every period carries a command at the commanded speed: no hold
    for k in range(50, 100):
        assert all(np.array_equal(rate, speed) for _, _, rate in rows[k][2])
    assert rows[249][3] == "MET"
