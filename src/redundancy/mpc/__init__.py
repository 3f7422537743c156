"""Model predictive control of the tool point over a horizon of predicted base motion.

* :mod:`.model`: the arm's forward kinematics and Jacobian built with CasADi, mapped over the
  horizon.
* :mod:`.formulation`: the horizon grid, the cost weights and the condensed QP with the hard
  limits of :mod:`redundancy.limits` at every interval.
* the solver: the shared layer of :mod:`redundancy.backends` (persistent warm-started
  workspaces, bounded and verified solves), as for the resolvers.
* :mod:`.controller`: :class:`MPCController` (a :class:`redundancy.controller.Controller`), the
  variants and :func:`make_mpc`.
"""

from .controller import VARIANTS, MPCController, MPCPlan, PlanActivity, make_mpc
from .formulation import HorizonGrid, HorizonQP, MPCWeights
from .model import HorizonKinematics

__all__ = [
    "HorizonGrid",
    "HorizonKinematics",
    "HorizonQP",
    "MPCController",
    "MPCPlan",
    "MPCWeights",
    "PlanActivity",
    "VARIANTS",
    "make_mpc",
]
