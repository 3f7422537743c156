"""Run one notebook under notebooks/ in its quick mode (REDUNDANCY_QUICK=1) and check it.

Shared by the two notebook test files, which pytest-xdist (``--dist loadfile``) runs on
different workers: the thesis notebooks in ``test_notebooks.py``, the studies in
``test_notebooks_studies.py``.
"""

import os
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
THESIS = [p for p in NOTEBOOKS if p.name.startswith("thesis_")]
STUDIES = [p for p in NOTEBOOKS if not p.name.startswith("thesis_")]


def execute_notebook(path, tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("REDUNDANCY_QUICK", "1")
    monkeypatch.setenv("REDUNDANCY_STUDY_OUT", str(tmp_path / "study"))
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    errors = [
        out
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if out.get("output_type") == "error"
    ]
    assert not errors
    images = [
        out
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if "image/png" in out.get("data", {})
    ]
    assert len(images) >= 2  # every study tells its story with figures
    if "REDUNDANCY_STUDY_OUT" in path.read_text(encoding="utf-8"):  # a study that runs a sweep
        assert os.path.exists(tmp_path / "study" / "results.csv")
