"""Tests of the motion reference unit, its Wiener filters and the continuous-spectrum signals."""

import math

import numpy as np
import pytest
from scipy import signal

from redundancy import _jit as kern_jit
from redundancy.errors import InvalidInputError, UnknownChoiceError, UnknownOptionError
from redundancy.estimation import _mru_kernel as kern
from redundancy.estimation._wiener import mixed_fir, wiener_filters
from redundancy.estimation.bounds import (
    causal_bound,
    fixed_lag_bound,
    heave_spectrum,
    line_fit_reference,
)
from redundancy.estimation.mru import Forecast, MotionReferenceUnit
from redundancy.estimation.signals import (
    SeaSpectrum,
    case_grid,
    motion_truth,
    synthesize_motion,
)
from redundancy.motion import Imu, jonswap_spectrum

DT = 0.01
needs_jit = pytest.mark.skipif(
    not kern_jit.COMPILED, reason="numba not installed: the estimator runs in pure Python (slow)"
)
MODERATE = SeaSpectrum.jonswap(0.2, 2.21, name="moderate")


def _case(duration, grade="legacy", seed=1, spectrum=MODERATE, **options):
    motion = synthesize_motion(spectrum, duration, DT, seed=seed, **options)
    imu = Imu.grade(grade, seed=seed)
    return motion, imu, imu.measure(motion.samples), motion_truth(motion.samples)


def _rel(a, b, mask):
    return float(np.sqrt(np.mean((a[mask] - b[mask]) ** 2) / np.mean(b[mask] ** 2)))


@pytest.fixture(scope="module")
def short_case():
    return _case(60.0)


# ----------------------------------------------------------------------------- signals
def test_synthesized_motion_has_the_spectrum_it_reports():
    motion = synthesize_motion(MODERATE, 1200.0, DT, seed=3)
    assert motion.spacing == pytest.approx(1.0 / 1200.0)
    pose = motion.samples.pose
    f = np.linspace(1e-3, 50.0, 200001)
    for axis in (0, 2, 4):
        expected = math.sqrt(np.trapezoid(motion.axis_spectrum(axis)(f), f))
        assert pose[:, axis].std() == pytest.approx(expected, rel=0.1)
    cross = motion.cross_spectrum([0.3, 0.45, 1.0])
    for axis in range(6):
        np.testing.assert_allclose(
            motion.axis_spectrum(axis)(np.array([0.3, 0.45, 1.0])), cross[:, axis, axis].real
        )
    # velocity and acceleration are the derivatives of the pose
    v = np.gradient(pose[:, 2], DT)
    assert np.corrcoef(v, motion.samples.velocity[:, 2])[0, 1] > 0.999
    again = synthesize_motion(MODERATE, 1200.0, DT, seed=3)
    np.testing.assert_array_equal(pose, again.samples.pose)


def test_regular_wave_and_grid():
    motion = synthesize_motion(SeaSpectrum.regular(0.16, 0.15), 10.0, DT)
    np.testing.assert_allclose(
        motion.samples.pose[:, 2] - 1.0,
        0.15 * np.sin(2 * math.pi * 0.16 * motion.samples.time),
        atol=1e-12,
    )
    grid = case_grid()
    assert {c.split for c in grid} == {"tune", "held-out"}
    assert {c.kind for c in grid} == {"jonswap", "pm", "bimodal", "regular"}
    tp = [1.0 / c.spectrum.peak_frequency for c in grid if not c.spectrum.is_regular]
    assert min(tp) <= 1.05 and max(tp) >= 19.0
    with pytest.raises(InvalidInputError):
        SeaSpectrum.regular(0.1, 1.0) + MODERATE


# ----------------------------------------------------------------------------- Wiener filters
def _filter_error(g, spectrum, sigma, drift, derivative=0, lead=0, points=2**17):
    """Error variance of the lag-domain filter ``g`` in the frequency domain (independent of the
    design's normal equations): signal error, white noise and the random walk (``sum g = 0``).
    The target is the ``derivative`` of the heave ``lead`` samples ahead."""
    f = np.fft.fftfreq(points, DT)
    w = 2 * math.pi * f
    pz = spectrum(np.abs(f)) / (2 * DT)
    pz[0] = 0.0
    padded = np.zeros(points)
    padded[: g.size] = g
    response = np.fft.fft(padded)  # sum_m g_m e^{-i w m}
    target = (1j * w) ** derivative * np.exp(1j * w * lead * DT)
    signal_error = np.mean(np.abs(target + response * w**2) ** 2 * pz)
    tail_sums = np.cumsum(g[::-1])[::-1][1:]  # sum_{m >= k} g_m, k >= 1
    return signal_error + sigma**2 * np.sum(g**2) + drift**2 * DT * np.sum(tail_sums**2)


def test_wiener_filter_error_is_the_causal_bound():
    spectrum = lambda f: jonswap_spectrum(np.abs(f), 0.2, 2.21)  # noqa: E731
    filters = wiener_filters(spectrum, 0.05, DT, drift=1e-4, targets=((0, 0), (0, 50)))
    var = filters.variance[0]
    assert math.sqrt(filters.error[0] / var) == pytest.approx(
        causal_bound(spectrum, 0.05, DT, bias_drift=1e-4, band=None), rel=2e-3
    )
    assert math.sqrt(filters.error[1] / var) == pytest.approx(
        fixed_lag_bound(spectrum, 0.05, 0.5, DT, bias_drift=1e-4, band=None), rel=2e-3
    )


@pytest.mark.parametrize("sigma", [0.05, 0.001])
def test_mixed_fir_error_is_its_frequency_domain_error_and_near_the_bound(sigma):
    """The design's own error equals the error of its weights evaluated independently, and with
    a 14-period memory it is within a few per cent of the causal and fixed-lag bounds, also at
    tactical noise (where truncating the infinite Wiener filter is far off). The spectrum ends
    at 10 peak frequencies, as the simulated seas do: beyond the block features' band the
    finite form cannot follow an acceleration tail up to the Nyquist frequency."""
    spectrum = heave_spectrum("moderate", band=(0.0, 10.0))
    drift = 2e-4
    fir = mixed_fir(
        spectrum, sigma, DT, head=55, block=9, tail=340, drift=drift,
        targets=((0, 0), (1, 0), (0, 50), (0, -25), (0, -50)),
    )  # fmt: skip
    g = fir.lag_weights()
    assert g.shape == (5, 55 + 9 * 340)
    np.testing.assert_allclose(g.sum(axis=1), 0.0, atol=1e-12)  # a constant bias is rejected
    for row, derivative, lead in ((0, 0, 0), (1, 1, 0), (3, 0, 25), (4, 0, 50)):
        assert fir.error[row] == pytest.approx(
            _filter_error(g[row], spectrum, sigma, drift, derivative, lead), rel=1e-3
        )
    rel = np.sqrt(fir.error / fir.variance)
    bound = causal_bound(spectrum, sigma, DT, bias_drift=drift)
    lagged = fixed_lag_bound(spectrum, sigma, 0.5, DT, bias_drift=drift)
    assert bound < rel[0] < 1.05 * bound
    assert lagged < rel[2] < 1.06 * lagged
    # the predictors (a lead as target) come as near their prediction bounds
    for row, lead in ((3, 0.25), (4, 0.5)):
        ahead = causal_bound(spectrum, sigma, DT, bias_drift=drift, lead=lead)
        assert ahead < rel[row] < 1.05 * ahead
    ramp = mixed_fir(spectrum, sigma, DT, head=55, block=9, tail=340, drift=drift, moments=2)
    lags = ramp.lag_weights()[0]
    assert lags.sum() == pytest.approx(0.0, abs=1e-12)
    assert lags @ np.arange(lags.size) == pytest.approx(0.0, abs=1e-8)  # a ramp is rejected


def test_mixed_fir_on_a_record_reaches_its_design_error():
    spectrum = lambda f: jonswap_spectrum(np.abs(f), 0.2, 2.21)  # noqa: E731
    fir = mixed_fir(spectrum, 0.05, DT, head=55, block=9, tail=340, drift=2e-4)
    motion = synthesize_motion(MODERATE, 600.0, DT, seed=2)
    y = motion.samples.acceleration[:, 2] + 0.05 * np.random.default_rng(0).standard_normal(
        len(motion.samples.time)
    )
    out = signal.lfilter(fir.lag_weights()[0], 1.0, y + 0.03)  # a constant bias is rejected
    heave = motion.samples.pose[:, 2] - 1.0
    mask = motion.samples.time > 100.0
    expected = math.sqrt(fir.error[0] / fir.variance[0])
    assert 0.8 * expected < _rel(out, heave, mask) < 1.2 * expected


# ----------------------------------------------------------------------------- estimator
@needs_jit
def test_streaming_equals_batch_and_is_deterministic(short_case):
    _, imu, data, _ = short_case
    batch = MotionReferenceUnit(DT, grade=imu).run(data.gyro, data.accel)
    stream = MotionReferenceUnit(DT, grade=imu)
    heave = np.array(
        [stream.update(g, a).heave for g, a in zip(data.gyro, data.accel, strict=True)]
    )
    np.testing.assert_allclose(heave, batch.heave, rtol=0, atol=1e-12)
    again = MotionReferenceUnit(DT, grade="legacy").run(data.gyro, data.accel)
    np.testing.assert_array_equal(again.heave, batch.heave)
    est = stream.update(data.gyro[0], data.accel[0])
    assert isinstance(est.heave, float) and isinstance(est.bridged, bool)


@needs_jit
def test_streaming_equals_batch_across_the_line_trackers_start():
    """The same numbers however the record is fed, once the line tracker is in use (~180 s).

    Its start read the reported estimate, which ``run`` left stale until it returned: one
    ``run`` over a thesis regular wave, ``run`` in 1 s blocks and ``update`` per sample gave
    three different heaves (RMS error 3.6 / 10.7 / 6.4 % over 120-600 s on seed 1, 0.1 m
    apart at worst). Now the line starts from zero (its replay fits it to the record) and
    ``run`` keeps the reported estimate current at every check.
    """
    motion, imu, data, truth = _case(
        200.0, grade="thesis", spectrum=SeaSpectrum.regular(0.16, 0.15), surge_gain=0.0,
        sway_gain=0.0, roll_gain=0.0, pitch_gain=0.0, yaw_gain=0.0,
    )
    whole = MotionReferenceUnit(DT, grade="thesis").run(data.gyro, data.accel).heave
    blocks_unit = MotionReferenceUnit(DT, grade="thesis")
    blocks = np.concatenate([
        blocks_unit.run(data.gyro[k : k + 137], data.accel[k : k + 137]).heave
        for k in range(0, len(data.time), 137)
    ])
    stream = MotionReferenceUnit(DT, grade="thesis")
    heave = np.array(
        [stream.update(g, a).heave for g, a in zip(data.gyro, data.accel, strict=True)]
    )
    assert stream.line_mode  # the heave comes from the line tracker by the record's end
    np.testing.assert_array_equal(whole, heave)
    np.testing.assert_array_equal(blocks, heave)


def test_grade_figures_are_read_from_the_spec():
    mru = MotionReferenceUnit(DT, grade="tactical")
    assert mru.accel_noise == pytest.approx(Imu.grade("tactical").spec.accel_sigma)
    assert MotionReferenceUnit(0.005, grade="legacy").spec.accel_noise == pytest.approx(
        0.05 * math.sqrt(2.0)
    )
    with pytest.raises(UnknownChoiceError):
        MotionReferenceUnit(DT, grade="navigation")
    with pytest.raises(UnknownOptionError):
        MotionReferenceUnit(DT, sea_state="moderate")
    with pytest.raises(InvalidInputError):
        MotionReferenceUnit(DT, lag=3.0)
    with pytest.raises(InvalidInputError):
        MotionReferenceUnit(DT).update([0.0, 0.0], [0.0, 0.0, 9.81])
    with pytest.raises(InvalidInputError):
        MotionReferenceUnit(DT).forecast(100000)


@needs_jit
def test_forecast_has_growing_variance(short_case):
    _, imu, data, _ = short_case
    mru = MotionReferenceUnit(DT, grade=imu, horizon=1.0)
    mru.run(data.gyro, data.accel)
    forecast = mru.forecast()
    assert isinstance(forecast, Forecast) and forecast.mean.shape == (100, 3)
    assert np.all(np.isfinite(forecast.mean)) and np.all(np.diff(forecast.variance[:, 0]) > 0)


@needs_jit
def test_forecast_continues_the_reported_estimate():
    # the wave models' own value now differs from the reported (filtered) estimate; the
    # forecast starts from the latter, with its rate, so its first samples extrapolate it
    _, imu, data, _ = _case(240.0, seed=4)
    mru = MotionReferenceUnit(DT, grade=imu, horizon=1.0)
    batch = mru.run(data.gyro[:-200], data.accel[:-200])
    # after a batch run too: the estimate reported now is the batch's last
    first = mru.forecast(1).mean[0, 0]
    assert abs(first - (batch.heave[-1] + batch.heave_rate[-1] * DT)) < 0.5 * abs(
        batch.heave_rate[-1]
    ) * DT + 1e-5
    worst = np.zeros(3)
    for k in range(len(data.gyro) - 200, len(data.gyro), 10):
        for j in range(k, k + 10):
            est = mru.update(data.gyro[j], data.accel[j])
        mean = mru.forecast(5).mean
        ahead = np.array([
            est.heave + est.heave_rate * DT, est.surge + est.surge_rate * DT, est.pitch
        ])
        scale = np.array([abs(est.heave_rate), abs(est.surge_rate), 1.0]) * DT + 1e-5
        worst = np.maximum(worst, np.abs(mean[0] - ahead) / scale)
    # within about one step's motion: the heave predictor's first step is the optimal
    # lead-1 prediction, which differs from the rate estimate's extrapolation by the
    # curvature and by the two filters' own errors (worst 0.6 over these samples); surge's
    # is the noisiest; pitch within 1e-5 rad plus one step at ~0.1 rad/s. Started off the
    # estimate, heave and surge were 46 and 70 steps' motion off.
    assert worst[0] < 1.0 and worst[1] < 3.0 and worst[2] < 1.0


@needs_jit
def test_band_edge_is_measured_and_the_forecast_reaches_its_bound():
    """The sea ends at 10 peak frequencies (the simulated band): the unit finds that edge in
    the acceleration spectrum and designs its filters to it, so that with a low-noise sensor
    the 0.25 s heave forecast comes near its prediction bound (2.6x with a design edge 0.2 %
    too low, 1.6x with the 12 peak frequencies assumed before the edge is measured; 1.12x
    here with the design edge 3 % and two bins above the measured one, 1.07x at 1 %). The
    forecast between the predictors' nodes is their spline, equal to the exact predictor at
    every lead."""
    motion, imu, data, truth = _case(300.0, grade="tactical", seed=2)
    mru = MotionReferenceUnit(DT, grade=imu, horizon=0.5)
    start = 24000
    mru.run(data.gyro[:start], data.accel[:start])
    edge = 10.0 / 2.21
    assert edge < mru.band_edge < 1.06 * edge  # 3 % and two bins of margin above it
    lead = 25
    errors, gaps = [], []
    exact = mixed_fir(
        _design_spectrum(mru), mru.accel_noise, DT, head=mru._fir_shape[1],
        block=mru._fir_shape[0], tail=mru._fir_shape[2], drift=mru._fir_drift(kern.HEAVE),
        targets=tuple((0, -j) for j in range(1, lead + 1)),
    )  # fmt: skip
    for k in range(start, len(data.gyro) - lead - 10, 10):
        mru.run(data.gyro[k : k + 10], data.accel[k : k + 10])
        mean = mru.forecast(lead).mean[:, 0]
        errors.append(mean[-1] - truth.heave[k + 9 + lead])
        gaps.append(mean - exact.weights @ mru._fir_features(kern.HEAVE))
    scale = truth.heave[start:].std()
    bound = causal_bound(
        motion.heave_spectrum, imu.spec.accel_sigma, DT, bias_drift=2e-6, lead=lead * DT
    )
    assert np.sqrt(np.mean(np.square(errors))) / scale < 1.15 * bound
    assert np.sqrt(np.mean(np.square(gaps))) < 1e-3 * scale


def test_a_band_edge_measured_a_little_low_does_not_break_the_forecast():
    """Calm lab sea, tactical grade, seed 4: the record's Welch spectrum puts the edge of the
    sea's band (10 peak frequencies) about 2 % low. With a design edge 1 % and two bins above
    it the filters were designed for a band narrower than the sea's: the 0.25 s forecast was
    3.8x its bound over 120-600 s and the real-time heave 1.27x; with the 3 % margin 1.03x
    and 1.06x."""
    spectrum = SeaSpectrum.jonswap(0.1, 1.9)
    motion, imu, data, truth = _case(600.0, grade="tactical", seed=4, spectrum=spectrum)
    mru = MotionReferenceUnit(DT, grade=imu, horizon=0.5)
    start, lead = 12000, 25
    mru.run(data.gyro[:start], data.accel[:start])
    assert mru.band_edge > 10.0 / 1.9
    errors, heave = [], []
    for k in range(start, len(data.gyro) - lead - 10, 10):
        part = mru.run(data.gyro[k : k + 10], data.accel[k : k + 10])
        heave.append(part.heave - truth.heave[k : k + 10])
        errors.append(mru.forecast(lead).mean[-1, 0] - truth.heave[k + 9 + lead])
    scale = truth.heave[start:].std()
    sigma, drift = imu.spec.accel_sigma, 2e-6
    ahead = causal_bound(motion.heave_spectrum, sigma, DT, bias_drift=drift, lead=lead * DT)
    assert np.sqrt(np.mean(np.square(errors))) / scale < 1.25 * ahead
    now = causal_bound(motion.heave_spectrum, sigma, DT, bias_drift=drift)
    assert np.sqrt(np.mean(np.square(np.concatenate(heave)))) / scale < 1.15 * now


def test_a_low_first_frequency_does_not_design_the_filters_narrower_than_the_sea():
    """Calm lab sea (band to 10 peak frequencies, 5.3 Hz), tactical grade, seed 12: acquired
    at 0.45 Hz, the design cut at 12 tracked peak frequencies fell below the sea's band until
    the edge was measured; the 4-5 Hz error it let through dragged the moment matching to
    0.27 Hz (heave error 130-200 % at 60-90 s, 0.33 Hz at 120 s, 1.27x its bound over
    120-600 s). Cut at 12 times the higher of the tracked and the bank's peak, it converges
    by 120 s."""
    spectrum = SeaSpectrum.jonswap(0.1, 1.9)
    motion, imu, data, truth = _case(600.0, grade="tactical", seed=12, spectrum=spectrum)
    mru = MotionReferenceUnit(DT, grade=imu)
    start = 12000
    mru.run(data.gyro[:start], data.accel[:start])
    assert mru.frequency[kern.HEAVE] == pytest.approx(1.0 / 1.9, rel=0.05)
    rest = mru.run(data.gyro[start:], data.accel[start:])
    error = np.sqrt(np.mean((rest.heave - truth.heave[start:]) ** 2)) / truth.heave[start:].std()
    bound = causal_bound(motion.heave_spectrum, imu.spec.accel_sigma, DT, bias_drift=2e-6)
    assert error < 1.15 * bound


def _design_spectrum(mru):
    from redundancy.estimation.mru import _jonswap_at

    f = mru.frequency[kern.HEAVE]
    return _jonswap_at(f, mru.std[kern.HEAVE], cut=mru._cut(f))


@needs_jit
def test_band_edge_follows_a_wider_band():
    """A sea twice as wide (to 20 peak frequencies) has its edge found there, not at 10."""
    _, imu, data, _ = _case(120.0, grade="modern", seed=3, band=(0.0, 20.0))
    mru = MotionReferenceUnit(DT, grade=imu)
    mru.run(data.gyro, data.accel)
    edge = 20.0 / 2.21
    assert edge < mru.band_edge < 1.06 * edge  # 3 % and two bins of margin above it


@needs_jit
@pytest.mark.slow
def test_surge_is_levelled_with_the_gyros_not_with_the_tilt_corrections(monkeypatch):
    """The surge and sway filters' input levelled with the gyro-propagated attitude: on a seed
    not tuned on (legacy, moderate, 100-200 s), surge 1.09x / sway 1.11x their bounds,
    against 1.33x / 1.30x levelled with the unit's own attitude (its wave-frequency tilt
    corrections), which a pull time of one sample reproduces."""
    import redundancy.estimation.mru as unit

    motion, imu, data, truth = _case(200.0, seed=5)
    mask = data.time > 100.0
    spec = imu.spec

    def ratios():
        est = unit.MotionReferenceUnit(DT, grade=imu).run(data.gyro, data.accel)
        out = []
        for axis, name in ((0, "surge"), (1, "sway")):
            bound = causal_bound(
                motion.axis_spectrum(axis), spec.accel_sigma, DT, gyro_noise=spec.gyro_sigma
            )
            out.append(_rel(getattr(est, name), getattr(truth, name), mask) / bound)
        return np.array(out)

    levelled = ratios()
    monkeypatch.setattr(unit, "LEVEL_TIME", DT)
    tilted = ratios()
    assert np.all(levelled < 0.92 * tilted)
    assert np.all(levelled < 1.2)


@needs_jit
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_attitude_turns_by_the_mean_rate_of_each_step(seed):
    """The gyros sample the rate at the sample times; a step turned by the newer rate alone
    leads the attitude by half a period. With a quiet, unbiased sensor (tactical, noise /10)
    the roll and pitch errors were 0.014-0.038 deg in the moderate sea (the rates times 5 ms),
    with the trapezoidal rule 0.0005-0.0027 deg; the surge error 6.8-11 % -> 0.7-2.8 %."""
    import dataclasses

    motion = synthesize_motion(MODERATE, 200.0, DT, seed=seed)
    truth = motion_truth(motion.samples)
    quiet = dataclasses.replace(
        Imu.grade("tactical").spec, accel_noise=1e-4, gyro_noise=2e-5, accel_bias=0.0,
        gyro_bias=0.0, accel_bias_instability=0.0, gyro_bias_instability=0.0,
    )
    imu = Imu.grade(quiet, seed=seed)
    data = imu.measure(motion.samples)
    est = MotionReferenceUnit(DT, grade=imu).run(data.gyro, data.accel)
    later = data.time > 100.0
    for angle in ("roll", "pitch"):
        miss = (getattr(est, angle) - getattr(truth, angle))[later]
        assert np.degrees(np.sqrt(np.mean(miss**2))) < 0.005, angle
    assert _rel(est.surge, truth.surge, later) < 0.04


@needs_jit
def test_the_wiener_filters_are_laid_out_for_the_tracked_frequency():
    """On the lab rough sea the bank's first peak is 0.78 Hz and moment matching brings the
    heave frequency to 0.40 Hz within 30 s; laid out for the first, the filters' memory was 7
    of the sea's periods and their design error 1.095x the causal bound of their own design
    spectrum (tactical). Laid out again when the frequency moves past RELAYOUT_RATIO: 1.02x."""
    import redundancy.estimation.mru as unit

    rough = SeaSpectrum.jonswap(0.25, 2.53)
    motion, imu, data, truth = _case(150.0, grade="tactical", spectrum=rough)
    mru = MotionReferenceUnit(DT, grade=imu)
    mru.run(data.gyro, data.accel)
    f, std = mru.frequency[kern.HEAVE], mru.std[kern.HEAVE]
    assert f == pytest.approx(1.0 / 2.53, rel=0.1)
    block, head, tail = mru._fir_shape
    memory = (head + tail * block) * DT * f  # in periods of the tracked frequency
    assert memory == pytest.approx(unit.MEMORY_PERIODS, rel=unit.RELAYOUT_RATIO - 1.0)
    design = unit._jonswap_at(f, std, cut=mru._cut(f))
    bound = causal_bound(design, imu.spec.accel_sigma, DT, bias_drift=mru._fir_drift(kern.HEAVE))
    assert math.sqrt(mru._fir_error[kern.HEAVE, 0]) / std < 1.05 * bound


@needs_jit
def test_the_wiener_filters_never_reach_past_the_record():
    """The history before the first sample is zeros: a memory longer than the record sees a
    step from zero to the accelerometer's bias, double-integrated (heave errors of 27x the
    heave on a JONSWAP Tp 7 s sea, 40-100 s). At the acquisition (40 s) a long sea's filters
    are cut to the record, and grow with it."""
    sea = SeaSpectrum.jonswap(1.5, 7.0, 5.0)
    motion, imu, data, truth = _case(200.0, grade="tactical", seed=2, spectrum=sea)
    mru = MotionReferenceUnit(DT, grade=imu)
    memories = []
    for start in range(0, len(data.time), 1000):
        mru.run(data.gyro[start : start + 1000], data.accel[start : start + 1000])
        block, head, tail = mru._fir_shape
        memories.append(head + tail * block)
        if mru.acquisitions:
            assert memories[-1] <= mru._count + block
    assert mru.acquisitions >= 1
    assert memories[-1] > memories[4]  # grown since the acquisition (40-50 s)
    later = (data.time > 40.0) & (data.time < 100.0)
    est = MotionReferenceUnit(DT, grade=imu).run(data.gyro, data.accel)
    assert _rel(est.heave, truth.heave, later) < 0.5


@needs_jit
def test_a_long_sea_is_not_re_acquired_on_the_banks_scatter():
    """On a Pierson-Moskowitz Tp 20 s sea the bank's peak scatters by a factor of two (a few
    periods of averaging); a disagreement held for three checks (30 s) re-acquired the sea at
    the wrong frequency at 450 and 510 s (heave error 152 % and 21 % over the next 30 s).
    Held for ten tracked periods, the first acquisition stands."""
    sea = SeaSpectrum.pierson_moskowitz(3.0, 20.0)
    motion, imu, data, truth = _case(600.0, grade="tactical", spectrum=sea)
    mru = MotionReferenceUnit(DT, grade=imu)
    est = mru.run(data.gyro, data.accel)
    assert mru.acquisitions == 1
    assert mru.frequency[kern.HEAVE] == pytest.approx(0.05, rel=0.25)
    later = data.time > 120.0
    assert _rel(est.heave, truth.heave, later) < 0.15


@needs_jit
def test_a_bank_peak_twice_the_sea_does_not_re_acquire_it():
    """Legacy MEMS on a JONSWAP Tp 7 s sea: the bank's peak stays at ~2x the sea's; counted as
    a disagreement (ratio 2) it re-acquired the sea at 0.21 Hz at 120 s and the heave error
    over 120-180 s was 40 %."""
    sea = SeaSpectrum.jonswap(1.5, 7.0, 5.0)
    motion, imu, data, truth = _case(300.0, grade="legacy", seed=2, spectrum=sea)
    mru = MotionReferenceUnit(DT, grade=imu)
    est = mru.run(data.gyro, data.accel)
    assert mru.acquisitions == 1
    window = (data.time >= 120.0) & (data.time < 180.0)
    assert _rel(est.heave, truth.heave, window) < 0.15


@needs_jit
@pytest.mark.slow
def test_moderate_sea_near_the_bounds_with_defaults():
    """Regression guard at the measured level: on the continuous-spectrum sea (seed of
    ``_case``, 400 s) the defaults reach 0.93x the causal heave bound (a finite record; the
    bound is computed with a drift above the grade's), 1.18x the surge bound, pitch 0.19 deg."""
    motion, imu, data, truth = _case(400.0)
    est = MotionReferenceUnit(DT, grade=imu).run(data.gyro, data.accel)
    mask = data.time > 120.0
    spec = imu.spec
    bound = causal_bound(motion.heave_spectrum, spec.accel_sigma, DT, bias_drift=2e-4)
    assert _rel(est.heave, truth.heave, mask) < 1.05 * bound
    surge_bound = causal_bound(
        motion.axis_spectrum(0), spec.accel_sigma, DT, gyro_noise=spec.gyro_sigma
    )
    assert _rel(est.surge, truth.surge, mask) < 1.3 * surge_bound
    pitch = np.degrees(np.sqrt(np.mean((est.pitch - truth.pitch)[mask] ** 2)))
    assert pitch < 0.25
    assert not est.line_mode.any()  # an irregular sea is never taken for a line


@needs_jit
@pytest.mark.slow
def test_dropouts_and_a_gyro_bias_step_are_survived_and_forgotten():
    motion, imu, data, truth = _case(300.0)
    reference = MotionReferenceUnit(DT, grade=imu).run(data.gyro, data.accel)
    gyro, accel = data.gyro.copy(), data.accel.copy()
    accel[15000:15200] = np.nan  # a 2 s accelerometer dropout at 150 s
    gyro[15500:15550, 1] = np.nan
    gyro[16000:, 0] += 0.003  # a gyro bias step at 160 s
    est = MotionReferenceUnit(DT, grade=imu).run(gyro, accel)
    for name in ("heave", "surge", "roll", "pitch", "delayed_heave"):
        assert np.all(np.isfinite(getattr(est, name))), name
    assert est.bridged[15000:15200].all() and est.bridged.sum() == 250
    later = data.time > 220.0  # 60 s after the step
    assert _rel(est.heave, truth.heave, later) < 1.2 * _rel(reference.heave, truth.heave, later)
    assert np.degrees(np.sqrt(np.mean((est.roll - truth.roll)[later] ** 2))) < 0.5


@needs_jit
@pytest.mark.slow
def test_regular_wave_with_defaults_is_the_least_squares_fit_of_its_record():
    """The line tracker locks and comes as near the truth as the efficient estimate of the same
    record, the causal least-squares fit of a sinusoid of unknown frequency
    (:func:`line_fit_reference`): within 25 %. (Before the tracker was refitted at the
    frequency it found, this record's error was 1.49x the fit's: an extended Kalman filter
    keeps the phase error of its first linearisation.) A record's error scatters around the
    ensemble Cramer-Rao figure both ways, so the test holds the unit against its record's own
    reference, not against a fixed percentage."""
    motion, imu, data, truth = _case(
        300.0,
        grade="thesis",
        spectrum=SeaSpectrum.regular(0.16, 0.15),
        surge_gain=0.0,
        sway_gain=0.0,
        roll_gain=0.0,
        pitch_gain=0.0,
        yaw_gain=0.0,
    )
    mru = MotionReferenceUnit(DT, grade="thesis")
    est = mru.run(data.gyro, data.accel)
    assert mru.line_mode and mru.line_frequency == pytest.approx(0.16, rel=1e-3)
    times = np.arange(120.0, 299.0, 1.0)
    fit = line_fit_reference(
        data.accel[:, 2], DT, times, 0.16 * np.linspace(0.9975, 1.0025, 161)
    )
    at = np.rint(times / DT).astype(int)
    mask = data.time >= 120.0
    scale = np.sqrt(np.mean(truth.heave[mask] ** 2))
    reference = np.sqrt(np.mean((fit - truth.heave[at]) ** 2)) / scale
    assert reference < 0.05  # the record is an ordinary one: the fit is near 2-3 %
    assert _rel(est.heave, truth.heave, mask) < 1.25 * reference


@needs_jit
@pytest.mark.parametrize("grade", ["modern", "tactical"])
def test_a_slow_regular_wave_is_tracked_with_a_low_noise_imu(grade):
    """A line is recognised by its own innovations: whiter than noise plus a little. Before,
    line mode waited for the broadband channel to agree within its reported error, which with
    these grades it reports far too small: on the grid's 0.05 Hz, 1 m wave the heave error over
    120-600 s was 15.7 % (modern) and 58 % (tactical), the line entered at 200-470 s."""
    motion, imu, data, truth = _case(200.0, grade=grade, spectrum=SeaSpectrum.regular(0.05, 1.0))
    mru = MotionReferenceUnit(DT, grade=imu)
    est = mru.run(data.gyro, data.accel)
    assert mru.line_mode and mru.line_frequency == pytest.approx(0.05, rel=1e-3)
    assert est.line_mode[data.time >= 140.0].all()
    assert _rel(est.heave, truth.heave, data.time >= 140.0) < 0.01


@needs_jit
def test_surge_of_a_regular_wave_is_a_line_at_the_heave_lines_frequency():
    """In line mode surge is fitted at the wave's own frequency (the heave line's phasor times
    a complex gain, least squares over the record, a slow tilt error taken by a constant and
    a ramp). Worked check: the reported surge and surge rate are a line, ``rate = -w Im``
    of the same phasor, so ``surge^2 + (rate / w)^2`` is constant; and the error is small
    (10.5 % with the broadband Wiener filters on this 0.5 Hz wave, modern grade)."""
    motion, imu, data, truth = _case(200.0, grade="modern", spectrum=SeaSpectrum.regular(0.5, 0.05))
    mru = MotionReferenceUnit(DT, grade=imu)
    est = mru.run(data.gyro, data.accel)
    later = data.time >= 150.0
    assert est.line_mode[later].all()
    assert _rel(est.surge, truth.surge, later) < 0.03
    w = 2.0 * math.pi * mru.line_frequency
    envelope = np.hypot(est.surge, est.surge_rate / w)[later]
    assert np.ptp(envelope) < 0.02 * envelope.mean()


@needs_jit
def test_a_weak_swell_under_a_noisy_sensor_is_not_taken_for_a_line():
    """The line's innovations are near white here too (the swell's acceleration is small
    against the thesis sensor's 0.2 m/s^2), but the unexplained part is a large share of the
    line's own power: without that share test line mode was on for 60 % of the record."""
    motion, imu, data, truth = _case(
        300.0, grade="thesis", spectrum=SeaSpectrum.jonswap(1.5, 20.0, 1.0)
    )
    est = MotionReferenceUnit(DT, grade=imu).run(data.gyro, data.accel)
    assert not est.line_mode.any()


def test_kernel_layout_constants():
    assert kern.STATES == 2 * kern.BLOCKS and kern.EXTRA == kern.WAVE == kern.STATES - 2


@needs_jit
@pytest.mark.parametrize("seed", [0, 2])
def test_a_tactical_imu_does_not_make_the_attitude_diverge_at_start_up(seed):
    """Trusting the levelled horizontal acceleration to a tactical grade's 0.001 m/s^2 took
    the first seconds' wave acceleration for tilt: on these episode records (moderate sea, the
    episode's IMU seed) the roll error grew to ~100 deg within a second. With the floor
    (``TILT_NOISE_FLOOR``) the attitude is within 0.1 deg after 10 s."""
    from redundancy.episode.base_motion import true_base_motion
    from redundancy.episode.sensing.mru import IMU_SEED_OFFSET

    n = 3000
    truth = true_base_motion("moderate", seed, DT, n, 0.0)
    imu = Imu.grade("tactical", seed=seed + IMU_SEED_OFFSET, rate=1.0 / DT)
    t = np.arange(n) * DT
    data = imu.measure(truth.motion_source, t)
    est = MotionReferenceUnit(DT, grade=imu).run(data.gyro, data.accel)
    later = t > 10.0
    for angle, axis in (("roll", 3), ("pitch", 4)):
        miss = (getattr(est, angle) - truth.pose[:, axis])[later]
        error = np.degrees(np.sqrt(np.mean(miss**2)))
        assert error < 0.1, (angle, error)
