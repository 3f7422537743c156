"""QP backends for the resolvers, all behind one registry.

* ``"exact"``: the project's own dual active-set solver for tiny dense QPs (always present).
* ``"daqp"``, ``"proxsuite"``: called directly with a persistent, warm-started workspace.
* ``"casadi"``: CasADi's conic interface with the first plugin it ships (qpOASES, OSQP, qrqp).
* ``"qpsolvers:<name>"``: any solver qpsolvers finds installed (rebuilt every call).

A name that is not installed raises :class:`redundancy.errors.UnknownChoiceError` listing what
is, and how to add the missing one.
"""

from __future__ import annotations

import importlib.util

from .._validation import check_choice
from .base import Backend, QPResult
from .exact import ExactBackend, solve_batch, solve_qp

__all__ = [
    "Backend",
    "ExactBackend",
    "QPResult",
    "available_backends",
    "make_backend",
    "solve_batch",
    "solve_qp",
]

INSTALL_HINT = {
    "daqp": "pip install daqp",
    "proxsuite": "pip install proxsuite",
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
    if _has("daqp"):
        names.append("daqp")
    if _has("proxsuite"):
        names.append("proxsuite")
    if _has("casadi") and casadi_plugin() is not None:
        names.append("casadi")
    names += [f"qpsolvers:{s}" for s in qpsolvers_solvers()]
    return names


def make_backend(name: str) -> Backend:
    """A fresh backend instance (each resolver owns its own workspace).

    Raises:
        UnknownChoiceError: ``name`` is not installed; the message lists the installed ones
            and the ``pip install`` that adds the missing one.
    """
    names = available_backends()
    base = name.split(":", 1)[0] if isinstance(name, str) else name
    hint = INSTALL_HINT.get(base, "") if isinstance(base, str) else ""
    check_choice(
        "backend",
        name,
        names,
        f"to add it: {hint}" if hint else "add a Backend subclass in redundancy.backends",
    )
    if name == "exact":
        return ExactBackend()
    if name == "daqp":
        from .daqp_backend import DaqpBackend

        return DaqpBackend()
    if name == "proxsuite":
        from .proxsuite_backend import ProxsuiteBackend

        return ProxsuiteBackend()
    if name == "casadi":
        from .casadi_backend import CasadiBackend

        return CasadiBackend()
    from .qpsolvers_backend import QpsolversBackend

    return QpsolversBackend(name.split(":", 1)[1])
