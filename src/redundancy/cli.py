r"""The ``redundancy`` command: list methods, run one episode, run a benchmark sweep.

::

    redundancy methods
    redundancy simulate --trajectory circle --sea-state moderate --plant hydraulic \
        --controller mpc --sensing platform --plot out.png --json
    redundancy bench [--quick] [--methods ...] [--controllers reactive,mpc] [--trajectories ...]
        [--sizes nominal,stretched] [--sea-states ...] [--plant kinematic,hydraulic] [--seeds N]
        [--sensing imu:legacy,imu:modern,platform,oracle]
        [--out DIR] [--executor local|dask] [--scheduler ADDR] [--workers N]
    redundancy --version          # also: python -m redundancy ...

``bench`` with no options runs the embedded default grid (:func:`redundancy.bench.default_grid`);
``--quick`` a small one that finishes in well under a minute. A grid of more than one sensing
source also gets the sensing study figure (:mod:`redundancy.bench.sensing_plot`). Every option
lists its choices in ``--help``. Output paths are checked before any work starts. Exit status:
0 on success, 2 for bad arguments or unusable output paths (one line naming the problem, and for
names the valid choices), 1 for other errors, 130 when interrupted.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import textwrap
import time as _time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from . import __version__
from .errors import RedundancyError

if TYPE_CHECKING:
    from .bench.runner import SweepReport
    from .episode import Scenario

__all__ = ["main"]

QUICK_TARGET_S = 60.0
"""Wall-time target of ``bench --quick`` on this project's 2-core machine [s]."""
DEFAULT_TARGET_S = 300.0
"""Wall-time target of the default grid on this project's 2-core machine [s]."""


class _UsageError(Exception):
    """A bad argument found after parsing (reported as a usage error, exit status 2)."""


# ---------------------------------------------------------------------------- option types
def _number(kind: type, *, positive: bool = False, nonnegative: bool = False) -> Callable:
    """An argparse type: a finite number of ``kind``, optionally > 0 or >= 0."""
    what = "integer" if kind is int else "number"
    if positive:
        what = f"positive {what}"
    elif nonnegative:
        what = f"non-negative {what}"

    def convert(text: str) -> int | float:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a {what}, got {text!r}") from None
        bad = not math.isfinite(value) or (positive and value <= 0) or (nonnegative and value < 0)
        if bad:
            raise argparse.ArgumentTypeError(f"expected a {what}, got {text!r}")
        return value

    convert.__name__ = what  # argparse names the type in its messages
    return convert


def _names(kind: str, choices: Sequence[str]) -> Callable[[str], tuple[str, ...]]:
    """An argparse type: a comma-separated list of names from ``choices``."""

    def convert(text: str) -> tuple[str, ...]:
        names = tuple(part.strip() for part in text.split(",") if part.strip())
        if not names:
            raise argparse.ArgumentTypeError(
                f"needs at least one {kind}; choose from {', '.join(choices)}"
            )
        unknown = [n for n in names if n not in choices]
        if unknown:
            raise argparse.ArgumentTypeError(
                f"unknown {kind} {', '.join(map(repr, unknown))}; "
                f"choose from {', '.join(choices)}"
            )
        return tuple(dict.fromkeys(names))

    convert.__name__ = f"{kind} list"
    return convert


def _faults(text: str) -> str:
    """An argparse type: fault specs (:mod:`redundancy.faults.spec`), checked, as given."""
    from .errors import InvalidInputError
    from .faults import format_faults, parse_faults

    try:
        return format_faults(parse_faults(text))
    except InvalidInputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


_FAULTS_HELP = (
    "faults to inject, comma-separated KIND[:SIZE][/TARGET]@ONSET[+DURATION], e.g. "
    "imu-dropout@10+2,supply-drop:0.5@10+5 (see redundancy.faults.spec for the kinds)"
)


def _listing(choices: Sequence[str]) -> str:
    return ", ".join(choices)


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows defaults, and never breaks a name such as ``qp-condition`` at its hyphen."""

    def _split_lines(self, text: str, width: int) -> list[str]:
        return textwrap.wrap(
            " ".join(text.split()), width, break_on_hyphens=False, break_long_words=False
        )


# ---------------------------------------------------------------------------- parser
def _parser() -> argparse.ArgumentParser:
    from .bench import available_methods, available_sea_states
    from .bench.runner import EXECUTORS
    from .episode import CONTROLLERS, DEFAULT_SENSING, PLANTS, sensing_names
    from .trajectories import SIZES, available_trajectories

    methods = available_methods()
    sensings = sensing_names()
    sensing_help = (
        "what the controller knows of the base motion: imu:GRADE an IMU of that grade through "
        "the motion reference unit, imu-baseline the earlier IMU chain, platform the "
        "platform's leg encoders, oracle the true motion"
    )
    seas = available_sea_states()
    paths = available_trajectories()
    parser = argparse.ArgumentParser(
        prog="redundancy",
        description="Redundancy resolution benchmarks for a heave-compensating hydraulic arm.",
        epilog="Run 'redundancy COMMAND --help' for a command's options.",
    )
    parser.add_argument("--version", action="version", version=f"redundancy {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sub.add_parser(
        "methods",
        help="list the resolution methods, controllers, scenarios and QP backends",
        description="List what this installation provides.",
    )

    sim = sub.add_parser(
        "simulate",
        help="run one closed-loop episode",
        description="Run one closed-loop episode and print its metrics.",
        formatter_class=_HelpFormatter,
    )
    sim.add_argument("--trajectory", default="circle", choices=paths, help="tool path")
    sim.add_argument(
        "--size", default="nominal", choices=SIZES, help="path size (stretched reaches limits)"
    )
    sim.add_argument("--sea-state", default="moderate", choices=seas, help="lab-scale sea state")
    sim.add_argument("--plant", default="kinematic", choices=PLANTS, help="plant model")
    sim.add_argument(
        "--controller", default="reactive", choices=CONTROLLERS, help="controller family"
    )
    sim.add_argument(
        "--method", default="qp-dls", choices=methods, help="resolver of the reactive controller"
    )
    sim.add_argument(
        "--sensing", default=DEFAULT_SENSING, choices=sensings, help=sensing_help
    )
    sim.add_argument(
        "--seed", type=_number(int, nonnegative=True), default=0, help="wave and sensor seed"
    )
    sim.add_argument(
        "--duration", type=_number(float, positive=True), default=20.0, help="episode length [s]"
    )
    sim.add_argument(
        "--settle",
        type=_number(float, nonnegative=True),
        default=5.0,
        help="errors are measured after this time [s]",
    )
    sim.add_argument(
        "--gain",
        type=_number(float, nonnegative=True),
        default=5.0,
        help="task-space gain of the reactive controller [1/s]",
    )
    sim.add_argument(
        "--warmup",
        type=_number(float, nonnegative=True),
        default=180.0,
        help="platform motion the estimators see before the episode [s]",
    )
    sim.add_argument(
        "--limits",
        choices=("auto", "plant", "standard"),
        default="auto",
        help="limit set: plant-aware limits and command guard (auto: on the hydraulic plant) "
        "or the kinematic loop's alone",
    )
    sim.add_argument("--faults", type=_faults, default="", metavar="SPEC", help=_FAULTS_HELP)
    sim.add_argument(
        "--plot",
        metavar="FILE",
        help="save the episode's time series (format from the extension; none: .png)",
    )
    sim.add_argument(
        "--json", action="store_true", help="print the metrics as one JSON object on the last line"
    )

    bench = sub.add_parser(
        "bench",
        help="run a benchmark sweep",
        description=(
            "Run a grid of episodes (resumable: finished episodes are kept in --out). "
            "Lists are comma-separated; an option not given takes the grid's value."
        ),
        formatter_class=_HelpFormatter,
    )
    bench.add_argument("--quick", action="store_true", help="a small grid (< 1 min)")
    bench.add_argument(
        "--methods", type=_names("method", methods), help=f"from: {_listing(methods)}"
    )
    bench.add_argument(
        "--controllers",
        type=_names("controller", CONTROLLERS),
        help=f"from: {_listing(CONTROLLERS)}",
    )
    bench.add_argument(
        "--trajectories", type=_names("trajectory", paths), help=f"from: {_listing(paths)}"
    )
    bench.add_argument("--sizes", type=_names("size", SIZES), help=f"from: {_listing(SIZES)}")
    bench.add_argument(
        "--sea-states", type=_names("sea state", seas), help=f"from: {_listing(seas)}"
    )
    bench.add_argument(
        "--plant",
        "--plants",
        dest="plants",
        type=_names("plant", PLANTS),
        help=f"from: {_listing(PLANTS)}",
    )
    bench.add_argument(
        "--sensing",
        type=_names("sensing", sensings),
        help=f"{sensing_help} (default {DEFAULT_SENSING}); from: {_listing(sensings)}",
    )
    bench.add_argument(
        "--seeds", type=_number(int, positive=True), help="number of seeds (0, 1, ..., N - 1)"
    )
    bench.add_argument("--duration", type=_number(float, positive=True), help="episode length [s]")
    bench.add_argument(
        "--settle", type=_number(float, nonnegative=True), help="settling time [s]"
    )
    bench.add_argument(
        "--faults",
        type=_faults,
        metavar="SPEC",
        help=_FAULTS_HELP + "; applied to every episode the faults fit",
    )
    bench.add_argument(
        "--out",
        default="bench-results",
        metavar="DIR",
        help="output directory; episodes already there are kept and reused",
    )
    bench.add_argument(
        "--executor", default="local", choices=EXECUTORS, help="where the episodes run"
    )
    bench.add_argument(
        "--scheduler", metavar="ADDR", help="address of a Dask scheduler (default: local cluster)"
    )
    bench.add_argument(
        "--workers",
        type=_number(int, positive=True),
        help="parallel workers (default: the CPU count)",
    )
    bench.add_argument("--no-plots", action="store_true", help="skip the figures")
    bench.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return parser


# ---------------------------------------------------------------------------- commands
def _methods() -> int:
    from .bench import available_peers
    from .episode import CONTROLLERS, PLANTS, sensing_names
    from .motion import SEA_STATES
    from .resolvers import available_backends, available_methods
    from .trajectories import SIZES, available_trajectories

    lines = [
        "methods:      " + ", ".join(available_methods()),
        "backends:     " + ", ".join(available_backends()),
        "peers:        " + (", ".join(available_peers()) or "none (install redundancy[pink])"),
        "controllers:  " + ", ".join(CONTROLLERS),
        "plants:       " + ", ".join(PLANTS),
        "trajectories: " + ", ".join(available_trajectories()),
        "sizes:        " + ", ".join(SIZES),
        "sea states:   " + ", ".join(SEA_STATES),
        "sensing:      " + ", ".join(sensing_names()),
    ]
    print("\n".join(lines))
    return 0


def _pct(value: float) -> str:
    return "n/a (no heave)" if not math.isfinite(value) else f"{100 * value:.1f} %"


def _excursion_lines(title: str, items: Sequence) -> list[str]:
    if not items:
        return [f"  {title}: no limit passed"]
    lines = [f"  {title}:"]
    for e in items:
        lines.append(
            f"    {e.limit}: {e.excess:.4g} {e.unit} past its limit "
            f"({100 * e.fraction:.2f} % of its range), {e.steps} steps"
        )
    return lines


def _simulate(args: argparse.Namespace) -> int:
    from .actuators import thesis_cylinders
    from .arm import thesis_arm
    from .bench.outputs import check_figure_file
    from .episode import Scenario, run_episode
    from .episode.metrics import excursions

    plot = check_figure_file(args.plot) if args.plot else None
    scenario = Scenario(
        method=args.method,
        controller=args.controller,
        plant=args.plant,
        trajectory=args.trajectory,
        size=args.size,
        sea_state=args.sea_state,
        sensing=args.sensing,
        seed=args.seed,
        duration=args.duration,
        settle=args.settle,
        gain=args.gain,
        warmup=args.warmup,
        faults=args.faults,
    )
    arm, cylinders = thesis_arm(), thesis_cylinders()
    result = run_episode(scenario, arm=arm, cylinders=cylinders, limits=args.limits)
    m = result.metrics
    print(f"episode: {result.scenario.label}")
    print(
        f"  RMS error {1e3 * m['rms_error_m']:.2f} mm, max {1e3 * m['max_error_m']:.2f} mm "
        f"(after {scenario.settle:g} s), residual heave {_pct(m['residual_heave_ratio'])}"
    )
    print(
        f"  violations: {m['violation_steps']} steps of the machine over a limit, "
        f"{m['cmd_violation_steps']} of the commands"
    )
    lines = _excursion_lines("machine", excursions(result.q, arm, cylinders, scenario.dt))
    lines += _excursion_lines(
        "commands", excursions(result.q_command, arm, cylinders, scenario.dt)
    )
    print("\n".join(lines))
    for event in result.events:
        what = event.fault or "false alarm"
        print(
            f"  fault {what}: detected at {event.detected_at:.2f} s by {event.detector or '-'}, "
            f"mode {event.mode or '-'}, cleared at {event.cleared_at:.2f} s"
        )
    if scenario.plant == "hydraulic":
        print(
            f"  plant: {m['joint_excursion_time_s']:.2f} s past a joint limit, "
            f"{m['stroke_excursion_time_s']:.2f} s past a stroke end "
            f"(end-stop force up to {m['end_stop_force_max_n']:.0f} N), valves saturated "
            f"{m['valve_saturation_time_s']:.2f} s, pump over capacity "
            f"{m['pump_overload_time_s']:.2f} s (peak {m['pump_peak_ratio']:.2f}x)"
        )
    print(
        f"  controller call {m['solve_us_median']:.0f} us median, {m['solve_us_p99']:.0f} us p99;"
        f" real-time factor {m['realtime_factor']:.1f}"
    )
    if plot is not None:
        target, existed = plot
        result.plot(target)
        print(f"  plot: {target}" + (" (overwrote the existing file)" if existed else ""))
    if args.json:
        print(result.metrics_json())
    return 0


def _load() -> str:
    try:
        return f"{os.getloadavg()[0]:.2f}"
    except OSError:  # pragma: no cover - not available on this system
        return "n/a"


def _bench(args: argparse.Namespace) -> int:
    command_start = _time.perf_counter()
    load_start = _load()
    from .bench import (
        default_grid,
        format_table,
        plot_episode,
        plot_error_vs_violations,
        plot_latency,
        quick_grid,
        run_sweep,
        summarise,
    )
    from .bench.outputs import check_output_dir
    from .bench.sensing_plot import plot_sensing_study
    from .bench.store import atomic_write_text, write_csv
    from .bench.summary import SUMMARY_COLUMNS, format_lagging, lagging
    from .episode import run_episode

    if args.scheduler is not None and args.executor != "dask":
        raise _UsageError("--scheduler needs --executor dask")
    out = check_output_dir(args.out)
    overrides = {
        "methods": args.methods,
        "controllers": args.controllers,
        "trajectories": args.trajectories,
        "sizes": args.sizes,
        "sea_states": args.sea_states,
        "sensings": args.sensing,
        "plants": args.plants,
        "seeds": args.seeds,
        "duration": args.duration,
        "settle": args.settle,
        "faults": args.faults,
    }
    overrides = {k: v for k, v in overrides.items() if v is not None}
    grid = (quick_grid if args.quick else default_grid)(**overrides)
    scenarios = grid.scenarios()
    label = "quick grid" if args.quick else ("default grid" if not overrides else "grid")
    workers = args.workers or os.cpu_count() or 1
    print(
        f"{label}: {len(scenarios)} episodes of {grid.duration:g} s "
        f"(settling {grid.settle:g} s) -> {out}",
        flush=True,
    )
    report = run_sweep(
        scenarios,
        out,
        executor=args.executor,
        workers=workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    table = summarise(report.rows)
    check = format_lagging(lagging(report.rows))
    write_csv(out / "summary.csv", table, SUMMARY_COLUMNS)
    atomic_write_text(out / "summary.txt", format_table(table) + "\n\n" + check + "\n")
    print(format_table(table))
    print(check)
    if not args.no_plots and report.rows:
        plots = out / "plots"
        plot_error_vs_violations(report.rows, plots / "error_vs_violations.png")
        plot_latency(report.rows, plots / "latency.png")
        example = _example(scenarios)
        plot_episode(run_episode(example), plots / "episode.png")
        print(
            f"plots: {plots}/error_vs_violations.png (headline), latency.png, "
            f"episode.png ({example.label})"
        )
        if len(grid.sensings) > 1:
            plot_sensing_study(report.rows, plots / "sensing.png")
            print(f"sensing study: {plots}/sensing.png ({', '.join(grid.sensings)})")
    failed = sum(1 for r in report.rows if r.get("error"))
    print(f"results: {report.csv_path} ({len(report.rows)} rows, {failed} failed episodes)")
    print(f"store: {_store_line(report)}")
    target = QUICK_TARGET_S if args.quick else DEFAULT_TARGET_S
    total = _time.perf_counter() - command_start
    verdict = "met" if total <= target else "MISSED"
    print(
        f"timing: {label} {report.ran} episodes in {report.elapsed:.1f} s on {report.workers} "
        f"{args.executor} workers; whole command {total:.1f} s (target <= {target:.0f} s: "
        f"{verdict}); load average {load_start} at the start, {_load()} at the end, "
        f"{os.cpu_count()} CPUs"
    )
    return 0


def _store_line(report: SweepReport) -> str:
    """What the sweep kept and what it added to its output directory."""
    parts = [f"{report.ran} episodes added"]
    if report.skipped:
        parts.append(f"{report.skipped} of this grid already stored, reused")
    if report.other_stored:
        parts.append(
            f"{report.other_stored} from other grids kept (in episodes/, not in results.csv)"
        )
    if report.before_sensing:
        parts.append(
            f"{report.before_sensing} of those stored before the sensing axis (no sensing "
            "column; their IMU chain is today's imu-baseline), never reused"
        )
    return "; ".join(parts)


def _example(scenarios: Sequence[Scenario]) -> Scenario:
    """The episode drawn in episode.png: a stretched circle on a moving base if there is one."""

    def score(s: Scenario) -> tuple[bool, bool, bool, bool]:
        return (
            s.trajectory == "circle",
            s.size == "stretched",
            s.sea_state != "still",
            s.method == "qp-dls",
        )

    return max(scenarios, key=score)


# ---------------------------------------------------------------------------- entry point
def _fail(command: str, message: str, status: int) -> int:
    print(f"redundancy {command}: error: {message}", file=sys.stderr)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``redundancy`` console script.

    Args:
        argv: Arguments without the program name (default ``sys.argv[1:]``).

    Returns:
        The exit status: 0 success, 2 bad arguments or output paths, 1 other errors, 130
        interrupted.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv == ["--version"]:  # answered without importing the harness (which --help lists)
        print(f"redundancy {__version__}")
        return 0
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    start = _time.perf_counter()
    command = args.command
    try:
        if command == "methods":
            return _methods()
        if command == "simulate":
            return _simulate(args)
        return _bench(args)
    except _UsageError as exc:
        return _fail(command, str(exc), 2)
    except RedundancyError as exc:
        from .bench.outputs import OutputPathError

        usage = isinstance(exc, (ValueError, TypeError, OutputPathError))
        return _fail(command, str(exc), 2 if usage else 1)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(command, f"{where}{exc.strerror or exc}", 1)
    except KeyboardInterrupt:
        elapsed = _time.perf_counter() - start
        print(
            f"interrupted after {elapsed:.1f} s; finished episodes are kept, rerun to resume",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
