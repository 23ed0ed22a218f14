"""Study 11 — readings of the paper's tables beside gearmod's numbers (issue 19).

Question: the method's paper (Barbieri, Bonori, Scagliarini & Pellicano, IFToMM 2007) reports, for the
tractor pair, PPTE = 5.1 µm for the original reliefs, 1.7 µm after the heuristic sweep and 1.6323 µm
after the GA, and for the validation pair ω_n = 1.983e4 rad/s and a 20-sample stiffness peak-to-peak
of 6.121e7 N/m. gearmod's built-in cases read its tables one way. Which other readings do the
tables allow (inputs the paper leaves unstated, conventions it does not spell out), what does each
give, and which differences to the paper's figures does each explain?

The built-in cases stay as the paper states them; every reading is a VARIANT built here in memory
(``dataclasses.replace`` on the loaded case), never an edit of the case. No physics is adjusted.

What it computes:

1. tractor28x43, original reliefs of the case table under each reading (roll-angle datum: base-circle
   roll (the case), pressure angle, roll distance over the reference or operating pitch radius,
   measured from the SAP, the form point or the pitch point; pinion/gear columns swapped; relief starts at the
   single-contact points HPSTC/LPSTC; root ends at the SAP (the paper's sentence) or at the form
   point; magnitudes reached at the tip-round tangency or measured circumferentially; tip edge
   round 0.05 / 0.15 / 0.6 mm instead of the 0.1·m = 0.3 mm default; no crowning; bore 30 / 50 mm
   instead of the stated 40 mm). Per reading: whether the values fit on the tooth, whether they
   satisfy the paper's own text (tip starts between the pitch and the outer diameter, root starts
   between the begin of the involute and the pitch, root ends at the start of active profile), the
   original design's PPTE (converged and at the paper's 15 samples), the heuristic sweep started
   from it (converged, and optimised at 15 samples) and the method's GA (binary, 50 × 50; full: 10
   seeds as study 5, converged and at 15 samples), each beside the paper's figure;
2. the datum offset: by how much the two tip-relief starts must move (same Δε on both gears) for the
   original PPTE to equal the paper's 5.1 µm, and the PPTE's slope there;
3. the model's own uncertainty on these numbers: FE-reference compliances vs the fast model, and
   15 samples vs converged;
4. kahraman1997: k0, the 20-sample peak-to-peak and ω_n over bore × tip-edge round (both unstated),
   ω_n read from the mean or from the largest stiffness, the bores implied by the stated mass and
   inertia (generated section, steel), beside the paper's ω_n and peak-to-peak;
5. the speed axis of the amplitude–frequency figures: Ω = ω_m/ω_n over the paper's 500–22 000 rpm
   when the axis is the pinion speed, the gear speed, or the mesh frequency in rad/s or Hz, and the
   ω_n (and k0) the paper would need for its Fig. 10 axis (ω_m/ω_n up to 1.2) to span that range;
6. the evaluation counts: the sweep's grids × 15 samples vs the paper's 125 430 FE computations, the
   GA's 73 500 computations in evaluations;
7. the contact-loss threshold T̄ = T_g/(b k0) of the original, sweep and GA designs (a response whose
   semi-amplitude stays below T̄ b cannot lose contact).

Quick mode: coarse sweep grids, one GA seed of 10 generations, a 2 × 2 kahraman grid.

Run: ``python studies/s11_case_readings.py [--quick] [--seed S] [--out DIR]``

JSON ``s11_case_readings.json`` keys:
  mode, seed, paper {quoted numbers with their place in the paper},
  tractor {landmarks_deg {pinion, gear: {form, sap, lpstc, pitch, hpstc, tip}},
  readings: [{key, group, description, valid, invalid_reason, text {c1_tip_starts_in_range,
  c2_root_starts_in_range, c3_root_end_minus_sap_deg [pinion, gear]}, relief_table_deg_um
  {pinion, gear: {tip_start, tip_mag, root_start, root_end, root_mag}}, original_ppte_um,
  original_ppte_15_um, vs_paper_original (ratio), sweep {ppte_um, ppte_15_um, n_evals,
  ppte_15_opt_um (optimised at 15 samples)}, ga {seeds, best_ppte_um, median_ppte_um, all_ppte_um,
  best_ppte_15_um, median_ppte_15_um, all_ppte_15_um, best_params, n_evals_per_run} or null (the
  same problem as the reading named in ga_same_as), vs_paper_sweep, vs_paper_ga}],
  closest_original {converged, m15},
  datum_offset {delta_deg_converged, delta_deg_m15, delta_loa_mm_pinion, slope_um_per_deg_at_case},
  uncertainty {fe_original_ppte_um, fe_sweep_ppte_um, rel_fe_original, rel_m15_original,
  rel_fe_sweep, total_rel_original}, spread {original_um [min, max], sweep_um [min, max]} over the
  readings that keep the gearmod model, ga_vs_sweep {n_readings, ga_best_below_sweep,
  ga_median_below_sweep (keys of the readings)}, static_threshold {original, sweep, ga}: T̄,
  speed_axis: [{key, description, Omega_at_500, Omega_at_22000, resonance_in_range,
  omega_n_over_7_in_range, omega_n_for_fig10_rad_per_s, k0_for_fig10_N_per_um, k0_ratio_to_gearmod,
  k0_ratio_to_iso}], omega_n_rad_per_s, k0_N_per_m, equivalent_mass_kg, iso_c_gamma_alpha_b_N_per_m,
  counts {sweep_evaluations, sweep_fe_computations_at_15, paper_sweep_fe_computations,
  paper_ga_evaluations_at_15, paper_ga_evaluations_per_iteration_at_15, gearmod_ga_evaluations,
  paper_fe_computations_per_evaluation_at_2500, paper_ga_over_sweep_cost, gearmod_ga_over_sweep_cost},
  sweep_grid},
  kahraman {grid: [{bore_mm, tip_round_mm, k0_N_per_m, k_pp_N_per_m, omega_n_mean_rad_per_s,
  omega_n_max_rad_per_s, err_omega, err_kpp, err_omega_from_max}], best, bore_for_omega_mm,
  bore_for_kpp_mm, bore_from_mass_mm, bore_from_inertia_mm (null: no bore gives it),
  section_inertia_at_15mm_kg_m2, section_mass_at_40mm_kg, section_inertia_at_40mm_kg_m2, case
  {k0_N_per_m, k_pp_N_per_m, omega_n_mean_rad_per_s, omega_n_max_rad_per_s},
  fe {k0_N_per_m, k_pp_N_per_m}, rel_fe_k0, rel_fe_kpp},
  figures, provenance {commit, dirty}, seconds.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from _common import check, out_dir, parser, plt, write_json

NAME = "s11_case_readings"
REPLACE = dataclasses.replace
DEG = math.pi / 180.0

# The paper's numbers, quoted (plain-text extraction of the paper; its figures are lost there).
PAPER = {
    "tractor_ppte_original_um": {"value": 5.1, "where": "Sec. IV.B: 'reduce the PPTE from 0.0051 mm to 0.0017 mm'"},
    "tractor_ppte_sweep_um": {"value": 1.7, "where": "Sec. IV.B: 'reduce the PPTE from 0.0051 mm to 0.0017 mm'"},
    "tractor_ppte_ga_um": {"value": 1.6323, "where": "Sec. IV.C: 'after 50 iterations (73500 FEM computations) "
                                                     "is PPTE=0.0016323 mm'"},
    "sweep_fe_computations": {"value": 125430, "where": "Sec. IV.B: 'sampled with 15 samples within a mesh "
                                                        "period; ... 125430 finite element computations'"},
    "ga_fe_computations": {"value": 73500, "where": "Sec. IV.C"},
    "samples_per_mesh": {"value": 15, "where": "Sec. IV.B"},
    "ga_population": {"value": 50, "where": "Sec. IV.C: 'Number of points in the population, n = 50'"},
    "ga_iterations": {"value": 50, "where": "Sec. IV.C: 'after 50 iterations'"},
    "kahraman_omega_n_rad_per_s": {"value": 1.983e4, "where": "Sec. III: 'The natural frequency of the system "
                                                              "is ωn=1.983·10^4 rad/s'"},
    "kahraman_k_pp_N_per_m": {"value": 6.121e7, "where": "Sec. III: 'Using 20 positions within a mesh cycle "
                                                         "the peak to peak value of the mesh stiffness is "
                                                         "6.121·10^7 N/m'"},
    "rpm_range": {"value": [500.0, 22000.0], "where": "Sec. IV.B: 'the rotation speed is varied within the "
                                                      "range 500-22000 rpm'"},
    "fig10_axis_max": {"value": 1.2, "where": "Fig. 10 (axis tick labels that survive the extraction: "
                                              "ω_m/ω_n 0 … 1.2, resonance marks ω_n/7 … ω_n)"},
}
ROLL_KEYS = ("form", "sap", "lpstc", "pitch", "hpstc", "tip")


# --------------------------------------------------------------------------- relief tables
def table_of(pair) -> dict:
    """The case's relief table in the paper's units: {gear: {tip_start, tip_mag, root_start, root_end, root_mag}}."""
    out = {}
    for w in ("pinion", "gear"):
        m = pair.baseline.of(w)
        out[w] = {"tip_start": m.tip.start_roll_rad / DEG, "tip_mag": m.tip.magnitude_m * 1e6,
                  "root_start": m.root.start_roll_rad / DEG, "root_end": m.root.end_roll_rad / DEG,
                  "root_mag": m.root.magnitude_m * 1e6}
    return out


def mods_of(pair, table: dict, crowning_um: float | None = None, label: str = "reading"):
    """Modifications from a relief table in ε degrees (base-circle roll) and µm; the case's kinds and crowning."""
    from gearmod.spec import GearModifications, Modifications, Relief

    gm = {}
    for w in ("pinion", "gear"):
        b, t = pair.baseline.of(w), table[w]
        crown = b.crowning_m if crowning_um is None else crowning_um * 1e-6
        gm[w] = GearModifications(Relief(b.tip.kind, t["tip_start"] * DEG, t["tip_mag"] * 1e-6),
                                  Relief(b.root.kind, t["root_start"] * DEG, t["root_mag"] * 1e-6,
                                         t["root_end"] * DEG), crown)
    return Modifications(gm["pinion"], gm["gear"], label)


def _map_rolls(table, f):
    return {w: {**t, "tip_start": f(w, t["tip_start"]), "root_start": f(w, t["root_start"]),
                "root_end": f(w, t["root_end"])} for w, t in table.items()}


def readings(pair, geo) -> list[dict]:
    """Every reading: {key, group, description, pair (variant GearPair) or None, table}."""
    T = table_of(pair)
    ra = {w: {k: geo.roll_angles()[w][k] / DEG for k in ROLL_KEYS} for w in ("pinion", "gear")}
    cos_a = math.cos(pair.pinion.pressure_angle_rad)
    cos_aw = math.cos(geo.alpha_w)
    R = []

    def add(key, group, desc, table=None, variant=None, crowning_um=None):
        base = variant or pair
        tab = table or T
        mods = mods_of(base, tab, crowning_um, label=key)
        R.append({"key": key, "group": group, "description": desc, "table": tab,
                  "pair": REPLACE(base, baseline=mods, name=f"{pair.name}[{key}]")})

    add("case", "as built in", "base-circle roll angle ε = tan α_y in degrees, magnitudes normal to the profile "
                               "at the tip diameter / below the root end, columns as labelled (the built-in case)")
    add("pressure_angle", "roll-angle datum",
        "the tabulated angle is the pressure angle α_y of the point (ε = tan α_y)",
        _map_rolls(T, lambda w, v: math.degrees(math.tan(math.radians(v)))))
    add("roll_over_reference_radius", "roll-angle datum",
        "roll distance over the reference pitch radius (ε = value / cos α)", _map_rolls(T, lambda w, v: v / cos_a))
    add("roll_over_operating_radius", "roll-angle datum",
        "roll distance over the operating pitch radius (ε = value / cos α_w)", _map_rolls(T, lambda w, v: v / cos_aw))
    add("from_sap", "roll-angle datum", "measured from the start of active profile (ε = ε_SAP + value)",
        _map_rolls(T, lambda w, v: ra[w]["sap"] + v))
    add("from_form", "roll-angle datum", "measured from the begin of the involute (ε = ε_form + value)",
        _map_rolls(T, lambda w, v: ra[w]["form"] + v))
    add("from_pitch", "roll-angle datum", "degrees of rotation from the pitch point (ε = ε_pitch + value)",
        _map_rolls(T, lambda w, v: ra[w]["pitch"] + v))
    add("swapped", "hand", "pinion and gear columns of the relief table exchanged",
        {"pinion": T["gear"], "gear": T["pinion"]})
    add("starts_at_single_contact", "relief start",
        "tip reliefs start at the HPSTC, root reliefs at the LPSTC (stated magnitudes and root ends)",
        {w: {**T[w], "tip_start": ra[w]["hpstc"], "root_start": ra[w]["lpstc"]} for w in T})
    add("root_end_at_sap", "root end", "root reliefs end at the SAP ('equal to the start of active involute "
                                       "profiles') instead of the tabulated 14.43 / 20.58 deg",
        {w: {**T[w], "root_end": ra[w]["sap"]} for w in T})
    add("root_end_at_form", "root end", "root reliefs end at the begin of the involute (form point)",
        {w: {**T[w], "root_end": ra[w]["form"]} for w in T})
    tang, circ = {}, {}
    for w in T:
        g = geo.gear(w)
        t = T[w]
        e_tip, e_tan = g.roll_tip_rad / DEG, g.tip_round["tangency_roll"] / DEG
        tang[w] = {**t, "tip_mag": t["tip_mag"] * (e_tip - t["tip_start"]) / (e_tan - t["tip_start"])}
        # a flank rotation δθ moves the point r_b δθ normal to the involute and R δθ along its circle
        cos_tip = g.rb / g.ra
        cos_end = 1.0 / math.sqrt(1.0 + (t["root_end"] * DEG) ** 2)
        circ[w] = {**t, "tip_mag": t["tip_mag"] * cos_tip, "root_mag": t["root_mag"] * cos_end}
    add("magnitude_at_round_tangency", "magnitude",
        "the tip magnitude is reached where the involute meets the tip round (same slope continued to the tip)", tang)
    add("magnitude_circumferential", "magnitude",
        "magnitudes measured along the circle (transverse, tangential) at the tip / root end: normal = C cos α_y", circ)
    for rt in (0.05, 0.15, 0.6):
        v = REPLACE(pair, pinion=REPLACE(pair.pinion, tip_round_radius_m=rt * 1e-3),
                    gear=REPLACE(pair.gear, tip_round_radius_m=rt * 1e-3))
        add(f"tip_round_{rt:g}mm", "tip edge", f"tip edge round {rt:g} mm instead of the 0.1·m = 0.3 mm default",
            variant=v)
    add("no_crowning", "crowning", "the 0.015 mm crowning left out (a 2-D reading of the table)", crowning_um=0.0)
    for bore in (30.0, 50.0):
        v = REPLACE(pair, pinion=REPLACE(pair.pinion, bore_diameter_m=bore * 1e-3),
                    gear=REPLACE(pair.gear, bore_diameter_m=bore * 1e-3))
        add(f"bore_{bore:g}mm", "bore", f"bore {bore:g} mm instead of the stated inner diameter 40 mm "
                                        "(sensitivity only: the paper states 40 mm)", variant=v)
    return R


def text_checks(table, ra) -> tuple[bool, str | None, dict]:
    """(fits on the tooth, reason, the paper's own constraints) of a relief table (ε degrees)."""
    tol = 1e-6
    valid, reason = True, None
    c1 = c2 = True
    c3 = []
    for w in ("pinion", "gear"):
        t, r = table[w], ra[w]
        for k in ("tip_start", "root_start"):
            if not r["form"] - tol <= t[k] <= r["tip"] + tol:
                valid = False
                reason = reason or (f"{w} {k.replace('_', ' ')} {t[k]:.2f} deg lies outside the tooth "
                                    f"(form {r['form']:.2f} .. tip {r['tip']:.2f} deg)")
        if t["root_end"] > t["root_start"] + tol:
            valid = False
            reason = reason or f"{w} root end {t['root_end']:.2f} deg above its start {t['root_start']:.2f} deg"
        # Sec. IV.B: tip starts 'between the pitch diameter and the outer diameter', root starts 'between the
        # begin of the involute and the pitch diameter', root ends 'equal to the start of active involute'
        c1 &= r["pitch"] - tol <= t["tip_start"] <= r["tip"] + tol
        c2 &= r["form"] - tol <= t["root_start"] <= r["pitch"] + tol
        c3.append(t["root_end"] - r["sap"])
    return valid, reason, {"c1_tip_starts_in_range": bool(c1), "c2_root_starts_in_range": bool(c2),
                           "c3_root_end_minus_sap_deg": c3}


# --------------------------------------------------------------------------- evaluation
def ppte(pair, mods, samples=None, stiffness="analytical") -> float:
    from gearmod.analysis import analyze
    from gearmod.contact import ContactSettings

    return float(analyze(pair, mods, settings=ContactSettings(samples=samples, stiffness=stiffness))["ppte_um"])


def sweep_of(pair, quick: bool) -> dict:
    """The method's sweep from the reading's original design: converged, and optimised at 15 samples."""
    from gearmod.problems import make_problem
    from s03_tractor_sweep import run_sweep

    prob, res, _, _ = run_sweep(quick, pair=pair)
    x = np.asarray(res.X, dtype=float).reshape(-1)
    p15 = make_problem(pair, "ppte", samples=15)
    prob15, res15, _, _ = run_sweep(quick, samples=15, pair=pair)
    x15 = np.asarray(res15.X, dtype=float).reshape(-1)
    return {"ppte_um": float(prob.metrics(x[None])["ppte_um"][0]),
            "ppte_15_um": float(p15.metrics(x[None])["ppte_um"][0]),
            "ppte_15_opt_um": float(prob15.metrics(x15[None])["ppte_um"][0]),
            "n_evals": int(res.algorithm.evaluator.n_eval), "x": x}


def ga_of(pair, seeds, generations) -> dict:
    """The method's GA (binary, Gray 68 bits, 50 × 50) converged and at 15 samples."""
    from gearmod.problems.runner import RunSpec, run_optimisation

    out = {}
    for tag, samples in (("", None), ("_15", 15)):
        recs = [run_optimisation(RunSpec(case=pair, objective="ppte", algorithm="ga", seed=s, samples=samples,
                                         generations=generations)) for s in seeds]
        v = np.array([r["best"]["ppte_um"] for r in recs])
        out[f"best_ppte{tag}_um"] = float(v.min())
        out[f"median_ppte{tag}_um"] = float(np.median(v))
        out[f"all_ppte{tag}_um"] = v
        if tag == "":
            ib = int(np.argmin(v))
            out["best_params"] = recs[ib]["best"]["params"]
            out["n_evals_per_run"] = int(recs[0]["n_evals"])
    out["seeds"] = list(seeds)
    return out


def problem_key(pair):
    """What the GA sees of a reading: geometry, load, fixed root ends and crowning (not the starting design)."""
    ends = tuple((pair.baseline.of(w).root.end_roll_rad, pair.baseline.of(w).crowning_m) for w in ("pinion", "gear"))
    return (pair.pinion, pair.gear, pair.centre_distance_m, pair.torque_Nm, ends)


def datum_offset(pair, samples, target_um: float) -> float | None:
    """Δε [deg] added to both tip-relief starts that makes the original PPTE equal the target (None: not in 0..3°)."""
    from scipy.optimize import brentq

    T = table_of(pair)

    def f(d):
        tab = {w: {**t, "tip_start": t["tip_start"] + d} for w, t in T.items()}
        return ppte(pair, mods_of(pair, tab), samples) - target_um

    grid = np.linspace(0.0, 3.0, 13)  # the first crossing: the PPTE is not monotone in the start
    vals = [f(d) for d in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if fa * fb <= 0:
            return float(brentq(f, a, b, xtol=1e-4))
    return None


# --------------------------------------------------------------------------- kahraman1997
def kahraman(quick: bool) -> dict:
    from scipy.optimize import brentq

    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    k = load_case("kahraman1997")
    w_pap = PAPER["kahraman_omega_n_rad_per_s"]["value"]
    kpp_pap = PAPER["kahraman_k_pp_N_per_m"]["value"]

    def both(pair, **kw):
        return REPLACE(pair, pinion=REPLACE(pair.pinion, **kw), gear=REPLACE(pair.gear, **kw))

    def stiff(pair, stiffness="analytical"):
        m = ContactModel(pair, ContactSettings(samples=20, stiffness=stiffness))
        kv = m.analyze(None).k_N_per_m
        k0, me = float(np.mean(kv)), m.geo.equivalent_mass_kg
        return {"k0_N_per_m": k0, "k_pp_N_per_m": float(kv.max() - kv.min()),
                "omega_n_mean_rad_per_s": math.sqrt(k0 / me), "omega_n_max_rad_per_s": math.sqrt(float(kv.max()) / me)}

    bores = (40.0, 50.0) if quick else (35.0, 40.0, 45.0, 47.5, 50.0, 52.5, 55.0)
    rounds = (0.05, 0.3) if quick else (0.05, 0.1, 0.15, 0.2, 0.3)
    grid = []
    for b in bores:
        for rt in rounds:
            s = stiff(both(k, bore_diameter_m=b * 1e-3, tip_round_radius_m=rt * 1e-3))
            s.update({"bore_mm": b, "tip_round_mm": rt, "err_omega": s["omega_n_mean_rad_per_s"] / w_pap - 1.0,
                      "err_kpp": s["k_pp_N_per_m"] / kpp_pap - 1.0,
                      "err_omega_from_max": s["omega_n_max_rad_per_s"] / w_pap - 1.0})
            grid.append(s)
    best = min(grid, key=lambda s: max(abs(s["err_omega"]), abs(s["err_kpp"])))

    rt0 = k.pinion.tip_round_radius_m  # None: the case's default (0.1 m)

    def at_bore(b, key):
        return stiff(both(k, bore_diameter_m=b * 1e-3, tip_round_radius_m=rt0))[key]

    def solve(key, target, lo=30.0, hi=60.0):
        f = lambda b: at_bore(b, key) - target  # noqa: E731
        return float(brentq(f, lo, hi, xtol=0.05)) if f(lo) * f(hi) < 0 else None

    bore_w = solve("omega_n_mean_rad_per_s", w_pap)
    bore_k = solve("k_pp_N_per_m", kpp_pap)

    # the bores the stated mass and inertia imply (steel section generated from the tooth geometry)
    def section(b, attr):
        g = pair_geometry(both(k, bore_diameter_m=b * 1e-3, mass_kg=None, inertia_kg_m2=None)).pinion
        return getattr(g, attr)

    def implied(attr, target):
        f = lambda b: section(b, attr) - target  # noqa: E731
        lo, hi = 15.0, 95.0  # the body model takes root/bore diameter ratios 1.4 .. 10
        return float(brentq(f, lo, hi, xtol=0.01)) if f(lo) * f(hi) < 0 else None

    case_s = stiff(k)
    fe = stiff(k, "fe")
    return {"grid": grid, "best": best, "bore_for_omega_mm": bore_w, "bore_for_kpp_mm": bore_k,
            "bore_from_mass_mm": implied("mass_kg", k.pinion.mass_kg),
            "bore_from_inertia_mm": implied("inertia_kg_m2", k.pinion.inertia_kg_m2),
            "section_inertia_at_15mm_kg_m2": section(15.0, "inertia_kg_m2"),
            "section_mass_at_40mm_kg": section(40.0, "mass_kg"),
            "section_inertia_at_40mm_kg_m2": section(40.0, "inertia_kg_m2"),
            "case": case_s, "fe": {"k0_N_per_m": fe["k0_N_per_m"], "k_pp_N_per_m": fe["k_pp_N_per_m"]},
            "rel_fe_k0": fe["k0_N_per_m"] / case_s["k0_N_per_m"] - 1.0,
            "rel_fe_kpp": fe["k_pp_N_per_m"] / case_s["k_pp_N_per_m"] - 1.0}


# --------------------------------------------------------------------------- speed axis
def speed_axis(pair, mods, geo) -> dict:
    from gearmod.compliance.iso6336 import iso6336_stiffness
    from gearmod.dynamics.inputs import dynamic_inputs

    di = dynamic_inputs(pair, mods, n_harmonics=7, samples=20)
    wn, me, k0 = di.omega_n_rad_per_s, di.equivalent_mass_kg, float(di.stiffness.mean)
    iso = iso6336_stiffness(geo, pair.torque_Nm)["c_gamma_alpha_N_per_mm_um"] * geo.contact_width_m * 1e9
    lo, hi = PAPER["rpm_range"]["value"]
    top = PAPER["fig10_axis_max"]["value"]
    rpm_w = 2 * math.pi / 60.0
    axes = [("pinion_rpm", "pinion speed in rpm (gearmod's reading): ω_m = z1·n·2π/60", pair.pinion.teeth * rpm_w),
            ("gear_rpm", "gear speed in rpm: ω_m = z2·n·2π/60", pair.gear.teeth * rpm_w),
            ("mesh_rad_per_s", "the axis is the mesh frequency in rad/s", 1.0),
            ("mesh_hz", "the axis is the mesh frequency in Hz", 2 * math.pi)]
    rows = []
    for key, desc, factor in axes:
        w_lo, w_hi = lo * factor, hi * factor
        wn_fig = w_hi / top
        rows.append({"key": key, "description": desc, "Omega_at_500": w_lo / wn, "Omega_at_22000": w_hi / wn,
                     "resonance_in_range": bool(w_lo <= wn <= w_hi),
                     "omega_n_over_7_in_range": bool(w_lo <= wn / 7 <= w_hi),
                     "omega_n_for_fig10_rad_per_s": wn_fig, "k0_for_fig10_N_per_um": me * wn_fig**2 / 1e6,
                     "k0_ratio_to_gearmod": me * wn_fig**2 / k0, "k0_ratio_to_iso": me * wn_fig**2 / iso})
    return {"rows": rows, "omega_n_rad_per_s": wn, "k0_N_per_m": k0, "equivalent_mass_kg": me,
            "iso_c_gamma_alpha_b_N_per_m": iso}


def static_threshold(pair, mods) -> float:
    from gearmod.dynamics.inputs import dynamic_inputs

    return dynamic_inputs(pair, mods, n_harmonics=7, samples=20).static_load_ratio


# --------------------------------------------------------------------------- main
def main(argv=None) -> dict:
    args = parser(NAME, __doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    out = out_dir(args, NAME)

    from gearmod.problems import SWEEP_STEPS
    from s01_kahraman_stiffness import provenance
    from s03_tractor_sweep import QUICK_GRID

    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    pair = load_case("tractor28x43")
    geo = pair_geometry(pair)
    ra = {w: {k: geo.roll_angles()[w][k] / DEG for k in ROLL_KEYS} for w in ("pinion", "gear")}
    p_orig = PAPER["tractor_ppte_original_um"]["value"]
    p_sweep = PAPER["tractor_ppte_sweep_um"]["value"]
    p_ga = PAPER["tractor_ppte_ga_um"]["value"]
    seeds = [args.seed] if args.quick else [args.seed + k for k in range(10)]
    gens = 10 if args.quick else None

    rows, ga_cache, variants, ga_cache_by_key = [], {}, {}, {}
    for rd in readings(pair, geo):
        variants[rd["key"]] = rd["pair"]
        valid, reason, text = text_checks(rd["table"], ra)
        row = {"key": rd["key"], "group": rd["group"], "description": rd["description"], "valid": valid,
               "invalid_reason": reason, "text": text,
               "relief_table_deg_um": {w: dict(t) for w, t in rd["table"].items()}}
        if valid:
            vp = rd["pair"]
            row["original_ppte_um"] = ppte(vp, vp.baseline)
            row["original_ppte_15_um"] = ppte(vp, vp.baseline, 15)
            row["vs_paper_original"] = row["original_ppte_um"] / p_orig
            sw = sweep_of(vp, args.quick)
            sw.pop("x")
            row["sweep"] = sw
            row["vs_paper_sweep"] = sw["ppte_um"] / p_sweep
            key = problem_key(vp)
            if key in ga_cache:
                row["ga"], row["ga_same_as"] = None, ga_cache[key][0]
                ga = ga_cache[key][1]
            else:
                ga = ga_of(vp, seeds, gens)
                ga_cache[key] = (rd["key"], ga)
                ga_cache_by_key[rd["key"]] = ga
                row["ga"], row["ga_same_as"] = ga, None
            row["vs_paper_ga"] = ga["best_ppte_um"] / p_ga
        rows.append(row)
        print(f"  {rd['key']:<30} " + (f"original {row['original_ppte_um']:.3f} ({row['original_ppte_15_um']:.3f}) "
                                        f"sweep {row['sweep']['ppte_um']:.3f} GA {ga['best_ppte_um']:.3f} µm"
                                        if valid else f"invalid: {reason}"), flush=True)
    ok = [r for r in rows if r["valid"]]
    by = {r["key"]: r for r in rows}
    case = by["case"]

    def closest(field):
        return min(ok, key=lambda r: abs(math.log(r[field] / p_orig)))["key"]

    closest_original = {"converged": closest("original_ppte_um"), "m15": closest("original_ppte_15_um")}
    # the paper's conclusion (Sec. V) under every reading: the GA's best (and median) PPTE below the sweep's
    def ga_for(r):
        return r["ga"] or ga_cache_by_key[r["ga_same_as"]]

    ga_vs_sweep = {"n_readings": len(ok),
                   "ga_best_below_sweep": [r["key"] for r in ok if ga_for(r)["best_ppte_um"] < r["sweep"]["ppte_um"]],
                   "ga_median_below_sweep": [r["key"] for r in ok
                                             if ga_for(r)["median_ppte_um"] < r["sweep"]["ppte_um"]]}

    # the model's own uncertainty on the tractor numbers
    from gearmod.problems import make_problem

    prob = make_problem(pair, "ppte")
    ga_case = ga_cache[problem_key(variants["case"])][1]
    x_sweep = sweep_of(variants["case"], args.quick)["x"]
    mods_sweep = prob.to_modifications(x_sweep, "sweep optimum")
    x_ga = np.array([ga_case["best_params"][n] for n in prob.space.names])
    mods_ga = prob.to_modifications(x_ga, "GA best")
    fe_orig = ppte(pair, pair.baseline, stiffness="fe")
    fe_sweep = ppte(pair, mods_sweep, stiffness="fe")
    unc = {"fe_original_ppte_um": fe_orig, "fe_sweep_ppte_um": fe_sweep,
           "rel_fe_original": fe_orig / case["original_ppte_um"] - 1.0,
           "rel_m15_original": case["original_ppte_15_um"] / case["original_ppte_um"] - 1.0,
           "rel_fe_sweep": fe_sweep / case["sweep"]["ppte_um"] - 1.0}
    unc["total_rel_original"] = abs(unc["rel_fe_original"]) + abs(unc["rel_m15_original"])
    model_keys = [r for r in ok if r["group"] in ("as built in", "roll-angle datum", "hand", "relief start",
                                                  "root end", "magnitude")]
    spread = {"original_um": [min(r["original_ppte_um"] for r in model_keys),
                              max(r["original_ppte_um"] for r in model_keys)],
              "sweep_um": [min(r["sweep"]["ppte_um"] for r in model_keys),
                           max(r["sweep"]["ppte_um"] for r in model_keys)]}

    d_conv = datum_offset(pair, None, p_orig)
    d_15 = datum_offset(pair, 15, p_orig)
    T = table_of(pair)
    h = 0.05
    slope = (ppte(pair, mods_of(pair, {w: {**t, "tip_start": t["tip_start"] + h} for w, t in T.items()}))
             - case["original_ppte_um"]) / h
    datum = {"delta_deg_converged": d_conv, "delta_deg_m15": d_15,
             "delta_loa_mm_pinion": None if d_conv is None else geo.pinion.rb * d_conv * DEG * 1e3,
             "slope_um_per_deg_at_case": slope}

    axis = speed_axis(pair, pair.baseline, geo)
    thr = {"original": static_threshold(pair, pair.baseline), "sweep": static_threshold(pair, mods_sweep),
           "ga": static_threshold(pair, mods_ga)}
    grids = [n for _, _, n in SWEEP_STEPS]
    counts = {"sweep_evaluations": int(sum(n * n for n in grids)),
              "sweep_fe_computations_at_15": int(15 * sum(n * n for n in grids)),
              "paper_sweep_fe_computations": PAPER["sweep_fe_computations"]["value"],
              "paper_ga_evaluations_at_15": PAPER["ga_fe_computations"]["value"] / 15,
              "paper_ga_evaluations_per_iteration_at_15": PAPER["ga_fe_computations"]["value"] / 15 / 50,
              "gearmod_ga_evaluations": 50 * 50,
              "paper_fe_computations_per_evaluation_at_2500": PAPER["ga_fe_computations"]["value"] / 2500,
              "paper_ga_over_sweep_cost": (PAPER["ga_fe_computations"]["value"]
                                           / PAPER["sweep_fe_computations"]["value"]),
              "gearmod_ga_over_sweep_cost": 2500 / sum(n * n for n in grids)}
    kah = kahraman(args.quick)

    # ---------------------------------------------------------------- figures
    P = plt()
    fig, (ax, ax2) = P.subplots(1, 2, figsize=(13, 5), gridspec_kw={"width_ratios": [3, 2]})
    yy = np.arange(len(ok))
    ax.barh(yy - 0.2, [r["original_ppte_um"] for r in ok], 0.4, label="original, converged")
    ax.barh(yy + 0.2, [r["original_ppte_15_um"] for r in ok], 0.4, label="original, 15 samples")
    ax.plot([r["sweep"]["ppte_um"] for r in ok], yy, "k|", ms=12, label="sweep optimum (converged)")
    ax.axvline(p_orig, color="C3", ls="--", label=f"paper original {p_orig} µm")
    ax.axvline(p_sweep, color="C2", ls=":", label=f"paper sweep {p_sweep} µm")
    ax.set_yticks(yy, [r["key"] for r in ok], fontsize=7)
    ax.set_xlabel("PPTE [µm]")
    ax.set_title("tractor28x43: original reliefs under each reading of the paper's table", loc="left", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, axis="x", alpha=0.3)
    for rt in sorted({g["tip_round_mm"] for g in kah["grid"]}):
        gg = [g for g in kah["grid"] if g["tip_round_mm"] == rt]
        ax2.plot([g["omega_n_mean_rad_per_s"] for g in gg], [g["k_pp_N_per_m"] / 1e6 for g in gg], "o-", ms=3,
                 label=f"tip round {rt:g} mm (bores {gg[0]['bore_mm']:g}–{gg[-1]['bore_mm']:g} mm)")
    ax2.plot([PAPER["kahraman_omega_n_rad_per_s"]["value"]], [PAPER["kahraman_k_pp_N_per_m"]["value"] / 1e6], "r*",
             ms=14, label="paper")
    ax2.set_xlabel("ω_n = sqrt(k0/m_e) [rad/s]")
    ax2.set_ylabel("k(t) peak-to-peak, 20 samples [N/µm]")
    ax2.set_title("kahraman1997: unstated bore × tip edge", loc="left", fontsize=9)
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=7)
    fig.tight_layout()
    f1 = out / f"{NAME}.png"
    fig.savefig(f1, dpi=120)
    P.close(fig)

    doc = {
        "mode": "quick" if args.quick else "full", "seed": args.seed, "paper": PAPER,
        "tractor": {"landmarks_deg": ra, "readings": rows, "closest_original": closest_original,
                    "ga_vs_sweep": ga_vs_sweep,
                    "datum_offset": datum, "uncertainty": unc, "spread": spread, "static_threshold": thr,
                    "speed_axis": axis["rows"], "omega_n_rad_per_s": axis["omega_n_rad_per_s"],
                    "k0_N_per_m": axis["k0_N_per_m"], "equivalent_mass_kg": axis["equivalent_mass_kg"],
                    "iso_c_gamma_alpha_b_N_per_m": axis["iso_c_gamma_alpha_b_N_per_m"], "counts": counts,
                    "sweep_grid": grids if not args.quick else list(QUICK_GRID)},
        "kahraman": kah,
        "figures": [f1.name], "provenance": provenance(), "seconds": time.perf_counter() - t0,
    }
    write_json(out / f"{NAME}.json", doc)

    # ---------------------------------------------------------------- checks of the study's question
    check(case["valid"] and case["text"]["c1_tip_starts_in_range"] and case["text"]["c2_root_starts_in_range"],
          "the case reading must put the tabulated starts in the ranges the paper's text gives")
    check(not any(by[k]["valid"] for k in ("from_sap", "from_form", "from_pitch")),
          "roll angles measured from the SAP, the form point or the pitch point must fall off the tooth")
    best_gap = min(abs(r["vs_paper_original"] - 1.0) for r in ok)
    check(best_gap > unc["total_rel_original"],
          f"a single reading reproduces the paper's original PPTE within the model's uncertainty ({best_gap:.3f}): "
          "the docs say none does")
    check(datum["slope_um_per_deg_at_case"] < 0 and datum["delta_deg_converged"] is not None,
          "the original PPTE must fall as the tip reliefs start later, and reach the paper's value within 3 deg")
    gap = abs(case["original_ppte_um"] / p_orig - 1.0)
    check(gap > 2 * unc["total_rel_original"],
          f"the case's original PPTE differs from the paper's by {100 * gap:.0f} %, not more than twice the model's "
          f"own uncertainty ({100 * unc['total_rel_original']:.1f} %): nothing to explain")
    s_o, s_s = spread["original_um"], spread["sweep_um"]
    check(s_s[1] / s_s[0] < s_o[1] / s_o[0],
          "the readings of the table must move the original design more than the sweep's optimum")
    check(closest_original["converged"] == closest_original["m15"],
          f"the reading closest to the paper's original PPTE differs between the converged "
          f"({closest_original['converged']}) and the 15-sample ({closest_original['m15']}) evaluation")
    rows_ax = {r["key"]: r for r in axis["rows"]}
    near = [k for k, r in rows_ax.items() if 0.5 <= r["k0_ratio_to_gearmod"] <= 2.0]
    check(rows_ax["pinion_rpm"]["resonance_in_range"] and len(near) == 1,
          f"speed axis: Ω = 1 must lie in the range for the pinion-rpm reading, and exactly one axis reading must "
          f"need a k0 within a factor 2 of gearmod's for Fig. 10's axis to span 500–22 000 (found {near})")
    check(thr["sweep"] > 0 and thr["ga"] > 0 and thr["original"] > 0, "positive static load ratios")
    check(kah["bore_for_omega_mm"] is not None, "a bore in 30–60 mm must give the paper's ω_n")
    if not args.quick:
        check(counts["sweep_fe_computations_at_15"] == PAPER["sweep_fe_computations"]["value"],
              "the method's sweep grids × 15 samples must equal the paper's 125 430 FE computations")
        b = kah["best"]
        check(max(abs(b["err_omega"]), abs(b["err_kpp"])) < 0.02,
              "some unstated (bore, tip edge) of kahraman1997 must give both the paper's ω_n and k_pp within 2 %")
        check(kah["bore_for_kpp_mm"] is None or abs(kah["bore_for_kpp_mm"] - kah["bore_for_omega_mm"]) > 5.0,
              "one bore must not match both the paper's ω_n and its k(t) peak-to-peak (else the bore explains both)")
        check(len(ga_vs_sweep["ga_best_below_sweep"]) > len(ok) / 2,
              "the GA's best must beat the sweep under most readings (paper, Sec. V)")
        check(case["ga"]["median_ppte_15_um"] <= case["sweep"]["ppte_15_opt_um"]
              and case["ga"]["best_ppte_um"] <= case["sweep"]["ppte_um"],
              "the method's GA must beat the sweep (paper, Sec. V) at 2 500 vs 8 362 evaluations")
    print(f"{NAME}: case original {case['original_ppte_um']:.3f} µm vs paper {p_orig} "
          f"(closest reading {closest_original}); datum offset {d_conv} deg; "
          f"kahraman bore for ω_n {kah['bore_for_omega_mm']}, for k_pp {kah['bore_for_kpp_mm']}; "
          f"{doc['seconds']:.1f} s")
    return doc


if __name__ == "__main__":
    main()
