"""Benchmark of the CLI's start-up (issue 13 item 4): CPU time of light commands against empty interpreters.

Measures, in one run and on the same machine, the CPU time (user + system, from
``resource.getrusage(RUSAGE_CHILDREN)`` around each child process) of

- ``python -c pass`` (the floor: an empty interpreter) and ``python -c "import numpy"``,
- ``gearmod cases``, ``gearmod show tractor28x43``, ``gearmod analyze tractor28x43 --samples 15``
  (each as ``python -m gearmod ...``),

takes the median of ``--runs`` runs (default 10) of each and prints the ratios to the two baselines.
Run: ``PYTHONPATH=. python studies/benchmarks/bench_startup.py [--runs 10] [--json FILE]``.
Target: ``cases`` and ``show`` within a few × ``python -c pass`` and below ``import numpy``. CPU times depend
on the machine; nothing here is a test.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

COMMANDS = {
    "python -c pass": [sys.executable, "-c", "pass"],
    "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
    "gearmod cases": [sys.executable, "-m", "gearmod", "cases"],
    "gearmod show tractor28x43": [sys.executable, "-m", "gearmod", "show", "tractor28x43"],
    "gearmod analyze tractor28x43 --samples 15": [sys.executable, "-m", "gearmod", "analyze", "tractor28x43",
                                                  "--samples", "15"],
}


def cpu_seconds(argv, env) -> float:
    """User + system CPU time of one child process [s]."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    r = subprocess.run(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({r.returncode}): {r.stderr.decode()[-2000:]}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               GEARMOD_PROGRESS="off")
    for cmd in COMMANDS.values():  # warm the file cache (and byte-code) once
        cpu_seconds(cmd, env)
    samples = {k: [] for k in COMMANDS}
    for _ in range(a.runs):  # interleaved, so that a slow spell of the machine hits every command alike
        for k, cmd in COMMANDS.items():
            samples[k].append(cpu_seconds(cmd, env))
    med = {k: statistics.median(v) for k, v in samples.items()}
    empty, numpy_ = med["python -c pass"], med["python -c 'import numpy'"]
    print(f"CPU time, median of {a.runs} runs [s]   (× python -c pass, × import numpy)")
    rows = []
    for k, v in med.items():
        rows.append({"command": k, "cpu_s": v, "x_empty": v / empty, "x_numpy": v / numpy_})
        print(f"  {k:44s} {v:7.3f}   {v / empty:6.1f}×   {v / numpy_:5.2f}×")
    if a.json:
        Path(a.json).write_text(json.dumps({"runs": a.runs, "python": sys.version.split()[0], "rows": rows},
                                           indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
