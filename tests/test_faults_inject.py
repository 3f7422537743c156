"""Each injector changes exactly what it says (checked against the untouched signals)."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy.faults import Fault
from redundancy.faults.imu import SPIKE_RATE, inject_imu
from redundancy.faults.joints import JointSensorFaults
from redundancy.faults.timing import CommandDelivery
from redundancy.plant.cylinder import implicit_pressure

DT = 0.01
N = 400  # 4 s; the faults act over [1, 2) s = samples 100..199
WINDOW = slice(100, 200)


def _imu():
    rng = np.random.default_rng(3)
    gyro = 0.01 * rng.standard_normal((N, 3))
    accel = np.array([0.0, 0.0, 9.81]) + 0.05 * rng.standard_normal((N, 3))
    return gyro, accel


def _outside(a, b):
    mask = np.ones(N, dtype=bool)
    mask[WINDOW] = False
    return np.array_equal(a[mask], b[mask])


@pytest.mark.parametrize(
    "kind", ["imu-dropout", "imu-frozen", "imu-accel-bias", "imu-gyro-bias", "imu-saturation"]
)
def test_imu_injectors_touch_only_their_window_and_channels(kind):
    gyro, accel = _imu()
    fault = Fault(kind, onset=1.0, duration=1.0)
    g, a = inject_imu(gyro, accel, (fault,), DT, seed=0)
    assert _outside(g, gyro) and _outside(a, accel)
    w = WINDOW
    if kind == "imu-dropout":
        assert np.isnan(g[w]).all() and np.isnan(a[w]).all()
    elif kind == "imu-frozen":
        assert (g[w] == gyro[99]).all() and (a[w] == accel[99]).all()
    elif kind == "imu-accel-bias":
        assert np.allclose(a[w, 2] - accel[w, 2], 2.0) and np.array_equal(a[w, :2], accel[w, :2])
        assert np.array_equal(g, gyro)
    elif kind == "imu-gyro-bias":
        assert np.allclose(g[w, 1] - gyro[w, 1], 0.1) and np.array_equal(a, accel)
    else:
        assert np.allclose(a[w, 2], 5.0) and np.array_equal(a[w, :2], accel[w, :2])


def test_imu_spikes_hit_one_axis_at_the_stated_rate():
    gyro, accel = _imu()
    long = np.tile(accel, (25, 1))
    fault = Fault("imu-spikes", onset=0.0, duration=1e9, size=4.0)
    _, a = inject_imu(np.tile(gyro, (25, 1)), long, (fault,), DT, seed=5)
    hit = a[:, 2] != long[:, 2]
    assert np.allclose(a[hit, 2] - long[hit, 2], 4.0)
    assert np.array_equal(a[:, :2], long[:, :2])
    n = len(hit)
    assert abs(hit.mean() - SPIKE_RATE) < 4 * np.sqrt(SPIKE_RATE * (1 - SPIKE_RATE) / n)


def test_joint_injectors():
    faults = (
        Fault("joint-jump", 1.0, 1.0, size=0.05, target=0),
        Fault("joint-stuck", 1.0, 1.0, target=1),
        Fault("joint-noise", 1.0, 1.0, size=0.01, target=2),
    )
    inj = JointSensorFaults(faults, seed=1)
    noise = []
    for k in range(300):
        t = k * DT
        q = np.array([0.1 * t, 0.2 * t, 0.3 + 0.01 * t])
        out = inj.apply(t, q)
        if 1.0 <= t < 2.0:
            assert out[0] == pytest.approx(q[0] + 0.05)
            assert out[1] == pytest.approx(0.2 * 1.0)  # held at the onset's reading
            noise.append(out[2] - q[2])
        else:
            assert np.array_equal(out, q)
    assert np.std(noise) == pytest.approx(0.01, rel=0.25)


def test_overrun_delivers_each_command_k_periods_late_and_holds_meanwhile():
    delivery = CommandDelivery((Fault("overrun", 1.0, 0.05, size=2),), DT, 0.001, seed=0)
    applied = []
    for k in range(115):
        t = k * DT
        segments = delivery.deliver(t, np.full(3, float(k)), np.ones(3))
        assert sum(s[0] for s in segments) == pytest.approx(DT)
        applied.append((segments[-1][1][0], segments[-1][2][0], delivery.age))
    assert applied[99] == (99.0, 1.0, 0.0)  # on time before the fault
    assert applied[100] == (99.0, 0.0, 1.0)  # nothing new: the last reference, held
    assert applied[102] == (100.0, 0.0, 2.0)  # the command of period 100, two late, held
    assert applied[104] == (102.0, 0.0, 2.0)
    assert applied[105] == (105.0, 1.0, 0.0)  # after the fault: on time again (the late
    assert applied[110] == (110.0, 1.0, 0.0)  # ones still queued are superseded)


def test_jitter_splits_the_period_at_a_bounded_delay():
    delivery = CommandDelivery((Fault("jitter", 0.0, 10.0, size=0.5),), DT, 0.001, seed=2)
    delays = []
    for k in range(200):
        segments = delivery.deliver(k * DT, np.full(3, float(k)), np.full(3, 2.0))
        assert sum(s[0] for s in segments) == pytest.approx(DT)
        if len(segments) == 2:
            first = segments[0]
            # the last command's ramp goes on until the new one arrives
            assert first[1][0] == pytest.approx(k - 1 + 2.0 * first[0])
            delays.append(first[0])
    assert 0 < max(delays) <= 0.5 * DT + 1e-12 and len(delays) > 150


def test_leaky_pressure_step_solves_its_backward_euler_equation():
    beta, a1, kv, ps, dt, volume = 1.2e9, 1.26e-3, 3.0e-7, 70e5, 1e-3, 1e-4
    leak = 1e-10
    for p, u, xdot in [(30e5, 0.3, 0.01), (60e5, -0.2, -0.02), (10e5, 0.0, 0.0)]:
        p_new, flow = implicit_pressure(p, u, xdot, volume, dt, beta, a1, kv, ps, leakage=leak)
        residual = volume / beta * (p_new - p) - dt * (flow - a1 * xdot - leak * (p_new - ps))
        assert abs(residual) < 1e-12 * volume / beta * ps
        tight = implicit_pressure(p, u, xdot, volume, dt, beta, a1, kv, ps)
        assert tight == implicit_pressure(p, u, xdot, volume, dt, beta, a1, kv, ps, leakage=0.0)


def test_a_closed_port_holds_the_cylinder_a_stuck_spool_would_drive():
    from redundancy.plant import HydraulicPlant
    from redundancy.plant.model import STATE_SLICES

    q0 = np.array([1.6, -1.6, 0.15])

    def run(blocked):
        plant = HydraulicPlant.thesis()
        plant.reset(q0)
        plant.set_step_values({
            "valve_stuck[1]": 1.0, "valve_stuck_opening[1]": -0.5, "port_blocked[1]": blocked,
        })
        t, flows, deviation = 0.0, [], []
        for _ in range(30):
            sample = plant.advance(t, DT, q0, np.zeros(3))
            t = sample.t
            flows.append(sample.valve_flow[1])
            deviation.append(sample.spool_deviation)
            # the monitor's reading: the stuck opening's distance from the free spool
            free = np.clip(plant.state[0, STATE_SLICES["spool"]][1], -1.0, 1.0)
            assert deviation[-1][1] >= abs(-0.5 - free) - 1e-12
        return sample.q[1] - q0[1], np.array(flows), np.array(deviation)

    drift, flows, deviation = run(0.0)
    assert drift < -0.05  # the stuck spool drains the piston side: theta2 runs away
    held, flows_blocked, deviation_blocked = run(1.0)
    assert abs(held) < 2e-3 and not flows_blocked.any()  # no oil passes the closed port
    assert np.all(deviation[:, [0, 2]] == 0.0) and np.all(deviation_blocked[:, 1] > 0.4)
