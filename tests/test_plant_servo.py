"""Joint servo loops and sensors: control laws, anti-windup, tracking on the plant."""

import math

import numpy as np
import pytest

from redundancy import UnknownChoiceError
from redundancy.plant import HydraulicPlant, JointServo, Sensors
from redundancy.plant.servo import servo_law


def test_p_law_and_saturation():
    servo = JointServo(mode="p")
    volts, integ = servo_law(servo, 0.01, 0.0, 0.0, 300.0, 0.0, 1e-3)
    assert volts == pytest.approx(3.0)
    volts, _ = servo_law(servo, -0.1, 0.0, 0.0, 300.0, 0.0, 1e-3)
    assert volts == pytest.approx(-10.0)


def test_pi_anti_windup_holds_the_integrator_while_saturated():
    servo = JointServo(mode="pi")
    integ = 0.0
    for _ in range(1000):  # large error: output saturated, integrator must not wind up
        volts, integ = servo_law(servo, 0.1, integ, 0.0, 300.0, 1000.0, 1e-3)
    assert volts == pytest.approx(10.0)
    assert integ == pytest.approx(0.0)
    # Unsaturated, it integrates Ki e dt per sample.
    volts, integ = servo_law(servo, 0.001, 0.0, 0.0, 300.0, 1000.0, 1e-3)
    assert integ == pytest.approx(1000.0 * 0.001 * 1e-3)
    assert volts == pytest.approx(0.3)
    # And the integrator itself is clamped to the output range.
    _, integ = servo_law(servo, 1e-4, 9.99999, -20.0, 300.0, 1e6, 1e-3)
    assert integ == pytest.approx(10.0)


def test_unknown_servo_mode_is_rejected():
    with pytest.raises(UnknownChoiceError):
        HydraulicPlant.thesis(servo_mode="pid")


def test_sensor_resolutions():
    s = Sensors()
    assert math.degrees(s.encoder_resolution) == pytest.approx(0.05)
    angle = np.array([0.0, 1.0, -1.3])
    err = np.abs(s.encoder(angle) - angle)
    assert np.all(err <= s.encoder_resolution / 2 + 1e-15)
    assert s.adc_lsb == pytest.approx(20.0 / 4096)
    d = np.linspace(0.05, 0.35, 31)
    assert np.all(np.abs(s.potentiometer(d) - d) <= 0.0739 * s.adc_lsb / 2 + 1e-15)
    p = np.array([0.0, 52.5e5, 70e5, 399e5])
    assert np.all(np.abs(s.pressure(p) - p) <= 40e5 * s.adc_lsb / 2 + 1e-9)
    # Out of the sensor range it clips: 500 bar reads as (almost) 400 bar, -5 bar as 0.
    assert s.pressure(np.array([500e5]))[0] == pytest.approx(400e5, rel=1e-3)
    assert s.pressure(np.array([-5e5]))[0] == 0.0


Q0 = np.array([1.5, -1.5, 0.2])
AMPLITUDE = np.array([0.15, 0.2, 0.05])
OMEGA = 2 * math.pi * 0.2


def _tracking_error(mode, seconds=4.0, settle=1.0):
    plant = HydraulicPlant.thesis(servo_mode=mode)
    plant.reset(Q0)
    t, errors = 0.0, []
    while t < seconds - 1e-9:
        te = t + 0.01
        q_ref = Q0 + AMPLITUDE * np.sin(OMEGA * te)
        qdot_ref = AMPLITUDE * OMEGA * np.cos(OMEGA * te)
        s = plant.advance(t, 0.01, q_ref, qdot_ref)
        t = s.t
        if t > settle:
            errors.append(s.q - q_ref)
    return np.sqrt(np.mean(np.square(errors), axis=0))


@pytest.fixture(scope="module")
def errors():
    return {mode: _tracking_error(mode) for mode in ("p", "pi-ff", "model")}


def test_model_based_feedforward_beats_p_only(errors):
    assert np.all(errors["model"] < 0.3 * errors["p"])


def test_velocity_feedforward_beats_p_only(errors):
    assert np.all(errors["pi-ff"] < 0.3 * errors["p"])


def test_model_based_feedforward_beats_fixed_feedforward_on_the_loaded_joints(errors):
    # The gravity-loaded revolute joints see pressures far from the nominal balance.
    assert np.all(errors["model"][:2] < errors["pi-ff"][:2])


def test_pi_removes_the_steady_state_error_of_a_step():
    plant = HydraulicPlant.thesis(servo_mode="pi")
    plant.reset(Q0)
    target = Q0 + np.array([0.05, -0.05, 0.03])
    s = plant.advance(0.0, 2.5, target, np.zeros(3))
    res = plant.parameters.sensors
    tol = np.array([res.encoder_resolution, res.encoder_resolution, 0.0739 * res.adc_lsb])
    # From then on the true position stays within two sensor steps of the target (the loop
    # may hunt by a step: quantised feedback, integral action and seal friction).
    t = s.t
    for _ in range(50):
        s = plant.advance(t, 0.01, target, np.zeros(3))
        t = s.t
        assert np.all(np.abs(s.q - target) <= 2.0 * tol)
