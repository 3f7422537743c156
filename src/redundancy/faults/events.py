"""What an episode's faults did: :class:`FaultEvent` and how they are found in its timelines."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .spec import Fault

__all__ = ["DETECTION_WINDOW", "FaultEvent", "fault_events"]

DETECTION_WINDOW = 2.0
"""An alarm up to this long after a fault clears is still the fault's [s]; any other alarm is
a false one."""


@dataclass(frozen=True)
class FaultEvent:
    """One fault and what the machine made of it, or one false alarm.

    Attributes:
        fault: The fault's text form (:mod:`.spec`); ``""`` for a false alarm.
        onset: When it started [s] (for a false alarm: when the alarm was raised).
        end: When it stopped [s] (``inf``: never).
        detected_at: When a detector first raised an alarm for it [s] (``nan``: never).
        cleared_at: When the response ended and normal control resumed after the fault
            stopped [s] (``nan``: not within the episode).
        mode: The degraded mode it brought (``"stop"``, ``"hold"``, ``"slow"``, ``"fade"``,
            ``"watchdog"``, ``"jitter"``), ``""`` if none.
        detector: The alarm that fired (e.g. ``"imu:jump"``, ``"joint1:residual"``,
            ``"valve1:spool"``).
    """

    fault: str
    onset: float
    end: float
    detected_at: float
    cleared_at: float
    mode: str
    detector: str

    @property
    def delay(self) -> float:
        """Detection delay [s] (``nan`` if not detected)."""
        return self.detected_at - self.onset

    def as_dict(self) -> dict[str, Any]:
        """The fields, with non-finite numbers as ``None`` (for JSON)."""
        return {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in asdict(self).items()
        }


def _detectors(fault: Fault) -> tuple[str, ...]:
    """Alarm prefixes that belong to a fault."""
    if fault.group == "imu":
        return ("imu",)
    if fault.group == "joint":
        return (f"joint{fault.target}",)
    if fault.kind == "supply-drop":
        return ("supply", "joint")
    if fault.group == "hydraulic":
        return ("valve", "joint")
    return ("late", "jitter")


def fault_events(
    faults: tuple[Fault, ...], time: np.ndarray, alarms: list[tuple[str, ...]], modes: list[str]
) -> list[FaultEvent]:
    """The events of an episode from its per-period alarms and modes.

    Args:
        faults: The injected faults.
        time: Control instants ``(N,)`` [s].
        alarms: Per period, the alarms raised (``"<detector>:<reason>"``).
        modes: Per period, the degraded mode in force (``""``: normal control).
    """
    dt = float(time[1] - time[0]) if len(time) > 1 else 0.0
    events: list[FaultEvent] = []
    claimed = np.zeros(len(time), dtype=bool)
    for fault in faults:
        prefixes = _detectors(fault)
        detected, detector, mode, k_det = math.nan, "", "", -1
        for k, t in enumerate(time):
            if t < fault.onset - 1e-9 or t > fault.end + DETECTION_WINDOW:
                continue
            mine = [a for a in alarms[k] if a.startswith(prefixes)]
            if mine:
                claimed[k] = True
                if k_det < 0:
                    detected, detector, mode, k_det = float(t), mine[0], modes[k], k
        cleared = math.nan
        if k_det >= 0 and math.isfinite(fault.end):
            for k in range(k_det, len(time)):
                if time[k] >= fault.end - 1e-9 and not modes[k]:
                    cleared = float(time[k])
                    break
        events.append(
            FaultEvent(fault.spec, fault.onset, fault.end, detected, cleared, mode, detector)
        )
    # alarms nobody claimed: false alarms, one event per run of alarmed periods
    k = 0
    while k < len(time):
        if alarms[k] and not claimed[k]:
            start = k
            while k < len(time) and alarms[k] and not claimed[k]:
                k += 1
            events.append(
                FaultEvent(
                    "",
                    float(time[start]),
                    float(time[k - 1]) + dt,
                    float(time[start]),
                    float(time[k - 1]) + dt,
                    modes[start],
                    alarms[start][0],
                )
            )
        k += 1
    return events
