"""A shared pump-flow budget over all cylinders: eight linear rows, one per sign pattern."""

from __future__ import annotations

import itertools

import numpy as np

from ..errors import InvalidInputError
from .base import Constraint, Limit, levers_of

__all__ = ["PumpFlowLimit"]


class PumpFlowLimit(Limit):
    r"""The pump delivers at most ``budget``: ``sum_i max((A1-A2) v_i, -A2 v_i) <= Q_pump``.

    With the rod side tied to supply (fig. 3.9) an extending cylinder takes ``(A1 - A2) v`` net
    from the pump and a retracting one ``A2 |v|``, with ``v = (dc/dq) qdot``. The pump flow is
    a sum of convex piecewise-linear terms, so it is at most ``budget`` exactly when each of the
    ``2^n`` linear pieces (one per sign pattern ``s``) is. The rows are scaled by the budget
    (flow as a fraction of capacity), so they are of order one like the other limits:

    .. math::

        \sum_i \frac{k_i(s_i)}{Q_{pump}}\, \frac{dc_i}{dq_i}\, \dot q_i \le 1,\quad
        k(+) = A_1 - A_2,\; k(-) = -A_2 .

    Args:
        cylinders: A :class:`redundancy.actuators.CylinderSet`.
        budget: Pump capacity [m^3/s]; defaults to the supply's pump flow (10 L/min).
        name: Label in the resolvers' active-limit report.
    """

    def __init__(
        self, cylinders: object, budget: float | None = None, name: str = "pump_flow"
    ) -> None:
        self.cylinders = cylinders
        self.n = int(cylinders.n)  # type: ignore[attr-defined]
        q_max = cylinders.supply.pump_flow if budget is None else budget  # type: ignore[attr-defined]
        if not q_max > 0.0:
            raise InvalidInputError("budget", f"pump budget must be > 0, got {q_max}")
        self.budget = float(q_max)
        a1 = np.asarray(cylinders.piston_area, dtype=float)  # type: ignore[attr-defined]
        a2 = np.asarray(cylinders.annulus_area, dtype=float)  # type: ignore[attr-defined]
        patterns = np.array(list(itertools.product((1.0, -1.0), repeat=self.n)))
        self.coefficients = np.where(patterns > 0, a1 - a2, -a2) / self.budget
        """``(2^n, n)`` flow per unit piston speed of each sign pattern, over the budget [s/m]."""
        self._h = np.ones(patterns.shape[0])
        self._levers = levers_of(cylinders)
        self._coef = self.coefficients.tolist()
        self._up = ((a1 - a2) / self.budget).tolist()
        self._down = (-a2 / self.budget).tolist()
        self.name = name

    def fraction(self, q: list[float], qdot: list[float]) -> float:
        """Pump flow of ``qdot`` at ``q`` as a fraction of the budget (the largest row value)."""
        total = 0.0
        for lever, x, up, down in zip(self._levers(q), qdot, self._up, self._down, strict=True):
            v = lever * x
            total += up * v if v >= 0.0 else down * v
        return total

    def _rows(self, q: np.ndarray, dt: float) -> Constraint:
        return Constraint(self.coefficients * np.array(self._levers(q.tolist())), self._h)

    def _row_lists(self, q: list[float], dt: float) -> tuple[list[list[float]], list[float]]:
        lever = self._levers(q)
        rows = [[c * lev for c, lev in zip(row, lever, strict=True)] for row in self._coef]
        return rows, [1.0] * len(self._coef)

    def _rows_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        G = self.coefficients[None, :, :] * self._levers.batch(Q)[:, None, :]
        return G, np.ones((Q.shape[0], self._h.shape[0]))
