"""Imports from a source checkout: ``problems/`` as ``gearmod.problems``, and the compiled kernel.

The repository keeps the pymoo problems in a top-level ``problems/`` folder that installs as
``gearmod.problems`` (pyproject.toml, ``package-dir``). A Python started in the repository
root imports the *source* ``gearmod/`` (the current directory comes first on ``sys.path``),
which has no ``problems`` sub-folder and, after a non-editable ``pip install .``, no compiled
kernel either. This module closes both gaps for source checkouts only (an installed wheel
has ``gearmod/problems/`` and ``gearmod/_ext/*.so`` and never activates it):

- :class:`_ProblemsFinder` maps exactly ``gearmod.problems`` to ``<root>/problems``;
- :func:`installed_ext_dir` finds the compiled kernel of a gearmod that pip installed *from
  this very checkout* (its ``direct_url.json`` names this directory), so that
  ``gearmod._ext`` can load it; :func:`source_hash` lets the caller refuse a binary built
  from other kernel sources (a stale install) instead of running it silently.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.util
import json
import sys
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
ROOT = PACKAGE_DIR.parent
KERNEL_SOURCES = ROOT / "cython_ext"


def is_source_checkout() -> bool:
    """True when this gearmod is the repository's source folder (not an installed package)."""
    return (ROOT / "setup.py").is_file() and (ROOT / "problems" / "__init__.py").is_file() \
        and not (PACKAGE_DIR / "problems").exists()


class _ProblemsFinder(importlib.abc.MetaPathFinder):
    """Finds ``gearmod.problems`` in ``<root>/problems`` (sub-modules follow its ``__path__``)."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != "gearmod.problems":
            return None
        pkg = ROOT / "problems"
        return importlib.util.spec_from_file_location(
            fullname, pkg / "__init__.py", submodule_search_locations=[str(pkg)])


def install_problems_finder() -> None:
    """Put the finder first on ``sys.meta_path`` (once) when running from a source checkout."""
    if is_source_checkout() and not any(isinstance(f, _ProblemsFinder) for f in sys.meta_path):
        sys.meta_path.insert(0, _ProblemsFinder())


def source_hash(folder: Path = KERNEL_SOURCES) -> str:
    """SHA-256 (first 16 hex digits) of the kernel sources (``*.pyx``, ``*.pxi``, ``*.pxd``), in name order.

    setup.py compiles the same digest into the extension (``SOURCE_HASH``), so a binary can be
    matched with the sources it was built from.
    """
    h = hashlib.sha256()
    for p in sorted(folder.glob("*.p[xy][xid]")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def installed_ext_dir() -> Path | None:
    """``gearmod/_ext`` of a distribution pip installed from this checkout, or None.

    Every installed distribution named gearmod is looked at (the checkout's own ``gearmod.egg-info``,
    which a build leaves in the current directory, comes first on ``sys.path`` and has no
    ``direct_url.json``).
    """
    try:
        from importlib.metadata import distributions
    except ImportError:  # pragma: no cover - Python >= 3.8 always has it
        return None
    for dist in distributions(name="gearmod"):
        try:
            info = json.loads(dist.read_text("direct_url.json") or "null")
        except (OSError, ValueError):
            continue
        if not isinstance(info, dict) or info.get("dir_info", {}).get("editable"):
            continue
        url = info.get("url", "")
        if not url.startswith("file://") or Path(url[len("file://"):]).resolve() != ROOT:
            continue
        ext = Path(dist.locate_file("gearmod/_ext"))
        if ext.is_dir() and ext.resolve() != (PACKAGE_DIR / "_ext").resolve():
            return ext
    return None
