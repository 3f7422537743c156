import math

import numpy as np
import pytest

from redundancy.errors import (
    InvalidInputError,
    OutsideWorkspaceError,
    UnknownChoiceError,
    UnknownOptionError,
)
from redundancy.motion import (
    MotionSamples,
    SeaState,
    StewartPlatform,
    jonswap_spectrum,
    platform_motion,
    sea_state,
)
from redundancy.motion._harmonics import harmonic_sum

T = np.arange(0.0, 60.0, 0.01)


@pytest.fixture(scope="module")
def moderate():
    return platform_motion("moderate", seed=2, duration=600.0)


def _truth(motion, t, order=0):
    """The record's exact content, its lines summed directly (the spectral truth)."""
    f, lines = motion.lines()
    omega = 2 * np.pi * f
    coef = lines * ((1j * omega) ** order)[:, None]
    return harmonic_sum(t, omega, np.zeros_like(omega), coef.real, -coef.imag)


def test_sample_shapes_and_neutral(moderate):
    s = moderate.sample(T)
    assert isinstance(s, MotionSamples) and len(s) == T.size
    assert s.pose.shape == s.velocity.shape == s.acceleration.shape == (T.size, 6)
    assert moderate.neutral_height == 1.0
    assert abs(s.pose[:, 2].mean() - 1.0) < 0.02
    assert moderate(T[:5]).pose.shape == (5, 6)
    assert moderate.sample(3.0).pose.shape == (1, 6)
    np.testing.assert_array_equal(moderate.heave(T[:50]), s.pose[:50, 2] - 1.0)


def test_continuous_spectrum_record(moderate):
    sea = moderate.sea
    # no record is a resolvable sum of lines: spacing <= 1 / record length, the tail to 10 f_p
    assert sea.spacing <= 1 / moderate.duration
    assert sea.high == pytest.approx(10 / 2.21) and sea.low == 0.0
    f, lines = moderate.lines()
    assert f.size == pytest.approx(sea.high / sea.spacing, abs=1)
    assert lines.shape == (f.size, 6)
    assert "continuous spectrum" in moderate.report and "mHz apart" in moderate.report


@pytest.mark.parametrize("name", ["calm", "rough"])
def test_record_matches_the_spectral_truth(name):
    motion = platform_motion(name, seed=3, duration=120.0)
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(0.0, 120.0, 3000))  # arbitrary times: interpolated
    s = motion.sample(t)
    # measured: calm 7e-9, 3e-7, 1.5e-5 of the RMS (the cut-off highest in record steps)
    for order, (got, bound) in enumerate(
        [(s.pose - motion._neutral, 2e-8), (s.velocity, 1e-6), (s.acceleration, 5e-5)]
    ):
        want = _truth(motion, t, order)
        error = np.sqrt(np.mean((got - want) ** 2, axis=0))
        assert np.all(error <= bound * np.sqrt(np.mean(want**2, axis=0))), (order, error)
    # on the record grid: the samples, exact to rounding
    grid = np.arange(0.0, 50.0, motion.sea.step)
    np.testing.assert_allclose(
        motion.sample(grid).pose - motion._neutral, _truth(motion, grid), atol=1e-13
    )


def test_derivatives_are_exact_derivatives_of_the_pose(moderate):
    t = np.array([0.00001, 0.37, 12.5, 301.2, 599.99])
    h = 1e-5
    plus, minus, mid = moderate.sample(t + h), moderate.sample(t - h), moderate.sample(t)
    np.testing.assert_allclose(mid.velocity, (plus.pose - minus.pose) / (2 * h), atol=2e-9)
    np.testing.assert_allclose(
        mid.acceleration, (plus.velocity - minus.velocity) / (2 * h), atol=2e-8
    )


def test_grid_and_arbitrary_times_agree(moderate):
    grid = np.arange(2000) * 0.001 + 100.0  # a 1 kHz grid: the even path
    ragged = grid.copy()
    ragged[::7] += 1e-6  # the general path
    a, b = moderate.sample(grid), moderate.sample(ragged)
    keep = np.ones(grid.size, bool)
    keep[::7] = False
    np.testing.assert_allclose(a.pose[keep], b.pose[keep], atol=1e-12)
    np.testing.assert_allclose(a.acceleration[keep], b.acceleration[keep], atol=1e-9)


def test_times_outside_the_record_are_refused(moderate):
    for bad in ([-0.01, 1.0], [599.0, 600.5]):
        with pytest.raises(InvalidInputError, match="outside the record") as info:
            moderate.sample(bad)
        assert info.value.argument == "t"
    with pytest.raises(InvalidInputError):
        moderate.heave(601.0)
    assert len(moderate.sample([0.0, 600.0])) == 2  # both ends are inside


def test_deterministic_for_a_seed():
    a = platform_motion("calm", seed=5, duration=60.0).sample(T[:300])
    b = platform_motion("calm", seed=5, duration=60.0).sample(T[:300])
    c = platform_motion("calm", seed=6, duration=60.0).sample(T[:300])
    np.testing.assert_array_equal(a.pose, b.pose)
    assert not np.allclose(a.pose, c.pose)


def _periodogram(seeds, duration, name="moderate", **options):
    """Line powers of records of one FFT period each: (2 / df) E[X X^H] estimates, per seed."""
    out = []
    for seed in seeds:
        motion = platform_motion(name, seed=seed, duration=duration, **options)
        sea = motion.sea
        assert sea.period == pytest.approx(duration)  # one period: no leakage
        t = np.arange(sea.points) * sea.step
        x = motion.sample(t).pose - motion._neutral
        spectrum = np.fft.rfft(x, axis=0)[1 : sea.frequencies.size + 1] * (2.0 / sea.points)
        out.append(np.einsum("ki,kj->kij", spectrum, spectrum.conj()) / (2 * sea.spacing))
    return motion, sea.frequencies, np.array(out)


def test_periodogram_of_records_matches_the_cross_spectrum():
    motion, f, estimate = _periodogram(range(8), 600.0)
    fp = 1 / 2.21
    band = (f >= 0.5 * fp) & (f <= 3.0 * fp)
    width = 20  # bins per group: 8 seeds x 20 bins = 160 values per group
    index = np.flatnonzero(band)
    index = index[: index.size // width * width].reshape(-1, width)
    want = motion.cross_spectrum(f[index])  # (groups, width, 6, 6)
    got = estimate[:, index]  # (seeds, groups, width, 6, 6)
    count = got.shape[0] * width
    mean_want = want.mean(axis=1)
    mean_got = got.mean(axis=(0, 2))
    diag = np.real(np.diagonal(mean_want, axis1=-2, axis2=-1))  # (groups, 6)
    for i, j in [(2, 2), (0, 0), (4, 4), (1, 1), (3, 3), (2, 4), (0, 2), (0, 4)]:
        # the mean of n products of complex Gaussians: standard deviation <= sqrt(S_ii S_jj / n)
        sigma = np.sqrt(diag[:, i] * diag[:, j] / count)
        z = np.abs(mean_got[:, i, j] - mean_want[:, i, j]) / sigma
        assert z.max() < 5.0, (i, j, z.max())
        if i == j:
            assert 0.4 < np.mean(z**2) < 1.8, (i, np.mean(z**2))  # chi-square-like: about 1
    # heave follows the surface: its density is the JONSWAP of the sea, to the 10 f_p cut-off
    np.testing.assert_allclose(
        motion.heave_spectrum(f[band]), jonswap_spectrum(f[band], 0.2, 2.21), rtol=1e-12
    )
    assert np.all(motion.heave_spectrum(np.array([10.01 * fp, 20 * fp])) == 0)
    # pitch and surge are in quadrature with heave (the imaginary part carries the cross term)
    assert np.all(np.abs(mean_want[:, 2, 4].real) < 1e-12 * np.abs(mean_want[:, 2, 4].imag))


def test_variance_is_the_integral_of_the_cross_spectrum():
    motion, f, estimate = _periodogram(range(6), 300.0)
    fine = np.linspace(1e-4, motion.sea.high, 40001)
    density = np.real(np.diagonal(motion.cross_spectrum(fine), axis1=1, axis2=2))
    variance = np.trapezoid(density, fine, axis=0)
    assert variance[2] == pytest.approx(0.2**2 / 16, rel=3e-3)  # Hs^2 / 16 less the tail above
    per_seed = np.real(np.diagonal(estimate, axis1=2, axis2=3)).sum(axis=1) * motion.sea.spacing
    lines = np.real(np.diagonal(motion.cross_spectrum(f), axis1=1, axis2=2)) * motion.sea.spacing
    sigma = np.sqrt((lines**2).sum(axis=0) / per_seed.shape[0])  # of the mean of |X|^2 sums
    assert np.all(np.abs(per_seed.mean(axis=0) - variance) < 5 * sigma)


def test_cross_spectrum_is_hermitian_and_includes_scaling_and_band():
    big = SeaState("big", "jonswap", hs=0.6, tp=3.0)
    motion = platform_motion(big, seed=0, duration=120.0)
    assert motion.limited
    f = np.linspace(0.05, 3.0, 50)
    s = motion.cross_spectrum(f)
    assert s.shape == (50, 6, 6)
    np.testing.assert_allclose(s, np.conj(np.swapaxes(s, 1, 2)), atol=1e-18)
    assert np.linalg.eigvalsh(s).min() > -1e-15
    np.testing.assert_allclose(
        motion.heave_spectrum(f), motion.scale**2 * jonswap_spectrum(f, 0.6, 3.0), rtol=1e-12
    )
    cut = platform_motion("moderate", seed=0, duration=100.0, band=(0.6, 4.0))
    fp = 1 / 2.21
    assert cut.heave_spectrum(0.55 * fp) == 0 and cut.heave_spectrum(4.1 * fp) == 0
    assert cut.heave_spectrum(fp) == pytest.approx(float(jonswap_spectrum(fp, 0.2, 2.21)))
    assert platform_motion("still").cross_spectrum([0.5, 1.0]).shape == (2, 6, 6)
    assert np.all(platform_motion("still").heave_spectrum([0.5]) == 0)
    with pytest.raises(InvalidInputError, match="line"):
        platform_motion("thesis-regular").cross_spectrum(0.16)
    with pytest.raises(InvalidInputError):
        motion.cross_spectrum([-1.0])


def test_long_crested_head_sea_stays_in_the_plane():
    motion = platform_motion("rough", seed=1, duration=100.0, spreading=math.inf)
    s = motion.sample(np.arange(0.0, 100.0, 0.01))
    np.testing.assert_allclose(s.pose[:, [1, 3, 5]], 0.0, atol=1e-14)
    assert motion.rms[1] < 1e-12 and motion.rms[0] > 0.01


def test_thesis_regular_heave_is_the_sec_4_2_wave():
    motion = platform_motion("thesis-regular")
    s = motion.sample(T)
    w = 2 * math.pi * 0.16
    np.testing.assert_allclose(s.pose[:, 2] - 1.0, 0.15 * np.sin(w * T), atol=1e-12)
    np.testing.assert_allclose(s.acceleration[:, 2], -0.15 * w**2 * np.sin(w * T), atol=1e-12)
    np.testing.assert_allclose(motion.heave(T), 0.15 * np.sin(w * T), atol=1e-12)
    assert not motion.limited and motion.scale == 1.0
    # the thesis' test motion is a pure heave, a line on purpose, defined at every time
    np.testing.assert_allclose(s.pose[:, [0, 1, 3, 4, 5]], 0.0, atol=1e-15)
    assert motion.gains["heave_gain"] == 1.0 and motion.gains["pitch_gain"] == 0.0
    assert motion.sea is None and len(motion.components) == 1
    assert motion.heave(1e5) == pytest.approx(0.15 * math.sin(w * 1e5), abs=1e-9)


def test_still_water_is_the_neutral_pose():
    motion = platform_motion("still")
    s = motion.sample(T[:100])
    np.testing.assert_array_equal(s.pose, np.tile([0, 0, 1.0, 0, 0, 0], (100, 1)))
    assert np.all(s.velocity == 0) and np.all(s.acceleration == 0)
    assert "still water" in motion.report


@pytest.mark.parametrize("name", ["calm", "moderate", "rough"])
def test_lab_seas_fit_the_workspace_and_have_the_right_heave(name):
    motion = platform_motion(name, seed=1, duration=1800.0)
    assert not motion.limited and motion.scale == 1.0
    s = motion.sample(np.arange(0.0, 1800.0, 0.01))
    sp = motion.platform
    assert np.all(sp.in_workspace(s.pose))
    # the screened workspace check finds the exact largest excursion of the record samples
    samples = motion._record.samples()[0].T
    mid = 0.5 * (sp.min_length + sp.max_length)
    exact = np.abs(sp.inverse_batch(samples) - mid).max() / (0.5 * sp.stroke)
    assert motion.stroke_usage == pytest.approx(exact, rel=1e-12)
    hs = sea_state(name).hs
    # heave RAO 1: heave RMS is Hs / 4 up to the record's sampling error (~4 % in 30 min)
    assert motion.rms[2] == pytest.approx(hs / 4, rel=0.15)
    assert (s.pose[:, 2] - 1).std() == pytest.approx(motion.rms[2], rel=0.002)
    # in-plane motion dominates the out-of-plane one
    assert motion.rms[1] < 0.6 * motion.rms[0] and motion.rms[3] < 0.6 * motion.rms[4]
    assert "out-of-plane RMS" in motion.report


def test_pitch_follows_the_wave_slope():
    # a long-crested head sea: pitch = -G_p W d(eta)/dx, surge = G_x * orbital displacement
    wave = SeaState("r", "regular", amplitude=0.1, frequency=0.5)
    motion = platform_motion(wave, pitch_gain=0.5, surge_gain=0.5)
    k = (2 * math.pi * 0.5) ** 2 / 9.81
    w = math.exp(-0.5 * (k * 0.25) ** 2)
    t = np.linspace(0, 4, 41)
    theta = 2 * math.pi * 0.5 * t - math.pi / 2
    s = motion.sample(t)
    np.testing.assert_allclose(s.pose[:, 4], -0.5 * w * 0.1 * k * np.sin(theta), atol=1e-14)
    np.testing.assert_allclose(s.pose[:, 0], 0.5 * 0.1 * np.sin(theta), atol=1e-14)


def test_oversized_sea_is_scaled_down_and_reported():
    big = SeaState("big", "jonswap", hs=0.6, tp=3.0)
    motion = platform_motion(big, seed=0, duration=600.0)
    assert motion.limited and 0.3 < motion.scale < 1.0
    assert "LIMITED" in motion.report
    s = motion.sample(np.arange(0.0, 600.0, 0.01))
    assert np.all(motion.platform.in_workspace(s.pose, margin=0.005))
    # the scale is tight: 5 % more motion would cross the 10 mm margin somewhere
    neutral = np.array([0, 0, 1.0, 0, 0, 0])
    larger = neutral + 1.05 * (s.pose - neutral)
    assert not np.all(motion.platform.in_workspace(larger, margin=0.01))
    looser = platform_motion(big, seed=0, duration=600.0, stroke_margin=0.0)
    assert looser.scale > motion.scale
    with pytest.raises(OutsideWorkspaceError):
        platform_motion(big, seed=0, duration=600.0, limit=False)


def test_custom_platform_and_gains():
    sp = StewartPlatform.thesis(min_length=0.9, max_length=1.7)
    motion = platform_motion("rough", platform=sp, heave_gain=0.5, duration=100.0)
    unit = platform_motion("rough", platform=sp, duration=100.0)
    assert motion.platform is sp
    assert motion.rms[2] == pytest.approx(0.5 * unit.rms[2], rel=1e-12)


@pytest.mark.parametrize(
    "kwargs,error",
    [
        (dict(colour=1), UnknownOptionError),
        (dict(n_components=150), UnknownOptionError),  # a record has no component count
        (dict(heave_gain=-1.0), InvalidInputError),
        (dict(duration=-5.0), InvalidInputError),
        (dict(platform="thesis"), InvalidInputError),
        (dict(limit="yes"), InvalidInputError),
        (dict(stroke_margin=1.0), InvalidInputError),
        (dict(seed=-3), InvalidInputError),
        (dict(band=(1.2, 3.0)), InvalidInputError),
        (dict(band=3.0), InvalidInputError),
        (dict(spreading=-1.0), InvalidInputError),
        (dict(record_step=0.1), InvalidInputError),
    ],
)
def test_bad_options(kwargs, error):
    with pytest.raises(error):
        platform_motion("calm", **kwargs)


def test_bad_names_and_times(moderate):
    with pytest.raises(UnknownChoiceError):
        platform_motion("tempest")
    with pytest.raises(InvalidInputError):
        moderate.sample([0.0, np.inf])
    with pytest.raises(InvalidInputError):
        moderate.sample(np.zeros((3, 2)))
