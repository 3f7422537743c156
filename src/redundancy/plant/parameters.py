"""Physical and numerical parameters of the hydraulic plant, with their sources.

Given by the thesis: supply 70 bar with the rod sides tied to it (sec. 3.3, 6.1), the cylinder
bodies (App. C), the valve rating through :class:`redundancy.actuators.HydraulicSupply`, the
amplifier (sec. 5.1) and the sensors (sec. 5.1). Chosen here (the thesis does not give them):

* bulk modulus 1.2 GPa: mineral oil with a little entrained air and hose compliance;
* dead volume 0.1 L per piston side: 1.5 m of 8 mm hose (75 cm^3) plus valve ports and the
  cylinder end cap (25 cm^3);
* seal friction 150 N Coulomb (tanh-smoothed over 5 mm/s) and 1500 N s/m viscous, usual for
  a 40 mm cylinder at 70 bar;
* end stops 2e7 N/m and 2e4 N s/m, with the switches of sec. 5.1 closing 1 mm before each end;
* spool 80 Hz, damping 0.7 (see :mod:`.valve`); link masses in :class:`.dynamics.ArmInertia`.

The healthy machine has every valve's flow scale at 1, no stuck spool and no internal leakage;
:mod:`redundancy.faults` changes those entries of a running plant
(:meth:`redundancy.plant.HydraulicPlant.set_step_values`) to model a worn or blocked valve, a
stuck spool and a leaking piston seal.

Integration (see :mod:`redundancy.plant.model`): 1 kHz by default.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .. import _validation as v
from ..errors import InvalidInputError
from .dynamics import GRAVITY, ArmInertia
from .sensors import Sensors
from .servo import JointServo
from .valve import Amplifier, SpoolDynamics

__all__ = ["PlantParameters"]


@dataclass(frozen=True)
class PlantParameters:
    """Everything the plant model needs besides the arm and cylinder geometry.

    Attributes:
        rate: Plant (integration and joint-servo) rate [Hz].
        bulk_modulus: Effective oil bulk modulus beta [Pa].
        dead_volume: Piston-side volume at zero extension [m^3].
        viscous_friction: Viscous seal friction [N s/m].
        coulomb_friction: Coulomb seal friction [N].
        friction_smoothing: Speed over which Coulomb friction builds up (tanh) [m/s].
        stop_stiffness: End-stop contact stiffness [N/m].
        stop_damping: End-stop contact damping [N s/m].
        switch_margin: End-stop switches close this far before each end [m].
        min_pressure: Floor of the piston-side pressure (cavitation) [Pa, gauge].
        gravity: Gravitational acceleration [m/s^2].
        mount: Arm base offset in the top-platform frame [m] (the ``ArmMount`` offset).
        spool: Spool dynamics.
        amplifier: Servo amplifier.
        sensors: Joint and pressure sensors.
        servo: Joint servo loops.
        inertia: Link mass properties.
        valve_flow_scale: Flow of each valve as a fraction of the healthy valve's at the same
            spool opening and pressure drop [-] (1: healthy; a worn or partly blocked valve
            has less).
        valve_stuck: 1.0 where a valve's spool is stuck at ``valve_stuck_opening``, whatever
            its command, else 0.0.
        valve_stuck_opening: Opening of a stuck spool, in [-1, 1].
        leakage: Internal leakage conductance of each cylinder from the piston side to the
            rod side, ``Q_leak = C_l (P_1 - P_2)`` [m^3/(s Pa)] (0: tight seals).
        port_blocked: 1.0 where a cylinder's port-blocking valve is closed, else 0.0. It is
            the load-holding valve between the servo valve and the piston side that an
            emergency stop closes: no oil passes the servo valve to or from that piston side,
            whatever the spool does, and the cylinder holds its load on the trapped oil.
    """

    rate: float = 1000.0
    bulk_modulus: float = 1.2e9
    dead_volume: float = 1.0e-4
    viscous_friction: float = 1500.0
    coulomb_friction: float = 150.0
    friction_smoothing: float = 5e-3
    stop_stiffness: float = 2e7
    stop_damping: float = 2e4
    switch_margin: float = 1e-3
    min_pressure: float = 0.0
    gravity: float = GRAVITY
    mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    spool: SpoolDynamics = field(default_factory=SpoolDynamics)
    amplifier: Amplifier = field(default_factory=Amplifier)
    sensors: Sensors = field(default_factory=Sensors)
    servo: JointServo = field(default_factory=JointServo)
    inertia: ArmInertia = field(default_factory=ArmInertia)
    valve_flow_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    valve_stuck: tuple[float, float, float] = (0.0, 0.0, 0.0)
    valve_stuck_opening: tuple[float, float, float] = (0.0, 0.0, 0.0)
    leakage: tuple[float, float, float] = (0.0, 0.0, 0.0)
    port_blocked: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def dt(self) -> float:
        """Integration step [s]."""
        return 1.0 / self.rate

    def validate(self) -> None:
        """Raise InvalidInputError / UnknownChoiceError for a non-physical setting."""
        v.as_scalar("rate", self.rate, low=1000.0, high=1e6)
        v.as_scalar("bulk_modulus", self.bulk_modulus, positive=True)
        v.as_scalar("dead_volume", self.dead_volume, positive=True)
        for name in ("viscous_friction", "coulomb_friction", "stop_damping", "switch_margin"):
            v.as_scalar(name, getattr(self, name), nonnegative=True)
        v.as_scalar("friction_smoothing", self.friction_smoothing, positive=True)
        v.as_scalar("stop_stiffness", self.stop_stiffness, positive=True)
        v.as_scalar("min_pressure", self.min_pressure)
        v.as_scalar("gravity", self.gravity, nonnegative=True)
        v.as_vector("mount", self.mount, 3)
        v.as_scalar("spool.frequency", self.spool.frequency, positive=True)
        v.as_scalar("spool.damping", self.spool.damping, positive=True)
        v.as_scalar("amplifier.voltage_limit", self.amplifier.voltage_limit, positive=True)
        v.as_scalar("amplifier.current_limit", self.amplifier.current_limit, positive=True)
        self.sensors.validate()
        self.servo.validate()
        self.inertia.validate()
        for scale in v.as_vector("valve_flow_scale", self.valve_flow_scale, 3):
            v.as_scalar("valve_flow_scale", scale, low=0.0, high=1.0)
        for flag in v.as_vector("valve_stuck", self.valve_stuck, 3):
            if flag not in (0.0, 1.0):
                raise InvalidInputError("valve_stuck", f"expected 0.0 or 1.0 per valve, got {flag}")
        for flag in v.as_vector("port_blocked", self.port_blocked, 3):
            if flag not in (0.0, 1.0):
                raise InvalidInputError(
                    "port_blocked", f"expected 0.0 or 1.0 per cylinder, got {flag}"
                )
        for opening in v.as_vector("valve_stuck_opening", self.valve_stuck_opening, 3):
            v.as_scalar("valve_stuck_opening", opening, low=-1.0, high=1.0)
        for conductance in v.as_vector("leakage", self.leakage, 3):
            v.as_scalar("leakage", conductance, nonnegative=True)
