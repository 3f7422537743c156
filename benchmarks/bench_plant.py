"""Real-time factor of the hydraulic plant: one episode, a batch of episodes, step-size accuracy.

Run: ``python benchmarks/bench_plant.py [--duration 60] [--batches 1,8,32,64]``.

* Single episode: ``duration`` seconds at the default rates (1 kHz plant and joint servos,
  100 Hz ``advance`` calls), with a sinusoidal joint reference, on a fixed base, on a local
  sinusoidal heave/pitch base, and on ``redundancy.motion``'s moderate sea (analytic, and
  tabulated on the plant grid as the episode runner does).
  Prints the wall and process CPU time with their real-time factors (simulated / elapsed; the
  CPU figure is what one uncontended core gives when other jobs share the machine), and the
  median and p99 of one ``advance`` call (10 plant steps, ``time.perf_counter_ns``), the
  median cost of the base callable alone, and the real-time factor without it.
* Batch: ``BatchHydraulicPlant`` with B episodes; the real-time factor counts all of them
  (B * simulated / wall time).
* Accuracy: a 2 s open-loop run at 1, 2 and 5 kHz against 20 kHz (largest joint and pressure
  difference), which shows what the step size costs in accuracy, not only in stability.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from redundancy.plant import BatchHydraulicPlant, HydraulicPlant

Q0 = np.array([1.5, -1.5, 0.2])
AMPLITUDE = np.array([0.1, 0.15, 0.05])
OMEGA = 2 * math.pi * 0.2
CONTROL_DT = 0.01


class Samples:
    """Pose, velocity and acceleration arrays (the shape of ``MotionSamples``)."""

    def __init__(self, pose, velocity, acceleration):
        self.pose, self.velocity, self.acceleration = pose, velocity, acceleration


class SineBase:
    """Heave 0.1 m and pitch 0.03 rad at 0.2 Hz (a stand-in for the wave motion)."""

    def __init__(self):
        self.w = 2 * math.pi * 0.2

    def __call__(self, t):
        pose, vel, acc = (np.zeros((t.size, 6)) for _ in range(3))
        s, c = np.sin(self.w * t), np.cos(self.w * t)
        for col, amp in ((2, 0.1), (4, 0.03)):
            pose[:, col] = amp * s
            vel[:, col] = amp * self.w * c
            acc[:, col] = -amp * self.w**2 * s
        pose[:, 2] += 1.0
        return Samples(pose, vel, acc)


def references(n: int):
    t_end = CONTROL_DT * np.arange(1, n + 1)
    q_ref = Q0 + AMPLITUDE * np.sin(OMEGA * t_end)[:, None]
    qdot_ref = AMPLITUDE * OMEGA * np.cos(OMEGA * t_end)[:, None]
    return q_ref, qdot_ref


def single_episode(duration: float, base) -> tuple[float, np.ndarray]:
    plant = HydraulicPlant.thesis()
    n = int(round(duration / CONTROL_DT))
    q_ref, qdot_ref = references(n)
    plant.reset(Q0)
    calls = np.empty(n)
    clock = time.perf_counter_ns
    t = 0.0
    cpu = time.process_time()
    start = clock()
    for k in range(n):
        c0 = clock()
        t = plant.advance(t, CONTROL_DT, q_ref[k], qdot_ref[k], base).t
        calls[k] = (clock() - c0) / 1e3
    wall = (clock() - start) / 1e9
    return wall, time.process_time() - cpu, calls


def base_cost(base, calls: int = 2000) -> float:
    """Median cost [us] of one ``base(times)`` call for a 10-step interval (0 for None)."""
    if base is None:
        return 0.0
    times = np.empty(calls)
    offsets = np.arange(10) * 1e-3
    clock = time.perf_counter_ns
    for k in range(calls):
        c0 = clock()
        base(k * CONTROL_DT + offsets)
        times[k] = (clock() - c0) / 1e3
    return float(np.median(times))


def batch_episodes(batch: int, duration: float, base) -> float:
    plant = BatchHydraulicPlant.thesis(batch)
    n = int(round(duration / CONTROL_DT))
    q_ref, qdot_ref = references(n)
    offsets = np.linspace(-0.03, 0.03, batch)[:, None]
    plant.reset(Q0 + offsets)
    t = 0.0
    cpu = time.process_time()
    start = time.perf_counter()
    for k in range(n):
        t = plant.advance(
            t, CONTROL_DT, q_ref[k] + offsets, np.broadcast_to(qdot_ref[k], (batch, 3)), base
        ).t
    return time.perf_counter() - start, time.process_time() - cpu


def accuracy(rates=(1000.0, 2000.0, 5000.0), reference_rate=20000.0, seconds=2.0):
    def run(rate):
        plant = HydraulicPlant.thesis(rate=rate)
        plant.reset(Q0)
        t = 0.0
        for k in range(int(seconds / CONTROL_DT)):
            u = [0.4 * math.sin(0.05 * k), -0.3 * math.sin(0.07 * k), 0.5 * math.sin(0.09 * k)]
            s = plant.apply_valves(t, CONTROL_DT, u)
            t = s.t
        return s

    ref = run(reference_rate)
    rows = []
    for rate in rates:
        s = run(rate)
        rows.append(
            (rate, np.max(np.abs(s.q - ref.q)), np.max(np.abs(s.p_piston - ref.p_piston)) / 1e5)
        )
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=60.0, help="episode length [s]")
    parser.add_argument("--batches", default="1,8,32,64", help="batch sizes")
    parser.add_argument(
        "--batch-duration", type=float, default=10.0, help="batch episode length [s]"
    )
    args = parser.parse_args()

    HydraulicPlant.thesis()  # build (and cache) the compiled step before timing
    bases = [("fixed base", None), ("sine heave+pitch", SineBase())]
    from redundancy.motion import TabulatedMotion, platform_motion

    sea = platform_motion("moderate", seed=0)
    bases.append(("motion: moderate sea", sea.sample))
    # What the episode runner passes: the same motion tabulated once on the plant's 1 kHz grid.
    table = TabulatedMotion(sea, 0.0, 1e-3, int(round(args.duration / 1e-3)) + 1)
    bases.append(("  same, tabulated", table))

    engine = HydraulicPlant.thesis().engine
    print(f"plant engine: {engine}; plant 1 kHz, advance() at 100 Hz")
    print(f"\nsingle episode of {args.duration:g} s")
    print(
        f"{'base':24s} {'wall [s]':>9s} {'RTF':>7s} {'cpu [s]':>8s} {'RTF(cpu)':>9s} "
        f"{'median [us]':>12s} {'p99 [us]':>9s} {'RTF(median)':>12s} {'base() [us]':>12s} "
        f"{'RTF excl. base':>15s}"
    )
    for name, base in bases:
        wall, cpu, calls = single_episode(args.duration, base)
        median = np.median(calls)
        sampling = base_cost(base)
        print(
            f"{name:24s} {wall:9.3f} {args.duration / wall:7.1f} {cpu:8.3f} "
            f"{args.duration / cpu:9.1f} {median:12.1f} {np.percentile(calls, 99):9.1f} "
            f"{CONTROL_DT * 1e6 / median:12.1f} {sampling:12.1f} "
            f"{CONTROL_DT * 1e6 / (median - sampling):15.1f}"
        )

    print(f"\nbatch of episodes of {args.batch_duration:g} s (sine heave+pitch base, shared)")
    print(
        f"{'B':>5s} {'wall [s]':>9s} {'RTF (all)':>10s} {'cpu [s]':>8s} {'RTF(cpu)':>9s} "
        f"{'vs B=1':>7s}"
    )
    base_rtf = None
    for b in (int(x) for x in args.batches.split(",")):
        wall, cpu = batch_episodes(b, args.batch_duration, SineBase())
        rtf = b * args.batch_duration / wall
        base_rtf = base_rtf or rtf
        print(
            f"{b:5d} {wall:9.3f} {rtf:10.1f} {cpu:8.3f} {b * args.batch_duration / cpu:9.1f} "
            f"{rtf / base_rtf:7.2f}"
        )

    print("\nstep-size accuracy: 2 s open loop vs 20 kHz")
    print(f"{'rate [Hz]':>9s} {'max |dq|':>10s} {'max |dp| [bar]':>15s}")
    for rate, dq, dp in accuracy():
        print(f"{rate:9.0f} {dq:10.2e} {dp:15.3f}")


if __name__ == "__main__":
    main()
