"""Time the motion source and check its spectrum: Stewart kinematics, sea records, IMU synthesis.

Run: ``python benchmarks/bench_motion.py [--poses 1000000] [--repeats 7] [--hours 1]
[--seeds 20] [--record 1800]``. Prints median and p99 wall times (``time.perf_counter``) and
the ratio to each target:

* batched Stewart IK: >= 1,000,000 poses/s;
* one hour of platform motion, generated (the record's synthesis and workspace check) and
  sampled at 100 Hz, and at the plant's 1 kHz, in under 1 s each, for each lab sea state; and
  one hour of 100 Hz motion plus IMU data (the ``imu.measure(motion, t)`` call) under 1 s;
* the record is a continuous spectrum: component spacing against record length;
* the spectrum of generated records against the target JONSWAP, over ``--seeds`` records of
  ``--record`` seconds: Hm0 within 1 %, the shape within 5 % in 0.7-3 f_p. The periodogram of
  a Gaussian sea scatters (a line's power is exponential), so each band average is compared
  with the target averaged over the same band (the estimate's expectation), next to its
  sampling standard deviation; the expected spectrum of the records (their bin energies) is
  compared with the target exactly.

Also listed, without targets: single-pose IK / Jacobian / FK per call, the batched FK, and the
platform sensor. The load average is printed first: on a machine shared with other jobs the
wall times are noisy (compare the ratios within one run); the process CPU time (all threads) is
printed next to the wall time of the one-hour runs. Set ``OPENBLAS_NUM_THREADS=1`` to measure
single-threaded.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from redundancy.motion import (
    Imu,
    PlatformSensor,
    StewartPlatform,
    jonswap_spectrum,
    platform_motion,
    sea_state,
)

LAB_SEAS = ("calm", "moderate", "rough")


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
        f"{name:48s} {np.median(times) * unit:10.3f} {np.percentile(times, 99) * unit:10.3f}"
        f" {label:>4s} {extra}"
    )


def verdict(value: float, limit: float) -> str:
    return f"vs < {limit:g} s: x{limit / value:.2f} ({'met' if value < limit else 'SHORT'})"


def kinematics(args: argparse.Namespace) -> None:
    sp = StewartPlatform.thesis()
    rng = np.random.default_rng(0)
    span = np.array([0.1, 0.1, 0.15, 0.1, 0.1, 0.15])
    poses = sp.neutral_pose + rng.uniform(-1, 1, (args.poses, 6)) * span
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
    many = sp.inverse_batch(poses[:100_000])
    fk = timed(lambda: sp.forward_batch(many), max(3, args.repeats // 2))
    row(
        f"Stewart forward_batch, N = {len(many):,} (from neutral)",
        fk,
        1e3,
        "ms",
        f"{len(many) / np.median(fk):,.0f} poses/s",
    )


def one_hour(args: argparse.Namespace) -> None:
    hours = args.hours
    duration = 3600.0 * hours
    imu = Imu.adis16350(rate=100.0)
    slow = np.arange(int(round(duration * 100.0))) * 0.01
    fast = np.arange(int(round(duration * 1000.0))) * 0.001
    repeats = max(3, args.repeats // 2)
    limit = 1.0 * hours
    for name in (*LAB_SEAS, "thesis-regular"):
        build = timed(lambda name=name: platform_motion(name, seed=1, duration=duration), repeats)
        motion = platform_motion(name, seed=1, duration=duration)
        if motion.sea is not None:
            what = (
                f"{len(motion.sea.frequencies):,} components, step "
                f"{motion.sea.step * 1e3:g} ms, scale {motion.scale:.3f}"
            )
        else:
            what = f"{len(motion.components)} line, scale {motion.scale:.3f}"
        row(f"platform_motion({name!r}, {hours:g} h) build", build, 1e3, "ms", what)
        grids = [(f"{hours:g} h at 100 Hz", slow)]
        if motion.sea is not None:  # a record: the plant's grid too (a line is analytic)
            grids.append((f"{hours:g} h at 1 kHz", fast))
        for label, times in grids:
            sample = timed(lambda motion=motion, times=times: motion.sample(times), repeats)
            row(f"  sample, {label} ({times.size:,})", sample, 1e3, "ms")
            cpu: list[float] = []
            total = timed(
                lambda name=name, times=times: platform_motion(
                    name, seed=1, duration=duration
                ).sample(times),
                repeats,
                cpu,
            )
            row(
                "    build + sample",
                total,
                1e3,
                "ms",
                f"{verdict(float(np.median(total)), limit)}; CPU {np.median(cpu) * 1e3:.0f} ms",
            )
        cpu: list[float] = []
        both = timed(lambda motion=motion: imu.measure(motion, slow), repeats, cpu)
        row(
            f"  motion + IMU, {hours:g} h at 100 Hz",
            both,
            1e3,
            "ms",
            f"{verdict(float(np.median(both)), limit)}; CPU {np.median(cpu) * 1e3:.0f} ms",
        )
    motion = platform_motion("moderate", seed=1, duration=200.0)
    sensor = PlatformSensor()
    control = np.arange(180.0, 200.0, 0.01)
    read = timed(lambda: sensor.measure(motion, control), repeats)
    row(
        "PlatformSensor.measure, 20 s at 100 Hz (1 kHz FK)",
        read,
        1e3,
        "ms",
        f"{sensor.rate:g} Hz, latency {sensor.latency}, q {sensor.resolution * 1e6:g} um",
    )


def spacing() -> None:
    print(f"{'record length':>14s} {'FFT period':>11s} {'spacing':>11s} {'1 / length':>11s} "
          f"{'components':>11s}  (moderate, 0-10 f_p)")
    for duration in (60.0, 300.0, 1800.0, 3600.0):
        sea = platform_motion("moderate", seed=0, duration=duration).sea
        ok = "<=" if sea.spacing <= 1.0 / duration else "> "
        print(
            f"{duration:12.0f} s {sea.period:9.1f} s {sea.spacing * 1e3:8.4f} mHz {ok}"
            f"{1e3 / duration:7.4f} mHz {len(sea.frequencies):11,d}"
        )


def spectrum(args: argparse.Namespace) -> None:
    seeds, duration = args.seeds, args.record
    print(
        f"heave records (heave RAO 1: the surface), {seeds} seeds x {duration:g} s; bands of "
        f"{args.band:g} Hz in 0.7-3 f_p compared with the target averaged over each band"
    )
    print(
        f"{'sea':10s} {'Hm0 err':>8s} {'sigma':>6s} {'expected':>9s} {'band max':>9s} "
        f"{'sigma':>6s} {'max z':>6s} {'centre':>7s}  figures (Hm0 1 %, shape 5 %)"
    )
    for name in LAB_SEAS:
        state = sea_state(name)
        fp = 1.0 / state.tp
        power = []
        for seed in range(seeds):
            motion = platform_motion(name, seed=seed, duration=duration)
            sea = motion.sea
            heave = motion.heave(np.arange(sea.points) * sea.step)  # one FFT period: no leakage
            lines = np.fft.rfft(heave)[1 : sea.frequencies.size + 1] * (2.0 / sea.points)
            power.append(np.abs(lines) ** 2 / (2.0 * sea.spacing))
        power = np.array(power)
        f, df = sea.frequencies, sea.spacing
        expected = sea.energies / df  # what each line carries on average: the bin average
        target = jonswap_spectrum(f, state.hs, state.tp, state.gamma)
        inside = (f >= 0.7 * fp) & (f <= 3.0 * fp)
        exact = float(np.max(np.abs(expected[inside] / target[inside] - 1.0)))
        m0 = power.sum(axis=1) * df
        hm0 = float(np.sqrt(m0.mean() / (state.hs**2 / 16.0)) - 1.0)
        # m0 of one record: sum of independent exponential line powers
        hm0_sigma = 0.5 * np.sqrt((sea.energies**2).sum() / seeds) / sea.energies.sum()
        edges = np.arange(0.7 * fp, 3.0 * fp + 1e-12, args.band)
        deviation, sigma, centre = [], [], []
        mean = power.mean(axis=0)
        for low, high in zip(edges[:-1], edges[1:], strict=True):
            band = (f >= low) & (f < high)
            deviation.append(mean[band].mean() / expected[band].mean() - 1.0)
            spread = np.sqrt((expected[band] ** 2).sum()) / expected[band].sum()
            sigma.append(spread / np.sqrt(seeds))
            mid = jonswap_spectrum(0.5 * (low + high), state.hs, state.tp, state.gamma)
            centre.append(mean[band].mean() / float(mid) - 1.0)
        deviation, sigma = np.array(deviation), np.array(sigma)
        worst = float(np.abs(deviation).max())
        met = "met" if abs(hm0) < 0.01 and worst < 0.05 else "SHORT"
        print(
            f"{name:10s} {hm0 * 100:7.2f}% {hm0_sigma * 100:5.2f}% {exact:9.1e} "
            f"{worst * 100:8.2f}% {sigma.max() * 100:5.2f}% {np.abs(deviation / sigma).max():6.2f} "
            f"{np.abs(centre).max() * 100:6.1f}%  {met}"
        )
    print(
        "  expected: the records' expected spectrum (bin energies) against JONSWAP, max relative "
        f"deviation in 0.7-3 f_p;\n  band max: the {seeds} records' mean periodogram's largest "
        "deviation from the band-averaged target, sigma its sampling standard deviation, max z "
        "= deviation / sigma;\n  centre: against the target at the band centre (includes the "
        "band's smoothing of the peak)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--poses", type=int, default=1_000_000, help="batch size of the IK run")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--hours", type=float, default=1.0, help="length of the motion record")
    parser.add_argument("--singles", type=int, default=3000, help="single-pose calls timed")
    parser.add_argument("--seeds", type=int, default=20, help="records in the spectrum check")
    parser.add_argument("--record", type=float, default=1800.0, help="their length [s]")
    parser.add_argument("--band", type=float, default=0.05, help="spectrum band width [Hz]")
    args = parser.parse_args()

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"load average (1, 5, 15 min): {load} on {os.cpu_count()} cores")
    print(f"{'what':48s} {'median':>10s} {'p99':>10s} {'unit':>4s} target / ratio")
    print("-" * 110)
    kinematics(args)
    print()
    one_hour(args)
    print()
    spacing()
    print()
    spectrum(args)


def _one(func, arg) -> float:
    start = time.perf_counter()
    func(arg)
    return time.perf_counter() - start


if __name__ == "__main__":
    main()
