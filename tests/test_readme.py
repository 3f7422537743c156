"""The README's Python tour runs as written (its blocks, in order, in one namespace)."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run():
    text = README.read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 4
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)  # noqa: S102 - our own README
    assert namespace["res"].qdot.shape == (3,)
    assert namespace["qdot"].shape == (1000, 3)
    assert namespace["heave"].shape == namespace["t"].shape
    assert namespace["result"].metrics["rms_error_m"] < 0.1
