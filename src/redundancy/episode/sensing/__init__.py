"""What the controller is told about the base motion: estimated pose, rates and forecasts.

A sensing source turns the true motion of an episode (:class:`~..base_motion.BaseTruth`) into a
:class:`SensedBase`: the pose and pose rate the controller uses on the control grid and, for the
predictor MPC, the poses it expects over its horizon. The scenario names the source
(``Scenario.sensing``, see :mod:`.names`):

================ ============================================================================
sensing          what the controller knows
================ ============================================================================
``imu:<grade>``  an IMU of the grade (thesis, legacy, modern, tactical) read by the motion
                 reference unit: the 6-DOF pose, rates, and heave/surge/pitch forecasts
                 (:mod:`.mru`)
``imu-baseline`` the default: the earlier chain (complementary filter + heave Kalman
                 filter on an ADIS16350-like IMU; surge, sway, yaw at neutral),
                 :mod:`.baseline`
``platform``     the motion platform's leg encoders through its forward kinematics, with an
                 AR predictor's forecast (:mod:`.platform`)
``oracle``       the true motion and its true future (:mod:`.oracle`)
================ ============================================================================

Every source is a function ``source(truth, scenario, horizon) -> SensedBase`` in
:data:`SENSING_SOURCES`, keyed by the source kind; :func:`sense_base` looks the scenario's up.
The metrics are always computed on the true motion.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from ..base_motion import BaseTruth
from .baseline import baseline_sensing
from .mru import IMU_SEED_OFFSET, mru_sensing
from .names import (
    BASELINE_IMU,
    DEFAULT_SENSING,
    SENSING_KINDS,
    SensingName,
    parse_sensing,
    sensing_names,
)
from .oracle import oracle_sensing
from .platform import PLATFORM_SEED_OFFSET, platform_sensing
from .sensed import SensedBase

if TYPE_CHECKING:
    from ..scenario import Scenario

__all__ = [
    "BASELINE_IMU",
    "DEFAULT_SENSING",
    "IMU_SEED_OFFSET",
    "PLATFORM_SEED_OFFSET",
    "SENSING_KINDS",
    "SENSING_SOURCES",
    "SensedBase",
    "SensingName",
    "SensingSource",
    "parse_sensing",
    "sense_base",
    "sensing_names",
]

SensingSource = Callable[[BaseTruth, "Scenario", int], SensedBase]
"""``source(truth, scenario, horizon) -> SensedBase``: the source reads what it needs from the
scenario (seed, warm-up, ``sensing`` with its grade)."""

SENSING_SOURCES: dict[str, SensingSource] = {
    "imu": mru_sensing,
    "imu-baseline": baseline_sensing,
    "platform": platform_sensing,
    "oracle": oracle_sensing,
}
"""Sensing sources by kind (:data:`SENSING_KINDS`)."""


def sense_base(
    truth: BaseTruth,
    scenario: Scenario,
    *,
    horizon: int = 0,
) -> SensedBase:
    """The base motion as the scenario's sensing source reports it to the controller.

    Args:
        truth: The episode's true base motion.
        scenario: The episode's scenario (``sensing``, seed, warm-up).
        horizon: Forecast steps wanted per control instant (0: none).

    Raises:
        UnknownChoiceError: Unknown sensing name (the valid ones are listed).
    """
    name = parse_sensing(scenario.sensing)
    return SENSING_SOURCES[name.kind](truth, scenario, max(0, int(horizon)))
