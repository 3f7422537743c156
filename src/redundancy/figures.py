"""Figures: the file a figure goes to, and the conventions every figure of the package shares.

Saving: matplotlib picks the format from the file's extension, and appends ``.png`` to a name
without one; :func:`figure_path` makes that choice explicit (so a caller can say which file it
wrote) and rejects an extension matplotlib cannot write, before a long computation rather than
after.

Conventions (used by :mod:`redundancy.bench.plots` and :mod:`redundancy.episode.plot`):

* one colour per method or MPC variant, the same in every figure (:func:`method_colours`),
  never grey (grey is kept for what is not a method: the platform, a legend's shape key);
* plain tick labels (``0.1``, ``10``, not ``10^{-1}``) on linear, log and symlog axes
  (:func:`plain_ticks`);
* titles name what was run: the sea as wave height and period (:func:`sea_label`), the plant,
  the paths.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import InvalidInputError

if TYPE_CHECKING:
    from collections.abc import Iterable

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "DEFAULT_FORMAT",
    "METHOD_ORDER",
    "PALETTE",
    "figure_formats",
    "figure_path",
    "method_colours",
    "ordered_methods",
    "plain_ticks",
    "save_figure",
    "sea_label",
]

DEFAULT_FORMAT = "png"
"""Format of a figure whose file name has no extension."""

METHOD_ORDER: tuple[str, ...] = (
    "pinv",
    "dls",
    "condition",
    "qp-pinv",
    "qp-dls",
    "qp-condition",
    "pink",
    "mpc",
    "mpc-nopred",
    "mpc-oracle",
)
"""Methods and MPC variants in the order they take the colours of :data:`PALETTE`."""

PALETTE: tuple[str, ...] = (
    "#1f77b4",  # blue
    "#ff7f0e",  # orange
    "#2ca02c",  # green
    "#d62728",  # red
    "#9467bd",  # purple
    "#8c564b",  # brown
    "#e377c2",  # pink
    "#17becf",  # cyan
    "#bcbd22",  # olive
    "#004d40",  # dark teal
    "#aa00ff",  # vivid purple
    "#6a3d9a",  # deep violet
    "#7cb342",  # lime
    "#000080",  # navy
)
"""Method colours: saturated, pairwise distinct, none grey (RGB hex strings)."""


def method_colours(labels: Iterable[str]) -> dict[str, str]:
    """One colour per method label, stable across figures.

    The names of :data:`METHOD_ORDER` always get the same colour; other labels (a method
    registered by a user) take the colours left over, in sorted order, and repeat only past
    the palette's length.

    Args:
        labels: Method or MPC-variant names.
    """
    labels = list(dict.fromkeys(labels))
    colours = {m: PALETTE[i] for i, m in enumerate(METHOD_ORDER) if m in labels}
    spare = [c for c in PALETTE[len(METHOD_ORDER) :]] or list(PALETTE)
    for i, label in enumerate(sorted(m for m in labels if m not in colours)):
        colours[label] = spare[i % len(spare)]
    return colours


def ordered_methods(labels: Iterable[str]) -> list[str]:
    """Method labels in the order of :data:`METHOD_ORDER`, others after them, sorted."""
    labels = set(labels)
    known = [m for m in METHOD_ORDER if m in labels]
    return known + sorted(labels - set(known))


def _plain(value: float, _position: object = None) -> str:
    if value == 0.0:
        return "0"
    return f"{value:g}" if 1e-4 <= abs(value) < 1e6 else f"{value:.0e}"


def plain_ticks(ax: Axes, axis: str = "both") -> None:
    """Plain numbers as major tick labels (``0.01``, ``100``), no labels on minor ticks.

    Args:
        ax: The axes.
        axis: ``"x"``, ``"y"`` or ``"both"``.
    """
    from matplotlib.ticker import FuncFormatter, NullFormatter

    axes = {"x": [ax.xaxis], "y": [ax.yaxis], "both": [ax.xaxis, ax.yaxis]}[axis]
    for a in axes:
        a.set_major_formatter(FuncFormatter(_plain))
        a.set_minor_formatter(NullFormatter())


def sea_label(name: str) -> str:
    """A sea state as a reader knows it: ``"moderate sea (Hs 0.20 m, Tp 2.21 s)"``.

    Args:
        name: A name of :data:`redundancy.motion.SEA_STATES`; other names are returned as they
            are, followed by ``" sea"``.
    """
    from .motion import SEA_STATES

    state = SEA_STATES.get(name)
    if state is None:
        return f"{name} sea"
    if state.kind == "still":
        return "still water (platform at rest)"
    if state.kind == "regular":
        return (
            f"{name} wave ({state.frequency:g} Hz, amplitude {state.amplitude:.2f} m)"
        )
    return f"{name} sea (Hs {state.hs:.2f} m, Tp {state.tp:.2f} s)"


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
    """Save ``fig`` (creating missing folders) and return the file written.

    A figure laid out by a layout engine (constrained layout: the project's figures) is
    saved as laid out; one without is cropped to its drawn extent (``bbox_inches="tight"``,
    which costs a second draw).
    """
    target = figure_path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    crop = None if fig.get_layout_engine() is not None else "tight"
    fig.savefig(target, dpi=120, bbox_inches=crop)
    return target
