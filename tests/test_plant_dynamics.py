"""Arm dynamics: mass matrix, Coriolis and gravity against independent references; base motion."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from redundancy.plant import ArmInertia, HydraulicPlant
from redundancy.plant.dynamics import arm_terms_function, base_terms_function

INERTIA = ArmInertia()
TERMS = arm_terms_function(INERTIA)
G = 9.81

configs = st.tuples(
    st.floats(math.radians(60), math.radians(120)),
    st.floats(math.radians(-120), math.radians(-60)),
    st.floats(0.05, 0.35),
)
speeds = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-0.3, 0.3))


def _terms(q, w=(0.0, 0.0, 0.0), g=(0.0, -G)):
    m, c, grav = TERMS(q, w, g)
    return m.full(), c.full().ravel(), grav.full().ravel()


def _potential(q, g=(0.0, -G)):
    """Hand-written potential energy of the four bodies (independent of the CasADi model)."""
    t1, t2, d = q
    e1 = np.array([math.cos(t1), math.sin(t1)])
    e2 = np.array([math.cos(t1 + t2), math.sin(t1 + t2)])
    i = INERTIA
    points = [
        (i.m1, i.c1 * e1),
        (i.m2, i.l1 * e1 + i.c2 * e2),
        (i.m3, i.l1 * e1 + (i.l2 + d - i.l3 / 2) * e2),
        (i.payload, i.l1 * e1 + (i.l2 + d) * e2),
    ]
    return -sum(m * float(np.dot(g, p)) for m, p in points)


@settings(max_examples=40, deadline=None)
@given(q=configs)
def test_mass_matrix_is_symmetric_positive_definite(q):
    m, _, _ = _terms(q)
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.linalg.eigvalsh(m).min() > 0.0


def test_mass_matrix_hand_values():
    q = (math.radians(90), math.radians(-90), 0.2)
    m, _, _ = _terms(q)
    i = INERTIA
    # The telescopic bar and the payload are all the prismatic joint moves.
    assert m[2, 2] == pytest.approx(i.m3 + i.payload)
    r3, rp = i.l2 + 0.2 - i.l3 / 2, i.l2 + 0.2
    m22 = i.i2 + i.m2 * i.c2**2 + i.i3 + i.m3 * r3**2 + i.payload * rp**2
    assert m[1, 1] == pytest.approx(m22)
    # Joint 2 turns link 2 about the elbow: no coupling to the radial joint 3.
    assert m[1, 2] == pytest.approx(0.0, abs=1e-12)


@settings(max_examples=30, deadline=None)
@given(q=configs)
def test_gravity_is_the_gradient_of_the_potential(q):
    _, _, grav = _terms(q)
    h = 1e-6
    fd = np.array(
        [
            (_potential(np.add(q, h * e)) - _potential(np.subtract(q, h * e))) / (2 * h)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(grav, fd, rtol=1e-6, atol=1e-6)


@settings(max_examples=30, deadline=None)
@given(q=configs, w=speeds)
def test_coriolis_power_identity(q, w):
    # w . c = 1/2 w^T Mdot w with Mdot from finite differences of M along w.
    _, c, _ = _terms(q, w)
    h = 1e-6
    m_plus, _, _ = _terms(np.add(q, h * np.array(w)))
    m_minus, _, _ = _terms(np.subtract(q, h * np.array(w)))
    mdot = (m_plus - m_minus) / (2 * h)
    assert float(np.dot(w, c)) == pytest.approx(
        0.5 * float(np.array(w) @ mdot @ np.array(w)), rel=1e-5, abs=1e-8
    )


def test_free_arm_conserves_energy():
    """Integrate M qdd + c = 0 with a fine RK4 (no gravity): kinetic energy stays constant."""
    q, w = np.array([1.4, -1.2, 0.2]), np.array([0.3, -0.5, 0.05])

    def accel(q, w):
        m, c, _ = _terms(q, w, (0.0, 0.0))
        return np.linalg.solve(m, -c)

    def energy(q, w):
        m, _, _ = _terms(q)
        return 0.5 * w @ m @ w

    e0, dt = energy(q, w), 1e-3
    for _ in range(300):
        k1q, k1w = w, accel(q, w)
        k2q, k2w = w + dt / 2 * k1w, accel(q + dt / 2 * k1q, w + dt / 2 * k1w)
        k3q, k3w = w + dt / 2 * k2w, accel(q + dt / 2 * k2q, w + dt / 2 * k2w)
        k4q, k4w = w + dt * k3w, accel(q + dt * k3q, w + dt * k3w)
        q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        w = w + dt / 6 * (k1w + 2 * k2w + 2 * k3w + k4w)
    assert energy(q, w) == pytest.approx(e0, rel=1e-8)


# --------------------------------------------------------------------------- base frame
BASE = base_terms_function([0.3, 0.0, 0.1])


def _base(pose, rate=(0,) * 6, accel=(0,) * 6):
    g, w, wd = BASE(pose, rate, accel)
    return g.full().ravel(), float(w), float(wd)


def test_level_still_base_gives_plain_gravity():
    g, w, wd = _base([0.1, -0.2, 1.0, 0, 0, 0])
    np.testing.assert_allclose(g, [0.0, -G], atol=1e-12)
    assert w == 0.0 and wd == 0.0


def test_heave_acceleration_adds_to_gravity():
    g, _, _ = _base([0, 0, 1.0, 0, 0, 0], accel=[0, 0, 2.0, 0, 0, 0])
    np.testing.assert_allclose(g, [0.0, -(G + 2.0)], atol=1e-12)
    g, _, _ = _base([0, 0, 1.0, 0, 0, 0], accel=[1.5, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(g, [-1.5, -G], atol=1e-12)


def test_pitch_tilts_gravity_in_the_arm_plane():
    p = 0.1
    g, _, _ = _base([0, 0, 1.0, 0, p, 0])
    np.testing.assert_allclose(g, [G * math.sin(p), -G * math.cos(p)], atol=1e-12)


def test_yaw_rate_gives_centripetal_acceleration_of_the_mount():
    g, w, _ = _base([0, 0, 1.0, 0, 0, 0], rate=[0, 0, 0, 0, 0, 2.0])
    # The mount at x = 0.3 m circles the yaw axis: specific force omega^2 r outward.
    np.testing.assert_allclose(g, [4.0 * 0.3, -G], atol=1e-12)
    assert w == 0.0


def test_plane_rotation_matches_the_body_rates_of_the_motion_module():
    rotation = pytest.importorskip("redundancy.motion.rotation")
    rng = np.random.default_rng(3)
    for _ in range(5):
        pose = np.r_[rng.normal(size=3), 0.2 * rng.normal(size=3)]
        rate, accel = rng.normal(size=6), rng.normal(size=6)
        _, w, wd = _base(pose, rate, accel)
        body = rotation.body_rates(pose[3:], rate[3:])
        body_dot = rotation.body_rates_derivative(pose[3:], rate[3:], accel[3:])
        assert w == pytest.approx(-body[1], rel=1e-12, abs=1e-12)
        assert wd == pytest.approx(-body_dot[1], rel=1e-12, abs=1e-12)


class _ConstantHeaveAcceleration:
    """Base accelerating upwards at ``a`` from rest (a local test motion)."""

    def __init__(self, a):
        self.a = a

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        pose = np.zeros((t.size, 6))
        vel = np.zeros((t.size, 6))
        acc = np.zeros((t.size, 6))
        pose[:, 2] = 1.0 + 0.5 * self.a * t**2
        vel[:, 2] = self.a * t
        acc[:, 2] = self.a
        return type("Samples", (), {"pose": pose, "velocity": vel, "acceleration": acc})()


def test_base_acceleration_enters_the_arm_dynamics():
    plant = HydraulicPlant.thesis()
    q0 = np.array([1.4, -1.2, 0.2])
    a = 3.0
    held = plant.holding_pressure(q0, gravity=(0.0, -(G + a)))
    level = plant.holding_pressure(q0)
    # Holding torque scales with the specific gravity g + a.
    a1, a2 = plant.cylinders.piston_area, plant.cylinders.annulus_area
    np.testing.assert_allclose(
        a1 * held - a2 * 70e5, (a1 * level - a2 * 70e5) * (G + a) / G, rtol=1e-9
    )
    # With the pressures for g + a the arm stays put on the accelerating base ...
    plant.reset(q0, p_piston=held)
    s = plant.apply_valves(0.0, 0.3, [0.0, 0.0, 0.0], base=_ConstantHeaveAcceleration(a))
    np.testing.assert_allclose(s.q, q0, atol=2e-5)
    # ... but not on a still one.
    plant.reset(q0, p_piston=held)
    s = plant.apply_valves(0.0, 0.3, [0.0, 0.0, 0.0])
    assert np.max(np.abs(s.q - q0)) > 1e-4
