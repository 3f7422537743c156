"""Tests of the limits that hold on the hydraulic machine (issue: limits on the plant).

Against hand-worked references: the braking-distance formula, the valve and pump limits at
known pressures and errors, the command guard for any measured state (hypothesis), the plant
report on a synthetic excursion, and the identified servo against the plant's own parameters.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import redundancy as rd
from redundancy.controller import CommandGuard, Observation, ResolverController
from redundancy.episode import Scenario
from redundancy.episode.metrics import excursion_events, plant_report
from redundancy.episode.result import EpisodeResult
from redundancy.errors import InvalidInputError
from redundancy.limits import (
    BrakingDistanceLimit,
    CommandAccelLimit,
    LoadValveFlowLimit,
    PlantSignals,
    PumpFlowLimit,
    ServoMarginLimit,
    ServoPumpFlowLimit,
    ValveFlowLimit,
    plant_limits,
    working_box,
)
from redundancy.limits.braking_distance import braking_speed
from redundancy.plant import ServoModel
from redundancy.resolvers import Status

DT = 0.01


def _servo(**changes: object) -> ServoModel:
    """A servo model with round numbers (what identify_servo returns on the thesis plant)."""
    values = dict(
        natural_frequency=np.array([16.0, 11.0, 21.0]),
        damping=np.array([0.6, 0.5, 0.7]),
        delay=np.array([0.002, 0.002, 0.002]),
        overshoot=np.array([0.2, 0.2, 0.2]),
        steady_error=np.array([0.002, 0.002, 0.0005]),
        rate_limit=np.array([0.33, 0.8, 0.1]),
        accel_limit=np.array([18.0, 16.0, 20.0]),
        lag=np.zeros(3),
        resolution=np.array([2 * math.pi / 7200, 2 * math.pi / 7200, 3.6e-4]),
        step_fit_error=np.zeros(3),
        chirp_error=np.zeros(3),
        bandwidth=np.full(3, 15.0),
    )
    values.update(changes)
    return ServoModel(**values)


# ---------------------------------------------------------------- braking distance
def test_braking_speed_hand_worked():
    # No delay: sqrt(2 a d) = sqrt(2 * 2 * 0.08).
    assert braking_speed(0.08, 2.0, 0.0, 1.0) == pytest.approx(math.sqrt(0.32), rel=1e-12)
    # tau = 0.01 s: a (sqrt(tau^2 + 2 d / a) - tau) = 2 (sqrt(0.0801) - 0.01) = 0.54603886.
    assert braking_speed(0.08, 2.0, 0.01, 1.0) == pytest.approx(0.5460388, abs=1e-7)
    # Past the margin: back at (d - m) / tau, capped at the recovery speed.
    assert braking_speed(-0.0005, 2.0, 0.01, 1.0) == pytest.approx(-0.05)
    assert braking_speed(-0.5, 2.0, 0.01, 0.1) == pytest.approx(-0.1)


def test_braking_limit_bounds_and_stopping_distance():
    lim = BrakingDistanceLimit([0.0], [1.0], accel=2.0, margin=0.02, delay=0.0, recovery=0.1)
    lo, hi = lim.bounds([0.9], DT)
    # Distance to the upper bound less the margin: 0.08; tau = dt = 0.01 s.
    assert hi[0, 0] == pytest.approx(0.5460388, abs=1e-7)
    assert lo[0, 0] == pytest.approx(-braking_speed(0.88, 2.0, 0.01, 0.1), rel=1e-12)
    # At that speed the joint stops exactly at the margin.
    assert lim.stopping_distance(hi[0], DT)[0] == pytest.approx(0.08, rel=1e-9)
    # Outside the box: only motion back, at the recovery speed.
    lo, hi = lim.bounds([1.01], DT)
    assert hi[0, 0] == pytest.approx(-0.1)
    assert lo[0, 0] < hi[0, 0]


def test_braking_limit_rejects_bad_values():
    with pytest.raises(InvalidInputError):
        BrakingDistanceLimit([0.0], [1.0], accel=0.0)
    with pytest.raises(InvalidInputError):
        BrakingDistanceLimit([0.0], [1.0], accel=1.0, margin=0.6)
    with pytest.raises(InvalidInputError):
        BrakingDistanceLimit([0.0], [1.0], accel=1.0, delay=-1.0)


def test_servo_margin_shrinks_the_box():
    lim = ServoMarginLimit([0.0, -1.0], [1.0, 1.0], margin=[0.1, 0.2])
    np.testing.assert_allclose(lim.lower, [0.1, -0.8])
    np.testing.assert_allclose(lim.upper, [0.9, 0.8])
    with pytest.raises(InvalidInputError):
        ServoMarginLimit([0.0], [1.0], margin=0.5)


# ---------------------------------------------------------------- flow limits
def test_load_valve_flow_at_nominal_drop_matches_the_rated_valve(arm, cylinders):
    q = 0.5 * (arm.lower + arm.upper)
    load = LoadValveFlowLimit(cylinders, headroom=0.5)
    ps = cylinders.supply.supply_pressure
    load.observe(PlantSignals(np.full(3, 0.5 * ps), np.zeros(3), np.zeros(3)))
    rated_lo, rated_hi = ValveFlowLimit(cylinders).bounds(q, DT)
    lo, hi = load.bounds(q, DT)
    np.testing.assert_allclose(hi, 0.5 * rated_hi, rtol=1e-12)
    np.testing.assert_allclose(lo, 0.5 * rated_lo, rtol=1e-12)


def test_load_valve_flow_follows_the_load(arm, cylinders):
    q = 0.5 * (arm.lower + arm.upper)
    load = LoadValveFlowLimit(cylinders, headroom=1.0, floor=1e5)
    ps = cylinders.supply.supply_pressure
    p1 = np.full(3, 0.75 * ps)  # loaded: extending has Ps/4 across the edge, retracting 3 Ps/4
    load.observe(PlantSignals(p1, np.zeros(3), np.zeros(3)))
    extend, retract = load.piston_speeds()
    a1 = cylinders.piston_area
    kv = cylinders.supply.valve_gain
    np.testing.assert_allclose(extend, kv * math.sqrt(0.25 * ps) / a1, rtol=1e-12)
    np.testing.assert_allclose(retract, kv * math.sqrt(0.75 * ps) / a1, rtol=1e-12)
    lever = cylinders.length_rates_batch(q[None])[0]
    lo, hi = load.bounds(q, DT)
    up = np.where(lever > 0, extend, retract) / np.abs(lever)
    np.testing.assert_allclose(hi[0], up, rtol=1e-12)


def test_servo_pump_rows_hand_worked(arm, cylinders):
    q = 0.5 * (arm.lower + arm.upper)
    plain = PumpFlowLimit(cylinders).rows(q, DT)
    lim = ServoPumpFlowLimit(cylinders, correction_gain=10.0, overshoot=0.25, headroom=0.9)
    rows = lim.rows(q, DT)  # no report yet: no reserve, last command zero
    np.testing.assert_allclose(rows.G, 1.25 * plain.G, rtol=1e-12)
    np.testing.assert_allclose(rows.h, 0.9)
    error = np.array([0.01, 0.0, 0.0])
    last = np.array([0.1, -0.1, 0.02])
    lim.observe(PlantSignals(np.zeros(3), error, last))
    lever = cylinders.length_rates_batch(q[None])[0]
    a1, a2 = cylinders.piston_area, cylinders.annulus_area
    worst = np.maximum(a1 - a2, a2) * np.ones(3)  # joint 1 extends or retracts: the larger
    reserve = worst[0] * abs(lever[0]) * 10.0 * 0.01 / cylinders.supply.pump_flow
    expected = np.maximum(0.9 - reserve + 0.25 * plain.G[0] @ last, 0.0)
    np.testing.assert_allclose(lim.rows(q, DT).h[0], expected, rtol=1e-12)


def test_command_accel_window_always_contains_the_recovery_speeds():
    lim = CommandAccelLimit([2.0, 2.0], recovery=0.05)
    lim.observe(PlantSignals(np.zeros(2), np.zeros(2), np.array([0.5, -0.001])))
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [-0.05, -0.05])
    np.testing.assert_allclose(hi[0], [0.52, 0.05])
    lim.observe(PlantSignals(np.zeros(2), np.zeros(2), np.array([-0.3, 0.2])))
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [-0.32, -0.05])
    np.testing.assert_allclose(hi[0], [0.05, 0.22])


def test_the_strict_command_window_has_neither_the_band_nor_the_stop():
    lim = CommandAccelLimit([2.0, 2.0], recovery=0.05)
    lim.observe(PlantSignals(np.zeros(2), np.zeros(2), np.array([0.5, -0.001])))
    lim.set_strict(True)
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [0.48, -0.021])  # last -+ a dt: no stop at 0, no band
    np.testing.assert_allclose(hi[0], [0.52, 0.019])
    lim.set_strict(np.array([False, True]))  # per joint: the first back to the default
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [-0.05, -0.021])
    np.testing.assert_allclose(hi[0], [0.52, 0.019])
    lim.set_strict(False)
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [-0.05, -0.05])
    np.testing.assert_allclose(hi[0], [0.52, 0.05])
    with pytest.raises(InvalidInputError, match="strict"):
        lim.set_strict([True, False, True])


def test_a_stop_limited_window_slows_at_the_stop_acceleration_hand_worked():
    # a = 2, s = 10, r = 0.05, dt = 0.01: a change of a dt = 0.02 away from rest, at most
    # s dt = 0.1 toward it, and inside [-r, r] at once
    lim = CommandAccelLimit([2.0, 2.0], recovery=0.05, stop_accel=[10.0, 10.0])
    assert lim.limits_stops
    lim.observe(PlantSignals(np.zeros(2), np.zeros(2), np.array([0.5, -0.001])))
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [0.4, -0.05])  # 0.5 - 0.1; the band for the slow one
    np.testing.assert_allclose(hi[0], [0.52, 0.05])
    lim.observe(PlantSignals(np.zeros(2), np.zeros(2), np.array([-0.3, 0.2])))
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [-0.32, 0.1])
    np.testing.assert_allclose(hi[0], [-0.2, 0.22])
    lim.set_stops_limited(False)  # a stop within one period again: the band is reachable
    assert not lim.limits_stops
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [-0.32, -0.05])
    np.testing.assert_allclose(hi[0], [0.05, 0.22])
    lim.set_stops_limited(True)
    lim.set_strict(True)  # the strict window does not depend on s
    lo, hi = lim.bounds([0.0, 0.0], DT)
    np.testing.assert_allclose(lo[0], [-0.32, 0.18])
    np.testing.assert_allclose(hi[0], [-0.28, 0.22])


def test_the_stop_acceleration_must_reach_the_window_acceleration():
    with pytest.raises(InvalidInputError, match="stop_accel"):
        CommandAccelLimit([2.0, 2.0], stop_accel=[10.0, 1.0])
    assert not CommandAccelLimit([2.0, 2.0]).limits_stops  # default: s infinite


def test_plant_limits_stop_at_the_servo_acceleration_limit(arm, cylinders):
    servo = _servo()
    (window,) = [
        lim for lim in plant_limits(arm, cylinders, servo, DT)
        if isinstance(lim, CommandAccelLimit)
    ]
    np.testing.assert_allclose(window.stop_accel, servo.accel_limit)
    assert np.all(window.accel <= window.stop_accel)


def test_the_controller_allows_the_stop_when_the_stop_limited_step_is_infeasible(arm):
    # joint 1 moving up at 0.3 rad/s and 1 mrad below its upper limit: the position box
    # asks for qdot1 <= 0.1 rad/s, which a window stopping at s = 10 rad/s^2 (>= 0.2) cannot
    # reach; the controller solves again with the stop allowed instead of failing
    window = CommandAccelLimit(np.full(3, 2.0), recovery=0.05, stop_accel=np.full(3, 10.0))
    limits = [*rd.limits.default_limits(arm), window]
    ctrl = ResolverController("qp-dls", arm, limits=limits)
    q = 0.5 * (arm.lower + arm.upper)
    q[0] = arm.upper[0] - 0.001
    last = np.array([0.3, 0.0, 0.0])
    signals = PlantSignals(np.full(3, 35e5), np.zeros(3), last)
    window.observe(signals)
    assert ctrl.resolver.step(q, np.zeros(2), DT).status is Status.FAILED
    target = np.asarray(arm.forward(q))
    cmd = ctrl.command(Observation(0.0, DT, q, target, np.zeros(2), signals=signals))
    assert cmd.status is not Status.FAILED
    assert cmd.qdot[0] <= 0.1 + 1e-9
    assert window.limits_stops  # restored for the next period


# ---------------------------------------------------------------- commands never outside
_OFFSETS = st.lists(st.floats(-0.3, 0.3), min_size=3, max_size=3)
_RATES = st.lists(st.floats(-5.0, 5.0), min_size=3, max_size=3)


@settings(max_examples=100, deadline=None)
@given(fractions=_OFFSETS, qdot=_RATES, dt=st.floats(1e-3, 0.05))
def test_guard_keeps_commands_inside_for_any_state(arm, cylinders, fractions, qdot, dt):
    lower, upper = working_box(arm, cylinders)
    span = upper - lower
    # Measured states from 30 % of the range below the box to 30 % above it.
    q = np.where(np.asarray(fractions) < 0, lower, upper) + np.asarray(fractions) * span
    q = np.where(np.abs(fractions) < 0.15, lower + (0.5 + np.asarray(fractions)) * span, q)
    guard = CommandGuard(lower, upper, arm.velocity_limit, [ValveFlowLimit(cylinders)])
    v, q_ref, recovering = guard.apply(q, np.asarray(qdot), dt)
    assert np.all(q_ref >= lower) and np.all(q_ref <= upper)
    assert np.all(np.abs(v) <= arm.velocity_limit * (1 + 1e-12))
    outside = (q < lower) | (q > upper)
    assert recovering == bool(outside.any())
    # From outside: toward the box at the fastest admissible speed.
    v_lo, v_hi = ValveFlowLimit(cylinders).bounds(q, dt)
    for i in np.flatnonzero(q < lower):
        assert v[i] == pytest.approx(min(arm.velocity_limit[i], v_hi[0, i]))
    for i in np.flatnonzero(q > upper):
        assert v[i] == pytest.approx(-min(arm.velocity_limit[i], -v_lo[0, i]))


def test_guard_returns_at_the_valve_speed_the_load_allows(arm, cylinders):
    lower, upper = working_box(arm, cylinders)
    load = LoadValveFlowLimit(cylinders, headroom=1.0)
    guard = CommandGuard(lower, upper, np.full(3, 10.0), [load])
    ps = cylinders.supply.supply_pressure
    guard.observe(PlantSignals(np.full(3, 0.95 * ps), np.zeros(3), np.zeros(3)))
    q = upper + np.array([0.01, 0.01, 0.01])  # every joint past its upper bound
    v, q_ref, recovering = guard.apply(q, np.zeros(3), DT)
    lo, _ = load.bounds(q, DT)  # the loaded valves, not the 10 rad/s speed limit, set it
    np.testing.assert_allclose(v, lo[0], rtol=1e-12)
    np.testing.assert_array_equal(q_ref, upper)
    assert recovering


def test_a_resolver_follows_what_its_compiled_limits_observe(arm, cylinders):
    # The plant-aware limits are compiled; their signals are parameters the resolver copies
    # at each step. A loaded piston side (extending has Ps/10 across the edge) must slow the
    # commanded extension to the valve speed at that load, worked by hand as above.
    q = 0.5 * (arm.lower + arm.upper)
    load = LoadValveFlowLimit(cylinders, headroom=1.0, floor=1e5)
    resolver = rd.make_resolver("qp-dls", arm, limits=[load])
    lever = cylinders.length_rates_batch(q[None])[0]
    ps, kv = cylinders.supply.supply_pressure, cylinders.supply.valve_gain
    a1 = cylinders.piston_area
    J = arm.jacobian(q)
    extend = np.where(lever > 0, 1.0, -1.0) * 5.0  # ask every joint to extend its cylinder fast
    xdot = J @ extend
    before = resolver.step(q, xdot, DT).qdot
    load.observe(PlantSignals(np.full(3, 0.9 * ps), np.zeros(3), np.zeros(3)))
    after = resolver.step(q, xdot, DT).qdot
    cap = kv * math.sqrt(0.1 * ps) / (a1 * np.abs(lever))
    assert np.all(np.abs(after) <= cap * (1 + 1e-9))
    assert np.any(np.abs(before) > cap * 1.01)  # the nominal drop allowed more


def test_plant_limits_widen_the_servo_margin_and_the_transient_allowance(arm, cylinders):
    servo = _servo()
    plain = plant_limits(arm, cylinders, servo, DT)
    wide = plant_limits(
        arm, cylinders, servo, DT, position_margin=[0.0, 0.02, 0.0], transient_factor=3.0
    )
    (m0,) = [lim for lim in plain if isinstance(lim, ServoMarginLimit)]
    (m1,) = [lim for lim in wide if isinstance(lim, ServoMarginLimit)]
    np.testing.assert_allclose(m1.margin - m0.margin, [0.0, 0.02, 0.0], atol=1e-15)
    (p0,) = [lim for lim in plain if isinstance(lim, ServoPumpFlowLimit)]
    (p1,) = [lim for lim in wide if isinstance(lim, ServoPumpFlowLimit)]
    assert p0.overshoot == pytest.approx(0.2) and p1.overshoot == pytest.approx(0.6)
    # the braking distance keeps the servo's own margin
    (b0,) = [lim for lim in plain if isinstance(lim, BrakingDistanceLimit)]
    (b1,) = [lim for lim in wide if isinstance(lim, BrakingDistanceLimit)]
    np.testing.assert_array_equal(b0.parameters(), b1.parameters())
    with pytest.raises(InvalidInputError, match="transient_factor"):
        plant_limits(arm, cylinders, servo, DT, transient_factor=0.5)


@pytest.fixture(scope="module")
def plant_controller(arm, cylinders):
    from redundancy.episode.controllers import command_guard

    limits = plant_limits(arm, cylinders, _servo(), DT)
    return ResolverController(
        "qp-dls", arm, guard=command_guard(arm, cylinders), limits=limits
    )


@settings(max_examples=60, deadline=None)
@given(fractions=st.lists(st.floats(-0.2, 1.2), min_size=3, max_size=3),
       target=st.lists(st.floats(-2.5, 2.5), min_size=2, max_size=2),
       error=st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3))
def test_resolver_commands_inside_every_hard_limit(arm, cylinders, plant_controller, fractions,
                                                   target, error):
    lower, upper = working_box(arm, cylinders)
    q = lower + np.asarray(fractions) * (upper - lower)
    signals = PlantSignals(np.full(3, 35e5), np.asarray(error), np.zeros(3))
    obs = Observation(0.0, DT, q, np.asarray(target), np.zeros(2), signals=signals)
    cmd = plant_controller.command(obs)
    assert np.all(cmd.q_ref >= lower) and np.all(cmd.q_ref <= upper)
    assert np.all(np.abs(cmd.qdot) <= arm.velocity_limit * (1 + 1e-9))
    outside = bool(np.any((q < lower) | (q > upper)))
    assert (cmd.status == Status.RECOVERING) == outside
    if outside:  # each joint outside heads back
        assert np.all(cmd.qdot[q < lower] > 0) and np.all(cmd.qdot[q > upper] < 0)


# ---------------------------------------------------------------- plant report
def _synthetic_result(arm, cylinders):
    n = 100
    scenario = Scenario(plant="hydraulic", duration=n * DT, settle=0.1)
    q = np.tile(0.5 * (np.maximum(arm.lower, cylinders.joint_lower)
                       + np.minimum(arm.upper, cylinders.joint_upper)), (n, 1))
    q[50:57, 1] = arm.upper[1] + 0.01  # theta2 0.01 rad past its upper limit for 7 steps
    stroke_top = cylinders.joint_upper[2]  # delta at the end of cylinder 3's stroke
    q[20:23, 2] = stroke_top + np.array([0.001, 0.003, 0.002])
    force = np.zeros((n, 3))
    force[20:23, 2] = [100.0, 900.0, 400.0]
    zeros2, zeros3 = np.zeros((n, 2)), np.zeros((n, 3))
    saturation = np.zeros((n, 3))
    saturation[10:14, 0] = 0.5  # half of each of four periods
    pump = np.full(n, 0.5 * cylinders.supply.pump_flow)
    pump[30:32] = 1.2 * cylinders.supply.pump_flow
    return EpisodeResult(
        scenario=scenario, time=np.arange(n) * DT, reference_world=zeros3, tool_world=zeros3,
        error_plane=zeros2, q=q, q_command=q, qdot_command=zeros3, heave=np.zeros(n),
        heave_estimate=np.zeros(n), solve_time=np.zeros(n), status=np.array(["MET"] * n),
        valve_command=zeros3, joint_lower=arm.lower, joint_upper=arm.upper,
        stroke_lower=cylinders.joint_lower, stroke_upper=cylinders.joint_upper,
        saturation=saturation, pump_peak=pump, end_stop_force=force,
    )


def test_report_counts_a_synthetic_excursion(arm, cylinders):
    result = _synthetic_result(arm, cylinders)
    report = plant_report(result, arm, cylinders, np.zeros(100))
    assert report["joint_excursion_time_s"] == pytest.approx(0.07)
    span = arm.upper[1] - arm.lower[1]
    assert report["joint_excursion_depth"] == pytest.approx(0.01 / span, rel=1e-9)
    assert report["stroke_excursion_time_s"] == pytest.approx(0.03)
    stroke_depth = np.max(
        rd.episode.metrics.cylinder_extensions(cylinders, result.q)[:, 2] - cylinders.stroke[2]
    )
    assert report["stroke_excursion_depth_m"] == pytest.approx(stroke_depth)
    assert report["end_stop_force_max_n"] == 900.0
    assert report["valve_saturation_time_s"] == pytest.approx(4 * 0.5 * DT)
    assert report["pump_overload_time_s"] == pytest.approx(0.02)
    assert report["pump_peak_ratio"] == pytest.approx(1.2)
    events = excursion_events(result, arm, cylinders)
    assert [(e.limit, e.start_s, e.duration_s) for e in events] == [
        ("stroke of " + cylinders.cylinders[2].name + " upper", 0.2, pytest.approx(0.03)),
        (arm.joints[1].name + " upper", 0.5, pytest.approx(0.07)),
    ]
    assert events[0].end_stop_force_n == 900.0
    assert events[1].depth == pytest.approx(0.01)


# ---------------------------------------------------------------- identification
def test_identified_servo_matches_the_plant(arm, cylinders):
    from redundancy.episode.controllers import thesis_servo_model
    from redundancy.plant import PlantParameters

    model = thesis_servo_model()  # identify_servo on the thesis plant, as the episodes use it
    params = PlantParameters()
    # Sensor resolution: one encoder step (2 pi / 7200) and one potentiometer ADC step.
    assert model.resolution[0] == pytest.approx(2 * math.pi / 7200)
    assert model.resolution[2] == pytest.approx(0.0739 * 20.0 / 4096)
    # The position loops were designed for a 15 rad/s crossover: the fitted second order
    # sits within a factor of two of it, and fits the step to a few percent.
    assert np.all(model.natural_frequency > 0.5 * params.servo.bandwidth)
    assert np.all(model.natural_frequency < 2.0 * params.servo.bandwidth)
    assert np.all(model.step_fit_error < 0.2)
    # Rate limit: below what a fully open valve passes with the whole supply pressure across
    # it, K_v sqrt(Ps) / (A1 |dc/dq|) = sqrt(2) Q_NL / (A1 |dc/dq|) through the mid-range
    # lever, and above a third of the rated (nominal-drop) speed.
    q_mid = 0.5 * (arm.lower + arm.upper)
    lever = np.abs(cylinders.length_rates_batch(q_mid[None])[0])
    nominal = cylinders.supply.valve_no_load_flow / (cylinders.piston_area * lever)
    assert np.all(model.rate_limit < math.sqrt(2.0) * nominal)
    assert np.all(model.rate_limit > nominal / 3.0)
    # With velocity feed-forward the chirp is tracked with a lag under the spool's period.
    assert np.all(model.lag <= 0.0125)
    assert np.all(model.margin(arm.velocity_limit, DT) > model.resolution)


def test_the_identified_rate_limits_are_the_plants_speeds_each_way():
    """The thesis plant's joints are faster toward their lower bounds (the load helps): the
    plant follows a ramp with feed-forward at the slower way's rate limit either way and at
    0.8 of the faster way's limit in that way, and falls behind one at the faster way's
    limit in the slower way. (The limits are a step's peak speeds: the first joint sustains
    ~0.73 of its downward peak.)"""
    from redundancy.episode.controllers import thesis_servo_model

    model = thesis_servo_model()
    assert model.rate_limits.shape == (2, 3)
    np.testing.assert_array_equal(model.rate_limit, model.rate_limits.min(axis=0))
    assert np.all(model.rate_limits[0] > 1.5 * model.rate_limits[1])
    plant = rd.plant.HydraulicPlant.thesis()
    lower, upper = working_box(plant.arm, plant.cylinders)
    q0 = 0.5 * (lower + upper)  # where the steps were identified: the speeds vary with q

    def followed(j: int, speed: float) -> float:
        """Mean actual over commanded speed over the last 0.1 s of a 0.25 s ramp."""
        plant.reset(q0)
        r, t, u = q0.copy(), plant.t, np.zeros(3)
        u[j] = speed
        speeds = []
        for _ in range(25):
            r = r + u * DT
            sample = plant.advance(t, DT, r, u)
            t = sample.t
            speeds.append(sample.qdot[j])
        return float(np.mean(speeds[-10:]) / speed)

    for j in range(3):
        slow, fast = model.rate_limits[1, j], model.rate_limits[0, j]
        assert followed(j, slow) == pytest.approx(1.0, abs=0.1)
        assert followed(j, -slow) == pytest.approx(1.0, abs=0.1)
        assert followed(j, -0.8 * fast) > 0.9
        assert followed(j, fast) < 0.6


# ---------------------------------------------------------------- closed loop
@pytest.mark.parametrize("method, controller", [("qp-dls", "reactive"), ("mpc", "mpc")])
def test_short_stretched_episode_keeps_the_machine_inside(method, controller):
    from redundancy.episode import run_episode

    scenario = Scenario(
        method=method, controller=controller, plant="hydraulic", trajectory="circle",
        size="stretched", sea_state="still", duration=3.0, settle=1.0,
    )
    result = run_episode(scenario)  # the hydraulic plant's default: plant-aware limits
    m = result.metrics
    assert m["violation_steps"] == 0 and m["violation_max"] == 0.0
    assert m["cmd_violation_steps"] == 0
    assert m["pump_peak_ratio"] <= 1.0
    assert result.excursions == []
    assert m["failed_steps"] == 0


def test_a_corner_of_the_stretched_square_stays_inside_the_pump():
    # At t = 10.5 s the pump rows become active and the step stops joint 1 (0.35 rad/s);
    # stopped within one period, the coupled second joint swung to 2.3x its command and the
    # pump reached 1.048x its capacity; slowed at the servo's acceleration limit, 0.925x.
    from redundancy.episode import run_episode

    scenario = Scenario(
        method="qp-dls", controller="reactive", plant="hydraulic", trajectory="square",
        size="stretched", sea_state="rough", seed=4, duration=11.0,
    )
    m = run_episode(scenario).metrics
    assert m["pump_peak_ratio"] <= 0.95
    assert m["violation_steps"] == 0 and m["cmd_violation_steps"] == 0
    assert m["failed_steps"] == 0


def test_the_hydraulic_mpc_plans_its_nodes_with_the_configuration_limits(arm, cylinders):
    from redundancy.episode.controllers import build_controller

    scenario = Scenario(method="mpc", controller="mpc", plant="hydraulic")
    mpc = build_controller(scenario, arm, cylinders).inner
    names = {lim.name for lim in mpc.limits}
    assert {"braking_distance", "servo_margin", "joint_position", "pump_flow"} <= names
    # The limits that read this period's signals hold for the commanded interval only; at
    # every node they would hold the whole plan to them.
    assert not any(lim.observes for lim in mpc.limits)
    assert {lim.name for lim in mpc.commanded_limits} == {
        "load_valve_flow", "servo_pump_flow", "command_accel"
    }


def test_the_servo_mpc_bounds_its_commanded_interval_by_the_command_window(arm, cylinders):
    from redundancy.episode.controllers import build_controller

    scenario = Scenario(method="mpc-servo", controller="mpc-servo", plant="hydraulic")
    mpc = build_controller(scenario, arm, cylinders)
    assert {lim.name for lim in mpc.commanded_limits} == {"command_accel"}
    assert {"load_valve_flow", "servo_pump_flow", "pump_flow", "braking_distance"} <= {
        lim.name for lim in mpc.limits
    }
    assert "command_accel" not in {lim.name for lim in mpc.limits}
    # the first command stays in the window around the last one
    from redundancy.limits import CommandAccelLimit, PlantSignals

    (window,) = mpc.commanded_limits
    assert isinstance(window, CommandAccelLimit)
    q = 0.5 * (np.asarray(mpc.lower) + np.asarray(mpc.upper))
    mpc.reset(q)
    last = np.zeros(3)
    far = np.asarray(arm.forward(q)) + np.array([0.6, -0.4])
    for k in range(5):
        signals = PlantSignals(np.full(3, 35e5), np.zeros(3), last)
        cmd = mpc.command(Observation(k * 0.01, 0.01, q, far, np.zeros(2), None, None, signals))
        low = np.minimum(last - window.accel * 0.01, -window.recovery)
        high = np.maximum(last + window.accel * 0.01, window.recovery)
        assert np.all(low - 1e-9 <= cmd.qdot) and np.all(cmd.qdot <= high + 1e-9)
        last, q = cmd.qdot, cmd.q_ref


def test_the_hydraulic_mpc_tracks_a_path_inside_its_limits():
    from redundancy.episode import run_episode

    scenario = Scenario(
        method="mpc", controller="mpc", plant="hydraulic", trajectory="line-horizontal",
        size="nominal", sea_state="still", duration=6.0, settle=2.0,
    )
    m = run_episode(scenario).metrics
    # The reactive QP methods reach ~3 mm here; a plan held to the last command's one-period
    # window (the observing limits at every node) lagged ~165 mm behind.
    assert m["rms_error_m"] < 5e-3
    assert m["violation_steps"] == 0 and m["cmd_violation_steps"] == 0
    assert m["pump_peak_ratio"] <= 1.0
