"""Shared plumbing of the study scripts: arguments, output folder, JSON of numbers, figures.

Every study is one runnable, seeded script ``studies/<name>.py`` with a ``--quick`` mode
(seconds, run by CI) and a full mode (the real result), writing its figures and a
``<name>.json`` of its numbers under ``--out`` (default ``studies/out/<name>/``), and checking
the sanity of what it shows with :func:`check` (a failed check exits with status 1).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent


def parser(name: str, doc: str) -> argparse.ArgumentParser:
    """Standard study arguments: --quick, --out DIR, --seed S."""
    p = argparse.ArgumentParser(prog=f"studies/{name}.py", description=doc)
    p.add_argument("--quick", action="store_true", help="seconds-long CI mode (coarse settings)")
    p.add_argument("--out", default=None, help=f"output folder (default studies/out/{name})")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    return p


def out_dir(args, name: str) -> Path:
    d = Path(args.out) if args.out else ROOT / "out" / name
    d.mkdir(parents=True, exist_ok=True)
    return d


def _clean(x):
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, float) and not math.isfinite(x):
        raise ValueError(f"non-finite number in a study result: {x}")
    if isinstance(x, Path):
        return str(x)
    return x


def write_json(path: Path, doc: dict) -> Path:
    """Write the study's numbers (refuses NaN/inf: a study never reports a silent NaN)."""
    doc = dict(doc)
    doc.setdefault("written_at_unix_s", time.time())
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(_clean(doc), indent=1, allow_nan=False) + "\n")
    tmp.replace(path)
    return path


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
