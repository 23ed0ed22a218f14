"""A --design whose parts the design space holds at other values is refused, not silently replaced
(DesignSpace.held_changes; docs/theory.md#lead-design-spaces)."""

from __future__ import annotations

import pytest
from gearmod.problems.variables import make_space

import gearmod
from gearmod.cli import main
from gearmod.spec import load_design

TINY = ["--samples", "15", "--no-progress"]


@pytest.fixture
def crowned(tmp_path):
    f = tmp_path / "crowned.toml"
    f.write_text('case = "helical28x45"\nlabel = "crowned"\n[pinion]\ncrowning_um = 15.0\n'
                 'end_relief_I_um = 5.0\nend_relief_I_length_mm = 4.0\nend_relief_type = "parabolic"\n'
                 '[gear]\ncrowning_um = 15.0\n')
    return f


def test_held_changes_name_what_each_space_would_replace(crowned):
    pair = gearmod.load_case("helical28x45")
    m = load_design(crowned, pair)
    eight = make_space(pair, "8").held_changes(m)
    assert len(eight) == 2 and "pinion's lead" in eight[0] and "crowning 15 um where the run holds crowning 0 um" \
        in eight[0] and "end_relief_type parabolic where the run holds linear" in eight[0]
    assert "gear's lead" in eight[1]
    lead = make_space(pair, "lead").held_changes(m)  # the lead is varied; the end-relief type is not
    assert lead == [lead[0]] and "end_relief_type parabolic" in lead[0] and "crowning" not in lead[0]
    pin = make_space(pair, "lead-pinion").held_changes(m)
    assert len(pin) == 2 and "gear's lead" in pin[1]


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43", "helical28x45"])
@pytest.mark.parametrize("key", ["8", "10", "reparam", "lead", "lead-pinion"])
def test_the_baseline_and_every_decoded_design_are_held_as_they_are(case, key):
    pair = gearmod.load_case(case)
    assert make_space(pair, key).held_changes(pair.baseline) == []
    space = make_space(pair, key, "parabolic")
    x = 0.5 * (space.xl + space.xu)
    assert space.held_changes(space.to_modifications(x)) == []


def test_a_relief_kind_other_than_relief_s_is_a_held_change():
    """A parabolic design evaluated under the default --relief linear ran as linear (another PPTE, exit 0)."""
    pair = gearmod.load_case("tractor28x43")
    para = make_space(pair, "8", "parabolic")
    m = para.to_modifications(0.5 * (para.xl + para.xu))
    out = make_space(pair, "8").held_changes(m)
    assert len(out) == 2 and "tip relief parabolic where the run holds linear (--relief)" in out[0]
    assert make_space(pair, "8").held_changes(pair.baseline) == []
    assert "root relief linear where the run holds parabolic" in para.held_changes(pair.baseline)[0]


def test_a_zero_magnitude_relief_does_not_count():
    pair = gearmod.load_case("tractor28x43")
    space = make_space(pair, "8")
    m = space.to_modifications(space.baseline_x())
    import dataclasses

    g = dataclasses.replace(m.pinion, end_kind=2)  # parabolic end relief of zero magnitude: no removal
    assert space.held_changes(dataclasses.replace(m, pinion=g)) == []


@pytest.mark.parametrize("argv", [
    ["optimize", "helical28x45", "--algorithm", "sweep"],
    ["optimize", "helical28x45", "--algorithm", "cmaes", "--evals", "4"],
    ["map", "helical28x45", "--grid", "2"],
    ["map", "helical28x45", "--grid", "2", "--variables", "lead-pinion"],
])
def test_cli_refuses_a_design_it_would_not_keep(argv, crowned, tmp_path, capsys):
    code = main([*argv, "--design", str(crowned), "--out", str(tmp_path / "o"), *TINY])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("gearmod: error: --design: design 'crowned': the pinion's lead"), err
    assert "Traceback" not in err


def test_cli_keeps_a_design_of_the_space(tmp_path, capsys):
    f = tmp_path / "lead.toml"
    f.write_text('case = "helical28x45"\n[pinion]\ncrowning_um = 12.0\n[gear]\ncrowning_um = 3.0\n')
    code = main(["map", "helical28x45", "--grid", "2", "--variables", "lead", "--design", str(f), "--json", *TINY])
    import json

    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["base_params"]["crowning_pinion"] == pytest.approx(12.0)
