"""Re-record the analysis numbers of tests/data/spur_reference_issue16.json (tests/unit/test_spur_unchanged.py).

That fixture holds ``gearmod analyze CASE --samples 15 --json`` and ``gearmod show CASE --json`` of the two
built-in spur cases, recorded at commit 65e200d (before the helical code of issue 16), to show that later code
leaves the spur numbers as they were. A deliberate change of the fast model (the calibration refit of issue 17
item 6: β(h_f), b(h_f, z, s_R/m)) moves the analysis numbers; this script re-records them:

- ``show`` (geometry): its recorded keys must be exactly the recorded values (checked; the script refuses
  to write otherwise);
- ``analyze``: the values of the RECORDED keys only are replaced by today's output (keys added since stay
  out of the fixture, as before), and ``note`` says when and why.

Run: ``PYTHONPATH=. python studies/record_spur_reference.py --reason "..."`` (seconds).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIXTURE = ROOT / "tests" / "data" / "spur_reference_issue16.json"
CASES = ("kahraman1997", "tractor28x43")


def _run(argv) -> dict:
    from gearmod.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main([*argv, "--json"])
    if rc != 0:
        raise SystemExit(f"gearmod {' '.join(argv)} exited {rc}")
    return json.loads(buf.getvalue())


def recorded_keys(want, got, path=""):
    """``got`` restricted to the structure of ``want`` (the recorded keys)."""
    if isinstance(want, dict):
        missing = [k for k in want if k not in got]
        if missing:
            raise SystemExit(f"{path}: recorded keys disappeared: {missing}")
        return {k: recorded_keys(v, got[k], f"{path}/{k}") for k, v in want.items()}
    if isinstance(want, list):
        if not isinstance(got, list) or len(got) != len(want):
            raise SystemExit(f"{path}: list length changed")
        return [recorded_keys(w, g, f"{path}[{i}]") for i, (w, g) in enumerate(zip(want, got, strict=True))]
    return got


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reason", required=True, help="why the analysis numbers moved (written into the note)")
    args = ap.parse_args(argv)
    ref = json.loads(FIXTURE.read_text())
    for case in CASES:
        if recorded_keys(ref["show"][case], _run(["show", case]), case) != ref["show"][case]:
            raise SystemExit(f"gearmod show {case}: the geometry differs from the recorded one; not re-recording")
    commit = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=7"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    for case in CASES:
        ref["analyze"][case] = recorded_keys(ref["analyze"][case],
                                             _run(["analyze", case, "--samples", "15", "--no-progress"]), case)
    base = ref["note"].split(" Analysis re-recorded")[0]
    ref["note"] = (f"{base} Analysis re-recorded by studies/record_spur_reference.py on top of commit {commit}: "
                   f"{args.reason} (show unchanged, checked).")
    FIXTURE.write_text(json.dumps(ref, indent=1, sort_keys=True) + "\n")
    print(f"wrote {FIXTURE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
