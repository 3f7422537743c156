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
    * Limits that read the machine's signals of this period (``commanded``: the valve flow
      at the reported load, the command window, the pump budget with the servos' correction
      flow) hold on the commanded interval only, as bounds or rows on ``u_0``: their signals
      describe now, and at a later node they would hold the plan to this period's command.

    An exact presolve drops the rows no ``z`` inside the simple bounds can reach (on the
    hydraulic plant's limit set about two thirds of them). Each row keeps one key whichever
    rows are kept (:attr:`QPData.keys`), so the solver's warm start carries over between
    ticks whose presolves keep different rows.

    Each limit is evaluated for all nodes at once, with the cylinder levers of every node
    computed once per build and shared by the limits (:class:`~redundancy.limits.Configuration`):
    the compiled box limits in one kernel call (:func:`~redundancy.mpc.assembly.node_bounds`),
    the others through their batched ``bounds_at`` / ``rows_at``; for the position-level limits
    the nodes and their perturbed copies in one call. Whether a box limit is position-level is
    what it declares (:attr:`Limit.level`). The QP is then formed by the compiled kernels of
    :mod:`redundancy.mpc.assembly`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._validation import as_scalar
from ..actuators import CylinderSet, cylinder_levers_batch
from ..arm import PlanarArm
from ..errors import InvalidInputError
from ..limits import POSITION, BoxLimit, Configuration, Constraint, Limit
from ..limits.compiled import PackedLimits, row_capacity
from .assembly import (
    merge_bounds,
    node_bounds,
    node_rows,
    packed_node_rows,
    position_rows,
    tracking_cost,
)
from .model import HorizonKinematics
from .ticks import planned_positions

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
    """One horizon QP in the scaled velocities ``z``: ``A z <= b``, ``lb <= z <= ub``.

    ``keys`` (a presolved build's) names each row of ``A`` the same way in every build
    (:attr:`redundancy.backends.QPProblem.row_keys`), so a solver's warm start survives rows
    that the presolve drops or brings back; ``None`` when the row set is fixed.
    """

    H: np.ndarray
    f: np.ndarray
    A: np.ndarray
    b: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    keys: np.ndarray | None = None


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
        commanded: Limits imposed on the commanded interval only: those that read the
            machine's signals of this period (:attr:`Limit.observes`: the load pressure, the
            last command, the servo error), which hold for the command sent now and say
            nothing of the later nodes. Box limits bound ``u_0``, row limits give rows on it.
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
        commanded: list[Limit] | None = None,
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
        # The posture's linear cost term -pi P^T ((q_c - q_0) / s), per node, is affine in q_0:
        # posture_map @ q_0 - posture_offset.
        gain = weights.posture * self._posture_rows.T / self._span  # (nN, nN)
        self._posture_map = np.ascontiguousarray(gain.reshape(nN, N, n).sum(axis=1))
        self._posture_offset = gain @ self._posture_target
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
        self.commanded_box: list[BoxLimit] = []
        self.commanded_rows: list[Limit] = []
        for limit in commanded or []:
            _check_limit("commanded", limit, n)
            if isinstance(limit, BoxLimit):
                self.commanded_box.append(limit)
            else:
                self.commanded_rows.append(limit)
        for limit in limits:
            _check_limit("limits", limit, n)
            if not isinstance(limit, BoxLimit):
                self.general.append(limit)
            elif limit.level == POSITION:
                self.coupled.append(limit)
            else:
                self.fixed.append(limit)
                self._constant.append(not limit.varies)
        levers = cylinders is not None
        self._varying = [i for i, constant in enumerate(self._constant) if not constant]
        # which rows of the box bounds they fill: a slice when they are adjacent (no copy)
        first, last = (self._varying[0], self._varying[-1] + 1) if self._varying else (0, 0)
        self._varying_rows: slice | list[int] = (
            slice(first, last) if list(range(first, last)) == self._varying else self._varying
        )
        self._bound_buffers: tuple[np.ndarray, np.ndarray] | None = None
        self._fixed_group = _BoxGroup([self.fixed[i] for i in self._varying], levers)
        self._coupled_group = _BoxGroup(self.coupled, levers)
        self._commanded_group = _BoxGroup(self.commanded_box, levers)
        self._general_group = _RowGroup(self.general, levers)
        self._commanded_row_group = _RowGroup(self.commanded_rows, levers)
        self.names = tuple(lim.name for lim in self.coupled + self.general + self.commanded_rows)
        """Names of the row limits, in the order of :attr:`row_limit`."""
        self.fixed_names = tuple(lim.name for lim in self.fixed + self.commanded_box)
        """Names of the limits that set simple bounds, in the order of :attr:`bound_limit`."""
        # Filled by build(): for the residual and the active-limit report.
        self.M = np.zeros((2 * N, nN))
        self.c = np.zeros(2 * N)
        self.row_limit = np.zeros(0, dtype=int)
        self.row_node = np.zeros(0, dtype=int)
        self.row_index = np.zeros(0, dtype=int)
        self.row_key = np.zeros(0, dtype=np.int64)
        self.key_count = 0
        """Keys the rows of the limits can take (:attr:`QPData.keys` are below it)."""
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
        nN = n * N
        points, jac = self.kinematics.evaluate(qbar[1:])
        H, f = np.empty((nN, nN)), np.empty(nN)
        M, c = np.empty((2 * N, nN)), np.empty(2 * N)
        tracking_cost(
            points, jac, q0, qbar, targets, self.scale, self._L, self._w2, self.H0,
            self._posture_map, self._posture_offset, self.weights.smoothness, z_prev, H, f, M, c,
        )
        self.M, self.c = M, c
        nodes = self._node_configurations(qbar[:N])
        lb, ub = self._simple_bounds(qbar, nodes)
        A, b = self._rows(q0, qbar, lb, ub, presolve, nodes)
        return QPData(H, f, A, b, lb, ub, self.row_key if presolve else None)

    def _node_configurations(self, lin: np.ndarray) -> tuple[Configuration, Configuration]:
        """The nodes ``lin (N, n)``, and they followed by their perturbed copies, with levers.

        The levers are computed once, for both (the position-level limits' sensitivities
        need the perturbed copies; every other limit the nodes alone).
        """
        Q = np.concatenate([lin, lin + _SENSITIVITY_STEP])
        both = self._configuration(Q)
        levers = None if both.levers is None else both.levers[: self.N]
        return Configuration(Q[: self.N], levers), both

    def _simple_bounds(
        self, qbar: np.ndarray, nodes: tuple[Configuration, Configuration] | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        nN, n = self.n * self.N, self.n
        count = len(self.fixed) + len(self.commanded_box)
        if not count:
            self.bound_limit = np.full((2, nN), -1)
            return np.full(nN, -INFINITY), np.full(nN, INFINITY)
        config = (nodes or self._node_configurations(qbar[: self.N]))[0]
        lo, hi = self._bound_rows(qbar)
        if self._varying:
            values = self._fixed_group.values(config, self._durations)  # (L, 2, N, n)
            hi[self._varying_rows] = values[:, 0].reshape(-1, nN)
            lo[self._varying_rows] = values[:, 1].reshape(-1, nN)
        if self.commanded_box:
            first = len(self.fixed)
            values = self._commanded_group.values(_first(config), self._durations[:1])
            hi[first:, :n] = values[:, 0, 0]
            lo[first:, :n] = values[:, 1, 0]
        lb, ub = np.empty(nN), np.empty(nN)
        self.bound_limit = np.empty((2, nN), dtype=np.int64)
        merge_bounds(lo, hi, self.scale, INFINITY, lb, ub, self.bound_limit)
        return lb, ub

    def _bound_rows(self, qbar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The box limits' lower and upper bounds ``(L, nN)`` that :meth:`_simple_bounds` merges.

        Kept from build to build: the rows of the constant limits are filled once (at the
        first build's configuration, the first interval's duration, for every node), and
        the commanded limits' later intervals once as unbounded; each build overwrites the
        rest.
        """
        if self._bound_buffers is None:
            nN, count = self.n * self.N, len(self.fixed) + len(self.commanded_box)
            lo, hi = np.full((count, nN), -np.inf), np.full((count, nN), np.inf)
            for i, constant in enumerate(self._constant):
                if constant:
                    a, b = self.fixed[i].bounds(Configuration(qbar[:1]), self._d[0])
                    lo[i], hi[i] = np.tile(a[0], self.N), np.tile(b[0], self.N)
            self._bound_buffers = (lo, hi)
        return self._bound_buffers

    def _rows(
        self,
        q0: np.ndarray,
        qbar: np.ndarray,
        lb: np.ndarray,
        ub: np.ndarray,
        presolve: bool,
        nodes: tuple[Configuration, Configuration] | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        n, N = self.n, self.N
        nN = n * N
        lin = qbar[:N]
        config, perturbed = nodes or self._node_configurations(lin)
        groups = (
            (self._general_group, config, self._durations),  # every node
            (self._commanded_row_group, _first(config), self._durations[:1]),  # node 0 only
        )
        evaluated = [group.evaluated(at, steps) for group, at, steps in groups]
        total = 2 * len(self.coupled) * nN + sum(
            group.capacity(at, rows) for (group, at, _), rows in zip(groups, evaluated, strict=True)
        )
        A, b = np.empty((total, nN)), np.empty(total)
        limit, node, index, key = (np.empty(total, dtype=np.int64) for _ in range(4))
        m = 0
        if self.coupled:
            # (L, side, copy, nN) with side 0 = upper bound, 1 = lower bound.
            values = self._coupled_group.values(perturbed, self._durations2)
            values = values.reshape(len(self.coupled), 2, 2, nN)
            m = position_rows(
                values, q0, lin, self.TV_lim, self.scale, lb, ub, _SENSITIVITY_STEP, INFINITY,
                presolve, A, b, limit, node, index, key,
            )
        label = len(self.coupled)
        key_start = 2 * len(self.coupled) * nN
        for (group, at, steps), rows in zip(groups, evaluated, strict=True):
            if group.packed is not None:
                packed = group.packed
                m, key_start = packed_node_rows(
                    packed.kinds, packed.offsets, packed.params, at.q, _kernel_levers(at), steps,
                    self.scale, lb, ub, INFINITY, presolve, m, key_start, label, A, b, limit,
                    node, index, key,
                )
            else:
                for gi, (G, h) in enumerate(rows):
                    end = node_rows(
                        G, h, self.scale, lb, ub, INFINITY, presolve, m, key_start, A, b, node,
                        index, key,
                    )
                    limit[m:end] = label + gi
                    key_start += h.size
                    m = end
            label += len(group.limits)
        self.row_limit, self.row_node, self.row_index = limit[:m], node[:m], index[:m]
        self.row_key = key[:m]
        self.key_count = key_start
        return A[:m], b[:m]

    def _configuration(self, Q: np.ndarray) -> Configuration:
        """The nodes ``Q (B, n)`` with their cylinder levers, computed once for all limits."""
        if self.cylinders is None:
            return Configuration(Q)
        return Configuration(Q, cylinder_levers_batch(self.cylinders.geometry, Q))

    @property
    def sets_bounds(self) -> bool:
        """Whether a limit sets simple bounds (:attr:`fixed` or :attr:`commanded_box`)."""
        return bool(self.fixed or self.commanded_box)

    # ------------------------------------------------------------------ reading a solution
    def entry_labels(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Limit, node and index of the last build's rows, then of its simple bounds.

        The limit is an index into :attr:`names` followed by :attr:`fixed_names`; the simple
        bounds (lower, then upper) are included when a limit sets them (:attr:`sets_bounds`).
        """
        return self.deferred_labels()()

    def deferred_labels(self) -> Callable[[], tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """:meth:`entry_labels` of the last build, formed when called (after later builds too)."""
        limit, node, index = self.row_limit, self.row_node, self.row_index
        if not self.sets_bounds:
            return lambda: (limit, node, index)
        bound_limit, offset = self.bound_limit, len(self.names)

        def labels() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return (
                np.concatenate([limit, bound_limit.ravel() + offset]),
                np.concatenate([node, self.bound_node]),
                np.concatenate([index, self.bound_index]),
            )

        return labels

    def positions(self, q0: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Planned positions ``(N + 1, n)`` at the nodes, ``q0`` first."""
        return planned_positions(q0, self.TV, z)

    def tool_residual(self, z: np.ndarray) -> np.ndarray:
        """Linearised tool error ``p_k - p*_k`` ``(N, 2)`` [m] at nodes 1..N."""
        return (self.M @ z + self.c).reshape(self.N, 2)


def _check_limit(name: str, limit: object, n: int) -> None:
    if not isinstance(limit, Limit):
        raise InvalidInputError(name, f"{limit!r} is not a redundancy.limits.Limit")
    if limit.n != n:
        raise InvalidInputError(name, f"{limit.name} is for {limit.n} joints, not {n}")


def _first(config: Configuration) -> Configuration:
    """The commanded interval's configuration (node 0, the measured joints) of ``config``."""
    return Configuration(config.q[:1], None if config.levers is None else config.levers[:1])


def _bounds(
    limit: BoxLimit, config: Configuration, steps: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``limit``'s bounds at the horizon's nodes, which the horizon built and checked."""
    if limit.uses_levers and config.levers is None:
        return limit.bounds(config, steps)  # the limit fills in its own levers
    return limit.bounds_at(config, steps)


def _rows(limit: Limit, config: Configuration, steps: np.ndarray) -> Constraint:
    """``limit``'s rows at the horizon's nodes (:func:`_bounds`)."""
    if limit.uses_levers and config.levers is None:
        return limit.rows(config, steps)
    return limit.rows_at(config, steps)


def _kernel_levers(config: Configuration) -> np.ndarray:
    """The levers the packed kernels read at ``config`` (ones when the horizon has none)."""
    return config.levers if config.levers is not None else np.ones_like(config.q)


class _RowGroup:
    """Row limits written as horizon rows together.

    When all are compiled (:attr:`Limit.kind` >= 0, with the horizon's levers when they use
    levers) one kernel call evaluates and writes them
    (:func:`~.assembly.packed_node_rows`, their parameters refreshed for those that observe
    the plant); otherwise each is evaluated through its ``rows_at`` and written by
    :func:`~.assembly.node_rows`.
    """

    def __init__(self, limits: list[Limit], levers: bool) -> None:
        self.limits = limits
        compiled = all(lim.kind >= 0 and (levers or not lim.uses_levers) for lim in limits)
        self.packed = PackedLimits(limits) if limits and compiled else None

    def evaluated(
        self, config: Configuration, steps: np.ndarray
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """Each limit's rows ``(G (B, k, n), h (B, k))`` at ``config``.

        A packed group returns none (its kernel evaluates them) and refreshes its parameters.
        """
        if self.packed is not None:
            self.packed.refresh()
            return []
        out = []
        for lim in self.limits:
            G, h = _rows(lim, config, steps)
            out.append((np.ascontiguousarray(G, dtype=float), np.asarray(h, dtype=float)))
        return out

    def capacity(self, config: Configuration, rows: list[tuple[np.ndarray, np.ndarray]]) -> int:
        """Rows the group writes at ``config`` at most (``rows``: what :meth:`evaluated` gave)."""
        if self.packed is None:
            return sum(h.size for _, h in rows)
        packed = self.packed
        per_node = row_capacity(packed.kinds, packed.offsets, packed.params, config.q.shape[1])
        return per_node * config.q.shape[0]


class _BoxGroup:
    """Box limits evaluated together at a batch of nodes (values: upper, lower).

    The compiled ones (:attr:`Limit.kind` >= 0, with the horizon's levers when they use
    levers) go through one kernel call (:func:`~.assembly.node_bounds`), their parameters
    refreshed for those that observe the plant; the others through their methods.
    """

    def __init__(self, limits: list[BoxLimit], levers: bool) -> None:
        self.limits = limits
        self.compiled = [
            i for i, lim in enumerate(limits) if lim.kind >= 0 and (levers or not lim.uses_levers)
        ]
        self.python = [i for i in range(len(limits)) if i not in self.compiled]
        self.packed = PackedLimits([limits[i] for i in self.compiled])

    def values(self, config: Configuration, steps: np.ndarray) -> np.ndarray:
        """``(L, 2, B, n)``: each limit's upper (``[l, 0]``) and lower bounds at ``config``."""
        B, n = config.q.shape
        out = np.empty((len(self.limits), 2, B, n))
        if self.compiled:
            packed = self.packed
            packed.refresh()
            levers = _kernel_levers(config)
            target = out if not self.python else np.empty((len(self.compiled), 2, B, n))
            node_bounds(
                packed.kinds, packed.offsets, packed.params, config.q, levers, steps, target
            )
            if self.python:
                out[self.compiled] = target
        for i in self.python:
            lower, upper = _bounds(self.limits[i], config, steps)
            out[i, 0], out[i, 1] = upper, lower
        return out
