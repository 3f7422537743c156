"""Names of the sensing sources: ``imu:<grade>``, ``imu-baseline``, ``platform``, ``oracle``.

A sensing name is a source, and for the IMU source a grade after a colon
(:data:`redundancy.motion.IMU_GRADES`: ``thesis``, ``legacy``, ``modern``, ``tactical``).
:func:`parse_sensing` checks a name and splits it; an unknown name raises
:class:`~redundancy.errors.UnknownChoiceError` listing every valid one.

The default, :data:`DEFAULT_SENSING` = ``"imu-baseline"``, is the sensor the thesis's lab has
(an ADIS16350-class MEMS IMU) read by the earlier chain (complementary filter and heave Kalman
filter): what a controller on that rig can know in real time. It is the default rather than
``imu:legacy`` (the same grade through the motion reference unit) because the unit's reported
real-time heave is still far from its own forecast (14 % of the heave off on ``imu:modern``
against a causal bound of 2 %, while its one-step forecast is ~1 mm off), which the MPC,
combining the two, pays for: hydraulic, moderate sea, 20 s, residual heave 333-354 % with
``imu:legacy`` against 12 % for ``qp-dls``. ``platform`` (the motion platform's own leg
encoders) and ``oracle`` (the true motion) are references that separate the sensing from the
control; ``imu:modern`` and ``imu:tactical`` show what a better sensor buys.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import UnknownChoiceError
from ...motion import IMU_GRADES

__all__ = [
    "BASELINE_IMU",
    "DEFAULT_SENSING",
    "SENSING_KINDS",
    "SensingName",
    "parse_sensing",
    "sensing_names",
]

SENSING_KINDS: tuple[str, ...] = ("imu", "imu-baseline", "platform", "oracle")
"""Source kinds: the motion reference unit on an IMU of a grade, the earlier IMU chain (a
baseline), the platform's leg encoders, the true motion."""

DEFAULT_SENSING = "imu-baseline"
"""The sensing episodes use unless told otherwise (module docstring: why)."""

BASELINE_IMU = "adis16350"
"""The ``imu`` column of the baseline chain: the ADIS16350-like sensor of
:meth:`redundancy.motion.Imu.adis16350` (not one of the grades)."""


@dataclass(frozen=True)
class SensingName:
    """A parsed sensing name.

    Attributes:
        name: The full name, e.g. ``"imu:modern"``.
        kind: One of :data:`SENSING_KINDS`.
        grade: The IMU grade for ``kind == "imu"``, else ``""``.
    """

    name: str
    kind: str
    grade: str

    @property
    def imu(self) -> str:
        """The ``imu`` column of ``results.csv``: the grade, the baseline's sensor, or ``""``."""
        if self.kind == "imu":
            return self.grade
        return BASELINE_IMU if self.kind == "imu-baseline" else ""


def sensing_names() -> list[str]:
    """Every valid sensing name: ``imu:<grade>`` per grade, then the other sources."""
    return [f"imu:{grade}" for grade in IMU_GRADES] + [k for k in SENSING_KINDS if k != "imu"]


def parse_sensing(name: object) -> SensingName:
    """Check a sensing name and split it into its source kind and IMU grade.

    Args:
        name: ``"imu:<grade>"``, ``"imu-baseline"``, ``"platform"`` or ``"oracle"``.

    Raises:
        UnknownChoiceError: Anything else (every valid name is listed).
    """
    if isinstance(name, str):
        kind, _, grade = name.partition(":")
        if kind == "imu" and grade in IMU_GRADES:
            return SensingName(name, kind, grade)
        if kind in SENSING_KINDS and kind != "imu" and not grade and ":" not in name:
            return SensingName(name, kind, "")
    raise UnknownChoiceError("sensing", name, sensing_names())
