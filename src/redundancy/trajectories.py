"""Reference paths for the tool point, given in the world's vertical plane.

A trajectory is a path ``p*(t)`` [m] and its velocity ``v*(t)`` [m/s] as ``(X, Y)`` pairs in the
vertical plane the arm works in (X horizontal along the platform x axis, Y up), measured from
the arm base *at the platform's neutral pose*. The episode runner maps these points once into
the world frame (:meth:`redundancy.motion.ArmMount.arm_to_world` at the neutral pose); the tool
must then hold them while the platform heaves, pitches and surges underneath.

Each path comes in two sizes:

* ``"nominal"``: well inside the joint limits, the cylinder strokes and the joint speed limits,
  so a good method tracks it with (near) zero violations;
* ``"stretched"``: larger and faster, touching the workspace edge, the cylinder-3 stroke and the
  joint speed limits, so methods must trade tracking error against limit violations.

The paths follow the thesis test motions (sec. 6.1 and 7): a held point, a circle, a square
(constant-speed edges, and the corner-set-point variant of sec. 7.2), straight lines up/down and
left/right (the stretched vertical line is the A.6 line ``X = 1``, ``Y 1.7 -> 0.3``), and the
SimulationX sinusoid ``Y = 1.1 +- 0.3 m`` at 0.1 Hz. The thesis holds ``X = 0.2 m`` there, which
lies outside this arm's workspace in the base frame used here (at ``Y`` 0.8..1.4 m the reach
starts near ``X = 0.6 m``); the sinusoid is run at the mid-range ``X = 1.2 m`` instead.

Array conventions: ``t`` is ``(N,)`` [s]; positions and velocities are ``(N, 2)``.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, fields, replace

import numpy as np

from ._validation import as_scalar, as_vector, check_choice, check_options

__all__ = [
    "Circle",
    "Hold",
    "Line",
    "PathSamples",
    "SIZES",
    "Sinusoid",
    "Square",
    "SquareCorners",
    "TRAJECTORIES",
    "Trajectory",
    "available_trajectories",
    "make_trajectory",
]

SIZES: tuple[str, ...] = ("nominal", "stretched")
"""The two sizes every trajectory comes in."""


@dataclass(frozen=True)
class PathSamples:
    """A trajectory sampled at times ``time``.

    Attributes:
        time: Sample times [s], shape ``(N,)``.
        position: Reference points ``(X, Y)`` [m], shape ``(N, 2)``.
        velocity: Their time derivatives [m/s], shape ``(N, 2)`` (zero where the path jumps).
    """

    time: np.ndarray
    position: np.ndarray
    velocity: np.ndarray


def _times(t: object) -> np.ndarray:
    array = np.atleast_1d(np.asarray(t, dtype=float))
    return as_vector("t", array.ravel())


class Trajectory(ABC):
    """A reference path in the arm's working plane (see the module docstring)."""

    name: str = ""

    @abstractmethod
    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities ``(N, 2)`` at times ``t`` ``(N,)``; no input checks."""

    def sample(self, t: object) -> PathSamples:
        """Sample the path at times ``t`` [s] (a scalar or an ``(N,)`` array).

        Raises:
            InvalidInputError: Non-finite times.
        """
        times = _times(t)
        position, velocity = self._evaluate(times)
        return PathSamples(times, position, velocity)

    def start(self) -> np.ndarray:
        """The point ``p*(0)`` [m]."""
        return self._evaluate(np.zeros(1))[0][0]

    def describe(self) -> str:
        """One line naming the path and its parameters."""
        params = ", ".join(
            f"{f.name}={getattr(self, f.name)!r}"
            for f in fields(self)  # type: ignore[arg-type]
        )
        return f"{self.name}({params})"


def _point(name: str, value: object) -> tuple[float, float]:
    vec = as_vector(name, value, 2)
    return float(vec[0]), float(vec[1])


@dataclass(frozen=True)
class Hold(Trajectory):
    """A fixed point: the tool must stay put in the world while the base moves.

    Attributes:
        point: The held point ``(X, Y)`` [m].
    """

    point: tuple[float, float] = (1.2, 1.0)
    name = "hold"

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _point("point", self.point))

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = t.shape[0]
        return np.tile(np.asarray(self.point), (n, 1)), np.zeros((n, 2))


@dataclass(frozen=True)
class Circle(Trajectory):
    r"""A circle at constant speed, counter-clockwise, starting at angle ``phase``.

    .. math:: p^*(t) = c + r (\cos\phi(t), \sin\phi(t)), \quad \phi = \phi_0 + 2\pi t / T

    Attributes:
        centre: Centre ``c`` [m].
        radius: ``r`` [m].
        period: Time ``T`` of one lap [s].
        phase: ``phi_0`` [rad].
    """

    centre: tuple[float, float] = (1.2, 1.0)
    radius: float = 0.15
    period: float = 10.0
    phase: float = 0.0
    name = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _point("centre", self.centre))
        as_scalar("radius", self.radius, positive=True)
        as_scalar("period", self.period, positive=True)
        as_scalar("phase", self.phase)

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        omega = 2.0 * math.pi / self.period
        phi = self.phase + omega * t
        c, s = np.cos(phi), np.sin(phi)
        position = np.asarray(self.centre) + self.radius * np.stack([c, s], axis=1)
        velocity = self.radius * omega * np.stack([-s, c], axis=1)
        return position, velocity


def _square_corners(centre: tuple[float, float], side: float) -> np.ndarray:
    h = side / 2.0
    cx, cy = centre
    # Counter-clockwise from the lower-left corner.
    return np.array([[cx - h, cy - h], [cx + h, cy - h], [cx + h, cy + h], [cx - h, cy + h]])


@dataclass(frozen=True)
class Square(Trajectory):
    """A square run at constant speed along its edges, counter-clockwise from the lower left.

    Attributes:
        centre: Centre [m].
        side: Edge length [m].
        period: Time of one lap [s] (speed ``4 side / period``).
    """

    centre: tuple[float, float] = (1.2, 1.0)
    side: float = 0.3
    period: float = 12.0
    name = "square"

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _point("centre", self.centre))
        as_scalar("side", self.side, positive=True)
        as_scalar("period", self.period, positive=True)

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        corners = _square_corners(self.centre, self.side)
        edge_time = self.period / 4.0
        u = np.mod(t, self.period) / edge_time
        edge = np.minimum(u.astype(int), 3)
        frac = u - edge
        start = corners[edge]
        direction = corners[(edge + 1) % 4] - start
        position = start + frac[:, None] * direction
        velocity = direction / edge_time
        return position, velocity


@dataclass(frozen=True)
class SquareCorners(Square):
    """The thesis square (sec. 7.2): the set point jumps from corner to corner.

    The reference holds each corner for a quarter period, then steps to the next one
    (counter-clockwise from the lower left); its velocity is zero, so the closed loop, not a
    feed-forward, drives each edge. Same attributes as :class:`Square`.
    """

    name = "square-corners"

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        corners = _square_corners(self.centre, self.side)
        edge = np.minimum((np.mod(t, self.period) / (self.period / 4.0)).astype(int), 3)
        return corners[edge], np.zeros((t.shape[0], 2))


@dataclass(frozen=True)
class Line(Trajectory):
    r"""A straight line run back and forth with a smooth (cosine) speed profile.

    .. math:: p^*(t) = a + \tfrac{1}{2}(1 - \cos(2\pi t / T)) (b - a)

    Attributes:
        start: End point ``a`` [m] where the path starts.
        end: The other end point ``b`` [m], reached at ``T / 2``.
        period: ``T`` [s], there and back.
        name: ``"line-vertical"`` or ``"line-horizontal"`` (only a label).
    """

    start_point: tuple[float, float] = (1.2, 1.3)
    end_point: tuple[float, float] = (1.2, 0.7)
    period: float = 10.0
    label: str = "line-vertical"

    def __post_init__(self) -> None:
        object.__setattr__(self, "start_point", _point("start_point", self.start_point))
        object.__setattr__(self, "end_point", _point("end_point", self.end_point))
        as_scalar("period", self.period, positive=True)

    @property
    def name(self) -> str:  # type: ignore[override]
        """The trajectory name (``label``)."""
        return self.label

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        a, b = np.asarray(self.start_point), np.asarray(self.end_point)
        omega = 2.0 * math.pi / self.period
        s = 0.5 * (1.0 - np.cos(omega * t))
        sdot = 0.5 * omega * np.sin(omega * t)
        return a + s[:, None] * (b - a), sdot[:, None] * (b - a)


@dataclass(frozen=True)
class Sinusoid(Trajectory):
    """The SimulationX test of sec. 6.1: ``X`` held, ``Y = y0 + A sin(2 pi f t)``.

    Attributes:
        x: Held abscissa [m] (1.2 m; the thesis's 0.2 m is outside this arm's workspace).
        y0: Mean height [m] (1.1 m).
        amplitude: ``A`` [m] (0.3 m).
        frequency: ``f`` [Hz] (0.1 Hz).
    """

    x: float = 1.2
    y0: float = 1.1
    amplitude: float = 0.3
    frequency: float = 0.1
    name = "thesis-sinusoid"

    def __post_init__(self) -> None:
        as_scalar("x", self.x)
        as_scalar("y0", self.y0)
        as_scalar("amplitude", self.amplitude, nonnegative=True)
        as_scalar("frequency", self.frequency, positive=True)

    def _evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        omega = 2.0 * math.pi * self.frequency
        n = t.shape[0]
        position = np.stack([np.full(n, self.x), self.y0 + self.amplitude * np.sin(omega * t)], 1)
        velocity = np.stack([np.zeros(n), self.amplitude * omega * np.cos(omega * t)], 1)
        return position, velocity


# Nominal sizes stay inside the limits with margin; stretched sizes reach the workspace edge,
# the delta stroke (0.10..0.30 m) and the joint speed limits (0.6, 1.0 rad/s, 0.2 m/s), on top
# of the base motion the tool must cancel.
TRAJECTORIES: dict[str, dict[str, Callable[[], Trajectory]]] = {
    "hold": {
        "nominal": lambda: Hold((1.2, 1.0)),
        "stretched": lambda: Hold((1.7, 0.8)),
    },
    "circle": {
        "nominal": lambda: Circle((1.2, 1.0), 0.15, 10.0),
        "stretched": lambda: Circle((1.2, 1.0), 0.45, 5.0),
    },
    "square": {
        "nominal": lambda: Square((1.2, 1.0), 0.3, 12.0),
        "stretched": lambda: Square((1.2, 1.0), 0.7, 6.0),
    },
    "square-corners": {
        "nominal": lambda: SquareCorners((1.2, 1.0), 0.3, 12.0),
        "stretched": lambda: SquareCorners((1.2, 1.0), 0.7, 6.0),
    },
    "line-vertical": {
        "nominal": lambda: Line((1.2, 1.3), (1.2, 0.7), 10.0, "line-vertical"),
        "stretched": lambda: Line((1.0, 1.7), (1.0, 0.3), 5.0, "line-vertical"),
    },
    "line-horizontal": {
        "nominal": lambda: Line((0.9, 1.0), (1.5, 1.0), 10.0, "line-horizontal"),
        "stretched": lambda: Line((0.7, 1.1), (1.75, 1.1), 5.0, "line-horizontal"),
    },
    "thesis-sinusoid": {
        "nominal": lambda: Sinusoid(1.2, 1.1, 0.3, 0.1),
        "stretched": lambda: Sinusoid(1.2, 1.0, 0.6, 0.2),
    },
}
"""Factories of every trajectory in each size: ``TRAJECTORIES[name][size]()``."""


def available_trajectories() -> list[str]:
    """Names of the trajectories :func:`make_trajectory` builds."""
    return list(TRAJECTORIES)


def make_trajectory(name: str, size: str = "nominal", **overrides: object) -> Trajectory:
    """Build a named trajectory in a given size, optionally overriding its parameters.

    Args:
        name: One of :func:`available_trajectories`.
        size: ``"nominal"`` or ``"stretched"``.
        **overrides: Dataclass fields of that trajectory to change (e.g. ``period=8.0``).

    Raises:
        UnknownChoiceError: Unknown name or size (the valid ones are listed).
        UnknownOptionError: An override that the trajectory does not have.
    """
    check_choice("trajectory", name, TRAJECTORIES)
    check_choice("trajectory size", size, SIZES)
    trajectory = TRAJECTORIES[name][size]()
    if overrides:
        valid = [f.name for f in fields(trajectory) if f.name != "label"]  # type: ignore[arg-type]
        check_options(f"make_trajectory[{name}]", overrides, valid)
        trajectory = replace(trajectory, **overrides)  # type: ignore[type-var]
    return trajectory
