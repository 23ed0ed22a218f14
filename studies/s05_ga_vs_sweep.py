"""Study 5 — the method's GA against the heuristic sweep on tractor28x43 (issue 7 item 5, docs/theory.md#optimisers).

Question: with the same problem (PPTE at the nominal torque, the method's 8 variables, linear reliefs,
gearmod's converged evaluation), how good is the method's binary GA (Gray-coded 68 bits, population
50, roulette on windowed fitness, crossover 0.6, mutation 0.033 per bit, 50 generations = 2 500
evaluations) over 10 seeds, compared with the deterministic four-step sweep (8 362 evaluations) —
in best PPTE, evaluations and time — and do the two optima differ dynamically?

What it computes: 10 GA runs (seeds ``--seed`` .. ``--seed``+9; quick: 2 seeds of 20 generations),
serially or on a local Dask cluster (``--dask``: ``gearmod.problems.runner.run_many``, 2 workers),
the sweep (study 3's function; quick: its coarse grids), best-so-far against evaluations for every
run, the distribution of the GA's best PPTE, and the amplitude–frequency curves (study 4's settings:
k(t) 20 samples, 7 harmonics, ζ = 0.01, 500–22000 rpm; full 109 speeds, quick 8) of the original, the
sweep optimum and the best GA design (over the seeds).

Run: ``python studies/s05_ga_vs_sweep.py [--quick] [--dask] [--seed S] [--out DIR]``

JSON ``s05_ga_vs_sweep.json`` keys:
  case, objective, evaluation, mode, seeds, generations, pop, dispatch ("serial"|"dask"),
  baseline_ppte_um, sweep {ppte_um, n_evals, seconds, params},
  ga {runs: [{seed, ppte_um, n_evals, seconds, params}], best_ppte_um, median_ppte_um, worst_ppte_um,
  q1_ppte_um, q3_ppte_um, mean_seconds, n_evals_per_run, beats_sweep (how many seeds end below the
  sweep), evals_to_sweep_level (per seed: evaluations at which best-so-far first reached the sweep's
  PPTE, null if never), median_evals_to_sweep_level (null: the median run never reached it)},
  random_search {best_ppte_um (per GA run: best of as many uniform random designs, same seed),
  median_ppte_um}, best_ga_seed,
  dynamics {original, sweep, ga}: {peak_semi_amplitude, peak_rpm, max_dynamic_factor, rms_mean,
  superharmonic_peaks, ste_harmonics_um, k_bar}, figures, provenance {commit, dirty},
  seconds.
"""

from __future__ import annotations

import time

import numpy as np
from _common import check, out_dir, parser, plt, write_json

NAME = "s05_ga_vs_sweep"
CASE = "tractor28x43"


def _sweep_history(alg) -> tuple[list, list]:
    """Best-so-far PPTE against evaluations of the sweep (grids evaluated in row order, step by step)."""
    n_done, best, xs, ys = 0, np.inf, [], []
    for m in alg.maps:
        v = np.where(m["feasible"], m["values"], np.inf).ravel()
        cm = np.minimum.accumulate(np.minimum(v, best))
        xs.extend((n_done + np.arange(1, v.size + 1)).tolist())
        ys.extend(cm.tolist())
        n_done += v.size
        best = cm[-1]
    return xs, ys


def main(argv=None) -> dict:
    ap = parser(NAME, __doc__.splitlines()[0])
    ap.add_argument("--dask", action="store_true", help="dispatch the GA runs to a local Dask cluster (2 workers)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    out = out_dir(args, NAME)

    from gearmod.problems.runner import RunSpec, run_many, run_optimisation
    from s01_kahraman_stiffness import provenance
    from s03_tractor_sweep import run_sweep
    from s04_sweep_dynamics import dynamic_models, summarize, sweep_designs

    n_seeds, gens = (2, 20) if args.quick else (10, None)
    seeds = [args.seed + k for k in range(n_seeds)]
    specs = [RunSpec(case=CASE, objective="ppte", algorithm="ga", seed=s, generations=gens) for s in seeds]
    if args.dask:
        recs = run_many(specs, None, n_workers=2)
    else:
        recs = [run_optimisation(s) for s in specs]
    problem, res, _, t_sweep = run_sweep(args.quick)
    xs = np.asarray(res.X, dtype=float).reshape(-1)
    sweep_ppte = float(problem.metrics(xs[None])["ppte_um"][0])
    x0 = problem.space.baseline_x()
    base_ppte = float(problem.metrics(x0[None])["ppte_um"][0])

    runs = []
    for r in recs:
        runs.append({"seed": r["seed"], "ppte_um": r["best"]["ppte_um"], "n_evals": r["n_evals"],
                     "seconds": r["seconds"], "params": r["best"]["params"]})
    pp = np.array([r["ppte_um"] for r in runs])
    reach = []
    for r in recs:
        h = r["history"]
        hit = [n for n, v in zip(h["n_evals"], h["best"], strict=True) if v is not None and v <= sweep_ppte]
        reach.append(int(hit[0]) if hit else None)
    # random search with each GA run's budget and seed (uniform in the bounds): the reference the GA must beat
    # for its PPTE to say anything about the GA (issue 20: "beats the original" is no test of an optimiser)
    rand = []
    for r in runs:
        rng = np.random.default_rng(r["seed"])
        Xr = problem.xl + rng.random((r["n_evals"], problem.n_var)) * (problem.xu - problem.xl)
        rand.append(float(np.nanmin(np.asarray(problem.metrics(Xr)["ppte_um"], dtype=float))))
    reach_med = float(np.median([np.inf if v is None else v for v in reach]))
    ib = int(np.argmin(pp))
    names = problem.space.names
    xg = np.array([runs[ib]["params"][nm] for nm in names])
    sweep_n = int(res.algorithm.evaluator.n_eval)

    # dynamics of the three designs
    designs = {"original": problem.to_modifications(x0, "original"),
               "sweep": problem.to_modifications(xs, "sweep optimum"),
               "ga": problem.to_modifications(xg, f"GA best (seed {runs[ib]['seed']})")}
    models = dynamic_models(problem.pair, designs)
    n_pts = 8 if args.quick else 109
    sw = sweep_designs(models, n_pts)
    dyn = {}
    for lab in designs:
        s = summarize(models[lab], *sw[lab])
        dyn[lab] = {k: s[k] for k in ("peak_semi_amplitude", "peak_rpm", "max_dynamic_factor", "rms_mean",
                                      "superharmonic_peaks", "ste_harmonics_um", "k_bar", "omega_n_rad_per_s",
                                      "contact_loss_rpm", "all_success")}

    # ---------------------------------------------------------------- figures
    P = plt()
    fig, (ax, axb) = P.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [3, 1]})
    for r in recs:
        h = r["history"]
        ax.plot(h["n_evals"], h["best"], lw=0.9, alpha=0.8, label=f"GA seed {r['seed']}")
    hx, hy = _sweep_history(res.algorithm)
    ax.plot(hx, hy, "k-", lw=1.6, label=f"sweep ({sweep_n} evals)")
    ax.axhline(sweep_ppte, color="k", ls=":", lw=0.8)
    ax.axhline(base_ppte, color="0.5", ls="--", lw=0.8, label=f"original {base_ppte:.3f} µm")
    ax.set_xscale("log")
    ax.set_xlim(40, None)
    ax.set_xlabel("design evaluations")
    ax.set_ylabel("best-so-far PPTE (converged) [µm]")
    ax.set_ylim(min(pp.min(), sweep_ppte) * 0.95, base_ppte * 1.6)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    ax.set_title("tractor28x43: the method's GA (2 500 evals per run) vs the sweep", loc="left", fontsize=10)
    axb.boxplot([pp], tick_labels=[f"GA ({n_seeds} seeds)"])
    axb.plot(np.ones_like(pp) + np.linspace(-0.08, 0.08, pp.size), pp, "o", ms=4, alpha=0.7)
    axb.axhline(sweep_ppte, color="k", ls=":", label="sweep")
    axb.set_ylabel("final best PPTE [µm]")
    axb.legend(fontsize=7)
    axb.grid(True, alpha=0.3)
    fig.tight_layout()
    f1 = out / f"{NAME}_convergence.png"
    fig.savefig(f1, dpi=130)
    P.close(fig)

    from gearmod.dynamics.plots import plot_amplitude_frequency

    f2 = out / f"{NAME}_af.png"
    plot_amplitude_frequency(f2, list(models.values()), [list(sw[k]) for k in models], x_axis="rpm",
                             n_superharmonics=7, title="tractor28x43: original, sweep optimum, best GA design")

    doc = {
        "case": CASE, "objective": "ppte", "evaluation": problem.evaluation, "mode": "quick" if args.quick else "full",
        "seeds": seeds, "generations": gens or 50, "pop": 50, "dispatch": "dask" if args.dask else "serial",
        "baseline_ppte_um": base_ppte,
        "sweep": {"ppte_um": sweep_ppte, "n_evals": sweep_n, "seconds": t_sweep, "params": problem.params(xs)},
        "ga": {"runs": runs, "best_ppte_um": float(pp.min()), "median_ppte_um": float(np.median(pp)),
               "worst_ppte_um": float(pp.max()), "q1_ppte_um": float(np.percentile(pp, 25)),
               "q3_ppte_um": float(np.percentile(pp, 75)), "mean_seconds": float(np.mean([r["seconds"] for r in runs])),
               "n_evals_per_run": int(runs[0]["n_evals"]), "beats_sweep": int(np.sum(pp < sweep_ppte)),
               "evals_to_sweep_level": reach,
               "median_evals_to_sweep_level": reach_med if np.isfinite(reach_med) else None},
        "random_search": {"best_ppte_um": rand, "median_ppte_um": float(np.median(rand))},
        "best_ga_seed": runs[ib]["seed"],
        "dynamics": dyn, "n_speeds": n_pts,
        "figures": [f1.name, f2.name], "provenance": provenance(),
        "seconds": time.perf_counter() - t0,
    }
    write_json(out / f"{NAME}.json", doc)

    check(np.all(np.isfinite(pp)), "finite GA results")
    # the study's question: how good is the GA, against the sweep, in PPTE and evaluations. Against random
    # search with the same budget and seeds first (measured: full median 1.735 vs 1.953 µm, -11 %; quick
    # 2.053 vs 2.203 µm, -7 %): the GA's median must be at least 3 % below random search's median
    rs_med = doc["random_search"]["median_ppte_um"]
    check(np.median(pp) < 0.97 * rs_med,
          f"the GA's median PPTE {np.median(pp):.3f} µm must be 3 % below random search's {rs_med:.3f} µm "
          "(same evaluations, same seeds)")
    check(all(d["all_success"] for d in dyn.values()), "every dynamic sweep point must integrate")
    if not args.quick:
        check(all(r["n_evals"] == 2500 for r in runs), "the method's GA costs 2 500 evaluations per run")
        # the paper's claim (Sec. V: "the peak to peak of the static transmission error is slightly reduced
        # with respect to the Heuristic method", "the computational cost is reduced"), median over the seeds: the
        # GA reaches the sweep's PPTE with fewer evaluations than the sweep uses, and ends at or below it
        # (measured: 9 of 10 seeds below the sweep, reached after 400-2 250 of the sweep's 8 362 evaluations)
        check(reach_med < sweep_n, f"the median GA run must reach the sweep's PPTE in fewer than its {sweep_n} "
                                   f"evaluations (median {reach_med})")
        check(np.median(pp) <= sweep_ppte, f"the GA's median PPTE {np.median(pp):.3f} µm must not exceed the "
                                           f"sweep's {sweep_ppte:.3f} µm")
    g = doc["ga"]
    print(f"{NAME}: original {base_ppte:.3f} µm; sweep {sweep_ppte:.3f} µm ({sweep_n} evals, {t_sweep:.1f} s); "
          f"GA {n_seeds} seeds best/median/worst {g['best_ppte_um']:.3f}/{g['median_ppte_um']:.3f}/"
          f"{g['worst_ppte_um']:.3f} µm ({g['n_evals_per_run']} evals, {g['mean_seconds']:.1f} s each), "
          f"{g['beats_sweep']} beat the sweep; peak a original/sweep/GA "
          f"{dyn['original']['peak_semi_amplitude']:.3f}/{dyn['sweep']['peak_semi_amplitude']:.3f}/"
          f"{dyn['ga']['peak_semi_amplitude']:.3f}; {doc['seconds']:.1f} s")
    return doc


if __name__ == "__main__":
    main()
