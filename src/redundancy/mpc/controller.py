"""The MPC controller: a horizon QP re-solved every control tick (real-time iteration).

Each call of :meth:`MPCController.command`:

1. maps the preview (arm-frame targets at ``t + dt, ..., t + H dt``, built by the episode runner
   from the predicted, held or true base motion) onto the horizon nodes by linear interpolation,
   holding the last preview sample beyond its end (without a preview the current target is held),
   and shapes the measured tool error to decay as ``exp(-K tau)`` along the horizon;
2. shifts the previous plan to the current time, offsets it to start at the measured joints and
   uses it as the linearisation trajectory (a cold start linearises about the measured joints and
   iterates ``cold_iterations`` times, sequential QP);
3. builds the condensed QP (:class:`~redundancy.mpc.formulation.HorizonQP`, presolved, its
   rows keyed) and solves it in the persistent warm-started workspace of the shared solver
   layer (:mod:`redundancy.backends`), which carries the warm start over by the rows' keys;
4. commands the first planned interval: ``qdot = u_0`` and ``q_ref = q + u_0 dt``.

Status (the resolvers' :class:`~redundancy.resolvers.Status`): ``FAILED`` when the QP fails
(the command is then zero velocity and ``q_ref = q``, and the next call starts cold);
``TASK_RELAXED`` when the planned tool point at ``t + dt`` misses its target by more than
``task_tolerance``; ``LIMITED`` when the target is met with a hard limit active on the first
interval; ``MET`` otherwise.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .._validation import as_scalar, as_vector, check_choice, check_options
from ..actuators import CylinderSet
from ..arm import PlanarArm
from ..backends import QPProblem, SolveLimits, make_workspace
from ..controller import Command, Controller, Observation
from ..errors import InvalidInputError
from ..limits import Limit, default_limits
from ..resolvers import Status
from .assembly import absent_as_infinite, commanded_at_bound
from .formulation import INFINITY, HorizonGrid, HorizonQP, MPCWeights, QPData
from .ticks import node_targets, shifted_plan

__all__ = ["MPCController", "MPCPlan", "PlanActivity", "PlanMargins", "VARIANTS", "make_mpc"]

VARIANTS: dict[str, str] = {
    "mpc": "preview from the heave predictor (redundancy.estimation.HeavePredictor)",
    "mpc-nopred": "no prediction: the base is assumed to stay at its estimated pose",
    "mpc-oracle": "oracle preview: the true future base motion",
    "mpc-servo": "heave-predictor preview, the joint servos in the horizon model "
    "(redundancy.mpc.servo)",
}
"""The MPC variants of the comparison and where the episode runner takes their preview from.
The controller is the same for the first three; only the preview it is given differs.
``"mpc-servo"`` is :class:`redundancy.mpc.servo.ServoMPCController` (it needs the servo model)."""

PREVIEW_OF: dict[str, str] = {
    "mpc": "mpc", "mpc-nopred": "mpc-nopred", "mpc-oracle": "mpc-oracle", "mpc-servo": "mpc"
}
"""The base preview (:data:`redundancy.episode.preview.PREVIEW_SOURCES`) each variant uses."""

OPTIONS: tuple[str, ...] = (
    "active_tolerance",
    "cold_iterations",
    "commanded_limits",
    "effort",
    "feedback_gain",
    "iterations",
    "limits",
    "solve_limits",
    "posture",
    "smoothness",
    "step",
    "task_tolerance",
    "terminal",
    "tracking",
    "warm_start",
)
"""Keyword options of :class:`MPCController` besides the ones :func:`make_mpc` names."""

SERVO_OPTIONS: tuple[str, ...] = (
    "accel_noise", "dynamics", "lower", "strict_window", "subsamples", "upper"
)
"""Further options of the ``"mpc-servo"`` variant
(:class:`redundancy.mpc.servo.ServoMPCController`)."""


@dataclass(frozen=True)
class PlanActivity:
    """A hard-limit row at its bound in the plan.

    Attributes:
        name: The limit's name.
        node: Horizon interval ``k`` (0 is the commanded one).
        index: Joint index (box limits) or row index (row limits).
        margin: ``h - g^T u`` >= 0 in the row's unit (scaled velocity for the simple bounds).
    """

    name: str
    node: int
    index: int
    margin: float


@dataclass(frozen=True)
class MPCPlan:
    """The last solved plan.

    Attributes:
        t: Time of the plan's start [s].
        times: ``(N + 1,)`` absolute node times [s].
        q: ``(N + 1, n)`` planned joint positions, the measured joints first.
        qdot: ``(N, n)`` planned joint velocities per interval.
        tool: ``(N, 2)`` planned tool points at nodes 1..N (from the forward kinematics) [m].
        target: ``(N, 2)`` targets at nodes 1..N [m].
        iterations: QP solver iterations of this tick (summed over the SQP iterations).
        status: The command's status.
        margins: The plan's :class:`PlanMargins`: which limit rows are at their bound; read
            them through :attr:`activity` or :attr:`active`.
        reference: ``(N + 1, n)`` planned position references (the machine-aware variant,
            whose :attr:`q` are the predicted actual positions), or ``None``.
    """

    t: float
    times: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tool: np.ndarray
    target: np.ndarray
    iterations: int
    status: Status
    margins: PlanMargins
    reference: np.ndarray | None = None

    @property
    def activity(self) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
        """``(names, nodes, indices, margins)`` of the limit rows at their bound."""
        return self.margins.activity

    @property
    def active(self) -> tuple[PlanActivity, ...]:
        """Limit rows at their bound anywhere in the plan."""
        names, nodes, index, margin = self.activity
        return tuple(
            PlanActivity(name, int(k), int(i), float(m))
            for name, k, i, m in zip(names, nodes, index, margin, strict=True)
        )


class PlanMargins:
    """The margins of a plan's hard-limit rows and simple bounds, named on demand.

    A control tick needs only whether a limit is at its bound on the commanded interval
    (:attr:`commanded_active`); the margins of every entry, and the names, nodes and indices
    of the active ones, are formed when asked for (:attr:`activity`), from the labels the
    horizon gave its rows (:meth:`of_plan` defers all of it).

    Args:
        margin: ``(m,)`` margins ``b - A z`` of the rows, then ``z - lb`` and ``ub - z`` of the
            simple bounds that a limit sets.
        labels: ``(m,)`` limit of each entry, an index into ``names``.
        nodes: ``(m,)`` horizon interval of each entry.
        indices: ``(m,)`` joint (box limits) or row index (row limits) of each entry.
        names: The limits' names.
        tolerance: Margin at or below which an entry counts as active.
    """

    def __init__(
        self,
        margin: np.ndarray,
        labels: np.ndarray,
        nodes: np.ndarray,
        indices: np.ndarray,
        names: tuple[str, ...],
        tolerance: float,
    ) -> None:
        self._names, self._tolerance = names, tolerance
        self._commanded: bool | None = None
        self._deferred: Callable[[], tuple[np.ndarray, ...]] | None = lambda: (
            margin, labels, nodes, indices
        )

    @classmethod
    def of_plan(
        cls,
        qp: HorizonQP,
        data: QPData,
        z: np.ndarray,
        tolerance: float,
    ) -> PlanMargins:
        """The margins of the solution ``z`` of the horizon QP ``data`` that ``qp`` built last.

        Only :attr:`commanded_active` is computed now (in one compiled pass over the rows and
        bounds of the commanded interval); the rest when :attr:`activity` is read.
        """
        bounds = qp.sets_bounds
        labels = qp.deferred_labels()

        def margins() -> tuple[np.ndarray, ...]:
            rows = data.b - data.A @ z
            margin = np.concatenate([rows, z - data.lb, data.ub - z]) if bounds else rows
            return (margin, *labels())

        plan = cls.__new__(cls)
        plan._names, plan._tolerance, plan._deferred = qp.names + qp.fixed_names, tolerance, margins
        plan._commanded = bool(commanded_at_bound(
            data.A, data.b, data.lb, data.ub, z, qp.row_node, qp.n, bounds, tolerance
        ))
        return plan

    def _formed(self) -> None:
        """Form the margins and labels (once; :meth:`of_plan` and ``__init__`` defer them)."""
        if self._deferred is not None:
            self._margin, self._labels, self._nodes, self._indices = self._deferred()
            self._entries = np.flatnonzero(self._margin <= self._tolerance)
            self._deferred = None

    @property
    def commanded_active(self) -> bool:
        """Whether a limit is at its bound on the commanded interval (node 0)."""
        if self._commanded is None:
            self._formed()
            self._commanded = bool(np.any(self._nodes[self._entries] == 0))
        return self._commanded

    @property
    def activity(self) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
        """``(names, nodes, indices, margins)`` of the active entries (margins clipped at 0)."""
        self._formed()
        entries = self._entries
        names = tuple(self._names[i] for i in self._labels[entries].tolist())
        return (
            names,
            self._nodes[entries],
            self._indices[entries],
            np.maximum(self._margin[entries], 0.0),
        )


class MPCController(Controller):
    """Model predictive control of the tool point over a horizon, with hard joint limits.

    Args:
        arm: The arm.
        cylinders: Its cylinders; adds the stroke, valve-flow and pump-flow limits to the
            defaults and the stroke box to the posture centre.
        variant: One of :data:`VARIANTS`; becomes :attr:`name`.
        horizon: Horizon length [s].
        dt: Control period [s]; the first horizon interval. Calls with another ``obs.dt``
            rebuild the horizon for it.
        step: Longest later interval [s] (move blocking of the control rate).
        backend: A name from :func:`redundancy.backends.available_backends` (the shared solver
            layer; DAQP by default).
        solve_limits: Iteration cap and time budget of each horizon solve
            (:class:`redundancy.backends.SolveLimits`).
        limits: Hard limits at every horizon interval; default
            :func:`redundancy.limits.default_limits`.
        commanded_limits: Hard limits on the commanded interval only: those that read the
            machine's signals (:attr:`Limit.observes`), which each call passes them from
            ``obs.signals`` (:class:`~redundancy.mpc.formulation.HorizonQP`).
        tracking, terminal, effort, smoothness, posture: Cost weights
            (:class:`~redundancy.mpc.formulation.MPCWeights`).
        task_tolerance: Tool error [m] at ``t + dt`` above which the task counts as relaxed.
        feedback_gain: ``K`` [1/s]: the measured tool error ``e_0`` is to decay as
            ``e_0 exp(-K tau)`` along the horizon (the nodes track ``p*_k + e_0 exp(-K tau_k)``),
            instead of being removed in one period, which a plant with lag turns into
            oscillation.
        iterations: SQP iterations per warm tick (1: real-time iteration).
        cold_iterations: SQP iterations of a cold start.
        warm_start: Warm-start the QP workspace and the linearisation from the last solve.
        active_tolerance: Margin below which a limit row counts as active.

    Attributes:
        horizon: Preview samples wanted (``ceil(horizon / dt)``), as :class:`Controller` asks.
        horizon_time: Horizon length [s].
        plan: The last :class:`MPCPlan` (None before the first call or after a failure).
    """

    def __init__(
        self,
        arm: PlanarArm,
        cylinders: CylinderSet | None = None,
        *,
        variant: str = "mpc",
        horizon: float = 1.0,
        dt: float = 0.01,
        step: float = 0.1,
        backend: str = "daqp",
        limits: list[Limit] | None = None,
        commanded_limits: list[Limit] | None = None,
        tracking: float = MPCWeights.tracking,
        terminal: float = MPCWeights.terminal,
        effort: float = MPCWeights.effort,
        smoothness: float = MPCWeights.smoothness,
        posture: float = MPCWeights.posture,
        task_tolerance: float = 1e-4,
        feedback_gain: float = 20.0,
        iterations: int = 1,
        cold_iterations: int = 3,
        warm_start: bool = True,
        active_tolerance: float = 1e-7,
        solve_limits: SolveLimits | None = None,
    ) -> None:
        if not isinstance(arm, PlanarArm):
            raise InvalidInputError("arm", f"expected a PlanarArm, got {type(arm).__name__}")
        self.arm = arm
        self.cylinders = cylinders
        self.name = check_choice("MPC variant", variant, VARIANTS)
        if variant == "mpc-servo" and not hasattr(self, "dynamics"):
            raise InvalidInputError(
                "variant", "'mpc-servo' needs the servo model: make_mpc(..., dynamics=...)"
            )
        self.variant = variant
        self.horizon_time = as_scalar("horizon", horizon, positive=True)
        self.step = as_scalar("step", step, positive=True)
        self.weights = MPCWeights(tracking, terminal, effort, smoothness, posture)
        self.task_tolerance = as_scalar("task_tolerance", task_tolerance, positive=True)
        self.feedback_gain = as_scalar("feedback_gain", feedback_gain, positive=True)
        self.active_tolerance = as_scalar("active_tolerance", active_tolerance, nonnegative=True)
        self.iterations = _count("iterations", iterations)
        self.cold_iterations = _count("cold_iterations", cold_iterations)
        self.warm_start = bool(warm_start)
        self.limits = list(limits) if limits is not None else default_limits(arm, cylinders)
        self.commanded_limits = list(commanded_limits or [])
        self.backend = backend
        self.workspace = make_workspace(backend, solve_limits)
        lo, hi = np.asarray(arm.lower, float), np.asarray(arm.upper, float)
        if cylinders is not None:
            lo = np.maximum(lo, cylinders.joint_lower)
            hi = np.minimum(hi, cylinders.joint_upper)
        self._centre = 0.5 * (lo + hi)
        self._span = np.maximum(hi - lo, 1e-6)
        self._configure(as_scalar("dt", dt, positive=True))
        self.reset(arm.middle)

    # ------------------------------------------------------------------ set-up
    def _configure(self, dt: float) -> None:
        if self.horizon_time < dt:
            raise InvalidInputError("horizon", f"{self.horizon_time} s is shorter than dt = {dt} s")
        self.dt = dt
        self.grid = HorizonGrid.build(dt, self.horizon_time, self.step)
        self.qp = HorizonQP(
            self.arm, self.limits, self.grid, self.weights, self._centre, self._span,
            self.cylinders, commanded=self.commanded_limits,
        )
        self.horizon = int(math.ceil(self.horizon_time / dt - 1e-9))
        self._node_times = self.grid.times
        self._decay = np.exp(-self.feedback_gain * self._node_times[1:])
        self._interp_cache: dict[int, np.ndarray] = {}
        self._shift_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.workspace.reset()
        self.plan: MPCPlan | None = None

    def reset(self, q0: np.ndarray) -> None:
        """Forget the plan and the solver's warm start; the next call starts cold at ``q0``."""
        self.arm.check_configuration(q0, "q0")
        self.workspace.reset()
        self.plan = None
        self._plan_u: np.ndarray | None = None
        self._z_prev = np.zeros(self.arm.n)

    # ------------------------------------------------------------------ one tick
    def command(self, obs: Observation) -> Command:
        """Plan over the horizon and command its first interval (module docstring)."""
        start = _time.perf_counter()
        q0 = as_vector("q", obs.q, self.arm.n)
        if abs(obs.dt - self.dt) > 1e-12:
            self._configure(as_scalar("dt", obs.dt, positive=True))
        if obs.signals is not None:
            for lim in self.commanded_limits:
                lim.observe(obs.signals)
        # Error shaping: the measured tool error is asked to decay as exp(-K tau), not at once.
        targets = self._node_targets(obs, q0)
        qbar = self._linearisation(obs.t, q0)
        warm = qbar is not None
        if qbar is None:
            qbar = np.tile(q0, (self.grid.intervals + 1, 1))
        rounds = self.iterations if warm else self.cold_iterations
        total = 0
        z = None
        for _ in range(rounds):
            data = self.qp.build(q0, qbar, targets, self._z_prev)
            if not self.warm_start:
                self.workspace.reset()
            outcome = self.workspace.solve_problem(_problem(data))
            total += max(outcome.iterations, 0)
            if not outcome.found:
                z = None
                break
            z = outcome.x
            qbar = self.qp.positions(q0, z)
        if z is None:
            return self._failed(q0, start)
        n = self.arm.n
        u = (z * self.qp.scale).reshape(self.grid.intervals, n)
        qdot = u[0].copy()
        q_ref = q0 + qdot * self.dt
        return self._conclude(obs, data, z, u, qbar, targets, total, qdot, q_ref, start)

    def _conclude(
        self,
        obs: Observation,
        data: QPData,
        z: np.ndarray,
        u: np.ndarray,
        nodes: np.ndarray,
        targets: np.ndarray,
        iterations: int,
        qdot: np.ndarray,
        q_ref: np.ndarray,
        start: float,
        recovering: bool = False,
        reference: np.ndarray | None = None,
    ) -> Command:
        """Judge a solved plan, keep it (:attr:`plan`, the next warm start) and command it.

        ``nodes`` are the planned positions the tool points are taken from (the references,
        or for a servo-aware plan the predicted actual positions, then ``reference`` holds
        the references); the status is RECOVERING when asked, else TASK_RELAXED when the first
        node misses its target by more than :attr:`task_tolerance`, LIMITED with a hard row at
        its bound, MET otherwise.
        """
        tool = self.qp.kinematics.points(nodes[1:])
        miss = math.hypot(tool[0, 0] - targets[0, 0], tool[0, 1] - targets[0, 1])
        margins = self._margins(data, z)
        if recovering:
            status = Status.RECOVERING
        elif miss > self.task_tolerance:
            status = Status.TASK_RELAXED
        elif margins.commanded_active:
            status = Status.LIMITED
        else:
            status = Status.MET
        self._plan_u = u
        self._z_prev = z[: self.arm.n].copy()
        self.plan = MPCPlan(
            t=float(obs.t),
            times=float(obs.t) + self._node_times,
            q=nodes,
            qdot=u,
            tool=tool,
            target=targets,
            iterations=iterations,
            status=status,
            margins=margins,
            reference=reference,
        )
        return Command(
            qdot=qdot, q_ref=q_ref.copy(), status=status, solve_time=_time.perf_counter() - start
        )

    def _failed(self, q0: np.ndarray, start: float) -> Command:
        self.plan = None
        self._plan_u = None
        self._z_prev = np.zeros(self.arm.n)
        self.workspace.reset()
        return Command(
            qdot=np.zeros(self.arm.n),
            q_ref=q0.copy(),
            status=Status.FAILED,
            solve_time=_time.perf_counter() - start,
        )

    # ------------------------------------------------------------------ helpers
    def _node_targets(self, obs: Observation, q0: np.ndarray) -> np.ndarray:
        """The targets at nodes 1..N ``(N, 2)``, from the preview, with the error shaping.

        The preview is interpolated linearly onto the node times and held beyond its end.
        Without a preview the current target is held over the horizon. The measured tool
        error ``e_0`` (tool at ``q0`` minus the target now) is added as ``e_0 exp(-K tau)``
        (:func:`~redundancy.mpc.ticks.node_targets`). The target now is ``obs.target`` except
        for the ``"mpc-oracle"`` variant: its preview comes from the true base motion while
        ``obs.target`` comes from the estimated one, and mixing the two would feed the
        estimator's error into the error shaping, so the target now is the preview
        extrapolated back by one period (quadratically from its first three samples; the
        oracle's preview is noise-free).
        """
        target = as_vector("target", obs.target, 2)
        if obs.preview is None:
            preview = np.zeros((0, 2))
        else:
            preview = np.asarray(obs.preview, dtype=float)
            if preview.ndim != 2 or preview.shape[1] != 2 or preview.shape[0] == 0:
                raise InvalidInputError("preview", f"expected shape (H, 2), got {preview.shape}")
        H = preview.shape[0]
        current = target
        if self.variant == "mpc-oracle" and H >= 3:
            current = 3.0 * preview[0] - 3.0 * preview[1] + preview[2]
        elif self.variant == "mpc-oracle" and H == 2:
            current = 2.0 * preview[0] - preview[1]
        weights = self._interp_cache.get(H)
        if weights is None:  # sample index of each node time (0 = now), held beyond the end
            samples = np.arange(H + 1, dtype=float)
            weights = _interpolation(samples, np.minimum(self._node_times[1:] / self.dt, H))
            self._interp_cache[H] = weights
        error = self.arm._forward(q0) - current
        out = np.empty((self.grid.intervals, 2))
        if not node_targets(weights, current, np.ascontiguousarray(preview), self._decay, error,
                            out):
            raise InvalidInputError("preview", "has non-finite entries")
        return out

    def _linearisation(
        self, t: float, q0: np.ndarray
    ) -> np.ndarray | None:
        """The previous plan shifted to ``t`` as the linearisation trajectory, or None.

        The plan is offset to start at ``q0``; ``None`` means a cold start. (The solver's warm
        start is its own workspace's: the previous active set.)
        """
        plan = self.plan
        if not self.warm_start or plan is None or self._plan_u is None:
            return None
        return self._anchored(t, plan.q, q0)

    def _anchored(self, t: float, series: np.ndarray, start: np.ndarray) -> np.ndarray | None:
        """A planned node series ``(N + 1, n)`` of the last plan at this tick's node times.

        It is offset so that its first node is ``start`` (``None`` when ``t`` is outside the
        plan).

        Interpolated linearly between the old nodes (every joint at once), and beyond the old
        plan's end extended with its last velocity (:func:`~redundancy.mpc.ticks.shifted_plan`).
        The interpolation depends only on the shift since the last plan (one period in steady
        state), so its matrix is made once per shift (:func:`_interpolation`).
        """
        plan = self.plan
        assert plan is not None and self._plan_u is not None
        shift = float(t) - plan.t
        if shift < 0.0 or shift > self._node_times[-1]:
            return None
        key = round(shift, 12)
        cached = self._shift_cache.get(key)
        if cached is None:
            weights = _interpolation(self._node_times, key + self._node_times)
            beyond = np.maximum(key + self._node_times - self._node_times[-1], 0.0)
            cached = self._shift_cache[key] = (weights, beyond)
            if len(self._shift_cache) > 64:  # irregular ticks: keep the cache small
                self._shift_cache.pop(next(iter(self._shift_cache)))
        weights, beyond = cached
        return shifted_plan(weights, beyond, series, self._plan_u[-1], start)

    def _margins(self, data: QPData, z: np.ndarray) -> PlanMargins:
        """The margins of the rows, then of the simple bounds a limit sets (when any does)."""
        return PlanMargins.of_plan(self.qp, data, z, self.active_tolerance)


def _interpolation(knots: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The matrix ``W (len(at), len(knots))`` of linear interpolation: ``W @ values``.

    Column ``j`` is :func:`numpy.interp` of the ``j``-th unit vector, so ``W @ values`` is
    ``numpy.interp(at, knots, values)`` column by column (a point outside the knots takes
    the nearest end value).
    """
    return np.stack([np.interp(at, knots, unit) for unit in np.eye(knots.shape[0])], axis=1)


def _problem(data: QPData) -> QPProblem:
    """The horizon QP for the solver layer: ``A z <= b`` rows, bounds with ``inf`` absent.

    The horizon formed these arrays itself (:meth:`HorizonQP.build`), so they go to the
    layer unchecked (:meth:`QPProblem.prepared`); every solution is still verified.
    """
    n = data.f.shape[0]
    h, lb, ub = absent_as_infinite(data.b, data.lb, data.ub, INFINITY)
    return QPProblem.prepared(
        data.H, data.f, data.A, h, np.zeros((0, n)), np.zeros(0), lb, ub, data.keys
    )


def _count(name: str, value: object) -> int:
    if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
        raise InvalidInputError(name, f"expected an integer >= 1, got {value!r}")
    return int(value)


def make_mpc(*args: object, **options: object) -> MPCController:
    """Build an MPC controller by variant name.

    Two call forms are accepted::

        make_mpc(arm, cylinders=None, variant="mpc", horizon=1.0, dt=0.01, backend="daqp", ...)
        make_mpc("mpc-oracle", arm, cylinders=None, dt=0.01, ...)   # the variant first

    Args:
        *args: ``(arm[, cylinders])`` or ``(variant, arm[, cylinders])``.
        **options: ``cylinders``, ``variant``, ``horizon`` [s], ``dt`` [s], ``backend`` and the
            options of :class:`MPCController` (:data:`OPTIONS`); for ``"mpc-servo"`` also
            :data:`SERVO_OPTIONS` (``dynamics`` required).

    Raises:
        UnknownOptionError: An unknown keyword.
        UnknownChoiceError: Unknown variant or backend.
        InvalidInputError: Bad arguments.
    """
    valid = ("backend", "cylinders", "dt", "horizon", "variant", *OPTIONS, *SERVO_OPTIONS)
    check_options("make_mpc", options, valid)
    rest = list(args)
    if rest and isinstance(rest[0], str):
        if "variant" in options:
            raise InvalidInputError("variant", "given both positionally and by keyword")
        options["variant"] = rest.pop(0)
    if not rest:
        raise InvalidInputError("arm", "make_mpc needs the arm")
    if len(rest) > 2:
        raise InvalidInputError("args", f"expected (arm[, cylinders]), got {len(rest)} arguments")
    arm = rest[0]
    if len(rest) == 2:
        if "cylinders" in options:
            raise InvalidInputError("cylinders", "given both positionally and by keyword")
        options["cylinders"] = rest[1]
    cylinders = options.pop("cylinders", None)
    if options.get("variant") == "mpc-servo":
        from .servo import ServoMPCController

        if "dynamics" not in options:
            raise InvalidInputError(
                "dynamics", "'mpc-servo' needs the servo model (redundancy.mpc.ServoDynamics)"
            )
        return ServoMPCController(arm, cylinders, **options)  # type: ignore[arg-type]
    extra = sorted(set(options) & set(SERVO_OPTIONS))
    if extra:
        raise InvalidInputError(extra[0], "is an option of the 'mpc-servo' variant only")
    return MPCController(arm, cylinders, **options)  # type: ignore[arg-type]
