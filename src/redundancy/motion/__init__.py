"""Motion source: waves, the Stewart platform the arm stands on, and the IMU riding on it.

* Waves: :func:`jonswap_spectrum`, :func:`pierson_moskowitz_spectrum`, :func:`froude_scale`,
  the lab-scale :data:`SEA_STATES` (:func:`sea_state`), and :func:`wave_components`, the
  seeded harmonic decomposition with analytic elevation and derivatives.
* :func:`platform_motion`: 6-DOF pose, velocity and acceleration of the top platform from a sea
  state through documented response operators, limited to the leg strokes.
* :class:`StewartPlatform`: the thesis geometry (eq. 2.1-2.13), IK, IK Jacobian, Newton FK,
  workspace checks and drawing (:func:`draw_platform`, :func:`draw_joint_layout`).
* :class:`ArmMount`: the arm-base frame on the top platform and its world transforms.
* :class:`Imu`: specific force and angular rate, ADIS16350-like or of a grade of DESIGN.md
  (:meth:`Imu.grade`, :data:`IMU_GRADES`, :class:`ImuSpec`); :func:`thesis_heave_case` is
  the sec. 4.2 heave-estimation case.

Pose convention: ``(x, y, z, roll, pitch, yaw)`` [m, rad] of the top platform in the world,
``R = Rz(yaw) Ry(pitch) Rx(roll)``, world z up; heave is ``z - neutral_height``.
"""

from .drawing import draw_joint_layout, draw_platform
from .imu import IMU_GRADES, Imu, ImuData, ImuSpec, imu_spec
from .mount import ArmMount
from .platform_motion import MotionSamples, PlatformMotion, platform_motion
from .rotation import body_rates, rotation_matrix
from .sea_states import SEA_STATES, SeaState, sea_state
from .stewart import StewartPlatform
from .tabulated import TabulatedMotion
from .thesis_case import ThesisHeaveCase, thesis_heave_case
from .waves import (
    GRAVITY,
    WaveComponents,
    froude_scale,
    jonswap_spectrum,
    pierson_moskowitz_spectrum,
    wave_components,
)

__all__ = [
    "ArmMount",
    "GRAVITY",
    "IMU_GRADES",
    "Imu",
    "ImuData",
    "ImuSpec",
    "MotionSamples",
    "PlatformMotion",
    "SEA_STATES",
    "SeaState",
    "StewartPlatform",
    "TabulatedMotion",
    "ThesisHeaveCase",
    "WaveComponents",
    "body_rates",
    "draw_joint_layout",
    "draw_platform",
    "froude_scale",
    "imu_spec",
    "jonswap_spectrum",
    "pierson_moskowitz_spectrum",
    "platform_motion",
    "rotation_matrix",
    "sea_state",
    "thesis_heave_case",
    "wave_components",
]
