"""Start-up of the CLI (docs/contract.md#start-up): the light commands import no heavy library.

``gearmod cases`` and ``gearmod show CASE`` import none of NumPy, pymoo or CasADi; ``gearmod
analyze`` none of pymoo or CasADi. Each command runs in a fresh interpreter (``sys.modules`` of
this test process is polluted by other tests) and reports the heavy modules it loaded.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("numpy", "pymoo", "casadi", "matplotlib", "scipy", "dask", "tqdm")

PROBE = """
import contextlib, io, json, sys
from gearmod.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    code = main(sys.argv[1:])
print(json.dumps({"code": code, "loaded": sorted(m for m in HEAVY if m in sys.modules)}))
""".replace("HEAVY", repr(HEAVY))


def _loaded(*argv) -> tuple[int, set]:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, env=env,
                       timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-3000:]
    d = json.loads(r.stdout.strip().splitlines()[-1])
    return d["code"], set(d["loaded"])


@pytest.mark.parametrize("argv", [("cases",), ("cases", "--json"), ("show", "tractor28x43"),
                                  ("show", "kahraman1997"), ("--version",), ("optimize", "--help"),
                                  ("dynamics", "--help"), ("map", "--help"), ("new-case", "--help")])
def test_light_commands_import_no_numpy(argv):
    code, loaded = _loaded(*argv)
    assert code == 0
    assert not loaded & {"numpy", "pymoo", "casadi", "matplotlib"}, loaded


def test_analyze_imports_neither_pymoo_nor_casadi():
    code, loaded = _loaded("analyze", "tractor28x43", "--samples", "15")
    assert code == 0
    assert "numpy" in loaded  # the probe sees real imports: analyze does need NumPy
    assert not loaded & {"pymoo", "casadi", "dask"}, loaded


def test_bad_spec_in_show_still_validated(tmp_path):
    """show of a user's file keeps the full geometric validation (only built-in cases skip it)."""
    from gearmod.cli import main
    from gearmod.spec import case_to_toml, load_case

    text = case_to_toml(load_case("tractor28x43")).replace("centre_distance_mm = 111.0", "centre_distance_mm = 80.0")
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["show", str(f)]) == 2


def test_parser_choices_mirror_the_registries():
    """The plain names in gearmod.cli_args (no NumPy) are the registries' names."""
    from gearmod.problems.algorithms import ALGORITHMS
    from gearmod.problems.problems import OBJECTIVES
    from gearmod.problems.variables import SPACES

    from gearmod import cli_args
    from gearmod import objectives as registry
    from gearmod.dynamics.mesh import SMOOTHING_KINDS

    assert cli_args.problem_objectives() == tuple(OBJECTIVES)
    assert cli_args.objective_names() == tuple(registry.names())
    assert cli_args.ALGORITHM_NAMES == tuple(ALGORITHMS)
    assert cli_args.SPACE_NAMES == tuple(SPACES)
    assert cli_args.SMOOTHING_NAMES == tuple(SMOOTHING_KINDS)
