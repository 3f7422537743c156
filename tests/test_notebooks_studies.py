"""The study notebooks under notebooks/, executed in their quick mode (see ``_notebooks``).

A file of their own, so that pytest-xdist runs them on another worker than the thesis ones.
"""

import pytest
from _notebooks import STUDIES, execute_notebook


@pytest.mark.slow
@pytest.mark.parametrize("path", STUDIES, ids=[p.name for p in STUDIES])
def test_notebook_executes(path, tmp_path, monkeypatch):
    execute_notebook(path, tmp_path, monkeypatch)
