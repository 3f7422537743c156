"""Property tests: a limit-respecting resolver never leaves its boxes, whatever the task."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import redundancy as rd
from redundancy.resolvers import Status, available_backends, make_resolver, resolve_batch

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
LO = np.maximum(ARM.lower, CYL.joint_lower)
HI = np.minimum(ARM.upper, CYL.joint_upper)
QP_METHODS = ["qp-pinv", "qp-dls", "qp-condition"]
TOL = 1e-9

# Slow generic backends get fewer examples; the project's solver gets many.
BACKEND_EXAMPLES = {b: (150 if b == "exact" else 25) for b in available_backends()}
RESOLVERS = {(m, b): make_resolver(m, ARM, backend=b) for m in QP_METHODS for b in BACKEND_EXAMPLES}

fraction = st.floats(0.0, 1.0)
magnitude = st.sampled_from([0.0, 1e-3, 0.05, 0.3, 3.0, 1e3, 1e6])
angle = st.floats(-np.pi, np.pi)
dt_values = st.sampled_from([1e-3, 0.01, 0.05])


def _check(q, res, dt, backend):
    qdot = res.qdot
    assert np.all(np.isfinite(qdot))
    if res.status is Status.FAILED:
        # Generic solvers may give up on extreme data (qpOASES at 1e6 m/s); the answer is then
        # the safe zero velocity. The project's solver must always succeed.
        assert backend != "exact"
        assert not np.any(qdot)
    q_next = q + qdot * dt
    assert np.all(q_next >= LO - TOL) and np.all(q_next <= HI + TOL), (q, qdot)
    assert np.all(np.abs(qdot) <= ARM.velocity_limit + TOL)
    assert np.all(np.abs(CYL.valve_flows(q, qdot)) <= CYL.supply.valve_no_load_flow * (1 + 1e-7))
    assert CYL.pump_flow(q, qdot) <= CYL.supply.pump_flow * (1 + 1e-7)


@pytest.mark.parametrize("backend", list(BACKEND_EXAMPLES))
@pytest.mark.parametrize("method", QP_METHODS)
def test_stays_inside_the_boxes(method, backend):
    @settings(
        max_examples=BACKEND_EXAMPLES[backend],
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(st.tuples(fraction, fraction, fraction), magnitude, angle, dt_values)
    def run(u, speed, direction, dt):
        q = LO + np.array(u) * (HI - LO)  # at or inside the limits, edges included
        xdot = speed * np.array([np.cos(direction), np.sin(direction)])
        _check(q, RESOLVERS[(method, backend)].step(q, xdot, dt), dt, backend)

    run()


@pytest.mark.parametrize("method", QP_METHODS)
def test_batch_stays_inside_the_boxes(method):
    rng = np.random.default_rng(5)
    B = 20000
    Q = LO + rng.uniform(size=(B, 3)) * (HI - LO)
    Q[::7] = np.where(rng.uniform(size=(len(Q[::7]), 3)) < 0.5, LO, HI)  # exactly on the edges
    X = rng.normal(size=(B, 2)) * 10.0 ** rng.uniform(-3, 6, size=(B, 1))
    qdot, status = resolve_batch(method, ARM, Q, X, 0.01)
    assert not np.any(status == Status.FAILED)
    Qn = Q + qdot * 0.01
    assert np.all(Qn >= LO - TOL) and np.all(Qn <= HI + TOL)
    assert np.all(np.abs(qdot) <= ARM.velocity_limit + TOL)
