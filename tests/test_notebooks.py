"""The thesis notebooks under notebooks/, executed in their quick mode (see ``_notebooks``)."""

import pytest
from _notebooks import NOTEBOOKS, STUDIES, THESIS, execute_notebook


def test_there_are_notebooks_and_each_is_run_by_one_file():
    assert NOTEBOOKS, "notebooks/ has no notebook"
    assert THESIS and STUDIES and sorted(THESIS + STUDIES) == NOTEBOOKS


@pytest.mark.slow
@pytest.mark.parametrize("path", THESIS, ids=[p.name for p in THESIS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    execute_notebook(path, tmp_path, monkeypatch)
