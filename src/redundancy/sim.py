"""Closed-loop episodes: one trajectory, one sea state, one plant, one controller, one seed.

The data flow is DESIGN.md's (one closed-loop episode):

1. the sea state and seed give the platform motion ``b(t)`` (:mod:`redundancy.motion`);
2. an IMU measures it; the complementary filter estimates roll and pitch, the heave Kalman
   filter (:class:`~redundancy.estimation.HeaveEstimator`) the heave and its rate from the
   vertical acceleration (:mod:`redundancy.estimation`). Surge, sway and yaw are not
   estimated (the horizontal acceleration is swamped by gravity times the attitude error) and
   are taken at their neutral values, so the surge the platform makes stays in the tool error
   of every controller alike. The IMU and estimators run for ``warmup`` seconds of motion
   before the episode starts. For the ``still`` sea state the platform is at rest and the
   estimate is exactly the neutral pose;
3. the world-frame reference ``p*_world(t)`` (the trajectory mapped into the world through the
   arm mount at the neutral pose) is expressed in the arm frame with the *estimated* pose, and
   with its rate (``ArmMount.world_to_arm_velocity``; the heave rate from the Kalman filter,
   attitude rates by a causal backward difference) it is the controller's target;
4. MPC controllers also get a preview over their horizon: with the predicted base (``"mpc"``:
   heave from the Kalman filter's wave-model forecast, roll and pitch from
   :class:`~redundancy.estimation.HeavePredictor`), with the estimated pose held
   (``"mpc-nopred"``), or with the true future motion (``"mpc-oracle"``);
5. the plant follows the joint references: ``"kinematic"`` integrates the commanded joint
   velocity exactly over the control period (positions are clipped nowhere, so a method that
   commands a joint past its limit shows the violation); ``"hydraulic"`` is
   :class:`redundancy.plant.HydraulicPlant` on the *true* moving base;
6. the metrics (:mod:`redundancy.metrics`) use the *true* platform motion.

Everything is deterministic for a given :class:`Scenario` (seeds drive the waves and the IMU).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import time as _time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import metrics as _m
from ._validation import as_scalar, check_choice, check_options
from .actuators import CylinderSet, thesis_cylinders
from .arm import PlanarArm, thesis_arm
from .controller import Command, Controller, Observation, ResolverController
from .errors import InvalidInputError, RedundancyError, UnreachableError
from .trajectories import SIZES, Trajectory, available_trajectories, make_trajectory

__all__ = [
    "CONTROLLERS",
    "EpisodeResult",
    "METRIC_NAMES",
    "PLANTS",
    "Scenario",
    "build_controller",
    "episode_metrics",
    "missing_module_error",
    "run_episode",
]

PLANTS: tuple[str, ...] = ("kinematic", "hydraulic")
"""Plant models an episode can run on."""

CONTROLLERS: tuple[str, ...] = ("reactive", "mpc", "mpc-nopred", "mpc-oracle")
"""Controller families: a reactive resolver (``method`` names it) or an MPC variant."""

PEER_METHODS: tuple[str, ...] = ("pink",)
"""Methods from other libraries, available in kinematic episodes when installed."""

MOUNT_OFFSET: tuple[float, float, float] = (0.0, 0.0, 0.0)
"""Arm base in the top-platform frame [m]: at the platform centre."""

METRIC_NAMES: tuple[str, ...] = (
    "rms_error_m",
    "max_error_m",
    "out_of_plane_rms_m",
    "residual_heave_ratio",
    "violation_steps",
    "violation_max",
    "violation_time_s",
    "joint_violation_steps",
    "stroke_violation_steps",
    "cmd_violation_steps",
    "cmd_violation_max",
    "saturation_fraction",
    "peak_pump_flow_ratio",
    "relaxed_steps",
    "failed_steps",
    "solve_us_median",
    "solve_us_p99",
    "realtime_factor",
)
"""Metric names of an episode, in the column order of ``results.csv``."""


def missing_module_error(module: str, what: str) -> RedundancyError:
    """The error raised when a part of the package needed by an episode is not installed."""
    return RedundancyError(
        f"{what} needs redundancy.{module}, which is not available in this installation"
    )


_REQUIRED: dict[str, tuple[str, ...]] = {
    "motion": ("ArmMount", "Imu", "platform_motion", "sea_state", "SEA_STATES"),
    "estimation": ("ComplementaryFilter", "HeaveEstimator", "vertical_acceleration"),
    "resolvers": ("available_methods", "make_resolver"),
    "plant": ("HydraulicPlant",),
    "mpc": ("make_mpc",),
}
"""The names each module must provide to an episode."""


def _import(module: str, what: str) -> Any:
    """Import ``redundancy.<module>``, or raise a clear error naming what is missing."""
    import importlib

    try:
        mod = importlib.import_module(f"redundancy.{module}")
    except ModuleNotFoundError as exc:
        if exc.name is not None and exc.name.startswith(f"redundancy.{module}"):
            raise missing_module_error(module, what) from None
        raise
    missing = [name for name in _REQUIRED.get(module, ()) if not hasattr(mod, name)]
    if missing:
        raise RedundancyError(
            f"{what} needs redundancy.{module}.{', '.join(missing)}, which this installation "
            "does not provide"
        )
    return mod


@dataclass(frozen=True)
class Scenario:
    """Everything that defines one episode.

    Attributes:
        method: Resolver method (``controller == "reactive"``), a peer method such as
            ``"pink"``, or, for an MPC, the MPC variant's name (set automatically).
        controller: ``"reactive"``, ``"mpc"``, ``"mpc-nopred"`` or ``"mpc-oracle"``.
        plant: ``"kinematic"`` or ``"hydraulic"``.
        trajectory: A name from :func:`redundancy.trajectories.available_trajectories`.
        size: ``"nominal"`` or ``"stretched"``.
        sea_state: A name from :data:`redundancy.motion.SEA_STATES`.
        seed: Seed of the wave phases and the IMU noise.
        duration: Episode length [s].
        settle: Settling time [s]; errors are measured after it.
        dt: Control period [s] (100 Hz).
        gain: Task-space gain of the reactive controller [1/s].
        warmup: Platform motion [s] the IMU, the estimators and the predictor see before the
            episode starts (on a ship they run all the time; adaptive estimators need it to
            converge). Episode time 0 is motion time ``warmup``.
    """

    method: str = "qp-dls"
    controller: str = "reactive"
    plant: str = "kinematic"
    trajectory: str = "circle"
    size: str = "nominal"
    sea_state: str = "moderate"
    seed: int = 0
    duration: float = 20.0
    settle: float = 5.0
    dt: float = 0.01
    gain: float = 5.0
    warmup: float = 180.0

    def __post_init__(self) -> None:
        check_choice("controller", self.controller, CONTROLLERS)
        check_choice("plant", self.plant, PLANTS)
        check_choice("trajectory", self.trajectory, available_trajectories())
        check_choice("trajectory size", self.size, SIZES)
        if self.controller != "reactive" and self.method != self.controller:
            object.__setattr__(self, "method", self.controller)
        if not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise InvalidInputError("seed", f"expected a non-negative integer, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        dt = as_scalar("dt", self.dt, positive=True)
        duration = as_scalar("duration", self.duration, positive=True)
        settle = as_scalar("settle", self.settle, nonnegative=True)
        if settle >= duration:
            raise InvalidInputError("settle", f"settling time {settle} s >= duration {duration} s")
        if duration < 2 * dt:
            raise InvalidInputError("duration", f"{duration} s is shorter than two periods")
        as_scalar("gain", self.gain, nonnegative=True)
        as_scalar("warmup", self.warmup, nonnegative=True)

    def as_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (column order of ``results.csv``)."""
        return dataclasses.asdict(self)

    @property
    def key(self) -> str:
        """A stable identifier of the scenario (hash of its fields)."""
        text = json.dumps(self.as_dict(), sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    @property
    def label(self) -> str:
        """A readable one-line label."""
        return (
            f"{self.method}/{self.controller} {self.plant} {self.trajectory}({self.size}) "
            f"{self.sea_state} seed {self.seed}"
        )


@dataclass
class EpisodeResult:
    """Time series and metrics of one episode (arrays have one row per control step).

    Attributes:
        scenario: The scenario that was run.
        time: Control instants ``t_k`` [s], ``(N,)``.
        reference_world: World-frame reference ``p*_world(t_k)`` [m], ``(N, 3)``.
        tool_world: True world-frame tool point [m], ``(N, 3)``.
        error_plane: In-plane tool error ``f(q) - p*`` in the arm frame [m], ``(N, 2)``.
        q: True joint positions at ``t_k``, ``(N, 3)``.
        q_command: Commanded positions for ``t_k + dt``, ``(N, 3)``.
        qdot_command: Commanded joint velocities, ``(N, 3)``.
        heave: True platform heave [m], ``(N,)``.
        heave_estimate: Heave the controller was given [m], ``(N,)``.
        solve_time: Controller call times [s], ``(N,)``.
        status: Controller status names, ``(N,)`` (strings).
        valve_command: Valve commands in [-1, 1], ``(N, 3)`` (hydraulic plant only).
        joint_lower, joint_upper: Joint limits used for violations.
        stroke_lower, stroke_upper: Joint-space stroke limits (for plots).
        metrics: The metrics, under :data:`METRIC_NAMES`.
        wall_time: Wall time of the closed loop [s].
    """

    scenario: Scenario
    time: np.ndarray
    reference_world: np.ndarray
    tool_world: np.ndarray
    error_plane: np.ndarray
    q: np.ndarray
    q_command: np.ndarray
    qdot_command: np.ndarray
    heave: np.ndarray
    heave_estimate: np.ndarray
    solve_time: np.ndarray
    status: np.ndarray
    valve_command: np.ndarray | None
    joint_lower: np.ndarray
    joint_upper: np.ndarray
    stroke_lower: np.ndarray
    stroke_upper: np.ndarray
    metrics: dict[str, float] = field(default_factory=dict)
    wall_time: float = 0.0

    def row(self) -> dict[str, Any]:
        """Scenario fields followed by the metrics: one row of ``results.csv``."""
        return {**self.scenario.as_dict(), **self.metrics}

    def metrics_json(self) -> str:
        """The scenario and metrics as one line of JSON (``nan`` written as ``null``)."""
        clean = {
            k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in self.row().items()
        }
        return json.dumps(clean, sort_keys=False)

    def plot(self, path: str | None = None) -> Any:
        """Plot the time series (see :func:`redundancy.bench.plots.plot_episode`)."""
        from .bench.plots import plot_episode

        return plot_episode(self, path)


# ---------------------------------------------------------------------------- base motion
@dataclass
class _BaseMotion:
    """True and estimated platform motion on the control grid."""

    motion: Any  # PlatformMotion, or None for a still sea
    pose: np.ndarray  # (N, 6) true
    rate: np.ndarray  # (N, 6) true pose rates
    pose_est: np.ndarray  # (N, 6)
    rate_est: np.ndarray  # (N, 6)
    neutral: np.ndarray  # (6,)
    still: bool
    heave_warmup: np.ndarray = field(default_factory=lambda: np.zeros(0))  # estimates before t=0
    forecast: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))  # (N, H, 3)


def _backward_rate(series: np.ndarray, dt: float) -> np.ndarray:
    rate = np.zeros_like(series)
    rate[1:] = np.diff(series, axis=0) / dt
    return rate


class _ShiftedMotion:
    """Platform motion seen from the episode clock.

    Episode time ``t`` is motion time ``t + offset``: the estimators' warm-up comes first.
    """

    def __init__(self, motion: Any, offset: float) -> None:
        self.motion = motion
        self.offset = offset

    def sample(self, t: np.ndarray) -> Any:
        return self.motion.sample(np.asarray(t, dtype=float) + self.offset)


def _base_motion(scenario: Scenario, time: np.ndarray, horizon: int = 0) -> _BaseMotion:
    """True and estimated base motion of an episode, with model forecasts over ``horizon``.

    Cached: it does not depend on the controller, the plant or the path, and the estimators
    are the slow part of an episode.
    """
    n = int(time.shape[0])
    return _cached_base_motion(
        scenario.sea_state, scenario.seed, scenario.dt, n, scenario.warmup, int(horizon)
    )


@functools.lru_cache(maxsize=16)
def _cached_base_motion(
    sea: str, seed: int, dt: float, n: int, warmup: float, horizon: int
) -> _BaseMotion:
    base = _compute_base_motion(sea, seed, dt, n, warmup, horizon)
    for array in (
        base.pose,
        base.rate,
        base.pose_est,
        base.rate_est,
        base.heave_warmup,
        base.forecast,
    ):
        array.flags.writeable = False
    return base


def _wave_estimator(est: Any, state: Any, dt: float) -> Any:
    """The wave-motion estimator for one axis of the platform.

    Irregular seas: the adaptive JONSWAP-shaped Kalman filter, which needs no knowledge of the
    sea state. A regular sea is outside that model's family; there the narrow oscillator model
    is tuned to the wave's frequency, as a regular-wave test rig knows it (thesis sec. 4.2).
    """
    if state.kind == "regular":
        return est.HeaveEstimator(
            dt, model="oscillator", damping=0.003, frequency=state.frequency, adapt=False
        )
    return est.HeaveEstimator(dt)


def _compute_base_motion(
    sea: str, seed: int, dt: float, n: int, warmup: float, horizon: int
) -> _BaseMotion:
    time = np.arange(n) * dt
    motion_mod = _import("motion", "an episode")
    state = motion_mod.sea_state(sea)
    motion = motion_mod.platform_motion(state, seed=seed)
    neutral = np.array([0.0, 0.0, float(motion.neutral_height), 0.0, 0.0, 0.0])
    if state.kind == "still":
        pose = np.tile(neutral, (n, 1))
        zero = np.zeros((n, 6))
        forecast = np.zeros((n, horizon, 3))
        return _BaseMotion(
            None, pose, zero, pose.copy(), zero.copy(), neutral, True, forecast=forecast
        )
    n_warm = int(round(warmup / dt))
    shifted = _ShiftedMotion(motion, n_warm * dt)
    samples = shifted.sample(time)
    pose = np.asarray(samples.pose, dtype=float)
    rate = np.asarray(samples.velocity, dtype=float)
    est = _import("estimation", "an episode on a moving base")
    # The IMU and its estimators run from motion time 0: warm-up, then the episode.
    imu_time = np.arange(n_warm + n) * dt
    imu = motion_mod.Imu.adis16350(rate=1.0 / dt, seed=seed + 7919)
    data = imu.measure(motion, imu_time)
    attitude = np.asarray(est.ComplementaryFilter(dt).run(data.gyro, data.accel), dtype=float)
    # Vertical acceleration from the specific force and the estimated attitude (eq. 4.1),
    # through the wave-motion Kalman filter. Surge is not estimated: the horizontal
    # acceleration carries g times the attitude error (about 0.09 m/s^2 RMS against 0.39 m/s^2
    # of surge acceleration in the moderate sea), which double integration turns into an error
    # larger than the surge itself. Surge, sway and yaw stay at neutral.
    gravity = float(getattr(motion_mod, "GRAVITY", _GRAVITY))
    acc_vertical = est.vertical_acceleration(data.accel, attitude, gravity=gravity).tolist()
    heave_filter = _wave_estimator(est, state, dt)
    total = n_warm + n
    heave = np.empty(total)
    heave_rate = np.empty(total)
    # Forecasts over t + dt .. t + horizon dt of (heave, roll, pitch): heave from the wave
    # model of the Kalman filter, roll and pitch from on-line AR predictors of the estimates.
    forecast = np.zeros((n, horizon, 3))
    tilt_predictors = [est.HeavePredictor(dt, horizon) for _ in range(2)] if horizon else []
    for i, az in enumerate(acc_vertical):
        heave[i] = heave_filter.update(az)
        heave_rate[i] = heave_filter.velocity
        if horizon:
            for predictor, angle in zip(tilt_predictors, attitude[i].tolist(), strict=True):
                predictor.update(angle)
        if horizon and i >= n_warm:
            forecast[i - n_warm, :, 0] = heave_filter.forecast(horizon)
            for axis, predictor in enumerate(tilt_predictors, start=1):
                forecast[i - n_warm, :, axis] = predictor.predict()
    pose_all = np.tile(neutral, (total, 1))
    pose_all[:, 2] += heave
    pose_all[:, 3:5] = attitude
    rate_all = _backward_rate(pose_all, dt)
    rate_all[:, 2] = heave_rate
    return _BaseMotion(
        shifted,
        pose,
        rate,
        pose_all[n_warm:],
        rate_all[n_warm:],
        neutral,
        False,
        heave_warmup=heave[:n_warm],
        forecast=forecast,
    )


_GRAVITY = 9.80665


# ---------------------------------------------------------------------------- controllers
def build_controller(
    scenario: Scenario, arm: PlanarArm, cylinders: CylinderSet, **options: object
) -> Controller:
    """The controller a scenario names.

    Args:
        scenario: The scenario.
        arm: The arm.
        cylinders: Its cylinders (for the MPC's stroke and flow limits).
        **options: ``backend`` for the reactive QP resolvers.

    Raises:
        UnknownChoiceError: Unknown method (the valid ones are listed).
        RedundancyError: The module implementing the controller is not available.
    """
    check_options("build_controller", options, ["backend"])
    if scenario.controller == "reactive":
        if scenario.method in PEER_METHODS:
            if scenario.plant != "kinematic":
                raise InvalidInputError(
                    "method", f"peer method {scenario.method!r} runs in kinematic episodes only"
                )
            from .bench.peers import PinkController

            return PinkController(arm, gain=scenario.gain, cylinders=cylinders)
        resolvers = _import("resolvers", f"method {scenario.method!r}")
        check_choice(
            "method", scenario.method, list(resolvers.available_methods()) + list(_peers())
        )
        return ResolverController(scenario.method, arm, gain=scenario.gain, **options)
    mpc = _import("mpc", f"controller {scenario.controller!r}")
    return mpc.make_mpc(scenario.controller, arm, cylinders=cylinders, dt=scenario.dt)


def _peers() -> list[str]:
    from .bench.peers import available_peers

    return available_peers()


# ---------------------------------------------------------------------------- episode
def _initial_configuration(arm: PlanarArm, point: np.ndarray, cylinders: CylinderSet) -> np.ndarray:
    """IK of the start point, with delta at mid-stroke (or the nearest working value)."""
    mid = 0.5 * (cylinders.joint_lower[2] + cylinders.joint_upper[2])
    deltas = [mid, *np.linspace(cylinders.joint_lower[2], cylinders.joint_upper[2], 9)]
    for delta in deltas:
        try:
            return arm.inverse(point, delta=float(delta))
        except UnreachableError:
            continue
    raise UnreachableError(point, "no configuration inside the limits reaches the start point")


def _extensions(cylinders: CylinderSet, q: np.ndarray) -> np.ndarray:
    out = np.empty_like(q)
    for i, cyl in enumerate(cylinders.cylinders):
        out[:, i] = np.asarray(cyl.length(q[:, i])) - cyl.retracted_length
    return out


def _pump_demand(cylinders: CylinderSet, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
    rates = np.empty_like(q)
    for i, cyl in enumerate(cylinders.cylinders):
        rates[:, i] = cyl.length_rate(q[:, i])
    v = rates * qdot
    a1, a2 = cylinders.piston_area, cylinders.annulus_area
    return np.where(v >= 0.0, (a1 - a2) * v, -a2 * v).sum(axis=1)


def _status_name(status: object) -> str:
    return str(getattr(status, "name", status))


def run_episode(
    scenario: Scenario,
    *,
    arm: PlanarArm | None = None,
    cylinders: CylinderSet | None = None,
    controller: Controller | None = None,
    trajectory: Trajectory | None = None,
    **options: object,
) -> EpisodeResult:
    """Run one closed-loop episode and compute its metrics.

    Args:
        scenario: What to run.
        arm: The arm (default :func:`redundancy.thesis_arm`).
        cylinders: Its cylinders (default :func:`redundancy.thesis_cylinders`).
        controller: Use this controller instead of the one the scenario names (its ``name``
            is reported as the method).
        trajectory: Use this path instead of the named one.
        **options: ``backend``: QP backend of the reactive resolvers.

    Returns:
        The episode's time series and metrics.

    Raises:
        RedundancyError: Bad scenario, unknown names, or a module it needs is missing.
    """
    check_options("run_episode", options, ["backend"])
    arm = arm if arm is not None else thesis_arm()
    cylinders = cylinders if cylinders is not None else thesis_cylinders()
    path = (
        trajectory
        if trajectory is not None
        else make_trajectory(scenario.trajectory, scenario.size)
    )
    dt = scenario.dt
    n = int(round(scenario.duration / dt))
    time = np.arange(n) * dt

    if controller is None:
        controller = build_controller(scenario, arm, cylinders, **options)
    else:
        scenario = dataclasses.replace(scenario, method=controller.name)
    horizon = int(getattr(controller, "horizon", 0) or 0)
    preview_source = scenario.controller if horizon > 0 else "reactive"
    # The predictor-based MPC previews the base through the wave-model forecasts of the
    # estimators (the optimal linear prediction under their model).
    base = _base_motion(scenario, time, horizon if preview_source == "mpc" else 0)
    motion_mod = _import("motion", "an episode")
    mount = motion_mod.ArmMount(offset=MOUNT_OFFSET)
    ref = path.sample(time)
    neutral_poses = np.tile(base.neutral, (n, 1))
    ref_world = np.asarray(mount.arm_to_world(neutral_poses, ref.position))
    vel_world = np.asarray(mount.arm_to_world(neutral_poses, ref.velocity)) - np.asarray(
        mount.arm_to_world(neutral_poses, np.zeros((n, 2)))
    )
    target = np.asarray(mount.world_to_arm(base.pose_est, ref_world))
    target_velocity = np.asarray(
        mount.world_to_arm_velocity(base.pose_est, base.rate_est, ref_world, vel_world)
    )

    q0 = _initial_configuration(arm, path.start(), cylinders)
    controller.reset(q0.copy())
    plant = None
    if scenario.plant == "hydraulic":
        plant_mod = _import("plant", "a hydraulic episode")
        plant = plant_mod.HydraulicPlant.thesis(mount=tuple(MOUNT_OFFSET))
        plant.reset(q0.copy())
    base_callable = None
    if plant is not None and not base.still:
        # The plant asks for the base at each of its sub-steps: tabulate the motion once on
        # the plant's grid (same numbers, no per-call evaluation of the wave sum).
        count = int(round(scenario.duration / plant.dt)) + 1
        base_callable = motion_mod.TabulatedMotion(base.motion, 0.0, plant.dt, count)

    q_true = np.empty((n, 3))
    q_cmd = np.empty((n, 3))
    qdot_cmd = np.empty((n, 3))
    solve = np.empty(n)
    status: list[str] = []
    valve = np.zeros((n, 3)) if plant is not None else None
    pump = np.zeros(n)
    q = q0.copy()
    q_meas = q0.copy()
    steps_ahead = np.arange(1, horizon + 1)
    start_wall = _time.perf_counter()
    for k in range(n):
        t = float(time[k])
        q_true[k] = q
        preview = preview_velocity = None
        if horizon > 0:
            preview, preview_velocity = _preview(
                preview_source, k, t, steps_ahead, dt, base, path, mount
            )
        obs = Observation(t, dt, q_meas, target[k], target_velocity[k], preview, preview_velocity)
        cmd: Command = controller.command(obs)
        q_cmd[k] = cmd.q_ref
        qdot_cmd[k] = cmd.qdot
        solve[k] = cmd.solve_time
        status.append(_status_name(cmd.status))
        if plant is None:
            q = q + cmd.qdot * dt  # exact integral of a constant joint velocity over one period
            q_meas = q
        else:
            sample = plant.advance(t, dt, cmd.q_ref, cmd.qdot, base_callable)
            q = np.asarray(sample.q, dtype=float)
            q_meas = np.asarray(sample.q_measured, dtype=float)
            valve[k] = sample.valve_command
            pump[k] = float(sample.pump_flow)
        if not np.all(np.isfinite(q)):
            from .errors import IntegrationError

            raise IntegrationError(t, q, "non-finite joint positions")
    wall = _time.perf_counter() - start_wall

    tool_plane = arm.forward_batch(q_true)
    tool_world = np.asarray(mount.arm_to_world(base.pose, tool_plane))
    ref_plane_true = np.asarray(mount.world_to_arm(base.pose, ref_world))
    error_plane = tool_plane - ref_plane_true
    out_of_plane = np.asarray(mount.out_of_plane(base.pose, ref_world))
    heave = base.pose[:, 2] - base.neutral[2]
    heave_est = base.pose_est[:, 2] - base.neutral[2]
    if plant is None:
        pump = _pump_demand(cylinders, q_true, qdot_cmd)
    result = EpisodeResult(
        scenario=scenario,
        time=time,
        reference_world=ref_world,
        tool_world=tool_world,
        error_plane=error_plane,
        q=q_true,
        q_command=q_cmd,
        qdot_command=qdot_cmd,
        heave=heave,
        heave_estimate=heave_est,
        solve_time=solve,
        status=np.asarray(status),
        valve_command=valve,
        joint_lower=np.asarray(arm.lower, dtype=float),
        joint_upper=np.asarray(arm.upper, dtype=float),
        stroke_lower=cylinders.joint_lower.copy(),
        stroke_upper=cylinders.joint_upper.copy(),
        wall_time=wall,
    )
    result.metrics = episode_metrics(
        result, arm, cylinders, pump_flow=pump, out_of_plane=out_of_plane
    )
    return result


def _preview(
    source: str,
    k: int,
    t: float,
    steps: np.ndarray,
    dt: float,
    base: _BaseMotion,
    path: Trajectory,
    mount: Any,
) -> tuple[np.ndarray, np.ndarray]:
    """Arm-frame targets and velocities over the horizon, from the given base preview."""
    times = t + steps * dt
    ref = path.sample(times)
    h = steps.shape[0]
    neutral = np.tile(base.neutral, (h, 1))
    ref_world = np.asarray(mount.arm_to_world(neutral, ref.position))
    vel_world = np.asarray(mount.arm_to_world(neutral, ref.velocity)) - np.asarray(
        mount.arm_to_world(neutral, np.zeros((h, 2)))
    )
    if base.still:
        poses, rates = neutral, np.zeros((h, 6))
    elif source == "mpc-oracle":
        samples = base.motion.sample(times)
        poses, rates = np.asarray(samples.pose), np.asarray(samples.velocity)
    else:
        poses = np.tile(base.pose_est[k], (h, 1))
        rates = np.zeros((h, 6))
        if source == "mpc":
            poses[:, 2] = base.neutral[2] + base.forecast[k, :, 0]
            poses[:, 3:5] = base.forecast[k, :, 1:]
            for axis in (2, 3, 4):
                path_ahead = np.concatenate([[base.pose_est[k, axis]], poses[:, axis]])
                rates[:, axis] = np.gradient(path_ahead, dt)[1:]
    target = np.asarray(mount.world_to_arm(poses, ref_world))
    velocity = np.asarray(mount.world_to_arm_velocity(poses, rates, ref_world, vel_world))
    return target, velocity


def episode_metrics(
    result: EpisodeResult,
    arm: PlanarArm,
    cylinders: CylinderSet,
    *,
    pump_flow: np.ndarray,
    out_of_plane: np.ndarray,
) -> dict[str, float]:
    """The metrics of an episode's time series (definitions in :mod:`redundancy.metrics`).

    Errors are taken after the settling time; limit violations over the whole episode (a
    transient over a limit is still over it); solve times over every controller call.
    """
    sc = result.scenario
    dt = sc.dt
    settled = _m.settled_mask(result.time, sc.settle)
    rms_error, max_error = _m.error_statistics(result.error_plane[settled])
    vertical_error = (result.tool_world - result.reference_world)[settled, 2]
    heave_ratio = _m.residual_heave_ratio(vertical_error, result.heave[settled])
    joints = _m.limit_violations(result.q, arm.lower, arm.upper, dt)
    ext = _extensions(cylinders, result.q)
    strokes = _m.limit_violations(ext, 0.0, cylinders.stroke, dt)
    any_over = (
        np.maximum(arm.lower - result.q, result.q - arm.upper) > _m.VIOLATION_TOLERANCE
    ).any(1) | (np.maximum(-ext, ext - cylinders.stroke) > _m.VIOLATION_TOLERANCE).any(1)
    cmd_joints = _m.limit_violations(result.q_command, arm.lower, arm.upper, dt)
    cmd_ext = _extensions(cylinders, result.q_command)
    cmd_strokes = _m.limit_violations(cmd_ext, 0.0, cylinders.stroke, dt)
    cmd_over = (
        np.maximum(arm.lower - result.q_command, result.q_command - arm.upper)
        > _m.VIOLATION_TOLERANCE
    ).any(1) | (np.maximum(-cmd_ext, cmd_ext - cylinders.stroke) > _m.VIOLATION_TOLERANCE).any(1)
    median, p99 = _m.latency_statistics(result.solve_time)
    saturation = (
        _m.saturation_fraction(result.valve_command)
        if result.valve_command is not None
        else float("nan")
    )
    status = result.status
    return {
        "rms_error_m": rms_error,
        "max_error_m": max_error,
        "out_of_plane_rms_m": float(np.sqrt(np.mean(out_of_plane[settled] ** 2))),
        "residual_heave_ratio": heave_ratio,
        "violation_steps": int(np.count_nonzero(any_over)),
        "violation_max": max(joints.max_excess, strokes.max_excess),
        "violation_time_s": float(np.count_nonzero(any_over) * dt),
        "joint_violation_steps": joints.steps,
        "stroke_violation_steps": strokes.steps,
        "cmd_violation_steps": int(np.count_nonzero(cmd_over)),
        "cmd_violation_max": max(cmd_joints.max_excess, cmd_strokes.max_excess),
        "saturation_fraction": saturation,
        "peak_pump_flow_ratio": float(np.max(np.abs(pump_flow)) / cylinders.supply.pump_flow),
        "relaxed_steps": int(np.count_nonzero(np.isin(status, ["TASK_RELAXED", "LIMITED"]))),
        "failed_steps": int(np.count_nonzero(status == "FAILED")),
        "solve_us_median": median,
        "solve_us_p99": p99,
        "realtime_factor": float(sc.duration / max(result.wall_time, 1e-9)),
    }
