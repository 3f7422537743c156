r"""Planar serial arms of revolute and prismatic joints, and the thesis manipulator.

Conventions used throughout the package:

* A configuration ``q`` is a ``(n,)`` array of joint positions: [rad] for revolute joints, [m]
  for prismatic ones. Batches are ``(B, n)`` arrays, one configuration per row.
* Tool points are ``(2,)`` arrays ``(X, Y)`` [m] in the arm's base frame: X horizontal, Y up.
* Each joint is followed by a link. A revolute joint turns everything after it by ``q_i`` about
  the out-of-plane axis; a prismatic joint slides along the current link direction, so the link
  that follows it is ``length + q_i`` long.

For the thesis arm (joints ``theta1``, ``theta2``, ``delta``) this gives eq. 3.26-3.27:

.. math::

    X = (L_2 + \delta)\cos(\theta_1 + \theta_2) + L_1 \cos\theta_1, \quad
    Y = (L_2 + \delta)\sin(\theta_1 + \theta_2) + L_1 \sin\theta_1 .
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._jit import njit
from ._validation import as_batch, as_scalar, as_vector, check_bounds
from .errors import InvalidInputError, UnreachableError

__all__ = ["Joint", "PlanarArm", "Workspace", "thesis_arm"]

JointKind = Literal["revolute", "prismatic"]


@dataclass(frozen=True)
class Joint:
    """One joint of a planar serial arm and the link that follows it.

    Attributes:
        name: Joint name, e.g. ``"theta1"``.
        kind: ``"revolute"`` (position in [rad]) or ``"prismatic"`` (position in [m]).
        length: Fixed length of the following link [m]; for a prismatic joint, the offset that
            the joint position adds to.
        lower: Lower position limit [rad] or [m].
        upper: Upper position limit [rad] or [m].
        velocity_limit: Largest speed [rad/s] or [m/s], symmetric.
    """

    name: str
    kind: JointKind
    length: float
    lower: float
    upper: float
    velocity_limit: float

    def __post_init__(self) -> None:
        if self.kind not in ("revolute", "prismatic"):
            raise InvalidInputError(
                "kind",
                f"joint {self.name!r}: expected 'revolute' or 'prismatic', got {self.kind!r}",
            )
        as_scalar(f"{self.name}.length", self.length, nonnegative=True)
        lower = as_scalar(f"{self.name}.lower", self.lower)
        upper = as_scalar(f"{self.name}.upper", self.upper)
        if lower > upper:
            raise InvalidInputError(
                f"{self.name}.lower", f"lower limit {lower} exceeds upper limit {upper}"
            )
        as_scalar(f"{self.name}.velocity_limit", self.velocity_limit, positive=True)


@dataclass(frozen=True)
class Workspace:
    """A map of the points an arm reaches inside its joint limits.

    Attributes:
        x: Grid abscissae [m], shape ``(nx,)``.
        y: Grid ordinates [m], shape ``(ny,)``.
        reachable: ``(ny, nx)`` booleans, ``reachable[j, i]`` for the point ``(x[i], y[j])``.
    """

    x: np.ndarray
    y: np.ndarray
    reachable: np.ndarray

    @property
    def area(self) -> float:
        """Reachable area [m^2] (grid cells counted at their centres)."""
        dx = float(self.x[1] - self.x[0]) if self.x.size > 1 else 0.0
        dy = float(self.y[1] - self.y[0]) if self.y.size > 1 else 0.0
        return float(self.reachable.sum()) * dx * dy


@njit
def tool_point(revolute: np.ndarray, lengths: np.ndarray, q: np.ndarray, out: np.ndarray) -> None:
    r"""Write the tool point ``(X, Y)`` [m] of configuration ``q`` into ``out``.

    .. math::

        p = \sum_i r_i (\cos\phi_i, \sin\phi_i),\quad \phi_i = \sum_{j \le i,\ j\
        \text{revolute}} q_j,\quad r_i = L_i + [i\ \text{prismatic}]\, q_i

    (eq. 3.26-3.27 for the thesis arm). ``revolute`` is 1.0 for a revolute joint.
    """
    angle = 0.0
    x = 0.0
    y = 0.0
    for i in range(q.shape[0]):
        if revolute[i] > 0.5:
            angle += q[i]
            reach = lengths[i]
        else:
            reach = lengths[i] + q[i]
        x += reach * math.cos(angle)
        y += reach * math.sin(angle)
    out[0] = x
    out[1] = y


@njit
def tool_jacobian(
    revolute: np.ndarray, lengths: np.ndarray, q: np.ndarray, out: np.ndarray
) -> None:
    """Write the tool-point Jacobian ``(2, n)`` of configuration ``q`` into ``out`` (eq. 3.29).

    Column ``i`` is ``z x (p_tool - p_i)`` for a revolute joint and the unit link direction for
    a prismatic one: one backward pass accumulates the tool offset from each joint.
    """
    n = q.shape[0]
    dx = 0.0
    dy = 0.0
    for i in range(n - 1, -1, -1):
        angle = 0.0  # the absolute angle of link i, summed as tool_point sums it
        for j in range(i + 1):
            if revolute[j] > 0.5:
                angle += q[j]
        c = math.cos(angle)
        s = math.sin(angle)
        reach = lengths[i] if revolute[i] > 0.5 else lengths[i] + q[i]
        dx += reach * c
        dy += reach * s
        if revolute[i] > 0.5:
            out[0, i] = -dy
            out[1, i] = dx
        else:
            out[0, i] = c
            out[1, i] = s


@njit
def _forward_batch(revolute: np.ndarray, lengths: np.ndarray, Q: np.ndarray) -> np.ndarray:
    out = np.empty((Q.shape[0], 2))
    for b in range(Q.shape[0]):
        tool_point(revolute, lengths, Q[b], out[b])
    return out


@njit
def _jacobian_batch(revolute: np.ndarray, lengths: np.ndarray, Q: np.ndarray) -> np.ndarray:
    out = np.empty((Q.shape[0], 2, Q.shape[1]))
    for b in range(Q.shape[0]):
        tool_jacobian(revolute, lengths, Q[b], out[b])
    return out


class PlanarArm:
    """A planar serial arm of revolute and prismatic joints with position and velocity limits.

    Args:
        joints: The joints from base to tool.

    Example:
        >>> import redundancy as rd
        >>> arm = rd.thesis_arm()
        >>> arm.forward([np.pi / 2, -np.pi / 2, 0.0])
        array([1., 1.])
    """

    def __init__(self, joints: list[Joint] | tuple[Joint, ...]) -> None:
        if len(joints) == 0:
            raise InvalidInputError("joints", "an arm needs at least one joint")
        self.joints: tuple[Joint, ...] = tuple(joints)
        self.n = len(self.joints)
        self.names = tuple(j.name for j in self.joints)
        self.lower = np.array([j.lower for j in self.joints])
        self.upper = np.array([j.upper for j in self.joints])
        self.velocity_limit = np.array([j.velocity_limit for j in self.joints])
        self.lengths = np.array([j.length for j in self.joints])
        self.is_revolute = np.array([j.kind == "revolute" for j in self.joints])
        check_bounds("joints", self.lower, self.upper)
        self.lower.flags.writeable = False
        self.upper.flags.writeable = False
        self.velocity_limit.flags.writeable = False
        # Plain Python tuples for the scalar fast path (no numpy call overhead per joint).
        self._revolute = tuple(bool(r) for r in self.is_revolute)
        self._length = tuple(float(v) for v in self.lengths)
        self._rrp = self._revolute == (True, True, False)
        self.revolute_mask = self.is_revolute.astype(float)
        """``(n,)`` 1.0 for a revolute joint, 0.0 for a prismatic one (the compiled kernels'
        description of the arm, with :attr:`lengths`)."""
        self.revolute_mask.flags.writeable = False
        self.lengths.flags.writeable = False

    def __repr__(self) -> str:
        kinds = "".join("R" if r else "P" for r in self._revolute)
        return f"PlanarArm({kinds}, joints={list(self.names)})"

    # ------------------------------------------------------------------ checks
    def check_configuration(self, q: object, name: str = "q") -> np.ndarray:
        """Return ``q`` as a finite ``(n,)`` array.

        Raises:
            InvalidInputError: Wrong shape or non-finite entries.
        """
        return as_vector(name, q, self.n)

    def within_limits(self, q: object, tol: float = 1e-9) -> bool | np.ndarray:
        """Whether ``q`` (one ``(n,)`` or a batch ``(B, n)``) is inside the joint limits.

        Returns:
            A bool for one configuration, a ``(B,)`` bool array for a batch.
        """
        array = np.asarray(q, dtype=float)
        if array.ndim == 1:
            array = self.check_configuration(array)
            return bool(np.all(array >= self.lower - tol) and np.all(array <= self.upper + tol))
        array = as_batch("q", array, self.n)
        return np.all((array >= self.lower - tol) & (array <= self.upper + tol), axis=1)

    def clip(self, q: object) -> np.ndarray:
        """Project ``q`` onto the joint-limit box."""
        return np.clip(self.check_configuration(q), self.lower, self.upper)

    @property
    def middle(self) -> np.ndarray:
        """Centre of the joint-limit box."""
        return 0.5 * (self.lower + self.upper)

    # ------------------------------------------------------------------ forward kinematics
    def forward(self, q: object) -> np.ndarray:
        """Tool point ``(X, Y)`` [m] of one configuration (eq. 3.26-3.27 for the thesis arm)."""
        return self._forward(self.check_configuration(q))

    def _forward(self, q: np.ndarray) -> np.ndarray:
        """:meth:`forward` without input checks."""
        out = np.empty(2)
        tool_point(self.revolute_mask, self.lengths, q, out)
        return out

    def frames(self, q: object) -> np.ndarray:
        """Positions [m] of the base, every joint and the tool, shape ``(n + 2, 2)``.

        Row 0 is the base, row ``i + 1`` the point where link ``i`` ends (for a prismatic joint,
        the end of its extended link), the last row the tool; useful for drawing the arm.
        """
        q = self.check_configuration(q)
        points = np.zeros((self.n + 1, 2))
        angle = 0.0
        for i, (qi, revolute, length) in enumerate(
            zip(q, self._revolute, self._length, strict=True)
        ):
            if revolute:
                angle += qi
                reach = length
            else:
                reach = length + qi
            points[i + 1] = points[i] + reach * np.array([math.cos(angle), math.sin(angle)])
        return np.vstack([points, points[-1]])

    def forward_batch(self, q: object) -> np.ndarray:
        """Tool points ``(B, 2)`` [m] of a batch of configurations ``(B, n)``."""
        return _forward_batch(self.revolute_mask, self.lengths, as_batch("q", q, self.n))

    # ------------------------------------------------------------------ Jacobian
    def jacobian(self, q: object) -> np.ndarray:
        """Analytic tool-point Jacobian ``dX/dq`` of one configuration, shape ``(2, n)``.

        Column i is ``z x (p_tool - p_i)`` for a revolute joint (``p_i`` its position) and the
        unit link direction for a prismatic one. For the thesis arm this is eq. 3.29 with the
        entries of eq. 3.24 extended by ``delta`` (eq. 3.24 is J, not its inverse).
        """
        return self._jacobian(self.check_configuration(q))

    def _jacobian(self, q: np.ndarray) -> np.ndarray:
        """:meth:`jacobian` without input checks."""
        out = np.empty((2, self.n))
        tool_jacobian(self.revolute_mask, self.lengths, q, out)
        return out

    def jacobian_batch(self, q: object) -> np.ndarray:
        """Analytic Jacobians of a batch ``(B, n)`` of configurations, shape ``(B, 2, n)``."""
        return _jacobian_batch(self.revolute_mask, self.lengths, as_batch("q", q, self.n))

    def manipulability(self, q: object) -> float:
        """Yoshikawa's manipulability ``sqrt(det(J J^T))`` [m^2/rad or similar]."""
        jac = self.jacobian(q)
        return float(math.sqrt(max(np.linalg.det(jac @ jac.T), 0.0)))

    # ------------------------------------------------------------------ inverse kinematics
    def _require_rrp(self) -> None:
        if not self._rrp:
            raise InvalidInputError(
                "arm", "closed-form inverse kinematics needs a revolute-revolute-prismatic arm"
            )

    def inverse(
        self, point: object, delta: float | None = None, branch: int = -1, check_limits: bool = True
    ) -> np.ndarray:
        r"""Non-redundant inverse kinematics with the prismatic joint held (eq. 3.18-3.21).

        With ``delta`` fixed the arm is a two-link arm of lengths ``L1`` and ``L2 + delta``
        (the thesis writes ``L2`` in eq. 3.18; the fixed-delta arm needs ``L2 + delta``):

        .. math::

            \theta_2 = \pm\arccos\frac{X^2 + Y^2 - L_1^2 - (L_2+\delta)^2}{2 L_1 (L_2+\delta)},
            \quad \theta_1 = \operatorname{atan2}(A Y - B X, A X + B Y),

        with ``A = L1 + (L2 + delta) cos theta2`` and ``B = (L2 + delta) sin theta2``.

        Args:
            point: Tool point ``(X, Y)`` [m].
            delta: Prismatic joint position [m]; defaults to the middle of its range.
            branch: Sign of ``theta2``: ``-1`` (the thesis configuration, elbow to the right
                when reaching up) or ``+1``.
            check_limits: Also require the solution to lie inside the joint limits.

        Returns:
            The configuration ``(theta1, theta2, delta)``.

        Raises:
            UnreachableError: The point is outside the annulus the two links reach, or (with
                ``check_limits``) the solution violates a joint limit.
            InvalidInputError: Bad point, delta or branch.
        """
        self._require_rrp()
        target = as_vector("point", point, 2)
        if branch not in (-1, 1):
            raise InvalidInputError("branch", f"expected -1 or +1, got {branch!r}")
        if delta is None:
            delta = float(self.middle[2])
        delta = as_scalar("delta", delta)
        l1 = self._length[0]
        l2 = self._length[1] + self._length[2] + delta
        x, y = float(target[0]), float(target[1])
        cos_t2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        if abs(cos_t2) > 1.0 + 1e-12:
            radius = math.hypot(x, y)
            raise UnreachableError(
                target,
                f"distance {radius:.6g} m from the base is outside "
                f"[{abs(l1 - l2):.6g}, {l1 + l2:.6g}] m for delta = {delta:.6g} m",
            )
        t2 = branch * math.acos(min(1.0, max(-1.0, cos_t2)))
        a = l1 + l2 * math.cos(t2)
        b = l2 * math.sin(t2)
        t1 = math.atan2(a * y - b * x, a * x + b * y)
        q = np.array([t1, t2, delta])
        if check_limits and not self.within_limits(q):
            over = np.maximum(self.lower - q, q - self.upper)
            i = int(np.argmax(over))
            raise UnreachableError(
                target,
                f"solution {np.round(q, 6)} puts {self.names[i]} = {q[i]:.6g} outside "
                f"[{self.lower[i]:.6g}, {self.upper[i]:.6g}]",
            )
        return q

    def reachable(self, points: object, n_delta: int = 61, tol: float = 1e-9) -> np.ndarray:
        """Whether each point ``(B, 2)`` is reachable inside the joint limits.

        For an RRP arm the test is exact up to the ``delta`` sampling: a point is reachable when
        for some sampled ``delta`` one of the two IK branches lands inside the angle limits.
        """
        self._require_rrp()
        pts = as_batch("points", points, 2)
        deltas = np.linspace(self.lower[2], self.upper[2], int(n_delta))
        l1 = self._length[0]
        l2 = self._length[1] + self._length[2] + deltas[None, :]
        r2 = np.sum(pts**2, axis=1)[:, None]
        cos_t2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
        inside = np.abs(cos_t2) <= 1.0
        ok = np.zeros(pts.shape[0], dtype=bool)
        x = pts[:, 0][:, None]
        y = pts[:, 1][:, None]
        for sign in (-1.0, 1.0):
            t2 = sign * np.arccos(np.clip(cos_t2, -1.0, 1.0))
            a = l1 + l2 * np.cos(t2)
            b = l2 * np.sin(t2)
            t1 = np.arctan2(a * y - b * x, a * x + b * y)
            good = (
                inside
                & (t1 >= self.lower[0] - tol)
                & (t1 <= self.upper[0] + tol)
                & (t2 >= self.lower[1] - tol)
                & (t2 <= self.upper[1] + tol)
            )
            ok |= np.any(good, axis=1)
        return ok

    def workspace(self, resolution: float = 0.01, n_delta: int = 61) -> Workspace:
        """Map the reachable set under the joint limits on a grid of the given spacing [m]."""
        resolution = as_scalar("resolution", resolution, positive=True)
        corners = self.forward_batch(
            np.array(
                np.meshgrid(
                    *[np.linspace(lo, hi, 9) for lo, hi in zip(self.lower, self.upper, strict=True)]
                )
            )
            .reshape(self.n, -1)
            .T
        )
        pad = 2 * resolution + 0.05
        lo = corners.min(axis=0) - pad
        hi = corners.max(axis=0) + pad
        xs = np.arange(lo[0], hi[0] + resolution, resolution)
        ys = np.arange(lo[1], hi[1] + resolution, resolution)
        grid = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        mask = self.reachable(grid, n_delta=n_delta).reshape(ys.size, xs.size)
        return Workspace(xs, ys, mask)


def thesis_arm(
    l1: float = 1.0,
    l2: float = 1.0,
    theta1_range_deg: tuple[float, float] = (60.0, 120.0),
    theta2_range_deg: tuple[float, float] = (-120.0, -60.0),
    delta_range: tuple[float, float] = (0.05, 0.35),
    velocity_limit: tuple[float, float, float] = (0.6, 1.0, 0.2),
) -> PlanarArm:
    """The thesis manipulator: joints ``theta1``, ``theta2`` (revolute) and ``delta`` (prismatic).

    Defaults: ``L1 = L2 = 1.0 m`` (App. A.6), ``theta1`` 60..120 deg, ``theta2`` -120..-60 deg and
    ``delta`` 0.05..0.35 m (sec. 6.2). The thesis gives no joint speed limits; the defaults
    (0.6 rad/s, 1.0 rad/s, 0.2 m/s) ask for about 13, 7 and 15 L/min of piston-side flow at
    mid-range with the mounting of :func:`redundancy.actuators.thesis_cylinders`, a little above
    what one valve and the 10 L/min pump give, so the flow limits govern fast combined motion.
    """
    lo1, hi1 = np.deg2rad(theta1_range_deg)
    lo2, hi2 = np.deg2rad(theta2_range_deg)
    return PlanarArm(
        [
            Joint("theta1", "revolute", l1, float(lo1), float(hi1), velocity_limit[0]),
            Joint("theta2", "revolute", l2, float(lo2), float(hi2), velocity_limit[1]),
            Joint("delta", "prismatic", 0.0, delta_range[0], delta_range[1], velocity_limit[2]),
        ]
    )
