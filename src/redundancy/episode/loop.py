"""The closed loop of one episode: :func:`run_episode`."""

from __future__ import annotations

import dataclasses
import math
import time as _time

import numpy as np

from .._validation import check_options
from ..actuators import CylinderSet, thesis_cylinders
from ..arm import PlanarArm, thesis_arm
from ..controller import Command, Controller, Observation
from ..errors import IntegrationError, UnreachableError
from ..limits import PlantSignals
from ..motion import ArmMount
from ..mpc import PREVIEW_OF
from ..plant import HydraulicPlant
from ..trajectories import Trajectory, make_trajectory
from .base_motion import true_base_motion
from .controllers import build_controller
from .metrics import episode_metrics, pump_demand
from .preview import PREVIEW_SOURCES, episode_targets
from .result import EpisodeResult
from .scenario import Scenario
from .sensing import sense_base

__all__ = [
    "MOUNT_OFFSET",
    "end_stop_forces",
    "end_stop_forces_batch",
    "initial_configuration",
    "run_episode",
]

MOUNT_OFFSET: tuple[float, float, float] = (0.0, 0.0, 0.0)
"""Arm base in the top-platform frame [m]: at the platform centre."""


def initial_configuration(arm: PlanarArm, point: np.ndarray, cylinders: CylinderSet) -> np.ndarray:
    """IK of the start point, with delta at mid-stroke (or the nearest working value).

    Raises:
        UnreachableError: No configuration inside the limits reaches the point.
    """
    mid = 0.5 * (cylinders.joint_lower[2] + cylinders.joint_upper[2])
    deltas = [mid, *np.linspace(cylinders.joint_lower[2], cylinders.joint_upper[2], 9)]
    for delta in deltas:
        try:
            return arm.inverse(point, delta=float(delta))
        except UnreachableError:
            continue
    raise UnreachableError(point, "no configuration inside the limits reaches the start point")


def end_stop_forces(plant: HydraulicPlant, sample: object) -> np.ndarray:
    r"""End-stop contact force magnitudes ``(3,)`` [N] at the end of a plant interval.

    The plant's stops are spring-dampers beyond either end of the stroke (see
    :func:`redundancy.plant.cylinder.end_stop_force`): with penetration ``p`` and piston
    speed into the stop ``\dot p``, ``F = max(k p + c \dot p, 0)``, ``k``, ``c`` the plant's
    ``stop_stiffness`` and ``stop_damping``; zero off the stops.
    """
    x = np.asarray(sample.cylinder_extension, dtype=float)[None]
    q = np.asarray(sample.q, dtype=float)[None]
    qdot = np.asarray(sample.qdot, dtype=float)[None]
    return end_stop_forces_batch(plant, x, q, qdot)[0]


def end_stop_forces_batch(
    plant: HydraulicPlant, extension: np.ndarray, q: np.ndarray, qdot: np.ndarray
) -> np.ndarray:
    """:func:`end_stop_forces` of ``N`` plant samples at once ``(N, 3)`` [N].

    Args:
        plant: The plant (stop stiffness and damping, strokes, cylinder levers).
        extension: ``(N, 3)`` piston positions in their strokes [m].
        q: ``(N, 3)`` joint positions [rad, rad, m].
        qdot: ``(N, 3)`` joint velocities [rad/s, rad/s, m/s].
    """
    params = plant.parameters
    x = np.asarray(extension, dtype=float)
    stroke = plant.cylinders.stroke
    rate = plant.cylinders.length_rates_batch(np.asarray(q, dtype=float))
    xdot = rate * np.asarray(qdot, dtype=float)
    below, above = np.maximum(-x, 0.0), np.maximum(x - stroke, 0.0)
    speed_in = np.where(below > 0.0, -xdot, np.where(above > 0.0, xdot, 0.0))
    force = params.stop_stiffness * (below + above) + params.stop_damping * speed_in
    return np.where(below + above > 0.0, np.maximum(force, 0.0), 0.0)


def _fault_session(
    scenario: Scenario, arm: PlanarArm, cylinders: CylinderSet, plant: object, n: int
) -> object:
    """The faults, monitors and degraded modes of the episode (:mod:`redundancy.faults`)."""
    from ..faults.session import FaultSession
    from ..limits import working_box
    from ..plant.sensors import Sensors

    lower, upper = working_box(arm, cylinders)
    sensors = Sensors()
    resolution = np.array(
        [sensors.encoder_resolution] * 2 + [sensors.potentiometer_gain * sensors.adc_lsb]
    )
    bandwidth = brake = None
    if plant is not None:
        from .controllers import thesis_servo_model

        bandwidth = np.full(3, plant.parameters.servo.bandwidth)
        brake = thesis_servo_model().braking_accel(1.0)
    return FaultSession(
        scenario.faults, scenario.seed, scenario.dt, n, lower, upper, arm.velocity_limit,
        resolution, plant=plant, bandwidth=bandwidth, brake=brake,
    )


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
        **options: ``backend``: QP backend of the reactive resolvers; ``limits``: the limit
            set, one of :data:`redundancy.episode.controllers.LIMIT_SETS` (default
            ``"auto"``: the plant-aware limits and command guard on the hydraulic plant);
            ``monitor``: run the fault monitors and degraded modes
            (:mod:`redundancy.faults.session`) even without faults (default: only when the
            scenario has faults).

    Returns:
        The episode's time series and metrics.

    Raises:
        RedundancyError: Bad scenario or unknown names (the valid ones are listed).
        IntegrationError: The plant's state left the finite range.
    """
    check_options("run_episode", options, ["backend", "limits", "monitor"])
    monitor = bool(options.pop("monitor", False)) or bool(scenario.faults)
    arm = arm if arm is not None else thesis_arm()
    cylinders = cylinders if cylinders is not None else thesis_cylinders()
    path = (
        trajectory
        if trajectory is not None
        else make_trajectory(scenario.trajectory, scenario.size)
    )
    dt = scenario.dt
    n = scenario.steps
    time = np.arange(n) * dt

    if controller is None:
        controller = build_controller(scenario, arm, cylinders, **options)
    else:
        scenario = dataclasses.replace(scenario, method=controller.name)
    horizon = int(getattr(controller, "horizon", 0) or 0)
    # A controller with a horizon outside the MPC family gets the held estimate.
    preview = PREVIEW_OF.get(scenario.controller, "mpc-nopred")
    assert preview in PREVIEW_SOURCES
    truth = true_base_motion(scenario.sea_state, scenario.seed, dt, n, scenario.warmup)
    sensed = sense_base(truth, scenario, horizon=horizon if preview == "mpc" else 0)
    q0 = initial_configuration(arm, path.start(), cylinders)
    plant = None
    if scenario.plant == "hydraulic":
        plant = HydraulicPlant.thesis(mount=tuple(MOUNT_OFFSET))
    session = _fault_session(scenario, arm, cylinders, plant, n) if monitor else None
    if session is not None:
        sensed = session.sensing(sensed, truth.neutral)
    mount = ArmMount(offset=MOUNT_OFFSET)
    targets = episode_targets(path, time, truth, sensed, mount, horizon=horizon, preview=preview)

    controller.reset(q0.copy())
    base_table = None
    if plant is not None:
        plant.reset(q0.copy())
        base_table = truth.plant_table(plant.dt, scenario.duration)

    q_true = np.empty((n, 3))
    q_cmd = np.empty((n, 3))
    qdot_cmd = np.empty((n, 3))
    solve = np.empty(n)
    status: list[str] = []
    valve = np.zeros((n, 3))
    pump = np.zeros(n)
    saturation = np.zeros((n, 3))
    pump_peak = np.zeros(n)
    # end-of-interval plant state, for the end-stop forces computed once after the loop
    stop_x, stop_q, stop_qdot = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    signals = None
    q = q0.copy()
    q_meas = q0.copy()
    target, target_velocity = targets.target, targets.target_velocity
    preview_target, preview_velocity = targets.preview, targets.preview_velocity
    start_wall = _time.perf_counter()
    for k in range(n):
        t = float(time[k])
        q_true[k] = q
        q_obs = q_meas if session is None else session.observe(k, t, q_meas)
        obs = Observation(
            t,
            dt,
            q_obs,
            target[k],
            target_velocity[k],
            None if preview_target is None else preview_target[k],
            None if preview_velocity is None else preview_velocity[k],
            signals,
        )
        cmd: Command = controller.command(obs)
        segments = None
        if session is not None:
            cmd = session.shape(k, t, cmd, q_obs)
            segments = session.deliver(k, t, cmd)
            session.before_plant(t)
        q_cmd[k] = cmd.q_ref
        qdot_cmd[k] = cmd.qdot
        solve[k] = cmd.solve_time
        name = _status_name(cmd.status)
        status.append(name if session is None else session.status(k, t, name))
        if plant is None:
            if segments is None:
                q = q + cmd.qdot * dt  # exact integral of a constant joint velocity over a period
            else:
                for span, _, rate in segments:
                    q = q + rate * span
            q_meas = q
        else:
            if segments is None:
                sample = plant.advance(t, dt, cmd.q_ref, cmd.qdot, base_table)
                spool = sample.spool_deviation
            else:
                start, spool = t, np.zeros(3)
                for span, ref, rate in segments:
                    sample = plant.advance(start, span, ref, rate, base_table)
                    start = plant.t
                    spool = np.maximum(spool, sample.spool_deviation)
            q = np.asarray(sample.q, dtype=float)
            q_meas = np.asarray(sample.q_measured, dtype=float)
            valve[k] = sample.valve_command
            pump[k] = float(sample.pump_flow)
            saturation[k] = sample.saturation_fraction
            pump_peak[k] = float(sample.peak_pump_flow)
            stop_x[k] = sample.cylinder_extension
            stop_q[k] = sample.q
            stop_qdot[k] = sample.qdot
            signals = PlantSignals(
                np.asarray(sample.p_piston, dtype=float), cmd.q_ref - q_meas, cmd.qdot
            )
            if session is not None:
                session.after_plant(k, float(sample.p_rod[0]), spool)
        if session is not None:
            session.expect(q_obs)
        if not math.isfinite(sum(q.tolist())):  # a NaN or an infinity makes the sum so
            raise IntegrationError(t, q, "non-finite joint positions")
    wall = _time.perf_counter() - start_wall
    stop_force = (
        end_stop_forces_batch(plant, stop_x, stop_q, stop_qdot)
        if plant is not None
        else np.zeros((n, 3))
    )

    ref_world = targets.reference_world
    tool_plane = arm.forward_batch(q_true)
    tool_world = np.asarray(mount.arm_to_world(truth.pose, tool_plane))
    error_plane = tool_plane - np.asarray(mount.world_to_arm(truth.pose, ref_world))
    out_of_plane = np.asarray(mount.out_of_plane(truth.pose, ref_world))
    if plant is None:
        pump = pump_demand(cylinders, q_true, qdot_cmd)
    result = EpisodeResult(
        scenario=scenario,
        time=time,
        reference_world=ref_world,
        tool_world=tool_world,
        error_plane=error_plane,
        q=q_true,
        q_command=q_cmd,
        qdot_command=qdot_cmd,
        heave=truth.heave,
        heave_estimate=sensed.pose[:, 2] - truth.neutral[2],
        solve_time=solve,
        status=np.asarray(status),
        valve_command=valve if plant is not None else None,
        joint_lower=np.asarray(arm.lower, dtype=float),
        joint_upper=np.asarray(arm.upper, dtype=float),
        stroke_lower=cylinders.joint_lower.copy(),
        stroke_upper=cylinders.joint_upper.copy(),
        wall_time=wall,
        platform_pose=truth.pose.copy(),
        platform_pose_estimate=sensed.pose.copy(),
        saturation=saturation if plant is not None else None,
        pump_peak=pump_peak if plant is not None else None,
        end_stop_force=stop_force if plant is not None else None,
        events=[] if session is None else session.events(time),
    )
    result.metrics = episode_metrics(
        result, arm, cylinders, pump_flow=pump, out_of_plane=out_of_plane
    )
    return result
