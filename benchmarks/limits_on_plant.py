"""Limits on the hydraulic machine: each method with and without the plant-aware limits.

Run: ``python benchmarks/limits_on_plant.py [--methods pinv,dls,qp-pinv,qp-dls,qp-condition,mpc]
[--trajectories circle,square] [--sizes stretched] [--sea-states still] [--seeds 1]
[--duration 20] [--csv out.csv]``.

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

The last line sums each column over all methods. Wall time per episode is printed at the end.
"""

from __future__ import annotations

import argparse
import csv
import time

import numpy as np

from redundancy.episode import Scenario, run_episode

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


def main() -> None:
    """Run the grid and print the before/after table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--methods", default="pinv,dls,qp-pinv,qp-dls,qp-condition,mpc")
    parser.add_argument("--trajectories", default="circle,square")
    parser.add_argument("--sizes", default="stretched")
    parser.add_argument("--sea-states", default="still")
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--csv", default=None, help="also write one row per episode here")
    args = parser.parse_args()
    methods = args.methods.split(",")
    paths = [(t, s) for s in args.sizes.split(",") for t in args.trajectories.split(",")]
    seas = args.sea_states.split(",")
    rows: list[dict] = []
    table: dict[tuple[str, str, str], dict[str, list[dict]]] = {}
    walls: dict[str, list[float]] = {"standard": [], "plant": []}
    for method in methods:
        controller = "mpc" if method.startswith("mpc") else "reactive"
        for trajectory, size in paths:
            cell = table.setdefault((method, trajectory, size), {"standard": [], "plant": []})
            for sea in seas:
                for seed in range(args.seeds):
                    scenario = Scenario(
                        method=method, controller=controller, plant="hydraulic",
                        trajectory=trajectory, size=size, sea_state=sea, seed=seed,
                        duration=args.duration,
                    )
                    for limits in ("standard", "plant"):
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
    print(f"hydraulic plant, {args.duration:g} s episodes, seas {','.join(seas)}, "
          f"{args.seeds} seed(s)")
    print(f"{'':13s} {'':18s} | {'before (standard limits)':33s} | after (plant-aware limits)")
    print(f"{'method':13s} {'path':18s} | {header} | {header}")
    totals = {"standard": [], "plant": []}
    for (method, trajectory, size), cell in table.items():
        before = _figures(cell["standard"], args.duration)
        after = _figures(cell["plant"], args.duration)
        totals["standard"] += cell["standard"]
        totals["plant"] += cell["plant"]
        print(f"{method:13s} {trajectory + ' ' + size:18s} | {_format(before)} | "
              f"{_format(after)}")
    every = {key: _figures(values, args.duration) for key, values in totals.items()}
    print(f"{'all':13s} {'':18s} | {_format(every['standard'])} | {_format(every['plant'])}")
    print()
    for limits, values in walls.items():
        print(f"wall time per episode ({limits}): median {np.median(values):.1f} s")
    if args.csv:
        with open(args.csv, "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)


if __name__ == "__main__":
    main()
