import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from redundancy.errors import InvalidInputError, UnknownChoiceError, UnknownOptionError
from redundancy.motion import (
    GRAVITY,
    IMU_GRADES,
    Imu,
    MotionSamples,
    imu_spec,
    platform_motion,
    thesis_heave_case,
)

IDEAL = dict(
    accel_noise=0.0,
    gyro_noise=0.0,
    accel_bias=np.zeros(3),
    gyro_bias=np.zeros(3),
    accel_lsb=0.0,
    gyro_lsb=0.0,
)


def constant(pose, n=10):
    pose = np.asarray(pose, float)
    return MotionSamples(
        np.arange(n) * 0.01, np.tile(pose, (n, 1)), np.zeros((n, 6)), np.zeros((n, 6))
    )


def test_at_rest_reads_one_g_up_and_zero_rate():
    imu = Imu.adis16350(**IDEAL)
    data = imu.measure(platform_motion("still"), imu.times(1.0))
    np.testing.assert_allclose(data.accel, np.tile([0, 0, GRAVITY], (100, 1)), atol=1e-15)
    np.testing.assert_allclose(data.gyro, 0.0, atol=1e-15)
    np.testing.assert_allclose(data.true_heave, 0.0, atol=1e-15)


@pytest.mark.parametrize("angles", [(0.2, 0.0, 0.0), (0.0, -0.3, 0.0), (0.1, 0.25, 1.0)])
def test_tilted_reads_gravity_rotated(angles):
    imu = Imu.adis16350(mount=(0.3, -0.2, 0.1), **IDEAL)
    data = imu.measure(constant([0.1, 0, 1.1, *angles]))
    rot = Rotation.from_euler("ZYX", angles[::-1]).as_matrix()
    np.testing.assert_allclose(data.accel[0], rot.T @ [0, 0, GRAVITY], atol=1e-14)
    # the thesis' accelerometer tilt relation: f_z = g cos(roll) cos(pitch)
    assert data.accel[0, 2] == pytest.approx(GRAVITY * math.cos(angles[0]) * math.cos(angles[1]))


@pytest.mark.parametrize("mount", [(0.0, 0.0, 0.0), (0.4, -0.3, 0.15)])
def test_moving_sensor_against_finite_differences_of_its_position(mount):
    motion = platform_motion("rough", seed=1)
    mount = np.array(mount)
    imu = Imu.adis16350(mount=mount, **IDEAL)
    t = np.array([27.8, 27.81, 27.82])
    h = 1e-4

    def position(tt):
        pose = motion.sample(tt).pose
        rot = Rotation.from_euler("ZYX", pose[:, [5, 4, 3]]).as_matrix()
        return pose[:, :3] + rot @ mount, rot

    p0, rot = position(t)
    pp, rot_p = position(t + h)
    pm, rot_m = position(t - h)
    acc = (pp - 2 * p0 + pm) / h**2
    expected_force = np.einsum("nji,nj->ni", rot, acc + [0, 0, GRAVITY])
    data = imu.measure(motion, t)
    np.testing.assert_allclose(data.accel, expected_force, atol=2e-5)
    np.testing.assert_allclose(data.true_vertical_acc, acc[:, 2], atol=2e-5)
    np.testing.assert_allclose(data.true_heave, p0[:, 2] - (1.0 + mount[2]), atol=1e-14)
    # gyro: body rate from R^T dR/dt = [omega]x
    skew = np.einsum("nji,njk->nik", rot, (rot_p - rot_m) / (2 * h))
    omega = np.column_stack([skew[:, 2, 1], skew[:, 0, 2], skew[:, 1, 0]])
    np.testing.assert_allclose(data.gyro, omega, atol=1e-8)
    np.testing.assert_allclose(data.true_attitude, motion.sample(t).pose[:, 3:5])


def test_saturation_and_quantisation():
    imu = Imu.adis16350(
        accel_noise=0.0, gyro_noise=0.0, accel_bias=np.zeros(3), gyro_bias=np.zeros(3)
    )
    n = 5
    acc = np.zeros((n, 6))
    acc[:, 0] = 200.0  # 20 g along x
    vel = np.zeros((n, 6))
    vel[:, 3] = math.radians(500.0)  # 500 deg/s roll rate
    data = imu.measure(
        MotionSamples(np.arange(n) * 0.01, np.tile([0, 0, 1.0, 0, 0, 0], (n, 1)), vel, acc)
    )
    np.testing.assert_allclose(data.accel[:, 0], 10 * GRAVITY, rtol=1e-3)
    assert np.all(np.abs(data.accel) <= 10 * GRAVITY)
    assert np.all(data.gyro[:, 0] <= math.radians(300.0)) and data.gyro[0, 0] > math.radians(299)
    lsb = 2.522e-3 * GRAVITY
    codes = data.accel / lsb
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-9)
    assert np.max(np.abs(codes)) <= 2**13 - 1  # 14-bit two's complement
    gyro_codes = imu.measure(platform_motion("moderate"), imu.times(2.0)).gyro / math.radians(
        0.07326
    )
    np.testing.assert_allclose(gyro_codes, np.round(gyro_codes), atol=1e-9)
    # 1 g reads as the nearest code: an error of at most half an LSB
    rest = imu.measure(platform_motion("still"), imu.times(0.1))
    assert abs(rest.accel[0, 2] - GRAVITY) <= lsb / 2


def test_noise_and_bias_statistics():
    imu = Imu.adis16350(seed=3, accel_lsb=0.0, gyro_lsb=0.0)
    data = imu.measure(platform_motion("still"), imu.times(600.0))
    err = data.accel - data.true_accel
    np.testing.assert_allclose(err.mean(axis=0), imu.accel_bias, atol=3 * 0.05 / math.sqrt(6e4))
    np.testing.assert_allclose(err.std(axis=0), 0.05, rtol=0.02)
    np.testing.assert_allclose(
        (data.gyro - data.true_gyro).std(axis=0), math.radians(0.2), rtol=0.02
    )
    assert np.all(np.abs(imu.accel_bias) < 0.1) and np.any(imu.accel_bias != 0)
    # same seed, same data; another seed, other noise
    again = imu.measure(platform_motion("still"), imu.times(600.0))
    np.testing.assert_array_equal(data.accel, again.accel)
    other = Imu.adis16350(seed=4).measure(platform_motion("still"), imu.times(1.0))
    assert not np.allclose(other.accel, data.accel[:100])


def test_noise_density_scales_with_rate():
    assert Imu.adis16350(rate=400.0).accel_noise == pytest.approx(0.1)
    assert Imu.adis16350(rate=400.0, accel_noise=0.3).accel_noise == 0.3
    assert Imu.adis16350(rate=50.0).times(2.0).shape == (100,)


def test_imu_rejects_bad_input():
    with pytest.raises(UnknownOptionError):
        Imu.adis16350(sensitivity=2.0)
    with pytest.raises(InvalidInputError):
        Imu.adis16350(mount=(0.0, 0.0))
    with pytest.raises(InvalidInputError):
        Imu.adis16350(rate=-100.0)
    with pytest.raises(InvalidInputError):
        Imu.adis16350(bits=1)
    imu = Imu.adis16350()
    with pytest.raises(InvalidInputError):
        imu.measure(platform_motion("still"))  # no times
    with pytest.raises(InvalidInputError):
        imu.measure(constant([0, 0, 1, 0, 0, 0]), np.zeros(3))
    with pytest.raises(InvalidInputError):
        imu.measure("still", np.zeros(3))
    with pytest.raises(InvalidInputError):
        imu.measure(platform_motion("still"), [0.0, np.nan])
    with pytest.raises(InvalidInputError, match="100 Hz"):
        imu.measure(platform_motion("still"), np.arange(10) * 0.001)


def test_thesis_heave_case_case():
    case = thesis_heave_case(duration=600.0, dt=0.01, seed=1)
    w = 2 * math.pi * 0.16
    assert case.time.shape == (60001,) and case.time[-1] == pytest.approx(600.0)
    np.testing.assert_allclose(case.heave, 0.15 * np.sin(w * case.time), atol=1e-15)
    np.testing.assert_allclose(case.acc_true, -(w**2) * case.heave, atol=1e-15)
    noise = case.acc_vertical - case.acc_true
    assert noise.mean() == pytest.approx(-0.03, abs=3 * 0.2 / math.sqrt(60001))
    assert noise.std() == pytest.approx(0.2, rel=0.02)
    assert (case.bias, case.noise_sigma, case.frequency, case.dt) == (-0.03, 0.2, 0.16, 0.01)
    np.testing.assert_array_equal(
        thesis_heave_case(seed=1).acc_vertical, thesis_heave_case(seed=1).acc_vertical
    )
    with pytest.raises(InvalidInputError):
        thesis_heave_case(duration=-1.0)
    with pytest.raises(InvalidInputError):
        thesis_heave_case(dt=0.0)


@settings(max_examples=50, deadline=None)
@given(st.floats(-1.2, 1.2), st.floats(-1.2, 1.2), st.floats(-3.1, 3.1))
def test_static_sensor_reads_one_g_whatever_the_attitude(roll, pitch, yaw):
    imu = Imu.adis16350(mount=(0.2, 0.1, -0.1), **IDEAL)
    data = imu.measure(constant([0, 0, 1.0, roll, pitch, yaw], n=2))
    assert np.linalg.norm(data.accel[0]) == pytest.approx(GRAVITY, rel=1e-12)
    # the tilt the complementary filter reads back (thesis eq. 4.2 generalised)
    f = data.accel[0]
    assert math.atan2(f[1], f[2]) == pytest.approx(roll, abs=1e-9)
    assert math.atan2(-f[0], math.hypot(f[1], f[2])) == pytest.approx(pitch, abs=1e-9)
    np.testing.assert_allclose(data.gyro, 0.0, atol=1e-15)


# ----------------------------------------------------------------------------- grades
@pytest.mark.parametrize("name", sorted(IMU_GRADES))
def test_grades_produce_the_documented_noise(name):
    imu = Imu.grade(name, seed=5)
    spec = imu.spec
    data = imu.measure(platform_motion("still"), imu.times(120.0))
    # first differences remove the bias and its slow in-run variation: std = sigma sqrt(2)
    accel = np.diff(data.accel - data.true_accel, axis=0).std(axis=0) / math.sqrt(2.0)
    gyro = np.diff(data.gyro - data.true_gyro, axis=0).std(axis=0) / math.sqrt(2.0)
    np.testing.assert_allclose(accel, spec.accel_noise, rtol=0.05)
    np.testing.assert_allclose(gyro, spec.gyro_noise, rtol=0.05)
    # the total white error the estimators are told of includes the rounding
    np.testing.assert_allclose(accel, spec.accel_sigma, rtol=0.03)
    assert np.all(np.abs(imu.accel_bias) <= spec.accel_bias + 1e-15)
    assert np.all(np.abs(imu.gyro_bias) <= spec.gyro_bias + 1e-15)
    err = data.accel - data.true_accel
    np.testing.assert_allclose(
        err.mean(axis=0),
        imu.accel_bias,
        atol=4 * spec.accel_noise / math.sqrt(12000) + 4 * spec.accel_bias_instability,
    )


def test_grade_figures_match_design_md_and_reach_the_estimators():
    table = {  # DESIGN.md "IMU grades": accel sigma, accel bias, gyro sigma, gyro bias
        "legacy": (0.05, 0.03, 0.01, 0.005),
        "modern": (0.005, 0.005, 0.001, 0.0005),
        "tactical": (0.001, 0.001, 0.0002, 0.00005),
    }
    for name, (sa, ba, sg, bg) in table.items():
        spec = imu_spec(name)
        assert (spec.accel_noise, spec.accel_bias, spec.gyro_noise, spec.gyro_bias) == (
            sa,
            ba,
            sg,
            bg,
        )
        assert spec.rate == 100.0 and spec.bandwidth == 50.0
        assert spec.accel_density == pytest.approx(sa / math.sqrt(50.0))
    thesis = Imu.grade("thesis", seed=9)
    np.testing.assert_array_equal(thesis.accel_bias, [0.0, 0.0, -0.03])
    assert thesis.spec.accel_noise == 0.2
    # tactical ARW 0.09 deg/sqrt(h) is the documented gyro sigma within 25 %
    arw = math.radians(0.09) / 60.0  # [rad/sqrt(s)]
    assert imu_spec("tactical").gyro_density / math.sqrt(2.0) == pytest.approx(arw, rel=0.25)
    # the spec of an Imu is the grade's, whatever way it is passed
    imu = Imu.grade("modern", seed=1, mount=(0.1, 0.0, 0.2))
    assert imu_spec(imu) is imu.spec and imu.spec.mount == (0.1, 0.0, 0.2)
    np.testing.assert_array_equal(imu.mount, [0.1, 0.0, 0.2])
    assert Imu.adis16350().spec.accel_noise == 0.05


def test_grade_rate_overrides_and_errors():
    fast = Imu.grade("legacy", rate=400.0)
    assert fast.rate == 400.0 and fast.accel_noise == pytest.approx(0.1)
    assert fast.spec.accel_density == pytest.approx(imu_spec("legacy").accel_density)
    fixed = Imu.grade("legacy", accel_bias_vector=[0.01, 0.0, -0.02], gyro_noise=0.02)
    np.testing.assert_array_equal(fixed.accel_bias, [0.01, 0.0, -0.02])
    assert fixed.gyro_noise == 0.02 and fixed.spec.gyro_noise == 0.02
    again = Imu.grade("legacy", seed=3).measure(platform_motion("still"), np.arange(50) * 0.01)
    same = Imu.grade("legacy", seed=3).measure(platform_motion("still"), np.arange(50) * 0.01)
    np.testing.assert_array_equal(again.accel, same.accel)
    with pytest.raises(UnknownChoiceError):
        Imu.grade("navigation")
    with pytest.raises(UnknownOptionError):
        Imu.grade("legacy", sensitivity=1.0)
    with pytest.raises(InvalidInputError):
        imu_spec(3.0)


def test_anti_alias_band_low_passes_the_signals():
    imu = Imu.grade("tactical", bandwidth=5.0, accel_noise=0.0, gyro_noise=0.0)
    t = np.arange(2000) * 0.01
    pose = np.zeros((t.size, 6))
    acc = np.zeros((t.size, 6))
    acc[:, 2] = np.sin(2 * math.pi * 20.0 * t)  # far above the band
    pose[:, 2] = 1.0
    data = imu.measure(MotionSamples(t, pose, np.zeros_like(pose), acc))
    assert np.std(data.accel[500:, 2]) < 0.1 * np.std(acc[:, 2])
