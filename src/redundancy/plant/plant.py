"""The hydraulic plant: one episode (:class:`HydraulicPlant`) or many at once.

:class:`HydraulicPlant` runs one episode, :class:`BatchHydraulicPlant` ``B`` of them together.

Episode interface (shared by both; the batch adds a leading axis ``B`` to every array)::

    plant.reset(q0)
    sample = plant.advance(t, duration, q_ref, qdot_ref, base)   # closed loop
    sample = plant.apply_valves(t, duration, u, base)             # open loop, u in [-1, 1]

Over ``[t, t + duration]`` the joint servos track ``q_ref - qdot_ref (t + duration - s)``:
the position reference ramps at ``qdot_ref`` and reaches ``q_ref`` at the end of the interval
(the controller's ``Command.q_ref`` is the reference for ``t + dt``). ``base`` is ``None`` (a
fixed, level base) or a callable ``base(times (K,)) -> samples`` with ``.pose``, ``.velocity``
and ``.acceleration`` arrays ``(K, 6)`` (``redundancy.motion``'s ``MotionSamples``), sampled
at the plant's own steps; a :class:`redundancy.motion.TabulatedMotion` on the plant's grid is
sliced directly (the same numbers, without a call per interval). The plant raises
:class:`redundancy.errors.IntegrationError` with the time and state of the first step whose
state is non-finite or out of physical range.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _validation as v
from ..actuators import CylinderSet, thesis_cylinders
from ..arm import PlanarArm, thesis_arm
from ..errors import IntegrationError, InvalidInputError
from ..motion.tabulated import TabulatedMotion
from .dynamics import ArmInertia, arm_terms_function
from .engine import make_engine
from .model import (
    N_BASE,
    N_REFERENCE,
    N_STATE,
    OUTPUT_SLICES,
    STATE_SLICES,
    PlantModel,
    cylinder_kinematics,
)
from .parameters import PlantParameters
from .servo import JointServo

__all__ = ["BatchHydraulicPlant", "HydraulicPlant", "PlantSample"]

PRESSURE_LIMIT = 1e9
"""A piston pressure beyond 10 kbar means the integration has failed [Pa]."""
SPEED_LIMIT = 1e3
"""A joint speed beyond this means the integration has failed [rad/s or m/s]."""

Base = Callable[[np.ndarray], object] | None


@functools.lru_cache(maxsize=8)
def _arm_terms(inertia: ArmInertia):
    """:func:`.dynamics.arm_terms_function`, built once per mass properties and process."""
    return arm_terms_function(inertia)


@dataclass(frozen=True)
class PlantSample:
    """State and signals of the plant at the end of an interval.

    For :class:`BatchHydraulicPlant` every array has a leading batch axis and ``faults`` is a
    tuple with one tuple per episode.

    Attributes:
        t: Time at the end of the interval [s].
        q: True joint positions (3,) [rad, rad, m].
        qdot: True joint velocities (3,).
        q_measured: Encoder and potentiometer readings (3,).
        cylinder_extension: Piston positions in their strokes (3,) [m].
        p_piston: Piston-side pressures (3,) [Pa].
        p_rod: Rod-side pressures (3,) [Pa] (tied to supply).
        valve_command: Spool opening demand after the amplifier and end-stop switches (3,),
            in [-1, 1].
        valve_flow: Flow into each piston side (3,) [m^3/s], at the last step.
        pump_flow: Flow the supply delivers [m^3/s] (negative: oil returned to it).
        valve_saturated: Whether each amplifier was saturated at any step of the interval.
        faults: Names of the events of the interval: ``"end_stop:<cylinder>"`` (a switch
            blocked a command), ``"contact:<cylinder>"`` (piston on a mechanical stop),
            ``"cavitation:<cylinder>"``, ``"pump_overload"`` (demand above the pump's
            capacity), ``"valve_command_nan:<cylinder>"``, ``"valve_command_clipped:<cylinder>"``.
        valve_volume: Oil passed into each piston side since reset (3,) [m^3].
        pump_volume: Oil delivered by the supply since reset [m^3].
        saturation_fraction: Fraction of the interval's steps with each amplifier saturated.
        peak_pump_flow: Largest supply flow over the interval [m^3/s].
        spool_deviation: The valves' spool-position monitors: the largest distance over the
            interval between each spool and where a free spool would be for the same
            demand (3,) [-, in units of full opening]; 0 for a healthy valve, the stuck
            opening's distance from it for a stuck one.
    """

    t: float
    q: np.ndarray
    qdot: np.ndarray
    q_measured: np.ndarray
    cylinder_extension: np.ndarray
    p_piston: np.ndarray
    p_rod: np.ndarray
    valve_command: np.ndarray
    valve_flow: np.ndarray
    pump_flow: float | np.ndarray
    valve_saturated: np.ndarray
    faults: tuple
    valve_volume: np.ndarray
    pump_volume: float | np.ndarray
    saturation_fraction: np.ndarray
    peak_pump_flow: float | np.ndarray
    spool_deviation: np.ndarray


_OPTION_NAMES = tuple(f.name for f in dataclasses.fields(PlantParameters))


def _parameters(options: dict) -> tuple[PlantParameters, dict]:
    """Split keyword options into PlantParameters fields and the rest."""
    fields = {k: options.pop(k) for k in list(options) if k in _OPTION_NAMES}
    if "servo_mode" in options:
        servo = fields.get("servo", JointServo())
        fields["servo"] = dataclasses.replace(servo, mode=options.pop("servo_mode"))
    params = PlantParameters(**fields)
    params.validate()
    return params, options


class _Plant:
    """Shared implementation over a batch of ``B`` episodes."""

    def __init__(
        self,
        batch: int,
        arm: PlanarArm | None = None,
        cylinders: CylinderSet | None = None,
        parameters: PlantParameters | None = None,
        engine: str = "auto",
    ) -> None:
        self.batch = int(v.as_scalar("batch", batch, low=1))
        self.arm = arm if arm is not None else thesis_arm()
        self.cylinders = cylinders if cylinders is not None else thesis_cylinders()
        self.parameters = parameters if parameters is not None else PlantParameters()
        self.parameters.validate()
        v.check_choice("engine", engine, ("auto", "compiled", "casadi-vm"))
        if self.arm.n != 3 or self.cylinders.n != 3:
            raise InvalidInputError("arm", "the hydraulic plant models a three-joint arm")
        self.model = PlantModel(self.parameters, self.cylinders)
        self._engine_choice = engine
        self._engines: dict[bool, Any] = {}  # fixed / moving base, built on first use
        self._params: dict[bool, np.ndarray] = {}
        self._arm_terms = _arm_terms(self.parameters.inertia)
        self.dt = self.parameters.dt
        self.supply_pressure = self.model.supply_pressure
        self.names = tuple(c.name for c in self.cylinders.cylinders)
        self._tau_cache: dict[int, np.ndarray] = {}
        self._zero_base: dict[int, np.ndarray] = {}
        self._offsets: dict[int, np.ndarray] = {}
        self._table: tuple[TabulatedMotion, np.ndarray] | None = None
        self._x = np.zeros((self.batch, N_STATE))
        self._ref = np.zeros((self.batch, N_REFERENCE))
        self._p_rod = np.full((self.batch, 3), self.supply_pressure)
        self._squeeze = False
        self._no_faults = ((),) * self.batch
        o = OUTPUT_SLICES
        self._pump_column = o["pump_flow"].start
        # the flag outputs (end stop, contact, cavitation per joint), and the fault names of
        # each pattern of raised flags, formed once (_faults)
        kinds = ("end_stop", "contact", "cavitation")
        self._flag_list = [o[kind].start + i for kind in kinds for i in range(3)]
        self._flag_columns = np.array(self._flag_list)
        self._fault_labels = [f"{kind}:{name}" for kind in kinds for name in self.names] + [
            "pump_overload"
        ]
        self._fault_names: dict[tuple[bool, ...], tuple[str, ...]] = {}
        self.t = 0.0
        self._ready = False

    def _engine(self, moving: bool) -> Any:
        """The engine of the fixed (``False``) or moving base, built (or loaded) on first use."""
        engine = self._engines.get(moving)
        if engine is None:
            model = self.model
            engine = make_engine(
                model.step_function(moving),
                self._engine_choice,
                key=(model.structure, model.parameter_names, moving),
            )
            self._params[moving] = np.ascontiguousarray(model.step_parameters(moving))
            for array in (self._x, self._ref, self._params[moving], *self._tau_cache.values(),
                          *self._zero_base.values()):
                engine.register(array)
            self._engines[moving] = engine
        return engine

    # ------------------------------------------------------------------ properties
    @property
    def engine(self) -> str:
        """``"compiled"`` or ``"casadi-vm"``."""
        return self._engine(False).name

    @property
    def rate(self) -> float:
        """Plant rate [Hz]."""
        return self.parameters.rate

    @property
    def valve_gain(self) -> float:
        """K_v [m^3/s/sqrt(Pa)] (eq. 3.5)."""
        return self.model.kv

    @property
    def gains(self) -> dict[str, np.ndarray]:
        """Servo gains ``kp`` [V/rad, V/m], ``ki`` and the fixed feed-forwards ``ff_*``."""
        m = self.model
        return {"kp": m.kp, "ki": m.ki, "ff_extend": m.ff_extend, "ff_retract": m.ff_retract}

    # ------------------------------------------------------------------ model helpers
    def holding_pressure(self, q: object, gravity: Sequence[float] | None = None) -> np.ndarray:
        """Piston pressures (3,) [Pa] that hold the arm still at ``q`` against gravity.

        Args:
            q: Joint positions (3,).
            gravity: In-plane specific gravity in the arm frame (2,) [m/s^2]; default the
                fixed base's ``(0, -g)``.
        """
        q = self.arm.check_configuration(q)
        g = [0.0, -self.parameters.gravity] if gravity is None else list(gravity)
        _, _, torque = self._arm_terms(q, np.zeros(3), g)
        _, rate = cylinder_kinematics(self.cylinders, q)
        force = np.asarray(torque.full()).ravel() / np.asarray(rate, dtype=float)
        a1, a2 = self.cylinders.piston_area, self.cylinders.annulus_area
        return (force + a2 * self.supply_pressure) / a1

    def extensions(self, q: np.ndarray) -> np.ndarray:
        """Cylinder extensions (3,) [m] at joint positions q."""
        ext, _ = cylinder_kinematics(self.cylinders, q)
        return np.asarray(ext, dtype=float)

    # ------------------------------------------------------------------ episode
    def _reset(self, q0: np.ndarray, p_piston: np.ndarray | None, t0: float) -> None:
        stroke = self.cylinders.stroke
        for b in range(self.batch):
            ext = self.extensions(q0[b])
            if np.any(ext < -1e-9) or np.any(ext > stroke + 1e-9):
                raise InvalidInputError(
                    "q0", f"configuration {q0[b]} puts a cylinder outside its stroke ({ext} m)"
                )
        x = np.zeros((self.batch, N_STATE))
        x[:, STATE_SLICES["q"]] = q0
        if p_piston is None:
            x[:, STATE_SLICES["p_piston"]] = [self.holding_pressure(q) for q in q0]
        else:
            x[:, STATE_SLICES["p_piston"]] = p_piston
        x[:, STATE_SLICES["pressure_filter"]] = x[:, STATE_SLICES["p_piston"]]
        self._x[:] = x
        self.t = float(t0)
        self._ready = True

    def _steps(self, t: object, duration: object) -> tuple[float, int]:
        if not self._ready:
            raise InvalidInputError("plant", "call reset(q0) before advancing")
        if not (type(t) is float and math.isfinite(t)):  # the common case checked cheaply
            t = v.as_scalar("t", t)
        if abs(t - self.t) > 0.5 * self.dt:
            raise InvalidInputError("t", f"the plant is at t = {self.t:.6f} s, got {t:.6f} s")
        if not (type(duration) is float and math.isfinite(duration) and duration > 0.0):
            duration = v.as_scalar("duration", duration, positive=True)
        steps = int(round(duration / self.dt))
        if steps < 1 or abs(steps * self.dt - duration) > 1e-9 * max(1.0, duration):
            raise InvalidInputError(
                "duration",
                f"must be a whole number of plant steps of {self.dt:g} s, got {duration}",
            )
        return t, steps

    def _tau(self, steps: int) -> np.ndarray:
        tau = self._tau_cache.get(steps)
        if tau is None:
            tau = (steps - 1 - np.arange(steps)) * self.dt
            self._tau_cache[steps] = tau
            for engine in self._engines.values():
                engine.register(tau)
        return tau

    def _base_input(self, t: float, steps: int, base) -> tuple[np.ndarray, bool]:
        if base is None:
            zero = self._zero_base.get(steps)
            if zero is None:
                zero = np.zeros((1, steps, N_BASE))
                self._zero_base[steps] = zero
                for engine in self._engines.values():
                    engine.register(zero)
            return zero, False
        if isinstance(base, TabulatedMotion):
            window = self._table_window(base, t, steps)
            if window is not None:
                return window, True
        offsets = self._offsets.get(steps)
        if offsets is None:
            offsets = np.arange(steps) * self.dt
            self._offsets[steps] = offsets
        times = t + offsets
        if callable(base):
            return self._sample_base(base, times)[None], True
        bases = list(base)
        if len(bases) != self.batch or not all(callable(b) for b in bases):
            raise InvalidInputError(
                "base", f"expected None, a callable or {self.batch} callables, got {base!r}"
            )
        return np.stack([self._sample_base(b, times) for b in bases]), True

    def _table_window(self, table: TabulatedMotion, t: float, steps: int) -> np.ndarray | None:
        """Base input of ``steps`` plant steps from ``t``, sliced out of a table on our grid.

        The same numbers the table's ``sample`` gives; ``None`` when off the grid.
        """
        if abs(table.step - self.dt) > 1e-12 * self.dt:
            return None
        position = (t - table.start) / table.step
        first = round(position)
        if abs(position - first) > 1e-6 or first < 0 or first + steps > table.count:
            return None
        cached = self._table
        if cached is None or cached[0] is not table:
            grid = table.start + np.arange(table.count) * table.step
            cached = (table, self._sample_base(table, grid))
            self._table = cached
        return cached[1][None, first : first + steps]

    @staticmethod
    def _sample_base(base, times: np.ndarray) -> np.ndarray:
        samples = base(times)
        try:
            parts = (samples.pose, samples.velocity, samples.acceleration)
        except AttributeError:
            raise InvalidInputError(
                "base", "base(t) must return an object with .pose, .velocity, .acceleration"
            ) from None
        out = np.concatenate([np.asarray(p, dtype=float) for p in parts], axis=1)
        if out.shape != (times.shape[0], N_BASE):
            raise InvalidInputError(
                "base",
                f"pose/velocity/acceleration must each be ({times.shape[0]}, 6), got {out.shape}",
            )
        return np.ascontiguousarray(out)

    def _run(self, t: float, steps: int, ref: np.ndarray, base, extra_faults=None) -> PlantSample:
        base_input, moving = self._base_input(t, steps, base)
        x = self._x
        y_last, y_max, y_sum, bad, code, x_bad = self._engine(moving).run(
            x, ref, self._tau(steps), base_input, self._params[moving], PRESSURE_LIMIT,
            SPEED_LIMIT,
        )
        if (bad[0] if self.batch == 1 else bad.max()) >= 0:
            self._fail(t, bad, code, x_bad)
        self.t = t + steps * self.dt
        return self._sample(steps, y_last, y_max, y_sum, extra_faults)

    def _fail(self, t: float, bad: np.ndarray, code: np.ndarray, x_bad: np.ndarray) -> None:
        """Raise IntegrationError for the earliest failing episode."""
        failing = np.flatnonzero(bad >= 0)
        episode = int(failing[np.argmin(bad[failing])])
        state = x_bad[episode].copy()
        time = t + (int(bad[episode]) + 1) * self.dt
        if code[episode] == 1:
            names = [k for k, s in STATE_SLICES.items() if not np.all(np.isfinite(state[s]))]
            reason = f"non-finite state ({', '.join(names)})"
        else:
            reason = (
                f"state out of range (|p_piston| > {PRESSURE_LIMIT:.0e} Pa or "
                f"|qdot| > {SPEED_LIMIT:.0e})"
            )
        if self.batch > 1:
            reason += f" in episode {episode}"
        self._ready = False
        raise IntegrationError(time, state, reason)

    def _quiet(self, y_max: np.ndarray, capacity: float) -> bool:
        """Whether no episode raised a flag or overloaded the pump over the interval."""
        if self.batch == 1:  # plain floats: cheaper than a few numpy calls on 25 numbers
            row = y_max[0].tolist()
            return row[self._pump_column] <= capacity and all(
                row[i] <= 0.5 for i in self._flag_list
            )
        return bool(
            y_max[:, self._pump_column].max() <= capacity
            and not (y_max[:, self._flag_columns] > 0.5).any()
        )

    def _faults(self, y_max: np.ndarray, extra_faults) -> tuple:
        capacity = self.cylinders.supply.pump_flow * (1.0 + 1e-9)
        if extra_faults is None and self._quiet(y_max, capacity):
            return self._no_faults
        faults = []
        for b, row in enumerate(y_max.tolist()):
            # which flags are up (end stop, contact, cavitation per joint) and the overload
            pattern = tuple(row[i] > 0.5 for i in self._flag_list) + (
                row[self._pump_column] > capacity,
            )
            names = self._fault_names.get(pattern)
            if names is None:
                names = self._fault_names[pattern] = tuple(sorted(
                    name for name, up in zip(self._fault_labels, pattern, strict=True) if up
                ))
            if extra_faults is not None:
                names = tuple(sorted(names + tuple(extra_faults[b])))
            faults.append(names)
        return tuple(faults)

    def _sample(self, steps, y_last, y_max, y_sum, extra_faults) -> PlantSample:
        o = OUTPUT_SLICES
        s = STATE_SLICES
        x_end = self._x
        sat_fraction = y_sum[:, o["valve_saturated"]] / steps
        faults = self._faults(y_max, extra_faults)
        if self.batch == 1 and self._squeeze:
            x0, y0 = x_end[0].copy(), y_last[0].copy()  # private copies; views below
            return PlantSample(
                t=self.t,
                q=x0[s["q"]],
                qdot=x0[s["qdot"]],
                q_measured=y0[o["q_measured"]],
                cylinder_extension=y0[o["cylinder_extension"]],
                p_piston=x0[s["p_piston"]],
                p_rod=self._p_rod[0].copy(),
                valve_command=y0[o["valve_command"]],
                valve_flow=y0[o["valve_flow"]],
                pump_flow=float(y0[o["pump_flow"].start]),
                valve_saturated=sat_fraction[0] > 0.0,
                faults=faults[0],
                valve_volume=x0[s["valve_volume"]],
                pump_volume=float(x0[s["pump_volume"].start]),
                saturation_fraction=sat_fraction[0],
                peak_pump_flow=float(y_max[0, o["pump_flow"].start]),
                spool_deviation=y_max[0, o["spool_deviation"]].copy(),
            )
        return PlantSample(
            t=self.t,
            q=x_end[:, s["q"]].copy(),
            qdot=x_end[:, s["qdot"]].copy(),
            q_measured=y_last[:, o["q_measured"]].copy(),
            cylinder_extension=y_last[:, o["cylinder_extension"]].copy(),
            p_piston=x_end[:, s["p_piston"]].copy(),
            p_rod=self._p_rod.copy(),
            valve_command=y_last[:, o["valve_command"]].copy(),
            valve_flow=y_last[:, o["valve_flow"]].copy(),
            pump_flow=y_last[:, o["pump_flow"].start].copy(),
            valve_saturated=sat_fraction > 0.0,
            faults=faults,
            valve_volume=x_end[:, s["valve_volume"]].copy(),
            pump_volume=x_end[:, s["pump_volume"].start].copy(),
            saturation_fraction=sat_fraction,
            peak_pump_flow=y_max[:, o["pump_flow"].start].copy(),
            spool_deviation=y_max[:, o["spool_deviation"]].copy(),
        )

    def _closed_loop_ref(self, q_ref: np.ndarray, qdot_ref: np.ndarray) -> np.ndarray:
        ref = self._ref
        ref[:, 0:3] = q_ref
        ref[:, 3:6] = qdot_ref
        ref[:, 6:10] = 0.0
        return ref

    def _open_loop_ref(self, u: np.ndarray) -> tuple[np.ndarray, list]:
        """Sanitise open-loop openings: NaN -> 0 (valve closed), |u| > 1 -> clipped."""
        faults = []
        clean = np.array(u, dtype=float, copy=True)
        for b in range(self.batch):
            names = []
            for i in range(3):
                if math.isnan(clean[b, i]):
                    clean[b, i] = 0.0
                    names.append(f"valve_command_nan:{self.names[i]}")
                elif abs(clean[b, i]) > 1.0:
                    clean[b, i] = math.copysign(1.0, clean[b, i])
                    names.append(f"valve_command_clipped:{self.names[i]}")
            faults.append(names)
        ref = self._ref
        ref[:, 3:6] = 0.0
        ref[:, 0:3] = self._x[:, STATE_SLICES["q"]]
        ref[:, 6] = 1.0
        ref[:, 7:10] = clean
        return ref, faults

    def set_step_values(self, values: Mapping[str, float]) -> None:
        """Change named numbers of the running plant's step (a fault; the servos keep theirs).

        The step reads every number from its parameter input (:mod:`.model`), so the machine
        can change under a running episode without a new build: ``"supply_pressure"`` (a
        pump trip: the rod sides, tied to supply, follow), ``"valve_flow_scale[i]"``,
        ``"valve_stuck[i]"``, ``"valve_stuck_opening[i]"``, ``"leakage[i]"``,
        ``"port_blocked[i]"`` (an emergency stop's load-holding valve), or any other of
        :attr:`PlantModel.parameter_names`. Derived numbers (the servo gains, the
        feed-forward's supply pressure) keep the values of the healthy machine they were
        tuned on. Takes effect at the next :meth:`advance`.

        Args:
            values: New value per entry name.

        Raises:
            UnknownChoiceError: An unknown entry name (the valid ones are listed).
            InvalidInputError: A non-finite value.
        """
        names = self.model.parameter_names
        index = {name: i for i, name in enumerate(names)}
        for name, value in values.items():
            v.check_choice("plant step entry", name, names)
            self.model.parameters[index[name]] = v.as_scalar(name, value)
        for moving, array in self._params.items():
            array[:] = self.model.step_parameters(moving)  # in place: the engine keeps its address
        if "supply_pressure" in values:
            self._p_rod[:] = float(values["supply_pressure"])

    @property
    def state(self) -> np.ndarray:
        """A copy of the full state ``(B, 25)`` (layout in :mod:`.model`)."""
        return self._x.copy()


class HydraulicPlant(_Plant):
    """One episode of the hydraulic arm: valves, cylinders, arm dynamics and joint servos.

    Args:
        arm: The arm (default :func:`redundancy.arm.thesis_arm`).
        cylinders: Its cylinders (default :func:`redundancy.actuators.thesis_cylinders`).
        parameters: Plant parameters (default :class:`.parameters.PlantParameters`).
        engine: ``"auto"``, ``"compiled"`` or ``"casadi-vm"`` (see :mod:`.engine`).
    """

    def __init__(
        self,
        arm: PlanarArm | None = None,
        cylinders: CylinderSet | None = None,
        parameters: PlantParameters | None = None,
        engine: str = "auto",
    ) -> None:
        super().__init__(1, arm, cylinders, parameters, engine)
        self._squeeze = True

    @classmethod
    def thesis(cls, **options) -> HydraulicPlant:
        """The thesis rig with the documented default parameters.

        Keyword options: any field of :class:`.parameters.PlantParameters` (``rate``,
        ``bulk_modulus``, ``mount``, ``servo``, ...), ``servo_mode`` (shorthand for the servo
        structure), ``arm``, ``cylinders`` and ``engine``.

        Raises:
            UnknownOptionError: An unknown keyword.
        """
        params, rest = _parameters(dict(options))
        v.check_options("HydraulicPlant.thesis", rest, ("arm", "cylinders", "engine"))
        return cls(parameters=params, **rest)

    def reset(self, q0: object, p_piston: object | None = None, t0: float = 0.0) -> None:
        """Start an episode at rest at ``q0`` (3,), time ``t0`` [s].

        Args:
            q0: Joint positions; every cylinder must be inside its stroke.
            p_piston: Initial piston pressures (3,) [Pa]; default the pressures that hold
                the arm still against gravity on a level base.
            t0: Start time [s].
        """
        q0 = self.arm.check_configuration(q0, "q0")
        p0 = None if p_piston is None else v.as_vector("p_piston", p_piston, 3)[None]
        self._reset(q0[None], p0, v.as_scalar("t0", t0))

    def advance(
        self, t: float, duration: float, q_ref: object, qdot_ref: object, base: Base = None
    ) -> PlantSample:
        """Run the joint servos on ``q_ref``/``qdot_ref`` over ``[t, t + duration]``.

        Raises:
            InvalidInputError: Non-finite or mis-shaped references, a ``t`` that is not the
                plant's time, a duration that is not a whole number of steps.
            IntegrationError: The state left the finite / physical range.
        """
        t, steps = self._steps(t, duration)
        q_ref = v.as_vector("q_ref", q_ref, 3)
        qdot_ref = v.as_vector("qdot_ref", qdot_ref, 3)
        return self._run(t, steps, self._closed_loop_ref(q_ref, qdot_ref), base)

    def apply_valves(self, t: float, duration: float, u: object, base: Base = None) -> PlantSample:
        """Hold the valve openings ``u`` (3,) over ``[t, t + duration]`` (servos bypassed).

        A NaN opening closes that valve and an opening outside [-1, 1] is clipped; both are
        reported in ``faults``. The end-stop switches still act.
        """
        t, steps = self._steps(t, duration)
        u = np.asarray(u, dtype=float)
        if u.shape != (3,):
            raise InvalidInputError("u", f"expected shape (3,), got {u.shape}")
        ref, faults = self._open_loop_ref(u[None])
        return self._run(t, steps, ref, base, faults)


class BatchHydraulicPlant(_Plant):
    """``B`` independent episodes stepped together (one C loop over all of them).

    Same interface as :class:`HydraulicPlant` over a leading batch axis; ``base`` may be one
    callable shared by all episodes or a sequence of ``B`` callables.
    """

    def __init__(
        self,
        batch: int,
        arm: PlanarArm | None = None,
        cylinders: CylinderSet | None = None,
        parameters: PlantParameters | None = None,
        engine: str = "auto",
    ) -> None:
        super().__init__(batch, arm, cylinders, parameters, engine)

    @classmethod
    def thesis(cls, batch: int, **options) -> BatchHydraulicPlant:
        """``batch`` thesis rigs; options as in :meth:`HydraulicPlant.thesis`."""
        params, rest = _parameters(dict(options))
        v.check_options("BatchHydraulicPlant.thesis", rest, ("arm", "cylinders", "engine"))
        return cls(batch, parameters=params, **rest)

    def _batch(self, name: str, value: object) -> np.ndarray:
        array = np.asarray(value, dtype=float)
        if array.ndim == 1:
            array = np.broadcast_to(v.as_vector(name, array, 3), (self.batch, 3))
        array = v.as_batch(name, array, 3)
        if array.shape[0] != self.batch:
            raise InvalidInputError(name, f"expected {self.batch} rows, got {array.shape[0]}")
        return array

    def reset(self, q0: object, p_piston: object | None = None, t0: float = 0.0) -> None:
        """Start all episodes at rest at ``q0`` ((B, 3) or one (3,) for all)."""
        q0 = self._batch("q0", q0)
        p0 = None if p_piston is None else self._batch("p_piston", p_piston)
        self._reset(q0, p0, v.as_scalar("t0", t0))

    def advance(
        self, t: float, duration: float, q_ref: object, qdot_ref: object, base=None
    ) -> PlantSample:
        """Batch version of :meth:`HydraulicPlant.advance` (references ``(B, 3)``)."""
        t, steps = self._steps(t, duration)
        ref = self._closed_loop_ref(self._batch("q_ref", q_ref), self._batch("qdot_ref", qdot_ref))
        return self._run(t, steps, ref, base)

    def apply_valves(self, t: float, duration: float, u: object, base=None) -> PlantSample:
        """Batch version of :meth:`HydraulicPlant.apply_valves` (openings ``(B, 3)``)."""
        t, steps = self._steps(t, duration)
        u = np.asarray(u, dtype=float)
        if u.shape != (self.batch, 3):
            raise InvalidInputError("u", f"expected shape ({self.batch}, 3), got {u.shape}")
        ref, faults = self._open_loop_ref(u)
        return self._run(t, steps, ref, base, faults)
