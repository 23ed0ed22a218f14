"""Study 9 — sampling sensitivity of the PPTE on tractor28x43 (issue 7 item 9, docs/theory.md#loaded-contact).

Question: the method evaluates the STE at M = 15 equally spaced positions per mesh cycle. How far is
that from the converged PPTE (contact entry/exit kinks resolved) for the same designs, and does an
optimiser that minimises the 15-sample PPTE exploit the sampling grid — i.e. put the narrow STE peaks
between the samples — so that its optimum looks much worse when evaluated densely?

What it computes (PPTE objective, method's 8 variables, linear reliefs, nominal torque):

1. random designs (full 2000, quick 100; uniform in the bounds, seeded): PPTE at 15 samples vs
   converged — the ratio's distribution, how often 15 samples under-estimate;
2. optimised designs, each with its own evaluation: the sweep and the method's GA (full 5 seeds, quick
   1 seed of 20 generations) at M = 15 and converged; every design evaluated both ways (and at M = 20);
   the "sampling gap" (converged − M15) of the M15 optima against the gaps of the random designs;
3. grid-offset sensitivity: the 15-sample PPTE of each named design when the 15 sample positions are
   shifted by j/16 of the sample spacing (j = 0..15; from a dense 240-position evaluation whose every
   16th position is the method's grid — checked to reproduce the kernel's M = 15 result);
4. figures: STE over a mesh cycle of the M15 sweep optimum and the converged one, dense curves with
   the 15 samples marked; PPTE at 15 samples vs converged (random cloud + optima); PPTE vs offset.

Run: ``python studies/s09_sampling_sensitivity.py [--quick] [--seed S] [--out DIR]``

JSON ``s09_sampling_sensitivity.json`` keys:
  case, mode, seed, n_random,
  random {ratio_15_over_converged: {min, q05, median, q95, max}, fraction_underestimated,
  max_excess_um (largest M15 − converged, ≈ 0: the samples are a subset of the cycle),
  gap_um: {median, q95, max}} (gap = converged − M15),
  designs: {name: {optimised_with ("converged"|"M=15"|"-"), optimiser, ppte_15_um, ppte_20_um,
  ppte_converged_um, gap_um, gap_percentile_among_random, offset_ppte_15_um (16 values),
  offset_spread_um (max − min over offsets), params}} for original, sweep_conv, sweep_m15,
  ga_conv_s<seed>, ga_m15_s<seed>,
  m15_optimum_converged_rank: how the M=15 optima rank on the converged PPTE against the converged optima,
  median_gap_um / median_converged_ppte_um {m15_optima, converged_optima}: medians over each kind of optimum,
  offset_check_max_error_um (offset-0 subset vs the kernel's M = 15 PPTE), figures, provenance {commit, dirty},
  seconds.
"""

from __future__ import annotations

import time

import numpy as np
from _common import check, out_dir, parser, plt, write_json

NAME = "s09_sampling_sensitivity"
CASE = "tractor28x43"
M = 15
SUB = 16  # offsets per sample spacing


def main(argv=None) -> dict:
    args = parser(NAME, __doc__.splitlines()[0]).parse_args(argv)
    t0 = time.perf_counter()
    out = out_dir(args, NAME)
    rng = np.random.default_rng(args.seed)

    from gearmod.problems import make_problem
    from gearmod.problems.runner import RunSpec, run_optimisation
    from s01_kahraman_stiffness import provenance
    from s03_tractor_sweep import run_sweep

    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.spec import load_case

    pair = load_case(CASE)
    pc = make_problem(pair, "ppte")  # converged
    p15 = make_problem(pair, "ppte", samples=M)
    p20 = make_problem(pair, "ppte", samples=20)

    def ppte(prob, X):
        return np.asarray(prob.metrics(np.atleast_2d(X))["ppte_um"], dtype=float)

    # 1. random designs
    n_rand = 100 if args.quick else 2000
    X = pc.xl + rng.random((n_rand, pc.n_var)) * (pc.xu - pc.xl)
    r15, rc = ppte(p15, X), ppte(pc, X)
    ok = np.isfinite(r15) & np.isfinite(rc) & (rc > 0)
    ratio = r15[ok] / rc[ok]
    gap_r = rc[ok] - r15[ok]

    # 2. optimised designs
    designs = {"original": ("-", "baseline", pc.space.baseline_x())}
    for samples, tag in ((None, "conv"), (M, "m15")):
        prob, res, _, _ = run_sweep(args.quick, samples=samples, pair=pair)
        designs[f"sweep_{tag}"] = ("converged" if samples is None else f"M={M}", "sweep",
                                   np.asarray(res.X, dtype=float).reshape(-1))
    seeds = [args.seed] if args.quick else [args.seed + k for k in range(5)]
    gens = 20 if args.quick else None
    for s in seeds:
        for samples, tag in ((None, "conv"), (M, "m15")):
            rec = run_optimisation(RunSpec(case=CASE, objective="ppte", algorithm="ga", seed=s, samples=samples,
                                           generations=gens))
            x = np.array([rec["best"]["params"][n] for n in pc.space.names])
            designs[f"ga_{tag}_s{s}"] = ("converged" if samples is None else f"M={M}", "ga", x)

    # 3. grid offsets from a dense evaluation (every SUB-th position is the method's grid)
    dense_model = ContactModel(pair, ContactSettings())
    geo = dense_model.geo
    doc_d = {}
    curves = {}
    off_err = 0.0
    for name, (opt_with, optimiser, x) in designs.items():
        mods = pc.to_modifications(x, name)
        an = dense_model.analyze(mods, n_positions=M * SUB)
        ste = an.ste_m.reshape(M, SUB)  # row k, column j: position (k·SUB + j) / (M·SUB)
        offs = (ste.max(axis=0) - ste.min(axis=0)) * 1e6
        e15, e20, ec = float(ppte(p15, x)[0]), float(ppte(p20, x)[0]), float(ppte(pc, x)[0])
        off_err = max(off_err, abs(offs[0] - e15))
        gap = ec - e15
        doc_d[name] = {"optimised_with": opt_with, "optimiser": optimiser, "ppte_15_um": e15, "ppte_20_um": e20,
                       "ppte_converged_um": ec, "gap_um": gap,
                       "gap_percentile_among_random": float(100 * np.mean(gap_r < gap)),
                       "offset_ppte_15_um": offs, "offset_spread_um": float(offs.max() - offs.min()),
                       "params": pc.params(x)}
        curves[name] = (an.mesh.positions_m / geo.base_pitch_m, an.ste_m * 1e6)

    conv_names = [n for n, d in doc_d.items() if d["optimised_with"] == "converged"]
    m15_names = [n for n, d in doc_d.items() if d["optimised_with"] == f"M={M}"]
    allopt = sorted(conv_names + m15_names, key=lambda n: doc_d[n]["ppte_converged_um"])
    rank = {n: allopt.index(n) + 1 for n in m15_names}

    # ---------------------------------------------------------------- figures
    P = plt()
    fig, ax = P.subplots(figsize=(9, 4.6))
    for name, c in (("sweep_m15", "C3"), ("sweep_conv", "C0")):
        ph, y = curves[name]
        d = doc_d[name]
        ax.plot(ph, y, "-", color=c, lw=1.2, label=f"{name}: converged PPTE {d['ppte_converged_um']:.3f} µm")
        ax.plot(ph[::SUB], y[::SUB], "o", color=c, ms=5, label=f"{name}: the 15 samples, PPTE {d['ppte_15_um']:.3f} µm")
    ax.set_xlabel("mesh phase θ/2π [-]")
    ax.set_ylabel("STE [µm]")
    ax.set_title("tractor28x43: sweep optimum found at 15 samples vs with the converged evaluation",
                 loc="left", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    f1 = out / f"{NAME}_ste.png"
    fig.savefig(f1, dpi=130)
    P.close(fig)

    fig, (a1, a2) = P.subplots(1, 2, figsize=(12, 4.8))
    a1.plot(rc[ok], r15[ok], ".", color="0.6", ms=3, label=f"{ok.sum()} random designs")
    lim = [0, float(np.percentile(rc[ok], 99)) * 1.05]
    a1.plot(lim, lim, "k-", lw=0.8, label="M15 = converged")
    for k, (name, d) in enumerate(doc_d.items()):
        a1.plot(d["ppte_converged_um"], d["ppte_15_um"], "s" if d["optimised_with"] == f"M={M}" else "o",
                color=f"C{k % 10}", ms=6, label=name)
    a1.set_xlabel("PPTE converged [µm]")
    a1.set_ylabel(f"PPTE at M = {M} samples [µm]")
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=6)
    a1.set_xlim(lim)
    a1.set_ylim(lim)
    a1.set_title("same designs, two evaluations (squares: optimised at M = 15)", loc="left", fontsize=9)
    for k, (name, d) in enumerate(doc_d.items()):
        a2.plot(np.arange(SUB) / SUB, d["offset_ppte_15_um"], "-s" if d["optimised_with"] == f"M={M}" else "-o",
                ms=3, color=f"C{k % 10}", label=name)
        a2.axhline(d["ppte_converged_um"], color=f"C{k % 10}", ls=":", lw=0.7)
    a2.set_xlabel("offset of the 15-sample grid [fraction of the sample spacing]")
    a2.set_ylabel(f"PPTE at M = {M} [µm] (dotted: converged)")
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=6)
    fig.tight_layout()
    f2 = out / f"{NAME}_scatter_offsets.png"
    fig.savefig(f2, dpi=130)
    P.close(fig)

    def q(a, p):
        return float(np.percentile(a, p))

    gap15 = float(np.median([doc_d[n]["gap_um"] for n in m15_names]))
    gapc = float(np.median([doc_d[n]["gap_um"] for n in conv_names]))
    conv15 = float(np.median([doc_d[n]["ppte_converged_um"] for n in m15_names]))
    convc = float(np.median([doc_d[n]["ppte_converged_um"] for n in conv_names]))

    doc = {
        "case": CASE, "mode": "quick" if args.quick else "full", "seed": args.seed, "n_random": n_rand,
        "random": {"ratio_15_over_converged": {"min": float(ratio.min()), "q05": q(ratio, 5), "median": q(ratio, 50),
                                               "q95": q(ratio, 95), "max": float(ratio.max())},
                   "fraction_underestimated": float(np.mean(ratio < 1 - 1e-9)),
                   "max_excess_um": float(max(0.0, np.max(r15[ok] - rc[ok]))),
                   "gap_um": {"median": q(gap_r, 50), "q95": q(gap_r, 95), "max": float(gap_r.max())}},
        "designs": doc_d, "m15_optimum_converged_rank": rank, "n_optima": len(allopt),
        "median_gap_um": {"m15_optima": gap15, "converged_optima": gapc},
        "median_converged_ppte_um": {"m15_optima": conv15, "converged_optima": convc},
        "offset_check_max_error_um": off_err, "figures": [f1.name, f2.name],
        "provenance": provenance(),
        "seconds": time.perf_counter() - t0,
    }
    write_json(out / f"{NAME}.json", doc)

    # ---------------------------------------------------------------- sanity of what it shows
    check(ok.mean() > 0.9, "most random designs must evaluate")
    check(off_err < 1e-6, f"offset-0 subset of the dense grid must equal the kernel's M = 15 PPTE ({off_err:.2e} µm)")
    # the 15 positions are a subset of the cycle, so their PPTE cannot exceed the true one; the converged
    # evaluation is exact to ~0.01 µm (one known narrow-kink design 0.05 µm, gearmod.contact docstring)
    check(doc["random"]["max_excess_um"] < 0.06,
          f"a 15-sample PPTE exceeds the converged one by {doc['random']['max_excess_um']:.3f} µm")
    # the study's question: does an optimiser of the 15-sample PPTE exploit the sampling grid? Measured
    # (median over the optima of each kind; full: sweep + 5 GA seeds, quick: sweep + 1 seed): the M = 15
    # optima's sampling gap (converged - M15) is 1.7x (full: 0.58 vs 0.35 µm) / 3.3x (quick) that of the
    # converged optima, and their converged PPTE 11 % (full: 2.00 vs 1.80 µm) / 36 % (quick) worse. Bounds:
    # gap ratio > 1.3, converged PPTE of the M15 optima above the converged optima's
    check(gap15 > 1.3 * gapc, f"the M = 15 optima's median sampling gap {gap15:.3f} µm must exceed 1.3 x the "
                              f"converged optima's {gapc:.3f} µm (the optimiser exploits the sampling grid)")
    check(conv15 > convc, f"evaluated converged, the M = 15 optima (median {conv15:.3f} µm) must be worse than the "
                          f"converged optima ({convc:.3f} µm)")
    s15, sc = doc_d["sweep_m15"], doc_d["sweep_conv"]
    check(sc["ppte_converged_um"] <= s15["ppte_converged_um"] + 1e-9,
          "the converged sweep must be at least as good as the M15 sweep on the converged PPTE")
    print(f"{NAME}: random designs M15/converged median {doc['random']['ratio_15_over_converged']['median']:.3f} "
          f"(5 % {doc['random']['ratio_15_over_converged']['q05']:.3f}); "
          + "; ".join(f"{n}: M15 {d['ppte_15_um']:.3f} conv {d['ppte_converged_um']:.3f} "
                      f"(gap pct {d['gap_percentile_among_random']:.0f}, offset spread {d['offset_spread_um']:.3f})"
                      for n, d in doc_d.items())
          + f"; {doc['seconds']:.1f} s")
    return doc


if __name__ == "__main__":
    main()
