"""Linear heave estimators: the thesis spring-damper and a high-pass double integrator.

Both turn measured vertical acceleration [m/s^2] into heave [m] with a fixed linear filter
``G(s) = heave / acceleration``. Seen from the true heave ``z`` (``a = s^2 z``) each has the
transfer function ``H(s) = s^2 G(s)``, a high-pass, so a constant accelerometer bias cannot make
them drift without bound, at the price of amplitude and phase error in the wave band.

The filters are discretised with the bilinear (trapezoidal) transform and run as second-order
sections, by :func:`scipy.signal.sosfilt` in :meth:`run` and by the same arithmetic in pure
Python in :meth:`update`, so streaming and batch results agree to rounding.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import signal

from .._validation import as_scalar
from ..errors import InvalidInputError
from ._checks import as_number, as_signal, check_dt, reject_unknown

__all__ = ["HighPassHeave", "SpringDamperHeave"]


class _SectionFilter:
    """Acceleration-to-heave filter given by its continuous zeros, poles and gain.

    Non-finite input samples (dropouts) are replaced by zero acceleration, the mean of a wave
    acceleration, and flagged: :attr:`bridged` tells whether the last sample was bridged.
    """

    _name = "_SectionFilter"

    def _setup(self, dt: float, zeros: np.ndarray, poles: np.ndarray, gain: float) -> None:
        self.dt = dt
        zd, pd, kd = signal.bilinear_zpk(zeros, poles, gain, 1.0 / dt)
        self._sos = signal.zpk2sos(zd, pd, kd)
        self._coefficients = [tuple(float(c) for c in row) for row in self._sos]
        self.bridged = False
        self.bridged_count = 0
        self.reset()

    def reset(self) -> None:
        """Return to the initial (zero) state."""
        self._state = [[0.0, 0.0] for _ in self._coefficients]
        self.bridged = False
        self.bridged_count = 0

    def update(self, acc_vertical: float) -> float:
        """Filter one vertical acceleration sample.

        Args:
            acc_vertical: Measured vertical acceleration [m/s^2]; NaN marks a dropout.

        Returns:
            The heave estimate [m] at this sample.
        """
        x = as_number("acc_vertical", acc_vertical)
        if math.isfinite(x):
            self.bridged = False
        else:
            x = 0.0
            self.bridged = True
            self.bridged_count += 1
        for (b0, b1, b2, _a0, a1, a2), s in zip(self._coefficients, self._state, strict=True):
            y = b0 * x + s[0]
            s[0] = b1 * x - a1 * y + s[1]
            s[1] = b2 * x - a2 * y
            x = y
        return x

    def run(self, acc_vertical: object, *, return_flags: bool = False):
        """Filter a whole record, continuing from the current state.

        Args:
            acc_vertical: ``(N,)`` vertical acceleration [m/s^2]; NaN marks dropouts.
            return_flags: Also return the ``(N,)`` boolean mask of bridged samples.

        Returns:
            ``(N,)`` heave estimates [m], or ``(heave, bridged)`` with ``return_flags``.
        """
        acc = as_signal("acc_vertical", acc_vertical)
        bad = ~np.isfinite(acc)
        clean = np.where(bad, 0.0, acc)
        zi = np.array(self._state)
        out, zf = signal.sosfilt(self._sos, clean, zi=zi)
        self._state = zf.tolist()
        if acc.size:
            self.bridged = bool(bad[-1])
        self.bridged_count += int(bad.sum())
        return (out, bad) if return_flags else out

    def frequency_response(self, frequency: object) -> np.ndarray:
        """Complex response ``H = estimated heave / true heave`` of the discrete filter.

        Args:
            frequency: Frequencies [Hz], any shape.

        Returns:
            ``H(e^{j w dt}) * (j w)^2`` with ``w = 2 pi f``: the response from true heave to
            estimate when the acceleration is the exact second derivative of the heave.
        """
        f = np.asarray(frequency, dtype=float)
        w = 2.0 * np.pi * f
        _, h = signal.sosfreqz(self._sos, worN=(w * self.dt).ravel())
        return (h * (1j * w.ravel()) ** 2).reshape(f.shape)


class SpringDamperHeave(_SectionFilter):
    r"""The thesis spring-damper heave estimator (sec. 4.2, fig. 4.1), the baseline.

    The measured acceleration drives a unit mass tied to the zero-heave point by a spring ``k``
    and a damper ``c``:

    .. math:: \ddot{x} = a - c \dot{x} - k x, \qquad
        H(s) = \frac{\hat z}{z} = \frac{s^2}{s^2 + c s + k}

    With the thesis values (k = 0.3, c = 1) ``|H|`` is about 0.82 and the phase about +55 deg at
    0.16 Hz, and a bias ``b`` leaves a constant offset ``b / k``.

    Args:
        dt: Sample period [s].
        k: Spring stiffness per unit mass [1/s^2] (thesis: 0.3 N/m on 1 kg).
        c: Damping per unit mass [1/s] (thesis: 1 Ns/m on 1 kg).

    Raises:
        InvalidInputError: ``dt``, ``k`` or ``c`` not positive.
        UnknownOptionError: Unknown keyword arguments.
    """

    _name = "SpringDamperHeave"

    def __init__(self, dt: float, k: float = 0.3, c: float = 1.0, **unknown: object) -> None:
        reject_unknown(self._name, unknown, ("dt", "k", "c"))
        dt = check_dt(dt)
        self.k = as_scalar("k", k, positive=True)
        self.c = as_scalar("c", c, positive=True)
        poles = np.roots([1.0, self.c, self.k])
        self._setup(dt, np.array([]), poles, 1.0)

    def __repr__(self) -> str:
        return f"SpringDamperHeave(dt={self.dt}, k={self.k}, c={self.c})"


class HighPassHeave(_SectionFilter):
    r"""Double integration followed by a Butterworth high-pass (thesis sec. 4.2, ref. [1]).

    .. math:: G(s) = \frac{1}{s^2} \, B_n\!\left(\frac{s}{\omega_c}\right), \qquad
        H(s) = B_n\!\left(\frac{s}{\omega_c}\right)

    with ``B_n`` the order-``n`` Butterworth high-pass. Its ``n`` zeros at the origin cancel the
    double integrator's poles; for ``n >= 3`` a constant bias leaves no offset. ``n = 2`` is a
    spring-damper with ``k = w_c^2`` and ``c = sqrt(2) w_c``.

    Args:
        dt: Sample period [s].
        cutoff: High-pass corner frequency [Hz].
        order: Butterworth order ``n`` (2..8).

    Raises:
        InvalidInputError: Non-positive ``dt`` or ``cutoff``, a cutoff at or above Nyquist, or
            an order outside 2..8.
        UnknownOptionError: Unknown keyword arguments.
    """

    _name = "HighPassHeave"

    def __init__(self, dt: float, cutoff: float = 0.05, order: int = 4, **unknown: object) -> None:
        reject_unknown(self._name, unknown, ("dt", "cutoff", "order"))
        dt = check_dt(dt)
        self.cutoff = as_scalar("cutoff", cutoff, positive=True, high=0.5 / dt)
        if (
            isinstance(order, bool)
            or not isinstance(order, (int, np.integer))
            or not 2 <= order <= 8
        ):
            raise InvalidInputError("order", f"expected an integer in 2..8, got {order!r}")
        self.order = int(order)
        zeros, poles, gain = signal.butter(
            self.order, 2.0 * np.pi * self.cutoff, btype="highpass", analog=True, output="zpk"
        )
        # Two of the n zeros at s = 0 cancel the double integrator 1/s^2.
        self._setup(dt, zeros[2:], poles, float(gain))

    def __repr__(self) -> str:
        return f"HighPassHeave(dt={self.dt}, cutoff={self.cutoff}, order={self.order})"
