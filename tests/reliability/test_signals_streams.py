"""SIGTERM and closed standard streams (docs/contract.md, exit statuses): SIGTERM ends a run as Ctrl-C does (exit
130, ``gearmod: interrupted``, the checkpoint kept and resumable); a closed stdout is an OS error (exit 3) refused
before anything runs; a closed or full stderr does not change the status (an input error stays exit 2).

Nothing depends on wall time: the signal is sent once the run has written its checkpoint (polled), the timeouts only
bound a hung process."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from .conftest import subprocess_env

HANG_S = 300  # only bounds a hung subprocess
PY = sys.executable


def _sh(cmd: str, tmp_path) -> subprocess.CompletedProcess:
    return subprocess.run(["sh", "-c", cmd], cwd=tmp_path, capture_output=True, timeout=HANG_S, env=subprocess_env())


def test_closed_stdout_is_an_os_error_before_anything_runs(tmp_path):
    """fd 1 not open (``>&-``): exit 3 and one line naming stdout; the run writes nothing."""
    r = _sh(f"exec >&-; {PY} -m gearmod analyze tractor28x43 --samples 16 --json --out res", tmp_path)
    assert r.returncode == 3, r.stderr
    assert r.stderr.decode().splitlines() == ["gearmod: error: stdout: closed (file descriptor 1 is not open)"]
    assert not (tmp_path / "res").exists()


@pytest.mark.parametrize("redirect", ["2>&-", "2>/dev/full"])
def test_a_closed_or_full_stderr_keeps_the_status(tmp_path, redirect):
    """An input error is exit 2 whether or not its line can be written."""
    r = _sh(f"{PY} -m gearmod analyze no-such-case.toml {redirect}", tmp_path)
    assert r.returncode == 2


def test_main_restores_the_callers_sigterm_handler_and_stderr():
    """In-process calls (the API's users, these tests) get their own handler and stream back."""
    from gearmod.cli import main

    before_handler, before_err = signal.getsignal(signal.SIGTERM), sys.stderr
    assert main(["cases"]) == 0
    assert signal.getsignal(signal.SIGTERM) is before_handler and sys.stderr is before_err


def test_sigterm_ends_a_run_as_ctrl_c_and_the_checkpoint_resumes(tmp_path):
    """SIGTERM once the checkpoint exists: exit 130, ``gearmod: interrupted``, the checkpoint intact; ``--resume``
    then finishes the run (exit 0)."""
    out = tmp_path / "run"
    env = dict(subprocess_env(), GEARMOD_CHECKPOINT_SECONDS="0")  # a checkpoint after every generation
    argv = [PY, "-m", "gearmod", "optimize", "tractor28x43", "--objective", "ppte", "--algorithm", "ga",
            "--samples", "15", "--seed", "3", "--pop", "20", "--generations", "400", "--no-progress", "--out", str(out)]
    proc = subprocess.Popen(argv, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    ckpt = out / "checkpoint.pkl"
    deadline = time.monotonic() + HANG_S
    while proc.poll() is None and not ckpt.exists():
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("optimize subprocess hung")
        time.sleep(0.005)
    if proc.poll() is not None:
        pytest.fail(f"the run ended (status {proc.returncode}) before its first checkpoint: make it longer")
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=HANG_S)
    assert proc.returncode == 130, err
    assert err.decode().strip().splitlines()[-1] == "gearmod: interrupted"
    assert ckpt.stat().st_size > 0  # written atomically (temporary file + os.replace); --resume checks its signature
    r = subprocess.run([PY, "-m", "gearmod", "optimize", "tractor28x43", "--resume", str(out), "--no-progress"],
                       cwd=tmp_path, capture_output=True, timeout=HANG_S, env=env)
    assert r.returncode == 0, r.stderr
    assert (out / "record.json").exists()
