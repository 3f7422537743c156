r"""Hydraulic faults on a running plant (:class:`HydraulicFaults`) and the supply monitor.

Each fault changes numbers of the plant's step while it acts
(:meth:`redundancy.plant.HydraulicPlant.set_step_values`), and puts them back when it clears:

* ``supply-drop``: the supply pressure (and with it the rod sides, tied to supply) to ``size``
  times its nominal value (a pump trip to a stated fraction); the servos' feed-forward keeps
  the nominal supply it was tuned for;
* ``valve-stuck``: the valve's spool held at opening ``size`` whatever its command (the
  amplifier and the end-stop switches act on a spool that does not move);
* ``valve-gain``: the valve passes ``size`` times a healthy valve's flow (a worn or partly
  blocked valve);
* ``leakage``: internal leakage past the piston, ``C_l (P_1 - P_s)`` with ``C_l`` = ``size``
  [L/(min bar)].

:class:`ValveMonitor` reads the valves' spool-position monitors (the valve electronics
compare the spool position transducer with the nominal spool's response to the demand) and
names each valve whose spool is more than :data:`SPOOL_ALARM` of full opening off it: a stuck
spool, which no command can move. The response is to close that cylinder's port-blocking
valve (:attr:`redundancy.plant.PlantParameters.port_blocked`) so that the spool cannot drive
it, until the spool follows again.

:class:`SupplyMonitor` reads the supply pressure transducer and raises its alarm when the
pressure is below :data:`SUPPLY_ALARM` of the nominal supply the controller's flow limits were
computed for (the plan needs that pressure: below it the valves pass less than the limits
assume), clearing above :data:`SUPPLY_CLEAR`; below :data:`SUPPLY_HOLD` the arm's load is
not held with a working margin and the response is to hold position.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .spec import Fault

__all__ = [
    "HydraulicFaults",
    "LEAKAGE_UNIT",
    "SUPPLY_ALARM",
    "SUPPLY_CLEAR",
    "SPOOL_ALARM",
    "SUPPLY_HOLD",
    "SupplyMonitor",
    "ValveMonitor",
]

LEAKAGE_UNIT = 1e-3 / 60.0 / 1e5
"""One L/(min bar) in m^3/(s Pa)."""
SUPPLY_ALARM = 0.9
"""Supply pressure, as a fraction of nominal, below which the plan's flow limits fail."""
SUPPLY_CLEAR = 0.95
"""Fraction above which the supply alarm clears (hysteresis)."""
SUPPLY_HOLD = 0.3
"""Fraction below which the arm holds position instead of slowing down."""
SPOOL_ALARM = 0.1
"""Spool-position deviation, as a share of full opening, above which a valve is not following
its demand (a healthy valve's monitor reads 0; a stuck spool reads its distance from where the
demand would put it)."""


def _entries(fault: Fault, nominal_supply: float) -> dict[str, float]:
    """The step entries a fault sets while it acts."""
    j, size = fault.target, float(fault.size or 0.0)
    if fault.kind == "supply-drop":
        return {"supply_pressure": size * nominal_supply}
    if fault.kind == "valve-stuck":
        return {f"valve_stuck[{j}]": 1.0, f"valve_stuck_opening[{j}]": size}
    if fault.kind == "valve-gain":
        return {f"valve_flow_scale[{j}]": size}
    if fault.kind == "leakage":
        return {f"leakage[{j}]": size * LEAKAGE_UNIT}
    raise ValueError(fault.kind)  # pragma: no cover - only hydraulic kinds reach here


class HydraulicFaults:
    """Switch the hydraulic faults of an episode on and off on its plant.

    Args:
        plant: The episode's :class:`redundancy.plant.HydraulicPlant`.
        faults: The episode's faults (those of other groups are ignored).
    """

    def __init__(self, plant: Any, faults: tuple[Fault, ...]) -> None:
        self.plant = plant
        self.faults = tuple(f for f in faults if f.group == "hydraulic")
        self.nominal_supply = float(plant.supply_pressure)
        names = plant.model.parameter_names
        index = {name: i for i, name in enumerate(names)}
        self._healthy = {
            name: float(plant.model.parameters[index[name]])
            for fault in self.faults
            for name in _entries(fault, self.nominal_supply)
        }
        self._on = [False] * len(self.faults)

    def update(self, t: float) -> None:
        """Apply the faults acting over the period starting at ``t`` [s]."""
        changed = False
        for i, fault in enumerate(self.faults):
            active = fault.active(t)
            if active != self._on[i]:
                self._on[i], changed = active, True
        if not changed:
            return
        values = dict(self._healthy)
        for fault, on in zip(self.faults, self._on, strict=True):
            if on:
                values.update(_entries(fault, self.nominal_supply))
        self.plant.set_step_values(values)


class SupplyMonitor:
    """The supply-pressure alarm with hysteresis (module docstring).

    Args:
        nominal: The supply pressure the plan assumes [Pa].
    """

    def __init__(self, nominal: float) -> None:
        self.nominal = float(nominal)
        self.alarm = False
        self.fraction = 1.0

    def check(self, pressure: float) -> bool:
        """Update with a supply reading [Pa]; whether the alarm is raised."""
        self.fraction = float(pressure) / self.nominal
        if self.alarm:
            self.alarm = not self.fraction >= SUPPLY_CLEAR
        else:
            self.alarm = not self.fraction >= SUPPLY_ALARM  # a NaN reading raises it too
        return self.alarm


class ValveMonitor:
    """The valves' spool-position alarm (module docstring)."""

    def __init__(self) -> None:
        self.alarm = np.zeros(3, dtype=bool)

    def check(self, deviation: np.ndarray) -> np.ndarray:
        """Update with the monitors' readings ``(3,)``; which valves are not following.

        A non-finite reading raises the alarm too.
        """
        self.alarm = ~(np.asarray(deviation, dtype=float) <= SPOOL_ALARM)
        return self.alarm
