"""Two-sided velocity damper: slow down the approach to each joint limit."""

from __future__ import annotations

import numpy as np

from .._validation import as_scalar, check_bounds
from ..errors import InvalidInputError
from .base import BoxLimit, as_tuple, attribute_arrays, recovery_tuple

__all__ = ["JointDamperLimit"]

_BATCH_ATTRIBUTES = ("lower", "upper", "influence", "safety", "gain", "recovery")


class JointDamperLimit(BoxLimit):
    r"""Velocity damper of Faverjon and Tournassoud, on both sides of each joint range.

    With ``d`` the distance to a limit, ``d_i`` the influence and ``d_s`` the safety distance,
    the speed toward that limit is bounded once ``d < d_i``:

    .. math::

        \dot q_{\text{toward}} \le \xi \frac{d - d_s}{d_i - d_s} .

    Both the lower and the upper side are kept (robotics-toolbox's NEO keeps one). Inside the
    safety distance the bound asks for motion away, capped at ``recovery``.

    Args:
        lower: ``(n,)`` lower joint limits [rad or m].
        upper: ``(n,)`` upper joint limits.
        influence: Influence distance, scalar or ``(n,)``; default 10 % of each range.
        safety: Safety distance (< influence); default 1 % of each range.
        gain: ``xi``, the approach speed at the edge of the influence zone, scalar or ``(n,)``
            [rad/s or m/s].
        recovery: Largest speed asked for away from a limit, scalar or ``(n,)``.
        name: Label in the resolvers' active-limit report.
    """

    def __init__(
        self,
        lower: object,
        upper: object,
        gain: object,
        influence: object = None,
        safety: object = None,
        recovery: object = None,
        name: str = "joint_damper",
    ) -> None:
        lo = np.atleast_1d(np.asarray(lower, dtype=float))
        self.n = n = int(lo.size)
        self.lower = as_tuple("lower", lo, n)
        self.upper = as_tuple("upper", upper, n)
        check_bounds("lower", np.array(self.lower), np.array(self.upper))
        span = np.array(self.upper) - np.array(self.lower)
        di = (
            0.1 * span if influence is None else np.broadcast_to(np.asarray(influence, float), (n,))
        )
        ds = 0.01 * span if safety is None else np.broadcast_to(np.asarray(safety, float), (n,))
        self.influence = as_tuple("influence", di, n)
        self.safety = as_tuple("safety", ds, n)
        if any(s < 0 or s >= i for s, i in zip(self.safety, self.influence, strict=True)):
            raise InvalidInputError("safety", "need 0 <= safety < influence for every joint")
        self.gain = as_tuple("gain", np.broadcast_to(np.asarray(gain, float), (n,)), n)
        if min(self.gain) <= 0:
            as_scalar("gain", min(self.gain), positive=True)
        self.recovery = recovery_tuple(recovery, n)
        self.name = name

    def _bounds(self, q: list[float], dt: float) -> tuple[list[float], list[float]]:
        inf = float("inf")
        lo, hi = [], []
        for qi, a, b, di, ds, xi, r in zip(
            q,
            self.lower,
            self.upper,
            self.influence,
            self.safety,
            self.gain,
            self.recovery,
            strict=True,
        ):
            up = b - qi
            down = qi - a
            hi.append(max(xi * (up - ds) / (di - ds), -r) if up < di else inf)
            lo.append(-max(xi * (down - ds) / (di - ds), -r) if down < di else -inf)
        return lo, hi

    def _bounds_batch(self, Q: np.ndarray, dt: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lower, upper, di, ds, xi, r = attribute_arrays(self, _BATCH_ATTRIBUTES)
        up = upper - Q
        down = Q - lower
        hi = np.where(up < di, np.maximum(xi * (up - ds) / (di - ds), -r), np.inf)
        lo = np.where(down < di, -np.maximum(xi * (down - ds) / (di - ds), -r), -np.inf)
        return lo, hi
