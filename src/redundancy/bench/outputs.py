"""Where a command writes: checked before any work starts, one clear error per problem.

A sweep can run for minutes; a bad output path found at its end loses them. These checks run
first and raise :class:`OutputPathError` naming the path and what is wrong with it:

* an output directory must be a directory (or not exist yet, with an existing parent) that
  this process can create files in;
* a figure file must have an extension matplotlib writes (none means ``.png``), and its
  folder must exist and be writable.

Writability is tested by creating (and removing) a probe file, which is what counts: it also
catches read-only file systems, where permission bits say nothing (for root, say).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import RedundancyError
from ..figures import figure_formats, figure_path

__all__ = ["OutputPathError", "check_figure_file", "check_output_dir", "file_mode"]


class OutputPathError(RedundancyError, OSError):
    """An output path cannot be used.

    Attributes:
        path: The path as given.
        reason: What is wrong with it.
    """

    def __init__(self, path: str | os.PathLike[str], reason: str) -> None:
        self.path = os.fspath(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


def _probe(folder: Path, path: str | os.PathLike[str]) -> None:
    """Raise OutputPathError unless a file can be created in ``folder``."""
    try:
        fd, name = tempfile.mkstemp(prefix=".redundancy-probe-", dir=folder)
    except OSError as exc:
        raise OutputPathError(path, f"cannot write into {folder}: {exc.strerror}") from None
    os.close(fd)
    os.unlink(name)


def check_output_dir(path: str | os.PathLike[str]) -> Path:
    """Check that ``path`` can hold a sweep's output, creating it (not its parents).

    Raises:
        OutputPathError: It is a file, its parent folder is missing or is not a folder, or
            it cannot be written.
    """
    target = Path(os.fspath(path)).expanduser()
    if target.exists() and not target.is_dir():
        raise OutputPathError(path, "exists and is not a directory")
    if not target.exists():
        parent = target.parent
        if not parent.exists():
            raise OutputPathError(path, f"its parent folder {parent} does not exist")
        if not parent.is_dir():
            raise OutputPathError(path, f"{parent} is not a directory")
        try:
            target.mkdir()
        except FileExistsError:
            pass  # created meanwhile by another process
        except OSError as exc:
            raise OutputPathError(path, f"cannot create it: {exc.strerror}") from None
    _probe(target, path)
    return target


def check_figure_file(path: str | os.PathLike[str]) -> tuple[Path, bool]:
    """The file a figure given as ``path`` will be written to, checked.

    Returns:
        ``(file, exists)``: the file (``.png`` appended when there is no extension) and
        whether a file is there already (it will be overwritten).

    Raises:
        OutputPathError: Unsupported extension, missing or unwritable folder, or a folder
            in the file's place.
    """
    given = Path(os.fspath(path)).expanduser()
    suffix = given.suffix.lower().lstrip(".")
    if suffix and suffix not in figure_formats():
        raise OutputPathError(
            path, f".{suffix} is not a figure format; use one of .{', .'.join(figure_formats())}"
        )
    target = figure_path(given)
    folder = target.parent
    if not folder.exists():
        raise OutputPathError(path, f"its folder {folder} does not exist")
    if not folder.is_dir():
        raise OutputPathError(path, f"{folder} is not a directory")
    if target.is_dir():
        raise OutputPathError(path, "is a directory")
    _probe(folder, path)
    return target, target.exists()


def file_mode() -> int:
    """Permission bits of a new regular file under this process's umask (``0o666 & ~umask``)."""
    return 0o666 & ~_umask()


def _umask() -> int:
    """The process's umask, read without changing it where the system allows."""
    try:
        with open("/proc/self/status", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: read it by setting it, and put it back at once
    os.umask(mask)
    return mask
