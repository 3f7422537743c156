"""Settings of the test session: hypothesis profiles and private scratch folders.

Hypothesis profiles (``HYPOTHESIS_PROFILE`` picks one by name; otherwise ``ci`` when the
``CI`` variable is set, as ``.ci/run`` does, and ``dev`` for local runs):

* ``ci``: derandomised (the same examples on every run, so CI never fails at random), no
  example database, no deadline, and the blob to reproduce any failure printed;
* ``dev``: randomised with more examples where a test does not fix its own count, a
  persistent example database in the system's temporary folder (failures are replayed on
  the next run), no deadline.

Scratch: the compiled-code cache (``REDUNDANCY_CACHE_DIR``), ``XDG_CACHE_HOME`` (matplotlib's
font cache), Dask's temporary folder and hypothesis's own files point into one temporary
folder per session, removed at the end, so the suite writes nothing into the repository or the
home folder. Subprocesses (notebook kernels, the command line, Dask and pool workers) inherit
the variables. Set here, before any test module imports the package.

Compiled kernels: :func:`pytest_configure` compiles them (or loads them from the cache) once,
before the first test; with pytest-xdist (``-n``, on by default) the workers then load them.
The one exception to the scratch folder is the numba kernels' compiled-code cache
(``REDUNDANCY_KERNEL_CACHE``): like Python's own bytecode cache it stays where the package
keeps it outside the tests (the user's cache, content-addressed by the sources' hash and
bounded), since compiling the kernels takes a minute or two that a fresh folder would add to
every run.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings
from hypothesis.configuration import set_hypothesis_home_dir
from hypothesis.database import DirectoryBasedExampleDatabase

SESSION_DIR = Path(tempfile.mkdtemp(prefix="redundancy-tests-"))

if not os.environ.get("REDUNDANCY_KERNEL_CACHE"):  # the package's own location (see above)
    _root = os.environ.get("REDUNDANCY_CACHE_DIR")
    _base = Path(_root) if _root else Path(
        os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    ) / "redundancy"
    os.environ["REDUNDANCY_KERNEL_CACHE"] = str(_base / "numba")

os.environ["REDUNDANCY_CACHE_DIR"] = str(SESSION_DIR / "build-cache")
os.environ["XDG_CACHE_HOME"] = str(SESSION_DIR / "xdg-cache")
os.environ["DASK_TEMPORARY_DIRECTORY"] = str(SESSION_DIR / "dask")
os.environ.setdefault("MPLBACKEND", "Agg")
set_hypothesis_home_dir(str(SESSION_DIR / "hypothesis"))

settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    deadline=None,
    print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "dev",
    max_examples=200,
    deadline=None,
    database=DirectoryBasedExampleDatabase(
        os.path.join(tempfile.gettempdir(), "redundancy-hypothesis-examples")
    ),
)
PROFILE = os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev")
settings.load_profile(PROFILE)


@pytest.fixture(scope="module")
def arm():
    """The thesis arm (shared by the modules that test against it)."""
    import redundancy as rd

    return rd.thesis_arm()


@pytest.fixture(scope="module")
def cylinders():
    """The thesis arm's cylinders."""
    import redundancy as rd

    return rd.thesis_cylinders()


def pytest_report_header(config: object) -> str:
    """Name the hypothesis profile in pytest's header."""
    return f"hypothesis profile: {PROFILE}; scratch: {SESSION_DIR}"


def pytest_configure(config: object) -> None:
    """Compile the numba kernels once, before any test (and before pytest-xdist's workers
    start, so that they load the cache instead of each compiling the same kernels)."""
    if not hasattr(config, "workerinput"):  # the controlling process, or a run without xdist
        from redundancy.precompile import precompile

        precompile()


def pytest_unconfigure(config: object) -> None:
    """Remove the session's scratch folder."""
    shutil.rmtree(SESSION_DIR, ignore_errors=True)
