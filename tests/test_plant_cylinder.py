"""Cylinder: pressure step, forces, friction, end stops; and the plant's hydraulics against
hand-worked orifice/force balances."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from redundancy.plant import HydraulicPlant, orifice_flow, valve_gain
from redundancy.plant.cylinder import (
    end_stop_force,
    end_stop_switch,
    friction_force,
    friction_slope,
    implicit_pressure,
    piston_force,
)

PS = 70e5
KV = valve_gain(12.0 / 60000.0, PS)
A1 = math.pi * 0.04**2 / 4
A2 = math.pi * (0.04**2 - 0.02**2) / 4
BETA = 1.2e9


@settings(max_examples=150, deadline=None)
@given(
    p=st.floats(0.0, 150e5),
    u=st.floats(-1.0, 1.0),
    xdot=st.floats(-0.3, 0.3),
    volume=st.floats(5e-5, 5e-4),
    dt=st.sampled_from([1e-4, 1e-3, 1e-2]),
)
def test_implicit_pressure_solves_the_backward_euler_step(p, u, xdot, volume, dt):
    p_new, flow = implicit_pressure(p, u, xdot, volume, dt, BETA, A1, KV, PS)
    # The returned flow is the orifice flow at the new pressure ...
    assert float(flow) == pytest.approx(float(orifice_flow(u, p_new, KV, PS)), rel=1e-9, abs=1e-15)
    # ... and oil is conserved: (V / beta) (p' - p) = dt (Q' - A1 xdot).
    lhs = volume / BETA * (float(p_new) - p)
    rhs = dt * (float(flow) - A1 * xdot)
    assert lhs == pytest.approx(rhs, rel=1e-7, abs=1e-13)


def test_implicit_pressure_with_closed_valve_is_pure_compression():
    p_new, flow = implicit_pressure(50e5, 0.0, 0.01, 1e-4, 1e-3, BETA, A1, KV, PS)
    assert float(flow) == 0.0
    assert float(p_new) == pytest.approx(50e5 - 1e-3 * BETA / 1e-4 * A1 * 0.01)


def test_piston_force_and_static_balance():
    assert float(piston_force(70e5, 70e5, A1, A2)) == pytest.approx(70e5 * (A1 - A2))
    # Zero net force at P1 = Ps A2 / A1 (eq. 3.7 with the rod side at supply).
    assert float(piston_force(PS * A2 / A1, PS, A1, A2)) == pytest.approx(0.0, abs=1e-9)


def test_friction_opposes_motion_and_its_slope_is_the_derivative():
    v = np.linspace(-0.1, 0.1, 41)
    f = friction_force(v, 1500.0, 150.0, 5e-3)
    assert np.all(f * v <= 0.0)
    h = 1e-7
    fd = -(
        friction_force(v + h, 1500.0, 150.0, 5e-3) - friction_force(v - h, 1500.0, 150.0, 5e-3)
    ) / (2 * h)
    np.testing.assert_allclose(friction_slope(v, 1500.0, 150.0, 5e-3), fd, rtol=1e-5)


def test_end_stop_force_acts_only_beyond_the_stroke():
    x = np.array([-0.002, 0.0, 0.1, 0.2, 0.201])
    force, contact = end_stop_force(x, np.zeros(5), 0.2, 1e7, 0.0)
    np.testing.assert_allclose(force, [2e4, 0.0, 0.0, 0.0, -1e4], atol=1e-6)
    np.testing.assert_array_equal(contact, [1.0, 0.0, 0.0, 0.0, 1.0])


def test_end_stop_switch_blocks_only_commands_further_into_the_stop():
    u = np.array([0.5, -0.5, 0.5, -0.5, 0.5])
    x = np.array([0.1995, 0.1995, 0.0005, 0.0005, 0.1])
    allowed, engaged = end_stop_switch(u, x, 0.2, 1e-3)
    np.testing.assert_array_equal(allowed, [0.0, -0.5, 0.5, 0.0, 0.5])
    np.testing.assert_array_equal(engaged, [1.0, 0.0, 0.0, 1.0, 0.0])


# --------------------------------------------------------------------------- plant level
Q_LEVEL = np.array([1.5, -1.5, 0.15])  # link 2 horizontal: cylinder 3 carries no gravity


@pytest.fixture(scope="module")
def plant():
    return HydraulicPlant.thesis()


def _steady_speed(plant, u, duration=0.2):
    plant.reset(Q_LEVEL)
    t, ext = 0.0, []
    for _ in range(int(duration / 0.005)):
        s = plant.apply_valves(t, 0.005, [0.0, 0.0, u])
        t = s.t
        ext.append(s.cylinder_extension[2])
    return (ext[-1] - ext[-11]) / (10 * 0.005), s


@pytest.mark.parametrize("u", [0.2, 0.6, 1.0, -0.3, -0.8])
def test_steady_speed_under_constant_opening_matches_the_orifice_equation(plant, u):
    par = plant.parameters
    a1, a2 = plant.cylinders.piston_area[2], plant.cylinders.annulus_area[2]
    kv = plant.valve_gain

    def balance(v):  # orifice flow = A1 v with P1 from the force balance incl. friction
        friction = par.viscous_friction * v + par.coulomb_friction * math.tanh(
            v / par.friction_smoothing
        )
        p1 = (a2 * PS + friction) / a1
        drop = PS - p1 if u >= 0 else p1
        return v - kv * u * math.sqrt(drop) / a1

    expected = brentq(balance, -1.0, 1.0)
    speed, _ = _steady_speed(plant, u)
    assert speed == pytest.approx(expected, rel=0.05)
    # Without friction it is the bare orifice equation at P1 = Ps A2 / A1.
    bare = kv * u * math.sqrt(PS * (1 - a2 / a1) if u > 0 else PS * a2 / a1) / a1
    assert abs(speed) < abs(bare)
    assert speed == pytest.approx(bare, rel=0.1)


def test_static_equilibrium_piston_pressure_without_load():
    plant = HydraulicPlant.thesis(gravity=0.0, coulomb_friction=0.0)
    plant.reset(Q_LEVEL, p_piston=[40e5, 60e5, 30e5])
    t = 0.0
    for _ in range(30):
        s = plant.apply_valves(t, 0.1, [0.0, 0.0, 0.0])
        t = s.t
    a1, a2 = plant.cylinders.piston_area, plant.cylinders.annulus_area
    np.testing.assert_allclose(s.p_piston, PS * a2 / a1, rtol=1e-4)
    assert PS * a2[0] / a1[0] == pytest.approx(52.5e5)
    np.testing.assert_allclose(s.qdot, 0.0, atol=1e-6)


def test_holding_pressure_keeps_the_arm_still(plant):
    plant.reset([1.4, -1.2, 0.2])
    s = plant.apply_valves(0.0, 0.5, [0.0, 0.0, 0.0])
    np.testing.assert_allclose(s.q, [1.4, -1.2, 0.2], atol=1e-6)


def test_oil_mass_balance(plant):
    plant.reset(Q_LEVEL)
    x0 = plant.extensions(Q_LEVEL)
    p0 = plant.state[0, 6:9]
    t = 0.0
    for k in range(40):
        u = [0.3 * math.sin(0.3 * k), -0.4 * math.cos(0.2 * k), 0.5 * math.sin(0.25 * k)]
        s = plant.apply_valves(t, 0.01, u)
        t = s.t
    a1 = plant.cylinders.piston_area
    beta = plant.parameters.bulk_modulus
    vol_start = plant.parameters.dead_volume + a1 * x0
    vol_end = plant.parameters.dead_volume + a1 * s.cylinder_extension
    # Oil in = swept volume + compression; V/beta dp is evaluated at the mean volume.
    expected = a1 * (s.cylinder_extension - x0) + 0.5 * (vol_start + vol_end) / beta * (
        s.p_piston - p0
    )
    np.testing.assert_allclose(s.valve_volume, expected, rtol=2e-3, atol=2e-9)
    assert np.max(np.abs(s.valve_volume)) > 1e-5  # the run really moved oil


def test_pump_flow_is_supply_side_valve_flow_minus_rod_side_return(plant):
    plant.reset(Q_LEVEL)
    s = plant.apply_valves(0.0, 0.1, [0.5, -0.5, 0.5])
    rates = plant.cylinders.length_rates(s.q)
    xdot = rates * s.qdot
    a2 = plant.cylinders.annulus_area
    expected = s.valve_flow[0] + s.valve_flow[2] - float(np.sum(a2 * xdot))
    # (the step uses dc/dq at the start of the step, the check at its end)
    assert s.pump_flow == pytest.approx(expected, rel=1e-3)


def test_end_stop_switch_blocks_further_motion_and_releases_in_reverse(plant):
    plant.reset([1.5, -1.5, 0.28])
    stroke = plant.cylinders.stroke[2]
    t = 0.0
    for _ in range(60):
        s = plant.apply_valves(t, 0.01, [0.0, 0.0, 0.8])
        t = s.t
    assert "end_stop:cylinder3" in s.faults
    assert s.valve_command[2] == 0.0
    assert stroke - 2e-3 < s.cylinder_extension[2] <= stroke
    held = s.cylinder_extension[2]
    s = plant.apply_valves(t, 0.2, [0.0, 0.0, 0.8])
    assert s.cylinder_extension[2] == pytest.approx(held, abs=1e-5)
    s = plant.apply_valves(s.t, 0.2, [0.0, 0.0, -0.5])
    assert "end_stop:cylinder3" not in s.faults
    assert s.qdot[2] < -0.05
    assert s.cylinder_extension[2] < held - 0.01


def test_mechanical_end_stop_holds_when_the_switch_closes_late():
    plant = HydraulicPlant.thesis(switch_margin=0.0)
    plant.reset([1.5, -1.5, 0.28])
    stroke = plant.cylinders.stroke[2]
    t, contact = 0.0, False
    for _ in range(60):
        s = plant.apply_valves(t, 0.01, [0.0, 0.0, 1.0])
        t = s.t
        contact |= "contact:cylinder3" in s.faults
        assert s.cylinder_extension[2] <= stroke + 2e-4
    assert contact
    s = plant.apply_valves(t, 0.2, [0.0, 0.0, -0.5])
    assert s.cylinder_extension[2] < stroke - 0.01


@settings(max_examples=30, deadline=None)
@given(
    q=st.tuples(st.floats(1.04, 2.1), st.floats(-2.1, -1.03), st.floats(0.1, 0.3)),
)
def test_plant_cylinder_kinematics_match_the_actuator_module(q):
    from redundancy import thesis_cylinders
    from redundancy.plant.model import cylinder_kinematics

    cylinders = thesis_cylinders()
    ext, rate = cylinder_kinematics(cylinders, np.array(q))
    np.testing.assert_allclose(ext, cylinders.extensions(q), atol=1e-12)
    np.testing.assert_allclose(rate, cylinders.length_rates(q), rtol=1e-12)
