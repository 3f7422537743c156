import json
import math

import numpy as np
import pytest

import redundancy as rd
from redundancy.controller import Command, Controller, Observation
from redundancy.errors import InvalidInputError, UnknownChoiceError
from redundancy.sim import METRIC_NAMES, Scenario, run_episode


def _has(module: str, name: str) -> bool:
    import importlib

    try:
        return hasattr(importlib.import_module(f"redundancy.{module}"), name)
    except ImportError:
        return False


needs_resolvers = pytest.mark.skipif(
    not _has("resolvers", "make_resolver"), reason="redundancy.resolvers not available"
)
needs_estimation = pytest.mark.skipif(
    not _has("estimation", "HeaveEstimator"), reason="redundancy.estimation not available"
)
needs_plant = pytest.mark.skipif(
    not _has("plant", "HydraulicPlant"), reason="redundancy.plant not available"
)


class ConstantRate(Controller):
    """Commands the same joint velocity at every step, whatever it observes."""

    name = "constant"

    def __init__(self, qdot):
        self.qdot = np.asarray(qdot, dtype=float)
        self.observations = []

    def reset(self, q0):
        self.q0 = np.asarray(q0).copy()

    def command(self, obs: Observation) -> Command:
        self.observations.append(obs)
        return Command(self.qdot.copy(), obs.q + self.qdot * obs.dt, "MET", 2e-6)


def test_held_point_at_rest_is_exact():
    res = run_episode(
        Scenario(trajectory="hold", sea_state="still"), controller=ConstantRate([0, 0, 0])
    )
    m = res.metrics
    assert list(m) == list(METRIC_NAMES)
    assert m["rms_error_m"] == 0.0 and m["max_error_m"] == 0.0
    assert m["violation_steps"] == 0 and m["cmd_violation_steps"] == 0
    assert math.isnan(m["residual_heave_ratio"])  # no heave: undefined, not zero
    assert m["solve_us_median"] == pytest.approx(2.0)
    assert res.scenario.method == "constant"
    np.testing.assert_allclose(
        res.q, np.tile([math.pi / 2, -math.pi / 2, 0.2], (2000, 1)), atol=1e-12
    )


def test_constant_delta_rate_episode_by_hand():
    """delta runs out at 0.01 m/s from 0.20 m; the tool slides along +X at the same rate."""
    v, dt = 0.01, 0.01
    sc = Scenario(trajectory="hold", sea_state="still", duration=20.0, settle=5.0, dt=dt)
    res = run_episode(sc, controller=ConstantRate([0.0, 0.0, v]))
    m = res.metrics
    k = np.arange(2000)
    np.testing.assert_allclose(res.q[:, 2], 0.2 + v * dt * k, atol=1e-12)
    # tool error e_k = v k dt along X, evaluated from t = 5 s (k >= 500)
    e = v * dt * k[500:]
    assert m["rms_error_m"] == pytest.approx(math.sqrt(np.mean(e**2)), rel=1e-9)
    assert m["max_error_m"] == pytest.approx(0.1999, rel=1e-9)
    np.testing.assert_allclose(res.error_plane[:, 1], 0.0, atol=1e-12)
    # The stroke (delta <= 0.30 m) is crossed after k = 1000, the joint limit (0.35 m) after 1500.
    assert m["stroke_violation_steps"] == 999
    assert m["joint_violation_steps"] == 499
    assert m["violation_steps"] == 999
    assert m["violation_time_s"] == pytest.approx(9.99)
    assert m["violation_max"] == pytest.approx((0.3999 - 0.30) / 0.20, rel=1e-9)
    # Commands point one step ahead: q_ref_k = q_{k+1}.
    assert m["cmd_violation_steps"] == 1000
    assert m["cmd_violation_max"] == pytest.approx(0.5, rel=1e-9)
    # Pump: extending cylinder 3 takes (A1 - A2) v = (pi/4) rod^2 v.
    pump = math.pi / 4 * 0.020**2 * v / (10e-3 / 60)
    assert m["peak_pump_flow_ratio"] == pytest.approx(pump, rel=1e-9)
    assert math.isnan(m["saturation_fraction"])  # no valves in a kinematic episode


def test_observations_follow_the_reference_at_rest():
    ctl = ConstantRate([0, 0, 0])
    run_episode(
        Scenario(trajectory="circle", sea_state="still", duration=2.0, settle=1.0), controller=ctl
    )
    path = rd.trajectories.make_trajectory("circle")
    t = np.array([o.t for o in ctl.observations])
    ref = path.sample(t)
    np.testing.assert_allclose([o.target for o in ctl.observations], ref.position, atol=1e-12)
    np.testing.assert_allclose(
        [o.target_velocity for o in ctl.observations], ref.velocity, atol=1e-12
    )
    assert all(o.preview is None for o in ctl.observations)


def test_rigid_arm_on_a_moving_base_moves_with_it():
    """An arm that does not move carries the tool with the platform: the metrics use the truth."""
    pytest.importorskip("redundancy.motion")
    if not _has("estimation", "ComplementaryFilter"):
        pytest.skip("redundancy.estimation not available")
    from redundancy.motion import ArmMount, platform_motion, sea_state

    # a sensing source whose pose is not the truth (the baseline IMU chain, the cheapest)
    sc = Scenario(trajectory="hold", sea_state="thesis-regular", sensing="imu-baseline",
                  duration=20.0, settle=0.0)
    res = run_episode(sc, controller=ConstantRate([0, 0, 0]))
    motion = platform_motion(sea_state("thesis-regular"), seed=0)
    pose = motion.sample(res.time + sc.warmup).pose  # episode time 0 is motion time warmup
    mount = ArmMount()
    tool = mount.arm_to_world(pose, np.tile([1.2, 1.0], (res.time.size, 1)))
    np.testing.assert_allclose(res.tool_world, tool, atol=1e-12)
    vertical = tool[:, 2] - res.reference_world[:, 2]
    heave = pose[:, 2] - motion.neutral_height
    expected = np.sqrt(np.mean(vertical**2)) / np.std(heave)
    assert res.metrics["residual_heave_ratio"] == pytest.approx(expected, rel=1e-9)
    assert res.metrics["residual_heave_ratio"] > 0.5


def test_scenario_validation_lists_choices():
    with pytest.raises(UnknownChoiceError, match="hold") as info:
        Scenario(trajectory="zigzag")
    assert "line-vertical" in info.value.choices
    with pytest.raises(UnknownChoiceError, match="hydraulic, kinematic"):
        Scenario(plant="pneumatic")
    with pytest.raises(UnknownChoiceError, match="mpc-oracle"):
        Scenario(controller="lqr")
    with pytest.raises(InvalidInputError, match="settle"):
        Scenario(duration=5.0, settle=5.0)
    with pytest.raises(InvalidInputError, match="seed"):
        Scenario(seed=-1)
    assert Scenario(controller="mpc-nopred").method == "mpc-nopred"
    assert Scenario().key == Scenario().key != Scenario(seed=1).key


def test_unknown_sea_state_lists_choices():
    pytest.importorskip("redundancy.motion")
    with pytest.raises(UnknownChoiceError, match="moderate"):
        run_episode(Scenario(sea_state="hurricane"), controller=ConstantRate([0, 0, 0]))


def test_json_line_round_trips():
    res = run_episode(
        Scenario(trajectory="hold", sea_state="still", duration=1.0, settle=0.5),
        controller=ConstantRate([0, 0, 0]),
    )
    data = json.loads(res.metrics_json())
    assert data["residual_heave_ratio"] is None
    assert data["trajectory"] == "hold"
    assert set(METRIC_NAMES) <= set(data)


@needs_resolvers
@pytest.mark.parametrize("size", ["nominal", "stretched"])
def test_resolvers_at_rest_trade_error_for_violations(size):
    sc = dict(trajectory="circle", size=size, sea_state="still", duration=12.0, settle=3.0)
    qp = run_episode(Scenario(method="qp-dls", **sc)).metrics
    pinv = run_episode(Scenario(method="pinv", **sc)).metrics
    assert qp["cmd_violation_steps"] == 0
    if size == "nominal":
        assert qp["rms_error_m"] < 2e-3 and qp["violation_steps"] == 0
        assert pinv["rms_error_m"] < 2e-3
    else:
        # pinv ignores the limits: it tracks better and pays in violations
        assert pinv["violation_steps"] > 0
        assert pinv["rms_error_m"] < qp["rms_error_m"]


@needs_resolvers
def test_episodes_are_deterministic():
    sc = Scenario(method="qp-dls", trajectory="square", sea_state="still", duration=4.0, settle=1.0)
    a, b = run_episode(sc), run_episode(sc)
    np.testing.assert_array_equal(a.q, b.q)
    for name in METRIC_NAMES:
        if name not in ("solve_us_median", "solve_us_p99", "realtime_factor"):
            assert a.metrics[name] == b.metrics[name] or (
                math.isnan(a.metrics[name]) and math.isnan(b.metrics[name])
            )


@needs_resolvers
@needs_estimation
def test_moving_base_compensation_beats_a_rigid_arm():
    sc = Scenario(method="qp-dls", trajectory="hold", sea_state="moderate", duration=20.0)
    res = run_episode(sc)
    rigid = run_episode(sc, controller=ConstantRate([0, 0, 0]))
    assert res.metrics["residual_heave_ratio"] < 0.5 * rigid.metrics["residual_heave_ratio"]
    assert res.metrics["violation_steps"] == 0


@needs_resolvers
@needs_plant
def test_hydraulic_episode_runs_and_reports_saturation():
    sc = Scenario(
        method="qp-dls",
        plant="hydraulic",
        trajectory="circle",
        sea_state="still",
        duration=6.0,
        settle=3.0,
    )
    m = run_episode(sc).metrics
    assert 0.0 <= m["saturation_fraction"] <= 1.0
    assert m["rms_error_m"] < 0.05


def test_pink_peer_tracks_at_rest():
    from redundancy.bench.peers import available_peers

    if "pink" not in available_peers():
        pytest.skip("pink not installed")
    m = run_episode(
        Scenario(method="pink", trajectory="circle", sea_state="still", duration=6.0, settle=2.0)
    ).metrics
    assert m["rms_error_m"] < 2e-3 and m["failed_steps"] == 0
    # pink's linearised configuration limit can overshoot by solver tolerance only
    assert m["violation_max"] < 1e-4


@pytest.mark.slow
def test_episode_package_imports_nothing_from_bench():
    import subprocess
    import sys

    # Import both names of the package and run an episode (the old runner imported the
    # harness lazily, from inside the episode), in a fresh interpreter.
    code = (
        "import sys, redundancy.sim, redundancy.episode as ep\n"
        "ep.run_episode(ep.Scenario(method='pinv', sea_state='still', duration=0.1, settle=0.05))\n"
        "print(','.join(sorted(m for m in sys.modules if m.startswith('redundancy.bench'))))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert out == ""


def test_registered_method_runs_and_respects_its_plants():
    from redundancy.episode import register_method, registered_methods, unregister_method

    try:
        register_method(
            "hold-still", lambda sc, arm, cyl: ConstantRate([0, 0, 0]), plants=("kinematic",)
        )
        assert "hold-still" in registered_methods()
        res = run_episode(
            Scenario(method="hold-still", trajectory="hold", sea_state="still", duration=1.0,
                     settle=0.5)
        )
        assert res.scenario.method == "hold-still" and res.metrics["rms_error_m"] == 0.0
        with pytest.raises(InvalidInputError, match="kinematic"):
            run_episode(Scenario(method="hold-still", plant="hydraulic", sea_state="still"))
        with pytest.raises(InvalidInputError, match="resolver method"):
            register_method("pinv", lambda sc, arm, cyl: ConstantRate([0, 0, 0]))
    finally:
        unregister_method("hold-still")
    assert "hold-still" not in registered_methods()


def test_unknown_method_lists_the_choices():
    with pytest.raises(UnknownChoiceError, match="qp-dls"):
        run_episode(Scenario(method="magic", sea_state="still", duration=1.0, settle=0.5))


@needs_estimation
def test_estimation_errors_are_those_of_the_pose_the_controller_was_given():
    sc = Scenario(
        method="pinv",
        trajectory="hold",
        sea_state="moderate",
        sensing="imu-baseline",
        duration=4.0,
        settle=1.0,
    )
    res = run_episode(sc, controller=ConstantRate([0, 0, 0]))
    settled = res.time >= 1.0 - 1e-12
    error = (res.platform_pose_estimate - res.platform_pose)[settled]
    m = res.metrics
    assert m["heave_error_rms_m"] == pytest.approx(np.sqrt(np.mean(error[:, 2] ** 2)), rel=1e-12)
    assert m["pitch_error_rms_rad"] == pytest.approx(np.sqrt(np.mean(error[:, 4] ** 2)), rel=1e-12)
    # the baseline IMU chain does not estimate surge: its error is the surge itself
    surge = res.platform_pose[settled, 0]
    assert m["surge_error_rms_m"] == pytest.approx(np.sqrt(np.mean(surge**2)), rel=1e-12)
    np.testing.assert_allclose(
        res.heave_estimate - res.heave,
        res.platform_pose_estimate[:, 2] - res.platform_pose[:, 2],
        atol=1e-12,
    )
    still = run_episode(Scenario(trajectory="hold", sea_state="still", duration=1.0, settle=0.5),
                        controller=ConstantRate([0, 0, 0])).metrics
    assert still["heave_error_rms_m"] == still["surge_error_rms_m"] == 0.0
