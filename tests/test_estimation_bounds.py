"""Tests of the heave error bounds and of the rational wave-spectrum model."""

import math

import numpy as np
import pytest
from scipy import linalg

from redundancy.errors import InvalidInputError, UnknownChoiceError
from redundancy.estimation import _riccati
from redundancy.estimation.bounds import (
    causal_bound,
    fixed_lag_bound,
    heave_spectrum,
    line_fit_reference,
    prediction_bound,
    wiener_bound,
)
from redundancy.estimation.wave_model import (
    JONSWAP_FIT,
    fit_jonswap_model,
    jonswap_model,
    model_spectrum,
    oscillator_model,
)
from redundancy.motion import jonswap_spectrum

DT = 0.01


# ----------------------------------------------------------------------------- Wiener bound
@pytest.mark.parametrize(
    "sea, sigma, expected",
    [
        ("moderate", 0.2, 0.054),
        ("calm", 0.2, 0.081),
        ("moderate", 0.05, 0.015),
        ("calm", 0.05, 0.023),
    ],
)
def test_wiener_bound_reproduces_design_md(sea, sigma, expected):
    assert wiener_bound(sea, sigma, DT) == pytest.approx(expected, abs=0.0015)


def test_wiener_bound_matches_a_direct_quadrature_of_the_design_formula():
    f = np.linspace(0.6 / 2.21, 4.0 / 2.21, 200001)
    s = jonswap_spectrum(f, 0.2, 2.21)
    n = 2.0 * 0.05**2 * DT / (2.0 * math.pi * f) ** 4
    direct = math.sqrt(np.trapezoid(s * n / (s + n), f) / np.trapezoid(s, f))
    assert wiener_bound("moderate", 0.05, DT) == pytest.approx(direct, rel=2e-3)


# ----------------------------------------------------------------------------- causal bound
@pytest.mark.parametrize("sea", ["calm", "moderate", "rough"])
@pytest.mark.parametrize("sigma", [0.05, 0.2])
def test_causal_bound_is_above_the_non_causal_one(sea, sigma):
    causal = causal_bound(sea, sigma, DT)
    assert causal > 1.5 * wiener_bound(sea, sigma, DT)
    # more noise, larger error; a drifting bias costs a little more
    assert causal_bound(sea, 2 * sigma, DT) > causal
    assert causal_bound(sea, sigma, DT, bias_drift=1e-3) > causal


def test_causal_bound_goes_to_zero_without_noise():
    # the untruncated spectrum: a band edge makes the factorisation converge slowly at zero noise
    assert causal_bound("moderate", 0.0, DT, band=None) < 1e-3
    assert causal_bound("moderate", 1e-4, DT, band=None) < 0.01


def test_causal_bound_is_the_kalman_error_of_a_rational_spectrum():
    """For a rational spectrum the causal bound is the steady-state Kalman error of its model.

    The model has relative degree 5, so its acceleration falls fast enough not to alias at
    100 Hz (the bound works with the spectrum below the Nyquist frequency).
    """
    model = jonswap_model((0.8, 1.0, 1.3), (0.1, 0.08, 0.2), 1)
    fp, std, sigma = 0.45, 0.05, 0.05
    n = model.a.shape[0]
    phi = linalg.expm(model.a * fp * DT)
    stationary = std**2 * model.covariance
    q = stationary - phi @ stationary @ phi.T
    h = fp**2 * (model.c @ model.a @ model.a)
    p = linalg.solve_discrete_are(phi.T, h[:, None], q, np.array([[sigma**2]]))
    gain = p @ h / (h @ p @ h + sigma**2)
    post = p - np.outer(gain, p @ h)
    kalman = math.sqrt(float(model.c @ post @ model.c)) / std
    bound = causal_bound(lambda f: model_spectrum(model, f, fp, std), sigma, DT, points=2**15)
    assert bound == pytest.approx(kalman, rel=0.01)
    assert n == 6


def test_lead_makes_the_causal_bound_grow():
    leads = [0.0, 0.25, 0.5, 1.0, 2.0]
    values = [causal_bound("moderate", 0.05, DT, lead=h) for h in leads]
    assert np.all(np.diff(values) > 0)
    assert values[-1] < 1.0 + 1e-9


def test_prediction_bound_grows_with_horizon_and_with_noise():
    horizons = [0.1, 0.5, 1.0, 2.0]
    fine = prediction_bound("moderate", horizons, DT, heave_noise=1e-4)
    coarse = prediction_bound("moderate", horizons, DT, heave_noise=1e-2)
    assert np.all(np.diff(fine) > 0)
    assert np.all(coarse > fine)
    assert prediction_bound("moderate", [0.0], DT, heave_noise=1e-3)[0] < 0.05


def test_bound_inputs_are_validated():
    with pytest.raises(UnknownChoiceError):
        wiener_bound("hurricane", 0.05)
    with pytest.raises(InvalidInputError):
        causal_bound("thesis-regular", 0.05)
    with pytest.raises(InvalidInputError):
        causal_bound("moderate", -1.0)
    with pytest.raises(InvalidInputError):
        causal_bound("moderate", 0.05, dt=0.0)
    with pytest.raises(InvalidInputError):
        prediction_bound("moderate", [-1.0])
    with pytest.raises(InvalidInputError):
        wiener_bound(lambda f: np.zeros_like(f), 0.05)
    with pytest.raises(InvalidInputError):
        causal_bound("moderate", 0.05, points=10)
    s = heave_spectrum("moderate")
    assert s(np.array([0.1, 0.45, 2.0]))[[0, 2]].tolist() == [0.0, 0.0]


# ----------------------------------------------------------------------------- wave model
def test_stored_fit_is_what_the_fit_returns():
    freqs, damps = fit_jonswap_model(5, JONSWAP_FIT["numerator_power"], JONSWAP_FIT["gamma"])
    np.testing.assert_allclose(freqs, JONSWAP_FIT["frequencies"], rtol=2e-3)
    np.testing.assert_allclose(damps, JONSWAP_FIT["dampings"], rtol=1e-2)


def test_model_spectrum_follows_jonswap_where_it_matters():
    model = jonswap_model()
    f = np.linspace(0.62, 3.0, 60)  # peak frequencies
    ratio = model_spectrum(model, f) / jonswap_spectrum(f, 4.0, 1.0)
    assert np.all(np.abs(np.log(ratio)) < math.log(2.0))
    peak = (f > 0.85) & (f < 1.4)
    assert np.all(np.abs(ratio[peak] - 1.0) < 0.25)  # the fit ripples about the peak
    # unit variance, and the spectrum scales with the peak frequency and the std
    grid = np.geomspace(0.01, 200.0, 20001)
    assert np.trapezoid(model_spectrum(model, grid), grid) == pytest.approx(1.0, rel=1e-3)
    scaled = model_spectrum(model, 0.45 * f, peak=0.45, std=0.05)
    np.testing.assert_allclose(scaled, model_spectrum(model, f) * 0.05**2 / 0.45, rtol=1e-9)


@pytest.mark.parametrize(
    "model", [jonswap_model(), oscillator_model(0.01)], ids=["jonswap", "oscillator"]
)
def test_model_realisation_is_consistent(model):
    n = model.a.shape[0]
    # the covariance solves the Lyapunov equation and gives unit variance
    residual = (
        model.a @ model.covariance + model.covariance @ model.a.T + np.outer(model.b, model.b)
    )
    assert np.abs(residual).max() < 1e-9 * np.abs(model.covariance).max()
    assert float(model.c @ model.covariance @ model.c) == pytest.approx(1.0, rel=1e-9)
    # relative degree >= 3: heave and its two derivatives are functions of the state
    assert abs(model.c @ model.b) < 1e-9
    assert abs(model.c @ model.a @ model.b) < 1e-9 * np.linalg.norm(model.c @ model.a)
    assert sum(size for _, size in model.blocks) == n
    assert np.all(np.linalg.eigvals(model.a).real < 0)


def test_jonswap_crossing_period_is_the_spectral_one():
    """T_z = sqrt(m0 / m2) of the model, by quadrature, and close to the JONSWAP 0.78 Tp."""
    model = jonswap_model()
    f = np.geomspace(1e-3, 1e3, 40001)
    s = model_spectrum(model, f)
    tz = math.sqrt(np.trapezoid(s, f) / np.trapezoid(f**2 * s, f))
    assert model.crossing_period == pytest.approx(tz, rel=5e-3)
    fj = np.linspace(0.3, 60.0, 600001)
    sj = jonswap_spectrum(fj, 4.0, 1.0)
    assert model.crossing_period == pytest.approx(
        math.sqrt(np.trapezoid(sj, fj) / np.trapezoid(fj**2 * sj, fj)), rel=0.05
    )


def test_model_validation():
    with pytest.raises(InvalidInputError):
        jonswap_model((1.0, 1.2), (0.1, 0.1), 2)  # relative degree 2
    with pytest.raises(InvalidInputError):
        jonswap_model((1.0, 1.0), (0.1, 0.1), 1)  # repeated pole pair
    with pytest.raises(InvalidInputError):
        oscillator_model(0.0)


# ----------------------------------------------------------------------------- Riccati
def test_doubling_matches_scipy_dare():
    model = jonswap_model()
    n = model.a.shape[0]
    f = np.eye(n + 1)
    f[:n, :n] = linalg.expm(model.a * 0.45 * DT)
    q = np.zeros((n + 1, n + 1))
    stationary = 0.05**2 * model.covariance
    q[:n, :n] = stationary - f[:n, :n] @ stationary @ f[:n, :n].T
    q[n, n] = 1e-8 * DT
    h = np.append(0.45**2 * (model.c @ model.a @ model.a), 1.0)
    expected = linalg.solve_discrete_are(f.T, h[:, None], q, np.array([[0.05**2]]))
    got = _riccati.solve(f, q, h, 0.05**2)
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-9 * np.abs(expected).max())
    steps = _riccati.doubling_steps(f, q, h, 0.05**2)
    count = 0
    try:
        while True:
            next(steps)
            count += 1
    except StopIteration:
        pass
    assert 10 <= count <= 8 * _riccati.MAX_DOUBLINGS


# ----------------------------------------------------------------------------- brute force
def _model_case(dt):
    model = jonswap_model((0.8, 1.0, 1.3), (0.1, 0.08, 0.2), 1)
    fp, std = 0.45, 0.05
    phi = linalg.expm(model.a * fp * dt)
    stationary = std**2 * model.covariance
    q = stationary - phi @ stationary @ phi.T
    h = fp**2 * (model.c @ model.a @ model.a)
    spectrum = lambda f: model_spectrum(model, f, fp, std)  # noqa: E731
    return model, phi, q, h, std, spectrum


def _augment(phi, q, h, c, extra_q):
    """Add random-walk states (variances extra_q per step) entering the measurement with gain 1."""
    n, m = phi.shape[0], len(extra_q)
    big = np.eye(n + m)
    big[:n, :n] = phi
    qq = np.zeros((n + m, n + m))
    qq[:n, :n] = q
    qq[n:, n:] = np.diag(extra_q)
    return big, qq, np.concatenate([h, np.ones(m)]), np.concatenate([c, np.zeros(m)])


def test_fixed_lag_bound_is_the_error_of_a_state_augmented_kalman_smoother():
    dt, sigma, lag = 0.05, 0.05, 6
    model, phi, q, h, std, spectrum = _model_case(dt)
    n = phi.shape[0]
    # state (x_k, z_{k-1}, ..., z_{k-lag}): the smoother is the filter of the augmented state
    size = n + lag
    big = np.zeros((size, size))
    big[:n, :n] = phi
    big[n, :n] = model.c
    for i in range(1, lag):
        big[n + i, n + i - 1] = 1.0
    qq = np.zeros((size, size))
    qq[:n, :n] = q
    hh = np.concatenate([h, np.zeros(lag)])
    p = linalg.solve_discrete_are(big.T, hh[:, None], qq, np.array([[sigma**2]]))
    post = p - np.outer(p @ hh, p @ hh) / (hh @ p @ hh + sigma**2)
    # the last augmented state is z_{k-lag} given y up to k
    kalman = math.sqrt(post[-1, -1]) / std
    bound = fixed_lag_bound(spectrum, sigma, lag * dt, dt, points=2**14)
    assert bound == pytest.approx(kalman, rel=0.01)
    assert bound < causal_bound(spectrum, sigma, dt, points=2**14)
    assert wiener_bound(spectrum, sigma, dt, points=2**14) < bound


def test_attitude_coupled_bound_is_the_kalman_error_with_a_tilt_random_walk():
    dt, sigma, gyro, drift = 0.05, 0.05, 0.01, 2e-3
    model, phi, q, h, std, spectrum = _model_case(dt)
    # the two random walks (bias, g x tilt) add up to one in the measurement
    big, qq, hh, cc = _augment(phi, q, h, model.c, [drift**2 * dt + (9.81 * gyro * dt) ** 2])
    p = linalg.solve_discrete_are(big.T, hh[:, None], qq, np.array([[sigma**2]]))
    post = p - np.outer(p @ hh, p @ hh) / (hh @ p @ hh + sigma**2)
    kalman = math.sqrt(float(cc @ post @ cc)) / std
    bound = causal_bound(spectrum, sigma, dt, bias_drift=drift, gyro_noise=gyro, points=2**15)
    assert bound == pytest.approx(kalman, rel=0.02)
    assert bound > causal_bound(spectrum, sigma, dt, bias_drift=drift, points=2**15) * 1.1


def test_fixed_lag_bounds_reproduce_design_md():
    # DESIGN.md, sigma 0.05, moderate, band-limited: 0.1 s 7.9, 0.25 s 6.7, 0.5 s 5.0, 1 s 2.8 %
    for lag, expected in ((0.1, 0.079), (0.25, 0.067), (0.5, 0.050), (1.0, 0.028)):
        assert fixed_lag_bound("moderate", 0.05, lag) == pytest.approx(expected, abs=0.0015)
    with pytest.raises(InvalidInputError):
        fixed_lag_bound("moderate", 0.05, -1.0)


def test_line_fit_reference_recovers_a_noise_free_wave_exactly():
    """Worked by hand: y = A w^2 (-cos(w t + phi)) + c is the acceleration of the heave
    z = A cos(w t + phi); the fit on the grid point at w returns z with zero residual."""
    dt, f, amplitude, phase, bias = 0.01, 0.2, 0.3, 0.7, -0.05
    w = 2.0 * math.pi * f
    t = np.arange(6000) * dt
    accel = -amplitude * w * w * np.cos(w * t + phase) + bias
    times = np.array([10.0, 25.5, 59.0])
    grid = f * np.array([0.99, 0.995, 1.0, 1.005, 1.01])
    heave = line_fit_reference(accel, dt, times, grid)
    np.testing.assert_allclose(heave, amplitude * np.cos(w * times + phase), atol=1e-9)


def test_line_fit_reference_error_falls_as_one_over_root_time_in_noise():
    """Efficiency check: in white noise the fitted wave's error variance falls as 1/N (the
    Cramer-Rao rate of a sinusoid's amplitude and phase, here at its known frequency); between
    100 s and 400 s of record the RMS error over 100 noise draws halves (2 +- 15 %)."""
    dt, f, amplitude, sigma = 0.01, 0.16, 0.15, 0.2
    w = 2.0 * math.pi * f
    t = np.arange(40001) * dt
    clean = -amplitude * w * w * np.cos(w * t)
    rng = np.random.default_rng(7)
    errors = []
    for _ in range(100):
        accel = clean + sigma * rng.standard_normal(t.size)
        heave = line_fit_reference(accel, dt, [100.0, 400.0], [f])
        errors.append(heave - amplitude * np.cos(w * np.array([100.0, 400.0])))
    rms = np.sqrt(np.mean(np.square(errors), axis=0))
    assert rms[0] / rms[1] == pytest.approx(2.0, rel=0.15)


def test_line_fit_reference_validates_its_inputs():
    accel = np.zeros(1000)
    with pytest.raises(InvalidInputError, match="times"):
        line_fit_reference(accel, 0.01, [20.0], [0.1])
    with pytest.raises(InvalidInputError, match="frequencies"):
        line_fit_reference(accel, 0.01, [5.0], [0.0])
    with pytest.raises(InvalidInputError, match="dt"):
        line_fit_reference(accel, -0.01, [5.0], [0.1])
