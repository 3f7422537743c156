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

The rows depend on the machine's signals each period, so this limit is evaluated in Python
(the resolvers' compiled step carries only configuration-dependent data).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._validation import as_scalar, as_vector
from .base import BoxLimit, Configuration, PlantSignals, as_steps

if TYPE_CHECKING:
    from ..actuators import CylinderSet

__all__ = ["LoadValveFlowLimit"]


class LoadValveFlowLimit(BoxLimit):
    """Joint-speed bounds from the valves' capacity at the reported load (module docstring).

    Args:
        cylinders: A :class:`redundancy.actuators.CylinderSet`.
        headroom: ``eta``, fraction ``(0, 1]`` of the full opening the feed-forward may use.
        floor: Smallest pressure drop used [Pa].
        name: Label in the resolvers' active-limit report.

    Raises:
        InvalidInputError: A headroom outside ``(0, 1]`` or a non-positive floor.
    """

    uses_levers = True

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
        self.pressure = np.full(self.n, nominal)
        """Piston pressures [Pa] the bounds use (the last reported)."""

    def observe(self, signals: PlantSignals) -> None:
        """Use the reported piston pressures from now on."""
        self.pressure = as_vector("p_piston", signals.p_piston, self.n).copy()

    def piston_speeds(self) -> tuple[np.ndarray, np.ndarray]:
        """Largest extending and retracting piston speeds ``(n,)``, ``(n,)`` [m/s]."""
        extend = np.maximum(self.supply_pressure - self.pressure, self.floor)
        retract = np.maximum(self.pressure - self.tank_pressure, self.floor)
        scale = self.headroom * self.kv / self.area
        return scale * np.sqrt(extend), scale * np.sqrt(retract)

    def bounds(self, state: object, dt: object) -> tuple[np.ndarray, np.ndarray]:  # noqa: D102
        config = self.configuration(state)
        return self.bounds_at(config, as_steps(dt, config.batch))

    def bounds_at(  # noqa: D102
        self, config: Configuration, steps: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        levers = config.levers
        assert levers is not None  # uses_levers: configuration() computes them
        extend, retract = self.piston_speeds()
        size = np.abs(levers)
        with np.errstate(divide="ignore"):
            fwd = np.where(size > 0.0, extend / size, math.inf)
            back = np.where(size > 0.0, retract / size, math.inf)
        positive = levers >= 0.0
        upper = np.where(positive, fwd, back)
        lower = -np.where(positive, back, fwd)
        return lower, upper
