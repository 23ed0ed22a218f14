"""Hostile run folders and checkpoint keys (fuzz report, items 1, 2, 5, 12, 14; docs/contract.md#file-limits).

A FIFO or a device (or a link to one) where gearmod reads a file of a run folder or the checkpoint key is
refused at once (exit 2 naming ``--resume`` or ``RUN_DIR`` and the file; exit 3 naming the key); a file above
its bound (gearmod.limits) is refused without being read; JSON nested too deeply is damaged content (exit 2,
not a RecursionError); a symbolic link or FIFO as ``.gearmod.lock`` is refused and never followed (the file it
points to is left untouched); an OSError without a file name blames stdout only when stdout can have caused
it; a new run into an old folder removes the old run's outputs before anything else.

Every command that could hang or fill memory before the fix runs in a subprocess with a timeout and a 2 GiB
address-space limit, so a regression fails the test instead of hanging it or exhausting the machine.
"""

from __future__ import annotations

import errno
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

TINY = ["--pop", "4", "--generations", "1", "--samples", "16", "--no-progress"]
TIMEOUT_S = 60
MEMORY_LIMIT = 2 * 1024**3


def _limit_memory():  # runs in the child: a read of /dev/zero ends in MemoryError, not the OOM killer
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


@pytest.fixture(scope="module")
def key_env(tmp_path_factory) -> dict:
    """The environment of the subprocesses: a checkpoint key of this module (never the user's own)."""
    env = dict(os.environ)
    env["GEARMOD_CHECKPOINT_KEY"] = str(tmp_path_factory.mktemp("key") / "checkpoint.key")
    env["GEARMOD_PROGRESS"] = "off"
    env.pop("GEARMOD_DEBUG", None)
    return env


def gearmod(args, env, cwd) -> tuple[int, str]:
    """(exit status, stderr) of ``python -m gearmod ARGS``, bounded in time and memory."""
    p = subprocess.run([sys.executable, "-m", "gearmod", *map(str, args)], cwd=cwd, env=env, capture_output=True,
                       text=True, timeout=TIMEOUT_S, preexec_fn=_limit_memory, stdin=subprocess.DEVNULL)
    return p.returncode, p.stderr


def assert_one_error(err: str, field: str, *names: str) -> None:
    assert err.startswith(f"gearmod: error: {field}") and err.count("\n") == 1, err
    assert "Traceback" not in err and "internal error" not in err, err
    for n in names:
        assert n in err, err


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory, key_env) -> Path:
    """A complete optimize run folder (record, spec, identity, checkpoint, ...), made once."""
    base = tmp_path_factory.mktemp("runs")
    code, err = gearmod(["optimize", "tractor28x43", *TINY, "--out", base / "run"], key_env, base)
    assert code == 0, err
    assert (base / "run" / "checkpoint.pkl").is_file()
    return base / "run"


def copy_of(run_folder: Path, tmp_path: Path, name: str = "R") -> Path:
    d = tmp_path / name
    shutil.copytree(run_folder, d, symlinks=True)
    return d


def make_hostile(path: Path, kind: str) -> None:
    """Replace ``path`` with a FIFO or a symbolic link to /dev/zero."""
    path.unlink(missing_ok=True)
    if kind == "fifo":
        os.mkfifo(path)
    else:
        path.symlink_to("/dev/zero")


# --------------------------------------------------------------------------- item 1: the checkpoint key
@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "folder", "too-large"])
def test_checkpoint_key_that_is_not_a_small_regular_file_is_refused(tmp_path, key_env, kind):
    """GEARMOD_CHECKPOINT_KEY naming a FIFO hung the run, /dev/zero filled memory (OOM-killed)."""
    key = tmp_path / "key"
    if kind == "fifo":
        os.mkfifo(key)
    elif kind == "dev-zero":
        key = Path("/dev/zero")
    elif kind == "folder":
        key.mkdir()
    else:
        key.write_bytes(b"k" * 5000)
    env = {**key_env, "GEARMOD_CHECKPOINT_KEY": str(key)}
    code, err = gearmod(["optimize", "tractor28x43", *TINY, "--out", tmp_path / "out"], env, tmp_path)
    assert code == 3, err
    assert_one_error(err, "checkpoint key", str(key))


# --------------------------------------------------------------------------- item 2: files of a run folder
@pytest.mark.parametrize("kind", ["fifo", "dev-zero"])
@pytest.mark.parametrize("name", ["checkpoint.pkl", "spec.json", "identity.json"])
def test_resume_refuses_a_fifo_or_device_in_the_run_folder(run_folder, tmp_path, key_env, name, kind):
    """A FIFO (or a link to /dev/zero) as checkpoint.pkl, spec.json or identity.json hung --resume or filled memory."""
    d = copy_of(run_folder, tmp_path)
    make_hostile(d / name, kind)
    code, err = gearmod(["optimize", "tractor28x43", "--resume", d, "--no-progress"], key_env, tmp_path)
    assert code == 2, err
    assert_one_error(err, "--resume", str(d / name), "not a regular file")


@pytest.mark.parametrize("kind", ["fifo", "dev-zero"])
@pytest.mark.parametrize("name", ["record.json", "spec.json"])
def test_report_refuses_a_fifo_or_device_in_the_run_folder(run_folder, tmp_path, key_env, name, kind):
    """The same files read by ``gearmod report`` are refused naming its folder argument."""
    d = copy_of(run_folder, tmp_path)
    make_hostile(d / name, kind)
    code, err = gearmod(["report", d, "--out", tmp_path / "r.html"], key_env, tmp_path)
    assert code == 2, err
    assert_one_error(err, "RUN_DIR", str(d / name), "not a regular file")
    assert not (tmp_path / "r.html").exists()


def test_a_link_to_a_regular_file_in_the_run_folder_is_followed(run_folder, tmp_path, key_env):
    """Only what is not a regular file after following the link is refused: a linked checkpoint resumes."""
    d = copy_of(run_folder, tmp_path)
    kept = tmp_path / "elsewhere.pkl"
    shutil.move(d / "checkpoint.pkl", kept)
    (d / "checkpoint.pkl").symlink_to(kept)
    code, err = gearmod(["optimize", "tractor28x43", "--resume", d, "--no-progress"], key_env, tmp_path)
    assert code == 0, err


@pytest.mark.parametrize("cmd, name, field", [("resume", "spec.json", "--resume"),
                                              ("resume", "identity.json", "--resume"),
                                              ("report", "record.json", "RUN_DIR")])
def test_run_folder_files_above_their_bound_are_not_read(run_folder, tmp_path, key_env, cmd, name, field):
    """A (sparse) file above gearmod.limits' bound is refused from its size, never read into memory."""
    from gearmod.limits import MAX_RUN_FILE_BYTES, MAX_RUN_SPEC_BYTES

    d = copy_of(run_folder, tmp_path)
    limit = MAX_RUN_FILE_BYTES if name == "record.json" else MAX_RUN_SPEC_BYTES
    os.truncate(d / name, limit + 1)
    args = (["optimize", "tractor28x43", "--resume", d, "--no-progress"] if cmd == "resume"
            else ["report", d, "--out", tmp_path / "r.html"])
    code, err = gearmod(args, key_env, tmp_path)
    assert code == 2, err
    assert_one_error(err, field, str(d / name), f"the limit is {limit} bytes")


# --------------------------------------------------------------------------- item 3: JSON nested too deeply
@pytest.mark.parametrize("cmd, name, field", [("resume", "spec.json", "--resume"),
                                              ("resume", "identity.json", "--resume"),
                                              ("report", "record.json", "record.json"),
                                              ("report", "spec.json", "spec.json")])
def test_deeply_nested_json_in_the_run_folder_is_damaged_content(run_folder, tmp_path, key_env, cmd, name, field):
    """JSON nested 200 000 deep raised RecursionError (exit 1) where record.json, spec.json, identity.json are read."""
    d = copy_of(run_folder, tmp_path)
    (d / name).write_text("[" * 200_000 + "]" * 200_000)
    args = (["optimize", "tractor28x43", "--resume", d, "--no-progress"] if cmd == "resume"
            else ["report", d, "--out", tmp_path / "r.html"])
    code, err = gearmod(args, key_env, tmp_path)
    assert code == 2, err
    assert_one_error(err, field, name, "nested too deeply")


def test_deeply_nested_checkpoint_header_is_damaged(tmp_path):
    """The signed checkpoint's JSON header line (up to 4096 bytes) nested too deeply: damaged, not exit 1."""
    from gearmod.problems.identity import MAGIC, verify

    from gearmod.errors import GearmodInputError

    path = tmp_path / "checkpoint.pkl"
    with pytest.raises(GearmodInputError, match="damaged") as e:
        verify(MAGIC + b"[" * 4000 + b"\n" + b"payload", path, "0" * 64)
    assert e.value.field == "--resume" and str(path) in e.value.reason


# --------------------------------------------------------------------------- item 4: the lock file
@pytest.mark.parametrize("mode", ["new", "resume"])
def test_a_symlinked_lock_is_refused_and_its_target_untouched(run_folder, tmp_path, key_env, mode):
    """A .gearmod.lock linking to a user's file was opened following the link and truncated it (data loss),
    even when the run was then refused."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious data\n")
    d = copy_of(run_folder, tmp_path)
    (d / ".gearmod.lock").unlink(missing_ok=True)
    (d / ".gearmod.lock").symlink_to(victim)
    flag = "--resume" if mode == "resume" else "--out"
    args = (["optimize", "tractor28x43", "--resume", d, "--no-progress"] if mode == "resume"
            else ["optimize", "tractor28x43", *TINY, "--out", d])
    code, err = gearmod(args, key_env, tmp_path)
    assert code == 2, err
    assert_one_error(err, flag, str(d / ".gearmod.lock"), "symbolic link")
    assert victim.read_text() == "precious data\n"
    dangling = tmp_path / "nowhere.txt"  # a link that leads nowhere: nothing is created there either
    (d / ".gearmod.lock").unlink()
    (d / ".gearmod.lock").symlink_to(dangling)
    code, err = gearmod(args, key_env, tmp_path)
    assert code == 2 and not dangling.exists(), err


def test_a_fifo_lock_is_refused_naming_the_lock_not_stdout(tmp_path, key_env):
    """A FIFO as .gearmod.lock gave 'stdout: Invalid argument' (ftruncate's EINVAL, an OSError with no file name)."""
    d = tmp_path / "L"
    d.mkdir()
    os.mkfifo(d / ".gearmod.lock")
    code, err = gearmod(["optimize", "tractor28x43", *TINY, "--out", d], key_env, tmp_path)
    assert code == 2, err
    assert_one_error(err, "--out", str(d / ".gearmod.lock"), "not a regular file")
    assert "stdout" not in err


@pytest.mark.parametrize("error, where", [(OSError(errno.EINVAL, "Invalid argument"), "operating-system error"),
                                          (OSError(errno.ENOSPC, "No space left on device"), "stdout")])
def test_an_oserror_without_a_file_name_blames_stdout_only_when_it_can_be_stdout(capsys, monkeypatch, error, where):
    """cli's generic OSError handler named stdout for every error without a file name."""
    import gearmod.cli as cli
    from gearmod.exit_status import OS

    def failing(args):
        raise error

    monkeypatch.setitem(cli.COMMANDS, "cases", failing)
    code = cli.main(["cases"])
    err = capsys.readouterr().err
    assert code == OS
    assert_one_error(err, where, error.strerror)


# --------------------------------------------------------------------------- item 5: a new run replaces the old
def test_an_interrupted_new_run_leaves_no_outputs_of_the_previous_run(run_folder, tmp_path, key_env, monkeypatch):
    """A new run into an old folder, interrupted, left the old record.json, best_design.toml, designs.csv,
    history.csv and figure beside its new spec.json, and ``report`` showed the old record as the new run's."""
    from gearmod.problems.checkpoint import RUN_OUTPUTS, RunInterrupted
    from gearmod.problems.optimise import run_optimisation
    from gearmod.problems.runspec import RunSpec

    monkeypatch.setenv("GEARMOD_CHECKPOINT_KEY", key_env["GEARMOD_CHECKPOINT_KEY"])
    d = copy_of(run_folder, tmp_path)
    (d / "notes.txt").write_text("the user's own file\n")
    assert all((d / n).exists() for n in RUN_OUTPUTS)
    spec = RunSpec(case="tractor28x43", pop=6, generations=3, samples=16)
    with pytest.raises(RunInterrupted):
        run_optimisation(spec, out_dir=d, _stop_after=1)
    assert sorted(n for n in RUN_OUTPUTS if (d / n).exists()) == ["checkpoint.pkl"]  # the new run's own
    assert (d / "notes.txt").read_text() == "the user's own file\n"
    assert '"pop": 6' in (d / "spec.json").read_text()
    code, err = gearmod(["report", d, "--out", tmp_path / "r.html"], key_env, tmp_path)
    assert code == 2, err
    assert_one_error(err, "RUN_DIR", str(d))


def test_a_failed_write_names_the_file_not_stdout(tmp_path, monkeypatch, capsys):
    """A full disk while a result file is written (an OSError of a descriptor, no file name) names that file, not
    stdout, and is an OS error (exit 3); the temporary file is removed."""
    import errno

    from gearmod import io as gio
    from gearmod.cli import main

    real_fsync = gio.os.fsync

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(gio.os, "fsync", full)
    out = tmp_path / "res"
    code = main(["analyze", "tractor28x43", "--samples", "16", "--no-progress", "--out", str(out)])
    monkeypatch.setattr(gio.os, "fsync", real_fsync)
    err = capsys.readouterr().err
    assert code == 3, err
    line = err.strip().splitlines()[-1]
    assert line.startswith(f"gearmod: error: {out}") and "No space left on device" in line, line
    assert not [f for f in out.iterdir() if f.name.endswith(".tmp")]
