"""Sphinx configuration of the redundancy documentation.

Build with ``sphinx-build -W -b html docs docs/_build/html`` (warnings are errors, as in CI).
The notebooks under ``notebooks/`` are rendered with their committed outputs; nothing is
executed during the build.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))  # the package as checked out, installed or not

import redundancy  # noqa: E402

project = "redundancy"
author = "The redundancy developers"
copyright = "the redundancy developers, MIT licence"  # noqa: A001
release = redundancy.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "myst_nb",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**/.ipynb_checkpoints"]
root_doc = "index"

# Notebooks are committed with their full-mode outputs: render those, never execute.
nb_execution_mode = "off"
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# Google-style docstrings, as the package writes them.
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_attr_annotations = True
napoleon_use_ivar = True  # attributes as fields: no duplicate of a documented property
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_preserve_defaults = True
autoclass_content = "both"

html_theme = "furo"
html_title = f"redundancy {release}"
html_static_path: list[str] = []
pygments_style = "friendly"

os.environ.setdefault("MPLBACKEND", "Agg")


def _submodules_directive():
    """``.. submodules:: package``: each public module of a package, with its docstring.

    The package page documents the public names (its ``__all__``); this directive adds the
    module docstrings (derivations, conventions, sources) of every public module underneath,
    found at build time, so a module added to a package appears without editing the docs.
    """
    import importlib
    import pkgutil

    from docutils import nodes
    from docutils.statemachine import StringList
    from sphinx.util.docutils import SphinxDirective

    class Submodules(SphinxDirective):
        required_arguments = 1
        has_content = False

        def run(self) -> list[nodes.Node]:
            package = importlib.import_module(self.arguments[0])
            names = sorted(
                info.name
                for info in pkgutil.iter_modules(package.__path__)
                if not info.name.startswith("_")
            )
            lines: list[str] = []
            for name in names:
                full = f"{package.__name__}.{name}"
                lines += [f".. rubric:: ``{full}``", "", f".. automodule:: {full}"]
                lines.append("   :no-members:")
                if getattr(package, name, None) is not importlib.import_module(full):
                    # a public name of the package shadows the module (a function named after
                    # its module): the name keeps the index entry
                    lines.append("   :no-index:")
                lines.append("")
            container = nodes.container()
            source = StringList(lines, source=f"<submodules {package.__name__}>")
            self.state.nested_parse(source, 0, container)
            return container.children

    return Submodules


def setup(app):  # noqa: D103
    app.add_directive("submodules", _submodules_directive())
    return {"parallel_read_safe": True}
