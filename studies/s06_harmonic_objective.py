"""Study 6: the method's GA on the harmonic objective, and what it does to the dynamic response.

Question: when the method's GA minimises the mean amplitude of STE harmonics 1..7 (docs/theory.md#objectives)
instead of the PPTE on ``tractor28x43``, how much harmonic content does it remove, which
harmonics, and do the superharmonic resonances Ω = 1/i of the dynamic response (which the i-th
STE/stiffness harmonic drives, docs/theory.md#dynamics) come down with it?

Method: the method's GA (binary Gray code, 68 bits, population 50, roulette on windowed
fitness, single-point crossover 0.6, bit-flip 0.033/bit, 50 generations = 2 500 evaluations) at
the method's M = 15 samples per mesh cycle (``evaluation = "sampled"``), ``--seeds`` seeds
(10 in full mode); the best seed's design is the harmonic design. For contrast the same GA on
the PPTE (same seeds). Every design is re-evaluated with the converged evaluation (``*_converged``
keys) — the GA only saw the sampled values. The dynamic check: the 1-DOF model with backlash
(ζ = 0.01, σ = 1e8 1/m) built from k(t) at 20 samples per mesh cycle expanded to 7 harmonics
(the method's stiffness sampling for dynamics), swept up and down over 500–22000 rpm on a
uniform rpm grid refined around each Ω = 1/i, i = 1..7 (the superharmonic resonances are
only ~2ζ/i wide); the STE harmonic content is drawn beside, with the Ω = 1/i markers.

Superharmonic peak i = the largest semi-amplitude of x/b over both sweeps within ±4 % of
Ω = 1/i (Ω = ω_m/ω_n with each design's own ω_n), beside the first-order (linear, no contact
loss) prediction T̄ k̄_i / (2ζ) of the response at harmonic i when iΩ = 1 (docs/theory.md#dynamics).

JSON keys (``s06_harmonic_objective.json``)
-------------------------------------------
``study``, ``mode``, ``case``, ``seeds``, ``samples_per_cycle`` (15), ``ga_settings``, ``seconds``,
``provenance`` {commit, dirty, source},
``runs`` {"harmonics": [{seed, n_evals, seconds, harmonic_objective_um, ppte_um}], "ppte": [...]},
``designs`` {label: {``params`` (deg, µm), ``source``, ``harmonic_objective_um``, ``ppte_um``,
``ste_harmonics_um`` (1..7, M = 15), ``harmonic_objective_um_converged``, ``ppte_um_converged``,
``ste_harmonics_um_converged``, ``dynamics`` {omega_n_rad_per_s, static_load_ratio, k_bar (1..7),
ste_harmonics_um_20 (what the plot shows), max_semi_amplitude, Omega_at_max, rpm_at_max,
max_contact_loss_fraction, max_dynamic_factor, superharmonic_peaks [{i, Omega, rpm, semi_amplitude,
linear_prediction}],
n_points, n_failed}}}, ``rpm_range``, ``improvement`` {harmonic objective ratios sampled/converged,
``max_semi_amplitude_ratio``, ``superharmonic_peak_ratio`` and ``linear_prediction_ratio`` {i: harmonic
design / original}}. The study checks its answer: the primary resonance peak falls with the first
harmonic (ratio < 0.2) and follows the linear prediction's ratio within a factor 2, and the median
superharmonic peak ratio is below 0.75.
Figures: ``s06_dynamics.png`` (amplitude–frequency, STE harmonics beside, Ω = 1/i markers),
``s06_harmonics.png`` (STE harmonics at M = 15 and converged; superharmonic peaks vs k̄_i),
``s06_ste.png`` (STE over one mesh cycle, converged), ``s06_convergence.png`` (GA best-so-far).

Run: ``python studies/s06_harmonic_objective.py [--quick] [--seeds N] [--out DIR]``
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import _common as C  # noqa: E402

NAME = "s06_harmonic_objective"
CASE = "tractor28x43"
RPM = (500.0, 22000.0)
N_SUPER = 7
WINDOW = 0.04


def provenance() -> dict:
    """Which code produced the numbers: {commit, dirty (uncommitted package paths), source}.

    The studies normally run on the shared working tree, where a number is reproducible from
    ``commit`` only when ``dirty`` is empty. A clean snapshot (``git archive <commit>``, kernel
    built in place) carries its commit in a ``SNAPSHOT_COMMIT`` file at its root.
    """
    import subprocess

    root = C.ROOT.parent
    snap = root / "SNAPSHOT_COMMIT"
    if snap.exists():
        return {"commit": snap.read_text().strip(), "dirty": [], "source": f"clean snapshot at {root}"}

    def git(*a):
        try:
            return subprocess.run(["git", *a], cwd=root, capture_output=True, text=True, timeout=10).stdout
        except (OSError, subprocess.SubprocessError):
            return ""

    dirty = [ln[3:] for ln in git("status", "--porcelain", "--", "gearmod", "problems", "cython_ext").splitlines()
             if ln[:2] != "??" and ln.strip()]
    return {"commit": git("rev-parse", "HEAD").strip() or None, "dirty": dirty, "source": f"working tree {root}"}


def dynamic_grid(model, n_uniform: int, n_refine: int, rpm=RPM) -> np.ndarray:
    """Ω grid of one design: uniform in rpm plus n_refine points within ±4 % of each Ω = 1/i."""
    om = list(model.omega_from_rpm(np.linspace(rpm[0], rpm[1], n_uniform)))
    lo, hi = float(model.omega_from_rpm(rpm[0])), float(model.omega_from_rpm(rpm[1]))
    if n_refine > 0:
        for i in range(1, N_SUPER + 1):
            c = 1.0 / i
            om += [w for w in np.linspace(c * (1 - WINDOW), c * (1 + WINDOW), n_refine) if lo <= w <= hi]
    return np.unique(np.round(np.asarray(om), 12))


def dynamics_of(pair, designs, *, quick: bool, out_png: Path, title: str, rpm=RPM, parallel=None):
    """Amplitude–frequency curves of several designs; returns (per-design summaries, models, sweeps).

    designs: list of (label, Modifications | None). k(t) from 20 samples, 7 harmonics, ζ = 0.01.
    Quick mode: 10 uniform points, 2 per superharmonic window, upward sweep only, in-process.
    """
    from gearmod.dynamics import DynamicModel, SweepSettings, run_sweeps
    from gearmod.dynamics.inputs import dynamic_inputs
    from gearmod.dynamics.plots import plot_amplitude_frequency

    models = []
    for label, mods in designs:
        inp = dynamic_inputs(pair, mods, n_harmonics=N_SUPER, samples=20, label=label)
        models.append(DynamicModel(inp, zeta=0.01, sigma_per_m=1e8))
    n_u, n_r = (10, 2) if quick else (110, 9)
    grids = [dynamic_grid(m, n_u, n_r, rpm) for m in models]
    directions = ("up",) if quick else ("up", "down")
    settings = SweepSettings(max_periods=300) if quick else SweepSettings()
    par = (not quick) if parallel is None else parallel
    res = run_sweeps(models, grids, directions, settings=settings, parallel=par, progress=False,
                     max_workers=2)
    sweeps = [res[k * len(directions):(k + 1) * len(directions)] for k in range(len(models))]
    plot_amplitude_frequency(out_png, models, sweeps, x_axis="rpm", n_superharmonics=N_SUPER, title=title)
    out = {}
    for m, sw in zip(models, sweeps, strict=True):
        pts = [p for s in sw for p in s.points]
        ok = [p for p in pts if p.success and np.isfinite(p.semi_amplitude)]
        best = max(ok, key=lambda p: p.semi_amplitude)
        peaks = []
        for i in range(1, N_SUPER + 1):
            win = [p for p in ok if abs(p.omega * i - 1.0) <= WINDOW * (1 + 1e-9)]
            if win:
                q = max(win, key=lambda p: p.semi_amplitude)
                # first-order perturbation (docs/theory.md#dynamics): harmonic i at iΩ = 1 has amplitude T̄ k̄_i / (2ζ)
                lin = m.static_load_ratio * abs(m.k_bar[i - 1]) / (2.0 * m.zeta)
                peaks.append({"i": i, "Omega": q.omega, "rpm": q.rpm, "semi_amplitude": q.semi_amplitude,
                              "linear_prediction": float(lin)})
        out[m.label] = {
            "omega_n_rad_per_s": m.omega_n_rad_per_s,
            "static_load_ratio": m.static_load_ratio,
            "k_bar": m.k_bar.tolist(),
            "ste_harmonics_um_20": (np.asarray(m.inputs.ste_harmonics_m) * 1e6).tolist(),
            "max_semi_amplitude": best.semi_amplitude,
            "Omega_at_max": best.omega,
            "rpm_at_max": best.rpm,
            "max_contact_loss_fraction": max(p.contact_loss_fraction for p in ok),
            "max_backside_fraction": max(p.backside_fraction for p in ok),
            "max_dynamic_factor": max(p.dynamic_factor for p in ok),
            "superharmonic_peaks": peaks,
            "n_points": len(pts),
            "n_failed": len(pts) - len(ok),
            "Omega_range": [float(min(g.min() for g in grids)), float(max(g.max() for g in grids))],
        }
    return out, models, sweeps


def evaluate_design(problems: dict, x) -> dict:
    """Sampled (M = 15) and converged PPTE, harmonic objective and STE harmonics of one design."""
    x = np.atleast_2d(x)
    d = {}
    for tag, prob in problems.items():
        rows, kinds = prob.space.decode(x)
        r = prob.model.evaluate_rows(np.ascontiguousarray(rows), kinds, torque_Nm=None)
        suf = "" if tag == "sampled" else "_converged"
        d["ppte_um" + suf] = float(r.ppte_m[0] * 1e6)
        d["harmonic_objective_um" + suf] = float(r.harmonic_objective_m[0] * 1e6)
        d["ste_harmonics_um" + suf] = (np.asarray(r.ste_harmonics_m[0]) * 1e6).tolist()
        d["status" + suf] = int(r.status[0])
    return d


def main(argv=None):
    p = C.parser(NAME, __doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=None, help="GA seeds (quick 1, full 10)")
    args = p.parse_args(argv)
    out = C.out_dir(args, NAME)
    t_start = time.perf_counter()
    n_seeds = args.seeds or (1 if args.quick else 10)
    seeds = [args.seed + k for k in range(n_seeds)]
    gens = 6 if args.quick else 50

    from gearmod.problems.problems import make_problem
    from gearmod.problems.runner import RunSpec, run_optimisation

    from gearmod.spec import load_case

    pair = load_case(CASE)
    probs = {"sampled": make_problem(pair, "harmonics", samples=15),
             "converged": make_problem(pair, "harmonics", samples=None)}
    space = probs["sampled"].space

    runs = {"harmonics": [], "ppte": []}
    best = {}
    for obj in runs:
        for s in seeds:
            rec = run_optimisation(RunSpec(case=CASE, objective=obj, algorithm="ga", samples=15, seed=s,
                                           generations=gens))
            b = rec["best"]
            runs[obj].append({"seed": s, "n_evals": rec["n_evals"], "seconds": rec["seconds"],
                              "harmonic_objective_um": b["harmonic_objective_um"], "ppte_um": b["ppte_um"],
                              "history": rec["history"]})
            key = "harmonic_objective_um" if obj == "harmonics" else "ppte_um"
            if obj not in best or b[key] < best[obj][0]:
                best[obj] = (b[key], s, np.array([b["params"][n] for n in space.names]))
        print(f"GA {obj}: best {best[obj][0]:.4f} µm (seed {best[obj][1]}), "
              f"{[round(r['harmonic_objective_um' if obj == 'harmonics' else 'ppte_um'], 4) for r in runs[obj]]}",
              flush=True)

    xs = {"original": space.baseline_x(),
          "GA harmonic": best["harmonics"][2],
          "GA PPTE": best["ppte"][2]}
    sources = {"original": "the case's own design (tractor28x43.toml)",
               "GA harmonic": f"method GA on the harmonic objective, best of seeds {seeds} "
                              f"(seed {best['harmonics'][1]})",
               "GA PPTE": f"method GA on PPTE, best of seeds {seeds} (seed {best['ppte'][1]})"}
    designs = {}
    for label, x in xs.items():
        designs[label] = {"params": space.params(x), "source": sources[label], **evaluate_design(probs, x)}
        d = designs[label]
        print(f"{label:12s} harmonic {d['harmonic_objective_um']:.4f} (conv {d['harmonic_objective_um_converged']:.4f})"
              f"  PPTE {d['ppte_um']:.4f} (conv {d['ppte_um_converged']:.4f})", flush=True)

    mods = [(label, space.to_modifications(x, label)) for label, x in xs.items()]
    dyn, models, sweeps = dynamics_of(pair, mods, quick=args.quick, out_png=out / "s06_dynamics.png",
                                      title=f"{CASE}: original vs GA designs (ζ = 0.01, 7 harmonics of k(t))")
    for label in designs:
        designs[label]["dynamics"] = dyn[label]
        d = dyn[label]
        print(f"{label:12s} max semi-amp {d['max_semi_amplitude']:.3f} at Ω {d['Omega_at_max']:.3f} "
              f"({d['rpm_at_max']:.0f} rpm); peaks " +
              " ".join(f"1/{q['i']}:{q['semi_amplitude']:.3f}" for q in d["superharmonic_peaks"]), flush=True)

    # ---- figures
    plt = C.plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    w = 0.27
    idx = np.arange(1, N_SUPER + 1)
    for k, (label, d) in enumerate(designs.items()):
        ax1.bar(idx + (k - 1) * w, d["ste_harmonics_um"], w, color=f"C{k}", label=f"{label} (M = 15)")
        ax1.plot(idx + (k - 1) * w, d["ste_harmonics_um_converged"], "k_", ms=9,
                 label="converged" if k == 0 else None)
        pk = d["dynamics"]["superharmonic_peaks"]
        ax2.semilogy([q["i"] for q in pk], [q["semi_amplitude"] for q in pk], "o-", color=f"C{k}",
                     label=f"{label}: peak near Ω = 1/i")
        ax2.semilogy(idx, np.abs(d["dynamics"]["k_bar"]) * 10, "x:", color=f"C{k}",
                     label=f"{label}: 10·|k̄_i|")
    ax1.set_xlabel("STE harmonic i")
    ax1.set_ylabel("amplitude [µm]")
    ax1.set_xticks(idx)
    ax1.legend(fontsize=7)
    ax1.grid(True, axis="y", alpha=0.3)
    ax1.set_title("STE harmonics: bars M = 15 (what the GA sees), ticks converged", fontsize=9)
    ax2.set_xlabel("i")
    ax2.set_ylabel("semi-amplitude of x/b  /  10·|k_i|/k0")
    ax2.set_xticks(idx)
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=6)
    ax2.set_title("superharmonic resonance peaks vs stiffness harmonics", fontsize=9)
    fig.tight_layout()
    fig.savefig(out / "s06_harmonics.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 4))
    cm = probs["converged"].model
    for k, (label, x) in enumerate(xs.items()):
        an = cm.analyze(space.to_modifications(x, label), None, n_positions=256)
        ph = np.arange(len(an.ste_m)) / len(an.ste_m)
        ax.plot(ph, an.ste_m * 1e6, color=f"C{k}", label=label)
        sm = probs["sampled"].model.analyze(space.to_modifications(x, label), None)
        ax.plot(np.arange(15) / 15, sm.ste_m * 1e6, "o", color=f"C{k}", ms=4, mfc="none")
    ax.set_xlabel("mesh position [base pitches] (phase 0: a pair at the SAP)")
    ax.set_ylabel("loaded STE [µm]")
    ax.set_title(f"{CASE}: STE over one mesh cycle (lines 256 positions, circles the 15 samples)", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "s06_ste.png", dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    for r in runs["harmonics"]:
        ax.plot(r["history"]["n_evals"], r["history"]["best"], color="C1", alpha=0.6, lw=0.8)
    ax.axhline(designs["original"]["harmonic_objective_um"], color="k", ls=":", label="original")
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best harmonic objective [µm] (M = 15)")
    ax.set_title(f"method GA, {len(seeds)} seeds", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "s06_convergence.png", dpi=120)
    plt.close(fig)

    # ---- numbers and checks
    o, h = designs["original"], designs["GA harmonic"]
    peak_ratio, linear_ratio = {}, {}
    po = {q["i"]: q for q in o["dynamics"]["superharmonic_peaks"]}
    for q in h["dynamics"]["superharmonic_peaks"]:
        if q["i"] in po:
            peak_ratio[str(q["i"])] = q["semi_amplitude"] / po[q["i"]]["semi_amplitude"]
            linear_ratio[str(q["i"])] = q["linear_prediction"] / po[q["i"]]["linear_prediction"]
    doc = {
        "study": NAME, "mode": "quick" if args.quick else "full", "case": CASE, "seeds": seeds,
        "samples_per_cycle": 15, "evaluation": "sampled (M = 15); *_converged keys: converged",
        "ga_settings": {"algorithm": "ga (method)", "encoding": "binary Gray, 68 bits", "pop": 50,
                        "generations": gens, "p_crossover": 0.6, "p_mutation_per_bit": 0.033},
        "dynamics_settings": {"zeta": 0.01, "sigma_per_m": 1e8, "stiffness_samples": 20,
                              "n_harmonics": N_SUPER, "directions": ["up"] if args.quick else ["up", "down"],
                              "superharmonic_window": WINDOW},
        "rpm_range": list(RPM), "runs": runs, "designs": designs,
        "improvement": {
            "harmonic_ratio_sampled": h["harmonic_objective_um"] / o["harmonic_objective_um"],
            "harmonic_ratio_converged": h["harmonic_objective_um_converged"] / o["harmonic_objective_um_converged"],
            "max_semi_amplitude_ratio": h["dynamics"]["max_semi_amplitude"] / o["dynamics"]["max_semi_amplitude"],
            "superharmonic_peak_ratio": peak_ratio,
            "linear_prediction_ratio": linear_ratio,
        },
    }
    C.check(h["harmonic_objective_um"] < o["harmonic_objective_um"],
            "the harmonic design beats the original on the harmonic objective (M = 15)")
    C.check(designs["GA PPTE"]["ppte_um"] < o["ppte_um"], "the PPTE design beats the original on PPTE (M = 15)")
    # the study's question: do the resonances come down with the harmonic content, as the
    # first-order prediction T̄ k̄_i/(2ζ) says? (quick mode: primary peak ratio 0.030 against the
    # linear prediction's 0.024; median peak ratio over i = 1..7 0.46)
    C.check("1" in peak_ratio, "the primary resonance window Ω = 1 was sampled for both designs")
    if "1" in peak_ratio:
        C.check(peak_ratio["1"] < 0.2, f"primary resonance peak ratio {peak_ratio['1']:.3f}: not removed with "
                                       "the first harmonic")
        # the harmonic design's own primary peak against its first-order prediction (full mode at f4e914c:
        # 0.059 / 0.053 b = 1.11). Not the ratio of ratios to the original: the original loses contact
        # on the downward sweep of the full mode (its primary peak 0.32 x its prediction), which the
        # prediction does not model, so that ratio measures the original's contact loss, not the theory.
        hq = next(q for q in h["dynamics"]["superharmonic_peaks"] if q["i"] == 1)
        rr = hq["semi_amplitude"] / hq["linear_prediction"]
        # factor 2: the prediction has no contact loss and no coupling between harmonics
        C.check(0.5 < rr < 2.0, f"harmonic design: primary peak / its linear prediction = {rr:.2f}: not within "
                                "a factor 2")
    C.check(float(np.median(list(peak_ratio.values()))) < 0.75,
            f"median superharmonic peak ratio {np.median(list(peak_ratio.values())):.2f}: the resonances do not "
            "come down with the harmonic content")
    for label, d in designs.items():
        C.check(d["status"] == 0 and d["status_converged"] == 0, f"{label}: kernel status 0")
        C.check(d["dynamics"]["n_failed"] == 0, f"{label}: every dynamic point integrated")
        C.check(len(d["dynamics"]["superharmonic_peaks"]) >= (2 if args.quick else N_SUPER),
                f"{label}: superharmonic windows sampled")
    doc["provenance"] = provenance()
    doc["seconds"] = time.perf_counter() - t_start
    path = C.write_json(out / f"{NAME}.json", doc)
    print(f"wrote {path} ({doc['seconds']:.1f} s)")
    return doc


if __name__ == "__main__":
    main()
