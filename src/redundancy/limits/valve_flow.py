"""Servo valve flow limits: each valve passes at most its no-load flow."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .._jit import njit
from ..errors import InvalidInputError
from .base import CompiledBoxLimit

if TYPE_CHECKING:
    from ..actuators import CylinderSet

__all__ = ["ValveFlowLimit", "valve_box"]

KIND = 2


@njit
def valve_box(p: np.ndarray, lever: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
    """``|A_i lever_i qdot_i| <= Q``; ``p = [A_1 .. A_n, Q]`` [m^2, m^3/s]."""
    n = lever.shape[0]
    flow = p[n]
    for i in range(n):
        arm = abs(p[i] * lever[i])
        bound = flow / arm if arm > 0.0 else math.inf
        hi[i] = bound
        lo[i] = -bound


class ValveFlowLimit(CompiledBoxLimit):
    """``|A1 (dc_i/dq_i) qdot_i| <= Q_valve`` for each cylinder (eq. 3.4, 3.11).

    The piston side of each cylinder goes through its servo valve (fig. 3.9), so the valve
    passes ``A1 xdot`` with ``xdot = (dc/dq) qdot``. The bound is a per-joint speed limit that
    tightens where the lever ``dc/dq`` is long.

    Args:
        cylinders: A :class:`redundancy.actuators.CylinderSet`.
        flow: Largest valve flow [m^3/s]; defaults to the supply's valve no-load flow.
        name: Label in the resolvers' active-limit report.
    """

    kind = KIND
    uses_levers = True

    def __init__(
        self, cylinders: CylinderSet, flow: float | None = None, name: str = "valve_flow"
    ) -> None:
        self.cylinders = cylinders
        self.n = int(cylinders.n)
        q_max = cylinders.supply.valve_no_load_flow if flow is None else flow
        if not q_max > 0.0:
            raise InvalidInputError("flow", f"valve flow must be > 0, got {q_max}")
        self.flow = float(q_max)
        self.name = name
        self._parameters = np.concatenate([cylinders.piston_area, [self.flow]])

    def parameters(self) -> np.ndarray:  # noqa: D102
        return self._parameters
