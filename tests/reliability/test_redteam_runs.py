"""Red team, classes 1 (run identity on resume) and 2 (untrusted checkpoints) of issue 12.

Every example of the issue is a regression test here, plus one seeded fuzzer per class
(``fuzz``: fixed budget in CI, ×10 and random with GEARMOD_FUZZ_LONG=1). Outcomes are counted in
conftest.REDTEAM (printed at the end of the session).
"""

from __future__ import annotations

import json
import os
import pickle
import shutil
from pathlib import Path

import pytest
from hypothesis import strategies as st

from .conftest import PROFILES, fuzz, redteam, run_cli
from .redteam import assert_unchanged, classify, cli_case, digest_tree

RUN = ["tractor28x43", "--samples", "15", "--pop", "8", "--generations", "3"]


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished GA run folder (the issue's `--samples 15 --pop 8 --generations 3 --out R`)."""
    from gearmod.cli import main

    d = tmp_path_factory.mktemp("runs") / "R"
    assert main(["optimize", *RUN, "--out", str(d), "--json"]) == 0
    return d


@pytest.fixture(scope="module")
def other_algorithm(tmp_path_factory):
    from gearmod.cli import main

    d = tmp_path_factory.mktemp("runs") / "S"
    assert main(["optimize", "tractor28x43", "--samples", "15", "--algorithm", "de", "--pop", "8", "--evals", "16",
                 "--out", str(d), "--json"]) == 0
    return d


def _copy(src: Path, tmp_path: Path, name="R") -> Path:
    dst = tmp_path / name
    shutil.copytree(src, dst)
    return dst


# --------------------------------------------------------------------------- class 1: run identity
def test_resume_with_another_case_is_refused_and_the_record_kept(finished, tmp_path, capsys):
    """Issue: `optimize kahraman1997 --resume R` exited 0 and rewrote R/record.json as kahraman1997."""
    R = _copy(finished, tmp_path)
    before = digest_tree(R)
    _, _, err = cli_case(capsys, "1", ["optimize", "kahraman1997", "--resume", R], field="--resume")
    assert "case" in err
    assert_unchanged("1", before, R)


def test_resume_with_an_edited_case_file_is_refused(finished, tmp_path, capsys):
    """The same name, another content: the case digest (canonical TOML) differs."""
    from gearmod.spec import case_to_toml, load_case

    R = _copy(finished, tmp_path)
    text = case_to_toml(load_case("tractor28x43")).replace("torque_Nm = 470.72", "torque_Nm = 471.0")
    assert "torque_Nm = 471.0" in text
    f = tmp_path / "tractor28x43.toml"
    f.write_text(text)
    _, _, err = cli_case(capsys, "1", ["optimize", f, "--resume", R], field="--resume")
    assert "CASE given is not the case of this run" in err


def test_resume_with_another_misalignment_is_refused_naming_it(finished, tmp_path, capsys):
    """`--misalignment-um` changes the pair (its canonical TOML): resuming a run made without it is
    refused, naming the case key that differs, and the folder is left as it was."""
    R = _copy(finished, tmp_path)
    before = digest_tree(R)
    _, _, err = cli_case(capsys, "1", ["optimize", "tractor28x43", "--misalignment-um", "20", "--resume", R],
                         field="--resume")
    assert "pair.misalignment_um" in err and "20.0" in err, err
    assert_unchanged("1", before, R)


@pytest.mark.parametrize("edit, key", [
    ("helix", "pair.helix_angle_deg"),
    ("lead", "modifications.pinion.helix_slope_um"),
])
def test_resume_with_another_helix_angle_or_lead_modification_is_refused_naming_it(finished, tmp_path,
                                                                                   capsys, edit, key):
    """The same case name with a helix angle or a lead modification added: refused naming that key."""
    import dataclasses
    import math

    from gearmod.helical_variant import helical_variant
    from gearmod.spec import case_to_toml, load_case

    pair = load_case("tractor28x43")
    if edit == "helix":
        pair = helical_variant(pair, math.radians(15.0), name=pair.name)
    else:
        b = pair.baseline
        pair = dataclasses.replace(pair, baseline=dataclasses.replace(
            b, pinion=dataclasses.replace(b.pinion, helix_slope_m=5e-6)))
    f = tmp_path / "tractor28x43.toml"
    f.write_text(case_to_toml(pair))
    R = _copy(finished, tmp_path)
    _, _, err = cli_case(capsys, "1", ["optimize", f, "--resume", R], field="--resume")
    assert key in err, err


def test_new_run_dying_before_its_first_checkpoint_resumes_its_own_algorithm(finished, tmp_path, capsys,
                                                                              monkeypatch):
    """Issue: a new run into an old run's folder that dies before its first checkpoint later resumed the
    *old* algorithm under the new spec. Now the new run removes the old checkpoint first."""
    from gearmod.problems import checkpoint as ck

    R = _copy(finished, tmp_path)
    new = ["optimize", "tractor28x43", "--samples", "15", "--algorithm", "de", "--pop", "8", "--evals", "16"]

    def die(self, algorithm):
        raise KeyboardInterrupt  # killed before its first checkpoint

    monkeypatch.setattr(ck.RunMonitor, "checkpoint", die)
    code, _, _ = run_cli(capsys, [*new, "--out", R, "--json"])
    assert code == 130
    monkeypatch.undo()
    assert not (R / "checkpoint.pkl").exists()
    code, out, err = run_cli(capsys, ["optimize", "tractor28x43", "--resume", R, "--json"])
    resumed = json.loads(out) if code == 0 else None
    code2, out2, _ = run_cli(capsys, [*new, "--out", tmp_path / "direct", "--json"])
    direct = json.loads(out2)
    ok = code == 0 and resumed["algorithm"] == "de" and resumed["best"] == direct["best"] \
        and resumed["n_evals"] == direct["n_evals"]
    redteam("1", "accepted" if ok else "silent_wrong")
    assert ok, err


@pytest.mark.parametrize("flag, value", [("--generations", "5"), ("--pop", "9"), ("--seed", "4"),
                                         ("--samples", "20"), ("--algorithm", "de"), ("--objective", "harmonic"),
                                         ("--torque", "300"), ("--variables", "10"), ("--relief", "parabolic"),
                                         ("--stiffness", "fe"), ("--encoding", "real"), ("--max-pressure", "900")])
def test_flags_given_with_resume_that_differ_are_refused(finished, tmp_path, capsys, flag, value):
    """Issue: flags given with --resume were silently ignored."""
    R = _copy(finished, tmp_path)
    before = digest_tree(R)
    cli_case(capsys, "1", ["optimize", "tractor28x43", "--resume", R, flag, value], field=flag)
    assert_unchanged("1", before, R)


def test_out_other_than_the_resumed_folder_is_refused(finished, tmp_path, capsys):
    R = _copy(finished, tmp_path)
    cli_case(capsys, "1", ["optimize", "tractor28x43", "--resume", R, "--out", tmp_path / "elsewhere"], field="--out")
    assert not (tmp_path / "elsewhere").exists()


def test_free_flags_with_resume_are_accepted(finished, tmp_path, capsys):
    """--json and --plot may differ on resume (docs/contract.md#resuming-a-run); equal flags may be repeated."""
    R = _copy(finished, tmp_path)
    first = json.loads((R / "record.json").read_text())
    _, out, _ = cli_case(capsys, "1", ["optimize", *RUN, "--resume", R, "--json", "--plot", tmp_path / "c.png"],
                         refuse=False)
    doc = json.loads(out)
    assert doc["best"] == first["best"] and (tmp_path / "c.png").stat().st_size > 0


def test_empty_or_edited_spec_json_is_refused(finished, tmp_path, capsys):
    """Issue: a spec.json of `{}` started a default run."""
    R = _copy(finished, tmp_path)
    (R / "spec.json").write_text("{}")
    cli_case(capsys, "1", ["optimize", "tractor28x43", "--resume", R], field="--resume")
    R2 = _copy(finished, tmp_path, "R2")
    spec = json.loads((R2 / "spec.json").read_text())
    spec["generations"] = 30  # an edit of the spec: no longer the run its identity and checkpoint describe
    (R2 / "spec.json").write_text(json.dumps(spec))
    _, _, err = cli_case(capsys, "1", ["optimize", "tractor28x43", "--resume", R2], field="--resume")
    assert "generations" in err


def test_checkpoint_of_another_algorithm_is_refused(finished, other_algorithm, tmp_path, capsys):
    """Issue: a checkpoint of another algorithm resumed."""
    R = _copy(finished, tmp_path)
    shutil.copy(other_algorithm / "checkpoint.pkl", R / "checkpoint.pkl")
    before = digest_tree(R)
    _, _, err = cli_case(capsys, "1", ["optimize", "tractor28x43", "--resume", R], field="--resume")
    assert "another run" in err
    assert_unchanged("1", before, R)


def test_checkpoints_by_elapsed_time(tmp_path, monkeypatch):
    """Checkpoints every GEARMOD_CHECKPOINT_SECONDS (and after the last generation), not every generation;
    a resume from that checkpoint gives the uninterrupted record."""
    from gearmod.problems import checkpoint as ck
    from gearmod.problems.optimise import resume_run, run_optimisation
    from gearmod.problems.records import comparable
    from gearmod.problems.runspec import RunSpec

    from gearmod.io import atomic_write_bytes

    writes = []

    def spy(path, data):
        writes.append(Path(path).name)
        return atomic_write_bytes(path, data)

    monkeypatch.setattr(ck, "atomic_write_bytes", spy)
    spec = RunSpec(case="tractor28x43", samples=15, pop=8, generations=6, seed=2)
    monkeypatch.setenv("GEARMOD_CHECKPOINT_SECONDS", "1e9")
    rec = run_optimisation(spec, out_dir=tmp_path / "a")
    assert writes.count("checkpoint.pkl") == 1  # the last generation only
    writes.clear()
    monkeypatch.setenv("GEARMOD_CHECKPOINT_SECONDS", "0")
    run_optimisation(spec, out_dir=tmp_path / "b")
    assert writes.count("checkpoint.pkl") == 6
    # interrupted after generation 2 (checkpointed there), resumed: identical
    from gearmod.problems.checkpoint import RunInterrupted

    monkeypatch.setenv("GEARMOD_CHECKPOINT_SECONDS", "1e9")
    with pytest.raises(RunInterrupted):
        run_optimisation(spec, out_dir=tmp_path / "c", _stop_after=2)
    again = resume_run(tmp_path / "c")
    assert comparable(again) == comparable(rec)
    monkeypatch.setenv("GEARMOD_CHECKPOINT_SECONDS", "soon")
    with pytest.raises(Exception, match="GEARMOD_CHECKPOINT_SECONDS"):
        run_optimisation(spec, out_dir=tmp_path / "d")


_RESUME_FLAGS = {"--generations": ["3", "4", "7"], "--pop": ["8", "9"], "--seed": ["1", "2"],
                 "--samples": ["15", "16"], "--algorithm": ["ga", "de", "pso"], "--relief": ["linear", "parabolic"],
                 "--variables": ["8", "10"], "--objective": ["ppte", "harmonic"], "--torque": ["400", "300"]}
_STORED = {"--generations": "3", "--pop": "8", "--seed": "1", "--samples": "15", "--algorithm": "ga",
           "--relief": "linear", "--variables": "8", "--objective": "ppte", "--torque": None}


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_flags_on_resume(slow, finished, tmp_path, capsys):
    """Class-1 fuzzer: random sets of flags given with --resume. A differing flag is refused naming it;
    only flags equal to the run's are accepted (then the record is the run's own)."""
    R = _copy(finished, tmp_path)
    first = json.loads((R / "record.json").read_text())
    strategy = st.dictionaries(st.sampled_from(sorted(_RESUME_FLAGS)), st.integers(0, 2), min_size=1, max_size=3)

    def body(choice):
        argv = ["optimize", "tractor28x43", "--resume", R, "--json"]
        differs = []
        for flag, i in choice.items():
            v = _RESUME_FLAGS[flag][i % len(_RESUME_FLAGS[flag])]
            argv += [flag, v]
            if v != _STORED[flag]:
                differs.append(flag)
        code, out, err = run_cli(capsys, argv)
        outcome = classify(code, out, err, refuse=bool(differs), field=None)
        if differs and outcome == "refused" and not any(f in err for f in differs):
            outcome = "silent_wrong"  # refused, but not naming a differing flag
        if not differs and outcome == "accepted" and json.loads(out)["best"] != first["best"]:
            outcome = "silent_wrong"
        redteam("1", outcome)
        assert outcome in ("refused", "accepted"), (argv, code, err)

    ran = fuzz("redteam resume flags", 12, strategy, body, slow=slow)
    assert ran >= 12


# --------------------------------------------------------------------------- class 2: untrusted checkpoints
class _Evil:
    """Unpickling this runs os.mkdir(marker): what a crafted checkpoint from someone else can do."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def test_crafted_pickle_is_never_unpickled(finished, tmp_path, capsys):
    """Issue: checkpoint.pkl was unpickled on --resume, so a crafted pickle ran code."""
    from gearmod.problems.identity import MAGIC

    marker = tmp_path / "PWNED"
    R = _copy(finished, tmp_path)
    (R / "checkpoint.pkl").write_bytes(pickle.dumps(_Evil(marker)))
    _, _, err = cli_case(capsys, "2", ["optimize", "tractor28x43", "--resume", R], field="--resume")
    assert "--trust-checkpoint" in err
    ident = json.loads((R / "identity.json").read_text())
    forged = MAGIC + json.dumps({"spec_hash": ident["spec_hash"], "hmac": "0" * 64}).encode() + b"\n" \
        + pickle.dumps(_Evil(marker))
    (R / "checkpoint.pkl").write_bytes(forged)  # a signature guessed: refused before unpickling
    cli_case(capsys, "2", ["optimize", "tractor28x43", "--resume", R], field="--resume")
    ok = not marker.exists()
    redteam("2", "refused" if ok else "silent_wrong")
    assert ok, "the crafted pickle ran"


def test_checkpoint_from_another_user_needs_explicit_trust(finished, tmp_path, capsys, monkeypatch):
    """A folder made elsewhere (another key) is refused; --trust-checkpoint resumes it."""
    from gearmod.problems.identity import sign, verify

    R = _copy(finished, tmp_path)
    ident = json.loads((R / "identity.json").read_text())
    payload = verify((R / "checkpoint.pkl").read_bytes(), R / "checkpoint.pkl", ident["spec_hash"])
    monkeypatch.setenv("GEARMOD_CHECKPOINT_KEY", str(tmp_path / "other-user.key"))
    (R / "checkpoint.pkl").write_bytes(sign(payload, ident["spec_hash"]))
    monkeypatch.undo()
    _, _, err = cli_case(capsys, "2", ["optimize", "tractor28x43", "--resume", R], field="--resume")
    assert "--trust-checkpoint" in err and "signature" in err
    _, out, _ = cli_case(capsys, "2", ["optimize", "tractor28x43", "--resume", R, "--trust-checkpoint", "--json"],
                         refuse=False)
    assert json.loads(out)["best"] == json.loads((finished / "record.json").read_text())["best"]
    cli_case(capsys, "2", ["optimize", *RUN, "--trust-checkpoint", "--out", tmp_path / "x"],
             field="--trust-checkpoint")


def test_checkpoint_key_is_private_and_outside_the_run(finished):
    from gearmod.problems.identity import key_path

    k = key_path()
    assert k.exists() and (k.stat().st_mode & 0o077) == 0
    assert finished.resolve() not in k.resolve().parents


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_damaged_checkpoints_are_never_unpickled(slow, finished, monkeypatch):
    """Class-2 fuzzer: byte flips, truncations and insertions anywhere in a signed checkpoint are refused
    (GearmodInputError naming --resume) before pickle.loads is ever called."""
    from gearmod.problems import checkpoint as ck

    from gearmod.errors import GearmodInputError

    blob = (finished / "checkpoint.pkl").read_bytes()
    ident = json.loads((finished / "identity.json").read_text())
    calls = []
    real_loads = pickle.loads
    monkeypatch.setattr(ck.pickle, "loads", lambda b, **k: calls.append(1) or real_loads(b, **k))
    target = Path(finished.parent / "fuzz-ckpt.pkl")
    strategy = st.tuples(st.sampled_from(["flip", "truncate", "insert"]), st.integers(0, len(blob) - 1),
                         st.integers(1, 255))

    def body(m):
        kind, i, v = m
        if kind == "flip":
            b = blob[:i] + bytes([blob[i] ^ v]) + blob[i + 1:]
        elif kind == "truncate":
            b = blob[:i]
        else:
            b = blob[:i] + bytes([v]) + blob[i:]
        target.write_bytes(b)
        calls.clear()
        try:
            ck.load_checkpoint(target, ident["spec_hash"])
            outcome = "silent_wrong"  # a damaged checkpoint was accepted
        except GearmodInputError as e:
            outcome = "refused" if e.field == "--resume" and not calls else "silent_wrong"
        except Exception:
            outcome = "traceback"
        redteam("2", outcome)
        assert outcome == "refused", (kind, i, v)

    ran = fuzz("redteam damaged checkpoints", 40, strategy, body, slow=slow)
    assert ran >= 40


def test_resume_under_other_model_data_is_refused_naming_it(finished, tmp_path, capsys, monkeypatch):
    """A refit of the fast model's data (calibration.json, face_coupling.json) changes every evaluation under the same
    gearmod version; resuming a run made with the old data would mix two models in one record, so ``--resume``
    refuses it naming ``model_data``, and the folder is left as it was. The digest is of the shipped files' bytes."""
    from gearmod.problems import identity

    R = _copy(finished, tmp_path)
    assert json.loads((R / "identity.json").read_text())["model_data"] == identity.model_data_digest()
    before = digest_tree(R)
    monkeypatch.setattr(identity, "model_data_digest", lambda: "0" * 64)  # the data as another refit left it
    _, _, err = cli_case(capsys, "1", ["optimize", *RUN[:1], "--resume", R], field="--resume")
    assert "model_data" in err and "fast-model data" in err
    assert_unchanged("1", before, R)


def test_model_data_digest_follows_the_data_files(tmp_path, monkeypatch):
    """The digest changes when a data file's bytes change (one byte appended) and not otherwise."""
    from gearmod.problems import identity

    from gearmod.compliance import calibration_data

    d0 = identity.model_data_digest()
    assert d0 == identity.model_data_digest() and len(d0) == 64
    for name in identity.MODEL_DATA_FILES:
        (tmp_path / name).write_bytes((calibration_data.DATA_FILE.parent / name).read_bytes())
    monkeypatch.setattr(calibration_data, "DATA_FILE", tmp_path / "calibration.json")
    assert identity.model_data_digest() == d0
    f = tmp_path / "face_coupling.json"
    f.write_bytes(f.read_bytes() + b"\n")  # one byte more, nothing else
    assert identity.model_data_digest() != d0
