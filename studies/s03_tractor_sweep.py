"""Study 3 — the method's heuristic sweep on tractor28x43 (issue 7 item 3, docs/theory.md#optimisers).

Question: starting from the case's original (baseline) reliefs, what does the method's four-step grid
sweep (tip start 50×50, tip magnitude 41×41, root start 50×50, root magnitude 41×41, pinion × gear,
each step's best carried into the next) reach on the PPTE objective, and what do its four design maps
look like?

What it computes (nominal torque 470.72 N m, linear reliefs as the baseline, the method's 8
variables, gearmod's converged evaluation — the PPTE at the method's 15 samples is reported beside):
the four maps (contour plots, with the point each step started from and its best point), the PPTE
after each step, the original and optimised STE over a mesh cycle, the optimised design (DESIGN
file ``s03_sweep_best.toml``) and its share of load carried in extended contact.
Quick mode: 8×8 / 6×6 grids (the same four steps).

Run: ``python studies/s03_tractor_sweep.py [--quick] [--out DIR]``

JSON ``s03_tractor_sweep.json`` keys:
  case, torque_Nm, objective ("ppte"), evaluation ("converged"), relief, mode, grid (points per axis
  of each step), n_evals, seconds_sweep,
  baseline {params, ppte_um, ppte_15_um, harmonic_objective_um, max_pressure_MPa, extended_load_fraction},
  best (same keys) — the optimised design, ppte_reduction (1 − best/baseline),
  unmodified_ppte_um, steps: list of {x, y, n, start {x, y}, best {x, y}, best_ppte_um} (a step's grid
  need not contain the point it starts from, so its best can be worse than the previous step's; the
  optimum is the best over all steps), steps_worsened (how many steps ended above the previous best),
  maps (x, y, x_values, y_values, values_um; rows follow y), design_file, design_file_ppte_um (the
  written design read back and evaluated), map_minima_um (minimum of each map), second_pass {ppte_um,
  n_evals, gain (1 − second/best)}: the same four steps again from the optimum (how far the one-pass
  sweep is from a fixed point), figures, provenance {commit, dirty}, seconds.
"""

from __future__ import annotations

import time

import numpy as np
from _common import check, out_dir, parser, plt, write_json

NAME = "s03_tractor_sweep"
CASE = "tractor28x43"
QUICK_GRID = (8, 6, 8, 6)
LABELS = {"tip_start": "tip start roll [deg]", "tip_mag": "tip magnitude [µm]",
          "root_start": "root start roll [deg]", "root_mag": "root magnitude [µm]"}


def run_sweep(quick: bool, samples: int | None = None, pair=None):
    """The sweep on tractor28x43: (problem, pymoo result, steps, seconds). Deterministic (no seed)."""
    from gearmod.problems import SWEEP_STEPS, HeuristicSweep, make_problem
    from pymoo.optimize import minimize

    from gearmod.spec import load_case

    pair = pair or load_case(CASE)
    problem = make_problem(pair, "ppte", samples=samples)
    steps = SWEEP_STEPS if not quick else tuple((a, b, n) for (a, b, _), n in zip(SWEEP_STEPS, QUICK_GRID,
                                                                                   strict=True))
    t = time.perf_counter()
    res = minimize(problem, HeuristicSweep(steps=steps), seed=1)
    return problem, res, steps, time.perf_counter() - t


def entry(problem, x, ppte15=None) -> dict:
    m = problem.metrics(np.atleast_2d(x))
    e = {"params": problem.params(x), "ppte_um": float(m["ppte_um"][0]),
         "harmonic_objective_um": float(m["harmonic_objective_um"][0]),
         "max_pressure_MPa": float(m["max_pressure_MPa"][0]),
         "extended_load_fraction": float(m["extended_load_fraction"][0]), "status": int(m["status"][0])}
    if ppte15 is not None:
        e["ppte_15_um"] = float(ppte15.metrics(np.atleast_2d(x))["ppte_um"][0])
    return e


def main(argv=None) -> dict:
    args = parser(NAME, __doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    out = out_dir(args, NAME)

    from gearmod.problems import make_problem
    from s01_kahraman_stiffness import provenance

    from gearmod.contact import ContactModel, ContactSettings

    problem, res, steps, t_sweep = run_sweep(args.quick)
    alg = res.algorithm
    pair = problem.pair
    p15 = make_problem(pair, "ppte", samples=15)
    x0 = problem.space.baseline_x()
    xb = np.asarray(res.X, dtype=float).reshape(-1)
    base = entry(problem, x0, p15)
    best = entry(problem, xb, p15)
    unmod = ContactModel(pair, ContactSettings()).analyze(None)
    design_file = problem.write_design(xb, out / "s03_sweep_best.toml", label="sweep-best")

    names = problem.space.names
    step_rows = []
    cur = x0.copy()
    for m in alg.maps:
        ia, ib = names.index(m["x"]), names.index(m["y"])
        step_rows.append({"x": m["x"], "y": m["y"], "n": len(m["x_values"]),
                          "start": {"x": float(cur[ia]), "y": float(cur[ib])},
                          "best": {"x": float(m["best"][ia]), "y": float(m["best"][ib])},
                          "best_ppte_um": m["best_value"]})
        cur = m["best"].copy()

    # ---------------------------------------------------------------- figures
    P = plt()
    fig, axes = P.subplots(2, 2, figsize=(11, 9))
    for k, (ax, m, srow) in enumerate(zip(axes.ravel(), alg.maps, step_rows, strict=True), start=1):
        V = np.where(m["feasible"], m["values"], np.nan)
        cs = ax.contourf(m["x_values"], m["y_values"], V, levels=20, cmap="viridis")
        ax.contour(m["x_values"], m["y_values"], V, levels=10, colors="k", linewidths=0.3)
        fig.colorbar(cs, ax=ax, label="PPTE [µm]")
        ax.plot(srow["start"]["x"], srow["start"]["y"], "wo", mec="k", ms=7, label="step start")
        ax.plot(srow["best"]["x"], srow["best"]["y"], "r*", ms=13, mec="k", label=f"best {srow['best_ppte_um']:.3f} µm")
        kind = m["x"].rsplit("_", 1)[0]
        ax.set_xlabel(f"pinion {LABELS[kind]}")
        ax.set_ylabel(f"gear {LABELS[kind]}")
        ax.set_title(f"step {k}: {kind.replace('_', ' ')} ({srow['n']}×{srow['n']})", loc="left", fontsize=10)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"tractor28x43 heuristic sweep, PPTE (converged) {base['ppte_um']:.3f} → {best['ppte_um']:.3f} µm",
                 fontsize=11)
    fig.tight_layout()
    f1 = out / f"{NAME}_maps.png"
    fig.savefig(f1, dpi=120)
    P.close(fig)

    cm = ContactModel(pair, ContactSettings())
    fig, ax = P.subplots(figsize=(8, 4.5))
    for lab, x, c in (("original", x0, "C0"), ("sweep optimum", xb, "C3")):
        an = cm.analyze(problem.to_modifications(x, lab), n_positions=256)
        ph = an.mesh.positions_m / cm.geo.base_pitch_m
        ax.plot(ph, an.ste_m * 1e6, color=c, label=f"{lab}: PPTE {an.batch.ppte_m[0] * 1e6:.3f} µm")
    an = cm.analyze(None, n_positions=256)
    ax.plot(an.mesh.positions_m / cm.geo.base_pitch_m, an.ste_m * 1e6, color="0.6", ls="--",
            label=f"unmodified: PPTE {an.batch.ppte_m[0] * 1e6:.3f} µm")
    ax.set_xlabel("mesh phase θ/2π [-]")
    ax.set_ylabel("loaded STE along the LOA [µm]")
    ax.set_title(f"tractor28x43 at {pair.torque_Nm:.2f} N m", loc="left", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    f2 = out / f"{NAME}_ste.png"
    fig.savefig(f2, dpi=130)
    P.close(fig)

    # the study's own question, checked below: the maps are what the steps report, the written design file
    # is the optimum, and how far the one-pass sweep is from a fixed point (a second pass from its optimum)
    from gearmod.problems import HeuristicSweep
    from pymoo.optimize import minimize

    from gearmod.spec import load_design

    res2 = minimize(problem, HeuristicSweep(steps=steps, start=xb), seed=1)
    x2 = np.asarray(res2.X, dtype=float).reshape(-1)
    second = {"ppte_um": float(problem.metrics(x2[None])["ppte_um"][0]),
              "n_evals": int(res2.algorithm.evaluator.n_eval)}
    second["gain"] = 1.0 - second["ppte_um"] / best["ppte_um"]
    dm = ContactModel(pair, ContactSettings()).analyze(load_design(design_file, pair))
    design_file_ppte = float(dm.batch.ppte_m[0] * 1e6)
    map_minima = [float(np.min(np.where(m["feasible"], m["values"], np.inf))) for m in alg.maps]

    seq = [base["ppte_um"]] + [r["best_ppte_um"] for r in step_rows]
    doc = {
        "case": CASE, "torque_Nm": pair.torque_Nm, "objective": "ppte", "evaluation": problem.evaluation,
        "relief": problem.space.relief, "mode": "quick" if args.quick else "full", "seed": args.seed,
        "grid": [n for _, _, n in steps], "n_evals": int(alg.evaluator.n_eval), "seconds_sweep": t_sweep,
        "baseline": base, "best": best, "ppte_reduction": 1.0 - best["ppte_um"] / base["ppte_um"],
        "unmodified_ppte_um": float(unmod.batch.ppte_m[0] * 1e6),
        "steps": step_rows,
        "steps_worsened": int(sum(b > a + 1e-12 for a, b in zip(seq[:-1], seq[1:], strict=True))),
        "maps": [{"x": m["x"], "y": m["y"], "x_values": m["x_values"], "y_values": m["y_values"],
                  "values_um": np.where(m["feasible"], m["values"], 1e3)} for m in alg.maps],
        "design_file": design_file.name, "design_file_ppte_um": design_file_ppte, "map_minima_um": map_minima,
        "second_pass": second, "figures": [f1.name, f2.name],
        "seconds": time.perf_counter() - t0,
        "provenance": provenance(),
    }
    write_json(out / f"{NAME}.json", doc)

    # ---------------------------------------------------------------- sanity of what it shows
    check(base["status"] == 0 and best["status"] == 0, "baseline and optimum must evaluate cleanly")
    vals = [s["best_ppte_um"] for s in step_rows]
    # what the study shows must be what it reports: each step's best is its map's minimum, and the written
    # design file evaluates (read back, converged) to the optimum's PPTE (measured 1e-10 µm; bound 1e-6 µm)
    check(np.allclose(map_minima, vals, rtol=0, atol=1e-12), "each step's best must be the minimum of its map")
    check(abs(design_file_ppte - best["ppte_um"]) < 1e-6,
          f"the design file must reproduce the optimum ({design_file_ppte:.6f} vs {best['ppte_um']:.6f} µm)")
    # how converged the method's one-pass sweep is: a second pass of the same four steps from its optimum.
    # REGRESSION VALUE (a measured finding, not a property the method claims): full grids 7.4 % lower
    # (1.842 -> 1.705 µm), quick grids 0 %; bound 10 %
    check(0.0 <= second["gain"] + 1e-12 and second["gain"] < 0.10,
          f"a second sweep pass from the optimum changes its PPTE by {100 * second['gain']:+.1f} % (bound 0..10 %)")
    # a step's grid need not contain the point carried into it (the grid is fixed by the bounds), so a
    # step's best can be worse than the previous one: the optimum is the best over all steps
    check(abs(min(vals) - best["ppte_um"]) < 1e-9, "the optimum is the best over all steps")
    check(doc["n_evals"] == sum(n * n for n in doc["grid"]), "evaluation count = sum of the grids")
    if not args.quick:
        check(doc["n_evals"] == 8362, "the method's sweep costs 8362 evaluations")
    print(f"{NAME}: PPTE {base['ppte_um']:.3f} → {best['ppte_um']:.3f} µm (converged; "
          f"-{100 * doc['ppte_reduction']:.0f} %), "
          f"at 15 samples {base['ppte_15_um']:.3f} → {best['ppte_15_um']:.3f} µm; "
          f"steps {[round(v, 3) for v in vals]}; {doc['n_evals']} evals in {t_sweep:.1f} s; "
          f"extended-contact load {100 * best['extended_load_fraction']:.1f} %")
    return doc


if __name__ == "__main__":
    main()
