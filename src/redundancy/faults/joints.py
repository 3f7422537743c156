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
* **jump**: a reading that changed, and is off the position control used last period (the
  last reading, or its substitute) by more than :data:`SPEED_MARGIN` times the joint's
  speed limit times the period, plus three sensor steps; the reading stays suspect until it
  agrees with the model's prediction (below) within half the residual limit again;
* **stale**: the reading has not changed by a single sensor step for :data:`STALE_PERIODS`
  periods while the commands over them add up to more than :data:`STALE_STEPS` sensor steps of
  motion (a reading that stopped: with the readings fed back, the servo goes where the
  commands say, so the model residual alone cannot see it);
* **residual**: the reading off where the last period's command should have taken the joint
  from the reading it started at, summed with its sign over the last
  :data:`RESIDUAL_SAMPLES` periods, beyond the joint's :data:`RESIDUAL_LIMIT`. The prediction
  is the joint servo's position loop with velocity feed-forward (sec. 5.2, eq. 5.4-5.6):
  ``dy/dt = u + omega_c (r - y)`` for the reference ``r`` ramping at ``u`` to the command's
  ``q_ref`` (:mod:`redundancy.plant.servo`: ``K_p = omega_c / K_q`` puts the loop's crossover
  at ``omega_c``, and the feed-forward makes the valve pass the commanded speed). The tracking
  error ``e = r - y`` then obeys ``de/dt = -omega_c e``, so over a piece of length ``d``

  .. math::

      y(d) = r(d) - (r(0) - y(0))\, e^{-\omega_c d},

  applied piece by piece over what the delivery handed the servos (a late or jittered command
  arrives in pieces, :mod:`~redundancy.faults.timing`). On the kinematic plant ``omega_c = 0``
  and this is ``y + u d``. The prediction starts from the reading, so a fault-free joint's
  residual is its servo's unmodelled transient (the oil column's ~16 Hz mode after a sharp
  change of speed) and the sensor's quantisation, both of which sum to near zero over the
  window, while a stuck or weak valve or a leaking cylinder moves the joint the same wrong way
  every period: the sum makes the drift stand out, a tracking error the model cannot explain.
  What the servo does not follow at once is a change of its commanded speed: the valve and the
  oil column take a few milliseconds to accelerate the load, and a sharp change rings the
  column's mode. So the limit widens with the command: it is :data:`RESIDUAL_LIMIT` plus
  :data:`TRANSIENT_TIME` times the sum of ``|u_k - u_{k-1}|`` over the last
  :data:`CHANGE_MEMORY` periods (an adaptive threshold; twice the residual's window, because
  a large change's transient outlasts the window it started in); a drifting joint under a
  steady command meets the bare limit.
  While a reading has not changed for fewer than :data:`STALE_PERIODS` periods the residual
  waits for the stale check, so that a frozen sensor is reported as one (and substituted)
  rather than as a joint that stopped.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .spec import Fault

__all__ = [
    "JointMonitor",
    "JointSensorFaults",
    "RANGE_MARGIN",
    "RESIDUAL_LIMIT",
    "RESIDUAL_SAMPLES",
    "CHANGE_MEMORY",
    "SPEED_MARGIN",
    "STALE_PERIODS",
    "STALE_STEPS",
    "TRANSIENT_TIME",
]

RANGE_MARGIN = (0.02, 0.02, 0.005)
"""How far past the hard box a reading may be before it is implausible [rad, rad, m]."""
SPEED_MARGIN = 1.5
"""A joint may move this many times its speed limit in one period before it is a jump."""
RESIDUAL_LIMIT = (0.004, 0.005, 0.0015)
"""Largest plausible sum of ``reading - prediction`` over :data:`RESIDUAL_SAMPLES` periods
under a steady command [rad, rad, m]. Tuned on twenty fault-free 60 s episodes of the
hydraulic plant (seeds 10-19; qp-dls and the MPC; hold, circle, square and both lines; calm,
moderate and rough seas), where the sums less :data:`TRANSIENT_TIME` times the speed changes
reach 0.0022, 0.0028 and 0.0008 (without the allowance: 0.0036, 0.0111 and 0.0009, the MPC
setting off from rest in a rough sea); seeds 0-9 served as a check (one of them, the MPC
setting off, showed that the first speed change from rest must count) and seeds 20-29 were
held out (``benchmarks/fault_campaign.py --false-alarms``: no alarm on any). On joint 1 in
a moderate sea, a valve stuck at 0.2 sums to about 0.1 within 0.1 s, a cylinder leaking
1 L/(min bar) to 0.1 and one leaking 0.1 L/(min bar) to 0.009."""
TRANSIENT_TIME = 0.02
"""Residual a fault-free servo may leave per unit change of its commanded speed [s]
(``RESIDUAL_LIMIT + TRANSIENT_TIME sum |u_k - u_{k-1}|``; the value that brings the tuning
episodes' largest theta2 sum from 0.0111 to 0.0028 rad)."""
RESIDUAL_SAMPLES = 10
"""Periods the residual is summed over (100 ms: longer than one period of the oil column's
mode, over which a fault-free transient sums to near zero)."""
CHANGE_MEMORY = 20
"""Periods over which the speed changes widen the limit: twice :data:`RESIDUAL_SAMPLES`, so
a change's transient is still allowed for after the change has left the residual's window."""
STALE_PERIODS = 10
"""Periods without a change of the reading that make it stale (if commanded to move)."""
STALE_STEPS = 10.0
"""Commanded motion over those periods [sensor steps] that a healthy joint would show. A
healthy joint can stick for a while at a slow command (friction, with a reactive controller's
reference anchored to the reading): over the fault-free episodes of seeds 0-19 (those of
:data:`RESIDUAL_LIMIT`) the commands moved up to 6.2 steps under a still reading."""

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
        bandwidth: The joint servos' position-loop crossover ``omega_c`` ``(3,)`` [rad/s]
            (:attr:`redundancy.plant.JointServo.bandwidth`), or ``None`` for the kinematic
            plant (``omega_c = 0``: the joints move at the commanded speed).
    """

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        speed_limit: np.ndarray,
        resolution: np.ndarray,
        dt: float,
        bandwidth: np.ndarray | None,
    ) -> None:
        self.lower = np.asarray(lower, dtype=float) - np.asarray(RANGE_MARGIN)
        self.upper = np.asarray(upper, dtype=float) + np.asarray(RANGE_MARGIN)
        self.jump = SPEED_MARGIN * np.asarray(speed_limit, dtype=float) * dt + 3.0 * np.asarray(
            resolution, dtype=float
        )
        self.dt = float(dt)
        omega = np.zeros(3) if bandwidth is None else np.asarray(bandwidth, dtype=float)
        self.bandwidth = np.broadcast_to(omega, (3,))
        self.residual_limit = np.asarray(RESIDUAL_LIMIT, dtype=float)
        self.resolution = np.asarray(resolution, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Forget the readings seen (the arm at rest)."""
        self._last: np.ndarray | None = None
        self._used: np.ndarray | None = None
        self._jumped = np.zeros(3, dtype=bool)
        self._still = np.zeros(3, dtype=int)
        self._moved = np.zeros(3)
        self._window = np.zeros((RESIDUAL_SAMPLES, 3))
        self._changes = np.zeros((CHANGE_MEMORY, 3))
        self._speed = np.zeros(3)  # the arm starts at rest
        self._change = np.zeros(3)
        self._count = 0
        self.residual = np.zeros(3)

    def use(self, q_used: np.ndarray) -> None:
        """Tell the monitor the joint positions control went on with after :meth:`check`.

        They differ from the reading where a bad reading was substituted; the next reading's
        jump is measured from them, so that a sensor coming back from a fault to the true
        position is not taken for a jump.
        """
        self._used = np.array(q_used, dtype=float)

    @property
    def moved(self) -> np.ndarray:
        """Commanded motion ``(3,)`` since each reading last changed (0 for a changing one).

        A stale reading plus this is where the joint is, as far as the commands tell.
        """
        return self._moved.copy()

    def predict(
        self, q_last: np.ndarray, pieces: Sequence[tuple[float, np.ndarray, np.ndarray]]
    ) -> np.ndarray:
        """Where the joints should be after the command's pieces, from the reading ``q_last``.

        Args:
            q_last: The reading ``(3,)`` the command started from.
            pieces: ``(span, q_ref, qdot)`` in delivery order: the reference ramps at ``qdot``
                to ``q_ref`` over ``span`` seconds (module docstring).
        """
        y = np.array(q_last, dtype=float)
        change = np.zeros(3)
        for span, q_ref, qdot in pieces:
            end = np.asarray(q_ref, dtype=float)
            speed = np.asarray(qdot, dtype=float)
            start = end - speed * span
            y = end - (start - y) * np.exp(-self.bandwidth * span)
            change += np.abs(speed - self._speed)
            self._speed = speed
        self._change = change
        return y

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
        used = self._used if self._used is not None else last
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
            if last is not None and used is not None and math.isfinite(float(last[j])):
                step = value - float(last[j])
                # from the position control went on with (a substitute), if the reading moved
                jump = value - float(used[j]) if math.isfinite(float(used[j])) else step
                if step != 0.0 and abs(jump) > self.jump[j]:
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
            slot = self._count % RESIDUAL_SAMPLES
            self._window[slot] = np.where(
                np.array([r in ("", "residual") for r in reasons]), signed, 0.0
            )
            self._changes[self._count % CHANGE_MEMORY] = self._change
            self._count += 1
            drift = np.abs(self._window.sum(axis=0))
            limit = self.residual_limit + TRANSIENT_TIME * self._changes.sum(axis=0)
            for j in range(3):
                pending = 0 < self._still[j] < STALE_PERIODS  # a frozen reading is stale's
                if not reasons[j] and not pending and drift[j] > limit[j]:
                    reasons[j] = "residual"
        self._last = q.copy()
        return reasons
