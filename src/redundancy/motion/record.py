r"""A signal tabulated on a uniform grid with its first two derivatives, evaluable anywhere inside.

A :class:`HermiteRecord` holds ``C`` channels of a signal ``x(t)``, its rate ``x'(t)`` and its
acceleration ``x''(t)`` at ``t_n = start + n h``. Between two samples it is the quintic
Hermite interpolant: on ``[t_n, t_{n+1}]``, with ``s = (t - t_n) / h``,

.. math::
    x(t) = \sum_{j} H^0_j(s)\, x_{n+j} + h H^1_j(s)\, x'_{n+j} + h^2 H^2_j(s)\, x''_{n+j},
    \qquad j \in \{0, 1\}

the unique quintic whose value and first two derivatives match the samples at both ends. Its
rate and acceleration are the first and second derivatives of that same quintic, so the
interpolated pose, velocity and acceleration are exactly consistent with each other, continuous
(C2) across samples, and equal to the tabulated samples on the grid.

Error for a band-limited signal: for a harmonic of angular frequency ``omega`` and amplitude
``A`` the largest value error is ``(omega h / 2)^6 / 720 A`` (the Hermite remainder ``x^(6)(xi)
(s (1 - s))^3 h^6 / 6!`` at ``s = 1/2``); the rate error is about ``(omega h)^5 / 14000 omega A``
and the acceleration error about ``(omega h)^4 / 2000 omega^2 A`` (measured). At 10 samples per
period (``omega h = 0.63``) that is 1.3e-6, 7e-6 and 8e-5 of the harmonic's amplitude, rate and
acceleration; at 100 samples per period 1.3e-12, 7e-11 and 8e-9.

Evaluation paths (one interpolant, three ways to apply it):

* times on the grid: the samples themselves, copied (exact);
* evenly spaced times whose step divides ``h`` (e.g. a 1 kHz plant grid on a 100 Hz record):
  the ``m = h / step`` sub-sample offsets share their weights, so each output is one matrix
  product ``(C, n, 6) @ (6, m)``;
* any other times: the interval of each time is found and its six weights applied.

scipy has the same interpolant (``scipy.interpolate.BPoly.from_derivatives``), but it builds its
pieces in a Python loop over intervals and evaluates an hour of 1 kHz samples in about 10 s;
the tests use it as the reference for this implementation.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidInputError

__all__ = ["HermiteRecord"]

# Quintic Hermite basis on s in [0, 1], in the order (x_0, h x'_0, h^2 x''_0, x_1, h x'_1,
# h^2 x''_1); row b holds the coefficients of s^0 .. s^5. Each is 1 in its own condition
# (value, first or second derivative at s = 0 or 1) and 0 in the five others.
_BASIS = np.array(
    [
        [1.0, 0.0, 0.0, -10.0, 15.0, -6.0],
        [0.0, 1.0, 0.0, -6.0, 8.0, -3.0],
        [0.0, 0.0, 0.5, -1.5, 1.5, -0.5],
        [0.0, 0.0, 0.0, 10.0, -15.0, 6.0],
        [0.0, 0.0, 0.0, -4.0, 7.0, -3.0],
        [0.0, 0.0, 0.0, 0.5, -1.0, 0.5],
    ]
)
_ON_GRID = 1e-9  # relative position (in steps) below which a time counts as a grid time
_UNIFORM = 1e-9  # relative deviation of a time array from an even grid accepted as even
_ROWS = 2048  # intervals per block of the even path (small products stay single-threaded)
_CACHE = 16  # weight sets of the even path kept per record (a loop asks the same few)


def _weight_polynomials(step: float) -> np.ndarray:
    """``(6, 18)``: powers ``s^0..s^5`` to the weights of (x0, v0, a0, x1, v1, a1) for x, x', x''.

    The samples enter unscaled, so the weights carry the ``h``, ``h^2`` of the basis and the
    ``1 / h``, ``1 / h^2`` of ``d/dt = d/ds / h``.
    """
    h, h2 = step, step * step
    value = _BASIS * np.array([1.0, h, h2, 1.0, h, h2])[:, None]  # (b, k)
    k = np.arange(6.0)
    rate = np.zeros_like(value)
    rate[:, :5] = value[:, 1:] * k[1:] / h  # d/ds s^k = k s^(k-1)
    acceleration = np.zeros_like(value)
    acceleration[:, :4] = value[:, 2:] * (k[2:] * k[1:5]) / h2
    return np.concatenate([value.T, rate.T, acceleration.T], axis=1)


class HermiteRecord:
    """Values, rates and accelerations of ``C`` channels on ``start + n step``.

    Args:
        start: Time of the first sample [s].
        step: Sample spacing ``h`` [s], > 0.
        table: ``(3, C, N)`` samples: values, their rates and their accelerations, channel-major.
            It is not copied (the record reads it through a read-only view): do not change it
            afterwards.
        end: Last time that may be asked for [s], at most ``start + (N - 1) step`` (the default),
            or ``start + N step`` for a periodic record.
        name: What the record is, for error messages.
        periodic: Whether sample ``N`` is sample 0 (a record synthesised over one period), so
            the last interval runs from sample ``N - 1`` back to sample 0.

    Raises:
        InvalidInputError: Bad shapes, fewer than two samples, non-finite samples or a bad
            ``end``.
    """

    def __init__(
        self,
        start: float,
        step: float,
        table: np.ndarray,
        end: float | None = None,
        name: str = "record",
        periodic: bool = False,
    ) -> None:
        table = np.asarray(table, dtype=float)
        if table.ndim != 3 or table.shape[0] != 3 or table.shape[2] < 2:
            raise InvalidInputError(
                "table", f"expected shape (3, C, N) with N >= 2, got {table.shape}"
            )
        if not (math.isfinite(start) and math.isfinite(step) and step > 0.0):
            raise InvalidInputError(
                "step", f"need a finite start and a step > 0, got {start}, {step}"
            )
        if not np.all(np.isfinite(table)):
            raise InvalidInputError("table", "has non-finite entries")
        last = start + (table.shape[2] - (0 if periodic else 1)) * step
        end = last if end is None else float(end)
        if not (start <= end <= last * (1 + 1e-12) + 1e-12):
            raise InvalidInputError("end", f"must lie in [{start}, {last}] s, got {end}")
        view = table.view()
        view.flags.writeable = False
        self.start = float(start)
        self.step = float(step)
        self.end = end
        self.name = name
        self._table = view
        self._size = table.shape[2]
        self.periodic = bool(periodic)
        # the last interval that may hold a time, and whether it wraps to sample 0
        self._last = self._size - 1 if self.periodic else self._size - 2
        self._tol = _ON_GRID * self.step
        self._poly = _weight_polynomials(self.step)
        self._even_weights: dict[tuple[int, float], np.ndarray] = {}

    def _weights(self, s: np.ndarray) -> np.ndarray:
        """``(3, 6, S)`` weights of the samples (x0, v0, a0, x1, v1, a1) for x, x', x''."""
        powers = s[:, None] ** np.arange(6)  # (S, 6)
        return (powers @ self._poly).reshape(s.shape[0], 3, 6).transpose(1, 2, 0)

    @property
    def channels(self) -> int:
        """Number of channels ``C``."""
        return int(self._table.shape[1])

    def __len__(self) -> int:
        return self._size

    def grid(self) -> np.ndarray:
        """``(N,)`` sample times [s]."""
        return self.start + np.arange(self._size) * self.step

    def samples(self) -> np.ndarray:
        """The ``(3, C, N)`` samples (read-only view)."""
        return self._table[:, :, : self._size]

    def _check_span(self, times: np.ndarray) -> None:
        low, high = float(times.min()), float(times.max())
        tol = self._tol + 1e-12 * max(abs(self.start), abs(self.end))
        if low < self.start - tol or high > self.end + tol:
            bad = low if low < self.start - tol else high
            raise InvalidInputError(
                "t",
                f"time {bad:.6g} s is outside the {self.name} [{self.start:g}, {self.end:g}] s; "
                "build it with a longer duration",
            )

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, rate and acceleration at ``times``.

        Args:
            times: ``(S,)`` finite times [s] inside ``[start, end]``.

        Returns:
            Three ``(S, C)`` arrays (new arrays, in channel-major memory order).

        Raises:
            InvalidInputError: A time outside the record.
        """
        count = times.shape[0]
        channels = self.channels
        if count == 0:
            empty = np.zeros((0, channels))
            return empty, empty.copy(), empty.copy()
        self._check_span(times)
        if count >= 2:
            spacing = (times[-1] - times[0]) / (count - 1)
            if spacing > 0.0:
                deviation = np.arange(count, dtype=float)
                deviation *= spacing
                deviation += times[0]
                deviation -= times
                np.abs(deviation, out=deviation)
                if float(deviation.max()) <= _UNIFORM * max(spacing, self._tol):
                    ratio = self.step / spacing
                    sub = round(ratio)
                    if sub >= 1 and abs(ratio - sub) <= 1e-9 * ratio:
                        return self._even((times[0] - self.start) / self.step, sub, count)
        return self._anywhere((times - self.start) / self.step)

    def _even(self, first: float, sub: int, count: int) -> tuple[np.ndarray, ...]:
        """Evenly spaced times ``step / sub`` apart starting at grid position ``first``."""
        index = math.floor(first + _ON_GRID)
        offset = (first - index) * sub  # position inside the first interval [sub-steps]
        phase = math.floor(offset + _ON_GRID * sub)
        fraction = offset - phase
        if fraction <= _ON_GRID * sub:
            fraction = 0.0
        if phase >= sub:
            index, phase = index + 1, phase - sub
        index = min(max(index, 0), self._size - 1)
        if sub == 1 and fraction == 0.0 and index + count <= self._size:  # the samples themselves
            window = self._table[:, :, index : index + count]
            return tuple(np.array(window[o].T, order="F") for o in range(3))
        intervals = -(-(phase + count) // sub)
        key = (sub, fraction)
        weights = self._even_weights.get(key)
        if weights is None:
            weights = self._weights((fraction + np.arange(sub)) / sub)  # (3, 6, sub)
            if len(self._even_weights) >= _CACHE:
                self._even_weights.clear()
            self._even_weights[key] = weights
        channels = self.channels
        table = self._table
        out = np.empty((3, channels, intervals, sub))
        # in blocks of intervals, so that each product stays small (single-threaded BLAS) and
        # its operand in cache: (C, rows, 6) samples at both ends of each interval @ (6, sub)
        block = np.empty((6, channels, min(intervals, _ROWS)))
        for first_row in range(0, intervals, _ROWS):
            rows = min(_ROWS, intervals - first_row)
            left = index + first_row
            for side in (0, 1):
                low = left + side
                for order in range(3):
                    row = 3 * side + order
                    if low + rows <= self._size:
                        block[row, :, :rows] = table[order, :, low : low + rows]
                    elif self.periodic:  # sample N + j is sample j
                        wrapped = np.arange(low, low + rows) % self._size
                        block[row, :, :rows] = table[order][:, wrapped]
                    else:  # only the right end of a last time on the last sample: weight 0
                        have = max(self._size - low, 0)
                        block[row, :, :have] = table[order, :, low:]
                        block[row, :, have:rows] = table[order, :, -1:]
            operand = block[:, :, :rows].transpose(1, 2, 0)
            for order in range(3):
                np.matmul(operand, weights[order], out=out[order, :, first_row : first_row + rows])
        values = out.reshape(3, channels, intervals * sub)[:, :, phase : phase + count]
        return tuple(values[order].T for order in range(3))

    def _anywhere(self, position: np.ndarray) -> tuple[np.ndarray, ...]:
        index = np.floor(position + _ON_GRID).astype(np.intp)
        np.minimum(index, self._last, out=index)  # a time on the last sample: s = 1
        np.maximum(index, 0, out=index)
        fraction = position - index
        fraction[np.abs(fraction) <= _ON_GRID] = 0.0
        weights = self._weights(fraction)  # (3, 6, S)
        right = index + 1
        if self.periodic:
            right[right == self._size] = 0
        data = np.concatenate([self._table[:, :, index], self._table[:, :, right]])
        values = np.einsum("obs,bcs->ocs", weights, data)  # (3, C, S)
        return tuple(values[order].T for order in range(3))
