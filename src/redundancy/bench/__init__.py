"""Benchmark harness: scenario grids, local/Dask sweeps with resume, summaries and plots.

Importing it registers the installed peer methods (pink) with the episode runner
(:func:`redundancy.episode.register_method`).

>>> from redundancy.bench import quick_grid, run_sweep          # doctest: +SKIP
>>> report = run_sweep(quick_grid().scenarios(), "bench-out")   # doctest: +SKIP
"""

from .grid import Grid, available_methods, available_sea_states, default_grid, quick_grid
from .peers import PinkController, available_peers, register_peers
from .plots import plot_episode, plot_error_vs_violations, plot_latency
from .runner import COLUMNS, EXECUTORS, TIMING_COLUMNS, SweepReport, episode_row, run_sweep
from .store import ResultsStore, atomic_write_text, read_csv
from .summary import SUMMARY_COLUMNS, format_table, summarise

register_peers()

__all__ = [
    "COLUMNS",
    "EXECUTORS",
    "Grid",
    "PinkController",
    "ResultsStore",
    "SUMMARY_COLUMNS",
    "SweepReport",
    "TIMING_COLUMNS",
    "atomic_write_text",
    "available_methods",
    "available_peers",
    "available_sea_states",
    "default_grid",
    "episode_row",
    "format_table",
    "plot_episode",
    "plot_error_vs_violations",
    "plot_latency",
    "quick_grid",
    "read_csv",
    "register_peers",
    "run_sweep",
    "summarise",
]
