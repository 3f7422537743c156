"""Time one MPC step (``MPCController.command``) at the default horizon, warm and cold.

Workloads (kinematic loop, exact preview, 100 Hz):

* ``heave``: a world-fixed point seen from a heaving base, i.e. an arm-frame target moving
  vertically with a JONSWAP-like two-tone heave of about 0.2 m significant height (no limit
  active);
* ``limits``: a circle too fast for the joint-speed and flow limits (limits active, the task
  relaxed), which exercises the active-set changes.

For every backend and workload the script prints the median and 99th percentile of the wall
time per call [us] (``time.perf_counter``) and of the CPU time of the calling thread
(``time.thread_time``, which excludes the time the process waits for a core when the machine
is shared), and the mean QP iterations per call, warm-started (the default) and cold (a fresh
workspace and a linearisation about the measured joints on every call).

Targets: median <= 1 ms and p99 <= 3 ms at the default horizon with the default backend.

A second table (``--problems``) solves random problems per backend: a configuration anywhere in
the joint box, a target anywhere around the arm (often unreachable), four ticks each; it counts
the plans with a node outside the joint box or a velocity over its limit (tolerance 1e-9), the
commanded intervals that break any limit's rows, and FAILED statuses. All must be zero.

Usage::

    python benchmarks/bench_mpc.py            # quick: 1000 steps per case (~60 s)
    python benchmarks/bench_mpc.py --steps 5000 --backends daqp
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import redundancy as rd
from redundancy.controller import Observation
from redundancy.limits import default_limits
from redundancy.mpc import make_mpc
from redundancy.resolvers import Status

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
DT = 0.01


def heave_target(t: np.ndarray | float) -> np.ndarray:
    """Arm-frame target of a world-fixed point above a heaving base [m]."""
    t = np.asarray(t, dtype=float)
    heave = 0.07 * np.sin(2 * math.pi * 0.45 * t) + 0.03 * np.sin(2 * math.pi * 0.62 * t + 1.0)
    return np.stack([np.full_like(t, 1.25), 1.05 - heave], -1)


def fast_circle(t: np.ndarray | float) -> np.ndarray:
    """A circle beyond the speed and flow limits [m]."""
    t = np.asarray(t, dtype=float)
    w = 2 * math.pi * 1.0
    return np.stack([1.25 + 0.25 * np.sin(w * t), 1.05 + 0.25 * np.cos(w * t)], -1)


WORKLOADS = {"heave": heave_target, "limits": fast_circle}


def run(backend: str, path, steps: int, warm: bool) -> dict[str, float]:
    """Time ``steps`` controller calls; returns the statistics of one table row."""
    mpc = make_mpc(ARM, CYL, backend=backend, warm_start=warm, cold_iterations=1 if not warm else 3)
    q = ARM.inverse(path(0.0), delta=0.2)
    mpc.reset(q)
    wall, cpu, iters = [], [], []
    relaxed = 0
    offsets = DT * np.arange(1, mpc.horizon + 1)
    for k in range(steps):
        t = k * DT
        obs = Observation(t, DT, q, path(t), np.zeros(2), path(t + offsets), None)
        w0, c0 = time.perf_counter(), time.thread_time()
        cmd = mpc.command(obs)
        c1, w1 = time.thread_time(), time.perf_counter()
        if k >= 5:  # after the cold start
            wall.append(w1 - w0)
            cpu.append(c1 - c0)
            iters.append(mpc.plan.iterations if mpc.plan is not None else 0)
            relaxed += cmd.status.name == "TASK_RELAXED"
        q = cmd.q_ref
    wall_us, cpu_us = np.array(wall) * 1e6, np.array(cpu) * 1e6
    return {
        "wall_med": float(np.median(wall_us)),
        "wall_p99": float(np.percentile(wall_us, 99)),
        "cpu_med": float(np.median(cpu_us)),
        "cpu_p99": float(np.percentile(cpu_us, 99)),
        "iters": float(np.mean(iters)),
        "relaxed": relaxed / len(wall),
        "variables": mpc.qp.n * mpc.qp.N,
    }


def plan_violations(backend: str, problems: int, seed: int = 0) -> dict[str, int]:
    """Random problems (module docstring); counts of plans that leave a hard limit."""
    rng = np.random.default_rng(seed)
    lower = np.maximum(ARM.lower, CYL.joint_lower)
    upper = np.minimum(ARM.upper, CYL.joint_upper)
    limits = default_limits(ARM, CYL)
    mpc = make_mpc(ARM, CYL, backend=backend)
    counts = {"plans": 0, "box": 0, "speed": 0, "rows": 0, "failed": 0}
    tol = 1e-9
    for _ in range(problems // 4):
        q = lower + rng.uniform(size=3) * (upper - lower)
        target = rng.uniform([-1.5, -0.5], [2.5, 2.5])
        mpc.reset(q)
        for k in range(4):
            cmd = mpc.command(Observation(k * DT, DT, q, target, np.zeros(2), None, None))
            plan = mpc.plan
            counts["plans"] += 1
            counts["failed"] += cmd.status is Status.FAILED
            if plan is None:  # no plan this tick (a failed solve holds the last command)
                q = cmd.q_ref
                continue
            counts["box"] += bool(
                np.any(plan.q[1:] < lower - tol) or np.any(plan.q[1:] > upper + tol)
            )
            counts["speed"] += bool(np.any(np.abs(plan.qdot) > ARM.velocity_limit * (1 + tol)))
            broken = False
            for limit in limits:
                rows = limit.rows(q, DT)
                h = rows.h[0]
                broken |= bool(np.any(rows.G[0] @ plan.qdot[0] > h + tol * (1 + np.abs(h))))
            counts["rows"] += broken
            q = cmd.q_ref
    return counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--backends", default="daqp,proxsuite")  # osqp: --backends osqp
    parser.add_argument(
        "--problems", type=int, default=2000, help="random problems per backend (plan check)"
    )
    args = parser.parse_args()
    backends = [b for b in args.backends.split(",") if b]
    mpc = make_mpc(ARM, CYL)
    print(
        f"default horizon {mpc.horizon_time:.2f} s: {mpc.grid.intervals} intervals "
        f"({mpc.grid.durations[0] * 1e3:.0f} ms then {mpc.grid.durations[1] * 1e3:.0f} ms), "
        f"{mpc.qp.n * mpc.qp.N} variables; {args.steps} steps per row"
    )
    head = (
        f"{'backend':<10} {'workload':<8} {'start':<5} {'wall med':>9} {'wall p99':>9} "
        f"{'cpu med':>8} {'cpu p99':>8} {'QP iters':>8} {'relaxed':>8}"
    )
    print(head)
    print("-" * len(head))
    results = {}
    for backend in backends:
        for name, path in WORKLOADS.items():
            for warm in (True, False):
                r = run(backend, path, args.steps, warm)
                results[(backend, name, warm)] = r
                print(
                    f"{backend:<10} {name:<8} {'warm' if warm else 'cold':<5} "
                    f"{r['wall_med']:9.0f} {r['wall_p99']:9.0f} {r['cpu_med']:8.0f} "
                    f"{r['cpu_p99']:8.0f} {r['iters']:8.2f} {r['relaxed']:8.1%}"
                )
    if "daqp" in backends:
        heave = results[("daqp", "heave", True)]
        limits = results[("daqp", "limits", True)]
        worst_med = max(heave["cpu_med"], limits["cpu_med"])
        worst_p99 = max(heave["cpu_p99"], limits["cpu_p99"])
        print(
            f"\ntarget (daqp, warm, CPU time): median {worst_med:.0f} us <= 1000 us: "
            f"{'met' if worst_med <= 1000 else 'SHORT'}; p99 {worst_p99:.0f} us <= 3000 us: "
            f"{'met' if worst_p99 <= 3000 else 'SHORT'}"
        )
        for name in WORKLOADS:
            w, c = results[("daqp", name, True)], results[("daqp", name, False)]
            print(
                f"warm start ({name}): {w['iters']:.2f} vs {c['iters']:.2f} QP iterations "
                f"per step cold ({c['iters'] / max(w['iters'], 1e-9):.1f}x)"
            )

    if args.problems:
        print(f"\nplan check: {args.problems} random problems per backend (all must be 0)")
        print(f"{'backend':<10}{'plans':>8}{'box':>6}{'speed':>7}{'rows':>6}{'failed':>8}")
        for backend in backends:
            c = plan_violations(backend, args.problems)
            print(
                f"{backend:<10}{c['plans']:>8}{c['box']:>6}{c['speed']:>7}{c['rows']:>6}"
                f"{c['failed']:>8}"
            )


if __name__ == "__main__":
    main()
