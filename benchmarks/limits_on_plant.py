"""Limits on the hydraulic machine: each method with and without the plant-aware limits.

Run: ``python benchmarks/limits_on_plant.py [--methods pinv,dls,qp-pinv,qp-dls,qp-condition,mpc,
mpc-servo] [--trajectories circle,square] [--sizes stretched] [--sea-states still] [--seeds 1]
[--first-seed 0] [--duration 20] [--limit-sets standard,plant] [--csv out.csv]``;
``--trajectories all`` runs every trajectory; ``--seeds N --first-seed S`` the seeds S..S+N-1.

``mpc-servo`` is the machine-aware MPC (:mod:`redundancy.mpc.servo`): with the plant-aware
limits at every node and the joint servos in its horizon model; it is never guarded.

Every episode runs on the hydraulic plant twice, on the same scenario: with the limits of the
kinematic loop alone (``limits="standard"``, the commands unguarded: "before") and with the
plant-aware limits and the command guard (``limits="plant"``: "after", see
:mod:`redundancy.episode.controllers`). The table gives, per method and path, summed over the
sea states and seeds where there are several:

* ``over``: control steps with the TRUE joint or cylinder position past a joint limit or a
  stroke end (tolerance 1e-9);
* ``cmd``: control steps with the commanded position past one;
* ``sat%``: share of plant steps with any valve amplifier saturated;
* ``pump``: largest supply flow over the pump's capacity (plant steps);
* ``rms mm``: RMS tool error after settling (mean over the episodes).

The last line sums each column over all methods. Then the issue's checks, on the
plant-aware runs: zero ``over`` and ``cmd`` and ``pump <= 1.0`` per method, and, per stretched
path, the RMS error of ``mpc-servo`` against the best reactive method (plant-aware limits).
Wall time per episode is printed at the end.
"""

from __future__ import annotations

import argparse
import csv
import time

import numpy as np

from redundancy.episode import Scenario, run_episode
from redundancy.trajectories import available_trajectories

COLUMNS = ("over", "cmd", "sat%", "pump", "rms mm")


def _figures(metrics: list[dict], duration: float) -> tuple[float, ...]:
    over = sum(int(m["violation_steps"]) for m in metrics)
    cmd = sum(int(m["cmd_violation_steps"]) for m in metrics)
    sat = 100.0 * float(np.mean([m["valve_saturation_time_s"] / duration for m in metrics]))
    pump = max(float(m["pump_peak_ratio"]) for m in metrics)
    rms = 1000.0 * float(np.mean([m["rms_error_m"] for m in metrics]))
    return over, cmd, sat, pump, rms


def _format(values: tuple[float, ...]) -> str:
    over, cmd, sat, pump, rms = values
    return f"{over:6d} {cmd:5d} {sat:6.1f} {pump:6.3f} {rms:7.1f}"


def _checks(table: dict, methods: list[str], duration: float) -> None:
    """The issue's must-show figures on the plant-aware runs (module docstring)."""
    print()
    print("checks (plant-aware limits): over = 0, cmd = 0, pump <= 1.0")
    for method in methods:
        runs = [m for (meth, _, _), cell in table.items() if meth == method for m in cell["plant"]]
        over, cmd, _, pump, _ = _figures(runs, duration)
        ok = over == 0 and cmd == 0 and pump <= 1.0
        print(
            f"  {method:13s} over {over:4d} cmd {cmd:4d} pump {pump:.3f}: "
            f"{'met' if ok else 'SHORT'}"
        )
    if "mpc-servo" not in methods:
        return
    reactive = [m for m in methods if not m.startswith("mpc")]
    print("mpc-servo against the best reactive method (plant-aware), stretched paths, rms mm")
    for (method, trajectory, size), cell in table.items():
        if method != "mpc-servo" or size != "stretched" or not reactive:
            continue
        mine = _figures(cell["plant"], duration)[4]
        best = min(
            (_figures(table[(m, trajectory, size)]["plant"], duration)[4], m) for m in reactive
        )
        print(
            f"  {trajectory:16s} mpc-servo {mine:6.1f} vs {best[1]} {best[0]:6.1f}: "
            f"{'met' if mine < best[0] else 'SHORT'}"
        )


def main() -> None:
    """Run the grid and print the before/after table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default="pinv,dls,qp-pinv,qp-dls,qp-condition,mpc,mpc-servo")
    parser.add_argument("--trajectories", default="circle,square")
    parser.add_argument("--sizes", default="stretched")
    parser.add_argument("--sea-states", default="still")
    parser.add_argument("--seeds", type=int, default=1, help="how many seeds")
    parser.add_argument(
        "--first-seed", type=int, default=0, help="the first of them (a held-out set: 3)"
    )
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--limit-sets", default="standard,plant")
    parser.add_argument("--csv", default=None, help="also write one row per episode here")
    args = parser.parse_args()
    methods = args.methods.split(",")
    names = available_trajectories() if args.trajectories == "all" else args.trajectories.split(",")
    paths = [(t, s) for s in args.sizes.split(",") for t in names]
    sets = args.limit_sets.split(",")
    seas = args.sea_states.split(",")
    rows: list[dict] = []
    table: dict[tuple[str, str, str], dict[str, list[dict]]] = {}
    walls: dict[str, list[float]] = {"standard": [], "plant": []}
    for method in methods:
        controller = method if method.startswith("mpc") else "reactive"
        for trajectory, size in paths:
            cell = table.setdefault((method, trajectory, size), {"standard": [], "plant": []})
            for sea in seas:
                for seed in range(args.first_seed, args.first_seed + args.seeds):
                    scenario = Scenario(
                        method=method,
                        controller=controller,
                        plant="hydraulic",
                        trajectory=trajectory,
                        size=size,
                        sea_state=sea,
                        seed=seed,
                        duration=args.duration,
                    )
                    for limits in sets:
                        start = time.perf_counter()
                        result = run_episode(scenario, limits=limits)
                        walls[limits].append(time.perf_counter() - start)
                        cell[limits].append(result.metrics)
                        rows.append({**result.row(), "limits": limits})
                        print(
                            f"  {method:13s} {trajectory:7s} {size:9s} {sea:9s} seed {seed} "
                            f"{limits:8s} over {result.metrics['violation_steps']:4d} "
                            f"cmd {result.metrics['cmd_violation_steps']:4d} "
                            f"rms {1000 * result.metrics['rms_error_m']:6.1f} mm",
                            flush=True,
                        )
    header = f"{'over':>6s} {'cmd':>5s} {'sat%':>6s} {'pump':>6s} {'rms mm':>7s}"
    print()
    print(
        f"hydraulic plant, {args.duration:g} s episodes, seas {','.join(seas)}, "
        f"seeds {args.first_seed}-{args.first_seed + args.seeds - 1}"
    )
    print(f"{'':13s} {'':18s} | {'before (standard limits)':33s} | after (plant-aware limits)")
    print(f"{'method':13s} {'path':18s} | {header} | {header}")
    totals = {"standard": [], "plant": []}
    blank = " " * len(header)
    for (method, trajectory, size), cell in table.items():
        before = _format(_figures(cell["standard"], args.duration)) if cell["standard"] else blank
        after = _format(_figures(cell["plant"], args.duration)) if cell["plant"] else blank
        totals["standard"] += cell["standard"]
        totals["plant"] += cell["plant"]
        print(f"{method:13s} {trajectory + ' ' + size:18s} | {before} | {after}")
    every = {
        key: _format(_figures(values, args.duration)) if values else blank
        for key, values in totals.items()
    }
    print(f"{'all':13s} {'':18s} | {every['standard']} | {every['plant']}")
    if "plant" in sets:
        _checks(table, methods, args.duration)
    print()
    for limits, values in walls.items():
        if values:
            print(f"wall time per episode ({limits}): median {np.median(values):.1f} s")
    if args.csv:
        with open(args.csv, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)


if __name__ == "__main__":
    main()
