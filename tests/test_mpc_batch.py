"""The horizon QP built from the limits at every node, checked row by row against the limits.

Reference: the single-configuration ``rows`` / ``bounds`` of each limit at every horizon node
for that node's interval length, placed by hand where the formulation says they go.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import redundancy as rd
from redundancy.backends import make_workspace
from redundancy.controller import Observation
from redundancy.limits import BoxLimit, Constraint, Limit, default_limits
from redundancy.mpc import make_mpc
from redundancy.mpc.controller import _problem
from redundancy.mpc.formulation import INFINITY

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
DT = 0.01
SPAN = np.asarray(ARM.upper) - np.asarray(ARM.lower)


class PairSpeed(Limit):
    """A user row limit in Python: ``qdot_0 + qdot_1 <= cap``, and a second row that binds
    only where ``q_0 > 0.5`` (``h = +inf`` elsewhere)."""

    name = "pair_speed"
    n = 3

    def __init__(self, cap: float) -> None:
        self.cap = cap

    def rows(self, state, dt) -> Constraint:
        Q = self.configuration(state).q
        G = np.broadcast_to(np.array([[1.0, 1.0, 0.0], [1.0, 0.0, 0.0]]), (Q.shape[0], 2, 3))
        h = np.stack([np.full(Q.shape[0], self.cap), np.where(Q[:, 0] > 0.5, 0.3, math.inf)], 1)
        return Constraint(G.copy(), h)


class SlowExtension(BoxLimit):
    """A user box limit in Python: the prismatic joint no faster than ``cap``."""

    name = "slow_extension"
    n = 3

    def __init__(self, cap: float) -> None:
        self.cap = cap

    def bounds(self, state, dt):
        B = self.configuration(state).batch
        hi = np.tile([math.inf, math.inf, self.cap], (B, 1))
        return -hi, hi


LIMITS = [*default_limits(ARM, CYL, damper=True), PairSpeed(0.2), SlowExtension(0.05)]


@pytest.mark.parametrize("where", [0.5, 0.03, 0.97, -0.05, 1.05])
def test_qp_rows_and_bounds_are_the_limits_at_each_node(where):
    mpc = make_mpc(ARM, CYL, limits=LIMITS)
    qp = mpc.qp
    n, N, d = qp.n, qp.N, mpc.grid.durations
    V = qp.scale[:n]
    q0 = np.asarray(ARM.lower) + where * SPAN
    q0[0] = 0.6  # PairSpeed's two-row branch
    qbar = np.tile(q0, (N + 1, 1))  # linearised about q0: the rows are the limits at q0
    data = qp.build(q0, qbar, np.tile(ARM.forward(q0), (N, 1)), np.zeros(n), presolve=False)

    # Simple bounds: the tightest velocity-level box limit at each node, over the speed limit.
    for k in range(N):
        lo = np.max([lim.bounds(q0, d[k])[0][0] for lim in qp.fixed], axis=0)
        hi = np.min([lim.bounds(q0, d[k])[1][0] for lim in qp.fixed], axis=0)
        lb = np.maximum(lo / V, -INFINITY)
        np.testing.assert_array_equal(data.lb[k * n : (k + 1) * n], lb)
        np.testing.assert_array_equal(
            data.ub[k * n : (k + 1) * n], np.maximum(np.minimum(hi / V, INFINITY), lb)
        )

    names = qp.names
    for row in range(data.b.shape[0]):
        lim = (qp.coupled + qp.general)[qp.row_limit[row]]
        assert names[qp.row_limit[row]] == lim.name
        k, i = int(qp.row_node[row]), int(qp.row_index[row])
        if isinstance(lim, BoxLimit):  # position level: u_k,i <= hi(q0, d_k) or >= lo
            lo, hi = (b[0] for b in lim.bounds(q0, d[k]))
            p = k * n + i
            upper = data.A[row, p] > 0
            assert data.A[row, p] == (V[i] if upper else -V[i])
            expected = hi[i] if upper else -lo[i]
            assert data.b[row] == (expected if math.isfinite(expected) else INFINITY)
        else:  # row limits: G(q0, d_k) V on node k's variables only
            ref = lim.rows(q0, d[k])
            G, h = ref.G[0], ref.h[0]
            block = np.zeros_like(data.A[row])
            block[k * n : (k + 1) * n] = G[i] * V
            assert data.b[row] == (h[i] if math.isfinite(h[i]) else INFINITY)
            np.testing.assert_array_equal(data.A[row], block)
    # Every row is there: both sides of each position limit, k rows of each row limit per node.
    count = 2 * n * N * len(qp.coupled)
    count += sum(N * lim.rows(q0, DT).h.shape[1] for lim in qp.general)
    assert data.b.shape[0] == count


def test_user_limits_written_in_python_hold_over_the_plan():
    mpc = make_mpc(ARM, CYL, limits=LIMITS)
    assert [lim.name for lim in mpc.qp.general] == ["pump_flow", "pair_speed"]
    assert "slow_extension" in [lim.name for lim in mpc.qp.fixed]

    def path(t):
        t = np.asarray(t, float)
        w = 2 * math.pi * 0.5
        return np.stack([1.25 + 0.15 * np.sin(w * t), 1.05 + 0.15 * np.cos(w * t)], -1)

    q = ARM.inverse(path(0.0), delta=0.2)
    mpc.reset(q)
    seen = set()
    for step in range(60):
        t = step * DT
        preview = path(t + DT * np.arange(1, mpc.horizon + 1))
        cmd = mpc.command(Observation(t, DT, q, path(t), np.zeros(2), preview, None))
        plan = mpc.plan
        # Constant rows: exact at every node, not only the commanded one.
        assert np.all(plan.qdot[:, 0] + plan.qdot[:, 1] <= 0.2 + 1e-7)
        assert np.all(np.abs(plan.qdot[:, 2]) <= 0.05 + 1e-7)
        seen.update(a.name for a in plan.active)
        q = cmd.q_ref
    assert {"pair_speed", "slow_extension"} <= seen  # the path needs both: they bind


@pytest.mark.parametrize("where", [0.5, 0.03, 0.97])
def test_the_presolve_drops_only_rows_out_of_reach_or_implied_by_a_kept_row(where):
    mpc = make_mpc(ARM, CYL, limits=LIMITS)
    qp = mpc.qp
    n, N = qp.n, qp.N
    q0 = np.asarray(ARM.lower) + where * SPAN
    qbar = np.tile(q0, (N + 1, 1))
    targets = np.tile(ARM.forward(q0) + [0.05, -0.03], (N, 1))
    full = qp.build(q0, qbar, targets, np.zeros(n), presolve=False)
    full_keys = qp.row_key
    kept = qp.build(q0, qbar, targets, np.zeros(n), presolve=True)
    assert full.keys is None and kept.keys is not None
    assert kept.b.shape[0] < full.b.shape[0]
    assert np.all(np.diff(kept.keys) > 0)
    # Each kept row is the full build's row of the same key; each other one either cannot be
    # reached within the bounds, or a kept row implies it there: max (a_d - a_k) z over the
    # bounds is at most b_d - b_k.
    at = np.searchsorted(full_keys, kept.keys)
    np.testing.assert_array_equal(full_keys[at], kept.keys)
    np.testing.assert_array_equal(full.A[at], kept.A)
    np.testing.assert_array_equal(full.b[at], kept.b)
    dropped = np.setdiff1d(np.arange(full.b.shape[0]), at)
    lb, ub = full.lb, full.ub

    def reach(rows):
        return np.maximum(rows, 0) @ ub + np.minimum(rows, 0) @ lb

    implied = 0
    for d in dropped:
        if reach(full.A[d]) <= full.b[d] + 1e-9:
            continue
        gaps = reach(full.A[d] - kept.A) - (full.b[d] - kept.b)
        assert gaps.min() <= 1e-9, f"row {full_keys[d]}: neither out of reach nor implied"
        implied += 1
    if where != 0.5:  # near a joint limit the joint and stroke rows overlap: one implies another
        assert implied > 0
    x_full = make_workspace("daqp").solve_problem(_problem(full)).x
    x_kept = make_workspace("daqp").solve_problem(_problem(kept)).x
    np.testing.assert_allclose(x_kept, x_full, atol=1e-9)


def test_commanded_limits_bound_the_commanded_interval_and_nothing_later():
    plain = make_mpc(ARM, CYL, limits=default_limits(ARM, CYL))
    mpc = make_mpc(
        ARM, CYL, limits=default_limits(ARM, CYL),
        commanded_limits=[SlowExtension(0.01), PairSpeed(0.05)],
    )
    qp, ref = mpc.qp, plain.qp
    n, N, d = qp.n, qp.N, mpc.grid.durations
    V = qp.scale[:n]
    q0 = np.asarray(ARM.lower) + 0.5 * SPAN
    q0[0] = 0.6  # PairSpeed's second row binds
    qbar = np.tile(q0, (N + 1, 1))
    targets = np.tile(ARM.forward(q0), (N, 1))
    data = qp.build(q0, qbar, targets, np.zeros(n), presolve=False)
    base = ref.build(q0, qbar, targets, np.zeros(n), presolve=False)
    # Simple bounds: node 0's prismatic joint at the commanded cap; the rest as without it.
    np.testing.assert_array_equal(data.ub[n:], base.ub[n:])
    np.testing.assert_array_equal(data.lb[n:], base.lb[n:])
    assert data.ub[2] == min(base.ub[2], 0.01 / V[2])
    assert data.lb[2] == max(base.lb[2], -0.01 / V[2])
    assert qp.fixed_names[qp.bound_limit[1, 2]] == "slow_extension"
    # Rows: those of the limits at every node, then PairSpeed's two, on node 0 only.
    k = base.b.shape[0]
    np.testing.assert_array_equal(data.A[:k], base.A[:k])
    assert data.b.shape[0] == k + 2
    G = PairSpeed(0.05).rows(q0, d[0]).G[0]
    np.testing.assert_array_equal(data.A[k:, :n], G * V)
    np.testing.assert_array_equal(data.A[k:, n:], 0.0)
    np.testing.assert_array_equal(data.b[k:], [0.05, 0.3])
    assert {qp.names[i] for i in qp.row_limit[k:]} == {"pair_speed"}
    assert set(qp.row_node[k:].tolist()) == {0}


def test_the_mpc_passes_the_signals_to_its_commanded_limits():
    from redundancy.limits import CommandAccelLimit, PlantSignals

    window = CommandAccelLimit(np.full(3, 2.0))
    mpc = make_mpc(ARM, CYL, commanded_limits=[window])
    q0 = np.asarray(ARM.lower) + 0.5 * SPAN
    mpc.reset(q0)
    last = np.array([0.05, -0.02, 0.01])
    signals = PlantSignals(np.full(3, 5e6), np.zeros(3), last)
    target = ARM.forward(q0) + [0.2, 0.0]  # far: the window binds the command
    cmd = mpc.command(Observation(0.0, DT, q0, target, np.zeros(2), None, None, signals))
    np.testing.assert_array_equal(window.last_command, last)
    # The window of the last command (hand-worked: recovery 0 keeps zero speed inside).
    lo, hi = np.minimum(last - 2.0 * DT, 0.0), np.maximum(last + 2.0 * DT, 0.0)
    assert np.all(cmd.qdot >= lo - 1e-9) and np.all(cmd.qdot <= hi + 1e-9)
    assert cmd.qdot[2] == pytest.approx(hi[2], abs=1e-9)  # the far target pulls it to the edge


def test_a_commanded_box_limit_alone_is_reported_when_it_binds():
    from redundancy.limits import JointPositionLimit

    position = JointPositionLimit(ARM.lower, ARM.upper)  # no velocity-level limit at all
    mpc = make_mpc(ARM, CYL, limits=[position], commanded_limits=[SlowExtension(0.001)])
    q0 = np.asarray(ARM.lower) + 0.5 * SPAN
    mpc.reset(q0)
    target = ARM.forward(q0) + [0.0, 0.3]  # straight up: the prismatic joint wants to extend
    mpc.command(Observation(0.0, DT, q0, target, np.zeros(2), None, None))
    active = [(a.name, a.node, a.index) for a in mpc.plan.active]
    assert ("slow_extension", 0, 2) in active
