"""Study 10: robustness of the optimised reliefs to load and to manufacturing scatter.

Question: the designs are optimised at one torque and at exact relief magnitudes. How does the
PPTE of ``tractor28x43`` behave over 30–150 % of the nominal torque, and under a ±2 µm
manufacturing scatter of the four relief magnitudes, for the original design, the heuristic
sweep's design, the method GA's PPTE design, the harmonic-objective design and the knee of the
PPTE–harmonic Pareto front (and, when the registry has them, the benchmark's best known M = 15
and converged PPTE designs)?

Designs: read from study 6 (``GA PPTE``, ``GA harmonic``) and study 7 (front knee) JSON under
``studies/out/`` when those exist from a full run (not with ``--quick``); otherwise recomputed here
quickly (the sweep, the method GA seed ``--seed``, NSGA-II 50 × 50 seed ``--seed``). The sweep is
always run here (8 362 evaluations, under a second). Every design was optimised at the method's
M = 15 samples per mesh cycle except the registry's converged one.

Scatter model: each of the four magnitudes (C_a and C_f of pinion and gear) gets an independent
error uniform in [−2, +2] µm (a tolerance band, seeded ``numpy.random.default_rng(seed)``), the
magnitude clipped at 0; start rolls, root end rolls and crowning exact. The same draws are used
for every design (common random numbers), so differences between designs are not sampling noise.

PPTE is reported both with the method's M = 15 sampling (``*_sampled``: what the optimisers
saw) and with the converged evaluation (``*_converged``: the physical answer).

JSON keys (``s10_robustness.json``)
-----------------------------------
``study``, ``mode``,
``provenance`` {commit, dirty, source} (study 6), ``case``, ``nominal_torque_Nm``, ``torque_fractions`` (grid), ``mc``
{n_draws, scatter_um (2), distribution, seed, torque_fractions (band grid)}, ``seconds``,
``designs`` {label: {``source``, ``params`` (deg, µm), ``nominal`` {ppte_um_sampled,
ppte_um_converged, harmonic_objective_um_sampled, harmonic_objective_um_converged},
``torque`` {ppte_um_sampled [grid], ppte_um_converged [grid], max_30_150_converged,
mean_30_150_converged, max_50_120_converged, max_30_150_sampled, max_50_120_sampled},
``mc_nominal`` {sampled/converged: {mean, std, p05, median, p95, max, frac_above_1_2_nominal,
frac_below_original_nominal}}, ``mc_torque_band_converged`` {p05, median, p95 on the band grid}}},
``ranking`` (labels sorted by converged p95 under scatter at the nominal torque).
Figures: ``s10_torque.png`` (PPTE vs torque, converged solid with the 5–95 % scatter band,
M = 15 dashed), ``s10_scatter.png`` (PPTE at the nominal torque under scatter, box plots).

Run: ``python studies/s10_robustness.py [--quick] [--draws N] [--out DIR]``
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C  # noqa: E402

NAME = "s10_robustness"
CASE = "tractor28x43"
SCATTER_UM = 2.0
MAG = ("tip_mag_pinion", "root_mag_pinion", "tip_mag_gear", "root_mag_gear")


def _read(path: Path):
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return d if d.get("mode") == "full" else None


def collect_designs(pair, space, seed: int, quick: bool) -> dict:
    """label -> (x, source). Reads studies 6/7 full-mode JSON when present, else recomputes."""
    from gearmod.problems.registry import get_benchmark
    from gearmod.problems.runner import RunSpec, run_optimisation

    def vec(params):
        return np.array([params[n] for n in space.names], dtype=float)

    out = {"original": (space.baseline_x(), "the case's own design (tractor28x43.toml)")}
    rec = run_optimisation(RunSpec(case=CASE, objective="ppte", algorithm="sweep", samples=15))
    out["heuristic sweep"] = (vec(rec["best"]["params"]), "method sweep on PPTE, M = 15, run here (8362 evals)")
    s06 = None if quick else _read(C.ROOT / "out" / "s06_harmonic_objective" / "s06_harmonic_objective.json")
    s07 = None if quick else _read(C.ROOT / "out" / "s07_pareto_front" / "s07_pareto_front.json")
    gens = 8 if quick else 50
    if s06 is not None:
        d = s06["designs"]
        out["GA PPTE"] = (vec(d["GA PPTE"]["params"]), f"study 6 JSON: {d['GA PPTE']['source']}")
        out["GA harmonic"] = (vec(d["GA harmonic"]["params"]), f"study 6 JSON: {d['GA harmonic']['source']}")
    else:
        for obj, label in (("ppte", "GA PPTE"), ("harmonics", "GA harmonic")):
            r = run_optimisation(RunSpec(case=CASE, objective=obj, algorithm="ga", samples=15, seed=seed,
                                         generations=gens))
            out[label] = (vec(r["best"]["params"]), f"method GA on {obj}, M = 15, seed {seed}, {gens} generations, "
                                                    "run here")
    if s07 is not None:
        m = s07["front_harmonic"]["marked"]["knee"]
        out["Pareto knee"] = (vec(m["params"]), "study 7 JSON: knee of the PPTE-harmonic front (NSGA-II, M = 15)")
    else:
        from s07_pareto_front import knee_index, union_front

        pop, g = (30, 10) if quick else (50, 50)
        r = run_optimisation(RunSpec(case=CASE, objective="both", algorithm="nsga2", samples=15, seed=seed,
                                     pop=pop, generations=g))
        F = np.array([[e["ppte_um"], e["harmonic_objective_um"]] for e in r["front"]])
        X = np.array([vec(e["params"]) for e in r["front"]])
        F, X = union_front([F], [X])
        out["Pareto knee"] = (X[knee_index(F)], f"knee of an NSGA-II {pop}x{g} front (seed {seed}), M = 15, run here")
    if not quick:
        for name, label in (("tractor28x43-ppte-8-m15", "best known M=15"),
                            ("tractor28x43-ppte-8-converged", "best known converged")):
            b = get_benchmark(name)
            if b.best_known_x is not None:
                out[label] = (np.array(b.best_known_x), f"registry {name}: {b.best_known_source}")
    return out


def main(argv=None):
    p = C.parser(NAME, __doc__.splitlines()[0])
    p.add_argument("--draws", type=int, default=None, help="Monte Carlo draws (quick 24, full 1000)")
    args = p.parse_args(argv)
    out = C.out_dir(args, NAME)
    t_start = time.perf_counter()
    n_draws = args.draws or (24 if args.quick else 1000)

    from gearmod.problems.problems import make_problem

    from gearmod.spec import load_case

    pair = load_case(CASE)
    T0 = pair.torque_Nm
    probs = {"sampled": make_problem(pair, "ppte", samples=15), "converged": make_problem(pair, "ppte", samples=None)}
    space = probs["sampled"].space
    mag_idx = [space.index(n) for n in MAG]
    designs = collect_designs(pair, space, args.seed, args.quick)

    fr = np.round(np.linspace(0.3, 1.5, 7 if args.quick else 25), 4)
    fr_band = np.round(np.linspace(0.3, 1.5, 4 if args.quick else 13), 4)
    rng = np.random.default_rng(args.seed)
    E = rng.uniform(-SCATTER_UM, SCATTER_UM, size=(n_draws, 4))

    def ppte(tag, X, torque):
        pr = probs[tag]
        rows, kinds = pr.space.decode(np.atleast_2d(X))
        r = pr.model.evaluate_rows(np.ascontiguousarray(rows), kinds, torque_Nm=float(torque))
        v = np.asarray(r.ppte_m, dtype=float) * 1e6
        return np.where(np.asarray(r.status) == 0, v, np.nan)

    def harm(tag, x):
        pr = probs[tag]
        rows, kinds = pr.space.decode(np.atleast_2d(x))
        r = pr.model.evaluate_rows(np.ascontiguousarray(rows), kinds, torque_Nm=None)
        return float(r.harmonic_objective_m[0] * 1e6)

    def stats(v, nominal_ref, orig_nom):
        v = np.asarray(v, dtype=float)
        return {"mean": float(v.mean()), "std": float(v.std(ddof=1)) if len(v) > 1 else 0.0,
                "p05": float(np.percentile(v, 5)), "median": float(np.median(v)),
                "p95": float(np.percentile(v, 95)), "max": float(v.max()),
                "frac_above_1_2_nominal": float(np.mean(v > 1.2 * nominal_ref)),
                "frac_below_original_nominal": float(np.mean(v < orig_nom))}

    res = {}
    orig_nom = {tag: float(ppte(tag, designs["original"][0], T0)[0]) for tag in probs}
    for label, (x, source) in designs.items():
        Xs = np.repeat(x[None], n_draws, axis=0)
        Xs[:, mag_idx] = np.clip(Xs[:, mag_idx] + E, 0.0, None)
        d = {"source": source, "params": space.params(x), "nominal": {}, "torque": {}, "mc_nominal": {}}
        for tag in probs:
            nom = float(ppte(tag, x, T0)[0])
            d["nominal"][f"ppte_um_{tag}"] = nom
            d["nominal"][f"harmonic_objective_um_{tag}"] = harm(tag, x)
            curve = np.array([ppte(tag, x, f * T0)[0] for f in fr])
            d["torque"][f"ppte_um_{tag}"] = curve
            in50 = (fr >= 0.5 - 1e-9) & (fr <= 1.2 + 1e-9)
            d["torque"][f"max_30_150_{tag}"] = float(np.max(curve))
            d["torque"][f"mean_30_150_{tag}"] = float(np.mean(curve))
            d["torque"][f"max_50_120_{tag}"] = float(np.max(curve[in50]))
            mc = ppte(tag, Xs, T0)
            d["mc_nominal"][tag] = stats(mc, nom, orig_nom[tag])
            d["mc_nominal"][tag]["n_failed"] = int(np.sum(~np.isfinite(mc)))
            d["mc_nominal"][tag]["values"] = mc[np.isfinite(mc)]
        band = np.array([ppte("converged", Xs, f * T0) for f in fr_band])
        d["mc_torque_band_converged"] = {"p05": np.nanpercentile(band, 5, axis=1),
                                         "median": np.nanmedian(band, axis=1),
                                         "p95": np.nanpercentile(band, 95, axis=1)}
        res[label] = d
        mcC = d["mc_nominal"]["converged"]
        print(f"{label:22s} nominal {d['nominal']['ppte_um_sampled']:.3f} (M=15) "
              f"{d['nominal']['ppte_um_converged']:.3f} (conv) | max 30-150% conv "
              f"{d['torque']['max_30_150_converged']:.3f} | scatter conv mean "
              f"{mcC['mean']:.3f} p95 {mcC['p95']:.3f} max {mcC['max']:.3f}", flush=True)

    # ---- figures
    plt = C.plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.6), sharey=True)
    for k, (label, d) in enumerate(res.items()):
        c = f"C{k}"
        a1.plot(fr * 100, d["torque"]["ppte_um_converged"], "-", color=c, label=label)
        b = d["mc_torque_band_converged"]
        a1.fill_between(fr_band * 100, b["p05"], b["p95"], color=c, alpha=0.12)
        a2.plot(fr * 100, d["torque"]["ppte_um_sampled"], "--", color=c, label=label)
    for ax, t in ((a1, "converged (band: 5–95 % under ±2 µm magnitude scatter)"), (a2, "M = 15 samples (the method)")):
        ax.axvline(100, color="0.5", lw=0.8, ls=":")
        ax.axvspan(50, 120, color="0.9", zorder=0)
        ax.set_xlabel("torque [% of nominal]")
        ax.set_title(t, fontsize=9)
        ax.grid(True, alpha=0.3)
    a1.set_ylabel("PPTE [µm]")
    a1.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "s10_torque.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(max(7, 1.3 * len(res)), 4.4))
    labels = list(res)
    pos = np.arange(len(labels))
    ax.boxplot([res[lab]["mc_nominal"]["sampled"]["values"] for lab in labels], positions=pos - 0.18, widths=0.3)
    bp = ax.boxplot([res[lab]["mc_nominal"]["converged"]["values"] for lab in labels], positions=pos + 0.18,
                    widths=0.3, patch_artist=True)
    for patch in bp["boxes"]:
        patch.set_facecolor("C1")
        patch.set_alpha(0.4)
    ax.plot(pos - 0.18, [res[lab]["nominal"]["ppte_um_sampled"] for lab in labels], "k_", ms=14, label="exact, M = 15")
    ax.plot(pos + 0.18, [res[lab]["nominal"]["ppte_um_converged"] for lab in labels], "r_", ms=14,
            label="exact, converged")
    ax.set_xticks(pos, labels, fontsize=7, rotation=15)
    ax.set_ylabel("PPTE at nominal torque [µm]")
    ax.set_title(f"±{SCATTER_UM:g} µm uniform scatter of the 4 magnitudes, {n_draws} draws "
                 "(white M = 15, orange converged)", fontsize=9)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "s10_scatter.png", dpi=120)
    plt.close(fig)

    # ---- checks and JSON
    o = res["original"]["nominal"]
    for label in ("heuristic sweep", "GA PPTE"):
        C.check(res[label]["nominal"]["ppte_um_sampled"] < o["ppte_um_sampled"],
                f"{label} beats the original on its own objective (PPTE, M = 15)")
    C.check(res["GA harmonic"]["nominal"]["harmonic_objective_um_sampled"] < o["harmonic_objective_um_sampled"],
            "the harmonic design beats the original on the harmonic objective (M = 15)")
    for label, d in res.items():
        for tag in probs:
            C.check(np.all(np.isfinite(d["torque"][f"ppte_um_{tag}"])), f"{label}: finite PPTE over the torque range")
            C.check(d["mc_nominal"][tag]["n_failed"] == 0, f"{label}: every scatter draw evaluated ({tag})")
    ranking = sorted(res, key=lambda k: res[k]["mc_nominal"]["converged"]["p95"])
    doc = {
        "study": NAME, "mode": "quick" if args.quick else "full", "case": CASE, "nominal_torque_Nm": T0,
        "torque_fractions": fr,
        "mc": {"n_draws": n_draws, "scatter_um": SCATTER_UM, "distribution": "uniform, independent per magnitude, "
               "clipped at 0; common random numbers across designs", "seed": args.seed,
               "torque_fractions_band": fr_band},
        "evaluation": "*_sampled: M = 15 (the method); *_converged: converged",
        "designs": res, "ranking_by_converged_p95_under_scatter": ranking,
    }
    from s06_harmonic_objective import provenance

    doc["provenance"] = provenance()
    doc["seconds"] = time.perf_counter() - t_start
    path = C.write_json(out / f"{NAME}.json", doc)
    print("ranking (converged p95 under scatter):", ranking)
    print(f"wrote {path} ({doc['seconds']:.1f} s)")
    return doc


if __name__ == "__main__":
    main()
