"""Settings a researcher passes from Python are checked once, where they are given, with the CLI's limits (found by
a hostile-input review of the Python API, 2026-12-18): a misspelt keyword was dropped by pymoo's Problem (the run went
on converged, at the nominal torque, without the pressure constraint), sizes beyond the CLI's limits ran out of
memory or never ended, and a bad setting of the dynamic problem became the penalty of every design."""

from __future__ import annotations

import numpy as np
import pytest
from gearmod.problems.dynamic import make_dynamic_problem

import gearmod
from gearmod.contact import ContactSettings
from gearmod.errors import GearmodInputError
from gearmod.limits import MAX_POINTS, MAX_SAMPLES


def _refused(f, field):
    with pytest.raises(GearmodInputError) as e:
        f()
    assert e.value.field == field, (e.value.field, e.value.reason)
    return e.value.reason


def test_contact_settings_sizes_and_numpy_integers():
    _refused(lambda: ContactSettings(samples=MAX_SAMPLES + 1), "--samples")
    _refused(lambda: ContactSettings(slices=201), "--slices")
    _refused(lambda: ContactSettings(samples=True), "--samples")
    st = ContactSettings(samples=np.int64(15), slices=np.int32(10))
    assert type(st.samples) is int and st.samples == 15 and type(st.slices) is int and st.slices == 10


@pytest.mark.parametrize("kw, field, hint", [
    (dict(sample=15), "sample", "'samples'"),
    (dict(max_pressure=1000.0), "max_pressure", "'max_pressure_MPa'"),
    (dict(torque_Nm=100.0), "torque_Nm", "'torques_Nm'"),
    (dict(bogus=1), "bogus", None),
])
def test_a_misspelt_problem_keyword_is_refused(kw, field, hint):
    reason = _refused(lambda: gearmod.PPTEProblem("kahraman1997", **kw), field)
    assert "is not a parameter of PPTEProblem nor of pymoo's Problem" in reason
    assert (hint in reason) if hint else ("did you mean" not in reason)


def test_pymoo_keywords_still_pass_through():
    p = gearmod.PPTEProblem("kahraman1997", samples=15, replace_nan_values_by=None)
    assert p.samples == 15


def test_problem_samples_above_the_limit_are_refused():
    _refused(lambda: gearmod.PPTEProblem("kahraman1997", samples=MAX_SAMPLES + 1), "--samples")


@pytest.fixture(scope="module")
def base():
    return make_dynamic_problem("kahraman1997", n_points=4)


@pytest.mark.parametrize("kw, field", [
    (dict(zeta=-0.1), "zeta"), (dict(zeta=5.0), "zeta"), (dict(sigma_per_m=0.0), "sigma_per_m"),
    (dict(smoothing="x"), "smoothing"), (dict(n_harmonics=-1), "n_harmonics"), (dict(n_harmonics=10**6), "n_harmonics"),
    (dict(n_harmonics=0), "n_harmonics"), (dict(directions=()), "directions"), (dict(directions="up"), "directions"),
    (dict(settings="x"), "settings"), (dict(bogus=1), "bogus"), (dict(n_points=MAX_POINTS + 1), "n_points"),
    (dict(rpm_range=(500.0,)), "rpm_range"),
])
def test_dynamic_problem_settings_are_refused_at_construction(base, kw, field):
    args = {"n_points": 4, "rpm_range": (500.0, 22000.0), "omega_range": None, **kw}
    _refused(lambda: gearmod.DynamicDesignProblem(base.inputs_for_design, base.xl, base.xu, **args), field)


def test_dynamic_problem_does_not_evaluate_outside_its_bounds(base):
    out = base.evaluate(np.vstack([base.xu + 10.0, 0.5 * (base.xl + base.xu)]), return_as_dictionary=True)
    assert out["F"][0, 0] == base.penalty and out["G"][0, 0] == 1.0 and "outside" in out["reason"][0]
    assert out["G"][1, 0] == 0.0 and 0.0 < out["F"][1, 0] < base.penalty


@pytest.mark.parametrize("kw, field", [(dict(torque_Nm=float("nan")), "torque_Nm"), (dict(torque_Nm=-1.0), "torque_Nm"),
                                       (dict(samples=MAX_SAMPLES + 1), "--samples")])
def test_make_dynamic_problem_refuses_bad_settings(kw, field):
    _refused(lambda: make_dynamic_problem("kahraman1997", **kw), field)


def test_analyze_takes_any_real_torque_and_checks_a_given_slice_check():
    # np.float32 was refused under the wrong field ('iso6336.F_m/b'), a Fraction as "not > 0"; a slice_check dict
    # without the check's keys was copied into the result
    from fractions import Fraction

    pair = gearmod.load_case("kahraman1997")
    ref = gearmod.analyze(pair, torque_Nm=470.0, slice_check=False)["ppte_um"]
    for t in (np.float32(470.0), Fraction(470), np.int64(470)):
        assert gearmod.analyze(pair, torque_Nm=t, slice_check=False)["ppte_um"] == pytest.approx(ref, rel=1e-12)
    _refused(lambda: gearmod.analyze(pair, slice_check={"a": 1}), "slice_check")


def test_containers_and_paths_of_the_wrong_kind_are_refused(tmp_path):
    pair = gearmod.load_case("kahraman1997")
    pr = gearmod.PPTEProblem(pair, samples=15)
    x0 = 0.5 * (pr.xl + pr.xu)
    _refused(lambda: gearmod.PPTEProblem(pair, torques_Nm=400), "--torques")  # was a TypeError
    _refused(lambda: gearmod.PPTEProblem(pair, torques_Nm="400"), "--torques")  # was read as '4', '0', '0'
    _refused(lambda: gearmod.load_design(None, pair), "--design")
    _refused(lambda: pr.x_from_design(None), "--design")
    _refused(lambda: pr.write_design(np.vstack([x0, x0]), tmp_path / "a.toml"), "x")  # was a broadcast error
    _refused(lambda: pr.write_design(x0, tmp_path), "path")  # a folder: was IsADirectoryError
    assert pr.write_design(x0, tmp_path / "d.toml").read_text().startswith("case = \"kahraman1997\"")


def test_a_harris_family_beyond_the_bounds_is_said(tmp_path, capsys):
    """relief_scale s times the base design's magnitudes was clipped at the design space's bound (40 µm) without a
    word: the 's = 2' curve of a 30 µm design was the 40 µm design's."""
    import json
    import re

    from gearmod.cli import main

    assert main(["show", "tractor28x43"]) == 0
    text = capsys.readouterr().out
    mods = re.sub(r"\[modifications\.", "[", text[text.index("[modifications"):])
    d = tmp_path / "d30.toml"
    d.write_text('case = "tractor28x43"\nlabel = "m30"\n' + re.sub(r"magnitude_um = [0-9.]+", "magnitude_um = 30.0",
                                                                   mods), encoding="utf-8")
    assert main(["map", "tractor28x43", "--x", "torque", "--design", str(d), "--grid", "3", "--samples", "15",
                 "--json", "--no-progress"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert any(w.startswith("relief_scale: from s = 2 ") and "clipped" in w for w in doc["map_warnings"])
    assert main(["map", "tractor28x43", "--x", "torque", "--grid", "3", "--samples", "15", "--json",
                 "--no-progress"]) == 0
    assert not any("relief_scale" in w for w in json.loads(capsys.readouterr().out)["map_warnings"])


def test_harris_map_loads_and_robust_and_a_design_maps_loads(capsys):
    """A Harris map's --robust was accepted and ignored (its loads are the x axis), unsorted --torques drew curves
    that doubled back (and its report was refused); a design map did not say which loads it was evaluated at."""
    import json

    from gearmod.cli import main

    base = ["map", "tractor28x43", "--grid", "2", "--samples", "15", "--no-progress"]
    assert main([*base, "--x", "torque", "--torques", "100,200,300", "--robust", "max"]) == 2
    assert "gearmod: error: --robust: does not apply to a Harris map" in capsys.readouterr().err
    assert main([*base, "--x", "torque", "--torques", "300,100,200"]) == 2
    assert "gearmod: error: --torques: a Harris map's loads are its x axis" in capsys.readouterr().err
    assert main([*base, "--torques", "200,300", "--robust", "max", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["torques_Nm"] == [200.0, 300.0] and doc["robust"] == "max"
    assert main([*base, "--torque", "200"]) == 0
    assert "  at T1 = 200 N m\n" in capsys.readouterr().out
