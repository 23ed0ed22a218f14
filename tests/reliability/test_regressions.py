"""One test per bug the issue-8 fuzzing found (and fixed) in spec/geometry/analysis/cli.

Each test names the input that used to escape as a traceback or a non-finite output.
"""

from __future__ import annotations

import copy
import dataclasses

import pytest

from gearmod.errors import GearmodInputError

from .conftest import builtin_toml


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
    from gearmod.analysis import analyze, dynamic_inputs
    from gearmod.contact import ContactSettings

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
    with pytest.raises(GearmodInputError, match=r"pinion\.tip\.magnitude_um: .* deeper than the module"):
        load_design(f, tractor)
    f.write_text("[gear]\ncrowning_um = 3000.1\n")
    with pytest.raises(GearmodInputError, match=r"gear\.crowning_um"):
        load_design(f, tractor)
    f.write_text("[gear]\ncrowning_um = 3000.0\n")  # exactly one module: accepted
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
