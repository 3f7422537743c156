"""The persistent resolver: one method, one task, its limits and its own QP backend.

:class:`Resolver` is built once (``make_resolver``) and stepped every control period; it keeps
its backend's warm start between steps. :func:`resolve` is the one-shot form.

A resolver packs its arm (or plain Jacobian), its compiled limits and its options into the
constant data of :mod:`.kernels` once, at construction; each :meth:`Resolver.step` is then one
call of :func:`.kernels.step` (compiled with the default backend, interpreted with any other,
whose solves go through that backend's workspace). :meth:`Resolver.build` returns the same
step's problem for inspection, as pink's ``build_ik`` does.

The QP methods keep the limits hard and differ in how they treat the task ``J x = xdot*``:

* ``qp-pinv`` and ``qp-condition`` are task-exact (:mod:`.lexicographic`): the task is met to
  round-off whenever the limits allow it (status ``MET``, or ``LIMITED`` with a limit active);
  only when it cannot be met is it relaxed (``TASK_RELAXED``), to the smallest task error
  achievable inside the limits and then the minimum norm ``min ||x - x_s||_D^2``. ``qp-pinv``
  uses ``D = W`` (eq. 3.30-3.31 as a weighted minimum norm); ``qp-condition`` a ``D`` heavy on
  the redundant joint and light on the others, shifting as the others approach their limits
  (:func:`.kernels.condition_weights`, the intent of App. A.6).
* ``qp-dls`` is damped least squares with hard limits (eq. 3.32-3.33); damping trades task
  error for velocity norm on purpose, so its task counts as met when the residual is within
  ``task_tolerance`` (default 1 %) of ``||xdot*||``.

``W`` is the joint weighting, by default ``diag(1 / v_max^2)``, which puts revolute and
prismatic joints on one scale (the fraction of each speed limit). The secondary velocity
``x_s`` is zero unless joint-limit avoidance or manipulability are asked for.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .._jit import COMPILED
from .._validation import as_matrix, as_scalar, as_vector, check_options
from ..actuators import CylinderSet, cylinder_levers_batch, thesis_cylinders
from ..arm import PlanarArm
from ..backends import SolveLimits, Workspace, make_workspace
from ..errors import InvalidInputError, UnknownChoiceError
from ..limits import (
    POSITION,
    RECOVERY_FRACTION,
    BoxLimit,
    Configuration,
    JointPositionLimit,
    JointVelocityLimit,
    Limit,
    PositionLimit,
    default_limits,
)
from ..limits.compiled import PackedLimits
from . import kernels
from .classic import FIXED, MANIPULABILITY, SINGULAR_VALUE
from .problem import ResolverProblem
from .registry import defaults, method_spec
from .result import ActiveEntries, Resolution, Status

__all__ = ["Resolver", "make_resolver", "resolve"]

_F64 = np.dtype(np.float64)
_STATUS = (Status.MET, Status.LIMITED, Status.TASK_RELAXED, Status.FAILED)
_METHOD_CODE = {
    "pinv": kernels.PINV,
    "dls": kernels.DLS,
    "condition": kernels.CONDITION,
    "qp-pinv": kernels.QP_PINV,
    "qp-dls": kernels.QP_DLS,
    "qp-condition": kernels.QP_CONDITION,
}
_ADAPTIVE = {None: FIXED, "manipulability": MANIPULABILITY, "singular-value": SINGULAR_VALUE}


class Resolver:
    """A resolution method bound to a task, its limits and a backend; call :meth:`step`.

    Args:
        method: A name from :func:`redundancy.resolvers.available_methods`.
        task: A :class:`redundancy.arm.PlanarArm`, or an ``(m, n)`` Jacobian for any task (then
            per-step Jacobians may be passed to :meth:`step`).
        backend: QP backend name for ``qp-*`` methods (see
            :func:`redundancy.backends.available_backends`); default the project's own.
        **options: Method options; see ``redundancy.resolvers.registry.METHODS``. Common ones:
            ``weights`` (``"velocity-limit"``, ``None`` or an ``(n,)`` array of joint weights),
            ``limits`` (a list of :class:`redundancy.limits.Limit`, replacing the defaults),
            ``cylinders`` (a ``CylinderSet``; ``"auto"`` uses the thesis cylinders for a
            3-joint RRP arm; ``None`` for none), ``lower``/``upper``/``velocity_limit``
            (limit arrays when ``task`` is a Jacobian; each may be omitted), ``task_tolerance``
            (relative task residual below which the task counts as met), ``solve_limits``
            (a :class:`redundancy.backends.SolveLimits`: iteration cap and time budget).

    Raises:
        UnknownChoiceError: Unknown method or backend.
        UnknownOptionError: An option the method does not take.
        InvalidInputError: Bad task, limits or option values.
    """

    def __init__(
        self, method: str, task: PlanarArm | object, backend: str = "exact", **options: object
    ) -> None:
        self.spec = spec = method_spec(method)
        valid = defaults(spec)
        check_options(f"make_resolver({method!r})", options, valid)
        opts = {**valid, **options}
        self.method = method
        self.options = opts
        self.arm: PlanarArm | None
        lower: np.ndarray | None
        upper: np.ndarray | None
        vmax: np.ndarray | None
        if isinstance(task, PlanarArm):
            self.arm = task
            self.n, self.m = task.n, 2
            self._jacobian = np.zeros((2, task.n))
            lower, upper, vmax = task.lower, task.upper, task.velocity_limit
        else:
            self.arm = None
            self._jacobian = as_matrix("jacobian", task, (None, None)).copy()
            self.m, self.n = self._jacobian.shape
            lower = _optional("lower", opts["lower"], self.n)
            upper = _optional("upper", opts["upper"], self.n)
            vmax = _optional("velocity_limit", opts["velocity_limit"], self.n)
            if (lower is None) != (upper is None):
                raise InvalidInputError("lower", "give both lower and upper, or neither")
            if vmax is not None and np.any(vmax <= 0.0):
                raise InvalidInputError("velocity_limit", f"speed limits must be > 0, got {vmax}")
        self.weights = self._make_weights(opts["weights"], vmax)
        self.task_tolerance = as_scalar("task_tolerance", opts["task_tolerance"], nonnegative=True)
        self.limits = self._make_limits(opts, lower, upper, vmax)
        self._pack_limits()
        self.box = self._position_box(lower, upper)
        self.backend_name = backend
        self.workspace: Workspace | None = None
        option_values = self._method_options(opts)
        if spec.kind == "qp":
            limits_opt = opts["solve_limits"]
            if limits_opt is not None and not isinstance(limits_opt, SolveLimits):
                raise InvalidInputError(
                    "solve_limits", "expected a redundancy.backends.SolveLimits"
                )
            self.solve_limits = limits_opt if limits_opt is not None else SolveLimits()
            option_values[kernels.O_MAX_ITER] = float(self.solve_limits.max_iter)
            if backend != "exact":
                self.workspace = make_workspace(backend, self.solve_limits)
            else:
                make_workspace(backend)  # validates the name like any other
        mid = np.zeros(self.n) if lower is None else 0.5 * (np.asarray(lower) + np.asarray(upper))
        self._data, self._ints = kernels.pack(
            self.n,
            self.m,
            self.arm.revolute_mask if self.arm is not None else np.zeros(0),
            self.arm.lengths if self.arm is not None else np.zeros(0),
            self._geometry,
            self._kinds,
            self._offsets,
            self._params,
            self.weights,
            mid,
            self.box[0],
            self.box[1],
            self._static_speed(),
            option_values,
        )
        start = kernels.params_start(self.n)  # the kernel's copy of the parameters
        self._kernel_params = self._data[start : start + self._params.shape[0]]
        self._allocate(self._compiled_rows + self._python_rows)
        self._no_extra = kernels.no_extra(
            self.n, self.m, None if self.arm is not None else self._jacobian
        )
        # Compiled with the project's solver; interpreted (the same source) with another
        # backend, whose solves then go through its workspace.
        self._kernel = kernels.step_compiled if self.workspace is None else kernels.step

    def _allocate(self, capacity: int) -> None:
        """The kernel's output buffer for ``capacity`` rows, and Python views into it."""
        self._capacity = capacity
        self._out = kernels.out_buffer(self.n, self.m, capacity)
        views = getattr(kernels.out_views, "py_func", kernels.out_views)
        self._views = views(self._out, self.n, self.m)
        self._x = self._views[1]
        self._entries = self._views[11]

    # ------------------------------------------------------------------ construction
    def _make_weights(self, weights: object, vmax: np.ndarray | None) -> np.ndarray:
        if isinstance(weights, str):
            if weights != "velocity-limit":
                raise InvalidInputError(
                    "weights", f"expected 'velocity-limit', None or an array, got {weights!r}"
                )
            if self.method == "pinv":  # the thesis's pseudo-inverse (eq. 3.30) is unweighted
                return np.ones(self.n)
            return np.ones(self.n) if vmax is None else 1.0 / np.asarray(vmax, dtype=float) ** 2
        if weights is None:
            return np.ones(self.n)
        w = as_vector("weights", weights, self.n)
        if np.any(w <= 0):
            raise InvalidInputError("weights", f"joint weights must be > 0, got {w}")
        return w.copy()

    def _make_limits(
        self, opts: dict, lower: object, upper: object, vmax: np.ndarray | None
    ) -> list[Limit]:
        if opts["limits"] is not None:
            given = list(opts["limits"])  # type: ignore[call-overload]
            for lim in given:
                if not isinstance(lim, Limit) or lim.n != self.n:
                    raise InvalidInputError(
                        "limits", f"expected Limit objects for {self.n} joints, got {lim!r}"
                    )
            return given
        if self.arm is not None:
            cylinders = opts["cylinders"]
            if isinstance(cylinders, str):
                if cylinders != "auto":
                    raise InvalidInputError(
                        "cylinders", f"expected 'auto', None or a CylinderSet, got {cylinders!r}"
                    )
                cylinders = thesis_cylinders() if (self.arm.n == 3 and self.arm._rrp) else None
            if cylinders is not None and (
                not isinstance(cylinders, CylinderSet) or cylinders.n != self.n
            ):
                raise InvalidInputError("cylinders", f"expected a CylinderSet for {self.n} joints")
            return default_limits(self.arm, cylinders)
        limits: list[Limit] = []
        recovery = None if vmax is None else RECOVERY_FRACTION * vmax
        if lower is not None:
            limits.append(JointPositionLimit(lower, upper, recovery=recovery))
        if vmax is not None:
            limits.append(JointVelocityLimit(vmax))
        return limits

    def _pack_limits(self) -> None:
        """Split the limits into compiled ones (one kernel call) and Python ones."""
        geometry = None
        compiled: list[Limit] = []
        python: list[Limit] = []
        for lim in self.limits:
            if lim.kind < 0:
                python.append(lim)
                continue
            if lim.uses_levers:
                own = lim.cylinders.geometry  # type: ignore[attr-defined]
                if geometry is None:
                    geometry = own
                elif not np.array_equal(geometry, own):
                    python.append(lim)  # levers of other cylinders: evaluated on their own
                    continue
            compiled.append(lim)
        self._compiled, self._python = compiled, python
        self._names = tuple(lim.name for lim in compiled + python)
        self._geometry = (
            np.zeros((0, 5)) if geometry is None else np.ascontiguousarray(geometry, dtype=float)
        )
        self._packed = PackedLimits(compiled)
        self._kinds, self._offsets = self._packed.kinds, self._packed.offsets
        self._params = self._packed.params
        rows = kernels.row_capacity(self._kinds, self._offsets, self._params, self.n)
        # Where each compiled row limit's rows start (row indices within a limit).
        starts = {}
        offset = 0
        for index, lim in enumerate(compiled):
            if not isinstance(lim, BoxLimit):
                starts[index] = offset
                offset += int(lim.rows(np.zeros(self.n), 1.0).h.shape[1])
        self._row_start = starts
        self._compiled_rows = rows
        self._python_rows = sum(
            int(lim.rows(np.zeros(self.n), 1.0).h.shape[1])
            for lim in python
            if not isinstance(lim, BoxLimit)
        )
        # The Python limits are evaluated on one configuration per step with the levers of
        # one cylinder set computed once (:meth:`Limit.rows_at`); a limit on other cylinders
        # is given the bare configuration through its checked method, which adds its own.
        levers = [lim for lim in python if lim.uses_levers]
        shared = getattr(levers[0], "cylinders", None) if levers else None
        self._python_cylinders = shared
        self._python_direct = [
            not lim.uses_levers or getattr(lim, "cylinders", None) is shared for lim in python
        ]

    def _position_box(self, lower: object, upper: object) -> tuple[np.ndarray, np.ndarray]:
        """The intersection of the position boxes among the limits (and the arm's limits)."""
        lo = np.full(self.n, -math.inf) if lower is None else np.array(lower, dtype=float)
        hi = np.full(self.n, math.inf) if upper is None else np.array(upper, dtype=float)
        for lim in self.limits:
            if isinstance(lim, PositionLimit) and lim.level == POSITION:
                lo = np.maximum(lo, lim.lower)
                hi = np.minimum(hi, lim.upper)
        return np.ascontiguousarray(lo), np.ascontiguousarray(hi)

    def _static_speed(self) -> np.ndarray:
        speed = np.full(self.n, math.inf)
        for lim in self.limits:
            if isinstance(lim, JointVelocityLimit):
                speed = np.minimum(speed, lim.limit)
        return speed

    def _method_options(self, opts: dict) -> np.ndarray:
        o = np.zeros(kernels.OPTION_COUNT)
        o[kernels.O_METHOD] = _METHOD_CODE[self.method]
        o[kernels.O_TASK_TOLERANCE] = self.task_tolerance
        o[kernels.O_MAX_ITER] = 1000.0
        kind, method = self.spec.kind, self.method
        if method == "pinv":
            o[kernels.O_RCOND] = as_scalar("rcond", opts["rcond"], positive=True)
        elif method == "dls":
            o[kernels.O_DAMPING] = as_scalar("damping", opts["damping"], nonnegative=True)
            adaptive = opts["adaptive"]
            if adaptive not in _ADAPTIVE:
                raise UnknownChoiceError(
                    "adaptive damping", adaptive, ["manipulability", "singular-value"],
                    "or None for fixed damping",
                )
            o[kernels.O_ADAPTIVE] = _ADAPTIVE[adaptive]
            o[kernels.O_THRESHOLD] = as_scalar("threshold", opts["threshold"], positive=True)
        elif kind == "condition":
            if self.arm is None or not self.arm._rrp:
                raise InvalidInputError(
                    "task", "the condition method needs a revolute-revolute-prismatic arm"
                )
            o[kernels.O_FAITHFUL] = 1.0 if bool(opts["faithful"]) else 0.0
        if kind != "qp":
            return o
        lexicographic = method in ("qp-pinv", "qp-condition")
        if not lexicographic:
            o[kernels.O_TASK_WEIGHT] = as_scalar("task_weight", opts["task_weight"], positive=True)
            o[kernels.O_DAMPING] = as_scalar("damping", opts["damping"], positive=True)
        o[kernels.O_AVOIDANCE] = as_scalar("avoidance", opts["avoidance"], nonnegative=True)
        o[kernels.O_MANIPULABILITY] = as_scalar(
            "manipulability", opts["manipulability"], nonnegative=True
        )
        if o[kernels.O_AVOIDANCE] > 0 and self.options["lower"] is None and self.arm is None:
            raise InvalidInputError(
                "avoidance", "joint-limit avoidance needs joint limits (lower, upper)"
            )
        if o[kernels.O_MANIPULABILITY] > 0 and self.arm is None:
            raise InvalidInputError("manipulability", "the manipulability gradient needs an arm")
        if method == "qp-condition":
            o[kernels.O_REDUNDANT_WEIGHT] = as_scalar(
                "redundant_weight", opts["redundant_weight"], positive=True
            )
            r = opts["redundant_joint"]
            if r is None:
                prismatic = (
                    [] if self.arm is None
                    else [i for i in range(self.n) if not self.arm._revolute[i]]
                )
                r = prismatic[-1] if prismatic else self.n - 1
            if not isinstance(r, (int, np.integer)) or isinstance(r, bool) or not 0 <= r < self.n:
                raise InvalidInputError(
                    "redundant_joint", f"expected a joint index in [0, {self.n}), got {r!r}"
                )
            o[kernels.O_REDUNDANT_JOINT] = int(r)
            o[kernels.O_INFLUENCE] = as_scalar(
                "influence", opts["influence"], positive=True, high=0.5
            )
            if not np.all(np.isfinite(self.box[0])) or not np.all(np.isfinite(self.box[1])):
                raise InvalidInputError("limits", "qp-condition needs joint position limits")
        return o

    def reset(self) -> None:
        """Forget the backend's warm start (e.g. after a jump in the state)."""
        self._out[kernels.OUT_WARM_COUNT] = 0.0
        if self.workspace is not None:
            self.workspace.reset()

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs compiled (the default backend with numba available)."""
        return self.workspace is None and COMPILED

    # ------------------------------------------------------------------ stepping
    def _inputs(
        self, q: object, xdot: object, dt: object, jacobian: object
    ) -> tuple[np.ndarray, np.ndarray, float, np.ndarray | None]:
        """Checked inputs; float64 arrays of the right shape pass as they are.

        The kernel checks their entries: a non-finite one comes back as code -1 (see
        :meth:`_reject`).
        """
        n, m = self.n, self.m
        qv = q if type(q) is np.ndarray and q.dtype == _F64 and q.shape == (n,) else (
            as_vector("q", q, n)
        )
        xv = xdot if (
            type(xdot) is np.ndarray and xdot.dtype == _F64 and xdot.shape == (m,)
        ) else as_vector("xdot", xdot, m)
        step = dt if type(dt) is float else as_scalar("dt", dt, positive=True)
        if jacobian is None:
            return qv, xv, step, None
        return qv, xv, step, as_matrix("jacobian", jacobian, (m, n))

    def _reject(self, q: np.ndarray, xdot: np.ndarray, dt: float) -> None:
        """Raise the typed error for inputs the kernel refused (non-finite, ``dt <= 0``)."""
        as_vector("q", q, self.n)
        as_vector("xdot", xdot, self.m)
        as_scalar("dt", dt, positive=True)
        raise InvalidInputError("q", "rejected by the step")  # unreachable: one check fails

    def _extra(self, q: np.ndarray, dt: float, J: np.ndarray | None) -> np.ndarray:
        """The kernel's ``extra`` input: a given Jacobian and the limits written in Python."""
        if J is None and self.arm is None:
            J = self._jacobian
        if not self._python:
            return self._no_extra if J is None or J is self._jacobian else kernels.no_extra(
                self.n, self.m, J
            )
        n, m = self.n, self.m
        lo, hi = np.full(n, -math.inf), np.full(n, math.inf)
        owner = np.full(2 * n, -1.0)
        rows_G, rows_h, rows_owner = [], [], []
        base = len(self._compiled)
        Q = q.reshape(1, n)
        cylinders = self._python_cylinders
        config = Configuration(
            Q, None if cylinders is None else cylinder_levers_batch(cylinders.geometry, Q)
        )
        steps = np.full(1, dt)
        for index, (lim, direct) in enumerate(zip(self._python, self._python_direct, strict=True)):
            code = base + index
            if isinstance(lim, BoxLimit):
                a, b = lim.bounds_at(config, steps) if direct else lim.bounds(Q, dt)
                for i in range(n):
                    if a[0, i] > lo[i]:
                        lo[i], owner[i] = a[0, i], code
                    if b[0, i] < hi[i]:
                        hi[i], owner[n + i] = b[0, i], code
            else:
                rows = lim.rows_at(config, steps) if direct else lim.rows(Q, dt)
                rows_G.append(rows.G[0])
                rows_h.append(rows.h[0])
                rows_owner.append(np.full(rows.h.shape[1], float(code)))
        k = sum(int(h.shape[0]) for h in rows_h)
        if self._compiled_rows + k > self._capacity:  # a Python limit gave more rows than before
            self._allocate(self._compiled_rows + k)
        extra = np.empty(2 + m * n + 4 * n + k * (n + 2))
        extra[0], extra[1] = (0.0 if J is None else 1.0), float(k)
        end = 2 + m * n
        extra[2:end] = 0.0 if J is None else J.ravel()
        extra[end : end + n], extra[end + n : end + 2 * n] = lo, hi
        extra[end + 2 * n : end + 4 * n] = owner
        end += 4 * n
        if k:
            extra[end : end + k * n] = np.vstack(rows_G).ravel()
            extra[end + k * n : end + k * (n + 1)] = np.concatenate(rows_h)
            extra[end + k * (n + 1) :] = np.concatenate(rows_owner)
        return extra

    def _refresh(self) -> None:
        """Copy the current parameters of the limits that observe the plant into the data."""
        self._packed.refresh(self._kernel_params)

    def step(
        self, q: object, xdot: object, dt: float, jacobian: object = None
    ) -> Resolution:
        """Joint velocity for task velocity ``xdot`` at configuration ``q``, for a step ``dt``.

        Args:
            q: ``(n,)`` configuration [rad, m].
            xdot: ``(m,)`` task velocity [m/s] (arm base frame for an arm).
            dt: Control period [s], > 0.
            jacobian: Optional ``(m, n)`` task Jacobian for this step (overrides the arm's).

        Returns:
            A :class:`Resolution`; never NaN (a failed solve gives zero velocity and says why
            in :attr:`Resolution.message`).

        Raises:
            InvalidInputError: Bad shapes, non-finite entries or ``dt <= 0``.
        """
        t0 = time.perf_counter()
        q, xdot, dt, J = self._inputs(q, xdot, dt, jacobian)
        self._refresh()
        extra = self._no_extra if J is None and not self._python else self._extra(q, dt, J)
        out = self._out
        t1 = time.perf_counter()
        code = self._kernel(self.workspace or 0, self._data, self._ints, q, xdot, dt, extra, out)
        t2 = time.perf_counter()
        if code < 0:
            self._reject(q, xdot, dt)
        count = int(out.item(kernels.OUT_ACTIVE_COUNT))  # named by the kernel (active_entries)
        active = ActiveEntries(self._names, self._entries[:count].copy()) if count else ()
        message = ""
        if code == 3 and self.workspace is not None and self.workspace.last is not None:
            message = self.workspace.last.message
        return Resolution(
            self._x.copy(), _STATUS[code], out.item(kernels.OUT_RESIDUAL), active, t1 - t0,
            t2 - t1, int(out.item(kernels.OUT_ITERATIONS)), message,
        )

    def _first_row(self, owner: int, row_owner: np.ndarray) -> int:
        """Index of limit ``owner``'s first row among this step's rows ``row_owner``."""
        first = self._row_start.get(owner)  # compiled row limits: fixed; Python ones: search
        if first is None:
            first = int(np.flatnonzero(row_owner.astype(np.int64) == owner)[0])
        return first

    # ------------------------------------------------------------------ building
    def build(self, q: object, xdot: object, dt: float, jacobian: object = None) -> ResolverProblem:
        """The QP of one :meth:`step` at ``q`` for ``xdot``, without solving it.

        Raises:
            InvalidInputError: Bad inputs, or a method that is not a QP (condition).
        """
        if self.spec.kind == "condition":
            raise InvalidInputError(
                "method", "condition is a geometric (position-level) algorithm, not a QP"
            )
        q, xdot, dt, J_in = self._inputs(q, xdot, dt, jacobian)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(xdot)) and dt > 0):
            self._reject(q, xdot, dt)
        self._refresh()
        spec = kernels.unpack(self._data, self._ints)
        n, m, K = self.n, self.m, self._capacity
        J, lo, hi, owner = np.empty((m, n)), np.empty(n), np.empty(n), np.empty(2 * n)
        G, h, row_owner = np.zeros((K, n)), np.empty(K), np.empty(K)
        extra = self._extra(q, dt, J_in)
        work = np.empty(kernels.scratch_size(n, m, K)[0])
        u, xs, k = kernels.prepare(
            spec, q, xdot, dt, extra, J, lo, hi, owner, G, h, row_owner, work
        )
        u, xs = u.copy(), xs.copy()
        G, h, row_owner = G[:k], h[:k], row_owner[:k].astype(np.int64)
        lo_owner, hi_owner = owner[:n].astype(np.int64), owner[n:].astype(np.int64)
        from ..backends import QPProblem

        if self.spec.kind == "qp":
            H, f, _, exact = kernels.qp_terms(spec, q, J, u, xs, np.empty(n * n + 2 * n))
            if exact:
                problem = QPProblem(H, f, G, h, J, u, lo, hi)
            else:
                problem = QPProblem(H, f, G, h, lb=lo, ub=hi)
        else:
            W = self.weights
            if self.method == "pinv":
                problem = QPProblem(np.diag(W), np.zeros(self.n), A=J, b=u)
            else:
                lam = float(self.options["damping"])
                problem = QPProblem(J.T @ J + lam**2 * np.diag(W), -(J.T @ u))
        names = self._names
        label = [names[i] if i >= 0 else "" for i in lo_owner.tolist()]
        label_hi = [names[i] if i >= 0 else "" for i in hi_owner.tolist()]
        index = [j - self._first_row(int(o), row_owner) for j, o in enumerate(row_owner.tolist())]
        return ResolverProblem(
            problem, J, u, xs, tuple(label), tuple(label_hi),
            tuple(names[int(i)] for i in row_owner.tolist()), tuple(index),
        )


def _optional(name: str, value: object, n: int) -> np.ndarray | None:
    return None if value is None else as_vector(name, value, n)


def make_resolver(
    method: str, arm: PlanarArm | object, backend: str = "exact", **options: object
) -> Resolver:
    """A persistent :class:`Resolver` (warm-started backend) for ``method`` on ``arm``.

    ``arm`` may also be an ``(m, n)`` Jacobian for any task; see :class:`Resolver`.
    """
    return Resolver(method, arm, backend=backend, **options)


def resolve(
    method: str, arm_or_jacobian: PlanarArm | object, q: object, xdot: object, dt: float,
    **options: object,
) -> Resolution:
    """One resolution step, functional form: ``make_resolver(...).step(q, xdot, dt)``.

    Args:
        method: A name from :func:`available_methods`.
        arm_or_jacobian: A :class:`redundancy.arm.PlanarArm` or an ``(m, n)`` Jacobian.
        q: ``(n,)`` configuration.
        xdot: ``(m,)`` task velocity.
        dt: Step [s].
        **options: As for :class:`Resolver`, plus ``backend``.
    """
    backend = str(options.pop("backend", "exact"))
    return Resolver(method, arm_or_jacobian, backend=backend, **options).step(q, xdot, dt)
