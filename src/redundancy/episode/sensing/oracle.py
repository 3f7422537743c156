"""The ``oracle`` sensing source: the true motion, and the true future as its forecast.

The reference that separates sensing from control: a controller told the truth (pose, rate,
and for the predictor MPC the true future over its horizon, with its true rates) shows what
the control alone achieves.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..base_motion import BaseTruth
from .sensed import SensedBase, freeze

if TYPE_CHECKING:
    from ..scenario import Scenario

__all__ = ["oracle_sensing", "true_future"]


def true_future(truth: BaseTruth, horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """True poses and rates at ``t_k + dt .. t_k + H dt`` for every control instant ``t_k``.

    Returns:
        ``(pose, rate)``, each ``(N, H, 6)`` [m, rad; m/s, rad/s].
    """
    n = truth.pose.shape[0]
    if horizon <= 0:
        empty = np.zeros((n, 0, 6))
        return empty, empty.copy()
    pose, rate = truth.future(horizon)
    rows = np.arange(n)[:, None] + np.arange(1, horizon + 1)[None, :]
    return pose[rows], rate[rows]


def oracle_sensing(truth: BaseTruth, scenario: Scenario, horizon: int) -> SensedBase:
    """The true motion (see the module docstring)."""
    future, future_rate = true_future(truth, horizon)
    return freeze(scenario.sensing, truth.pose, truth.rate, future, future_rate)
