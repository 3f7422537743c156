"""A results store that survives being killed: one file per finished episode, atomic writes.

Each finished episode is written to ``DIR/episodes/<key>.json`` through a temporary file in the
same directory, flushed, fsynced and renamed over the final name (``os.replace`` is atomic on
POSIX and Windows), so a reader, or a rerun after a kill at any moment, sees either the whole
episode or nothing. The scenario key is the file name, so a rerun cannot duplicate an episode.
``results.csv`` is regenerated from the episode files, also atomically.
"""

from __future__ import annotations

import csv
import json
import math
import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from .outputs import file_mode

__all__ = ["ResultsStore", "atomic_write_text", "read_csv"]


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` so that the file is never seen half-written.

    The file gets the permissions of any new file under the process's umask (the temporary
    file it is written through would otherwise leave it readable by its owner only).
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
            handle.flush()
            if hasattr(os, "fchmod"):
                os.fchmod(handle.fileno(), file_mode())
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "item"):  # numpy scalars
        return _jsonable(value.item())
    return value


def _cell(value: Any) -> str:
    if value is None:
        return "nan"
    if isinstance(value, float):
        return "nan" if not math.isfinite(value) else repr(value)
    return str(value)


class ResultsStore:
    """Finished episodes of a sweep, kept in ``directory``.

    Args:
        directory: Output directory (created when missing).
    """

    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        self.episodes = self.directory / "episodes"
        self.episodes.mkdir(parents=True, exist_ok=True)
        self.csv_path = self.directory / "results.csv"

    def done_keys(self) -> set[str]:
        """Keys of the episodes already stored."""
        return {p.stem for p in self.episodes.glob("*.json")}

    def save(self, key: str, row: dict[str, Any]) -> None:
        """Store one finished episode's row (atomically; a second save overwrites)."""
        record = {"key": key, **{k: _jsonable(v) for k, v in row.items()}}
        atomic_write_text(self.episodes / f"{key}.json", json.dumps(record) + "\n")

    def load(self, key: str) -> dict[str, Any]:
        """The row of one stored episode (``None`` values stand for ``nan``)."""
        with open(self.episodes / f"{key}.json", encoding="utf-8") as handle:
            return json.load(handle)

    def keys_without(self, column: str, keys: Iterable[str]) -> set[str]:
        """Those of the stored ``keys`` whose row has no ``column`` (written before it existed)."""
        done = self.done_keys()
        return {k for k in keys if k in done and column not in self.load(k)}

    def rows(self, keys: Iterable[str] | None = None) -> list[dict[str, Any]]:
        """Stored rows: those of ``keys`` in that order (missing ones skipped), or all by key."""
        done = self.done_keys()
        order = sorted(done) if keys is None else [k for k in keys if k in done]
        return [self.load(k) for k in order]

    def write_csv(self, rows: Sequence[dict[str, Any]], columns: Sequence[str]) -> Path:
        """Write ``rows`` to ``results.csv`` atomically; extra keys of a row are dropped."""
        return write_csv(self.csv_path, rows, columns)


def write_csv(
    path: str | os.PathLike[str], rows: Sequence[dict[str, Any]], columns: Sequence[str]
) -> Path:
    """Write ``rows`` as CSV with the given columns (missing cells as ``nan``), atomically."""
    import io

    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    atomic_write_text(path, buffer.getvalue())
    return Path(path)


def read_csv(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """Read a results CSV back as a list of dicts of strings."""
    with open(path, encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))
