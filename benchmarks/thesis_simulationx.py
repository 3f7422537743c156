"""The SimulationX run of thesis sec. 6.1 on this plant: tracking, piston pressures and flows.

Run: ``python benchmarks/thesis_simulationx.py [--out /tmp] [--duration 25] [--x 1.0]``.

The thesis moves the tool on ``Z = 1.1 +- 0.3 m`` at 0.1 Hz with X held, at 70 bar, from a
starting pose off the path, the third cylinder not controlled (fig. 6.3: set point from the
inverse kinematics eq. 3.18-3.21, a velocity-limited reference, the P/PI + feed-forward
regulator of fig. 5.4). Its results are figures 6.4-6.6, of which the text keeps: the rod sides
sit at 70 bar, the piston pressures rise little above the rod-side balance since there is no
payload, and the flows are "about 4 and 6 L/min" so the pump must give "at least 4 + 6 = 10
L/min". Those are the numbers compared here.

Frame. The SimulationX model's origin is not given. In this project's arm frame (joint 1 at
the origin) and within the sec. 6.2 joint limits and the cylinder strokes, X = 0.2 m is
reachable only for Y 1.65..2.03 m, so the path is run at ``--x`` (default 1.0 m), where the
whole Z range is inside the workspace with ``delta`` held at ``--delta`` (0.2 m, by its servo).

With this project's cylinder mounting (:func:`redundancy.actuators.thesis_cylinders`) the
path turns ``theta1`` by only ~6 deg and ``theta2`` by ~35 deg, so its steady flows stay near
1 L/min (the kinematic estimate ``A1 dc/dq qdot`` printed alongside confirms the plant's
flows); the 4-7 L/min of the thesis appear here during the approach from the starting pose.

Prints a table (thesis vs this plant, both joint-servo structures "pi-ff" and "model") and
saves ``thesis_simulationx.png`` into ``--out``: the figure 6.4 / 6.5 / 6.6 counterparts.
"""

from __future__ import annotations

import argparse
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import redundancy as rd  # noqa: E402
from redundancy.plant import HydraulicPlant  # noqa: E402

LPM = 60000.0  # [L/min] per [m^3/s]
CONTROL_DT = 0.01


def run(mode: str, duration: float, x_hold: float, delta: float, start_y: float):
    arm = rd.thesis_arm()
    plant = HydraulicPlant.thesis(servo_mode=mode)
    limit = 0.5 * arm.velocity_limit  # the velocity limitation block of fig. 6.3
    q_cmd = arm.inverse([x_hold, start_y], delta=delta)
    plant.reset(q_cmd)
    rows = []
    t = 0.0
    n = int(round(duration / CONTROL_DT))
    for _ in range(n):
        t_next = t + CONTROL_DT
        target = np.array([x_hold, 1.1 + 0.3 * math.sin(2 * math.pi * 0.1 * t_next)])
        q_des = arm.inverse(target, delta=delta)
        step = np.clip(q_des - q_cmd, -limit * CONTROL_DT, limit * CONTROL_DT)
        q_cmd = q_cmd + step
        s = plant.advance(t, CONTROL_DT, q_cmd, step / CONTROL_DT)
        t = s.t
        rows.append(
            (
                t,
                *target,
                *arm.forward(s.q),
                *(s.p_piston / 1e5),
                *(s.valve_flow * LPM),
                *(plant.cylinders.annulus_area * plant.cylinders.length_rates(s.q) * s.qdot * LPM),
                s.pump_flow * LPM,
                *s.saturation_fraction,
            )
        )
    return np.array(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default="/tmp", help="folder for thesis_simulationx.png")
    parser.add_argument("--duration", type=float, default=25.0, help="simulated time [s]")
    parser.add_argument("--x", type=float, default=1.0, help="held tool X [m] (see the docstring)")
    parser.add_argument("--delta", type=float, default=0.2, help="held prismatic joint [m]")
    parser.add_argument("--start-y", type=float, default=1.6, help="starting tool Y [m]")
    args = parser.parse_args()

    runs = {
        mode: run(mode, args.duration, args.x, args.delta, args.start_y)
        for mode in ("pi-ff", "model")
    }
    settle = 5.0
    print(
        f"thesis sec. 6.1 motion: Z = 1.1 +- 0.3 m at 0.1 Hz, X = {args.x} m, 70 bar; "
        f"{args.duration:g} s, statistics after {settle:g} s\n"
    )
    header = f"{'quantity':38s} {'thesis':>10s} " + " ".join(f"{m:>10s}" for m in runs)
    print(header)
    print("-" * len(header))

    def line(name, thesis, values):
        print(f"{name:38s} {thesis:>10s} " + " ".join(f"{v:10.3f}" for v in values))

    stats = {}
    for mode, r in runs.items():
        keep = r[:, 0] > settle
        err = r[keep, 3:5] - r[keep, 1:3]
        stats[mode] = {
            "rms_z": math.sqrt(np.mean(err[:, 1] ** 2)) * 1e3,
            "max_z": np.max(np.abs(err[:, 1])) * 1e3,
            "rms_x": math.sqrt(np.mean(err[:, 0] ** 2)) * 1e3,
            "p1": (r[keep, 5].min(), r[keep, 5].max()),
            "p2": (r[keep, 6].min(), r[keep, 6].max()),
            "q1": np.max(np.abs(r[keep, 8])),
            "q2": np.max(np.abs(r[keep, 9])),
            "rod1": np.max(np.abs(r[keep, 11])),
            "rod2": np.max(np.abs(r[keep, 12])),
            "pump": np.max(r[keep, 14]),
            "q1_all": np.max(np.abs(r[:, 8])),
            "q2_all": np.max(np.abs(r[:, 9])),
            "pump_all": np.max(r[:, 14]),
            "sat": np.max(r[keep, 15:18].mean(axis=0)) * 100,
        }
    rows = [
        ("tool Z error RMS [mm]", "-", "rms_z"),
        ("tool Z error max [mm]", "-", "max_z"),
        ("tool X error RMS [mm]", "-", "rms_x"),
        ("cyl 1 piston pressure min [bar]", "-", ("p1", 0)),
        ("cyl 1 piston pressure max [bar]", "-", ("p1", 1)),
        ("cyl 2 piston pressure min [bar]", "-", ("p2", 0)),
        ("cyl 2 piston pressure max [bar]", "-", ("p2", 1)),
        ("rod-side pressure [bar]", "70", None),
        ("cyl 1 peak piston-side flow [L/min]", "~4 or 6", "q1"),
        ("cyl 2 peak piston-side flow [L/min]", "~4 or 6", "q2"),
        ("cyl 1 peak rod-side flow [L/min]", "-", "rod1"),
        ("cyl 2 peak rod-side flow [L/min]", "-", "rod2"),
        ("peak pump flow [L/min]", "<= 10", "pump"),
        ("incl. approach: cyl 1 peak flow [L/min]", "~4 or 6", "q1_all"),
        ("incl. approach: cyl 2 peak flow [L/min]", "~4 or 6", "q2_all"),
        ("incl. approach: peak pump flow [L/min]", "<= 10", "pump_all"),
        ("valve saturation time [%]", "-", "sat"),
    ]
    for name, thesis, key in rows:
        if key is None:
            values = [70.0 for _ in runs]
        elif isinstance(key, tuple):
            values = [stats[m][key[0]][key[1]] for m in runs]
        else:
            values = [stats[m][key] for m in runs]
        line(name, thesis, values)
    # Independent check of the flows: A1 dc/dq qdot along the inverse-kinematics path.
    arm, cyl = rd.thesis_arm(), rd.thesis_cylinders()
    ts = np.linspace(settle, args.duration, 2001)
    qs = np.array(
        [
            arm.inverse([args.x, 1.1 + 0.3 * math.sin(0.2 * math.pi * t)], delta=args.delta)
            for t in ts
        ]
    )
    qdots = np.gradient(qs, ts, axis=0)
    kin = np.array([cyl.valve_flows(q, qd) for q, qd in zip(qs, qdots, strict=True)]) * LPM
    print(
        f"{'kinematic A1 dc/dq qdot, cyl 1 / 2 [L/min]':38s} {'-':>10s} "
        f"{np.max(np.abs(kin[:, 0])):10.3f} {np.max(np.abs(kin[:, 1])):10.3f}"
    )
    a1, a2 = cyl.piston_area[0], cyl.annulus_area[0]
    print(
        f"\nunloaded balance pressure Ps A2/A1 = {70 * a2 / a1:.1f} bar "
        "(the no-payload level of fig. 6.5)"
    )

    r = runs["pi-ff"]
    m = runs["model"]
    fig, axes = plt.subplots(3, 1, figsize=(9, 10), sharex=True)
    ax = axes[0]
    ax.plot(r[:, 0], r[:, 2], "k--", label="Z set point")
    ax.plot(r[:, 0], r[:, 4], label="Z actual (pi-ff)")
    ax.plot(m[:, 0], m[:, 4], label="Z actual (model)", alpha=0.8)
    ax.plot(r[:, 0], r[:, 1], "k:", label="X set point")
    ax.plot(r[:, 0], r[:, 3], label="X actual (pi-ff)")
    ax.set_ylabel("tool [m]")
    ax.set_title("cf. thesis fig. 6.4: tool point set point vs actual")
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    ax = axes[1]
    for i in range(2):
        ax.plot(r[:, 0], r[:, 5 + i], label=f"cylinder {i + 1} piston side")
    ax.axhline(70.0, color="k", ls="--", label="rod sides (supply)")
    ax.axhline(70 * a2 / a1, color="gray", ls=":", label="unloaded balance Ps A2/A1")
    ax.set_ylabel("pressure [bar]")
    ax.set_title("cf. thesis fig. 6.5: oil pressure (pi-ff)")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[2]
    for i in range(2):
        ax.plot(r[:, 0], r[:, 8 + i], label=f"cylinder {i + 1} piston side")
        ax.plot(r[:, 0], r[:, 11 + i], ls="--", label=f"cylinder {i + 1} rod side")
    ax.plot(r[:, 0], r[:, 14], "k", lw=1, label="pump")
    ax.axhline(10.0, color="r", ls=":", label="pump capacity 10 L/min")
    ax.set_ylabel("flow [L/min]")
    ax.set_xlabel("time [s]")
    ax.set_title("cf. thesis fig. 6.6: oil flow (pi-ff)")
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    fig.tight_layout()
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "thesis_simulationx.png")
    fig.savefig(path, dpi=110)
    print(f"\nplot saved to {path}")


if __name__ == "__main__":
    main()
