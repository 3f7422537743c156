r"""Rigid-body dynamics of the thesis arm on a moving base.

The three links are rigid bodies in the arm plane (the top platform's x-z plane). Their mass
properties are not in the thesis; :class:`ArmInertia` documents the chosen values (a lab arm of
1 m steel box beams). Link 3 is the telescopic bar that slides inside link 2 and carries the
tool at ``L2 + delta`` from the elbow.

Base motion. In a frame ``T`` that translates with the arm mount but does not rotate, the
mount's acceleration acts as extra uniform gravity, and the base's in-plane rotation ``psi``
adds to ``theta1`` (joint 1 sits on the base origin), so with the mass matrix independent of
``theta1``:

.. math::

    M(q)\,(\ddot q + e_1 \dot\omega_n) + c(q, \dot q + e_1 \omega_n) + G(q; g_F) = \tau,

where ``omega_n`` is the base's angular rate about the plane normal, ``c(q, w) = \dot M w -
\tfrac12 \nabla_q (w^T M w)`` the Coriolis/centrifugal vector, and ``g_F`` the in-plane
specific gravity ``P R^T (g - a_mount)`` in the arm frame (``a_mount`` includes the
tangential and centripetal terms of the mount offset). Out-of-plane components are carried by
the joints' bearings and do no work on the planar arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .. import _validation as v

__all__ = [
    "ArmInertia",
    "arm_terms",
    "arm_terms_function",
    "base_frame_terms",
    "base_terms_function",
    "tool_point",
]

GRAVITY = 9.81
"""Standard gravity [m/s^2]."""


@dataclass(frozen=True)
class ArmInertia:
    """Mass properties of the three links (chosen: the thesis gives none).

    Attributes:
        l1: Link 1 length, base to elbow [m].
        l2: Link 2 length, elbow to the tool at ``delta = 0`` [m].
        m1: Link 1 mass [kg] (1 m steel box beam 60x40x3 mm ~ 4.6 kg/m, plus the cylinder
            lugs, the elbow bearing and cylinder 2's body: 15 kg).
        c1: Link 1 centre of mass from joint 1 [m].
        i1: Link 1 inertia about its centre of mass [kg m^2] (uniform bar, m1 l1^2 / 12).
        m2: Link 2 (outer tube with cylinder 3's body) mass [kg].
        c2: Link 2 centre of mass from the elbow [m].
        i2: Link 2 inertia about its centre of mass [kg m^2].
        m3: Link 3 (inner telescopic bar) mass [kg].
        l3: Link 3 length; its far end is the tool point [m].
        i3: Link 3 inertia about its centre of mass [kg m^2].
        payload: Point mass at the tool [kg].
    """

    l1: float = 1.0
    l2: float = 1.0
    m1: float = 15.0
    c1: float = 0.5
    i1: float = 15.0 * 1.0**2 / 12.0
    m2: float = 10.0
    c2: float = 0.45
    i2: float = 10.0 * 1.0**2 / 12.0
    m3: float = 4.0
    l3: float = 0.6
    i3: float = 4.0 * 0.6**2 / 12.0
    payload: float = 1.0

    def validate(self) -> None:
        """Raise InvalidInputError for a non-physical value."""
        for name in ("l1", "l2", "m1", "m2", "m3", "l3"):
            v.as_scalar(name, getattr(self, name), positive=True)
        for name in ("c1", "c2", "i1", "i2", "i3", "payload"):
            v.as_scalar(name, getattr(self, name), nonnegative=True)


def _bodies(inertia: ArmInertia, q):
    """(mass, inertia, position (2,), absolute angle) of each body, in the arm frame."""
    t1, t2, d = q[0], q[1], q[2]
    a1, a2 = t1, t1 + t2
    e1 = ca.vertcat(ca.cos(a1), ca.sin(a1))
    e2 = ca.vertcat(ca.cos(a2), ca.sin(a2))
    elbow = inertia.l1 * e1
    tool = elbow + (inertia.l2 + d) * e2
    return [
        (inertia.m1, inertia.i1, inertia.c1 * e1, a1),
        (inertia.m2, inertia.i2, elbow + inertia.c2 * e2, a2),
        (inertia.m3, inertia.i3, tool - 0.5 * inertia.l3 * e2, a2),
        (inertia.payload, 0.0, tool, a2),
    ]


def arm_terms(inertia: ArmInertia, q, w, g_plane):
    """Mass matrix, velocity terms and gravity of the arm, as CasADi expressions.

    Args:
        inertia: Mass properties.
        q: Joint positions (3,) [rad, rad, m] (SX).
        w: Joint velocities in the non-rotating frame, ``qdot + e1 omega_n`` (SX).
        g_plane: In-plane specific gravity (2,) in the arm frame [m/s^2] (SX).

    Returns:
        ``(M (3, 3), c (3,), G (3,))`` so that ``M qddot_abs + c + G = tau``.
    """
    mass = ca.SX.zeros(3, 3)
    potential = 0
    for m, i, p, angle in _bodies(inertia, q):
        jv = ca.jacobian(p, q)
        jw = ca.jacobian(angle, q)
        mass += m * (jv.T @ jv) + i * (jw.T @ jw)
        potential -= m * ca.dot(g_plane, p)
    mdot_w = ca.jtimes(mass @ w, q, w)  # (dM/dq . w) w
    kinetic_grad = ca.gradient(0.5 * ca.dot(w, mass @ w), q)
    coriolis = mdot_w - kinetic_grad
    gravity = ca.gradient(potential, q)
    return mass, coriolis, gravity


def _rot(roll, pitch, yaw):
    cr, sr = ca.cos(roll), ca.sin(roll)
    cp, sp = ca.cos(pitch), ca.sin(pitch)
    cy, sy = ca.cos(yaw), ca.sin(yaw)
    rz = ca.vertcat(ca.horzcat(cy, -sy, 0), ca.horzcat(sy, cy, 0), ca.horzcat(0, 0, 1))
    ry = ca.vertcat(ca.horzcat(cp, 0, sp), ca.horzcat(0, 1, 0), ca.horzcat(-sp, 0, cp))
    rx = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, cr, -sr), ca.horzcat(0, sr, cr))
    return rz, ry, rx


def base_frame_terms(pose, rate, accel, mount, gravity: float = GRAVITY):
    """In-plane specific gravity and rotation of the arm frame from the platform motion.

    Args:
        pose: Platform pose (x, y, z, roll, pitch, yaw) [m, rad] (SX (6,)).
        rate: Its time derivative [m/s, rad/s].
        accel: Its second time derivative [m/s^2, rad/s^2].
        mount: Arm base offset (3,) in the top-platform frame [m] (numbers or SX).
        gravity: Gravitational acceleration [m/s^2] (world -z) (a number or SX).

    Returns:
        ``(g_plane (2,), omega_n, omega_n_dot)``: specific gravity in the arm frame [m/s^2]
        and the in-plane angular rate [rad/s] and acceleration [rad/s^2] (positive turning the
        arm's X axis towards its Y axis, i.e. about the platform's -y axis).
    """
    roll, pitch, yaw = pose[3], pose[4], pose[5]
    dr, dp, dy = rate[3], rate[4], rate[5]
    ddr, ddp, ddy = accel[3], accel[4], accel[5]
    rz, ry, rx = _rot(roll, pitch, yaw)
    rot = rz @ ry @ rx
    ez = ca.DM([0.0, 0.0, 1.0])
    ay = rz @ ca.DM([0.0, 1.0, 0.0])  # pitch axis in the world
    ax = rz @ ry @ ca.DM([1.0, 0.0, 0.0])  # roll axis in the world
    w_z = dy * ez
    w_zy = w_z + dp * ay
    omega = w_zy + dr * ax
    alpha = ddy * ez + ddp * ay + dp * ca.cross(w_z, ay) + ddr * ax + dr * ca.cross(w_zy, ax)
    r = rot @ ca.vertcat(*mount)
    a_mount = accel[0:3] + ca.cross(alpha, r) + ca.cross(omega, ca.cross(omega, r))
    specific = rot.T @ (ca.vertcat(0.0, 0.0, -gravity) - a_mount)
    g_plane = ca.vertcat(specific[0], specific[2])
    omega_n = -(rot.T @ omega)[1]
    omega_n_dot = -(rot.T @ alpha)[1]
    return g_plane, omega_n, omega_n_dot


def base_terms_function(mount, gravity: float = GRAVITY) -> ca.Function:
    """:func:`base_frame_terms` as a numeric function ``(pose, rate, accel) -> (g, w, wdot)``."""
    mount = v.as_vector("mount", mount, 3)
    pose, rate, accel = ca.SX.sym("pose", 6), ca.SX.sym("rate", 6), ca.SX.sym("accel", 6)
    g, w, wd = base_frame_terms(pose, rate, accel, mount.tolist(), gravity)
    return ca.Function("base_terms", [pose, rate, accel], [g, w, wd])


def arm_terms_function(inertia: ArmInertia) -> ca.Function:
    """:func:`arm_terms` as a numeric CasADi function ``(q, w, g_plane) -> (M, c, G)``."""
    q, w, g = ca.SX.sym("q", 3), ca.SX.sym("w", 3), ca.SX.sym("g", 2)
    return ca.Function("arm_terms", [q, w, g], list(arm_terms(inertia, q, w, g)))


def tool_point(inertia: ArmInertia, q: np.ndarray) -> np.ndarray:
    """Tool point (2,) [m] in the arm frame for joint positions q (3,)."""
    t1, t2, d = (float(x) for x in q)
    return np.array(
        [
            inertia.l1 * np.cos(t1) + (inertia.l2 + d) * np.cos(t1 + t2),
            inertia.l1 * np.sin(t1) + (inertia.l2 + d) * np.sin(t1 + t2),
        ]
    )
