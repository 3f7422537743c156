"""Building generated C code into shared libraries, in one bounded on-disk cache.

Generated code (the hydraulic plant's CasADi step, see :mod:`redundancy.plant.engine`) is
compiled once per source text and reused by every later process. Libraries are named by the
hash of their source and compiler flags and written atomically (compiled to a temporary name,
then renamed), so concurrent processes never load a half-written file.

Where: ``$REDUNDANCY_CACHE_DIR/<kind>`` if that variable is set, else
``$XDG_CACHE_HOME/redundancy/<kind>`` (default ``~/.cache/redundancy/<kind>``); a fresh
temporary folder when neither is writable.

Bound: each kind keeps at most :data:`MAX_BUILDS` libraries. Loading a library marks it used
(its modification time); after a new build the least recently used ones beyond the limit are
deleted. A process that already loaded an evicted library keeps using it (POSIX keeps an
unlinked file mapped), and a library evicted between the check and the load is rebuilt.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from pathlib import Path

from .errors import RedundancyError

__all__ = [
    "CACHE_ENV",
    "CompileError",
    "MAX_BUILDS",
    "cache_dir",
    "find_compiler",
    "load_library",
]

CACHE_ENV = "REDUNDANCY_CACHE_DIR"
"""Environment variable naming the cache root (overrides ``XDG_CACHE_HOME``)."""

MAX_BUILDS = 8
"""Libraries kept per kind; older ones are evicted, least recently used first."""

DEFAULT_FLAGS: tuple[str, ...] = ("-O2", "-fno-math-errno", "-shared", "-fPIC")
"""Compiler flags of every build (``-lm`` is appended)."""


class CompileError(RedundancyError, OSError):
    """A C compiler is missing or failed.

    Attributes:
        source: Path of the C file that failed, or ``None`` when no compiler was found.
        stderr: The compiler's error output.
    """

    def __init__(self, message: str, source: Path | None = None, stderr: str = "") -> None:
        self.source = source
        self.stderr = stderr
        super().__init__(message)


def cache_dir(kind: str) -> Path:
    """The folder that holds the libraries of ``kind`` (created when missing)."""
    root = os.environ.get(CACHE_ENV)
    if root:
        path = Path(root) / kind
    else:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        path = Path(xdg) / "redundancy" / kind
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return Path(tempfile.mkdtemp(prefix=f"redundancy-{kind}-"))
    return path


def find_compiler() -> str | None:
    """The C compiler to use: ``$CC``, else the first of ``cc``, ``gcc``, ``clang`` found."""
    for name in (os.environ.get("CC", ""), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    return None


def _evict(folder: Path, keep: Path, limit: int) -> None:
    """Delete the least recently used libraries of ``folder`` beyond ``limit`` (not ``keep``)."""
    libraries = []
    for path in folder.glob("*.so"):
        with contextlib.suppress(FileNotFoundError):
            libraries.append((path.stat().st_mtime, path))
    libraries.sort(reverse=True)
    for _, path in libraries[limit:]:
        if path != keep:
            with contextlib.suppress(FileNotFoundError):
                path.unlink()


def _build(source: str, library: Path, compiler: str, flags: Sequence[str]) -> None:
    folder = library.parent
    fd, c_name = tempfile.mkstemp(prefix=f".{library.stem}.", suffix=".c", dir=folder)
    c_file = Path(c_name)
    tmp = c_file.with_suffix(".so.tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(source)
        done = subprocess.run(
            [compiler, *flags, "-o", str(tmp), str(c_file), "-lm"],
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            raise CompileError(
                f"{compiler} failed on {library.stem}: {done.stderr.strip()[:2000]}",
                c_file,
                done.stderr,
            )
        os.replace(tmp, library)
    finally:
        c_file.unlink(missing_ok=True)
        tmp.unlink(missing_ok=True)


def load_library(
    source: str,
    kind: str,
    *,
    name: str = "lib",
    flags: Sequence[str] = DEFAULT_FLAGS,
    compiler: str | None = None,
    limit: int = MAX_BUILDS,
) -> ctypes.CDLL:
    """Compile ``source`` (once; cached by its hash) and load it.

    Args:
        source: C source text.
        kind: Cache sub-folder, e.g. ``"plant"``.
        name: File-name prefix of the library.
        flags: Compiler flags.
        compiler: Compiler executable (default :func:`find_compiler`).
        limit: Libraries kept in the folder of ``kind``.

    Returns:
        The loaded library.

    Raises:
        CompileError: No compiler, or the build failed.
        OSError: The library could not be loaded.
    """
    compiler = compiler or find_compiler()
    if compiler is None:
        raise CompileError("no C compiler found (set CC)")
    digest = hashlib.sha1("\0".join([source, *flags]).encode()).hexdigest()[:16]
    folder = cache_dir(kind)
    library = folder / f"{name}_{digest}.so"
    for attempt in range(2):
        built = False
        if not library.exists():
            _build(source, library, compiler, flags)
            built = True
        with contextlib.suppress(OSError):
            os.utime(library)  # mark as recently used (best effort: the cache may be read-only)
        try:
            loaded = ctypes.CDLL(str(library))
        except OSError:
            if attempt == 0 and not library.exists():
                continue  # evicted by another process between the check and the load
            raise
        if built:
            _evict(folder, library, limit)
        return loaded
    raise CompileError(f"could not build and load {library}")  # pragma: no cover
