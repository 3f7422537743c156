"""Tests of the complementary filter, the accelerometer attitude and the vertical acceleration."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redundancy.errors import InvalidInputError, UnknownChoiceError, UnknownOptionError
from redundancy.estimation import ComplementaryFilter, accelerometer_attitude, vertical_acceleration
from redundancy.motion import GRAVITY, Imu, platform_motion, rotation_matrix

DT = 0.01


def gravity_in_body(roll, pitch, yaw=0.0, acc=(0.0, 0.0, 0.0)):
    """Specific force R^T (a + g e_z) of a body with the given attitude (independent formula)."""
    r = rotation_matrix(roll, pitch, yaw)
    return r.T @ (np.asarray(acc) + np.array([0.0, 0.0, GRAVITY]))


@settings(max_examples=50, deadline=None)
@given(
    roll=st.floats(-1.2, 1.2),
    pitch=st.floats(-1.2, 1.2),
    yaw=st.floats(-3.0, 3.0),
    scale=st.floats(0.5, 2.0),
)
def test_accelerometer_attitude_inverts_gravity(roll, pitch, yaw, scale):
    f = scale * gravity_in_body(roll, pitch, yaw)
    np.testing.assert_allclose(accelerometer_attitude(f), [roll, pitch], atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(
    roll=st.floats(-0.5, 0.5),
    pitch=st.floats(-0.5, 0.5),
    az=st.floats(-3.0, 3.0),
    yaw=st.floats(-3, 3),
)
def test_vertical_acceleration_recovers_the_world_vertical(roll, pitch, az, yaw):
    f = gravity_in_body(roll, pitch, yaw, acc=(0.7, -0.4, az))
    got = vertical_acceleration(f[None, :], [[roll, pitch]], gravity=GRAVITY)
    assert got[0] == pytest.approx(az, abs=1e-9)


def test_thesis_filter_is_equation_4_4_by_hand():
    w = 0.02
    cf = ComplementaryFilter(
        DT, weight=w, bias_time_constant=None, kinematics="thesis", initial=(0.1, -0.2)
    )
    gyro = np.array([0.5, -0.3, 0.0])
    accel = gravity_in_body(0.3, 0.1)
    out = cf.update(gyro, accel)
    expected = w * np.array([0.3, 0.1]) + (1 - w) * (np.array([0.1, -0.2]) + gyro[:2] * DT)
    np.testing.assert_allclose(out, expected, atol=1e-12)


@pytest.mark.parametrize("bias_time_constant, duration", [(None, 30.0), (20.0, 200.0)])
def test_converges_from_a_wrong_initial_angle(bias_time_constant, duration):
    n = int(duration / DT)
    accel = np.tile(gravity_in_body(math.radians(10), math.radians(-5)), (n, 1))
    gyro = np.zeros((n, 3))
    cf = ComplementaryFilter(
        DT, time_constant=2.0, bias_time_constant=bias_time_constant, initial=(0.5, -0.5)
    )
    out = cf.run(gyro, accel)
    assert abs(out[0, 0] - 0.5) < 0.05  # it starts where it was told
    np.testing.assert_allclose(out[-1], np.radians([10, -5]), atol=math.radians(0.05))


def test_plain_filter_has_the_bias_error_b_tau_and_the_pi_filter_removes_it():
    n = 60000
    bias = math.radians(0.2)
    accel = np.tile(gravity_in_body(0.0, 0.0), (n, 1))
    gyro = np.tile([bias, -bias, 0.0], (n, 1))
    tau = 5.0
    plain = ComplementaryFilter(
        DT, time_constant=tau, bias_time_constant=None, kinematics="thesis"
    ).run(gyro, accel)
    np.testing.assert_allclose(plain[-1], [bias * tau, -bias * tau], rtol=1e-3)
    pi = ComplementaryFilter(DT, time_constant=tau, bias_time_constant=25.0)
    out = pi.run(gyro, accel)
    np.testing.assert_allclose(out[-1], [0.0, 0.0], atol=1e-5)
    np.testing.assert_allclose(pi.gyro_bias, [bias, -bias], rtol=1e-3)


@pytest.fixture(scope="module")
def moderate_imu():
    duration = 300.0
    motion = platform_motion("moderate", seed=4, duration=duration)
    imu = Imu.adis16350(seed=4)
    return imu.measure(motion, imu.times(duration))


def rms_deg(estimate, data, settle=60.0):
    k = data.time > settle
    return np.degrees(np.sqrt(np.mean((estimate[k] - data.true_attitude[k]) ** 2, axis=0)))


def test_moderate_sea_within_half_a_degree_and_better_than_tuned_plain(moderate_imu):
    d = moderate_imu
    best = ComplementaryFilter(DT).run(d.gyro, d.accel)
    err = rms_deg(best, d)
    assert np.all(err < 0.5)
    plain = [
        rms_deg(
            ComplementaryFilter(
                DT, time_constant=tau, bias_time_constant=None, kinematics="thesis"
            ).run(d.gyro, d.accel),
            d,
        )
        for tau in (1.0, 2.0, 4.0)
    ]
    best_plain = min(plain, key=lambda e: e.max())
    assert err.max() <= best_plain.max()


def test_streaming_equals_batch_and_dropouts_are_bridged(moderate_imu):
    d = moderate_imu
    gyro, accel = d.gyro[:3000].copy(), d.accel[:3000].copy()
    gyro[500] = np.nan
    accel[1200:1210, 1] = np.nan
    batch, flags = ComplementaryFilter(DT).run(gyro, accel, return_flags=True)
    cf = ComplementaryFilter(DT)
    stream = np.array([cf.update(g, a) for g, a in zip(gyro, accel, strict=True)])
    np.testing.assert_allclose(batch, stream, atol=1e-12)
    assert np.all(np.isfinite(batch))
    expected = np.zeros(3000, dtype=bool)
    expected[500] = True
    expected[1200:1210] = True
    np.testing.assert_array_equal(flags, expected)
    assert cf.bridged_count == 11
    clean = ComplementaryFilter(DT).run(d.gyro[:3000], d.accel[:3000])
    assert np.abs(batch - clean).max() < math.radians(0.2)


def test_invalid_inputs_raise_typed_errors():
    for bad in (0.0, -1.0):
        with pytest.raises(InvalidInputError):
            ComplementaryFilter(bad)
    with pytest.raises(UnknownOptionError):
        ComplementaryFilter(DT, gain=3)
    with pytest.raises(UnknownChoiceError):
        ComplementaryFilter(DT, kinematics="quaternion")
    with pytest.raises(InvalidInputError):
        ComplementaryFilter(DT, weight=1.5)
    cf = ComplementaryFilter(DT)
    with pytest.raises(InvalidInputError):
        cf.update([0.0, 0.0], [0.0, 0.0, 9.8])
    with pytest.raises(InvalidInputError):
        cf.run(np.zeros((5, 3)), np.zeros((4, 3)))
    with pytest.raises(InvalidInputError):
        vertical_acceleration(np.zeros((5, 3)), np.zeros((5, 3)))


def test_lever_arm_compensation_removes_the_centripetal_tilt():
    """A level platform spinning at 1 rad/s about z, sensor 0.5 m off the axis along y."""
    n, rate, arm = 2000, 1.0, np.array([0.0, 0.5, 0.0])
    centripetal = -(rate**2) * arm  # omega x (omega x r)
    accel = np.tile(centripetal + [0.0, 0.0, GRAVITY], (n, 1))
    gyro = np.tile([0.0, 0.0, rate], (n, 1))
    plain = ComplementaryFilter(DT, time_constant=1.0).run(gyro, accel)
    fixed = ComplementaryFilter(DT, time_constant=1.0, lever_arm=arm).run(gyro, accel)
    assert abs(plain[-1, 0]) > math.radians(1.5)  # the uncorrected filter leans
    np.testing.assert_allclose(fixed[-1], [0.0, 0.0], atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(
    st.floats(-0.6, 0.6),
    st.floats(-0.6, 0.6),
    st.floats(-3, 3),
    st.floats(-3, 3),
    st.floats(-3, 3),
)
def test_world_acceleration_undoes_the_specific_force(roll, pitch, ax, ay, az):
    from redundancy.estimation import world_acceleration

    acc = np.array([ax, ay, az])
    force = rotation_matrix(roll, pitch, 0.0).T @ (acc + np.array([0.0, 0.0, GRAVITY]))
    out = world_acceleration(force[None], np.array([[roll, pitch]]), gravity=GRAVITY)[0]
    np.testing.assert_allclose(out, acc, atol=1e-12)
    vertical = vertical_acceleration(force[None], np.array([[roll, pitch]]), gravity=GRAVITY)[0]
    assert vertical == pytest.approx(out[2], abs=1e-12)


def test_a_long_gyro_dropout_holds_the_angle_instead_of_the_rate():
    """A rolling platform (0.05 rad at 0.45 Hz) loses gyro and accelerometer for 2 s starting
    at a peak of the roll rate. Holding that rate (0.14 rad/s) for the whole gap would leave
    ~0.28 rad; holding the angle after RATE_HOLD_TIME bounds the error by the motion (twice the
    amplitude during the gap, less than the amplitude after it, which the filter then forgets
    at its own time constant)."""
    dt, w, a = 0.01, 2 * math.pi * 0.45, 0.05
    t = np.arange(1000) * dt
    roll = a * np.sin(w * t)
    gyro = np.column_stack([a * w * np.cos(w * t), np.zeros_like(t), np.zeros_like(t)])
    accel = np.column_stack([np.zeros_like(t), GRAVITY * np.sin(roll), GRAVITY * np.cos(roll)])
    start = int(round(2 / 0.45 / dt))  # t = 4.44 s: cos(w t) = 1, the rate at its peak
    gap = slice(start, start + 200)
    gyro[gap] = np.nan
    accel[gap] = np.nan
    angles = ComplementaryFilter(dt).run(gyro, accel)
    error = np.abs(angles[:, 0] - roll)
    assert error[gap].max() <= 2 * a + 0.01
    after = t >= t[start + 200]
    assert error[after].max() < a
