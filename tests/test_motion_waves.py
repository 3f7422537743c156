import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from redundancy.errors import InvalidInputError, UnknownChoiceError, UnknownOptionError
from redundancy.motion import (
    SEA_STATES,
    SeaState,
    WaveComponents,
    froude_scale,
    jonswap_spectrum,
    pierson_moskowitz_spectrum,
    sea_state,
    wave_components,
)
from redundancy.motion._harmonics import harmonic_sum
from redundancy.motion.sea_states import FULL_SCALE


def m0(spectrum, hs, tp, **kw):
    fp = 1.0 / tp
    return quad(lambda f: spectrum(f, hs, tp, **kw), 0.0, 60 * fp, points=[fp], limit=400)[0]


@pytest.mark.parametrize("hs,tp", [(0.1, 1.9), (0.2, 2.21), (2.5, 8.0)])
def test_pierson_moskowitz_m0_is_hs_squared_over_16(hs, tp):
    assert m0(pierson_moskowitz_spectrum, hs, tp) == pytest.approx(hs**2 / 16, rel=1e-4)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 5.0])
@pytest.mark.parametrize("hs,tp", [(0.1, 1.9), (0.25, 2.53)])
def test_jonswap_m0_within_one_percent(hs, tp, gamma):
    assert m0(jonswap_spectrum, hs, tp, gamma=gamma) == pytest.approx(hs**2 / 16, rel=0.01)


def test_spectrum_hand_values_at_the_peak():
    hs, tp = 0.2, 2.21
    # S_PM(fp) = 5/16 Hs^2 Tp exp(-5/4); JONSWAP multiplies by A_gamma * gamma at f = fp
    pm = 5.0 / 16.0 * hs**2 * tp * math.exp(-1.25)
    assert pierson_moskowitz_spectrum(1 / tp, hs, tp) == pytest.approx(pm, rel=1e-12)
    js = (1 - 0.287 * math.log(3.3)) * 3.3 * pm
    assert jonswap_spectrum(1 / tp, hs, tp) == pytest.approx(js, rel=1e-12)


def test_jonswap_peaks_at_fp_and_reduces_to_pm_for_gamma_one():
    f = np.linspace(0.05, 3.0, 20001)
    s = jonswap_spectrum(f, 0.2, 2.21)
    assert f[np.argmax(s)] == pytest.approx(1 / 2.21, abs=2e-4)
    np.testing.assert_allclose(
        jonswap_spectrum(f, 0.2, 2.21, gamma=1.0), pierson_moskowitz_spectrum(f, 0.2, 2.21)
    )
    assert jonswap_spectrum(0.0, 0.2, 2.21) == 0.0
    assert jonswap_spectrum(np.zeros((2, 3)), 0.2, 2.21).shape == (2, 3)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.01, 5.0), st.floats(0.5, 20.0), st.floats(1.0, 7.0), st.floats(0.0, 5.0))
def test_spectrum_is_nonnegative_and_scales_with_hs_squared(hs, tp, gamma, f):
    s1 = jonswap_spectrum(f, hs, tp, gamma)
    s2 = jonswap_spectrum(f, 2 * hs, tp, gamma)
    assert s1 >= 0.0
    assert s2 == pytest.approx(4 * s1, rel=1e-12, abs=1e-300)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(f=1.0, hs=-0.1, tp=2.0),
        dict(f=1.0, hs=0.1, tp=-2.0),
        dict(f=1.0, hs=0.1, tp=0.0),
        dict(f=-1.0, hs=0.1, tp=2.0),
        dict(f=np.nan, hs=0.1, tp=2.0),
        dict(f=1.0, hs=np.nan, tp=2.0),
        dict(f=1.0, hs=0.1, tp=2.0, gamma=0.5),
        dict(f="x", hs=0.1, tp=2.0),
    ],
)
def test_spectrum_rejects_bad_input(kwargs):
    with pytest.raises(InvalidInputError):
        jonswap_spectrum(**kwargs)


def test_sea_states_match_design_table():
    assert set(SEA_STATES) == {"calm", "moderate", "rough", "thesis-regular", "still"}
    assert (sea_state("calm").hs, sea_state("calm").tp) == (0.10, 1.90)
    assert (sea_state("moderate").hs, sea_state("moderate").tp) == (0.20, 2.21)
    assert (sea_state("rough").hs, sea_state("rough").tp) == (0.25, 2.53)
    regular = sea_state("thesis-regular")
    assert regular.kind == "regular" and regular.frequency == 0.16 and regular.amplitude == 0.15
    assert regular.tp == pytest.approx(1 / 0.16)
    assert regular.hs == pytest.approx(2 * math.sqrt(2) * 0.15)
    assert sea_state("still").kind == "still" and sea_state("still").hs == 0.0
    assert all(s.gamma == 3.3 for s in SEA_STATES.values())
    assert sea_state(regular) is regular


def test_unknown_sea_state_lists_the_names():
    with pytest.raises(UnknownChoiceError) as info:
        sea_state("hurricane")
    assert "moderate" in str(info.value) and "thesis-regular" in str(info.value)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(name="x", kind="jonswap", hs=-1.0, tp=2.0),
        dict(name="x", kind="jonswap", hs=0.1, tp=0.0),
        dict(name="x", kind="regular", amplitude=0.1, frequency=-0.1),
        dict(name="x", kind="jonswap", hs=0.1, tp=2.0, gamma=0.2),
    ],
)
def test_sea_state_validates(kwargs):
    with pytest.raises(InvalidInputError):
        SeaState(**kwargs)
    with pytest.raises(UnknownChoiceError):
        SeaState("x", "tsunami")


@pytest.mark.parametrize("name", sorted(FULL_SCALE))
def test_froude_scaling_reproduces_the_lab_states(name):
    hs, tp = FULL_SCALE[name]
    lab = froude_scale(SeaState(name, "jonswap", hs, tp))
    assert lab.hs == pytest.approx(sea_state(name).hs, abs=1e-12)
    assert lab.tp == pytest.approx(sea_state(name).tp, abs=0.005)  # table rounded to 0.01 s
    back = froude_scale(lab, to="full")
    assert (back.hs, back.tp) == pytest.approx((hs, tp))


def test_froude_scale_exponents():
    assert froude_scale(6.0, "time") == pytest.approx(6.0 / math.sqrt(10))
    assert froude_scale(1.0, "frequency") == pytest.approx(math.sqrt(10))
    assert froude_scale(9.81, "acceleration") == 9.81
    assert froude_scale(1500.0, "mass", to="full") == pytest.approx(1.5e6)
    np.testing.assert_allclose(froude_scale(np.array([10.0, 20.0])), [1.0, 2.0])
    reg = froude_scale(SeaState("r", "regular", amplitude=1.5, frequency=0.05))
    assert reg.amplitude == pytest.approx(0.15) and reg.frequency == pytest.approx(0.05 * 10**0.5)
    with pytest.raises(UnknownChoiceError):
        froude_scale(1.0, "colour")
    with pytest.raises(UnknownChoiceError):
        froude_scale(1.0, to="model")
    with pytest.raises(InvalidInputError):
        froude_scale(1.0, ratio=0.0)


def _random_lines(count=150, seed=1):
    rng = np.random.default_rng(seed)
    return WaveComponents(
        rng.uniform(0.2, 2.0, count), rng.uniform(0.0, 0.01, count), rng.uniform(0, 6.3, count)
    )


def test_elevation_derivatives_against_finite_differences():
    comp = _random_lines()
    t = np.linspace(3.0, 40.0, 97)
    h = 1e-5
    fd_v = (comp.elevation(t + h) - comp.elevation(t - h)) / (2 * h)
    fd_a = (comp.velocity(t + h) - comp.velocity(t - h)) / (2 * h)
    np.testing.assert_allclose(comp.velocity(t), fd_v, atol=1e-8)
    np.testing.assert_allclose(comp.acceleration(t), fd_a, atol=1e-7)
    assert isinstance(comp.elevation(1.0), float)
    assert comp.elevation(np.zeros((2, 2))).shape == (2, 2)
    assert comp.m0 == pytest.approx(np.sum(comp.amplitudes**2) / 2)


def test_uniform_grid_fast_path_matches_direct_sum():
    comp = _random_lines()
    t = np.arange(5000) * 0.01 + 12.0
    fast = comp.elevation(t)
    direct = np.sum(
        comp.amplitudes * np.cos(np.multiply.outer(t, comp.omega) + comp.phases), axis=1
    )
    np.testing.assert_allclose(fast, direct, atol=1e-12)
    rng = np.random.default_rng(0)
    c, s = rng.normal(size=(150, 4)), rng.normal(size=(150, 4))
    jittered = t + rng.uniform(0, 1e-3, t.shape)  # not a grid: direct path
    ref = np.cos(np.multiply.outer(jittered, comp.omega) + comp.phases) @ c
    ref += np.sin(np.multiply.outer(jittered, comp.omega) + comp.phases) @ s
    np.testing.assert_allclose(
        harmonic_sum(jittered, comp.omega, comp.phases, c, s), ref, atol=1e-11
    )
    grid = harmonic_sum(t, comp.omega, comp.phases, c, s)
    ref = np.cos(np.multiply.outer(t, comp.omega) + comp.phases) @ c
    ref += np.sin(np.multiply.outer(t, comp.omega) + comp.phases) @ s
    np.testing.assert_allclose(grid, ref, atol=1e-10)


def test_regular_and_still_components():
    comp = wave_components("thesis-regular", seed=9)
    t = np.linspace(0, 20, 11)
    np.testing.assert_allclose(comp.elevation(t), 0.15 * np.sin(2 * np.pi * 0.16 * t), atol=1e-14)
    assert np.all(wave_components("thesis-regular", heading=0.4).directions == 0.4)
    still = wave_components("still")
    assert len(still) == 0 and still.hs == 0.0
    np.testing.assert_array_equal(still.elevation(t), np.zeros_like(t))


def test_an_irregular_sea_is_not_a_set_of_lines():
    with pytest.raises(InvalidInputError, match="continuous-spectrum record"):
        wave_components("moderate", seed=0)


@pytest.mark.parametrize(
    "kwargs,error",
    [
        (dict(n_components=150), UnknownOptionError),
        (dict(band=(0.6, 4.0)), UnknownOptionError),
        (dict(heading=np.nan), InvalidInputError),
        (dict(colour="blue"), UnknownOptionError),
    ],
)
def test_wave_components_rejects_bad_options(kwargs, error):
    with pytest.raises(error):
        wave_components("thesis-regular", **kwargs)


@pytest.mark.parametrize("seed", [-1, 1.5, "a", True])
def test_wave_components_rejects_bad_seed(seed):
    with pytest.raises(InvalidInputError):
        wave_components("thesis-regular", seed=seed)


def test_elevation_rejects_nan_times():
    with pytest.raises(InvalidInputError):
        wave_components("thesis-regular").elevation([0.0, np.nan])


def test_wave_components_validates_its_arrays():
    WaveComponents([0.5], [0.1], [0.0])  # directions default to zero
    with pytest.raises(InvalidInputError):
        WaveComponents([0.5, 0.6], [0.1], [0.0, 1.0])
    with pytest.raises(InvalidInputError):
        WaveComponents([0.5], [-0.1], [0.0])
    with pytest.raises(InvalidInputError):
        WaveComponents([0.5], [0.1], [np.nan])
