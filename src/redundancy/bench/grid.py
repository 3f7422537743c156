"""Scenario grids: the cross product of methods, controllers, plants, paths, seas and seeds.

Names are checked against what is installed before anything runs, and a bad name is rejected
with the valid choices listed (:class:`redundancy.errors.UnknownChoiceError`).

Expansion rules: reactive controllers run once per method; each MPC variant runs once (its
``method`` is its own name); peer methods (pink) run in kinematic episodes only; in the
``still`` sea the MPC variants see the same preview, so only ``"mpc"`` is run there.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from .._validation import as_scalar, check_choice
from ..errors import InvalidInputError, RedundancyError
from ..sim import CONTROLLERS, PLANTS, Scenario, _import
from ..trajectories import SIZES, available_trajectories
from .peers import available_peers

__all__ = [
    "DEFAULT_TRAJECTORIES",
    "Grid",
    "available_methods",
    "available_sea_states",
    "default_grid",
    "quick_grid",
]


def available_methods() -> list[str]:
    """Reactive methods an episode can use: the resolver registry plus installed peers."""
    resolvers = _import("resolvers", "the benchmark grid")
    return list(resolvers.available_methods()) + available_peers()


def available_sea_states() -> list[str]:
    """Sea-state names of :data:`redundancy.motion.SEA_STATES`."""
    motion = _import("motion", "the benchmark grid")
    return list(motion.SEA_STATES)


def _names(kind: str, values: Iterable[str], choices: Sequence[str]) -> tuple[str, ...]:
    values = tuple(values)
    if not values:
        raise InvalidInputError(
            kind, f"needs at least one name; valid choices: {', '.join(choices)}"
        )
    for value in values:
        check_choice(kind, value, choices)
    return tuple(dict.fromkeys(values))


@dataclass(frozen=True)
class Grid:
    """A benchmark grid; :meth:`scenarios` expands it.

    Attributes:
        methods: Reactive method names (used by the ``"reactive"`` controller).
        controllers: Subset of :data:`redundancy.sim.CONTROLLERS`.
        plants: Subset of :data:`redundancy.sim.PLANTS`.
        trajectories: Trajectory names.
        sizes: ``"nominal"`` and/or ``"stretched"``.
        sea_states: Sea-state names.
        seeds: Number of seeds (0, 1, ..., seeds - 1).
        duration: Episode length [s].
        settle: Settling time [s].
    """

    methods: tuple[str, ...]
    controllers: tuple[str, ...] = ("reactive",)
    plants: tuple[str, ...] = ("kinematic",)
    trajectories: tuple[str, ...] = ("circle",)
    sizes: tuple[str, ...] = SIZES
    sea_states: tuple[str, ...] = ("moderate",)
    seeds: int = 1
    duration: float = 20.0
    settle: float = 5.0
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
        if not isinstance(self.seeds, int) or self.seeds < 1:
            raise InvalidInputError("seeds", f"expected a positive integer, got {self.seeds!r}")
        as_scalar("duration", self.duration, positive=True)
        as_scalar("settle", self.settle, nonnegative=True)

    def scenarios(self) -> list[Scenario]:
        """Every scenario of the grid, in a fixed order."""
        peers = set(available_peers())
        out: list[Scenario] = []
        loops = itertools.product(
            self.plants, self.sea_states, self.trajectories, self.sizes, range(self.seeds)
        )
        for plant, sea, trajectory, size, seed in loops:
            for controller in self.controllers:
                if controller != "reactive" and sea == "still" and controller != "mpc":
                    continue
                methods = self.methods if controller == "reactive" else (controller,)
                for method in methods:
                    if method in peers and plant != "kinematic":
                        continue
                    out.append(
                        Scenario(
                            method=method,
                            controller=controller,
                            plant=plant,
                            trajectory=trajectory,
                            size=size,
                            sea_state=sea,
                            seed=seed,
                            duration=self.duration,
                            settle=self.settle,
                        )
                    )
        return out


def _installed(module: str) -> bool:
    try:
        _import(module, "the benchmark grid")
    except RedundancyError:
        return False
    return True


DEFAULT_TRAJECTORIES: tuple[str, ...] = (
    "hold", "circle", "square", "line-vertical", "line-horizontal"
)
"""Paths of the default grid (``square-corners`` and ``thesis-sinusoid`` run on request with
``--trajectories``)."""

DEFAULT_SEA_STATES: tuple[str, ...] = ("calm", "moderate", "still")
"""Sea states of the default grid (``rough`` and ``thesis-regular`` run on request)."""


def default_grid(**overrides: object) -> Grid:
    """The grid ``redundancy bench`` runs with no options.

    Every installed reactive method and the three MPC variants (when :mod:`redundancy.mpc` is
    installed), kinematic and hydraulic (when :mod:`redundancy.plant` is), on the held point,
    the circle, the square and both lines, in both sizes, in the calm and moderate lab seas and
    at rest, one seed, 20 s episodes with 5 s settling: 530 episodes with pink installed (500
    without), about 5 minutes on two free cores, sized to stay under 10 minutes.

    Args:
        **overrides: Any :class:`Grid` field.
    """
    controllers = (
        ("reactive", "mpc", "mpc-nopred", "mpc-oracle") if _installed("mpc") else ("reactive",)
    )
    plants = ("kinematic", "hydraulic") if _installed("plant") else ("kinematic",)
    params: dict[str, object] = dict(
        methods=tuple(available_methods()),
        controllers=controllers,
        plants=plants,
        trajectories=DEFAULT_TRAJECTORIES,
        sizes=SIZES,
        sea_states=DEFAULT_SEA_STATES,
        seeds=1,
        duration=20.0,
        settle=5.0,
    )
    params.update(overrides)
    return Grid(**params)  # type: ignore[arg-type]


def quick_grid(**overrides: object) -> Grid:
    """A small grid that runs in well under a minute.

    The pseudo-inverse and QP-DLS (plus the predictor MPC when installed) on the circle in both
    sizes, kinematic and hydraulic, in the moderate sea, 10 s episodes with 3 s settling.

    Args:
        **overrides: Any :class:`Grid` field.
    """
    preferred = ["pinv", "qp-dls"]
    methods = [m for m in preferred if m in available_methods()] or available_methods()[:2]
    params: dict[str, object] = dict(
        methods=tuple(methods),
        controllers=("reactive", "mpc") if _installed("mpc") else ("reactive",),
        plants=("kinematic", "hydraulic") if _installed("plant") else ("kinematic",),
        trajectories=("circle",),
        sizes=SIZES,
        sea_states=("moderate",),
        seeds=1,
        duration=10.0,
        settle=3.0,
    )
    params.update(overrides)
    return Grid(**params)  # type: ignore[arg-type]
