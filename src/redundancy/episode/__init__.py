"""Closed-loop episodes: one trajectory, one sea state, one plant, one controller, one seed.

The data flow of one closed-loop episode (drawn on the documentation's design page,
``docs/design.md``):

1. the sea state and seed give the true platform motion ``b(t)`` (:mod:`.base_motion`);
2. a sensing source tells the controller what it knows of it (:mod:`.sensing`, named by
   ``Scenario.sensing``: an IMU of a grade through the motion reference unit, warmed up on
   ``warmup`` seconds of motion before the episode starts; the platform's leg encoders; or the
   true motion);
3. the world-frame reference ``p*_world(t)`` (the trajectory mapped into the world through the
   arm mount at the neutral pose) is expressed in the arm frame through the *sensed* pose, with
   its rate; MPC controllers also get a preview over their horizon (:mod:`.preview`);
4. the controller the scenario names (:mod:`.controllers`; reactive resolvers, the MPC
   variants, and methods added with :func:`register_method`) answers with joint references;
5. the plant follows them: ``"kinematic"`` integrates the commanded joint velocity exactly over
   the control period (positions are clipped nowhere, so a method that commands a joint past
   its limit shows the violation); ``"hydraulic"`` is :class:`redundancy.plant.HydraulicPlant`
   on the *true* moving base (:mod:`.loop`);
6. the metrics (:mod:`.metrics`, definitions in :mod:`redundancy.metrics`) use the *true*
   platform motion.

Everything is deterministic for a given :class:`Scenario` (seeds drive the waves and the IMU).
This package does not depend on the benchmark harness (:mod:`redundancy.bench`), which builds
on it.

>>> from redundancy.episode import Scenario, run_episode              # doctest: +SKIP
>>> run_episode(Scenario(method="qp-dls", sea_state="moderate")).metrics["rms_error_m"]
"""

from .base_motion import BaseTruth, true_base_motion
from .controllers import (
    available_methods,
    build_controller,
    method_plants,
    register_method,
    registered_methods,
    unregister_method,
)
from .loop import MOUNT_OFFSET, run_episode
from .metrics import METRIC_NAMES, episode_metrics
from .result import EpisodeResult
from .scenario import CONTROLLERS, PLANTS, SCENARIO_COLUMNS, Scenario
from .sensing import (
    DEFAULT_SENSING,
    SENSING_SOURCES,
    SensedBase,
    parse_sensing,
    sense_base,
    sensing_names,
)

__all__ = [
    "BaseTruth",
    "CONTROLLERS",
    "DEFAULT_SENSING",
    "EpisodeResult",
    "METRIC_NAMES",
    "MOUNT_OFFSET",
    "PLANTS",
    "SCENARIO_COLUMNS",
    "SENSING_SOURCES",
    "Scenario",
    "SensedBase",
    "available_methods",
    "build_controller",
    "episode_metrics",
    "method_plants",
    "parse_sensing",
    "register_method",
    "registered_methods",
    "run_episode",
    "sense_base",
    "sensing_names",
    "true_base_motion",
    "unregister_method",
]
