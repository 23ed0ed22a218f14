"""The slice check beside every analysis and ``--slices auto`` (gearmod.slicing, docs/theory.md#slice-convergence)."""

from __future__ import annotations

import json

import pytest

import gearmod
from gearmod import slicing
from gearmod.cli import main
from gearmod.contact import ContactModel, ContactSettings
from gearmod.errors import GearmodInputError


def test_tolerance_is_the_larger_of_two_percent_and_0_02_um():
    assert slicing.tolerance_um(10.0) == pytest.approx(0.2)
    assert slicing.tolerance_um(0.5) == pytest.approx(0.02)
    assert slicing.tolerance_um(-3.0) == pytest.approx(0.06)


def test_helical_check_is_the_analysis_at_twice_the_slices():
    doc = gearmod.analyze("helical28x45")
    conv = doc["slice_convergence"]
    assert conv["checked"] and conv["slices"] == 10 and conv["slices_check"] == 20
    fine = gearmod.analyze("helical28x45", settings=ContactSettings(slices=20), slice_check=False)
    assert conv["ppte_um_check"] == pytest.approx(fine["ppte_um"], rel=1e-12)
    assert conv["ppte_step_um"] == pytest.approx(fine["ppte_um"] - doc["ppte_um"], rel=1e-12)
    assert conv["k0_step_rel"] == pytest.approx(fine["k0_N_per_m"] / doc["k0_N_per_m"] - 1, abs=1e-12)
    # measured 1.012 -> 0.951 um (docs/theory.md#slice-convergence): beyond max(2 %, 0.02 um)
    assert not conv["converged"] and abs(conv["ppte_step_um"]) > conv["tolerance_um"]
    assert len(doc["numerical_warnings"]) == 1 and "10 to 20 face slices" in doc["numerical_warnings"][0]
    assert fine["slice_convergence"] == {"checked": False, "slices": 20, "reason": "not requested"}
    assert fine["numerical_warnings"] == []


def test_spur_without_lead_modifications_does_not_depend_on_the_slices():
    doc = gearmod.analyze("kahraman1997", settings=ContactSettings(samples=15))
    conv = doc["slice_convergence"]
    assert conv["checked"] and conv["converged"]
    assert abs(conv["ppte_step_um"]) < 1e-9 and abs(conv["k0_step_rel"]) < 1e-12
    assert doc["numerical_warnings"] == []


def test_checks_that_cannot_be_made_say_why(monkeypatch):
    pair = gearmod.load_case("kahraman1997")
    m = ContactModel(pair, ContactSettings(samples=15, slices=150))
    conv = slicing.slice_convergence(m, None, None, 6.3, 2.5e8)
    assert conv == {"checked": False, "slices": 150, "reason": "300 slices are above the limit 200"}
    assert "fe3d" in slicing._refusal(ContactModel(pair, ContactSettings(stiffness="fe3d")), 20)
    assert "oracle" in slicing._refusal(ContactModel(pair, ContactSettings(oracle_stiffness_N_per_m=3e8)), 2)
    big = ContactModel(pair, ContactSettings(samples=65536, slices=100))
    assert "memory" in slicing._refusal(big, 200)

    def refuse(model, mods, torque):  # as the elastic coupling's spring-matrix guard does at 2S
        raise GearmodInputError("--face-coupling", "a 3.1 GiB spring matrix")

    monkeypatch.setattr(slicing, "_objectives", refuse)
    conv = slicing.slice_convergence(ContactModel(pair, ContactSettings(samples=15)), None, None, 6.3, 2.5e8)
    assert not conv["checked"] and conv["reason"] == "20 slices not evaluated: --face-coupling: a 3.1 GiB spring matrix"
    assert slicing.warning(conv) is None


def test_slice_check_argument_is_checked():
    with pytest.raises(GearmodInputError) as e:
        gearmod.analyze("kahraman1997", slice_check="yes")
    assert e.value.field == "slice_check"


def _run(capsys, argv):
    code = main([*argv, "--json", "--no-progress"])
    out = capsys.readouterr().out
    return code, (json.loads(out) if code == 0 else None)


def test_cli_slices_auto_takes_the_first_converged_count(capsys):
    code, doc = _run(capsys, ["analyze", "helical28x45", "--unmodified", "--slices", "auto"])
    assert code == 0
    tried = doc["slices_auto"]
    assert [c["slices"] for c in tried] == [10, 20]
    assert not tried[0]["converged"] and tried[1]["converged"]
    assert doc["slices"] == 20 and doc["slice_convergence"] == tried[1]
    assert doc["numerical_warnings"] == []
    code, doc = _run(capsys, ["analyze", "kahraman1997", "--samples", "15", "--slices", "auto"])
    assert code == 0 and doc["slices"] == 10 and len(doc["slices_auto"]) == 1


def test_cli_default_slices_warn_on_a_helical_pair_and_keep_exit_0(capsys):
    code = main(["analyze", "helical28x45", "--unmodified", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0
    assert "slice check: PPTE" in out and "NOT converged" in out
    assert "warning: unmodified at T1 = 300 N m: the PPTE changes by" in out


def test_cli_torque_list_checks_every_load(capsys):
    code, doc = _run(capsys, ["analyze", "kahraman1997", "--samples", "15", "--slices", "2", "--torques", "100,200"])
    assert code == 0
    assert [r["slice_convergence"]["slices_check"] for r in doc["load_range"]] == [4, 4]


@pytest.mark.parametrize("argv, field", [
    (["--slices", "abc"], "--slices"),
    (["--slices", "1.5"], "--slices"),
    (["--slices", "auto", "--stiffness", "fe3d"], "--slices"),
])
def test_cli_bad_slices_are_refused_naming_the_flag(argv, field, capsys):
    code = main(["analyze", "kahraman1997", *argv, "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and field in err and "Traceback" not in err


def test_optimize_takes_the_slices_records_them_and_refuses_another_on_resume(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["optimize", "kahraman1997", "--generations", "1", "--pop", "4", "--samples", "15", "--out", str(out)]
    code, doc = _run(capsys, [*argv, "--slices", "3"])
    assert code == 0 and doc["settings"]["slices"] == 3
    assert json.loads((out / "spec.json").read_text())["slices"] == 3
    code = main(["optimize", "kahraman1997", "--resume", str(out), "--slices", "4", "--no-progress"])
    assert code == 2 and "--slices: differs from the run being resumed" in capsys.readouterr().err
    # a run without --slices writes no slices key: the identities of runs made before --slices stay valid
    code, doc = _run(capsys, [*argv[:-1], str(tmp_path / "plain")])
    assert code == 0 and doc["settings"]["slices"] == 10
    assert "slices" not in json.loads((tmp_path / "plain" / "spec.json").read_text())
    code, _ = _run(capsys, ["optimize", "kahraman1997", "--resume", str(tmp_path / "plain")])
    assert code == 0


def test_optimize_dynamic_refuses_slices(capsys):
    code = main(["optimize", "kahraman1997", "--objective", "dynamic", "--slices", "20", "--no-progress"])
    assert code == 2 and "--slices" in capsys.readouterr().err


def test_map_slices_auto_resolves_on_the_base_design(capsys):
    code, doc = _run(capsys, ["map", "helical28x45", "--grid", "2", "--samples", "15", "--slices", "auto"])
    assert code == 0
    assert doc["slices"] == doc["slices_auto"][-1]["slices"] >= 10
    code, doc = _run(capsys, ["map", "kahraman1997", "--grid", "2", "--samples", "15", "--slices", "2"])
    assert code == 0 and doc["slices"] == 2 and "slices_auto" not in doc


@pytest.mark.parametrize("bad", [0, 201, 2.5, True, "10"])
def test_runspec_refuses_bad_slices(bad):
    from gearmod.problems.runspec import RunSpec

    with pytest.raises(GearmodInputError) as e:
        RunSpec(case="kahraman1997", slices=bad)
    assert e.value.field == "--slices"


def test_dynamics_takes_the_slices(capsys):
    code, doc = _run(capsys, ["dynamics", "kahraman1997", "--points", "3", "--serial", "--slices", "3"])
    assert code == 0 and doc["slices"] == 3 and "slices_auto" not in doc
    code, doc = _run(capsys, ["dynamics", "helical28x45", "--points", "3", "--serial", "--slices", "auto"])
    assert code == 0 and doc["slices"] == doc["slices_auto"][-1]["slices"] >= 10
    code = main(["dynamics", "kahraman1997", "--points", "3", "--serial", "--slices", "auto", "--stiffness", "fe3d",
                 "--no-progress"])
    assert code == 2 and "gearmod: error: --slices: 'auto' does not apply to --stiffness fe3d" in \
        capsys.readouterr().err


def test_dynamics_checks_its_designs_slices(capsys):
    # the contract lists slice_convergence and numerical_warnings for dynamics too (they were missing until
    # 2026-12-18): helical28x45 at 10 slices is not converged (docs/theory.md#slice-convergence), kahraman1997 is
    code, doc = _run(capsys, ["dynamics", "helical28x45", "--points", "3", "--serial", "--omega", "0.9:1.1"])
    assert code == 0 and doc["slice_convergence"]["checked"] and not doc["slice_convergence"]["converged"]
    assert doc["designs"][0]["slice_convergence"] == doc["slice_convergence"]
    assert doc["numerical_warnings"][0].startswith("baseline at T1 = 300 N m: the PPTE changes by")
    assert main(["dynamics", "helical28x45", "--points", "3", "--serial", "--omega", "0.9:1.1", "--no-progress"]) == 0
    assert "warning: baseline at T1 = 300 N m: the PPTE changes by" in capsys.readouterr().out
    code, doc = _run(capsys, ["dynamics", "kahraman1997", "--points", "3", "--serial", "--omega", "0.9:1.1"])
    assert code == 0 and doc["slice_convergence"]["converged"] and doc["numerical_warnings"] == []


def test_resume_takes_the_runs_own_slices(tmp_path, capsys):
    argv = ["optimize", "helical28x45", "--generations", "1", "--pop", "4", "--samples", "15"]
    auto, plain = tmp_path / "auto", tmp_path / "plain"
    assert _run(capsys, [*argv, "--slices", "auto", "--out", str(auto)])[0] == 0
    assert _run(capsys, [*argv, "--out", str(plain)])[0] == 0
    # auto was resolved when the run started (20 here): --slices auto on --resume is the run's own count
    assert _run(capsys, ["optimize", "helical28x45", "--resume", str(auto), "--slices", "auto"])[0] == 0
    assert _run(capsys, ["optimize", "helical28x45", "--resume", str(auto), "--slices", "20"])[0] == 0
    assert _run(capsys, ["optimize", "helical28x45", "--resume", str(plain), "--slices", "10"])[0] == 0  # the default
    code = main(["optimize", "helical28x45", "--resume", str(plain), "--slices", "20", "--no-progress"])
    assert code == 2 and "--slices: differs from the run being resumed" in capsys.readouterr().err


def test_auto_slices_are_held_to_the_memory_estimate(capsys, tmp_path):
    """--samples 120 --pop 2000 is refused at 20 slices (2.3 GiB); auto resolved to 20 passed the check made at 10."""
    code = main(["optimize", "helical28x45", "--samples", "120", "--pop", "2000", "--slices", "auto", "--out",
                 str(tmp_path / "o"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "--slices auto resolved to 20" in err and "GiB" in err
