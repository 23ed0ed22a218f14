"""Study 12: nominal versus robust optima of tractor28x43 under manufacturing scatter, and what the assumptions do.

Question: the nominal PPTE optimum sits on a kink of the PPTE landscape (PPTE moves by about 1–2 µm
per degree of relief-start roll there). Is a design optimised for the 95th percentile of the PPTE
under scatter of the relief magnitudes (± 2 µm) and start rolls (± 0.5°) better on that percentile
than the nominal optimum — on *fresh* draws, not the optimisation's own — and by how much (with a
bootstrap confidence interval)? And how much do the model's assumptions (tip-edge round, bore,
Young's modulus, torque) move the optimum?

Method (converged evaluation throughout, ``tractor28x43``, 8 variables, linear reliefs):

- nominal optimum: DE (pymoo) on the nominal PPTE, ``--seeds`` seeds, the best kept;
- robust optimum: DE on the q95 of the PPTE over N common draws of ``SPEC`` (``optimize
  --robust-scatter SPEC --robust-stat q95 --draws N``), same seeds, the best kept on its objective;
- both evaluated on ``fresh`` draws of the same SPEC with another seed (seed + 1000): mean, q50, q95
  of the PPTE and of the harmonic objective; a paired bootstrap (``bootstrap`` resamples of the
  fresh draws, percentile interval 2.5–97.5 %) of each q95 and of their difference;
- assumptions: each alternative value (tip-edge round 0.1 and 1.0 mm for 0.3 mm, bore 20 and 60 mm
  for 40 mm, E ± 10 %, torque × 0.8 and × 1.2; both gears) changes the case; the nominal and robust
  optima are re-evaluated in it, and the nominal optimisation is re-run in it (its optimum and how
  far its design moved);
- PPTE sensitivities (``gearmod.sensitivity``) at both optima.

Checks (fail the script): every fresh draw evaluated or counted as flagged (no NaN); the bootstrap
interval contains its point estimate; full mode: the robust optimum's fresh q95 is lower than the
nominal optimum's, with the whole interval of the difference below zero.

JSON keys (``s12_robust_optima.json``): ``study``, ``mode``, ``provenance`` {commit, dirty, source},
``case``, ``spec``, ``settings`` {algorithm, pop, generations, seeds, draws, fresh_draws, bootstrap,
seed}, ``seconds``, ``designs`` {nominal|robust: {params, seed, objective_own (the optimisation's
value), nominal_ppte_um, own_draws {mean, q50, q95}, fresh {ppte {mean, q50, q95, min, max, std},
harmonic {…}, flagged}, q95_ci [lo, hi], sensitivity {name: {central, forward, backward, smooth,
unit}}}}, ``difference_q95`` {estimate, ci [lo, hi]} (robust − nominal, fresh draws), ``assumptions``
{label: {description, nominal_optimum_ppte_um, robust_optimum_ppte_um, reoptimised_ppte_um,
reoptimised_params, design_shift {param: Δ}}}. Figure ``s12_fresh.png``: histograms of the fresh PPTE.

Run: ``python studies/s12_robust_optima.py [--quick] [--out DIR] [--seed S]``
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C  # noqa: E402

NAME = "s12_robust_optima"
CASE = "tractor28x43"
SPEC = "magnitude=2um,start=0.5deg"
FULL = {"pop": 40, "generations": 200, "seeds": 3, "draws": 64, "fresh": 2000, "bootstrap": 1000, "reopt_gens": 150}
QUICK = {"pop": 12, "generations": 6, "seeds": 1, "draws": 8, "fresh": 200, "bootstrap": 200, "reopt_gens": 4}


def provenance() -> dict:
    from s06_harmonic_objective import provenance as p

    return p()


def _vary(pair, **gear_fields):
    def g(x):
        out = x
        for k, v in gear_fields.items():
            if k == "E_factor":
                out = dataclasses.replace(out, material=dataclasses.replace(
                    out.material, youngs_modulus_Pa=out.material.youngs_modulus_Pa * v))
            else:
                out = dataclasses.replace(out, **{k: v})
        return out

    return dataclasses.replace(pair, pinion=g(pair.pinion), gear=g(pair.gear))


def assumption_cases(pair) -> dict:
    """label -> (description, pair)."""
    return {
        "tip_round_0.1mm": ("tip-edge round 0.1 mm on both gears (default 0.1 m = 0.3 mm)",
                            _vary(pair, tip_round_radius_m=0.1e-3)),
        "tip_round_1.0mm": ("tip-edge round 1.0 mm on both gears", _vary(pair, tip_round_radius_m=1.0e-3)),
        "bore_20mm": ("bore 20 mm on both gears (case: 40 mm, an assumption)", _vary(pair, bore_diameter_m=20e-3)),
        "bore_60mm": ("bore 60 mm on both gears", _vary(pair, bore_diameter_m=60e-3)),
        "E_-10%": ("Young's modulus −10 % on both gears", _vary(pair, E_factor=0.9)),
        "E_+10%": ("Young's modulus +10 % on both gears", _vary(pair, E_factor=1.1)),
        "torque_x0.8": ("torque × 0.8", pair.with_torque(0.8 * pair.torque_Nm)),
        "torque_x1.2": ("torque × 1.2", pair.with_torque(1.2 * pair.torque_Nm)),
    }


def main(argv=None):
    p = C.parser(NAME, __doc__.splitlines()[0])
    args = p.parse_args(argv)
    cfg = QUICK if args.quick else FULL
    out = C.out_dir(args, NAME)
    t0 = time.perf_counter()

    from gearmod.problems.optimise import run_optimisation
    from gearmod.problems.problems import make_problem
    from gearmod.problems.runspec import RunSpec

    from gearmod.scatter import ScatterEvaluator, summary
    from gearmod.sensitivity import sensitivity
    from gearmod.spec import load_case

    pair = load_case(CASE)
    nominal_prob = make_problem(pair, "ppte")
    space = nominal_prob.space

    def vec(params):
        return np.array([params[n] for n in space.names], dtype=float)

    def optimise(case, robust: bool, seed: int, gens: int):
        kw = {"robust_scatter": SPEC, "robust_stat": "q95", "draws": cfg["draws"]} if robust else {}
        return run_optimisation(RunSpec(case=case, objective="ppte", algorithm="de", pop=cfg["pop"],
                                        generations=gens, seed=seed, **kw))

    designs = {}
    for tag, robust in (("nominal", False), ("robust", True)):
        best = None
        for k in range(cfg["seeds"]):
            seed = args.seed + k
            rec = optimise(pair, robust, seed, cfg["generations"])
            b = rec["best"]
            if b is None or b["status"] != 0:
                continue
            if best is None or b["ppte_um"] < best[1]["ppte_um"]:
                best = (seed, b)
            print(f"{tag:8s} seed {seed}: objective {b['ppte_um']:.4f} um ({rec['n_evals']} evals, "
                  f"{rec['seconds']:.1f} s)", flush=True)
        C.check(best is not None, f"no feasible {tag} optimum")
        seed, b = best
        designs[tag] = {"params": b["params"], "seed": seed, "objective_own": b["ppte_um"], "x": vec(b["params"])}

    # own draws (the robust optimisation's) and fresh draws
    from gearmod.problems.robust import make_robust_problem

    own = make_robust_problem(pair, "ppte", scatter=SPEC, stat="q95", draws=cfg["draws"],
                              scatter_seed=designs["robust"]["seed"])
    X = np.vstack([designs[t]["x"] for t in ("nominal", "robust")])
    m_own = own.metrics(X)
    m_nom = nominal_prob.metrics(X)
    ev = ScatterEvaluator(pair, SPEC, cfg["fresh"], args.seed + 1000, model=nominal_prob.model)
    rows, kinds = space.decode(X)
    res = ev.evaluate(np.ascontiguousarray(rows), kinds)
    N = ev.n
    ppte = (res.ppte_m * 1e6).reshape(2, N)
    harm = (res.harmonic_objective_m * 1e6).reshape(2, N)
    flagged = ((res.status != 0) | ~np.isfinite(res.ppte_m)).reshape(2, N)
    C.check(bool(np.all(np.isfinite(ppte[~flagged]))), "a fresh draw gave a non-finite PPTE")
    ok = ~flagged.any(axis=0)  # paired: draws valid for both designs
    rng = np.random.default_rng(args.seed + 2000)
    idx = np.flatnonzero(ok)
    boot = rng.choice(idx, size=(cfg["bootstrap"], len(idx)), replace=True)
    q95b = np.quantile(ppte[:, boot], 0.95, axis=2)  # (2, B)
    diffb = q95b[1] - q95b[0]
    for i, tag in enumerate(("nominal", "robust")):
        d = designs[tag]
        d["nominal_ppte_um"] = float(m_nom["ppte_um"][i])
        d["own_draws"] = {s: float(m_own[f"ppte_um_{s}"][i]) for s in ("mean", "q50", "q95")}
        d["fresh"] = {"ppte": summary(ppte[i][~flagged[i]]), "harmonic": summary(harm[i][~flagged[i]]),
                      "flagged": int(flagged[i].sum())}
        d["q95_ci"] = [float(np.quantile(q95b[i], 0.025)), float(np.quantile(q95b[i], 0.975))]
        C.check(d["q95_ci"][0] <= d["fresh"]["ppte"]["q95"] <= d["q95_ci"][1],
                f"{tag}: the bootstrap interval does not contain its q95")
        d["sensitivity"] = sensitivity(pair, space.to_modifications(d["x"]), model=nominal_prob.model)
        print(f"{tag:8s} nominal {d['nominal_ppte_um']:.3f}  own q95 {d['own_draws']['q95']:.3f}  fresh q95 "
              f"{d['fresh']['ppte']['q95']:.3f} [{d['q95_ci'][0]:.3f}, {d['q95_ci'][1]:.3f}]  fresh mean "
              f"{d['fresh']['ppte']['mean']:.3f}", flush=True)
    est = designs["robust"]["fresh"]["ppte"]["q95"] - designs["nominal"]["fresh"]["ppte"]["q95"]
    diff = {"estimate": float(est), "ci": [float(np.quantile(diffb, 0.025)), float(np.quantile(diffb, 0.975))]}
    print(f"robust - nominal fresh q95: {diff['estimate']:.3f} um, 95 % CI {diff['ci']}", flush=True)
    if not args.quick:
        C.check(diff["estimate"] < 0 and diff["ci"][1] < 0,
                f"the robust optimum's fresh q95 is not lower than the nominal optimum's: {diff}")

    # assumptions
    assumptions = {}
    for label, (desc, pv) in assumption_cases(pair).items():
        pr = make_problem(pv, "ppte")
        vals = pr.metrics(X)["ppte_um"]
        rec = optimise(pv, False, designs["nominal"]["seed"], cfg["reopt_gens"])
        b = rec["best"]
        x_re = vec(b["params"])
        assumptions[label] = {
            "description": desc, "nominal_optimum_ppte_um": float(vals[0]), "robust_optimum_ppte_um": float(vals[1]),
            "reoptimised_ppte_um": b["ppte_um"], "reoptimised_params": b["params"],
            "design_shift": {n: float(x_re[j] - designs["nominal"]["x"][j]) for j, n in enumerate(space.names)},
        }
        print(f"{label:16s} nominal opt {vals[0]:.3f}  robust opt {vals[1]:.3f}  re-optimised {b['ppte_um']:.3f}",
              flush=True)

    plt = C.plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, tag in enumerate(("nominal", "robust")):
        ax.hist(ppte[i][~flagged[i]], bins=40, alpha=0.5, label=f"{tag} optimum (q95 "
                f"{designs[tag]['fresh']['ppte']['q95']:.2f} µm)")
    ax.set_xlabel("PPTE under scatter [µm] (fresh draws)")
    ax.set_ylabel("draws")
    ax.set_title(f"{CASE}: {SPEC}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "s12_fresh.png", dpi=120)

    for d in designs.values():
        d.pop("x")
    doc = {"study": NAME, "mode": "quick" if args.quick else "full", "provenance": provenance(), "case": CASE,
           "spec": SPEC, "settings": {"algorithm": "de", "pop": cfg["pop"], "generations": cfg["generations"],
                                      "seeds": cfg["seeds"], "draws": cfg["draws"], "fresh_draws": cfg["fresh"],
                                      "bootstrap": cfg["bootstrap"], "reoptimisation_generations": cfg["reopt_gens"],
                                      "seed": args.seed, "fresh_seed": args.seed + 1000},
           "seconds": time.perf_counter() - t0, "designs": designs, "difference_q95": diff,
           "assumptions": assumptions, "figures": ["s12_fresh.png"]}
    path = C.write_json(out / f"{NAME}.json", doc)
    print(f"wrote {path} ({doc['seconds']:.1f} s)")


if __name__ == "__main__":
    main()
