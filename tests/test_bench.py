import hashlib
import math
import os
from pathlib import Path

import numpy as np
import pytest

from redundancy.bench import (
    COLUMNS,
    TIMING_COLUMNS,
    ResultsStore,
    atomic_write_text,
    format_table,
    plot_error_vs_violations,
    plot_latency,
    read_csv,
    run_sweep,
    summarise,
)
from redundancy.bench.runner import episode_row
from redundancy.errors import InvalidInputError, UnknownChoiceError
from redundancy.sim import Scenario

DESIGN_COLUMNS = [
    "method",
    "controller",
    "plant",
    "trajectory",
    "sea_state",
    "seed",
    "rms_error_m",
    "max_error_m",
    "residual_heave_ratio",
    "violation_steps",
    "violation_max",
    "solve_us_median",
    "solve_us_p99",
    "realtime_factor",
]


def _has_resolvers() -> bool:
    try:
        from redundancy.resolvers import available_methods  # noqa: F401
    except ImportError:
        return False
    return True


def synthetic_episode(scenario: Scenario) -> dict:
    """A deterministic stand-in for an episode: metrics derived from the scenario's key."""
    flag = os.environ.get("REDUNDANCY_TEST_FAIL_FLAG")
    if flag and scenario.seed == 5 and Path(flag).exists():
        raise RuntimeError("simulated crash of a worker")
    h = int(hashlib.sha1(scenario.key.encode()).hexdigest()[:8], 16)
    return {
        **scenario.as_dict(),
        "rms_error_m": (h % 1000) * 1e-5,
        "max_error_m": (h % 1000) * 3e-5,
        "residual_heave_ratio": float("nan") if scenario.seed % 2 else 0.1,
        "violation_steps": h % 7,
        "violation_max": (h % 7) * 0.01,
        "solve_us_median": 10.0,
        "solve_us_p99": 20.0,
        "realtime_factor": 100.0,
        "error": "",
    }


class CrashAfter:
    """Runs synthetic episodes and raises after ``k`` of them, like a sweep killed midway."""

    def __init__(self, k: int) -> None:
        self.k = k
        self.calls = 0

    def __call__(self, scenario: Scenario) -> dict:
        if self.calls == self.k:
            raise KeyboardInterrupt
        self.calls += 1
        return synthetic_episode(scenario)


def _scenarios(n=12):
    trajectories = ["circle", "square", "hold"]
    return [
        Scenario(method="pinv", trajectory=trajectories[i % 3], sea_state="still", seed=i)
        for i in range(n)
    ]


def _table(path):
    rows = read_csv(path)
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def test_results_csv_has_the_design_columns(tmp_path):
    report = run_sweep(
        _scenarios(3), tmp_path, workers=1, progress=False, episode=synthetic_episode
    )
    header = Path(report.csv_path).read_text().splitlines()[0].split(",")
    assert header == list(COLUMNS)
    assert set(DESIGN_COLUMNS) <= set(header)
    assert len(read_csv(report.csv_path)) == 3
    assert report.ran == 3 and report.skipped == 0


def test_resume_after_an_interrupted_sweep(tmp_path):
    scenarios = _scenarios(12)
    full = run_sweep(
        scenarios, tmp_path / "full", workers=1, progress=False, episode=synthetic_episode
    )
    crash = CrashAfter(5)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(scenarios, tmp_path / "cut", workers=1, progress=False, episode=crash)
    # every finished episode was kept, and results.csv shows exactly those
    assert len(ResultsStore(tmp_path / "cut").done_keys()) == 5
    assert len(read_csv(tmp_path / "cut" / "results.csv")) == 5
    again = CrashAfter(100)
    resumed = run_sweep(scenarios, tmp_path / "cut", workers=1, progress=False, episode=again)
    assert again.calls == 7 and resumed.skipped == 5 and resumed.ran == 7
    table = _table(resumed.csv_path)
    assert table == _table(full.csv_path)
    keys = [(r["trajectory"], r["seed"]) for r in table]
    assert len(keys) == len(set(keys)) == 12
    # a third run has nothing left to do
    third = run_sweep(scenarios, tmp_path / "cut", workers=1, progress=False, episode=again)
    assert third.ran == 0 and again.calls == 7


def test_resume_after_a_worker_crash_in_the_process_pool(tmp_path, monkeypatch):
    flag = tmp_path / "fail"
    flag.write_text("1")
    monkeypatch.setenv("REDUNDANCY_TEST_FAIL_FLAG", str(flag))
    scenarios = _scenarios(10)
    with pytest.raises(RuntimeError, match="simulated crash"):
        run_sweep(scenarios, tmp_path / "out", workers=2, progress=False, episode=synthetic_episode)
    kept = ResultsStore(tmp_path / "out").done_keys()
    assert scenarios[5].key not in kept
    flag.unlink()
    report = run_sweep(
        scenarios, tmp_path / "out", workers=2, progress=False, episode=synthetic_episode
    )
    assert report.skipped == len(kept) and report.ran == 10 - len(kept)
    reference = run_sweep(
        scenarios, tmp_path / "ref", workers=1, progress=False, episode=synthetic_episode
    )
    assert _table(report.csv_path) == _table(reference.csv_path)


def test_atomic_write_leaves_old_file_or_new_file(tmp_path, monkeypatch):
    target = tmp_path / "x.json"
    atomic_write_text(target, "old")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        atomic_write_text(target, "new")
    assert target.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.json"]  # no stray temp file


def test_store_keeps_one_file_per_episode(tmp_path):
    store = ResultsStore(tmp_path)
    sc = _scenarios(1)[0]
    store.save(sc.key, synthetic_episode(sc))
    store.save(sc.key, synthetic_episode(sc))
    assert store.done_keys() == {sc.key}
    row = store.load(sc.key)
    assert row["residual_heave_ratio"] == 0.1 and row["key"] == sc.key


def test_dask_and_local_agree_on_synthetic_episodes(tmp_path):
    pytest.importorskip("distributed")
    scenarios = _scenarios(6)
    local = run_sweep(
        scenarios, tmp_path / "local", workers=2, progress=False, episode=synthetic_episode
    )
    dask = run_sweep(
        scenarios,
        tmp_path / "dask",
        executor="dask",
        workers=2,
        processes=False,
        progress=False,
        episode=synthetic_episode,
    )
    assert _table(local.csv_path) == _table(dask.csv_path)


@pytest.mark.skipif(not _has_resolvers(), reason="redundancy.resolvers not available")
def test_dask_and_local_agree_on_real_episodes(tmp_path):
    scenarios = [
        Scenario(
            method=m, trajectory=t, size="stretched", sea_state="still", duration=3.0, settle=1.0
        )
        for m in ("pinv", "qp-dls")
        for t in ("circle", "line-vertical")
    ]
    local = run_sweep(scenarios, tmp_path / "local", workers=2, progress=False)
    dask = run_sweep(
        scenarios, tmp_path / "dask", executor="dask", workers=2, processes=False, progress=False
    )
    assert _table(local.csv_path) == _table(dask.csv_path)
    assert all(r["error"] == "" for r in read_csv(local.csv_path))


def test_bad_executor_and_options(tmp_path):
    with pytest.raises(UnknownChoiceError, match="dask, local"):
        run_sweep(_scenarios(1), tmp_path, executor="slurm", episode=synthetic_episode)
    with pytest.raises(InvalidInputError, match="scheduler"):
        run_sweep(_scenarios(1), tmp_path, scheduler="tcp://x:1", episode=synthetic_episode)
    with pytest.raises(InvalidInputError, match="twice"):
        run_sweep(_scenarios(1) * 2, tmp_path, episode=synthetic_episode)
    with pytest.raises(InvalidInputError, match="workers"):
        run_sweep(_scenarios(1), tmp_path, workers=0, episode=synthetic_episode)


def test_failed_episode_yields_a_row_with_the_error(tmp_path):
    # An unknown sea state makes the episode itself fail; the sweep records it and goes on.
    pytest.importorskip("redundancy.motion")
    row = episode_row(Scenario(method="pinv", sea_state="hurricane", duration=1.0, settle=0.5))
    assert "UnknownChoiceError" in row["error"] and math.isnan(row["rms_error_m"])


def test_summary_and_plots(tmp_path):
    rows = [synthetic_episode(s) for s in _scenarios(9)]
    rows += [dict(r, method="dls") for r in rows]
    table = summarise(rows)
    assert [(t["controller"], t["method"], t["plant"]) for t in table] == [
        ("reactive", "dls", "kinematic"),
        ("reactive", "pinv", "kinematic"),
    ]
    expected = 1e3 * np.mean([r["rms_error_m"] for r in rows[:9]])
    assert table[1]["rms_error_mm"] == pytest.approx(expected)
    assert table[1]["residual_heave_pct"] == pytest.approx(10.0)  # nan rows are left out
    n = 20.0 / 0.01
    assert table[1]["violation_pct"] == pytest.approx(
        100 * np.mean([r["violation_steps"] / n for r in rows[:9]])
    )
    text = format_table(table, legend=False)
    assert "rms err [mm]" in text.splitlines()[0] and len(text.splitlines()) == 4
    plot_error_vs_violations(rows, tmp_path / "headline.png")
    plot_latency(rows, tmp_path / "latency.png")
    assert (tmp_path / "headline.png").stat().st_size > 10_000
    assert (tmp_path / "latency.png").stat().st_size > 5_000


@pytest.mark.skipif(not _has_resolvers(), reason="redundancy.resolvers not available")
def test_grid_expansion_rules():
    from redundancy.bench import Grid, available_peers

    grid = Grid(
        methods=("pinv", "qp-dls", *available_peers()),
        controllers=("reactive", "mpc", "mpc-nopred", "mpc-oracle"),
        plants=("kinematic", "hydraulic"),
        trajectories=("circle", "hold"),
        sea_states=("moderate", "still"),
        seeds=2,
    )
    scenarios = grid.scenarios()
    assert len({s.key for s in scenarios}) == len(scenarios)
    # peers only in kinematic episodes; in a still sea only the predictor MPC runs
    assert not [s for s in scenarios if s.method == "pink" and s.plant == "hydraulic"]
    assert not [s for s in scenarios if s.sea_state == "still" and s.controller in
                ("mpc-nopred", "mpc-oracle")]
    n_peer = len(available_peers())
    per_cell = {"moderate": (2 + 3) * 2 + n_peer, "still": (2 + 1) * 2 + n_peer}
    # cells: 2 paths x 2 sizes x 2 seeds; the per_cell counts both plants (peers: kinematic)
    assert len(scenarios) == 2 * 2 * 2 * (per_cell["moderate"] + per_cell["still"])
    assert {s.seed for s in scenarios} == {0, 1}


@pytest.mark.skipif(not _has_resolvers(), reason="redundancy.resolvers not available")
@pytest.mark.parametrize(
    "field, value, words",
    [
        ("methods", ("pinv", "magic"), ["magic", "qp-dls"]),
        ("controllers", ("lqr",), ["lqr", "mpc-oracle"]),
        ("plants", ("pneumatic",), ["hydraulic, kinematic"]),
        ("trajectories", ("zigzag",), ["square-corners"]),
        ("sizes", ("huge",), ["nominal, stretched"]),
        ("sea_states", ("hurricane",), ["calm", "still"]),
    ],
)
def test_grid_rejects_bad_names_listing_choices(field, value, words):
    from redundancy.bench import Grid

    with pytest.raises(UnknownChoiceError) as info:
        Grid(**{"methods": ("pinv",), field: value})
    for word in words:
        assert word in str(info.value)


@pytest.mark.skipif(not _has_resolvers(), reason="redundancy.resolvers not available")
def test_embedded_grids():
    from redundancy.bench import default_grid, quick_grid

    default = default_grid()
    assert set(default.sizes) == {"nominal", "stretched"}
    assert {"circle", "square", "line-vertical", "hold"} <= set(default.trajectories)
    assert "still" in default.sea_states and len(default.sea_states) >= 2
    assert len(quick_grid().scenarios()) < len(default.scenarios())
    assert quick_grid(seeds=2).seeds == 2


def test_summary_columns_say_their_units_and_meaning():
    rows = [synthetic_episode(s) for s in _scenarios(3)]
    text = format_table(summarise(rows))
    head = text.splitlines()[0]
    for label in ("rms err [mm]", "max err [mm]", "resid. heave [%]", "over limit [% steps]",
                  "worst excess [frac of range]", "call median [us]", "call p99 [us]"):
        assert label in head
    legend = text[text.index("columns:"):]
    assert "mean of per-episode maxima" in legend
    assert "fraction of that limit's range" in legend


def test_progress_counts_resumed_episodes_at_once_and_times_only_new_ones(tmp_path, monkeypatch):
    bars = []

    class Bar:
        """Stands in for tqdm: records where the count starts and how it advances."""

        def __init__(self, total, initial=0, **options):
            self.total, self.initial, self.n, self.updates = total, initial, initial, []
            bars.append(self)

        def update(self, k=1):
            self.updates.append(k)
            self.n += k

        def close(self):
            pass

    monkeypatch.setattr("tqdm.tqdm", Bar)
    scenarios = _scenarios(6)
    run_sweep(scenarios[:4], tmp_path, workers=1, progress=True, episode=synthetic_episode)
    report = run_sweep(scenarios, tmp_path, workers=1, progress=True, episode=synthetic_episode)
    bar = bars[-1]
    # tqdm's rate (hence its ETA) counts from ``initial``: only the two new episodes
    assert (bar.total, bar.initial, bar.updates, bar.n) == (6, 4, [1, 1], 6)
    assert report.skipped == 4 and report.ran == 2 and report.other_stored == 0


def test_real_progress_bar_rate_excludes_resumed_episodes():
    from redundancy.bench.runner import _progress

    bar = _progress(10, 8, True)
    try:
        assert bar.n == 8 and bar.format_dict["initial"] == 8
    finally:
        bar.close()


def _row(controller, method, rms_mm, seed=0, trajectory="circle", error=""):
    return {
        "controller": controller, "method": method, "plant": "hydraulic",
        "trajectory": trajectory, "size": "stretched", "sea_state": "moderate", "seed": seed,
        "sensing": "imu-baseline", "rms_error_m": rms_mm / 1e3, "error": error,
    }


def test_the_tracking_check_flags_what_lags_the_best_reactive_method_on_its_own_scenario():
    from redundancy.bench.summary import format_lagging, lagging

    rows = [
        _row("reactive", "qp-dls", 5.0),
        _row("reactive", "pinv", 1.0),  # keeps no limits: not the reference
        _row("mpc", "mpc", 19.9),  # under 2 x 5 + 10
        _row("mpc", "mpc-nopred", 20.1),  # over
        _row("reactive", "qp-dls", 40.0, seed=1),  # another scenario: its own best
        _row("mpc", "mpc", 80.0, seed=1),  # under 2 x 40 + 10
        _row("mpc", "mpc", 500.0, trajectory="square"),  # no reactive row: not judged
        _row("reactive", "dls", 30.0, trajectory="line"),  # no QP row: all reactive ones
        _row("reactive", "pinv", 2.0, trajectory="line"),
        _row("mpc", "mpc-oracle", 900.0, error="boom"),  # failed: left out
    ]
    lags = lagging(rows)
    assert [(lag["method"], lag["trajectory"]) for lag in lags] == [
        ("dls", "line"), ("mpc-nopred", "circle")
    ]  # worst ratio first: 30 / 2, then 20.1 / 5
    lag = lags[1]
    assert lag["best_method"] == "qp-dls" and abs(lag["best_mm"] - 5.0) < 1e-9
    assert "2 episodes over 2x the best reactive QP method" in format_lagging(lags)
    assert format_lagging([]).startswith("tracking check: no episode over")


def test_a_sweep_skips_the_precompile_once_the_kernels_are_marked_ready(tmp_path, monkeypatch):
    import redundancy.bench.runner as runner
    from redundancy._jit import COMPILED, kernel_cache_dir
    from redundancy.bench import Grid
    from redundancy.precompile import precompile, precompiled

    precompile()  # the session has compiled them (conftest): this only leaves the marker
    assert precompiled()
    if COMPILED:
        assert (kernel_cache_dir() / "precompiled").is_file()
    calls = []
    monkeypatch.setattr(runner, "precompile", lambda: calls.append(1))
    grid = Grid(methods=("pinv",), trajectories=("hold",), sizes=("nominal",), duration=0.2,
                settle=0.1, sea_states=("still",), seeds=2)
    run_sweep(grid.scenarios(), tmp_path / "ready", workers=2, progress=False)
    assert calls == []
    monkeypatch.setattr(runner, "precompiled", lambda: False)  # a cache without the marker
    run_sweep(grid.scenarios(), tmp_path / "cold", workers=2, progress=False)
    assert calls == [1]
