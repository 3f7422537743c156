"""Model predictive control of the tool point over a horizon of predicted base motion.

* :mod:`.model`: the arm's forward kinematics and Jacobian built with CasADi, mapped over the
  horizon.
* :mod:`.formulation`: the horizon grid, the cost weights and the condensed QP with the hard
  limits of :mod:`redundancy.limits` at every interval.
* the solver: the shared layer of :mod:`redundancy.backends` (persistent warm-started
  workspaces, bounded and verified solves), as for the resolvers.
* :mod:`.controller`: :class:`MPCController` (a :class:`redundancy.controller.Controller`), the
  variants and :func:`make_mpc`.
* :mod:`.servo`: the machine-aware variant ``"mpc-servo"``: the identified joint-servo model in
  the horizon, its observer, and the rows that keep the predicted actual motion inside.
"""

from .controller import (
    PREVIEW_OF,
    VARIANTS,
    MPCController,
    MPCPlan,
    PlanActivity,
    PlanMargins,
    make_mpc,
)
from .formulation import HorizonGrid, HorizonQP, MPCWeights
from .model import HorizonKinematics
from .servo import (
    ServoDynamics,
    ServoHorizonQP,
    ServoMPCController,
    ServoObserver,
    ServoPrediction,
    identify_command_response,
)

__all__ = [
    "HorizonGrid",
    "HorizonKinematics",
    "HorizonQP",
    "MPCController",
    "MPCPlan",
    "MPCWeights",
    "PREVIEW_OF",
    "PlanActivity",
    "PlanMargins",
    "ServoDynamics",
    "ServoHorizonQP",
    "ServoMPCController",
    "ServoObserver",
    "ServoPrediction",
    "VARIANTS",
    "identify_command_response",
    "make_mpc",
]
