"""Quick checks of the documentation site's sources (the full build is .ci/build-docs, not a test).

Without Sphinx: every CLI sub-command has its generated section on docs/cli.md and a user guide,
every page of the toctrees exists, every gallery example follows sphinx-gallery's layout, and the
configuration keeps the site offline (no intersphinx inventories, MathJax shipped, no CDN pages).
"""

from __future__ import annotations

import argparse
import ast
import re
from pathlib import Path

from gearmod.cli import build_parser

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


def _commands() -> list[str]:
    for a in build_parser()._actions:
        if isinstance(a, argparse._SubParsersAction):
            return list(a.choices)
    raise AssertionError("gearmod.cli.build_parser() has no sub-commands")


def test_every_command_has_a_reference_section_and_a_guide():
    cli = (DOCS / "cli.md").read_text(encoding="utf-8")
    for name in _commands():
        assert re.search(rf"^```{{gearmod-cli}} {name}$", cli, re.M), name
        assert (DOCS / "guide" / f"{name}.md").is_file(), name


def test_toctree_entries_exist():
    index = (DOCS / "index.md").read_text(encoding="utf-8")
    entries = [line.strip() for block in re.findall(r"```\{toctree\}\n(.*?)```", index, re.S)
               for line in block.splitlines() if line.strip() and not line.startswith(":")]
    assert len(entries) >= 15
    for e in entries:
        if e == "auto_examples/index":  # written by sphinx-gallery from docs/examples
            assert (DOCS / "examples" / "README.txt").is_file()
            continue
        assert (DOCS / f"{e}.md").is_file(), e


def test_gallery_examples_have_a_title_docstring():
    scripts = sorted((DOCS / "examples").glob("plot_*.py"))
    assert len(scripts) >= 4
    for p in scripts:
        doc = ast.get_docstring(ast.parse(p.read_text(encoding="utf-8")))
        assert doc and re.match(r"^.+\n=+\n", doc), f"{p.name}: sphinx-gallery needs a title docstring"


def test_configuration_keeps_the_site_offline():
    conf = (DOCS / "conf.py").read_text(encoding="utf-8")
    assert "intersphinx_mapping: dict = {}" in conf
    assert '"sphinx-mathjax-offline"' in conf and '"write_computation_times": False' in conf
    assert "sphinxcontrib.mermaid" not in conf  # it draws with mermaid.js from a CDN
    script = (ROOT / ".ci" / "build-docs").read_text(encoding="utf-8")
    assert "python -m sphinx -W --keep-going -b html" in script
