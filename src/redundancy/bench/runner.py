"""Run a list of scenarios locally (processes) or on a Dask cluster, resumably.

Every finished episode is saved to the :class:`~redundancy.bench.store.ResultsStore` the moment
it completes; a rerun over the same directory skips the stored ones, so a sweep killed at any
moment loses no finished episode and a rerun completes it with no duplicate or missing row.
Both executors call the same episode function on the same scenarios, and an episode is
deterministic, so they produce the same table (timing columns aside).

The resume key of an episode is :attr:`Scenario.key <redundancy.episode.Scenario.key>`, a hash
of every scenario field, the sensing included; on Dask it is also the task's key
(:func:`task_key`). Episodes stored before the sensing axis existed have no ``sensing`` in their
row and a key made without it: no scenario of today matches them, so they are never reused
(their IMU chain was today's ``imu-baseline``, but the chain's settings were not part of the
key then).
They stay in the store, out of ``results.csv``, and the report counts them
(:attr:`SweepReport.before_sensing`).
"""

from __future__ import annotations

import os
import time as _time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._validation import check_choice
from ..episode import METRIC_NAMES, SCENARIO_COLUMNS, Scenario, run_episode
from ..errors import InvalidInputError, RedundancyError
from ..precompile import precompile, precompiled
from .store import ResultsStore

__all__ = [
    "COLUMNS",
    "EXECUTORS",
    "SweepReport",
    "episode_row",
    "run_sweep",
    "task_key",
]

EXECUTORS: tuple[str, ...] = ("local", "dask")
"""Where a sweep can run."""

COLUMNS: tuple[str, ...] = (*SCENARIO_COLUMNS, *METRIC_NAMES, "wall_time_s", "error")
"""Columns of ``results.csv``: the scenario, the metrics, the episode's wall time, any error."""

TIMING_COLUMNS: tuple[str, ...] = (
    "solve_us_median",
    "solve_us_p99",
    "realtime_factor",
    "wall_time_s",
)
"""Columns that depend on the machine's speed rather than on the scenario."""


def episode_row(scenario: Scenario) -> dict[str, Any]:
    """Run one episode and return its ``results.csv`` row.

    An episode that fails with a :class:`~redundancy.errors.RedundancyError` (e.g. the plant's
    integration diverges) still yields a row, with ``nan`` metrics and the error text, so one
    bad episode does not stop a sweep.
    """
    start = _time.perf_counter()
    try:
        result = run_episode(scenario)
        row = result.row()
        row["error"] = ""
    except RedundancyError as exc:
        row = {**scenario.as_dict(), **{m: float("nan") for m in METRIC_NAMES}}
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["wall_time_s"] = _time.perf_counter() - start
    return row


@dataclass(frozen=True)
class SweepReport:
    """What a sweep did.

    Attributes:
        rows: The rows of every scenario of the sweep, in scenario order.
        ran: Episodes run in this call (and added to the store).
        skipped: Episodes of the sweep found already stored, reused without running.
        elapsed: Wall time of this call [s].
        workers: Worker processes (or Dask workers) used.
        csv_path: Path of ``results.csv``.
        other_stored: Episodes in the store that are not part of this sweep (kept there,
            left out of ``results.csv``).
        before_sensing: Those of ``other_stored`` written before the sensing axis (no
            ``sensing`` column: never reused, see the module docstring).
    """

    rows: list[dict[str, Any]]
    ran: int
    skipped: int
    elapsed: float
    workers: int
    csv_path: Path
    other_stored: int = 0
    before_sensing: int = 0


def task_key(scenario: Scenario) -> str:
    """The Dask task key of an episode: its resume key, so every scenario field is in it."""
    return f"episode-{scenario.key}"


def _progress(total: int, resumed: int, enabled: bool) -> Any:
    """A progress bar over ``total`` episodes that starts at the ``resumed`` ones.

    Starting the count there (instead of advancing it) keeps them out of the rate, so the
    remaining-time estimate is made from the episodes run now.
    """
    from tqdm import tqdm

    return tqdm(
        total=total,
        initial=resumed,
        disable=not enabled,
        desc="episodes",
        unit="episode",
        leave=True,
    )


def run_sweep(
    scenarios: Sequence[Scenario],
    out: str | os.PathLike[str],
    *,
    executor: str = "local",
    workers: int | None = None,
    scheduler: str | None = None,
    processes: bool = True,
    progress: bool = True,
    episode: Callable[[Scenario], dict[str, Any]] = episode_row,
) -> SweepReport:
    """Run every scenario not already stored in ``out`` and write ``out/results.csv``.

    Args:
        scenarios: The sweep.
        out: Output directory (the results store).
        executor: ``"local"`` (a process pool; ``workers=1`` runs in this process) or
            ``"dask"`` (the cluster at ``scheduler``, or a local cluster).
        workers: Parallel workers (default: the CPU count).
        scheduler: Address of a running Dask scheduler (``"tcp://host:8786"``).
        processes: For a local Dask cluster: worker processes (``True``) or threads.
        progress: Show a progress bar.
        episode: The function that runs one scenario (a top-level function, so that it can be
            sent to worker processes).

    Returns:
        The sweep's report, with the rows in scenario order.

    Raises:
        UnknownChoiceError: Unknown executor.
        InvalidInputError: ``scheduler`` given with the local executor, bad ``workers``, or
            duplicate scenarios.
    """
    check_choice("executor", executor, EXECUTORS)
    if scheduler is not None and executor != "dask":
        raise InvalidInputError("scheduler", "a scheduler address needs --executor dask")
    if workers is None:
        workers = os.cpu_count() or 1
    if not isinstance(workers, int) or workers < 1:
        raise InvalidInputError("workers", f"expected a positive integer, got {workers!r}")
    keys = [s.key for s in scenarios]
    if len(set(keys)) != len(keys):
        raise InvalidInputError("scenarios", "the sweep lists the same scenario twice")
    store = ResultsStore(out)
    done = store.done_keys()
    todo = [s for s in scenarios if s.key not in done]
    others = done - set(keys)
    before_sensing = len(store.keys_without("sensing", others))
    start = _time.perf_counter()
    bar = _progress(len(scenarios), len(scenarios) - len(todo), progress)

    def finished(scenario: Scenario, row: dict[str, Any]) -> None:
        store.save(scenario.key, row)
        bar.update(1)

    parallel = executor == "dask" or workers > 1
    if episode is episode_row and len(todo) > 1 and parallel and not precompiled():
        precompile()  # once here, not once per worker (each would compile the same kernels)
    try:
        if not todo:
            pass
        elif executor == "local" and (workers == 1 or len(todo) == 1):
            for scenario in todo:
                finished(scenario, episode(scenario))
        elif executor == "local":
            with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
                futures = {pool.submit(episode, s): s for s in todo}
                try:
                    for future in as_completed(futures):
                        finished(futures[future], future.result())
                except BaseException:
                    for future in futures:
                        future.cancel()
                    raise
        else:
            workers = _run_dask(todo, episode, finished, workers, scheduler, processes)
    finally:
        bar.close()
        rows = store.rows(keys)
        store.write_csv(rows, COLUMNS)
    return SweepReport(
        rows=rows,
        ran=len(todo),
        skipped=len(scenarios) - len(todo),
        elapsed=_time.perf_counter() - start,
        workers=workers,
        csv_path=store.csv_path,
        other_stored=len(others),
        before_sensing=before_sensing,
    )


def _run_dask(
    todo: Sequence[Scenario],
    episode: Callable[[Scenario], dict[str, Any]],
    finished: Callable[[Scenario, dict[str, Any]], None],
    workers: int,
    scheduler: str | None,
    processes: bool,
) -> int:
    from distributed import Client, LocalCluster
    from distributed import as_completed as dask_completed

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=processes,
            dashboard_address=None,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        n_workers = len(client.scheduler_info().get("workers", {})) or workers
        futures = client.map(episode, list(todo), key=[task_key(s) for s in todo])
        by_key = {f.key: s for f, s in zip(futures, todo, strict=True)}
        try:
            for future in dask_completed(futures):
                finished(by_key[future.key], future.result())
        except BaseException:
            client.cancel(futures)
            raise
        return n_workers
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
