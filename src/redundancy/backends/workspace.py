"""The one solver interface: a persistent, warm-started, bounded workspace per QP backend.

Every backend (the project's own exact active set, DAQP, ProxQP, OSQP, CasADi's conic
interface, any qpsolvers solver) is a :class:`Workspace`. The resolvers and the MPC both use it:

* :meth:`Workspace.setup` builds the solver's structures for a problem's dimensions;
* :meth:`Workspace.update` gives new data of the same dimensions (it sets up again when they
  changed), keeping the warm start;
* :meth:`Workspace.solve` solves and returns a :class:`~redundancy.backends.QPSolution`.

Around every solve the base class adds what the solvers do not all do:

* a bound: the iteration cap and time budget of :class:`~redundancy.backends.SolveLimits` go
  to the solver where it takes them, and the call is timed; an overrun is
  :attr:`~redundancy.backends.QPStatus.TIME_LIMIT`;
* verification and repair: a solution is checked against every bound, row and equality, and
  for the KKT conditions with the solver's multipliers; a violation beyond
  :attr:`~redundancy.backends.Tolerances.verify` is repaired by projecting onto the bounds, and
  if rows are still violated, or the point is not stationary (a solver reporting success at a
  wrong point, as ProxQP 0.8 does on duplicated rows), by re-solving with the exact solver, and
  if that fails, with the same solver from a cold start; what was done is in
  :attr:`~redundancy.backends.QPSolution.message`;
* no exceptions and no NaN: a solver error becomes ``FAILED`` with a zero solution.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Iterator

import numpy as np

from .._jit import njit
from .problem import TOLERANCES, QPProblem, QPSolution, QPStatus, SolveLimits

__all__ = ["RawSolution", "Workspace", "quiet_output"]

RawSolution = tuple[np.ndarray, QPStatus, int, np.ndarray, np.ndarray, np.ndarray]
"""What a backend's ``_solve`` returns: ``(x, status, iterations, z, y, z_box)``."""


class Workspace(ABC):
    """A QP solver with persistent state (module docstring).

    Args:
        limits: Iteration cap and time budget of each solve.

    Attributes:
        name: The backend's registry name.
        warm_starts: Whether a solve starts from the previous one.
    """

    name: str = "workspace"
    warm_starts: bool = True

    def __init__(self, limits: SolveLimits | None = None) -> None:
        self.limits = limits if limits is not None else SolveLimits()
        self._problem: QPProblem | None = None
        self._dims: tuple[int, int, int] | None = None
        self.last: QPSolution | None = None
        """The last solution (its ``message`` says why a solve failed)."""

    # ------------------------------------------------------------------ public interface
    @property
    def problem(self) -> QPProblem | None:
        """The problem of the last :meth:`setup` or :meth:`update` (None before the first)."""
        return self._problem

    def setup(self, problem: QPProblem) -> None:
        """Build the solver's structures for ``problem`` (forgets any warm start)."""
        self._problem = problem
        self._dims = _dims(problem)
        self.reset()
        with quiet_output(self.prints):
            self._setup(problem)

    def update(self, problem: QPProblem) -> None:
        """New data for the next solve; sets up again when the dimensions changed.

        When both problems name their rows (:attr:`~redundancy.backends.QPProblem.row_keys`)
        and the rows differ (in number or in which ones), a backend that can (:meth:`_carry`)
        keeps the warm start of the rows the two share; one that cannot sets up again.
        """
        dims = _dims(problem)
        old_keys = None if self._problem is None else self._problem.row_keys
        new_keys = problem.row_keys
        if (
            old_keys is not None
            and new_keys is not None
            and self._dims is not None
            and (self._dims[0], self._dims[2]) == (dims[0], dims[2])
        ):
            if not _same_keys(old_keys, new_keys):
                if not self._carry(old_keys, new_keys):
                    self.setup(problem)
                    return
                self._dims = dims
        elif self._dims != dims:
            self.setup(problem)
            return
        self._problem = problem
        self._update(problem)

    def solve(self, setup_time: float = 0.0) -> QPSolution:
        """Solve the current problem: bounded, verified and repaired (module docstring).

        Args:
            setup_time: What the set-up or update before it took [s], reported in the
                solution's :attr:`~QPSolution.setup_time`.
        """
        problem = self._problem
        if problem is None:
            raise RuntimeError(f"{self.name}: solve() before setup()")
        start = time.perf_counter()
        try:
            x, status, iterations, z, y, z_box = self._solve_quietly()
        except Exception as error:  # solvers raise their own types on bad data
            self.reset()
            return _failure(
                problem, QPStatus.FAILED, time.perf_counter() - start, repr(error), -1, setup_time
            )
        elapsed = time.perf_counter() - start
        if status is not QPStatus.SOLVED:
            self.reset()
            return _failure(
                problem, status, elapsed, f"{self.name}: {status.value}", iterations, setup_time
            )
        if elapsed > self.limits.time_budget:
            self.reset()
            return _failure(
                problem,
                QPStatus.TIME_LIMIT,
                elapsed,
                f"{self.name}: {elapsed * 1e3:.3g} ms, over the budget of "
                f"{self.limits.time_budget * 1e3:.3g} ms",
                iterations,
                setup_time,
            )
        x = np.array(x, dtype=float)
        z, y, z_box = _clean(z, y, z_box)
        finite, worst, stationary = problem.check(x, z, y, z_box)
        if not finite:
            self.reset()
            return _failure(
                problem, QPStatus.FAILED, elapsed, f"{self.name}: non-finite x", -1, setup_time
            )
        message = ""
        if worst > TOLERANCES.verify or not stationary:
            repaired, message, duals = self._repair(problem, x)
            if repaired is None:
                self.reset()
                return _failure(
                    problem, QPStatus.FAILED, elapsed, message, iterations, setup_time
                )
            x = repaired
            if duals is not None:
                z, y, z_box = duals
        return QPSolution(
            x, QPStatus.SOLVED, int(iterations), z, y, z_box, setup_time, elapsed, message
        )

    def solve_problem(self, problem: QPProblem) -> QPSolution:
        """:meth:`update` (or :meth:`setup`) with ``problem``, then :meth:`solve`."""
        start = time.perf_counter()
        try:
            self.update(problem)
        except Exception as error:
            self.reset()
            self.last = _failure(problem, QPStatus.FAILED, 0.0, repr(error))
            return self.last
        self.last = self.solve(time.perf_counter() - start)
        return self.last

    def reset(self) -> None:
        """Forget the warm start (the next solve starts cold)."""
        self._reset()

    # ------------------------------------------------------------------ backend hooks
    prints: bool = False
    """Whether the solver may write to stdout/stderr (the layer then silences it)."""

    @abstractmethod
    def _setup(self, problem: QPProblem) -> None:
        """Build the solver structures for these dimensions."""

    def _update(self, problem: QPProblem) -> None:
        """Take new data of the same dimensions (default: set up again)."""
        self._setup(problem)

    @abstractmethod
    def _solve(self) -> RawSolution:
        """Solve the current problem; may raise (the base class catches)."""

    def _solve_quietly(self) -> RawSolution:
        """:meth:`_solve`, with the solver's own output silenced when it :attr:`prints`."""
        with quiet_output(self.prints):
            return self._solve()

    def _reset(self) -> None:  # noqa: B027  (stateless backends keep it empty)
        """Forget the warm start."""

    def _carry(self, old: np.ndarray, new: np.ndarray) -> bool:
        """Map the warm start from rows keyed ``old`` to rows keyed ``new`` (both increasing).

        Called by :meth:`update` before it takes a problem whose rows differ from the last
        one's; the new problem's data then arrives through :meth:`_update`. Returns whether
        the backend did (the default: no, so :meth:`update` sets up afresh).
        """
        return False

    # ------------------------------------------------------------------ repair
    def _repair(
        self, problem: QPProblem, x: np.ndarray
    ) -> tuple[np.ndarray | None, str, tuple | None]:
        """Bring ``x`` inside the bounds or re-solve exactly (module docstring).

        Returns the repaired point, what was done, and new multipliers (``None``: keep).
        """
        before = problem.violation(x)
        if before > TOLERANCES.verify:
            clipped = np.minimum(np.maximum(x, problem.lb), problem.ub)
            if problem.violation(clipped) <= TOLERANCES.verify:
                return clipped, f"{self.name}: left a bound by {before:.2g}; projected", None
            why = f"left a limit by {before:.2g}"
        else:
            why = "reported an optimum that is not stationary"
        from .exact import ExactWorkspace

        solution = ExactWorkspace(self.limits).solve_problem(problem)
        if solution.found:
            duals = (solution.z, solution.y, solution.z_box)
            return solution.x, f"{self.name}: {why}; re-solved exactly", duals
        if self.warm_starts:
            cold = self._cold_verified(problem)
            if cold is not None:
                return cold[0], f"{self.name}: {why}; re-solved cold", cold[1]
        return None, f"{self.name}: {why}, and the exact and cold re-solves failed", None

    def _cold_verified(self, problem: QPProblem) -> tuple[np.ndarray, tuple] | None:
        """This backend's solve from a cold start, if it passes verification unrepaired.

        The last fallback of :meth:`_repair`: a warm start can end a solve at a point that
        leaves a limit by round-off, on a problem too ill-conditioned for the exact solver
        (an MPC horizon with the joints at their limits, Hessian condition ~5e8), which the
        same solver started cold solves inside the tolerances.
        """
        self.reset()
        try:
            x, status, _, z, y, z_box = self._solve_quietly()
        except Exception:
            return None
        if status is not QPStatus.SOLVED:
            return None
        x = np.array(x, dtype=float)
        duals = _clean(z, y, z_box)
        finite, worst, stationary = problem.check(x, *duals)
        if not finite or worst > TOLERANCES.verify or not stationary:
            return None
        return x, duals


def _dims(problem: QPProblem) -> tuple[int, int, int]:
    return problem.n, int(problem.h.shape[0]), int(problem.b.shape[0])


def _clean(
    z: np.ndarray, y: np.ndarray, z_box: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Multipliers as float vectors (copies), non-finite entries (placeholders) as zero."""
    return _finite_copies(
        np.asarray(z, dtype=float).reshape(-1),
        np.asarray(y, dtype=float).reshape(-1),
        np.asarray(z_box, dtype=float).reshape(-1),
    )


@njit
def _finite_copies(
    a: np.ndarray, b: np.ndarray, c: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Copies of ``a``, ``b``, ``c`` with their non-finite entries set to zero."""
    out = (a.copy(), b.copy(), c.copy())
    for v in out:
        for i in range(v.shape[0]):
            if not math.isfinite(v[i]):
                v[i] = 0.0
    return out


@njit
def _same_keys(old: np.ndarray, new: np.ndarray) -> bool:
    """Whether two row-key vectors are equal."""
    if old.shape[0] != new.shape[0]:
        return False
    for i in range(old.shape[0]):
        if old[i] != new[i]:
            return False
    return True


def _failure(
    problem: QPProblem,
    status: QPStatus,
    elapsed: float,
    message: str,
    iterations: int = -1,
    setup_time: float = 0.0,
) -> QPSolution:
    return QPSolution(
        np.zeros(problem.n),
        status,
        int(iterations),
        np.zeros(problem.h.shape[0]),
        np.zeros(problem.b.shape[0]),
        np.zeros(problem.n),
        setup_time,
        elapsed,
        message,
    )


@contextlib.contextmanager
def quiet_output(active: bool = True) -> Iterator[None]:
    """Silence everything written to the process's stdout and stderr (file descriptors 1, 2).

    C solvers print from native code (caught only by redirecting the descriptors to
    ``/dev/null``) or through Python's ``sys.stdout`` (CasADi routes qpOASES's messages there;
    caught by redirecting the streams); both are done for the duration.
    """
    if not active:
        yield
        return
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    sink = io.StringIO()
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)

