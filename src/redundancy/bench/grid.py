"""Scenario grids: the product of methods, controllers, plants, paths, seas, sensing, seeds.

Names are checked against what is installed before anything runs, and a bad name is rejected
with the valid choices listed (:class:`redundancy.errors.UnknownChoiceError`).

Expansion rules: reactive controllers run once per method; each MPC variant runs once (its
``method`` is its own name); a registered method runs only on the plants it registered for
(the peer pink: kinematic episodes only); in the ``still`` sea the MPC variants see the same
preview, so only ``"mpc"`` is run there; and there every sensing source reports the neutral
pose exactly, so only the first sensing name of the grid is run.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from .._validation import as_scalar, check_choice
from ..episode import (
    CONTROLLERS,
    DEFAULT_SENSING,
    PLANTS,
    Scenario,
    method_plants,
    sensing_names,
)
from ..episode import available_methods as _episode_methods
from ..errors import InvalidInputError
from ..faults.spec import as_faults
from ..motion import SEA_STATES
from ..trajectories import SIZES, available_trajectories
from .peers import register_peers

__all__ = [
    "DEFAULT_CONTROLLERS",
    "DEFAULT_SEA_STATES",
    "DEFAULT_TRAJECTORIES",
    "Grid",
    "QUICK_TRAJECTORIES",
    "available_methods",
    "available_sea_states",
    "default_grid",
    "quick_grid",
]


def available_methods() -> list[str]:
    """Reactive methods an episode can use: the resolver registry plus installed peers."""
    register_peers()
    return _episode_methods()


def available_sea_states() -> list[str]:
    """Sea-state names of :data:`redundancy.motion.SEA_STATES`."""
    return list(SEA_STATES)


def _names(kind: str, values: Iterable[str], choices: Sequence[str]) -> tuple[str, ...]:
    values = tuple(values)
    if not values:
        raise InvalidInputError(
            kind, f"needs at least one name; valid choices: {', '.join(choices)}"
        )
    for value in values:
        check_choice(kind, value, choices)
    return tuple(dict.fromkeys(values))


DEFAULT_CONTROLLERS: tuple[str, ...] = tuple(c for c in CONTROLLERS if c != "mpc-servo")
"""The controllers of :func:`default_grid`: the reactive resolvers and the MPC variants that
plan on the joint references."""


@dataclass(frozen=True)
class Grid:
    """A benchmark grid; :meth:`scenarios` expands it.

    Attributes:
        methods: Reactive method names (used by the ``"reactive"`` controller).
        controllers: Subset of :data:`redundancy.episode.CONTROLLERS`.
        plants: Subset of :data:`redundancy.episode.PLANTS`.
        trajectories: Trajectory names.
        sizes: ``"nominal"`` and/or ``"stretched"``.
        sea_states: Sea-state names.
        sensings: Sensing names (:func:`redundancy.episode.sensing_names`: ``imu:<grade>``,
            ``imu-baseline``, ``platform``, ``oracle``).
        seeds: Number of seeds (0, 1, ..., seeds - 1).
        duration: Episode length [s].
        settle: Settling time [s].
        faults: Faults injected into every episode they fit (text form,
            :mod:`redundancy.faults.spec`; IMU faults skip the episodes without an IMU,
            hydraulic ones those on the kinematic plant); ``""``: none.
    """

    methods: tuple[str, ...]
    controllers: tuple[str, ...] = ("reactive",)
    plants: tuple[str, ...] = ("kinematic",)
    trajectories: tuple[str, ...] = ("circle",)
    sizes: tuple[str, ...] = SIZES
    sea_states: tuple[str, ...] = ("moderate",)
    sensings: tuple[str, ...] = (DEFAULT_SENSING,)
    seeds: int = 1
    duration: float = 20.0
    settle: float = 5.0
    faults: str = ""
    _checked: bool = field(default=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "controllers", _names("controller", self.controllers, CONTROLLERS))
        set_(self, "plants", _names("plant", self.plants, PLANTS))
        set_(
            self, "trajectories", _names("trajectory", self.trajectories, available_trajectories())
        )
        set_(self, "sizes", _names("trajectory size", self.sizes, SIZES))
        if "reactive" in self.controllers:
            set_(self, "methods", _names("method", self.methods, available_methods()))
        else:
            set_(self, "methods", tuple(self.methods))
        set_(self, "sea_states", _names("sea state", self.sea_states, available_sea_states()))
        set_(self, "sensings", _names("sensing", self.sensings, sensing_names()))
        if not isinstance(self.seeds, int) or self.seeds < 1:
            raise InvalidInputError("seeds", f"expected a positive integer, got {self.seeds!r}")
        as_scalar("duration", self.duration, positive=True)
        as_scalar("settle", self.settle, nonnegative=True)
        from ..faults import format_faults, parse_faults

        set_(self, "faults", format_faults(parse_faults(self.faults)))

    def scenarios(self) -> list[Scenario]:
        """Every scenario of the grid, in a fixed order."""
        reactive = "reactive" in self.controllers
        plants_of = {m: method_plants(m) for m in self.methods} if reactive else {}
        out: list[Scenario] = []
        # episodes of one sea, seed and sensing are neighbours: they share the motion record
        # and the sensing source's (costly, per-process cached) estimator run
        loops = itertools.product(
            self.plants,
            self.sea_states,
            range(self.seeds),
            self.sensings,
            self.trajectories,
            self.sizes,
        )
        for plant, sea, seed, sensing, trajectory, size in loops:
            if sea == "still" and sensing != self.sensings[0]:
                continue
            for controller in self.controllers:
                if controller != "reactive" and sea == "still" and controller != "mpc":
                    continue
                methods = self.methods if controller == "reactive" else (controller,)
                for method in methods:
                    if controller == "reactive" and plant not in plants_of[method]:
                        continue
                    if not self._faults_fit(plant, sensing):
                        continue
                    out.append(
                        Scenario(
                            method=method,
                            controller=controller,
                            plant=plant,
                            trajectory=trajectory,
                            size=size,
                            sea_state=sea,
                            sensing=sensing,
                            seed=seed,
                            duration=self.duration,
                            settle=self.settle,
                            faults=as_faults(self.faults),
                        )
                    )
        return out

    def _faults_fit(self, plant: str, sensing: str) -> bool:
        """Whether the grid's faults can be injected into an episode of this plant and sensing."""
        from ..faults import parse_faults

        kind = sensing.partition(":")[0]
        for fault in parse_faults(self.faults):
            if fault.group == "imu" and kind not in ("imu", "imu-baseline"):
                return False
            if fault.group == "hydraulic" and plant != "hydraulic":
                return False
        return True


DEFAULT_TRAJECTORIES: tuple[str, ...] = (
    "hold", "circle", "square", "line-vertical", "line-horizontal"
)
"""Paths of the default grid (``square-corners`` and ``thesis-sinusoid`` run on request with
``--trajectories``)."""

DEFAULT_SEA_STATES: tuple[str, ...] = ("calm", "moderate", "still")
"""Sea states of the default grid (``rough`` and ``thesis-regular`` run on request)."""

QUICK_TRAJECTORIES: tuple[str, ...] = ("circle", "square", "line-vertical")
"""Paths of the quick grid."""


def default_grid(**overrides: Any) -> Grid:
    """The grid ``redundancy bench`` runs with no options.

    Every installed reactive method and the three MPC variants of :data:`DEFAULT_CONTROLLERS`,
    kinematic and hydraulic, on the held point, the circle, the square and both lines, in both
    sizes, in the calm and moderate lab seas and at rest, with the default sensing
    (:data:`redundancy.episode.DEFAULT_SENSING`), one seed, 20 s episodes with 5 s settling:
    530 episodes with pink installed (500 without). The machine-aware ``mpc-servo`` runs when
    asked for (``--controllers``): it identifies the plant's servos first (about 15 s per
    worker) and plans on a larger QP.

    Args:
        **overrides: Any :class:`Grid` field.
    """
    params: dict[str, Any] = dict(
        methods=tuple(available_methods()),
        controllers=DEFAULT_CONTROLLERS,
        plants=PLANTS,
        trajectories=DEFAULT_TRAJECTORIES,
        sizes=SIZES,
        sea_states=DEFAULT_SEA_STATES,
        sensings=(DEFAULT_SENSING,),
        seeds=1,
        duration=20.0,
        settle=5.0,
    )
    return Grid(**{**params, **overrides})


def quick_grid(**overrides: Any) -> Grid:
    """A small grid that shows the mission in well under a minute.

    The pseudo-inverse (no limits), QP-DLS (limits kept) and the predictor MPC on the circle,
    the square and the vertical line, stretched (where the limits bite), kinematic and
    hydraulic, in the moderate sea, 10 s episodes with 3 s settling: 18 episodes.

    Args:
        **overrides: Any :class:`Grid` field.
    """
    preferred = ["pinv", "qp-dls"]
    methods = [m for m in preferred if m in available_methods()] or available_methods()[:2]
    params: dict[str, Any] = dict(
        methods=tuple(methods),
        controllers=("reactive", "mpc"),
        plants=PLANTS,
        trajectories=QUICK_TRAJECTORIES,
        sizes=("stretched",),
        sea_states=("moderate",),
        sensings=(DEFAULT_SENSING,),
        seeds=1,
        duration=10.0,
        settle=3.0,
    )
    return Grid(**{**params, **overrides})
