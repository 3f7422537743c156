"""Hydraulic plant of the thesis arm on its moving base.

Servo valves and their amplifiers (:mod:`.valve`), cylinders with compressible oil, friction
and end stops (:mod:`.cylinder`), rigid-body arm dynamics with base motion (:mod:`.dynamics`),
sensors (:mod:`.sensors`), joint servo loops (:mod:`.servo`), all stepped at a fixed rate by a
compiled, stiff-stable integrator (:mod:`.model`, :mod:`.engine`) behind the episode interface
of :class:`HydraulicPlant` and :class:`BatchHydraulicPlant` (:mod:`.plant`).
"""

from .dynamics import ArmInertia
from .identify import ServoModel, identify_servo
from .parameters import PlantParameters
from .plant import BatchHydraulicPlant, HydraulicPlant, PlantSample
from .sensors import Sensors
from .servo import SERVO_MODES, JointServo
from .valve import Amplifier, SpoolDynamics, orifice_flow, valve_gain

__all__ = [
    "Amplifier",
    "ArmInertia",
    "BatchHydraulicPlant",
    "HydraulicPlant",
    "JointServo",
    "PlantParameters",
    "PlantSample",
    "SERVO_MODES",
    "Sensors",
    "ServoModel",
    "SpoolDynamics",
    "identify_servo",
    "orifice_flow",
    "valve_gain",
]
