"""The motion reference unit on every sea x IMU grade cell, with the bound next to each figure.

Run: ``python benchmarks/bench_estimation.py [--duration 600] [--seed 1] [--grades ...]
[--seas ...] [--split tune|held-out] [--quick] [--seeds 6] [--thesis-seeds 8]``.

Signals: :mod:`redundancy.estimation.signals` (continuous-spectrum FFT synthesis to the Nyquist
frequency, cos-2s spreading, the platform's response operators), measured by
``Imu.grade(grade, seed)``. The estimator is :class:`MotionReferenceUnit` given only ``dt`` and
the grade. Every error is RMS after ``--settle`` seconds over the RMS of the true quantity, and
each is printed next to its bound for the spectrum simulated and the grade used:

* heave: :func:`~redundancy.estimation.bounds.causal_bound` (bias drift of the grade);
* delayed heave (0.5 s lag): :func:`~redundancy.estimation.bounds.fixed_lag_bound`;
* heave forecast at 0.25 s and 0.5 s (the estimator's own model): ``causal_bound(lead=...)``;
* surge, sway: ``causal_bound(gyro_noise=...)``, the attitude-coupling term included;
* roll/pitch [deg]: against the best of a grid of the project's own complementary filter;
* the thesis regular wave (0.16 Hz, 0.15 m, thesis grade): heave error over 120-600 s against
  the Cramer-Rao figure of DESIGN.md (2.4 %, an ensemble figure) and against the same record's
  least-squares line fit (:func:`~redundancy.estimation.bounds.line_fit_reference`, the
  efficient real-time estimate of that record).

With ``--seeds N`` every cell is run on ``N`` records (seeds from ``--seed``) and each figure
is the RMS over them of the records' errors (the bounds are those of the spectrum, the same for
every record), with the range of the records' heave ratios after it: one record's ratio
scatters about the ensemble's (on the lab seas, seeds 1-6, 0.95-1.26x about 1.01-1.09x).

Then the update cost per 100 Hz sample (median, p99) of the whole estimator.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from redundancy.estimation import ComplementaryFilter  # noqa: E402
from redundancy.estimation.bounds import (  # noqa: E402
    causal_bound,
    fixed_lag_bound,
    line_fit_reference,
)
from redundancy.estimation.mru import MotionReferenceUnit  # noqa: E402
from redundancy.estimation.signals import (  # noqa: E402
    SeaSpectrum,
    case_grid,
    motion_truth,
    synthesize_motion,
)
from redundancy.motion import Imu  # noqa: E402

DT = 0.01
LAG = 0.5
LEADS = (0.25, 0.5)
CF_TAUS = (1.0, 3.0, 10.0, 30.0)


def rel(estimate, truth, mask):
    return float(np.sqrt(np.mean((estimate[mask] - truth[mask]) ** 2) / np.mean(truth[mask] ** 2)))


def deg_rms(estimate, truth, mask):
    return float(np.degrees(np.sqrt(np.mean((estimate[mask] - truth[mask]) ** 2))))


def run_cell(spectrum, grade, duration, seed, settle, attitude_grid=True):
    motion = synthesize_motion(spectrum, duration, DT, seed=seed)
    imu = Imu.grade(grade, seed=seed)
    data = imu.measure(motion.samples)
    truth = motion_truth(motion.samples)
    mru = MotionReferenceUnit(DT, grade=imu)
    n = len(data.time)
    lag = int(round(LAG / DT))
    steps = max(int(round(h / DT)) for h in LEADS)
    forecasts = {}
    start = int(settle / DT)
    # run up to the settling time in batch, then stream with forecasts every 10th sample
    est_a = mru.run(data.gyro[:start], data.accel[:start])
    heave = [est_a.heave]
    surge = [est_a.surge]
    sway = [est_a.sway]
    roll = [est_a.roll]
    pitch = [est_a.pitch]
    delayed = [est_a.delayed_heave]
    block = 10
    for k in range(start, n, block):
        part = mru.run(data.gyro[k : k + block], data.accel[k : k + block])
        heave.append(part.heave)
        surge.append(part.surge)
        sway.append(part.sway)
        roll.append(part.roll)
        pitch.append(part.pitch)
        delayed.append(part.delayed_heave)
        last = k + len(part) - 1
        if last + steps < n:
            forecasts[last] = mru.forecast(steps).mean[:, 0]
    heave, surge, sway = np.concatenate(heave), np.concatenate(surge), np.concatenate(sway)
    roll, pitch = np.concatenate(roll), np.concatenate(pitch)
    delayed = np.concatenate(delayed)
    mask = data.time >= settle
    out = {
        "heave": rel(heave, truth.heave, mask),
        "surge": rel(surge, truth.surge, mask) if truth.surge.std() > 0 else float("nan"),
        "sway": rel(sway, truth.sway, mask) if truth.sway.std() > 1e-9 else float("nan"),
        "roll": deg_rms(roll, truth.roll, mask),
        "pitch": deg_rms(pitch, truth.pitch, mask),
        "line": mru.line_mode,
    }
    shifted = np.full(n, np.nan)
    shifted[lag:] = truth.heave[:-lag]
    ok = mask & np.isfinite(shifted)
    out["delayed"] = float(
        np.sqrt(np.mean((delayed[ok] - shifted[ok]) ** 2) / np.mean(truth.heave[mask] ** 2))
    )
    for lead in LEADS:
        j = int(round(lead / DT))
        keys = np.array(sorted(forecasts))
        pred = np.array([forecasts[k][j - 1] for k in keys])
        err = pred - truth.heave[keys + j]
        out[f"forecast{lead}"] = float(np.sqrt(np.mean(err**2)) / truth.heave[mask].std())
    if attitude_grid:
        best = np.inf
        for tau in CF_TAUS:
            for bias in (None, 50.0):
                att = ComplementaryFilter(DT, time_constant=tau, bias_time_constant=bias).run(
                    data.gyro, data.accel
                )
                worst = max(
                    deg_rms(att[:, 0], truth.roll, mask), deg_rms(att[:, 1], truth.pitch, mask)
                )
                best = min(best, worst)
        out["cf_best"] = best
    spec = imu.spec
    drift = max(spec.accel_bias_drift, 2e-6)
    if not spectrum.is_regular:
        hz = motion.axis_spectrum(2)
        out["b_heave"] = causal_bound(hz, spec.accel_sigma, DT, bias_drift=drift)
        out["b_delayed"] = fixed_lag_bound(hz, spec.accel_sigma, LAG, DT, bias_drift=drift)
        for lead in LEADS:
            out[f"b_forecast{lead}"] = causal_bound(
                hz, spec.accel_sigma, DT, bias_drift=drift, lead=lead
            )
        for axis, name in ((0, "surge"), (1, "sway")):
            out[f"b_{name}"] = causal_bound(
                motion.axis_spectrum(axis),
                spec.accel_sigma,
                DT,
                bias_drift=drift,
                gyro_noise=spec.gyro_sigma,
            )
    return out, mru


THESIS_WAVE = (0.16, 0.15)  # [Hz], [m]
THESIS_WINDOW = (120.0, 600.0)  # [s] over which the thesis wave's heave error is measured


def thesis_regular(duration, seed):
    """Heave error of the unit and of the record's least-squares line fit on the thesis wave."""
    frequency, amplitude = THESIS_WAVE
    motion = synthesize_motion(
        SeaSpectrum.regular(frequency, amplitude),
        duration,
        DT,
        seed=seed,
        surge_gain=0.0,
        sway_gain=0.0,
        roll_gain=0.0,
        pitch_gain=0.0,
        yaw_gain=0.0,
    )
    imu = Imu.grade("thesis", seed=seed)
    data = imu.measure(motion.samples)
    truth = motion_truth(motion.samples)
    mru = MotionReferenceUnit(DT, grade="thesis")
    est = mru.run(data.gyro, data.accel)
    start, end = THESIS_WINDOW
    mask = (data.time >= start) & (data.time <= min(end, duration))
    # The reference, once a second (the platform does not turn: the vertical is the z axis).
    times = np.arange(start, min(end, duration - DT), 1.0)
    grid = frequency * np.linspace(1.0 - 2.5e-3, 1.0 + 2.5e-3, 161)
    fit = line_fit_reference(data.accel[:, 2], DT, times, grid)
    at = np.rint(times / DT).astype(int)
    scale = np.sqrt(np.mean(truth.heave[mask] ** 2))
    reference = np.sqrt(np.mean((fit - truth.heave[at]) ** 2)) / scale
    return rel(est.heave, truth.heave, mask), reference, mru


def ensemble(records):
    """One cell's figures over its records: the RMS of each error, the bounds as they are."""
    out = {}
    for key, value in records[0].items():
        values = np.array([r[key] for r in records], dtype=float)
        if key == "line":
            out[key] = bool(np.all(values))
        elif key.startswith("b_"):
            out[key] = value
        else:
            out[key] = float(np.sqrt(np.mean(values**2)))
    if "b_heave" in out:
        ratios = [r["heave"] / r["b_heave"] for r in records]
        out["records"] = (min(ratios), max(ratios))
    return out


def spread(figures, records):
    """The range of the records' heave ratios, when there are several (else nothing)."""
    if records < 2 or "records" not in figures:
        return ""
    low, high = figures["records"]
    return f"  records {low:.2f}-{high:.2f}"


def fmt(value, bound):
    if bound is None or not np.isfinite(bound):
        return f"{100 * value:7.2f}%        "
    return f"{100 * value:6.2f}/{100 * bound:5.2f} ({value / bound:4.2f})"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--settle", type=float, default=120.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument(
        "--seeds", type=int, default=1, help="records per cell, from --seed (figures: their RMS)"
    )
    parser.add_argument("--grades", nargs="*", default=["legacy", "modern", "tactical"])
    parser.add_argument("--seas", nargs="*", default=None)
    parser.add_argument("--split", default=None, choices=["tune", "held-out"])
    parser.add_argument("--quick", action="store_true", help="the lab JONSWAP seas only")
    parser.add_argument(
        "--thesis-seeds", type=int, default=1, help="seeds of the thesis regular wave, from --seed"
    )
    args = parser.parse_args()
    print(f"machine load (1 min): {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    cells = case_grid(args.grades, args.split)
    if args.quick:
        cells = [c for c in cells if c.name in ("calm", "moderate", "rough")]
    if args.seas:
        cells = [c for c in cells if c.name in args.seas]
    print(
        "error / bound (ratio) in % of the true RMS; roll/pitch in deg vs the best complementary"
        f" filter of a {len(CF_TAUS) * 2}-setting grid; duration {args.duration:g} s, settle "
        f"{args.settle:g} s, seed {args.seed}"
        + (f", RMS over seeds {args.seed}-{args.seed + args.seeds - 1}" if args.seeds > 1 else "")
    )
    header = (
        f"{'sea':<15}{'grade':<9}{'split':<9}{'heave':>20}{'delayed 0.5 s':>20}"
        f"{'forecast 0.25 s':>20}{'forecast 0.5 s':>20}{'surge':>20}{'sway':>20}"
        f"{'roll/pitch (CF best)':>24}"
    )
    print(header)
    print("-" * len(header))
    for cell in cells:
        t0 = time.time()
        runs = [
            run_cell(cell.spectrum, cell.grade, args.duration, seed, args.settle)
            for seed in range(args.seed, args.seed + max(args.seeds, 1))
        ]
        r, mru = ensemble([record for record, _ in runs]), runs[-1][1]
        b = r.get
        line = (
            f"{cell.name:<15}{cell.grade:<9}{cell.split:<9}{fmt(r['heave'], b('b_heave')):>20}"
            f"{fmt(r['delayed'], b('b_delayed')):>20}"
            f"{fmt(r['forecast0.25'], b('b_forecast0.25')):>20}"
            f"{fmt(r['forecast0.5'], b('b_forecast0.5')):>20}"
            f"{fmt(r['surge'], b('b_surge')):>20}{fmt(r['sway'], b('b_sway')):>20}"
            f"{r['roll']:>7.3f}/{r['pitch']:.3f} ({r['cf_best']:.3f})"
            f"{'  line' if r['line'] else ''}{spread(r, len(runs))}  [{time.time() - t0:.0f} s]"
        )
        print(line, flush=True)
    errors, references = [], []
    for seed in range(args.seed, args.seed + args.thesis_seeds):
        err, reference, mru = thesis_regular(args.duration, seed)
        errors.append(err)
        references.append(reference)
        print(
            f"\nthesis regular wave (0.16 Hz, 0.15 m, thesis grade, defaults, seed {seed}): heave "
            f"{100 * err:.2f} % RMS over 120-600 s, the record's least-squares line fit "
            f"{100 * reference:.2f} % (ratio {err / reference:.2f}; Cramer-Rao, frequency "
            f"unknown: 2.4 %); line mode {mru.line_mode}, tracked {mru.line_frequency:.4f} Hz",
            end="",
        )
    print()
    if len(errors) > 1:
        ratios = np.array(errors) / np.array(references)
        print(
            f"thesis regular wave over {len(errors)} seeds: median {100 * np.median(errors):.2f} %,"
            f" worst {100 * max(errors):.2f} %, {sum(e <= 0.03 for e in errors)} at or under 3 %;"
            f" ensemble RMS {100 * np.sqrt(np.mean(np.square(errors))):.2f} % against the line"
            f" fits' {100 * np.sqrt(np.mean(np.square(references))):.2f} %, ratio to the fit"
            f" {ratios.min():.2f}-{ratios.max():.2f} (median {np.median(ratios):.2f})"
        )
    # ------------------------------------------------------------------ timing
    motion = synthesize_motion(SeaSpectrum.jonswap(0.2, 2.21), 400.0, DT, seed=args.seed)
    imu = Imu.grade("legacy", seed=args.seed)
    data = imu.measure(motion.samples)
    mru = MotionReferenceUnit(DT, grade=imu)
    mru.run(data.gyro[:20000], data.accel[:20000])
    clock = time.perf_counter_ns
    times = np.empty(20000)
    for i in range(20000):
        t0 = clock()
        mru.update(data.gyro[20000 + i], data.accel[20000 + i])
        times[i] = (clock() - t0) / 1e3
    print(
        f"\nMotionReferenceUnit.update per 100 Hz sample (legacy, moderate, after 200 s): median "
        f"{np.median(times):.1f} us, p99 {np.percentile(times, 99):.1f} us, max {times.max():.0f}"
        f" us; load {os.getloadavg()[0]:.2f}"
    )


if __name__ == "__main__":
    main()
