"""Tests of the continuous-spectrum sea: grid, bin energies, spreading moments, synthesis."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from redundancy.errors import InvalidInputError
from redundancy.motion import DirectionalSea, jonswap_spectrum, sea_state, spreading_moments
from redundancy.motion._harmonics import harmonic_sum
from redundancy.motion.spectral_sea import SeaSpectrum, record_step, sea_spectrum

MODERATE = sea_state("moderate")


def _g(beta):
    return np.array([1.0, math.cos(beta), math.sin(beta), math.sin(beta) * math.cos(beta)])


@pytest.mark.parametrize("spreading", [0.0, 1.0, 2.5, 10.0, 40.0])
@pytest.mark.parametrize("heading", [0.0, 0.7])
def test_spreading_moments_match_quadrature_of_the_cos_2s_law(spreading, heading):
    norm = quad(lambda th: math.cos(th / 2) ** (2 * spreading), -math.pi, math.pi)[0]
    want = np.empty((4, 4))
    for i in range(4):
        for j in range(4):
            want[i, j] = quad(
                lambda th, i=i, j=j: _g(heading + th)[i] * _g(heading + th)[j]
                * math.cos(th / 2) ** (2 * spreading),
                -math.pi,
                math.pi,
            )[0] / norm
    np.testing.assert_allclose(spreading_moments(spreading, heading), want, atol=1e-10)


def test_long_crested_moments_are_one_direction():
    m = spreading_moments(math.inf, 0.3)
    np.testing.assert_allclose(m, np.outer(_g(0.3), _g(0.3)), atol=1e-15)
    assert np.linalg.eigvalsh(spreading_moments(10.0, 0.3)).min() > 0  # four independent


def test_record_step_ladder():
    for name in ("calm", "moderate", "rough"):
        high = 10 / sea_state(name).tp
        assert record_step(high) == 0.02 and 1 / (0.02 * high) >= 8
    assert record_step(1.25) == 0.08  # 0.01 * 2^k: 100 Hz times are sub-steps of it
    assert record_step(12.6) == 0.005  # 0.01 / m
    assert record_step(4.0, 0.01) == 0.01
    with pytest.raises(InvalidInputError, match="record_step"):
        record_step(5.0, 0.05)


@pytest.fixture(scope="module")
def sea():
    return DirectionalSea(MODERATE, seed=4, duration=1000.0)


def test_component_spacing_is_at_most_one_over_the_record_length(sea):
    assert sea.period >= 1000.0 and sea.spacing == pytest.approx(1 / sea.period)
    assert sea.spacing <= 1 / 1000.0
    np.testing.assert_allclose(np.diff(sea.frequencies), sea.spacing)
    assert sea.frequencies[0] == pytest.approx(sea.spacing)
    # the tail up to 10 f_p, all of it
    assert abs(sea.frequencies[-1] - 10 / MODERATE.tp) <= 0.5 * sea.spacing
    assert sea.points * sea.step == pytest.approx(sea.period)


def test_bins_carry_the_band_energy(sea):
    fp = 1 / MODERATE.tp
    band = quad(
        lambda f: jonswap_spectrum(f, 0.2, 2.21), 0.0, 10 * fp, points=[fp], limit=400
    )[0]
    assert sea.energies.sum() == pytest.approx(band, rel=1e-6)
    assert band == pytest.approx(0.2**2 / 16 * (1 - 8.2e-5), rel=3e-3)  # the tail above: 8e-5
    # each bin: the density integrated over [f - df/2, f + df/2]
    k = 300
    lo, hi = sea.frequencies[k] - sea.spacing / 2, sea.frequencies[k] + sea.spacing / 2
    exact = quad(lambda f: jonswap_spectrum(f, 0.2, 2.21), lo, hi)[0]
    assert sea.energies[k] == pytest.approx(exact, rel=1e-9)
    limited = DirectionalSea(MODERATE, seed=4, duration=1000.0, band=(0.6, 4.0))
    inside = quad(lambda f: jonswap_spectrum(f, 0.2, 2.21), 0.6 * fp, 4 * fp, limit=200)[0]
    assert limited.energies.sum() == pytest.approx(inside, rel=1e-6)
    assert np.all(limited.energies[limited.frequencies < 0.6 * fp - limited.spacing] == 0)


def test_amplitudes_are_complex_gaussian_with_the_moment_covariance():
    sea = DirectionalSea(MODERATE, seed=1, duration=3600.0)
    keep = sea.energies > 0  # the lowest bins underflow to 0
    unit = sea.amplitudes[keep] / np.sqrt(sea.energies[keep])[:, None]
    count = unit.shape[0]
    covariance = (unit.T @ unit.conj()) / count  # E[c c^H] = 2 M
    standard = 2.0 * np.sqrt(np.outer(np.diag(sea.moments), np.diag(sea.moments)) / count)
    assert np.all(np.abs(covariance - 2 * sea.moments) <= 5 * standard + 1e-12)
    # Rayleigh amplitudes of the elevation moment: E|c|^4 = 2 (E|c|^2)^2 for a complex Gaussian
    power = np.abs(unit[:, 0]) ** 2
    assert np.mean(power**2) / np.mean(power) ** 2 == pytest.approx(2.0, abs=0.15)
    # uniform phases
    assert abs(np.mean(np.exp(1j * np.angle(unit[:, 0])))) < 5 / math.sqrt(count)


def test_deterministic_for_a_seed():
    a = DirectionalSea(MODERATE, seed=3, duration=200.0).amplitudes
    b = DirectionalSea(MODERATE, seed=3, duration=200.0).amplitudes
    c = DirectionalSea(MODERATE, seed=5, duration=200.0).amplitudes
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_synthesis_is_the_trigonometric_sum_and_its_derivatives():
    sea = DirectionalSea(sea_state("calm"), seed=2, duration=60.0)
    rng = np.random.default_rng(0)
    lines = rng.standard_normal((sea.frequencies.size, 2)) + 1j * rng.standard_normal(
        (sea.frequencies.size, 2)
    )
    table = sea.synthesise(lines)
    t = np.arange(sea.points) * sea.step
    omega = 2 * np.pi * sea.frequencies
    for order in range(3):
        coef = lines * ((1j * omega) ** order)[:, None]
        want = harmonic_sum(t, omega, np.zeros_like(omega), coef.real, -coef.imag)
        np.testing.assert_allclose(table[order].T, want, atol=1e-9 * np.abs(want).max())


def test_rejects_what_is_not_an_irregular_sea():
    with pytest.raises(InvalidInputError, match="JONSWAP"):
        DirectionalSea(sea_state("thesis-regular"), seed=0, duration=10.0)


def test_any_irregular_spectrum_swell_plus_wind_sea_at_full_scale():
    """One synthesis for every spectrum: a sum's band runs from the lowest to the highest peak."""
    swell, wind = SeaSpectrum.jonswap(1.0, 14.0, 5.0), SeaSpectrum.pierson_moskowitz(1.5, 6.0)
    both = swell + wind
    assert both.variance == pytest.approx((1.0**2 + 1.5**2) / 16)
    assert both.cutoff((0.0, 10.0)) == (0.0, pytest.approx(10 / 6.0))
    assert both.peak_frequency == pytest.approx(1 / 14.0)
    sea = DirectionalSea(both, seed=2, duration=1800.0)
    assert sea.high == pytest.approx(10 / 6.0) and sea.spacing <= 1 / 1800.0
    f = np.linspace(1e-4, sea.high, 200001)
    assert sea.energies.sum() == pytest.approx(np.trapezoid(both(f), f), rel=1e-3)
    np.testing.assert_allclose(
        sea.spectrum(np.array([0.05, 0.2, 2.0])),
        [both(0.05), both(0.2), 0.0],
    )
    # a state and its spectrum give the same record
    state = DirectionalSea(MODERATE, seed=1, duration=100.0)
    spectrum = DirectionalSea(sea_spectrum(MODERATE), seed=1, duration=100.0)
    np.testing.assert_array_equal(state.amplitudes, spectrum.amplitudes)
    with pytest.raises(InvalidInputError):
        DirectionalSea(SeaSpectrum.regular(0.2, 0.1), seed=0, duration=10.0)
    with pytest.raises(InvalidInputError):
        SeaSpectrum.regular(0.1, 1.0) + wind
