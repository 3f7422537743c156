"""Tests of the cylinder mapping (eq. 3.2-3.4) and flows against hand values and differences."""

import math

import numpy as np
import pytest

import redundancy as rd
from redundancy.actuators import (
    LITRE_PER_MIN,
    HydraulicSupply,
    LinearCylinder,
    RevoluteCylinder,
    design_mounting,
)

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
RNG = np.random.default_rng(7)


def test_cosine_rule_hand_worked():
    # a = 3, b = 4, gamma = 90 deg: c = 5 and dc/dgamma = a b / c = 12 / 5.
    cyl = RevoluteCylinder("c", 0.04, 0.02, 1.0, 1.0, 250e5, a=3.0, b=4.0)
    assert float(cyl.length(math.pi / 2)) == pytest.approx(5.0)
    assert float(cyl.length_rate(math.pi / 2)) == pytest.approx(12.0 / 5.0)
    # gamma = 60 deg with a = b: an equilateral triangle.
    cyl2 = RevoluteCylinder("c", 0.04, 0.02, 1.0, 1.0, 250e5, a=0.5, b=0.5)
    assert float(cyl2.length(math.pi / 3)) == pytest.approx(0.5)


def test_offset_angle_and_sign():
    cyl = RevoluteCylinder("c", 0.04, 0.02, 1.0, 1.0, 250e5, a=3.0, b=4.0, alpha=math.pi, sign=-1.0)
    # gamma = -q + pi: q = pi/2 -> gamma = pi/2.
    assert float(cyl.length(math.pi / 2)) == pytest.approx(5.0)
    assert float(cyl.length_rate(math.pi / 2)) == pytest.approx(-12.0 / 5.0)


def test_areas_and_ratio():
    cyl = CYL.cylinders[0]
    assert cyl.piston_area == pytest.approx(math.pi * 0.02**2)
    assert cyl.annulus_area == pytest.approx(math.pi * (0.02**2 - 0.01**2))
    assert cyl.area_ratio == pytest.approx(4.0 / 3.0)


@pytest.mark.parametrize("index", [0, 1, 2])
def test_length_rate_matches_finite_differences(index):
    cyl = CYL.cylinders[index]
    for q in np.linspace(ARM.lower[index], ARM.upper[index], 15):
        eps = 1e-6
        numeric = (float(cyl.length(q + eps)) - float(cyl.length(q - eps))) / (2 * eps)
        assert float(cyl.length_rate(q)) == pytest.approx(numeric, rel=1e-7, abs=1e-10)


@pytest.mark.parametrize("index", [0, 1, 2])
def test_joint_from_length_inverts_length(index):
    cyl = CYL.cylinders[index]
    qs = np.linspace(ARM.lower[index], ARM.upper[index], 21)
    np.testing.assert_allclose(cyl.joint(cyl.length(qs)), qs, atol=1e-12)


@pytest.mark.parametrize("index", [0, 1, 2])
def test_joint_rate_is_reciprocal_and_matches_differences(index):
    cyl = CYL.cylinders[index]
    for q in np.linspace(ARM.lower[index], ARM.upper[index], 9):
        c = float(cyl.length(q))
        eps = 1e-7
        numeric = (float(cyl.joint(c + eps)) - float(cyl.joint(c - eps))) / (2 * eps)
        assert float(cyl.joint_rate(c)) == pytest.approx(numeric, rel=1e-6)
        assert float(cyl.joint_rate(c)) * float(cyl.length_rate(q)) == pytest.approx(1.0)


def test_revolute_joint_ranges_fit_inside_strokes():
    # At the joint limits the two revolute cylinders are inside their strokes by the design
    # margin (5 mm and 2 mm), so the joint limits govern theta1 and theta2.
    ext_lo = CYL.extensions(ARM.lower)
    ext_hi = CYL.extensions(ARM.upper)
    np.testing.assert_allclose(ext_lo[:2], [0.005, 0.002], atol=1e-12)
    np.testing.assert_allclose(ext_hi[:2], [0.295, 0.098], atol=1e-12)
    # The mapping is monotone over the range: lengths increase with the joint.
    for i in range(2):
        qs = np.linspace(ARM.lower[i], ARM.upper[i], 50)
        assert np.all(np.diff(CYL.cylinders[i].length(qs)) > 0)


def test_stroke_limits_in_joint_space():
    # theta1/theta2: stroke ends just outside the joint limits; delta: the 200 mm stroke covers
    # only 0.10..0.30 m of the 0.05..0.35 m joint range and governs.
    assert np.all(CYL.joint_lower[:2] < ARM.lower[:2])
    assert np.all(CYL.joint_upper[:2] > ARM.upper[:2])
    assert CYL.joint_lower[2] == pytest.approx(0.10)
    assert CYL.joint_upper[2] == pytest.approx(0.30)
    for i, cyl in enumerate(CYL.cylinders):
        assert float(cyl.length(CYL.joint_lower[i])) == pytest.approx(cyl.retracted_length)
        assert float(cyl.length(CYL.joint_upper[i])) == pytest.approx(cyl.extended_length)


def test_within_stroke():
    assert CYL.within_stroke(ARM.middle)
    assert not CYL.within_stroke(ARM.lower)  # delta = 0.05 m is below the stroke
    assert not CYL.within_stroke(ARM.upper)  # delta = 0.35 m is beyond it


def test_design_mounting_solves_both_ends():
    a, b = design_mounting((0.3, 1.4), (0.5, 0.8))
    cyl = RevoluteCylinder("c", 0.04, 0.02, 0.3, 0.5, 250e5, a=a, b=b)
    assert float(cyl.length(0.3)) == pytest.approx(0.5)
    assert float(cyl.length(1.4)) == pytest.approx(0.8)
    with pytest.raises(rd.InvalidInputError):
        design_mounting((0.3, 1.4), (0.8, 0.5))


def test_valve_and_pump_flows_by_hand():
    q = ARM.middle
    qdot = np.array([0.1, -0.2, 0.05])
    v = CYL.length_rates(q) * qdot
    a1 = math.pi * 0.02**2
    a2 = math.pi * (0.02**2 - 0.01**2)
    np.testing.assert_allclose(CYL.valve_flows(q, qdot), a1 * v)
    expected_pump = sum((a1 - a2) * vi if vi >= 0 else -a2 * vi for vi in v)
    assert CYL.pump_flow(q, qdot) == pytest.approx(expected_pump)
    assert CYL.pump_flow(q, np.zeros(3)) == 0.0


def test_linear_cylinder_direct():
    cyl = LinearCylinder("c3", 0.04, 0.02, 0.2, 0.35, 250e5, q_retracted=0.1)
    assert float(cyl.length(0.2)) == pytest.approx(0.45)
    assert float(cyl.length_rate(0.2)) == 1.0
    assert float(cyl.joint(0.45)) == pytest.approx(0.2)


def test_length_outside_triangle_raises():
    cyl = CYL.cylinders[0]
    with pytest.raises(rd.OutsideWorkspaceError, match="cylinder1"):
        cyl.joint(cyl.a + cyl.b + 0.1)


def test_supply_valve_gain_equation_3_5():
    supply = HydraulicSupply()
    assert supply.valve_gain == pytest.approx(12 * LITRE_PER_MIN / math.sqrt(35e5))
    # At full opening with Ps/2 across the edge the orifice passes Q_NL (eq. 3.6).
    assert supply.valve_gain * math.sqrt(supply.supply_pressure / 2) == pytest.approx(
        supply.valve_no_load_flow
    )


def test_cylinder_set_rejects_bad_shapes():
    with pytest.raises(rd.InvalidInputError, match="q"):
        CYL.lengths([0.1, 0.2])
    with pytest.raises(rd.InvalidInputError, match="qdot"):
        CYL.valve_flows(ARM.middle, [np.nan, 0, 0])
