"""Flags a run would not use are refused, not ignored (docs/contract.md, optimize and dynamics); the Harris map
spans the torque it is given (`map --x torque --torque X`); errors name the flag the user wrote, in the user's
units."""

from __future__ import annotations

import json

import pytest

from gearmod.cli import main

TINY = ["--samples", "16", "--no-progress"]


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def design_file(tmp_path):
    f = tmp_path / "d.toml"
    f.write_text('case = "tractor28x43"\n[pinion]\ncrowning_um = 5.0\n')
    return f


@pytest.mark.parametrize("alg", ["ga", "nsga2", "de", "pso", None])
def test_optimize_design_needs_an_algorithm_with_a_start(capsys, tmp_path, design_file, alg):
    """``--design`` is the start design of sweep and cmaes only; the others would drop it."""
    argv = ["optimize", "tractor28x43", "--design", str(design_file), "--out", str(tmp_path / "o"), *TINY]
    if alg:
        argv += ["--algorithm", alg]
    code, _, err = _run(capsys, argv)
    assert code == 2 and err.startswith("gearmod: error: --design: is the start design of sweep and cmaes"), err
    assert not (tmp_path / "o").exists()


def test_optimize_one_budget(capsys, tmp_path):
    code, _, err = _run(capsys, ["optimize", "tractor28x43", "--algorithm", "de", "--generations", "1", "--evals",
                                 "12", "--out", str(tmp_path / "o"), *TINY])
    assert code == 2 and err.startswith("gearmod: error: --generations: give --generations or --evals"), err


def test_dynamics_sigma_with_exact_smoothing(capsys):
    code, _, err = _run(capsys, ["dynamics", "tractor28x43", "--smoothing", "exact", "--sigma", "1e6", "--points",
                                 "2", "--serial", "--no-progress"])
    assert code == 2 and err.startswith("gearmod: error: --sigma: sets the tanh smoothing"), err


@pytest.mark.parametrize("cmd", [["analyze", "tractor28x43"], ["optimize", "tractor28x43"]])
def test_empty_out_is_refused(capsys, cmd):
    code, _, err = _run(capsys, [*cmd, "--out", "", *TINY])
    assert code == 2 and err.startswith("gearmod: error: --out: is empty"), err


def test_harris_map_spans_the_given_torque(capsys):
    """10–200 % of ``--torque`` (was: of the case's torque whatever --torque said)."""
    argv = ["map", "tractor28x43", "--x", "torque", "--grid", "2", "--json", *TINY]
    code, out, err = _run(capsys, argv)
    assert code == 0, err
    nominal = json.loads(out)
    code, out, err = _run(capsys, [*argv, "--torque", "100"])
    assert code == 0, err
    given = json.loads(out)
    assert given["nominal_torque_Nm"] == 100.0 and nominal["nominal_torque_Nm"] != 100.0
    assert given["x_values"] == pytest.approx([10.0, 200.0])
    t0 = nominal["nominal_torque_Nm"]
    assert nominal["x_values"] == pytest.approx([0.1 * t0, 2.0 * t0])


@pytest.mark.parametrize(("argv", "says"), [
    (["dynamics", "tractor28x43", "--samples", "3", "--points", "2", "--serial", "--no-progress"],
     "--samples: 3 samples resolve at most 1 harmonics; the case's 7 need --samples >= 15"),
    (["dynamics", "tractor28x43", "--samples", "3", "--harmonics", "3", "--points", "2", "--serial", "--no-progress"],
     "--harmonics: 3 samples resolve at most 1 harmonics"),
    (["map", "tractor28x43", "--x", "recess_split", "--variables", "reparam", "--grid", "2", *TINY],
     "--y: missing: --x recess_split has no pinion/gear counterpart"),
    (["analyze", "tractor28x43", "--scatter", "torque=0:1", "--draws", "2", *TINY],
     "--scatter: torque: range 0:1 leaves the quantity's domain [0.001, inf] (a factor)"),
])
def test_errors_name_what_the_user_wrote(capsys, argv, says):
    """The flag named is the one the user gave (not the default it met), in the user's units."""
    code, _, err = _run(capsys, argv)
    assert code == 2 and err.startswith(f"gearmod: error: {says}"), err


def test_map_reparam_without_x_says_the_default_is_not_in_the_space(capsys):
    code, _, err = _run(capsys, ["map", "kahraman1997", "--variables", "reparam", "--grid", "2", *TINY])
    assert code == 2 and err.startswith("gearmod: error: --x: missing: the default tip_mag_pinion is not a parameter "
                                        "of --variables reparam; give --x (one of recess_start,"), err
    code, _, err = _run(capsys, ["map", "kahraman1997", "--variables", "reparam", "--x", "tip_mag_pinion", *TINY])
    assert code == 2 and "--x: unknown parameter 'tip_mag_pinion'" in err  # given by the user: their value named


def test_resume_names_the_misalignment_to_give(capsys, tmp_path):
    out = tmp_path / "run"
    argv = ["optimize", "kahraman1997", "--pop", "4", "--generations", "1", "--out", str(out), *TINY]
    code, _, _ = _run(capsys, [*argv, "--misalignment-um", "15"])
    assert code == 0
    code, _, err = _run(capsys, ["optimize", "kahraman1997", "--resume", str(out), *TINY])
    assert code == 2 and "pair.misalignment_um (stored 15.0, now None)" in err
    assert "give --misalignment-um 15.0 with --resume" in err
    code, _, _ = _run(capsys, ["optimize", "kahraman1997", "--resume", str(out), "--misalignment-um", "15", *TINY])
    assert code == 0
