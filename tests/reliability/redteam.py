"""Helpers of the red-team suite (issue 12): run a hostile case, classify its outcome, count it.

Outcomes (conftest.REDTEAM): ``refused`` (the documented exit status, ONE stderr line
``gearmod: error: <field>: <reason>`` naming the expected field, nothing on stdout), ``accepted`` (a
case that is legitimate and ran), and the four that must stay zero: ``traceback`` (an exception out of
``main``, status 1, or a traceback on stderr), ``hang`` (a subprocess past its time bound),
``silent_wrong`` (status 0 or another status where a refusal was due, or a wrong result) and
``data_loss`` (another run's files changed).
"""

from __future__ import annotations

import hashlib
import subprocess
from pathlib import Path

import pytest

from gearmod.exit_status import INPUT

from .conftest import PY, redteam, run_cli, subprocess_env

HANG_S = 60  # bounds a subprocess that should end at once (a FIFO read blocks forever)


def classify(code: int, out: str, err: str, *, refuse: bool, field: str | None = None,
             status: int = INPUT) -> str:
    if code == 1 or "Traceback" in err:
        return "traceback"
    if not refuse:
        return "accepted" if code == 0 else "silent_wrong"
    lines = err.strip("\n").splitlines()
    if code != status or len(lines) != 1 or not lines[0].startswith("gearmod: ") or out.strip():
        return "silent_wrong"
    if field is not None and field not in lines[0]:
        return "silent_wrong"
    return "refused"


def cli_case(capsys, cls: str, argv, *, refuse: bool = True, field: str | None = None, status: int = INPUT):
    """Run ``gearmod argv`` in-process; count and assert its outcome; returns (code, out, err)."""
    try:
        code, out, err = run_cli(capsys, argv)
    except BaseException as e:  # anything escaping main is the traceback a user would see
        redteam(cls, "traceback")
        pytest.fail(f"{type(e).__name__} escaped main: {e}")
    outcome = classify(code, out, err, refuse=refuse, field=field, status=status)
    redteam(cls, outcome)
    assert outcome == ("refused" if refuse else "accepted"), (argv, code, out[-500:], err[-2000:])
    return code, out, err


def sub_case(cls: str, argv, cwd, *, refuse: bool = True, field: str | None = None, status: int = INPUT,
             stdout=subprocess.PIPE, env=None):
    """Run ``python -m gearmod argv`` as a subprocess bounded by HANG_S; count and assert its outcome."""
    try:
        r = subprocess.run([PY, "-m", "gearmod", *map(str, argv)], cwd=cwd, stdout=stdout,
                           stderr=subprocess.PIPE, timeout=HANG_S, env=env or subprocess_env())
    except subprocess.TimeoutExpired:
        redteam(cls, "hang")
        pytest.fail(f"gearmod {argv} hung (> {HANG_S} s)")
    out = r.stdout.decode(errors="replace") if isinstance(r.stdout, bytes) else ""
    err = r.stderr.decode(errors="replace")
    outcome = classify(r.returncode, out, err, refuse=refuse, field=field, status=status)
    redteam(cls, outcome)
    assert outcome == ("refused" if refuse else "accepted"), (argv, r.returncode, err[-2000:])
    return r.returncode, out, err


def digest_tree(folder: Path) -> dict:
    """{name: sha256} of the files of a folder (the lock file aside): what a refusal must not change."""
    return {f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in sorted(Path(folder).iterdir())
            if f.is_file() and f.name != ".gearmod.lock"}


def assert_unchanged(cls: str, before: dict, folder: Path):
    after = digest_tree(folder)
    if after != before:
        redteam(cls, "data_loss")
        pytest.fail(f"{folder} changed: {sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))}")
