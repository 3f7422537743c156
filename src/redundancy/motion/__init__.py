"""Motion source: waves, the Stewart platform the arm stands on, and the IMU riding on it.

* Waves: :func:`jonswap_spectrum`, :func:`pierson_moskowitz_spectrum`, :func:`froude_scale`,
  the lab-scale :data:`SEA_STATES` (:func:`sea_state`); an irregular sea is a continuous-spectrum
  record (:class:`DirectionalSea`: FFT synthesis with Rayleigh amplitudes, component spacing
  ``<= 1 / record length``, the JONSWAP tail to 10 f_p, cos-2s spreading); a regular wave is
  one line (:func:`wave_components`).
* :func:`platform_motion`: 6-DOF pose, velocity and acceleration of the top platform from a sea
  state through documented response operators, limited to the leg strokes, evaluable anywhere
  in its record (:class:`HermiteRecord`), with the cross-spectral density it is a sample of
  (:meth:`PlatformMotion.cross_spectrum`).
* :class:`StewartPlatform`: the thesis geometry (eq. 2.1-2.13), IK, IK Jacobian, Newton FK,
  workspace checks and drawing (:func:`draw_platform`, :func:`draw_joint_layout`).
* :class:`PlatformSensor`: the platform's own pose from its leg-length encoders (noise,
  quantisation, forward kinematics at the controller's rate, latency, causal velocity).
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
from .platform_sensor import PlatformReading, PlatformSensor, PlatformSensorData
from .record import HermiteRecord
from .rotation import body_rates, rotation_matrix
from .sea_states import SEA_STATES, SeaState, sea_state
from .spectral_sea import DirectionalSea, spreading_moments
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
    "DirectionalSea",
    "GRAVITY",
    "HermiteRecord",
    "IMU_GRADES",
    "Imu",
    "ImuData",
    "ImuSpec",
    "MotionSamples",
    "PlatformMotion",
    "PlatformReading",
    "PlatformSensor",
    "PlatformSensorData",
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
    "spreading_moments",
    "thesis_heave_case",
    "wave_components",
]
