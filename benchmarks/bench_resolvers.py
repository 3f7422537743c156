"""Per-step time of every resolution method x backend on the thesis arm, and pink + daqp.

Each run tracks circle, square and line paths in closed loop (``xdot = v_ref + K (p_ref - p)``,
exact integration of the returned velocity) and times every ``make_resolver(...).step`` call,
which includes the input checks, the Jacobian, the limit rows and the solve. If pink and
pinocchio are installed, the same paths run through pink + daqp (a planar RRP pinocchio model
of the thesis arm, with its joint and stroke limits and speed limits) in the same process.
A second table times single steps on the *hard* workload (random configurations over the whole
joint range, |xdot| ~ 0.3 m/s, so most steps meet a limit or relax the task). A third gives
``resolve_batch`` throughput on the benign and the hard workload, and the largest deviation of
the batch's answers from the single-step path on the same problems.

Usage::

    python benchmarks/bench_resolvers.py            # quick (a few minutes on a small machine)
    python benchmarks/bench_resolvers.py --steps 4000 --batch 1000000
    python benchmarks/bench_resolvers.py --only-batch --batch 100000   # the batch table alone
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import redundancy as rd
from redundancy.precompile import precompile
from redundancy.resolvers import available_backends, available_methods, make_resolver, resolve_batch

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
LO = np.maximum(ARM.lower, CYL.joint_lower)
HI = np.minimum(ARM.upper, CYL.joint_upper)
DT = 0.02  # path sampling [s]; the compute per step does not depend on it
GAIN = 5.0


def path(name: str, steps: int):
    """Reference points and velocities (arm base frame) of one path over ``steps`` samples."""
    t = np.arange(steps) * DT
    T = steps * DT
    if name == "circle":
        w = 2 * np.pi / T
        p = np.c_[0.9 + 0.3 * np.cos(w * t), 1.2 + 0.3 * np.sin(w * t)]
    elif name == "square":
        corners = np.array([[0.7, 0.9], [1.2, 0.9], [1.2, 1.4], [0.7, 1.4], [0.7, 0.9]])
        s = np.linspace(0, 4, steps, endpoint=False)
        k = np.floor(s).astype(int)
        p = corners[k] + (s - k)[:, None] * (corners[k + 1] - corners[k])
    elif name == "line":
        p = np.c_[np.full(steps, 1.0), 1.6 - 0.8 * 0.5 * (1 - np.cos(2 * np.pi * t / T))]
    else:
        raise ValueError(name)
    v = np.gradient(p, DT, axis=0)
    return p, v


def run_resolver(method: str, backend: str, name: str, steps: int):
    p, v = path(name, steps)
    r = make_resolver(method, ARM, backend=backend)
    q = ARM.inverse(p[0], delta=0.2)
    times = np.empty(steps)
    errors = np.empty(steps)
    outside = 0
    clock = time.perf_counter
    for k in range(steps):
        e = p[k] - ARM.forward(q)
        errors[k] = np.hypot(*e)
        xdot = v[k] + GAIN * e
        t0 = clock()
        res = r.step(q, xdot, DT)
        times[k] = clock() - t0
        q = q + res.qdot * DT
        outside += bool(np.any(q < LO - 1e-9) or np.any(q > HI + 1e-9))
    return times, errors, outside


def run_hard(method: str, backend: str, problems: int, seed: int = 1):
    """Per-step times on random configurations and task velocities (each a fresh problem)."""
    rng = np.random.default_rng(seed)
    Q = LO + rng.uniform(size=(problems, 3)) * (HI - LO)
    X = rng.normal(size=(problems, 2)) * 0.3
    r = make_resolver(method, ARM, backend=backend)
    times = np.empty(problems)
    busy = 0
    clock = time.perf_counter
    for k in range(problems):
        t0 = clock()
        res = r.step(Q[k], X[k], DT)
        times[k] = clock() - t0
        busy += res.status.name != "MET"
    return times, busy


def workload(kind: str, size: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``benign``: inside the limits, |xdot| ~ 0.1 m/s; ``hard``: whole range, |xdot| ~ 0.3."""
    rng = np.random.default_rng(seed)
    Q = LO + rng.uniform(size=(size, 3)) * (HI - LO)
    X = rng.normal(size=(size, 2)) * (0.1 if kind == "benign" else 0.3)
    return Q, X


def batch_deviation(method: str, Q: np.ndarray, X: np.ndarray) -> float:
    """Largest |qdot_batch - qdot_single| over the problems (single steps from a cold start)."""
    qdot, _ = resolve_batch(method, ARM, Q, X, 0.01)
    r = make_resolver(method, ARM)
    worst = 0.0
    for k in range(len(Q)):
        r.reset()
        worst = max(worst, float(np.max(np.abs(r.step(Q[k], X[k], 0.01).qdot - qdot[k]))))
    return worst


def pink_model():
    """A planar RRP pinocchio model of the thesis arm (z axes out of the plane)."""
    import pinocchio as pin

    m = pin.Model()
    l1, l2, l3 = ARM.lengths
    j1 = m.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "theta1")
    j2 = m.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([l1, 0.0, 0.0])), "theta2")
    j3 = m.addJoint(
        j2, pin.JointModelPX(), pin.SE3(np.eye(3), np.array([l2 + l3, 0.0, 0.0])), "delta"
    )
    for j in (j1, j2, j3):
        m.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.05), pin.SE3.Identity())
    m.addFrame(pin.Frame("tool", j3, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    m.lowerPositionLimit = LO.copy()
    m.upperPositionLimit = HI.copy()
    m.velocityLimit = np.array(ARM.velocity_limit)
    return m


def run_pink(name: str, steps: int):
    import pink
    from pink.limits import ConfigurationLimit, VelocityLimit
    from pink.tasks import FrameTask

    model = pink_model()
    data = model.createData()
    p, v = path(name, steps)
    q = ARM.inverse(p[0], delta=0.2)
    configuration = pink.Configuration(model, data, q)
    task = FrameTask("tool", position_cost=1.0, orientation_cost=0.0)
    limits = [ConfigurationLimit(model), VelocityLimit(model)]
    target = configuration.get_transform_frame_to_world("tool").copy()
    times = np.empty(steps)
    errors = np.empty(steps)
    outside = 0
    clock = time.perf_counter
    for k in range(steps):
        e = p[k] - ARM.forward(q)
        errors[k] = np.hypot(*e)
        goal = p[k] + (v[k] + GAIN * e) * DT  # the same task velocity, as a one-step target
        t0 = clock()
        configuration.update(q)
        target.translation = np.array([goal[0], goal[1], 0.0])
        task.set_target(target)
        qdot = pink.solve_ik(configuration, [task], DT, solver="daqp", limits=limits)
        times[k] = clock() - t0
        q = q + qdot * DT
        outside += bool(np.any(q < LO - 1e-9) or np.any(q > HI + 1e-9))
    return times, errors, outside


def step_tables(args: argparse.Namespace) -> None:
    """Per-step times along the paths and on the hard workload, every method x backend."""
    paths = args.paths.split(",")
    rows = []
    for method in available_methods():
        backends = available_backends() if method.startswith("qp-") else ["-"]
        for backend in backends:
            t_all, e_all, out_all = [], [], 0
            for name in paths:
                t, e, out = run_resolver(
                    method, "exact" if backend == "-" else backend, name, args.steps
                )
                t_all.append(t[20:])  # drop first-call warm-up (imports, workspace set-up)
                e_all.append(e[200:])
                out_all += out
            t = np.concatenate(t_all) * 1e6
            e = np.concatenate(e_all)
            rows.append(
                (
                    method,
                    backend,
                    np.median(t),
                    np.percentile(t, 99),
                    np.sqrt(np.mean(e**2)) * 1e3,
                    out_all,
                )
            )
    pink_row = None
    try:
        t_all, e_all, out_all = [], [], 0
        for name in paths:
            t, e, out = run_pink(name, args.steps)
            t_all.append(t[20:])
            e_all.append(e[200:])
            out_all += out
        t = np.concatenate(t_all) * 1e6
        e = np.concatenate(e_all)
        pink_row = (
            "pink",
            "daqp",
            np.median(t),
            np.percentile(t, 99),
            np.sqrt(np.mean(e**2)) * 1e3,
            out_all,
        )
        rows.append(pink_row)
    except ImportError as exc:
        print(f"pink not available: {exc}")
    compiled = make_resolver("qp-pinv", ARM).compiled
    print(f"per-step time through make_resolver(...).step, paths {paths}, {args.steps} steps each")
    print(f"compiled step kernel (project solver): {compiled}")
    print(
        f"{'method':<14}{'backend':<18}{'median us':>10}{'p99 us':>10}"
        f"{'rms err mm':>12}{'steps out':>10}"
    )
    for method, backend, med, p99, rms, out in rows:
        print(f"{method:<14}{backend:<18}{med:>10.1f}{p99:>10.1f}{rms:>12.3f}{out:>10d}")
    limited = [r for r in rows if r[0].startswith("qp-") and r[1] == "exact"]
    best = min(limited, key=lambda r: r[2])
    worst_p99 = max(r[3] for r in limited)
    print(
        f"\nproject solver, QP methods: fastest median {best[2]:.1f} us ({best[0]}), "
        f"worst p99 {worst_p99:.1f} us (targets <= 10 and <= 30)"
    )
    if pink_row is not None:
        print(
            f"pink + daqp median {pink_row[2]:.1f} us: "
            f"ratio {pink_row[2] / best[2]:.1f}x (target >= 10x)"
        )

    print(f"\nhard workload: {args.hard} random problems over the whole joint range, |xdot| ~ 0.3")
    print(f"{'method':<14}{'backend':<18}{'median us':>10}{'p99 us':>10}{'not MET %':>11}")
    for method in available_methods():
        backends = ["exact"] if not method.startswith("qp-") else available_backends()
        for backend in backends:
            t, busy = run_hard(method, backend, args.hard)
            t = t[20:] * 1e6
            print(
                f"{method:<14}{backend:<18}{np.median(t):>10.1f}{np.percentile(t, 99):>10.1f}"
                f"{100.0 * busy / args.hard:>11.1f}"
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400, help="steps per path")
    parser.add_argument("--paths", default="circle,square,line")
    parser.add_argument("--batch", type=int, default=200_000, help="problems for resolve_batch")
    parser.add_argument("--hard", type=int, default=2000, help="single steps, hard workload")
    parser.add_argument(
        "--check", type=int, default=2000, help="problems compared batch against single"
    )
    parser.add_argument(
        "--only-batch", action="store_true", help="only the resolve_batch table"
    )
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    precompile()  # compile (or load) the kernels first: no timed step may include it
    if not args.only_batch:
        step_tables(args)

    B = args.batch
    print(f"\nresolve_batch, {B} problems per workload, best of 3, one thread")
    print(
        f"{'method':<14}{'workload':<10}{'problems/s':>14}{'not MET %':>11}"
        f"{'max |batch - single|':>22}"
    )
    for method in available_methods():
        for kind in ("benign", "hard"):
            Q, X = workload(kind, B)
            best_t = np.inf
            for _ in range(3):
                t0 = time.perf_counter()
                _, status = resolve_batch(method, ARM, Q, X, 0.01)
                best_t = min(best_t, time.perf_counter() - t0)
            busy = 100.0 * np.mean([s.name != "MET" for s in status])
            deviation = batch_deviation(method, Q[: args.check], X[: args.check])
            print(
                f"{method:<14}{kind:<10}{B / best_t:>14.0f}{busy:>11.1f}{deviation:>22.1e}"
            )
    print("targets: qp-dls >= 1,000,000 problems/s on one core; deviation <= 1e-12")


if __name__ == "__main__":
    main()
