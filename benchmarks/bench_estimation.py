"""Compare the heave estimators, the attitude filters and the heave predictor on seeded signals.

Run: ``python benchmarks/bench_estimation.py [--duration 600] [--seed 0] [--out DIR]``.

Prints, on the same seeded signals from :mod:`redundancy.motion`:

1. heave error (RMS after settling / heave RMS) of the thesis spring-damper, the high-pass double
   integrator and the Kalman estimator, on the thesis 0.16 Hz test (bias -0.03 m/s^2, noise
   N(0, 0.2)) and on the lab JONSWAP seas measured by an ADIS16350-like IMU (attitude from the
   complementary filter), next to two limits: the non-causal Wiener bound of DESIGN.md and the
   best causal linear filter of 40 s memory fitted to the record itself (an oracle: least squares
   on the true heave, so no real-time estimator can beat it on that record by more than chance);
2. roll/pitch RMS error of the default complementary filter and of the thesis filter (eq. 4.4)
   tuned over its time constant;
3. prediction error against horizon (0.1 .. 3 s), from the true heave and end-to-end from the
   estimated heave, next to the error of the optimal linear predictor of the sea's spectrum;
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
from scipy import linalg  # noqa: E402

from redundancy.estimation import (  # noqa: E402
    ComplementaryFilter,
    HeaveEstimator,
    HeavePredictor,
    HighPassHeave,
    SpringDamperHeave,
    vertical_acceleration,
)
from redundancy.motion import Imu, jonswap_spectrum, platform_motion, sea_state, thesis_heave_test  # noqa: E402

DT = 0.01
SETTLE = 120.0  # [s] discarded before errors are measured
REGULAR = dict(accel_noise=0.2, damping=0.003, frequency=0.16, adapt=False)
HORIZONS = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0)  # [s]


def relative_rms(estimate: np.ndarray, truth: np.ndarray, mask: np.ndarray) -> float:
    return float(np.sqrt(np.mean((estimate[mask] - truth[mask]) ** 2) / np.mean(truth[mask] ** 2)))


def wiener_bound(name: str, sigma: float) -> float:
    """Non-causal Wiener bound sqrt(int S N / (S + N) / int S) (DESIGN.md, Physical limits)."""
    state = sea_state(name)
    f = np.linspace(0.6 / state.tp, 4.0 / state.tp, 20000)
    s = jonswap_spectrum(f, state.hs, state.tp)
    n = 2.0 * sigma**2 * DT / (2.0 * np.pi * f) ** 4
    return float(np.sqrt(np.trapezoid(s * n / (s + n), f) / np.trapezoid(s, f)))


def causal_oracle(acc: np.ndarray, heave: np.ndarray, memory: float = 40.0, decimation: int = 10) -> float:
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


def prediction_bound(name: str, horizons: tuple[float, ...], step: float = 0.1, order: int = 60) -> list[float]:
    """Normalised error of the optimal order-p linear predictor of the JONSWAP process."""
    state = sea_state(name)
    f = np.linspace(0.6 / state.tp, 4.0 / state.tp, 20000)
    s = jonswap_spectrum(f, state.hs, state.tp)
    df = f[1] - f[0]
    lags = np.arange(order + 1) * step
    r = np.array([np.sum(s * np.cos(2 * np.pi * f * lag)) * df for lag in lags])
    r[0] *= 1.0 + 1e-6  # a tiny white floor keeps the Toeplitz system well posed
    a = linalg.solve_toeplitz(r[:order], r[1 : order + 1])
    variance = r[0] - a @ r[1 : order + 1]
    steps = int(round(max(horizons) / step))
    psi = np.zeros(steps + 1)
    psi[0] = 1.0
    for j in range(1, steps + 1):
        psi[j] = sum(a[i] * psi[j - 1 - i] for i in range(min(order, j)))
    return [float(np.sqrt(variance * np.sum(psi[: int(round(h / step))] ** 2) / r[0])) for h in horizons]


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
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=600.0, help="record length [s]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=None, help="folder for the plot (default: a new temp folder)")
    args = parser.parse_args()
    out_dir = args.out or tempfile.mkdtemp(prefix="bench_estimation_")
    os.makedirs(out_dir, exist_ok=True)

    # ------------------------------------------------------------------ heave
    print(f"Heave error / heave RMS after {SETTLE:.0f} s, duration {args.duration:.0f} s, seed {args.seed}")
    header = f"{'case':<16}{'spring-damper':>14}{'high-pass':>11}{'Kalman':>9}{'ratio':>7}{'causal oracle':>15}{'Wiener':>8}"
    print(header)
    print("-" * len(header))
    thesis = thesis_heave_test(duration=args.duration, dt=DT, seed=args.seed)
    mask = thesis.time > SETTLE
    sd_t = SpringDamperHeave(DT).run(thesis.acc_vertical)
    hp_t = HighPassHeave(DT).run(thesis.acc_vertical)
    kf_t = HeaveEstimator(DT, **REGULAR).run(thesis.acc_vertical)
    e = [relative_rms(x, thesis.heave, mask) for x in (sd_t, hp_t, kf_t)]
    oracle = causal_oracle(thesis.acc_vertical, thesis.heave)
    print(f"{'thesis 0.16 Hz':<16}{e[0]:>14.3f}{e[1]:>11.3f}{e[2]:>9.4f}{e[0] / e[2]:>7.1f}{oracle:>15.4f}{'~0 (line)':>8}")
    seas = {}
    for name in ("calm", "moderate", "rough"):
        data = measure_sea(name, args.duration, args.seed)
        attitude = ComplementaryFilter(DT).run(data.gyro, data.accel)
        acc = vertical_acceleration(data.accel, attitude)
        seas[name] = (data, attitude, acc)
        mask = data.time > SETTLE
        kf = HeaveEstimator(DT).run(acc)
        e = [relative_rms(x, data.true_heave, mask) for x in (SpringDamperHeave(DT).run(acc), HighPassHeave(DT).run(acc), kf)]
        oracle = causal_oracle(acc, data.true_heave)
        bound = wiener_bound(name, 0.05)
        print(f"{name + ' (ADIS)':<16}{e[0]:>14.3f}{e[1]:>11.3f}{e[2]:>9.4f}{e[0] / e[2]:>7.1f}{oracle:>15.4f}{bound:>8.4f}")
    print("ratio = spring-damper / Kalman. Kalman: thesis case with the regular-wave settings", REGULAR)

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
        est = ComplementaryFilter(DT, time_constant=tau, bias_time_constant=None, kinematics="thesis").run(data.gyro, data.accel)
        e = att_err(est)
        print(f"{f'thesis eq. 4.4, tau {tau:g} s (w = {DT / (tau + DT):.4f})':<44}{e[0]:>8.3f}{e[1]:>8.3f}")
        best = e if best is None or e.max() < best.max() else best
    print(f"best plain: worst axis {best.max():.3f} deg")

    # ------------------------------------------------------------------ prediction
    data, _, acc = seas["moderate"]
    steps = int(round(max(HORIZONS) / DT))
    start = int(SETTLE / DT)
    from_truth = horizon_errors(HeavePredictor(DT, steps).run(data.true_heave), data.true_heave, start)
    estimated = HeaveEstimator(DT).run(acc)
    end_to_end = horizon_errors(HeavePredictor(DT, steps).run(estimated), data.true_heave, start)
    bound = prediction_bound("moderate", HORIZONS)
    print("\nHeave prediction, normalised RMS error vs horizon, moderate sea")
    print(f"{'horizon [s]':<34}" + "".join(f"{h:>7g}" for h in HORIZONS))
    print(f"{'from the true heave':<34}" + "".join(f"{x:>7.3f}" for x in from_truth))
    print(f"{'from the estimated heave (to true)':<34}" + "".join(f"{x:>7.3f}" for x in end_to_end))
    print(f"{'optimal linear predictor, spectrum':<34}" + "".join(f"{x:>7.3f}" for x in bound))

    # ------------------------------------------------------------------ timing
    n = min(len(acc), 30000)
    print(f"\nTime per call [us] over {n} samples (after a {SETTLE:.0f} s warm-up where noted)")
    print(f"{'call':<44}{'median':>8}{'p99':>8}{'max':>10}")
    cf = ComplementaryFilter(DT)
    t_cf = time_updates(cf.update, list(zip(data.gyro[:n], data.accel[:n])))
    est = HeaveEstimator(DT)
    est.run(acc[:start])
    t_est = time_updates(est.update, [(float(a),) for a in acc[start : start + n]])
    pred = HeavePredictor(DT, steps)
    pred.run(estimated[:start])
    t_pred = time_updates(pred.update, [(float(z),) for z in estimated[start : start + n]])
    t_predict = time_updates(pred.predict, [()] * 2000)

    est2 = HeaveEstimator(DT)
    est2.run(acc[:start])
    pred2 = HeavePredictor(DT, steps)
    pred2.run(estimated[:start])

    def both(a):
        pred2.update(est2.update(a))

    t_both = time_updates(both, [(float(a),) for a in acc[start : start + n]])
    for label, t in (
        ("ComplementaryFilter.update", t_cf),
        ("HeaveEstimator.update (warm)", t_est),
        ("HeavePredictor.update (warm)", t_pred),
        ("HeaveEstimator + HeavePredictor update", t_both),
        (f"HeavePredictor.predict ({steps} steps)", t_predict),
    ):
        print(f"{label:<44}{np.median(t):>8.1f}{np.percentile(t, 99):>8.1f}{t.max():>10.0f}")

    # ------------------------------------------------------------------ plot (thesis fig. 4.2)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    for ax, (lo, hi) in zip(axes, ((0.0, 60.0), (SETTLE, SETTLE + 60.0))):
        k = (thesis.time >= lo) & (thesis.time <= hi)
        ax.plot(thesis.time[k], thesis.heave[k], "k", lw=2, label="true heave")
        ax.plot(thesis.time[k], sd_t[k], label="spring-damper (thesis, k=0.3, c=1)")
        ax.plot(thesis.time[k], hp_t[k], label="high-pass double integrator")
        ax.plot(thesis.time[k], kf_t[k], "--", label="Kalman wave-model estimator")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("heave [m]")
        ax.grid(True)
    axes[0].set_title("Heave integrated from acceleration: 0.16 Hz, bias -0.03 m/s^2, noise N(0, 0.2)")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    path = os.path.join(out_dir, "heave_estimators.png")
    fig.savefig(path, dpi=120)
    print(f"\nplot saved to {path}")


if __name__ == "__main__":
    main()
