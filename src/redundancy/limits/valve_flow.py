"""Servo valve flow limits: each valve passes at most its no-load flow."""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from .base import BoxLimit, attribute_arrays, levers_of

__all__ = ["ValveFlowLimit"]


class ValveFlowLimit(BoxLimit):
    """``|A1 (dc_i/dq_i) qdot_i| <= Q_valve`` for each cylinder (eq. 3.4, 3.11).

    The piston side of each cylinder goes through its servo valve (fig. 3.9), so the valve
    passes ``A1 xdot`` with ``xdot = (dc/dq) qdot``. The bound is a per-joint speed limit that
    tightens where the lever ``dc/dq`` is long.

    Args:
        cylinders: A :class:`redundancy.actuators.CylinderSet`.
        flow: Largest valve flow [m^3/s]; defaults to the supply's valve no-load flow.
        name: Label in the resolvers' active-limit report.
    """

    def __init__(
        self, cylinders: object, flow: float | None = None, name: str = "valve_flow"
    ) -> None:
        self.cylinders = cylinders
        self.n = int(cylinders.n)  # type: ignore[attr-defined]
        q_max = cylinders.supply.valve_no_load_flow if flow is None else flow  # type: ignore[attr-defined]
        if not q_max > 0.0:
            raise InvalidInputError("flow", f"valve flow must be > 0, got {q_max}")
        self.flow = float(q_max)
        self._area = tuple(float(a) for a in cylinders.piston_area)  # type: ignore[attr-defined]
        self._levers = levers_of(cylinders)
        self.name = name

    def _bounds(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        hi = []
        for area, rate in zip(self._area, self._levers(q), strict=True):
            lever = abs(area * rate)
            hi.append(self.flow / lever if lever > 0.0 else float("inf"))
        return [-v for v in hi], hi

    def _bounds_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        (area,) = attribute_arrays(self, ("_area",))
        lever = np.abs(area * self._levers.batch(Q))
        with np.errstate(divide="ignore"):
            hi = self.flow / lever  # flow > 0 and lever >= 0: inf where the lever is zero
        return -hi, hi
