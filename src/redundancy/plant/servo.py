"""Joint servo controllers (sec. 5.2, fig. 5.3-5.5) running at the plant rate.

Each joint has its own loop from the measured joint position to the valve amplifier voltage.
With ``e = q_ref(t) - q_measured`` and ``V_max = 10 V``:

* ``"p"``: ``V = K_p e`` (fig. 5.3, P gain only).
* ``"pi"``: ``V = K_p e + K_i int e`` (fig. 5.3).
* ``"pi-ff"``: PI plus a fixed velocity feed-forward ``V_ff = K_ff qdot_ref`` (fig. 5.4),
  ``K_ff`` from the orifice equation at the nominal (unloaded) pressure drop and mid-range
  lever arm, separately for extending and retracting.
* ``"model"``: PI plus the model-based feed-forward of eq. 5.4-5.6 from the measured
  pressures: ``u = A_1 (dc/dq) qdot_ref / (K_v sqrt(dP))`` with ``dP = P_s - P_1`` when
  extending and ``P_1 - P_T`` when retracting (floored to keep the division finite). The
  measured pressures are low-passed first (first order, 3 Hz by default): fed back
  unfiltered, ``u ~ 1 / sqrt(dP)`` closes a fast positive loop through the oil column (a
  falling ``P_1`` while retracting opens the valve further, which lowers ``P_1`` more), which
  on this plant makes joint 2 oscillate at its ~16 Hz hydraulic mode.

The sum is saturated at ``+-V_max`` (the amplifier's input range); the integrator uses
conditional integration (it holds while the output is saturated and the error would drive it
further) and is itself clamped to ``+-V_max``: the anti-windup.

Gains follow from a chosen position-loop bandwidth ``w_c``: a valve-driven joint is close to
an integrator ``qdot = K_q u``, so ``K_p = w_c / K_q`` (in V per rad or m, times 10 V) puts the
loop crossover at ``w_c``, well below the hydraulic and spool modes (> 25 Hz).
"""

from __future__ import annotations

from dataclasses import dataclass

from .. import _validation as v
from . import _ops as ops

__all__ = [
    "JointServo",
    "SERVO_MODES",
    "servo_law",
]

SERVO_MODES = ("model", "p", "pi", "pi-ff")
"""Joint controller structures, see the module docstring."""


@dataclass(frozen=True)
class JointServo:
    """Settings of the three joint servo loops.

    Attributes:
        mode: One of :data:`SERVO_MODES`.
        bandwidth: Position-loop crossover [rad/s].
        integral_ratio: Integral corner as a fraction of the bandwidth [-]
            (``K_i = K_p * integral_ratio * bandwidth``).
        pressure_floor: Smallest pressure drop used by the model-based feed-forward [Pa].
        pressure_filter: Cut-off of the low-pass on the measured pressures used by the
            model-based feed-forward [Hz].
        voltage_limit: Output saturation [V] (the amplifier input range).
    """

    mode: str = "model"
    bandwidth: float = 15.0
    integral_ratio: float = 0.25
    pressure_floor: float = 3e5
    pressure_filter: float = 3.0
    voltage_limit: float = 10.0

    def validate(self) -> None:
        """Raise UnknownChoiceError / InvalidInputError for bad settings."""
        v.check_choice("servo mode", self.mode, SERVO_MODES)
        v.as_scalar("bandwidth", self.bandwidth, positive=True)
        v.as_scalar("integral_ratio", self.integral_ratio, nonnegative=True)
        v.as_scalar("pressure_floor", self.pressure_floor, positive=True)
        v.as_scalar("pressure_filter", self.pressure_filter, positive=True)
        v.as_scalar("voltage_limit", self.voltage_limit, positive=True)

    @property
    def integrates(self) -> bool:
        """Whether the mode has an integral term."""
        return self.mode != "p"


def servo_law(servo: JointServo, error, integral, feedforward, kp, ki, dt: float):
    """One sample of a joint loop.

    Args:
        servo: Settings (mode, saturation).
        error: Position error ``q_ref - q_measured`` [rad or m].
        integral: Integrator state [V].
        feedforward: Feed-forward voltage [V] (0 for ``"p"`` and ``"pi"``).
        kp: Proportional gain [V/rad or V/m].
        ki: Integral gain [V/(rad s) or V/(m s)].
        dt: Sample period [s].

    Returns:
        ``(voltage, integral_new)``: the saturated output [V] and the updated integrator.
    """
    vmax = servo.voltage_limit
    if not servo.integrates:
        raw = kp * error + feedforward
        return ops.clip(raw, -vmax, vmax), 0.0 * integral
    raw = kp * error + integral + feedforward
    saturated = ops.fabs(raw) >= vmax
    winding = ops.where(saturated, ops.where(error * raw > 0, 1.0, 0.0), 0.0)
    integral_new = ops.clip(integral + (1.0 - winding) * ki * error * dt, -vmax, vmax)
    return ops.clip(raw, -vmax, vmax), integral_new
