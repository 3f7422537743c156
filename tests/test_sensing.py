"""Sensing as an axis: names, sources against the true motion, sweep columns and keys, the study.

Short episodes on the kinematic plant in the moderate sea, seed 0 (one motion record, built
once per process), so the module stays fast.
"""

import dataclasses
import hashlib
import json
import math

import numpy as np
import pytest

from redundancy.bench import COLUMNS, Grid, ResultsStore, read_csv, run_sweep
from redundancy.bench.runner import episode_row, task_key
from redundancy.bench.sensing_plot import causal_heave_bound, plot_sensing_study
from redundancy.cli import _parser, _store_line, main
from redundancy.episode import (
    DEFAULT_SENSING,
    SCENARIO_COLUMNS,
    Scenario,
    parse_sensing,
    sense_base,
    sensing_names,
    true_base_motion,
)
from redundancy.errors import UnknownChoiceError
from redundancy.motion import PlatformSensor, StewartPlatform

DT = 0.01
WARMUP = 20.0


def _scenario(sensing, **fields):
    base = dict(method="qp-dls", trajectory="hold", sea_state="moderate", sensing=sensing,
                duration=2.0, settle=0.5, warmup=WARMUP)
    return Scenario(**{**base, **fields})


# ---------------------------------------------------------------------------- names
def test_sensing_names_are_parsed_and_bad_ones_rejected_listing_all():
    assert sensing_names() == ["imu:thesis", "imu:legacy", "imu:modern", "imu:tactical",
                               "imu-baseline", "platform", "oracle"]
    assert DEFAULT_SENSING == "imu-baseline"
    modern = parse_sensing("imu:modern")
    assert (modern.kind, modern.grade, modern.imu) == ("imu", "modern", "modern")
    assert parse_sensing("platform").imu == parse_sensing("oracle").imu == ""
    assert parse_sensing("imu-baseline").imu == "adis16350"
    for bad in ("imu:gold", "imu", "imu:", "platform:legacy", "gps", 3, None):
        with pytest.raises(UnknownChoiceError) as info:
            parse_sensing(bad)
        assert "imu:tactical" in str(info.value) and "oracle" in str(info.value)
    with pytest.raises(UnknownChoiceError):
        Scenario(sensing="gps")


def test_scenario_columns_and_keys_include_the_sensing():
    sc = Scenario(sensing="imu:tactical")
    assert sc.imu == "tactical"
    row = sc.as_dict()
    assert list(row) == list(SCENARIO_COLUMNS)
    assert SCENARIO_COLUMNS.index("imu") == SCENARIO_COLUMNS.index("sensing") + 1
    assert (row["sensing"], row["imu"]) == ("imu:tactical", "tactical")
    for name in ("sensing", "imu", "heave_error_rms_m", "surge_error_rms_m",
                 "pitch_error_rms_rad"):
        assert name in COLUMNS
    keys = {Scenario(sensing=s).key for s in sensing_names()}
    assert len(keys) == len(sensing_names())
    tasks = {task_key(Scenario(sensing=s)) for s in sensing_names()}
    assert len(tasks) == len(sensing_names())
    assert task_key(sc) == task_key(Scenario(sensing="imu:tactical"))


# ---------------------------------------------------------------------------- sources
def test_oracle_reports_the_true_motion_and_its_true_future():
    sc = _scenario("oracle")
    truth = true_base_motion(sc.sea_state, sc.seed, sc.dt, sc.steps, sc.warmup)
    sensed = sense_base(truth, sc, horizon=5)
    np.testing.assert_array_equal(sensed.pose, truth.pose)
    np.testing.assert_array_equal(sensed.rate, truth.rate)
    # the forecast made at step k is the record itself at k + 1 .. k + 5 (motion time)
    k = np.arange(0, sc.steps, 37)
    ahead = truth.offset + (k[:, None] + np.arange(1, 6)[None, :]) * DT
    want = truth.motion_source.sample(ahead.ravel()).pose.reshape(k.size, 5, 6)
    np.testing.assert_allclose(sensed.forecast[k], want, atol=1e-12)


def test_platform_readings_are_the_delayed_pose_and_sensing_brings_them_forward():
    """The readings hold the pose of 2 ms earlier within the encoder figures; the sensed pose
    is the reading brought forward over its age, near the pose now."""
    from redundancy.episode.sensing.platform import platform_readings

    sc = _scenario("platform", duration=3.0)
    truth = true_base_motion(sc.sea_state, sc.seed, sc.dt, sc.steps, sc.warmup)
    sensed = sense_base(truth, sc)
    reading, _ = platform_readings(sc.sea_state, sc.seed, sc.dt, sc.steps, sc.warmup)
    sensor = PlatformSensor()  # the source's figures: 1 kHz, 2 ticks, 2 um noise, 2 um quantum
    delay = sensor.latency / sensor.rate
    t = truth.offset + np.arange(sc.steps) * DT
    seen = truth.motion_source.sample(t - delay).pose  # the pose the legs had 2 ms earlier
    error = reading - seen
    platform = StewartPlatform.thesis()
    # per pose: quantisation at most sum_i |J^-1_ci| q / 2, plus 5 sigma of the encoder noise
    bound = np.empty_like(error)
    noise_sd = np.empty_like(error)
    for i, pose in enumerate(seen):
        inverse = np.linalg.inv(platform.jacobian(pose))
        quantum = 0.5 * sensor.resolution * np.abs(inverse).sum(axis=1)
        noise_sd[i] = sensor.noise * np.sqrt((inverse**2).sum(axis=1))
        bound[i] = quantum + 5.0 * noise_sd[i]
    assert np.all(np.abs(error) <= bound)
    # the noise is really there, at its size: RMS within 40 % of the noise and quantum RMS
    total = np.sqrt(noise_sd**2 + (sensor.resolution**2 / 12.0)
                    * (noise_sd / sensor.noise) ** 2)
    encoder_rms = np.sqrt(np.mean(total**2, axis=0))
    ratio = np.sqrt(np.mean(error**2, axis=0)) / encoder_rms
    assert np.all((ratio > 0.6) & (ratio < 1.4))
    # the latency is modelled: against the pose now the reading's heave error is far larger
    late = np.sqrt(np.mean((reading - truth.pose) ** 2, axis=0))
    assert late[2] > 20 * bound[:, 2].max()
    # brought forward over its age (measured 1.2-1.8x the encoder figure; in surge, heave and
    # pitch 1/60-1/200 of the reading's error): the rate's noise times 2 ms adds about as
    # much as the encoders
    now = np.sqrt(np.mean((sensed.pose - truth.pose) ** 2, axis=0))
    assert np.all(now < 2.5 * encoder_rms)
    in_plane = [0, 2, 4]
    assert np.all(now[in_plane] < late[in_plane] / 30)


def test_platform_forecast_continues_the_reading_brought_forward_over_the_delay():
    """The predictor runs on a 0.1 s grid and its path starts from its last grid sample; the
    forecast is joined to the reading brought forward over the sensor's 2 ms (the sensed pose
    and rate), so its first step is the sensed pose extrapolated with its rate (within 0.3 % of
    each coordinate's RMS), and its first steps are near the true future."""
    from redundancy.episode.sensing.oracle import true_future

    sc = _scenario("platform", controller="mpc", method="mpc", duration=10.0)
    truth = true_base_motion(sc.sea_state, sc.seed, sc.dt, sc.steps, sc.warmup)
    horizon = 10
    sensed = sense_base(truth, sc, horizon=horizon)
    future, _ = true_future(truth, horizon)
    scale = truth.pose[:, 2].std()
    for axis in (0, 2, 4):
        ahead = sensed.pose[:, axis] + sensed.rate[:, axis] * DT
        gap = sensed.forecast[:, 0, axis] - ahead
        assert np.sqrt(np.mean(gap**2)) < 0.003 * truth.pose[:, axis].std()
    error = np.sqrt(np.mean((sensed.forecast[:, :, 2] - future[:, :, 2]) ** 2, axis=0)) / scale
    # measured 0.22 / 3.7 / 11 % at 0.01 / 0.05 / 0.1 s on these 10 s; the predictor's own
    # path, unjoined, is 1.4 / 5.8 / 11.7 % over a 30 s episode
    assert error[0] < 0.005 and error[4] < 0.05 and error[9] < 0.15


def test_episode_rows_carry_sensing_imu_and_estimation_errors():
    oracle = episode_row(_scenario("oracle", plant="kinematic", duration=1.0))
    assert oracle["error"] == ""
    assert (oracle["sensing"], oracle["imu"]) == ("oracle", "")
    for name in ("heave_error_rms_m", "surge_error_rms_m", "pitch_error_rms_rad"):
        assert oracle[name] == 0.0
    platform = episode_row(_scenario("platform", plant="kinematic", duration=1.0))
    # brought forward over its 2 ms: microns (the encoders and the rate's noise), not zero
    assert 0.0 < platform["heave_error_rms_m"] < 1e-3
    assert 0.0 < platform["pitch_error_rms_rad"] < 1e-3
    imu = episode_row(_scenario("imu:modern", plant="kinematic", duration=1.0, warmup=5.0))
    assert (imu["sensing"], imu["imu"], imu["error"]) == ("imu:modern", "modern", "")
    assert all(math.isfinite(imu[n]) and imu[n] > 0.0
               for n in ("heave_error_rms_m", "surge_error_rms_m", "pitch_error_rms_rad"))


# ---------------------------------------------------------------------------- grid and sweep
def test_grid_has_a_sensing_axis():
    grid = Grid(methods=("qp-dls",), sea_states=("moderate", "still"), sizes=("nominal",),
                sensings=("imu:modern", "oracle"))
    scenarios = grid.scenarios()
    moving = [s.sensing for s in scenarios if s.sea_state == "moderate"]
    assert sorted(moving) == ["imu:modern", "oracle"]
    # at rest every source reports the neutral pose: only the first is run
    assert [s.sensing for s in scenarios if s.sea_state == "still"] == ["imu:modern"]
    assert Grid(methods=("qp-dls",)).sensings == (DEFAULT_SENSING,)
    with pytest.raises(UnknownChoiceError) as info:
        Grid(methods=("qp-dls",), sensings=("oracle", "gps"))
    assert "gps" in str(info.value) and "platform" in str(info.value)


def synthetic(scenario):
    """Stand-in episode: metrics from the scenario's key, residual heave from its sensing."""
    h = int(hashlib.sha1(scenario.key.encode()).hexdigest()[:8], 16)
    heave = {"imu:legacy": 0.12, "imu:modern": 0.04, "platform": 0.01, "oracle": 0.005}
    return {
        **scenario.as_dict(),
        "rms_error_m": 1e-3 * (1 + h % 10),
        "residual_heave_ratio": heave.get(scenario.sensing, 0.1) * (1 + 0.01 * (h % 5)),
        "violation_steps": 0,
        "solve_us_median": 10.0,
        "solve_us_p99": 20.0,
        "realtime_factor": 100.0,
        "error": "",
    }


class Crash:
    """Runs ``synthetic`` episodes, raising after ``k`` of them (a sweep killed midway)."""

    def __init__(self, k):
        self.k, self.ran = k, []

    def __call__(self, scenario):
        if len(self.ran) == self.k:
            raise KeyboardInterrupt
        self.ran.append(scenario.key)
        return synthetic(scenario)


def test_interrupted_sweep_over_sensing_resumes_without_rerunning(tmp_path):
    scenarios = [_scenario(s, seed=seed) for s in ("imu:legacy", "platform", "oracle")
                 for seed in (0, 1)]
    with pytest.raises(KeyboardInterrupt):
        run_sweep(scenarios, tmp_path, workers=1, progress=False, episode=Crash(4))
    assert len(ResultsStore(tmp_path).done_keys()) == 4
    again = Crash(100)
    report = run_sweep(scenarios, tmp_path, workers=1, progress=False, episode=again)
    assert (report.ran, report.skipped) == (2, 4)
    assert set(again.ran) == {s.key for s in scenarios[4:]}
    rows = read_csv(report.csv_path)
    assert [(r["sensing"], r["imu"]) for r in rows] == [
        (s.sensing, s.imu) for s in scenarios
    ]


def test_episodes_stored_before_the_sensing_axis_are_kept_and_reported(tmp_path):
    sc = _scenario("imu-baseline")
    old = {k: v for k, v in dataclasses.asdict(sc).items() if k != "sensing"}
    old_key = hashlib.sha1(json.dumps(old, sort_keys=True).encode()).hexdigest()[:16]
    ResultsStore(tmp_path).save(old_key, {**old, "rms_error_m": 0.001, "error": ""})
    report = run_sweep([sc], tmp_path, workers=1, progress=False, episode=synthetic)
    assert (report.ran, report.skipped, report.other_stored, report.before_sensing) == (
        1, 0, 1, 1
    )
    assert [r["sensing"] for r in read_csv(report.csv_path)] == ["imu-baseline"]
    line = _store_line(report)
    assert "1 of those stored before the sensing axis" in line and "never reused" in line


# ---------------------------------------------------------------------------- command line
def test_cli_parses_sensing_and_rejects_bad_names(capsys, tmp_path):
    args = _parser().parse_args(["bench", "--sensing", "imu:legacy, platform,oracle,platform"])
    assert args.sensing == ("imu:legacy", "platform", "oracle")
    assert _parser().parse_args(["simulate", "--sensing", "imu:thesis"]).sensing == "imu:thesis"
    assert _parser().parse_args(["simulate"]).sensing == DEFAULT_SENSING
    assert main(["bench", "--sensing", "imu:legacy,gps", "--out", str(tmp_path)]) == 2
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "--sensing" in last and "'gps'" in last and "imu:tactical" in last
    assert main(["simulate", "--sensing", "imu:gold"]) == 2
    assert "imu:gold" in capsys.readouterr().err
    assert main(["bench", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--sensing" in text and all(name in text for name in sensing_names())


def _bench(monkeypatch, tmp_path, sensing):
    """``redundancy bench`` with stand-in episodes and only the sensing figure drawn."""
    import redundancy.bench as bench
    import redundancy.episode as episode
    from redundancy.bench.runner import run_sweep as real

    monkeypatch.setattr(bench, "run_sweep", lambda s, out, **kw: real(s, out, **kw,
                                                                     episode=synthetic))
    monkeypatch.setattr(episode, "run_episode", lambda scenario: scenario)
    for name in ("plot_episode", "plot_error_vs_violations", "plot_latency"):
        monkeypatch.setattr(bench, name, lambda rows, path: None)
    argv = ["bench", "--methods", "qp-dls", "--controllers", "reactive", "--trajectories",
            "hold,circle", "--sizes", "nominal", "--sea-states", "moderate", "--plant",
            "kinematic", "--sensing", sensing, "--workers", "1", "--no-progress", "--out",
            str(tmp_path)]
    return main(argv)


def test_bench_writes_the_sensing_study_when_the_grid_has_several_sources(
    monkeypatch, capsys, tmp_path
):
    assert _bench(monkeypatch, tmp_path / "two", "platform,oracle") == 0
    out = capsys.readouterr().out
    assert "sensing study:" in out
    assert (tmp_path / "two" / "plots" / "sensing.png").stat().st_size > 10_000
    rows = read_csv(tmp_path / "two" / "results.csv")
    assert sorted(r["sensing"] for r in rows) == ["oracle", "oracle", "platform", "platform"]
    assert " sensing " in out.splitlines()[1]  # the summary has a line per sensing
    assert _bench(monkeypatch, tmp_path / "one", "platform") == 0
    assert "sensing study:" not in capsys.readouterr().out
    assert not (tmp_path / "one" / "plots" / "sensing.png").exists()


def test_sensing_study_draws_each_grade_s_causal_bound():
    from matplotlib.collections import LineCollection

    rows = [synthetic(_scenario(s, method=m, controller=c))
            for s in ("oracle", "imu:modern", "platform", "imu:legacy")
            for m, c in (("qp-dls", "reactive"), ("mpc", "mpc"), ("pinv", "reactive"))]
    fig = plot_sensing_study(rows)
    heave_axes = fig.axes[0]
    assert [t.get_text() for t in fig.axes[1].get_xticklabels()] == [
        "imu:legacy", "imu:modern", "platform", "oracle"
    ]
    assert sorted(line.get_label() for line in heave_axes.get_lines()) == ["mpc", "qp-dls"]
    segments = [c for c in heave_axes.collections if isinstance(c, LineCollection)]
    levels = sorted(float(seg[0][0][1]) for c in segments for seg in [c.get_segments()])
    legacy, modern = causal_heave_bound("moderate", "imu:legacy"), causal_heave_bound(
        "moderate", "imu:modern")
    assert levels == pytest.approx([100 * modern, 100 * legacy])
    # the legacy MEMS in the moderate sea: about 10 % (issue 14: 8.75-10.8 %); ten times
    # less accelerometer noise buys about a factor five
    assert 0.08 < legacy < 0.12 and 0.1 * legacy < modern < 0.4 * legacy
    assert math.isnan(causal_heave_bound("moderate", "platform"))


def test_the_predictor_mpc_on_the_motion_reference_unit_does_not_lose_to_a_reactive_method():
    # The MPC plans on the unit's forecast. A forecast that started off the reported
    # estimate (the wave models' own value now) read as a rate of offset / dt at the first
    # node: the MPC then left twice the heave qp-dls left on the same estimate.
    from redundancy.episode import run_episode

    def heave(method, controller):
        scenario = Scenario(
            method=method, controller=controller, plant="kinematic", trajectory="hold",
            sea_state="moderate", sensing="imu:legacy", duration=10.0, settle=3.0,
        )
        return run_episode(scenario).metrics["residual_heave_ratio"]

    mpc, reactive = heave("mpc", "mpc"), heave("qp-dls", "reactive")
    # 17 % against 13.5 % over these 7 s (over 15 s: 10.7 against 10.8 %); 2.8x before
    assert mpc <= 1.5 * reactive


def test_the_mpc_on_platform_sensing_is_not_set_back_by_the_sensor_delay(monkeypatch):
    """Closed loop: bringing the readings forward over their 2 ms keeps the predictor MPC near
    its no-delay figure on the held point (kinematic plant, moderate sea, 10 s).

    Measured 1.06 % residual heave with the readings brought forward, and 1.67 % with them
    passed on as they are (``sensed_now`` made the identity; the forecast is then joined to
    the delayed reading too). The version before ``sensed_now`` joined the forecast to the
    reading brought forward but gave the delayed one as the pose now, and left 3.65 % on the
    20 s episode.
    """
    from redundancy.episode import run_episode
    from redundancy.episode.sensing import platform

    sc = _scenario("platform", controller="mpc", method="mpc", duration=10.0, settle=3.0,
                   warmup=60.0)
    platform._sensed.cache_clear()
    brought_forward = run_episode(sc).metrics["residual_heave_ratio"]
    monkeypatch.setattr(platform, "sensed_now", lambda pose, rate, age, dt: (pose, rate))
    platform._sensed.cache_clear()
    as_read = run_episode(sc).metrics["residual_heave_ratio"]
    platform._sensed.cache_clear()
    assert brought_forward < 0.013
    assert as_read > 1.3 * brought_forward


def test_sensed_now_is_exact_for_motion_quadratic_in_time():
    """Worked by hand: for ``p(t) = a + b t + c t^2`` read ``age`` late with its exact rate,
    the rate's backward difference over the readings' own spacing is ``2 c`` exactly, so
    ``sensed_now`` returns the pose and the rate now, whatever each reading's age."""
    from redundancy.episode.sensing.platform import sensed_now

    dt = 0.01
    t = np.arange(50) * dt
    rng = np.random.default_rng(3)
    a, b, c = rng.normal(size=(3, 6))
    age = 0.001 + 0.004 * rng.uniform(size=t.shape[0])  # 1-5 ms, varying per reading
    age[21] = age[20] + dt  # readings 20 and 21 hold the same tick: no acceleration from them
    seen = t - age
    pose = a + b * seen[:, None] + c * seen[:, None] ** 2
    rate = b + 2.0 * c * seen[:, None]
    now, now_rate = sensed_now(pose, rate, age, dt)
    exact = a + b * t[:, None] + c * t[:, None] ** 2
    exact_rate = b + 2.0 * c * t[:, None]
    exact_from = np.ones(t.shape[0], dtype=bool)
    exact_from[[0, 21]] = False
    np.testing.assert_allclose(now[exact_from], exact[exact_from], rtol=0, atol=1e-13)
    np.testing.assert_allclose(now_rate[exact_from], exact_rate[exact_from], rtol=0, atol=1e-11)
    # the first reading has no previous one, and reading 21 the same tick as reading 20:
    # brought forward with their rates alone
    for k in (0, 21):
        np.testing.assert_allclose(now[k], pose[k] + rate[k] * age[k], rtol=0, atol=1e-15)
