"""Saving figures: the file a figure goes to, checked before any work starts.

Matplotlib picks the format from the file's extension, and appends ``.png`` to a name without
one; :func:`figure_path` makes that choice explicit (so a caller can say which file it wrote)
and rejects an extension matplotlib cannot write, before a long computation rather than after.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import InvalidInputError

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["DEFAULT_FORMAT", "figure_formats", "figure_path", "save_figure"]

DEFAULT_FORMAT = "png"
"""Format of a figure whose file name has no extension."""


@functools.lru_cache(maxsize=1)
def figure_formats() -> tuple[str, ...]:
    """File extensions matplotlib can write here (``"png"``, ``"pdf"``, ``"svg"``, ...)."""
    from matplotlib.figure import Figure

    return tuple(sorted(Figure().canvas.get_supported_filetypes()))


def figure_path(path: str | os.PathLike[str]) -> Path:
    """The file a figure saved to ``path`` ends up in.

    A name without an extension gets ``.png``, as matplotlib does.

    Raises:
        InvalidInputError: The extension is not a format matplotlib writes (the valid ones are
            listed).
    """
    target = Path(os.fspath(path))
    suffix = target.suffix.lower().lstrip(".")
    if not suffix:
        return target.with_name(f"{target.name}.{DEFAULT_FORMAT}")
    if suffix not in figure_formats():
        raise InvalidInputError(
            "plot",
            f"{os.fspath(path)!r}: matplotlib cannot write .{suffix} files; "
            f"use one of .{', .'.join(figure_formats())}",
        )
    return target


def save_figure(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Save ``fig`` (creating missing folders) and return the file written."""
    target = figure_path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, dpi=120, bbox_inches="tight")
    return target
