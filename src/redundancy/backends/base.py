r"""The interface every QP backend implements, and the result it returns.

All backends solve the same strictly convex dense QP in the joint velocity ``x``:

.. math::

    \min_x \tfrac12 x^T H x + f^T x \quad \text{s.t.}\quad G x \le h,\;
    A x = b,\; lb \le x \le ub ,

with ``H`` positive definite, ``lb``/``ub`` possibly ``-inf``/``+inf`` and the equality rows
``A x = b`` optional (the resolvers pass the task ``J x = xdot`` there to meet it exactly).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

__all__ = ["Backend", "QPResult"]


class QPResult(NamedTuple):
    """Outcome of one QP solve.

    Attributes:
        x: Solution ``(n,)``; zeros when ``found`` is False.
        found: Whether an optimal solution was found.
        iterations: Solver iterations (active-set changes), -1 if the solver does not say.
    """

    x: np.ndarray
    found: bool
    iterations: int


class Backend(ABC):
    """A QP solver. One instance belongs to one resolver and may keep a warm-start workspace."""

    name: str = "backend"

    @abstractmethod
    def solve(
        self,
        H: np.ndarray,
        f: np.ndarray,
        G: np.ndarray,
        h: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
        A: np.ndarray | None = None,
        b: np.ndarray | None = None,
    ) -> QPResult:
        """Solve the QP of the module docstring; never raises on solver failure.

        ``A``/``b`` (equality rows) may be ``None``; an infeasible problem gives
        ``found=False``.
        """

    def reset(self) -> None:  # noqa: B027  (optional hook: stateless backends keep it empty)
        """Forget any warm-start information."""


def failed(n: int) -> QPResult:
    """The safe answer of a failed solve: zero velocity."""
    return QPResult(np.zeros(n), False, -1)


def stack_bounds(
    G: np.ndarray, h: np.ndarray, lb: np.ndarray, ub: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``G x <= h`` with the finite bounds appended as ``+-I`` rows."""
    n = lb.shape[0]
    eye = np.eye(n)
    up = np.isfinite(ub)
    down = np.isfinite(lb)
    return (
        np.vstack([G, eye[up], -eye[down]]),
        np.concatenate([h, ub[up], -lb[down]]),
    )
