"""The true platform motion of an episode, on the control grid and for the plant.

Episode time ``t`` is motion time ``t + warmup``: the estimators run on the motion before the
episode starts (:mod:`.sensing`), so the episode sees the sea from ``warmup`` seconds on. For
the ``still`` sea state the platform stands at its neutral pose and there is no motion object.

An irregular sea is one continuous-spectrum record per (sea, seed) *and record length* (the
same seed with another length is another sea, see :mod:`redundancy.motion.spectral_sea`), so
every episode takes its motion from a record of a fixed length, :data:`RECORD_DURATION` (one
hour), whatever its own warm-up and length: episodes of one seed that differ in length, warm-up,
controller or sensing see the same sea. Only an episode that does not fit in an hour (warm-up +
length + :data:`RECORD_MARGIN`) takes a record of the next whole number of hours. Records are
cached per (sea, seed, length) in each process (building one costs about 0.3-1 s).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..motion import MotionSamples, PlatformMotion, SeaState, TabulatedMotion, platform_motion
from ..motion import sea_state as _sea_state

__all__ = [
    "BaseTruth",
    "RECORD_DURATION",
    "RECORD_MARGIN",
    "ShiftedMotion",
    "motion_record",
    "record_duration",
    "true_base_motion",
]

RECORD_DURATION = 3600.0
"""Length of the motion record episodes take their sea from [s] (one hour)."""

RECORD_MARGIN = 60.0
"""Motion kept in the record after an episode's end [s]: previews and forecasts look ahead."""


class ShiftedMotion:
    """Platform motion on the episode clock: episode time ``t`` is motion time ``t + offset``.

    Args:
        motion: The platform motion.
        offset: Motion time at episode time 0 [s].
    """

    def __init__(self, motion: PlatformMotion, offset: float) -> None:
        self.motion = motion
        self.offset = float(offset)

    def sample(self, t: object) -> MotionSamples:
        """Pose, velocity and acceleration at episode times ``t`` [s]."""
        return self.motion.sample(np.asarray(t, dtype=float) + self.offset)


@dataclass(frozen=True)
class BaseTruth:
    """True platform motion of an episode on its control grid (arrays are read-only).

    Attributes:
        state: The sea state.
        motion: Platform motion on the episode clock, or ``None`` for a still sea.
        motion_source: The platform motion itself (motion time), or ``None``.
        offset: Motion time at episode time 0 [s] (the warm-up, on the control grid).
        pose: True pose at the control instants ``(N, 6)`` [m, rad].
        rate: True pose rate ``(N, 6)`` [m/s, rad/s].
        neutral: Neutral pose ``(6,)``.
        dt: Control period [s].
    """

    state: SeaState
    motion: ShiftedMotion | None
    motion_source: PlatformMotion | None
    offset: float
    pose: np.ndarray
    rate: np.ndarray
    neutral: np.ndarray
    dt: float

    @property
    def still(self) -> bool:
        """Whether the platform stands still."""
        return self.motion is None

    @property
    def heave(self) -> np.ndarray:
        """True heave ``z - neutral height`` at the control instants ``(N,)`` [m]."""
        return self.pose[:, 2] - self.neutral[2]

    def future(self, horizon: int) -> tuple[np.ndarray, np.ndarray]:
        """True pose and rate on the control grid extended by ``horizon`` steps.

        Returns:
            ``(pose, rate)``, each ``(N + horizon, 6)``: row ``k`` is episode time ``k dt``.
        """
        n = self.pose.shape[0] + int(horizon)
        if self.motion is None:
            return np.tile(self.neutral, (n, 1)), np.zeros((n, 6))
        samples = self.motion.sample(np.arange(n) * self.dt)
        return np.asarray(samples.pose, dtype=float), np.asarray(samples.velocity, dtype=float)

    def plant_table(self, step: float, duration: float) -> TabulatedMotion | None:
        """The motion tabulated on a plant's grid over ``[0, duration]`` (``None`` if still).

        The plant asks for the base at each of its sub-steps: the table gives the same numbers
        as the analytic motion without evaluating the wave sum at every call.
        """
        if self.motion is None:
            return None
        count = int(round(duration / step)) + 1
        return TabulatedMotion(self.motion, 0.0, step, count)


def record_duration(needed: float) -> float:
    """Length [s] of the record an episode needing ``needed`` seconds of motion uses.

    :data:`RECORD_DURATION`, or the next whole multiple of it when ``needed`` (warm-up +
    episode + :data:`RECORD_MARGIN`) is longer.
    """
    return RECORD_DURATION * max(1, math.ceil(float(needed) / RECORD_DURATION - 1e-12))


@functools.lru_cache(maxsize=4)
def motion_record(sea: str, seed: int, duration: float = RECORD_DURATION) -> PlatformMotion:
    """The platform motion of ``sea`` and ``seed`` over a record of ``duration`` [s] (cached).

    Raises:
        UnknownChoiceError: Unknown sea state (the valid ones are listed).
    """
    return platform_motion(_sea_state(sea), seed=int(seed), duration=float(duration))


def true_base_motion(sea: str, seed: int, dt: float, n: int, warmup: float) -> BaseTruth:
    """The true base motion of ``n`` control steps of ``dt`` after ``warmup`` seconds.

    Args:
        sea: Sea-state name (:data:`redundancy.motion.SEA_STATES`).
        seed: Seed of the wave phases.
        dt: Control period [s].
        n: Number of control steps.
        warmup: Motion time before episode time 0 [s], rounded to whole control periods.

    Raises:
        UnknownChoiceError: Unknown sea state (the valid ones are listed).
    """
    return _cached_truth(sea, int(seed), float(dt), int(n), float(warmup))


@functools.lru_cache(maxsize=8)
def _cached_truth(sea: str, seed: int, dt: float, n: int, warmup: float) -> BaseTruth:
    state = _sea_state(sea)
    motion = motion_record(state.name, seed, record_duration(warmup + n * dt + RECORD_MARGIN))
    neutral = np.array([0.0, 0.0, float(motion.neutral_height), 0.0, 0.0, 0.0])
    neutral.flags.writeable = False
    if state.kind == "still":
        pose = np.tile(neutral, (n, 1))
        rate = np.zeros((n, 6))
        shifted, source, offset = None, None, 0.0
    else:
        offset = int(round(warmup / dt)) * dt
        shifted, source = ShiftedMotion(motion, offset), motion
        samples = shifted.sample(np.arange(n) * dt)
        pose = np.asarray(samples.pose, dtype=float)
        rate = np.asarray(samples.velocity, dtype=float)
    for array in (pose, rate):
        array.flags.writeable = False
    return BaseTruth(state, shifted, source, offset, pose, rate, neutral, dt)
