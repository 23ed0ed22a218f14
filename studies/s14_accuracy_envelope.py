"""The fast model's accuracy envelope from Study 14's rows (issue 17 item 6): the data of the accuracy statement every
fast-model ``analyze`` carries (``fast_model_accuracy``; docs/theory.md#fast-model-accuracy).

Reads ``studies/data/s14_fe3d_population_rows.jsonl`` (the population's rows: the 3-D reference and both face
couplings of the fast model, each gear at 120 and 360 N/mm, unmodified and relieved), reduces it with
:func:`gearmod.compliance.accuracy.envelope_from_rows` (the largest error per face coupling and cell (β, b/m)), and
prints the table; ``--write`` stores it as ``gearmod/compliance/data/fast_model_accuracy.json`` with the rows'
sha256, so a refreshed population run that is not carried into the envelope fails
``tests/unit/test_fast_model_accuracy.py``. No model is evaluated; under a second.

Run: ``PYTHONPATH=. python studies/s14_accuracy_envelope.py [--write]``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from gearmod.compliance import accuracy

ROWS = Path(__file__).with_name("data") / "s14_fe3d_population_rows.jsonl"
REFERENCE = ("gearmod's 3-D linear-elastic FE (--stiffness fe3d; Study 14's mesh, S = 10 face slices, the "
             "converged evaluation) on the 54 gears of Study 14 (docs/REPRODUCTION.md)")


def build(rows_path: Path = ROWS) -> dict:
    """The shipped file's content for the rows at ``rows_path``."""
    rows = [json.loads(line) for line in rows_path.read_text().splitlines() if line.strip()]
    env = accuracy.envelope_from_rows(rows)
    return {
        "schema": accuracy.SCHEMA,
        "schema_version": accuracy.SCHEMA_VERSION,
        "reference": REFERENCE,
        "rows_file": f"studies/data/{rows_path.name}",
        "rows_sha256": accuracy.rows_digest(rows_path),
        "n_gears": sum(1 for r in rows if "error" not in r),
        "population": ("1:1 pairs of identical gears, m_n = 3 mm, steel, solid discs, aligned, no lead modification; "
                       "relieved design: linear tip relief of the mean mesh deflection on both gears"),
        "command": "PYTHONPATH=. python studies/s14_accuracy_envelope.py --write",
        **env,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="store gearmod/compliance/data/fast_model_accuracy.json")
    args = ap.parse_args(argv)
    doc = build()
    print(f"{'coupling':12s} {'beta':>5s} {'b/m':>5s} {'gears':>5s} {'k0 %':>6s} {'PPTE u':>7s} {'PPTE r':>7s} "
          f"{'/target':>7s} misses")
    for c in doc["cells"]:
        p = c["ppte_error_um_max"]
        print(f"{c['coupling']:12s} {c['beta_deg']:5g} {c['b_over_m']:5g} {len(c['gears']):5d} "
              f"{c['k0_error_pct_max']:6.2f} {p['unmodified']:7.3f} {p['relieved']:7.3f} "
              f"{c['ppte_error_over_target_max']:7.2f} {c['misses']}/{c['checks']}")
    if args.write:
        accuracy.DATA_FILE.write_text(json.dumps(doc, indent=1) + "\n")
        print(f"wrote {accuracy.DATA_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
