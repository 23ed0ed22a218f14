"""Issue 16 (helical gears) leaves the spur cases as they were: ``gearmod analyze CASE --samples 15
--json`` and ``gearmod show CASE --json`` of both built-in spur cases against the numbers recorded at
commit 65e200d, before any helical code (tests/data/spur_reference_issue16.json).

Geometry (``show``): equal to 1e-15 relative (a few units in the last place); the helical code skips every
conversion at β = 0, so on the machine that recorded them the numbers are bit for bit the same, but NumPy's
vectorised math may round the last bits differently on another CPU (seen: tractor28x43's equivalent mass, 4 ulps
apart on an AMD EPYC, 2026-12-17), and any real conversion moves a number by far more. Analysis:
1e-12 relative, the engine's own "results unchanged" tolerance (tests/unit/test_kernel_parity.py:
the springs solver is bit-identical, 1e-12 leaves room for rounding-only refactors; the issue's
requirement is 1e-9). Keys added since (new outputs) are allowed; recorded keys must stay.
"""

import json
from pathlib import Path

import pytest

from gearmod.cli import main

REF = json.loads((Path(__file__).resolve().parents[1] / "data" / "spur_reference_issue16.json").read_text())


def _run(capsys, argv) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def _compare(got, want, path, rel):
    if isinstance(want, dict):
        assert isinstance(got, dict), path
        for k, v in want.items():
            assert k in got, f"{path}/{k} disappeared"
            _compare(got[k], v, f"{path}/{k}", rel)
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), path
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _compare(g, w, f"{path}[{i}]", rel)
    elif isinstance(want, float) and not isinstance(want, bool):
        assert got == pytest.approx(want, rel=rel, abs=0.0), path
    else:
        assert got == want, path


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_show_geometry_unchanged(case, capsys):
    _compare(_run(capsys, ["show", case]), REF["show"][case], case, rel=1e-15)


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_analyze_numbers_unchanged(case, capsys):
    _compare(_run(capsys, ["analyze", case, "--samples", "15", "--no-progress"]), REF["analyze"][case], case,
             rel=1e-12)
