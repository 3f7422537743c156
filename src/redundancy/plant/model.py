"""The plant's fixed-step integrator, built once as a CasADi function and evaluated numerically.

State of one episode (``N_STATE = 25``)::

    q (3) | qdot (3) | p_piston (3) | spool position (3) | spool rate (3) |
    servo integrators (3) [V] | oil volume through each valve (3) [m^3] | pump volume (1) [m^3] |
    low-passed measured piston pressures for the model-based feed-forward (3) [Pa]

One step of length ``dt`` (default 1 ms) does, in order:

1. sensors: encoders, potentiometer and pressure transducers through the ADC (:mod:`.sensors`);
2. joint servo loops on the measured positions (:mod:`.servo`), or an open-loop command;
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
from .servo import servo_law
from .valve import orifice_flow, orifice_flow_derivative

__all__ = [
    "N_OUTPUT",
    "N_STATE",
    "OUTPUT_SLICES",
    "PlantModel",
    "STATE_SLICES",
    "cylinder_kinematics",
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
}
N_OUTPUT = 25

N_BASE = 18
"""Base input per step: pose (6), pose rate (6), pose acceleration (6)."""
N_REFERENCE = 10
"""Reference input: q_ref at the end of the interval (3), qdot_ref (3), open-loop flag (1),
open-loop opening (3)."""


def cylinder_kinematics(cylinders: CylinderSet, q):
    """Pin-to-pin extension ``x`` and ``dc/dq`` of each cylinder (numpy or CasADi)."""
    ext, rate = [], []
    for cyl, qi in zip(cylinders.cylinders, [q[0], q[1], q[2]], strict=True):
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


class PlantModel:
    """Builds the one-step and K-step CasADi functions of the plant.

    Args:
        params: Plant parameters.
        cylinders: Cylinder set (geometry, areas, supply).
    """

    def __init__(self, params: PlantParameters, cylinders: CylinderSet) -> None:
        self.params = params
        self.cylinders = cylinders
        supply = cylinders.supply
        self.supply_pressure = float(supply.supply_pressure)
        self.tank_pressure = float(supply.tank_pressure)
        self.kv = float(supply.valve_gain)
        self.dt = params.dt
        self.spool_a, self.spool_b = params.spool.discretise(self.dt)
        self.kp, self.ki, self.ff_extend, self.ff_retract = self._gains()
        self._cache: dict[tuple, ca.Function] = {}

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

    # ------------------------------------------------------------------ one step
    def _step_expressions(self, x, ref, tau, base, moving: bool):
        p = self.params
        cyl = self.cylinders
        dt = self.dt
        ps, pt, kv = self.supply_pressure, self.tank_pressure, self.kv
        a1 = cyl.piston_area.tolist()
        a2 = cyl.annulus_area.tolist()
        stroke = cyl.stroke.tolist()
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
        blend = 1.0 - float(np.exp(-2.0 * np.pi * p.servo.pressure_filter * dt))
        pf_new = [pf[i] + blend * (pm[i] - pf[i]) for i in range(3)]
        ps_m = float(sens.pressure(np.float64(ps)))
        ext, rate = cylinder_kinematics(cyl, q)

        new_integ, voltage, command, sat, switch = [], [], [], [], []
        for i in range(3):
            err = (q_end[i] - qd_ref[i] * tau) - qm[i]
            speed = rate[i] * qd_ref[i]
            if p.servo.mode in ("p", "pi"):
                ff = 0.0
            elif p.servo.mode == "pi-ff":
                gain = ops.where(speed >= 0, self.ff_extend[i], self.ff_retract[i])
                ff = self.lever_sign[i] * gain * qd_ref[i]
            else:  # "model": eq. 5.4-5.6 with the measured (low-passed) pressures
                drop = ops.where(speed >= 0, ps_m - pf_new[i], pf_new[i] - pt)
                drop = ops.fmax(drop, p.servo.pressure_floor)
                ff = vmax * a1[i] * speed / (kv * ops.sqrt(drop))
            volts, integ_i = servo_law(p.servo, err, integ[i], ff, self.kp[i], self.ki[i], dt)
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
        sa, sb = self.spool_a, self.spool_b
        xs_new = [sa[0, 0] * xs[i] + sa[0, 1] * vs[i] + sb[0] * command[i] for i in range(3)]
        vs_new = [sa[1, 0] * xs[i] + sa[1, 1] * vs[i] + sb[1] * command[i] for i in range(3)]
        u = [ops.clip(xs_new[i], -1.0, 1.0) for i in range(3)]

        # Linearised piston force a - d * xdot' (see the module docstring).
        a_vec, d_vec, vol = [], [], []
        contact = []
        for i in range(3):
            vol_i = chamber_volume(ext[i], a1[i], p.dead_volume)
            c = dt * p.bulk_modulus / vol_i
            q_n = orifice_flow(u[i], pp[i], kv, ps, pt)
            q_p = orifice_flow_derivative(u[i], pp[i], kv, ps, pt)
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
            g_plane, w_n, wd_n = ca.DM([0.0, -p.gravity]), 0.0, 0.0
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
                pp[i], u[i], xdot_new, vol[i], dt, p.bulk_modulus, a1[i], kv, ps, pt
            )
            cav.append(ops.where(p_i < p.min_pressure, 1.0, 0.0))
            p_new.append(ops.fmax(p_i, p.min_pressure))
            flows.append(flow_i)
            pump = pump + ops.where(u[i] >= 0, flow_i, 0.0) - a2[i] * xdot_new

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
        ext_new, _ = cylinder_kinematics(cyl, [q_new[0], q_new[1], q_new[2]])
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
        )
        return x_new, y

    def step_function(self, moving: bool) -> ca.Function:
        """``step(x, ref, tau, base) -> (x_next, y)`` for one plant step.

        ``tau`` [s] is the time from the step to the end of the control interval, so the
        servo's position reference is ``q_ref - qdot_ref * tau``.
        """
        key = ("step", moving)
        if key not in self._cache:
            x = ca.SX.sym("x", N_STATE)
            ref = ca.SX.sym("ref", N_REFERENCE)
            tau = ca.SX.sym("tau")
            base = ca.SX.sym("base", N_BASE)
            x_new, y = self._step_expressions(x, ref, tau, base, moving)
            self._cache[key] = ca.Function(
                "plant_step",
                [x, ref, tau, base],
                [x_new, y],
                ["x", "ref", "tau", "base"],
                ["x_next", "y"],
            )
        return self._cache[key]

    def interval_function(self, steps: int, moving: bool, batch: int = 1) -> ca.Function:
        """``F(x0, ref, tau (1, K), base (18, K)) -> (X (22, K), Y (25, K))`` over ``K`` steps.

        With ``batch > 1`` the function is mapped over episodes: each argument is the
        horizontal concatenation of ``batch`` single-episode arguments.
        """
        key = ("interval", steps, moving, batch)
        if key not in self._cache:
            acc = self.step_function(moving).mapaccum("plant_interval", steps)
            self._cache[key] = acc if batch == 1 else acc.map(batch)
        return self._cache[key]
