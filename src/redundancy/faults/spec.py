r"""Typed fault descriptions (:class:`Fault`) and their compact text form.

A fault is a kind, an onset and a duration on the episode clock [s], a size in the kind's unit
and a target (an IMU axis, a joint, a valve). The text form, used on the command line
(``redundancy bench --faults``) and in the ``faults`` column of ``results.csv``, is::

    KIND[:SIZE][/TARGET]@ONSET[+DURATION]

with several faults joined by commas, e.g. ``imu-dropout@10+2``,
``supply-drop:0.5@10+5``, ``valve-stuck:0.2/1@8+1,jitter:0.5@3+4``. ``SIZE`` and ``TARGET``
default to the kind's (table below); without ``+DURATION`` the fault lasts to the end of the
episode.

=================== ======== ==================================== ========= ===============
kind                group    size                                 default   target (default)
=================== ======== ==================================== ========= ===============
``imu-dropout``     imu      (none)                               0         (all channels)
``imu-frozen``      imu      (none): every channel holds its last 0         (all channels)
                             sample before the onset
``imu-accel-bias``  imu      accelerometer bias step [m/s^2]      2.0       axis 0-2 (2: z)
``imu-gyro-bias``   imu      gyro bias step [rad/s]               0.1       axis 0-2 (1: y)
``imu-saturation``  imu      accelerometer range [m/s^2]          5.0       (all axes)
``imu-spikes``      imu      spike height [m/s^2], one sample in  5.0       axis 0-2 (2: z)
                             twenty on average
``joint-jump``      joint    reading offset [rad or m]            0.05      joint 0-2 (1)
``joint-stuck``     joint    (none): reading held at its value    0         joint 0-2 (1)
                             at the onset
``joint-noise``     joint    noise standard deviation [rad or m]  0.005     joint 0-2 (2)
``supply-drop``     hydraul. supply pressure, fraction of nominal 0.5       (the supply)
``valve-stuck``     hydraul. spool opening it sticks at [-1, 1]   0.2       valve 0-2 (1)
``valve-gain``      hydraul. flow as a fraction of a healthy      0.3       valve 0-2 (1)
                             valve's [0, 1]
``leakage``         hydraul. internal leakage piston to rod side  0.1       cylinder 0-2 (1)
                             [L/(min bar)]
``overrun``         timing   periods each command arrives late    1         (the controller)
``jitter``          timing   largest delay, fraction of a period  0.5       (the controller)
=================== ======== ==================================== ========= ===============

Bad text raises :class:`~redundancy.errors.InvalidInputError` naming the part that is wrong and
the valid kinds.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass

from ..errors import InvalidInputError

__all__ = [
    "FAULT_GROUPS",
    "FAULT_KINDS",
    "Fault",
    "FaultKind",
    "as_faults",
    "check_scenario_faults",
    "format_faults",
    "parse_faults",
]

FAULT_GROUPS: tuple[str, ...] = ("imu", "joint", "hydraulic", "timing")
"""What a fault acts on: the IMU, the joint sensors, the hydraulics, the controller's timing."""


@dataclass(frozen=True)
class FaultKind:
    """What one fault kind means.

    Attributes:
        name: Its name in the text form.
        group: One of :data:`FAULT_GROUPS`.
        unit: Unit of the size (``""``: the kind has no size).
        default_size: Size when the text gives none.
        low, high: Admissible sizes (inclusive).
        default_target: Target index when the text gives none (``-1``: the kind takes none).
        targets: Number of valid targets (``0``: none).
    """

    name: str
    group: str
    unit: str
    default_size: float
    low: float
    high: float
    default_target: int = -1
    targets: int = 0


FAULT_KINDS: dict[str, FaultKind] = {
    k.name: k
    for k in (
        FaultKind("imu-dropout", "imu", "", 0.0, 0.0, 0.0),
        FaultKind("imu-frozen", "imu", "", 0.0, 0.0, 0.0),
        FaultKind("imu-accel-bias", "imu", "m/s^2", 2.0, -50.0, 50.0, 2, 3),
        FaultKind("imu-gyro-bias", "imu", "rad/s", 0.1, -5.0, 5.0, 1, 3),
        FaultKind("imu-saturation", "imu", "m/s^2", 5.0, 0.1, 100.0),
        FaultKind("imu-spikes", "imu", "m/s^2", 5.0, -100.0, 100.0, 2, 3),
        FaultKind("joint-jump", "joint", "rad or m", 0.05, -1.0, 1.0, 1, 3),
        FaultKind("joint-stuck", "joint", "", 0.0, 0.0, 0.0, 1, 3),
        FaultKind("joint-noise", "joint", "rad or m", 0.005, 0.0, 0.5, 2, 3),
        FaultKind("supply-drop", "hydraulic", "fraction", 0.5, 0.05, 1.0),
        FaultKind("valve-stuck", "hydraulic", "opening", 0.2, -1.0, 1.0, 1, 3),
        FaultKind("valve-gain", "hydraulic", "fraction", 0.3, 0.0, 1.0, 1, 3),
        FaultKind("leakage", "hydraulic", "L/(min bar)", 0.1, 0.0, 10.0, 1, 3),
        FaultKind("overrun", "timing", "periods", 1.0, 1.0, 50.0),
        FaultKind("jitter", "timing", "periods", 0.5, 0.0, 1.0),
    )
}
"""Every fault kind, by name (the module docstring's table)."""


@dataclass(frozen=True)
class Fault:
    """One fault of an episode.

    Attributes:
        kind: A name of :data:`FAULT_KINDS`.
        onset: Episode time it starts [s].
        duration: How long it lasts [s] (``inf``: to the end of the episode).
        size: In the kind's unit (:data:`FAULT_KINDS`).
        target: IMU axis, joint, valve or cylinder index; ``-1`` for kinds without one.
    """

    kind: str
    onset: float
    duration: float = math.inf
    size: float | None = None
    target: int | None = None

    def __post_init__(self) -> None:
        if self.kind not in FAULT_KINDS:
            raise InvalidInputError(
                "fault kind", f"unknown kind {self.kind!r}; valid kinds: {', '.join(FAULT_KINDS)}"
            )
        info = FAULT_KINDS[self.kind]
        onset, duration = _number("onset", self.onset), _number("duration", self.duration)
        if not math.isfinite(onset) or onset < 0.0:
            raise InvalidInputError("onset", f"expected a finite time >= 0 s, got {onset}")
        if math.isnan(duration) or duration <= 0.0:
            raise InvalidInputError("duration", f"expected a time > 0 s (or inf), got {duration}")
        size = info.default_size if self.size is None else _number("size", self.size)
        if not info.low <= size <= info.high:
            span = (
                "takes no size" if not info.unit else f"takes {info.low}..{info.high} {info.unit}"
            )
            raise InvalidInputError("size", f"{self.kind} {span}, got {size}")
        target = info.default_target if self.target is None else self.target
        if isinstance(target, bool) or not isinstance(target, int):
            raise InvalidInputError("target", f"expected an integer index, got {target!r}")
        if info.targets == 0 and target != -1:
            raise InvalidInputError("target", f"{self.kind} takes no target, got {target}")
        if info.targets and not 0 <= target < info.targets:
            raise InvalidInputError(
                "target", f"{self.kind} takes a target 0..{info.targets - 1}, got {target}"
            )
        object.__setattr__(self, "onset", onset)
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "size", size)
        object.__setattr__(self, "target", int(target))

    @property
    def group(self) -> str:
        """The kind's group (:data:`FAULT_GROUPS`)."""
        return FAULT_KINDS[self.kind].group

    @property
    def end(self) -> float:
        """Episode time it clears [s] (``inf``: never)."""
        return self.onset + self.duration

    def active(self, t: float) -> bool:
        """Whether the fault acts at episode time ``t`` [s]: ``onset <= t < end``."""
        return self.onset <= t < self.end

    @property
    def spec(self) -> str:
        """The text form (module docstring), with every part written out."""
        info = FAULT_KINDS[self.kind]
        text = self.kind
        if info.unit:
            text += f":{_short(float(self.size or 0.0))}"
        if info.targets:
            text += f"/{self.target}"
        text += f"@{_short(self.onset)}"
        if math.isfinite(self.duration):
            text += f"+{_short(self.duration)}"
        return text


def _number(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidInputError(name, f"expected a number, got {value!r}")
    return float(value)


def _short(value: float) -> str:
    return f"{value:g}"


_PATTERN = re.compile(
    r"^(?P<kind>[a-z][a-z-]*)(?::(?P<size>[^/@]+))?(?:/(?P<target>[^@]+))?"
    r"@(?P<onset>[^+]+)(?:\+(?P<duration>.+))?$"
)


def _parse_one(text: str) -> Fault:
    match = _PATTERN.match(text.strip())
    if match is None:
        raise InvalidInputError(
            "faults",
            f"cannot read {text!r}: expected KIND[:SIZE][/TARGET]@ONSET[+DURATION], e.g. "
            f"'imu-dropout@10+2'; valid kinds: {', '.join(FAULT_KINDS)}",
        )
    parts = match.groupdict()
    if parts["kind"] not in FAULT_KINDS:
        raise InvalidInputError(
            "faults",
            f"unknown fault kind {parts['kind']!r} in {text!r}; valid kinds: "
            f"{', '.join(FAULT_KINDS)}",
        )

    def number(name: str) -> float | None:
        raw = parts[name]
        if raw is None:
            return None
        try:
            return float(raw)
        except ValueError:
            raise InvalidInputError(
                "faults", f"{name} {raw!r} of {text!r} is not a number"
            ) from None

    target = parts["target"]
    if target is not None and not target.strip().isdigit():
        raise InvalidInputError("faults", f"target {target!r} of {text!r} is not an index")
    duration = number("duration")
    return Fault(
        parts["kind"],
        onset=number("onset"),  # type: ignore[arg-type]
        duration=math.inf if duration is None else duration,
        size=number("size"),
        target=None if target is None else int(target),
    )


def parse_faults(text: str) -> tuple[Fault, ...]:
    """Faults from their text form, comma-separated (module docstring); ``""`` gives none.

    Raises:
        InvalidInputError: A part that does not read (the valid kinds are listed).
    """
    if not isinstance(text, str):
        raise InvalidInputError("faults", f"expected a string, got {text!r}")
    return tuple(_parse_one(part) for part in text.split(",") if part.strip())


def format_faults(faults: Iterable[Fault]) -> str:
    """The comma-separated text form of ``faults`` (``""`` for none)."""
    return ",".join(f.spec for f in faults)


def as_faults(value: object) -> tuple[Fault, ...]:
    """A tuple of :class:`Fault` from a tuple/list of faults or of texts, or one text.

    Raises:
        InvalidInputError: Anything else, or a text that does not read.
    """
    if isinstance(value, str):
        return parse_faults(value)
    if isinstance(value, Fault):
        return (value,)
    if isinstance(value, (tuple, list)):
        out: list[Fault] = []
        for item in value:
            if isinstance(item, Fault):
                out.append(item)
            elif isinstance(item, str):
                out.extend(parse_faults(item))
            else:
                raise InvalidInputError("faults", f"expected Fault objects or texts, got {item!r}")
        return tuple(out)
    raise InvalidInputError("faults", f"expected a tuple of Fault or a text, got {value!r}")


def check_scenario_faults(faults: tuple[Fault, ...], plant: str, sensing_kind: str) -> None:
    """Check that a scenario can carry its faults.

    Raises:
        InvalidInputError: An IMU fault without an IMU sensing (``imu:<grade>`` or
            ``imu-baseline``), a hydraulic fault off the hydraulic plant.
    """
    for fault in faults:
        if fault.group == "imu" and sensing_kind not in ("imu", "imu-baseline"):
            raise InvalidInputError(
                "faults",
                f"{fault.spec} needs an IMU sensing (imu:<grade> or imu-baseline), not "
                f"{sensing_kind!r}",
            )
        if fault.group == "hydraulic" and plant != "hydraulic":
            raise InvalidInputError(
                "faults", f"{fault.spec} needs the hydraulic plant, not {plant!r}"
            )
