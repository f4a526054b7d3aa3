"""Sphinx configuration of the mounttune documentation site (``make docs``).

The guides are the Markdown pages of ``docs/`` (myst-parser); the API reference, one page per
command, one per study and the examples are generated at build time by ``_ext/mounttune_pages.py``
into ``docs/generated/`` (from ``mounttune.__all__``, the argument parsers, ``studies/*.toml`` and
``examples/*.py``), and the examples are executed by myst-nb. ``make docs`` builds with warnings as
errors and nitpicky cross-references (``-W --keep-going -n``).
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

import mounttune  # noqa: E402

project = "mounttune"
author = "mounttune developers"
copyright = "mounttune developers"
release = mounttune.__version__
version = release

extensions = [
    "myst_nb",  # myst-parser for the Markdown pages, and the executed example notebooks
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "mounttune_pages",
]

root_doc = "index"
smartquotes = False  # option names stay as typed: --total-trials, not an en dash
exclude_patterns = ["_build", "generated/examples/studies", "**.ipynb_checkpoints", "_ext"]
templates_path: list[str] = []

html_theme = "furo"
html_title = f"mounttune {release}"
html_static_path: list[str] = []

# --- Markdown (myst) ---
myst_heading_anchors = 4  # the guides link to each other's sections (vehicle.md#vehicle-studies)
myst_enable_extensions = ["dollarmath"]
suppress_warnings = ["myst.header"]  # the guides' headings may skip a level (### under #)

# --- notebooks (myst-nb): the examples are run at every build, so their outputs are today's ---
nb_execution_mode = "force"
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_merge_streams = True

# --- API reference (autodoc + numpydoc) ---
autodoc_typehints = "none"  # the numpydoc sections carry types with units and shapes
autodoc_member_order = "bysource"
# every public member is listed, so that one without a docstring fails the build (numpydoc GL08)
autodoc_default_options = {"undoc-members": True, "exclude-members": "__init__, __new__"}
autosummary_generate = False
numpydoc_show_class_members = False  # autodoc's :members: lists them
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = {"GL08"}  # a public object or member without a docstring fails the build
numpydoc_validation_exclude = {r"\.__repr__$", r"\._repr_html_$"}

nitpicky = True
