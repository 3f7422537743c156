r"""Differential cylinder with compressible oil, friction and end stops (eq. 3.7-3.11).

Piston-side pressure build-up, with ``V(x) = V_0 + A_1 x`` the oil volume on the piston side
(dead volume of hoses, ports and end caps plus the swept volume):

.. math::

    \dot P_1 = \frac{\beta}{V(x)} \left(Q - A_1 \dot x\right).

The rod side is tied to supply (fig. 3.9) and so sits at ``P_s``. The piston force is
``F = A_1 P_1 - A_2 P_2 = A_1 (P_1 - P_2 / \varphi)`` with ``\varphi = A_1 / A_2``. (Eq. 3.8-3.9
write ``A_1 (P_1 - \varphi P_2)``, which would need ``A_2 = \varphi A_1``; with ``\varphi``
defined as ``A_1 / A_2`` in eq. 3.10 the rod-side term is ``P_2 A_1 / \varphi``.)

Stiffness: with ``beta`` ~1.2 GPa and ``V`` ~0.1 L the oil column is a spring of ~2e7 N/m and,
through the orifice, a first-order pressure mode faster than 1e6 1/s near ``dP = 0``: explicit
integration at 1 kHz is hopeless. :func:`implicit_pressure` takes one backward-Euler step of
the pressure equation in closed form (for a given piston speed), which is unconditionally
stable and conserves oil exactly in the discrete sense:
``(V / beta) (P_1' - P_1) = dt (Q(P_1') - A_1 \dot x')``.
"""

from __future__ import annotations

from . import _ops as ops

__all__ = [
    "chamber_volume",
    "end_stop_force",
    "end_stop_switch",
    "friction_force",
    "friction_slope",
    "implicit_pressure",
    "piston_force",
]


def chamber_volume(x, piston_area: float, dead_volume: float):
    """Piston-side oil volume ``V_0 + A_1 x`` [m^3] at extension ``x`` [m]."""
    return dead_volume + piston_area * x


def piston_force(p_piston, p_rod, piston_area: float, annulus_area: float):
    """Hydraulic force on the piston, positive extending [N] (eq. 3.7)."""
    return piston_area * p_piston - annulus_area * p_rod


def implicit_pressure(
    p_piston,
    u,
    xdot,
    volume,
    dt: float,
    bulk_modulus: float,
    piston_area: float,
    kv: float,
    supply_pressure: float,
    tank_pressure: float = 0.0,
    leakage=0.0,
    rod_pressure=None,
):
    """One backward-Euler step of the piston-side pressure, solved in closed form.

    With ``g = K_v |u|``, ``P_A`` the pressure on the open edge's far side (supply for
    ``u >= 0``, tank otherwise) and ``c = dt beta / V``, the orifice flow is ``g sgn(r)
    sqrt|r|`` with ``r = P_A - P_1'``, and the step ``P_1' = P_1 + c (Q(P_1') - A_1 xdot)``
    becomes ``r + c g sgn(r) sqrt|r| = b`` with ``b = P_A - P_1 + c A_1 xdot``: ``r`` has the
    sign of ``b`` and ``s = sqrt|r|`` is the positive root of ``s^2 + c g s - |b| = 0``.

    Internal leakage ``C_l (P_1' - P_2)`` out of the piston side (to the rod side at ``P_2``)
    adds ``c C_l r`` on the left and ``c C_l (P_A - P_2)`` on the right; dividing by
    ``m = 1 + c C_l`` gives the same equation with ``c / m`` and ``b' = (b + c C_l (P_A -
    P_2)) / m`` (with ``C_l = 0``, ``m = 1``: the same numbers as without leakage).

    Args:
        p_piston: P1 at the start of the step [Pa].
        u: Spool opening over the step, in [-1, 1].
        xdot: Piston speed over the step [m/s].
        volume: Piston-side volume [m^3].
        dt: Step [s].
        bulk_modulus: beta [Pa].
        piston_area: A1 [m^2].
        kv: Valve gain [m^3/s/sqrt(Pa)].
        supply_pressure: Ps [Pa].
        tank_pressure: P_T [Pa].
        leakage: Internal leakage conductance ``C_l`` [m^3/(s Pa)].
        rod_pressure: ``P_2`` the leakage flows to [Pa] (default: supply, the rod side's).

    Returns:
        ``(p_new, flow)``: P1 at the end of the step [Pa] and the valve flow into the piston
        side over the step [m^3/s], consistent with it.
    """
    c = dt * bulk_modulus / volume
    g = kv * ops.fabs(u)
    p_far = ops.where(u >= 0, supply_pressure, tank_pressure)
    p_rod = supply_pressure if rod_pressure is None else rod_pressure
    leak = 1.0 + c * leakage
    b = (p_far - p_piston + c * piston_area * xdot + c * leakage * (p_far - p_rod)) / leak
    c = c / leak
    abs_b = ops.fabs(b)
    cg = c * g
    s = 2.0 * abs_b / (cg + ops.sqrt(cg * cg + 4.0 * abs_b) + 1e-300)
    r = ops.sign(b) * s * s
    p_new = p_far - r
    flow = g * ops.sign(r) * s
    return p_new, flow


def friction_force(xdot, viscous: float, coulomb: float, smoothing_speed: float):
    """Seal friction, opposing motion [N]: viscous plus tanh-smoothed Coulomb."""
    return -(viscous * xdot + coulomb * ops.tanh(xdot / smoothing_speed))


def friction_slope(xdot, viscous: float, coulomb: float, smoothing_speed: float):
    """``-d(friction)/d(xdot)`` [N s/m], always >= 0 (used in the implicit velocity step)."""
    th = ops.tanh(xdot / smoothing_speed)
    return viscous + coulomb * (1.0 - th * th) / smoothing_speed


def end_stop_force(x, xdot, stroke, stiffness: float, damping: float):
    """Contact force of the cylinder's mechanical end stops [N] and the contact mask.

    A stiff spring-damper acts while the piston is beyond either end of ``[0, stroke]``.

    Returns:
        ``(force, in_contact)``; ``in_contact`` is 1.0 while penetrating, else 0.0.
    """
    below = ops.fmax(-x, 0.0)
    above = ops.fmax(x - stroke, 0.0)
    in_contact = ops.where(below + above > 0.0, 1.0, 0.0)
    force = stiffness * (below - above) - damping * xdot * in_contact
    return force, in_contact


def end_stop_switch(u, x, stroke, margin: float):
    """End-stop switches of sec. 5.1: block any command that drives further into a stop.

    Args:
        u: Commanded opening.
        x: Extension [m].
        stroke: Stroke [m].
        margin: Distance from each end at which the switch closes [m].

    Returns:
        ``(u_allowed, engaged)``; ``engaged`` is 1.0 where a command was blocked.
    """
    at_top = ops.where(x >= stroke - margin, 1.0, 0.0)
    at_bottom = ops.where(x <= margin, 1.0, 0.0)
    blocked = ops.where(u > 0, at_top, 0.0) + ops.where(u < 0, at_bottom, 0.0)
    return ops.where(blocked > 0.0, 0.0 * u, u), blocked
