"""Exceptions raised by redundancy.

Every exception derives from :class:`RedundancyError`, and from the matching builtin where one
fits (``ValueError`` for bad values, ``TypeError`` for bad keywords, ``RuntimeError`` for numerical
failures), so callers can catch either the project's type or the builtin they already expect.
The subclasses carry the data that explains the failure as attributes.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

__all__ = [
    "IntegrationError",
    "InvalidInputError",
    "NotConvergedError",
    "OutsideWorkspaceError",
    "RedundancyError",
    "UnknownChoiceError",
    "UnknownOptionError",
    "UnreachableError",
]


class RedundancyError(Exception):
    """Base class of every error raised by redundancy."""


class InvalidInputError(RedundancyError, ValueError):
    """An argument has the wrong shape, a non-finite entry or an out-of-range value.

    Attributes:
        argument: Name of the offending argument.
    """

    def __init__(self, argument: str, message: str) -> None:
        self.argument = argument
        super().__init__(f"{argument}: {message}")


class UnknownOptionError(RedundancyError, TypeError):
    """A function was given keyword arguments it does not know.

    Attributes:
        function: Name of the function or class that was called.
        unknown: The unknown keyword names.
        valid: The keyword names it accepts.
    """

    def __init__(self, function: str, unknown: Iterable[str], valid: Iterable[str]) -> None:
        self.function = function
        self.unknown = sorted(unknown)
        self.valid = sorted(valid)
        valid_text = ", ".join(self.valid) if self.valid else "none"
        super().__init__(
            f"{function}() got unknown option(s) {', '.join(map(repr, self.unknown))}; "
            f"valid options: {valid_text}"
        )


class UnknownChoiceError(RedundancyError, ValueError):
    """A name (method, backend, scenario, ...) is not one of the valid choices.

    Attributes:
        kind: What was being chosen, e.g. ``"method"``.
        name: The name that was given.
        choices: The valid names.
        hint: Extra advice, e.g. how to install a missing backend.
    """

    def __init__(self, kind: str, name: object, choices: Iterable[str], hint: str = "") -> None:
        self.kind = kind
        self.name = name
        self.choices = sorted(choices)
        self.hint = hint
        text = f"unknown {kind} {name!r}; valid choices: {', '.join(self.choices) or 'none'}"
        if hint:
            text += f". {hint}"
        super().__init__(text)


class UnreachableError(RedundancyError, ValueError):
    """A target cannot be reached by the inverse kinematics.

    Attributes:
        target: The requested point.
        reason: Why it cannot be reached.
    """

    def __init__(self, target: Sequence[float] | np.ndarray, reason: str) -> None:
        self.target = np.asarray(target, dtype=float).copy()
        self.reason = reason
        super().__init__(
            f"target {np.array2string(self.target, precision=6)} unreachable: {reason}"
        )


class OutsideWorkspaceError(RedundancyError, ValueError):
    """A pose or configuration lies outside the mechanism's workspace.

    Attributes:
        value: The offending pose or configuration.
        reason: Which limit is exceeded and by how much.
    """

    def __init__(self, value: Sequence[float] | np.ndarray, reason: str) -> None:
        self.value = np.asarray(value, dtype=float).copy()
        self.reason = reason
        super().__init__(f"{np.array2string(self.value, precision=6)} outside workspace: {reason}")


class NotConvergedError(RedundancyError, RuntimeError):
    """An iterative solver stopped before converging.

    Attributes:
        residual: Norm of the residual when it stopped.
        iterations: Iterations performed.
        last: The last iterate.
    """

    def __init__(self, what: str, residual: float, iterations: int, last: np.ndarray) -> None:
        self.residual = float(residual)
        self.iterations = int(iterations)
        self.last = np.asarray(last, dtype=float).copy()
        super().__init__(
            f"{what} did not converge: residual {self.residual:.3e} "
            f"after {self.iterations} iterations"
        )


class IntegrationError(RedundancyError, RuntimeError):
    """A time integration produced a non-finite or exploding state.

    Attributes:
        time: Simulation time [s] at which it happened.
        state: The state vector at that time.
    """

    def __init__(self, time: float, state: np.ndarray, reason: str) -> None:
        self.time = float(time)
        self.state = np.asarray(state, dtype=float).copy()
        self.reason = reason
        super().__init__(f"integration failed at t = {self.time:.6f} s: {reason}")
