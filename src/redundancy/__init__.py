"""redundancy: optimisation-based redundancy resolution for a hydraulic heave-compensation arm.

The public API (see the README for a tour):

* :func:`thesis_arm`, :class:`PlanarArm`: kinematics of planar revolute/prismatic arms.
* :func:`thesis_cylinders`: the hydraulic cylinders that drive the thesis arm's joints.
* :func:`resolve`, :func:`make_resolver`, :func:`resolve_batch`: velocity-level redundancy
  resolution (``available_methods()``), on the QP backends of ``available_backends()``.
* errors: every exception derives from :class:`RedundancyError`.

Array conventions: configurations ``q`` are ``(n,)`` arrays [rad, rad, m], batches ``(B, n)``;
tool points and task velocities are ``(2,)`` in the arm base frame [m], [m/s]; all SI units.
"""

from .actuators import CylinderSet, HydraulicSupply, thesis_cylinders
from .arm import Joint, PlanarArm, Workspace, thesis_arm
from .errors import (
    IntegrationError,
    InvalidInputError,
    NotConvergedError,
    OutsideWorkspaceError,
    RedundancyError,
    UnknownChoiceError,
    UnknownOptionError,
    UnreachableError,
)
from .resolvers import (
    Resolution,
    Resolver,
    Status,
    available_backends,
    available_methods,
    make_resolver,
    resolve,
    resolve_batch,
)

__version__ = "0.1.0"

__all__ = [
    "CylinderSet",
    "HydraulicSupply",
    "IntegrationError",
    "InvalidInputError",
    "Joint",
    "NotConvergedError",
    "OutsideWorkspaceError",
    "PlanarArm",
    "RedundancyError",
    "Resolution",
    "Resolver",
    "Status",
    "UnknownChoiceError",
    "UnknownOptionError",
    "UnreachableError",
    "Workspace",
    "__version__",
    "available_backends",
    "available_methods",
    "make_resolver",
    "resolve",
    "resolve_batch",
    "thesis_arm",
    "thesis_cylinders",
]
