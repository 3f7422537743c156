"""The condensed horizon QP: joint velocities over the horizon, linearised kinematics, limit rows.

Horizon and decision variables
    The horizon has ``N`` intervals of durations ``d_0 = dt`` (the control period, so the first
    planned step is the command) and ``d_1..d_{N-1}`` of about ``step`` [s] (move blocking of the
    100 Hz control rate). The decision variables are the joint velocities ``u_k`` (held over
    interval ``k``), scaled by the joint speed limits: ``u_k = V z_k``. Positions follow by exact
    integration, ``q_{k+1} = q_k + d_k u_k``, so every planned position is linear in ``z``:
    ``Q = 1 \\otimes q_0 + T V z`` (a dense condensed QP of ``3N`` variables).

Kinematics (real-time iteration)
    The tool point at node ``k`` is linearised about the previous plan, shifted to the current
    time (``\\bar q_k``): ``p_k \\approx f(\\bar q_k) + J(\\bar q_k)(q_k - \\bar q_k)`` with ``f``
    and ``J`` from the CasADi model (eq. 3.26-3.29).

Cost
    .. math::

        \\sum_{k=1}^{N} w_k \\lVert p_k - p^*_k \\rVert^2
        + \\rho \\sum_k \\lVert z_k \\rVert^2
        + \\sigma \\sum_k \\lVert z_k - z_{k-1} \\rVert^2
        + \\pi \\sum_{k=1}^{N} \\lVert (q_k - q_c) \\oslash s \\rVert^2,

    with ``w_N`` raised by the terminal weight, ``z_{-1}`` the last command, ``q_c`` and ``s`` the
    centre and span of the joint box (intersected with the stroke box). The tracking term is
    soft: when the hard limits forbid the target the task is relaxed, never the limits.

Hard constraints (the limit modules of :mod:`redundancy.limits`, at every interval ``k``,
evaluated for the interval length ``d_k``)
    * Position-level box limits (their velocity bounds depend on the step length: joint
      position, cylinder stroke) bound ``u_k`` by ``lo(q_k), hi(q_k)``, linearised about
      ``\bar q_k``: ``u_k \\le hi(\bar q_k) + \\partial hi/\\partial q\\,(q_k - \bar q_k)`` with
      ``q_k`` linear in ``z``. These bounds are affine in ``q``, so this is exact: the whole
      planned path stays inside the joint and stroke boxes. The sensitivity is one forward
      difference per node with every joint perturbed at once, exact because a box limit's bound
      on joint ``i`` depends on ``q_i`` only.
    * Velocity-level box limits (joint speed, valve flow) become simple bounds on ``z_k``,
      evaluated at ``\bar q_k``: exact on the commanded interval (``\bar q_0 = q_0``) and
      zero-order accurate along the rest of the plan.
    * General row limits (pump flow) give ``G(\bar q_k) u_k \\le h(\bar q_k)``: exact on the
      commanded interval.

    An exact presolve drops the rows no ``z`` inside the simple bounds can reach.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._validation import as_scalar
from ..arm import PlanarArm
from ..errors import InvalidInputError
from ..limits import BoxLimit, Limit
from .model import HorizonKinematics
from .workspace import INFINITY

__all__ = ["HorizonGrid", "HorizonQP", "MPCWeights", "QPData"]

_SENSITIVITY_STEP = 1e-6
"""Forward-difference step [rad or m] for the bound sensitivities of the box limits."""


@dataclass(frozen=True)
class HorizonGrid:
    """Interval durations of the horizon.

    Attributes:
        durations: ``(N,)`` interval lengths [s]; ``durations[0]`` is the control period.
    """

    durations: np.ndarray

    @classmethod
    def build(cls, dt: float, horizon: float, step: float) -> HorizonGrid:
        """A first interval of ``dt``, then equal intervals of at most ``step`` up to ``horizon``.

        Raises:
            InvalidInputError: Non-positive values, or ``horizon < dt``.
        """
        dt = as_scalar("dt", dt, positive=True)
        horizon = as_scalar("horizon", horizon, positive=True)
        step = as_scalar("step", step, positive=True)
        if horizon < dt:
            raise InvalidInputError("horizon", f"{horizon} s is shorter than the period {dt} s")
        rest = horizon - dt
        count = int(math.ceil(rest / step - 1e-9)) if rest > 1e-12 else 0
        durations = [dt] + ([rest / count] * count if count else [])
        return cls(np.array(durations))

    @property
    def intervals(self) -> int:
        """Number of intervals ``N``."""
        return int(self.durations.shape[0])

    @property
    def times(self) -> np.ndarray:
        """Node times ``(N + 1,)`` [s] from the start of the horizon (0 first)."""
        return np.concatenate([[0.0], np.cumsum(self.durations)])


@dataclass(frozen=True)
class MPCWeights:
    """Cost weights of the horizon QP (module docstring).

    Attributes:
        tracking: ``w`` per node [1/m^2].
        terminal: Added to the last node's tracking weight [1/m^2].
        effort: ``rho`` on the speed-limit-normalised joint velocities [-].
        smoothness: ``sigma`` on their changes between intervals [-].
        posture: ``pi`` on the span-normalised distance from the joint-box centre [-].
    """

    tracking: float = 1e6
    terminal: float = 1e6
    effort: float = 1e-3
    smoothness: float = 1e-2
    posture: float = 1e-3

    def __post_init__(self) -> None:
        as_scalar("tracking", self.tracking, positive=True)
        for name in ("terminal", "effort", "smoothness", "posture"):
            as_scalar(name, getattr(self, name), nonnegative=True)


class QPData(NamedTuple):
    """One horizon QP in the scaled velocities ``z`` (see :mod:`.workspace`)."""

    H: np.ndarray
    f: np.ndarray
    A: np.ndarray
    b: np.ndarray
    lb: np.ndarray
    ub: np.ndarray


class HorizonQP:
    """Builds the condensed horizon QP each tick from constant matrices made once.

    Args:
        arm: The arm (speed limits scale the variables; the CasADi model is built from it).
        limits: The hard limits (:func:`redundancy.limits.default_limits`).
        grid: The horizon grid.
        weights: Cost weights.
        centre: ``(n,)`` posture centre [rad, m].
        span: ``(n,)`` posture normalisation (box widths) [rad, m].
    """

    def __init__(
        self,
        arm: PlanarArm,
        limits: list[Limit],
        grid: HorizonGrid,
        weights: MPCWeights,
        centre: np.ndarray,
        span: np.ndarray,
    ) -> None:
        self.n = n = arm.n
        self.grid = grid
        self.N = N = grid.intervals
        self.weights = weights
        self.kinematics = HorizonKinematics(arm, N)
        d = grid.durations
        self._d = d.tolist()
        self.scale = np.tile(np.asarray(arm.velocity_limit, dtype=float), N)  # V, (nN,)
        eye = np.eye(n)
        # lower[r, j] = d_j for j <= r: node r + 1 collects intervals 0..r.
        lower = np.tril(np.tile(d, (N, 1)))
        self.T = np.kron(lower, eye)  # (nN, nN): Q[nodes 1..N] = q0 + T u
        strict = np.vstack([np.zeros((1, N)), lower[:-1]])
        self.TV_lim = np.kron(strict, eye) * self.scale  # nodes 0..N-1 (limit rows), in z
        self.TV = self.T * self.scale
        self._L = lower
        w = np.full(N, weights.tracking)
        w[-1] += weights.terminal
        self._w2 = np.repeat(w, 2)
        # Constant cost: effort, smoothness, posture.
        nN = n * N
        D = np.eye(nN) - np.eye(nN, k=-n)
        self._posture_rows = self.TV / np.tile(span, N)[:, None]
        self._posture_target = np.tile(np.asarray(centre, float), N)
        self._span = np.tile(np.asarray(span, float), N)
        self.H0 = (
            weights.effort * np.eye(nN)
            + weights.smoothness * D.T @ D
            + weights.posture * self._posture_rows.T @ self._posture_rows
        )
        self._diagV = np.diag(self.scale)
        self._joint_node = np.repeat(np.arange(N), n)
        self._joint_index = np.tile(np.arange(n), N)
        self.fixed: list[BoxLimit] = []
        self.coupled: list[BoxLimit] = []
        self.general: list[Limit] = []
        self._constant: list[bool] = []
        for limit in limits:
            if not isinstance(limit, Limit):
                raise InvalidInputError("limits", f"{limit!r} is not a redundancy.limits.Limit")
            if limit.n != n:
                raise InvalidInputError("limits", f"{limit.name} is for {limit.n} joints, not {n}")
            if not isinstance(limit, BoxLimit):
                self.general.append(limit)
            elif _position_level(limit, arm, d[-1]):
                self.coupled.append(limit)
            else:
                self.fixed.append(limit)
                self._constant.append(_constant_bounds(limit, arm, d[-1]))
        self.names = tuple(lim.name for lim in self.coupled + self.general)
        self.fixed_names = tuple(lim.name for lim in self.fixed)
        # Filled by build(): for the residual and the active-limit report.
        self.M = np.zeros((2 * N, nN))
        self.c = np.zeros(2 * N)
        self.row_limit = np.zeros(0, dtype=int)
        self.row_node = np.zeros(0, dtype=int)
        self.row_index = np.zeros(0, dtype=int)
        self.bound_limit = np.zeros((2, nN), dtype=int)

    # ------------------------------------------------------------------ building
    def build(
        self,
        q0: np.ndarray,
        qbar: np.ndarray,
        targets: np.ndarray,
        z_prev: np.ndarray,
        presolve: bool = True,
    ) -> QPData:
        """The QP at measured ``q0`` (n,), linearised about ``qbar`` (N + 1, n).

        ``qbar[0]`` is ``q0``; ``targets`` (N, 2) are tracked at nodes 1..N; ``z_prev`` (n,) is
        the last scaled command. With ``presolve`` the rows that no ``z`` inside the simple
        bounds can reach are dropped (exact; the row count then varies between calls).
        """
        n, N = self.n, self.N
        points, jac = self.kinematics.evaluate(qbar[1:])
        JV = jac * self.scale[:n]
        M = (JV[:, :, None, :] * self._L[:, None, :, None]).reshape(2 * N, n * N)
        c = (points + np.einsum("kij,kj->ki", jac, q0 - qbar[1:]) - targets).ravel()
        MW = M.T * self._w2
        H = self.H0 + MW @ M
        f = MW @ c
        wt = self.weights
        if wt.posture:
            offset = (self._posture_target - np.tile(q0, N)) / self._span
            f -= wt.posture * (self._posture_rows.T @ offset)
        if wt.smoothness:
            f[:n] -= wt.smoothness * z_prev
        self.M, self.c = M, c
        lb, ub = self._simple_bounds(qbar)
        A, b = self._rows(q0, qbar, lb, ub, presolve)
        return QPData(H, f, A, b, lb, ub)

    def _box_values(self, lim: BoxLimit, lists: list[list[float]]) -> tuple[np.ndarray, np.ndarray]:
        """Bounds ``lo, hi`` ``(nN,)`` of a box limit at each node configuration in ``lists``."""
        lo: list[float] = []
        hi: list[float] = []
        d = self._d
        for r in range(self.N):
            a, b = lim._bounds(lists[r], d[r])
            lo += a
            hi += b
        return np.array(lo), np.array(hi)

    def _simple_bounds(self, qbar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nN = self.n * self.N
        if not self.fixed:
            self.bound_limit = np.full((2, nN), -1)
            return np.full(nN, -INFINITY), np.full(nN, INFINITY)
        lists = qbar[: self.N].tolist()
        los, his = [], []
        for lim, constant in zip(self.fixed, self._constant, strict=True):
            if constant:
                a, b = lim._bounds(lists[0], self._d[0])
                los.append(np.tile(a, self.N))
                his.append(np.tile(b, self.N))
            else:
                lo, hi = self._box_values(lim, lists)
                los.append(lo)
                his.append(hi)
        lo, hi = np.array(los), np.array(his)  # (L, nN)
        self.bound_limit = np.stack([lo.argmax(axis=0), hi.argmin(axis=0)])
        lb = np.maximum(lo.max(axis=0) / self.scale, -INFINITY)
        ub = np.minimum(hi.min(axis=0) / self.scale, INFINITY)
        return lb, np.maximum(ub, lb)

    def _rows(
        self, q0: np.ndarray, qbar: np.ndarray, lb: np.ndarray, ub: np.ndarray, presolve: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        n, N = self.n, self.N
        nN = n * N
        lin = qbar[:N]
        lists = lin.tolist()
        shifted = (lin + _SENSITIVITY_STEP).tolist()
        dq = (q0 - lin).ravel()
        mid = 0.5 * (ub + lb)
        half = 0.5 * (ub - lb)
        blocks_A, blocks_b, names, nodes, index = [], [], [], [], []

        def add(
            A: np.ndarray, b: np.ndarray, limit: int, node: np.ndarray, idx: np.ndarray
        ) -> None:
            # Exact presolve: keep only the rows some z inside the simple bounds can reach.
            if presolve:
                reach = np.abs(A) @ half + A @ mid
                keep = b < reach + 1e-9 * (1.0 + np.abs(b))
            else:
                keep = np.ones(b.shape[0], dtype=bool)
            if keep.any():
                blocks_A.append(A[keep])
                blocks_b.append(b[keep])
                names.append(np.full(int(keep.sum()), limit))
                nodes.append(node[keep])
                index.append(idx[keep])

        for li, lim in enumerate(self.coupled):
            lo, hi = self._box_values(lim, lists)
            lo2, hi2 = self._box_values(lim, shifted)
            with np.errstate(invalid="ignore"):
                s_lo = (lo2 - lo) / _SENSITIVITY_STEP
                s_hi = (hi2 - hi) / _SENSITIVITY_STEP
            ok_lo = np.isfinite(lo) & np.isfinite(s_lo)
            ok_hi = np.isfinite(hi) & np.isfinite(s_hi)
            s_lo = np.where(ok_lo, s_lo, 0.0)
            s_hi = np.where(ok_hi, s_hi, 0.0)
            lo = np.where(ok_lo, lo, -INFINITY)
            hi = np.where(ok_hi, hi, INFINITY)
            add(self._diagV - s_hi[:, None] * self.TV_lim, hi + s_hi * dq, li,
                self._joint_node, self._joint_index)
            add(s_lo[:, None] * self.TV_lim - self._diagV, -lo - s_lo * dq, li,
                self._joint_node, self._joint_index)
        offset = len(self.coupled)
        for gi, lim in enumerate(self.general):
            rows = [lim._rows(lin[r], self._d[r]) for r in range(N)]
            k = max(int(r.h.shape[0]) for r in rows)
            if any(int(r.h.shape[0]) != k for r in rows):
                rows = [_pad(r, k, n) for r in rows]
            G = np.array([r.G for r in rows]) * self.scale[:n]  # (N, k, n)
            h = np.minimum(np.concatenate([r.h for r in rows]), INFINITY)
            A = np.zeros((N * k, nN))
            row_id = np.arange(N * k)
            A[row_id[:, None], (row_id // k * n)[:, None] + np.arange(n)] = G.reshape(N * k, n)
            add(A, h, offset + gi, row_id // k, row_id % k)
        if not blocks_A:
            self.row_limit = self.row_node = self.row_index = np.zeros(0, dtype=int)
            return np.zeros((0, nN)), np.zeros(0)
        self.row_limit = np.concatenate(names)
        self.row_node = np.concatenate(nodes)
        self.row_index = np.concatenate(index)
        return np.ascontiguousarray(np.vstack(blocks_A)), np.concatenate(blocks_b)

    # ------------------------------------------------------------------ reading a solution
    def positions(self, q0: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Planned positions ``(N + 1, n)`` at the nodes, ``q0`` first."""
        nodes = q0 + (self.TV @ z).reshape(self.N, self.n)
        return np.vstack([q0, nodes])

    def tool_residual(self, z: np.ndarray) -> np.ndarray:
        """Linearised tool error ``p_k - p*_k`` ``(N, 2)`` [m] at nodes 1..N."""
        return (self.M @ z + self.c).reshape(self.N, 2)


def _pad(con: object, k: int, n: int) -> object:
    """Rows padded with inactive zero rows to ``k``."""
    m = con.h.shape[0]  # type: ignore[attr-defined]
    G = np.vstack([con.G, np.zeros((k - m, n))])  # type: ignore[attr-defined]
    h = np.concatenate([con.h, np.full(k - m, INFINITY)])  # type: ignore[attr-defined]
    return type(con)(G, h)


def _probes(arm: PlanarArm) -> list[list[float]]:
    lo, hi = np.asarray(arm.lower, float), np.asarray(arm.upper, float)
    return [(lo + f * (hi - lo)).tolist() for f in (0.2, 0.5, 0.8, 0.02, 0.98, -0.05, 1.05)]


def _position_level(limit: BoxLimit, arm: PlanarArm, dt: float) -> bool:
    """Whether a box limit bounds the position reached after a step, not the velocity.

    Such a limit's velocity bounds depend on the step length.
    """
    return any(limit._bounds(p, dt) != limit._bounds(p, 2.0 * dt) for p in _probes(arm))


def _constant_bounds(limit: BoxLimit, arm: PlanarArm, dt: float) -> bool:
    """Whether a box limit's bounds are the same at several configurations inside the box."""
    probes = _probes(arm)
    first = limit._bounds(probes[0], dt)
    return all(limit._bounds(p, dt) == first for p in probes[1:])
