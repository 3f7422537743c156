"""CasADi model of the arm's tool-point kinematics, evaluated along a whole horizon at once.

The forward kinematics of a planar serial arm (eq. 3.26-3.27 for the thesis arm) is built
symbolically with CasADi's ``SX`` graph, differentiated by automatic differentiation (the
Jacobian of eq. 3.29) and mapped over the ``N + 1`` configurations of a horizon, so one call
gives every tool point and Jacobian the real-time iteration linearises about. The call goes
through a :meth:`casadi.Function.buffer` bound to preallocated numpy arrays, which removes the
Python-side conversion overhead (a few microseconds per horizon instead of ~70 us).

Joint conventions are those of :class:`redundancy.arm.PlanarArm`: a revolute joint turns the
rest of the arm by ``q_i`` and is followed by a link of fixed length; a prismatic joint extends
the current link by ``q_i``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..arm import PlanarArm

__all__ = ["HorizonKinematics", "symbolic_forward"]


def symbolic_forward(arm: PlanarArm) -> tuple[ca.SX, ca.SX]:
    r"""Symbolic configuration ``q`` (n,) and tool point ``p(q)`` (2,) of ``arm``.

    .. math::

        p = \sum_i r_i \,(\cos\phi_i, \sin\phi_i), \quad
        \phi_i = \sum_{j \le i,\ j \text{ revolute}} q_j, \quad
        r_i = L_i + [i \text{ prismatic}]\, q_i .
    """
    q = ca.SX.sym("q", arm.n)
    angle = ca.SX(0.0)
    x = ca.SX(0.0)
    y = ca.SX(0.0)
    for i, joint in enumerate(arm.joints):
        if joint.kind == "revolute":
            angle = angle + q[i]
            reach = ca.SX(joint.length)
        else:
            reach = joint.length + q[i]
        x = x + reach * ca.cos(angle)
        y = y + reach * ca.sin(angle)
    return q, ca.SX(ca.vertcat(x, y))


class HorizonKinematics:
    """Tool points and Jacobians of ``nodes`` configurations in one CasADi call.

    Args:
        arm: The arm.
        nodes: Number of configurations evaluated per call.

    Attributes:
        function: The mapped CasADi function ``Q (n, nodes) -> (2 + 2 n, nodes)``: per column
            the tool point followed by the column-major Jacobian.
    """

    def __init__(self, arm: PlanarArm, nodes: int) -> None:
        self.n = arm.n
        self.nodes = int(nodes)
        q, p = symbolic_forward(arm)
        jac = ca.jacobian(p, q)
        single = ca.Function("tool_kinematics", [q], [ca.vertcat(p, ca.vec(jac))])
        self.function = single.map(self.nodes)
        # Column-major (n, nodes) in CasADi is row-major (nodes, n) in numpy.
        self._q = np.zeros((self.nodes, self.n))
        self._out = np.zeros((self.nodes, 2 + 2 * self.n))
        self._buffer, self._eval = self.function.buffer()
        self._buffer.set_arg(0, memoryview(self._q))  # type: ignore[call-arg, arg-type]
        self._buffer.set_res(0, memoryview(self._out))  # type: ignore[call-arg, arg-type]

    def points(self, q: np.ndarray) -> np.ndarray:
        """Tool points ``(nodes, 2)`` [m] at ``q (nodes, n)`` (a fresh array)."""
        self._q[...] = q
        self._eval()
        return self._out[:, :2].copy()

    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool points ``(nodes, 2)`` [m] and Jacobians ``(nodes, 2, n)`` at ``q (nodes, n)``.

        The returned arrays are fresh copies (the internal buffers are reused per call).
        """
        self._q[...] = q
        self._eval()
        out = self._out
        points = out[:, :2].copy()
        # vec(J) is column-major: entries (0,0), (1,0), (0,1), (1,1), ...
        jac = out[:, 2:].reshape(self.nodes, self.n, 2).transpose(0, 2, 1).copy()
        return points, jac
