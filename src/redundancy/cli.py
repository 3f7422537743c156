r"""The ``redundancy`` command: list methods, run one episode, run a benchmark sweep.

::

    redundancy methods
    redundancy simulate --trajectory circle --sea-state moderate --plant hydraulic \
        --controller mpc --plot out.png --json
    redundancy bench [--quick] [--methods ...] [--controllers reactive,mpc] [--trajectories ...]
        [--sizes nominal,stretched] [--sea-states ...] [--plant kinematic,hydraulic] [--seeds N]
        [--out DIR] [--executor local|dask] [--scheduler ADDR] [--workers N]

``bench`` with no options runs the embedded default grid (:func:`redundancy.bench.default_grid`);
``--quick`` a small one that finishes in well under a minute. Exit status: 0 on success, 2 for
bad arguments (unknown names are listed with the valid choices), 1 for other errors.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time as _time
from collections.abc import Sequence

from .errors import RedundancyError

__all__ = ["main"]

QUICK_TARGET_S = 60.0
"""Wall-time target of ``bench --quick`` [s]."""
DEFAULT_TARGET_S = 600.0
"""Wall-time target of the default grid on two cores [s]."""


def _csv(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="redundancy",
        description="Redundancy resolution benchmarks for a heave-compensating hydraulic arm.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    sub.add_parser("methods", help="list the resolution methods, controllers and QP backends")

    sim = sub.add_parser("simulate", help="run one closed-loop episode")
    sim.add_argument("--trajectory", default="circle")
    sim.add_argument("--size", default="nominal", help="nominal or stretched")
    sim.add_argument("--sea-state", default="moderate")
    sim.add_argument("--plant", default="kinematic")
    sim.add_argument(
        "--controller", default="reactive", help="reactive, mpc, mpc-nopred or mpc-oracle"
    )
    sim.add_argument("--method", default="qp-dls", help="resolver method (reactive controller)")
    sim.add_argument("--seed", type=int, default=0)
    sim.add_argument("--duration", type=float, default=20.0, help="episode length [s]")
    sim.add_argument("--settle", type=float, default=5.0, help="settling time [s]")
    sim.add_argument("--gain", type=float, default=5.0, help="task-space gain [1/s]")
    sim.add_argument(
        "--warmup", type=float, default=180.0, help="estimator warm-up before the episode [s]"
    )
    sim.add_argument("--plot", metavar="PNG", help="save the episode's time series here")
    sim.add_argument(
        "--json", action="store_true", help="print the metrics as one JSON object on the last line"
    )

    bench = sub.add_parser("bench", help="run a benchmark sweep")
    bench.add_argument("--quick", action="store_true", help="a small grid (< 1 min)")
    bench.add_argument("--methods", type=_csv)
    bench.add_argument("--controllers", type=_csv)
    bench.add_argument("--trajectories", type=_csv)
    bench.add_argument("--sizes", type=_csv)
    bench.add_argument("--sea-states", type=_csv)
    bench.add_argument("--plant", "--plants", dest="plants", type=_csv)
    bench.add_argument("--seeds", type=int, help="number of seeds")
    bench.add_argument("--duration", type=float, help="episode length [s]")
    bench.add_argument("--settle", type=float, help="settling time [s]")
    bench.add_argument("--out", default="bench-results", help="output directory")
    bench.add_argument("--executor", default="local", help="local or dask")
    bench.add_argument("--scheduler", help="address of a Dask scheduler (default: local cluster)")
    bench.add_argument("--workers", type=int, help="parallel workers (default: CPU count)")
    bench.add_argument("--no-plots", action="store_true", help="skip the figures")
    bench.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return parser


def _methods() -> int:
    from .bench.peers import available_peers
    from .sim import CONTROLLERS, PLANTS
    from .trajectories import SIZES, available_trajectories

    lines = []
    try:
        from . import resolvers

        lines.append("methods:      " + ", ".join(resolvers.available_methods()))
        lines.append("backends:     " + ", ".join(resolvers.available_backends()))
    except ModuleNotFoundError:
        lines.append("methods:      (redundancy.resolvers is not available)")
    lines.append(
        "peers:        " + (", ".join(available_peers()) or "none (install redundancy[pink])")
    )
    lines.append("controllers:  " + ", ".join(CONTROLLERS))
    lines.append("plants:       " + ", ".join(PLANTS))
    lines.append("trajectories: " + ", ".join(available_trajectories()))
    lines.append("sizes:        " + ", ".join(SIZES))
    try:
        from .motion import SEA_STATES

        lines.append("sea states:   " + ", ".join(SEA_STATES))
    except ModuleNotFoundError:
        lines.append("sea states:   (redundancy.motion is not available)")
    print("\n".join(lines))
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from .sim import Scenario, run_episode

    scenario = Scenario(
        method=args.method,
        controller=args.controller,
        plant=args.plant,
        trajectory=args.trajectory,
        size=args.size,
        sea_state=args.sea_state,
        seed=args.seed,
        duration=args.duration,
        settle=args.settle,
        gain=args.gain,
        warmup=args.warmup,
    )
    result = run_episode(scenario)
    m = result.metrics
    print(f"episode: {scenario.label}")
    print(
        f"  RMS error {1e3 * m['rms_error_m']:.2f} mm, max {1e3 * m['max_error_m']:.2f} mm "
        f"(after {scenario.settle:g} s), residual heave {_pct(m['residual_heave_ratio'])}"
    )
    print(
        f"  violations: {m['violation_steps']} steps (max excess {m['violation_max']:.3g} of "
        f"range), commanded {m['cmd_violation_steps']} steps"
    )
    print(
        f"  controller call {m['solve_us_median']:.0f} us median, {m['solve_us_p99']:.0f} us p99;"
        f" real-time factor {m['realtime_factor']:.1f}"
    )
    if args.plot:
        result.plot(args.plot)
        print(f"  plot: {args.plot}")
    if args.json:
        print(result.metrics_json())
    return 0


def _pct(value: float) -> str:
    return "n/a (no heave)" if not math.isfinite(value) else f"{100 * value:.1f} %"


def _bench(args: argparse.Namespace) -> int:
    command_start = _time.perf_counter()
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
    from .bench.store import atomic_write_text, write_csv
    from .bench.summary import SUMMARY_COLUMNS
    from .sim import run_episode

    overrides = {
        "methods": args.methods,
        "controllers": args.controllers,
        "trajectories": args.trajectories,
        "sizes": args.sizes,
        "sea_states": args.sea_states,
        "plants": args.plants,
        "seeds": args.seeds,
        "duration": args.duration,
        "settle": args.settle,
    }
    overrides = {
        k: (tuple(v) if isinstance(v, list) else v) for k, v in overrides.items() if v is not None
    }
    grid = (quick_grid if args.quick else default_grid)(**overrides)
    scenarios = grid.scenarios()
    label = "quick grid" if args.quick else ("default grid" if not overrides else "grid")
    workers = args.workers or os.cpu_count() or 1
    print(
        f"{label}: {len(scenarios)} episodes of {grid.duration:g} s "
        f"(settling {grid.settle:g} s) -> {args.out}",
        flush=True,
    )
    report = run_sweep(
        scenarios,
        args.out,
        executor=args.executor,
        workers=workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
    )
    table = summarise(report.rows)
    text = format_table(table)
    write_csv(os.path.join(args.out, "summary.csv"), table, SUMMARY_COLUMNS)
    atomic_write_text(os.path.join(args.out, "summary.txt"), text + "\n")
    print(text)
    if not args.no_plots and report.rows:
        plots = os.path.join(args.out, "plots")
        plot_error_vs_violations(report.rows, os.path.join(plots, "error_vs_violations.png"))
        plot_latency(report.rows, os.path.join(plots, "latency.png"))
        example = _example(scenarios)
        plot_episode(run_episode(example), os.path.join(plots, "episode.png"))
        print(
            f"plots: {plots}/error_vs_violations.png (headline), latency.png, "
            f"episode.png ({example.label})"
        )
    failed = sum(1 for r in report.rows if r.get("error"))
    print(f"results: {report.csv_path} ({len(report.rows)} rows, {failed} failed episodes)")
    target = QUICK_TARGET_S if args.quick else DEFAULT_TARGET_S
    resumed = f", {report.skipped} resumed from disk" if report.skipped else ""
    total = _time.perf_counter() - command_start
    verdict = "met" if total < target else "MISSED"
    print(
        f"timing: {label} {report.ran} episodes in {report.elapsed:.1f} s on {report.workers} "
        f"{args.executor} workers{resumed}; whole command {total:.1f} s "
        f"(target < {target:.0f} s: {verdict})"
    )
    return 0


def _example(scenarios: Sequence) -> object:
    """The episode drawn in episode.png: a stretched circle on a moving base if there is one."""

    def score(s: object) -> tuple[bool, bool, bool, bool]:
        return (
            s.trajectory == "circle",  # type: ignore[attr-defined]
            s.size == "stretched",  # type: ignore[attr-defined]
            s.sea_state != "still",  # type: ignore[attr-defined]
            s.method == "qp-dls",  # type: ignore[attr-defined]
        )

    return max(scenarios, key=score)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``redundancy`` console script.

    Args:
        argv: Arguments without the program name (default ``sys.argv[1:]``).

    Returns:
        The exit status: 0 success, 2 bad arguments, 1 other errors.
    """
    parser = _parser()
    try:
        args = parser.parse_args(list(argv) if argv is not None else None)
    except SystemExit as exc:
        return int(exc.code or 0)
    start = _time.perf_counter()
    try:
        if args.command == "methods":
            return _methods()
        if args.command == "simulate":
            return _simulate(args)
        return _bench(args)
    except (ValueError, TypeError) as exc:
        if isinstance(exc, RedundancyError):
            print(f"redundancy {args.command}: error: {exc}", file=sys.stderr)
            return 2
        raise
    except RedundancyError as exc:
        print(f"redundancy {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        elapsed = _time.perf_counter() - start
        print(
            f"interrupted after {elapsed:.1f} s; finished episodes are kept, rerun to resume",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
