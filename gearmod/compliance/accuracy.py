"""How accurate the fast model is near a given pair: its measured error against the 3-D finite-element reference on
the population of Study 14 (issue 17 item 6), stated beside every fast-model result.

Theory and provenance: docs/theory.md#fast-model-accuracy; the numbers are a reduction of the population's rows
(``studies/data/s14_fe3d_population_rows.jsonl``, docs/REPRODUCTION.md Study 14) made by
:func:`envelope_from_rows` and shipped as ``data/fast_model_accuracy.json`` (``studies/s14_accuracy_envelope.py
--write`` rebuilds it; ``tests/unit/test_fast_model_accuracy.py`` checks the shipped file against the shipped rows).

What it is: for each face coupling of the fast model (``independent``, ``elastic``) and each cell (β, b/m) of the
population's design (β = 0, 15, 30°; b/m = 3, 6, 10, 20), the largest error over the cell's gears (both halves of the
study: the fit half is in-sample for the few fitted factors, the held-out half is not; the counts of both are given),
both loads (120 and 360 N/mm) and both designs (unmodified, a linear tip relief of the mean mesh deflection): the
relative error of k0 [%], the absolute error of the PPTE [µm] per design, and the largest ratio of the PPTE error to
the issue's target max(5 % of the reference's unmodified PPTE, 0.1 µm). A pair is looked up in the cells bracketing
its helix angle (absolute value) and its b/m (the largest over them, not an interpolation).

What it is not: a bound for this pair. The reference is gearmod's own 3-D FE model at the study's mesh and S = 10
face slices (at β = 30° both models are unconverged in S there, docs/theory.md#slice-convergence); the population is
of 1:1 pairs of identical gears with m = 3 mm, steel, solid discs (no web), aligned, no lead modification; quantities
of the pair outside the population's ranges are listed (``outside_population``) and then the cells are those at the
nearest edge, an extrapolation.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from pathlib import Path

DATA_FILE = Path(__file__).with_name("data") / "fast_model_accuracy.json"
SCHEMA = "gearmod-fast-model-accuracy"
SCHEMA_VERSION = 1
#: the issue's targets (issue 17 item 6): k0 within 3 %, the PPTE error at most
#: max(5 % of the reference's unmodified PPTE, 0.1 µm)
K0_TARGET_PCT = 3.0
PPTE_TARGET_REL = 0.05
PPTE_TARGET_FLOOR_UM = 0.1
COUPLINGS = ("independent", "elastic")
#: the population's quantities whose range is checked: (row key, how the pair's value is named)
RANGE_KEYS = {
    "z": "number of teeth z",
    "x": "profile shift x [modules]",
    "hf": "dedendum h_f/m_n [modules]",
    "sR": "rim thickness below the root circle s_R/m_n [modules]",
    "b_over_m": "contact width over normal module b/m_n",
    "beta_deg": "helix angle (absolute value) [deg]",
    "w_N_per_mm": "load intensity F_bn/b [N/mm]",
}
_TOL = 1e-6


def _limit_um(ld: dict) -> float:
    return max(PPTE_TARGET_REL * ld["fe3d_unmod"]["ppte_um"], PPTE_TARGET_FLOOR_UM)


def envelope_from_rows(rows: list[dict]) -> dict:
    """The accuracy envelope (the shipped file's ``cells`` and ``ranges``) of Study 14's rows (dicts of
    ``s14_fe3d_population_rows.jsonl``; rows with ``error`` are skipped). Pure arithmetic, no model is evaluated."""
    cells: dict = {}
    ranges = {k: [math.inf, -math.inf] for k in RANGE_KEYS}
    for r in rows:
        if "error" in r:
            continue
        beta = float(r.get("beta_deg") or 0.0)
        vals = {"z": r["z"], "x": r["x"], "hf": r["hf"], "sR": r["sR"], "b_over_m": r["b_over_m"], "beta_deg": beta}
        for ld in r["loads"]:
            vals["w_N_per_mm"] = ld["w_N_per_mm"]
            for k, v in vals.items():
                ranges[k] = [min(ranges[k][0], float(v)), max(ranges[k][1], float(v))]
        for coupling in COUPLINGS:
            key = f"{coupling}|{beta:g}|{float(r['b_over_m']):g}"
            c = cells.setdefault(key, {"coupling": coupling, "beta_deg": beta, "b_over_m": float(r["b_over_m"]),
                                       "gears": [], "fit_half": 0, "held_out": 0, "checks": 0, "misses": 0,
                                       "k0_error_pct_max": 0.0, "ppte_error_um_max": {"unmodified": 0.0,
                                                                                      "relieved": 0.0},
                                       "ppte_error_over_target_max": 0.0})
            c["gears"].append(r["id"][:3])
            c["fit_half" if r["half"] == "fit" else "held_out"] += 1
            for ld in r["loads"]:
                lim = _limit_um(ld)
                for design, name in (("unmod", "unmodified"), ("relieved", "relieved")):
                    fast, ref = ld[f"{coupling}_{design}"], ld[f"fe3d_{design}"]
                    dk = abs(fast["k0_N_per_m"] / ref["k0_N_per_m"] - 1.0) * 100.0
                    dp = abs(fast["ppte_um"] - ref["ppte_um"])
                    c["checks"] += 2
                    c["misses"] += int(dk > K0_TARGET_PCT) + int(dp > lim)
                    c["k0_error_pct_max"] = max(c["k0_error_pct_max"], dk)
                    c["ppte_error_um_max"][name] = max(c["ppte_error_um_max"][name], dp)
                    c["ppte_error_over_target_max"] = max(c["ppte_error_over_target_max"], dp / lim)
    for c in cells.values():
        c["gears"] = sorted(c["gears"])
        c["k0_error_pct_max"] = round(c["k0_error_pct_max"], 3)
        c["ppte_error_um_max"] = {k: round(v, 4) for k, v in c["ppte_error_um_max"].items()}
        c["ppte_error_over_target_max"] = round(c["ppte_error_over_target_max"], 3)
    return {"cells": [cells[k] for k in sorted(cells, key=lambda k: (cells[k]["coupling"], cells[k]["beta_deg"],
                                                                      cells[k]["b_over_m"]))],
            "ranges": {k: [round(lo, 6), round(hi, 6)] for k, (lo, hi) in ranges.items()}}


def rows_digest(path) -> str:
    """sha256 of the rows file (the shipped envelope names the rows it was made from)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@functools.lru_cache(maxsize=1)
def data() -> dict:
    """The shipped envelope (``data/fast_model_accuracy.json``), read once."""
    d = json.loads(DATA_FILE.read_text())
    if d.get("schema") != SCHEMA or d.get("schema_version") != SCHEMA_VERSION:
        raise RuntimeError(f"{DATA_FILE.name}: expected schema {SCHEMA} v{SCHEMA_VERSION}")
    return d


def _bracket(v: float, grid: list[float]) -> list[float]:
    """The grid values bracketing ``v`` (one when ``v`` is on the grid or beyond an edge)."""
    grid = sorted(set(grid))
    for g in grid:
        if abs(v - g) <= _TOL * max(1.0, abs(g)):
            return [g]
    if v < grid[0]:
        return [grid[0]]
    if v > grid[-1]:
        return [grid[-1]]
    hi = next(g for g in grid if g > v)
    lo = max(g for g in grid if g < v)
    return [lo, hi]


def pair_quantities(model, torque_Nm: float | None = None) -> dict:
    """The pair's values of :data:`RANGE_KEYS` (each gear's z, x, h_f, s_R/m as a (pinion, gear) pair) for a
    :class:`gearmod.contact.ContactModel` at ``torque_Nm`` (default the pair's)."""
    geo = model.geo
    gears = (geo.pinion, geo.gear_)
    mn = gears[0].normal_module_m
    beta_b = abs(geo.base_helix_angle_rad)
    w = model.load_N(torque_Nm) / math.cos(beta_b) / geo.contact_width_m / 1e3  # F_bn / b [N/mm]
    return {
        "z": [int(g.z) for g in gears],
        "x": [g.generating_shift_m / g.normal_module_m for g in gears],
        "hf": [g.rack_addendum_m / g.normal_module_m for g in gears],
        "sR": [(g.rf - g.ri) / g.normal_module_m for g in gears],
        "b_over_m": [geo.contact_width_m / mn],
        "beta_deg": [abs(math.degrees(geo.helix_angle_rad))],
        "w_N_per_mm": [w],
    }


def fast_model_accuracy(model, torque_Nm: float | None = None) -> dict:
    """The accuracy statement of the fast model near ``model``'s pair (module docstring): a dict for the JSON of
    ``analyze`` (``fast_model_accuracy``, docs/contract.md). ``applies`` False (with ``reason``) for the stiffness
    models it does not describe: ``fe3d`` (the reference itself), ``fe`` (2-D tables) and the oracle."""
    st = model.settings
    if st.oracle:
        return {"applies": False, "reason": "the oracle mode is not the fast model"}
    if st.stiffness != "analytical":
        return {"applies": False, "reason": f"--stiffness {st.stiffness}: the statement is of the fast analytical "
                                            "model (fe3d is its 3-D reference; the 2-D fe tables were not compared "
                                            "over the population)"}
    d = data()
    q = pair_quantities(model, torque_Nm)
    outside = []
    for key, vals in q.items():
        lo, hi = d["ranges"][key]
        for v in vals:
            if not (lo - _TOL * max(1.0, abs(lo)) <= v <= hi + _TOL * max(1.0, abs(hi))):
                outside.append(f"{RANGE_KEYS[key]} = {v:.4g} outside the population's {lo:g} .. {hi:g}")
                break
    coupling = st.face_coupling
    cells = [c for c in d["cells"] if c["coupling"] == coupling]
    betas = _bracket(q["beta_deg"][0], [c["beta_deg"] for c in cells])
    widths = _bracket(q["b_over_m"][0], [c["b_over_m"] for c in cells])
    use = [c for c in cells if c["beta_deg"] in betas and c["b_over_m"] in widths]
    gears = sorted({g for c in use for g in c["gears"]})

    def worst(cs):
        return {
            "k0_error_pct_max": max(c["k0_error_pct_max"] for c in cs),
            "ppte_error_um_max": {k: max(c["ppte_error_um_max"][k] for c in cs) for k in ("unmodified", "relieved")},
            "ppte_error_over_target_max": max(c["ppte_error_over_target_max"] for c in cs),
        }

    mine = worst(use)
    meets = mine["k0_error_pct_max"] <= K0_TARGET_PCT and mine["ppte_error_over_target_max"] <= 1.0
    out = {
        "applies": True,
        "coupling": coupling,
        "reference": d["reference"],
        "cells": [{"beta_deg": c["beta_deg"], "b_over_m": c["b_over_m"]} for c in use],
        "gears": len(gears),
        "gear_ids": gears,
        "checks": sum(c["checks"] for c in use),
        "misses": sum(c["misses"] for c in use),
        **mine,
        "targets": {"k0_pct": K0_TARGET_PCT, "ppte": f"max({PPTE_TARGET_REL * 100:g} % of the reference's "
                                                     f"unmodified PPTE, {PPTE_TARGET_FLOOR_UM:g} um)"},
        "meets_targets": bool(meets),
        "outside_population": outside,
    }
    others = [c for c in d["cells"] if c["coupling"] != coupling and c["beta_deg"] in betas
              and c["b_over_m"] in widths]
    if others:
        out["other_coupling"] = {"coupling": others[0]["coupling"], **worst(others)}
    return out


def text_lines(acc: dict) -> list[str]:
    """The text form of :func:`fast_model_accuracy` for ``analyze``: one line, a second naming the other face
    coupling when the targets are not met, a third listing the quantities outside the population (none when the
    statement does not apply)."""
    if not acc.get("applies"):
        return []
    where = ", ".join(f"beta {c['beta_deg']:g} deg b/m {c['b_over_m']:g}" for c in acc["cells"])
    p = acc["ppte_error_um_max"]
    s = (f"fast-model accuracy (face coupling {acc['coupling']}; its largest error against the 3-D FE on "
         f"{acc['gears']} population gears at {where}): k0 {acc['k0_error_pct_max']:.2f} %, PPTE "
         f"{p['unmodified']:.3f} um unmodified / {p['relieved']:.3f} um relieved; ")
    s += "within the targets" if acc["meets_targets"] else (
        f"beyond the targets (k0 {acc['targets']['k0_pct']:g} %, PPTE {acc['targets']['ppte']}) in "
        f"{acc['misses']} of {acc['checks']} checks")
    lines = [s]
    o = acc.get("other_coupling")
    if o and not acc["meets_targets"]:
        lines.append(f"  with --face-coupling {o['coupling']}: k0 {o['k0_error_pct_max']:.2f} %, PPTE "
                     f"{o['ppte_error_um_max']['unmodified']:.3f} / {o['ppte_error_um_max']['relieved']:.3f} um")
    if acc["outside_population"]:
        lines.append("  outside the population (an extrapolation): " + "; ".join(acc["outside_population"]))
    return lines
