"""Sphinx configuration of gearmod's documentation site (built by .ci/build-docs, offline).

Sphinx + MyST (the pages are Markdown) + autodoc/napoleon (numpy-style docstrings) +
sphinx-gallery (executed examples). Nothing is fetched when building or viewing: intersphinx is
off, MathJax is shipped by the ``sphinx-mathjax-offline`` package (copied into ``_static/mathjax``),
mermaid fences render as text (``_ext/mermaid_text.py``), and the theme (alabaster) uses system fonts.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))  # the source checkout (its compiled kernel: python setup.py build_ext --inplace)
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import gearmod  # noqa: E402

project = "gearmod"
author = "the gearmod developers"
copyright = "2026, the gearmod developers"  # noqa: A001
release = version = gearmod.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # ships MathJax 3 and its fonts: math renders without network
    "sphinx_gallery.gen_gallery",
    "cli_reference",  # the CLI reference generated from gearmod.cli.build_parser()
    "mermaid_text",  # ```mermaid fences as preformatted text (no mermaid.js from a CDN)
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "_refmap.tsv", "examples/README.txt", "**/*.ipynb", "**/*.zip", "**/*.py",
                    "**/*.md5", "**/*.pickle", "**/*.json"]
suppress_warnings = []

# MyST: $...$ / $$...$$ math, level-3 heading anchors (docs/theory.md#loaded-contact links)
myst_enable_extensions = ["dollarmath", "amsmath", "deflist", "colon_fence"]
myst_heading_anchors = 3
myst_fence_as_directive = ["mermaid"]
myst_dmath_double_inline = True
smartquotes_action = "qe"  # quotes and ellipses; "--flag" stays two hyphens (no en dash)

# autodoc + napoleon (numpy style)
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False

# no network: no intersphinx, no external images in the theme
intersphinx_mapping: dict = {}
html_theme = "alabaster"
html_theme_options = {"description": "spur-gear profile-modification design", "fixed_sidebar": True,
                      "github_button": False, "show_powered_by": False}
html_static_path: list[str] = []
html_title = f"gearmod {release}"

# executed examples: quick settings (15 samples, 1 slice, small populations); budget in docs/guide/docs.md
sphinx_gallery_conf = {
    "examples_dirs": [str(HERE / "examples")],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "within_subsection_order": "FileNameSortKey",
    "image_scrapers": ("matplotlib",),
    "plot_gallery": "True",
    "show_memory": False,
    "write_computation_times": False,  # its page loads DataTables from a CDN: not offline
    "show_signature": False,
    "reference_url": {"gearmod": None},
}


def _join_plain_field_lists(app, what, name, obj, options, lines):
    """Read a docstring's plain ``name : text`` list (no numpy section) as one item per field.

    Some classes list their fields as ``samples : M positions ...`` lines whose continuation is
    indented (``gearmod.contact.ContactSettings``): plain text, but not valid reStructuredText
    (docutils: "unexpected indentation"). The continuation is joined onto its field's line, and
    the list becomes a bullet list; docstrings with numpy sections are left to napoleon.
    """
    if any(set(line.strip()) == {"-"} for line in lines):
        return
    field = re.compile(r"^(\s*)([A-Za-z_][\w, ]*) : (.*)$")
    out: list[str] = []
    indent = None
    for line in lines:
        m = field.match(line)
        if m:
            indent = len(m.group(1))
            if out and out[-1].strip() and not out[-1].lstrip().startswith("- "):
                out.append("")
            out.append(f"{m.group(1)}- ``{m.group(2)}``: {m.group(3)}")
            continue
        if indent is not None and line.strip() and len(line) - len(line.lstrip()) > indent:
            out[-1] += " " + line.strip()
            continue
        if not line.strip():
            indent = None
        out.append(line)
    lines[:] = out


def setup(app):
    app.connect("autodoc-process-docstring", _join_plain_field_lists, priority=100)
