r"""Valve flow at the load pressure the plant reports, not only at the nominal drop.

A servo valve at full opening passes ``Q = K_v sqrt(dP)`` (eq. 3.5), and the drop ``dP`` across
its metering edge depends on the load: the piston side is filled from the supply when the
cylinder extends and emptied to tank when it retracts (fig. 3.9), so with the reported piston
pressure ``P_1``

.. math::

    \dot x_{max}^{+} = \eta\,\frac{K_v \sqrt{P_s - P_1}}{A_1}, \qquad
    \dot x_{max}^{-} = \eta\,\frac{K_v \sqrt{P_1 - P_T}}{A_1},

with ``eta`` the fraction of the opening left to the feed-forward (the rest is the servo's for
its corrections). Through the lever ``dc/dq`` (eq. 3.4) these are joint-speed bounds, one per
direction; where the lever is negative the directions swap. The drops are floored at
``floor`` so that a valve never reports zero capacity (motion back from a bound stays
possible). Until the plant has reported (:meth:`observe`), the nominal drop ``P_s / 2`` of the
valve rating is used on both edges.

The bounds depend on the machine's signals: :meth:`LoadValveFlowLimit.observe` writes the
reported pressures into the limit's parameters, which the compiled formula
(:func:`load_valve_box`) reads; a resolver refreshes its copy of them every step
(:attr:`~redundancy.limits.Limit.observes`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._jit import njit
from .._validation import as_scalar, as_vector
from .base import CompiledBoxLimit, PlantSignals

if TYPE_CHECKING:
    from ..actuators import CylinderSet

__all__ = ["LoadValveFlowLimit", "load_valve_box"]

KIND = 6


@njit
def load_valve_box(p: np.ndarray, lever: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
    """The module's bounds; ``p = [eta K_v / A_1 (n), P_s, P_T, floor, P_1 (n)]`` [SI].

    A lever of zero leaves the joint unbounded (the valve does not move it).
    """
    n = lever.shape[0]
    supply, tank, floor = p[n], p[n + 1], p[n + 2]
    for i in range(n):
        pressure = p[n + 3 + i]
        extend = p[i] * math.sqrt(max(supply - pressure, floor))
        retract = p[i] * math.sqrt(max(pressure - tank, floor))
        size = abs(lever[i])
        fwd = extend / size if size > 0.0 else math.inf
        back = retract / size if size > 0.0 else math.inf
        if lever[i] >= 0.0:
            hi[i], lo[i] = fwd, -back
        else:
            hi[i], lo[i] = back, -fwd


class LoadValveFlowLimit(CompiledBoxLimit):
    """Joint-speed bounds from the valves' capacity at the reported load (module docstring).

    Args:
        cylinders: A :class:`redundancy.actuators.CylinderSet`.
        headroom: ``eta``, fraction ``(0, 1]`` of the full opening the feed-forward may use.
        floor: Smallest pressure drop used [Pa].
        name: Label in the resolvers' active-limit report.

    Raises:
        InvalidInputError: A headroom outside ``(0, 1]`` or a non-positive floor.
    """

    kind = KIND
    uses_levers = True
    observes = True

    def __init__(
        self,
        cylinders: CylinderSet,
        headroom: float = 0.8,
        floor: float = 3e5,
        name: str = "load_valve_flow",
    ) -> None:
        self.cylinders = cylinders
        self.n = int(cylinders.n)
        self.headroom = as_scalar("headroom", headroom, positive=True, high=1.0)
        self.floor = as_scalar("floor", floor, positive=True)
        supply = cylinders.supply
        self.kv = float(supply.valve_gain)
        self.supply_pressure = float(supply.supply_pressure)
        self.tank_pressure = float(supply.tank_pressure)
        self.area = np.asarray(cylinders.piston_area, dtype=float) * np.ones(self.n)
        self.name = name
        nominal = 0.5 * (self.supply_pressure - self.tank_pressure) + self.tank_pressure
        scale = self.headroom * self.kv / self.area
        pressures = [self.supply_pressure, self.tank_pressure, self.floor]
        self._parameters = np.concatenate([scale, pressures, np.full(self.n, nominal)])

    @property
    def pressure(self) -> np.ndarray:
        """Piston pressures ``(n,)`` [Pa] the bounds use (the last reported; a copy)."""
        return self._parameters[self.n + 3 :].copy()

    def observe(self, signals: PlantSignals) -> None:
        """Use the reported piston pressures from now on."""
        self._parameters[self.n + 3 :] = as_vector("p_piston", signals.p_piston, self.n)

    def parameters(self) -> np.ndarray:  # noqa: D102
        return self._parameters

    def piston_speeds(self) -> tuple[np.ndarray, np.ndarray]:
        """Largest extending and retracting piston speeds ``(n,)``, ``(n,)`` [m/s]."""
        extend = np.maximum(self.supply_pressure - self.pressure, self.floor)
        retract = np.maximum(self.pressure - self.tank_pressure, self.floor)
        scale = self.headroom * self.kv / self.area
        return scale * np.sqrt(extend), scale * np.sqrt(retract)
