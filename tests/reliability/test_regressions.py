"""One test per bug the issue-8 fuzzing found (and fixed) in spec/geometry/analysis/cli.

Each test names the input that used to escape as a traceback or a non-finite output.
"""

from __future__ import annotations

import copy
import dataclasses
import json

import pytest

from gearmod.errors import GearmodInputError

from .conftest import builtin_toml, run_cli


def test_tiny_bore_is_refused_not_overflow(tractor):
    """bore_diameter_mm = 4.5e-218 raised OverflowError in compliance.analytical (h_f**2)."""
    from gearmod.spec import parse_case

    d = builtin_toml("tractor28x43")
    d["pinion"]["bore_diameter_mm"] = 4.456596683832688e-218
    with pytest.raises(GearmodInputError, match=r"pinion\.bore_diameter_mm: too small"):
        parse_case(d)
    # the limit r_f/r_i <= 10 leaves the built-in cases (~2 and ~3.5) and the studies' 30..60 mm bores alone
    for b in (30e-3, 60e-3, 8e-3):
        q = dataclasses.replace(tractor, pinion=dataclasses.replace(tractor.pinion, bore_diameter_m=b))
        from gearmod.geometry import pair_geometry

        pair_geometry(q)


def test_huge_torque_is_an_error_not_math_domain_error(kahraman):
    """pair.torque_Nm = 1e300: the kernel returned k_mean < 0 (status 0) and analyze died in sqrt."""
    from gearmod.analysis import analyze
    from gearmod.contact import ContactSettings
    from gearmod.dynamics.inputs import dynamic_inputs

    # refused by analysis._check_physical ("torque_Nm") or by the contact model's own load range
    # ("--torque"), whichever comes first
    with pytest.raises(GearmodInputError, match="torque"):
        analyze(kahraman, None, torque_Nm=1e300, settings=ContactSettings(samples=15, slices=1))
    with pytest.raises(GearmodInputError, match="torque"):
        dynamic_inputs(kahraman, None, torque_Nm=1e300, samples=20)


def test_huge_torque_cli(capsys):
    from .conftest import assert_error_line, run_cli

    assert_error_line(*run_cli(capsys, ["analyze", "kahraman1997", "--samples", "15", "--slices", "1",
                                        "--torque", "1e300", "--json"]), field="torque")


def test_modifications_table_of_wrong_type():
    """modifications = "x" raised AttributeError ('str' object has no attribute 'get')."""
    from gearmod.spec import parse_case

    d = builtin_toml("tractor28x43")
    d["modifications"] = "x"
    with pytest.raises(GearmodInputError, match="modifications: must be a table"):
        parse_case(d)


def test_modifications_extra_key_is_refused():
    """[modifications.pinon] (a typo) was silently ignored."""
    from gearmod.spec import parse_case

    d = builtin_toml("tractor28x43")
    d["modifications"]["pinon"] = copy.deepcopy(d["modifications"]["pinion"])
    with pytest.raises(GearmodInputError, match=r"modifications\.pinon: unknown key"):
        parse_case(d)


def test_relief_type_list_is_refused():
    """type = [1] raised TypeError: unhashable type: 'list'."""
    from gearmod.spec import parse_case

    d = builtin_toml("tractor28x43")
    d["modifications"]["gear"]["tip"]["type"] = [1]
    with pytest.raises(GearmodInputError, match=r"modifications\.gear\.tip\.type"):
        parse_case(d)


def test_relief_deeper_than_module_is_refused(tmp_path, tractor):
    """magnitude_um = 1e300 loaded and gave inf STE harmonics."""
    from gearmod.spec import load_design

    f = tmp_path / "d.toml"
    f.write_text("[pinion.tip]\nstart_roll_deg = 30.0\nmagnitude_um = 1e300\n")
    with pytest.raises(GearmodInputError, match=r"pinion\.tip\.magnitude_um: .* deeper than .*the module"):
        load_design(f, tractor)
    f.write_text("[gear]\ncrowning_um = 1000.1\n")  # the bound is min(module, 1 mm): 1 mm for m = 3 mm
    with pytest.raises(GearmodInputError, match=r"gear\.crowning_um"):
        load_design(f, tractor)
    f.write_text("[gear]\ncrowning_um = 1000.0\n")  # exactly the kernel's 1 mm domain: accepted
    load_design(f, tractor)


def test_design_label_must_be_a_string(tmp_path, tractor):
    from gearmod.spec import load_design

    f = tmp_path / "d.toml"
    f.write_text("label = [1, 2]\n")
    with pytest.raises(GearmodInputError, match=r"design\.label"):
        load_design(f, tractor)


def test_analyze_two_samples_is_an_error(capsys, tractor):
    """analyze --samples 2: 'Mean of empty slice' RuntimeWarning and a NaN harmonic objective."""
    from gearmod.analysis import analyze
    from gearmod.contact import ContactSettings

    from .conftest import assert_error_line, run_cli

    with pytest.raises(GearmodInputError, match="--samples"):
        analyze(tractor, None, settings=ContactSettings(samples=2, slices=1))
    assert_error_line(*run_cli(capsys, ["analyze", "tractor28x43", "--samples", "2"]), field="--samples")
    analyze(tractor, None, settings=ContactSettings(samples=3, slices=1))  # one harmonic: fine


@pytest.mark.parametrize("table, key, value, field", [
    ("pinion", "density_kg_per_mm3", 5e-324, "pinion.density_kg_per_mm3"),  # overflow in r_b²/I
    ("pinion", "youngs_modulus_MPa", 5e-324, "pinion.youngs_modulus_MPa"),  # divide by zero in compliance
    ("pinion", "addendum_modification_mm", 1e300, "pinion.addendum_modification_mm"),  # OverflowError in ISO 6336
    ("pair", "torque_Nm", 1.7976931348623157e308, "pair.torque_Nm"),  # inf Hertz half-width in contact
    ("pair", "torque_Nm", 5e-324, "pair.torque_Nm"),  # zero Hertz half-width: 0/0 in contact._build_mesh
])
def test_implausible_spec_values_are_refused(table, key, value, field):
    from gearmod.spec import parse_case

    d = builtin_toml("tractor28x43")
    d[table][key] = value
    with pytest.raises(GearmodInputError, match=field.replace(".", r"\.")):
        parse_case(d)


@pytest.mark.parametrize("value", [1e308, 1e20, 400.0])
def test_oversized_tip_is_refused_as_a_tip_not_as_a_mass(value):
    """A tip diameter far beyond the tooth: was an OverflowError in the mass check (1e308) or blamed on
    the stated mass_kg (1e20); the geometry check now runs first and names the tip and where the flanks
    meet."""
    from gearmod.geometry import GearGeometry
    from gearmod.spec import parse_case

    d = builtin_toml("kahraman1997")  # states mass_kg and inertia_kg_m2
    d["pinion"]["tip_diameter_mm"] = value
    with pytest.raises(GearmodInputError, match=r"pinion\.tip_diameter_mm: pointed tip") as e:
        parse_case(d)
    g = GearGeometry(parse_case(builtin_toml("kahraman1997")).pinion, "pinion")
    assert f"meet at {2e3 * g.pointed_radius():.3f} mm" in str(e.value)


def test_missing_kernel_is_one_line_and_status_os(capsys, monkeypatch):
    """A kernel not built (or built from other sources) is an installation error: one line naming the
    fix, exit status 3 (OS), not an internal error asking for a bug report."""
    import importlib

    from gearmod import engine
    from gearmod.exit_status import OS

    real = importlib.import_module

    def no_kernel(name, *a, **k):
        if name.endswith("_ext.lsa_kernel"):
            raise ImportError(f"No module named {name!r}")
        return real(name, *a, **k)

    monkeypatch.setattr(engine, "_KERNEL", {})
    monkeypatch.setattr(importlib, "import_module", no_kernel)
    code, out, err = run_cli(capsys, ["analyze", "tractor28x43", "--samples", "15"])
    assert code == OS and out == "", (code, err)
    assert err.count("\n") == 1 and err.startswith("gearmod: error: gearmod's compiled kernel 'lsa_kernel' is not "
                                                    "built: run `pip install -e .`"), err


def test_tiny_given_inertia_is_refused():
    from gearmod.spec import parse_case

    d = builtin_toml("kahraman1997")
    d["gear"]["inertia_kg_m2"] = 5e-324
    with pytest.raises(GearmodInputError, match=r"gear\.inertia_kg_m2"):
        parse_case(d)


def test_polymer_gear_material_is_still_accepted():
    from gearmod.spec import parse_case

    d = builtin_toml("tractor28x43")
    d["gear"]["youngs_modulus_MPa"] = 3000.0  # POM / PA66
    d["gear"]["density_kg_per_mm3"] = 1.4e-6
    parse_case(d)


@pytest.mark.parametrize("sep", ["\r", "\x0b", "\x0c", "\x1c", "\x85", "\u2028", "\r\n"])
def test_error_with_a_line_separator_in_a_key_stays_one_line(capsys, tmp_path, sep):
    """A TOML key holding '\\r' (or another line separator) split the error into two lines."""
    from .conftest import assert_error_line, run_cli, to_toml

    d = builtin_toml("tractor28x43")
    d[f"x{sep}y"] = 1
    f = tmp_path / "c.toml"
    f.write_text(to_toml(d))
    code, out, err = run_cli(capsys, ["show", str(f)])
    assert_error_line(code, out, err, field="case.")


@pytest.mark.parametrize("key, value, field", [
    ("face_width_mm", 6.548415341397778e-307, "gear.face_width_mm"),  # overflow in the Hertz terms (contact.py)
    ("tip_round_radius_mm", 1e-300, "gear.tip_round_radius_mm"),  # overflow in 1/R (contact.py)
    ("face_width_mm", 1e12, "gear.face_width_mm"),
])
def test_gear_dimensions_relative_to_the_module(key, value, field):
    from gearmod.spec import parse_case

    d = builtin_toml("tractor28x43")
    d["gear"][key] = value
    with pytest.raises(GearmodInputError, match=field.replace(".", r"\.")):
        parse_case(d)


@pytest.mark.parametrize("scale", [1e-300, 1e300])
def test_whole_pair_scaled_out_of_range(scale):
    """Every length ×1e300 raised OverflowError (34, 'Numerical result out of range')."""
    from gearmod.spec import parse_case

    d = builtin_toml("tractor28x43")
    d.pop("modifications")
    for tab in ("pinion", "gear"):
        for k in list(d[tab]):
            if k.endswith("_mm"):
                d[tab][k] *= scale
    d["pair"]["centre_distance_mm"] *= scale
    with pytest.raises(GearmodInputError, match=r"module_mm"):
        parse_case(d)


def test_thousands_of_teeth_raise_no_overflow_warning(capsys, tmp_path):
    """`new-case --teeth 2000 3000` then `analyze`: numpy's 'overflow encountered in exp' (the Hertz term's
    load limit, which is then inf) leaked to stderr before the outside-validity line; pytest turns
    warnings into errors, so before the fix this was an internal error."""
    from gearmod.exit_status import OUTSIDE_VALIDITY

    case = tmp_path / "big.toml"
    code, _, err = run_cli(capsys, ["new-case", "--teeth", "2000", "3000", "--module", "3", "--face-width", "20",
                                    "--torque", "300", "--out", case])
    assert code == 0, err
    code, _, err = run_cli(capsys, ["analyze", case, "--samples", "15", "--slices", "1"])
    assert code == OUTSIDE_VALIDITY and "Warning" not in err, err
    assert err.startswith("gearmod: outside the model's validity: pinion: number of teeth z = 2000"), err


def test_dynamics_stiffness_ripple_names_the_options(capsys):
    """At 1e-9 N m the STE is the modifications' alone and k(θ)'s harmonics sum beyond k0: the error was
    named 'stiffness', no option; it now names --torque/--harmonics, the options that change it."""
    from .conftest import assert_error_line

    code, out, err = run_cli(capsys, ["dynamics", "tractor28x43", "--samples", "15", "--points", "3",
                                      "--torque", "1e-9", "--no-progress"])
    assert_error_line(code, out, err, field="--torque/--harmonics")
    assert "ripple" in err and "allows k(θ) <= 0" in err


@pytest.mark.parametrize("kind", ["loop", "broken"])
def test_out_that_is_a_dangling_link_says_so(capsys, tmp_path, kind):
    """--out a symlink loop or a broken link: was 'cannot create X: File exists'."""
    from gearmod.exit_status import OS

    out = tmp_path / "out"
    if kind == "loop":
        (tmp_path / "other").symlink_to(out)
        out.symlink_to(tmp_path / "other")
    else:
        out.symlink_to(tmp_path / "missing" / "deeper")
    code, _, err = run_cli(capsys, ["analyze", "tractor28x43", "--samples", "15", "--slices", "1", "--out", out])
    assert code == OS and "is a symbolic link that leads nowhere" in err and err.count("\n") == 1, err


@pytest.mark.parametrize("value", ["-1e9", "-inf", "-nan", "-Infinity"])
def test_negative_number_in_any_notation_reaches_the_flags_check(capsys, value):
    """argparse reads only '-1' and '-1.5' as negative numbers: '--misalignment-um -1e9' was 'expected one
    argument' (the value taken for an option). Every float notation now reaches the flag's own check."""
    from .conftest import assert_error_line

    code, out, err = run_cli(capsys, ["analyze", "helical28x45", "--samples", "15", "--misalignment-um", value])
    assert_error_line(code, out, err, field="--misalignment-um")
    assert "expected one argument" not in err and "must be a finite number" in err, err


@pytest.mark.parametrize("value", ["-2.5E-3", "-.5e1"])
def test_negative_exponent_notation_is_a_value(capsys, value):
    """A valid negative misalignment in exponent notation runs (it was refused by argparse)."""
    code, out, err = run_cli(capsys, ["analyze", "helical28x45", "--samples", "15", "--json",
                                      "--misalignment-um", value])
    assert code == 0, err
    assert json.loads(out)["misalignment_um"] == float(value)


def test_out_of_range_torque_in_a_list_names_torques(capsys):
    """The contact model checks each load as '--torque'; given as --torques it names --torques."""
    from .conftest import assert_error_line

    for flag, value in (("--torques", "100,1e308"), ("--torque", "1e308")):
        code, out, err = run_cli(capsys, ["analyze", "tractor28x43", "--samples", "15", "--slices", "1",
                                          flag, value])
        assert_error_line(code, out, err, field=flag)
        assert "beyond the range of the contact model" in err, err


@pytest.mark.parametrize("argv, field", [
    (["analyze", "tractor28x43", "--samples", "15", "--robust", "max"], "--robust"),
    (["map", "tractor28x43", "--samples", "15", "--grid", "3", "--robust", "mean"], "--robust"),
    (["optimize", "tractor28x43", "--samples", "15", "--robust", "max"], "--robust"),
    (["dynamics", "tractor28x43", "--samples", "15", "--points", "3", "--torques", "100,200"], "--torques"),
    (["dynamics", "tractor28x43", "--samples", "15", "--points", "3", "--robust", "max"], "--robust"),
    (["optimize", "tractor28x43", "--samples", "15", "--zeta", "0.5"], "--zeta"),
    (["optimize", "tractor28x43", "--samples", "15", "--objective", "both", "--rpm", "1:2"], "--rpm"),
    (["optimize", "tractor28x43", "--samples", "15", "--points", "5"], "--points"),
    (["optimize", "tractor28x43", "--samples", "15", "--metric", "dynamic_factor"], "--metric"),
])
def test_a_flag_the_run_would_ignore_is_refused(capsys, tmp_path, argv, field):
    """These flags were accepted and silently ignored (found by fuzzing negative values: 'optimize --zeta -1e9'
    ran a PPTE optimisation with exit 0). Refused before any computation, nothing written."""
    from .conftest import assert_error_line

    out = tmp_path / "run"
    code, o, err = run_cli(capsys, [*argv, "--out", out])
    assert_error_line(code, o, err, field=field)
    assert not out.exists()


@pytest.mark.parametrize("argv, field", [
    (["dynamics", "tractor28x43", "--rpm", "1:2", "--points", "3"], "--rpm"),
    (["dynamics", "tractor28x43", "--omega", "1e-4:1e-3", "--points", "3"], "--omega"),
    (["optimize", "tractor28x43", "--objective", "dynamic", "--rpm", "1:100", "--points", "3"], "--rpm"),
    (["optimize", "tractor28x43", "--objective", "dynamic", "--omega", "1e-5:1", "--points", "3"], "--omega"),
])
def test_a_speed_too_low_to_integrate_is_refused(capsys, tmp_path, argv, field):
    """'dynamics --rpm 1:2' ran for more than 100 s (a speed's integration grows as 1/Ω²): refused below
    OMEGA_MIN before any integration, naming the flag and the speed."""
    from gearmod.dynamics.sweep import OMEGA_MIN

    from .conftest import assert_error_line

    code, out, err = run_cli(capsys, [*argv, "--no-progress", "--out", tmp_path / "run"])
    assert_error_line(code, out, err, field=field)
    assert f"Ω = {OMEGA_MIN:g}" in err and "quasi-static" in err, err


def test_the_lowest_speed_still_integrates(capsys, tmp_path):
    """A low speed range above OMEGA_MIN still integrates (Ω = 0.011–0.012, about 1.4 s: the bound refuses only the
    ranges whose cost explodes)."""
    code, out, err = run_cli(capsys, ["dynamics", "tractor28x43", "--omega", "0.011:0.012", "--points", "2",
                                      "--sweep", "up", "--serial", "--no-progress", "--json"])
    assert code == 0, err
    pts = json.loads(out)["points"]
    assert len(pts) == 2 and all(p["success"] for p in pts)
