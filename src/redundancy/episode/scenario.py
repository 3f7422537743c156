"""What defines one closed-loop episode: :class:`Scenario`, and the plant and controller names."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validation import as_scalar, check_choice
from ..errors import InvalidInputError
from ..trajectories import SIZES, available_trajectories
from .sensing.names import DEFAULT_SENSING, parse_sensing

__all__ = ["CONTROLLERS", "PLANTS", "SCENARIO_COLUMNS", "Scenario"]

PLANTS: tuple[str, ...] = ("kinematic", "hydraulic")
"""Plant models an episode can run on."""

CONTROLLERS: tuple[str, ...] = ("reactive", "mpc", "mpc-nopred", "mpc-oracle", "mpc-servo")
"""Controller families: a reactive resolver (``method`` names it) or an MPC variant
(``"mpc-servo"``: the machine-aware one, :mod:`redundancy.mpc.servo`)."""


@dataclass(frozen=True)
class Scenario:
    """Everything that defines one episode.

    Names are checked here where the list of choices is fixed (controller, plant, trajectory,
    size, sensing); the method and the sea state are checked when the episode is built, against
    what is installed.

    Attributes:
        method: Resolver method (``controller == "reactive"``), a registered extra method such
            as ``"pink"`` (:func:`redundancy.episode.register_method`), or, for an MPC, the MPC
            variant's name (set automatically).
        controller: ``"reactive"``, ``"mpc"``, ``"mpc-nopred"``, ``"mpc-oracle"`` or
            ``"mpc-servo"``.
        plant: ``"kinematic"`` or ``"hydraulic"``.
        trajectory: A name from :func:`redundancy.trajectories.available_trajectories`.
        size: ``"nominal"`` or ``"stretched"``.
        sea_state: A name from :data:`redundancy.motion.SEA_STATES`.
        sensing: What the controller knows of the base motion: ``"imu:<grade>"`` (``thesis``,
            ``legacy``, ``modern``, ``tactical``: that IMU through the motion reference unit),
            ``"imu-baseline"`` (the earlier IMU chain), ``"platform"`` (the platform's leg
            encoders) or ``"oracle"`` (the true motion); see
            :mod:`redundancy.episode.sensing`. Default ``"imu-baseline"``, the lab's sensor
            through the earlier chain (:mod:`redundancy.episode.sensing.names` says why).
        seed: Seed of the wave phases and of the sensors' noise.
        duration: Episode length [s].
        settle: Settling time [s]; errors are measured after it.
        dt: Control period [s] (100 Hz).
        gain: Task-space gain of the reactive controller [1/s].
        warmup: Platform motion [s] the IMU, the estimators and the predictor see before the
            episode starts (on a ship they run all the time; adaptive estimators need it to
            converge). Episode time 0 is motion time ``warmup``.
        faults: Faults injected into the episode (:class:`redundancy.faults.Fault`, or their
            text form, :mod:`redundancy.faults.spec`); default none. IMU faults need an IMU
            sensing, hydraulic ones the hydraulic plant. Part of :attr:`key` only when
            there are any, so the keys of fault-free scenarios are those of before.
    """

    method: str = "qp-dls"
    controller: str = "reactive"
    plant: str = "kinematic"
    trajectory: str = "circle"
    size: str = "nominal"
    sea_state: str = "moderate"
    sensing: str = DEFAULT_SENSING
    seed: int = 0
    duration: float = 20.0
    settle: float = 5.0
    dt: float = 0.01
    gain: float = 5.0
    warmup: float = 180.0
    faults: tuple = ()

    def __post_init__(self) -> None:
        check_choice("controller", self.controller, CONTROLLERS)
        check_choice("plant", self.plant, PLANTS)
        check_choice("trajectory", self.trajectory, available_trajectories())
        check_choice("trajectory size", self.size, SIZES)
        parse_sensing(self.sensing)
        if self.controller != "reactive" and self.method != self.controller:
            object.__setattr__(self, "method", self.controller)
        if (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, (int, np.integer))
            or self.seed < 0
        ):
            raise InvalidInputError("seed", f"expected a non-negative integer, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        dt = as_scalar("dt", self.dt, positive=True)
        duration = as_scalar("duration", self.duration, positive=True)
        settle = as_scalar("settle", self.settle, nonnegative=True)
        if settle >= duration:
            raise InvalidInputError("settle", f"settling time {settle} s >= duration {duration} s")
        if duration < 2 * dt:
            raise InvalidInputError("duration", f"{duration} s is shorter than two periods")
        as_scalar("gain", self.gain, nonnegative=True)
        as_scalar("warmup", self.warmup, nonnegative=True)
        from ..faults.spec import as_faults, check_scenario_faults

        object.__setattr__(self, "faults", as_faults(self.faults))
        check_scenario_faults(self.faults, self.plant, parse_sensing(self.sensing).kind)

    @property
    def steps(self) -> int:
        """Number of control periods of the episode."""
        return int(round(self.duration / self.dt))

    @property
    def imu(self) -> str:
        """The IMU of the sensing (the ``imu`` column of ``results.csv``).

        Its grade (``"legacy"``, ...), ``"adis16350"`` for the baseline chain, ``""`` for the
        platform encoders and the oracle.
        """
        return parse_sensing(self.sensing).imu

    def as_dict(self) -> dict[str, Any]:
        """The fields and the derived ``imu`` column, as a plain dict.

        In :data:`SCENARIO_COLUMNS` order, that of ``results.csv``.
        """
        fields = self._fields()
        fields["faults"] = self.faults_spec
        return {name: (self.imu if name == "imu" else fields[name]) for name in SCENARIO_COLUMNS}

    @property
    def faults_spec(self) -> str:
        """The faults in their text form (the ``faults`` column; ``""`` for none)."""
        from ..faults.spec import format_faults

        return format_faults(self.faults)

    def _fields(self) -> dict[str, Any]:
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if not self.faults:
            del fields["faults"]  # the keys of fault-free scenarios stay those of before
        else:
            fields["faults"] = self.faults_spec
        return fields

    @property
    def key(self) -> str:
        """A stable identifier of the scenario: a hash of all its fields (sensing included).

        The name of its file in a results store and of its task on a Dask cluster.
        """
        text = json.dumps(self._fields(), sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    @property
    def label(self) -> str:
        """A readable one-line label."""
        return (
            f"{self.method}/{self.controller} {self.plant} {self.trajectory}({self.size}) "
            f"{self.sea_state} {self.sensing} seed {self.seed}"
            + (f" faults {self.faults_spec}" if self.faults else "")
        )


def _columns() -> tuple[str, ...]:
    names = list(Scenario.__dataclass_fields__)
    names.insert(names.index("sensing") + 1, "imu")
    return tuple(names)


SCENARIO_COLUMNS: tuple[str, ...] = _columns()
"""Scenario columns of ``results.csv``: the fields, with ``imu`` after ``sensing``."""
