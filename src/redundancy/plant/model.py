"""The plant's fixed-step integrator, built once as a CasADi function and evaluated numerically.

State of one episode (``N_STATE = 25``)::

    q (3) | qdot (3) | p_piston (3) | spool position (3) | spool rate (3) |
    servo integrators (3) [V] | oil volume through each valve (3) [m^3] | pump volume (1) [m^3] |
    low-passed measured piston pressures for the model-based feed-forward (3) [Pa]

One step of length ``dt`` (default 1 ms) does, in order:

1. sensors: encoders, potentiometer and pressure transducers through the ADC (:mod:`.sensors`);
2. joint servo loops on the measured positions (:mod:`~redundancy.plant.servo`), or an
   open-loop command;
3. amplifier saturation, end-stop switches, and the spool's exact ZOH step (:mod:`.valve`);
4. the velocity step, linearly implicit in the stiff terms: with ``D = diag(dc/dq)``, the
   piston force linearised in the new cylinder speed ``xdot' = D qdot'`` as ``a - d xdot'``
   (hydraulic spring through the backward-Euler pressure, end-stop spring-damper, friction
   slope), ``(M + dt D d D) qdot' = M qdot + dt (D a - c - G - M e_1 omega_n')``;
5. ``q' = q + dt qdot'`` (semi-implicit Euler);
6. the piston-side pressure by the exact closed-form backward-Euler step for ``xdot'``
   (:func:`.cylinder.implicit_pressure`), then the oil and pump volume counters.

Stability margin. The joints' oil-column modes (stiffness ``beta A1^2 / V`` times
``(dc/dq)^2`` over the joint inertia) span about 12-45 Hz for joints 1 and 2 and 165-310 Hz
(1000-1950 rad/s) for the light prismatic joint 3 over the workspace, and the orifice adds a
first-order pressure mode up to ~1e6 1/s near zero pressure drop. Explicit integration would
need ``w dt < 2`` (symplectic Euler) or ``< 2.8`` (RK4) for the former, i.e. it sits at the
edge for joint 3 at 1 kHz, and ``lambda dt < 2`` for the latter, i.e. steps below 2 us. Here
the velocity-pressure step is backward Euler: for the linearised oscillator its amplification
factor is ``1 / sqrt(1 + (w dt)^2) < 1`` for every ``w`` and ``dt`` (A-stable: modes faster
than ``1 / dt`` are damped numerically instead of blowing up), and the closed-form pressure
step is unconditionally stable. The remaining explicit parts are the Coriolis/gravity terms
(``w dt ~ 1e-2``) and the spool, which is integrated exactly. The price is numerical damping
of ``~ w dt / 2`` of critical: ~4-14 % for the joint 1/2 modes at 1 kHz, more for joint 3,
whose mode is anyway far above the servo bandwidth. ``benchmarks/bench_plant.py`` prints the
resulting accuracy against a 20 kHz run (about 3e-4 rad and 0.02 bar after 2 s at 1 kHz).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..actuators import CylinderSet, LinearCylinder, RevoluteCylinder
from . import _ops as ops
from .cylinder import (
    chamber_volume,
    end_stop_force,
    end_stop_switch,
    friction_force,
    friction_slope,
    implicit_pressure,
    piston_force,
)
from .dynamics import arm_terms, base_frame_terms
from .parameters import PlantParameters
from .servo import JointServo, servo_law
from .valve import orifice_flow, orifice_flow_derivative

__all__ = [
    "N_OUTPUT",
    "N_STATE",
    "OUTPUT_SLICES",
    "PlantModel",
    "PlantStructure",
    "STATE_SLICES",
    "cylinder_kinematics",
    "plant_structure",
]

STATE_SLICES = {
    "q": slice(0, 3),
    "qdot": slice(3, 6),
    "p_piston": slice(6, 9),
    "spool": slice(9, 12),
    "spool_rate": slice(12, 15),
    "integral": slice(15, 18),
    "valve_volume": slice(18, 21),
    "pump_volume": slice(21, 22),
    "pressure_filter": slice(22, 25),
}
N_STATE = 25

OUTPUT_SLICES = {
    "valve_flow": slice(0, 3),
    "pump_flow": slice(3, 4),
    "valve_command": slice(4, 7),
    "valve_saturated": slice(7, 10),
    "end_stop": slice(10, 13),
    "cavitation": slice(13, 16),
    "q_measured": slice(16, 19),
    "cylinder_extension": slice(19, 22),
    "contact": slice(22, 25),
    "spool_deviation": slice(25, 28),
}
N_OUTPUT = 28

N_BASE = 18
"""Base input per step: pose (6), pose rate (6), pose acceleration (6)."""
N_REFERENCE = 10
"""Reference input: q_ref at the end of the interval (3), qdot_ref (3), open-loop flag (1),
open-loop opening (3)."""


def cylinder_kinematics(cylinders: CylinderSet, q):
    """Pin-to-pin extension ``x`` and ``dc/dq`` of each cylinder (numpy or CasADi)."""
    return _kinematics(cylinders.cylinders, q)


def _kinematics(cylinders: Sequence[Any], q):
    """:func:`cylinder_kinematics` over a sequence of cylinders (numbers may be symbols)."""
    ext, rate = [], []
    for cyl, qi in zip(cylinders, [q[0], q[1], q[2]], strict=True):
        if isinstance(cyl, RevoluteCylinder):
            gamma = cyl.sign * qi + cyl.alpha
            c2 = cyl.a**2 + cyl.b**2 - 2.0 * cyl.a * cyl.b * _cos(gamma)
            c = ops.sqrt(c2)
            ext.append(c - cyl.retracted_length)
            rate.append(cyl.sign * cyl.a * cyl.b * _sin(gamma) / c)
        elif isinstance(cyl, LinearCylinder):
            ext.append(qi - cyl.q_retracted)
            rate.append(1.0 + 0.0 * qi)
        else:  # pragma: no cover - CylinderSet holds only these two kinds
            raise TypeError(f"unsupported cylinder {cyl!r}")
    return ext, rate


def _cos(x):
    return ca.cos(x) if ops.is_symbolic(x) else np.cos(x)


def _sin(x):
    return ca.sin(x) if ops.is_symbolic(x) else np.sin(x)


@dataclass(frozen=True)
class PlantStructure:
    """What the generated step is specialised on; every number is a parameter input instead.

    Attributes:
        servo_mode: The joint servo structure (:data:`.servo.SERVO_MODES`).
        cylinder_kinds: ``"revolute"`` or ``"linear"`` per joint.
    """

    servo_mode: str
    cylinder_kinds: tuple[str, ...]


_CYLINDER_FIELDS: dict[type, tuple[str, ...]] = {
    RevoluteCylinder: ("a", "b", "alpha", "sign", "retracted_length"),
    LinearCylinder: ("q_retracted",),
}
"""The geometry of each cylinder kind that :func:`cylinder_kinematics` reads."""


def _kind(cyl: object) -> str:
    if isinstance(cyl, RevoluteCylinder):
        return "revolute"
    if isinstance(cyl, LinearCylinder):
        return "linear"
    raise TypeError(f"unsupported cylinder {cyl!r}")  # pragma: no cover - CylinderSet holds these


def plant_structure(params: PlantParameters, cylinders: CylinderSet) -> PlantStructure:
    """The structure of the step for these parameters and cylinders."""
    return PlantStructure(params.servo.mode, tuple(_kind(c) for c in cylinders.cylinders))


def _flatten(obj: Any, prefix: str) -> list[tuple[str, float]]:
    """Numeric fields of a (nested) parameter dataclass as ``(name, value)``; strings skipped."""
    out: list[tuple[str, float]] = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            out += _flatten(value, f"{name}.")
        elif isinstance(value, tuple):
            out += [(f"{name}[{i}]", float(item)) for i, item in enumerate(value)]
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out.append((name, float(value)))
    return out


def _rebuild(template: Any, prefix: str, take: Callable[[str], Any]) -> Any:
    """``template`` with each numeric field replaced by ``take(name)`` (names of ``_flatten``)."""
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(template):
        value = getattr(template, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            changes[f.name] = _rebuild(value, f"{name}.", take)
        elif isinstance(value, tuple):
            changes[f.name] = tuple(take(f"{name}[{i}]") for i in range(len(value)))
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            changes[f.name] = take(name)
    return dataclasses.replace(template, **changes)


@dataclass(frozen=True)
class _Constants:
    """Every number one plant step uses: floats, or the entries of the symbolic input."""

    params: PlantParameters
    cylinders: tuple[Any, ...]
    supply_pressure: Any
    tank_pressure: Any
    kv: Any
    piston_area: list[Any]
    annulus_area: list[Any]
    stroke: list[Any]
    kp: list[Any]
    ki: list[Any]
    ff_extend: list[Any]
    ff_retract: list[Any]
    lever_sign: list[Any]
    spool_a: list[list[Any]]
    spool_b: list[Any]
    pressure_blend: Any
    measured_supply: Any


def _derived_entries(model: PlantModel) -> list[tuple[str, float]]:
    """Numbers computed from the parameters in Python (gains, spool ZOH, filter, geometry)."""
    cyl = model.cylinders
    entries = [
        ("supply_pressure", model.supply_pressure),
        ("tank_pressure", model.tank_pressure),
        ("kv", model.kv),
        ("pressure_blend", model.pressure_blend),
        ("measured_supply", model.measured_supply),
    ]
    for name, values in (
        ("piston_area", cyl.piston_area),
        ("annulus_area", cyl.annulus_area),
        ("stroke", cyl.stroke),
        ("kp", model.kp),
        ("ki", model.ki),
        ("ff_extend", model.ff_extend),
        ("ff_retract", model.ff_retract),
        ("lever_sign", model.lever_sign),
        ("spool_a", np.asarray(model.spool_a).ravel()),
        ("spool_b", model.spool_b),
    ):
        entries += [(f"{name}[{i}]", float(v)) for i, v in enumerate(np.asarray(values))]
    for i, c in enumerate(cyl.cylinders):
        entries += [(f"cylinder{i}.{f}", float(getattr(c, f))) for f in _CYLINDER_FIELDS[type(c)]]
    return entries


def _constants(
    template: PlantParameters, cylinders: CylinderSet, take: Callable[[str], Any]
) -> _Constants:
    """The step's constants with every number from ``take(name)``."""

    def vector(name: str, size: int) -> list[Any]:
        return [take(f"{name}[{i}]") for i in range(size)]

    geometry = tuple(
        dataclasses.replace(
            c, **{f: take(f"cylinder{i}.{f}") for f in _CYLINDER_FIELDS[type(c)]}
        )
        for i, c in enumerate(cylinders.cylinders)
    )
    a = vector("spool_a", 4)
    return _Constants(
        params=_rebuild(template, "", take),
        cylinders=geometry,
        supply_pressure=take("supply_pressure"),
        tank_pressure=take("tank_pressure"),
        kv=take("kv"),
        piston_area=vector("piston_area", 3),
        annulus_area=vector("annulus_area", 3),
        stroke=vector("stroke", 3),
        kp=vector("kp", 3),
        ki=vector("ki", 3),
        ff_extend=vector("ff_extend", 3),
        ff_retract=vector("ff_retract", 3),
        lever_sign=vector("lever_sign", 3),
        spool_a=[a[0:2], a[2:4]],
        spool_b=vector("spool_b", 2),
        pressure_blend=take("pressure_blend"),
        measured_supply=take("measured_supply"),
    )


_STEPS: dict[tuple[PlantStructure, tuple[str, ...], bool], tuple[ca.Function, ca.Function]] = {}
"""Step functions built in this process, by structure, parameter names and base kind."""


def _step_function(
    structure: PlantStructure, names: tuple[str, ...], moving: bool, cylinders: CylinderSet
) -> tuple[ca.Function, ca.Function]:
    """The step of ``structure`` and the function that prepares its parameter input.

    The expressions that depend on the parameters alone (``dt = 1 / rate``, an encoder step
    ``2 pi / steps``, ``dt beta``, ...) are taken out of the step
    (``casadi.extract_parametric``) and computed once per parameter set by the second
    function, ``prepare(params) -> input``, whose output is the parameters followed by those
    values: the step does no more arithmetic than one with the numbers compiled in.
    ``cylinders`` give only the kinds (all numbers are inputs).
    """
    key = (structure, names, moving)
    if key in _STEPS:
        return _STEPS[key]
    template = PlantParameters(servo=JointServo(mode=structure.servo_mode))
    params = ca.SX.sym("params", len(names))
    index = {name: i for i, name in enumerate(names)}
    constants = _constants(template, cylinders, lambda name: params[index[name]])
    x = ca.SX.sym("x", N_STATE)
    ref = ca.SX.sym("ref", N_REFERENCE)
    tau = ca.SX.sym("tau")
    base = ca.SX.sym("base", N_BASE)
    x_new, y = _step_expressions(x, ref, tau, base, moving, constants)
    out, extracted, parametric = ca.extract_parametric(ca.vertcat(x_new, y), params)
    inputs = ca.vertcat(params, *extracted)
    step = ca.Function(
        "plant_step",
        [x, ref, tau, base, inputs],
        [out[:N_STATE], out[N_STATE:]],
        ["x", "ref", "tau", "base", "params"],
        ["x_next", "y"],
    )
    prepare = ca.Function(
        "plant_parameters", [params], [ca.vertcat(params, *parametric)], ["params"], ["input"]
    )
    _STEPS[key] = (step, prepare)
    return step, prepare


class PlantModel:
    """The plant step as a CasADi function of its state, inputs and parameters.

    The step ``step(x, ref, tau, base, params) -> (x_next, y)`` depends on the parameters
    only through its ``params`` input (:meth:`step_parameters`, made from :attr:`parameters`,
    named by :attr:`parameter_names`), so one function, and one compiled library, serves
    every parameter set with the same :class:`PlantStructure`.

    Args:
        params: Plant parameters.
        cylinders: Cylinder set (geometry, areas, supply).
    """

    def __init__(self, params: PlantParameters, cylinders: CylinderSet) -> None:
        self.params = params
        self.cylinders = cylinders
        self.structure = plant_structure(params, cylinders)
        supply = cylinders.supply
        self.supply_pressure = float(supply.supply_pressure)
        self.tank_pressure = float(supply.tank_pressure)
        self.kv = float(supply.valve_gain)
        self.dt = params.dt
        self.spool_a, self.spool_b = params.spool.discretise(self.dt)
        self.kp, self.ki, self.ff_extend, self.ff_retract = self._gains()
        self.pressure_blend = 1.0 - float(
            np.exp(-2.0 * np.pi * params.servo.pressure_filter * self.dt)
        )
        self.measured_supply = float(params.sensors.pressure(np.float64(self.supply_pressure)))
        entries = _flatten(params, "") + _derived_entries(self)
        self.parameter_names: tuple[str, ...] = tuple(name for name, _ in entries)
        """Names of the entries of :attr:`parameters`."""
        self.parameters = np.array([value for _, value in entries], dtype=float)
        """The step's ``params`` input ``(NP,)`` for this parameter set."""

    # ------------------------------------------------------------------ gains
    def _gains(self):
        """Servo gains from the bandwidth, and the fixed feed-forward gains of fig. 5.4."""
        cyl = self.cylinders
        q_mid = 0.5 * (np.asarray(cyl.joint_lower) + np.asarray(cyl.joint_upper))
        _, rate = cylinder_kinematics(cyl, q_mid)
        self.lever_sign = np.sign(np.array(rate, dtype=float))
        lever = np.abs(np.array(rate, dtype=float))
        a1, a2 = cyl.piston_area, cyl.annulus_area
        ps, pt = self.supply_pressure, self.tank_pressure
        balance = ps * a2 / a1
        vmax = self.params.servo.voltage_limit
        # Joint velocity per unit opening at the unloaded balance pressure.
        k_extend = self.kv * np.sqrt(ps - balance) / (a1 * lever)
        k_retract = self.kv * np.sqrt(balance - pt) / (a1 * lever)
        k_q = np.sqrt(k_extend * k_retract)
        servo = self.params.servo
        kp = vmax * servo.bandwidth / k_q
        ki = kp * servo.integral_ratio * servo.bandwidth
        return kp, ki, vmax / k_extend, vmax / k_retract

    def step_function(self, moving: bool) -> ca.Function:
        """``step(x, ref, tau, base, params) -> (x_next, y)`` for one plant step.

        ``tau`` [s] is the time from the step to the end of the control interval, so the
        servo's position reference is ``q_ref - qdot_ref * tau``; ``params`` is
        :meth:`step_parameters`. The function is built once per structure and process.
        """
        return _step_function(self.structure, self.parameter_names, moving, self.cylinders)[0]

    def step_parameters(self, moving: bool) -> np.ndarray:
        """The ``params`` input of :meth:`step_function` for this parameter set.

        :attr:`parameters` followed by the step's parameter-only subexpressions evaluated once.
        """
        prepare = _step_function(self.structure, self.parameter_names, moving, self.cylinders)[1]
        return np.asarray(prepare(self.parameters).full(), dtype=float).ravel()


# ---------------------------------------------------------------------------- one step
def _step_expressions(x, ref, tau, base, moving: bool, consts: _Constants):
    """``(x_next, y)`` of one plant step, with every number taken from ``consts``."""
    p = consts.params
    dt = p.dt
    ps, pt, kv = consts.supply_pressure, consts.tank_pressure, consts.kv
    a1, a2, stroke = consts.piston_area, consts.annulus_area, consts.stroke
    vmax = p.servo.voltage_limit

    q, qd = x[0:3], x[3:6]
    pp = x[6:9]
    xs, vs = x[9:12], x[12:15]
    integ = x[15:18]
    q_end, qd_ref = ref[0:3], ref[3:6]
    open_loop, u_open = ref[6], ref[7:10]

    sens = p.sensors
    qm = sens.joints(q)
    pm = [sens.pressure(pp[i]) for i in range(3)]
    pf = x[22:25]
    blend = consts.pressure_blend
    pf_new = [pf[i] + blend * (pm[i] - pf[i]) for i in range(3)]
    ps_m = consts.measured_supply
    ext, rate = _kinematics(consts.cylinders, q)

    new_integ, voltage, command, sat, switch = [], [], [], [], []
    for i in range(3):
        err = (q_end[i] - qd_ref[i] * tau) - qm[i]
        speed = rate[i] * qd_ref[i]
        if p.servo.mode in ("p", "pi"):
            ff = 0.0
        elif p.servo.mode == "pi-ff":
            gain = ops.where(speed >= 0, consts.ff_extend[i], consts.ff_retract[i])
            ff = consts.lever_sign[i] * gain * qd_ref[i]
        else:  # "model": eq. 5.4-5.6 with the measured (low-passed) pressures
            drop = ops.where(speed >= 0, ps_m - pf_new[i], pf_new[i] - pt)
            drop = ops.fmax(drop, p.servo.pressure_floor)
            ff = vmax * a1[i] * speed / (kv * ops.sqrt(drop))
        volts, integ_i = servo_law(p.servo, err, integ[i], ff, consts.kp[i], consts.ki[i], dt)
        volts = ops.where(open_loop > 0.5, vmax * u_open[i], volts)
        integ_i = ops.where(open_loop > 0.5, integ[i], integ_i)
        demand = p.amplifier.opening(volts)
        sat.append(ops.where(ops.fabs(volts) >= vmax * (1.0 - 1e-12), 1.0, 0.0))
        demand, engaged = end_stop_switch(demand, ext[i], stroke[i], p.switch_margin)
        new_integ.append(integ_i)
        command.append(demand)
        switch.append(engaged)
        voltage.append(volts)

    # Spool: exact ZOH of the second-order model; the flow uses the new position.
    sa, sb = consts.spool_a, consts.spool_b
    xs_new = [sa[0][0] * xs[i] + sa[0][1] * vs[i] + sb[0] * command[i] for i in range(3)]
    vs_new = [sa[1][0] * xs[i] + sa[1][1] * vs[i] + sb[1] * command[i] for i in range(3)]
    # The valve's flow scale (1 when healthy), a stuck spool (flag 0 when free) and a closed
    # port-blocking valve (flag 0 when open). The spool-position monitor compares the spool
    # with the nominal spool's response to the same demand (``xs_new``).
    u, deviation = [], []
    for i in range(3):
        nominal = ops.clip(xs_new[i], -1.0, 1.0)
        free = nominal * p.valve_flow_scale[i]
        opening = free + p.valve_stuck[i] * (p.valve_stuck_opening[i] - free)
        u.append(opening * (1.0 - p.port_blocked[i]))
        deviation.append(p.valve_stuck[i] * ops.fabs(p.valve_stuck_opening[i] - nominal))

    # Linearised piston force a - d * xdot' (see the module docstring).
    a_vec, d_vec, vol = [], [], []
    contact = []
    for i in range(3):
        vol_i = chamber_volume(ext[i], a1[i], p.dead_volume)
        c = dt * p.bulk_modulus / vol_i
        leak = p.leakage[i]  # internal leakage to the rod side (at supply), 0 when tight
        q_n = orifice_flow(u[i], pp[i], kv, ps, pt) - leak * (pp[i] - ps)
        q_p = orifice_flow_derivative(u[i], pp[i], kv, ps, pt) - leak
        k = c / (1.0 - c * q_p)
        xdot_n = rate[i] * qd[i]
        spring, in_contact = end_stop_force(
            ext[i], 0.0 * xdot_n, stroke[i], p.stop_stiffness, 0.0
        )
        slope = friction_slope(
            xdot_n, p.viscous_friction, p.coulomb_friction, p.friction_smoothing
        )
        fric = friction_force(
            xdot_n, p.viscous_friction, p.coulomb_friction, p.friction_smoothing
        )
        force = piston_force(pp[i], ps, a1[i], a2[i])
        a_vec.append(force + a1[i] * k * q_n + spring + fric + slope * xdot_n)
        d_vec.append(
            a1[i] ** 2 * k + (p.stop_stiffness * dt + p.stop_damping) * in_contact + slope
        )
        vol.append(vol_i)
        contact.append(in_contact)

    if moving:
        g_plane, w_n, wd_n = base_frame_terms(
            base[0:6], base[6:12], base[12:18], list(p.mount), p.gravity
        )
    else:
        g_plane, w_n, wd_n = ca.vertcat(0.0, -p.gravity), 0.0, 0.0
    w = qd + ca.vertcat(w_n, 0.0, 0.0)
    mass, coriolis, gravity = arm_terms(p.inertia, q, w, g_plane)
    dmat = ca.diag(ca.vertcat(*rate))
    damp = ca.diag(ca.vertcat(*d_vec))
    lhs = mass + dt * (dmat @ damp @ dmat)
    rhs = mass @ qd + dt * (dmat @ ca.vertcat(*a_vec) - coriolis - gravity - mass[:, 0] * wd_n)
    qd_new = ca.solve(lhs, rhs)
    q_new = q + dt * qd_new

    p_new, flows, cav, pump = [], [], [], 0.0
    for i in range(3):
        xdot_new = rate[i] * qd_new[i]
        p_i, flow_i = implicit_pressure(
            pp[i], u[i], xdot_new, vol[i], dt, p.bulk_modulus, a1[i], kv, ps, pt,
            leakage=p.leakage[i],
        )
        cav.append(ops.where(p_i < p.min_pressure, 1.0, 0.0))
        p_new.append(ops.fmax(p_i, p.min_pressure))
        flows.append(flow_i)
        # oil leaking past the piston returns to the rod side, i.e. to the supply line
        leak_flow = p.leakage[i] * (p_i - ps)
        pump = pump + ops.where(u[i] >= 0, flow_i, 0.0) - a2[i] * xdot_new - leak_flow

    x_new = ca.vertcat(
        q_new,
        qd_new,
        *p_new,
        *xs_new,
        *vs_new,
        *new_integ,
        x[18] + dt * flows[0],
        x[19] + dt * flows[1],
        x[20] + dt * flows[2],
        x[21] + dt * pump,
        *pf_new,
    )
    ext_new, _ = _kinematics(consts.cylinders, [q_new[0], q_new[1], q_new[2]])
    y = ca.vertcat(
        *flows,
        pump,
        *command,
        *sat,
        *switch,
        *cav,
        *sens.joints([q_new[0], q_new[1], q_new[2]]),
        *ext_new,
        *contact,
        *deviation,
    )
    return x_new, y

