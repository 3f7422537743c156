"""Model predictive control of the tool point over a horizon of predicted base motion.

* :mod:`.model`: the arm's forward kinematics and Jacobian built with CasADi, mapped over the
  horizon.
* :mod:`.formulation`: the horizon grid, the cost weights and the condensed QP with the hard
  limits of :mod:`redundancy.limits` at every interval.
* :mod:`.workspace`: persistent warm-started QP workspaces (daqp, proxsuite, osqp).
* :mod:`.controller`: :class:`MPCController` (a :class:`redundancy.controller.Controller`), the
  variants and :func:`make_mpc`.
"""

from .controller import VARIANTS, MPCController, MPCPlan, PlanActivity, make_mpc
from .formulation import HorizonGrid, HorizonQP, MPCWeights
from .model import HorizonKinematics
from .workspace import QPOutcome, available_mpc_backends

__all__ = [
    "HorizonGrid",
    "HorizonKinematics",
    "HorizonQP",
    "MPCController",
    "MPCPlan",
    "MPCWeights",
    "PlanActivity",
    "QPOutcome",
    "VARIANTS",
    "available_mpc_backends",
    "make_mpc",
]
