"""One source for interpreted and compiled hot loops: numba's ``njit``, or plain Python.

The resolvers' steps, the limits' formulas and the project's own QP solver are written once,
as plain Python over numpy arrays in the subset numba compiles. :func:`njit` compiles them
(cached on disk, see below) when numba is installed; without numba, or with the environment
variable ``NUMBA_DISABLE_JIT=1``, the very same functions run as ordinary Python with the same
results (slower). There is no second, hand-kept copy of any of them.

:func:`overload` gives a plain Python function a compiled implementation: compiled callers
use the implementation, interpreted callers the Python function. The resolvers use it to call
either the project's solver (compiled) or any other QP backend (interpreted) from one driver.

Compiled code is cached on disk, under ``<base>/<sources hash>``: the base is
``$REDUNDANCY_KERNEL_CACHE`` if set, else the project's cache for ``numba``
(:func:`redundancy._compile.cache_dir`: under ``$REDUNDANCY_CACHE_DIR``, ``$XDG_CACHE_HOME``
or ``~/.cache``); a ``NUMBA_CACHE_DIR`` set by the user is left to numba. numba invalidates a
cached function only when *its own* file changes, not when a function it calls from another
file does; keying the directory by a hash of every module that holds compiled code, and of the
modules they import, makes any change to them recompile everything.
Older directories are evicted (:data:`KEEP_BUILDS` are kept). The first use in a fresh
environment compiles, which takes a minute or two on a small machine; later processes load the
cache in about a second.

Conventions for code written for :func:`njit`: no division that can be by zero without a
guard (compiled code uses numpy's error model, interpreted code would raise), ``math`` for
scalars, explicit loops over small arrays.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

from ._compile import cache_dir

__all__ = [
    "COMPILED",
    "KEEP_BUILDS",
    "KERNEL_CACHE_ENV",
    "dual",
    "kernel_cache_dir",
    "njit",
    "overload",
    "prange",
]

KEEP_BUILDS = 3
"""Compiled-kernel directories kept (the most recently used; older ones are evicted)."""

KERNEL_CACHE_ENV = "REDUNDANCY_KERNEL_CACHE"
"""Environment variable naming the base folder of the compiled kernels' cache."""


_IMPORT = re.compile(r"^\s*from (\.+)([\w.]*) import", re.MULTILINE)


def _compiled_sources(package: Path) -> list[Path]:
    """The modules holding compiled code (they import this module) and those they import.

    A compiled function can only call compiled functions and read module constants, so these
    files are all that compiled code depends on; editing any other module (the episode, the
    MPC, the command line) leaves the compiled cache valid.
    """
    texts = {p: p.read_text("utf-8") for p in package.rglob("*.py")}
    compiled = {p for p, text in texts.items() if "_jit import" in text}
    imported = set()
    for path in compiled:
        for dots, name in _IMPORT.findall(texts[path]):
            base = path.parent
            for _ in range(len(dots) - 1):
                base = base.parent
            target = base.joinpath(*name.split(".")) if name else base
            for candidate in (target.with_suffix(".py"), target / "__init__.py"):
                if candidate.is_file():
                    imported.add(candidate)
    return sorted(compiled | imported | {Path(__file__).resolve()})


def _sources_hash() -> str:
    package = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in _compiled_sources(package):
        digest.update(str(path.relative_to(package)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _numba_cache_dir() -> Path | None:
    """The hashed numba cache directory (created, older ones evicted), or None if unusable."""
    explicit = os.environ.get(KERNEL_CACHE_ENV)
    folder = Path(explicit) if explicit else cache_dir("numba")
    target = folder / _sources_hash()
    try:
        target.mkdir(parents=True, exist_ok=True)
        os.utime(target)
        builds = sorted(
            (p for p in folder.iterdir() if p.is_dir()), key=lambda p: p.stat().st_mtime
        )
        for old in builds[:-KEEP_BUILDS]:
            shutil.rmtree(old, ignore_errors=True)
    except OSError:
        return None
    return target

F = TypeVar("F", bound=Callable[..., Any])

_numba: Any
_numba_overload: Any
try:  # pragma: no cover - depends on the environment
    import numba as _numba
    from numba.extending import overload as _numba_overload
except ImportError:  # pragma: no cover
    _numba = None
    _numba_overload = None

if _numba is not None and not os.environ.get("NUMBA_CACHE_DIR"):
    _directory = _numba_cache_dir()
    if _directory is not None:
        _numba.config.CACHE_DIR = str(_directory)


def kernel_cache_dir() -> Path | None:
    """The folder numba caches the compiled kernels in (``None`` without numba)."""
    if _numba is None:
        return None
    folder = getattr(_numba.config, "CACHE_DIR", "")
    return Path(folder) if folder else None


COMPILED: bool = _numba is not None and os.environ.get("NUMBA_DISABLE_JIT", "0") in ("", "0")
"""Whether the hot loops run compiled (numba present and not disabled)."""

_DEFAULTS = {"cache": True, "nogil": True, "error_model": "numpy"}


def njit(function: F | None = None, **options: Any) -> Any:
    """Compile ``function`` with ``numba.njit`` (cached, no GIL), or return it unchanged.

    Usable bare (``@njit``) or with numba options (``@njit(inline="always")``).
    """

    def wrap(func: F) -> F:
        if _numba is None:
            return func
        return _numba.njit(**{**_DEFAULTS, **options})(func)  # type: ignore[no-any-return]

    return wrap(function) if function is not None else wrap


def overload(python_function: Callable[..., Any], inline: str = "never") -> Callable[[F], F]:
    """Register the decorated factory as the compiled implementation of ``python_function``.

    The factory receives the argument types and returns the implementation (numba's
    ``numba.extending.overload`` protocol). Without numba the factory is not used.
    ``inline="always"`` compiles the implementation into each compiled caller (no call, so no
    reference counting of its array arguments; see :func:`dual`).
    """

    def register(factory: F) -> F:
        if _numba_overload is not None:
            _numba_overload(python_function, inline=inline)(factory)
        return factory

    return register


def dual(function: F | None = None, *, inline: str = "never") -> Any:
    """Keep ``function`` a plain Python function, and give it itself as compiled implementation.

    Interpreted callers run it as Python (so it can take Python objects, e.g. a solver
    workspace); compiled callers compile its body. The resolvers' drivers that hand a QP to a
    backend are written this way, once, for both the compiled and the interpreted path.
    Usable bare (``@dual``) or as ``@dual(inline="always")``: the body is then compiled into
    each compiled caller. A compiled call whose array arguments have more than one last use in
    the callee costs two atomic reference-count updates per argument; inlining removes them.
    """

    def register(func: F) -> F:
        if _numba_overload is not None:

            @functools.wraps(func)  # numba reads the parameters through __wrapped__
            def implementation(*args: Any) -> F:
                return func

            _numba_overload(
                func, inline=inline, jit_options={"nogil": True, "error_model": "numpy"}
            )(implementation)
        return func

    return register(function) if function is not None else register


prange = _numba.prange if _numba is not None else range
"""``numba.prange`` (a plain ``range`` unless a function is compiled with ``parallel=True``)."""
