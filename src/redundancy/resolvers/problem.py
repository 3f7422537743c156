"""The inspectable problem a resolver builds for one step (pink's ``build_ik`` shape)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..backends import QPProblem

__all__ = ["ResolverProblem"]


@dataclass(frozen=True)
class ResolverProblem:
    """What :meth:`Resolver.build` returns: the QP of one step and which limit each row is.

    For qp-dls the QP is the whole step. For the task-exact methods (qp-pinv, qp-condition) it
    is level 2 of :mod:`redundancy.resolvers.lexicographic`, with the task as the equality rows
    ``J x = xdot``; level 1 is only formed when that QP is infeasible. For pinv and dls it is
    their unconstrained QP (the limits are listed but not imposed by those methods).

    Attributes:
        qp: The :class:`~redundancy.backends.QPProblem` (bounds ``lb``/``ub``, rows ``G``/``h``,
            equality rows ``A``/``b``).
        jacobian: ``(m, n)`` task Jacobian used.
        task: ``(m,)`` task velocity after the reach scaling [m/s].
        secondary: ``(n,)`` secondary velocity ``x_s``.
        lower_owner: ``(n,)`` name of the limit that sets each lower bound ("" if none).
        upper_owner: ``(n,)`` name of the limit that sets each upper bound ("" if none).
        row_owner: ``(k,)`` name of the limit each row of ``G`` belongs to.
        row_index: ``(k,)`` index of each row within its limit.
    """

    qp: QPProblem
    jacobian: np.ndarray
    task: np.ndarray
    secondary: np.ndarray
    lower_owner: tuple[str, ...]
    upper_owner: tuple[str, ...]
    row_owner: tuple[str, ...]
    row_index: tuple[int, ...]
