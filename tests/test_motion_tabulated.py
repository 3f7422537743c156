"""Tests of the tabulated motion source: identical numbers on the grid, exact off it."""

import numpy as np
import pytest

from redundancy.errors import InvalidInputError
from redundancy.motion import TabulatedMotion, platform_motion, sea_state

MOTION = platform_motion(sea_state("moderate"), seed=3)
TABLE = TabulatedMotion(MOTION, 2.0, 1e-3, 5001)


def test_grid_requests_equal_the_analytic_motion():
    times = 2.0 + np.arange(1200, 1210) * 1e-3
    got = TABLE(times)
    want = MOTION.sample(times)
    for name in ("pose", "velocity", "acceleration"):
        np.testing.assert_allclose(getattr(got, name), getattr(want, name), rtol=0, atol=1e-12)
    np.testing.assert_allclose(got.time, times, atol=1e-12)


@pytest.mark.parametrize(
    "times",
    [
        np.array([2.0005, 2.0015]),            # between grid points
        np.array([1.0, 1.001]),                # before the table
        2.0 + np.arange(4999, 5003) * 1e-3,    # runs past its end
        np.array([2.003, 2.001]),              # not increasing
    ],
)
def test_off_grid_requests_fall_back_to_the_analytic_motion(times):
    got = TABLE.sample(times)
    want = MOTION.sample(times)
    np.testing.assert_allclose(got.pose, want.pose, atol=1e-12)
    np.testing.assert_allclose(got.acceleration, want.acceleration, atol=1e-12)


def test_single_time_and_bad_arguments():
    assert len(TABLE.sample(2.5)) == 1
    with pytest.raises(InvalidInputError, match="count"):
        TabulatedMotion(MOTION, 0.0, 1e-3, 0)
    with pytest.raises(InvalidInputError, match="step"):
        TabulatedMotion(MOTION, 0.0, -1e-3, 10)
    with pytest.raises(InvalidInputError, match="sample"):
        TabulatedMotion(object(), 0.0, 1e-3, 10)
    with pytest.raises(InvalidInputError, match="1-D"):
        TABLE.sample(np.zeros((2, 2)))
