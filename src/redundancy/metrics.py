"""Episode metrics, with the one set of definitions used by the runner, the CLI and the bench.

Definitions (the documentation's design page, ``docs/design.md``, "Metrics"); errors are
evaluated on the samples after the settling time, limit violations over the whole episode
(:func:`redundancy.episode.episode_metrics`):

* tool error ``e(t) = p_tool,world(t) - p*_world(t)``; its in-plane part (the part the planar
  arm can act on, in the arm's working plane) gives ``rms_error_m`` and ``max_error_m``; the
  out-of-plane part (sway, roll and yaw carry the tool out of the arm's plane, which no planar
  arm can cancel) is reported separately as ``out_of_plane_rms_m``;
* residual heave ratio: RMS of the tool's vertical world error over the RMS of the platform
  heave (undefined, ``nan``, when the platform does not heave);
* limit violations of the joint limits and of the cylinder strokes, for the commanded and for
  the actual positions: steps with any limit exceeded by more than ``tol = 1e-9``, the largest
  excess as a fraction of that limit's range [-], and the time over [s];
* saturation: the fraction of time any valve is at ``|u| = 1``, peak pump flow over capacity;
* solve time per controller call: median and 99th percentile [us].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._validation import as_scalar
from .errors import InvalidInputError

__all__ = [
    "VIOLATION_TOLERANCE",
    "Violations",
    "error_statistics",
    "latency_statistics",
    "limit_violations",
    "residual_heave_ratio",
    "rms",
    "saturation_fraction",
    "settled_mask",
]

VIOLATION_TOLERANCE = 1e-9
"""A position counts as over a limit when it exceeds it by more than this [rad] or [m]."""


def rms(values: object, axis: int | None = None) -> float | np.ndarray:
    r"""Root mean square of ``values`` (of the vector norm for an ``(N, k)`` array, ``axis=None``).

    .. math:: \mathrm{RMS}(e) = \sqrt{\tfrac{1}{N}\sum_k \lVert e_k \rVert^2}
    """
    array = np.asarray(values, dtype=float)
    if array.size == 0:
        raise InvalidInputError("values", "needs at least one sample")
    if axis is None:
        return float(math.sqrt(np.mean(np.sum(array.reshape(array.shape[0], -1) ** 2, axis=1))))
    return np.sqrt(np.mean(array**2, axis=axis))


def settled_mask(time: object, settle: float) -> np.ndarray:
    """Boolean mask of the samples at or after the settling time ``settle`` [s].

    Raises:
        InvalidInputError: ``settle`` negative, or no sample left after it.
    """
    t = np.asarray(time, dtype=float)
    settle = as_scalar("settle", settle, nonnegative=True)
    mask = t >= settle - 1e-12
    if not mask.any():
        raise InvalidInputError(
            "settle", f"settling time {settle} s leaves no sample (episode ends at {t.max()} s)"
        )
    return mask


def error_statistics(error: object) -> tuple[float, float]:
    """RMS and maximum of the error norm ``||e_k||`` [m] of an ``(N, k)`` error series."""
    e = np.asarray(error, dtype=float)
    if e.ndim == 1:
        e = e[:, None]
    norms = np.linalg.norm(e, axis=1)
    return float(math.sqrt(np.mean(norms**2))), float(norms.max())


def residual_heave_ratio(vertical_error: object, heave: object) -> float:
    """RMS of the tool's vertical world error over the RMS of the platform heave [-].

    The heave RMS is taken about its mean, so a platform standing at a fixed offset does not
    count as heave. Returns ``nan`` when the platform does not heave (RMS below 1e-12 m).
    """
    err = np.asarray(vertical_error, dtype=float)
    h = np.asarray(heave, dtype=float)
    h_rms = float(np.sqrt(np.mean((h - h.mean()) ** 2)))
    if h_rms < 1e-12:
        return float("nan")
    return float(np.sqrt(np.mean(err**2)) / h_rms)


@dataclass(frozen=True)
class Violations:
    """Limit violations of a position series against a box of limits.

    Attributes:
        steps: Samples with at least one component over its limit (by more than ``tol``).
        max_excess: Largest excess over all components and samples, as a fraction of the
            limit's range ``upper - lower`` [-]; 0 when nothing is violated.
        time_over: ``steps * dt`` [s].
        per_column_steps: Samples over the limit, per component, shape ``(n,)``.
        per_column_excess: Largest excess per component in the limit's own units, ``(n,)``.
    """

    steps: int
    max_excess: float
    time_over: float
    per_column_steps: np.ndarray
    per_column_excess: np.ndarray


def limit_violations(
    values: object,
    lower: object,
    upper: object,
    dt: float,
    tol: float = VIOLATION_TOLERANCE,
) -> Violations:
    """Count the samples of ``values`` ``(N, n)`` outside ``[lower, upper]`` ``(n,)``.

    Args:
        values: Position series, one row per sample [rad] or [m].
        lower: Lower limits ``(n,)``.
        upper: Upper limits ``(n,)``.
        dt: Sample period [s].
        tol: Excess below which a sample still counts as inside.

    Raises:
        InvalidInputError: Shapes do not match, or a lower limit exceeds its upper limit.
    """
    x = np.asarray(values, dtype=float)
    if x.ndim == 1:
        x = x[:, None]
    lo = np.broadcast_to(np.asarray(lower, dtype=float), (x.shape[1],))
    hi = np.broadcast_to(np.asarray(upper, dtype=float), (x.shape[1],))
    if np.any(lo > hi):
        raise InvalidInputError("lower", "a lower limit exceeds its upper limit")
    dt = as_scalar("dt", dt, positive=True)
    excess = np.maximum(np.maximum(lo - x, x - hi), 0.0)
    over = excess > tol
    span = np.where(hi > lo, hi - lo, 1.0)
    steps = int(np.count_nonzero(over.any(axis=1)))
    max_excess = float((excess * over / span).max()) if x.size else 0.0
    return Violations(
        steps=steps,
        max_excess=max_excess,
        time_over=steps * dt,
        per_column_steps=over.sum(axis=0),
        per_column_excess=(excess * over).max(axis=0) if x.size else np.zeros(x.shape[1]),
    )


def saturation_fraction(valve_command: object) -> float:
    """Fraction of samples [-] with any valve command at ``|u| >= 1`` (within 1e-9)."""
    u = np.asarray(valve_command, dtype=float)
    if u.ndim == 1:
        u = u[:, None]
    return float(np.mean(np.any(np.abs(u) >= 1.0 - 1e-9, axis=1)))


def latency_statistics(solve_times: object) -> tuple[float, float]:
    """Median and 99th percentile [us] of per-call solve times given in [s]."""
    s = np.asarray(solve_times, dtype=float)
    if s.size == 0:
        raise InvalidInputError("solve_times", "needs at least one sample")
    median, p99 = np.percentile(s, [50.0, 99.0])
    return float(median * 1e6), float(p99 * 1e6)
