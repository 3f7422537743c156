"""``resolve_batch``: any resolver over a leading batch axis, through the same step kernel.

Every problem of the batch is the one :meth:`Resolver.step` would solve from a cold start:
the batch is a compiled loop over :func:`redundancy.resolvers.kernels.step` with the project's
solver, so results and statuses equal the single path's (to round-off between a cold and a
warm active set, which reach the same optimum). A resolver with limits written in Python, or
with numba unavailable, loops in Python over :meth:`Resolver.step`.
"""

from __future__ import annotations

import numpy as np

from .._jit import COMPILED
from .._validation import as_batch, as_scalar
from ..arm import PlanarArm
from ..errors import InvalidInputError
from .kernels import step_batch
from .resolver import _STATUS, Resolver

__all__ = ["resolve_batch"]


def resolve_batch(
    method: str, arm: PlanarArm | object, Q: object, XDOT: object, dt: float, **options: object
) -> tuple[np.ndarray, np.ndarray]:
    """Resolve ``B`` problems at once.

    Args:
        method: A name from :func:`available_methods`.
        arm: A :class:`redundancy.arm.PlanarArm`, or an ``(m, n)`` Jacobian shared by all.
        Q: ``(B, n)`` configurations.
        XDOT: ``(B, m)`` task velocities.
        dt: Step [s].
        **options: As for :func:`make_resolver` (``backend`` is ignored: the batch path uses
            the project's exact solver).

    Returns:
        ``qdot (B, n)`` and ``status (B,)``, an object array of :class:`Status` members.

    Raises:
        InvalidInputError: Bad shapes, non-finite entries or ``dt <= 0``.
        UnknownChoiceError, UnknownOptionError: As for :func:`make_resolver`.
    """
    options.pop("backend", None)
    resolver = Resolver(method, arm, **options)
    n, m = resolver.n, resolver.m
    Q = as_batch("Q", Q, n)
    XDOT = as_batch("XDOT", XDOT, m)
    if XDOT.shape[0] != Q.shape[0]:
        raise InvalidInputError("XDOT", f"expected {Q.shape[0]} rows like Q, got {XDOT.shape[0]}")
    dt = as_scalar("dt", dt, positive=True)
    table = np.array(_STATUS, dtype=object)
    if resolver._python or not COMPILED:
        out = []
        for q, x in zip(Q, XDOT, strict=True):
            resolver.reset()  # every problem from a cold start, as in the compiled loop
            out.append(resolver.step(q, x, dt))
        X = np.array([r.qdot for r in out]).reshape(Q.shape[0], n)
        return X, np.array([r.status for r in out], dtype=object)
    X, codes = step_batch(resolver._data, resolver._ints, Q, XDOT, dt, resolver._no_extra)
    return X, table[codes]
