"""On-line tracking of a wave's mean period by counting zero up-crossings with hysteresis."""

from __future__ import annotations

import math

HYSTERESIS = 0.5  # the counter re-arms only below -HYSTERESIS * standard deviation


class CrossingTracker:
    """Mean zero-up-crossing period ``T_z`` and variance of a zero-mean signal, sample by sample.

    A crossing counts only after the signal has gone below ``-HYSTERESIS`` standard deviations,
    so noise riding on the signal near zero does not add crossings. Crossing instants are
    interpolated linearly between samples. Both averages start as running means and become
    exponential averages with time constant ``averaging_time`` [s].

    Args:
        dt: Sample period [s].
        frequency: Initial mean frequency [Hz].
        std: Initial standard deviation.
        averaging_time: Time constant of the averages [s].
    """

    def __init__(self, dt: float, frequency: float, std: float, averaging_time: float) -> None:
        self.dt = dt
        self.averaging_time = averaging_time
        self._alpha = min(1.0, dt / averaging_time)
        self.variance = std * std
        self.period = 1.0 / frequency
        self.crossings = 0
        self._clock = 0.0
        self._armed = False
        self._previous = 0.0
        self._last = -1.0

    @property
    def frequency(self) -> float:
        """Tracked mean frequency ``1 / T_z`` [Hz]."""
        return 1.0 / self.period

    def add(self, value: float) -> None:
        """Feed one sample."""
        dt = self.dt
        self._clock += dt
        alpha = max(self._alpha, dt / self._clock)
        self.variance += alpha * (value * value - self.variance)
        if self._armed:
            if value >= 0.0:
                prev = self._previous
                when = self._clock - dt * value / (value - prev) if value > prev else self._clock
                if self._last >= 0.0:
                    period = when - self._last
                    self.crossings += 1
                    weight = min(1.0, max(period / self.averaging_time, 1.0 / self.crossings))
                    self.period += weight * (period - self.period)
                self._last = when
                self._armed = False
        elif value < -HYSTERESIS * math.sqrt(self.variance):
            self._armed = True
        self._previous = value
