"""Per-step time of every resolution method x backend on the thesis arm, and pink + daqp.

Each run tracks circle, square and line paths in closed loop (``xdot = v_ref + K (p_ref - p)``,
exact integration of the returned velocity) and times every ``make_resolver(...).step`` call,
which includes the input checks, the Jacobian, the limit rows and the solve. If pink and
pinocchio are installed, the same paths run through pink + daqp (a planar RRP pinocchio model
of the thesis arm, with its joint and stroke limits and speed limits) in the same process.
A second table gives ``resolve_batch`` throughput.

Usage::

    python benchmarks/bench_resolvers.py            # quick (about 30-60 s)
    python benchmarks/bench_resolvers.py --steps 4000 --batch 1000000
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

import redundancy as rd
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400, help="steps per path")
    parser.add_argument("--paths", default="circle,square,line")
    parser.add_argument("--batch", type=int, default=200_000, help="problems for resolve_batch")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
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
    compiled = make_resolver("qp-pinv", ARM)._kernel is not None
    print(f"per-step time through make_resolver(...).step, paths {paths}, {args.steps} steps each")
    print(f"compiled task-exact kernel (qp-pinv, qp-condition on exact): {compiled}")
    print(
        f"{'method':<14}{'backend':<18}{'median us':>10}{'p99 us':>10}"
        f"{'rms err mm':>12}{'steps out':>10}"
    )
    for method, backend, med, p99, rms, out in rows:
        print(f"{method:<14}{backend:<18}{med:>10.1f}{p99:>10.1f}{rms:>12.3f}{out:>10d}")
    limited = [r for r in rows if r[0].startswith("qp-")]
    best = min(limited, key=lambda r: r[2])
    print(
        f"\nfastest limit-respecting: {best[0]} / {best[1]}: "
        f"median {best[2]:.1f} us (target <= 10), "
        f"p99 {best[3]:.1f} us (target <= 30)"
    )
    if pink_row is not None:
        print(
            f"pink + daqp median {pink_row[2]:.1f} us: "
            f"ratio {pink_row[2] / best[2]:.1f}x (target >= 5x)"
        )
    # batch throughput
    rng = np.random.default_rng(0)
    B = args.batch
    Q = LO + rng.uniform(size=(B, 3)) * (HI - LO)
    X = rng.normal(size=(B, 2)) * 0.1
    print(
        f"\nresolve_batch throughput, {B} random problems inside the limits "
        "(|xdot| ~ 0.1 m/s), best of 3"
    )
    print(f"{'method':<14}{'problems/s':>14}{'limited/relaxed %':>20}")
    for method in available_methods():
        if method == "condition" and B > 20000:
            Qm, Xm = Q[:20000], X[:20000]
        else:
            Qm, Xm = Q, X
        best_t = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            _, status = resolve_batch(method, ARM, Qm, Xm, 0.01)
            best_t = min(best_t, time.perf_counter() - t0)
        busy = 100.0 * np.mean([s.name != "MET" for s in status])
        print(f"{method:<14}{len(Qm) / best_t:>14.0f}{busy:>20.1f}")
    print("target: qp-dls >= 1,000,000 problems/s on one core")


if __name__ == "__main__":
    main()
