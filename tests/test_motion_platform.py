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
    platform_motion,
    sea_state,
)

T = np.arange(0.0, 60.0, 0.01)


@pytest.fixture(scope="module")
def moderate():
    return platform_motion("moderate", seed=2)


def test_sample_shapes_and_neutral(moderate):
    s = moderate.sample(T)
    assert isinstance(s, MotionSamples) and len(s) == T.size
    assert s.pose.shape == s.velocity.shape == s.acceleration.shape == (T.size, 6)
    assert moderate.neutral_height == 1.0
    assert abs(s.pose[:, 2].mean() - 1.0) < 0.02
    assert moderate(T[:5]).pose.shape == (5, 6)
    assert moderate.sample(3.0).pose.shape == (1, 6)


def test_derivatives_are_exact(moderate):
    t = np.array([0.0, 0.37, 12.5, 301.2, 2999.99])
    h = 1e-5
    plus, minus, mid = moderate.sample(t + h), moderate.sample(t - h), moderate.sample(t)
    np.testing.assert_allclose(mid.velocity, (plus.pose - minus.pose) / (2 * h), atol=2e-9)
    np.testing.assert_allclose(
        mid.acceleration, (plus.velocity - minus.velocity) / (2 * h), atol=2e-8
    )


def test_grid_and_arbitrary_times_agree(moderate):
    grid = np.arange(2000) * 0.01 + 100.0
    ragged = grid.copy()
    ragged[::7] += 1e-6  # breaks the uniform-grid fast path
    a, b = moderate.sample(grid), moderate.sample(ragged)
    keep = np.ones(grid.size, bool)
    keep[::7] = False
    np.testing.assert_allclose(a.pose[keep], b.pose[keep], atol=1e-12)
    np.testing.assert_allclose(a.acceleration[keep], b.acceleration[keep], atol=1e-10)


def test_deterministic_for_a_seed():
    a = platform_motion("calm", seed=5).sample(T[:300])
    b = platform_motion("calm", seed=5).sample(T[:300])
    c = platform_motion("calm", seed=6).sample(T[:300])
    np.testing.assert_array_equal(a.pose, b.pose)
    assert not np.allclose(a.pose, c.pose)


def test_thesis_regular_heave_is_the_sec_4_2_wave():
    motion = platform_motion("thesis-regular")
    s = motion.sample(T)
    w = 2 * math.pi * 0.16
    np.testing.assert_allclose(s.pose[:, 2] - 1.0, 0.15 * np.sin(w * T), atol=1e-12)
    np.testing.assert_allclose(s.acceleration[:, 2], -0.15 * w**2 * np.sin(w * T), atol=1e-12)
    np.testing.assert_allclose(motion.heave(T), 0.15 * np.sin(w * T), atol=1e-12)
    assert not motion.limited and motion.scale == 1.0
    # the thesis' test motion is a pure heave
    np.testing.assert_allclose(s.pose[:, [0, 1, 3, 4, 5]], 0.0, atol=1e-15)
    assert motion.gains["heave_gain"] == 1.0 and motion.gains["pitch_gain"] == 0.0


def test_still_water_is_the_neutral_pose():
    motion = platform_motion("still")
    s = motion.sample(T[:100])
    np.testing.assert_array_equal(s.pose, np.tile([0, 0, 1.0, 0, 0, 0], (100, 1)))
    assert np.all(s.velocity == 0) and np.all(s.acceleration == 0)
    assert "still water" in motion.report


@pytest.mark.parametrize("name", ["calm", "moderate", "rough"])
def test_lab_seas_fit_the_workspace_and_have_the_right_heave(name):
    motion = platform_motion(name, seed=1)
    assert not motion.limited and motion.scale == 1.0
    assert motion.stroke_usage <= 1.0
    s = motion.sample(np.arange(0.0, 3600.0, 0.05))
    sp = motion.platform
    assert np.all(sp.in_workspace(s.pose))
    hs = sea_state(name).hs
    # heave RAO 1: RMS heave = sqrt(m0) = Hs / 4 within the band and sampling error
    assert motion.rms[2] == pytest.approx(hs / 4, rel=0.005)
    assert (s.pose[:, 2] - 1).std() == pytest.approx(hs / 4, rel=0.06)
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
    assert motion.platform is sp
    assert motion.rms[2] == pytest.approx(0.25 / 8, rel=0.01)


@pytest.mark.parametrize(
    "kwargs,error",
    [
        (dict(colour=1), UnknownOptionError),
        (dict(heave_gain=-1.0), InvalidInputError),
        (dict(duration=-5.0), InvalidInputError),
        (dict(platform="thesis"), InvalidInputError),
        (dict(limit="yes"), InvalidInputError),
        (dict(stroke_margin=1.0), InvalidInputError),
        (dict(seed=-3), InvalidInputError),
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
