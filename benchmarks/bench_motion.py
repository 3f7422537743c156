"""Time the motion source: Stewart platform kinematics, platform motion and IMU synthesis.

Run: ``python benchmarks/bench_motion.py [--poses 1000000] [--repeats 7] [--hours 1]``.
Prints median and p99 wall times (``time.perf_counter``) and the ratio to each target:

* batched Stewart IK: >= 1,000,000 poses/s;
* one hour of 100 Hz platform motion plus IMU data (motion sampling and the ADIS16350 model,
  the ``imu.measure(motion, t)`` call) in under 1 s, for each lab sea state.

Also listed, without targets: single-pose IK / Jacobian / FK per call, and the construction
of each ``platform_motion`` (wave components plus the one-hour workspace check). For the
one-hour runs the process CPU time (all threads) is printed next to the wall time: on a
machine shared with other jobs the wall time of BLAS-threaded products can be several times
the CPU cost. Set ``OPENBLAS_NUM_THREADS=1`` to measure single-threaded.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from redundancy.motion import Imu, StewartPlatform, platform_motion


def timed(func, repeats: int, cpu: list | None = None) -> np.ndarray:
    """Wall times [s] of ``repeats`` calls of ``func()`` after one warm-up call.

    If ``cpu`` is a list, the process CPU time of each call is appended to it.
    """
    func()
    out = np.empty(repeats)
    for i in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        func()
        out[i] = time.perf_counter() - start
        if cpu is not None:
            cpu.append(time.process_time() - start_cpu)
    return out


def row(name: str, times: np.ndarray, unit: float, label: str, extra: str = "") -> None:
    print(
        f"{name:44s} {np.median(times) * unit:12.3f} {np.percentile(times, 99) * unit:12.3f}"
        f" {label:>6s} {extra}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--poses", type=int, default=1_000_000, help="batch size of the IK run")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--hours", type=float, default=1.0, help="length of the motion record")
    parser.add_argument("--singles", type=int, default=3000, help="single-pose calls timed")
    args = parser.parse_args()

    sp = StewartPlatform.thesis()
    rng = np.random.default_rng(0)
    span = np.array([0.1, 0.1, 0.15, 0.1, 0.1, 0.15])
    poses = sp.neutral_pose + rng.uniform(-1, 1, (args.poses, 6)) * span

    print(f"{'what':44s} {'median':>12s} {'p99':>12s} {'unit':>6s} target / ratio")
    print("-" * 100)
    ik = timed(lambda: sp.inverse_batch(poses), args.repeats)
    rate = args.poses / np.median(ik)
    row(
        f"Stewart inverse_batch, N = {args.poses:,}",
        ik,
        1e3,
        "ms",
        f"{rate:,.0f} poses/s vs >= 1,000,000: x{rate / 1e6:.2f} "
        f"({'met' if rate >= 1e6 else 'SHORT'})",
    )
    unchecked = timed(lambda: sp.inverse_batch(poses, check=False), args.repeats)
    row(
        "  same, check=False",
        unchecked,
        1e3,
        "ms",
        f"{args.poses / np.median(unchecked):,.0f} poses/s",
    )

    few = poses[: args.singles]
    for name, func in [
        ("Stewart inverse(pose), per call", sp.inverse),
        ("Stewart jacobian(pose), per call", sp.jacobian),
    ]:
        t = np.array([_one(func, p) for p in few])
        row(name, t, 1e6, "us")
    lengths = sp.inverse_batch(few[:300])
    t = np.array([_one(sp.forward, L) for L in lengths])
    row("Stewart forward(lengths) Newton, per call", t, 1e6, "us")

    print()
    imu = Imu.adis16350(rate=100.0)
    times = imu.times(3600.0 * args.hours)
    label = f"{args.hours:g} h at 100 Hz ({times.size:,} samples)"
    for name in ("calm", "moderate", "rough", "thesis-regular"):
        build = timed(lambda name=name: platform_motion(name, seed=1), max(3, args.repeats // 2))
        motion = platform_motion(name, seed=1)
        row(
            f"platform_motion({name!r}) build + check",
            build,
            1e3,
            "ms",
            f"{len(motion.components)} components, scale {motion.scale:.3f}",
        )
        sample = timed(lambda motion=motion: motion.sample(times), args.repeats)
        row(f"  sample, {label}", sample, 1e3, "ms")
        cpu: list[float] = []
        both = timed(lambda motion=motion: imu.measure(motion, times), args.repeats, cpu)
        limit = 1.0 * args.hours
        row(
            f"  motion + IMU, {label}",
            both,
            1e3,
            "ms",
            f"vs < {limit:g} s: x{limit / np.median(both):.2f} "
            f"({'met' if np.median(both) < limit else 'SHORT'}); "
            f"CPU {np.median(cpu) * 1e3:.0f} ms",
        )


def _one(func, arg) -> float:
    start = time.perf_counter()
    func(arg)
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
