"""Task exactness of qp-pinv and qp-condition, the least-error relaxation, and qp-dls statuses.

References are independent: the D-weighted pseudo-inverse in NumPy, scipy.optimize (SLSQP) on
the two-level problem, and a fine scan of the null-space line.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

import redundancy as rd
from redundancy.backends import TOLERANCES
from redundancy.resolvers import Status, available_backends, make_resolver, resolve

ARM = rd.thesis_arm()
CYL = rd.thesis_cylinders()
LO = np.maximum(ARM.lower, CYL.joint_lower)
HI = np.minimum(ARM.upper, CYL.joint_upper)
DT = 0.01
EXACT_METHODS = ["qp-pinv", "qp-condition"]
W = 1.0 / ARM.velocity_limit**2  # the default joint weighting


def inside(q, qdot, dt=DT, tol=1e-9):
    q_next = q + qdot * dt
    return (
        np.all(q_next >= LO - tol)
        and np.all(q_next <= HI + tol)
        and np.all(np.abs(qdot) <= ARM.velocity_limit + tol)
        and np.all(np.abs(CYL.valve_flows(q, qdot)) <= CYL.supply.valve_no_load_flow * (1 + 1e-7))
        and CYL.pump_flow(q, qdot) <= CYL.supply.pump_flow * (1 + 1e-7)
    )


def limit_rows(resolver, q, dt=DT):
    """All limits of a resolver as one ``G x <= h`` (boxes included), from the public API."""
    parts = [lim.rows(q, dt) for lim in resolver.limits]  # batches of one configuration
    G = np.vstack([c.G[0] for c in parts])
    h = np.concatenate([c.h[0] for c in parts])
    keep = np.isfinite(h)
    return G[keep], h[keep]


def feasible_cases(n_cases, seed):
    """Random states inside the box and small task velocities that the limits allow."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n_cases:
        q = rng.uniform(LO + 0.02 * (HI - LO), HI - 0.02 * (HI - LO))
        xdot = rng.normal(size=2) * 0.03
        out.append((q, xdot))
    return out


@pytest.mark.parametrize("method", EXACT_METHODS)
def test_the_issue_example_is_met_exactly(method):
    res = resolve(method, ARM, ARM.middle, [0.1, 0.0], DT)
    assert res.status is Status.MET
    assert res.task_residual < 1e-12


@pytest.mark.parametrize("method", EXACT_METHODS)
@pytest.mark.parametrize("backend", available_backends())
def test_feasible_tasks_are_met_to_solver_precision(method, backend):
    r = make_resolver(method, ARM, backend=backend)
    met = 0
    for q, xdot in feasible_cases(12 if backend == "exact" else 5, seed=4):
        res = r.step(q, xdot, DT)
        G, h = limit_rows(r, q)
        # the task can be met inside the limits: a feasible point of J x = xdot exists
        probe = minimize(
            lambda x: 0.0,
            np.zeros(3),
            constraints=[
                {"type": "eq", "fun": lambda x, q=q, xdot=xdot: ARM.jacobian(q) @ x - xdot},
                {"type": "ineq", "fun": lambda x, G=G, h=h: h - G @ x},
            ],
            method="SLSQP",
        )
        if not probe.success:
            continue
        met += 1
        assert res.status in (Status.MET, Status.LIMITED), (q, xdot, res)
        assert res.task_residual < 1e-9
        assert inside(q, res.qdot)
    assert met >= 3


def test_qp_pinv_is_the_weighted_pseudo_inverse_exactly():
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = rng.uniform(LO + 0.1 * (HI - LO), HI - 0.1 * (HI - LO))
        xdot = rng.normal(size=2) * 0.02
        res = resolve("qp-pinv", ARM, q, xdot, DT)
        if res.status is not Status.MET:
            continue
        S = ARM.velocity_limit  # W = diag(1 / v^2), S = W^(-1/2)
        expected = S * (np.linalg.pinv(ARM.jacobian(q) * S) @ xdot)
        np.testing.assert_allclose(res.qdot, expected, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("method", EXACT_METHODS)
def test_compiled_step_equals_the_interpreted_one(method):
    # The same source, run compiled (the default) and interpreted with the exact solver.
    from redundancy.resolvers import kernels

    r = make_resolver(method, ARM)
    ref = make_resolver(method, ARM)
    assert r._kernel is kernels.step_compiled
    ref._kernel = kernels.step  # the interpreted driver
    rng = np.random.default_rng(9)
    for _ in range(300):
        q = rng.uniform(LO, HI)
        xdot = rng.normal(size=2) * rng.choice([0.01, 0.1, 1.0, 10.0])
        if rng.uniform() < 0.3:  # a share on the box faces, where limits are active
            k = rng.integers(3)
            q[k] = LO[k] if rng.uniform() < 0.5 else HI[k]
        a, b = r.step(q, xdot, DT), ref.step(q, xdot, DT)
        assert a.status is b.status
        assert [(x.name, x.index) for x in a.active_limits] == [
            (x.name, x.index) for x in b.active_limits
        ]
        np.testing.assert_allclose(a.qdot, b.qdot, rtol=0, atol=1e-15)
        assert a.task_residual == pytest.approx(b.task_residual, abs=1e-15)


@pytest.mark.parametrize("method", EXACT_METHODS)
def test_batch_equals_single(method):
    rng = np.random.default_rng(12)
    Q = rng.uniform(LO - 0.01, HI + 0.01, size=(400, 3))
    X = rng.normal(size=(400, 2)) * rng.choice([0.02, 0.3, 30.0], size=(400, 1))
    qdot, status = rd.resolvers.resolve_batch(method, ARM, Q, X, DT)
    r = make_resolver(method, ARM)
    ref = []
    for q, x in zip(Q, X, strict=True):
        r.reset()  # the batch solves every problem from a cold start
        ref.append(r.step(q, x, DT))
    np.testing.assert_allclose(qdot, np.array([s.qdot for s in ref]), rtol=0, atol=1e-12)
    assert list(status) == [s.status for s in ref]


def least_error_reference(resolver, q, xdot):
    """The least task error inside the limits, by SLSQP from two starting points."""
    J = ARM.jacobian(q)
    G, h = limit_rows(resolver, q)
    ineq = {"type": "ineq", "fun": lambda x: h - G @ x, "jac": lambda x: -G}
    best = None
    for x0 in (np.zeros(3), np.full(3, 0.01)):
        r1 = minimize(
            lambda x: float(np.sum((J @ x - xdot) ** 2)),
            x0,
            jac=lambda x: 2 * J.T @ (J @ x - xdot),
            constraints=[ineq],
            method="SLSQP",
            options={"ftol": 1e-15, "maxiter": 500},
        )
        if best is None or r1.fun < best.fun:
            best = r1
    return np.sqrt(best.fun), best.x


def infeasible_cases(n_cases, seed):
    rng = np.random.default_rng(seed)
    cases = []
    while len(cases) < n_cases:
        q = rng.uniform(LO, HI)
        angle = rng.uniform(-np.pi, np.pi)
        xdot = rng.choice([0.5, 2.0, 20.0]) * np.array([np.cos(angle), np.sin(angle)])
        cases.append((q, xdot))
    return cases


@pytest.mark.parametrize("method", EXACT_METHODS)
def test_infeasible_task_gets_the_least_error_inside_the_limits(method):
    r = make_resolver(method, ARM)
    relaxed = 0
    for q, xdot in infeasible_cases(25, seed=5):
        res = r.step(q, xdot, DT)
        if res.status is not Status.TASK_RELAXED:
            continue
        relaxed += 1
        assert inside(q, res.qdot)
        error, _ = least_error_reference(r, q, xdot)
        # never worse than the reference, and the reference cannot do better
        assert res.task_residual <= error + 1e-7 * (1 + error), (q, xdot)
        assert res.task_residual >= error - 1e-6 * (1 + error), (q, xdot)
    assert relaxed >= 15


def test_relaxed_qp_pinv_is_minimum_norm_among_least_error_velocities():
    """Fine scan of the null-space line through the least-error answer: none is shorter."""
    r = make_resolver("qp-pinv", ARM)
    checked = 0
    for q, xdot in infeasible_cases(20, seed=8):
        res = r.step(q, xdot, DT)
        if res.status is not Status.TASK_RELAXED:
            continue
        J = ARM.jacobian(q)
        n = np.linalg.svd(J)[2][-1]
        G, h = limit_rows(r, q)
        s = np.linspace(-2.0, 2.0, 40001)
        X = res.qdot[None, :] + s[:, None] * n[None, :]
        ok = np.all(X @ G.T <= h + TOLERANCES.feasibility * (1 + np.abs(h)), axis=1)
        norms = np.einsum("bi,i,bi->b", X[ok], W, X[ok])
        own = float(res.qdot @ (W * res.qdot))
        assert own <= norms.min() + 1e-9 * (1 + own)
        checked += 1
    assert checked >= 10


def test_general_path_on_a_four_joint_task_matches_scipy():
    """A 1 x 4 task (n - m = 3): the equality path and the least-error path, all backends."""
    J = np.array([[1.0, 0.5, -0.3, 0.2]])
    lower, upper = -np.ones(4), np.ones(4)
    vmax = np.array([0.5, 0.4, 0.3, 0.2])
    q = np.array([0.9, 0.0, -0.5, 0.3])
    for backend in available_backends():
        r = make_resolver(
            "qp-pinv", J, backend=backend, lower=lower, upper=upper, velocity_limit=vmax
        )
        feasible = r.step(q, np.array([0.3]), DT)
        assert feasible.status in (Status.MET, Status.LIMITED), backend
        assert feasible.task_residual < 1e-8, backend
        Wj = 1.0 / vmax**2
        G, h = limit_rows(r, q)
        ref = minimize(
            lambda x, Wj=Wj: float(x @ (Wj * x)),
            np.zeros(4),
            constraints=[
                {"type": "eq", "fun": lambda x: J @ x - 0.3},
                {"type": "ineq", "fun": lambda x, G=G, h=h: h - G @ x},
            ],
            method="SLSQP",
            options={"ftol": 1e-14},
        )
        np.testing.assert_allclose(feasible.qdot, ref.x, atol=1e-5)
        relaxed = r.step(q, np.array([5.0]), DT)
        assert relaxed.status is Status.TASK_RELAXED
        # the best a limit-respecting velocity can do: every joint at its bound toward the task
        hi_x = np.minimum(vmax, (upper - q) / DT)
        lo_x = np.maximum(-vmax, (lower - q) / DT)
        best = float(np.sum(np.where(J[0] > 0, J[0] * hi_x, J[0] * lo_x)))
        assert relaxed.task_residual == pytest.approx(5.0 - best, abs=1e-6), backend


def test_singular_task_is_relaxed_not_nan():
    J = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]])  # rank 1: only x1 moves the task
    res = resolve("qp-pinv", J, np.zeros(3), np.array([0.1, 0.0]), DT, velocity_limit=np.ones(3))
    assert res.status is Status.TASK_RELAXED
    # least squares of [1, 2] x0 = [0.1, 0]: x0 = 0.02, and x1 = x2 = 0 (minimum norm)
    np.testing.assert_allclose(res.qdot, [0.02, 0.0, 0.0], atol=1e-9)


def test_qp_dls_met_means_the_unconstrained_dls_solution():
    """qp-dls status definition: MET = no limit active, qdot = eq. 3.33 (weighted), residual
    within task_tolerance; LIMITED = a limit active, residual still within it."""
    r = make_resolver("qp-dls", ARM)
    lam = r.options["damping"]
    q = ARM.middle
    xdot = np.array([0.1, 0.0])
    res = r.step(q, xdot, DT)
    J = ARM.jacobian(q)
    Winv = ARM.velocity_limit**2
    expected = Winv * (J.T @ np.linalg.solve(J @ (Winv[:, None] * J.T) + lam**2 * np.eye(2), xdot))
    assert res.status is Status.MET and res.active_limits == ()
    np.testing.assert_allclose(res.qdot, expected, rtol=1e-10, atol=1e-14)
    assert 0.0 < res.task_residual <= r.task_tolerance * np.linalg.norm(xdot)  # damping error
    # the same task at a joint limit: the limit is active, the redundancy keeps the task
    q_lim = np.array([HI[0], -1.5, 0.2])
    lim = r.step(q_lim, np.array([-0.05, 0.0]), DT)
    assert lim.active_limits and lim.status is Status.LIMITED
    assert lim.task_residual <= r.task_tolerance * 0.05
    # a task the limits cannot follow is relaxed
    far = r.step(q, np.array([50.0, 0.0]), DT)
    assert far.status is Status.TASK_RELAXED


@pytest.mark.parametrize("method", EXACT_METHODS)
def test_limited_when_a_limit_is_active_but_the_task_is_met(method):
    q = np.array([HI[0], -1.5, 0.2])  # theta1 at its upper limit
    res = resolve(method, ARM, q, np.array([-0.05, 0.0]), DT)
    assert res.status is Status.LIMITED
    assert res.task_residual < 1e-12
    assert any(a.name == "joint_position" and a.index == 0 for a in res.active_limits)


def test_active_limits_are_the_ones_an_independent_solver_finds_active():
    """The step's named active limits against daqp's duals on the same QP (``build``).

    Random problems over the whole joint range, |xdot| ~ 0.3 m/s (many with active rows).
    qp-dls's built QP is its whole step, so the duals of a second solver name the active
    limits independently of the step's own naming: every limit daqp finds clearly active is
    reported, nothing reported is inactive there, and the margins are ``h - g^T qdot``.
    """
    qpsolvers = pytest.importorskip("qpsolvers")
    if "daqp" not in qpsolvers.available_solvers:
        pytest.skip("daqp not installed")
    r = make_resolver("qp-dls", ARM)
    rng = np.random.default_rng(7)
    rows_seen = 0
    for _ in range(300):
        q = LO + rng.uniform(size=3) * (HI - LO)
        xdot = rng.normal(size=2) * 0.3
        r.reset()
        res = r.step(q, xdot, DT)
        built = r.build(q, xdot, DT)
        qp = built.qp
        finite = np.isfinite(qp.h)
        problem = qpsolvers.Problem(
            qp.H, qp.f, qp.G[finite], qp.h[finite], lb=qp.lb, ub=qp.ub
        )
        sol = qpsolvers.solve_problem(problem, solver="daqp", primal_tol=1e-12)
        assert sol.found
        np.testing.assert_allclose(res.qdot, sol.x, atol=1e-7)
        z = np.zeros(qp.h.shape[0])
        z[finite] = sol.z
        clear, weak = 1e-6, TOLERANCES.dual
        reference = {(built.upper_owner[i], i) for i in range(3) if sol.z_box[i] > clear}
        reference |= {(built.lower_owner[i], i) for i in range(3) if sol.z_box[i] < -clear}
        reference |= {(built.row_owner[j], built.row_index[j]) for j in np.flatnonzero(z > clear)}
        possible = {(built.upper_owner[i], i) for i in range(3) if sol.z_box[i] > weak / 10}
        possible |= {(built.lower_owner[i], i) for i in range(3) if sol.z_box[i] < -weak / 10}
        possible |= {
            (built.row_owner[j], built.row_index[j]) for j in np.flatnonzero(z > weak / 10)
        }
        named = {(a.name, a.index) for a in res.active_limits}
        assert reference - {("", i) for i in range(3)} <= named <= possible, (q, xdot)
        allowed = (Status.LIMITED if named else Status.MET, Status.TASK_RELAXED)
        assert res.status in allowed
        for a in res.active_limits:
            if a.name in built.row_owner:
                j = next(
                    j for j in range(len(built.row_owner))
                    if built.row_owner[j] == a.name and built.row_index[j] == a.index
                )
                assert a.margin == pytest.approx(qp.h[j] - qp.G[j] @ res.qdot, abs=1e-12)
                rows_seen += 1
            else:
                assert abs(a.margin) < 1e-9
    assert rows_seen > 0  # the workload exercises row limits, not only bounds



_FLOOR_SCRIPT = """
import numpy as np
import redundancy as rd
import redundancy.resolvers.lexicographic as lexicographic
from redundancy.resolvers import resolve
calls = []
solve = lexicographic.qp_solve
def counted(*args):
    calls.append(1)
    return solve(*args)
lexicographic.qp_solve = counted
q = np.array([1.6967957180353606, -1.8325765090621546, 0.17985820269731906])
xdot = np.array([-0.7524267885139159, -0.10776040738300297])
arm = rd.thesis_arm()
new = resolve("qp-pinv", arm, q, xdot, 0.01)
print(len(calls), new.status.name, *new.qdot.tolist())
calls.clear()
lexicographic.PROX_FLOOR = 0.0
old = resolve("qp-pinv", arm, q, xdot, 0.01)
print(len(calls), old.status.name, *old.qdot.tolist())
"""


def test_level_one_ends_at_the_round_off_floor():
    """Level 1's proximal iterations stop when ``J x`` only drifts by round-off.

    At this configuration (found on the hard workload) the move of ``J x`` per iteration
    settles at about 2.4e-13, above the convergence threshold 1e-13 (1 + |xdot|): without the
    floor rule (``PROX_FLOOR = 0``) the step runs all 50 iterations (52 solves) for a change of
    round-off size. The solves are counted with the same source interpreted
    (``NUMBA_DISABLE_JIT=1``, in a subprocess), where the solver call can be wrapped.
    """
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    run = subprocess.run(
        [sys.executable, "-c", _FLOOR_SCRIPT], env=env, capture_output=True, text=True,
        check=True, timeout=120,
    )
    new, old = (line.split() for line in run.stdout.strip().splitlines())
    assert new[1] == old[1] == "TASK_RELAXED"
    assert int(new[0]) <= 8 < 50 < int(old[0])
    np.testing.assert_allclose(
        np.array(new[2:], dtype=float), np.array(old[2:], dtype=float), atol=1e-10
    )
    q = np.array([1.6967957180353606, -1.8325765090621546, 0.17985820269731906])
    xdot = np.array([-0.7524267885139159, -0.10776040738300297])
    compiled = resolve("qp-pinv", ARM, q, xdot, DT)
    np.testing.assert_allclose(compiled.qdot, np.array(new[2:], dtype=float), atol=1e-12)
