"""Fixtures shared by the unit tests of this folder."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def spec_text():
    """The built-in tractor28x43 case as the TOML spec ``gearmod show`` prints (the base of edited specs)."""
    import io
    from contextlib import redirect_stdout

    from gearmod.cli import main

    buf = io.StringIO()
    with redirect_stdout(buf):
        assert main(["show", "tractor28x43"]) == 0
    return buf.getvalue()
