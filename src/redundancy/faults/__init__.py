"""Faults of the closed loop: what can break, how it is detected, and what the machine does.

* :mod:`.spec`: typed fault descriptions (:class:`Fault`) and their text form
  (``imu-dropout@10+2``, ``supply-drop:0.5@10+5``, ...);
* :mod:`.imu`, :mod:`.joints`, :mod:`.hydraulics`, :mod:`.timing`: the injectors of each
  group and its monitor;
* :mod:`.session`: the faults, monitors and degraded modes of one episode in its loop;
* :mod:`.events`: what happened (:class:`FaultEvent`: onset, detected at, cleared at, mode).

A scenario carries its faults (``Scenario(faults=...)``); :func:`redundancy.episode.run_episode`
runs them and reports ``EpisodeResult.events``.
"""

from __future__ import annotations

from .events import FaultEvent
from .spec import (
    FAULT_GROUPS,
    FAULT_KINDS,
    Fault,
    FaultKind,
    as_faults,
    format_faults,
    parse_faults,
)

__all__ = [
    "FAULT_GROUPS",
    "FAULT_KINDS",
    "Fault",
    "FaultEvent",
    "FaultKind",
    "as_faults",
    "format_faults",
    "parse_faults",
]
