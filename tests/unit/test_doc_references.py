"""Documentation references resolve inside the repository.

Code, docstrings, docs and TOML files cite the project's own documentation as ``docs/<page>.md``
or ``docs/<page>.md#<anchor>``; docs pages link to each other as ``[text](page.md#anchor)``. Every
such page must exist and every anchor must be the slug of a heading of that page (the GitHub rule,
which MyST's default ``myst_heading_anchors`` slug function follows: lower case, characters other
than word characters, spaces and hyphens removed, spaces turned into hyphens, ``-1``, ``-2`` ...
appended to repeated headings). The developers' reference files outside the repository (the
spec's model, notes, interface, cases and style pages) must not be cited at all: users cannot
follow them. ``docs/_refmap.tsv`` maps the old citations to the new ones.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
SUFFIXES = {".py", ".pyx", ".pxi", ".md", ".toml", ".txt", ".cfg", ".rst"}
SKIP_DIRS = {".git", "build", "_build", "dist", "__pycache__", ".pytest_cache", ".ruff_cache", "out", "gearmod-out",
             ".hypothesis", "node_modules", "auto_examples"}
THIS = Path(__file__).resolve()
REFMAP = DOCS / "_refmap.tsv"

# built by concatenation so that this file does not cite them itself
_SPEC_PAGES = ("MODEL", "NOTES", "INTERFACE", "CASES", "STYLE")
SPEC_CITATION = re.compile(r"\b(?:" + "|".join(_SPEC_PAGES) + r")\.md\b")
DOCS_REF = re.compile(r"\bdocs/([A-Za-z0-9_.-]+?\.md)(?:#([A-Za-z0-9_-]+))?")
MD_LINK = re.compile(r"\]\(([^)\s]*?)\)")
HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
FENCE = re.compile(r"^\s*(```|~~~)")


def slugify(title: str) -> str:
    """GitHub/MyST heading slug of a heading's text (inline markup stripped)."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", title)  # links -> their text
    text = text.replace("`", "").replace("*", "")
    text = text.strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """Anchors of the headings of a Markdown page (headings inside code fences are not headings)."""
    out: set[str] = set()
    seen: dict[str, int] = {}
    fenced = False
    for line in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced:
            continue
        m = HEADING.match(line)
        if not m:
            continue
        slug = slugify(m.group(2))
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def repository_files() -> list[Path]:
    """Text files of the repository (code, docs, TOML), build and output folders pruned."""
    files = []
    for here, dirs, names in os.walk(ROOT):
        dirs[:] = [d for d in dirs if d not in SKIP_DIRS and not d.endswith(".egg-info")]
        for name in names:
            p = Path(here) / name
            if p.suffix in SUFFIXES and p.resolve() != THIS:
                files.append(p)
    return sorted(files)


def _check_target(page_name: str, anchor: str | None, base: Path, where: str, problems: list[str],
                  cache: dict) -> None:
    page = (base / page_name).resolve()
    if not page.is_file():
        problems.append(f"{where}: {page_name} does not exist")
        return
    if anchor:
        if page not in cache:
            cache[page] = anchors(page)
        if anchor not in cache[page]:
            problems.append(f"{where}: {page.relative_to(ROOT)} has no heading with anchor #{anchor}")


def broken_docs_references(files) -> list[str]:
    """``docs/x.md[#anchor]`` citations (any file) whose page or anchor does not exist."""
    problems: list[str] = []
    cache: dict = {}
    for f in files:
        text = f.read_text(encoding="utf-8", errors="replace")
        for lineno, line in enumerate(text.splitlines(), start=1):
            for m in DOCS_REF.finditer(line):
                _check_target(m.group(1), m.group(2), DOCS, f"{f.relative_to(ROOT)}:{lineno}", problems, cache)
    return problems


def broken_docs_links() -> list[str]:
    """Relative Markdown links between the pages of docs/ whose page or anchor does not exist."""
    problems: list[str] = []
    cache: dict = {}
    for page in sorted(DOCS.glob("*.md")):
        fenced = False
        for lineno, line in enumerate(page.read_text(encoding="utf-8").splitlines(), start=1):
            if FENCE.match(line):
                fenced = not fenced
                continue
            if fenced:
                continue
            for m in MD_LINK.finditer(line):
                target = m.group(1)
                if re.match(r"^[a-z]+:", target) or not target:  # http:, mailto:, ...
                    continue
                name, _, anchor = target.partition("#")
                if name and not name.endswith(".md"):
                    continue
                _check_target(name or page.name, anchor or None, page.parent,
                              f"{page.relative_to(ROOT)}:{lineno}", problems, cache)
    return problems


def spec_citations(files) -> list[str]:
    out = []
    for f in files:
        if f.resolve() == REFMAP.resolve():
            continue
        for lineno, line in enumerate(f.read_text(encoding="utf-8", errors="replace").splitlines(), start=1):
            if SPEC_CITATION.search(line):
                out.append(f"{f.relative_to(ROOT)}:{lineno}: {line.strip()[:100]}")
    return out


@pytest.mark.parametrize("heading, slug", [
    ("ISO 6336-1 method B", "iso-6336-1-method-b"),
    ("The method's genetic algorithm", "the-methods-genetic-algorithm"),
    ("`gearmod map` (design maps)", "gearmod-map-design-maps"),
    ("NSGA-II and other pymoo algorithms", "nsga-ii-and-other-pymoo-algorithms"),
])
def test_slugify_follows_the_github_rule(heading, slug):
    assert slugify(heading) == slug


def test_refmap_targets_exist():
    """Every new reference of docs/_refmap.tsv is a page and anchor that exists in docs/."""
    rows = [line.split("\t") for line in REFMAP.read_text(encoding="utf-8").splitlines()[1:] if line.strip()]
    assert rows, "docs/_refmap.tsv is empty"
    problems = broken_docs_references([REFMAP])
    assert not problems, "\n".join(problems)
    for old, new, count, *_ in rows:
        assert SPEC_CITATION.search(old) or old.startswith("shared/"), f"not an old citation: {old!r}"
        assert DOCS_REF.search(new), f"{old!r} maps to no docs/ page: {new!r}"
        assert int(count) >= 1


def test_links_between_docs_pages_resolve():
    problems = broken_docs_links()
    assert not problems, "\n".join(problems)


def test_no_spec_citations_and_no_broken_docs_references():
    """No file cites the spec's pages; every docs/x.md#anchor citation resolves."""
    files = repository_files()
    problems = spec_citations(files) + broken_docs_references(files)
    assert not problems, f"{len(problems)} unresolved references:\n" + "\n".join(problems[:50])


CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")


def test_text_files_hold_no_control_characters():
    """A page written through a Python string without r'' turned \\frac and \\beta into form feed and
    backspace (docs/theory.md, found 2026-12-17): the formula rendered broken. No text file of the
    repository (code, docs, TOML) may hold a control character other than tab, newline and CR."""
    bad = []
    for p in repository_files():
        # split("\n"), not splitlines(): splitlines breaks at a form feed, which would hide it
        for i, line in enumerate(p.read_text(encoding="utf-8", errors="replace").split("\n"), 1):
            m = CONTROL.search(line)
            if m:
                bad.append(f"{p.relative_to(ROOT)}:{i}: U+{ord(m.group()):04X}")
    assert not bad, "\n".join(bad[:30])
