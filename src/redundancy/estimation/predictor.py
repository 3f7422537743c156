r"""Heave (or pitch) predicted over a horizon by an on-line autoregressive model.

The signal, sampled every ``decimation`` samples (10 Hz by default), is fitted by
an order-``p`` autoregressive model whose coefficients follow the sea by recursive least squares
with exponential forgetting:

.. math:: y_k = \sum_{i=1}^{p} a_i y_{k-i} + e_k, \qquad
    \hat a \leftarrow \hat a + \frac{P \varphi}{\lambda + \varphi^T P \varphi} e_k

The forecast iterates the model on the coarse grid from the newest coarse sample and is
interpolated (cubic Lagrange) to the horizon ``t + dt .. t + H dt``; the misfit of the newest
(off-grid) sample is blended out over one coarse step. A wave record is a narrow-band sum of
harmonics, which an AR model of a few wave periods' memory predicts well (the default order 64
at 10 Hz spans 6.4 s, about three peak periods of the lab seas); unlike a fixed bank of
oscillators it needs no frequency grid and adapts to whatever spectrum the sea has. The same
class predicts pitch when fed pitch samples.

The ``O(p^2)`` recursive-least-squares step of each model sample is spread over the input
samples that follow it (coefficients, covariance downdate, forgetting), with BLAS calls on a
covariance kept in scaled form, so every ``update`` stays within a few microseconds.

Limits: :func:`redundancy.estimation.bounds.prediction_bound` gives the best linear predictor
of a sea's heave from its own (noisy) past, and :func:`~redundancy.estimation.bounds.causal_bound`
with ``lead`` the best prediction from the accelerometer itself. The model's grid is a limit of
its own: a sea's heave carries its ``f^-5`` tail (to 10 f_p, 4.5 Hz in the moderate lab sea),
whose content between 10 Hz samples is lost, so on that sea the best predictor on the 10 Hz
grid errs by 5.4 % of the heave RMS at 0.1 s and 19.9 % at 0.5 s (100 Hz: 1.1 %, 14.8 %); this
predictor reaches 12 % and 28 %. ``decimation=5, order=128`` (20 Hz, the same 6.4 s span) gives
2.2 % and 26 % at four times the cost. Roll and pitch, whose spectra fall steeply above the
peak (the slope averaged over the footprint), lose nothing on the 10 Hz grid. For heave the
motion reference unit's forecast (:meth:`MotionReferenceUnit.forecast
<redundancy.estimation.MotionReferenceUnit.forecast>`) predicts from the accelerometer.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import blas

from .._validation import as_scalar
from ..errors import InvalidInputError
from ._checks import as_number, as_signal, check_dt, reject_unknown

__all__ = ["HeavePredictor"]

RESCALE = 1e6  # renormalise the stored RLS covariance when its scale factor exceeds this

_VALID = ("decimation", "dt", "forgetting", "horizon_steps", "order", "regularisation")


def _positive_int(name: str, value: object, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise InvalidInputError(name, f"expected an integer >= {low}, got {value!r}")
    return int(value)


class HeavePredictor:
    """Streaming predictor of a wave-driven signal (heave [m] or pitch [rad]).

    Args:
        dt: Sample period of the input [s].
        horizon_steps: Number of future samples predicted, ``t + dt .. t + horizon_steps dt``.
        decimation: Input samples per model sample; by default the nearest to 0.1 s.
        order: Autoregressive order ``p`` (model samples of memory).
        forgetting: RLS forgetting factor ``lambda`` per model sample (memory
            ``decimation dt / (1 - lambda)`` [s]).
        regularisation: Initial ``P = I / regularisation`` of the RLS, relative to the
            signal's first samples' mean square [-].

    Raises:
        InvalidInputError: A parameter out of range.
        UnknownOptionError: Unknown keyword arguments.

    Attributes:
        bridged: Whether the last sample was a dropout (NaN), replaced by the model's forecast.
        bridged_count: Number of bridged samples.
        coefficients: ``(p,)`` current AR coefficients ``a_1 .. a_p``.
    """

    def __init__(
        self,
        dt: float,
        horizon_steps: int,
        *,
        decimation: int | None = None,
        order: int = 64,
        forgetting: float = 0.999,
        regularisation: float = 1e-3,
        **unknown: object,
    ) -> None:
        reject_unknown("HeavePredictor", unknown, _VALID)
        self.dt = check_dt(dt)
        self.horizon_steps = _positive_int("horizon_steps", horizon_steps)
        if decimation is None:
            decimation = max(1, int(round(0.1 / self.dt)))
        self.decimation = _positive_int("decimation", decimation)
        self.order = _positive_int("order", order, 2)
        self.forgetting = as_scalar("forgetting", forgetting, positive=True, high=1.0)
        self.regularisation = as_scalar("regularisation", regularisation, positive=True)
        # coarse steps needed to cover the horizon from a coarse sample up to d - 1 samples old
        self._coarse_steps = (self.horizon_steps + self.decimation - 1) // self.decimation + 1
        steps = np.arange(1, self.horizon_steps + 1, dtype=float)
        self._blend = np.exp(-steps / self.decimation)
        # cubic Lagrange interpolation on the coarse grid, precomputed for every phase:
        # forecast array index j holds coarse time j - 1 (index 0 is the sample before the newest)
        self._taps = []
        for phase in range(self.decimation):
            u = np.concatenate([[phase], phase + steps]) / self.decimation
            i = np.floor(u).astype(int)
            t = u - i
            index = np.clip(i[:, None] + np.arange(4)[None, :], 0, self._coarse_steps + 1)
            weights = np.column_stack(
                [
                    -t * (t - 1) * (t - 2) / 6,
                    (t + 1) * (t - 1) * (t - 2) / 2,
                    -(t + 1) * t * (t - 2) / 2,
                    (t + 1) * t * (t - 1) / 6,
                ]
            )
            self._taps.append((index, weights))
        self.reset()

    def reset(self) -> None:
        """Forget the model and the history."""
        p = self.order
        self._history = np.zeros(p)  # newest first
        self._filled = 0
        self._theta = np.zeros(p)
        self._cov = None
        self._scale = 1.0
        self._pending = []
        self._phase = 0  # input samples since the newest coarse sample
        self._forecast = None
        self._last = 0.0
        self.bridged = False
        self.bridged_count = 0

    @property
    def coefficients(self) -> np.ndarray:
        """``(p,)`` current autoregressive coefficients."""
        return self._theta.copy()

    def update(self, sample: float) -> None:
        """Take in the newest sample of the signal (NaN marks a dropout).

        The recursive-least-squares step of a new model sample is spread over the input
        samples that follow it (gain and coefficients, covariance downdate, forgetting), so no
        single sample carries the whole ``O(p^2)`` update. The forecast of a model sample uses
        the coefficients as they were when it arrived.

        Args:
            sample: Heave [m] (or pitch [rad]) at the current time.
        """
        y = sample if type(sample) is float else as_number("sample", sample)
        if y == y and y not in (math.inf, -math.inf):
            self.bridged = False
        else:
            self.bridged = True
            self.bridged_count += 1
        self._phase += 1
        if self._phase < self.decimation:
            if not self.bridged:
                self._last = y
            if self._pending:
                self._pending.pop()()
            return
        while self._pending:  # fewer samples per model sample than parts: finish the last step
            self._pending.pop()()
        self._phase = 0
        self._forecast = None
        history = self._history
        if self.bridged:
            y = float(self._theta @ history) if self._filled >= self.order else self._last
        elif self._filled >= self.order:
            self._queue_learning(history.copy(), y)
        history[1:] = history[:-1]
        history[0] = y
        self._filled += 1
        self._last = y

    def _queue_learning(self, phi: np.ndarray, y: float) -> None:
        """Queue one recursive-least-squares step on regressor ``phi`` and target ``y``.

        The covariance is kept as ``P = scale * stored`` (Fortran order, updated in place by
        BLAS), so the forgetting ``P / lambda`` is a scalar update; ``stored`` is renormalised
        when ``scale`` grows large.
        """
        if self._cov is None:
            level = float(phi @ phi) / phi.size
            self._cov = np.asfortranarray(
                np.eye(phi.size) / (self.regularisation * max(level, 1e-12))
            )
            self._scale = 1.0
        cov = self._cov
        work = [0.0, phi]

        def coefficients() -> None:
            g = blas.dgemv(1.0, cov, phi)  # P is symmetric: P phi = (phi^T P)^T
            s = self._scale
            denominator = self.forgetting + s * blas.ddot(phi, g)
            innovation = y - blas.ddot(self._theta, phi)
            self._theta = blas.daxpy(g, self._theta, a=s * innovation / denominator)
            work[0] = s / denominator
            work[1] = g

        def downdate() -> None:
            blas.dger(-work[0], work[1], work[1], a=cov, overwrite_a=1)

        def forget() -> None:
            self._scale /= self.forgetting
            if self._scale > RESCALE:
                np.multiply(cov, self._scale, out=cov)
                self._scale = 1.0

        self._pending = [forget, downdate, coefficients]  # popped from the end

    def predict(self) -> np.ndarray:
        """``(horizon_steps,)`` predicted signal at ``t + dt, ..., t + horizon_steps dt``."""
        if self._forecast is None:
            coarse = np.empty(self._coarse_steps + 2)
            coarse[0] = self._history[1]
            coarse[1] = self._history[0]
            if self._filled >= self.order:
                p = self.order
                steps = coarse.size - 2
                buffer = np.empty(p + steps)
                buffer[:p] = self._history[::-1]  # oldest first
                weights = self._theta[::-1].copy()
                for k in range(steps):
                    buffer[p + k] = blas.ddot(weights, buffer[k : k + p])
                coarse[2:] = buffer[p:]
            else:
                coarse[2:] = self._history[0]
            self._forecast = coarse
        index, weights = self._taps[self._phase]
        values = (self._forecast[index] * weights).sum(axis=1)
        prediction = values[1:]
        if self._phase:
            # the newest sample is off the coarse grid: blend its misfit out over the horizon
            prediction = prediction + (self._last - values[0]) * self._blend
        return prediction

    def run(self, samples: object) -> np.ndarray:
        """Feed a whole record and return the prediction after each sample.

        Args:
            samples: ``(N,)`` signal (NaN marks dropouts).

        Returns:
            ``(N, horizon_steps)``; row ``k`` predicts samples ``k + 1 .. k + horizon_steps``.
        """
        y = as_signal("samples", samples)
        out = np.empty((y.shape[0], self.horizon_steps))
        for k, value in enumerate(y.tolist()):
            self.update(value)
            out[k] = self.predict()
        return out

    def __repr__(self) -> str:
        return (
            f"HeavePredictor(dt={self.dt}, horizon_steps={self.horizon_steps}, "
            f"decimation={self.decimation}, order={self.order}, forgetting={self.forgetting})"
        )
