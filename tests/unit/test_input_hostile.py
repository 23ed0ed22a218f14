"""Hostile inputs of the fuzz report (items 3, 4, 6, 7, 11, 13): each class is an input error (exit 2) or an
output error (exit 3) with one line naming the field or flag, never an internal error (docs/contract.md#exit-status).

The commands run in this process (``gearmod.cli.main``, as tests/unit/test_cli.py does), except where the test
is about stderr itself (raw NumPy warnings), which runs ``python -m gearmod`` with a timeout.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from argparse import Namespace

import pytest

from gearmod.cli import main

BIG = "1" + "0" * 400  # an integer too large for a float
HUGE = "1" + "0" * 5000  # longer than Python's 4300-digit int-string limit
TINY_OPT = ("--pop", "4", "--generations", "1", "--samples", "16", "--no-progress")


def run(capsys, *argv):
    capsys.readouterr()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_error(code, err, field, status=2):
    """Exit ``status``, one line ``gearmod: error: <field>...: <reason>``, no internal error."""
    assert code == status, err[-2000:]
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, lines
    assert lines[0].startswith(f"gearmod: error: {field}"), lines[0][:300]
    assert "internal error" not in err and "Traceback" not in err


@pytest.fixture(scope="module")
def spec_text():
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        assert main(["show", "tractor28x43"]) == 0
    return buf.getvalue()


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


def _damaged_record(src, dst, edit, raw=None):
    """A copy of run folder ``src`` whose record.json is edited by ``edit(d)``; ``raw`` replaces JSON strings
    by literal text (an integer JSON allows but a float cannot hold)."""
    import shutil

    shutil.copytree(src, dst)
    p = dst / "record.json"
    d = json.loads(p.read_text())
    edit(d)
    text = json.dumps(d)
    for k, v in (raw or {}).items():
        text = text.replace(json.dumps(k), v)
    p.write_text(text)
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
    stderr and no NumPy warning; no file written."""
    out = tmp_path / "S2"
    env = {**os.environ, "PYTHONWARNINGS": "default"}
    p = subprocess.run([sys.executable, "-m", "gearmod", *argv, "--out", str(out)], capture_output=True,
                       text=True, timeout=120, env=env, cwd=tmp_path)
    assert_error(p.returncode, p.stderr, "--samples: must be an integer >= 3")
    assert p.stdout == "" and not (out.exists() and any(out.iterdir()))  # no file written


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
