"""Compile every numba kernel of the package now, instead of on first use.

The compiled kernels (:mod:`redundancy._jit`) are cached on disk; in a fresh environment the
first use compiles them, which takes a minute or two of CPU on a small machine. A process pool
or a Dask cluster that starts before the cache exists compiles them once *per worker*, all at
the same time. :func:`precompile` does the work once, up front, in the calling process: the
command line calls it before it starts workers, the test suite before its first test, and a
user can call it after installing (``python -c "import redundancy.precompile as p; p.main()"``
or ``python -m redundancy.precompile``).
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

import numpy as np

from ._jit import COMPILED, kernel_cache_dir

__all__ = ["precompile", "precompiled"]

_DONE = False


def precompile() -> float:
    """Compile (or load from the cache) every kernel; returns the seconds it took.

    Covers the resolvers' step and batch kernels (every method shares one kernel per path),
    the project's QP solver, the MPC's horizon assembly and the solver layer's check (one
    MPC step on the thesis arm with its cylinders), and the motion reference unit's filter.
    Without numba, or with ``NUMBA_DISABLE_JIT=1``, there is nothing to compile and it
    returns at once; so it does on a second call in the same process.
    """
    global _DONE
    if not COMPILED or _DONE:
        return 0.0
    from .actuators import thesis_cylinders
    from .arm import thesis_arm
    from .backends import QPProblem, make_workspace
    from .controller import Observation
    from .estimation.mru import MotionReferenceUnit
    from .mpc import make_mpc
    from .resolvers import make_resolver, resolve_batch

    start = time.perf_counter()
    arm = thesis_arm()
    q, xdot = np.array([0.3, -0.5, 0.2]), np.array([0.1, 0.05])
    make_resolver("qp-dls", arm).step(q, xdot, 0.01)
    resolve_batch("qp-dls", arm, q[None], xdot[None], 0.01)
    make_workspace("exact").solve_problem(QPProblem(np.eye(2), np.zeros(2)))
    mpc = make_mpc(arm, thesis_cylinders())
    mpc.command(Observation(0.0, 0.01, mpc.arm.middle, arm.forward(mpc.arm.middle), np.zeros(2)))
    samples = np.zeros((4, 3))
    samples[:, 2] = 9.81
    MotionReferenceUnit(0.01).run(np.zeros((4, 3)), samples)
    _DONE = True
    marker = _marker()
    if marker is not None:
        with contextlib.suppress(OSError):
            marker.touch()
    return time.perf_counter() - start


def precompiled() -> bool:
    """Whether :func:`precompile` has completed for these sources (in any process).

    A completed run leaves a marker in the kernels' cache folder. The project's folder is
    keyed by the sources (:mod:`redundancy._jit`), so an edit of any compiled module starts
    one without the marker; a folder the user names with ``NUMBA_CACHE_DIR`` is not, and a
    stale marker there only lets workers compile what is missing themselves. Without numba
    there is nothing to compile: True.
    """
    if not COMPILED or _DONE:
        return True
    marker = _marker()
    return marker is not None and marker.is_file()


def _marker() -> Path | None:
    folder = kernel_cache_dir()
    return None if folder is None else folder / "precompiled"


def main() -> None:
    """Command-line entry: compile and say how long it took."""
    print(f"redundancy: kernels ready in {precompile():.1f} s")


if __name__ == "__main__":
    main()
