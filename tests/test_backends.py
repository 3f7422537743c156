"""Tests of redundancy.backends: every installed workspace on shared canonical QPs, the exact
solver against KKT conditions and DAQP, warm starts, bounds on each solve, repair, quietness."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

from redundancy.backends import (
    TOLERANCES,
    QPProblem,
    QPStatus,
    SolveLimits,
    Workspace,
    available_backends,
    make_workspace,
)
from redundancy.backends.active_set import active_constraints, scratch_size, solve_dense
from redundancy.errors import InvalidInputError, UnknownChoiceError

BACKENDS = available_backends()
WARM = [b for b in BACKENDS if make_workspace(b).warm_starts]
GENEROUS = SolveLimits(time_budget=10.0)  # no test but the budget's own depends on the clock
INF = np.inf


def _box(n=3, lo=-INF, hi=INF):
    return np.full(n, lo), np.full(n, hi)


# (name, H, f, G, h, lb, ub, expected x): hand-worked optima.
CANONICAL = [
    ("free", np.diag([1.0, 2.0, 4.0]), np.array([-1.0, -2.0, -4.0]), np.zeros((0, 3)),
     np.zeros(0), *_box(), [1.0, 1.0, 1.0]),  # x = -H^-1 f
    ("bounds", np.eye(3), -np.ones(3), np.zeros((0, 3)), np.zeros(0), *_box(hi=0.5),
     [0.5, 0.5, 0.5]),  # the separable problem clipped
    ("sum-row", np.eye(3), -np.ones(3), np.ones((1, 3)), np.array([1.0]), *_box(),
     [1 / 3, 1 / 3, 1 / 3]),  # sum x <= 1 with x* = 1 each: 1/3 each (symmetry, KKT)
    ("row-and-bound", np.eye(3), -np.ones(3), np.array([[0.0, 1.0, 1.0]]), np.array([0.9]),
     np.full(3, -INF), np.array([0.1, INF, INF]), [0.1, 0.45, 0.45]),
    ("degenerate", np.eye(3), -np.ones(3), np.ones((3, 3)), np.array([1.0, 1.0, 2.0]), *_box(),
     [1 / 3, 1 / 3, 1 / 3]),  # the same row twice and a dominated one
]


def _random_problem(rng, n=3, k=8, me=0, pull=1.0):
    """A random feasible QP (``x = 0`` is feasible) whose unconstrained minimum is pulled
    ``pull`` out, so that limits become active."""
    R = rng.normal(size=(n, n))
    H = R @ R.T + 0.1 * np.eye(n)
    return QPProblem(
        H, pull * rng.normal(size=n), rng.normal(size=(k, n)), np.abs(rng.normal(size=k)) + 0.1,
        rng.normal(size=(me, n)), np.zeros(me),
        -rng.uniform(0.1, 2.0, n), rng.uniform(0.1, 2.0, n),
    )


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("problem", CANONICAL, ids=[p[0] for p in CANONICAL])
def test_canonical_optimum(backend, problem):
    _, H, f, G, h, lb, ub, expected = problem
    solution = make_workspace(backend, GENEROUS).solve_problem(QPProblem(H, f, G, h, lb=lb, ub=ub))
    assert solution.status is QPStatus.SOLVED, solution.message
    np.testing.assert_allclose(solution.x, expected, atol=1e-6)


@pytest.mark.parametrize("backend", BACKENDS)
def test_infeasible_gives_a_status_and_safe_zero(backend):
    # x0 >= 1 and x0 <= 0: no point.
    problem = QPProblem(np.eye(2), np.zeros(2), np.array([[1.0, 0.0]]), np.array([0.0]),
                        lb=np.array([1.0, -INF]), ub=np.full(2, INF))
    solution = make_workspace(backend, GENEROUS).solve_problem(problem)
    assert not solution.found
    assert solution.status is not QPStatus.SOLVED
    np.testing.assert_array_equal(solution.x, 0.0)


@pytest.mark.parametrize("backend", [b for b in BACKENDS if b != "exact"])
def test_backends_agree_with_exact_and_return_feasible_points(backend):
    rng = np.random.default_rng(1)
    ws, exact = make_workspace(backend, GENEROUS), make_workspace("exact", GENEROUS)
    for trial in range(40):
        problem = _random_problem(rng, me=trial % 2)
        a, b = exact.solve_problem(problem), ws.solve_problem(problem)
        assert a.found == b.found, (trial, b.message)
        if a.found:
            np.testing.assert_allclose(b.x, a.x, atol=1e-5)
            assert problem.violation(b.x) <= TOLERANCES.verify  # verified, repaired if needed


def _poisoned_scratch(n: int, me: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Scratch of exactly :func:`scratch_size`, full of NaN and garbage: nothing may read it
    before writing it."""
    floats, ints = scratch_size(n, me, k)
    return np.full(floats, np.nan), np.full(ints, -(2**40), dtype=np.int64)


def test_the_exact_solver_fits_in_its_scratch_and_reads_none_of_it_unwritten():
    """Interpreted (numpy checks every index) on scratch of exactly the documented size and
    full of NaN, the solver gives the compiled solver's answer."""
    rng = np.random.default_rng(3)
    for _ in range(40):
        n, k, me = rng.integers(1, 5), rng.integers(0, 7), rng.integers(0, 2)
        me = min(me, n - 1)
        p = _random_problem(rng, n, k, me)
        answers = []
        for solve in (solve_dense, solve_dense.py_func):
            x, z_box, z, y = np.zeros(n), np.zeros(n), np.zeros(k), np.zeros(me)
            code, iterations = solve(p.H, p.f, p.lb, p.ub, p.G, p.h, p.A, p.b,
                                     np.zeros(0, np.int64), 100, x, z_box, z, y,
                                     *_poisoned_scratch(n, me, k))
            answers.append((code, iterations, x, z_box, z, y))
        (c1, i1, *a1), (c2, i2, *a2) = answers
        assert (c1, i1) == (c2, i2)
        for u, v in zip(a1, a2, strict=True):
            np.testing.assert_allclose(u, v, rtol=1e-12, atol=1e-12)
            assert np.all(np.isfinite(u))


def test_exact_solver_meets_kkt_and_matches_daqp_multipliers():
    daqp = pytest.importorskip("daqp")
    rng = np.random.default_rng(0)
    checked = 0
    for trial in range(400):
        n, k, me = rng.integers(1, 7), rng.integers(0, 10), rng.integers(0, 3)
        me = min(me, n - 1)
        p = _random_problem(rng, n, k, me)
        x, z_box, z, y = np.zeros(n), np.zeros(n), np.zeros(k), np.zeros(me)
        work, iwork = _poisoned_scratch(n, me, k)
        code, _ = solve_dense(p.H, p.f, p.lb, p.ub, p.G, p.h, p.A, p.b, np.zeros(0, np.int64),
                              100, x, z_box, z, y, work, iwork)
        sense = np.zeros(n + k + me, np.int32)
        sense[n + k:] = 5
        xd, _, flag, info = daqp.solve(p.H, p.f, np.vstack([p.G, p.A]),
                                       np.concatenate([p.ub, p.h, p.b]),
                                       np.concatenate([p.lb, np.full(k, -1e30), p.b]), sense,
                                       primal_tol=1e-12)
        assert (code == 0) == (flag == 1), trial
        if code:
            continue
        checked += 1
        # stationarity H x + f + z_box + G^T z + A^T y = 0 (z_box > 0 upper, < 0 lower)
        residual = p.H @ x + p.f + z_box + p.G.T @ z + p.A.T @ y
        assert np.max(np.abs(residual)) < 1e-9
        assert np.all(z >= 0) and p.violation(x) < 1e-9
        np.testing.assert_allclose(x, xd, atol=1e-7)
        np.testing.assert_allclose(z_box, info["lam"][:n], atol=1e-6)
    assert checked > 200


def test_exact_solver_interpreted_equals_compiled():
    code = (
        "import numpy as np\n"
        "from redundancy.backends import QPProblem, SolveLimits, make_workspace\n"
        "rng = np.random.default_rng(4)\n"
        "out = []\n"
        "for _ in range(30):\n"
        "    R = rng.normal(size=(3, 3)); H = R @ R.T + 0.1 * np.eye(3)\n"
        "    p = QPProblem(H, rng.normal(size=3), rng.normal(size=(6, 3)), rng.normal(size=6),\n"
        "                  lb=-np.ones(3), ub=np.ones(3))\n"
        "    ws = make_workspace('exact', SolveLimits(time_budget=60.0))\n"
        "    out.append(ws.solve_problem(p).x.tolist())\n"
        "print(repr(out))\n"
    )
    runs = [
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                       env={**__import__("os").environ, "NUMBA_DISABLE_JIT": flag}).stdout
        for flag in ("0", "1")
    ]
    assert runs[0] == runs[1]  # one source: bit-identical interpreted and compiled


@pytest.mark.parametrize("backend", WARM)
def test_a_warm_resolve_of_the_same_problem_takes_at_most_one_iteration(backend):
    rng = np.random.default_rng(3)
    ws = make_workspace(backend, GENEROUS)
    with_active = 0
    for trial in range(12):
        problem = _random_problem(rng, me=trial % 2, pull=5.0)
        first = ws.solve_problem(problem)
        if not first.found:
            continue
        again = ws.solve_problem(problem)
        assert again.found
        assert again.iterations <= 1, (backend, trial, first.iterations, again.iterations)
        with_active += int(first.iterations > 1)
    assert with_active >= 3  # the problems do exercise the active set


@pytest.mark.parametrize("backend", [b for b in WARM if b == "daqp"])
def test_a_warm_start_follows_its_rows_by_key_when_rows_come_and_go(backend):
    rng = np.random.default_rng(11)
    carried, cold = [], []
    for _ in range(12):
        full = _random_problem(rng, n=4, k=10, pull=5.0)
        reference = make_workspace("exact", GENEROUS).solve_problem(full)
        if not reference.found or reference.iterations < 2:
            continue
        keys = np.arange(10) * 3 + 7
        slack = full.h - full.G @ reference.x
        keep = (slack < 1e-6) | (np.arange(10) % 2 == 0)  # every active row, some others
        for named, out in ((True, carried), (False, cold)):
            ws = make_workspace(backend, GENEROUS)
            first = ws.solve_problem(QPProblem(**{**vars(full), "row_keys": keys}))
            fewer = QPProblem(full.H, full.f, full.G[keep], full.h[keep], lb=full.lb, ub=full.ub,
                              row_keys=keys[keep] if named else None)
            again = ws.solve_problem(fewer)
            assert first.found and again.found
            np.testing.assert_allclose(again.x, reference.x, atol=1e-8)
            out.append(again.iterations)
    assert len(carried) >= 4
    assert max(carried) <= 1  # the rows it kept kept their place in the active set
    assert max(cold) > 1  # without keys the changed problem starts cold


@pytest.mark.parametrize("backend", [b for b in WARM if b == "daqp"])
def test_a_warm_start_follows_its_rows_by_key_when_as_many_other_rows_are_kept(backend):
    rng = np.random.default_rng(12)
    tried = 0
    for _ in range(40):
        full = _random_problem(rng, n=4, k=12, pull=5.0)
        reference = make_workspace("exact", GENEROUS).solve_problem(full)
        if not reference.found or reference.iterations < 2:
            continue
        active = np.flatnonzero(full.h - full.G @ reference.x < 1e-6)
        idle = np.setdiff1d(np.arange(12), active)
        if active.size == 0 or idle.size < 4 or active.min() < idle.min():
            continue
        half = idle.size // 2
        # The same number of rows each time, the active ones shifted in position: the idle
        # rows kept first are before them, those kept next after them.
        first = np.sort(np.concatenate([active, idle[:half]]))
        second = np.sort(np.concatenate([active, idle[-half:]]))
        ws = make_workspace(backend, GENEROUS)
        for rows in (first, second):
            again = ws.solve_problem(QPProblem(
                full.H, full.f, full.G[rows], full.h[rows], lb=full.lb, ub=full.ub,
                row_keys=rows,
            ))
            assert again.found
            np.testing.assert_allclose(again.x, reference.x, atol=1e-8)
        assert again.iterations <= 1  # the active rows found again by their keys
        tried += 1
    assert tried >= 3


@pytest.mark.parametrize(
    "keys", [np.array([0, 2, 1]), np.array([0, 1]), np.array([0.0, 1.0, 2.0])]
)
def test_row_keys_must_be_increasing_integers_one_per_row(keys):
    with pytest.raises(InvalidInputError, match="row_keys"):
        QPProblem(np.eye(2), np.zeros(2), np.eye(3, 2), np.ones(3), row_keys=keys)


def test_daqp_warm_start_marks_lower_bounds_lower():
    pytest.importorskip("daqp")
    ws = make_workspace("daqp", GENEROUS)
    # min 1/2 |x|^2 s.t. x >= 1: the lower bound is active at the solution
    problem = QPProblem(np.eye(1), np.zeros(1), lb=np.ones(1), ub=np.full(1, INF))
    assert ws.solve_problem(problem).z_box[0] < 0  # a lower bound's multiplier is negative
    assert ws._sense[0] == 3  # DAQP's ACTIVE | LOWER
    assert ws.solve_problem(problem).iterations <= 1


def test_active_constraints_are_the_positive_multipliers():
    active = active_constraints(np.array([0.5, 0.0, -0.2]), np.array([0.0, 1.0]))
    assert active.tolist() == [0, 3 + 2, 6 + 1]  # upper of x0, lower of x2, row 1


def test_every_solve_is_bounded_in_iterations():
    rng = np.random.default_rng(5)
    problem = _random_problem(rng, n=6, k=0, pull=20.0)  # box only: feasible, many active
    first = make_workspace("exact", GENEROUS).solve_problem(problem)
    assert first.found and first.iterations > 1
    capped = make_workspace("exact", SolveLimits(max_iter=1)).solve_problem(problem)
    assert capped.status is QPStatus.ITERATION_LIMIT
    np.testing.assert_array_equal(capped.x, 0.0)


class _Slow(Workspace):
    """A solver that takes longer than its budget."""

    name = "slow"

    def _setup(self, problem):
        pass

    def _solve(self):
        time.sleep(0.02)
        n = self._problem.n
        return np.zeros(n), QPStatus.SOLVED, 1, np.zeros(0), np.zeros(0), np.zeros(n)


def test_a_solve_over_its_time_budget_is_reported_and_not_used():
    ws = _Slow(SolveLimits(time_budget=0.005))
    solution = ws.solve_problem(QPProblem(np.eye(2), np.ones(2)))
    assert solution.status is QPStatus.TIME_LIMIT
    assert "budget" in solution.message


class _Sloppy(Workspace):
    """A solver whose answer leaves a bound and a row by a little."""

    name = "sloppy"

    def _setup(self, problem):
        pass

    def _solve(self):
        x = np.array([1.0 + 1e-6, 0.2])  # ub = 1: over by 1e-6; row x0 + x1 <= 1.1 too
        return x, QPStatus.SOLVED, 3, np.zeros(1), np.zeros(0), np.zeros(2)


def test_a_solution_outside_the_limits_is_repaired_exactly():
    problem = QPProblem(np.eye(2), -np.ones(2) * 2, np.array([[1.0, 1.0]]), np.array([1.1]),
                        lb=np.zeros(2), ub=np.ones(2))
    solution = _Sloppy().solve_problem(problem)
    assert solution.found
    assert problem.violation(solution.x) <= TOLERANCES.verify
    assert "re-solved exactly" in solution.message


def test_violation_counts_each_bound_and_row_even_beside_absent_ones():
    # Worked by hand: x1 is over its upper bound 1 by 0.5 (relative 0.5 / 2) while x0 has
    # no bounds; the second row is over 1 by 0.6 (relative 0.3) while the first is absent.
    problem = QPProblem(
        np.eye(2), np.zeros(2), np.array([[1.0, 0.0], [1.0, 1.0]]), np.array([INF, 1.0]),
        lb=np.array([-INF, 0.0]), ub=np.array([INF, 1.0]),
    )
    assert problem.violation(np.array([-0.6, 1.5])) == pytest.approx(0.25)  # row: 0.9 <= 1
    assert problem.violation(np.array([0.1, 0.9])) == 0.0
    assert problem.violation(np.array([0.7, 0.9])) == pytest.approx(0.3)
    # A point the sloppy solver would return beside an absent bound is repaired, not passed.
    _, worst, _ = problem.check(np.array([0.1, 1.0 + 1e-6]), np.zeros(2), np.zeros(0), np.zeros(2))
    assert worst > TOLERANCES.verify


def test_casadi_prints_nothing(capfd):
    if "casadi" not in BACKENDS:
        pytest.skip("casadi not installed")
    ws = make_workspace("casadi", GENEROUS)
    rng = np.random.default_rng(7)
    for _ in range(5):
        ws.solve_problem(_random_problem(rng))
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_bad_problems_raise_typed_errors():
    with pytest.raises(InvalidInputError, match="H"):
        QPProblem(np.eye(2), np.ones(3))
    with pytest.raises(InvalidInputError, match="f"):
        QPProblem(np.eye(2), np.array([np.nan, 0.0]))
    with pytest.raises(InvalidInputError, match="h"):
        QPProblem(np.eye(2), np.ones(2), np.ones((1, 2)), np.ones(2))
    with pytest.raises(InvalidInputError, match="max_iter"):
        SolveLimits(max_iter=0)
    with pytest.raises(InvalidInputError, match="time_budget"):
        SolveLimits(time_budget=-1.0)


def test_unknown_backend_lists_installed_and_how_to_add():
    with pytest.raises(UnknownChoiceError) as info:
        make_workspace("gurobi")
    assert "exact" in str(info.value)


def test_registry_contents():
    assert BACKENDS[0] == "exact"
    assert len(set(BACKENDS)) == len(BACKENDS)


def test_no_backend_prints_even_into_a_pipe():
    # OSQP prints "Polishing not needed ..." on some solves even with verbose=False; on a
    # closed-loop path with qp-dls it did, into the pipe, until osqp and qpsolvers were silenced.
    code = (
        "import numpy as np, redundancy as rd\n"
        "from redundancy.backends import available_backends\n"
        "from redundancy.resolvers import make_resolver\n"
        "arm = rd.thesis_arm()\n"
        "w = 2 * np.pi / 1.2\n"
        "t = np.arange(60) * 0.02\n"
        "path = np.c_[0.9 + 0.3 * np.cos(w * t), 1.2 + 0.3 * np.sin(w * t)]\n"
        "speed = np.gradient(path, 0.02, axis=0)\n"
        "for backend in available_backends():\n"
        "    for method in ('qp-pinv', 'qp-dls'):\n"
        "        r = make_resolver(method, arm, backend=backend)\n"
        "        q = arm.inverse(path[0], delta=0.2)\n"
        "        for p, v in zip(path, speed):\n"
        "            xdot = v + 5.0 * (p - arm.forward(q))\n"
        "            q = q + r.step(q, xdot, 0.02).qdot * 0.02\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert run.stdout == "" and run.stderr == ""
