"""Tests of redundancy.backends: every installed backend on shared canonical QPs."""

from __future__ import annotations

import numpy as np
import pytest

from redundancy.backends import available_backends, make_backend
from redundancy.backends.exact import solve_batch, solve_qp, solve_small
from redundancy.errors import UnknownChoiceError

BACKENDS = available_backends()
INF = np.inf


def _box(n=3, lo=-INF, hi=INF):
    return np.full(n, lo), np.full(n, hi)


# (name, H, f, G, h, lb, ub, expected x): hand-worked optima.
CANONICAL = [
    # unconstrained: x = -H^-1 f
    (
        "free",
        np.diag([1.0, 2.0, 4.0]),
        np.array([-1.0, -2.0, -4.0]),
        np.zeros((0, 3)),
        np.zeros(0),
        *_box(),
        [1.0, 1.0, 1.0],
    ),
    # bounds clip the separable problem
    (
        "bounds",
        np.eye(3),
        -np.ones(3),
        np.zeros((0, 3)),
        np.zeros(0),
        *_box(hi=0.5),
        [0.5, 0.5, 0.5],
    ),
    # one coupling row: sum x <= 1 with x* = 1 each -> x = 1/3 each (by symmetry, KKT)
    (
        "sum-row",
        np.eye(3),
        -np.ones(3),
        np.ones((1, 3)),
        np.array([1.0]),
        *_box(),
        [1 / 3, 1 / 3, 1 / 3],
    ),
    # row plus bound: x0 <= 0.1 active, then x1 + x2 <= 0.9 -> 0.45 each
    (
        "row-and-bound",
        np.eye(3),
        -np.ones(3),
        np.array([[0.0, 1.0, 1.0]]),
        np.array([0.9]),
        np.array([-INF, -INF, -INF]),
        np.array([0.1, INF, INF]),
        [0.1, 0.45, 0.45],
    ),
    # degenerate: the same row twice and a dominated one
    (
        "degenerate",
        np.eye(3),
        -np.ones(3),
        np.array([[1.0, 1.0, 1.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]),
        np.array([1.0, 1.0, 2.0]),
        *_box(),
        [1 / 3, 1 / 3, 1 / 3],
    ),
]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("problem", CANONICAL, ids=[p[0] for p in CANONICAL])
def test_canonical_optimum(backend, problem):
    name, H, f, G, h, lb, ub, expected = problem
    if name == "degenerate" and backend in ("proxsuite", "qpsolvers:proxqp"):
        pytest.xfail(
            "ProxQP 0.8 reports SOLVED at x = 0.3313 on duplicated rows (a solver limitation)"
        )
    result = make_backend(backend).solve(H, f, G, h, lb, ub)
    assert result.found
    np.testing.assert_allclose(result.x, expected, atol=1e-6)


@pytest.mark.parametrize("backend", BACKENDS)
def test_infeasible_gives_safe_zero(backend):
    G = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    h = np.array([-1.0, -1.0])  # x0 <= -1 and x0 >= 1
    result = make_backend(backend).solve(np.eye(3), np.zeros(3), G, h, *_box())
    assert not result.found
    np.testing.assert_array_equal(result.x, np.zeros(3))


def _random_problem(rng, m=12):
    A = rng.normal(size=(3, 3))
    H = A @ A.T + 0.1 * np.eye(3)
    f = rng.normal(size=3) * 3
    G = rng.normal(size=(m, 3))
    h = rng.uniform(0.1, 1.0, size=m)
    return H, f, G, h


@pytest.mark.parametrize("backend", [b for b in BACKENDS if b != "exact"])
def test_backends_agree_with_exact(backend):
    rng = np.random.default_rng(7)
    solver = make_backend(backend)  # reused: exercises the warm start
    exact = make_backend("exact")
    lb, ub = np.full(3, -0.6), np.full(3, 0.6)
    for _ in range(15):
        H, f, G, h = _random_problem(rng)
        ref = exact.solve(H, f, G, h, lb, ub)
        got = solver.solve(H, f, G, h, lb, ub)
        assert ref.found and got.found
        np.testing.assert_allclose(got.x, ref.x, atol=1e-5)


def test_exact_kkt_on_random_problems():
    rng = np.random.default_rng(8)
    for _ in range(200):
        H, f, G, h = _random_problem(rng)
        Hinv = np.linalg.inv(H)
        res = solve_qp(Hinv, -Hinv @ f, G, h)
        assert res.found
        x = res.x
        assert np.all(G @ x <= h + 1e-9)
        # KKT: multipliers from the active rows must be >= 0 and give stationarity
        active = np.flatnonzero(G @ x >= h - 1e-9)
        grad = H @ x + f
        if active.size:
            lam = np.linalg.lstsq(G[active].T, -grad, rcond=None)[0]
            assert np.all(lam >= -1e-7)
            np.testing.assert_allclose(G[active].T @ lam, -grad, atol=1e-7)
        else:
            np.testing.assert_allclose(grad, 0.0, atol=1e-9)


def test_scalar_and_batch_forms_match():
    rng = np.random.default_rng(9)
    Hinv, X0, Gs, hs, ref = [], [], [], [], []
    for _ in range(100):
        H, f, G, h = _random_problem(rng)
        Hi = np.linalg.inv(H)
        x0 = -Hi @ f
        ref.append(solve_qp(Hi, x0, G, h).x)
        x, found, _ = solve_small(Hi.tolist(), x0.tolist(), G.tolist(), h.tolist())
        assert found
        np.testing.assert_allclose(x, ref[-1], atol=1e-9)
        Hinv.append(Hi), X0.append(x0), Gs.append(G), hs.append(h)
    xb, found = solve_batch(np.array(Hinv), np.array(X0), np.array(Gs), np.array(hs))
    assert found.all()
    np.testing.assert_allclose(xb, np.array(ref), atol=1e-8)


def test_unknown_backend_lists_installed_and_how_to_add():
    with pytest.raises(UnknownChoiceError) as info:
        make_backend("qpsolvers:nonexistent")
    text = str(info.value)
    assert "exact" in text and "pip install" in text
    assert set(info.value.choices) == set(BACKENDS)


def test_registry_contents():
    assert BACKENDS[0] == "exact"
    for name in ("daqp", "proxsuite", "casadi"):
        assert name in BACKENDS  # installed in this environment
    assert any(b.startswith("qpsolvers:") for b in BACKENDS)
