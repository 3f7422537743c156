"""Time the thesis arm's kinematics: single-configuration Jacobian and FK, and batched versions.

Run: ``python benchmarks/bench_kinematics.py [--repeats 2000]``. Prints a table of median and
p99 per call (single) and throughput (batched), measured with ``time.perf_counter_ns`` around
each call on random in-limit configurations.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import redundancy as rd


def time_calls(func, args_list) -> np.ndarray:
    """Per-call wall time [us] of ``func(*args)`` for each args in the list."""
    out = np.empty(len(args_list))
    clock = time.perf_counter_ns
    for i, args in enumerate(args_list):
        start = clock()
        func(*args)
        out[i] = (clock() - start) / 1e3
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=20000)
    parser.add_argument("--batch", type=int, default=100_000)
    args = parser.parse_args()

    arm = rd.thesis_arm()
    rng = np.random.default_rng(0)
    qs = arm.lower + (arm.upper - arm.lower) * rng.random((args.repeats, 3))
    singles = [
        ("arm.jacobian(q) (checked)", arm.jacobian),
        ("arm._jacobian(q) (hot path)", arm._jacobian),
        ("arm.forward(q)", arm.forward),
    ]
    print(f"{'call':34s} {'median [us]':>12s} {'p99 [us]':>10s}")
    for name, func in singles:
        for q in qs[:200]:  # warm up
            func(q)
        t = time_calls(func, [(q,) for q in qs])
        print(f"{name:34s} {np.median(t):12.2f} {np.percentile(t, 99):10.2f}")

    big = arm.lower + (arm.upper - arm.lower) * rng.random((args.batch, 3))
    label = f"batched call (B = {args.batch})"
    print(f"\n{label:34s} {'configs/s':>12s}")
    for name, func in [
        ("arm.jacobian_batch", arm.jacobian_batch),
        ("arm.forward_batch", arm.forward_batch),
    ]:
        runs = []
        for _ in range(7):
            start = time.perf_counter()
            func(big)
            runs.append(time.perf_counter() - start)
        print(f"{name:34s} {args.batch / np.median(runs):12.3g}")


if __name__ == "__main__":
    main()
