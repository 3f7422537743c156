"""Tests of the batch forms of the limits: each equals the per-configuration call.

``Limit.rows_batch`` and ``BoxLimit.bounds_batch`` evaluate many configurations (each with its
own step) at once; the reference is the unchanged per-configuration ``rows`` / ``bounds``.
Configurations are drawn far outside the joint box too, where the recovery rules apply.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import redundancy as rd
from redundancy.errors import InvalidInputError
from redundancy.limits import (
    BoxLimit,
    Constraint,
    CylinderStrokeLimit,
    JointDamperLimit,
    JointPositionLimit,
    JointVelocityLimit,
    Limit,
    PumpFlowLimit,
    ValveFlowLimit,
    default_limits,
)
from redundancy.limits.base import levers_of

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
LOWER, UPPER = np.asarray(ARM.lower, float), np.asarray(ARM.upper, float)
SPAN = UPPER - LOWER


class RowCountLimit(Limit):
    """A user row limit whose row count depends on the configuration (only ``_rows``)."""

    name = "row_count"
    n = 3

    def _rows(self, q: np.ndarray, dt: float) -> Constraint:
        if q[2] > 0.1:
            return Constraint(
                np.array([[1.0, 2.0, 0.0], [0.0, 1.0, -1.0]]), np.array([1.0, q[2] / dt])
            )
        return Constraint(np.array([[0.0, 0.0, 1.0]]), np.array([2.0 + q[0]]))


class UserBox(BoxLimit):
    """A user box limit with only ``_bounds``, one side of joint 1 unbounded."""

    name = "user_box"
    n = 3

    def _bounds(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        return [-1.0 - q[0] * dt, -math.inf, -2.0], [1.0, math.inf if q[1] > 0 else 0.5, 2.0 + q[2]]


def _limits() -> list[Limit]:
    recovery = 0.1 * ARM.velocity_limit
    return [
        *default_limits(ARM, CYL, damper=True),
        JointPositionLimit(LOWER, UPPER, gain=0.5),  # uncapped recovery
        CylinderStrokeLimit(CYL, gain=0.3, recovery=0.02),
        JointDamperLimit(LOWER, UPPER, gain=0.7, influence=0.2 * SPAN, safety=0.05 * SPAN),
        JointDamperLimit(LOWER, UPPER, gain=ARM.velocity_limit, recovery=recovery),
        JointVelocityLimit([0.3, 0.4, 0.05]),
        ValveFlowLimit(CYL, flow=5e-5),
        PumpFlowLimit(CYL, budget=1e-4),
        RowCountLimit(),
        UserBox(),
    ]


LIMITS = _limits()
IDS = [f"{i}-{type(lim).__name__}" for i, lim in enumerate(LIMITS)]
LEVER_BASED = (ValveFlowLimit, PumpFlowLimit)


def _max_ulp(lim: Limit) -> int:
    """0: bit-identical. The lever-based limits call numpy's sin/cos/sqrt where the scalar path
    calls libm's; on most builds they agree bit for bit, but numpy may vectorise them (SIMD)
    with a last-bit difference, so a few units in the last place are allowed there."""
    return 4 if isinstance(lim, LEVER_BASED) else 0


def assert_same(actual: np.ndarray, expected: np.ndarray, max_ulp: int = 0) -> None:
    """Equal shapes, the same infinities, finite entries bit-identical or within ``max_ulp``."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert actual.shape == expected.shape
    finite = np.isfinite(expected)
    np.testing.assert_array_equal(np.isfinite(actual), finite)
    np.testing.assert_array_equal(actual[~finite], expected[~finite])
    if max_ulp == 0:
        np.testing.assert_array_equal(actual[finite], expected[finite])
    else:
        np.testing.assert_array_max_ulp(actual[finite], expected[finite], maxulp=max_ulp)


@st.composite
def batches(draw: st.DrawFn) -> tuple[np.ndarray, float | np.ndarray]:
    """Configurations from well outside to well inside the joint box, and their steps."""
    count = draw(st.integers(1, 12))
    fractions = draw(hnp.arrays(float, (count, 3), elements=st.floats(-0.6, 1.6, allow_nan=False)))
    Q = LOWER + fractions * SPAN
    # Exactly on the box edges and the damper zones too.
    edges = draw(st.lists(st.sampled_from([0.0, 1.0, 0.01, 0.99, 0.1, 0.9]), max_size=count))
    for row, f in enumerate(edges):
        Q[row] = LOWER + f * SPAN
    if draw(st.booleans()):
        return Q, draw(st.floats(1e-4, 0.5))
    return Q, draw(hnp.arrays(float, (count,), elements=st.floats(1e-4, 0.5)))


def _steps(dt: float | np.ndarray, count: int) -> list[float]:
    return np.broadcast_to(np.asarray(dt, float), (count,)).tolist()


@pytest.mark.parametrize("lim", LIMITS, ids=IDS)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(batch=batches())
def test_rows_batch_equals_rows_per_configuration(lim, batch):
    Q, dt = batch
    G, h = lim.rows_batch(Q, dt)
    assert G.shape[:2] == h.shape and G.shape[0] == Q.shape[0] and G.shape[2] == 3
    for b, step in enumerate(_steps(dt, Q.shape[0])):
        ref = lim.rows(Q[b], step)
        active = np.isfinite(h[b])
        assert np.all(h[b][~active] == np.inf)  # padding is +inf, never -inf or NaN
        assert_same(G[b][active], ref.G, _max_ulp(lim))
        assert_same(h[b][active], ref.h, _max_ulp(lim))


@pytest.mark.parametrize(
    "lim",
    [lim for lim in LIMITS if isinstance(lim, BoxLimit)],
    ids=[i for i, lim in zip(IDS, LIMITS, strict=True) if isinstance(lim, BoxLimit)],
)
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(batch=batches())
def test_bounds_batch_equals_bounds_per_configuration(lim, batch):
    Q, dt = batch
    lo, hi = lim.bounds_batch(Q, dt)
    assert lo.shape == hi.shape == Q.shape
    for b, step in enumerate(_steps(dt, Q.shape[0])):
        ref_lo, ref_hi = lim.bounds(Q[b], step)
        assert_same(lo[b], ref_lo, _max_ulp(lim))
        assert_same(hi[b], ref_hi, _max_ulp(lim))


@pytest.mark.parametrize("lim", LIMITS, ids=IDS)
def test_a_scalar_step_equals_the_same_step_for_every_configuration(lim):
    rng = np.random.default_rng(3)
    Q = rng.uniform(LOWER - 0.3 * SPAN, UPPER + 0.3 * SPAN, size=(9, 3))
    G1, h1 = lim.rows_batch(Q, 0.02)
    G2, h2 = lim.rows_batch(Q, np.full(9, 0.02))
    assert_same(G1, G2)
    assert_same(h1, h2)
    if isinstance(lim, BoxLimit):
        for a, b in zip(lim.bounds_batch(Q, 0.02), lim._bounds_batch(Q, 0.02), strict=True):
            assert_same(a, b)


def test_position_limits_use_each_configurations_own_step():
    lim = JointPositionLimit(LOWER, UPPER)
    Q = np.tile(ARM.middle, (3, 1))
    _, hi = lim.bounds_batch(Q, np.array([0.01, 0.1, 1.0]))
    # Half the range is left on each side: the bound scales with 1 / dt.
    np.testing.assert_allclose(hi, 0.5 * SPAN / np.array([[0.01], [0.1], [1.0]]))


def test_the_default_rows_batch_pads_a_varying_row_count_with_inactive_rows():
    lim = RowCountLimit()
    Q = np.array([[0.0, 0.0, 0.2], [0.5, 0.0, 0.0]])
    G, h = lim.rows_batch(Q, 0.1)
    assert G.shape == (2, 2, 3)
    np.testing.assert_array_equal(h, [[1.0, 2.0], [2.5, np.inf]])
    np.testing.assert_array_equal(G[1, 1], 0.0)


def test_box_rows_batch_keeps_every_row_with_inf_on_the_unbounded_sides():
    lim = UserBox()
    G, h = lim.rows_batch(np.array([[0.0, 1.0, 0.0]]), 0.1)
    eye = np.eye(3)
    np.testing.assert_array_equal(G[0], np.vstack([eye, -eye]))
    np.testing.assert_array_equal(h[0], [1.0, np.inf, 2.0, 1.0, np.inf, 2.0])


def test_levers_batch_equals_the_scalar_levers_and_is_not_stale():
    levers = levers_of(CYL)
    rng = np.random.default_rng(8)
    Q1 = rng.uniform(LOWER, UPPER, size=(6, 3))
    Q2 = rng.uniform(LOWER, UPPER, size=(6, 3))
    for Q in (Q1, Q2, Q1):
        np.testing.assert_array_max_ulp(levers.batch(Q), [levers(q) for q in Q.tolist()], 4)
    np.testing.assert_allclose(levers.batch(Q1), [CYL.length_rates(q) for q in Q1], rtol=1e-12)
    changed = Q1.copy()
    levers.batch(changed)
    changed[0, 0] += 0.1  # an in-place change is seen (the memo is keyed on the values)
    np.testing.assert_array_max_ulp(levers.batch(changed)[0], levers(changed[0].tolist()), 4)
    with pytest.raises(ValueError):
        levers.batch(Q1)[0, 0] = 1.0  # the memoised result is read-only


def test_a_replaced_attribute_is_seen_by_the_batch_form():
    lim = JointPositionLimit(LOWER, UPPER)
    Q = np.tile(ARM.middle, (2, 1))
    lim.bounds_batch(Q, 0.01)
    lim.upper = tuple(ARM.middle + 0.01)
    _, hi = lim.bounds_batch(Q, 0.01)
    np.testing.assert_array_equal(hi, [lim.bounds(q, 0.01)[1] for q in Q])
    np.testing.assert_allclose(hi, 1.0, rtol=1e-9)


@pytest.mark.parametrize(
    ("Q", "dt"),
    [
        (np.zeros((2, 2)), 0.01),  # wrong width
        (np.zeros(3), 0.01),  # not a batch
        (np.array([[0.0, np.nan, 0.0]]), 0.01),
        (np.zeros((2, 3)), 0.0),
        (np.zeros((2, 3)), -0.01),
        (np.zeros((2, 3)), np.array([0.01, 0.0])),
        (np.zeros((2, 3)), np.array([0.01, 0.01, 0.01])),  # wrong length
        (np.zeros((2, 3)), np.array([0.01, np.inf])),
        (np.zeros((2, 3)), np.full((2, 1), 0.01)),
    ],
)
def test_bad_batches_raise_typed_errors(Q, dt):
    for lim in (JointPositionLimit(LOWER, UPPER), PumpFlowLimit(CYL), RowCountLimit()):
        with pytest.raises(InvalidInputError):
            lim.rows_batch(Q, dt)
    with pytest.raises(InvalidInputError):
        ValveFlowLimit(CYL).bounds_batch(Q, dt)
