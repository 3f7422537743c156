"""Use a resolver in your own controller: a five-joint planar arm with a three-row task.

The resolvers of :mod:`redundancy` take any ``(m, n)`` task Jacobian; the thesis arm is a
convenience, not a requirement. Here the robot is a planar chain of five revolute joints (links
0.5, 0.4, 0.3, 0.2, 0.1 m) whose task is the tool's position and orientation ``(x, y, phi)``,
so ``m = 3`` and ``n = 5``: two degrees of redundancy. The controller is the usual
closed-loop inverse kinematics: task velocity = reference velocity + gain x task error,
resolved to joint velocities under the joint position and speed limits, integrated over the
control period.

Run it with ``python docs/examples/own_controller.py``; it prints the tracking error, the
closest approach to the joint limits and the statuses the resolver reported.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

import redundancy as rd

LINKS = np.array([0.5, 0.4, 0.3, 0.2, 0.1])  # [m]
LOWER = np.deg2rad([-10.0, -100.0, -100.0, -100.0, -100.0])  # joint limits [rad]
UPPER = np.deg2rad([100.0, 100.0, 100.0, 100.0, 100.0])
SPEED = np.full(5, 1.5)  # joint speed limits [rad/s]


def forward(q: np.ndarray) -> np.ndarray:
    """Task ``(x, y, phi)`` [m, m, rad] of the chain at joint angles ``q`` (5,) [rad]."""
    angles = np.cumsum(q)
    return np.array([LINKS @ np.cos(angles), LINKS @ np.sin(angles), angles[-1]])


def jacobian(q: np.ndarray) -> np.ndarray:
    """``(3, 5)`` task Jacobian of :func:`forward`."""
    angles = np.cumsum(q)
    # joint i moves every link from i on: sum the links' contributions from the tip back
    dx = -np.cumsum((LINKS * np.sin(angles))[::-1])[::-1]
    dy = np.cumsum((LINKS * np.cos(angles))[::-1])[::-1]
    return np.vstack([dx, dy, np.ones(5)])


def reference(t: float) -> tuple[np.ndarray, np.ndarray]:
    """A circle of radius 0.2 m in 4 s with the tool kept at phi = 0.3 rad: pose and rate."""
    w = 2.0 * np.pi / 4.0
    pose = np.array([0.9 + 0.2 * np.cos(w * t), 0.5 + 0.2 * np.sin(w * t), 0.3])
    rate = np.array([-0.2 * w * np.sin(w * t), 0.2 * w * np.cos(w * t), 0.0])
    return pose, rate


def run(method: str = "qp-dls", duration: float = 8.0, dt: float = 0.01, gain: float = 5.0):
    """Track :func:`reference` from a configuration near it; return the run's numbers.

    Returns:
        ``(rms_error, max_error, margin, statuses)``: the RMS and largest task error after the
        first second [m or rad, as one vector norm], the smallest distance of any joint to its
        limits over the run [rad], and how often each :class:`redundancy.Status` came back.
    """
    q = np.deg2rad([60.0, -60.0, -40.0, 20.0, 50.0])
    # The resolver is built once, from the Jacobian's shape and the limit arrays; each step
    # passes the Jacobian of the current configuration.
    resolver = rd.make_resolver(method, jacobian(q), lower=LOWER, upper=UPPER, velocity_limit=SPEED)
    errors, margin, statuses = [], np.inf, Counter()
    for k in range(int(round(duration / dt))):
        t = k * dt
        target, rate = reference(t)
        error = target - forward(q)
        result = resolver.step(q, rate + gain * error, dt, jacobian=jacobian(q))
        statuses[result.status.name] += 1
        q = q + dt * result.qdot  # your plant; here the ideal joint servo
        margin = min(margin, float(np.min(np.minimum(q - LOWER, UPPER - q))))
        if t >= 1.0:
            errors.append(np.linalg.norm(error))
    errors = np.asarray(errors)
    return float(np.sqrt(np.mean(errors**2))), float(errors.max()), margin, dict(statuses)


if __name__ == "__main__":
    for name in ("pinv", "qp-pinv", "qp-dls"):
        rms, peak, margin, statuses = run(name)
        print(
            f"{name:8s} RMS error {rms:.2e}, max {peak:.2e}, "
            f"closest to a joint limit {np.rad2deg(margin):+.2f} deg, statuses {statuses}"
        )
