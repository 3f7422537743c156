"""Peer methods from other libraries, run through the same :class:`~redundancy.Controller` API.

``pink`` (differential IK on Pinocchio, the optional extra ``redundancy[pink]``) solves the same
velocity problem as the QP resolvers: a position task on the tool frame with the configuration
and velocity limits, solved by daqp. The thesis arm is built as a Pinocchio model with two
revolute joints about the out-of-plane axis and one prismatic joint along the second link.
"""

from __future__ import annotations

import importlib.util
import time as _time
from typing import Any

import numpy as np

from .._validation import as_scalar
from ..actuators import CylinderSet, thesis_cylinders
from ..arm import PlanarArm
from ..controller import Command, Controller, Observation
from ..episode import Scenario, register_method, registered_methods

__all__ = ["PinkController", "available_peers", "register_peers"]


def available_peers() -> list[str]:
    """Peer methods whose libraries are installed (``"pink"`` needs pink, pinocchio and daqp)."""
    needed = ("pink", "pinocchio", "daqp")
    return ["pink"] if all(importlib.util.find_spec(m) is not None for m in needed) else []


def _pinocchio_model(arm: PlanarArm, lower: np.ndarray, upper: np.ndarray) -> Any:
    """A Pinocchio model of a planar RRP arm in the model's x-y plane, tool frame ``tool``."""
    import pinocchio as pin

    model = pin.Model()
    parent = 0
    placement = pin.SE3.Identity()
    inertia = pin.Inertia(1.0, np.zeros(3), np.eye(3) * 1e-2)
    for joint, lo, hi, vmax in zip(arm.joints, lower, upper, arm.velocity_limit, strict=True):
        if joint.kind == "revolute":
            jmodel = pin.JointModelRZ()
        else:
            jmodel = pin.JointModelPX()
        jid = model.addJoint(
            parent,
            jmodel,
            placement,
            joint.name,
            np.array([1e3]),  # effort limit (unused by kinematic IK)
            np.array([vmax]),
            np.array([lo]),
            np.array([hi]),
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
        placement = pin.SE3(np.eye(3), np.array([joint.length, 0.0, 0.0]))
    model.addFrame(pin.Frame("tool", parent, 0, placement, pin.FrameType.OP_FRAME))
    return model


class PinkController(Controller):
    """Pink differential IK (daqp) with the same closed-loop task velocity as the resolvers.

    The pink ``FrameTask`` on the tool is given the target ``f(q) + dt (xdot* + K e)`` as its
    position (unit position cost, zero orientation cost, gain 1), so one pink step asks for the
    same tool displacement as :class:`~redundancy.controller.ResolverController`.

    Pink's configuration limit is given the joint limits intersected with the cylinder-stroke
    limits mapped to joint space (pink has no stroke limit of its own), and its velocity limit
    the arm's joint speed limits; flow limits have no pink counterpart.

    Args:
        arm: The arm (revolute-revolute-prismatic).
        gain: Task-space gain ``K`` [1/s].
        cylinders: Cylinders whose strokes tighten the joint box (default: the thesis ones).
    """

    name = "pink"

    def __init__(
        self, arm: PlanarArm, gain: float = 5.0, cylinders: CylinderSet | None = None
    ) -> None:
        import pink

        self._pink = pink
        self.arm = arm
        self.gain = as_scalar("gain", gain, nonnegative=True)
        cylinders = cylinders if cylinders is not None else thesis_cylinders()
        lower = np.maximum(arm.lower, cylinders.joint_lower)
        upper = np.minimum(arm.upper, cylinders.joint_upper)
        self.model = _pinocchio_model(arm, lower, upper)
        self.data = self.model.createData()
        self.task = pink.tasks.FrameTask("tool", position_cost=1.0, orientation_cost=0.0)
        self.limits = [
            pink.limits.ConfigurationLimit(self.model),
            pink.limits.VelocityLimit(self.model),
        ]
        self.configuration = pink.Configuration(self.model, self.data, 0.5 * (lower + upper))

    def reset(self, q0: np.ndarray) -> None:
        """Start from ``q0``."""
        self.configuration = self._pink.Configuration(
            self.model, self.data, np.asarray(q0, dtype=float).copy()
        )

    def command(self, obs: Observation) -> Command:
        """One pink IK step towards ``f(q) + dt (target_velocity + K (target - f(q)))``."""
        pink = self._pink
        start = _time.perf_counter()
        q = np.asarray(obs.q, dtype=float)
        self.configuration.update(q.copy())
        tool = self.arm.forward(q)
        step = obs.dt * (obs.target_velocity + self.gain * (obs.target - tool))
        goal = np.array([tool[0] + step[0], tool[1] + step[1], 0.0])
        pose = self.configuration.get_transform_frame_to_world("tool").copy()
        pose.translation = goal
        self.task.set_target(pose)
        status = "MET"
        try:
            velocity = pink.solve_ik(
                self.configuration,
                [self.task],
                obs.dt,
                solver="daqp",
                limits=self.limits,
                safety_break=False,
            )
            velocity = np.asarray(velocity, dtype=float)
            if not np.all(np.isfinite(velocity)):
                raise ValueError("non-finite velocity")
            achieved = self.arm.jacobian(q) @ velocity * obs.dt
            if np.linalg.norm(achieved - step) > 1e-6 * max(1.0, float(np.linalg.norm(step))):
                status = "LIMITED"
        except Exception:  # pink raises NoSolutionFound or solver errors: hold still instead
            velocity = np.zeros_like(q)
            status = "FAILED"
        elapsed = _time.perf_counter() - start
        return Command(velocity, q + velocity * obs.dt, status, elapsed)


def _pink_factory(scenario: Scenario, arm: PlanarArm, cylinders: CylinderSet) -> Controller:
    return PinkController(arm, gain=scenario.gain, cylinders=cylinders)


def register_peers() -> list[str]:
    """Register the installed peer methods with the episode runner (kinematic plant only).

    Called when :mod:`redundancy.bench` is imported; calling it again is harmless.

    Returns:
        The peer methods now registered.
    """
    peers = available_peers()
    for name in peers:
        if name not in registered_methods():
            register_method(name, _pink_factory, plants=("kinematic",))
    return peers
