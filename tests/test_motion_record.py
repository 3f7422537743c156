"""Tests of the quintic Hermite record: scipy's interpolant, the exact samples, the error bound."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import BPoly

from redundancy.errors import InvalidInputError
from redundancy.motion import HermiteRecord
from redundancy.motion.record import _BASIS

RNG = np.random.default_rng(7)
TABLE = RNG.standard_normal((3, 4, 300))
RECORD = HermiteRecord(0.5, 0.01, TABLE)
GRID = RECORD.grid()


def _harmonic_record(per_period: float, periodic: bool = False, size: int = 400):
    step = 0.01
    omega = 2 * math.pi / (per_period * step)
    t = np.arange(size) * step
    table = np.stack([np.cos(omega * t), -omega * np.sin(omega * t), -omega**2 * np.cos(omega * t)])
    return HermiteRecord(0.0, step, table[:, None, :], periodic=periodic), omega


def test_basis_meets_its_six_conditions():
    k = np.arange(6)
    for b, c in enumerate(_BASIS):
        conditions = [c[0], c[1], 2 * c[2], c.sum(), (k * c).sum(), (k * (k - 1) * c).sum()]
        np.testing.assert_array_equal(conditions, np.eye(6)[b])


def test_matches_scipy_quintic_hermite():
    t = np.concatenate([np.sort(RNG.uniform(GRID[0], GRID[-1], 3000)), [GRID[-1]]])
    got = RECORD.evaluate(t)
    for c in range(4):
        reference = BPoly.from_derivatives(GRID, TABLE[:, c].T)
        for order in range(3):
            want = reference(t, order)
            scale = np.abs(want).max()
            np.testing.assert_allclose(got[order][:, c], want, rtol=0, atol=1e-12 * scale)


def test_grid_times_return_the_samples_themselves():
    values = RECORD.evaluate(GRID)
    for order in range(3):
        np.testing.assert_array_equal(values[order], TABLE[order].T)
    every_other = RECORD.evaluate(GRID[3::2][:50])  # still even, step 2 h: the general paths
    np.testing.assert_allclose(every_other[2], TABLE[2, :, 3::2][:, :50].T, atol=1e-12)


@pytest.mark.parametrize(
    "start,step,count",
    [
        (0.5, 0.001, 2000),  # a 1 kHz grid on a 100 Hz record
        (0.5037, 0.001, 2000),  # ... starting between sub-steps
        (0.5133, 0.01, 200),  # record step, off the grid
        (0.5, 0.0025, 1000),
        (3.49 - 0.004, 0.001, 5),  # ending on the last sample
        (0.6, 0.005, 3),
    ],
)
def test_even_grid_path_equals_the_general_one(start, step, count):
    t = start + np.arange(count) * step
    fast = RECORD.evaluate(t)
    general = RECORD._anywhere((t - RECORD.start) / RECORD.step)
    for order in range(3):
        scale = np.abs(general[order]).max()
        # the acceleration weights are ~1 / h^2: rounding of 1e-12 of the terms they sum
        np.testing.assert_allclose(fast[order], general[order], rtol=0, atol=1e-10 * scale)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 2.0), st.integers(1, 25), st.integers(1, 400), st.booleans())
def test_even_grid_path_equals_the_general_one_property(offset, sub, count, periodic):
    record = HermiteRecord(0.5, 0.01, TABLE, periodic=periodic)
    start = 0.5 + offset
    step = 0.01 / sub
    count = min(count, int((record.end - start) / step) + 1)
    t = start + np.arange(count) * step
    fast = record.evaluate(t)
    general = record._anywhere((t - record.start) / record.step)
    for order in range(3):
        # a time 1e-7 s off the grid goes down the general path with weights ~1 / h^2 of
        # opposite signs: round-off of some 1e-10 of the acceleration (seen: 1.5e-10)
        scale = np.abs(general[order]).max()
        np.testing.assert_allclose(fast[order], general[order], rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("per_period", [8.0, 20.0, 100.0])
def test_error_on_a_harmonic_is_the_hermite_remainder(per_period):
    record, omega = _harmonic_record(per_period)
    t = np.linspace(0.5, 3.5, 30001) + 1e-7  # not a sub-grid: the general path
    x, v, a = record.evaluate(t)
    wh = omega * record.step
    value = np.abs(x[:, 0] - np.cos(omega * t)).max()
    assert value <= 1.001 * (wh / 2) ** 6 / 720  # remainder x^(6) (s (1 - s))^3 h^6 / 6!
    assert value >= 0.9 * (wh / 2) ** 6 / 720  # ... reached at mid-interval
    assert np.abs(v[:, 0] + omega * np.sin(omega * t)).max() <= wh**5 / 10000 * omega
    assert np.abs(a[:, 0] + omega**2 * np.cos(omega * t)).max() <= wh**4 / 1500 * omega**2


def test_derivatives_are_those_of_the_interpolant():
    record, _ = _harmonic_record(20.0)
    t = np.linspace(0.6, 3.3, 777)
    h = 1e-6
    _, v, a = record.evaluate(t)
    xp, vp, _ = record.evaluate(t + h)
    xm, vm, _ = record.evaluate(t - h)
    np.testing.assert_allclose(v, (xp - xm) / (2 * h), atol=1e-6 * np.abs(v).max())
    np.testing.assert_allclose(a, (vp - vm) / (2 * h), atol=1e-6 * np.abs(a).max())


def test_periodic_record_wraps_its_last_interval():
    # 400 samples holding exactly 5 periods: sample 400 is sample 0
    record, omega = _harmonic_record(80.0, periodic=True)
    assert record.end == pytest.approx(4.0)
    t = np.linspace(3.9, 4.0, 101)
    x, v, _ = record.evaluate(t)
    np.testing.assert_allclose(x[:, 0], np.cos(omega * t), atol=1e-10)
    np.testing.assert_allclose(v[:, 0], -omega * np.sin(omega * t), atol=1e-7)
    dense = np.arange(3900, 4001) * 1e-3  # the even path across the wrap
    np.testing.assert_allclose(record.evaluate(dense)[0][:, 0], np.cos(omega * dense), atol=1e-10)
    with pytest.raises(InvalidInputError):
        _harmonic_record(80.0)[0].evaluate(np.array([3.995]))  # not periodic: ends at 3.99


def test_times_outside_the_record_are_refused():
    with pytest.raises(InvalidInputError, match="outside the record") as info:
        RECORD.evaluate(np.array([1.0, GRID[-1] + 1e-6]))
    assert info.value.argument == "t"
    with pytest.raises(InvalidInputError):
        RECORD.evaluate(np.array([0.49]))
    short = HermiteRecord(0.0, 0.01, TABLE, end=1.0, name="sea")
    with pytest.raises(InvalidInputError, match="outside the sea"):
        short.evaluate(np.array([1.01]))
    assert RECORD.evaluate(np.zeros(0))[0].shape == (0, 4)


def test_bad_tables():
    with pytest.raises(InvalidInputError, match="table"):
        HermiteRecord(0.0, 0.01, np.zeros((2, 3, 10)))
    with pytest.raises(InvalidInputError, match="table"):
        HermiteRecord(0.0, 0.01, np.zeros((3, 3, 1)))
    with pytest.raises(InvalidInputError, match="table"):
        HermiteRecord(0.0, 0.01, np.full((3, 1, 4), np.nan))
    with pytest.raises(InvalidInputError, match="step"):
        HermiteRecord(0.0, 0.0, np.zeros((3, 1, 4)))
    with pytest.raises(InvalidInputError, match="end"):
        HermiteRecord(0.0, 0.01, np.zeros((3, 1, 4)), end=0.05)
