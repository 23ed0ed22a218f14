"""Hostile inputs of the fuzz report (items 3, 4, 6, 7, 8, 11, 13, 16, 17): each class is an input error (exit 2) or
an output error (exit 3) with one line naming the field or flag, never an internal error
(docs/contract.md#exit-status).

- 8: a resumed run's ``spec.json`` is checked as a fresh run's flags are (problems.runspec.check_stored): its
  ``start`` (length, finite numbers; clipped into the bounds as a fresh start is) and the size limits of
  gearmod.limits, named ``--resume: DIR/spec.json: <key> ...``;
- 16: every independent field error of a [pinion]/[gear] table is reported at once;
- 17: ``new-case --out`` names the user's path, never the hidden temporary file; a ``--scatter`` item with two
  distributions or a repeated option is refused;
- review leftovers: a path the results name that is not valid UTF-8 is refused naming its flag
  (gearmod.paths.check_utf8_path); ``new-case --out`` in a missing folder is refused, the folder not created;
  ``problems.runspec`` uses the public ``gearmod.spec_types.is_finite_number``.

The commands run in this process (``gearmod.cli.main``, as tests/unit/test_cli.py does), except where the test
is about stderr itself (raw NumPy warnings), which runs ``python -m gearmod`` with a timeout.
"""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import shutil
import subprocess
import sys
from argparse import Namespace
from pathlib import Path

import pytest

from gearmod.cli import main
from gearmod.errors import GearmodInputError

BIG = "1" + "0" * 400  # an integer too large for a float
HUGE = "1" + "0" * 5000  # longer than Python's 4300-digit int-string limit
TINY_OPT = ("--pop", "4", "--generations", "1", "--samples", "16", "--no-progress")


def run(capsys, *argv):
    capsys.readouterr()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def error_lines(code, err, status=2) -> list[str]:
    """The stderr lines (each ``gearmod: error: ...``) of a refusal with exit ``status``."""
    assert code == status, err[-2000:]
    assert "internal error" not in err and "Traceback" not in err, err
    lines = err.strip("\n").splitlines()
    assert all(x.startswith("gearmod: error: ") for x in lines), lines
    return [x.removeprefix("gearmod: error: ") for x in lines]


def assert_error(code, err, field, status=2) -> str:
    """Exit ``status``, one line ``gearmod: error: <field>...``, no internal error; the line without its prefix."""
    lines = error_lines(code, err, status)
    assert len(lines) == 1 and lines[0].startswith(field), lines
    return lines[0]


@pytest.fixture(scope="module")
def opt_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile") / "runA"
    assert main(["optimize", "tractor28x43", *TINY_OPT, "--out", str(d)]) == 0
    return d


@pytest.fixture(scope="module")
def map_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("hostile") / "runM"
    assert main(["map", "tractor28x43", "--x", "tip_start_pinion", "--grid", "2", "--samples", "16",
                 "--no-progress", "--out", str(d)]) == 0
    return d


def _edit_json(p: Path, edit, raw=None) -> dict:
    """Edit the JSON file ``p`` by ``edit(d)``; ``raw`` replaces JSON strings by literal text (NaN, an integer JSON
    allows but a float cannot hold). Returns the edited document."""
    d = json.loads(p.read_text())
    edit(d)
    text = json.dumps(d)
    for k, v in (raw or {}).items():
        text = text.replace(json.dumps(k), v)
    p.write_text(text)
    return d


def _damaged_record(src, dst, edit, raw=None):
    """A copy of run folder ``src`` whose record.json is edited by ``edit(d)`` (:func:`_edit_json`)."""
    shutil.copytree(src, dst)
    _edit_json(dst / "record.json", edit, raw)
    return dst


# --------------------------------------------------------------------------- item 1 (fuzz §4)
@pytest.mark.parametrize("old, new, field", [
    ("torque_Nm = 470.72", f"torque_Nm = {BIG}", "pair.torque_Nm"),
    ("teeth = 28", f"teeth = {BIG}", "pinion.teeth"),
    ("torque_Nm = 470.72", f"torque_Nm = {HUGE}", "pair.torque_Nm"),  # tomllib's own ValueError
    ("crowning_um = 15.0", f"crowning_um = {BIG}", "modifications.pinion.crowning_um"),
])
def test_huge_integer_in_a_spec_names_the_field(capsys, tmp_path, spec_text, old, new, field):
    assert old in spec_text
    f = tmp_path / "big.toml"
    f.write_text(spec_text.replace(old, new, 1))
    code, out, err = run(capsys, "analyze", f, "--samples", "16")
    assert_error(code, err, f"{field}: must be a finite number")
    assert out == ""


@pytest.mark.parametrize("key, value, field", [
    ("crowning_um", BIG, "pinion.crowning_um"),
    ("crowning_um", HUGE, "pinion.crowning_um"),
])
def test_huge_integer_in_a_design_file_names_the_field(capsys, tmp_path, key, value, field):
    f = tmp_path / "d.toml"
    f.write_text(f'case = "tractor28x43"\n\n[pinion]\n{key} = {value}\n')
    code, _, err = run(capsys, "analyze", "tractor28x43", "--samples", "16", "--design", f)
    assert_error(code, err, f"{field}: must be a finite number")


def test_huge_integer_new_case_teeth_names_the_flag(capsys, tmp_path):
    out = tmp_path / "nc.toml"
    code, _, err = run(capsys, "new-case", "--teeth", BIG, "40", "--module", "2", "--face-width", "20",
                       "--torque", "100", "--out", out)
    assert_error(code, err, "--teeth: must be a finite number")
    assert not out.exists()


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["best"].__setitem__("ppte_um", "__BIG__"), "record.json:best.ppte_um"),
    (lambda d: d["best"]["params"].__setitem__("tip_mag_pinion", "__BIG__"), "record.json:best.params.tip_mag_pinion"),
    (lambda d: d["history"]["best"].__setitem__(0, "__BIG__"), "record.json:history.best[0]"),
    (lambda d: d["history"]["n_evals"].__setitem__(0, "__BIG__"), "record.json:history.n_evals[0]"),
    (lambda d: d.__setitem__("history", [{"n_evals": "__BIG__", "best": 1.0}]), "record.json:history[0].n_evals"),
])
def test_huge_integer_in_a_run_record_names_the_key(capsys, tmp_path, opt_run, edit, field):
    run_dir = _damaged_record(opt_run, tmp_path / "rc", edit, raw={"__BIG__": BIG})
    code, _, err = run(capsys, "report", run_dir, "--out", tmp_path / "r.html")
    assert_error(code, err, f"{field}: ")
    assert "too large for a float" in err
    assert not (tmp_path / "r.html").exists()


# --------------------------------------------------------------------------- item 2 (fuzz §6)
@pytest.mark.parametrize("edit, raw, field", [
    (lambda d: d["settings"].__setitem__("torques_Nm", 5), None, "record.json:settings.torques_Nm"),
    (lambda d: d["settings"].__setitem__("relief", ["linear"]), None, "record.json:settings.relief"),
    (lambda d: d["settings"].__setitem__("bounds", [{"name": "x", "unit": ["u"], "lower": 0, "upper": 1}]),
     None, "record.json:settings.bounds[0].unit"),
    (lambda d: d["settings"].__setitem__("bounds", [{"name": "x", "unit": "u", "lower": "a", "upper": None}]),
     None, "record.json:settings.bounds[0].lower"),
    (lambda d: d["settings"].__setitem__("torques_Nm", ["__INF__"]), {"__INF__": "1e400"},
     "record.json:settings.torques_Nm[0]"),
    (lambda d: d["settings"].__setitem__("torques_Nm", [0]), None, "record.json:settings.torques_Nm[0]"),
    (lambda d: d["settings"].__setitem__("torques_Nm", [470.72, -470]), None, "record.json:settings.torques_Nm[1]"),
    (lambda d: d["settings"].__setitem__("torques_Nm", []), None, "record.json:settings.torques_Nm"),
])
def test_record_settings_of_the_wrong_type_name_the_key(capsys, tmp_path, opt_run, edit, raw, field):
    run_dir = _damaged_record(opt_run, tmp_path / "rc", edit, raw=raw)
    code, out, err = run(capsys, "report", run_dir, "--out", tmp_path / "r.html")
    assert_error(code, err, f"{field}: ")
    assert out == "" and not (tmp_path / "r.html").exists()


# --------------------------------------------------------------------------- item 3 (fuzz §7)
@pytest.mark.parametrize("argv", [
    ["optimize", "tractor28x43", "--pop", "4", "--generations", "1", "--samples", "2", "--no-progress"],
    ["map", "tractor28x43", "--x", "torque", "--grid", "2", "--samples", "2", "--no-progress"],
])
def test_two_samples_refused_naming_samples_without_warnings(tmp_path, argv):
    """2 samples resolve no STE harmonic: refused before any computation (as analyze does), one line on
    stderr and no NumPy warning; no file written and no folder left behind (cli._drop_empty_out)."""
    out = tmp_path / "S2"
    env = {**os.environ, "PYTHONWARNINGS": "default"}
    p = subprocess.run([sys.executable, "-m", "gearmod", *argv, "--out", str(out)], capture_output=True,
                       text=True, timeout=120, env=env, cwd=tmp_path)
    assert_error(p.returncode, p.stderr, "--samples: must be an integer >= 3")
    assert p.stdout == "" and not out.exists()


# --------------------------------------------------------------------------- item 4 (fuzz §3)
def test_torques_count_is_bounded(capsys):
    from gearmod.limits import MAX_TORQUES, check_size_flags

    many = ",".join(str(100 + i) for i in range(MAX_TORQUES + 1))
    code, out, err = run(capsys, "analyze", "tractor28x43", "--samples", "16", "--slices", "2", "--no-progress",
                         f"--torques={many}")
    assert_error(code, err, "--torques: ")
    assert str(MAX_TORQUES) in err and len(err) < 300 and out == ""
    check_size_flags(Namespace(torques=",".join(["100"] * MAX_TORQUES)))  # at the bound: accepted


# --------------------------------------------------------------------------- item 5 (fuzz §11)
def test_report_out_is_a_file_that_is_replaced(capsys, tmp_path, map_run):
    html = tmp_path / "x.HTML"
    for _ in range(2):  # the second time the file exists: replaced, as RUN_DIR/report.html is
        code, _, err = run(capsys, "report", map_run, "--out", html)
        assert code == 0, err
    assert html.stat().st_size > 10_000
    code, _, err = run(capsys, "report", map_run, "--out", map_run / "report.html")
    assert code == 0, err
    code, _, err = run(capsys, "report", map_run, "--out", map_run / "report.html")
    assert code == 0, err
    # a folder at the path: bad input (exit 2); a device (a link to /dev/null): never replaced, exit 3
    code, _, err = run(capsys, "report", map_run, "--out", tmp_path)
    assert_error(code, err, "--out: ", status=2)
    dev = tmp_path / "dev.html"
    dev.symlink_to(os.devnull)
    code, _, err = run(capsys, "report", map_run, "--out", dev)
    assert_error(code, err, "--out: ", status=3)
    assert dev.is_symlink() and os.path.realpath(dev) == os.devnull
    # a file that cannot be written: an output error, exit 3 (the contract's table and the report guide)
    code, _, err = run(capsys, "report", map_run, "--out", "/proc/gearmod-hostile.html")
    assert_error(code, err, "--out: ", status=3)


# --------------------------------------------------------------------------- item 6 (fuzz §13)
@pytest.mark.parametrize("backlash", ["0", "1e-9", "-0.0", "1e-6"])
def test_new_case_backlash_below_the_written_precision_is_refused(capsys, tmp_path, backlash):
    out = tmp_path / "b.toml"
    code, _, err = run(capsys, "new-case", "--teeth", "20", "40", "--module", "2", "--face-width", "20",
                       "--torque", "100", "--backlash", backlash, "--out", out)
    assert_error(code, err, "--backlash: ")
    assert not out.exists()


def test_new_case_spec_is_validated_as_written(capsys, tmp_path, monkeypatch):
    """The smallest backlash accepted gives a spec analyze accepts; a written text that no longer validates
    (here its centre distance rounded down to the no-backlash one) is refused naming the option."""
    argv = ["new-case", "--teeth", "20", "40", "--module", "2", "--face-width", "20", "--torque", "100",
            "--backlash", "1e-5"]
    out = tmp_path / "b.toml"
    code, _, err = run(capsys, *argv, "--out", out)
    assert code == 0, err
    code, _, err = run(capsys, "analyze", out, "--samples", "16", "--slices", "2", "--no-progress")
    assert code == 0, err

    import gearmod.spec as spec

    written = spec.case_to_toml

    def rounded_down(pair):
        return written(pair).replace("centre_distance_mm = 60.000015", "centre_distance_mm = 60.0")

    monkeypatch.setattr(spec, "case_to_toml", rounded_down)
    out2 = tmp_path / "b2.toml"
    code, _, err = run(capsys, *argv, "--out", out2)
    assert_error(code, err, "--shift/--backlash (pair.centre_distance_mm): ")
    assert not out2.exists()


# --------------------------------------------------------------------------- item 8: spec.json on --resume
@pytest.fixture(scope="module")
def keyed_run(tmp_path_factory):
    """A tiny ga run folder, made with a checkpoint key of this module (never the user's own)."""
    base = tmp_path_factory.mktemp("hostile_more")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARMOD_CHECKPOINT_KEY", str(base / "checkpoint.key"))
        assert main(["optimize", "tractor28x43", *TINY_OPT, "--out", str(base / "runA")]) == 0
        yield base / "runA"


def forged(src: Path, dst: Path, edit, raw: dict | None = None) -> Path:
    """A copy of run folder ``src`` whose spec.json is edited by ``edit(d)`` (``raw`` replaces JSON strings by
    literal text, e.g. NaN), with its identity rebuilt to match and no checkpoint or record: the legal state of
    a run that died before its first checkpoint (the fuzz report's forge.py)."""
    from gearmod.problems.identity import run_identity, write_identity
    from gearmod.problems.runspec import RunSpec

    shutil.copytree(src, dst)
    for name in ("checkpoint.pkl", "record.json", ".gearmod.lock"):
        (dst / name).unlink(missing_ok=True)
    d = _edit_json(dst / "spec.json", edit, raw)
    try:  # an identity that matches the forged spec, where the spec can be built at all
        write_identity(dst, run_identity(RunSpec.from_json(d)))
    except (GearmodInputError, TypeError, ValueError, OverflowError):
        pass
    return dst


def _cmaes(start):
    def edit(d):
        d.update(algorithm="cmaes", encoding="real", generations=None, evals=8, start=start)
    return edit


@pytest.mark.parametrize("start, raw", [
    ([1, 2, 3], None),  # a wrong length: a broadcasting error before
    (["nan"] * 8, {"nan": "NaN"}),  # NaN: "argument of inverse must be within the given bounds"
    (["a"] * 8, None),  # "could not convert string to float"
    ("abcdefgh", None),
    (5, None),
    ([True] * 8, None),
    ([{"x": 1}] * 8, None),
    (["big"] * 8, {"big": "1" + "0" * 400}),  # an integer beyond the float range
    ([1.0] * 9, None),
])
def test_resumed_start_is_checked(capsys, tmp_path, monkeypatch, keyed_run, start, raw):
    monkeypatch.setenv("GEARMOD_CHECKPOINT_KEY", str(tmp_path / "key"))
    d = forged(keyed_run, tmp_path / "C", _cmaes(start), raw)
    code, out, err = run(capsys, "optimize", "tractor28x43", "--resume", d, "--no-progress")
    line = assert_error(code, err, "--resume")
    assert line.startswith(f"--resume: {d / 'spec.json'}: start must be 8 finite numbers"), line
    assert out == ""


def test_resumed_start_outside_the_bounds_is_clipped_as_a_fresh_start(capsys, tmp_path, monkeypatch, keyed_run):
    monkeypatch.setenv("GEARMOD_CHECKPOINT_KEY", str(tmp_path / "key"))
    d = forged(keyed_run, tmp_path / "C", _cmaes([1e6, -1e6] * 4))
    code, out, err = run(capsys, "optimize", "tractor28x43", "--resume", d, "--no-progress", "--json")
    assert code == 0, err[-2000:]
    assert json.loads(out)["algorithm"] == "cmaes"


@pytest.mark.parametrize("edit, message", [
    ({"samples": 100000}, "samples 100000 is above the limit 65536"),
    ({"pop": 20000}, "pop 20000 is above the limit 10000"),
    ({"generations": 10**7}, "generations 10000000 is above the limit 1000000"),
    ({"generations": None, "evals": 10**9}, "evals 1000000000 is above the limit 100000000"),
    ({"torques_Nm": [470.72] * 500}, "torques_Nm 500 loads are above the limit 401"),
    ({"samples": 60000, "pop": 100}, "samples × pop needs about"),  # the memory estimate
    ({"options": {"points": 5000}}, "options.points 5000 is above the limit 2000"),
    ({"options": {"harmonics": 60}}, "options.harmonics 60 is above the limit 50"),
])
def test_resumed_spec_gets_the_size_limits_of_a_fresh_run(capsys, tmp_path, monkeypatch, keyed_run, edit, message):
    monkeypatch.setenv("GEARMOD_CHECKPOINT_KEY", str(tmp_path / "key"))
    d = forged(keyed_run, tmp_path / "C", lambda s: s.update(edit))
    code, out, err = run(capsys, "optimize", "tractor28x43", "--resume", d, "--no-progress")
    line = assert_error(code, err, "--resume")
    assert line.startswith(f"--resume: {d / 'spec.json'}: {message}"), line


def test_read_spec_checks_the_stored_spec_through_the_api(tmp_path, keyed_run):
    from gearmod.problems.checkpoint import read_spec

    d = forged(keyed_run, tmp_path / "C", lambda s: s.update(samples=100000))
    with pytest.raises(GearmodInputError) as e:
        read_spec(d)
    assert e.value.field == "--resume" and "samples 100000" in e.value.reason


# --------------------------------------------------------------------------- item 16: every gear-table error
def _edited(spec_text, tmp_path, *edits) -> Path:
    s = spec_text
    for old, new in edits:
        assert old in s, old
        s = s.replace(old, new, 1)  # the first occurrence: the [pinion] table
    p = tmp_path / "case.toml"
    p.write_text(s)
    return p


@pytest.mark.parametrize("edits, expected", [
    ([("poisson_ratio = 0.3", "poisson_ratio = 0.7"), ("face_width_mm = 27.0", "face_width_mm = -1.0")],
     ["pinion.poisson_ratio: must be in [0, 0.5), got 0.7", "pinion.face_width_mm: must be > 0, got -1"]),
    ([("teeth = 28", "teeth = -1"), ("poisson_ratio = 0.3", "poisson_ratio = 0.7")],
     ["pinion.teeth: must be >= 6, got -1", "pinion.poisson_ratio: must be in [0, 0.5), got 0.7"]),
    ([("teeth = 28", "teeth = 28.5"), ("youngs_modulus_MPa = 206000.0", "youngs_modulus_MPa = 206")],
     ["pinion.teeth: must be an integer, got 28.5", "pinion.youngs_modulus_MPa: 206 MPa is not a gear material"]),
    ([("root_diameter_mm = 79.1", "root_diameter_mm = 100.0"),
      ("density_kg_per_mm3 = 7.85e-06", "density_kg_per_mm3 = 1.0"),
      ("hob_tip_radius_mm = 0.9", "hob_tip_radius_mm = -0.9")],
     ["pinion.density_kg_per_mm3: 1e+09 kg/m^3 is not a gear material", "pinion.hob_tip_radius_mm: must be >= 0",
      "pinion.root_diameter_mm: must be smaller than the tip diameter"]),
    ([("tip_diameter_mm = 93.1", 'tip_diameter_mm = "x"\nxx = 1'), ("pressure_angle_deg = 20.0",
                                                                    "pressure_angle_deg = 60.0")],
     ["pinion.xx: unknown key", "pinion.tip_diameter_mm: must be a number, got str 'x'",
      "pinion.pressure_angle_deg: must be between 5 and 40 degrees"]),
])
def test_every_independent_error_of_a_gear_table_is_reported(capsys, tmp_path, spec_text, edits, expected):
    p = _edited(spec_text, tmp_path, *edits)
    code, out, err = run(capsys, "analyze", p, "--samples", "16", "--no-progress")
    lines = error_lines(code, err)
    assert len(lines) == len(expected), lines
    for line, want in zip(lines, expected, strict=True):  # in the order of the table's checks
        assert line.startswith(want), (line, want)


def test_a_check_that_depends_on_an_invalid_field_is_skipped(capsys, tmp_path, spec_text):
    # the face width is checked in modules: with the module invalid it is not reported as a second error
    p = _edited(spec_text, tmp_path, ("module_mm = 3.0", "module_mm = 3000.0"))
    code, out, err = run(capsys, "analyze", p, "--samples", "16", "--no-progress")
    lines = error_lines(code, err)
    assert [x.split(":")[0] for x in lines] == ["pinion.module_mm"], lines


def test_errors_of_both_gear_tables_and_other_tables_are_all_reported(capsys, tmp_path, spec_text):
    s = spec_text.replace("poisson_ratio = 0.3", "poisson_ratio = 0.7").replace("teeth = 43", "teeth = 4")
    s = s.replace("face_width_mm = 27.0", "face_width_mm = -1.0")
    p = tmp_path / "case.toml"
    p.write_text(s)
    code, out, err = run(capsys, "analyze", p, "--samples", "16", "--no-progress")
    fields = [x.split(":")[0] for x in error_lines(code, err)]
    assert fields == ["pinion.poisson_ratio", "pinion.face_width_mm", "gear.teeth", "gear.poisson_ratio"], fields


def test_a_gear_built_in_python_reports_every_independent_error():
    import math

    from gearmod.spec import SpecErrors, load_case

    g = load_case("tractor28x43").pinion
    with pytest.raises(SpecErrors) as e:
        dataclasses.replace(g, teeth=5, pressure_angle_rad=math.radians(60))
    assert [x.field for x in e.value.errors] == ["teeth", "pressure_angle_deg"]


# --------------------------------------------------------------------------- item 17a: new-case --out
NEW_CASE = ("new-case", "--teeth", "20", "30", "--module", "3", "--face-width", "20", "--torque", "100")


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs /proc")
def test_new_case_out_that_cannot_be_written_names_the_flag_and_path(capsys):
    code, out, err = run(capsys, *NEW_CASE, "--out", "/proc/x.toml")
    line = assert_error(code, err, "--out", status=3)
    assert line.startswith("--out: cannot write /proc/x.toml: ") and ".tmp" not in line, line


def test_new_case_write_error_never_names_the_temporary_file(capsys, tmp_path, monkeypatch):
    import gearmod.io

    def full(path, text):
        raise OSError(errno.ENOSPC, "No space left on device", str(Path(path).parent / ".d.toml.abc123.tmp"))

    monkeypatch.setattr(gearmod.io, "atomic_write_text", full)
    code, out, err = run(capsys, *NEW_CASE, "--out", tmp_path / "d.toml")
    line = assert_error(code, err, "--out", status=3)
    assert line == f"--out: cannot write {tmp_path / 'd.toml'}: No space left on device", line


@pytest.mark.parametrize("force", [True, False])
def test_new_case_out_that_is_a_folder_is_refused(capsys, tmp_path, force):
    d = tmp_path / "d.toml"
    d.mkdir()
    (d / "keep").write_text("x")
    code, out, err = run(capsys, *NEW_CASE, "--out", d, *(["--force"] if force else []))
    line = assert_error(code, err, "--out")
    assert line == f"--out: {d} is a folder: give a file name ending in .toml", line
    assert sorted(p.name for p in d.iterdir()) == ["keep"]
    assert not list(tmp_path.glob(".*.tmp"))


# --------------------------------------------------------------------------- item 17b: --scatter options
@pytest.mark.parametrize("item, why", [
    ("magnitude=2um~normal~shared~uniform", "gives two distributions (~normal and ~uniform)"),
    ("magnitude=2um~uniform~normal", "gives two distributions (~uniform and ~normal)"),
    ("magnitude=2um~shared~shared", "gives ~shared twice"),
    ("magnitude=2um~normal~normal", "gives ~normal twice"),
    ("edge=0.1:0.5mm~uniform~uniform", "gives ~uniform twice"),
])
def test_scatter_item_with_contradictory_or_repeated_options_is_refused(capsys, item, why):
    from gearmod.scatter import parse_scatter

    with pytest.raises(GearmodInputError) as e:
        parse_scatter(f"start=0.5deg,{item}")
    assert e.value.field == "--scatter" and repr(item) in e.value.reason and why in e.value.reason
    code, out, err = run(capsys, "analyze", "tractor28x43", "--samples", "16", "--scatter", item, "--draws", "4",
                         "--no-progress")
    line = assert_error(code, err, "--scatter")
    assert repr(item) in line and why in line, line


@pytest.mark.parametrize("item, dist, shared", [
    ("magnitude=2um~normal~shared", "normal", True),
    ("magnitude=2um~shared~normal", "normal", True),
    ("magnitude=2um~uniform", "uniform", False),
    ("magnitude=2um", "uniform", False),
])
def test_scatter_item_with_one_distribution_is_accepted(item, dist, shared):
    from gearmod.scatter import parse_scatter

    (it,) = parse_scatter(item).items
    assert (it.dist, it.shared) == (dist, shared)


# --------------------------------------------------------------------------- review leftovers
NOT_UTF8 = os.fsdecode(b"x\xff")  # on Linux "x\udcff": a lone surrogate, not Unicode text
UTF8_REASON = "is not valid UTF-8; gearmod's JSON results name their files and must be able to write the path"


def _not_utf8_names_allowed(folder: Path) -> None:
    """Skip unless the file system takes a name whose bytes are not UTF-8 (ZFS utf8only, APFS refuse it)."""
    probe = os.path.join(os.fsencode(folder), b"probe\xff")
    try:
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT, 0o644))
    except OSError as e:
        pytest.skip(f"the file system refuses a name that is not UTF-8 ({e.strerror})")
    os.unlink(probe)


def _shown(path) -> str:
    """The path as the error line shows it: the undecodable bytes as ``\\xff``."""
    return os.fsencode(str(path)).decode("utf-8", "backslashreplace")


@pytest.mark.parametrize("argv, flag", [
    (("analyze", "tractor28x43", "--samples", "16", "--no-progress", "--json", "--out", "{p}"), "--out"),
    (("analyze", "tractor28x43", "--samples", "16", "--no-progress", "--plot", "{p}.png"), "--plot"),
    (("map", "tractor28x43", "--grid", "2", "--samples", "16", "--no-progress", "--out", "{p}"), "--out"),
    (("optimize", "tractor28x43", *TINY_OPT, "--out", "{p}"), "--out"),
    (("optimize", "tractor28x43", "--resume", "{p}"), "--resume"),
    (("dynamics", "tractor28x43", "--points", "3", "--no-progress", "--out", "{p}"), "--out"),
    (("show", "tractor28x43", "--json", "--plot", "{p}.png"), "--plot"),
    ((*NEW_CASE, "--json", "--out", "{p}.toml"), "--out"),
    (("report", "{d}", "--out", "{p}.html"), "--out"),
    (("report", "{p}"), "RUN_DIR"),
])
def test_path_that_is_not_utf8_is_refused_naming_the_flag(capsys, tmp_path, argv, flag):
    """A path the JSON results would name (json_file, plot, out_dir, case_file, report) that is not valid UTF-8
    is refused before anything runs: exit 2, one line naming the flag, nothing created. The JSON held it as the
    escape "\\udcff", which a strict reader refuses or reads as U+FFFD (not the file's name)."""
    _not_utf8_names_allowed(tmp_path)
    p = os.path.join(str(tmp_path), NOT_UTF8)
    if flag in ("--resume", "RUN_DIR"):
        os.mkdir(p)  # the folder exists: the refusal is the name's, not a missing folder's
    given = [a.replace("{p}", p).replace("{d}", str(tmp_path)) for a in argv]
    code, out, err = run(capsys, *given)
    line = assert_error(code, err, flag)
    target = next(a for a in given if a.startswith(p))
    assert line == f"{flag}: {_shown(target)} {UTF8_REASON}", line
    assert out == ""
    assert sorted(os.listdir(tmp_path)) == ([NOT_UTF8] if flag in ("--resume", "RUN_DIR") else []), \
        os.listdir(tmp_path)


def test_case_and_design_files_with_a_name_that_is_not_utf8_are_read(capsys, tmp_path, spec_text):
    """CASE and --design paths are not named in the results: any file name is read (the spec's own ``name``
    and the design's ``label`` are what the JSON holds), and the JSON is valid UTF-8 text."""
    _not_utf8_names_allowed(tmp_path)
    case = Path(tmp_path, NOT_UTF8 + ".toml")
    case.write_text(spec_text)
    design = Path(tmp_path, NOT_UTF8 + "-design.toml")
    design.write_text('label = "mine"\n[pinion]\ncrowning_um = 5.0\n')
    code, out, err = run(capsys, "analyze", case, "--design", design, "--samples", "16", "--no-progress", "--json")
    assert code == 0, err
    out.encode("utf-8")  # no lone surrogate
    doc = json.loads(out)
    assert (doc["case"], doc["design"]) == ("tractor28x43", "mine")


@pytest.mark.parametrize("parent_is_a_file", [False, True])
def test_new_case_out_in_a_missing_folder_is_refused(capsys, tmp_path, parent_is_a_file):
    """new-case --out FILE.toml does not create FILE's folder (as report --out FILE.html): exit 2 naming --out and
    the folder; nothing is created."""
    parent = tmp_path / "f"
    if parent_is_a_file:
        parent.write_text("x")
    out = parent / "sub" / "x.toml" if not parent_is_a_file else parent / "x.toml"
    code, stdout, err = run(capsys, *NEW_CASE, "--out", out)
    line = assert_error(code, err, "--out")
    want = f"--out: {parent} is not a folder" if parent_is_a_file else f"--out: folder {out.parent} does not exist"
    assert line == want, line
    assert stdout == "" and sorted(p.name for p in tmp_path.iterdir()) == (["f"] if parent_is_a_file else [])


def test_is_finite_number_is_public_and_runspec_imports_it():
    """problems.runspec checks a stored start with gearmod.spec_types.is_finite_number, the public name (it
    imported the private ``_is_finite_number`` across the package boundary)."""
    import ast

    from gearmod.spec_types import is_finite_number

    assert [is_finite_number(v) for v in (1.5, 3, -0.0)] == [True, True, True]
    assert not any(is_finite_number(v) for v in (True, float("nan"), float("inf"), 10**400, "1", None))
    src = Path(__file__).resolve().parents[2] / "problems" / "runspec.py"
    names = {(n.module, a.name) for n in ast.walk(ast.parse(src.read_text(encoding="utf-8")))
             if isinstance(n, ast.ImportFrom) for a in n.names}
    assert ("spec_types", "is_finite_number") in names
    assert not [x for x in names if x[0] == "spec_types" and x[1].startswith("_")], names
