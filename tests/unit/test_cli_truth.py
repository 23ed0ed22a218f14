"""The CLI tells the truth (issue 14 item 3): exit statuses, reasons, --out, summaries, units, file modes, progress.

Exit statuses are gearmod/exit_status.py's table: 4 infeasible (reasons counted), 5 outside the model's
validity (flagged in the summary and the JSON, docs/contract.md#outside-the-models-validity).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gearmod import exit_status as es
from gearmod.cli import main

ROOT = Path(__file__).resolve().parents[2]


def run(capsys, *argv):
    capsys.readouterr()
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_out_of_model_load_exits_5_with_the_reason(capsys):
    code, out, err = run(capsys, "analyze", "tractor28x43", "--samples", "15", "--torque", "1e7", "--json")
    assert code == es.OUTSIDE_VALIDITY == 5
    d = json.loads(out)
    assert d["outside_validity"] is True and d["status"] != 0
    assert any("extended-contact window" in r for r in d["outside_validity_reasons"])
    assert err.startswith("gearmod: outside the model's validity: ") and len(err.strip().splitlines()) == 1
    code, out, _ = run(capsys, "analyze", "tractor28x43", "--samples", "15", "--torque", "1e7")
    assert code == 5 and "OUTSIDE THE MODEL'S VALIDITY" in out
    code, out, _ = run(capsys, "analyze", "tractor28x43", "--samples", "15", "--json")
    assert code == 0 and json.loads(out)["outside_validity"] is False


def test_infeasible_optimisation_exits_4_with_counted_reasons(capsys, tmp_path):
    code, out, err = run(capsys, "optimize", "tractor28x43", "--samples", "15", "--pop", "8", "--generations", "2",
                         "--max-pressure", "100", "--out", tmp_path / "run", "--json")
    assert code == es.INFEASIBLE == 4
    rec = json.loads(out)
    assert rec["best"] is None and rec["infeasible"] is True
    (reason,) = rec["infeasible_reasons"]
    assert reason.startswith(f"{rec['n_evals']} of {rec['n_evals']} designs exceed --max-pressure 100 MPa")
    assert "gearmod: no feasible result:" in err
    assert (tmp_path / "run" / "record.json").exists() and (tmp_path / "run" / "optimize.png").exists()


def test_optimize_summary_units_pressure_and_front_pick(capsys, tmp_path):
    code, out, _ = run(capsys, "optimize", "tractor28x43", "--samples", "15", "--pop", "8", "--generations", "2",
                       "--objective", "both", "--algorithm", "nsga2", "--out", tmp_path / "r", "--no-progress")
    assert code == 0
    assert "tip_mag_pinion = " in out and " µm" in out and " deg" in out
    assert "max contact pressure" in out
    assert "best_design = front point 1 of" in out


def test_analyze_out_writes_json_and_figure(capsys, tmp_path):
    code, out, _ = run(capsys, "analyze", "tractor28x43", "--samples", "15", "--out", tmp_path / "a")
    assert code == 0
    doc = json.loads((tmp_path / "a" / "analyze.json").read_text())
    assert doc["case"] == "tractor28x43" and (tmp_path / "a" / "analyze.png").stat().st_size > 10_000
    assert str(tmp_path / "a" / "analyze.json") in out


def test_map_out_writes_json_and_figure(capsys, tmp_path):
    code, out, _ = run(capsys, "map", "tractor28x43", "--samples", "15", "--grid", "3", "--out", tmp_path / "m")
    assert code == 0
    doc = json.loads((tmp_path / "m" / "map.json").read_text())
    assert doc["x_unit"] == "um" and doc["y_unit"] == "um" and (tmp_path / "m" / "map.png").exists()
    assert "[µm]" in out


def test_several_designs_and_robust_max_in_one_analyze(capsys, tmp_path):
    code, out, _ = run(capsys, "analyze", "tractor28x43", "--samples", "15", "--baseline", "--unmodified",
                       "--torques", "300,470.72", "--robust", "max", "--json")
    assert code == 0
    d = json.loads(out)
    assert [x["design"] for x in d["designs"]] == ["baseline", "unmodified"]
    for x in d["designs"]:
        assert x["robust"]["ppte_um"] == max(r["ppte_um"] for r in x["load_range"])
        assert x["robust"]["aggregate"] == "max"
    code, out, _ = run(capsys, "analyze", "tractor28x43", "--samples", "15", "--baseline", "--unmodified",
                       "--torques", "300,470.72", "--robust", "max")
    assert "comparison of designs" in out and "over 2 loads (max): PPTE" in out
    code, _, err = run(capsys, "analyze", "tractor28x43", "--robust", "median", "--torques", "300,400")
    assert code == 2 and err.startswith("gearmod: error: --robust")


def test_dynamics_summary_table_and_out(capsys, tmp_path):
    argv = ["dynamics", "tractor28x43", "--points", "4", "--omega", "0.6:0.7", "--serial", "--no-progress",
            "--baseline", "--unmodified", "--out", tmp_path / "d"]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    lines = out.splitlines()
    assert sum(ln.startswith(("baseline: peak semi-amplitude", "unmodified: peak semi-amplitude")) for ln in lines) == 2
    assert "up-sweep jump" in out and "contact loss" in out and "--table" in out
    assert (tmp_path / "d" / "dynamics.json").exists() and (tmp_path / "d" / "af.png").exists()
    code, out, _ = run(capsys, *argv, "--table")
    assert "semi-amp = semi-amplitude of x/b" in out and len(out.splitlines()) > 16


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_atomic_writes_follow_the_umask(tmp_path, mask):
    from gearmod.io import atomic_write_text

    old = os.umask(mask)
    try:
        p = atomic_write_text(tmp_path / "x.json", "{}\n")
    finally:
        os.umask(old)
    assert (p.stat().st_mode & 0o777) == (0o666 & ~mask)


def test_progress_is_plain_off_a_terminal_and_off_with_no_progress(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("GEARMOD_PROGRESS", None)
    base = [sys.executable, "-m", "gearmod", "optimize", "tractor28x43", "--samples", "15", "--pop", "8",
            "--generations", "3"]
    r = subprocess.run(base + ["--out", str(tmp_path / "a")], capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "gen" in r.stderr and "\r" not in r.stderr and "\x1b" not in r.stderr
    r = subprocess.run(base + ["--out", str(tmp_path / "b"), "--no-progress"], capture_output=True, text=True,
                       env=env, timeout=300)
    assert r.returncode == 0 and r.stderr == ""


def test_plain_progress_lines():
    import io

    from gearmod.progress import PlainProgress, progress_mode

    buf = io.StringIO()
    bar = PlainProgress(total=20, desc="ga ppte", unit="gen", file=buf)
    for _ in range(20):
        bar.update(1)
    bar.close()
    lines = buf.getvalue().splitlines()
    assert 2 <= len(lines) <= 12 and lines[-1].startswith("ga ppte: 20/20 gen")
    assert progress_mode(io.StringIO()) in ("plain", "off")  # a StringIO is no terminal


def test_version_and_cases_wrap_at_words(capsys):
    from gearmod import __version__

    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.strip() == f"gearmod {__version__}"
    code, out, _ = run(capsys, "cases")
    assert code == 0 and max(len(ln) for ln in out.splitlines()) <= 100
    from gearmod.spec import load_case

    src = load_case("kahraman1997").source
    assert " ".join(out.split()).count(" ".join(src.split())) == 1  # every word intact, none cut
