"""Tests of the heave predictor: exact on a sinusoid, error growing with horizon, dropouts."""

import math

import numpy as np
import pytest

from redundancy.errors import InvalidInputError, UnknownOptionError
from redundancy.estimation import HeavePredictor
from redundancy.estimation.bounds import prediction_bound
from redundancy.motion import platform_motion

DT = 0.01


def horizon_errors(predictions, signal, horizons, start):
    """Normalised RMS error of the h-step predictions for each h in horizons [samples]."""
    out = []
    for h in horizons:
        pred = predictions[start : len(signal) - h, h - 1]
        true = signal[start + h :]
        out.append(np.sqrt(np.mean((pred - true) ** 2)) / signal[start:].std())
    return np.array(out)


def test_predicts_a_sinusoid_a_second_ahead():
    t = np.arange(0.0, 120.0, DT)
    y = 0.1 * np.sin(2 * math.pi * 0.4 * t + 0.3) + 0.04 * np.sin(2 * math.pi * 0.7 * t)
    pred = HeavePredictor(DT, 100).run(y)
    err = horizon_errors(pred, y, [10, 50, 100], int(60 / DT))
    assert err[0] < 0.01
    assert np.all(err < 0.04)


@pytest.fixture(scope="module")
def moderate_heave():
    t = np.arange(0.0, 420.0, DT)
    z = platform_motion("moderate", seed=5, duration=t[-1]).heave(t)
    return z - z.mean()


def test_error_grows_with_horizon_on_the_moderate_sea(moderate_heave):
    """Within 1.4-2.3x the best linear predictor of the simulated spectrum on the model's grid.

    The sea carries its f^-5 tail up to 10 f_p (4.5 Hz), heave known exactly. The default
    model samples at 10 Hz, which bounds what any predictor on that grid can do (0.1 s: 5.4 %,
    0.5 s: 19.9 % of the heave RMS) above the full-rate bound (1.1 %, 14.8 %): the content
    above ~2 Hz between the model's samples is lost. Between two model samples the newest data
    are up to 0.09 s older than the lead says (the 0.1 s error is 7 % just after a model sample
    and 16 % just before the next: 12 % RMS, 2.3x the grid's bound).
    """
    horizons = [10, 50, 100, 200, 300]
    pred = HeavePredictor(DT, 300).run(moderate_heave)
    err = horizon_errors(pred, moderate_heave, horizons, int(120 / DT))
    assert np.all(np.diff(err) > 0)
    spectrum = platform_motion("moderate", seed=5, duration=420.0 - DT).heave_spectrum
    leads = [0.1, 0.5]
    full_rate = prediction_bound(spectrum, leads, DT, heave_noise=1e-5)
    on_grid = prediction_bound(spectrum, leads, 0.1, heave_noise=1e-5, points=2**15)
    assert np.all(on_grid > full_rate)
    assert on_grid[0] < err[0] < 2.5 * on_grid[0]
    assert on_grid[1] < err[1] < 1.5 * on_grid[1]
    assert err[-1] < 1.0


def test_dropouts_are_bridged_and_flagged(moderate_heave):
    y = moderate_heave[:20000].copy()
    y[15000:15050] = np.nan
    p = HeavePredictor(DT, 50)
    flags = []
    for value in y:
        p.update(value)
        flags.append(p.bridged)
        assert np.all(np.isfinite(p.predict()))
    np.testing.assert_array_equal(flags, np.isnan(y))
    assert p.bridged_count == 50
    # after the gap it predicts as well as one that saw no gap
    clean = HeavePredictor(DT, 50)
    for value in moderate_heave[:20000]:
        clean.update(value)
    assert np.abs(p.predict() - clean.predict()).max() < 0.2 * moderate_heave.std()


def test_shape_and_run_match_the_streaming_interface():
    y = np.sin(np.arange(500) * DT)
    p = HeavePredictor(DT, 7)
    p.update(0.1)
    assert p.predict().shape == (7,)
    a = HeavePredictor(DT, 7).run(y)
    b = HeavePredictor(DT, 7)
    rows = []
    for value in y:
        b.update(value)
        rows.append(b.predict())
    np.testing.assert_allclose(a, rows, atol=1e-12)


def test_invalid_inputs_raise_typed_errors():
    with pytest.raises(InvalidInputError):
        HeavePredictor(0.0, 10)
    with pytest.raises(InvalidInputError):
        HeavePredictor(DT, 0)
    with pytest.raises(InvalidInputError):
        HeavePredictor(DT, 10, order=1)
    with pytest.raises(InvalidInputError):
        HeavePredictor(DT, 10, forgetting=1.5)
    with pytest.raises(UnknownOptionError):
        HeavePredictor(DT, 10, lookahead=3)
    with pytest.raises(InvalidInputError):
        HeavePredictor(DT, 10).update("x")
    with pytest.raises(InvalidInputError):
        HeavePredictor(DT, 10).run(np.zeros((3, 3)))


def test_spread_rls_equals_the_textbook_recursion():
    """The step spread over samples (scaled covariance, BLAS in place) is plain exponential RLS."""
    rng = np.random.default_rng(4)
    y = np.convolve(rng.normal(size=4000), np.ones(7) / 7, mode="same")
    order, decimation, lam, reg = 8, 10, 0.99, 1e-3
    p = HeavePredictor(
        DT, 5, order=order, decimation=decimation, forgetting=lam, regularisation=reg
    )
    coarse = y[decimation - 1 :: decimation]
    theta = np.zeros(order)
    cov = None
    for k in range(order, len(coarse) - 1):
        phi = coarse[k - order : k][::-1]
        if cov is None:
            cov = np.eye(order) / (reg * np.mean(phi**2))
        g = cov @ phi
        den = lam + phi @ g
        theta = theta + g * (coarse[k] - theta @ phi) / den
        cov = (cov - np.outer(g, g) / den) / lam
    # feed up to three samples past the last coarse sample used, so its queued parts are done
    last = decimation * (len(coarse) - 2) + decimation - 1
    for value in y[: last + 4]:
        p.update(value)
    np.testing.assert_allclose(p.coefficients, theta, rtol=1e-8, atol=1e-10)
