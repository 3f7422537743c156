"""Tests of the heave estimators: baseline transfer functions, bias handling, targets, dropouts."""

import math

import numpy as np
import pytest

from redundancy.errors import InvalidInputError, UnknownChoiceError, UnknownOptionError
from redundancy.estimation import (
    ComplementaryFilter,
    HeaveEstimator,
    HighPassHeave,
    SpringDamperHeave,
    vertical_acceleration,
)
from redundancy.estimation.bounds import causal_bound
from redundancy.estimation.heave import STD_TOLERANCE
from redundancy.motion import Imu, platform_motion, sea_state, thesis_heave_case

DT = 0.01


def fit_sinusoid(t, y, f):
    """Amplitude and phase [deg] of the f [Hz] sine component of y (least squares)."""
    w = 2 * math.pi * f
    basis = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    c = np.linalg.lstsq(basis, y, rcond=None)[0]
    return math.hypot(c[0], c[1]), math.degrees(math.atan2(c[1], c[0]))


def _window_std(truth, est):
    """The true heave's RMS as the estimator's statistics average its estimate.

    Every 0.05 s once the transient gains are used, weights ``max(dt_s / adaptation_time,
    1 / n)`` (a running mean, then exponential forgetting).
    """
    stride = int(round(0.05 / est.dt))
    start = int(round(est.transient / est.dt))
    alpha = stride * est.dt / est.adaptation_time
    mean = 0.0
    for n, value in enumerate(truth[start + stride - 1 :: stride], start=1):
        mean += max(alpha, 1.0 / n) * (value * value - mean)
    return math.sqrt(mean)


def relative_rms(estimate, truth, mask):
    return float(
        np.sqrt(np.mean((estimate[mask] - truth[mask]) ** 2)) / np.sqrt(np.mean(truth[mask] ** 2))
    )


@pytest.fixture(scope="module")
def thesis_case():
    return thesis_heave_case(duration=600.0, dt=DT, seed=3)


@pytest.fixture(scope="module")
def moderate_case():
    duration = 600.0
    motion = platform_motion("moderate", seed=2, duration=duration)
    imu = Imu.adis16350(seed=2)
    return imu.measure(motion, imu.times(duration))


# ----------------------------------------------------------------------------- baseline
def test_spring_damper_matches_its_transfer_function_at_0_16_hz():
    """H(s) = s^2 / (s^2 + s + 0.3): |H| about 0.82 and +55 deg at 0.16 Hz, within 2 %."""
    t = np.arange(0.0, 300.0, DT)
    w = 2 * math.pi * 0.16
    heave = 0.15 * np.sin(w * t)
    est = SpringDamperHeave(DT).run(-(w**2) * heave)
    settled = t > 100.0
    amplitude, phase = fit_sinusoid(t[settled], est[settled], 0.16)
    s = 1j * w
    h = s**2 / (s**2 + s + 0.3)
    assert amplitude / 0.15 == pytest.approx(abs(h), rel=0.02)
    assert phase == pytest.approx(math.degrees(np.angle(h)), rel=0.02)
    assert amplitude / 0.15 == pytest.approx(0.82, abs=0.01)
    assert phase == pytest.approx(55.0, abs=1.0)


@pytest.mark.parametrize("f", [0.05, 0.16, 0.5, 2.0])
@pytest.mark.parametrize("k, c", [(0.3, 1.0), (1.0, 0.5)])
def test_spring_damper_frequency_response_is_the_continuous_one(f, k, c):
    s = 1j * 2 * math.pi * f
    expected = s**2 / (s**2 + c * s + k)
    got = SpringDamperHeave(DT, k=k, c=c).frequency_response(f)
    assert abs(got - expected) < 0.01 * abs(expected) + 1e-4


def test_spring_damper_bias_leaves_the_offset_b_over_k():
    est = SpringDamperHeave(DT, k=0.3, c=1.0).run(np.full(8000, -0.03))
    assert est[-1] == pytest.approx(-0.03 / 0.3, rel=1e-3)


def test_high_pass_of_order_two_is_a_spring_damper():
    wc = 2 * math.pi * 0.05
    acc = np.random.default_rng(0).normal(size=3000)
    hp = HighPassHeave(DT, cutoff=0.05, order=2).run(acc)
    sd = SpringDamperHeave(DT, k=wc**2, c=math.sqrt(2) * wc).run(acc)
    np.testing.assert_allclose(hp, sd, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("order", [3, 4])
def test_high_pass_of_order_three_or_more_forgets_a_bias(order):
    est = HighPassHeave(DT, cutoff=0.05, order=order).run(np.full(60000, 0.03))
    peak = np.abs(est).max()
    assert peak > 0.01  # the bias does move it at first
    assert abs(est[-1]) < 1e-3 * peak


# ----------------------------------------------------------------------------- streaming
ESTIMATORS = [
    lambda: SpringDamperHeave(DT),
    lambda: HighPassHeave(DT, cutoff=0.03, order=4),
    lambda: HeaveEstimator(DT, retune_interval=1.0),
]


@pytest.mark.parametrize("make", ESTIMATORS, ids=["spring-damper", "high-pass", "kalman"])
def test_streaming_equals_batch_and_dropouts_are_flagged(make, thesis_case):
    acc = thesis_case.acc_vertical[:6000].copy()
    acc[[100, 2000, 2001, 2002]] = np.nan
    batch, flags = make().run(acc, return_flags=True)
    streaming = make()
    values = []
    stream_flags = []
    for a in acc:
        values.append(streaming.update(a))
        stream_flags.append(streaming.bridged)
    np.testing.assert_allclose(batch, values, rtol=1e-9, atol=1e-12)
    assert np.all(np.isfinite(batch))
    np.testing.assert_array_equal(flags, np.isnan(acc))
    np.testing.assert_array_equal(stream_flags, np.isnan(acc))
    assert streaming.bridged_count == 4


@pytest.mark.parametrize("cls", [SpringDamperHeave, HighPassHeave, HeaveEstimator])
def test_invalid_inputs_raise_typed_errors(cls):
    for bad_dt in (0.0, -0.01, float("nan")):
        with pytest.raises(InvalidInputError):
            cls(bad_dt)
    with pytest.raises(UnknownOptionError):
        cls(DT, no_such_option=1)
    est = cls(DT)
    with pytest.raises(InvalidInputError):
        est.run(np.zeros((10, 2)))
    with pytest.raises(InvalidInputError):
        est.update("fast")


def test_invalid_parameters_raise():
    with pytest.raises(InvalidInputError):
        HighPassHeave(DT, order=1)
    with pytest.raises(InvalidInputError):
        HighPassHeave(DT, cutoff=60.0)
    with pytest.raises(UnknownChoiceError):
        HeaveEstimator(DT, model="spline")
    with pytest.raises(InvalidInputError):
        HeaveEstimator(DT, model="oscillator", damping=1.5)
    with pytest.raises(InvalidInputError):
        HeaveEstimator(DT).forecast(0)
    with pytest.raises(InvalidInputError):
        HeaveEstimator(DT, frequency_range=(1.0, 0.5))
    with pytest.raises(InvalidInputError):
        SpringDamperHeave(DT, k=-1.0)


# ----------------------------------------------------------------------------- the estimator
REGULAR = dict(accel_noise=0.2, model="oscillator", damping=0.003, frequency=0.16, adapt=False)


@pytest.mark.parametrize("seed", [0, 3])
def test_estimator_on_the_thesis_wave_meets_5_percent(seed):
    """0.16 Hz, bias -0.03, N(0, 0.2) (sec. 4.2): <= 5 % of the heave RMS, >= 10x the baseline."""
    case = thesis_heave_case(duration=600.0, dt=DT, seed=seed)
    est = HeaveEstimator(DT, **REGULAR)
    heave = est.run(case.acc_vertical)
    settled = case.time > 300.0
    error = relative_rms(heave, case.heave, settled)
    baseline = relative_rms(SpringDamperHeave(DT).run(case.acc_vertical), case.heave, settled)
    assert est.bias == pytest.approx(-0.03, abs=0.005)
    assert error < 0.05
    assert baseline > 10 * error


def test_estimator_tracks_the_mean_period_of_a_regular_wave(thesis_case):
    """The JONSWAP model started at 0.3 Hz moves its mean frequency to the 0.16 Hz wave.

    A line spectrum is outside the model's family, so the spectral mean period of the estimate
    settles within several per cent of the wave's period, not exactly on it (the JONSWAP seas,
    the model's own family, are tracked to 4 %: see the moderate-sea test).
    """
    est = HeaveEstimator(DT, accel_noise=0.2, frequency=0.3)
    assert est.crossing_frequency == pytest.approx(0.378, rel=0.01)  # the start
    est.run(thesis_case.acc_vertical)
    assert est.crossing_frequency == pytest.approx(0.16, rel=0.1)
    assert est.retunes > 3


def test_estimator_on_the_moderate_sea_with_estimated_attitude(moderate_case):
    """Close to the causal bound of the JONSWAP spectrum, >= 10x better than the baseline."""
    d = moderate_case
    attitude = ComplementaryFilter(DT).run(d.gyro, d.accel)
    acc = vertical_acceleration(d.accel, attitude)
    settled = d.time > 120.0
    est = HeaveEstimator(DT)
    error = relative_rms(est.run(acc), d.true_heave, settled)
    baseline = relative_rms(SpringDamperHeave(DT).run(acc), d.true_heave, settled)
    high_pass = relative_rms(HighPassHeave(DT).run(acc), d.true_heave, settled)
    bound = causal_bound("moderate", 0.05, DT, band=(0.0, 10.0))  # the record's band: 0-10 f_p
    assert bound < error < 1.3 * bound
    assert error < 0.12
    assert baseline > 10 * error
    assert high_pass > 2.5 * error
    # the adaptation finds the sea's peak frequency and heave std without being told: the std
    # it measures is that of the true heave over its own averaging window (the local height of
    # a real sea varies: 0.055 m over the last 120 s of this record, 0.050 m over 120-600 s),
    # and the model's std follows it within the re-tune tolerance
    assert est.frequency == pytest.approx(1.0 / sea_state("moderate").tp, rel=0.04)
    assert est.measured_heave_std == pytest.approx(
        _window_std(d.true_heave, est), rel=0.02
    )
    assert est.heave_std == pytest.approx(est.measured_heave_std, rel=STD_TOLERANCE + 0.005)
    assert est.heave_std == pytest.approx(d.true_heave[settled].std(), rel=0.08)


def test_retuning_is_spread_over_samples(moderate_case):
    """A re-tune runs in small steps: the old gain serves until the new one is complete."""
    d = moderate_case
    acc = vertical_acceleration(d.accel, ComplementaryFilter(DT).run(d.gyro, d.accel))
    est = HeaveEstimator(DT, transient=5.0)
    frequency = est.frequency
    samples_pending = 0
    for a in acc[:12000]:
        est.update(a)
        if est.retuning:
            samples_pending += 1
            assert est.frequency == frequency  # not switched mid-way
        else:
            frequency = est.frequency
    assert est.retunes >= 2
    assert samples_pending >= 10 * est.retunes


def test_forecast_is_the_model_prediction(thesis_case):
    """The oscillator model's forecast follows the regular wave a second ahead."""
    est = HeaveEstimator(DT, **REGULAR)
    acc = thesis_case.acc_vertical
    est.run(acc[:40000])
    ahead = est.forecast(100)
    true = thesis_case.heave[40000:40100]
    assert ahead.shape == (100,)
    assert np.sqrt(np.mean((ahead - true) ** 2)) < 0.06 * thesis_case.heave.std()


def test_estimator_does_not_drift_over_an_hour_of_biased_noise():
    n = int(3600 / DT)
    acc = -0.03 + np.random.default_rng(7).normal(0.0, 0.05, n)
    est = HeaveEstimator(DT, frequency=0.5, heave_std=0.05)
    heave = est.run(acc)
    assert np.all(np.isfinite(heave))
    minute = int(60 / DT)
    early = np.sqrt(np.mean(heave[5 * minute : 15 * minute] ** 2))
    late = np.sqrt(np.mean(heave[-10 * minute :] ** 2))
    assert np.abs(heave[5 * minute :]).max() < 0.05
    assert late < 2.0 * early + 1e-3
    assert est.bias == pytest.approx(-0.03, abs=0.01)


def test_estimator_bridges_a_two_second_dropout(thesis_case):
    acc = thesis_case.acc_vertical.copy()
    gap = (thesis_case.time > 400.0) & (thesis_case.time <= 402.0)
    acc[gap] = np.nan
    est = HeaveEstimator(DT, **REGULAR)
    heave, flags = est.run(acc, return_flags=True)
    np.testing.assert_array_equal(flags, gap)
    err = np.abs(heave - thesis_case.heave)
    assert err[gap].max() < 0.05  # the wave model carries the heave through the gap
    after = (thesis_case.time > 430.0) & (thesis_case.time < 500.0)
    assert relative_rms(heave, thesis_case.heave, after) < 0.08


@pytest.mark.parametrize("order", [1, 2])
def test_wave_component_is_an_exact_discretisation(order):
    """Phi = expm(A dt), and the accumulated noise keeps the stationary variance requested."""
    from scipy import linalg

    from redundancy.estimation import wave_component

    phi, q, c, _ = wave_component(0.4, 0.1, order, 0.02, DT)
    stationary = linalg.solve_discrete_lyapunov(phi, q)
    assert float(c @ stationary @ c) == pytest.approx(0.02, rel=1e-6)
    assert np.all(np.abs(np.linalg.eigvals(phi)) < 1.0)
    np.testing.assert_allclose(q, q.T, atol=1e-15)
