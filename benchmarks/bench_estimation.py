"""Compare the heave estimators, the attitude filters and the heave predictor on seeded signals.

Run: ``python benchmarks/bench_estimation.py [--duration 600] [--seed 0] [--out DIR]``.

Prints, on the same seeded signals from :mod:`redundancy.motion`:

1. heave error (RMS after settling / heave RMS) of the thesis spring-damper, the high-pass double
   integrator and the Kalman estimator, on the thesis 0.16 Hz test (bias -0.03 m/s^2, noise
   N(0, 0.2)) and on the lab JONSWAP seas measured by an ADIS16350-like IMU (attitude from the
   complementary filter), next to the limits: the causal (real-time) bound of
   :func:`redundancy.estimation.bounds.causal_bound` for the simulated spectrum (JONSWAP cut to
   0.6-4 f_p) and for the untruncated JONSWAP spectrum, the non-causal Wiener bound of DESIGN.md,
   and the best causal linear filter of 40 s memory fitted to the record itself (an oracle:
   least squares on the true heave);
2. roll/pitch RMS error of the default complementary filter and of the thesis filter (eq. 4.4)
   tuned over its time constant;
3. prediction error against horizon (0.1 .. 3 s), from the true heave and end-to-end from the
   IMU (the predictor on the estimated heave, and the estimator's own model forecast), next to
   the bounds: the best linear predictor from the heave observed to 0.1 mm, and the causal
   bound of the heave ahead from the accelerometer (both for the simulated spectrum);
4. time per sample of each ``update`` (median and p99) and of ``predict``.

It saves a plot like thesis fig. 4.2 (true and estimated heave of the thesis test) to
``DIR/heave_estimators.png`` (default DIR: a new folder under the system temp directory).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

# Small-matrix work (re-tuning Riccati solves) is slowed by multi-threaded BLAS on a busy machine;
# a control loop would pin one thread, and so does this benchmark unless told otherwise.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from redundancy.estimation import (  # noqa: E402
    ComplementaryFilter,
    HeaveEstimator,
    HeavePredictor,
    HighPassHeave,
    SpringDamperHeave,
    vertical_acceleration,
)
from redundancy.estimation.bounds import causal_bound, prediction_bound, wiener_bound  # noqa: E402
from redundancy.motion import Imu, platform_motion, sea_state, thesis_heave_case  # noqa: E402

DT = 0.01
SETTLE = 120.0  # [s] discarded before errors are measured
REGULAR = dict(accel_noise=0.2, model="oscillator", damping=0.003, frequency=0.16, adapt=False)
SIGMA = 0.05  # [m/s^2] accelerometer white noise of the ADIS-like IMU per sample at 100 Hz
HORIZONS = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0)  # [s]


def relative_rms(estimate: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> float:
    return float(np.sqrt(np.mean((estimate[mask] - truth[mask]) ** 2) / np.mean(truth[mask] ** 2)))


def causal_oracle(
    acc: np.ndarray, heave: np.ndarray, memory: float = 40.0, decimation: int = 10
) -> float:
    """Best causal FIR (on 10 Hz block means of the acceleration) fitted by least squares.

    Fitted on the first half of the record and scored on the second half.
    """
    m = len(acc) // decimation * decimation
    coarse = acc[:m].reshape(-1, decimation).mean(axis=1)
    target = heave[decimation - 1 : m : decimation]
    taps = int(memory / (DT * decimation))
    x = np.lib.stride_tricks.sliding_window_view(coarse, taps)[:, ::-1]
    x = np.column_stack([x, np.ones(len(x))])
    y = target[taps - 1 :]
    half = len(x) // 2
    coef = np.linalg.lstsq(x[:half], y[:half], rcond=None)[0]
    err = x[half:] @ coef - y[half:]
    return float(np.sqrt(np.mean(err**2) / np.mean(y[half:] ** 2)))


def horizon_errors(predictions: np.ndarray, truth: np.ndarray, start: int) -> list[float]:
    out = []
    for h_s in HORIZONS:
        h = int(round(h_s / DT))
        pred = predictions[start : len(truth) - h, h - 1]
        true = truth[start + h :]
        out.append(float(np.sqrt(np.mean((pred - true) ** 2)) / truth[start:].std()))
    return out


def time_updates(update, samples) -> np.ndarray:
    clock = time.perf_counter_ns
    out = np.empty(len(samples))
    for i, args in enumerate(samples):
        start = clock()
        update(*args)
        out[i] = (clock() - start) / 1e3
    return out


def measure_sea(name: str, duration: float, seed: int):
    motion = platform_motion(name, seed=seed, duration=duration)
    imu = Imu.adis16350(seed=seed)
    return imu.measure(motion, imu.times(duration))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--duration", type=float, default=600.0, help="record length [s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--out", default=None, help="folder for the plot (default: a new temp folder)"
    )
    args = parser.parse_args()
    out_dir = args.out or tempfile.mkdtemp(prefix="bench_estimation_")
    os.makedirs(out_dir, exist_ok=True)

    # ------------------------------------------------------------------ heave
    print(
        f"Heave error / heave RMS after {SETTLE:.0f} s, duration {args.duration:.0f} s, "
        f"seed {args.seed}"
    )
    header = (
        f"{'case':<16}{'spring-damper':>14}{'high-pass':>11}{'Kalman':>9}{'ratio':>7}"
        f"{'causal bound':>14}{'(untrunc.)':>11}{'oracle':>8}{'Wiener':>8}"
    )
    print(header)
    print("-" * len(header))
    thesis = thesis_heave_case(duration=args.duration, dt=DT, seed=args.seed)
    mask = thesis.time > SETTLE
    sd_t = SpringDamperHeave(DT).run(thesis.acc_vertical)
    hp_t = HighPassHeave(DT).run(thesis.acc_vertical)
    kf_t = HeaveEstimator(DT, **REGULAR).run(thesis.acc_vertical)
    e = [relative_rms(x, thesis.heave, mask) for x in (sd_t, hp_t, kf_t)]
    oracle = causal_oracle(thesis.acc_vertical, thesis.heave)
    print(
        f"{'thesis 0.16 Hz':<16}{e[0]:>14.3f}{e[1]:>11.3f}{e[2]:>9.4f}{e[0] / e[2]:>7.1f}"
        f"{'~0 (line)':>14}{'':>11}{oracle:>8.4f}{'~0':>8}"
    )
    seas = {}
    trackers = {}
    for name in ("calm", "moderate", "rough"):
        data = measure_sea(name, args.duration, args.seed)
        attitude = ComplementaryFilter(DT).run(data.gyro, data.accel)
        acc = vertical_acceleration(data.accel, attitude)
        seas[name] = (data, attitude, acc)
        mask = data.time > SETTLE
        est = HeaveEstimator(DT)
        kf = est.run(acc)
        trackers[name] = est
        e = [
            relative_rms(x, data.true_heave, mask)
            for x in (SpringDamperHeave(DT).run(acc), HighPassHeave(DT).run(acc), kf)
        ]
        oracle = causal_oracle(acc, data.true_heave)
        causal = causal_bound(name, SIGMA, DT)
        untruncated = causal_bound(name, SIGMA, DT, band=None)
        wiener = wiener_bound(name, SIGMA, DT)
        print(
            f"{name + ' (ADIS)':<16}{e[0]:>14.3f}{e[1]:>11.3f}{e[2]:>9.4f}{e[0] / e[2]:>7.1f}"
            f"{causal:>14.4f}{untruncated:>11.4f}{oracle:>8.4f}{wiener:>8.4f}"
        )
    print(
        "ratio = spring-damper / Kalman. Kalman: thesis case with the regular-wave settings",
        REGULAR,
    )
    print("causal bound: best real-time estimator for the simulated spectrum (cut to 0.6-4 f_p);")
    print(
        "(untrunc.): the same for the full JONSWAP spectrum, which the estimator's model follows;"
    )
    print(
        "oracle: 40 s causal FIR fitted on the record to the truth; Wiener: non-causal (DESIGN.md)"
    )
    print("adaptation (no sea state given):")
    for name, est in trackers.items():
        data = seas[name][0]
        print(
            f"  {name:<9} tracked peak {est.frequency:.3f} Hz "
            f"(true {1.0 / sea_state(name).tp:.3f}), heave std {est.heave_std:.4f} m "
            f"(true {data.true_heave[data.time > SETTLE].std():.4f}), "
            f"bias {est.bias:+.4f} m/s^2, {est.retunes} re-tunes"
        )

    # ------------------------------------------------------------------ attitude
    data, attitude, _ = seas["moderate"]
    mask = data.time > 60.0

    def att_err(est):
        return np.degrees(np.sqrt(np.mean((est[mask] - data.true_attitude[mask]) ** 2, axis=0)))

    print("\nRoll/pitch RMS error [deg], moderate sea, ADIS16350-like IMU")
    print(f"{'filter':<44}{'roll':>8}{'pitch':>8}")
    e = att_err(attitude)
    print(f"{'default (Euler, bias PI, tau 10 s)':<44}{e[0]:>8.3f}{e[1]:>8.3f}")
    best = None
    for tau in (0.5, 1.0, 2.0, 3.0, 5.0, 10.0):
        est = ComplementaryFilter(
            DT, time_constant=tau, bias_time_constant=None, kinematics="thesis"
        ).run(data.gyro, data.accel)
        e = att_err(est)
        print(
            f"{f'thesis eq. 4.4, tau {tau:g} s (w = {DT / (tau + DT):.4f})':<44}"
            f"{e[0]:>8.3f}{e[1]:>8.3f}"
        )
        best = e if best is None or e.max() < best.max() else best
    print(f"best plain: worst axis {best.max():.3f} deg")

    # ------------------------------------------------------------------ prediction
    data, _, acc = seas["moderate"]
    steps = int(round(max(HORIZONS) / DT))
    start = int(SETTLE / DT)
    from_truth = horizon_errors(
        HeavePredictor(DT, steps).run(data.true_heave), data.true_heave, start
    )
    estimator = HeaveEstimator(DT)
    estimated = np.empty(len(acc))
    forecasts = np.empty((len(acc), steps))
    for k, a in enumerate(acc.tolist()):
        estimated[k] = estimator.update(a)
        forecasts[k] = estimator.forecast(steps)
    end_to_end = horizon_errors(HeavePredictor(DT, steps).run(estimated), data.true_heave, start)
    model_forecast = horizon_errors(forecasts, data.true_heave, start)
    heave_bound = prediction_bound("moderate", HORIZONS, DT, heave_noise=1e-4)
    heave_bound_full = prediction_bound("moderate", HORIZONS, DT, heave_noise=1e-4, band=None)
    imu_bound = [causal_bound("moderate", SIGMA, DT, lead=h) for h in HORIZONS]
    imu_bound_full = [causal_bound("moderate", SIGMA, DT, lead=h, band=None) for h in HORIZONS]
    print("\nHeave prediction, normalised RMS error vs horizon, moderate sea")
    print(f"{'horizon [s]':<44}" + "".join(f"{h:>7g}" for h in HORIZONS))
    rows = (
        ("AR predictor on the true heave", from_truth),
        ("bound: heave known to 0.1 mm", heave_bound),
        ("bound: same, untruncated JONSWAP", heave_bound_full),
        ("AR predictor on the estimated heave (to true)", end_to_end),
        ("estimator's model forecast (to true)", model_forecast),
        ("bound: from the IMU (causal, lead)", imu_bound),
        ("bound: same, untruncated JONSWAP", imu_bound_full),
    )
    for label, values in rows:
        print(f"{label:<44}" + "".join(f"{x:>7.3f}" for x in values))

    # ------------------------------------------------------------------ timing
    n = min(len(acc), 30000)
    print(f"\nTime per call [us] over {n} samples (after a {SETTLE:.0f} s warm-up where noted)")
    print(f"{'call':<48}{'median':>8}{'p99':>8}{'max':>10}")
    cf = ComplementaryFilter(DT)
    t_cf = time_updates(cf.update, list(zip(data.gyro[:n], data.accel[:n], strict=True)))
    est = HeaveEstimator(DT)
    est.run(acc[:start])
    t_est = time_updates(est.update, [(float(a),) for a in acc[start : start + n]])
    pred = HeavePredictor(DT, steps)
    pred.run(estimated[:start])
    t_pred = time_updates(pred.update, [(float(z),) for z in estimated[start : start + n]])

    def chain(first: int, count: int):
        """Time estimator + predictor update per sample, and predict() after it, as a loop would."""
        e = HeaveEstimator(DT)
        p = HeavePredictor(DT, steps)
        for a in acc[:first].tolist():
            p.update(e.update(a))
        clock = time.perf_counter_ns
        both = np.empty(count)
        ahead = np.empty(count)
        retuning = np.zeros(count, dtype=bool)
        for i, a in enumerate(acc[first : first + count].tolist()):
            t0 = clock()
            p.update(e.update(a))
            t1 = clock()
            p.predict()
            t2 = clock()
            both[i] = (t1 - t0) / 1e3
            ahead[i] = (t2 - t1) / 1e3
            retuning[i] = e.retuning
        return both, ahead, retuning, e.retunes

    t_both, t_predict, busy, retunes_warm = chain(start, n)
    t_cold, _, busy_cold, retunes_cold = chain(0, n)
    for label, t in (
        ("ComplementaryFilter.update", t_cf),
        ("HeaveEstimator.update (warm)", t_est),
        ("HeavePredictor.update (warm)", t_pred),
        ("HeaveEstimator + HeavePredictor update (warm)", t_both),
        ("  of which samples while re-tuning", t_both[busy]),
        ("estimator + predictor update, cold start", t_cold),
        ("  of which samples while re-tuning", t_cold[busy_cold]),
        (f"HeavePredictor.predict ({steps} steps) per sample", t_predict),
    ):
        if t.size:
            print(f"{label:<48}{np.median(t):>8.1f}{np.percentile(t, 99):>8.1f}{t.max():>10.0f}")
    print(
        f"re-tunes completed in the timed windows: {retunes_warm} "
        f"(warm, {busy.sum()} samples busy), "
        f"{retunes_cold} (cold, {busy_cold.sum()} samples busy)"
    )

    # ------------------------------------------------------------------ plot (thesis fig. 4.2)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    for ax, (lo, hi) in zip(axes, ((0.0, 60.0), (SETTLE, SETTLE + 60.0)), strict=True):
        k = (thesis.time >= lo) & (thesis.time <= hi)
        ax.plot(thesis.time[k], thesis.heave[k], "k", lw=2, label="true heave")
        ax.plot(thesis.time[k], sd_t[k], label="spring-damper (thesis, k=0.3, c=1)")
        ax.plot(thesis.time[k], hp_t[k], label="high-pass double integrator")
        ax.plot(thesis.time[k], kf_t[k], "--", label="Kalman wave-model estimator")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("heave [m]")
        ax.grid(True)
    axes[0].set_title(
        "Heave integrated from acceleration: 0.16 Hz, bias -0.03 m/s^2, noise N(0, 0.2)"
    )
    axes[0].legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    path = os.path.join(out_dir, "heave_estimators.png")
    fig.savefig(path, dpi=120)
    print(f"\nplot saved to {path}")


if __name__ == "__main__":
    main()
