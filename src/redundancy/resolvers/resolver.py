r"""The persistent resolver: one method, one task, its limits and its own QP backend.

:class:`Resolver` is built once (``make_resolver``) and stepped every control period; it keeps
its backend's warm-start workspace between steps. :func:`resolve` is the one-shot form.

QP methods keep the limits hard (``lo <= x <= hi``, ``G x <= h``) and differ in how they treat
the task ``J x = xdot*``:

* ``qp-pinv`` and ``qp-condition`` are task-exact (:mod:`.lexicographic`): the task is an
  equality row, met to round-off whenever the limits allow it (status ``MET``, or ``LIMITED``
  with a limit active); only when it cannot be met is it relaxed (``TASK_RELAXED``), to the
  smallest task error achievable inside the limits, and among those velocities the
  minimum-norm one, ``min ||x - x_s||_D^2``. ``qp-pinv`` uses ``D = W`` (eq. 3.30-3.31 as a
  weighted minimum norm); ``qp-condition`` a ``D`` heavy on the redundant joint and light on
  the others, shifting as the others approach their limits (the intent of App. A.6).
* ``qp-dls`` is damped least squares with hard limits (eq. 3.32-3.33):

  .. math::

      \min_x \tfrac12\|J x - \dot x^*\|^2 + \tfrac12 \lambda^2 \|x - x_s\|_W^2 .

  Damping trades task error for velocity norm on purpose, so its status is defined on the
  task residual ``r = ||J x - xdot*||``: ``MET`` when no limit is active (then ``x`` is the
  unconstrained DLS solution, eq. 3.33) and ``r <= task_tolerance ||xdot*||`` (the damping
  error is within the tolerance, default 1 %); ``LIMITED`` when a limit is active and ``r`` is
  still within that tolerance; ``TASK_RELAXED`` otherwise (a limit, or the damping near a
  singularity, costs more task error than the tolerance).

The secondary velocity ``x_s`` is zero unless joint-limit avoidance or manipulability are
asked for.

``W`` is the joint weighting, by default ``diag(1 / v_max^2)``, which puts revolute and
prismatic joints on one scale (the fraction of each speed limit).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .._validation import as_matrix, as_scalar, as_vector, check_options
from ..arm import PlanarArm
from ..backends.exact import solve_small
from ..errors import InvalidInputError
from ..limits import (
    RECOVERY_FRACTION,
    BoxLimit,
    CylinderStrokeLimit,
    JointPositionLimit,
    JointVelocityLimit,
    Limit,
    default_limits,
)
from . import classic
from .condition import condition_faithful, condition_step
from .fused import FusedLimits
from .kernel import load_kernel
from .lexicographic import lexicographic_step, line_step3
from .registry import defaults, method_spec
from .result import ActiveLimit, Resolution, Status

__all__ = ["Resolver", "make_resolver", "resolve"]

_INF = math.inf
_F64 = np.dtype(np.float64)
_BIG = 1e30  # stands for an infinite bound inside solver rows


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
            (limit arrays when ``task`` is a Jacobian), ``task_tolerance`` (relative task
            residual below which the task counts as met).

    Raises:
        UnknownChoiceError: Unknown method or backend.
        UnknownOptionError: An option the method does not take.
        InvalidInputError: Bad task, limits or option values.
    """

    def __init__(
        self, method: str, task: object, backend: str = "exact", **options: object
    ) -> None:
        self.spec = spec = method_spec(method)
        valid = defaults(spec)
        check_options(f"make_resolver({method!r})", options, valid)
        opts = {**valid, **options}
        self.method = method
        self.options = opts
        if isinstance(task, PlanarArm):
            self.arm: PlanarArm | None = task
            self.n, self.m = task.n, 2
            self._jac_fixed: np.ndarray | None = None
            lower, upper, vmax = task.lower, task.upper, task.velocity_limit
        else:
            self.arm = None
            self._jac_fixed = as_matrix("jacobian", task, (None, None))
            self.m, self.n = self._jac_fixed.shape
            lower, upper, vmax = opts["lower"], opts["upper"], opts["velocity_limit"]
            lower = None if lower is None else as_vector("lower", lower, self.n)
            upper = None if upper is None else as_vector("upper", upper, self.n)
            vmax = None if vmax is None else as_vector("velocity_limit", vmax, self.n)
            if (lower is None) != (upper is None):
                raise InvalidInputError("lower", "give both lower and upper, or neither")
        self._mid = None if lower is None else 0.5 * (np.asarray(lower) + np.asarray(upper))
        self._weights = self._make_weights(opts["weights"], vmax)
        self._scale = 1.0 / np.sqrt(self._weights)
        self.task_tolerance = as_scalar("task_tolerance", opts["task_tolerance"], nonnegative=True)
        self.limits = self._make_limits(opts, lower, upper, vmax)
        self._box = [lim for lim in self.limits if isinstance(lim, BoxLimit)]
        self._rows = [lim for lim in self.limits if not isinstance(lim, BoxLimit)]
        self._qbox = self._position_box(lower, upper)
        self.backend_name = backend
        self.backend = None
        self._inline_rrp = False
        self._kernel = None
        if spec.kind == "qp":
            self._setup_qp(opts, backend)
        elif spec.kind == "condition":
            if self.arm is None or not self.arm._rrp:
                raise InvalidInputError(
                    "task", "the condition method needs a revolute-revolute-prismatic arm"
                )
            self.faithful = bool(opts["faithful"])
        else:
            self._setup_classic(opts)

    # ------------------------------------------------------------------ construction
    def _make_weights(self, weights: object, vmax: object) -> np.ndarray:
        if isinstance(weights, str):
            if weights != "velocity-limit":
                raise InvalidInputError(
                    "weights", f"expected 'velocity-limit', None or an array, got {weights!r}"
                )
            return np.ones(self.n) if vmax is None else 1.0 / np.asarray(vmax, dtype=float) ** 2
        if weights is None:
            return np.ones(self.n)
        w = as_vector("weights", weights, self.n)
        if np.any(w <= 0):
            raise InvalidInputError("weights", f"joint weights must be > 0, got {w}")
        return w.copy()

    def _make_limits(self, opts: dict, lower: object, upper: object, vmax: object) -> list[Limit]:
        if opts["limits"] is not None:
            limits = list(opts["limits"])  # type: ignore[arg-type]
            for lim in limits:
                if not isinstance(lim, Limit) or lim.n != self.n:
                    raise InvalidInputError(
                        "limits", f"expected Limit objects for {self.n} joints, got {lim!r}"
                    )
            return limits
        if self.arm is not None:
            cylinders = opts["cylinders"]
            if isinstance(cylinders, str):
                if cylinders != "auto":
                    raise InvalidInputError(
                        "cylinders", f"expected 'auto', None or a CylinderSet, got {cylinders!r}"
                    )
                from ..actuators import thesis_cylinders

                cylinders = thesis_cylinders() if (self.arm.n == 3 and self.arm._rrp) else None
            if cylinders is not None and getattr(cylinders, "n", None) != self.n:
                raise InvalidInputError("cylinders", f"expected a CylinderSet for {self.n} joints")
            return default_limits(self.arm, cylinders)
        limits: list[Limit] = []
        recovery = None if vmax is None else RECOVERY_FRACTION * np.asarray(vmax)
        if lower is not None:
            limits.append(JointPositionLimit(lower, upper, recovery=recovery))
        if vmax is not None:
            limits.append(JointVelocityLimit(vmax))
        return limits

    def _position_box(self, lower: object, upper: object) -> tuple[np.ndarray, np.ndarray] | None:
        """The intersection of the joint-position and stroke boxes among the limits."""
        lo = np.full(self.n, -_INF) if lower is None else np.array(lower, dtype=float)
        hi = np.full(self.n, _INF) if upper is None else np.array(upper, dtype=float)
        for lim in self.limits:
            if isinstance(lim, (JointPositionLimit, CylinderStrokeLimit)):
                lo = np.maximum(lo, lim.lower)
                hi = np.minimum(hi, lim.upper)
        return (lo, hi) if np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) else None

    def _setup_classic(self, opts: dict) -> None:
        if self.method == "pinv":
            self.rcond = as_scalar("rcond", opts["rcond"], positive=True)
            self._weighted = self.options["weights"] is not None and not isinstance(
                self.options["weights"], str
            )
            return
        self.damping = as_scalar("damping", opts["damping"], nonnegative=True)
        self.adaptive = opts["adaptive"]
        if self.adaptive not in (None, "manipulability", "singular-value"):
            from ..errors import UnknownChoiceError

            raise UnknownChoiceError(
                "adaptive damping",
                self.adaptive,
                ["manipulability", "singular-value"],
                "or None for fixed damping",
            )
        self.threshold = as_scalar("threshold", opts["threshold"], positive=True)

    def _setup_qp(self, opts: dict, backend: str) -> None:
        from ..backends import make_backend

        self.backend = make_backend(backend)
        self._exact = backend == "exact"
        self._lex = self.method in ("qp-pinv", "qp-condition")
        self.task_weight = (
            as_scalar("task_weight", opts["task_weight"], positive=True) if not self._lex else 0.0
        )
        self.avoidance = as_scalar("avoidance", opts["avoidance"], nonnegative=True)
        self.manipulability_gain = as_scalar(
            "manipulability", opts["manipulability"], nonnegative=True
        )
        self.active_tolerance = as_scalar(
            "active_tolerance", opts["active_tolerance"], nonnegative=True
        )
        if self.avoidance > 0 and self._mid is None:
            raise InvalidInputError(
                "avoidance", "joint-limit avoidance needs joint limits (lower, upper)"
            )
        if self.manipulability_gain > 0 and self.arm is None:
            raise InvalidInputError("manipulability", "the manipulability gradient needs an arm")
        d = self._weights.copy()
        if self.method == "qp-dls":
            d *= as_scalar("damping", opts["damping"], positive=True) ** 2
        self._d = d
        self._dl = d.tolist()
        self._condition = self.method == "qp-condition"
        if self._condition:
            self.redundant_weight = as_scalar(
                "redundant_weight", opts["redundant_weight"], positive=True
            )
            r = opts["redundant_joint"]
            if r is None:
                prismatic = (
                    []
                    if self.arm is None
                    else [i for i in range(self.n) if not self.arm._revolute[i]]
                )
                r = prismatic[-1] if prismatic else self.n - 1
            if not isinstance(r, (int, np.integer)) or not 0 <= r < self.n:
                raise InvalidInputError(
                    "redundant_joint", f"expected a joint index in [0, {self.n}), got {r!r}"
                )
            self.redundant_joint = int(r)
            self.influence = as_scalar("influence", opts["influence"], positive=True, high=0.5)
            if self._qbox is None:
                raise InvalidInputError("limits", "qp-condition needs joint position limits")
        self._fused = FusedLimits(self.limits, self.n)
        self._inline_rrp = self._exact and self.arm is not None and self.arm._rrp
        self._has_secondary = self.avoidance > 0.0 or self.manipulability_gain > 0.0
        static = self._fused.static_hi
        self._vmax = tuple(static) if all(math.isfinite(v) for v in static) else None
        if self._vmax is None and self._inline_rrp:
            self._vmax = (_INF,) * 3
        self._kernel = load_kernel(self) if self._lex else None

    def reset(self) -> None:
        """Forget the backend's warm start (e.g. after a jump in the state)."""
        if self.backend is not None:
            self.backend.reset()

    # ------------------------------------------------------------------ stepping
    def step(self, q: object, xdot: object, dt: float, jacobian: object = None) -> Resolution:
        """Joint velocity for task velocity ``xdot`` at configuration ``q``, for a step ``dt``.

        Args:
            q: ``(n,)`` configuration [rad, m].
            xdot: ``(m,)`` task velocity [m/s] (arm base frame for an arm).
            dt: Control period [s], > 0.
            jacobian: Optional ``(m, n)`` task Jacobian for this step (overrides the arm's).

        Returns:
            A :class:`Resolution`; never NaN (a failed solve gives zero velocity).

        Raises:
            InvalidInputError: Bad shapes, non-finite entries or ``dt <= 0``.
        """
        t0 = time.perf_counter()
        if type(dt) is not float or not (0.0 < dt < _INF):
            dt = as_scalar("dt", dt, positive=True)
        if self._inline_rrp and jacobian is None:
            # Hot path: plain-float lists straight from float64 arrays, checked once.
            if type(q) is np.ndarray and q.dtype == _F64 and q.shape == (3,):
                ql = q.tolist()
                if not all(map(math.isfinite, ql)):
                    as_vector("q", q, 3)
            else:
                q = as_vector("q", q, self.n)
                ql = q.tolist()
            if type(xdot) is np.ndarray and xdot.dtype == _F64 and xdot.shape == (2,):
                xl = xdot.tolist()
                if not all(map(math.isfinite, xl)):
                    as_vector("xdot", xdot, 2)
            else:
                xl = as_vector("xdot", xdot, self.m).tolist()
            if self._lex:
                kernel = self._kernel
                if kernel is not None:
                    code = kernel(ql, xl, dt)
                    if code == 0:  # compiled: task met, no limit active
                        out = kernel.out
                        return Resolution(
                            np.array(out[0:3]),
                            Status.MET,
                            out[3],
                            (),
                            0.0,
                            time.perf_counter() - t0,
                        )
                    if code == 2:  # compiled: task met with a limit at its bound
                        out = kernel.out
                        k = int(out[4])
                        rec = out[5 : 5 + 3 * k]
                        names = kernel.names
                        active = tuple(
                            ActiveLimit(names[int(rec[i])], int(rec[i + 1]), rec[i + 2])
                            for i in range(0, 3 * k, 3)
                        )
                        return Resolution(
                            np.array(out[0:3]),
                            Status.LIMITED if active else Status.MET,
                            out[3],
                            active,
                            0.0,
                            time.perf_counter() - t0,
                        )
                return self._step_lex3(ql, xl, dt, None, t0)
            return self._step_qp_exact(ql, xl, dt, None, t0)
        q = as_vector("q", q, self.n)
        xdot = as_vector("xdot", xdot, self.m)
        if jacobian is not None:
            J = as_matrix("jacobian", jacobian, (self.m, self.n))
        elif self._inline_rrp:
            J = None  # formed inline in plain floats by the exact QP path
        elif self.arm is not None:
            J = self.arm._jacobian(q)
        else:
            J = self._jac_fixed  # type: ignore[assignment]
        kind = self.spec.kind
        if kind == "qp":
            return self._step_qp(q, xdot, dt, J, t0)
        if kind == "condition":
            return self._step_condition(q, xdot, dt, J, t0)
        return self._step_classic(q, xdot, dt, J, t0)

    def _status(self, residual: float, xdot: np.ndarray, active: tuple) -> Status:
        if residual > self.task_tolerance * math.sqrt(float(xdot @ xdot)) + 1e-9:
            return Status.TASK_RELAXED
        return Status.LIMITED if active else Status.MET

    def _step_classic(self, q, xdot, dt, J, t0) -> Resolution:
        t1 = time.perf_counter()
        if self.method == "pinv":
            if self._weighted:
                x = classic.pinv(J * self._scale, xdot, self.rcond) * self._scale
            else:
                x = classic.pinv(J, xdot, self.rcond)
        else:
            lam = classic.adaptive_damping(
                J * self._scale, self.damping, self.adaptive, self.threshold
            )
            x = classic.dls(J, xdot, lam, self._scale)
        t2 = time.perf_counter()
        if not np.all(np.isfinite(x)):
            return Resolution(
                np.zeros(self.n), Status.FAILED, float(np.linalg.norm(xdot)), (), t1 - t0, t2 - t1
            )
        e = J @ x - xdot
        residual = math.sqrt(float(e @ e))
        return Resolution(x, self._status(residual, xdot, ()), residual, (), t1 - t0, t2 - t1)

    def _step_condition(self, q, xdot, dt, J, t0) -> Resolution:
        arm = self.arm
        assert arm is not None
        l1, l2, l3 = arm._length
        p = arm.forward(q)
        target = (float(p[0] + xdot[0] * dt), float(p[1] + xdot[1] * dt))
        box = self._qbox
        lower = tuple(box[0]) if box is not None else tuple(arm.lower)
        upper = tuple(box[1]) if box is not None else tuple(arm.upper)
        t1 = time.perf_counter()
        if self.faithful:
            q_next = condition_faithful(target, (l1, l2 + l3), tuple(arm.lower), tuple(arm.upper))
        else:
            q_next = condition_step(target, tuple(q.tolist()), (l1, l2 + l3), lower, upper)
        t2 = time.perf_counter()
        if not np.all(np.isfinite(q_next)):
            return Resolution(
                np.zeros(self.n), Status.FAILED, float(np.linalg.norm(xdot)), (), t1 - t0, t2 - t1
            )
        x = (q_next - q) / dt
        reached = arm.forward(q_next)
        residual = math.hypot(reached[0] - target[0], reached[1] - target[1]) / dt
        active = tuple(
            ActiveLimit("joint_position", i, float(min(q_next[i] - lower[i], upper[i] - q_next[i])))
            for i in range(self.n)
            if min(q_next[i] - lower[i], upper[i] - q_next[i]) <= 1e-9
        )
        return Resolution(
            x, self._status(residual, xdot, active), residual, active, t1 - t0, t2 - t1
        )

    def _secondary(self, q: np.ndarray) -> np.ndarray | None:
        xs = None
        if self.avoidance > 0.0:
            xs = -self.avoidance * (q - self._mid)
        if self.manipulability_gain > 0.0:
            arm = self.arm
            grad = np.empty(self.n)
            for i in range(self.n):
                e = np.zeros(self.n)
                e[i] = 1e-6
                jp, jm = arm._jacobian(q + e), arm._jacobian(q - e)
                wp = math.sqrt(max(np.linalg.det(jp @ jp.T), 0.0))
                wm = math.sqrt(max(np.linalg.det(jm @ jm.T), 0.0))
                grad[i] = (wp - wm) / 2e-6
            g = self.manipulability_gain * grad / self._weights
            xs = g if xs is None else xs + g
        return xs

    def _condition_weights(self, q: list[float]) -> np.ndarray:
        lo, hi = self._qbox  # type: ignore[misc]
        r = self.redundant_joint
        d = self._d.copy()
        worst = 0.0
        for i in range(self.n):
            if i == r:
                continue
            span = hi[i] - lo[i]
            dist = min(q[i] - lo[i], hi[i] - q[i])
            p = max(0.0, 1.0 - dist / (self.influence * span)) if span > 0 else 1.0
            p = min(p, 1.0)
            d[i] *= 1.0 + self.redundant_weight * p * p
            worst = max(worst, p)
        d[r] *= 1.0 + self.redundant_weight * (1.0 - worst) ** 2
        return d

    def _step_lex3(self, ql, xl, dt, J, t0) -> Resolution:
        """The task-exact step of a ``2 x 3`` task in closed form (the 1 kHz path).

        ``J`` is the Jacobian array, or ``None`` for the thesis arm's closed form (eq. 3.29).
        """
        fused = self._fused
        lo, hi = fused.bounds(ql, dt)
        if J is None:  # thesis arm: closed-form Jacobian (eq. 3.29), as PlanarArm._jacobian_rrp
            t1_, t2_, dd = ql
            l1, l2, l3 = self.arm._length  # type: ignore[union-attr]
            c12, s12 = math.cos(t1_ + t2_), math.sin(t1_ + t2_)
            r = l2 + l3 + dd
            a1, a2 = -r * s12, c12
            b1, b2 = r * c12, s12
            a0, b0 = a1 - l1 * math.sin(t1_), b1 + l1 * math.cos(t1_)
        else:
            (a0, a1, a2), (b0, b1, b2) = J.tolist()
        d = self._condition_weights(ql).tolist() if self._condition else self._dl
        xs = self._secondary(np.array(ql)).tolist() if self._has_secondary else None
        if lo[0] > hi[0] or lo[1] > hi[1] or lo[2] > hi[2]:
            return self._failed(np.array(xl), time.perf_counter() - t0, 0.0)
        rows = fused.row_pairs(ql, dt)
        t1 = time.perf_counter()
        out = line_step3((a0, a1, a2), (b0, b1, b2), xl, d, xs, lo, hi, rows)
        if out is None:  # singular Jacobian: the general path
            Ja = np.array([[a0, a1, a2], [b0, b1, b2]])
            return self._step_lex(np.array(ql), np.array(xl), dt, Ja, t0)
        x, met = out
        x = _clip(x, lo, hi)
        t2 = time.perf_counter()
        u0, u1 = xl
        x0_, x1_, x2_ = x
        e0 = a0 * x0_ + a1 * x1_ + a2 * x2_ - u0
        e1 = b0 * x0_ + b1 * x1_ + b2 * x2_ - u1
        residual = math.sqrt(e0 * e0 + e1 * e1)
        return self._report(ql, dt, x, residual, 0.0, lo, hi, t1 - t0, t2 - t1, 0, None, met=met)

    def _row_limits(self, q: np.ndarray, dt: float) -> tuple[list, np.ndarray, np.ndarray]:
        """The row limits at ``q``: ``(name, Constraint)`` pairs and their stacked ``G``, ``h``."""
        row_parts = [(lim.name, lim._rows(q, dt)) for lim in self._rows]
        if not row_parts:
            return row_parts, np.zeros((0, self.n)), np.zeros(0)
        G = np.concatenate([c.G for _, c in row_parts])
        h = np.concatenate([c.h for _, c in row_parts])
        return row_parts, G, h

    def _step_lex(self, q, xdot, dt, J, t0) -> Resolution:
        """The task-exact step for any task and backend (:func:`lexicographic_step`)."""
        ql = q.tolist()
        lo, hi, per = self._merged_bounds(ql, dt)
        row_parts, G, h = self._row_limits(q, dt)
        d = self._condition_weights(ql) if self._condition else self._d
        xs = self._secondary(q)
        t1 = time.perf_counter()
        if any(a > b for a, b in zip(lo, hi, strict=True)):
            x, met, found = None, False, False
        else:
            backend = self.backend

            def solve(H, f, G_, h_, lb, ub, A, b):
                res = backend.solve(H, f, G_, h_, lb, ub, A=A, b=b)  # type: ignore[union-attr]
                return res.x, res.found

            x, met, found = lexicographic_step(
                solve, J, xdot, np.asarray(d, dtype=float), xs, G, h, np.array(lo), np.array(hi)
            )
        t2 = time.perf_counter()
        if not found:
            return self._failed(xdot, t1 - t0, t2 - t1)
        xl = _clip(x.tolist(), lo, hi)
        rows = [(name, c.G.tolist(), c.h.tolist()) for name, c in row_parts]
        return self._finish(
            xl, J.tolist(), xdot.tolist(), lo, hi, per, rows, t1 - t0, t2 - t1, 0, met=met
        )

    def _step_qp(self, q, xdot, dt, J, t0) -> Resolution:
        if self._lex:
            if self._exact and self.n == 3 and self.m == 2:
                return self._step_lex3(q.tolist(), xdot.tolist(), dt, J, t0)
            return self._step_lex(q, xdot, dt, J, t0)
        if self._exact:
            return self._step_qp_exact(q.tolist(), xdot.tolist(), dt, J, t0)
        n = self.n
        ql = q.tolist()
        lo, hi, per = self._merged_bounds(ql, dt)
        row_parts, G, h = self._row_limits(q, dt)
        rho = self.task_weight
        d = self._condition_weights(ql) if self._condition else self._d
        H = rho * (J.T @ J)
        H[np.diag_indices(n)] += d
        f = -rho * (_scaled_task(J, xdot, self._vmax) @ J)
        xs = self._secondary(q)
        if xs is not None:
            f -= d * xs
        t1 = time.perf_counter()
        if any(a > b for a, b in zip(lo, hi, strict=True)):
            found, x, iterations = False, None, 0
        else:
            result = self.backend.solve(H, f, G, h, np.array(lo), np.array(hi))  # type: ignore[union-attr]
            x, found, iterations = result.x, result.found, result.iterations
        t2 = time.perf_counter()
        if not found:
            return self._failed(xdot, t1 - t0, t2 - t1)
        xl = _clip(x.tolist(), lo, hi)
        rows = [(name, c.G.tolist(), c.h.tolist()) for name, c in row_parts]
        return self._finish(
            xl, J.tolist(), xdot.tolist(), lo, hi, per, rows, t1 - t0, t2 - t1, iterations
        )

    def _merged_bounds(self, ql: list[float], dt: float):
        n = self.n
        lo = [-_INF] * n
        hi = [_INF] * n
        per = []
        for lim in self._box:
            a, b = lim._bounds(ql, dt)
            per.append((lim.name, a, b))
            lo = list(map(max, lo, a))
            hi = list(map(min, hi, b))
        return lo, hi, per

    def _failed(self, xdot: np.ndarray, build: float, solve: float) -> Resolution:
        return Resolution(
            np.zeros(self.n), Status.FAILED, math.sqrt(float(xdot @ xdot)), (), build, solve
        )

    def _finish(
        self, xl, Jl, xdl, lo, hi, per, rows, build, solve, iterations, met=None
    ) -> Resolution:
        """Residual, active limits and status of a QP solution ``xl`` (plain-float path)."""
        n = self.n
        tol = self.active_tolerance
        active = []
        for i in range(n):
            if hi[i] - xl[i] <= tol * (1.0 + abs(hi[i])) or xl[i] - lo[i] <= tol * (
                1.0 + abs(lo[i])
            ):
                break
        else:
            per = ()
        for name, a, b in per:
            for i in range(n):
                up = b[i] - xl[i]
                if up <= tol * (1.0 + abs(b[i])):
                    active.append(ActiveLimit(name, i, up))
                down = xl[i] - a[i]
                if down <= tol * (1.0 + abs(a[i])):
                    active.append(ActiveLimit(name, i, down))
        for name, G, h in rows:
            for j, (g, hj) in enumerate(zip(G, h, strict=True)):
                margin = hj - sum(a * b for a, b in zip(g, xl, strict=True))
                if margin <= tol * (1.0 + abs(hj)):
                    active.append(ActiveLimit(name, j, margin))
        res2 = 0.0
        norm2 = 0.0
        for row, target in zip(Jl, xdl, strict=True):
            e = sum(a * b for a, b in zip(row, xl, strict=True)) - target
            res2 += e * e
            norm2 += target * target
        residual = math.sqrt(res2)
        status = self._status_of(residual, math.sqrt(norm2), bool(active), met)
        return Resolution(np.array(xl), status, residual, tuple(active), build, solve, iterations)

    def _status_of(self, residual: float, norm: float, active: bool, met: bool | None) -> Status:
        """Status of a QP step: from ``met`` (task-exact methods) or the residual (``qp-dls``)."""
        if met is None:
            met = residual <= self.task_tolerance * norm + 1e-9
        if not met:
            return Status.TASK_RELAXED
        return Status.LIMITED if active else Status.MET

    def _step_qp_exact(self, ql, xl, dt, J, t0) -> Resolution:
        """The QP step in plain floats with the project's solver (the 1 kHz path).

        ``ql`` and ``xl`` are the configuration and task velocity as lists; ``J`` is the
        Jacobian array, or ``None`` for the thesis arm's closed form evaluated inline.
        """
        n = self.n
        fused = self._fused
        lo, hi = fused.bounds(ql, dt)
        rho = self.task_weight
        d = self._condition_weights(ql).tolist() if self._condition else self._dl
        xs = self._secondary(np.array(ql)) if self._has_secondary else None
        if J is None:  # thesis arm: closed-form Jacobian (eq. 3.29), as PlanarArm._jacobian_rrp
            t1_, t2_, dd = ql
            l1, l2, l3 = self.arm._length  # type: ignore[union-attr]
            c1, s1 = math.cos(t1_), math.sin(t1_)
            c12, s12 = math.cos(t1_ + t2_), math.sin(t1_ + t2_)
            r = l2 + l3 + dd
            a1, a2 = -r * s12, c12
            b1, b2 = r * c12, s12
            a0, b0 = a1 - l1 * s1, b1 + l1 * c1
            Jt = ((a0, a1, a2), (b0, b1, b2))
        elif n == 3 and self.m == 2:
            Jt = tuple(map(tuple, J.tolist()))
        if n == 3 and self.m == 2:
            (a0, a1, a2), (b0, b1, b2) = Jt
            u0, u1 = xl
            v0, v1, v2 = self._vmax
            reach_x = abs(a0) * v0 + abs(a1) * v1 + abs(a2) * v2
            reach_y = abs(b0) * v0 + abs(b1) * v1 + abs(b2) * v2
            cap = TASK_SCALE_CAP * math.sqrt(reach_x * reach_x + reach_y * reach_y)
            speed = math.sqrt(u0 * u0 + u1 * u1)
            if speed > cap:  # far beyond reach: direction-preserving scaling (conditioning)
                u0 *= cap / speed
                u1 *= cap / speed
            # H = rho J^T J + diag(d), f = -rho J^T xdot (- d xs)
            h00 = rho * (a0 * a0 + b0 * b0) + d[0]
            h11 = rho * (a1 * a1 + b1 * b1) + d[1]
            h22 = rho * (a2 * a2 + b2 * b2) + d[2]
            h01 = rho * (a0 * a1 + b0 * b1)
            h02 = rho * (a0 * a2 + b0 * b2)
            h12 = rho * (a1 * a2 + b1 * b2)
            f0 = -rho * (a0 * u0 + b0 * u1)
            f1 = -rho * (a1 * u0 + b1 * u1)
            f2 = -rho * (a2 * u0 + b2 * u1)
            if xs is not None:
                s0, s1, s2 = xs.tolist()
                f0 -= d[0] * s0
                f1 -= d[1] * s1
                f2 -= d[2] * s2
            c00 = h11 * h22 - h12 * h12
            c01 = h02 * h12 - h01 * h22
            c02 = h01 * h12 - h02 * h11
            det = h00 * c00 + h01 * c01 + h02 * c02
            if not det > 0.0:
                return self._failed(np.array(xl), time.perf_counter() - t0, 0.0)
            k = 1.0 / det
            c00 *= k
            c01 *= k
            c02 *= k
            c11 = (h00 * h22 - h02 * h02) * k
            c12 = (h01 * h02 - h00 * h12) * k
            c22 = (h00 * h11 - h01 * h01) * k
            Hinv = [[c00, c01, c02], [c01, c11, c12], [c02, c12, c22]]
            x0 = [
                -(c00 * f0 + c01 * f1 + c02 * f2),
                -(c01 * f0 + c11 * f1 + c12 * f2),
                -(c02 * f0 + c12 * f1 + c22 * f2),
            ]
        else:
            Jl = J.tolist()
            xdl = _scaled_task(J, np.array(xl), self._vmax).tolist()
            cols = list(zip(*Jl, strict=True))
            H = [
                [rho * sum(a * b for a, b in zip(ci, cj, strict=True)) for cj in cols]
                for ci in cols
            ]
            for i in range(n):
                H[i][i] += d[i]
            f = [-rho * sum(a * b for a, b in zip(ci, xdl, strict=True)) for ci in cols]
            if xs is not None:
                f = [fi - di * si for fi, di, si in zip(f, d, xs.tolist(), strict=True)]
            Hinv = np.linalg.inv(np.array(H)).tolist()
            x0 = [-sum(a * b for a, b in zip(row, f, strict=True)) for row in Hinv]
        t1 = time.perf_counter()
        x = x0
        iterations = 0
        inside = True
        for a, v, b in zip(lo, x0, hi, strict=True):
            if v < a or v > b:
                inside = False
                break
        fractions = [p.fraction(ql, x0) for p in fused.pumps] if inside else None
        if not (
            inside
            and max(fractions, default=0.0) <= 1.0
            and fused.rows_satisfied(ql, dt, x0, pumps=False)
        ):
            fractions = None
            for a, b in zip(lo, hi, strict=True):
                if a > b:
                    return self._failed(np.array(xl), t1 - t0, time.perf_counter() - t1)
            Grows: list[list[float]] = []
            hrows: list[float] = []
            for i in range(n):
                if hi[i] < _INF:
                    e = [0.0] * n
                    e[i] = 1.0
                    Grows.append(e)
                    hrows.append(hi[i])
                if lo[i] > -_INF:
                    e = [0.0] * n
                    e[i] = -1.0
                    Grows.append(e)
                    hrows.append(-lo[i])
            for _, G, h in fused.row_lists(ql, dt):
                Grows += G
                hrows += h
            x, found, iterations = solve_small(Hinv, x0, Grows, hrows)
            if not found:
                return self._failed(np.array(xl), t1 - t0, time.perf_counter() - t1)
            x = _clip(x, lo, hi)
        t2 = time.perf_counter()
        if n == 3 and self.m == 2:
            u0, u1 = xl
            x0_, x1_, x2_ = x
            e0 = a0 * x0_ + a1 * x1_ + a2 * x2_ - u0
            e1 = b0 * x0_ + b1 * x1_ + b2 * x2_ - u1
            residual = math.sqrt(e0 * e0 + e1 * e1)
            norm = math.sqrt(u0 * u0 + u1 * u1)
        else:
            xa = np.array(xl)
            e = J @ np.array(x) - xa
            residual = math.sqrt(float(e @ e))
            norm = math.sqrt(float(xa @ xa))
        return self._report(
            ql, dt, x, residual, norm, lo, hi, t1 - t0, t2 - t1, iterations, fractions
        )

    def _report(
        self, ql, dt, x, residual, norm, lo, hi, build, solve, iterations, fractions=None, met=None
    ) -> Resolution:
        """Residual, active limits and status of a QP solution ``x`` (plain floats)."""
        n = self.n
        tol = self.active_tolerance
        fused = self._fused
        active = []
        # Per-joint sides at a merged bound; only there can an individual limit be active.
        near_hi = [hi[i] - x[i] <= tol * (1.0 + abs(hi[i])) for i in range(n)]
        near_lo = [x[i] - lo[i] <= tol * (1.0 + abs(lo[i])) for i in range(n)]
        if True in near_hi or True in near_lo:
            for name, a, b in fused.per_limit_bounds(ql, dt):
                for j in range(n):
                    if near_hi[j]:
                        up = b[j] - x[j]
                        if up <= tol * (1.0 + abs(b[j])):
                            active.append(ActiveLimit(name, j, up))
                    if near_lo[j]:
                        down = x[j] - a[j]
                        if down <= tol * (1.0 + abs(a[j])):
                            active.append(ActiveLimit(name, j, down))
        if fractions is None:
            fractions = [p.fraction(ql, x) for p in fused.pumps]
        if fused.other_rows or any(fr >= 1.0 - tol for fr in fractions):
            for name, G, h in fused.row_lists(ql, dt):
                for j, (g, hj) in enumerate(zip(G, h, strict=True)):
                    margin = hj - sum(a * b for a, b in zip(g, x, strict=True))
                    if margin <= tol * (1.0 + abs(hj)):
                        active.append(ActiveLimit(name, j, margin))
        status = self._status_of(residual, norm, bool(active), met)
        return Resolution(np.array(x), status, residual, tuple(active), build, solve, iterations)


TASK_SCALE_CAP = 10.0
"""Task velocities faster than this many times the joints' reach (``sum_i |J_ri| v_i`` per task
row, at the speed limits) are first scaled down along their direction, as in Drake's DiffIK.
Such a task is unreachable anyway and the answer hardly changes, but the QP stays well
conditioned (a 1e6 m/s request otherwise costs round-off in the limit rows)."""


def _scaled_task(J: np.ndarray, xdot: np.ndarray, vmax: tuple | None) -> np.ndarray:
    """``xdot`` scaled down to ``TASK_SCALE_CAP`` times the reach of ``J`` at ``vmax``."""
    if vmax is None:
        return xdot
    cap = TASK_SCALE_CAP * float(np.linalg.norm(np.abs(J) @ np.asarray(vmax)))
    speed = float(np.linalg.norm(xdot))
    return xdot * (cap / speed) if speed > cap else xdot


def _clip(x: list[float], lo: list[float], hi: list[float]) -> list[float]:
    """Clip a solver's answer into the merged bounds.

    This removes round-off beyond a bound, so ``q + qdot dt`` never leaves a position box by
    more than one ulp.
    """
    return [b if v > b else (a if v < a else v) for v, a, b in zip(x, lo, hi, strict=True)]


def make_resolver(method: str, arm: object, backend: str = "exact", **options: object) -> Resolver:
    """A persistent :class:`Resolver` (warm-started backend) for ``method`` on ``arm``.

    ``arm`` may also be an ``(m, n)`` Jacobian for any task; see :class:`Resolver`.
    """
    return Resolver(method, arm, backend=backend, **options)


def resolve(
    method: str, arm_or_jacobian: object, q: object, xdot: object, dt: float, **options: object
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
    backend = options.pop("backend", "exact")
    return Resolver(method, arm_or_jacobian, backend=backend, **options).step(q, xdot, dt)  # type: ignore[arg-type]
