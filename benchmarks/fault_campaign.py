"""Fault campaign: every fault kind at two sizes and onsets, on the hydraulic plant.

Each fault is injected into episodes of the hydraulic plant in a moderate sea and compared with
the same episode without faults: every kind at two sizes and onsets on the circle with
``qp-dls`` and on the square with the MPC, and at one on the held point with ``qp-dls`` and on
the square with ``qp-condition``. One table row per episode:

* ``det``/``delay``: whether a monitor raised an alarm for the fault, and after how long [s];
* ``mode``: the degraded mode it brought (:mod:`redundancy.faults.session`);
* ``err_in``/``err_out``: the worst tool error [mm] while the fault acts and after it clears;
* ``exc``: steps of the true state past a joint limit or stroke end; ``cmd``: steps of the
  commands past one (must be 0);
* ``stop_N``: the largest end-stop force [N] (the cylinders' rated force is ``A_1 P_s``);
* ``nan``: any non-finite number in the time series (or an exception);
* ``rec``: recovered, i.e. the 1 s RMS tool error back, and staying to the episode's end (at
  least 1 s), within twice the fault-free episode's RMS error within 10 s of the fault
  clearing, and after how long [s];
* ``false``: alarms not attributable to the fault.

With ``--false-alarms`` it runs instead the monitors' false-alarm check: fault-free episodes
of 60 s with the monitors on (ten per method, ``qp-dls`` and the MPC, each a different path,
sea and seed), one row per episode with every alarm raised; the target is none.

Usage::

    python benchmarks/fault_campaign.py            # the full campaign (94 episodes)
    python benchmarks/fault_campaign.py --quick    # one size per kind, circle, qp-dls only
    python benchmarks/fault_campaign.py --false-alarms --workers 2
"""

from __future__ import annotations

import argparse
import math
import os
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from redundancy import thesis_cylinders
from redundancy.episode import Scenario, run_episode
from redundancy.faults import FAULT_KINDS, Fault, parse_faults

RECOVERY_WINDOW = 10.0
"""Time after a fault clears within which the episode must recover [s]."""

SIZES: dict[str, tuple[float | None, float | None]] = {
    "imu-dropout": (None, None),
    "imu-frozen": (None, None),
    "imu-accel-bias": (2.0, -4.0),
    "imu-gyro-bias": (0.1, -0.3),
    "imu-saturation": (5.0, 8.0),
    "imu-spikes": (5.0, -10.0),
    "joint-jump": (0.05, -0.1),
    "joint-stuck": (None, None),
    "joint-noise": (0.005, 0.02),
    "supply-drop": (0.5, 0.2),
    "valve-stuck": (0.2, -0.5),
    "valve-gain": (0.3, 0.1),
    "leakage": (0.1, 1.0),
    "overrun": (1.0, 3.0),
    "jitter": (0.5, 0.9),
}
"""Two sizes per kind (``None``: the kind has none)."""


def _faults(variants: int) -> list[Fault]:
    out = []
    for kind in FAULT_KINDS:
        for v, (onset, duration) in enumerate(((4.0, 2.0), (5.0, 1.0))[:variants]):
            out.append(Fault(kind, onset=onset, duration=duration, size=SIZES[kind][v]))
    return out


def _cases(quick: bool) -> list[tuple[str, str, Fault | None]]:
    cases: list[tuple[str, str, Fault | None]] = []
    if quick:
        combos = [("circle", "qp-dls", 1)]
    else:
        combos = [
            ("circle", "qp-dls", 2),
            ("square", "mpc", 2),
            ("hold", "qp-dls", 1),
            ("square", "qp-condition", 1),
        ]
    for path, method, variants in combos:
        cases.append((path, method, None))
        cases += [(path, method, f) for f in _faults(variants)]
    return cases


FALSE_ALARM_PATHS = ("hold", "circle", "square", "line-vertical", "line-horizontal")
FALSE_ALARM_SEAS = ("calm", "moderate", "rough")
FALSE_ALARM_EPISODES = 10
"""Fault-free episodes per method of the false-alarm check (path, sea and seed vary)."""


def _scenario(
    path: str,
    method: str,
    fault: Fault | None,
    duration: float,
    sea: str = "moderate",
    seed: int = 0,
) -> Scenario:
    controller = "mpc" if method == "mpc" else "reactive"
    return Scenario(
        method=method,
        controller=controller,
        plant="hydraulic",
        trajectory=path,
        sea_state=sea,
        seed=seed,
        duration=duration,
        settle=2.0,
        warmup=60.0,
        faults=() if fault is None else (fault,),
    )


def _run(args: tuple) -> dict:
    path, method, fault, duration, *where = args
    scenario = _scenario(path, method, fault, duration, *where)
    row: dict = {"path": path, "method": method, "fault": "" if fault is None else fault.spec}
    try:
        result = run_episode(scenario, monitor=True)
    except Exception as exc:  # an exception is a campaign failure: reported, not hidden
        row["exception"] = f"{type(exc).__name__}: {exc}"
        return row
    err = np.linalg.norm(result.error_plane, axis=1)
    series = (result.q, result.q_command, result.qdot_command, result.error_plane)
    row["nan"] = not all(np.all(np.isfinite(a)) for a in series)
    row["time"] = result.time
    row["err"] = err
    row["exc"] = int(result.metrics["violation_steps"])
    row["cmd"] = int(result.metrics["cmd_violation_steps"])
    row["stop"] = float(np.max(result.end_stop_force)) if result.end_stop_force is not None else 0.0
    row["events"] = result.events
    return row


def _rolling_rms(err: np.ndarray, width: int) -> np.ndarray:
    kernel = np.ones(width) / width
    return np.sqrt(np.convolve(err**2, kernel, mode="full")[: len(err)])


def _summarise(row: dict, baseline: dict, dt: float) -> dict:
    if "exception" in row:
        return {**row, "det": "-", "rec": "-"}
    events = [e for e in row["events"] if e.fault]
    false = [e for e in row["events"] if not e.fault]
    event = events[0] if events else None
    time_, err = row["time"], row["err"]
    out = {**row, "false": len(false)}
    if event is None:  # the fault-free reference
        out.update(
            det="",
            delay=math.nan,
            mode="",
            err_in=math.nan,
            err_out=float(err[time_ >= 2.0].max()),
            rec="",
        )
        return out
    during = (time_ >= event.onset) & (time_ < event.end)
    after = time_ >= event.end
    base_rms = math.sqrt(float(np.mean(baseline["err"][baseline["time"] >= 2.0] ** 2)))
    rolling = _rolling_rms(err, int(round(1.0 / dt)))
    # recovered from the first instant after which the error stays within twice the baseline's
    bad_after = after & (rolling > 2.0 * base_rms)
    last_bad = time_[bad_after].max() if bad_after.any() else event.end - 0.01
    settled = time_ > last_bad
    ok = settled & (time_ <= event.end + RECOVERY_WINDOW) & after
    recovered = bool(ok.any()) and time_[-1] - last_bad >= 1.0
    out.update(
        det="yes" if math.isfinite(event.detected_at) else "no",
        delay=event.delay,
        mode=event.mode,
        err_in=float(err[during].max()) if during.any() else math.nan,
        err_out=float(err[after].max()) if after.any() else math.nan,
        rec="yes" if recovered else "no",
        rec_t=float(time_[ok][0] - event.end) if recovered else math.nan,
    )
    return out


def _verdict(summaries: list[dict]) -> None:
    """One line per figure the campaign must show, with ``met`` or ``SHORT``."""
    faulted = [s for s in summaries if s["fault"] and "exception" not in s]
    sensor = [s for s in faulted if parse_faults(s["fault"])[0].group in ("imu", "joint")]
    checks = [
        ("no NaN or exception", sum(1 for s in summaries if "exception" in s or s.get("nan"))),
        ("commanded limit violations", sum(s.get("cmd", 0) for s in summaries)),
        ("actual excursion steps", sum(s.get("exc", 0) for s in summaries)),
        ("faults not detected", sum(1 for s in faulted if s["det"] != "yes")),
        (
            "sensor faults detected later than 0.5 s",
            sum(1 for s in sensor if not s["delay"] <= 0.5),
        ),
        ("episodes not recovered within 10 s", sum(1 for s in faulted if s["rec"] != "yes")),
        ("alarms not attributable to the fault", sum(s.get("false", 0) for s in summaries)),
    ]
    print()
    for name, count in checks:
        print(f"{name:42} {count:>4}  ({'met' if count == 0 else 'SHORT'})")


def _fmt(value: float, scale: float = 1.0, digits: int = 0) -> str:
    return "-" if not math.isfinite(value) else f"{value * scale:.{digits}f}"


def _map(jobs: list[tuple], workers: int) -> list[dict]:
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            return list(pool.map(_run, jobs))
    return [_run(job) for job in jobs]


def false_alarms(workers: int, duration: float, first_seed: int = 0) -> None:
    """The false-alarm check of the module docstring: prints one row per episode.

    Episode ``i`` uses seed ``first_seed + i``: the reported check is seeds 0-9; the monitors'
    limits were tuned on seeds 10-19 (``--first-seed 10``).
    """
    start = time.perf_counter()
    jobs = [
        (
            FALSE_ALARM_PATHS[i % len(FALSE_ALARM_PATHS)], method, None, duration,
            FALSE_ALARM_SEAS[i % len(FALSE_ALARM_SEAS)], first_seed + i,
        )
        for method in ("qp-dls", "mpc")
        for i in range(FALSE_ALARM_EPISODES)
    ]
    rows = _map(jobs, workers)
    header = f"{'method':7} {'path':16} {'sea':9} {'seed':>4} {'alarms':>6}  reasons"
    print(header)
    print("-" * len(header))
    total = 0
    for job, row in zip(jobs, rows, strict=True):
        if "exception" in row:
            print(f"{row['method']:7} {row['path']:16} {job[4]:9} {job[5]:>4} EXCEPTION "
                  f"{row['exception']}")
            total += 1
            continue
        events = row["events"]
        total += len(events)
        reasons = ", ".join(sorted({e.detector for e in events})) or "-"
        print(f"{row['method']:7} {row['path']:16} {job[4]:9} {job[5]:>4} {len(events):>6}  "
              f"{reasons}")
    verdict = "met" if total == 0 else "SHORT"
    print(
        f"\nfalse alarms over {len(rows)} fault-free episodes of {duration:g} s: {total} "
        f"(target 0: {verdict}); {time.perf_counter() - start:.0f} s, "
        f"load {os.getloadavg()[0]:.2f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one size per kind, circle, qp-dls")
    parser.add_argument(
        "--false-alarms", action="store_true",
        help="fault-free 60 s episodes with the monitors on, instead of the campaign",
    )
    parser.add_argument(
        "--first-seed", type=int, default=0,
        help="seed of the false-alarm check's first episode (default 0; tuned on 10)",
    )
    parser.add_argument("--workers", type=int, default=1, help="worker processes")
    parser.add_argument("--duration", type=float, default=None, help="episode length [s]")
    args = parser.parse_args()
    if args.false_alarms:
        false_alarms(args.workers, args.duration or 60.0, args.first_seed)
        return
    duration = args.duration or (10.0 if args.quick else 14.0)
    cases = _cases(args.quick)
    start = time.perf_counter()
    jobs = [(p, m, f, duration) for p, m, f in cases]
    rows = _map(jobs, args.workers)
    baselines = {(r["path"], r["method"]): r for r in rows if not r["fault"]}
    cylinders = thesis_cylinders()
    rated = cylinders.piston_area * cylinders.supply.supply_pressure
    header = (
        f"{'fault':26} {'path':6} {'method':12} {'det':3} {'delay':>6} {'mode':10} "
        f"{'err_in':>6} {'err_out':>7} {'exc':>4} {'cmd':>3} {'stop_N':>7} {'nan':3} "
        f"{'rec':3} {'rec_s':>5} {'false':>5}"
    )
    print(header)
    print("-" * len(header))
    summaries = []
    for row in rows:
        base = baselines.get((row["path"], row["method"]))
        s = _summarise(row, base if base is not None else row, 0.01)
        summaries.append(s)
        if "exception" in s:
            print(
                f"{s['fault'] or '(none)':26} {s['path']:6} {s['method']:12} EXCEPTION "
                f"{s['exception']}"
            )
            continue
        print(
            f"{s['fault'] or '(none)':26} {s['path']:6} {s['method']:12} {s['det']:3} "
            f"{_fmt(s['delay'], 1, 2):>6} {s['mode'] or '-':10} {_fmt(s['err_in'], 1e3):>6} "
            f"{_fmt(s['err_out'], 1e3):>7} {s['exc']:>4} {s['cmd']:>3} {s['stop']:>7.0f} "
            f"{'yes' if s['nan'] else 'no':3} {s['rec'] or '-':3} "
            f"{_fmt(s.get('rec_t', math.nan), 1, 2):>5} {s['false']:>5}"
        )
    _verdict(summaries)
    print(
        f"\n{len(rows)} episodes of {duration:g} s in {time.perf_counter() - start:.0f} s; "
        f"rated cylinder force A1*Ps = {', '.join(f'{f:.0f}' for f in rated)} N; "
        f"load {os.getloadavg()[0]:.2f}"
    )


if __name__ == "__main__":
    main()
