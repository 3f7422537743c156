r"""Servo valve of the thesis circuit (fig. 3.9): amplifier, spool dynamics and orifice flow.

Each cylinder's rod side is tied to supply; its piston side goes through one metering edge of a
servo valve: for a positive opening ``u`` oil flows from supply to the piston side, for a
negative opening from the piston side to tank. With the orifice equation (eq. 3.6)

.. math::

    Q = K_v\,u\,\mathrm{sgn}(\Delta p)\sqrt{|\Delta p|}, \qquad
    \Delta p = \begin{cases} P_s - P_1 & u \ge 0 \\ P_1 - P_T & u < 0 \end{cases}

(positive ``Q`` fills the piston side). The signed square root lets oil flow backwards through
an open edge when the load pushes the piston-side pressure above supply. ``K_v`` comes from the
no-load flow test (eq. 3.5): ``K_v = Q_NL / sqrt(Ps / 2)``.

The spool follows its amplifier current as a second-order system (natural frequency ~80 Hz,
damping 0.7, typical of small servo valves; the thesis does not state the valve), discretised
exactly for a zero-order-held input, so it is exact at any step size. The amplifier of sec. 5.1
maps +-10 V to +-100 mA and saturates there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from .. import _validation as v
from . import _ops as ops

__all__ = [
    "Amplifier",
    "SpoolDynamics",
    "orifice_flow",
    "orifice_flow_derivative",
    "valve_gain",
]


def valve_gain(no_load_flow: float, supply_pressure: float) -> float:
    """``K_v = Q_NL / sqrt(Ps / 2)`` [m^3/s/sqrt(Pa)] (eq. 3.5).

    Args:
        no_load_flow: Q_NL, the flow at full opening in the no-load test [m^3/s].
        supply_pressure: Ps of that test [Pa]; half of it drops over each metering edge.
    """
    q_nl = v.as_scalar("no_load_flow", no_load_flow, positive=True)
    ps = v.as_scalar("supply_pressure", supply_pressure, positive=True)
    return q_nl / math.sqrt(ps / 2.0)


def orifice_flow(u, p_piston, kv: float, supply_pressure: float, tank_pressure: float = 0.0):
    """Flow into the piston side through the valve [m^3/s] (eq. 3.6 with the fig. 3.9 edges).

    Args:
        u: Spool opening in [-1, 1] (array or CasADi expression).
        p_piston: Piston-side pressure P1 [Pa].
        kv: Valve gain [m^3/s/sqrt(Pa)].
        supply_pressure: Ps [Pa].
        tank_pressure: P_T [Pa].
    """
    dp = ops.where(u >= 0, supply_pressure - p_piston, p_piston - tank_pressure)
    return kv * u * ops.sign(dp) * ops.sqrt(ops.fabs(dp))


def orifice_flow_derivative(
    u, p_piston, kv: float, supply_pressure: float, tank_pressure: float = 0.0, floor: float = 1e5
):
    """dQ/dP1 of :func:`orifice_flow` [m^3/s/Pa], always <= 0.

    The pressure drop is floored at ``floor`` [Pa] where the exact slope is infinite; the plant
    uses this slope only to linearise the velocity-pressure coupling, not to move the pressure.
    """
    dp = ops.where(u >= 0, supply_pressure - p_piston, p_piston - tank_pressure)
    return -kv * ops.fabs(u) / (2.0 * ops.sqrt(ops.fmax(ops.fabs(dp), floor)))


@dataclass(frozen=True)
class Amplifier:
    """The +-10 V to +-100 mA servo amplifier of sec. 5.1 (fig. 5.1-5.2), linear, saturating.

    Attributes:
        voltage_limit: Input range [V].
        current_limit: Output range [A]; full current is full spool opening.
    """

    voltage_limit: float = 10.0
    current_limit: float = 0.1

    @property
    def transconductance(self) -> float:
        """Output current per input volt [A/V] (10 mA/V)."""
        return self.current_limit / self.voltage_limit

    def current(self, voltage):
        """Output current [A] for input ``voltage`` [V], saturated at the current limit."""
        return ops.clip(self.transconductance * voltage, -self.current_limit, self.current_limit)

    def opening(self, voltage):
        """Spool opening demand in [-1, 1]: current over its limit."""
        return self.current(voltage) / self.current_limit


@dataclass(frozen=True)
class SpoolDynamics:
    """Second-order spool: ``x'' + 2 zeta w x' + w^2 x = w^2 u`` with ``x`` in [-1, 1].

    Attributes:
        frequency: Natural frequency [Hz].
        damping: Damping ratio [-].
    """

    frequency: float = 80.0
    damping: float = 0.7

    def discretise(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact zero-order-hold discretisation ``s' = A s + B u`` of ``s = (x, x')``.

        Returns:
            ``A`` (2, 2) and ``B`` (2,) for step ``dt`` [s].
        """
        dt = v.as_scalar("dt", dt, positive=True)
        w = 2.0 * math.pi * v.as_scalar("frequency", self.frequency, positive=True)
        z = v.as_scalar("damping", self.damping, positive=True)
        a = np.array([[0.0, 1.0, 0.0], [-w * w, -2.0 * z * w, w * w], [0.0, 0.0, 0.0]])
        phi = expm(a * dt)
        return phi[:2, :2].copy(), phi[:2, 2].copy()
