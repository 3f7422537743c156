r"""The condensed horizon QP: joint velocities over the horizon, linearised kinematics, limit rows.

Horizon and decision variables
    The horizon has ``N`` intervals of durations ``d_0 = dt`` (the control period, so the first
    planned step is the command) and ``d_1..d_{N-1}`` of about ``step`` [s] (move blocking of the
    100 Hz control rate). The decision variables are the joint velocities ``u_k`` (held over
    interval ``k``), scaled by the joint speed limits: ``u_k = V z_k``. Positions follow by exact
    integration, ``q_{k+1} = q_k + d_k u_k``, so every planned position is linear in ``z``:
    ``Q = 1 \otimes q_0 + T V z`` (a dense condensed QP of ``3N`` variables).

Kinematics (real-time iteration)
    The tool point at node ``k`` is linearised about the previous plan, shifted to the current
    time (``\bar q_k``): ``p_k \approx f(\bar q_k) + J(\bar q_k)(q_k - \bar q_k)`` with ``f``
    and ``J`` from the CasADi model (eq. 3.26-3.29).

Cost
    .. math::

        \sum_{k=1}^{N} w_k \lVert p_k - p^*_k \rVert^2
        + \rho \sum_k \lVert z_k \rVert^2
        + \sigma \sum_k \lVert z_k - z_{k-1} \rVert^2
        + \pi \sum_{k=1}^{N} \lVert (q_k - q_c) \oslash s \rVert^2,

    with ``w_N`` raised by the terminal weight, ``z_{-1}`` the last command, ``q_c`` and ``s`` the
    centre and span of the joint box (intersected with the stroke box). The tracking term is
    soft: when the hard limits forbid the target the task is relaxed, never the limits.

Hard constraints (the limits of :mod:`redundancy.limits` at every interval ``k``, for its ``d_k``)
    * Position-level box limits (their velocity bounds depend on the step length: joint
      position, cylinder stroke) bound ``u_k`` by ``lo(q_k), hi(q_k)``, linearised about
      ``\bar q_k``: ``u_k \le hi(\bar q_k) + \partial hi/\partial q\,(q_k - \bar q_k)`` with
      ``q_k`` linear in ``z``. These bounds are affine in ``q``, so this is exact: the whole
      planned path stays inside the joint and stroke boxes. The sensitivity is one forward
      difference per node with every joint perturbed at once, exact because a box limit's bound
      on joint ``i`` depends on ``q_i`` only.
    * Velocity-level box limits (joint speed, valve flow) become simple bounds on ``z_k``,
      evaluated at ``\bar q_k``: exact on the commanded interval (``\bar q_0 = q_0``) and
      zero-order accurate along the rest of the plan.
    * General row limits (pump flow) give ``G(\bar q_k) u_k \le h(\bar q_k)``: exact on the
      commanded interval.

    An exact presolve drops the rows no ``z`` inside the simple bounds can reach.

    Each limit is evaluated for all nodes at once (:meth:`~redundancy.limits.Limit.rows`,
    :meth:`~redundancy.limits.BoxLimit.bounds` are batched; for the position-level limits the
    nodes and their perturbed copies in one call), with the cylinder levers of every node
    computed once per build and shared by the limits (:class:`~redundancy.limits.Configuration`).
    Whether a box limit is position-level is what it declares (:attr:`Limit.level`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._validation import as_scalar
from ..actuators import CylinderSet
from ..arm import PlanarArm
from ..errors import InvalidInputError
from ..limits import POSITION, BoxLimit, Configuration, Limit
from .model import HorizonKinematics

INFINITY = 1e20
"""Stand-in for an absent bound inside the horizon QP (the presolve needs finite reach)."""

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
        cylinders: The cylinders whose levers the flow limits use (``None`` without).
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
        cylinders: CylinderSet | None = None,
    ) -> None:
        self.n = n = arm.n
        self.cylinders = cylinders
        self.grid = grid
        self.N = N = grid.intervals
        self.weights = weights
        self.kinematics = HorizonKinematics(arm, N)
        d = grid.durations
        self._d = d.tolist()
        self._durations = d
        self._durations2 = np.concatenate([d, d])  # the nodes and their perturbed copies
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
        self._joint_node = np.repeat(np.arange(N), n)
        self._joint_index = np.tile(np.arange(n), N)
        self.bound_node = np.tile(self._joint_node, 2)
        """Horizon interval of each simple bound, lower bounds then upper bounds ``(2 n N,)``."""
        self.bound_index = np.tile(self._joint_index, 2)
        """Joint of each simple bound, lower bounds then upper bounds ``(2 n N,)``."""
        self.fixed: list[BoxLimit] = []
        self.coupled: list[BoxLimit] = []
        self.general: list[Limit] = []
        self._constant: list[bool] = []
        self._constant_cache: dict[int, tuple[tuple, np.ndarray, np.ndarray]] = {}
        for limit in limits:
            if not isinstance(limit, Limit):
                raise InvalidInputError("limits", f"{limit!r} is not a redundancy.limits.Limit")
            if limit.n != n:
                raise InvalidInputError("limits", f"{limit.name} is for {limit.n} joints, not {n}")
            if not isinstance(limit, BoxLimit):
                self.general.append(limit)
            elif limit.level == POSITION:
                self.coupled.append(limit)
            else:
                self.fixed.append(limit)
                self._constant.append(not limit.varies)
        self._side_sign = np.array([[1.0], [-1.0]])  # (2, 1): +1 upper, -1 lower
        self._minus_side_sign = -self._side_sign
        self._side_scale = self._side_sign * self.scale  # the diagonal of the coupled rows
        self._absent = np.array([[INFINITY], [-INFINITY]])  # upper, lower bound absent
        self._all_coupled = np.unravel_index(
            np.arange(2 * len(self.coupled) * nN), (len(self.coupled), 2, nN)
        )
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
            offset = ((self._posture_target.reshape(N, n) - q0) / self._span.reshape(N, n)).ravel()
            f -= wt.posture * (self._posture_rows.T @ offset)
        if wt.smoothness:
            f[:n] -= wt.smoothness * z_prev
        self.M, self.c = M, c
        lb, ub = self._simple_bounds(qbar)
        A, b = self._rows(q0, qbar, lb, ub, presolve)
        return QPData(H, f, A, b, lb, ub)

    def _simple_bounds(self, qbar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nN = self.n * self.N
        if not self.fixed:
            self.bound_limit = np.full((2, nN), -1)
            return np.full(nN, -INFINITY), np.full(nN, INFINITY)
        config = self._configuration(qbar[: self.N])
        los, his = [], []
        for i, (lim, constant) in enumerate(zip(self.fixed, self._constant, strict=True)):
            if constant:
                cached = self._constant_cache.get(i)
                if cached is None:
                    a, b = lim.bounds(Configuration(qbar[:1]), self._d[0])
                    cached = ((), np.tile(a[0], self.N), np.tile(b[0], self.N))
                    self._constant_cache[i] = cached
                los.append(cached[1])
                his.append(cached[2])
            else:
                a, b = lim.bounds(config, self._durations)
                los.append(a.ravel())
                his.append(b.ravel())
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
        mid = 0.5 * (ub + lb)
        half = 0.5 * (ub - lb)
        blocks_A, blocks_b, names, nodes, index = [], [], [], [], []
        if self.coupled:
            A, b, limit, position = self._coupled_rows(lin, q0, lb, ub, mid, half, presolve)
            if b.shape[0]:
                blocks_A.append(A)
                blocks_b.append(b)
                names.append(limit)
                nodes.append(self._joint_node[position])
                index.append(self._joint_index[position])
        offset = len(self.coupled)
        config = self._configuration(lin)
        for gi, lim in enumerate(self.general):
            G, h = lim.rows(config, self._durations)  # (N, k, n), (N, k)
            G = G * self.scale[:n]
            h = np.minimum(h, INFINITY)
            if presolve:
                # Row (r, j) touches node r's variables only: its reach within the bounds.
                reach = (np.abs(G) @ half.reshape(N, n, 1) + G @ mid.reshape(N, n, 1))[..., 0]
                keep = h < reach + 1e-9 * (1.0 + np.abs(h))
                node, row = np.nonzero(keep)
            else:
                k = h.shape[1]
                node, row = np.repeat(np.arange(N), k), np.tile(np.arange(k), N)
            m = node.shape[0]
            if m:
                A = np.zeros((m, nN))
                A[np.arange(m)[:, None], node[:, None] * n + np.arange(n)] = G[node, row]
                blocks_A.append(A)
                blocks_b.append(h[node, row])
                names.append(np.full(m, offset + gi))
                nodes.append(node)
                index.append(row)
        if not blocks_A:
            self.row_limit = self.row_node = self.row_index = np.zeros(0, dtype=int)
            return np.zeros((0, nN)), np.zeros(0)
        self.row_limit = np.concatenate(names)
        self.row_node = np.concatenate(nodes)
        self.row_index = np.concatenate(index)
        if len(blocks_A) == 1:
            return np.ascontiguousarray(blocks_A[0]), blocks_b[0]
        return np.vstack(blocks_A), np.concatenate(blocks_b)

    def _coupled_rows(
        self,
        lin: np.ndarray,
        q0: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
        mid: np.ndarray,
        half: np.ndarray,
        presolve: bool,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Rows of the position-level box limits, upper then lower side of each limit.

        Returns ``A``, ``b``, the limit index of each row and its variable position in ``z``.
        """
        nN = self.n * self.N
        L = len(self.coupled)
        # Every node and its perturbed copy in one batch call per limit.
        Q = np.concatenate([lin, lin + _SENSITIVITY_STEP])
        # (L, side, copy, nN) with side 0 = upper bound, 1 = lower bound.
        config = self._configuration(Q)
        values = np.array([lim.bounds(config, self._durations2)[::-1] for lim in self.coupled])
        values = values.reshape(L, 2, 2, nN)
        bound = values[:, :, 0]
        with np.errstate(invalid="ignore"):
            sens = (values[:, :, 1] - bound) / _SENSITIVITY_STEP
        ok = np.isfinite(bound) & np.isfinite(sens)
        sens = np.where(ok, sens, 0.0)
        bound = np.where(ok, bound, self._absent)
        # Upper rows: V e_p - s_hi TV_p <= hi + s_hi dq; lower: s_lo TV_p - V e_p <= -lo - s_lo dq.
        coef = self._minus_side_sign * sens  # multiplies the row TV_p
        b = self._side_sign * bound - coef * (q0 - lin).ravel()
        if presolve:
            # TV_p >= 0 with a zero at p, so sum |A| half + A mid is closed-form per row.
            th, tm = self.TV_lim @ half, self.TV_lim @ mid
            corner = self.scale * np.array((ub, -lb))
            reach = corner + np.abs(coef) * th + coef * tm
            keep = b < reach + 1e-9 * (1.0 + np.abs(b))
            limit, side, position = np.nonzero(keep)
        else:
            limit, side, position = self._all_coupled
        A = coef[limit, side, position][:, None] * self.TV_lim[position]
        A[np.arange(position.shape[0]), position] = self._side_scale[side, position]
        return A, b[limit, side, position], limit, position

    def _configuration(self, Q: np.ndarray) -> Configuration:
        """The nodes ``Q (B, n)`` with their cylinder levers, computed once for all limits."""
        levers = None if self.cylinders is None else self.cylinders.length_rates_batch(Q)
        return Configuration(Q, levers)

    # ------------------------------------------------------------------ reading a solution
    def positions(self, q0: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Planned positions ``(N + 1, n)`` at the nodes, ``q0`` first."""
        nodes = q0 + (self.TV @ z).reshape(self.N, self.n)
        return np.vstack([q0, nodes])

    def tool_residual(self, z: np.ndarray) -> np.ndarray:
        """Linearised tool error ``p_k - p*_k`` ``(N, 2)`` [m] at nodes 1..N."""
        return (self.M @ z + self.c).reshape(self.N, 2)
