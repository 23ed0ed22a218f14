"""Red team, class 3 of issue 12: the dynamic objective gets the static runs' contract.

Validation first (nothing written for a refused option), spec/identity/checkpoints in --out from the
start, "no feasible design" is an error (status 4), and an interrupted run resumes bit-identically.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest
from hypothesis import strategies as st

from gearmod.exit_status import INFEASIBLE

from .conftest import PROFILES, fuzz, redteam
from .redteam import cli_case

DYN = ["optimize", "kahraman1997", "--objective", "dynamic", "--algorithm", "de", "--pop", "4",
       "--generations", "3", "--samples", "20", "--points", "2", "--omega", "0.9:1.05"]


def _without(argv, flag):
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
            continue
        if a == flag:
            skip = True
            continue
        out.append(a)
    return out


@pytest.mark.parametrize("flag, value", [
    ("--zeta", "-1"),  # issue: exit 0 with a "best" design at the penalty value
    ("--zeta", "nan"),
    ("--zeta", "1.5"),
    ("--harmonics", "15"),  # beyond what --samples 20 allows (9)
    ("--points", "0"),  # issue: silently became 20
    ("--points", "1"),
    ("--omega", "1.05:0.9"),
    ("--metric", "loudness"),
])
def test_dynamic_options_are_validated_first(tmp_path, capsys, flag, value):
    out = tmp_path / "D"
    cli_case(capsys, "3", [*_without(DYN, flag), flag, value, "--out", out], field=flag)
    ok = not out.exists()
    redteam("3", "refused" if ok else "silent_wrong")
    assert ok, "a refused run created its folder"


def test_rpm_and_omega_together_are_refused(tmp_path, capsys):
    cli_case(capsys, "3", [*DYN, "--rpm", "500:2000", "--out", tmp_path / "D"], field="--rpm")


@pytest.fixture(scope="module")
def dynamic_runs(tmp_path_factory):
    """An uninterrupted dynamic run, and the same run interrupted after generation 1 (its checkpoint kept)."""
    from gearmod.problems.checkpoint import RunInterrupted
    from gearmod.problems.dynamic import run_dynamic_optimisation
    from gearmod.problems.runspec import RunSpec

    d = tmp_path_factory.mktemp("dyn")
    spec = RunSpec(case="kahraman1997", objective="dynamic", algorithm="de", pop=4, generations=3, samples=20)
    options = {"omega": "0.9:1.05", "points": 2}
    full = run_dynamic_optimisation(spec, options=options, out_dir=d / "full", processes=1)
    with pytest.raises(RunInterrupted):
        run_dynamic_optimisation(spec, options=options, out_dir=d / "cut", processes=1, _stop_after=1)
    return spec, options, full, d


def test_dynamic_run_writes_spec_identity_and_checkpoint_before_it_ends(dynamic_runs):
    _, _, _, d = dynamic_runs
    cut = d / "cut"
    names = {f.name for f in cut.iterdir()}
    assert {"spec.json", "identity.json", "checkpoint.pkl"} <= names
    assert "record.json" not in names  # interrupted: no record, but everything to resume from
    assert json.loads((cut / "spec.json").read_text())["options"]["omega"] == "0.9:1.05"


def test_dynamic_interrupted_then_resumed_is_bit_identical(dynamic_runs, tmp_path, capsys):
    """Kill/resume for the dynamic objective: the resumed record equals the uninterrupted one (wall
    times, versions and paths aside), through the CLI's --resume."""
    from gearmod.problems.records import comparable

    _, _, full, d = dynamic_runs
    R = tmp_path / "cut"
    shutil.copytree(d / "cut", R)
    _, out, _ = cli_case(capsys, "3", ["optimize", "kahraman1997", "--resume", R, "--json"], refuse=False)
    json.loads(out)  # the CLI printed one JSON document (it adds presentation keys: compare the records)
    resumed = json.loads((R / "record.json").read_text())
    full = json.loads((d / "full" / "record.json").read_text())
    drop = ("design_file", "out_dir", "plot_file")
    a = {k: v for k, v in comparable(resumed).items() if k not in drop}
    b = {k: v for k, v in comparable(full).items() if k not in drop}
    a["dynamic"].pop("backend")
    b["dynamic"].pop("backend")
    same = a == b and resumed["best"]["params"] == full["best"]["params"]
    redteam("3", "accepted" if same else "silent_wrong")
    assert same, (a, b)


def test_dynamic_resume_refuses_a_changed_option(dynamic_runs, tmp_path, capsys):
    _, _, _, d = dynamic_runs
    R = tmp_path / "cut"
    shutil.copytree(d / "cut", R)
    cli_case(capsys, "3", ["optimize", "kahraman1997", "--resume", R, "--zeta", "0.02"], field="--zeta")
    cli_case(capsys, "3", ["optimize", "kahraman1997", "--resume", R, "--omega", "0.8:1.05"], field="--omega")


def test_no_feasible_design_is_an_error(tmp_path, monkeypatch):
    """A run whose best design failed (G > 0) ends with status 4 and writes no best DESIGN file.

    Every integration failing cannot be provoked cheaply on a real pair, so the final re-evaluation of
    the best design is made to fail (the branch under test is the one after the search)."""
    from gearmod.problems.dynamic import run_dynamic_optimisation
    from gearmod.problems.dynamic_problem import DynamicDesignProblem
    from gearmod.problems.runspec import RunSpec

    from gearmod.exit_status import GearmodExit

    monkeypatch.setattr(DynamicDesignProblem, "peak", lambda self, x: (self.penalty, 1.0, "integration failed"))
    # the record takes the best design's peak from the optimiser's own evaluations (made in worker
    # processes, which this patch does not reach): make that lookup report the failure too
    monkeypatch.setattr(DynamicDesignProblem, "peak_of", lambda self, x: (self.penalty, 1.0, "integration failed"))
    spec = RunSpec(case="kahraman1997", objective="dynamic", algorithm="de", pop=2, generations=1, samples=20)
    with pytest.raises(GearmodExit) as e:
        run_dynamic_optimisation(spec, options={"omega": "0.9:1.05", "points": 2}, out_dir=tmp_path / "D",
                                 processes=1)
    ok = e.value.status == INFEASIBLE and "no feasible design" in e.value.message \
        and not (tmp_path / "D" / "best_design.toml").exists() and (tmp_path / "D" / "record.json").exists()
    redteam("3", "refused" if ok else "silent_wrong")
    assert ok


_RAW = st.fixed_dictionaries({
    "zeta": st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, 0.01, 1.0])),
    "points": st.one_of(st.none(), st.integers(-5, 5000)),
    "harmonics": st.one_of(st.none(), st.integers(-3, 80)),
    "omega": st.one_of(st.none(), st.sampled_from(["0.5:1.3", "1:0.5", "0:1", "a:b", "1", "nan:2", "0.9:inf"])),
    "metric": st.one_of(st.none(), st.sampled_from(["semi_amplitude", "dynamic_factor", "x", ""])),
})


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_dynamic_options(slow, kahraman):
    """Class-3 fuzzer: random option sets. Each is refused naming its flag, or accepted with settings
    inside the documented ranges (an accepted value outside them is a silent wrong result)."""
    from gearmod.problems.dynamic_run import MAX_POINTS, parse_options

    from gearmod.errors import GearmodInputError

    flags = {"--zeta", "--points", "--harmonics", "--omega", "--rpm", "--metric"}

    def body(raw):
        try:
            o = parse_options(raw, kahraman, 20)
        except GearmodInputError as e:
            redteam("3", "refused" if e.field in flags else "silent_wrong")
            assert e.field in flags, e
            return
        except Exception as e:  # noqa: BLE001 - the traceback a user would see
            redteam("3", "traceback")
            raise AssertionError(f"{type(e).__name__}: {e}") from e
        good = (0 < o["zeta"] < 1 and math.isfinite(o["zeta"]) and 2 <= o["n_points"] <= MAX_POINTS
                and 1 <= o["n_harmonics"] <= 9 and o["metric"] in ("semi_amplitude", "dynamic_factor")
                and (o["omega_range"] is None or 0 < o["omega_range"][0] < o["omega_range"][1]))
        redteam("3", "accepted" if good else "silent_wrong")
        assert good, (raw, o)

    ran = fuzz("redteam dynamic options", 60, _RAW, body, slow=slow)
    assert ran >= 60


def test_written_dynamic_design_reads_back(dynamic_runs):
    from gearmod.spec import load_case, load_design

    _, _, full, d = dynamic_runs
    load_design(Path(d / "full" / "best_design.toml"), load_case("kahraman1997"))
    assert full["design_file"]
