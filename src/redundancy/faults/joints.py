r"""Joint-sensor faults (:class:`JointSensorFaults`) and the joint monitor (:class:`JointMonitor`).

The faults act on the joint readings the controller gets (the encoders of ``theta1``,
``theta2`` and the stroke potentiometer of ``delta``, as the control computer reads them); the
joint servos of the hydraulic plant close their loops at 1 kHz on their own reading of the
same sensors, which these faults leave alone:

* ``joint-jump``: the reading offset by ``size`` (an encoder that lost or gained counts);
* ``joint-stuck``: the reading held at its value at the onset;
* ``joint-noise``: white Gaussian noise of standard deviation ``size`` added (a worn
  potentiometer track), from a generator seeded by the scenario's seed.

:class:`JointMonitor` checks each reading causally, per joint:

* **missing**: not finite;
* **range**: outside the joint's travel (the hard box: joint limits and strokes) by more than
  :data:`RANGE_MARGIN`;
* **jump**: a change between two periods larger than :data:`SPEED_MARGIN` times the joint's
  speed limit times the period, plus three sensor steps; the reading stays suspect until it
  agrees with the model's prediction (below) within half the residual limit again;
* **stale**: the reading has not changed by a single sensor step for :data:`STALE_PERIODS`
  periods while the commands over them add up to more than :data:`STALE_STEPS` sensor steps of
  motion (a reading that stopped: with the readings fed back, the servo goes where the
  commands say, so the model residual alone cannot see it);
* **residual**: the reading off what the plant was told to do, summed with its sign over the
  last :data:`RESIDUAL_SAMPLES` periods, beyond the joint's :data:`RESIDUAL_LIMIT`: on the
  hydraulic plant the servo reaches its reference within its tracking lag, so the prediction
  is ``q_ref - lag qdot`` of the command delivered last period (:class:`redundancy.plant.
  ServoModel`'s ``lag``); on the kinematic plant ``q + qdot dt``. A stuck or weak valve and a
  leaking cylinder show here: a joint drifting away from its commands, a tracking error the
  model cannot explain (the sum makes a steady drift stand out of the per-period error).
"""

from __future__ import annotations

import math

import numpy as np

from .spec import Fault

__all__ = [
    "JointMonitor",
    "JointSensorFaults",
    "RANGE_MARGIN",
    "RESIDUAL_LIMIT",
    "RESIDUAL_SAMPLES",
    "SPEED_MARGIN",
    "STALE_PERIODS",
    "STALE_STEPS",
]

RANGE_MARGIN = (0.02, 0.02, 0.005)
"""How far past the hard box a reading may be before it is implausible [rad, rad, m]."""
SPEED_MARGIN = 1.5
"""A joint may move this many times its speed limit in one period before it is a jump."""
RESIDUAL_LIMIT = (0.009, 0.005, 0.002)
"""Largest plausible sum of ``reading - prediction`` over :data:`RESIDUAL_SAMPLES` periods
[rad, rad, m]. Measured fault-free on the hydraulic plant (10 s, circle and square, moderate
and rough seas, QP and MPC): at most 0.0054, 0.0023 and 0.0009; a valve stuck at 0.2 on joint 1
sums to 0.0105 in its first period."""
RESIDUAL_SAMPLES = 5
"""Periods the residual is summed over (50 ms)."""
STALE_PERIODS = 10
"""Periods without a change of the reading that make it stale (if commanded to move)."""
STALE_STEPS = 6.0
"""Commanded motion over those periods [sensor steps] that a healthy joint would show."""

_SEED_OFFSET = 5279
"""The noise generator is seeded with the scenario's seed plus this."""


class JointSensorFaults:
    """The joint-sensor faults of an episode, applied to each reading (module docstring).

    Args:
        faults: The episode's faults (those of other groups are ignored).
        seed: The scenario's seed (for the noise).
    """

    def __init__(self, faults: tuple[Fault, ...], seed: int) -> None:
        self.faults = tuple(f for f in faults if f.group == "joint")
        self._rng = np.random.default_rng(int(seed) + _SEED_OFFSET)
        self._held: dict[int, float] = {}

    def apply(self, t: float, q: np.ndarray) -> np.ndarray:
        """The reading at episode time ``t`` [s] of true-sensor reading ``q`` ``(3,)``."""
        out = np.array(q, dtype=float)
        for i, fault in enumerate(self.faults):
            j = fault.target
            if not fault.active(t):
                self._held.pop(i, None)
                continue
            if fault.kind == "joint-jump":
                out[j] += float(fault.size or 0.0)
            elif fault.kind == "joint-stuck":
                out[j] = self._held.setdefault(i, float(q[j]))
            elif fault.kind == "joint-noise":
                out[j] += float(fault.size or 0.0) * float(self._rng.standard_normal())
        return out


class JointMonitor:
    """The per-period joint checks (module docstring).

    Args:
        lower, upper: The hard box ``(3,)`` (joint limits and strokes).
        speed_limit: Joint speed limits ``(3,)``.
        resolution: Sensor steps ``(3,)`` [rad, rad, m].
        dt: Control period [s].
        lag: Servo tracking lag per joint ``(3,)`` [s], or ``None`` for the kinematic plant.
    """

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        speed_limit: np.ndarray,
        resolution: np.ndarray,
        dt: float,
        lag: np.ndarray | None,
    ) -> None:
        self.lower = np.asarray(lower, dtype=float) - np.asarray(RANGE_MARGIN)
        self.upper = np.asarray(upper, dtype=float) + np.asarray(RANGE_MARGIN)
        self.jump = SPEED_MARGIN * np.asarray(speed_limit, dtype=float) * dt + 3.0 * np.asarray(
            resolution, dtype=float
        )
        self.dt = float(dt)
        self.lag = None if lag is None else np.asarray(lag, dtype=float)
        self.residual_limit = np.asarray(RESIDUAL_LIMIT, dtype=float)
        self.resolution = np.asarray(resolution, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Forget the readings seen."""
        self._last: np.ndarray | None = None
        self._jumped = np.zeros(3, dtype=bool)
        self._still = np.zeros(3, dtype=int)
        self._moved = np.zeros(3)
        self._window = np.zeros((RESIDUAL_SAMPLES, 3))
        self._count = 0
        self.residual = np.zeros(3)

    def predict(self, q_last: np.ndarray, q_ref: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """Where the joints should be one period after the command ``(q_ref, qdot)``."""
        if self.lag is None:
            return np.asarray(q_last, dtype=float) + np.asarray(qdot, dtype=float) * self.dt
        return np.asarray(q_ref, dtype=float) - self.lag * np.asarray(qdot, dtype=float)

    def check(
        self, q: np.ndarray, prediction: np.ndarray | None, motion: np.ndarray | None = None
    ) -> list[str]:
        """Check a reading ``(3,)``; per joint the reason it is bad, or ``""``.

        Args:
            q: The reading.
            prediction: :meth:`predict` of the last period's command (``None``: first period).
            motion: The last period's commanded motion ``qdot dt`` ``(3,)`` (for the stale
                check), or ``None``.
        """
        q = np.asarray(q, dtype=float)
        reasons = [""] * 3
        last = self._last
        residual = None
        if prediction is not None:
            residual = np.abs(q - np.asarray(prediction, dtype=float))
            self.residual = np.where(np.isfinite(residual), residual, 0.0)
        for j in range(3):
            value = float(q[j])
            if not math.isfinite(value):
                reasons[j] = "missing"
                self._still[j], self._moved[j] = 0, 0.0
                continue
            if last is not None and math.isfinite(float(last[j])):
                step = value - float(last[j])
                if abs(step) > self.jump[j]:
                    self._jumped[j] = True
                elif residual is not None and residual[j] < 0.5 * self.residual_limit[j]:
                    self._jumped[j] = False  # agrees with the model again
                if self._jumped[j]:
                    reasons[j] = "jump"
                if step == 0.0 and motion is not None:
                    self._still[j] += 1
                    self._moved[j] += float(motion[j])
                else:
                    self._still[j], self._moved[j] = 0, 0.0
                if (
                    not reasons[j]
                    and self._still[j] >= STALE_PERIODS
                    and abs(self._moved[j]) > STALE_STEPS * self.resolution[j]
                ):
                    reasons[j] = "stale"
            if not reasons[j] and not self.lower[j] <= value <= self.upper[j]:
                reasons[j] = "range"
        if residual is not None:
            signed = np.where(np.isfinite(q), q - np.asarray(prediction, dtype=float), 0.0)
            self._window[self._count % RESIDUAL_SAMPLES] = np.where(
                np.array([r in ("", "residual") for r in reasons]), signed, 0.0
            )
            self._count += 1
            drift = np.abs(self._window.sum(axis=0))
            for j in range(3):
                if not reasons[j] and drift[j] > self.residual_limit[j]:
                    reasons[j] = "residual"
        self._last = q.copy()
        return reasons
