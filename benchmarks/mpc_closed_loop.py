"""Closed-loop study of the MPC variants against the reactive resolvers (issue: MPC layer).

Every episode goes through the episode runner (:func:`redundancy.sim.run_episode`): the
hydraulic plant on the moving Stewart platform, the IMU, the attitude and heave estimators and,
for ``"mpc"``, the heave predictor in the loop. The world-frame trajectory is held while the
platform moves; the metrics are the runner's (:mod:`redundancy.metrics`).

Controllers: the reactive resolvers (``--methods``, default ``qp-dls,qp-condition,dls``) and the
three MPC variants: ``mpc`` (predicted heave), ``mpc-nopred`` (the base assumed to stay where the
estimator puts it) and ``mpc-oracle`` (the true future base motion). The gap between them is what
prediction is worth.

For each (sea state, trajectory) the script prints one row per controller and then checks the
issue's targets for the predictor-based MPC: residual heave ratio <= 5 %, zero joint or stroke
violations, and a lower RMS tracking error than the best reactive resolver of the same run.

Usage::

    python benchmarks/mpc_closed_loop.py                 # quick: moderate sea, hold (~40 s)
    python benchmarks/mpc_closed_loop.py --trajectories hold,circle,square,line-vertical \\
        --sea-states moderate,calm,rough,thesis-regular --duration 20
"""

from __future__ import annotations

import argparse
import math
import time

from redundancy.mpc import VARIANTS
from redundancy.sim import Scenario, run_episode

COLUMNS = (
    ("rms_error_m", "rms err mm", 1e3, "{:10.2f}"),
    ("max_error_m", "max err mm", 1e3, "{:10.2f}"),
    ("residual_heave_ratio", "heave res %", 1e2, "{:11.2f}"),
    ("joint_violation_steps", "joint viol", 1, "{:10.0f}"),
    ("stroke_violation_steps", "strk viol", 1, "{:9.0f}"),
    ("saturation_fraction", "valve sat %", 1e2, "{:11.1f}"),
    ("relaxed_steps", "relax/lim", 1, "{:9.0f}"),
    ("failed_steps", "failed", 1, "{:6.0f}"),
    ("solve_us_median", "solve med us", 1, "{:12.0f}"),
    ("solve_us_p99", "p99 us", 1, "{:7.0f}"),
)


def _fmt(value: float, scale: float, spec: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return spec.format(float("nan")).replace("nan", "  - ")
    return spec.format(value * scale)


def run_case(sea: str, trajectory: str, methods: list[str], args: argparse.Namespace) -> None:
    """Run and print every controller on one (sea state, trajectory)."""
    common = dict(
        plant=args.plant, trajectory=trajectory, size=args.size, sea_state=sea, seed=args.seed,
        duration=args.duration, settle=args.settle,
    )
    rows = []
    for method in methods:
        rows.append((method, Scenario(method=method, controller="reactive", **common)))
    for variant in VARIANTS:
        rows.append((variant, Scenario(controller=variant, **common)))
    print(f"\n== sea state {sea}, trajectory {trajectory} ({args.size}), {args.plant} plant, "
          f"{args.duration:.0f} s (settle {args.settle:.0f} s), seed {args.seed}")
    head = f"{'controller':<13}" + "".join(f" {label:>{len(spec.format(0.0))}}"
                                            for _, label, _, spec in COLUMNS)
    print(head)
    print("-" * len(head))
    metrics = {}
    for name, scenario in rows:
        start = time.perf_counter()
        m = run_episode(scenario).metrics
        metrics[name] = m
        cells = "".join(" " + _fmt(m[key], scale, spec) for key, _, scale, spec in COLUMNS)
        print(f"{name:<13}{cells}   ({time.perf_counter() - start:.1f} s)")
    best = min(methods, key=lambda k: metrics[k]["rms_error_m"])
    mpc = metrics["mpc"]
    ratio = mpc["residual_heave_ratio"]
    violations = mpc["joint_violation_steps"] + mpc["stroke_violation_steps"]
    print(
        f"targets for 'mpc': residual heave {ratio * 100:.2f} % <= 5 %: "
        f"{'met' if ratio <= 0.05 else 'SHORT'}"
        if math.isfinite(ratio) else "targets for 'mpc': residual heave undefined (no heave)"
    )
    verdict = "met" if violations == 0 else f"SHORT ({violations})"
    print(f"  zero joint/stroke violations: {verdict}")
    print(
        f"  rms error {mpc['rms_error_m'] * 1e3:.2f} mm vs best reactive {best} "
        f"{metrics[best]['rms_error_m'] * 1e3:.2f} mm: "
        f"{'met' if mpc['rms_error_m'] < metrics[best]['rms_error_m'] else 'SHORT'}"
    )
    oracle = metrics["mpc-oracle"]
    print(
        f"  (mpc-oracle: residual heave {oracle['residual_heave_ratio'] * 100:.2f} %, "
        f"rms error {oracle['rms_error_m'] * 1e3:.2f} mm; mpc-nopred: residual heave "
        f"{metrics['mpc-nopred']['residual_heave_ratio'] * 100:.2f} %)"
        if math.isfinite(oracle["residual_heave_ratio"]) else ""
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sea-states", default="moderate")
    parser.add_argument("--trajectories", default="hold")
    parser.add_argument("--methods", default="qp-dls,qp-condition,dls")
    parser.add_argument("--plant", default="hydraulic")
    parser.add_argument("--size", default="nominal")
    parser.add_argument("--duration", type=float, default=15.0)
    parser.add_argument("--settle", type=float, default=3.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    methods = [m for m in args.methods.split(",") if m]
    for sea in args.sea_states.split(","):
        for trajectory in args.trajectories.split(","):
            run_case(sea, trajectory, methods, args)


if __name__ == "__main__":
    main()
