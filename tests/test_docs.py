"""The documentation's examples run as written and print what the pages say they print.

The site itself is built, warnings as errors, by ``.ci/run`` (``sphinx-build -W``).
"""

import contextlib
import importlib.util
import io
import re
import runpy
from pathlib import Path

import numpy as np

DOCS = Path(__file__).resolve().parents[1] / "docs"
EXAMPLE = DOCS / "examples" / "own_controller.py"


def _python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), flags=re.S)


def test_own_controller_page_blocks_run():
    blocks = _python_blocks(DOCS / "own-controller.md")
    assert blocks
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, "own-controller.md", "exec"), namespace)  # noqa: S102 - our docs
    assert namespace["res"].qdot.shape == (4,)
    assert namespace["res"].ok


def test_own_controller_example_prints_what_the_page_shows():
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        runpy.run_path(str(EXAMPLE), run_name="__main__")
    expected = (DOCS / "examples" / "own_controller.out").read_text(encoding="utf-8")
    assert out.getvalue() == expected


def test_own_controller_example_keeps_limits_only_with_a_qp():
    spec = importlib.util.spec_from_file_location("own_controller", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    q = np.deg2rad([10.0, 20.0, -30.0, 40.0, 5.0])
    J = example.jacobian(q)
    step = 1e-7
    for i in range(5):  # the example's Jacobian is the derivative of its forward kinematics
        dq = np.zeros(5)
        dq[i] = step
        fd = (example.forward(q + dq) - example.forward(q - dq)) / (2 * step)
        np.testing.assert_allclose(J[:, i], fd, atol=1e-7)
    rms, _, margin, statuses = example.run("qp-dls", duration=4.0)
    assert margin >= -1e-9 and rms < 1e-3 and "LIMITED" in statuses
    _, _, margin, _ = example.run("pinv", duration=4.0)
    assert margin < -0.05  # rad: the pseudo-inverse alone leaves the box


def test_getting_started_blocks_run():
    """Its resolver block runs here; its episode block is the README's, which test_readme runs."""
    blocks = _python_blocks(DOCS / "getting-started.md")
    episode = [b for b in blocks if "run_episode(" in b]
    assert len(episode) == 1
    readme = (DOCS.parent / "README.md").read_text(encoding="utf-8")
    call = episode[0][episode[0].index("result = run_episode(") :].split("\n\n")[0]
    call = call[: call.index("result.plot")].strip()
    assert call in readme  # the same scenario the README's tested tour runs
    namespace: dict = {}
    for block in blocks:
        if block not in episode:
            exec(compile(block, "getting-started.md", "exec"), namespace)  # noqa: S102
    assert namespace["res"].qdot.shape == (3,)
