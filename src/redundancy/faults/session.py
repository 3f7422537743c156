r"""The faults of one episode inside its closed loop: :class:`FaultSession`.

The episode loop (:func:`redundancy.episode.run_episode`) hands a session each step's signals;
the session injects the faults (:mod:`~redundancy.faults.imu`,
:mod:`~redundancy.faults.joints`, :mod:`~redundancy.faults.hydraulics`,
:mod:`~redundancy.faults.timing`), runs the monitors and shapes the command by the degraded
mode in force.

Degraded modes, the most restrictive winning (each: what raises it, then the response):

``stop``
    A valve's spool not following its demand (the spool-position monitor,
    :class:`~redundancy.faults.hydraulics.ValveMonitor`): a stuck spool drives its cylinder
    whatever the command. That cylinder's port-blocking valve closes at the start of the next
    period, so the cylinder holds on its trapped oil, and every joint's command is the
    ``hold`` mode's. The blocking valve opens again once the spool has followed its demand
    for :data:`HOLD_OFF` (the monitor still reads the spool behind the closed port), and the
    servo takes the joint back to the hold reference. While its port is closed the joint is
    predicted to stay where it is.
``hold``
    A joint reading missing, out of range, jumping or off the model; or the supply below
    :data:`~redundancy.faults.hydraulics.SUPPLY_HOLD` of nominal. The arm brakes to rest and
    holds there: from the last reference and speed sent, each joint's speed falls at its
    braking deceleration (``brake``; on the hydraulic plant the identified servo's
    :meth:`~redundancy.plant.ServoModel.braking_accel` at full fraction, on the kinematic plant
    at once) with the reference ramping on at that speed, so the servos are never asked for a
    speed step they cannot follow (one that rings the oil column and overshoots the hold
    point), and stopping at the hard box if it comes first; the faulty reading is replaced by
    the model's prediction for the controller.
``substitute``
    A joint reading stale (not changing while commanded to move). Control goes on with the
    frozen reading plus the commanded motion since it froze in place of the reading (the
    servos read their own channel and still track the reference).
``slow``
    The supply below :data:`~redundancy.faults.hydraulics.SUPPLY_ALARM` of nominal. Every joint
    speed is scaled by ``sqrt(P_s / P_nominal)`` times :data:`SLOW_MARGIN`: an orifice passes
    flow in proportion to the root of its pressure drop, so the valves keep up with the slower
    plan within the remaining pressure.
``fade``
    An IMU sample rejected. The platform estimate is frozen at its last good value and faded to
    the neutral pose (time constant :data:`FADE_TIME` / 3): compensation fades out; when the
    IMU is healthy again the estimate is blended back in over :data:`FADE_TIME`.
``watchdog``
    A command older than a period. The servos hold the stale command's position reference
    instead of ramping on at its speed.
``jitter``
    A command later than a quarter period. No response (the command is still applied); it is
    reported.

A mode stays :data:`HOLD_OFF` after its last alarm (so an intermittent fault does not make the
machine chatter). The step's status is the mode's name in capitals while one is in force, then
``RECOVERING`` for :data:`RECOVERY_TIME` while control resumes, else the controller's own.
While recovering on the hydraulic plant, each joint's commanded speed comes back to the
controller's at no more than its braking deceleration (``brake``) per period: a controller
that fell behind during the mode (a watchdog's stale commands, a hold) would otherwise step
its speed to catch up, saturate the valves and leave the servos' feed-forward off its
pressures for a while after.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..controller import Command
from .events import FaultEvent, fault_events
from .hydraulics import SUPPLY_HOLD, HydraulicFaults, SupplyMonitor, ValveMonitor
from .joints import JointMonitor, JointSensorFaults
from .spec import Fault
from .timing import JITTER_ALARM, LATE_PERIODS, CommandDelivery, Segment

__all__ = ["FADE_TIME", "HOLD_OFF", "RECOVERY_TIME", "SLOW_MARGIN", "FaultSession"]

HOLD_OFF = 0.5
"""A mode stays this long after its last alarm [s]."""
FADE_TIME = 2.0
"""Time over which compensation fades out and back in [s]."""
RECOVERY_TIME = 1.0
"""Periods after a mode ends reported as ``RECOVERING`` [s]."""
SLOW_MARGIN = 0.9
"""Share of the remaining valve capacity the slowed plan uses."""

_ALARMED = ("stop", "hold", "slow", "substitute")
"""The modes raised by alarms (and held :data:`HOLD_OFF` after them), most restrictive first."""


class FaultSession:
    """Faults, monitors and degraded modes of one episode (module docstring).

    Args:
        faults: The scenario's faults (may be empty: the monitors still run, which is how
            false alarms are counted).
        seed: The scenario's seed.
        dt: Control period [s].
        n: Number of control periods.
        lower, upper: The hard box ``(3,)``.
        speed_limit: Joint speed limits ``(3,)``.
        resolution: Joint sensor steps ``(3,)``.
        plant: The hydraulic plant, or ``None`` (kinematic).
        bandwidth: The joint servos' position-loop crossover ``(3,)`` [rad/s] (hydraulic
            plant), else ``None``.
        brake: Joint deceleration ``(3,)`` of the ``hold`` mode [rad/s^2, rad/s^2, m/s^2], or
            ``None`` to stop at once (the kinematic plant).
    """

    def __init__(
        self,
        faults: tuple[Fault, ...],
        seed: int,
        dt: float,
        n: int,
        lower: np.ndarray,
        upper: np.ndarray,
        speed_limit: np.ndarray,
        resolution: np.ndarray,
        plant: Any = None,
        bandwidth: np.ndarray | None = None,
        brake: np.ndarray | None = None,
    ) -> None:
        self.faults = tuple(faults)
        self.dt = float(dt)
        self.n = int(n)
        self.joint_faults = JointSensorFaults(self.faults, seed)
        self.joints = JointMonitor(lower, upper, speed_limit, resolution, dt, bandwidth)
        self.hydraulics = HydraulicFaults(plant, self.faults) if plant is not None else None
        self.supply = SupplyMonitor(plant.supply_pressure) if plant is not None else None
        self.valves = ValveMonitor() if plant is not None else None
        self._plant = plant
        self._valve_alarm = np.full(3, -math.inf)
        self._blocked = np.zeros(3, dtype=bool)
        self.delivery = CommandDelivery(self.faults, dt, plant.dt if plant else None, seed)
        self.alarms: list[tuple[str, ...]] = [()] * self.n
        self.modes: list[str] = [""] * self.n
        self._fade = np.zeros(self.n, dtype=bool)
        self._fade_back = np.zeros(self.n, dtype=bool)
        self._last_alarm: dict[str, float] = {}
        self._prediction: np.ndarray | None = None
        self._motion: np.ndarray | None = None
        self.brake = None if brake is None else np.broadcast_to(np.asarray(brake, float), (3,))
        self.box = (np.asarray(lower, dtype=float), np.asarray(upper, dtype=float))
        self._hold: tuple[np.ndarray, np.ndarray] | None = None
        self._last_ref: np.ndarray | None = None
        self._last_speed = np.zeros(3)
        self._recover_until = -math.inf
        self._bad_joint = np.zeros(3, dtype=bool)

    # ------------------------------------------------------------------ sensing
    def sensing(self, sensed: Any, neutral: np.ndarray) -> Any:
        """The sensed base with the ``fade`` mode applied where the IMU monitor rejected samples.

        Args:
            sensed: The :class:`redundancy.episode.sensing.SensedBase` (with ``imu_report``
                under IMU faults).
            neutral: The platform's neutral pose ``(6,)``.
        """
        report = getattr(sensed, "imu_report", None)
        if report is None:
            return sensed
        from ..episode.sensing.sensed import freeze

        bad = np.asarray(report.bad, dtype=bool)
        reason = np.asarray(report.reason)
        n, dt = self.n, self.dt
        live, live_rate = np.asarray(sensed.pose), np.asarray(sensed.rate)
        pose, rate = live.copy(), live_rate.copy()
        forecast, forecast_rate = np.array(sensed.forecast), np.array(sensed.forecast_rate)
        hold = int(round(HOLD_OFF / dt))
        fade_steps = max(1, int(round(FADE_TIME / dt)))
        last_bad = -(10**9)
        entered, left = -1, -1
        start = neutral
        for k in range(n):
            if bad[k]:
                self.alarms[k] = (*self.alarms[k], f"imu:{reason[k]}")
                last_bad = k
            if k - last_bad <= hold:
                if entered < 0:
                    entered, left = k, -1
                    start = pose[k - 1].copy() if k > 0 else neutral.copy()
                    start = np.where(np.isfinite(start), start, neutral)
                decay = math.exp(-3.0 * (k - entered) * dt / FADE_TIME)
                pose[k] = neutral + (start - neutral) * decay
                self._fade[k] = True
            else:
                if entered >= 0:
                    entered, left = -1, k
                    start = pose[k - 1].copy()
                if left >= 0 and k - left < fade_steps:
                    weight = (k - left + 1) / fade_steps
                    pose[k] = weight * live[k] + (1.0 - weight) * start
                    self._fade_back[k] = True
                else:
                    continue
            rate[k] = (pose[k] - pose[k - 1]) / dt if k > 0 else 0.0
            if forecast.shape[1]:
                forecast[k] = pose[k]
                forecast_rate[k] = 0.0
        out = freeze(sensed.source, pose, rate, forecast, forecast_rate)
        import dataclasses

        return dataclasses.replace(out, imu_report=report)

    # ------------------------------------------------------------------ joints
    def observe(self, k: int, t: float, q_reading: np.ndarray) -> np.ndarray:
        """The joint reading the controller gets at step ``k`` (faults applied, checked).

        A reading the monitor rejects is replaced by the model's prediction.
        """
        q = self.joint_faults.apply(t, q_reading)
        reasons = self.joints.check(q, self._prediction, self._motion)
        found = [f"joint{j}:{r}" for j, r in enumerate(reasons) if r]
        if found:
            self.alarms[k] = (*self.alarms[k], *found)
        self._bad_joint = np.array([bool(r) for r in reasons])
        q_obs = q.copy()
        if self._bad_joint.any():
            guess = np.array(self._prediction if self._prediction is not None else q_obs)
            # a frozen reading stopped when the joint did not: add the motion since it froze
            stale = np.array([r == "stale" for r in reasons])
            guess[stale] = q[stale] + self.joints.moved[stale]
            q_obs[self._bad_joint] = guess[self._bad_joint]
        self.joints.use(q_obs)
        return q_obs

    # ------------------------------------------------------------------ plant side
    def before_plant(self, t: float) -> None:
        """Switch the hydraulic faults and the port-blocking valves for the period at ``t``."""
        if self.hydraulics is None:
            return
        self.hydraulics.update(t)
        blocked = t - self._valve_alarm <= HOLD_OFF + 1e-9
        if (blocked != self._blocked).any():
            self._plant.set_step_values(
                {f"port_blocked[{j}]": float(b) for j, b in enumerate(blocked)}
            )
            self._blocked = blocked

    def after_plant(
        self, k: int, supply_pressure: float, spool_deviation: np.ndarray | None = None
    ) -> None:
        """Read the supply transducer and the spool monitors at the end of period ``k``."""
        if k + 1 >= self.n:
            return
        raised = []
        if self.supply is not None and self.supply.check(supply_pressure):
            raised.append("supply:low")
        if self.valves is not None and spool_deviation is not None:
            stuck = self.valves.check(spool_deviation)
            raised += [f"valve{j}:spool" for j in np.flatnonzero(stuck)]
        if raised:
            self.alarms[k + 1] = (*self.alarms[k + 1], *raised)

    # ------------------------------------------------------------------ command
    def _mode(self, k: int, t: float) -> str:
        for alarm in self.alarms[k]:
            source = alarm.split(":", 1)[0]
            if source.startswith("valve"):
                self._last_alarm["stop"] = t
                self._valve_alarm[int(source[len("valve"):])] = t
            elif source.startswith("joint"):
                stale = alarm.endswith(":stale")
                self._last_alarm["substitute" if stale else "hold"] = t
            elif source == "supply":
                low = self.supply is not None and self.supply.fraction < SUPPLY_HOLD
                self._last_alarm["hold" if low else "slow"] = t
        for mode in _ALARMED:
            if t - self._last_alarm.get(mode, -math.inf) <= HOLD_OFF + 1e-9:
                return mode
        if self._fade[k]:
            return "fade"
        return ""

    def shape(self, k: int, t: float, cmd: Command, q_obs: np.ndarray) -> Command:
        """The command after the degraded mode in force at step ``k``."""
        mode = self._mode(k, t)
        q_ref, qdot = np.asarray(cmd.q_ref, float), np.asarray(cmd.qdot, float)
        if mode in ("stop", "hold"):
            q_ref, qdot = self._braked(q_obs)
        else:
            self._hold = None
            if mode == "slow" and self.supply is not None:
                scale = SLOW_MARGIN * math.sqrt(max(self.supply.fraction, 0.0))
                q_ref = q_ref - (1.0 - scale) * qdot * self.dt
                qdot = scale * qdot
            elif not mode and t < self._recover_until - 1e-9 and self.brake is not None:
                # resuming: the speed comes back at the braking rate, not as a step
                step = self.brake * self.dt
                ramped = np.clip(qdot, self._last_speed - step, self._last_speed + step)
                q_ref = q_ref - (qdot - ramped) * self.dt
                qdot = ramped
        self.modes[k] = mode
        if mode:
            self._recover_until = t + RECOVERY_TIME
        return Command(qdot=qdot, q_ref=q_ref, status=cmd.status, solve_time=cmd.solve_time)

    def _braked(self, q_obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ``hold`` mode's next ``(q_ref, qdot)``: braking to rest, then at rest."""
        if self._hold is None:
            start = self._last_ref if self._last_ref is not None else q_obs
            self._hold = (np.array(start, dtype=float), self._last_speed.copy())
        ref, speed = self._hold
        if self.brake is None:
            speed = np.zeros(3)
        else:
            speed = np.sign(speed) * np.maximum(np.abs(speed) - self.brake * self.dt, 0.0)
        ref = ref + speed * self.dt
        inside = np.clip(ref, self.box[0], self.box[1])  # never a command past the hard box
        speed = np.where(inside != ref, 0.0, speed)
        self._hold = (inside, speed)
        return inside.copy(), speed.copy()

    def deliver(self, k: int, t: float, cmd: Command) -> list[Segment]:
        """The pieces of period ``k`` and the references the servos track over them."""
        segments = self.delivery.deliver(t, cmd.q_ref, cmd.qdot)
        if self.delivery.age >= LATE_PERIODS - 1e-9:
            self.alarms[k] = (*self.alarms[k], "late:deadline")
            if not self.modes[k] or self.modes[k] == "fade":
                self.modes[k] = self.modes[k] or "watchdog"
        elif self.delivery.delay > JITTER_ALARM:
            self.alarms[k] = (*self.alarms[k], "jitter:delay")
            self.modes[k] = self.modes[k] or "jitter"
        if self.modes[k] in ("watchdog", "jitter"):
            self._recover_until = t + RECOVERY_TIME
        q_ref, qdot = segments[-1][1], segments[-1][2]
        self._last_ref = np.array(q_ref, dtype=float)
        self._last_speed = np.array(qdot, dtype=float)
        self._prediction = None  # set by the loop with the state the command started from
        self._delivered = segments
        return segments

    def expect(self, q_obs: np.ndarray) -> None:
        """Predict the next reading from the command just delivered and the reading it met."""
        pieces = self._delivered
        self._prediction = self.joints.predict(q_obs, pieces)
        self._motion = np.sum([np.asarray(qdot, float) * span for span, _, qdot in pieces], axis=0)
        if self._blocked.any():  # a cylinder behind a closed port stays where it is
            self._prediction = np.where(self._blocked, q_obs, self._prediction)
            self._motion = np.where(self._blocked, 0.0, self._motion)

    def status(self, k: int, t: float, default: str) -> str:
        """The step's status name (module docstring)."""
        mode = self.modes[k]
        if mode and mode != "jitter":
            return mode.upper()
        if self._fade_back[k] or t < self._recover_until - 1e-9:
            return "RECOVERING"
        return default

    def events(self, time: np.ndarray) -> list[FaultEvent]:
        """The episode's fault events (:func:`.events.fault_events`)."""
        return fault_events(self.faults, time, self.alarms, self.modes)
