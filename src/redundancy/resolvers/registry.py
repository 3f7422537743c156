"""The registry of resolution methods: names, kinds and the options each accepts."""

from __future__ import annotations

from dataclasses import dataclass, field

from .._validation import check_choice

__all__ = ["METHODS", "MethodSpec", "available_methods", "method_spec"]

COMMON_OPTIONS = (
    "weights",
    "task_tolerance",
    "limits",
    "cylinders",
    "lower",
    "upper",
    "velocity_limit",
)
QP_OPTIONS = ("task_weight", "avoidance", "manipulability", "solve_limits")


@dataclass(frozen=True)
class MethodSpec:
    """One resolution method.

    Attributes:
        name: Registry name.
        kind: ``"classic"`` (closed form, no limits), ``"condition"`` (position-level A.6) or
            ``"qp"`` (a QP with hard limits).
        options: Keyword options it accepts, with their defaults.
        summary: One line for listings.
    """

    name: str
    kind: str
    options: dict = field(default_factory=dict)
    summary: str = ""

    @property
    def respects_limits(self) -> bool:
        """Whether the method enforces the limits as hard constraints."""
        return self.kind == "qp"


_QP_DEFAULTS = {
    "task_weight": 1e4,
    "avoidance": 0.0,
    "manipulability": 0.0,
    "solve_limits": None,
}

_LEX_DEFAULTS = {k: v for k, v in _QP_DEFAULTS.items() if k != "task_weight"}
"""Task-exact methods have no task weight: the task is an equality row (or relaxed to the
least achievable error), not a penalty."""

METHODS: dict[str, MethodSpec] = {
    spec.name: spec
    for spec in (
        MethodSpec(
            "pinv", "classic", {"rcond": 1e-10}, "pseudo-inverse J+ xdot (eq. 3.30-3.31), no limits"
        ),
        MethodSpec(
            "dls",
            "classic",
            {"damping": 0.05, "adaptive": None, "threshold": 0.1},
            "damped least squares (eq. 3.32-3.33), fixed or adaptive damping, no limits",
        ),
        MethodSpec(
            "condition",
            "condition",
            {"faithful": False},
            "condition-based algorithm of App. A.6 (corrected; faithful=True for the thesis code)",
        ),
        MethodSpec(
            "qp-pinv",
            "qp",
            _LEX_DEFAULTS,
            "weighted minimum-norm velocity meeting the task exactly, hard limits "
            "(least task error first when it cannot be met)",
        ),
        MethodSpec(
            "qp-dls",
            "qp",
            {**_QP_DEFAULTS, "task_weight": 1.0, "damping": 0.02},
            "damped least squares with hard limits",
        ),
        MethodSpec(
            "qp-condition",
            "qp",
            {**_LEX_DEFAULTS, "redundant_weight": 100.0, "redundant_joint": None, "influence": 0.2},
            "task met exactly, redundant joint kept still unless the others near their limits, "
            "hard limits",
        ),
    )
}

_COMMON_DEFAULTS = {
    "weights": "velocity-limit",
    "task_tolerance": 1e-2,
    "limits": None,
    "cylinders": "auto",
    "lower": None,
    "upper": None,
    "velocity_limit": None,
}


def available_methods() -> list[str]:
    """Names of the resolution methods, in registry order."""
    return list(METHODS)


def method_spec(name: str) -> MethodSpec:
    """The :class:`MethodSpec` of ``name``.

    Raises:
        UnknownChoiceError: Not a registered method; the message lists the valid ones.
    """
    return METHODS[check_choice("method", name, METHODS)]


def defaults(spec: MethodSpec) -> dict:
    """All options of a method (common ones included) with their defaults."""
    return {**_COMMON_DEFAULTS, **spec.options}
