"""Shared pytest fixtures of the test tree."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def load_study():
    """``load_study(name)``: the module of ``studies/<name>.py`` (studies are scripts, not a package; their
    sibling imports resolve while it loads)."""

    def load(name: str):
        spec = importlib.util.spec_from_file_location(name, ROOT / "studies" / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        sys.path.insert(0, str(ROOT / "studies"))
        try:
            spec.loader.exec_module(mod)
        finally:
            sys.path.remove(str(ROOT / "studies"))
        return mod

    return load
