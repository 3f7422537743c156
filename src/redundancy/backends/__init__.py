"""The one QP solver layer, used by the resolvers and the MPC alike.

Every backend is a :class:`Workspace` (``setup / update / solve``, warm-started, bounded by
:class:`SolveLimits`, verified against the hard limits) returning a :class:`QPSolution`:

* ``"exact"``: the project's own exact dual active-set solver (:mod:`.active_set`), compiled;
  the default, always present;
* ``"daqp"``, ``"proxsuite"``, ``"osqp"``: called directly with a persistent workspace;
* ``"casadi"``: CasADi's conic interface with the first plugin it ships (qpOASES, OSQP, qrqp);
* ``"qpsolvers:<name>"``: any solver qpsolvers finds installed (rebuilt every call).

The tolerances of all of them are in one table, :data:`TOLERANCES`; an absent bound is
``inf`` everywhere (:data:`INFINITY`). A name that is not installed raises
:class:`redundancy.errors.UnknownChoiceError` listing what is, and how to add the missing one.
"""

from __future__ import annotations

import importlib.util

from .._validation import check_choice
from .exact import ExactWorkspace
from .problem import (
    INFINITY,
    TOLERANCES,
    QPProblem,
    QPSolution,
    QPStatus,
    SolveLimits,
    Tolerances,
)
from .workspace import Workspace

__all__ = [
    "INFINITY",
    "TOLERANCES",
    "ExactWorkspace",
    "QPProblem",
    "QPSolution",
    "QPStatus",
    "SolveLimits",
    "Tolerances",
    "Workspace",
    "available_backends",
    "make_workspace",
]

INSTALL_HINT = {
    "daqp": "pip install daqp",
    "proxsuite": "pip install proxsuite",
    "osqp": "pip install osqp",
    "casadi": "pip install casadi",
    "qpsolvers": "pip install qpsolvers[open_source_solvers]",
}


def _has(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def available_backends() -> list[str]:
    """Names of the QP backends usable here, the default (``"exact"``) first."""
    from .casadi_backend import casadi_plugin
    from .qpsolvers_backend import qpsolvers_solvers

    names = ["exact"]
    names += [name for name in ("daqp", "proxsuite", "osqp") if _has(name)]
    if _has("casadi") and casadi_plugin() is not None:
        names.append("casadi")
    names += [f"qpsolvers:{s}" for s in qpsolvers_solvers()]
    return names


def make_workspace(name: str, limits: SolveLimits | None = None) -> Workspace:
    """A fresh workspace of backend ``name`` (each resolver or MPC owns its own).

    Args:
        name: A name from :func:`available_backends`.
        limits: Iteration cap and time budget of each solve; default :class:`SolveLimits()`.

    Raises:
        UnknownChoiceError: ``name`` is not installed; the message lists the installed ones
            and the ``pip install`` that adds the missing one.
    """
    base = name.split(":", 1)[0] if isinstance(name, str) else name
    hint = INSTALL_HINT.get(base, "") if isinstance(base, str) else ""
    check_choice(
        "backend",
        name,
        available_backends(),
        f"to add it: {hint}" if hint else "add a Workspace subclass in redundancy.backends",
    )
    if name == "exact":
        return ExactWorkspace(limits)
    if name == "daqp":
        from .daqp_backend import DaqpWorkspace

        return DaqpWorkspace(limits)
    if name == "proxsuite":
        from .proxsuite_backend import ProxsuiteWorkspace

        return ProxsuiteWorkspace(limits)
    if name == "osqp":
        from .osqp_backend import OsqpWorkspace

        return OsqpWorkspace(limits)
    if name == "casadi":
        from .casadi_backend import CasadiWorkspace

        return CasadiWorkspace(limits)
    from .qpsolvers_backend import QpsolversWorkspace

    return QpsolversWorkspace(name.split(":", 1)[1], limits)
