r"""Timing faults: when the controller's commands reach the joint servos (:class:`CommandDelivery`).

Without a fault, the command computed at ``t_k`` acts over ``[t_k, t_k + dt]``. Under

* ``overrun:K``: every command computed while the fault acts arrives ``K`` periods late (the
  controller overran its period); until it arrives the servos keep the last command they got;
* ``jitter:J``: each command arrives a random delay in ``[0, J dt]`` after ``t_k`` (drawn per
  period from a generator seeded by the scenario's seed, rounded to the plant's step); before
  it arrives, the last command's ramp goes on.

Commands carry the time they were computed, so the servo side knows how old the command it
applies is: the deadline monitor. A command :data:`LATE_PERIODS` or more periods old is a
missed deadline; the servos then hold its position reference instead of ramping on at its
stale speed (the watchdog response). A delay above :data:`JITTER_ALARM` of a period is
reported as jitter (and tolerated: the command is still applied).
"""

from __future__ import annotations

import numpy as np

from .spec import Fault

__all__ = ["CommandDelivery", "JITTER_ALARM", "LATE_PERIODS", "Segment"]

LATE_PERIODS = 1
"""Command age [periods] from which the deadline is missed."""
JITTER_ALARM = 0.25
"""Delay [periods] above which the jitter is reported."""

_SEED_OFFSET = 6151
"""The jitter generator is seeded with the scenario's seed plus this."""

Segment = tuple[float, np.ndarray, np.ndarray]
"""``(duration [s], q_ref, qdot)``: one piece of a period the servos track one command over."""


class CommandDelivery:
    """Delivers each period's command to the servos as the timing faults allow.

    Args:
        faults: The episode's faults (those of other groups are ignored).
        dt: Control period [s].
        plant_dt: Plant step [s] (a delay is a whole number of them); ``None`` for the
            kinematic plant (delays rounded to a hundredth of the period).
        seed: The scenario's seed.
    """

    def __init__(
        self, faults: tuple[Fault, ...], dt: float, plant_dt: float | None, seed: int
    ) -> None:
        self.faults = tuple(f for f in faults if f.group == "timing")
        self.dt = float(dt)
        self.step = float(plant_dt) if plant_dt else self.dt / 100.0
        self._rng = np.random.default_rng(int(seed) + _SEED_OFFSET)
        self._queue: list[tuple[float, float, np.ndarray, np.ndarray]] = []
        self._held: tuple[float, np.ndarray, np.ndarray] | None = None
        self.age = 0.0
        self.delay = 0.0

    def _lag(self, t: float) -> int:
        return max(
            (int(f.size or 0) for f in self.faults if f.kind == "overrun" and f.active(t)),
            default=0,
        )

    def _jitter(self, t: float) -> float:
        size = max(
            (float(f.size or 0.0) for f in self.faults if f.kind == "jitter" and f.active(t)),
            default=0.0,
        )
        if size <= 0.0:
            return 0.0
        steps = int(round(float(self._rng.random()) * size * self.dt / self.step))
        return min(steps * self.step, self.dt - self.step)

    def deliver(self, t: float, q_ref: np.ndarray, qdot: np.ndarray) -> list[Segment]:
        """The pieces the period ``[t, t + dt]`` is tracked in, given the command computed at ``t``.

        Sets :attr:`age` (periods since the applied command was computed) and :attr:`delay`
        (the jitter this period, in periods).
        """
        lag = self._lag(t)
        self._queue.append((t + lag * self.dt, t, np.array(q_ref, float), np.array(qdot, float)))
        due = [c for c in self._queue if c[0] <= t + 1e-9 * self.dt]
        self._queue = [c for c in self._queue if c[0] > t + 1e-9 * self.dt]
        self.delay = 0.0
        if due:
            _, made, q_new, qdot_new = due[-1]
            delay = self._jitter(t)
            self.delay = delay / self.dt
            previous = self._held
            self._held = (made, q_new, qdot_new)
            self.age = round((t - made) / self.dt, 6)
            if self.age >= LATE_PERIODS - 1e-9:  # stale: hold its reference (the watchdog)
                return [(self.dt, q_new, np.zeros(3))]
            if delay > 0.0 and previous is not None:
                _, q_old, qdot_old = previous
                ramp = q_old + qdot_old * delay  # the last command's ramp goes on until then
                return [(delay, ramp, qdot_old), (self.dt - delay, q_new, qdot_new)]
            return [(self.dt, q_new, qdot_new)]
        if self._held is None:  # nothing has arrived yet: hold where the command would start
            self.age = float(lag)
            return [
                (self.dt, np.array(q_ref, float) - np.array(qdot, float) * self.dt, np.zeros(3))
            ]
        made, q_held, _ = self._held
        self.age = round((t - made) / self.dt, 6)
        return [(self.dt, q_held, np.zeros(3))]
