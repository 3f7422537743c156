r"""A shared pump-flow budget over all cylinders: one linear row per sign pattern.

With the rod side tied to supply (fig. 3.9) an extending cylinder takes ``(A1 - A2) v`` net
from the pump and a retracting one ``A2 |v|``, with ``v = (dc/dq) qdot``. The pump flow is a sum
of convex piecewise-linear terms, so it is at most the budget exactly when each of the ``2^n``
linear pieces (one per sign pattern ``s``) is. The rows are scaled by the budget (flow as a
fraction of capacity), so they are of order one like the other limits:

.. math::

    \sum_i \frac{k_i(s_i)}{Q_{pump}}\, \frac{dc_i}{dq_i}\, \dot q_i \le 1,\quad
    k(+) = A_1 - A_2,\; k(-) = -A_2 .
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np

from .._jit import njit
from ..errors import InvalidInputError
from .base import CompiledRowLimit

if TYPE_CHECKING:
    from ..actuators import CylinderSet

__all__ = ["PumpFlowLimit", "pump_rows"]

KIND = 3


@njit
def pump_rows(p: np.ndarray, lever: np.ndarray, G: np.ndarray, h: np.ndarray) -> None:
    """The module's rows; ``p`` is the ``(2^n, n)`` coefficient matrix, flattened [s/m]."""
    n = lever.shape[0]
    for j in range(h.shape[0]):
        for i in range(n):
            G[j, i] = p[j * n + i] * lever[i]
        h[j] = 1.0


class PumpFlowLimit(CompiledRowLimit):
    """The pump delivers at most ``budget`` (module docstring).

    Args:
        cylinders: A :class:`redundancy.actuators.CylinderSet`.
        budget: Pump capacity [m^3/s]; defaults to the supply's pump flow (10 L/min).
        name: Label in the resolvers' active-limit report.
    """

    kind = KIND
    uses_levers = True

    def __init__(
        self, cylinders: CylinderSet, budget: float | None = None, name: str = "pump_flow"
    ) -> None:
        self.cylinders = cylinders
        self.n = int(cylinders.n)
        q_max = cylinders.supply.pump_flow if budget is None else budget
        if not q_max > 0.0:
            raise InvalidInputError("budget", f"pump budget must be > 0, got {q_max}")
        self.budget = float(q_max)
        a1 = np.asarray(cylinders.piston_area, dtype=float)
        a2 = np.asarray(cylinders.annulus_area, dtype=float)
        patterns = np.array(list(itertools.product((1.0, -1.0), repeat=self.n)))
        self.coefficients = np.where(patterns > 0, a1 - a2, -a2) / self.budget
        """``(2^n, n)`` flow per unit piston speed of each sign pattern, over the budget [s/m]."""
        self.coefficients.flags.writeable = False
        self.name = name
        self._parameters = self.coefficients.ravel().copy()

    def parameters(self) -> np.ndarray:  # noqa: D102
        return self._parameters

    def fraction(self, state: object, qdot: object) -> np.ndarray:
        """Pump flow of ``qdot`` at ``state`` as a fraction of the budget, per configuration."""
        config = self.configuration(state)
        v = np.asarray(qdot, dtype=float).reshape(config.batch, self.n)
        return np.max(np.einsum("bkn,bn->bk", self.rows(config, 1.0).G, v), axis=1)
