"""Servo valve: gain from the no-load test, orifice flow per direction, amplifier, spool."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import cont2discrete

from redundancy import InvalidInputError, thesis_cylinders
from redundancy.plant import Amplifier, SpoolDynamics, orifice_flow, valve_gain
from redundancy.plant.valve import orifice_flow_derivative

PS = 70e5
KV = valve_gain(12.0 / 60000.0, PS)


def test_valve_gain_reproduces_the_no_load_flow():
    # eq. 3.5: at full opening with Ps/2 over the edge the flow is Q_NL.
    q_nl = 12.0 / 60000.0
    assert KV == pytest.approx(q_nl / math.sqrt(35e5))
    assert float(orifice_flow(1.0, PS / 2.0, KV, PS)) == pytest.approx(q_nl, rel=1e-12)
    assert KV == pytest.approx(thesis_cylinders().supply.valve_gain)


def test_valve_gain_rejects_bad_ratings():
    with pytest.raises(InvalidInputError):
        valve_gain(-1.0, PS)
    with pytest.raises(InvalidInputError):
        valve_gain(1e-4, 0.0)


@pytest.mark.parametrize(
    ("u", "p1", "expected"),
    [
        (0.5, 50e5, 0.5 * KV * math.sqrt(20e5)),  # supply -> piston side
        (-0.5, 50e5, -0.5 * KV * math.sqrt(50e5)),  # piston side -> tank
        (0.5, 80e5, -0.5 * KV * math.sqrt(10e5)),  # load above supply: back-flow
        (0.0, 30e5, 0.0),
    ],
)
def test_orifice_flow_uses_the_edge_of_the_flow_direction(u, p1, expected):
    assert float(orifice_flow(u, p1, KV, PS)) == pytest.approx(expected, rel=1e-12, abs=1e-18)


@settings(max_examples=60, deadline=None)
@given(
    u=st.floats(-1.0, 1.0).filter(lambda x: abs(x) > 1e-3),
    p=st.floats(2e5, 68e5),
)
def test_orifice_flow_derivative_matches_finite_differences(u, p):
    h = 10.0
    fd = (float(orifice_flow(u, p + h, KV, PS)) - float(orifice_flow(u, p - h, KV, PS))) / (2 * h)
    assert float(orifice_flow_derivative(u, p, KV, PS)) == pytest.approx(fd, rel=1e-5)
    assert float(orifice_flow_derivative(u, p, KV, PS)) <= 0.0


def test_amplifier_maps_volts_to_milliamps_and_saturates():
    amp = Amplifier()
    assert amp.transconductance == pytest.approx(0.01)
    np.testing.assert_allclose(
        amp.current(np.array([5.0, -2.5, 12.0, -30.0])), [0.05, -0.025, 0.1, -0.1]
    )
    np.testing.assert_allclose(amp.opening(np.array([10.0, -10.0, 1.0])), [1.0, -1.0, 0.1])


def test_spool_discretisation_is_the_exact_zoh():
    spool = SpoolDynamics(80.0, 0.7)
    dt = 1e-3
    a, b = spool.discretise(dt)
    w = 2 * math.pi * 80.0
    ac = np.array([[0.0, 1.0], [-w * w, -2 * 0.7 * w]])
    bc = np.array([[0.0], [w * w]])
    ad, bd, *_ = cont2discrete((ac, bc, np.eye(2), np.zeros((2, 1))), dt, method="zoh")
    np.testing.assert_allclose(a, ad, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(b, bd.ravel(), rtol=1e-10, atol=1e-12)
    # Unit DC gain: the spool settles at the demanded opening.
    s = np.zeros(2)
    for _ in range(200):
        s = a @ s + b * 0.4
    assert s[0] == pytest.approx(0.4, abs=1e-9)
    # Step response of a 0.7-damped system overshoots by exp(-pi z / sqrt(1 - z^2)) = 4.6 %.
    s, peak = np.zeros(2), 0.0
    for _ in range(100):
        s = a @ s + b
        peak = max(peak, s[0])
    assert peak - 1.0 == pytest.approx(math.exp(-math.pi * 0.7 / math.sqrt(1 - 0.49)), rel=0.05)


def test_spool_rejects_bad_step():
    with pytest.raises(InvalidInputError):
        SpoolDynamics().discretise(0.0)
