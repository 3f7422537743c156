"""Stress test: many random states and task velocities per method; count limit violations.

States are drawn at or inside the joint-and-stroke box (a share exactly on its faces and
corners), task velocities in random directions with magnitudes log-uniform from 1e-4 to 1e6
m/s (mostly unreachable). Each case goes through ``make_resolver(...).step`` (the project's
solver) and, separately, through ``resolve_batch``. A violation is ``q + qdot dt`` outside the
box, ``|qdot|`` over the speed limit, a valve flow over its rating or the pump over its budget
(tolerance 1e-9 relative), or a FAILED status. Limit-respecting methods must print 0. The
QP methods run on every available backend; ``max ms`` is the slowest single step (every solve
is bounded in time by the backend's ``SolveLimits``, so no step may hang).

Usage::

    python benchmarks/stress_resolvers.py                 # 100k cases per method x backend
    python benchmarks/stress_resolvers.py --cases 10000 --methods qp-dls --backends exact,daqp
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import redundancy as rd
from redundancy.precompile import precompile
from redundancy.resolvers import Status, available_backends, make_resolver, resolve_batch

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
LO = np.maximum(ARM.lower, CYL.joint_lower)
HI = np.minimum(ARM.upper, CYL.joint_upper)
TOL = 1e-9


def cases(n: int, seed: int):
    rng = np.random.default_rng(seed)
    Q = LO + rng.uniform(size=(n, 3)) * (HI - LO)
    edge = rng.uniform(size=n) < 0.2
    Q[edge] = np.where(rng.uniform(size=(int(edge.sum()), 3)) < 0.5, LO, HI)  # corners
    face = rng.uniform(size=n) < 0.2
    j = rng.integers(0, 3, size=int(face.sum()))
    Q[np.flatnonzero(face), j] = np.where(rng.uniform(size=j.size) < 0.5, LO[j], HI[j])
    angle = rng.uniform(-np.pi, np.pi, size=n)
    speed = 10.0 ** rng.uniform(-4, 6, size=n)
    X = speed[:, None] * np.c_[np.cos(angle), np.sin(angle)]
    dt = rng.choice([1e-3, 1e-2, 5e-2], size=n)
    return Q, X, dt


def violations(Q, qdot, dt):
    """Per-kind violation counts of a batch of answers."""
    Qn = Q + qdot * dt[:, None]
    box = np.any(Qn < LO - TOL, axis=1) | np.any(Qn > HI + TOL, axis=1)
    speed = np.any(np.abs(qdot) > ARM.velocity_limit + TOL, axis=1)
    lever = np.stack(
        [c.length_rate(Q[:, i]) * np.ones(len(Q)) for i, c in enumerate(CYL.cylinders)], axis=1
    )
    v = lever * qdot
    valve = np.any(np.abs(CYL.piston_area * v) > CYL.supply.valve_no_load_flow * (1 + TOL), axis=1)
    pump = np.where(v >= 0, (CYL.piston_area - CYL.annulus_area) * v, -CYL.annulus_area * v).sum(
        axis=1
    )
    pump_bad = pump > CYL.supply.pump_flow * (1 + TOL)
    return {
        "box": int(box.sum()),
        "speed": int(speed.sum()),
        "valve": int(valve.sum()),
        "pump": int(pump_bad.sum()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=100_000)
    parser.add_argument("--methods", default="qp-pinv,qp-dls,qp-condition,pinv")
    parser.add_argument("--backends", default=",".join(available_backends()))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    precompile()  # compile (or load) the kernels first: no step's time may include it
    Q, X, dt = cases(args.cases, args.seed)
    print(f"{args.cases} cases per method; violations (must be 0 for qp-* methods)")
    print(
        f"{'method':<14}{'path':<18}{'box':>8}{'speed':>8}{'valve':>8}{'pump':>8}"
        f"{'failed':>8}{'relaxed %':>11}{'time s':>8}{'max ms':>8}"
    )
    for method in args.methods.split(","):
        backends = args.backends.split(",") if method.startswith("qp-") else ["exact"]
        for backend in backends:
            r = make_resolver(method, ARM, backend=backend)
            out, slowest = [], 0.0
            t0 = time.perf_counter()
            for q, x, d in zip(Q, X, dt, strict=True):
                t1 = time.perf_counter()
                out.append(r.step(q, x, d))
                slowest = max(slowest, time.perf_counter() - t1)
            elapsed = time.perf_counter() - t0
            qdot = np.array([o.qdot for o in out])
            status = np.array([o.status for o in out], dtype=object)
            counts = violations(Q, qdot, dt)
            _row(method, f"step/{backend}", counts, status, elapsed, slowest)
        t0 = time.perf_counter()
        parts = [
            resolve_batch(method, ARM, Q[dt == d], X[dt == d], float(d)) for d in np.unique(dt)
        ]
        elapsed = time.perf_counter() - t0
        qdot = np.empty_like(Q)
        status = np.empty(len(Q), dtype=object)
        for d, (qd, st) in zip(np.unique(dt), parts, strict=True):
            qdot[dt == d], status[dt == d] = qd, st
        _row(method, "batch", violations(Q, qdot, dt), status, elapsed)


def _row(method, path, counts, status, elapsed, slowest=float("nan")):
    failed = int(np.sum(status == Status.FAILED))
    relaxed = 100.0 * np.mean(status == Status.TASK_RELAXED)
    print(
        f"{method:<14}{path:<18}{counts['box']:>8}{counts['speed']:>8}{counts['valve']:>8}"
        f"{counts['pump']:>8}{failed:>8}{relaxed:>11.1f}{elapsed:>8.1f}{slowest * 1e3:>8.1f}"
    )


if __name__ == "__main__":
    main()
