import json
import math
import os
import re
import stat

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
        (["simulate", "--plant", "pneumatic"], ["pneumatic", "hydraulic", "kinematic"]),
        (["simulate", "--controller", "lqr"], ["lqr", "mpc-nopred", "reactive"]),
        (["simulate", "--size", "huge"], ["huge", "nominal", "stretched"]),
        (["simulate", "--method", "magic"], ["magic", "qp-dls", "pinv"]),
        (["simulate", "--sea-state", "hurricane"], ["hurricane", "moderate", "still"]),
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
        (["--executor", "slurm"], ["slurm", "dask", "local"]),
        (["--seeds", "0"], ["seeds", "positive integer"]),
        (["--plant", "kinematic,pneumatic"], ["pneumatic", "hydraulic"]),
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


@pytest.mark.slow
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
    assert "timing: quick grid 4 episodes in" in out and "target <= 60 s" in out
    assert "rms err [mm]" in out and "load average" in out
    for name in ("error_vs_violations.png", "latency.png", "episode.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 10_000
    assert (tmp_path / "summary.csv").exists()
    # a rerun resumes: nothing left to run, same rows
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "quick grid 0 episodes" in out and "4 of this grid already stored, reused" in out
    again = read_csv(tmp_path / "results.csv")
    assert [r["rms_error_m"] for r in again] == [r["rms_error_m"] for r in rows]
    assert all(math.isfinite(float(r["rms_error_m"])) for r in rows)


# ---------------------------------------------------------------------------- as users expect
TINY = ["--duration", "0.5", "--settle", "0.1"]
TINY_GRID = [
    "--methods", "pinv", "--controllers", "reactive", "--plant", "kinematic",
    "--trajectories", "hold", "--sizes", "nominal", "--sea-states", "still", *TINY,
    "--workers", "1", "--no-progress",
]


def test_version_and_python_dash_m(capsys):
    import subprocess
    import sys

    import redundancy

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"redundancy {redundancy.__version__}"
    done = subprocess.run(
        [sys.executable, "-m", "redundancy", "--version"], capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout.strip() == f"redundancy {redundancy.__version__}"


@pytest.mark.parametrize(
    "command, options",
    [
        ("simulate", ["--trajectory", "--size", "--sea-state", "--plant", "--controller",
                      "--method", "--seed", "--duration", "--settle", "--gain", "--warmup",
                      "--plot", "--json"]),
        ("bench", ["--quick", "--methods", "--controllers", "--trajectories", "--sizes",
                   "--sea-states", "--plant", "--seeds", "--duration", "--settle", "--out",
                   "--executor", "--scheduler", "--workers", "--no-plots", "--no-progress"]),
    ],
)
def test_every_option_has_help_and_its_choices(command, options, capsys):
    from redundancy.bench import available_methods
    from redundancy.episode import CONTROLLERS

    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for option in options:
        assert option in text
    for name in (*available_methods(), *CONTROLLERS, "hydraulic", "line-vertical", "still"):
        assert name in text
    # every option line carries a help text (argparse prints the option alone otherwise)
    from redundancy.cli import _parser

    sub = next(a for a in _parser()._actions if a.dest == "command").choices[command]
    assert all(action.help for action in sub._actions)


@pytest.mark.parametrize("value", ["0", "-1", "two", "1.5"])
def test_workers_must_be_a_positive_integer(value, capsys, tmp_path):
    assert main(["bench", *TINY_GRID[:-3], "--out", str(tmp_path), "--workers", value]) == 2
    err = capsys.readouterr().err
    assert "--workers" in err and "positive integer" in err and repr(value) in err


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["simulate", "--duration", "long"], "positive number"),
        (["simulate", "--duration", "nan"], "positive number"),
        (["simulate", "--settle", "-1"], "non-negative number"),
        (["simulate", "--seed", "1.5"], "non-negative integer"),
        (["bench", "--seeds", "three"], "positive integer"),
        (["bench", "--duration", "inf"], "positive number"),
    ],
)
def test_numbers_given_as_other_text_name_the_expected_type(argv, expected, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("redundancy")


def _one_line_error(capsys, path):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and "Traceback" not in err
    return err


def test_out_that_is_a_file_is_rejected_before_any_work(capsys, tmp_path):
    target = tmp_path / "results.txt"
    target.write_text("not a directory")
    assert main(["bench", *TINY_GRID, "--out", str(target)]) == 2
    assert "not a directory" in _one_line_error(capsys, target)


def test_out_under_a_missing_root_is_rejected(capsys, tmp_path):
    target = tmp_path / "missing" / "deeper" / "out"
    assert main(["bench", *TINY_GRID, "--out", str(target)]) == 2
    assert "does not exist" in _one_line_error(capsys, target)
    assert not (tmp_path / "missing").exists()


def test_unwritable_out_is_rejected(capsys, tmp_path, monkeypatch):
    # Permission bits do not stop root, so the check probes by creating a file; make that fail.
    import tempfile

    from redundancy.bench import outputs

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(outputs.tempfile, "mkstemp", refuse)
    assert main(["bench", *TINY_GRID, "--out", str(tmp_path)]) == 2
    assert "Permission denied" in _one_line_error(capsys, tmp_path)
    monkeypatch.setattr(outputs.tempfile, "mkstemp", tempfile.mkstemp)


@pytest.mark.parametrize(
    "name, words", [("episode.jpgx", [".jpgx", ".png"]), ("missing/episode.png", ["missing"])]
)
def test_bad_plot_files_are_rejected_before_the_episode(name, words, capsys, tmp_path):
    target = tmp_path / name
    assert main(["simulate", "--sea-state", "still", *TINY, "--plot", str(target)]) == 2
    err = _one_line_error(capsys, target)
    assert all(w in err for w in words)
    assert capsys.readouterr().out == ""  # nothing ran


@pytest.mark.slow
@needs_resolvers
def test_plot_without_extension_says_the_file_written_and_overwriting(capsys, tmp_path):
    argv = ["simulate", "--sea-state", "still", "--trajectory", "hold", *TINY]
    assert main([*argv, "--plot", str(tmp_path / "myplot")]) == 0
    out = capsys.readouterr().out
    assert f"plot: {tmp_path / 'myplot.png'}\n" in out
    assert (tmp_path / "myplot.png").exists() and not (tmp_path / "myplot").exists()
    assert main([*argv, "--plot", str(tmp_path / "myplot")]) == 0
    assert "overwrote the existing file" in capsys.readouterr().out


@needs_resolvers
def test_outputs_respect_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        assert main(["bench", *TINY_GRID, "--out", str(tmp_path), "--no-plots"]) == 0
    finally:
        os.umask(old)
    for path in [tmp_path / "results.csv", tmp_path / "summary.csv", tmp_path / "summary.txt",
                 *(tmp_path / "episodes").glob("*.json")]:
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path


@needs_resolvers
def test_another_grid_into_the_same_out_keeps_and_says_what_it_kept(capsys, tmp_path):
    first = ["bench", *TINY_GRID, "--out", str(tmp_path), "--no-plots"]
    assert main(first) == 0
    capsys.readouterr()
    second = [*first]
    second[second.index("pinv")] = "pinv,qp-dls"
    assert main(second) == 0
    out = capsys.readouterr().out
    rows = read_csv(tmp_path / "results.csv")
    assert sorted(r["method"] for r in rows) == ["pinv", "qp-dls"]
    assert "1 episodes added; 1 of this grid already stored, reused" in out
    third = [*first]
    third[third.index("pinv")] = "dls"
    assert main(third) == 0
    out = capsys.readouterr().out
    assert [r["method"] for r in read_csv(tmp_path / "results.csv")] == ["dls"]
    assert "2 from other grids kept (in episodes/, not in results.csv)" in out
    assert len(list((tmp_path / "episodes").glob("*.json"))) == 3


@needs_resolvers
def test_simulate_prints_excursions_in_physical_units(capsys):
    argv = ["simulate", "--sea-state", "still", "--trajectory", "circle", "--size",
            "stretched", "--method", "pinv", "--duration", "6", "--settle", "1"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    machine = out[out.index("machine:"):out.index("commands:")]
    assert re.search(r"(theta\d|delta|stroke of cylinder\d): [\d.e-]+ (rad|m) past its limit "
                     r"\([\d.]+ % of its range\), \d+ steps", machine)
    assert "of range)" not in out  # the bare fraction is gone
