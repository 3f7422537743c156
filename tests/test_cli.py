import json
import math

import pytest

from redundancy.bench import read_csv
from redundancy.cli import main


def _has_resolvers() -> bool:
    try:
        from redundancy.resolvers import available_methods  # noqa: F401
    except ImportError:
        return False
    return True


needs_resolvers = pytest.mark.skipif(not _has_resolvers(), reason="redundancy.resolvers missing")


def test_methods_lists_everything(capsys):
    assert main(["methods"]) == 0
    out = capsys.readouterr().out
    for word in (
        "controllers:",
        "reactive",
        "mpc-oracle",
        "trajectories:",
        "square-corners",
        "plants:",
        "hydraulic",
        "sizes:",
        "stretched",
    ):
        assert word in out
    if _has_resolvers():
        from redundancy.resolvers import available_methods

        assert all(m in out for m in available_methods())


@needs_resolvers
def test_simulate_json_is_the_last_line(capsys, tmp_path):
    png = tmp_path / "episode.png"
    rc = main(
        [
            "simulate",
            "--trajectory",
            "circle",
            "--sea-state",
            "still",
            "--method",
            "qp-dls",
            "--duration",
            "3",
            "--settle",
            "1",
            "--json",
            "--plot",
            str(png),
        ]
    )
    assert rc == 0
    lines = capsys.readouterr().out.strip().splitlines()
    data = json.loads(lines[-1])
    for name in (
        "rms_error_m",
        "max_error_m",
        "residual_heave_ratio",
        "violation_steps",
        "violation_max",
        "solve_us_median",
        "solve_us_p99",
        "realtime_factor",
    ):
        assert name in data
    assert data["method"] == "qp-dls" and data["residual_heave_ratio"] is None
    assert 0 <= data["rms_error_m"] < 0.01
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "argv, words",
    [
        (["simulate", "--trajectory", "zigzag"], ["zigzag", "circle", "line-horizontal"]),
        (["simulate", "--plant", "pneumatic"], ["pneumatic", "hydraulic, kinematic"]),
        (["simulate", "--controller", "lqr"], ["lqr", "mpc-nopred", "reactive"]),
        (["simulate", "--size", "huge"], ["huge", "nominal, stretched"]),
    ],
)
def test_bad_names_are_listed_with_choices(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    for word in words:
        assert word in err


@needs_resolvers
@pytest.mark.parametrize(
    "argv, words",
    [
        (["--methods", "pinv,magic"], ["magic", "qp-dls", "pinv"]),
        (["--sea-states", "hurricane"], ["hurricane", "moderate", "still"]),
        (["--trajectories", "circle,zigzag"], ["zigzag", "square"]),
        (["--executor", "slurm"], ["slurm", "dask, local"]),
        (["--seeds", "0"], ["seeds"]),
    ],
)
def test_bench_rejects_bad_names(argv, words, capsys, tmp_path):
    assert main(["bench", "--quick", "--no-progress", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    for word in words:
        assert word in err


def test_unknown_option_is_a_usage_error(capsys):
    assert main(["bench", "--colour", "red"]) == 2
    assert "unrecognized arguments" in capsys.readouterr().err


@needs_resolvers
def test_small_bench_writes_table_summary_and_plots(capsys, tmp_path):
    argv = [
        "bench",
        "--quick",
        "--no-progress",
        "--out",
        str(tmp_path),
        "--methods",
        "pinv,qp-dls",
        "--trajectories",
        "circle",
        "--sea-states",
        "still",
        "--sizes",
        "nominal,stretched",
        "--duration",
        "3",
        "--settle",
        "1",
        "--workers",
        "1",
        "--plant",
        "kinematic",
        "--controllers",
        "reactive",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    rows = read_csv(tmp_path / "results.csv")
    assert len(rows) == 4  # 2 methods x 2 sizes
    assert {r["method"] for r in rows} == {"pinv", "qp-dls"}
    assert "timing: quick grid 4 episodes in" in out and "target < 60 s" in out
    assert "rms_error_mm" in out
    for name in ("error_vs_violations.png", "latency.png", "episode.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 10_000
    assert (tmp_path / "summary.csv").exists()
    # a rerun resumes: nothing left to run, same rows
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "quick grid 0 episodes" in out and "4 resumed from disk" in out
    again = read_csv(tmp_path / "results.csv")
    assert [r["rms_error_m"] for r in again] == [r["rms_error_m"] for r in rows]
    assert all(math.isfinite(float(r["rms_error_m"])) for r in rows)
