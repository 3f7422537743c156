import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from redundancy.errors import InvalidInputError
from redundancy.metrics import (
    error_statistics,
    latency_statistics,
    limit_violations,
    residual_heave_ratio,
    rms,
    saturation_fraction,
    settled_mask,
)


def test_rms_of_a_vector_series_by_hand():
    # norms 3, 4 (3-4-5 triangles scaled): sqrt((9 + 16) / 2)
    e = np.array([[3.0, 0.0], [0.0, 4.0]])
    assert rms(e) == pytest.approx(math.sqrt(12.5))
    np.testing.assert_allclose(rms(e, axis=0), [math.sqrt(4.5), math.sqrt(8.0)])


def test_error_statistics_by_hand():
    e = np.array([[0.3, 0.4], [0.0, 0.0], [0.0, -1.0], [0.6, 0.8]])
    r, m = error_statistics(e)
    assert r == pytest.approx(math.sqrt((0.25 + 0 + 1 + 1) / 4))
    assert m == pytest.approx(1.0)


def test_settled_mask():
    t = np.arange(10) * 0.5
    np.testing.assert_array_equal(settled_mask(t, 2.0), t >= 2.0)
    assert settled_mask(t, 0.0).all()
    with pytest.raises(InvalidInputError, match="settle"):
        settled_mask(t, 10.0)
    with pytest.raises(InvalidInputError):
        settled_mask(t, -1.0)


def test_residual_heave_ratio_by_hand():
    t = np.linspace(0, 10, 1001)[:-1]
    heave = 0.2 * np.sin(2 * np.pi * 0.5 * t) + 1.0  # offset does not count as heave
    err = 0.02 * np.sin(2 * np.pi * 0.5 * t)
    assert residual_heave_ratio(err, heave) == pytest.approx(0.1, rel=1e-9)
    # A tool that moves with the platform (no compensation) has ratio 1.
    assert residual_heave_ratio(heave - 1.0, heave) == pytest.approx(1.0, rel=1e-9)
    assert math.isnan(residual_heave_ratio(err, np.full_like(t, 1.0)))


def test_limit_violations_by_hand():
    lower, upper = np.array([0.0, -1.0]), np.array([1.0, 1.0])
    x = np.array(
        [
            [0.5, 0.0],  # inside
            [1.0 + 5e-10, 0.0],  # over by less than the tolerance: inside
            [1.2, 0.0],  # joint 0 over by 0.2 (0.2 of its range)
            [-0.1, -1.5],  # both under: 0.1 (0.1 of range), 0.5 (0.25 of range)
            [0.5, 0.5],
        ]
    )
    v = limit_violations(x, lower, upper, dt=0.01)
    assert v.steps == 2
    assert v.time_over == pytest.approx(0.02)
    assert v.max_excess == pytest.approx(0.25)
    np.testing.assert_array_equal(v.per_column_steps, [2, 1])
    np.testing.assert_allclose(v.per_column_excess, [0.2, 0.5])
    none = limit_violations(x[[0, 1, 4]], lower, upper, dt=0.01)
    assert none.steps == 0 and none.max_excess == 0.0 and none.time_over == 0.0


@given(arrays(float, (20, 3), elements=st.floats(-2, 2)))
@settings(max_examples=50, deadline=None)
def test_clipped_series_never_violates(x):
    lo, hi = np.array([-1.0, -0.5, 0.0]), np.array([1.0, 0.5, 0.3])
    assert limit_violations(np.clip(x, lo, hi), lo, hi, 0.01).steps == 0
    v = limit_violations(x, lo, hi, 0.01)
    assert v.steps == int(np.any((x < lo - 1e-9) | (x > hi + 1e-9), axis=1).sum())


def test_limit_violations_rejects_bad_bounds():
    with pytest.raises(InvalidInputError):
        limit_violations(np.zeros((3, 2)), [1.0, 0.0], [0.0, 1.0], 0.01)
    with pytest.raises(InvalidInputError):
        limit_violations(np.zeros((3, 2)), [0.0, 0.0], [1.0, 1.0], 0.0)


def test_saturation_and_latency_by_hand():
    u = np.array([[0.1, 0.2, 0.3], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.5, 0.5, 0.99]])
    assert saturation_fraction(u) == pytest.approx(0.5)
    times = np.arange(1, 101) * 1e-6  # 1..100 us
    median, p99 = latency_statistics(times)
    assert median == pytest.approx(50.5)
    assert p99 == pytest.approx(99.01)
    with pytest.raises(InvalidInputError):
        latency_statistics([])
