"""Kill-and-resume of a real optimisation run (issue 8, item 3).

A real ``gearmod optimize`` subprocess is killed with SIGKILL (a real signal: no clean-up handler
runs) part way through, several times, each time as soon as it has replaced its checkpoint at
least once more; every kill is followed by ``--resume DIR``. Afterwards:

- no corrupt file: every file under the run's final names parses (``checkpoint.pkl`` unpickles,
  ``spec.json``/``record.json`` are JSON) — the writes are atomic (temporary file + os.replace);
- the resumed result equals an uninterrupted run with the same seed: identical best params and
  objective, and the whole record apart from wall times, versions and paths.

Nothing here depends on wall time: the kill points are defined by checkpoint replacements (polled),
the timeouts only bound a hung process.
"""

from __future__ import annotations

import json
import pickle
import signal
import subprocess
import time
from pathlib import Path

import pytest

from .conftest import assert_finite_json, subprocess_env

BASE = ["gearmod", "optimize", "tractor28x43", "--objective", "ppte", "--algorithm", "ga", "--samples", "15",
        "--seed", "3"]
GENERATIONS = 300
# the last four: the CLI's verdict added to the printed document (gearmod/exit_status.py), not the run's data
IGNORE = ("seconds", "versions", "design_file", "out_dir", "plot_file",
          "infeasible", "infeasible_reasons", "outside_validity", "outside_validity_reasons")
HANG_S = 900  # only bounds a hung subprocess


def _comparable(doc: dict) -> dict:
    return {k: v for k, v in doc.items() if k not in IGNORE}


def _mtime(p: Path):
    """Identity of the file's current version: os.replace gives a new inode (coarse mtimes may tie)."""
    try:
        st = p.stat()
    except FileNotFoundError:
        return None
    return st.st_ino, st.st_mtime_ns, st.st_size


def _env(every_generation: bool = True) -> dict:
    """Subprocess environment; checkpoints after every generation, so that kills fall part way."""
    env = subprocess_env()
    if every_generation:
        env["GEARMOD_CHECKPOINT_SECONDS"] = "0"
    return env


def _start(argv, cwd):
    return subprocess.Popen(argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env())


def _kill_after_checkpoints(proc, ckpt: Path, n_replacements: int) -> bool:
    """SIGKILL ``proc`` once ``ckpt`` has been (re)written ``n_replacements`` times; False if it ended first."""
    seen = _mtime(ckpt)
    count = 0
    deadline = time.monotonic() + HANG_S
    while proc.poll() is None:
        m = _mtime(ckpt)
        if m is not None and m != seen:
            seen, count = m, count + 1
            if count >= n_replacements:
                proc.send_signal(signal.SIGKILL)
                proc.wait(timeout=60)
                return True
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("optimize subprocess hung")
        time.sleep(0.002)
    return False


def _assert_no_corrupt_files(out: Path):
    """Every file under a final name is complete; temporary files are hidden ``.name.*.tmp``."""
    for f in out.iterdir():
        if f.name.startswith(".") and f.name.endswith(".tmp"):
            continue  # a write cut by SIGKILL before os.replace: never read under a final name
        if f.name == ".gearmod.lock":  # the run folder's advisory lock (released by the kernel on SIGKILL)
            continue
        if f.name == "checkpoint.pkl":
            from gearmod.problems.identity import verify

            ident = json.loads((out / "identity.json").read_text())
            alg = pickle.loads(verify(f.read_bytes(), f, ident["spec_hash"]))  # signed by this user's key
            assert alg.callback is not None and alg.n_iter >= 1
        elif f.suffix == ".json":
            json.loads(f.read_text())
        elif f.suffix == ".toml":
            import tomllib

            tomllib.loads(f.read_text())
        elif f.suffix == ".csv":
            assert f.read_text().endswith("\n")
        elif f.suffix == ".png":  # the run's figure (optimize.png): a complete PNG ends with its IEND chunk
            data = f.read_bytes()
            assert data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82"), f.name
        else:
            pytest.fail(f"unexpected file {f.name}")


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    d = tmp_path_factory.mktemp("full")
    r = subprocess.run(BASE + ["--generations", str(GENERATIONS), "--out", str(d / "run"), "--json"],
                       cwd=d, capture_output=True, text=True, timeout=HANG_S, env=subprocess_env())
    assert r.returncode == 0, r.stderr[-3000:]
    return assert_finite_json(r.stdout)


def test_sigkill_then_resume_equals_uninterrupted(tmp_path, uninterrupted):
    out = tmp_path / "run"
    ckpt = out / "checkpoint.pkl"
    argv = BASE + ["--generations", str(GENERATIONS), "--out", str(out), "--json"]
    kills = 0
    # first kill right after the first checkpoint, then later ones after a few more replacements
    for n_repl in (1, 3, 7):
        proc = _start(argv if kills == 0 else BASE + ["--resume", str(out), "--json"], tmp_path)
        killed = _kill_after_checkpoints(proc, ckpt, n_repl)
        proc.stdout.close()
        proc.stderr.close()
        if not killed:
            break
        kills += 1
        assert proc.returncode == -signal.SIGKILL
        assert not (out / "record.json").exists(), "killed after the end: the kill was not part way"
        _assert_no_corrupt_files(out)
    assert kills >= 1, "the run ended before the first kill"
    r = subprocess.run(BASE + ["--resume", str(out), "--json"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=HANG_S, env=subprocess_env())
    assert r.returncode == 0, r.stderr[-3000:]
    resumed = assert_finite_json(r.stdout)
    _assert_no_corrupt_files(out)
    full = uninterrupted
    assert resumed["best"]["params"] == full["best"]["params"]
    assert resumed["best"]["ppte_um"] == full["best"]["ppte_um"]
    assert resumed["n_evals"] == full["n_evals"] == 50 * GENERATIONS
    assert _comparable(resumed) == _comparable(full)
    rec = json.loads((out / "record.json").read_text())
    assert _comparable(rec) == _comparable({k: v for k, v in full.items()})


def test_resume_of_a_finished_run_gives_its_record(tmp_path, uninterrupted):
    """--resume on a completed directory returns the same record (no re-run differences)."""
    out = tmp_path / "run"
    r = subprocess.run(BASE + ["--generations", "5", "--out", str(out), "--json"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=HANG_S, env=subprocess_env())
    assert r.returncode == 0, r.stderr[-2000:]
    first = assert_finite_json(r.stdout)
    r = subprocess.run(BASE + ["--resume", str(out), "--json"], cwd=tmp_path, capture_output=True, text=True,
                       timeout=HANG_S, env=subprocess_env())
    assert r.returncode == 0, r.stderr[-2000:]
    again = assert_finite_json(r.stdout)
    assert again["best"] == first["best"] and again["n_evals"] == first["n_evals"]


def test_resume_of_a_missing_or_corrupt_directory_is_an_input_error(tmp_path, capsys):
    from .conftest import assert_error_line, run_cli

    assert_error_line(*run_cli(capsys, ["optimize", "tractor28x43", "--resume", str(tmp_path / "none")]),
                      field="--resume")


@pytest.mark.parametrize("damage", ["spec_not_json", "spec_unknown_key", "checkpoint_truncated"])
def test_resume_of_a_damaged_directory_is_an_input_error(tmp_path, capsys, damage):
    """Found by these tests: a corrupt spec.json (JSONDecodeError), an unknown spec key (TypeError)
    or a truncated checkpoint.pkl (UnpicklingError) escaped as tracebacks; fixed in f62d6ff."""
    from .conftest import assert_error_line, run_cli

    d = tmp_path / "run"
    code, _, err = run_cli(capsys, ["optimize", "tractor28x43", "--samples", "15", "--generations", "2",
                                    "--out", str(d), "--json"])
    assert code == 0, err
    if damage == "spec_not_json":
        (d / "spec.json").write_text("{not json")
    elif damage == "spec_unknown_key":
        spec = json.loads((d / "spec.json").read_text())
        spec["bogus"] = 1
        (d / "spec.json").write_text(json.dumps(spec))
    else:
        blob = (d / "checkpoint.pkl").read_bytes()
        (d / "checkpoint.pkl").write_bytes(blob[: len(blob) // 2])
    try:
        code, out, err = run_cli(capsys, ["optimize", "tractor28x43", "--resume", str(d), "--json"])
    except Exception as e:  # the traceback a user would see
        pytest.fail(f"{type(e).__name__}: {e}")
    assert_error_line(code, out, err, field="--resume")


def test_resume_removes_stale_temporary_files(tmp_path, capsys):
    from .conftest import run_cli

    d = tmp_path / "run"
    code, _, err = run_cli(capsys, ["optimize", "tractor28x43", "--samples", "15", "--generations", "2",
                                    "--out", str(d), "--json"])
    assert code == 0, err
    stale = d / ".checkpoint.pkl.k1ll3d.tmp"  # what a writer killed mid-write leaves behind
    stale.write_bytes((d / "checkpoint.pkl").read_bytes()[:100])
    code, _, err = run_cli(capsys, ["optimize", "tractor28x43", "--resume", str(d), "--json"])
    assert code == 0, err
    assert not stale.exists()
