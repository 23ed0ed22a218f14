"""Study 8: optimiser benchmark on gearmod's named problems (issue 7, item 8).

Question: at an equal budget of design evaluations, which optimiser finds the best reliefs of
``tractor28x43``, how reliably, and how fast? The method's GA (binary Gray code, population 50,
roulette, crossover 0.6, mutation 0.033/bit), pymoo's DE, CMA-ES, PSO and NSGA-II on the two
single objectives (PPTE, mean of STE harmonics 1..7) and NSGA-II (real-coded, and binary with
the method's operators) on the two-objective problem, ``--seeds`` seeds each (20 in full mode),
every run through :func:`gearmod.problems.runner.run_many` (Dask ``LocalCluster``, 2 workers).
The method's deterministic four-step sweep (8 362 evaluations) runs once per single objective
as a reference line, and uniform random search at the same budget (in this process, seeded) as
the floor: the best optimiser of each problem must beat it (a check); whether each of the others does is a
finding (``vs_random``, printed), not a check, since the calibration refit of 2026-12-16 the method's GA
does not on both PPTE problems. In full mode the converged-evaluation PPTE problem
(``tractor28x43-ppte-8-converged``) is benchmarked too.

Problems are the registry's (:mod:`gearmod.problems.registry`): ``tractor28x43-ppte-8-m15``,
``tractor28x43-harmonics-8-m15``, ``tractor28x43-both-8-m15`` (8 variables, linear reliefs, the method's
M = 15 samples per mesh cycle: ``evaluation = "sampled"``). Each run's best design is also
re-evaluated with the converged evaluation (``*_converged``): the optimisers only ever see the
sampled value.

Measures
--------
- best-so-far objective against evaluations: median and quartiles over seeds, on a common
  evaluation grid (a run's value at e is its best after the last generation with n_eval <= e;
  a run that stopped early, e.g. CMA-ES on its own tolerances, keeps its last value);
- targets 1.05 x and 1.01 x the best known value f* (the least value seen by any run, the sweep,
  random search, or the registry's best known design re-evaluated on the current model);
  evaluations to target = n_eval of the first generation whose best reaches it (an upper bound by
  less than one generation);
- ECDF: fraction of runs that reached each target by e evaluations;
- expected running time ERT = (evaluations of all runs until success or their end) / #successes
  (Hansen et al., COCO; ``null`` when no run succeeded). It is the fair measure for algorithms
  that stop before the budget: it counts them as restarted;
- rank tests of the final values: Kruskal-Wallis over all algorithms, pairwise two-sided
  Mann-Whitney U with Holm's correction (``scipy.stats``);
- two-objective problem: hypervolume (``pymoo.indicators.hv.HV``) with the runner's reference
  point 1.1 max(F_baseline, F_unmodified); the reference front = non-dominated union of every
  design any run reported (fronts and single-objective bests); HV gap = HV(ref front) - HV(run);
  targets: gap <= 5 % and <= 1 % of D = HV(ref front) - HV(baseline design alone) (the part of
  the hypervolume that optimisation can win); ECDF and ERT as above.

JSON keys (``s08_optimiser_benchmark.json``)
--------------------------------------------
``study``, ``mode`` ("quick"/"full"),
``provenance`` {commit, dirty, source} (study 6), ``case``, ``seeds``, ``budget_evals``, ``samples_per_cycle``
(15), ``evaluation`` ("sampled"; ``*_converged`` values are converged re-evaluations),
``seconds``, ``dask`` ({"n_workers", "n_runs"}), ``eval_grid``, and ``problems``: {registry name:
{``objective``, ``kind`` ("single"/"front"), ``baseline`` {objective values}, ...}}.
Single-objective entries: ``best_known`` {value, source, params}, ``targets`` {"1.05", "1.01"},
``sweep`` {best, best_converged, n_evals, params}, ``algorithms`` {name: {``runs`` [{seed, n_evals,
seconds, best, best_converged, evals_to_target {"1.05", "1.01"}}], ``final`` {median, q1, q3, min,
max}, ``final_converged`` {median, min, max}, ``curve`` {median, q1, q3} on eval_grid, ``ecdf``
{target: fractions on eval_grid}, ``success`` {target: fraction}, ``ert`` {target: evals|null}}},
``tests`` {kruskal {H, p}, pairwise [{a, b, U, p, p_holm, median_a, median_b}]}, ``vs_random`` {name:
{median, random_median, random_best, median_ratio, beats_random, mannwhitney_p_less}} (random search
with the runs' own seeds and budget; :func:`versus_random`).
Front entries: ``reference_point``, ``reference_front`` [[ppte, harm], ...], ``hv_reference``,
``hv_baseline``, ``gap_targets`` {"5%", "1%"}, ``algorithms`` {name: {runs [{seed, n_evals, hv,
gap, front_size, evals_to_target}], final_gap, curve (gap), ecdf, success, ert}}, ``tests``,
``vs_random`` (on the HV gap).
``registry``: the best known values and reference fronts to store in problems/registry.py.

Figures: ``s08_best_so_far.png``, ``s08_ecdf.png``, ``s08_front_hv.png``, ``s08_final.png``.

Run: ``python studies/s08_optimiser_benchmark.py [--quick] [--seeds N] [--evals E] [--out DIR]``
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C  # noqa: E402

NAME = "s08_optimiser_benchmark"
CASE = "tractor28x43"
SINGLE_ALGS = ("ga", "de", "cmaes", "pso", "nsga2")
FRONT_ALGS = ("nsga2", "nsga2-binary")
TARGETS = (1.05, 1.01)
GAP_TARGETS = (0.05, 0.01)


# --------------------------------------------------------------------------- helpers
def spec_of(problem_name, alg, seed, evals):
    from gearmod.problems.registry import get_benchmark
    from gearmod.problems.runner import RunSpec

    b = get_benchmark(problem_name)
    kw = dict(case=b.case, objective=b.objective, variables=b.variables, relief=b.relief, samples=b.samples,
              seed=int(seed), label=f"{problem_name}:{alg}:{seed}")
    if alg == "sweep":
        return RunSpec(algorithm="sweep", **kw)
    if alg == "nsga2-binary":
        return RunSpec(algorithm="nsga2", encoding="binary", evals=int(evals), **kw)
    return RunSpec(algorithm=alg, evals=int(evals), **kw)


def x_of(problem, params):
    return np.array([params[n] for n in problem.space.names], dtype=float)


def step_values(n_evals, values, grid):
    """Best-so-far of one run on an evaluation grid (NaN before its first generation)."""
    n = np.asarray(n_evals, dtype=float)
    v = np.asarray([np.nan if x is None else x for x in values], dtype=float)
    idx = np.searchsorted(n, grid, side="right") - 1
    out = np.where(idx >= 0, v[np.clip(idx, 0, None)], np.nan)
    return out


def evals_to(n_evals, values, ok):
    """First n_eval whose value satisfies ok(value), or None."""
    for n, v in zip(n_evals, values, strict=True):
        if v is not None and ok(v):
            return int(n)
    return None


def ert(runs_to_target, runs_total):
    succ = [t for t in runs_to_target if t is not None]
    if not succ:
        return None
    spent = sum(t if t is not None else n for t, n in zip(runs_to_target, runs_total, strict=True))
    return float(spent / len(succ))


def quart(a):
    a = np.asarray(a, dtype=float)
    return {"median": float(np.median(a)), "q1": float(np.percentile(a, 25)), "q3": float(np.percentile(a, 75)),
            "min": float(a.min()), "max": float(a.max())}


def curve(M):
    """Median/quartiles over runs (rows) of a (runs, grid) array; None where no run has a value."""
    M = np.asarray(M, dtype=float)
    out = {}
    for key, q in (("median", 50), ("q1", 25), ("q3", 75)):
        col = []
        for j in range(M.shape[1]):
            c = M[:, j]
            c = c[np.isfinite(c)]
            col.append(float(np.percentile(c, q)) if len(c) == len(M) else None)
        out[key] = col
    return out


def versus_random(finals: dict) -> dict:
    """Each algorithm against uniform random search with the same budget and seeds.

    ``finals``: {algorithm: final values over the seeds, lower is better (best objective, or the HV
    gap)}, with a "random" entry. Criterion (as tests/problems/test_efficacy.py): the algorithm's
    median must be strictly below the best of the random searches; with n seeds each, an
    algorithm no better than random search passes it with probability <= C(2n - k, n - k)/C(2n, n),
    k = ceil(n/2) (1.6 % for n = 10, 1e-3 for n = 20). Also the one-sided Mann-Whitney U p-value
    (``scipy.stats.mannwhitneyu``, alternative "less") and the ratio of the medians.
    """
    from scipy.stats import mannwhitneyu

    rnd = np.asarray(finals["random"], dtype=float)
    out = {}
    for alg, v in finals.items():
        if alg == "random":
            continue
        v = np.asarray(v, dtype=float)
        p = float(mannwhitneyu(v, rnd, alternative="less").pvalue) if len(v) > 1 and len(rnd) > 1 else None
        med_r = float(np.median(rnd))
        out[alg] = {"median": float(np.median(v)), "random_median": med_r, "random_best": float(rnd.min()),
                    "median_ratio": float(np.median(v)) / med_r if med_r > 0 else None,
                    "beats_random": bool(np.median(v) < rnd.min()), "mannwhitney_p_less": p}
    return out


def rank_tests(samples: dict):
    """Kruskal-Wallis over all groups and pairwise Mann-Whitney U (two-sided, Holm)."""
    from scipy import stats

    names = list(samples)
    groups = [np.asarray(samples[n], dtype=float) for n in names]
    allv = np.concatenate(groups)
    if np.ptp(allv) == 0:
        kw = {"H": 0.0, "p": 1.0, "note": "all values identical"}
    else:
        H, p = stats.kruskal(*groups)
        kw = {"H": float(H), "p": float(p)}
    pairs = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            a, b = groups[i], groups[j]
            if np.ptp(np.concatenate([a, b])) == 0:
                U, p = len(a) * len(b) / 2.0, 1.0
            else:
                U, p = stats.mannwhitneyu(a, b, alternative="two-sided")
            pairs.append({"a": names[i], "b": names[j], "U": float(U), "p": float(p),
                          "median_a": float(np.median(a)), "median_b": float(np.median(b))})
    # Holm step-down
    order = np.argsort([q["p"] for q in pairs])
    m = len(pairs)
    running = 0.0
    for rank, k in enumerate(order):
        running = max(running, min(1.0, (m - rank) * pairs[k]["p"]))
        pairs[k]["p_holm"] = float(running)
    return {"kruskal": kw, "pairwise": pairs}


def random_search(problem, budget, seed, chunk=50):
    """Uniform random designs in the bounds; history like the runner's (per chunk)."""
    rng = np.random.default_rng(seed)
    n_obj = problem.n_obj
    hist_n, hist_v = [], []
    best, bestx = math.inf, None
    archX, archF = None, None
    from gearmod.problems.runner import _nondominated, reference_point

    ref = reference_point(problem) if n_obj == 2 else None
    done = 0
    while done < budget:
        k = min(chunk, budget - done)
        X = problem.xl + rng.random((k, problem.n_var)) * (problem.xu - problem.xl)
        out = {}
        problem._evaluate(X, out)
        F, G = out["F"], out["G"]
        ok = np.all(G <= 0, axis=1)
        done += k
        if n_obj == 1:
            if ok.any():
                i = int(np.argmin(np.where(ok, F[:, 0], np.inf)))
                if F[i, 0] < best:
                    best, bestx = float(F[i, 0]), X[i].copy()
            hist_n.append(done)
            hist_v.append(best if math.isfinite(best) else None)
        else:
            from pymoo.indicators.hv import HV

            AX = X[ok] if archX is None else np.vstack([archX, X[ok]])
            AF = F[ok] if archF is None else np.vstack([archF, F[ok]])
            keep = _nondominated(AF)
            archX, archF = AX[keep], AF[keep]
            hist_n.append(done)
            hist_v.append(float(HV(ref_point=ref)(archF)) if len(archF) else 0.0)
    if n_obj == 1:
        return {"n_evals": done, "history": (hist_n, hist_v), "best": best, "best_x": bestx}
    return {"n_evals": done, "history": (hist_n, hist_v), "front_X": archX, "front_F": archF}


# --------------------------------------------------------------------------- main
def main(argv=None):
    p = C.parser(NAME, __doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=None, help="seeds per algorithm (quick 2, full 20)")
    p.add_argument("--evals", type=int, default=None, help="evaluation budget per run (quick 300, full 2500)")
    p.add_argument("--workers", type=int, default=2, help="Dask LocalCluster workers (default 2)")
    args = p.parse_args(argv)
    out = C.out_dir(args, NAME)
    t_start = time.perf_counter()
    n_seeds = args.seeds or (2 if args.quick else 20)
    budget = args.evals or (300 if args.quick else 2500)
    seeds = [args.seed + k for k in range(n_seeds)]
    single = ["tractor28x43-ppte-8-m15", "tractor28x43-harmonics-8-m15"]
    if not args.quick:
        single.append("tractor28x43-ppte-8-converged")
    fronts = ["tractor28x43-both-8-m15"]

    from gearmod.problems.problems import make_problem
    from gearmod.problems.registry import get_benchmark, get_problem
    from gearmod.problems.runner import _nondominated, reference_point, run_many
    from pymoo.indicators.hv import HV

    from gearmod.spec import load_case

    pair = load_case(CASE)
    conv = {obj: make_problem(pair, obj, samples=None) for obj in ("ppte", "harmonics", "both")}

    # ---- the runs, all through Dask
    specs, keys = [], []
    for pn in single:
        for alg in SINGLE_ALGS:
            for s in seeds:
                specs.append(spec_of(pn, alg, s, budget))
                keys.append((pn, alg, s))
        specs.append(spec_of(pn, "sweep", 0, budget))
        keys.append((pn, "sweep", 0))
    for pn in fronts:
        for alg in FRONT_ALGS:
            for s in seeds:
                specs.append(spec_of(pn, alg, s, budget))
                keys.append((pn, alg, s))
    t0 = time.perf_counter()
    records = run_many(specs, n_workers=args.workers)
    t_dask = time.perf_counter() - t0
    print(f"{len(specs)} runs through Dask ({args.workers} workers) in {t_dask:.1f} s", flush=True)
    recs = dict(zip(keys, records, strict=True))

    grid = np.unique(np.concatenate([np.geomspace(10, budget, 40).round(), [budget]])).astype(int)
    doc = {
        "study": NAME, "mode": "quick" if args.quick else "full", "case": CASE, "seeds": seeds,
        "budget_evals": budget, "samples_per_cycle": 15, "evaluation": "sampled",
        "dask": {"n_workers": args.workers, "n_runs": len(specs), "seconds": t_dask},
        "eval_grid": grid.tolist(), "problems": {}, "registry": {},
    }

    # ---- single objective problems
    for pn in single:
        bench = get_benchmark(pn)
        prob = get_problem(pn)
        key = prob.objective_names[0]
        cprob = conv[bench.objective]
        ckey = key
        base = recs[(pn, "sweep", 0)]["baseline"]
        entry = {"objective": bench.objective, "kind": "single", "objective_key": key,
                 "evaluation": prob.evaluation, "samples_per_cycle": prob.samples,
                 "baseline": {"value": base[key],
                              "value_converged": float(cprob.metrics(prob.space.baseline_x()[None])[ckey][0])},
                 "algorithms": {}}
        runs_by_alg = {alg: [recs[(pn, alg, s)] for s in seeds] for alg in SINGLE_ALGS}
        rnd = [random_search(prob, budget, s) for s in seeds]  # the runs' seeds
        sweep = recs[(pn, "sweep", 0)]
        # best known
        cands = [(r["best"][key], f"{alg} seed {r['seed']}", r["best"]["params"])
                 for alg, rs in runs_by_alg.items() for r in rs if r["best"] is not None]
        cands.append((sweep["best"][key], "sweep", sweep["best"]["params"]))
        cands += [(r["best"], "random", prob.params(r["best_x"])) for r in rnd]
        fstar, fsrc, fx = min(cands, key=lambda c: c[0])
        # the registry's design, re-evaluated on the current model (a stored value may be stale after a
        # model change), counts only when this study did not reach it (ties within 1e-9 relative)
        reg_now = None
        if bench.best_known_x is not None:
            bx = np.array(bench.best_known_x, dtype=float)
            reg_now = float(prob.metrics(bx[None])[key][0])
            if reg_now < fstar * (1 - 1e-9):
                fstar, fsrc, fx = reg_now, f"registry design ({bench.best_known_source})", prob.params(bx)
        entry["best_known"] = {"value": fstar, "source": fsrc, "params": fx,
                               "registry_before": bench.best_known, "registry_design_now": reg_now}
        targets = {f"{t:.2f}": t * fstar for t in TARGETS}
        entry["targets"] = targets
        xs = x_of(prob, sweep["best"]["params"])
        entry["sweep"] = {"best": sweep["best"][key], "n_evals": sweep["n_evals"], "params": sweep["best"]["params"],
                          "best_converged": float(cprob.metrics(xs[None])[ckey][0]), "seconds": sweep["seconds"]}
        finals = {}
        all_algs = {**{a: runs_by_alg[a] for a in SINGLE_ALGS}, "random": rnd}
        for alg, rs in all_algs.items():
            runs, M = [], []
            for s, r in zip(seeds, rs, strict=True):
                if alg == "random":
                    hn, hv = r["history"]
                    best, bx, n_ev, sec = r["best"], r["best_x"], r["n_evals"], None
                else:
                    hn, hv = r["history"]["n_evals"], r["history"]["best"]
                    best, n_ev, sec = r["best"][key], r["n_evals"], r["seconds"]
                    bx = x_of(prob, r["best"]["params"])
                M.append(step_values(hn, hv, grid))
                runs.append({"seed": s, "n_evals": n_ev, "seconds": sec, "best": best,
                             "best_converged": float(cprob.metrics(bx[None])[ckey][0]),
                             "evals_to_target": {k: evals_to(hn, hv, lambda v, t=t: v <= t * (1 + 1e-12))
                                                 for k, t in targets.items()},
                             "history": {"n_evals": list(hn), "best": list(hv)}})
            M = np.array(M)
            finals[alg] = [r["best"] for r in runs]
            a_doc = {"runs": runs, "final": quart(finals[alg]),
                     "final_converged": quart([r["best_converged"] for r in runs]),
                     "curve": curve(M), "ecdf": {}, "success": {}, "ert": {}}
            for k in targets:
                tt = [r["evals_to_target"][k] for r in runs]
                a_doc["ecdf"][k] = [float(np.mean([t is not None and t <= e for t in tt])) for e in grid]
                a_doc["success"][k] = float(np.mean([t is not None for t in tt]))
                a_doc["ert"][k] = ert(tt, [r["n_evals"] for r in runs])
            entry["algorithms"][alg] = a_doc
        entry["tests"] = rank_tests(finals)
        entry["vs_random"] = versus_random(finals)
        doc["problems"][pn] = entry
        doc["registry"][pn] = {"best_known": fstar, "best_known_source": f"{NAME} ({fsrc})",
                               "best_known_x": [float(fx[n]) for n in prob.space.names] if fx else None}
        for alg, a in entry["algorithms"].items():
            print(f"{pn:30s} {alg:8s} median {a['final']['median']:.4f} [{a['final']['q1']:.4f}, "
                  f"{a['final']['q3']:.4f}] min {a['final']['min']:.4f}  conv median "
                  f"{a['final_converged']['median']:.4f}  success@1.01 {a['success']['1.01']:.2f} "
                  f"ERT@1.01 {a['ert']['1.01']}", flush=True)
        print(f"{pn:30s} sweep    {entry['sweep']['best']:.4f} ({entry['sweep']['n_evals']} evals)  f* = {fstar:.6f}")

    # ---- two-objective problems
    for pn in fronts:
        bench = get_benchmark(pn)
        prob = get_problem(pn)
        ref = np.asarray(recs[(pn, FRONT_ALGS[0], seeds[0])]["history"]["reference_point"])
        ref_local = reference_point(prob)
        hv = HV(ref_point=ref)
        rnd = [random_search(prob, budget, s) for s in seeds]  # the runs' seeds
        # reference front: every design any run reported, both objectives at M = 15
        pts, px = [], []
        for (pn2, _alg, _s), r in recs.items():
            if get_benchmark(pn2).samples != bench.samples:
                continue  # only designs evaluated like this problem (M = 15)
            rows = r["front"] if r["front"] is not None else ([r["best"]] if r["best"] else [])
            for e in rows:
                if e and e["ppte_um"] is not None and e["harmonic_objective_um"] is not None:
                    pts.append((e["ppte_um"], e["harmonic_objective_um"]))
                    px.append(x_of(prob, e["params"]))
        for r in rnd:
            for f, x in zip(r["front_F"], r["front_X"], strict=True):
                pts.append(tuple(f))
                px.append(x)
        # the registry's front designs, re-evaluated on the current model (their stored values may be stale)
        if getattr(bench, "reference_front_x", None):
            XRF = np.array(bench.reference_front_x, dtype=float)
            mr = prob.metrics(XRF)
            for i in np.flatnonzero(mr["status"] == 0):
                pts.append((mr["ppte_um"][i], mr["harmonic_objective_um"][i]))
                px.append(XRF[i])
        # dominance on objectives rounded to 1e-9 µm: the M = 15 PPTE has a plateau whose "different"
        # values differ by ~1e-14 µm (floating-point noise), which would keep dominated designs
        P = np.round(np.array(pts, dtype=float), 9)
        _, uniq = np.unique(P, axis=0, return_index=True)
        uniq = np.sort(uniq)
        P = P[uniq]
        PX = [px[i] for i in uniq]
        keep = _nondominated(P)
        order = keep[np.argsort(P[keep, 0])]
        RF, RX = P[order], [PX[i] for i in order]
        hv_ref = float(hv(RF))
        b = recs[(pn, FRONT_ALGS[0], seeds[0])]["baseline"]
        Fb = np.array([[b["ppte_um"], b["harmonic_objective_um"]]])
        hv_base = float(hv(Fb))
        D = hv_ref - hv_base
        gap_targets = {f"{int(g * 100)}%": g * D for g in GAP_TARGETS}
        entry = {"objective": "both", "kind": "front", "reference_point": ref.tolist(),
                 "reference_point_check": ref_local.tolist(),
                 "reference_front": RF.tolist(), "reference_front_converged": [],
                 "hv_reference": hv_ref, "hv_baseline": hv_base, "hv_gain_D": D, "gap_targets": gap_targets,
                 "baseline": {"ppte_um": b["ppte_um"], "harmonic_objective_um": b["harmonic_objective_um"]},
                 "algorithms": {}}
        XR = np.array([x for x in RX if x is not None]) if any(x is not None for x in RX) else None
        if XR is not None:
            mc = conv["both"].metrics(XR)
            entry["reference_front_converged"] = np.column_stack(
                [mc["ppte_um"], mc["harmonic_objective_um"]]).tolist()
        finals = {}
        all_algs = {**{a: [recs[(pn, a, s)] for s in seeds] for a in FRONT_ALGS}, "random": rnd}
        for alg, rs in all_algs.items():
            runs, M = [], []
            for s, r in zip(seeds, rs, strict=True):
                if alg == "random":
                    hn, hvs = r["history"]
                    n_ev, fs = r["n_evals"], len(r["front_F"])
                else:
                    hn, hvs = r["history"]["n_evals"], r["history"]["hypervolume"]
                    n_ev, fs = r["n_evals"], len(r["front"])
                gaps = [None if v is None else max(hv_ref - v, 0.0) for v in hvs]
                M.append(step_values(hn, gaps, grid))
                runs.append({"seed": s, "n_evals": n_ev, "hv": hvs[-1], "gap": gaps[-1], "front_size": fs,
                             "evals_to_target": {k: evals_to(hn, gaps, lambda v, t=t: v <= t)
                                                 for k, t in gap_targets.items()}})
            finals[alg] = [r["gap"] for r in runs]
            a_doc = {"runs": runs, "final_gap": quart(finals[alg]), "curve": curve(np.array(M)),
                     "ecdf": {}, "success": {}, "ert": {}}
            for k in gap_targets:
                tt = [r["evals_to_target"][k] for r in runs]
                a_doc["ecdf"][k] = [float(np.mean([t is not None and t <= e for t in tt])) for e in grid]
                a_doc["success"][k] = float(np.mean([t is not None for t in tt]))
                a_doc["ert"][k] = ert(tt, [r["n_evals"] for r in runs])
            entry["algorithms"][alg] = a_doc
            print(f"{pn:30s} {alg:13s} gap median {a_doc['final_gap']['median']:.4g} (D = {D:.4g}) "
                  f"success@1% {a_doc['success']['1%']:.2f} ERT@1% {a_doc['ert']['1%']} "
                  f"front size median {np.median([r['front_size'] for r in runs]):.0f}", flush=True)
        entry["tests"] = rank_tests(finals)
        entry["vs_random"] = versus_random(finals)
        doc["problems"][pn] = entry
        doc["registry"][pn] = {"reference_front": RF.tolist(), "reference_point": ref.tolist(),
                               "reference_front_x": [None if x is None else [float(v) for v in x] for x in RX],
                               "best_known_hv": hv_ref, "best_known": float(RF[:, 0].min()),
                               "best_known_source": f"{NAME} (non-dominated union of all runs)"}

    # ---- figures
    plt = C.plt()
    colors = {"ga": "C0", "de": "C1", "cmaes": "C2", "pso": "C3", "nsga2": "C4", "random": "0.5",
              "nsga2-binary": "C5"}
    fig, axes = plt.subplots(1, len(single), figsize=(5.2 * len(single), 4.2), squeeze=False)
    for ax, pn in zip(axes[0], single, strict=True):
        e = doc["problems"][pn]
        for alg, a in e["algorithms"].items():
            med = np.array([np.nan if v is None else v for v in a["curve"]["median"]])
            q1 = np.array([np.nan if v is None else v for v in a["curve"]["q1"]])
            q3 = np.array([np.nan if v is None else v for v in a["curve"]["q3"]])
            ax.plot(grid, med, color=colors[alg], label=alg, lw=1.4, ls="--" if alg == "random" else "-")
            ax.fill_between(grid, q1, q3, color=colors[alg], alpha=0.15)
        ax.axhline(e["sweep"]["best"], color="k", ls=":", lw=1, label=f"sweep ({e['sweep']['n_evals']} evals)")
        for k, t in e["targets"].items():
            ax.axhline(t, color="0.7", lw=0.6)
            ax.annotate(f"{k}·f*", (grid[0], t), fontsize=7, color="0.4", va="bottom")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("evaluations")
        ax.set_ylabel(f"best-so-far {e['objective_key']} ({e['evaluation']})")
        ax.set_title(pn, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "s08_best_so_far.png", dpi=120)
    plt.close(fig)

    allp = single + fronts
    fig, axes = plt.subplots(1, len(allp), figsize=(4.6 * len(allp), 4.0), squeeze=False)
    for ax, pn in zip(axes[0], allp, strict=True):
        e = doc["problems"][pn]
        for alg, a in e["algorithms"].items():
            for k, ls in zip(a["ecdf"], ("-", "--"), strict=True):
                ax.step(grid, a["ecdf"][k], where="post", color=colors[alg], ls=ls,
                        label=f"{alg} {k}" if ls == "-" else f"{alg} {k}")
        ax.set_xscale("log")
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("fraction of runs at target")
        ax.set_title(pn + ("  (targets ×f*)" if e["kind"] == "single" else "  (HV-gap targets ×D)"), fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "s08_ecdf.png", dpi=120)
    plt.close(fig)

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.3))
    for pn in fronts:
        e = doc["problems"][pn]
        for alg, a in e["algorithms"].items():
            med = np.array([np.nan if v is None else v for v in a["curve"]["median"]])
            q1 = np.array([np.nan if v is None else v for v in a["curve"]["q1"]])
            q3 = np.array([np.nan if v is None else v for v in a["curve"]["q3"]])
            ax1.plot(grid, med, color=colors[alg], label=alg)
            ax1.fill_between(grid, q1, q3, color=colors[alg], alpha=0.15)
        for k, t in e["gap_targets"].items():
            ax1.axhline(t, color="0.7", lw=0.6)
            ax1.annotate(f"{k} of D", (grid[0], t), fontsize=7, color="0.4", va="bottom")
        RF = np.array(e["reference_front"])
        ax2.plot(RF[:, 0], RF[:, 1], "k.-", ms=4, lw=0.8, label=f"reference front ({len(RF)} pts, M=15)")
        if e["reference_front_converged"]:
            RC = np.array(e["reference_front_converged"])
            ax2.plot(RC[:, 0], RC[:, 1], "x", color="C3", ms=4, label="same designs, converged")
        for alg in FRONT_ALGS:
            r = recs[(pn, alg, seeds[0])]
            F = np.array([[q["ppte_um"], q["harmonic_objective_um"]] for q in r["front"]])
            if len(F):
                ax2.plot(F[:, 0], F[:, 1], "o", mfc="none", color=colors[alg], ms=5, label=f"{alg} seed {seeds[0]}")
    ax1.set_xscale("log")
    ax1.set_yscale("log")
    ax1.set_xlabel("evaluations")
    ax1.set_ylabel("hypervolume gap to the reference front")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=7)
    ax1.set_title("tractor28x43-both-8-m15 (M = 15)", fontsize=9)
    ax2.set_xlabel("PPTE [µm]")
    ax2.set_ylabel("mean STE harmonic 1..7 [µm]")
    ax2.grid(True, alpha=0.3)
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "s08_front_hv.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(single), figsize=(5.2 * len(single), 4.0), squeeze=False)
    for ax, pn in zip(axes[0], single, strict=True):
        e = doc["problems"][pn]
        names = list(e["algorithms"])
        data = [[r["best"] for r in e["algorithms"][a]["runs"]] for a in names]
        datc = [[r["best_converged"] for r in e["algorithms"][a]["runs"]] for a in names]
        pos = np.arange(len(names))
        ax.boxplot(data, positions=pos - 0.18, widths=0.3, showfliers=True)
        bp = ax.boxplot(datc, positions=pos + 0.18, widths=0.3, showfliers=True, patch_artist=True)
        for patch in bp["boxes"]:
            patch.set_facecolor("C1")
            patch.set_alpha(0.4)
        ax.axhline(e["sweep"]["best"], color="k", ls=":", lw=1, label="sweep (sampled)")
        ax.axhline(e["sweep"]["best_converged"], color="C1", ls=":", lw=1, label="sweep (converged)")
        ax.set_xticks(pos, names, fontsize=8)
        ax.set_ylabel(f"final {e['objective_key']}: sampled (white), converged (orange)")
        ax.set_title(pn, fontsize=9)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "s08_final.png", dpi=120)
    plt.close(fig)

    # ---- checks of the study's question: better than random search at the same budget and seeds.
    # Checked: the winner of each single-objective problem (by the rank criterion of versus_random) and
    # the fronts' hypervolume. Reported, not checked: whether every other optimiser beats random search
    # (full mode, >= 10 seeds) -- a finding of the data: on the refitted model of 2026-12-16 the method's
    # GA does not on either PPTE problem (M = 15: its median 1.2785 equals random search's best; converged:
    # 1.645 > 1.634 um), so checking it stopped the full mode before its JSON. The JSON is written first,
    # so a failed check still leaves the run's numbers.
    from s06_harmonic_objective import provenance

    doc["provenance"] = provenance()
    doc["seconds"] = time.perf_counter() - t_start
    path = C.write_json(out / f"{NAME}.json", doc)
    (out / "s08_registry_known.txt").write_text(
        "# paste into problems/registry.py (KNOWN)\nKNOWN = " + repr(C._clean(doc["registry"])) + "\n")
    n_full = len(seeds) >= 10 and not args.quick
    for pn in single:
        e = doc["problems"][pn]
        vr = e["vs_random"]
        if n_full:
            for alg, v in vr.items():
                if not v["beats_random"]:
                    print(f"finding: {pn}: {alg} median {v['median']:.4g} is not below random search's "
                          f"best {v['random_best']:.4g} ({len(seeds)} seeds, {budget} evaluations)")
        winner = min(vr, key=lambda a: vr[a]["median"])
        C.check(vr[winner]["beats_random"], f"{pn}: the best optimiser ({winner}, median {vr[winner]['median']:.4g}) "
                                            f"is not below random search's best {vr[winner]['random_best']:.4g}")
        C.check(e["sweep"]["best"] < e["baseline"]["value"], f"{pn}: the sweep beats the baseline")
    for pn in fronts:
        e = doc["problems"][pn]
        C.check(e["hv_reference"] > e["hv_baseline"], f"{pn}: the front dominates more than the baseline")
        if n_full:
            for alg, v in e["vs_random"].items():
                if not v["beats_random"]:
                    print(f"finding: {pn}: {alg} median HV gap {v['median']:.4g} is not below random "
                          f"search's best {v['random_best']:.4g}")
    print(f"wrote {path} ({doc['seconds']:.1f} s)")
    return doc


if __name__ == "__main__":
    main()
