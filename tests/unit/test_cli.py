"""The command line and its JSON contract (docs/contract.md)."""

import json
import subprocess
import sys

import pytest

from gearmod.cli import main

ANALYZE_KEYS = {
    "case", "torque_Nm", "evaluation", "samples_per_cycle", "contact_ratio", "operating_pressure_angle_deg",
    "ppte_um", "ste_mean_um", "ste_harmonics_um", "harmonic_objective_um", "k0_N_per_m", "k_pp_N_per_m",
    "k_harmonics_N_per_m", "equivalent_mass_kg", "omega_n_rad_per_s", "backlash_loa_um",
    "iso6336_c_prime_N_per_mm_um", "max_contact_pressure_MPa", "extended_contact_load_fraction",
    "roll_angles_deg", "positions",
}


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_cases(capsys):
    code, out, _ = run(capsys, "cases", "--json")
    assert code == 0
    assert [c["name"] for c in json.loads(out)["cases"]] == ["helical28x45", "kahraman1997", "tractor28x43"]


def test_show_prints_loadable_toml(capsys, tmp_path):
    code, out, _ = run(capsys, "show", "tractor28x43")
    assert code == 0
    f = tmp_path / "t.toml"
    f.write_text(out)
    code, out2, _ = run(capsys, "show", str(f))
    assert code == 0 and out2 == out


def test_show_plot(capsys, tmp_path):
    png = tmp_path / "mesh.png"
    code, out, _ = run(capsys, "show", "kahraman1997", "--plot", str(png), "--json")
    assert code == 0 and png.stat().st_size > 10_000
    assert json.loads(out)["plot"] == str(png)


@pytest.mark.parametrize("extra", [[], ["--samples", "15"], ["--unmodified", "--torque", "200"]])
def test_analyze_json_keys(capsys, extra):
    code, out, _ = run(capsys, "analyze", "tractor28x43", "--json", *extra)
    assert code == 0
    d = json.loads(out)
    assert ANALYZE_KEYS <= set(d)
    assert len(d["ste_harmonics_um"]) == 7
    assert set(d["roll_angles_deg"]["pinion"]) == {"form", "sap", "lpstc", "pitch", "hpstc", "tip"}
    assert d["evaluation"] == ("sampled" if "--samples" in extra else "converged")
    assert d["samples_per_cycle"] == (15 if "--samples" in extra else None)
    assert all(q["ste_um"] > 0 for q in d["positions"])


def test_analyze_design_file_and_plot(capsys, tmp_path):
    from gearmod.spec import design_to_toml, load_case

    pair = load_case("tractor28x43")
    f = tmp_path / "d.toml"
    f.write_text(design_to_toml(pair.baseline, pair.name))
    png = tmp_path / "a.png"
    code, out, _ = run(capsys, "analyze", "tractor28x43", "--design", str(f), "--json", "--plot", str(png))
    assert code == 0 and png.exists()
    code, base, _ = run(capsys, "analyze", "tractor28x43", "--json")
    assert json.loads(out)["ppte_um"] == json.loads(base)["ppte_um"]


@pytest.mark.parametrize("argv, field", [
    (["analyze", "nonexistent"], "CASE"),
    (["analyze", "tractor28x43", "--torque", "-5"], "--torque"),
    (["analyze", "tractor28x43", "--samples", "1"], "--samples"),
    (["analyze", "tractor28x43", "--stiffness", "magic"], "--stiffness"),
    (["analyze", "tractor28x43", "--design", "/no/such/file.toml"], "--design"),
    (["analyze", "tractor28x43", "--plot", "x.jpeg"], "--plot"),
    (["analyze", "tractor28x43", "--bogus"], "arguments"),
    (["optimize", "tractor28x43", "--algorithm", "simplex"], "--algorithm"),
    (["dynamics", "kahraman1997", "--rpm", "abc"], "--rpm"),
    (["frobnicate"], "arguments"),
])
def test_bad_input_is_one_error_line(capsys, argv, field):
    code, out, err = run(capsys, *argv)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gearmod: error: ")
    assert field in lines[0]
    assert out == ""


def test_entry_points(tmp_path):
    for cmd in ([sys.executable, "-m", "gearmod", "cases"], ["gearmod", "cases"]):
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=120)
        assert r.returncode == 0 and "tractor28x43" in r.stdout
    r = subprocess.run(["gearmod", "analyze", "tractor28x43", "--torque", "nan"], capture_output=True,
                       text=True, cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and r.stderr.startswith("gearmod: error: --torque") and "Traceback" not in r.stderr


def test_shared_option_parsers():
    """torques_of / parse_range live in gearmod.cli_args, used by every CLI module."""
    import argparse

    from gearmod.problems import cli as prob_cli

    from gearmod import cli_args
    from gearmod.dynamics.cli import parse_range as dyn_parse_range
    from gearmod.errors import GearmodInputError

    assert prob_cli.torques_of is cli_args.torques_of
    ns = argparse.Namespace
    assert cli_args.torques_of(ns(torques="300, 470.72", torque=None)) == (300.0, 470.72)
    assert cli_args.torques_of(ns(torques=None, torque=250)) == (250.0,)
    assert cli_args.torques_of(ns(torques=None, torque=None)) is None
    for bad, field in ((ns(torques="1,x", torque=None), "--torques"), (ns(torques="0", torque=None), "--torques"),
                       (ns(torques="100,,200", torque=None), "--torques"),
                       (ns(torques="100,", torque=None), "--torques"),
                       (ns(torques=None, torque=-1.0), "--torque")):
        with pytest.raises(GearmodInputError) as e:
            cli_args.torques_of(bad)
        assert e.value.field == field
    assert cli_args.parse_range("500:22000", "--rpm") == (500.0, 22000.0) == dyn_parse_range("500:22000", "--rpm")
    for text in ("5", "a:b", "3:2", "0:1", "1:inf"):
        with pytest.raises(GearmodInputError) as e:
            cli_args.parse_range(text, "--omega")
        assert e.value.field == "--omega"


def test_dynamics_harmonics_default_from_the_case(capsys):
    """kahraman1997's [analysis] n_harmonics = 5 is the dynamics command's default."""
    code, out, err = run(capsys, "dynamics", "kahraman1997", "--json", "--rpm", "3000:3100", "--points", "2")
    assert code == 0, err
    d = json.loads(out)
    assert [x["n_harmonics"] for x in d["designs"]] == [5]
