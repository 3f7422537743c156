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

__all__ = ["CONTROLLERS", "PLANTS", "Scenario"]

PLANTS: tuple[str, ...] = ("kinematic", "hydraulic")
"""Plant models an episode can run on."""

CONTROLLERS: tuple[str, ...] = ("reactive", "mpc", "mpc-nopred", "mpc-oracle")
"""Controller families: a reactive resolver (``method`` names it) or an MPC variant."""


@dataclass(frozen=True)
class Scenario:
    """Everything that defines one episode.

    Names are checked here where the list of choices is fixed (controller, plant, trajectory,
    size); the method and the sea state are checked when the episode is built, against what is
    installed.

    Attributes:
        method: Resolver method (``controller == "reactive"``), a registered extra method such
            as ``"pink"`` (:func:`redundancy.episode.register_method`), or, for an MPC, the MPC
            variant's name (set automatically).
        controller: ``"reactive"``, ``"mpc"``, ``"mpc-nopred"`` or ``"mpc-oracle"``.
        plant: ``"kinematic"`` or ``"hydraulic"``.
        trajectory: A name from :func:`redundancy.trajectories.available_trajectories`.
        size: ``"nominal"`` or ``"stretched"``.
        sea_state: A name from :data:`redundancy.motion.SEA_STATES`.
        seed: Seed of the wave phases and the IMU noise.
        duration: Episode length [s].
        settle: Settling time [s]; errors are measured after it.
        dt: Control period [s] (100 Hz).
        gain: Task-space gain of the reactive controller [1/s].
        warmup: Platform motion [s] the IMU, the estimators and the predictor see before the
            episode starts (on a ship they run all the time; adaptive estimators need it to
            converge). Episode time 0 is motion time ``warmup``.
    """

    method: str = "qp-dls"
    controller: str = "reactive"
    plant: str = "kinematic"
    trajectory: str = "circle"
    size: str = "nominal"
    sea_state: str = "moderate"
    seed: int = 0
    duration: float = 20.0
    settle: float = 5.0
    dt: float = 0.01
    gain: float = 5.0
    warmup: float = 180.0

    def __post_init__(self) -> None:
        check_choice("controller", self.controller, CONTROLLERS)
        check_choice("plant", self.plant, PLANTS)
        check_choice("trajectory", self.trajectory, available_trajectories())
        check_choice("trajectory size", self.size, SIZES)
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

    @property
    def steps(self) -> int:
        """Number of control periods of the episode."""
        return int(round(self.duration / self.dt))

    def as_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (column order of ``results.csv``)."""
        return dataclasses.asdict(self)

    @property
    def key(self) -> str:
        """A stable identifier of the scenario (hash of its fields)."""
        text = json.dumps(self.as_dict(), sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:16]

    @property
    def label(self) -> str:
        """A readable one-line label."""
        return (
            f"{self.method}/{self.controller} {self.plant} {self.trajectory}({self.size}) "
            f"{self.sea_state} seed {self.seed}"
        )
