r"""Heave from vertical acceleration: a Kalman filter on a rational model of the wave spectrum.

The heave is modelled as white noise through a shaping filter whose spectrum matches the sea
(:mod:`redundancy.estimation.wave_model`): by default the rational fit of the JONSWAP spectrum
(five resonances, ``|G|^2 ~ f^14`` on the steep low-frequency flank), scaled to a peak frequency
``f_p`` and a heave standard deviation ``sigma_z``. The accelerometer measures the model's heave
acceleration plus a bias ``b`` (a random walk) and white noise (eq. 4.1):

.. math:: y_k = f_p^2 C A^2 x_k + b_k + n_k, \qquad x_{k+1} = \Phi(f_p) x_k + w_k

The steady-state Kalman filter on this model is the causal minimum-variance estimator when the
model matches the sea: for a JONSWAP sea it reaches the causal bound of
:func:`redundancy.estimation.bounds.causal_bound` (about 10.8 % of the heave RMS in the moderate
lab sea with an ADIS-class accelerometer; no real-time estimator can do better). The simulated
seas are cut to 0.6-4 f_p, which lowers their bound to about 8.8 %; a finite-order model cannot
follow that sharp edge. A bias cannot make the heave drift: the model's heave has no power at
zero frequency, so a constant offset of the acceleration goes to ``b``.

Adaptation: the variances of the estimated heave and heave rate, averaged over
``adaptation_time``, plus the filter's own error variances (orthogonality of the estimate and
its error), give the heave variance and the spectral mean period
``T_z = 2 pi sqrt(var z / var z')``, hence ``f_p`` from the model's ``T_z f_p``. When either
moves, the model is re-tuned. Re-tuning is spread over samples: the discrete model at the new
``f_p`` is closed-form (rotation blocks; the noise covariance from the frequency-independent
stationary covariance), and the gain's Riccati equation is solved by the doubling algorithm a
few small matrix products per sample (:mod:`redundancy.estimation._riccati`); the old gain
stays in use until the new one is ready. No sample pays for a full solve.

For a regular wave of known frequency (the thesis test, sec. 4.2) use ``model="oscillator"``
(a narrow resonance ``s / (s^2 + 2 zeta w s + w^2)^2``) with ``adapt=False``: a narrow model
pulls the spectral period of its own estimate towards its centre, so adapting it is not stable.
"""

from __future__ import annotations

import math
import operator

import numpy as np
from scipy import linalg, signal

from .._validation import as_scalar, as_vector, check_choice
from ..errors import InvalidInputError
from ._checks import as_number, as_signal, check_dt, reject_unknown
from ._riccati import doubling_steps
from .wave_model import SpectrumModel, jonswap_model, oscillator_model

__all__ = ["HeaveEstimator", "wave_component"]

MODELS = ("jonswap", "oscillator")
STD_TOLERANCE = 0.05  # relative change of the tracked heave std that re-tunes
STATISTICS_PERIOD = 0.05  # [s] between two samples of the adaptation statistics
INITIAL_HEAVE_STD = 1.0  # [m] spread of the heave in the initial covariance (wide)

_VALID = (
    "accel_noise",
    "adapt",
    "adaptation_time",
    "bias_drift",
    "damping",
    "dt",
    "frequency",
    "frequency_range",
    "heave_std",
    "initial_bias_std",
    "model",
    "retune_interval",
    "retune_tolerance",
    "transient",
)
_JONSWAP: SpectrumModel | None = None


def _jonswap() -> SpectrumModel:
    global _JONSWAP
    if _JONSWAP is None:
        _JONSWAP = jonswap_model()
    return _JONSWAP


def wave_component(
    frequency: float, damping: float, order: int, variance: float, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""Exact discretisation of one wave component: white noise through a shaping filter.

    .. math:: G(s) = \frac{s^{2n - 1}}{(s^2 + 2 \zeta \omega s + \omega^2)^{n}}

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
    """Kalman heave estimator on an adaptive wave-spectrum model with a bias state (the best).

    Args:
        dt: Sample period [s].
        frequency: Initial guess of the peak (``model="jonswap"``) or resonance
            (``"oscillator"``) frequency [Hz].
        accel_noise: Standard deviation of the accelerometer's white noise per sample [m/s^2]
            (0.05 for an ADIS16350-class sensor at 100 Hz; 0.2 in the thesis test, sec. 4.2).
        bias_drift: Random-walk density of the accelerometer bias [m/s^2/sqrt(s)].
        transient: Time [s] after a reset during which time-varying Kalman gains from a wide
            initial covariance (heave 1 m, bias ``initial_bias_std``) are used, so the bias is
            found in seconds; adaptation starts after it.
        initial_bias_std: Initial standard deviation of the bias [m/s^2].
        heave_std: Initial guess of the heave standard deviation [m].
        model: ``"jonswap"`` (rational JONSWAP fit) or ``"oscillator"`` (one narrow resonance).
        damping: Damping ratio of the oscillator model [-].
        adapt: Track the peak frequency and the heave variance and re-tune.
        adaptation_time: Time constant of the averages behind the adaptation [s].
        retune_interval: Time between two checks of the tracked values [s].
        retune_tolerance: Relative change of the tracked frequency that re-tunes [-].
        frequency_range: ``(low, high)`` bounds of the tracked frequency [Hz].

    Raises:
        InvalidInputError: A parameter out of range.
        UnknownChoiceError: Unknown model.
        UnknownOptionError: Unknown keyword arguments.

    Attributes:
        bridged: Whether the last sample was a dropout, bridged by the model.
        bridged_count: Number of bridged samples since construction or :meth:`reset`.
        frequency: Peak (resonance) frequency the model is tuned to [Hz].
        heave_std: Heave standard deviation the model is tuned to [m].
        retunes: Number of completed re-tunings since :meth:`reset`.
    """

    def __init__(
        self,
        dt: float,
        *,
        frequency: float = 0.3,
        accel_noise: float = 0.05,
        bias_drift: float = 1e-4,
        transient: float = 30.0,
        initial_bias_std: float = 0.1,
        heave_std: float = 0.1,
        model: str = "jonswap",
        damping: float = 0.003,
        adapt: bool = True,
        adaptation_time: float = 120.0,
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
        self.model = check_choice("model", model, MODELS)
        self.damping = as_scalar("damping", damping, positive=True, high=0.99)
        self.adapt = bool(adapt)
        self.adaptation_time = as_scalar("adaptation_time", adaptation_time, positive=True)
        self.retune_interval = as_scalar("retune_interval", retune_interval, positive=True)
        self.retune_tolerance = as_scalar("retune_tolerance", retune_tolerance, positive=True)
        self._spectrum = _jonswap() if self.model == "jonswap" else oscillator_model(self.damping)
        sm = self._spectrum
        self._n = sm.a.shape[0]
        self._rotations = all(size == 2 for _, size in sm.blocks)
        self._rotation_rates = [(j, float(sm.a[j, j]), float(sm.a[j + 1, j])) for j, _ in sm.blocks]
        width = self._n + 1
        self._rotation_index = np.array(
            [
                [j * width + j, j * width + j + 1, (j + 1) * width + j, (j + 1) * width + j + 1]
                for j, _ in sm.blocks
            ]
        ).ravel()
        self._identity = np.eye(width)
        self._acc_row = sm.c @ sm.a @ sm.a
        self._covariance = np.zeros((self._n + 1, self._n + 1))  # model states, then the bias
        self._covariance[: self._n, : self._n] = sm.covariance
        self._rate_row = sm.c @ sm.a
        self._stride = max(1, int(round(STATISTICS_PERIOD / self.dt)))
        self._check_steps = max(1, int(round(self.retune_interval / self.dt)))
        self._alpha = min(1.0, self._stride * self.dt / self.adaptation_time)
        self.reset()

    # ------------------------------------------------------------------ model
    def _discrete(self, frequency: float, std: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Phi, Q, h)`` of the state (model states, bias) at ``frequency`` [Hz], ``std`` [m]."""
        phi = self._transition(frequency)
        return phi, self._noise(phi, std), self._measurement(frequency)

    def _transition(self, frequency: float) -> np.ndarray:
        """``Phi``: closed-form rotation blocks ``exp(f_p A dt)``, or ``expm`` for a dense block."""
        steps = self._transition_steps(frequency)
        while True:
            try:
                next(steps)
            except StopIteration as done:
                return done.value

    def _transition_steps(self, frequency: float):
        """Generator of :meth:`_transition` in two steps."""
        n = self._n
        if not self._rotations:
            phi = np.eye(n + 1)
            phi[:n, :n] = linalg.expm(self._spectrum.a * (frequency * self.dt))
            return phi
        scale = frequency * self.dt
        values = []
        for _, sigma, omega in self._rotation_rates:
            growth = math.exp(sigma * scale)
            c = growth * math.cos(omega * scale)
            s = growth * math.sin(omega * scale)
            values += (c, -s, s, c)
        yield
        phi = self._identity.copy()
        phi.flat[self._rotation_index] = values
        return phi

    def _noise_steps(self, phi: np.ndarray, std: float):
        """Generator of ``Q``: ``std^2 (P - Phi P Phi^T)`` (stationary ``P``) and the bias walk."""
        n = self._n
        stationary = (std * std) * self._covariance
        product = phi @ stationary
        yield
        block = stationary - product @ phi.T
        yield
        q = 0.5 * (block + block.T)
        q[n, n] = self.bias_drift**2 * self.dt
        return q

    def _noise(self, phi: np.ndarray, std: float) -> np.ndarray:
        steps = self._noise_steps(phi, std)
        while True:
            try:
                next(steps)
            except StopIteration as done:
                return done.value

    def _measurement(self, frequency: float) -> np.ndarray:
        """``h``: heave acceleration ``f_p^2 C A^2`` of the model states, plus the bias."""
        h = np.empty(self._n + 1)
        h[: self._n] = frequency**2 * self._acc_row
        h[self._n] = 1.0
        return h

    def _tuning(self, frequency: float, std: float, phi: np.ndarray, h: np.ndarray, p: np.ndarray):
        """Generator of the new tuning from the steady-state prior covariance ``p``, in steps.

        Returns (as its value) the attributes to install.
        """
        n = self._n
        ph = p @ h
        gain = ph / (h @ ph + self.accel_noise**2)
        yield
        post = p - np.outer(gain, ph)
        yield
        c = np.zeros(n + 1)
        c[:n] = self._spectrum.c
        cv = np.zeros(n + 1)
        cv[:n] = frequency * self._rate_row
        yield
        error_z = float(c @ post @ c)
        error_v = float(cv @ post @ cv)
        yield
        h_list = h.tolist()
        tuned = {
            "_phi": phi,
            "_h_vector": h,
            "_h": h_list,
            "_gain": gain.tolist(),
            "_c": c.tolist(),
            "_cv": cv.tolist(),
            "_error_z": error_z,
            "_error_v": error_v,
            "_forecast_rows": None,
            "frequency": frequency,
            "heave_std": std,
        }
        yield
        if self._rotations:
            tuned["_blocks"] = [
                (
                    j,
                    *phi[j, j : j + 2].tolist(),
                    *phi[j + 1, j : j + 2].tolist(),
                    h_list[j],
                    h_list[j + 1],
                )
                for j, _ in self._spectrum.blocks
            ]
        else:
            tuned["_phi_rows"] = phi[:n, :n].tolist()
        return tuned

    def _tune_now(self, frequency: float, std: float) -> None:
        phi, q, h = self._discrete(frequency, std)
        p = linalg.solve_discrete_are(phi.T, h[:, None], q, np.array([[self.accel_noise**2]]))
        steps = self._tuning(frequency, std, phi, h, p)
        while True:
            try:
                next(steps)
            except StopIteration as done:
                self.__dict__.update(done.value)
                break
        self._q = q

    def _retune(self, frequency: float, std: float):
        """Generator: re-tune to ``frequency``, ``std`` one small-matrix operation per sample."""
        phi = yield from self._transition_steps(frequency)
        yield
        h = self._measurement(frequency)
        yield
        q = yield from self._noise_steps(phi, std)
        yield
        p = yield from doubling_steps(phi, q, h, self.accel_noise**2)
        yield
        tuned = yield from self._tuning(frequency, std, phi, h, p)
        self.__dict__.update(tuned)  # one switch: the old tuning serves until here
        self.retunes += 1

    def _transient_gains(self) -> list[list[float]]:
        """Kalman gains of the first ``transient`` seconds from a wide initial covariance."""
        n = self._n
        phi, q, h = self._phi, self._q, self._h_vector
        p = np.zeros((n + 1, n + 1))
        p[:n, :n] = INITIAL_HEAVE_STD**2 * self._spectrum.covariance
        p[n, n] = self.initial_bias_std**2
        r = self.accel_noise**2
        gains = []
        for _ in range(int(round(self.transient / self.dt))):
            p = phi @ p @ phi.T + q
            ph = p @ h
            k = ph / (h @ ph + r)
            p = p - np.outer(k, ph)
            gains.append(k.tolist())
        return gains

    def reset(self) -> None:
        """Forget the state and return to the initial tuning."""
        self._state = [0.0] * (self._n + 1)
        self._seen = 0
        self._since_check = 0
        self._since_statistics = 0
        self._statistics = 0
        self._mean_z2 = 0.0
        self._mean_v2 = 0.0
        self._pending = None
        self.bridged = False
        self.bridged_count = 0
        self.retunes = 0
        self._tune_now(self.initial_frequency, self.initial_heave_std)
        self._transient = self._transient_gains()

    @property
    def bias(self) -> float:
        """Estimated accelerometer bias [m/s^2]."""
        return self._state[-1]

    @property
    def measured_heave_std(self) -> float:
        r"""The heave standard deviation [m] the adaptation measures now.

        .. math:: \hat\sigma_z = \sqrt{\overline{\hat z^2} + P_z}

        the mean square of the estimate over the adaptation statistics (averaged over
        ``adaptation_time``, sampled every 0.05 s) plus the filter's own error variance (the
        estimate and its error are orthogonal). The model's ``heave_std`` follows it when they
        differ by more than 5 % (``STD_TOLERANCE``), so it is the sea's height over the last
        ``adaptation_time``, not over the whole record. Zero before the first statistics.
        """
        if not self._statistics:
            return 0.0
        return math.sqrt(max(self._mean_z2 + self._error_z, 0.0))

    @property
    def crossing_frequency(self) -> float:
        """Mean zero-crossing frequency ``1 / T_z`` of the tuned model [Hz]."""
        return self.frequency / self._spectrum.crossing_period

    @property
    def retuning(self) -> bool:
        """Whether a re-tune is in progress (the previous tuning is still in use)."""
        return self._pending is not None

    @property
    def velocity(self) -> float:
        """Estimated heave velocity [m/s]."""
        return sum(map(operator.mul, self._cv, self._state))

    # ------------------------------------------------------------------ filtering
    def update(self, acc_vertical: float) -> float:
        """Process one vertical acceleration sample.

        Args:
            acc_vertical: Measured vertical acceleration [m/s^2] (gravity removed); NaN marks
                a dropout, which the wave model bridges.

        Returns:
            The heave estimate [m] at this sample.
        """
        a = acc_vertical if type(acc_vertical) is float else as_number("acc_vertical", acc_vertical)
        s = self._state
        predicted = s[-1]
        if self._rotations:
            for j, p11, p12, p21, p22, h1, h2 in self._blocks:
                x1 = s[j]
                x2 = s[j + 1]
                y1 = p11 * x1 + p12 * x2
                y2 = p21 * x1 + p22 * x2
                s[j] = y1
                s[j + 1] = y2
                predicted += h1 * y1 + h2 * y2
        else:
            n = self._n
            wave = s[:n]
            s[:n] = [sum(map(operator.mul, row, wave)) for row in self._phi_rows]
            predicted = sum(map(operator.mul, self._h, s))
        if a != a or a in (math.inf, -math.inf):
            self.bridged = True
            self.bridged_count += 1
            z = sum(map(operator.mul, self._c, s))
        else:
            self.bridged = False
            innovation = a - predicted
            step = self._seen
            if step < len(self._transient):
                k = self._transient[step]
                self._seen = step + 1
            else:
                k = self._gain
            s = [x + g * innovation for x, g in zip(s, k, strict=True)]
            self._state = s
            z = sum(map(operator.mul, self._c, s))
        if self._pending is not None:
            try:
                next(self._pending)
            except StopIteration:
                self._pending = None
        if self.adapt and self._seen >= len(self._transient):
            self._adapt(z)
        return z

    def _adapt(self, z: float) -> None:
        self._since_statistics += 1
        if self._since_statistics >= self._stride:
            self._since_statistics = 0
            self._statistics += 1
            alpha = max(self._alpha, 1.0 / self._statistics)
            v = sum(map(operator.mul, self._cv, self._state))
            self._mean_z2 += alpha * (z * z - self._mean_z2)
            self._mean_v2 += alpha * (v * v - self._mean_v2)
        self._since_check += 1
        if self._since_check >= self._check_steps and self._pending is None and self._statistics:
            self._since_check = 0
            var_z = self._mean_z2 + self._error_z
            var_v = self._mean_v2 + self._error_v
            if var_v <= 0.0 or var_z <= 0.0:
                return
            period = 2.0 * math.pi * math.sqrt(var_z / var_v)
            low, high = self.frequency_range
            f = min(max(self._spectrum.crossing_period / period, low), high)
            std = math.sqrt(var_z)
            moved = abs(f / self.frequency - 1.0) > self.retune_tolerance
            if moved or abs(std / self.heave_std - 1.0) > STD_TOLERANCE:
                self._pending = self._retune(f, std)

    def forecast(self, steps: int) -> np.ndarray:
        """Heave predicted by the model from the current state, ``t + dt .. t + steps dt`` [m].

        The optimal linear prediction under the model: ``C Phi^j x`` (the bias does not enter
        the heave). ``steps`` must be a positive integer.
        """
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise InvalidInputError("steps", f"expected a positive integer, got {steps!r}")
        rows = self._forecast_rows
        if rows is None or rows.shape[0] < steps:
            n = self._n
            rows = np.empty((steps, n + 1))
            row = np.asarray(self._c)
            for j in range(steps):
                row = row @ self._phi
                rows[j] = row
            self._forecast_rows = rows
        return rows[:steps] @ np.asarray(self._state)

    def run(self, acc_vertical: object, *, return_flags: bool = False):
        """Process a whole record, continuing from the current state.

        Args:
            acc_vertical: ``(N,)`` vertical acceleration [m/s^2]; NaN marks dropouts.
            return_flags: Also return the ``(N,)`` boolean mask of bridged samples.

        Returns:
            ``(N,)`` heave estimates [m], or ``(heave, bridged)`` with ``return_flags``.
        """
        acc = as_signal("acc_vertical", acc_vertical)
        update = self.update
        out = np.array([update(value) for value in acc.tolist()], dtype=float)
        flags = ~np.isfinite(acc)
        return (out, flags) if return_flags else out

    def __repr__(self) -> str:
        return (
            f"HeaveEstimator(dt={self.dt}, model={self.model!r}, frequency={self.frequency:.4g}, "
            f"heave_std={self.heave_std:.4g}, accel_noise={self.accel_noise})"
        )
