"""Shared plumbing of the study scripts: arguments, output folder, JSON of numbers, figures.

Every study is one runnable, seeded script ``studies/<name>.py`` with a ``--quick`` mode
(seconds, run by CI) and a full mode (the real result), writing its figures and a
``<name>.json`` of its numbers under ``--out`` (default ``studies/out/<name>/``), and checking
the sanity of what it shows with :func:`check` (a failed check exits with status 1).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from gearmod.io import atomic_write_text, dumps, to_json

ROOT = Path(__file__).resolve().parent


def parser(name: str, doc: str) -> argparse.ArgumentParser:
    """Standard study arguments: --quick, --out DIR, --seed S."""
    p = argparse.ArgumentParser(prog=f"studies/{name}.py", description=doc)
    p.add_argument("--quick", action="store_true", help="seconds-long CI mode (coarse settings)")
    p.add_argument("--out", default=None, help=f"output folder (default studies/out/{name})")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    return p


def out_dir(args, name: str) -> Path:
    """The study's output folder (``--out``, default ``studies/out/<name>``), created when absent. A path that exists
    and is not a folder, or one that cannot be created, ends the script with a message naming --out (status 1), not
    a traceback."""
    d = Path(args.out) if args.out else ROOT / "out" / name
    if d.exists() and not d.is_dir():
        raise SystemExit(f"--out: {d} exists and is not a folder")
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise SystemExit(f"--out: cannot create the folder {d}: {exc.strerror or exc}") from exc
    return d


def _clean(x):
    """Plain JSON values of a study's numbers; a non-finite number raises (gearmod.io.to_json)."""
    return to_json(x, nonfinite="error")


def write_json(path: Path, doc: dict) -> Path:
    """Write the study's numbers (refuses NaN/inf: a study never reports a silent NaN)."""
    doc = dict(doc)
    doc.setdefault("written_at_unix_s", time.time())
    return atomic_write_text(path, dumps(doc, nonfinite="error", indent=1))


def git_commit() -> str:
    """The checkout's commit as ``git describe --always --dirty --abbrev=7`` prints it (a fit block's provenance)."""
    import subprocess

    return subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=7"], capture_output=True,
                          text=True).stdout.strip()


def write_data_block(data_file: Path, key: str, block: dict) -> None:
    """Store ``block`` as ``key`` of a shipped data file (gearmod/compliance/data/*.json), the rest unchanged
    (gearmod.io.write_json: atomic, refuses NaN/inf)."""
    import json

    from gearmod.io import write_json as _write

    doc = json.loads(Path(data_file).read_text(encoding="utf-8"))
    doc[key] = block
    _write(data_file, doc, nonfinite="error")
    print(f"wrote {key} to {data_file}")


def axial_pair(ap: argparse.ArgumentParser, text: str) -> tuple[float, float]:
    """``--axial C,N``: two finite non-negative numbers (the helical axial factor's C and n), else a usage error
    naming the flag (exit 2)."""
    import math

    try:
        cn = tuple(float(v) for v in text.split(","))
    except ValueError:
        cn = ()
    if len(cn) != 2 or not all(math.isfinite(v) and v >= 0.0 for v in cn):
        ap.error(f"--axial: two non-negative numbers C,N expected, got {text!r}")
    return cn


def check(condition: bool, message: str) -> None:
    """A sanity check of what the study shows; failing ones end the script with status 1."""
    if not condition:
        sys.stderr.write(f"study check failed: {message}\n")
        sys.exit(1)


def plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as _plt

    return _plt
