"""Heave from vertical acceleration: a Kalman filter on a wave model with an adaptive frequency.

The estimator joins two descriptions of the same heave ``z``:

* kinematics driven by the measurement, ``z'' = a_m - b - n``, with the accelerometer bias
  ``b`` a random walk and ``n`` white noise of standard deviation ``accel_noise`` per sample
  (the error model of thesis eq. 4.1);
* a wave prior, ``z = sum_i y_i``, each ``y_i`` white noise through a shaping filter that
  peaks near the wave frequency (:func:`wave_component`).

The prior enters as the pseudo-measurement ``0 = sum_i y_i - z``. The whole state (heave,
heave rate, bias, shaping-filter states) is linear Gaussian, so the steady-state Kalman gain,
found from the discrete algebraic Riccati equation, gives the causal minimum-variance estimate
under the model. A bias cannot make ``z`` drift: a drift would contradict the zero-mean wave
prior, so the filter assigns it to ``b``.

The mean frequency (zero up-crossings of the estimate, counted with hysteresis) and the heave
variance are tracked on line; when they move, the model is re-tuned (at most once per
``retune_interval``). The adaptation is meant for the broad
model of an irregular sea (the default damping 0.15). For a regular wave of known frequency (the
thesis test, sec. 4.2) use a narrow model at that frequency with ``adapt=False``, e.g.
``damping=0.003``: a narrow model pulls the tracked frequency of its own estimate towards its
centre, so adapting it on line is not stable. The per-sample update is scalar Python arithmetic; re-tuning solves a small Riccati
equation.

Physical limit: a causal estimator cannot reach the non-causal Wiener bound of DESIGN.md; see
``benchmarks/bench_estimation.py``, which prints both bounds next to the errors.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import linalg, signal

from ._checks import as_number, as_signal, check_dt, reject_unknown
from ._tracking import CrossingTracker
from .._validation import as_scalar, as_vector
from ..errors import InvalidInputError

__all__ = ["HeaveEstimator", "wave_component"]
STD_TOLERANCE = 0.1  # relative change of the tracked heave std that re-tunes

_VALID = (
    "accel_noise",
    "adapt",
    "adaptation_time",
    "bias_drift",
    "initial_bias_std",
    "components",
    "damping",
    "dt",
    "frequency",
    "frequency_range",
    "heave_std",
    "order",
    "prior_noise",
    "retune_interval",
    "retune_tolerance",
    "transient",
)


def wave_component(
    frequency: float, damping: float, order: int, variance: float, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation of one wave component: white noise through a shaping filter.

    .. math:: G(s) = \\frac{s^{2n - 1}}{(s^2 + 2 \\zeta \\omega s + \\omega^2)^{n}}

    The component's spectrum peaks near ``frequency``, rises as ``f^{4n - 2}`` below it, like
    the steep low-frequency side of a wave spectrum where the accelerometer's noise seen in
    position (``~ f^-4``) dominates, and falls only as ``f^-2`` above it, so the filter keeps
    trusting the accelerometer in the spectrum's high-frequency tail.

    Args:
        frequency: Resonance frequency [Hz].
        damping: Damping ratio ``zeta`` [-].
        order: ``n``, the number of repeated resonances (``2n`` states).
        variance: Stationary variance of the component [m^2], which fixes the noise density.
        dt: Sample period [s].

    Returns:
        ``(Phi, Q, c, c_rate)``: the ``(2n, 2n)`` transition matrix over ``dt``, the
        covariance of the noise it accumulates (Van Loan's method), the output row giving the
        heave and the row giving the expected heave rate (used to bridge dropouts).
    """
    w = 2.0 * math.pi * frequency
    n = 2 * order
    den = np.array([1.0])
    for _ in range(order):
        den = np.polymul(den, [1.0, 2.0 * damping * w, w * w])
    num = np.zeros(n)  # s^(2n - 1)
    num[0] = 1.0
    a, b, cc, _ = signal.tf2ss(num, den)
    c = cc.ravel()
    unit = linalg.solve_continuous_lyapunov(a, -b @ b.T)
    density = variance / float(c @ unit @ c)
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n] = -a
    block[:n, n:] = density * (b @ b.T)
    block[n:, n:] = a.T
    e = linalg.expm(block * dt)
    phi = e[n:, n:].T
    q = phi @ e[:n, n:]
    return phi, 0.5 * (q + q.T), c, c @ a


class HeaveEstimator:
    """Kalman heave estimator on an adaptive wave model with a bias state (the project's best).

    Args:
        dt: Sample period [s].
        frequency: Initial guess of the wave's mean (zero-crossing) frequency [Hz].
        accel_noise: Standard deviation of the accelerometer's white noise per sample [m/s^2]
            (0.05 for an ADIS16350-class sensor at 100 Hz; 0.2 in the thesis test, sec. 4.2).
        bias_drift: Random-walk density of the accelerometer bias [m/s^2/sqrt(s)].
        transient: Time [s] after a reset during which the time-varying Kalman gains of the
            initial tuning (precomputed from a wide initial covariance: heave 1 m, rate 1 m/s,
            bias ``initial_bias_std``) are used, so the bias is found in seconds rather than in
            the minutes the steady-state gain needs; frequency tracking and re-tuning start after it.
        initial_bias_std: Initial standard deviation of the bias [m/s^2].
        heave_std: Initial guess of the heave standard deviation [m].
        damping: Damping ratio of the wave model [-]; 0.15 suits the lab JONSWAP seas, about
            0.003 (with ``adapt=False``) a regular wave of known frequency.
        order: Resonators cascaded per wave component (see :func:`wave_component`).
        components: Frequencies of the wave components relative to the mean frequency [-];
            the heave variance is shared equally between them.
        prior_noise: Standard deviation of the pseudo-measurement ``sum x_i - z`` [m]: how far
            the heave may stray from the wave model.
        adapt: Track the mean frequency and the heave variance and re-tune.
        adaptation_time: Time constant of the averages behind the adaptation [s].
        retune_interval: Shortest time between two re-tunings [s].
        retune_tolerance: Relative change of the tracked frequency that re-tunes [-].
        frequency_range: ``(low, high)`` bounds of the tracked frequency [Hz].

    Raises:
        InvalidInputError: A parameter out of range.
        UnknownOptionError: Unknown keyword arguments.

    Attributes:
        bridged: Whether the last sample was a dropout, bridged by the model.
        bridged_count: Number of bridged samples since construction or :meth:`reset`.
        bias: Estimated accelerometer bias [m/s^2].
        frequency: Frequency the model is tuned to [Hz].
    """

    def __init__(
        self,
        dt: float,
        *,
        frequency: float = 0.3,
        accel_noise: float = 0.05,
        bias_drift: float = 1e-3,
        transient: float = 30.0,
        initial_bias_std: float = 0.1,
        heave_std: float = 0.1,
        damping: float = 0.15,
        order: int = 2,
        components: object = (1.0,),
        prior_noise: float = 1e-3,
        adapt: bool = True,
        adaptation_time: float = 60.0,
        retune_interval: float = 5.0,
        retune_tolerance: float = 0.02,
        frequency_range: object = (0.03, 3.0),
        **unknown: object,
    ) -> None:
        reject_unknown("HeaveEstimator", unknown, _VALID)
        self.dt = check_dt(dt)
        band = as_vector("frequency_range", frequency_range, 2)
        if not 0.0 < band[0] < band[1] < 0.5 / self.dt:
            raise InvalidInputError(
                "frequency_range", f"expected 0 < low < high < Nyquist, got {band}"
            )
        self.frequency_range = (float(band[0]), float(band[1]))
        self.initial_frequency = as_scalar("frequency", frequency, low=band[0], high=band[1])
        self.accel_noise = as_scalar("accel_noise", accel_noise, positive=True)
        self.bias_drift = as_scalar("bias_drift", bias_drift, nonnegative=True)
        self.transient = as_scalar("transient", transient, nonnegative=True)
        self.initial_bias_std = as_scalar("initial_bias_std", initial_bias_std, positive=True)
        self.initial_heave_std = as_scalar("heave_std", heave_std, positive=True)
        self.damping = as_scalar("damping", damping, positive=True, high=1.0)
        if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= 4:
            raise InvalidInputError("order", f"expected an integer in 1..4, got {order!r}")
        self.order = int(order)
        ratios = as_vector("components", components)
        if ratios.size == 0 or np.any(ratios <= 0.0):
            raise InvalidInputError("components", f"expected positive ratios, got {ratios}")
        self.components = tuple(float(r) for r in ratios)
        self.prior_noise = as_scalar("prior_noise", prior_noise, positive=True)
        self.adapt = bool(adapt)
        self.adaptation_time = as_scalar("adaptation_time", adaptation_time, positive=True)
        self.retune_interval = as_scalar("retune_interval", retune_interval, nonnegative=True)
        self.retune_tolerance = as_scalar("retune_tolerance", retune_tolerance, positive=True)
        self._retune_steps = max(1, int(round(self.retune_interval / self.dt)))
        self.reset()

    # ------------------------------------------------------------------ model
    def _tune(self, frequency: float, heave_std: float) -> None:
        """Build the discrete model at ``frequency`` [Hz] and its steady-state gain."""
        dt = self.dt
        damping = self.damping
        m = len(self.components)
        width = 2 * self.order
        n = 3 + width * m
        a = np.zeros((n, n))
        q = np.zeros((n, n))
        h = np.zeros((1, n))
        a[0, :3] = (1.0, dt, -0.5 * dt * dt)
        a[1, 1:3] = (1.0, -dt)
        a[2, 2] = 1.0
        s2 = self.accel_noise**2
        q[:2, :2] = s2 * np.array([[dt**4 / 4.0, dt**3 / 2.0], [dt**3 / 2.0, dt * dt]])
        q[2, 2] = self.bias_drift**2 * dt
        h[0, 0] = -1.0
        share = heave_std**2 / m
        c_rate = np.zeros(n - 3)
        c_out = np.zeros(n - 3)
        for i, ratio in enumerate(self.components):
            phi, qi, c, ca = wave_component(frequency * ratio, damping, self.order, share, dt)
            j = 3 + width * i
            a[j : j + width, j : j + width] = phi
            q[j : j + width, j : j + width] = qi
            h[0, j : j + width] = c
            c_rate[j - 3 : j - 3 + width] = ca
            c_out[j - 3 : j - 3 + width] = c
        r = np.array([[self.prior_noise**2]])
        self._model = (a, q, h, r)
        p = linalg.solve_discrete_are(a.T, h.T, q, r)
        gain = (p @ h.T / (h @ p @ h.T + r)).ravel()
        # per component: (first state index, rows of its transition block)
        self._blocks = [
            (3 + width * i, [tuple(float(v) for v in row) for row in a[j : j + width, j : j + width]])
            for i, j in enumerate(range(3, n, width))
        ]
        self._out_row = [float(v) for v in c_out]
        self._rate_row = [float(v) for v in c_rate]
        self._gain = [float(g) for g in gain]
        self.frequency = frequency
        self._tuned_std = heave_std

    def _transient_gains(self) -> list[list[float]]:
        """Kalman gains of the first ``transient`` seconds from a wide initial covariance."""
        a, q, h, r = self._model
        n = a.shape[0]
        p = np.zeros((n, n))
        p[0, 0] = 1.0
        p[1, 1] = 1.0
        p[2, 2] = self.initial_bias_std**2
        wave = slice(3, n)
        p[wave, wave] = linalg.solve_discrete_lyapunov(a[wave, wave], q[wave, wave])
        gains = []
        eye = np.eye(n)
        for _ in range(int(round(self.transient / self.dt))):
            p = a @ p @ a.T + q
            k = p @ h[0] / (h[0] @ p @ h[0] + r[0, 0])
            p = (eye - np.outer(k, h[0])) @ p
            gains.append(k.tolist())
        return gains

    def reset(self) -> None:
        """Forget the state and return to the initial tuning."""
        self._state = [0.0] * (3 + 2 * self.order * len(self.components))
        f0, s0 = self.initial_frequency, self.initial_heave_std
        self._tracker = CrossingTracker(self.dt, f0, s0, self.adaptation_time)
        self._since_tune = 0
        self._seen = 0
        self.bridged = False
        self.bridged_count = 0
        self._tune(f0, s0)
        self._transient = self._transient_gains()

    @property
    def bias(self) -> float:
        """Estimated accelerometer bias [m/s^2]."""
        return self._state[2]

    @property
    def velocity(self) -> float:
        """Estimated heave velocity [m/s]."""
        return self._state[1]

    # ------------------------------------------------------------------ filtering
    def update(self, acc_vertical: float) -> float:
        """Process one vertical acceleration sample.

        Args:
            acc_vertical: Measured vertical acceleration [m/s^2] (gravity removed); NaN marks
                a dropout, which the wave model bridges.

        Returns:
            The heave estimate [m] at this sample.
        """
        a = as_number("acc_vertical", acc_vertical)
        s = self._state
        dt = self.dt
        z, v, b = s[0], s[1], s[2]
        wave = s[3:]
        for start, rows in self._blocks:
            block = wave[start - 3 : start - 3 + len(rows)]
            for i, row in enumerate(rows):
                s[start + i] = sum(r * x for r, x in zip(row, block))
        total = sum(c * x for c, x in zip(self._out_row, s[3:]))
        if not math.isfinite(a):
            # dropout: the heave and its rate follow the wave model, nothing is corrected
            self.bridged = True
            self.bridged_count += 1
            s[0] = total
            s[1] = sum(c * x for c, x in zip(self._rate_row, s[3:]))
            return total
        self.bridged = False
        u = a - b
        z += dt * v + 0.5 * dt * dt * u
        v += dt * u
        s[0], s[1] = z, v
        innovation = z - total
        step = self._seen
        if step < len(self._transient):
            k = self._transient[step]
            self._seen = step + 1
        else:
            k = self._gain
        for i in range(len(s)):
            s[i] += k[i] * innovation
        z, v = s[0], s[1]
        if self.adapt and self._seen >= len(self._transient):
            # the start-up transient would corrupt the period and variance averages
            self._tracker.add(z)
            self._since_tune += 1
            if self._since_tune >= self._retune_steps:
                self._maybe_retune()
        return z

    def _maybe_retune(self) -> None:
        self._since_tune = 0
        low, high = self.frequency_range
        f = min(max(self._tracker.frequency, low), high)
        std = math.sqrt(self._tracker.variance)
        moved = abs(f / self.frequency - 1.0) > self.retune_tolerance
        if moved or abs(std / self._tuned_std - 1.0) > STD_TOLERANCE:
            self._tune(f, max(std, 1e-6))

    def run(self, acc_vertical: object, *, return_flags: bool = False):
        """Process a whole record, continuing from the current state.

        Args:
            acc_vertical: ``(N,)`` vertical acceleration [m/s^2]; NaN marks dropouts.
            return_flags: Also return the ``(N,)`` boolean mask of bridged samples.

        Returns:
            ``(N,)`` heave estimates [m], or ``(heave, bridged)`` with ``return_flags``.
        """
        acc = as_signal("acc_vertical", acc_vertical)
        out = np.empty(acc.shape[0])
        flags = np.zeros(acc.shape[0], dtype=bool)
        update = self.update
        for i, value in enumerate(acc.tolist()):
            out[i] = update(value)
            flags[i] = self.bridged
        return (out, flags) if return_flags else out

    def __repr__(self) -> str:
        return (
            f"HeaveEstimator(dt={self.dt}, frequency={self.frequency:.4g}, "
            f"accel_noise={self.accel_noise}, components={self.components})"
        )
