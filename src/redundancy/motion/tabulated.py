"""Platform motion tabulated on a fixed time grid, for fast look-up inside a plant loop.

A plant stepping at 1 kHz asks for the base motion at ten sub-step times per 100 Hz control
call. A :class:`~redundancy.motion.PlatformMotion` answers that from its record (quintic
Hermite between record samples, tens of microseconds a call); :class:`TabulatedMotion`
evaluates the motion once on the plant's whole grid (the motion's even-grid fast path) and
answers a request on grid times by slicing, a few microseconds, returning the very same
numbers. Other times (off the grid, outside it, not increasing) go to the source, so the answer
is always the source's.
"""

from __future__ import annotations

import numpy as np

from .._validation import as_scalar
from ..errors import InvalidInputError
from .platform_motion import MotionSamples

__all__ = ["TabulatedMotion"]


class TabulatedMotion:
    """A motion source evaluated once on ``start + k * step``, ``k = 0 .. count - 1``.

    Args:
        motion: Anything with ``sample(t) -> MotionSamples`` (e.g. a ``PlatformMotion``).
        start: First grid time [s].
        step: Grid spacing [s], > 0.
        count: Number of grid points, >= 1.

    Example:
        >>> table = TabulatedMotion(motion, 0.0, 1e-3, 60_001)   # doctest: +SKIP
        >>> plant.advance(t, 0.01, q_ref, qdot_ref, base=table)  # doctest: +SKIP
    """

    def __init__(self, motion: object, start: float, step: float, count: int) -> None:
        if not callable(getattr(motion, "sample", None)):
            raise InvalidInputError("motion", "needs a sample(t) method returning MotionSamples")
        self.motion = motion
        self.start = as_scalar("start", start)
        self.step = as_scalar("step", step, positive=True)
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
            raise InvalidInputError("count", f"expected a positive integer, got {count!r}")
        self.count = int(count)
        grid = self.start + np.arange(self.count) * self.step
        table = motion.sample(grid)  # type: ignore[attr-defined]
        self._time = grid
        self._pose = np.asarray(table.pose, dtype=float)
        self._velocity = np.asarray(table.velocity, dtype=float)
        self._acceleration = np.asarray(table.acceleration, dtype=float)
        self._offsets: dict[int, np.ndarray] = {}

    def sample(self, t: object) -> MotionSamples:
        """Pose, velocity and acceleration at the times ``t`` [s] (the source's numbers)."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        if times.ndim != 1 or times.size == 0:
            raise InvalidInputError("t", f"expected a non-empty 1-D array, got shape {times.shape}")
        size = times.shape[0]
        position = (float(times[0]) - self.start) / self.step
        first = round(position)
        on_grid = abs(position - first) < 1e-6 and 0 <= first and first + size <= self.count
        if on_grid and size > 1:
            offsets = self._offsets.get(size)
            if offsets is None:
                offsets = np.arange(size) * self.step
                self._offsets[size] = offsets
            on_grid = float(np.abs(times - times[0] - offsets).max()) < 1e-6 * self.step
        if not on_grid:
            return self.motion.sample(times)  # type: ignore[attr-defined]
        window = slice(first, first + size)
        return MotionSamples(
            self._time[window], self._pose[window], self._velocity[window],
            self._acceleration[window],
        )

    def __call__(self, t: object) -> MotionSamples:
        """Same as :meth:`sample`, so the table can be passed as a plant's ``base``."""
        return self.sample(t)
