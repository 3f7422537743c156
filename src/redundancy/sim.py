"""Closed-loop episodes under their historical name (the code is :mod:`redundancy.episode`).

``from redundancy.sim import Scenario, run_episode`` keeps working; new code may import the
same names from :mod:`redundancy.episode`.
"""

from .episode import (
    CONTROLLERS,
    METRIC_NAMES,
    PLANTS,
    EpisodeResult,
    Scenario,
    build_controller,
    episode_metrics,
    run_episode,
)

__all__ = [
    "CONTROLLERS",
    "EpisodeResult",
    "METRIC_NAMES",
    "PLANTS",
    "Scenario",
    "build_controller",
    "episode_metrics",
    "run_episode",
]
