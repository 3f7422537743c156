r"""Actuator space: the hydraulic cylinder that drives each joint of the thesis arm.

A revolute joint is driven by a cylinder mounted across a triangle (fig. 3.2-3.5): one pin at
distance ``a`` from the joint on the moving link, one at distance ``b`` on the previous link, the
angle between them ``gamma = sign * q + alpha``. By the cosine rule (eq. 3.2-3.3) the pin-to-pin
length is

.. math::

    c(\gamma) = \sqrt{a^2 + b^2 - 2 a b \cos\gamma},
    \qquad \frac{dc}{d\gamma} = \frac{a b \sin\gamma}{c}  \quad (3.4).

A prismatic joint is driven directly: its cylinder length moves one-to-one with the joint.

The cylinder's *extension* ``x = c - c_retracted`` runs over ``[0, stroke]``; the stroke limits,
mapped back through the (monotone) joint-to-length relation, are joint-space limits of their own
that may be tighter than the joint limits (they are for ``delta``: 0.30 m of joint range but
0.20 m of stroke).

Flows follow the thesis circuit (fig. 3.9): the rod side is tied to supply, the piston side goes
through the servo valve, so the valve passes ``A_piston * xdot`` while the pump delivers the net
``(A_piston - A_annulus) * xdot`` when extending and ``A_annulus * |xdot|`` when retracting.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._jit import njit
from ._validation import as_batch, as_scalar, as_vector
from .errors import InvalidInputError, OutsideWorkspaceError

__all__ = [
    "CylinderSet",
    "HydraulicSupply",
    "LinearCylinder",
    "RevoluteCylinder",
    "cylinder_levers",
    "cylinder_levers_batch",
    "design_mounting",
    "thesis_cylinders",
]

LITRE_PER_MIN = 1e-3 / 60.0
"""One litre per minute in [m^3/s]."""


@dataclass(frozen=True)
class HydraulicSupply:
    """Pressure supply and valve ratings of the thesis rig.

    Attributes:
        supply_pressure: Ps [Pa]; 70 bar (sec. 3.3, 6.1).
        tank_pressure: [Pa].
        pump_flow: Pump capacity [m^3/s]; 10 L/min (sec. 6.1: at least 4 + 6 L/min).
        valve_no_load_flow: Q_NL of each servo valve at full opening with ``Ps`` across it split
            evenly over the two metering edges [m^3/s]. The thesis does not give the valve; 12
            L/min is a common rating of small servo valves at 70 bar and lets one cylinder use
            the whole pump.
    """

    supply_pressure: float = 70e5
    tank_pressure: float = 0.0
    pump_flow: float = 10.0 * LITRE_PER_MIN
    valve_no_load_flow: float = 12.0 * LITRE_PER_MIN

    @property
    def valve_gain(self) -> float:
        """Kv = Q_NL / sqrt(Ps / 2) [m^3/s/sqrt(Pa)] (eq. 3.5)."""
        return self.valve_no_load_flow / math.sqrt(self.supply_pressure / 2.0)


@dataclass(frozen=True)
class _CylinderBody:
    """Bore, rod and stroke of a double-acting cylinder (App. C)."""

    name: str
    bore: float
    rod: float
    stroke: float
    retracted_length: float
    max_pressure: float

    @property
    def piston_area(self) -> float:
        """A1, full bore area [m^2]."""
        return math.pi * self.bore**2 / 4.0

    @property
    def annulus_area(self) -> float:
        """A2, rod-side (annulus) area [m^2]."""
        return math.pi * (self.bore**2 - self.rod**2) / 4.0

    @property
    def area_ratio(self) -> float:
        """Area ratio phi = A1 / A2 (eq. 3.10)."""
        return self.piston_area / self.annulus_area

    @property
    def extended_length(self) -> float:
        """Pin-to-pin length at full stroke [m]."""
        return self.retracted_length + self.stroke


@dataclass(frozen=True)
class RevoluteCylinder(_CylinderBody):
    """A cylinder that turns a revolute joint through the cosine rule (eq. 3.2-3.4).

    Attributes:
        a: Pin distance from the joint on one side [m].
        b: Pin distance from the joint on the other side [m].
        alpha: Offset angle [rad]: ``gamma = sign * q + alpha`` (fig. 3.5).
        sign: +1 or -1, the direction in which ``gamma`` grows with ``q``.
    """

    a: float = 0.0
    b: float = 0.0
    alpha: float = 0.0
    sign: float = 1.0

    def length(self, q: float | np.ndarray) -> float | np.ndarray:
        """Pin-to-pin length c [m] at joint angle q [rad] (eq. 3.3)."""
        gamma = self.sign * np.asarray(q) + self.alpha
        return np.sqrt(self.a**2 + self.b**2 - 2.0 * self.a * self.b * np.cos(gamma))

    def length_rate(self, q: float | np.ndarray) -> float | np.ndarray:
        """dc/dq [m/rad] (eq. 3.4 times dgamma/dq = sign); see :func:`cylinder_levers`."""
        values = np.asarray(q, dtype=float)
        out = _lever_array(self.a, self.b, self.alpha, self.sign, values.ravel())
        return out.reshape(values.shape) if values.ndim else float(out[0])

    def joint(self, c: float | np.ndarray) -> float | np.ndarray:
        """Joint angle q [rad] at pin-to-pin length c [m]: the inverse of :meth:`length`."""
        c = np.asarray(c, dtype=float)
        cos_gamma = (self.a**2 + self.b**2 - c**2) / (2.0 * self.a * self.b)
        if np.any(np.abs(cos_gamma) > 1.0 + 1e-12):
            raise OutsideWorkspaceError(
                np.atleast_1d(c),
                f"{self.name}: length outside "
                f"[{abs(self.a - self.b):.4g}, {self.a + self.b:.4g}] m",
            )
        gamma = np.arccos(np.clip(cos_gamma, -1.0, 1.0))
        return (gamma - self.alpha) / self.sign

    def joint_rate(self, c: float | np.ndarray) -> float | np.ndarray:
        """dq/dc [rad/m] at length c: the reciprocal of :meth:`length_rate`."""
        return 1.0 / self.length_rate(self.joint(c))


@dataclass(frozen=True)
class LinearCylinder(_CylinderBody):
    """A cylinder that drives a prismatic joint directly: ``c = retracted + (q - q_retracted)``.

    Attributes:
        q_retracted: Joint position [m] at which the cylinder is fully retracted.
    """

    q_retracted: float = 0.0

    def length(self, q: float | np.ndarray) -> float | np.ndarray:
        """Pin-to-pin length c [m] at joint position q [m]."""
        return self.retracted_length + (np.asarray(q) - self.q_retracted)

    def length_rate(self, q: float | np.ndarray) -> float | np.ndarray:
        """dc/dq = 1."""
        return np.ones_like(np.asarray(q, dtype=float))

    def joint(self, c: float | np.ndarray) -> float | np.ndarray:
        """Joint position q [m] at length c [m]."""
        return self.q_retracted + (np.asarray(c, dtype=float) - self.retracted_length)

    def joint_rate(self, c: float | np.ndarray) -> float | np.ndarray:
        """dq/dc = 1."""
        return np.ones_like(np.asarray(c, dtype=float))


Cylinder = RevoluteCylinder | LinearCylinder


@njit
def _revolute_lever(a: float, b: float, alpha: float, sign: float, q: float) -> float:
    """dc/dq of a revolute cylinder at joint angle ``q`` (eq. 3.4): the one formula."""
    gamma = sign * q + alpha
    c = math.sqrt(a * a + b * b - 2.0 * a * b * math.cos(gamma))
    return sign * a * b * math.sin(gamma) / c


@njit
def _lever_array(a: float, b: float, alpha: float, sign: float, q: np.ndarray) -> np.ndarray:
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        out[i] = _revolute_lever(a, b, alpha, sign, q[i])
    return out


@njit
def cylinder_levers(geometry: np.ndarray, q: np.ndarray, out: np.ndarray) -> None:
    """Write ``dc_i/dq_i`` of every cylinder at configuration ``q`` (n,) into ``out`` (n,).

    ``geometry`` is :attr:`CylinderSet.geometry`: per cylinder ``(revolute, a, b, alpha,
    sign)``; a linear cylinder's lever is 1 (eq. 3.4 for the revolute ones).
    """
    for i in range(q.shape[0]):
        if geometry[i, 0] > 0.5:
            g = geometry[i]
            out[i] = _revolute_lever(g[1], g[2], g[3], g[4], q[i])
        else:
            out[i] = 1.0


@njit
def cylinder_levers_batch(geometry: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """:func:`cylinder_levers` at every configuration of ``Q (B, n)``: a new ``(B, n)`` array.

    For callers that have checked ``Q`` themselves (:meth:`CylinderSet.length_rates_batch`
    checks it).
    """
    out = np.empty(Q.shape)
    for b in range(Q.shape[0]):
        cylinder_levers(geometry, Q[b], out[b])
    return out


def design_mounting(
    q_range: tuple[float, float], length_range: tuple[float, float], alpha: float = 0.0
) -> tuple[float, float]:
    """Pin distances ``(a, b)`` that map a joint range onto a length range by the cosine rule.

    Solves ``c(gamma_lo) = c_lo`` and ``c(gamma_hi) = c_hi`` with ``gamma = q + alpha``:
    subtracting the two cosine rules gives ``2 a b (cos gamma_lo - cos gamma_hi) = c_hi^2 -
    c_lo^2``, and then ``a^2 + b^2 = c_lo^2 + 2 a b cos gamma_lo``; ``a + b`` and ``a - b``
    follow. Returns the larger distance first.

    Raises:
        InvalidInputError: No real triangle realises the ranges.
    """
    g_lo, g_hi = q_range[0] + alpha, q_range[1] + alpha
    c_lo, c_hi = length_range
    ab = (c_hi**2 - c_lo**2) / (2.0 * (math.cos(g_lo) - math.cos(g_hi)))
    s = c_lo**2 + 2.0 * ab * math.cos(g_lo)
    if ab <= 0.0 or s < 2.0 * ab:
        raise InvalidInputError("length_range", "no triangle maps this joint range onto it")
    plus, minus = math.sqrt(s + 2.0 * ab), math.sqrt(s - 2.0 * ab)
    return (plus + minus) / 2.0, (plus - minus) / 2.0


class CylinderSet:
    """The cylinders of an arm, one per joint, with vectorised maps over all joints.

    Args:
        cylinders: One cylinder per joint, in joint order.
        supply: Pressure supply and valve ratings.
    """

    def __init__(self, cylinders: list[Cylinder], supply: HydraulicSupply | None = None) -> None:
        self.cylinders = tuple(cylinders)
        self.n = len(self.cylinders)
        self.supply = supply if supply is not None else HydraulicSupply()
        self.stroke = np.array([c.stroke for c in self.cylinders])
        self.piston_area = np.array([c.piston_area for c in self.cylinders])
        self.annulus_area = np.array([c.annulus_area for c in self.cylinders])
        self.retracted_length = np.array([c.retracted_length for c in self.cylinders])
        lo, hi = [], []
        for cyl in self.cylinders:
            ends = np.array([cyl.joint(cyl.retracted_length), cyl.joint(cyl.extended_length)])
            lo.append(float(ends.min()))
            hi.append(float(ends.max()))
        self.joint_lower = np.array(lo)
        """Joint positions at which a cylinder reaches an end of its stroke (lower side)."""
        self.joint_upper = np.array(hi)
        """Joint positions at which a cylinder reaches an end of its stroke (upper side)."""
        self.geometry = np.array(
            [
                (1.0, c.a, c.b, c.alpha, c.sign)
                if isinstance(c, RevoluteCylinder)
                else (0.0, 0.0, 0.0, 0.0, 1.0)
                for c in self.cylinders
            ],
            dtype=float,
        ).reshape(self.n, 5)
        """``(n, 5)`` per cylinder ``(revolute, a, b, alpha, sign)``: what
        :func:`cylinder_levers` needs."""

    def _q(self, q: object) -> np.ndarray:
        return as_vector("q", q, self.n)

    def lengths(self, q: object) -> np.ndarray:
        """Pin-to-pin lengths c [m] of all cylinders at configuration q."""
        q = self._q(q)
        return np.array([float(c.length(qi)) for c, qi in zip(self.cylinders, q, strict=True)])

    def extensions(self, q: object) -> np.ndarray:
        """Piston positions x = c - c_retracted [m]; inside the stroke when 0 <= x <= stroke."""
        return self.lengths(q) - self.retracted_length

    def length_rates(self, q: object) -> np.ndarray:
        """dc_i/dq_i [m/rad or m/m]; the actuator Jacobian is ``diag`` of this."""
        out = np.empty(self.n)
        cylinder_levers(self.geometry, self._q(q), out)
        return out

    def length_rates_batch(self, Q: object) -> np.ndarray:
        """:meth:`length_rates` at every configuration of ``Q (B, n)``: ``(B, n)``."""
        return cylinder_levers_batch(self.geometry, as_batch("Q", Q, self.n))

    def joints(self, lengths: object) -> np.ndarray:
        """Configuration q from cylinder lengths c [m]."""
        c = as_vector("lengths", lengths, self.n)
        return np.array([float(cyl.joint(ci)) for cyl, ci in zip(self.cylinders, c, strict=True)])

    def joint_rates(self, lengths: object) -> np.ndarray:
        """dq_i/dc_i at cylinder lengths c [m]."""
        c = as_vector("lengths", lengths, self.n)
        return np.array(
            [float(cyl.joint_rate(ci)) for cyl, ci in zip(self.cylinders, c, strict=True)]
        )

    def piston_velocities(self, q: object, qdot: object) -> np.ndarray:
        """Cylinder speeds xdot = (dc/dq) qdot [m/s]."""
        return self.length_rates(q) * as_vector("qdot", qdot, self.n)

    def valve_flows(self, q: object, qdot: object) -> np.ndarray:
        """Signed piston-side flows through each valve, A1 xdot [m^3/s] (eq. 3.11)."""
        return self.piston_area * self.piston_velocities(q, qdot)

    def pump_flow(self, q: object, qdot: object) -> float:
        """Flow the pump must deliver for joint velocity qdot [m^3/s].

        Extending takes ``(A1 - A2) xdot`` net (rod-side oil returns to the supply line);
        retracting takes ``A2 |xdot|`` (piston-side oil goes to tank).
        """
        v = self.piston_velocities(q, qdot)
        per = np.where(v >= 0.0, (self.piston_area - self.annulus_area) * v, -self.annulus_area * v)
        return float(per.sum())

    def within_stroke(self, q: object, tol: float = 1e-9) -> bool:
        """Whether every cylinder is inside its stroke at q."""
        x = self.extensions(q)
        return bool(np.all(x >= -tol) and np.all(x <= self.stroke + tol))


def thesis_cylinders(supply: HydraulicSupply | None = None) -> CylinderSet:
    """The three cylinders of App. C with mounting chosen so each joint range fits its stroke.

    All are 40 mm bore, 20 mm rod, 250 bar. Each cylinder's retracted pin-to-pin length is its
    stroke plus 0.15 m of body (end caps, piston, mounts), a typical build length. The thesis
    measured ``a`` and ``b`` on the machine but does not print them, so they are designed here:

    * Cylinder 1 (300 mm, ``theta1``): ``gamma = theta1`` (all pins on the same horizontal,
      fig. 3.4). The joint range 60..120 deg maps onto 5 mm inside each end of the stroke,
      via :func:`design_mounting`; the stroke ends then fall just outside the joint limits,
      so the joint limits govern.
    * Cylinder 2 (100 mm, ``theta2``): ``gamma = theta2 + alpha`` with ``alpha = 180 deg``
      (fig. 3.5), so -120..-60 deg is ``gamma`` 60..120 deg; mapped onto 2 mm inside each end.
    * Cylinder 3 (200 mm, ``delta``): direct; fully retracted at ``delta = 0.10 m`` (the lower
      limit of the A.6 code), so the stroke covers 0.10..0.30 m and governs both ends of the
      0.05..0.35 m joint range.
    """
    body = dict(bore=0.040, rod=0.020, max_pressure=250e5)
    dead = 0.15
    rad = math.radians
    s1, s2, s3 = 0.300, 0.100, 0.200
    l1 = (s1 + dead + 0.005, 2 * s1 + dead - 0.005)
    a1, b1 = design_mounting((rad(60), rad(120)), l1)
    l2 = (s2 + dead + 0.002, 2 * s2 + dead - 0.002)
    a2, b2 = design_mounting((rad(-120), rad(-60)), l2, alpha=math.pi)
    cylinders: list[Cylinder] = [
        RevoluteCylinder("cylinder1", stroke=s1, retracted_length=s1 + dead, a=a1, b=b1, **body),
        RevoluteCylinder(
            "cylinder2", stroke=s2, retracted_length=s2 + dead, a=a2, b=b2, alpha=math.pi, **body
        ),
        LinearCylinder(
            "cylinder3", stroke=s3, retracted_length=s3 + dead, q_retracted=0.10, **body
        ),
    ]
    return CylinderSet(cylinders, supply)


def _check_supply(supply: HydraulicSupply) -> None:
    as_scalar("supply_pressure", supply.supply_pressure, positive=True)
    as_scalar("pump_flow", supply.pump_flow, positive=True)
    as_scalar("valve_no_load_flow", supply.valve_no_load_flow, positive=True)
