"""The controller a scenario names, and a registry of extra reactive methods.

Reactive episodes use a :class:`~redundancy.controller.ResolverController` on one of the
resolver registry's methods (:func:`redundancy.resolvers.available_methods`); MPC episodes the
variant of :func:`redundancy.mpc.make_mpc`. Methods from elsewhere (another library's IK, a
user's controller) join with :func:`register_method`: the benchmark harness registers its peer
methods (pink) this way, so this package needs nothing from the harness.

On the hydraulic plant the default limit set is the plant-aware one (``limits="auto"``):
:func:`redundancy.limits.plant_limits` from the servo model identified on the thesis plant
(:func:`thesis_servo_model`), and every command, reactive or MPC, passes through a
:class:`~redundancy.controller.CommandGuard` on the hard box. ``limits="standard"`` gives the
limits of the kinematic loop alone (commands unguarded), ``limits="plant"`` the plant-aware set
on either plant. The machine-aware MPC (``"mpc-servo"``) gets the same plant-aware limits at
every node (but the one-period command window, which its servo model replaces), with its own
pump headroom (:data:`SERVO_MPC_PUMP_HEADROOM`), its servo margin widened by its model's
prediction error, and the servo model of :func:`thesis_servo_dynamics`; it keeps its commands
inside the hard box itself. The reactive methods' pump rows allow more for the transients of
a change of command (:data:`PUMP_TRANSIENT`).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

from .._validation import check_choice, check_options
from ..actuators import CylinderSet
from ..arm import PlanarArm
from ..controller import CommandGuard, Controller, GuardedController, ResolverController
from ..errors import InvalidInputError
from ..limits import (
    CommandAccelLimit,
    LoadValveFlowLimit,
    ValveFlowLimit,
    default_limits,
    plant_limits,
    working_box,
)
from ..mpc import make_mpc
from ..resolvers import available_methods as _resolver_methods
from .scenario import PLANTS, Scenario

__all__ = [
    "LIMIT_SETS",
    "MethodFactory",
    "PUMP_TRANSIENT",
    "RegisteredMethod",
    "SERVO_MPC_PUMP_HEADROOM",
    "available_methods",
    "build_controller",
    "method_plants",
    "register_method",
    "registered_methods",
    "thesis_servo_dynamics",
    "thesis_servo_model",
    "unregister_method",
]

LIMIT_SETS: tuple[str, ...] = ("auto", "plant", "standard")
"""Limit sets of an episode: ``"auto"`` is ``"plant"`` on the hydraulic plant, else standard."""

VALVE_HEADROOM = 0.9
"""Share of each valve's opening (at the reported load) the plant-aware limits give the
feed-forward; the rest is the servo's. Measured on the thesis plant: with all of it the valves
saturated 31 % of the time on the stretched circle, with 0.9 under 0.2 %, and 0.8 cost 30 %
more tracking error than 0.9 there.
"""

PUMP_HEADROOM = 0.75
"""Share of the pump capacity the episodes' plant-aware pump rows give the feed-forward.

Measured on the thesis plant: while the joints change speed, the servo transients draw up to a
third more than the feed-forward's demand for a few periods, so a quarter of the capacity is
kept for them (with 0.85, stretched square paths reached 1.06 times the capacity). One
stretched square in a moderate sea (seed 1) still peaks at 1.005 for one period, and at 1.007
with 0.7: that transient does not scale with the headroom, so 0.75 is kept (the transient
allowance of :data:`PUMP_TRANSIENT` removes it).
"""

PUMP_TRANSIENT = 3.0
"""Factor on the identified servo overshoot in the plant-aware pump rows, the reactive
methods' and the machine-aware MPC's (``transient_factor`` of
:func:`redundancy.limits.plant_limits`).

After a joint reverses at a corner the servo overshoots the change of command by more than
its step response does (a joint-2 transient at the stretched square's corner, moderate sea,
seed 1, took the pump to 1.005x for one period with the identified overshoot). On the grids of
:data:`SERVO_MPC_PUMP_HEADROOM` (84 episodes each) with 3, qp-pinv / qp-dls / qp-condition:
A 0 / 0 / 0 episodes over the pump (largest peaks 0.976 / 0.986 / 0.97x; with 1: 1 / 0 / 0,
1.005 / 0.987 / 0.996x), B 1 / 0 / 0 (qp-pinv 1.017x on the stretched square in the rough
sea, seed 4, the same with 1), C 0 / 0 / 0 (1.000 / 0.92 / 0.917x); the RMS errors moved by
under 1.5 %.
"""

SERVO_MPC_PUMP_HEADROOM = 0.7
"""Share of the pump capacity the machine-aware MPC's pump rows give the feed-forward.

The MPC runs the joints at their speed limits on the stretched paths and the servo transients
it excites draw more on top of the feed-forward than the reactive methods' do; its pump rows
carry the reactive methods' allowance for a change of command (:data:`PUMP_TRANSIENT`).
Measured with its strict command windows, prediction margin and each way's rate limit
(:class:`redundancy.mpc.ServoMPCController`) on grids of hydraulic episodes (every path, both
sizes; A: still and moderate seas, seeds 0-2; B: calm, rough and thesis-regular seas, seeds
3-4; A and B chose it; held out, C: calm, moderate and rough seas, seeds 5-6, and D: calm,
moderate, rough and thesis-regular seas, seeds 7-8), the episodes over the pump or a limit:
0.7 with the allowance: A / B / C / D 0 / 0 / 0 / 0 (largest peaks 0.958 / 0.969 / 0.929 /
0.993x); 0.75 with it: A 0, B 3 (1.084x: joint 2 ringing at start-up on the nominal line in
the regular sea); without it, 0.75 (before each way's rate limit): A 4, B 4 (up to
1.088x), 0.7: A 0, B 2 (1.103x), 0.65: A / B / C 0 / 0 / 0 (0.940 / 0.992 / 0.860x). The
price of a lower share is tracking where the pump binds: the stretched circle on A 87 mm at
0.7 with the allowance, 107 mm at 0.65 without it (the best reactive method 98 mm).
"""


@functools.lru_cache(maxsize=1)
def thesis_servo_model():
    """The servo model of the thesis plant (:func:`redundancy.plant.identify_servo`), once."""
    from ..plant import HydraulicPlant, identify_servo

    return identify_servo(HydraulicPlant.thesis())


@functools.lru_cache(maxsize=1)
def thesis_servo_dynamics():
    """The thesis plant's servo as the MPC drives it, once per process.

    :func:`redundancy.mpc.identify_command_response` on top of :func:`thesis_servo_model`.
    """
    from ..mpc import identify_command_response
    from ..plant import HydraulicPlant

    return identify_command_response(HydraulicPlant.thesis(), thesis_servo_model())


def command_guard(arm: PlanarArm, cylinders: CylinderSet) -> CommandGuard:
    """The guard on the hard box (joint limits and strokes), speed and valve-flow limits."""
    lower, upper = working_box(arm, cylinders)
    return CommandGuard(
        lower, upper, arm.velocity_limit, [ValveFlowLimit(cylinders), LoadValveFlowLimit(cylinders)]
    )

MethodFactory = Callable[[Scenario, PlanarArm, CylinderSet], Controller]
"""``factory(scenario, arm, cylinders) -> Controller`` for one registered method."""


@dataclass(frozen=True)
class RegisteredMethod:
    """A reactive method that is not one of the resolver registry's.

    Attributes:
        name: The method name used in scenarios and results.
        factory: Builds its controller.
        plants: The plants it can run on.
    """

    name: str
    factory: MethodFactory
    plants: tuple[str, ...]


_REGISTRY: dict[str, RegisteredMethod] = {}


def register_method(
    name: str, factory: MethodFactory, *, plants: tuple[str, ...] = PLANTS
) -> None:
    """Make ``name`` a reactive method of episodes (replacing an earlier registration).

    Args:
        name: Method name; must not be one of the resolver registry's methods.
        factory: ``factory(scenario, arm, cylinders) -> Controller``.
        plants: The plants the method runs on (default: all).

    Raises:
        InvalidInputError: The name is a resolver method, or ``plants`` names no valid plant.
    """
    if not isinstance(name, str) or not name:
        raise InvalidInputError("name", f"expected a non-empty string, got {name!r}")
    if name in _resolver_methods():
        raise InvalidInputError("name", f"{name!r} is already a resolver method")
    if not callable(factory):
        raise InvalidInputError("factory", f"expected a callable, got {factory!r}")
    plants = tuple(plants)
    if not plants:
        raise InvalidInputError("plants", "needs at least one plant")
    for plant in plants:
        check_choice("plant", plant, PLANTS)
    _REGISTRY[name] = RegisteredMethod(name, factory, plants)


def unregister_method(name: str) -> None:
    """Remove a method added with :func:`register_method`.

    Raises:
        UnknownChoiceError: ``name`` is not a registered method (those are listed).
    """
    check_choice("registered method", name, _REGISTRY)
    del _REGISTRY[name]


def registered_methods() -> list[str]:
    """Names of the methods added with :func:`register_method`, in registration order."""
    return list(_REGISTRY)


def available_methods() -> list[str]:
    """Reactive methods an episode can use: the resolver registry's, then the registered ones."""
    return list(_resolver_methods()) + registered_methods()


def method_plants(method: str) -> tuple[str, ...]:
    """The plants a reactive method can run on.

    Raises:
        UnknownChoiceError: Unknown method (the valid ones are listed).
    """
    check_choice("method", method, available_methods())
    entry = _REGISTRY.get(method)
    return entry.plants if entry is not None else PLANTS


def _plant_limits(
    scenario: Scenario,
    arm: PlanarArm,
    cylinders: CylinderSet,
    pump_headroom: float = PUMP_HEADROOM,
    position_margin: object = 0.0,
    transient_factor: float = 1.0,
    limit_stops: bool = True,
) -> list:
    """:func:`redundancy.limits.plant_limits` with the episodes' headrooms."""
    return plant_limits(
        arm, cylinders, thesis_servo_model(), scenario.dt, valve_headroom=VALVE_HEADROOM,
        pump_headroom=pump_headroom, position_margin=position_margin,
        transient_factor=transient_factor, limit_stops=limit_stops,
    )


def build_controller(
    scenario: Scenario, arm: PlanarArm, cylinders: CylinderSet, **options: object
) -> Controller:
    """The controller a scenario names.

    Args:
        scenario: The scenario.
        arm: The arm.
        cylinders: Its cylinders (for the MPC's stroke and flow limits).
        **options: ``backend`` for the reactive QP resolvers; ``limits``, one of
            :data:`LIMIT_SETS` (module docstring; default ``"auto"``).

    Raises:
        UnknownChoiceError: Unknown method (the valid ones are listed).
        InvalidInputError: A registered method asked for on a plant it does not run on.
    """
    check_options("build_controller", options, ["backend", "limits"])
    limit_set = options.pop("limits", "auto")
    check_choice("limit set", limit_set, LIMIT_SETS)
    plant_aware = limit_set == "plant" or (limit_set == "auto" and scenario.plant == "hydraulic")
    if scenario.controller == "mpc-servo":
        # The machine-aware MPC keeps its own reference (its commands never leave the hard
        # box) and predicts the servos, so it is not wrapped in the guard, which would restart
        # the reference at the measured position every period.
        limits, window = default_limits(arm, cylinders), []
        dynamics = thesis_servo_dynamics()
        if plant_aware:
            # Every plant-aware limit at every node, the machine's signals held over the
            # horizon, but the one-period command window, which bounds the commanded interval
            # only (the servo model's acceleration rows bound the predicted motion after it).
            # Without the window the first command chattered between its speed bounds near a
            # joint limit: the pump peaked at 1.20-1.27x on the stretched circle, 0.96-1.00x
            # with it (seeds 0-1, still and moderate seas). The servo margin is widened by
            # the model's prediction error: braking toward a joint limit in the moderate sea,
            # the second joint ran up to 10 mrad ahead of its prediction and 2-2.5 mrad past
            # the limit (3 of 84 episodes) without it. Its stops are not held to the servo's
            # acceleration (limit_stops): the model predicts them, and held, the pump reached
            # 1.06x on the stretched square-corners (still and moderate seas, seeds 0-2).
            every = _plant_limits(
                scenario, arm, cylinders, SERVO_MPC_PUMP_HEADROOM, dynamics.prediction_error,
                transient_factor=PUMP_TRANSIENT, limit_stops=False,
            )
            window = [lim for lim in every if isinstance(lim, CommandAccelLimit)]
            limits = [lim for lim in every if not isinstance(lim, CommandAccelLimit)]
        return make_mpc(
            "mpc-servo", arm, cylinders=cylinders, dt=scenario.dt, limits=limits,
            commanded_limits=window, dynamics=dynamics,
        )
    if scenario.controller != "reactive":
        if not plant_aware:
            return make_mpc(scenario.controller, arm, cylinders=cylinders, dt=scenario.dt)
        # At every node, the plant-aware limits that depend on the configuration alone (the
        # servo margin and the braking distance, with the standard ones); the others observe
        # the machine's signals of the current period (Limit.observes), which hold for the
        # commanded interval only. (The one-period command window at every node would hold
        # the whole plan to the last command's neighbourhood: the tracking error grew 5x on
        # the stretched paths and 200x on the nominal horizontal line.)
        every = _plant_limits(scenario, arm, cylinders, limit_stops=False)
        mpc = make_mpc(
            scenario.controller, arm, cylinders=cylinders, dt=scenario.dt,
            limits=[lim for lim in every if not lim.observes],
            commanded_limits=[lim for lim in every if lim.observes],
        )
        return GuardedController(mpc, command_guard(arm, cylinders))
    plants = method_plants(scenario.method)
    if scenario.plant not in plants:
        raise InvalidInputError(
            "method",
            f"{scenario.method!r} runs on the {', '.join(plants)} plant only, not "
            f"{scenario.plant!r}",
        )
    entry = _REGISTRY.get(scenario.method)
    if entry is not None:
        return entry.factory(scenario, arm, cylinders)
    if plant_aware:
        limits = _plant_limits(scenario, arm, cylinders, transient_factor=PUMP_TRANSIENT)
        return ResolverController(
            scenario.method, arm, gain=scenario.gain, guard=command_guard(arm, cylinders),
            limits=limits, **options,
        )
    return ResolverController(scenario.method, arm, gain=scenario.gain, **options)
