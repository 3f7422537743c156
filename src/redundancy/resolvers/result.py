"""What a resolver returns: the joint velocity, a status the caller can act on, and diagnostics."""

from __future__ import annotations

import enum
from typing import NamedTuple

import numpy as np

__all__ = ["ActiveEntries", "ActiveLimit", "Resolution", "Status"]


class Status(enum.Enum):
    """Outcome of one resolution step.

    Attributes:
        MET: The task velocity is met and no limit is active.
        LIMITED: The task is met, but with at least one limit active (the redundancy absorbed it).
        TASK_RELAXED: The limits (or damping, or a singularity) prevent meeting the task; the
            task was relaxed, never the limits.
        FAILED: No solution was found; ``qdot`` is the safe answer, zero velocity.
        RECOVERING: The measured state was outside a hard position limit; the command is
            the fastest admissible way back (set by the command guard of
            :mod:`redundancy.controller`, never by a resolver step).
    """

    MET = "met"
    LIMITED = "limited"
    TASK_RELAXED = "task_relaxed"
    FAILED = "failed"
    RECOVERING = "recovering"


class ActiveLimit(NamedTuple):
    """One limit row that binds the solution (its multiplier is positive).

    Attributes:
        name: The limit's name, e.g. ``"joint_position"``.
        index: Joint index for per-joint limits, row index for row limits.
        margin: ``h - g^T qdot`` >= 0 (up to round-off), in the row's unit.

    A limit is active when its multiplier at the solution is positive (the solver's duals), so
    a row that merely touches its bound without shaping the answer is not reported.
    """

    name: str
    index: int  # type: ignore[assignment]  # the joint or row index, not tuple.index
    margin: float


class ActiveEntries:
    """A step's active limits as the compiled step found them, named when first read.

    Args:
        names: The resolver's limit names, indexed by the entries' first column.
        entries: ``(count, 3)`` rows ``(limit, index, margin)``
            (:func:`redundancy.resolvers.kernels.active_entries`), owned by this object.
    """

    __slots__ = ("names", "entries")

    def __init__(self, names: tuple[str, ...], entries: np.ndarray) -> None:
        self.names = names
        self.entries = entries

    def named(self) -> tuple[ActiveLimit, ...]:
        """The entries as :class:`ActiveLimit` tuples."""
        names = self.names
        return tuple(
            ActiveLimit(names[int(limit)], int(index), margin)
            for limit, index, margin in self.entries.tolist()
        )


class Resolution:
    """Result of one resolution step (treat as read-only).

    Attributes:
        qdot: ``(n,)`` joint velocity [rad/s, m/s]; finite always, zero when ``FAILED``.
        status: A :class:`Status`; ``LIMITED`` and ``MET`` differ in whether a limit is
            active (has a positive multiplier).
        task_residual: ``||J qdot - xdot||`` [m/s] (for position-level methods, the tool-point
            error of the step divided by ``dt``).
        active_limits: The active limit rows with their margins.
        build_time: Time spent forming the Jacobian, rows and cost [s].
        solve_time: Time spent in the solver [s].
        iterations: Solver iterations (QP methods; active-set changes for the exact
            solver), 0 otherwise.
        message: Why a step failed (e.g. a solve over its time budget), or what repair the
            solver layer applied; empty when clean.
    """

    __slots__ = (
        "qdot",
        "status",
        "task_residual",
        "_active",
        "build_time",
        "solve_time",
        "iterations",
        "message",
    )

    def __init__(
        self,
        qdot: np.ndarray,
        status: Status,
        task_residual: float,
        active_limits: tuple[ActiveLimit, ...] | ActiveEntries = (),
        build_time: float = 0.0,
        solve_time: float = 0.0,
        iterations: int = 0,
        message: str = "",
    ) -> None:
        self.qdot = qdot
        self.status = status
        self.task_residual = task_residual
        self._active = active_limits
        self.build_time = build_time
        self.solve_time = solve_time
        self.iterations = iterations
        self.message = message

    def __repr__(self) -> str:
        names = sorted({a.name for a in self.active_limits})
        return (
            f"Resolution(qdot={np.array2string(self.qdot, precision=6)}, "
            f"status={self.status.name}, "
            f"task_residual={self.task_residual:.3g}, active_limits={names})"
        )

    @property
    def active_limits(self) -> tuple[ActiveLimit, ...]:
        """The active limit rows with their margins (named on first access)."""
        active = self._active
        if isinstance(active, ActiveEntries):
            active = self._active = active.named()
        return active

    @property
    def ok(self) -> bool:
        """True unless the step failed."""
        return self.status is not Status.FAILED
