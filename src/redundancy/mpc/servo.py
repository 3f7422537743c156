r"""The joint servos in the horizon: a second-order model per joint, its observer, its rows.

The machine-aware MPC (variant ``"mpc-servo"``) plans the *references* it sends and predicts
the *actual* joint positions the servos make of them, with the servo model identified on the
plant (:func:`redundancy.plant.identify_servo`).

Servo model (per joint ``i``; ``omega_n``, ``zeta`` from the small-step fit)
    The plant's joint servo follows a position reference ramp ``r(t)`` with the velocity
    feed-forward ``u`` (the commanded joint velocity, held over each control interval, the
    reference moving at it: ``\dot r = u``). The identified second-order response,

    .. math::

        \ddot y = \omega_n^2 (r - y) + 2\zeta\omega_n (u - \dot y),

    is the step response fitted by :func:`~redundancy.plant.identify_servo` when ``u = 0``
    (a position step), and follows a ramp without lag (``y = r`` when ``\dot r = u``), as the
    feed-forward makes the plant's servo do (the chirp test's lag is zero on the thesis plant).
    Written for the state ``s = (r, y, \dot y)``:

    .. math::

        \dot s = A s + B u,\quad
        A = \begin{pmatrix} 0 & 0 & 0\\ 0 & 0 & 1\\ \omega_n^2 & -\omega_n^2 & -2\zeta\omega_n
        \end{pmatrix},\quad
        B = \begin{pmatrix} 1 \\ 0 \\ 2\zeta\omega_n \end{pmatrix},

    and discretised exactly for a ``u`` held over ``d`` seconds:
    ``s(t + d) = \Phi(d) s(t) + \Gamma(d) u`` with
    ``[\Phi\ \Gamma; 0\ 1] = \exp([A\ B; 0\ 0]\, d)``. The identified dead time is neglected
    (it is zero to the fit's precision on the thesis plant; :class:`ServoDynamics` refuses
    one of more than a tenth of the control period).

Validity (rate and acceleration limits)
    The model is linear only while the valve is not saturated. The identified rate limit
    ``\dot y_{max}`` (largest speed in the saturating large step) and acceleration limit
    ``\ddot y_{max}`` bound the predicted actual speed at the nodes and the predicted mean
    acceleration over the intervals (:class:`ServoHorizonQP`), each to a fraction of the
    identified value.

Observer
    The controller measures positions only. A steady-state Kalman filter on ``(y, \dot y)``
    (the reference ``r`` is the controller's own, known exactly) predicts with the model over
    the control period and corrects with the measured position: measurement noise the
    sensor's quantisation (``\varepsilon^2 / 12``), process noise a white acceleration of
    intensity ``sigma_a^2`` for the model's error. The gain is computed once
    (:func:`scipy.linalg.solve_discrete_are`).

The condensed horizon (:class:`ServoPrediction`)
    With the horizon's intervals ``d_k`` every state along the plan is affine in the scaled
    commands ``z`` (``u = V z``): ``s_k = \Psi_k s_0 + \Omega_k z``, and at a point ``\tau``
    into interval ``k``, ``s = \Phi(\tau) s_k + \Gamma(\tau) u_k``. The matrices depend on the
    grid and the servo model only; they are computed once.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from .._validation import as_scalar, as_vector
from ..actuators import CylinderSet
from ..arm import PlanarArm
from ..backends import QPSolution, QPStatus
from ..controller import Command, Observation
from ..errors import InvalidInputError
from ..limits import CommandAccelLimit, Limit
from ..resolvers import Status
from .assembly import actual_position_rows
from .controller import MPCController, _problem
from .formulation import (
    _SENSITIVITY_STEP,
    INFINITY,
    HorizonGrid,
    HorizonQP,
    MPCWeights,
    QPData,
)

if TYPE_CHECKING:
    from ..plant import ServoModel

__all__ = [
    "ACCEL_NOISE",
    "ServoDynamics",
    "ServoHorizonQP",
    "ServoMPCController",
    "ServoObserver",
    "ServoPrediction",
]

ACCEL_NOISE = 0.01
"""Default ``sigma_a`` of the observer [rad/s^2 / sqrt(Hz)]. The encoders' quantisation
(0.05 deg) is the measurement noise; with ``sigma_a`` of 2 the speed gain was ~110 /s and
the estimate followed each count (0.046 rad/s rms on the model's own quantised motion, 0.0009
at 0.05), and the plan chased it: on the hydraulic plant the servo MPC's peak pump flow fell
from 1.79 / 1.50 to 0.99 / 1.04 times the pump (square stretched at rest, circle nominal in
the moderate sea, seed 0) with 0.05. A lower gain also keeps the plan from feeding back the
second joint's hydraulic mode (~11 Hz on the thesis plant, which the second-order model does
not have): at 0.05 that joint's actual speed rang at +-0.7 rad/s about a smooth command in the
stretched hold in the moderate sea (pump 1.09x), at 0.01 it did not (0.83x, the RMS error
27.0 to 26.8 mm). Chosen together with the strict command windows
(:class:`ServoMPCController`) and the prediction margin (:class:`ServoDynamics`)."""

SMOOTHNESS = 10.0
"""Default smoothness weight of the machine-aware MPC (the base MPC's is 1e-2)."""

R, Y, V = 0, 1, 2
"""Indices of the reference, the actual position and the actual velocity in a servo state."""


@dataclass(frozen=True)
class ServoDynamics:
    """The second-order servo model of the module docstring, per joint (arrays ``(n,)``).

    Attributes:
        natural_frequency: ``omega_n`` [rad/s].
        damping: ``zeta`` [-].
        rate_limit: Largest actual joint speed the model is used for [rad/s or m/s], both
            ways unless ``rate_limits`` says otherwise.
        accel_limit: Largest actual joint acceleration [rad/s^2 or m/s^2].
        resolution: Position sensor resolution [rad or m] (the observer's measurement noise).
        prediction_error: The model's largest error predicting the plant's position one
            horizon interval ahead [rad or m] (:func:`identify_command_response` measures it;
            zeros when not measured). The episodes widen the machine-aware MPC's servo
            margin by it (``position_margin`` of :func:`redundancy.limits.plant_limits`).
        rate_limits: ``(2, n)`` largest actual speed toward the lower bound (row 0) and toward
            the upper bound (row 1) [rad/s or m/s], both positive; default ``rate_limit``
            both ways. A hydraulic joint is faster one way (:class:`~redundancy.plant.ServoModel`).
    """

    natural_frequency: np.ndarray
    damping: np.ndarray
    rate_limit: np.ndarray
    accel_limit: np.ndarray
    resolution: np.ndarray
    prediction_error: np.ndarray | None = None
    rate_limits: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = np.asarray(self.natural_frequency).shape[0]
        for name in ("natural_frequency", "damping", "rate_limit", "accel_limit", "resolution"):
            value = np.asarray(getattr(self, name), dtype=float).ravel()
            if value.shape != (n,) or not np.all(np.isfinite(value)) or np.any(value <= 0.0):
                raise InvalidInputError(name, f"expected {n} finite values > 0, got {value}")
            value = value.copy()
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        error = np.zeros(n) if self.prediction_error is None else self.prediction_error
        error = np.array(error, dtype=float).ravel()
        if error.shape != (n,) or not np.all(np.isfinite(error)) or np.any(error < 0.0):
            raise InvalidInputError(
                "prediction_error", f"expected {n} finite values >= 0, got {error}"
            )
        error.flags.writeable = False
        object.__setattr__(self, "prediction_error", error)
        limits = (
            np.tile(self.rate_limit, (2, 1))
            if self.rate_limits is None
            else np.array(self.rate_limits, dtype=float)
        )
        if limits.shape != (2, n) or not np.all(np.isfinite(limits)) or np.any(limits <= 0.0):
            raise InvalidInputError(
                "rate_limits", f"expected (2, {n}) finite speeds > 0, got {self.rate_limits!r}"
            )
        limits.flags.writeable = False
        object.__setattr__(self, "rate_limits", limits)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.natural_frequency.shape[0])

    @classmethod
    def from_model(
        cls,
        model: ServoModel,
        dt: float,
        rate_fraction: float = 0.9,
        accel_fraction: float = 0.9,
    ) -> ServoDynamics:
        """From a :class:`redundancy.plant.ServoModel`, its limits scaled by the fractions.

        Args:
            model: The identified servo model.
            dt: Control period [s]; an identified delay above ``dt / 10`` is refused.
            rate_fraction: Fraction ``(0, 1]`` of the identified rate limit planned with.
            accel_fraction: Fraction ``(0, 1]`` of the identified acceleration limit.

        Raises:
            InvalidInputError: A delay the model does not represent, or bad fractions.
        """
        dt = as_scalar("dt", dt, positive=True)
        rate = as_scalar("rate_fraction", rate_fraction, positive=True, high=1.0)
        accel = as_scalar("accel_fraction", accel_fraction, positive=True, high=1.0)
        delay = np.asarray(model.delay, dtype=float)
        if np.any(delay > 0.1 * dt):
            raise InvalidInputError(
                "model", f"servo delays {delay} s: the model neglects delays over {0.1 * dt} s"
            )
        return cls(
            np.asarray(model.natural_frequency, dtype=float),
            np.asarray(model.damping, dtype=float),
            rate * np.asarray(model.rate_limit, dtype=float),
            accel * np.asarray(model.accel_limit, dtype=float),
            np.asarray(model.resolution, dtype=float),
            rate_limits=rate * np.asarray(model.rate_limits, dtype=float),
        )

    def continuous(self) -> tuple[np.ndarray, np.ndarray]:
        """``A (n, 3, 3)`` and ``B (n, 3)`` of the module docstring."""
        w, z = self.natural_frequency, self.damping
        A = np.zeros((self.n, 3, 3))
        A[:, Y, V] = 1.0
        A[:, V, R] = w * w
        A[:, V, Y] = -w * w
        A[:, V, V] = -2.0 * z * w
        B = np.zeros((self.n, 3))
        B[:, R] = 1.0
        B[:, V] = 2.0 * z * w
        return A, B

    def transition(self, d: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact discretisation over ``d`` [s]: ``Phi (n, 3, 3)``, ``Gamma (n, 3)``."""
        A, B = self.continuous()
        Phi = np.empty((self.n, 3, 3))
        Gamma = np.empty((self.n, 3))
        for i in range(self.n):
            aug = np.zeros((4, 4))
            aug[:3, :3] = A[i]
            aug[:3, 3] = B[i]
            E = scipy.linalg.expm(aug * float(d))
            Phi[i], Gamma[i] = E[:3, :3], E[:3, 3]
        return Phi, Gamma

    def simulate(self, s0: np.ndarray, u: np.ndarray, durations: np.ndarray) -> np.ndarray:
        """States ``(K + 1, n, 3)`` after each of ``K`` intervals with commands ``u (K, n)``."""
        s = np.array(s0, dtype=float).reshape(self.n, 3)
        u = np.asarray(u, dtype=float)
        durations = np.asarray(durations, dtype=float)
        if u.shape != (durations.shape[0], self.n):
            raise InvalidInputError("u", f"expected shape ({durations.shape[0]}, {self.n})")
        steps = {d: self.transition(d) for d in set(durations.tolist())}
        out = np.empty((u.shape[0] + 1, self.n, 3))
        out[0] = s
        for k, d in enumerate(durations.tolist()):
            Phi, Gamma = steps[d]
            s = np.einsum("nij,nj->ni", Phi, s) + Gamma * u[k][:, None]
            out[k + 1] = s
        return out

    def acceleration(self, s: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``omega_n^2 (r - y) + 2 zeta omega_n (u - ydot)`` for states ``(..., n, 3)``."""
        w, z = self.natural_frequency, self.damping
        return w * w * (s[..., R] - s[..., Y]) + 2.0 * z * w * (u - s[..., V])


class ServoObserver:
    """Steady-state Kalman filter of the actual positions and speeds (module docstring).

    Args:
        dynamics: The servo model.
        dt: Control period [s] (the measurement period).
        accel_noise: ``sigma_a``, the model's acceleration error [rad/s^2 / sqrt(Hz)].

    Attributes:
        gain: ``(n, 2)`` Kalman gains on the position and speed.
        state: ``(n, 3)`` the estimate ``(r, y, ydot)`` after the last :meth:`update`.
    """

    def __init__(
        self, dynamics: ServoDynamics, dt: float, accel_noise: float = ACCEL_NOISE
    ) -> None:
        self.dynamics = dynamics
        self.dt = as_scalar("dt", dt, positive=True)
        sigma = as_scalar("accel_noise", accel_noise, positive=True)
        self.Phi, self.Gamma = dynamics.transition(self.dt)
        n = dynamics.n
        self.gain = np.zeros((n, 2))
        d = self.dt
        Qn = sigma**2 * np.array([[d**3 / 3.0, d**2 / 2.0], [d**2 / 2.0, d]])
        C = np.array([[1.0, 0.0]])
        for i in range(n):
            F = self.Phi[i, 1:, 1:]
            Rn = np.array([[dynamics.resolution[i] ** 2 / 12.0]])
            P = scipy.linalg.solve_discrete_are(F.T, C.T, Qn, Rn)  # prior covariance
            self.gain[i] = (P @ C.T / (C @ P @ C.T + Rn)).ravel()
        self.state = np.zeros((n, 3))

    def reset(self, q: np.ndarray) -> None:
        """At rest at ``q``, the reference on it."""
        self.state = np.zeros((self.dynamics.n, 3))
        self.state[:, R] = q
        self.state[:, Y] = q

    def update(self, u: np.ndarray, reference: np.ndarray, measured: np.ndarray) -> np.ndarray:
        """Predict over one period with command ``u``, then correct with ``measured`` ``(n,)``.

        ``reference`` is the position reference at the end of the period (the last command's
        ``q_ref``; the model's own ``r + u dt`` up to rounding), set exactly.
        """
        s = np.einsum("nij,nj->ni", self.Phi, self.state) + self.Gamma * u[:, None]
        innovation = measured - s[:, Y]
        s[:, Y] += self.gain[:, 0] * innovation
        s[:, V] += self.gain[:, 1] * innovation
        s[:, R] = reference
        self.state = s
        return s.copy()


class ServoPrediction:
    """The states along a horizon as affine maps of the scaled commands (module docstring).

    Args:
        dynamics: The servo model.
        durations: ``(N,)`` interval lengths [s].
        scale: ``(n,)`` speed limits ``V`` (``u = V z``).
        subsamples: Extra check points inside each interval longer than the first (the
            first is the control period): ``subsamples`` equally spaced points before its end.

    Attributes:
        node_s0: ``(N + 1, n, 3, 3)`` ``Psi_k``: the states at the nodes from ``s_0``.
        node_z: ``(N + 1, n, 3, n N)`` ``Omega_k``: from ``z``.
        point_interval: ``(P,)`` the interval of each check point (the nodes 1..N are among
            them, at the end of their interval).
        point_tau: ``(P,)`` its time from the interval's start [s].
        point_s0, point_z: The states at the check points, as for the nodes.
    """

    def __init__(
        self, dynamics: ServoDynamics, durations: np.ndarray, scale: np.ndarray, subsamples: int = 1
    ) -> None:
        n = dynamics.n
        d = np.asarray(durations, dtype=float)
        N = d.shape[0]
        nN = n * N
        self.dynamics = dynamics
        self.n, self.N = n, N
        node_s0 = np.zeros((N + 1, n, 3, 3))
        node_z = np.zeros((N + 1, n, 3, nN))
        node_s0[0] = np.eye(3)
        cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

        def step(tau: float) -> tuple[np.ndarray, np.ndarray]:
            key = round(float(tau), 15)
            if key not in cache:
                cache[key] = dynamics.transition(key)
            return cache[key]

        columns = np.arange(nN).reshape(N, n)
        intervals, taus, p_s0, p_z = [], [], [], []
        for k in range(N):
            Phi, Gamma = step(d[k])
            node_s0[k + 1] = np.einsum("nij,njk->nik", Phi, node_s0[k])
            node_z[k + 1] = np.einsum("nij,njc->nic", Phi, node_z[k])
            node_z[k + 1, np.arange(n), :, columns[k]] += Gamma * scale[:, None]
            extra = subsamples if k > 0 else 0
            for frac in [(m + 1) / (extra + 1) for m in range(extra)] + [1.0]:
                tau = frac * d[k]
                P_, G_ = step(tau)
                s0 = np.einsum("nij,njk->nik", P_, node_s0[k])
                sz = np.einsum("nij,njc->nic", P_, node_z[k])
                sz[np.arange(n), :, columns[k]] += G_ * scale[:, None]
                intervals.append(k)
                taus.append(tau)
                p_s0.append(s0)
                p_z.append(sz)
        self.node_s0, self.node_z = node_s0, node_z
        self.point_interval = np.array(intervals)
        self.point_tau = np.array(taus)
        self.point_s0 = np.array(p_s0)
        self.point_z = np.array(p_z)
        self.P = int(self.point_tau.shape[0])
        # The interval-start acceleration: w^2 (r_k - y_k) + 2 zeta w (u_k - ydot_k).
        w, zeta = dynamics.natural_frequency, dynamics.damping
        weights = np.stack([w * w, -w * w, -2.0 * zeta * w], axis=1)  # (n, 3) on (r, y, ydot)
        self.accel_s0 = np.einsum("ic,kicj->kij", weights, node_s0[:N])  # (N, n, 3)
        accel_z = np.einsum("ic,kicz->kiz", weights, node_z[:N])  # (N, n, nN)
        feed = 2.0 * zeta * w * scale
        for k in range(N):
            accel_z[k, np.arange(n), columns[k]] += feed
        self.accel_z = accel_z

    def nodes(self, s0: np.ndarray, z: np.ndarray) -> np.ndarray:
        """States ``(N + 1, n, 3)`` at the nodes for ``s0 (n, 3)`` and ``z (n N,)``."""
        return np.einsum("knij,nj->kni", self.node_s0, s0) + self.node_z @ z


class ServoHorizonQP(HorizonQP):
    r"""The condensed horizon QP of the machine-aware MPC (module docstring).

    Decision variables, cost weights and the rows on the *commands* are those of
    :class:`~redundancy.mpc.formulation.HorizonQP`, with the reference ``r`` in the place of
    the planned positions: the references start at the last command's ``q_ref`` (``r_0``),
    so every commanded reference stays inside the position-level limits, and the
    velocity-level and row limits bound the commands ``u_k``. What differs:

    * the tool points tracked (and the posture term) are those of the predicted *actual*
      positions ``y_k`` (:class:`ServoPrediction`), linearised about the previous plan's
      predicted positions;
    * the same position-level limits (joint box, strokes, servo margin) are imposed on the
      predicted actual positions at every check point (the nodes, and ``subsamples`` points
      inside each longer interval): for the point ``\tau`` into interval ``k`` the limit's
      bound for a step of ``\tau`` from the interval's start bounds the mean actual speed,
      ``(y(t_k + \tau) - y_k) / \tau \le hi(y_k; \tau)``, linearised about the previous plan's
      ``\bar y_k`` (exact for these affine bounds), which for a box of gain 1 is
      ``y(t_k + \tau) \le q_{hi}``. Where several such limits bound the same joint and side
      the tightest at ``\bar y_k`` is kept (their bounds are parallel in ``y``);
    * the commands are kept within the rate limits too,
      ``-\dot y_{max}^- \le u_k \le \dot y_{max}^+`` (simple bounds: what the feed-forward
      asks of a valve it can deliver; each direction its own, :attr:`ServoDynamics.rate_limits`);
    * the validity rows: ``-\dot y_{max}^- \le \dot y_k \le \dot y_{max}^+`` at the nodes 2..N and
      ``|\dot y_{k+1} - \dot y_k| \le \ddot y_{max} d_k`` over the intervals 1..N-1 (node
      1 and the first interval follow from the measured state within one period, and a
      row there would only make the QP infeasible on the observer's noise; the mean, not the
      instantaneous, acceleration because the coarse later intervals are re-planned at the
      control rate, so their command steps are never sent as steps).

    With ``actual=False`` in :meth:`build` the last two are left out (the controller's
    fallback when the measured state makes them infeasible); the rows on the commands then
    still hold. The rows on the commands are presolved, as in the base class; the rows on
    the actual motion are all kept, each keyed after the former (:attr:`QPData.keys`).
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
        *,
        dynamics: ServoDynamics,
        subsamples: int = 1,
        commanded: list[Limit] | None = None,
    ) -> None:
        super().__init__(arm, limits, grid, weights, centre, span, cylinders, commanded)
        if dynamics.n != self.n:
            raise InvalidInputError("dynamics", f"is for {dynamics.n} joints, not {self.n}")
        n, N = self.n, self.N
        nz = n * N
        self.dynamics = dynamics
        self.prediction = pred = ServoPrediction(
            dynamics, grid.durations, self.scale[:n], subsamples
        )
        self._Y0 = pred.node_s0[1:, :, Y, :]  # (N, n, 3)
        self._Yz = pred.node_z[1:, :, Y, :]  # (N, n, nz)
        # Posture on the actual positions.
        self._posture_rows = self._Yz.reshape(nz, nz) / self._span[:, None]
        D = np.eye(nz) - np.eye(nz, k=-n)
        self.H0 = (
            weights.effort * np.eye(nz)
            + weights.smoothness * D.T @ D
            + weights.posture * self._posture_rows.T @ self._posture_rows
        )
        # Check points: start-of-interval and point maps of the actual position.
        k = pred.point_interval
        self._start_s0 = pred.node_s0[k][:, :, Y, :]  # (P, n, 3)
        self._start_z = pred.node_z[k][:, :, Y, :]  # (P, n, nz)
        self._point_s0 = pred.point_s0[:, :, Y, :]
        self._point_z = pred.point_z[:, :, Y, :]
        tau = pred.point_tau[:, None, None]
        self._mean_z = (self._point_z - self._start_z) / tau  # mean speed over the point
        self._mean_s0 = (self._point_s0 - self._start_s0) / tau
        self._taus2 = np.concatenate([pred.point_tau, pred.point_tau])
        # Validity rows (constant matrices): speeds at nodes 2..N, mean accelerations over
        # the intervals 1..N-1 (node 1 and the first interval follow from the measured state).
        d = grid.durations
        self._rate_s0 = pred.node_s0[2:, :, V, :]
        rate_z = pred.node_z[2:, :, V, :].reshape(-1, nz)
        inv = (1.0 / d[1:])[:, None, None]
        self._accel_s0 = (pred.node_s0[2:, :, V, :] - pred.node_s0[1:-1, :, V, :]) * inv
        accel_z = ((pred.node_z[2:, :, V, :] - pred.node_z[1:-1, :, V, :]) * inv).reshape(-1, nz)
        self._validity_A = np.vstack([rate_z, -rate_z, accel_z, -accel_z])
        down, up = np.asarray(dynamics.rate_limits)  # set in __post_init__
        self._rate_lower = np.tile(down, N - 1)
        self._rate_upper = np.tile(up, N - 1)
        self._command_lower = np.tile(down, N) / self.scale
        self._command_upper = np.tile(up, N) / self.scale
        self._accel_limit = np.tile(dynamics.accel_limit, N - 1)
        P = pred.P
        base = len(self.names)
        self.names = self.names + ("actual_position", "actual_rate", "actual_accel")
        node_idx = np.repeat(np.arange(1, N), n)
        joint_idx = np.tile(np.arange(n), N - 1)
        m = n * (N - 1)
        self._extra_limit = np.concatenate(
            [np.full(2 * P * n, base), np.full(2 * m, base + 1), np.full(2 * m, base + 2)]
        )
        self._extra_node = np.concatenate(
            [np.tile(np.repeat(k, n), 2), np.tile(node_idx + 1, 2), np.tile(node_idx, 2)]
        )
        self._extra_index = np.concatenate(
            [np.tile(np.arange(n), 2 * P), np.tile(joint_idx, 2), np.tile(joint_idx, 2)]
        )

    # ------------------------------------------------------------------ building
    def build_servo(
        self,
        s0: np.ndarray,
        rbar: np.ndarray,
        ybar: np.ndarray,
        targets: np.ndarray,
        z_prev: np.ndarray,
        actual: bool = True,
    ) -> QPData:
        """The QP at the servo state ``s0 (n, 3)``.

        Linearised about the references ``rbar`` and the predicted actual positions ``ybar``
        (both ``(N + 1, n)``, ``s0``'s first); ``actual=False`` leaves out the rows on the
        actual motion (class docstring).
        """
        n, N = self.n, self.N
        r0 = s0[:, R]
        y_free = np.einsum("knj,nj->kn", self._Y0, s0)  # (N, n): the actual with z = 0
        points, jac = self.kinematics.evaluate(ybar[1:])
        M = np.einsum("kaj,kjz->kaz", jac, self._Yz).reshape(2 * N, n * N)
        c = (points + np.einsum("kij,kj->ki", jac, y_free - ybar[1:]) - targets).ravel()
        MW = M.T * self._w2
        H = self.H0 + MW @ M
        f = MW @ c
        wt = self.weights
        if wt.posture:
            offset = (y_free.ravel() - self._posture_target) / self._span
            f += wt.posture * (self._posture_rows.T @ offset)
        if wt.smoothness:
            f[:n] -= wt.smoothness * z_prev
        self.M, self.c = M, c
        nodes = self._node_configurations(rbar[:N])
        lb, ub = self._simple_bounds(rbar, nodes)
        lb, ub = np.maximum(lb, -self._command_lower), np.minimum(ub, self._command_upper)
        A, b = self._rows(r0, rbar, lb, ub, True, nodes)
        if not actual:
            return QPData(H, f, A, b, lb, ub, self.row_key)
        A_act, b_act = self._actual_rows(s0, ybar)
        self.row_limit = np.concatenate([self.row_limit, self._extra_limit])
        self.row_node = np.concatenate([self.row_node, self._extra_node])
        self.row_index = np.concatenate([self.row_index, self._extra_index])
        self.row_key = np.concatenate(
            [self.row_key, self.key_count + np.arange(b_act.shape[0], dtype=np.int64)]
        )
        return QPData(
            H, f, np.vstack([A, A_act]), np.concatenate([b, b_act]), lb, ub, self.row_key
        )

    def _actual_rows(self, s0: np.ndarray, ybar: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rows on the predicted actual positions, speeds and accelerations (class docstring)."""
        n, N = self.n, self.N
        nz = n * N
        k = self.prediction.point_interval
        lin = ybar[k]  # (P, n): the linearisation at each point's interval start
        lin = np.where(k[:, None] == 0, s0[:, Y], lin)
        start = np.einsum("pnj,nj->pn", self._start_s0, s0)
        mean = np.einsum("pnj,nj->pn", self._mean_s0, s0)
        P = lin.shape[0]
        rows = 2 * P * n
        A = np.empty((rows + self._validity_A.shape[0], nz))
        b = np.empty(A.shape[0])
        L = len(self.coupled)
        if L:
            Q = np.concatenate([lin, lin + _SENSITIVITY_STEP])
            values = self._coupled_group.values(self._configuration(Q), self._taus2)
            values = values.reshape(L, 2, 2, P, n)  # (L, side hi/lo, copy, P, n)
        else:
            values = np.zeros((0, 2, 2, P, n))
        actual_position_rows(
            values, lin, start, mean, self._start_z, self._mean_z, _SENSITIVITY_STEP, INFINITY,
            A, b,
        )
        rate0 = np.einsum("knj,nj->kn", self._rate_s0, s0).ravel()
        accel0 = np.einsum("knj,nj->kn", self._accel_s0, s0).ravel()
        A[rows:] = self._validity_A
        b[rows:] = np.concatenate(
            [
                self._rate_upper - rate0,
                self._rate_lower + rate0,
                self._accel_limit - accel0,
                self._accel_limit + accel0,
            ]
        )
        return A, b

    # ------------------------------------------------------------------ reading a solution
    def states(self, s0: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Predicted servo states ``(N + 1, n, 3)`` at the nodes."""
        return self.prediction.nodes(s0, z)


class ServoMPCController(MPCController):
    r"""The machine-aware MPC: plans references, keeps the predicted *actual* motion inside.

    Each call (the module docstring, and :class:`MPCController` for the preview and the
    error shaping):

    1. the observer takes the measured joints: the servo state ``s_0 = (r_0, y_0, \dot y_0)``,
       ``r_0`` the last command's reference;
    2. the previous plan (references and predicted actual positions) shifted to now is the
       linearisation; the QP (:class:`ServoHorizonQP`) is built and solved, its command
       acceleration windows (:class:`~redundancy.limits.CommandAccelLimit` among the
       commanded limits) strict: the first command changes by at most ``a dt`` from the last,
       with neither the window's always-allowed band nor its instant stop, which the plan
       does not need for the position limits it keeps itself. If that is infeasible (a bound
       fell faster than the servo can slow down) it is solved with the default window for
       one joint, the first of them that makes it feasible, else for all; if the measured
       state makes it infeasible still (the machine is already past what its model allows),
       it is solved again without the rows on the actual motion, and the status says
       ``RECOVERING``;
    3. the first interval is commanded: ``qdot = u_0``, ``q_ref = r_0 + u_0 dt`` (inside the
       hard box by the rows; clipped to it as a last guard, with ``qdot`` made consistent).

    Limits that read the machine's signals (load pressure, servo error: the plant-aware valve
    and pump limits) take the latest :class:`~redundancy.limits.PlantSignals` each call and
    hold them along the horizon. A failed solve holds the reference (``qdot = 0``,
    ``q_ref = r_0``). ``RECOVERING`` is also reported while a measured joint is outside the
    hard box ``[lower, upper]``.

    Args:
        arm, cylinders: As for :class:`MPCController`.
        dynamics: The servo model (:meth:`ServoDynamics.from_model`).
        lower, upper: The hard box (default: the joint limits inside the strokes).
        subsamples: Check points inside each longer interval (:class:`ServoPrediction`).
        accel_noise: The observer's process noise (:class:`ServoObserver`, default
            :data:`ACCEL_NOISE`).
        strict_window: Solve with the strict command windows first (step 2; default True).
            With the default windows only, the plan held the speed limits up to a corner and
            then stopped a joint within one period: the servo transients took the pump to
            1.14 / 1.31x its capacity on the stretched square-corners path (still / moderate
            sea, seed 0) with the reactive methods' pump headroom (0.75), 0.85 / 0.83x with
            the strict windows.
        **options: Those of :class:`MPCController` (the variant is ``"mpc-servo"``).
    """

    qp: ServoHorizonQP

    def __init__(
        self,
        arm: PlanarArm,
        cylinders: CylinderSet | None = None,
        *,
        dynamics: ServoDynamics,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
        subsamples: int = 1,
        accel_noise: float = ACCEL_NOISE,
        strict_window: bool = True,
        **options: object,
    ) -> None:
        if not isinstance(dynamics, ServoDynamics):
            raise InvalidInputError("dynamics", f"expected ServoDynamics, got {dynamics!r}")
        if not isinstance(subsamples, int) or isinstance(subsamples, bool) or subsamples < 0:
            raise InvalidInputError("subsamples", f"expected an integer >= 0, got {subsamples!r}")
        self.dynamics = dynamics
        self.subsamples = subsamples
        self.accel_noise = as_scalar("accel_noise", accel_noise, positive=True)
        if not isinstance(strict_window, bool):
            raise InvalidInputError("strict_window", f"expected a bool, got {strict_window!r}")
        self.strict_window = strict_window
        lo, hi = np.asarray(arm.lower, float), np.asarray(arm.upper, float)
        if cylinders is not None:
            lo = np.maximum(lo, cylinders.joint_lower)
            hi = np.minimum(hi, cylinders.joint_upper)
        self.lower = lo if lower is None else np.asarray(lower, dtype=float)
        self.upper = hi if upper is None else np.asarray(upper, dtype=float)
        options.setdefault("variant", "mpc-servo")
        # The first interval is one period of ten: without a stronger smoothness weight its
        # command is barely fixed by the tracking and chatters between its bounds.
        options.setdefault("smoothness", SMOOTHNESS)
        super().__init__(arm, cylinders, **options)  # type: ignore[arg-type]

    def _configure(self, dt: float) -> None:
        super()._configure(dt)
        self.qp = ServoHorizonQP(
            self.arm,
            self.limits,
            self.grid,
            self.weights,
            self._centre,
            self._span,
            self.cylinders,
            dynamics=self.dynamics,
            subsamples=self.subsamples,
            commanded=self.commanded_limits,
        )
        self.observer = ServoObserver(self.dynamics, dt, self.accel_noise)

    def reset(self, q0: np.ndarray) -> None:
        """Forget the plan; the servos at rest at ``q0`` with the reference on it."""
        super().reset(q0)
        q0 = np.asarray(q0, dtype=float)
        self.observer.reset(q0)
        self._reference = np.clip(q0, self.lower, self.upper)
        self._last_u = np.zeros(self.arm.n)
        self._started = False
        self._plan_y: np.ndarray | None = None

    def command(self, obs: Observation) -> Command:
        """Plan the references over the horizon and command the first interval (class doc)."""
        start = _time.perf_counter()
        q_meas = as_vector("q", obs.q, self.arm.n)
        if abs(obs.dt - self.dt) > 1e-12:
            self._configure(as_scalar("dt", obs.dt, positive=True))
            self.observer.reset(q_meas)
        if obs.signals is not None:
            for lim in self.limits + self.commanded_limits:  # the latest signals
                lim.observe(obs.signals)
        if self._started:
            s0 = self.observer.update(self._last_u, self._reference, q_meas)
        else:
            self.observer.state[:, Y] = q_meas
            self.observer.state[:, R] = self._reference
            s0 = self.observer.state.copy()
            self._started = True
        y0 = s0[:, Y]
        targets = self._node_targets(obs, y0)
        N = self.grid.intervals
        lin = self._servo_linearisation(obs.t, s0)
        warm = lin is not None
        if lin is None:
            lin = (np.tile(s0[:, R], (N + 1, 1)), np.tile(y0, (N + 1, 1)))
        rbar, ybar = lin
        rounds = self.iterations if warm else self.cold_iterations
        total, z, data = 0, None, None
        recovering = bool(np.any(q_meas < self.lower) or np.any(q_meas > self.upper))
        windows = [lim for lim in self.commanded_limits if isinstance(lim, CommandAccelLimit)]
        strict = self.strict_window and bool(windows)
        for _ in range(rounds):
            actual = True
            if not self.warm_start:
                self.workspace.reset()
            data, outcome = self._solve_round(s0, rbar, ybar, targets, actual, windows, strict)
            if outcome.status is QPStatus.INFEASIBLE and strict:
                # a bound fell faster than the servo can slow down: the default window for
                # one joint, the first that makes it feasible, else for all
                for mask in [*~np.eye(self.arm.n, dtype=bool), np.zeros(self.arm.n, bool)]:
                    data, outcome = self._solve_round(
                        s0, rbar, ybar, targets, actual, windows, mask
                    )
                    if outcome.status is not QPStatus.INFEASIBLE:
                        break
            if outcome.status is QPStatus.INFEASIBLE:
                actual = False
                recovering = True
                data, outcome = self._solve_round(s0, rbar, ybar, targets, actual, windows, False)
            total += max(outcome.iterations, 0)
            if not outcome.found:
                z = None
                break
            z = outcome.x
            states = self.qp.states(s0, z)
            rbar, ybar = states[:, :, R], states[:, :, Y]
        if z is None or data is None:
            return self._servo_failed(start)
        n = self.arm.n
        u = (z * self.qp.scale).reshape(N, n)
        q_ref = np.clip(self._reference + u[0] * self.dt, self.lower, self.upper)
        qdot = (q_ref - self._reference) / self.dt
        self._plan_y = ybar
        self._reference = q_ref
        self._last_u = qdot
        return self._conclude(
            obs, data, z, u, ybar, targets, total, qdot, q_ref, start, recovering, reference=rbar
        )

    def _solve_round(
        self,
        s0: np.ndarray,
        rbar: np.ndarray,
        ybar: np.ndarray,
        targets: np.ndarray,
        actual: bool,
        windows: list[CommandAccelLimit],
        strict: bool | np.ndarray,
    ) -> tuple[QPData, QPSolution]:
        """Build the QP (the command windows strict for the joints ``strict`` marks) and solve."""
        for lim in windows:
            lim.set_strict(strict)
        try:
            data = self.qp.build_servo(s0, rbar, ybar, targets, self._z_prev, actual)
        finally:
            for lim in windows:  # as the caller made them
                lim.set_strict(False)
        return data, self.workspace.solve_problem(_problem(data))

    def _servo_failed(self, start: float) -> Command:
        self.plan = None
        self._plan_u = None
        self._plan_y = None
        self._z_prev = np.zeros(self.arm.n)
        self._last_u = np.zeros(self.arm.n)
        self.workspace.reset()
        return Command(
            qdot=np.zeros(self.arm.n),
            q_ref=self._reference.copy(),
            status=Status.FAILED,
            solve_time=_time.perf_counter() - start,
        )

    def _servo_linearisation(
        self, t: float, s0: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """The previous plan's references and actual positions shifted to ``t``, or None."""
        plan = self.plan
        if not self.warm_start or plan is None or self._plan_u is None or plan.reference is None:
            return None
        reference = self._anchored(t, plan.reference, s0[:, R])
        actual = self._anchored(t, plan.q, s0[:, Y])
        return None if reference is None or actual is None else (reference, actual)


def identify_command_response(
    plant: object,
    model: ServoModel,
    *,
    dt: float = 0.01,
    duration: float = 3.0,
    hold: float = 0.1,
    amplitude: float = 0.6,
    seed: int = 0,
    rate_fraction: float = 0.9,
    accel_fraction: float = 0.9,
) -> ServoDynamics:
    r"""The servo model as the MPC drives the plant: reference ramps with feed-forward.

    :func:`redundancy.plant.identify_servo` fits the second-order model to a *position step*
    (no feed-forward), where the position loop alone acts. The MPC commands ramps with their
    velocity feed-forward, which the plant's servo follows much faster than its position
    loop (on the thesis plant the step fit predicts a tracking error several times the
    actual one). This test commands, from the middle of the working box, velocities held
    over ``hold`` seconds, drawn uniformly within ``amplitude`` of the identified rate limit
    and each followed by its opposite (so the joints return), with the continuous reference
    ``r`` they integrate to, and fits ``omega_n``, ``zeta`` of the model of the module
    docstring to each joint's response by least squares (from the step fit's values). The
    rate and acceleration limits are the identified ones (``model``), scaled by the fractions;
    :attr:`ServoDynamics.prediction_error` is the fitted model's largest error predicting the
    position ``hold`` seconds ahead from a true state of the test (on the thesis plant 2.7 mrad,
    20 mrad and 0.1 mm: the second joint's lightly damped hydraulic mode is beyond a
    second-order model).

    Args:
        plant: A :class:`redundancy.plant.HydraulicPlant` (it is reset; its state is lost).
        model: Its :class:`redundancy.plant.ServoModel` (:func:`~redundancy.plant.identify_servo`).
        dt: Control period of the test [s].
        duration: Test length [s].
        hold: How long each velocity is held [s].
        amplitude: Largest commanded speed as a fraction ``(0, 1]`` of the rate limit.
        seed: Seed of the velocities.
        rate_fraction: As in :meth:`ServoDynamics.from_model`.
        accel_fraction: As in :meth:`ServoDynamics.from_model`.

    Raises:
        InvalidInputError: Bad arguments.
        NotConvergedError: The fit failed.
    """
    from scipy.optimize import least_squares

    from ..errors import NotConvergedError
    from ..limits import working_box
    from ..plant import HydraulicPlant

    if not isinstance(plant, HydraulicPlant):
        raise InvalidInputError("plant", f"expected a HydraulicPlant, got {type(plant).__name__}")
    dt = as_scalar("dt", dt, positive=True)
    duration = as_scalar("duration", duration, positive=True)
    hold = as_scalar("hold", hold, positive=True)
    amplitude = as_scalar("amplitude", amplitude, positive=True, high=1.0)
    base = ServoDynamics.from_model(model, dt, rate_fraction, accel_fraction)
    lower, upper = working_box(plant.arm, plant.cylinders)
    q0 = 0.5 * (lower + upper)
    per = max(int(round(hold / dt)), 1)
    pairs = max(int(round(duration / (2 * per * dt))), 1)
    rng = np.random.default_rng(seed)
    rate = np.asarray(model.rate_limit, dtype=float)
    draws = rng.uniform(-1.0, 1.0, size=(pairs, 3)) * amplitude * rate
    segments = np.stack([draws, -draws], axis=1).reshape(2 * pairs, 3)
    u = np.repeat(segments, per, axis=0)
    K = u.shape[0]
    plant.reset(q0)
    r, t = q0.copy(), plant.t
    actual = np.empty((K + 1, 3))
    speed = np.zeros((K + 1, 3))
    reference = np.empty((K + 1, 3))
    actual[0] = reference[0] = q0
    for k in range(K):
        r = r + u[k] * dt
        sample = plant.advance(t, dt, r, u[k])
        t = sample.t
        actual[k + 1] = sample.q
        speed[k + 1] = sample.qdot
        reference[k + 1] = r
    s0 = np.stack([q0, q0, np.zeros(3)], axis=1)
    steps = np.full(K, dt)
    wn, zeta = base.natural_frequency.copy(), base.damping.copy()
    for j in range(3):
        scale = amplitude * rate[j] * hold

        def residual(x: np.ndarray, j: int = j, scale: float = scale) -> np.ndarray:
            trial = ServoDynamics(
                np.full(3, x[0]),
                np.full(3, x[1]),
                base.rate_limit,
                base.accel_limit,
                base.resolution,
            )
            return (trial.simulate(s0, u, steps)[:, j, Y] - actual[:, j]) / scale

        fit = least_squares(
            residual,
            x0=[wn[j], zeta[j]],
            bounds=([1.0, 0.05], [1000.0, 20.0]),
            x_scale=[wn[j], 1.0],
        )
        if not fit.success:
            raise NotConvergedError(
                "identify_command_response fit", float(fit.cost), int(fit.nfev), fit.x
            )
        wn[j], zeta[j] = fit.x
    fitted = ServoDynamics(
        wn, zeta, base.rate_limit, base.accel_limit, base.resolution, rate_limits=base.rate_limits
    )
    # The largest error of a prediction over `hold` seconds from each true state of the test,
    # all starts propagated together: u[k + j] drives the start k in its step j.
    M = K - per + 1
    ahead = np.stack([reference[:M], actual[:M], speed[:M]], axis=-1)  # (M, 3 joints, 3)
    Phi, Gamma = fitted.transition(dt)
    for j in range(per):
        ahead = np.einsum("nij,bnj->bni", Phi, ahead) + Gamma * u[j : j + M][:, :, None]
    error = np.max(np.abs(ahead[:, :, Y] - actual[per : per + M]), axis=0)
    return ServoDynamics(
        wn, zeta, base.rate_limit, base.accel_limit, base.resolution, prediction_error=error,
        rate_limits=base.rate_limits,
    )
