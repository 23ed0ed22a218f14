"""``gearmod optimize`` and ``gearmod map``: argument builders and runners (docs/contract.md).

The main CLI (``gearmod/cli.py``) owns the common options (CASE as ``args.case`` — a loaded
GearPair —, ``--json``, ``--plot``, ``--out``, ``--seed``, ``--torque``, ``--torques``,
``--robust``, ``--samples``, ``--stiffness``, ``--design``/``--baseline``/``--unmodified`` as
``args.design``: a Modifications or None for the baseline) and calls:

- :func:`add_optimize_arguments` / :func:`run_optimize` -> the ``optimize --json`` document;
- :func:`add_map_arguments` / :func:`run_map` -> the ``map --json`` document;
- :func:`format_optimize` / :func:`format_map` for the human-readable output.

Every bad option value raises ``GearmodInputError(<option>, <reason>)`` before anything is
written. Without ``--out`` a run writes its files (record, CSVs, DESIGN file) to
``./gearmod-out/<case>-<objective>-<algorithm>-s<seed>/``; the DESIGN file path is the record's
``design_file`` (readable by ``analyze``/``dynamics --design``). ``--plot FILE.png`` draws the
convergence curve (one objective) or the Pareto front (``both``) of ``optimize``, and the
contour map with its best point (or, with ``--x torque``, the Harris map: PPTE against load for
a family of reliefs) of ``map``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .. import objectives as registry
from ..cli_args import (  # noqa: F401 - the argument builders are re-exported (defined without NumPy)
    RELIEF_SCALE,
    add_map_arguments,
    add_optimize_arguments,
    add_robust_arguments,
    parse_range,
    torques_of,
    with_misalignment,
)
from ..errors import GearmodInputError
from ..spec import GearPair, Modifications
from ..units import m_to_um
from .distributed import run_many
from .optimise import resume_run, run_optimisation
from .problems import make_problem
from .runspec import RunSpec

MAP_OBJECTIVES = registry.names()  # every registered objective; "both" is not a map
MAP_VALUE_KEYS = {o.name: o.key for o in registry.objectives()}


# --------------------------------------------------------------------------- shared parsing
def _opt(args, name, default=None):
    return getattr(args, name, default)


def _pair(args) -> GearPair:
    pair = _opt(args, "case")
    if not isinstance(pair, GearPair):
        from ..spec import load_case

        pair = load_case(pair)
    return with_misalignment(pair, args)


def _samples(args):
    s = _opt(args, "samples")
    return None if s is None else int(s)


def _check_held(space, design) -> None:
    """Refuse a ``--design`` whose parts the design space holds at other values (DesignSpace.held_changes): the
    run or map would silently not be of that design (they took the case's values)."""
    changes = space.held_changes(design)
    if changes:
        raise GearmodInputError("--design", f"design {design.label!r}: " + "; ".join(changes) + ". The run would not "
                                "be of this design: give --relief for the relief kind, --variables lead or "
                                "lead-pinion for lead modifications, --variables 10 for the root-relief end rolls, "
                                "or make them (and an end-relief type) the case's own")


def _slices(args, pair, design):
    """``--slices``: None (the model's 10), an integer, or ``auto`` resolved once on the start design (the case's
    baseline unless ``--design``) at the first load (gearmod.slicing.auto_slices); the checks made are kept as
    ``args._slices_auto`` for the run's document."""
    s = _opt(args, "slices")
    if s != "auto":
        return s
    if getattr(args, "_slices_auto", None) is not None:
        return args._slices_auto[-1]["slices"]
    from ..contact import ContactSettings
    from ..slicing import auto_slices, check_resolved_size

    st = ContactSettings(samples=_samples(args), stiffness=_opt(args, "stiffness") or "analytical",
                         face_coupling=_opt(args, "face_coupling") or "independent")
    mods = design if isinstance(design, Modifications) else pair.baseline
    st, tried = auto_slices(pair, mods, (torques_of(args) or (None,))[0], st)
    check_resolved_size(args, st.slices)
    args._slices_auto = tried
    return st.slices


# --------------------------------------------------------------------------- optimize
def spec_from_args(args) -> RunSpec:
    """The RunSpec of parsed ``optimize`` arguments (validated)."""
    pair = _pair(args)
    design = _opt(args, "design")
    start = None
    if isinstance(design, Modifications):
        prob = make_problem(
            pair,
            "ppte",
            variables=_opt(args, "variables", "8"),
            relief=_opt(args, "relief", "linear"),
            model=_NoModel(),
        )
        _check_held(prob.space, design)
        start = tuple(float(v) for v in prob.space.from_modifications(design))
    seed = _opt(args, "seed")
    return RunSpec(
        case=pair,
        objective=_opt(args, "objective", "ppte"),
        algorithm=_opt(args, "algorithm", "ga"),
        encoding=_opt(args, "encoding"),
        variables=str(_opt(args, "variables", "8")),
        relief=_opt(args, "relief", "linear"),
        torques_Nm=torques_of(args),
        robust=_opt(args, "robust") or "mean",
        samples=_samples(args),
        stiffness=_opt(args, "stiffness") or "analytical",
        face_coupling=_opt(args, "face_coupling") or "independent",
        slices=_slices(args, pair, design) if _opt(args, "objective") != "dynamic" else None,
        max_pressure_MPa=_opt(args, "max_pressure"),
        seed=1 if seed is None else int(seed),
        pop=_opt(args, "pop"),
        generations=_opt(args, "generations"),
        evals=_opt(args, "evals"),
        start=start,
        **robust_from_args(args),
    )


def robust_from_args(args) -> dict:
    """RunSpec fields of the robust objective (empty without --robust-scatter)."""
    sc = _opt(args, "robust_scatter")
    rated = {"sigma_h": True} if _opt(args, "sigma_h") else {}
    if sc is None:
        for flag in ("robust_stat", "draws"):
            if _opt(args, flag) is not None and _opt(args, "scatter") is None:
                raise GearmodInputError(f"--{flag.replace('_', '-')}", "applies only with --robust-scatter")
        return rated
    stat = _opt(args, "robust_stat") or "q95"
    return {"robust_scatter": sc, "robust_stat": stat, "draws": _opt(args, "draws"), **rated}


class _NoModel:
    """Placeholder model for building a problem only to use its design space."""

    def evaluate_rows(self, *a, **k):  # pragma: no cover - never called
        raise RuntimeError("no kernel")


def run_optimize(args) -> dict:
    """Run ``gearmod optimize`` and return its JSON document (docs/contract.md keys and more)."""
    resume = _opt(args, "resume")
    progress = not _opt(args, "json", False) and not _opt(args, "no_progress", False)
    model = _opt(args, "_model")
    trust = bool(_opt(args, "trust_checkpoint", False))
    if trust and not resume:
        raise GearmodInputError("--trust-checkpoint", "only applies with --resume")
    if resume:
        from .checkpoint import read_spec_options
        from .identity import check_resume_flags

        out = Path(resume)
        if not out.is_dir():
            raise GearmodInputError("--resume", f"{out} is not a run folder")
        stored, options = read_spec_options(out)
        check_resume_flags(args, stored, options, out)  # a flag that differs from the run's is refused
        if stored.objective == "dynamic":
            from .dynamic import run_dynamic_optimisation

            spec, _ = read_spec_options(out, case=_pair(args))
            rec = run_dynamic_optimisation(spec, options=options or {}, out_dir=out, progress=progress,
                                           dask=_opt(args, "dask"), resume=True, trust=trust)
        else:
            rec = resume_run(resume, progress=progress, model=model, case=_pair(args), trust=trust)
    elif _opt(args, "objective") == "dynamic":
        from .dynamic import run_dynamic_optimisation
        from .dynamic_run import raw_options

        if _opt(args, "max_pressure") is not None or (torques_of(args) or (None,))[1:]:
            raise GearmodInputError("--objective", "dynamic takes one --torque; --torques/--max-pressure do not apply")
        if _opt(args, "slices") is not None:
            raise GearmodInputError("--slices", "applies to the static objectives; --objective dynamic evaluates its "
                                                "contact model at 10 slices")
        spec = spec_from_args(args)
        out = Path(_opt(args, "out") or Path("gearmod-out") / _default_folder(spec, "dynamic"))
        rec = run_dynamic_optimisation(spec, options=raw_options(args), out_dir=out, progress=progress,
                                       dask=_opt(args, "dask"))
    else:
        spec = spec_from_args(args)
        out = Path(_opt(args, "out") or Path("gearmod-out") / _default_folder(spec, spec.objective))
        dask = _opt(args, "dask")
        if dask:
            rec = run_many([spec], address=None if dask == "local" else dask, out_dirs=[out])[0]
            rec["dask"] = "local cluster (2 workers)" if dask == "local" else str(dask)
        else:
            rec = run_optimisation(spec, out_dir=out, progress=progress, model=model)
    if _opt(args, "objective") == "dynamic" and _opt(args, "dask"):
        rec["dask"] = "local cluster" if _opt(args, "dask") == "local" else str(_opt(args, "dask"))
    if getattr(args, "_slices_auto", None) is not None:
        rec["slices_auto"] = args._slices_auto
    plot = _opt(args, "plot") or (out / "optimize.png")  # the run folder always holds its figure
    rec["plot_file"] = str(plot_optimize(rec, plot))
    rec["out_dir"] = str(out)
    _feasibility(rec)
    return rec


def _feasibility(rec: dict) -> None:
    """``infeasible`` and its counted reasons when no design satisfied the constraints (exit status 4).

    The kernel's refusals are the record's ``status_counts``; every other evaluated design of an
    infeasible run violated ``--max-pressure`` (the only other constraint)."""
    rec["infeasible"] = rec.get("best") is None
    reasons = []
    if rec["infeasible"]:
        counts = dict(rec.get("status_counts") or {})
        n = int(rec.get("n_evals") or 0)
        kernel = sum(int(v) for v in counts.values())
        pmax = (rec.get("settings") or {}).get("max_pressure_MPa")
        if pmax is not None and n > kernel:
            b = (rec.get("baseline") or {}).get("max_pressure_MPa")
            reasons.append(f"{n - kernel} of {n} designs exceed --max-pressure {pmax:g} MPa"
                           + ("" if b is None else f" (the baseline's maximum contact pressure is {b:.0f} MPa)"))
        reasons += [f"{v} of {n} designs: {k}" for k, v in sorted(counts.items(), key=lambda kv: -kv[1])]
        if not reasons:
            reasons.append(f"none of {n} evaluated designs is feasible")
    rec["infeasible_reasons"] = reasons
    # a feasible optimum has kernel status 0 (docs/contract.md#outside-the-models-validity)
    rec["outside_validity"] = False
    rec["outside_validity_reasons"] = []


_UNIT_TEXT = {"um": "µm", "deg": "deg", "mm": "mm", "N m": "N m", "-": ""}


def _param_units(rec: dict) -> dict:
    return {b["name"]: b.get("unit", "") for b in (rec.get("settings") or {}).get("bounds", [])}


def _front_index(rec: dict) -> int | None:
    """Index of the front point that became ``best`` (and the design file), or None."""
    best, front = rec.get("best"), rec.get("front")
    if not best or not front:
        return None
    for i, e in enumerate(front):
        if e.get("params") == best.get("params"):
            return i
    return None


def _default_folder(spec, objective: str) -> str:
    """``<case>-<objective>-<algorithm>-s<seed>``, the case name made one safe path component (issue 12)."""
    from ..paths import folder_component

    return folder_component(f"{spec.case_name}-{objective}-{spec.algorithm}-s{spec.seed}")


def format_optimize(rec: dict) -> str:
    """Human-readable summary of an optimize record."""
    m = rec.get("samples_per_cycle")
    where = f" on Dask ({rec['dask']})" if rec.get("dask") else ""
    S = (rec.get("settings") or {}).get("slices", 10)
    lines = [
        f"case {rec['case']}: {rec['algorithm']} ({rec.get('encoding')}) on {rec['objective']}, "
        f"{rec['n_evals']} evaluations in {rec['seconds']:.2f} s{where}, seed {rec['seed']} "
        f"({rec.get('evaluation')}{'' if m is None else f' M={m}'}{'' if S == 10 else f', {S} slices'}"
        f"{' (--slices auto)' if rec.get('slices_auto') else ''})"
    ]

    def row(tag, e):
        if e is None:
            return f"  {tag:9s} (none feasible)"
        p = e.get("ppte_um")
        h = e.get("harmonic_objective_um")
        dyn = e.get("dynamic_peak")
        pr = e.get("max_pressure_MPa")
        hist = rec.get("history")
        own = [hist.get("objective")] if isinstance(hist, dict) else []
        own += list(hist.get("objectives", [])) if isinstance(hist, dict) else []
        extra = "".join(f", {k} {e[k]:.4f}" for k in own
                        if k and k not in ("ppte_um", "harmonic_objective_um") and e.get(k) is not None)
        return (
            f"  {tag:9s} PPTE {'n/a' if p is None else f'{p:.3f} µm'}, harmonic objective "
            f"{'n/a' if h is None else f'{h:.4f} µm'}" + extra + ("" if dyn is None else f", dynamic peak {dyn:.4f}")
            + ("" if pr is None else f", max contact pressure {pr:.0f} MPa")
        )

    lines.append(row("baseline", rec.get("baseline")))
    lines.append(row("optimised", rec.get("best")))
    if rec.get("best"):
        units = _param_units(rec)
        lines.append("  " + ", ".join(f"{k} = {v:.3f} {_UNIT_TEXT.get(units.get(k, ''), units.get(k, ''))}".rstrip()
                                      for k, v in rec["best"]["params"].items()))
    if rec.get("front"):
        i = _front_index(rec)
        pick = "" if i is None else (f"; best_design = front point {i + 1} of {len(rec['front'])} "
                                     f"(the least {rec['history'].get('objectives', ['?'])[0]})")
        lines.append(f"  Pareto front: {len(rec['front'])} design{'' if len(rec['front']) == 1 else 's'}{pick}")
    if rec.get("infeasible"):
        lines.append("NO FEASIBLE DESIGN (exit status 4):")
        lines += [f"  - {r}" for r in rec.get("infeasible_reasons", [])]
    if rec.get("design_file"):
        lines.append(f"  design file: {rec['design_file']}")
    if rec.get("plot_file"):
        lines.append(f"  figure: {rec['plot_file']}")
    if rec.get("out_dir"):
        lines.append(f"  run folder: {rec['out_dir']}")
    return "\n".join(lines)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _axis_label(key: str) -> str:
    """'<description> [<unit>]' of an objective key (the key itself for another one)."""
    if key == "dynamic_peak":
        return "dynamic peak (the --metric over the speed range) [-]"
    try:
        o = registry.by_key(key)
    except KeyError:
        return key
    return f"{o.description} [{o.unit.replace('_per_', '/').replace('um', 'µm')}]"


_PARAM_WORDS = {"tip": "tip relief", "root": "root relief", "start": "start roll angle", "mag": "magnitude",
                "end": "end roll angle", "len": "length", "crown": "crowning"}


def _param_label(name: str, unit) -> str:
    """'pinion tip relief magnitude [µm]' of 'tip_mag_pinion' (the name itself when not of that form)."""
    u = _u(unit)
    parts = name.split("_")
    if name == RELIEF_SCALE:
        return "relief scale s (every relief magnitude × s) [-]"
    if name == "torque":
        return "pinion torque [N m]"
    if len(parts) >= 3 and parts[-1] in ("pinion", "gear") and parts[0] in _PARAM_WORDS:
        words = " ".join(_PARAM_WORDS.get(w, w) for w in parts[:-1])
        return f"{parts[-1]} {words}" + (f" [{u}]" if u else "")
    return name + (f" [{u}]" if u else "")


def plot_optimize(rec: dict, path) -> Path:
    """Convergence curve (one objective) or Pareto front (two) of a run record.

    The front is drawn at its own scale, the chosen best design ringed; the baseline, usually far
    from the front, is shown with the front in an inset (whole picture)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.5), dpi=120)
    if rec.get("front") is not None:
        kx, ky = rec["history"].get("objectives", ["ppte_um", "harmonic_objective_um"])[:2]
        fr = [(e[kx], e[ky]) for e in rec["front"] if e.get(kx) is not None and e.get(ky) is not None]
        b = rec.get("baseline") or {}
        has_b = b.get(kx) is not None and b.get(ky) is not None
        if fr:
            a = np.array(fr)
            ax.plot(a[:, 0], a[:, 1], "o-", ms=4, label=f"Pareto front ({len(a)} designs)")
            i = _front_index(rec)
            if i is not None and i < len(a):
                ax.plot(a[i, 0], a[i, 1], "o", ms=11, mfc="none", mec="r", mew=1.5,
                        label="best_design (least " + _axis_label(kx).split(" [")[0] + ")")
            if has_b:
                ins = ax.inset_axes([0.58, 0.55, 0.4, 0.42])
                ins.plot(a[:, 0], a[:, 1], "o-", ms=2, lw=0.8)
                ins.plot(b[kx], b[ky], "ks", ms=5)
                ins.annotate("baseline", (b[kx], b[ky]), textcoords="offset points", xytext=(-4, -10),
                             ha="right", fontsize=7)
                ins.set_title("with the baseline", fontsize=7)
                ins.tick_params(labelsize=6)
                ax.plot([], [], "ks", label=f"baseline ({b[kx]:.3g}, {b[ky]:.3g}; inset)")
        elif has_b:
            ax.plot(b[kx], b[ky], "ks", label="baseline")
        ax.set_xlabel(_axis_label(kx))
        ax.set_ylabel(_axis_label(ky))
        ax.legend(fontsize=7, loc="lower left")
    else:
        h = rec["history"]
        if isinstance(h, list):  # the dynamic objective's history: one {n_evals, best} per generation
            h = {"n_evals": [e.get("n_evals") for e in h], "best": [e.get("best") for e in h],
                 "objective": "dynamic_peak"}
        y = [np.nan if v is None else v for v in h["best"]]
        ax.step(h["n_evals"], y, where="post", label=f"{rec['algorithm']}: best so far")
        b = rec.get("baseline") or {}
        key = h.get("objective", "ppte_um")
        if b.get(key) is not None:
            unit = _axis_label(key).rsplit("[", 1)[-1].rstrip("]") if "[" in _axis_label(key) else ""
            ax.axhline(b[key], color="k", ls="--", lw=0.8, label=f"baseline {b[key]:.4g} {unit}".rstrip())
        ax.set_xlabel("evaluations [-]")
        ax.set_ylabel(_axis_label(key))
        ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax.set_title(
        f"{rec['case']}: {rec['algorithm']} on {rec['objective']} ({rec.get('evaluation')})", fontsize=9
    )
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p)
    plt.close(fig)
    return p


def _counterpart(name: str) -> str:
    if name.endswith("_pinion"):
        return name[: -len("_pinion")] + "_gear"
    if name.endswith("_gear"):
        return name[: -len("_gear")] + "_pinion"
    return RELIEF_SCALE


def run_map(args) -> dict:
    """Run ``gearmod map`` and return its JSON document (``x``, ``y``, ``x_values``, ``y_values``,
    ``objective``, ``values_um`` (rows follow y), ``best``, plus evaluation settings)."""
    pair = _pair(args)
    objective = _opt(args, "objective", "ppte") or "ppte"
    if objective not in MAP_OBJECTIVES:
        raise GearmodInputError(
            "--objective", f"map objective must be one of {', '.join(MAP_OBJECTIVES)}, got {objective!r}"
        )
    n = _opt(args, "grid", 21)
    if isinstance(n, bool) or not isinstance(n, int) or n < 2 or n > 401:
        raise GearmodInputError("--grid", f"must be an integer in 2..401, got {n!r}")
    xname = _opt(args, "x", "tip_mag_pinion")
    yname = _opt(args, "y") or (RELIEF_SCALE if xname == "torque" else _counterpart(xname))
    torques = torques_of(args)
    kw = {
        "variables": str(_opt(args, "variables", "8")),
        "relief": _opt(args, "relief", "linear"),
        "robust": _opt(args, "robust") or "mean",
        "samples": _samples(args),
        "stiffness": _opt(args, "stiffness") or "analytical",
        "face_coupling": _opt(args, "face_coupling") or "independent",
        "slices": _slices(args, pair, _opt(args, "design")),
        "model": _opt(args, "_model"),
    }
    if yname == "torque":
        raise GearmodInputError("--y", "torque goes on the x axis (--x torque) of a Harris map")
    design = _opt(args, "design")
    key = MAP_VALUE_KEYS[objective]
    new_problem = _map_factory(args)  # make_problem, or the robust problem under --scatter
    clipped = None  # a Harris family's relief_scale beyond the bounds (_family_clipped)
    if xname == "torque":
        given = getattr(args, "_given", None)  # the CLI's written flags (a parser default is not a choice)
        if ("robust" in given) if given is not None else _opt(args, "robust") not in (None, "mean"):
            raise GearmodInputError("--robust", "does not apply to a Harris map (--x torque): its loads are the x "
                                                "axis, nothing is aggregated over them")
        if torques and len(torques) > 1 and not all(b > a for a, b in zip(torques, torques[1:], strict=False)):
            raise GearmodInputError("--torques", f"a Harris map's loads are its x axis: give them increasing and "
                                                 f"distinct, got {','.join(f'{t:g}' for t in torques)}")
        T0 = float(torques[0]) if torques and len(torques) == 1 else pair.torque_Nm  # --torque X: around X
        xv = (
            np.asarray(torques, dtype=float)
            if torques and len(torques) > 1
            else np.linspace(0.1, 2.0, n) * T0
        )
        prob = new_problem(pair, objective, torques_Nm=None, **kw)
        if design is not None:
            _check_held(prob.space, design)
        base = prob.space.baseline_x() if design is None else prob.space.from_modifications(design)
        yv, X = _family(prob, base, yname, n)
        clipped = _family_clipped(prob, base, yname, yv)
        vals = np.empty((len(yv), len(xv)))
        codes = []
        for j, T in enumerate(xv):
            prob_t = new_problem(pair, objective, torques_Nm=(float(T),), **kw)
            m = prob_t.metrics(X)
            vals[:, j] = np.where(m["status"] == 0, m[key], np.nan)
            codes.append(np.asarray(m["status"]))
        codes = np.concatenate(codes)
        x_unit = "N m"
        y_unit = "-" if yname == RELIEF_SCALE else prob.space.units[prob.space.index(yname)]
    else:
        prob = new_problem(pair, objective, torques_Nm=torques, **kw)
        if design is not None:
            _check_held(prob.space, design)
        base = prob.space.baseline_x() if design is None else prob.space.from_modifications(design)
        if xname not in prob.space.names and "x" not in getattr(args, "_given", {"x"}):  # the default --x
            raise GearmodInputError("--x", f"missing: the default {xname} is not a parameter of --variables "
                                           f"{prob.space.key}; give --x (one of {', '.join(prob.space.names)})")
        ix, iy = prob.space.index(xname, "--x"), prob.space.index(yname, "--y") if yname != RELIEF_SCALE else None
        if iy is None:
            if not _opt(args, "y"):  # the default y: --x has no pinion/gear counterpart
                raise GearmodInputError("--y", f"missing: --x {xname} has no pinion/gear counterpart to pair it with; "
                                               "give --y (a design parameter)")
            raise GearmodInputError("--y", f"'{RELIEF_SCALE}' is for a Harris map (--x torque)")
        if ix == iy:
            raise GearmodInputError("--y", "x and y must be different parameters")
        xv = np.linspace(prob.xl[ix], prob.xu[ix], n)
        yv = np.linspace(prob.xl[iy], prob.xu[iy], n)
        A, B = np.meshgrid(xv, yv)
        X = np.repeat(base[None, :], A.size, axis=0)
        X[:, ix], X[:, iy] = A.ravel(), B.ravel()
        m = prob.metrics(X)
        vals = np.where(m["status"] == 0, m[key], np.nan).reshape(n, n)
        codes = np.asarray(m["status"])
        x_unit = prob.space.units[ix]
        y_unit = prob.space.units[iy]
    finite = np.isfinite(vals)
    best = None
    if np.any(finite):
        i, j = np.unravel_index(np.nanargmin(np.where(finite, vals, np.inf)), vals.shape)
        best = {"x": float(xv[j]), "y": float(yv[i]), "value_um": float(vals[i, j])}
        if xname != "torque":
            best["params"] = prob.params(X[i * len(xv) + j])
    doc = {
        "case": pair.name,
        "x": xname,
        "y": yname,
        "x_values": [float(v) for v in xv],
        "y_values": [float(v) for v in yv],
        "objective": objective,
        "value_key": key,
        "values_um": [[None if not math.isfinite(v) else float(v) for v in r] for r in vals],
        "best": best,
        "x_unit": x_unit,
        "y_unit": y_unit,
        "value_unit": registry.by_key(key).unit,
        "evaluation": prob.evaluation,
        "samples_per_cycle": prob.samples,
        "face_coupling": getattr(prob, "face_coupling", "independent"),
        "slices": prob.settings()["slices"],
        "harris": xname == "torque",
        "base_params": prob.params(base),
        "base_label": "baseline" if design is None else getattr(design, "label", "design"),
        "nominal_torque_Nm": float(T0 if xname == "torque" else pair.torque_Nm),
        # the loads each point of a design map is evaluated at (its robust statistic over several: "robust")
        "torques_Nm": None if xname == "torque" else [float(pair.torque_Nm if t is None else t)
                                                      for t in prob.torques_Nm],
        "robust": None if xname == "torque" or len(prob.torques_Nm) < 2 else prob.robust,
        "misalignment_um": m_to_um(float(pair.misalignment_m)),
        "excluded_points": _excluded(codes),
    }
    if getattr(args, "_slices_auto", None) is not None:
        doc["slices_auto"] = args._slices_auto
    doc["map_warnings"] = _flat_axes(vals, xname, yname) + ([clipped] if clipped else [])
    doc["infeasible"] = best is None
    doc["infeasible_reasons"] = [f"{c} of {codes.size} points: {r}" for r, c in doc["excluded_points"].items()]
    doc["outside_validity"] = False  # excluded points are left out (null), never reported as values
    doc["outside_validity_reasons"] = []
    if hasattr(prob, "stat"):  # --scatter: the values are a statistic over the draws
        doc["scatter"] = {k: prob.settings()[k] for k in ("robust_scatter", "robust_stat", "draws", "scatter_seed",
                                                          "scatter_variants")}
    plot = _opt(args, "plot")
    if plot:
        doc["plot_file"] = str(plot_map(doc, plot))
    return doc


def _flat_axes(vals: np.ndarray, xname: str, yname: str) -> list[str]:
    """Warnings for a map axis along which no evaluated value changes (a silent flat map otherwise).

    Typical cause: a relief magnitude mapped while that relief has zero length in the base design (a
    case without reliefs has each tip relief starting at the tip), so no magnitude removes material.
    Flat means: every line along the axis with at least two finite values has a spread <= 1e-12 of the
    largest |value| (round-off of identical designs), and at least one such line exists.
    """
    out = []
    scale = float(np.nanmax(np.abs(vals))) if np.isfinite(vals).any() else 0.0
    for name, axis in ((xname, 1), (yname, 0)):
        lines = vals if axis == 1 else vals.T
        spreads = [np.ptp(v[np.isfinite(v)]) for v in lines if np.isfinite(v).sum() >= 2]
        if spreads and max(spreads) <= 1e-12 * max(scale, 1e-300):
            out.append(f"{name}: the objective does not change along this axis at the other parameters' values "
                       "(e.g. a relief magnitude whose relief has zero length in the base design, its start at "
                       "the tip or form point: give --design with a start, or map the start parameter)")
    return out


def _excluded(codes) -> dict:
    """Points left out of a map (null values), counted by the reason of their status code."""
    from ..status import status_message

    out: dict[str, int] = {}
    for c in np.asarray(codes, dtype=np.int64).ravel():
        if c != 0:
            r = status_message(int(c))
            out[r] = out.get(r, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def _map_factory(args):
    """make_problem, or under ``--scatter SPEC`` the robust problem whose values are ``--robust-stat``
    (default q95) of the objective over ``--draws`` (default 32) common draws seeded by ``--seed``."""
    sc = _opt(args, "scatter")
    if sc is None:
        for flag in ("draws", "robust_stat"):
            if _opt(args, flag) is not None:
                raise GearmodInputError(f"--{flag.replace('_', '-')}", "applies only with --scatter")
        return make_problem
    from functools import partial

    from .robust import make_robust_problem

    seed = _opt(args, "seed")
    return partial(make_robust_problem, scatter=sc, stat=_opt(args, "robust_stat") or "q95",
                   draws=_opt(args, "draws"), scatter_seed=1 if seed is None else int(seed), scatter_flag="--scatter")


def _family(prob, base, yname: str, n: int):
    """Family of reliefs of a Harris map: ``relief_scale`` s∈[0, 2] × every magnitude of the base
    design, or a design parameter over its bounds; returns (values, design vectors)."""
    if yname == RELIEF_SCALE:
        yv = np.linspace(0.0, 2.0, n)
        mags = np.array([u == "um" for u in prob.space.units])
        X = np.repeat(base[None, :], n, axis=0)
        X[:, mags] = np.clip(base[mags][None, :] * yv[:, None], prob.xl[mags], prob.xu[mags])
        return yv, X
    iy = prob.space.index(yname, "--y")
    yv = np.linspace(prob.xl[iy], prob.xu[iy], n)
    X = np.repeat(base[None, :], n, axis=0)
    X[:, iy] = yv
    return yv, X


def _family_clipped(prob, base, yname: str, yv) -> str | None:
    """The warning of a ``relief_scale`` family whose scaled magnitudes leave the design space's bounds (clipped there,
    so those curves are of the clipped design, not of s times the base), or None."""
    if yname != RELIEF_SCALE:
        return None
    mags = np.array([u == "um" for u in prob.space.units])
    want = base[mags][None, :] * np.asarray(yv)[:, None]
    over = (want > prob.xu[mags] + 1e-12) | (want < prob.xl[mags] - 1e-12)
    if not over.any():
        return None
    s_first = float(np.asarray(yv)[over.any(axis=1)][0])
    return (f"relief_scale: from s = {s_first:g} some relief magnitudes of the base design times s leave the design "
            f"space's bounds ({float(prob.xl[mags].min()):g} .. {float(prob.xu[mags].max()):g} µm) and are clipped "
            "there: those curves are of the clipped design, not of s times the base")


def _u(unit) -> str:
    if unit in (None, "-"):
        return ""
    return str(unit).replace("_per_", "/").replace("um", "µm")


def format_map(doc: dict) -> str:
    b = doc.get("best")
    n_pts = len(doc["x_values"]) * len(doc["y_values"])
    head = (
        f"case {doc['case']}: {doc['objective']} map over {doc['x']} [{_u(doc.get('x_unit'))}] × {doc['y']} "
        f"[{_u(doc.get('y_unit'))}] ({len(doc['x_values'])}×{len(doc['y_values'])}, {doc['evaluation']}"
        f"{'' if doc.get('slices', 10) == 10 else ', ' + str(doc['slices']) + ' slices'}"
        f"{' (--slices auto)' if doc.get('slices_auto') else ''})"
    ).replace(" []", "")
    lines = [head]
    ts = doc.get("torques_Nm")
    if ts:
        lines.append(f"  at T1 = {', '.join(f'{t:g}' for t in ts)} N m"
                     + (f" ({doc['robust']} over the loads)" if doc.get("robust") else ""))
    if b is None:
        lines.append("  no evaluable point (exit status 4):")
    else:
        xu, yu = _u(doc.get("x_unit")), _u(doc.get("y_unit"))
        where = f"{doc['x']} = {b['x']:.4g} {xu}, {doc['y']} = {b['y']:.4g} {yu}".replace("  ", " ").rstrip()
        lines.append(f"  best {doc['value_key']} = {b['value_um']:.4f} {_u(doc.get('value_unit'))} at {where}")
    ex = doc.get("excluded_points") or {}
    if ex:
        if b is not None:
            lines.append(f"  {sum(ex.values())} of {n_pts} points left out (outside the model):")
        lines += [f"    {c} × {r}" for r, c in ex.items()]
    lines += [f"  warning: {w}" for w in doc.get("map_warnings") or ()]
    if doc.get("plot_file"):
        lines.append(f"  figure: {doc['plot_file']}")
    if doc.get("json_file"):
        lines.append(f"  JSON: {doc['json_file']}")
    return "\n".join(lines)


def plot_map(doc: dict, path) -> Path:
    """Contour design map with its best point and the base design, or the Harris map (the objective
    against load per relief, coloured by the family parameter, nominal torque and base design marked)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4.8), dpi=120)
    V = np.array([[np.nan if v is None else v for v in r] for r in doc["values_um"]], dtype=float)
    xv, yv = np.array(doc["x_values"]), np.array(doc["y_values"])
    vlabel = _axis_label(doc["value_key"])
    base = doc.get("base_params") or {}
    blabel = doc.get("base_label", "baseline")
    if doc.get("harris"):
        import matplotlib as mpl

        cmap = plt.get_cmap("viridis")
        norm = mpl.colors.Normalize(vmin=float(yv.min()), vmax=float(yv.max()))
        for i, y in enumerate(yv):
            ax.plot(xv, V[i], color=cmap(norm(y)), lw=1.0)
        ref = 1.0 if doc["y"] == RELIEF_SCALE else base.get(doc["y"])
        if ref is not None and len(yv):
            i = int(np.argmin(np.abs(yv - ref)))
            exact = abs(yv[i] - ref) <= 1e-9 * max(1.0, abs(ref))
            ax.plot(xv, V[i], "k-", lw=2.2, label=f"{blabel} ({doc['y']} = {yv[i]:.3g})" if exact else
                    f"nearest to {blabel} ({doc['y']} = {yv[i]:.3g}; {blabel}: {ref:.3g})")
        T0 = doc.get("nominal_torque_Nm")
        if T0 is not None:
            ax.axvline(T0, color="r", ls="--", lw=1, label=f"nominal torque {T0:.4g} N m")
        sm = mpl.cm.ScalarMappable(norm=norm, cmap=cmap)
        fig.colorbar(sm, ax=ax, label=_param_label(doc["y"], doc.get("y_unit")))
        ax.set_xlabel("pinion torque [N m]")
        ax.set_ylabel(vlabel)
        ax.legend(fontsize=7, loc="best")
    else:
        if np.any(np.isfinite(V)):
            cs = ax.contourf(xv, yv, np.ma.masked_invalid(V), levels=20, cmap="viridis")
            fig.colorbar(cs, ax=ax, label=vlabel)
        if np.any(~np.isfinite(V)):
            ax.contourf(xv, yv, (~np.isfinite(V)).astype(float), levels=[0.5, 1.5], colors="none", hatches=["xx"])
            ax.plot([], [], "s", mfc="none", mec="0.4", label="outside the model (left out)")
        b = doc.get("best")
        if b is not None:
            ax.plot(b["x"], b["y"], "r*", ms=13, label=f"best {b['value_um']:.4g} {_u(doc.get('value_unit'))}")
        if doc["x"] in base and doc["y"] in base:
            ax.plot(base[doc["x"]], base[doc["y"]], "ws", mec="k", ms=8, label=blabel)
        ax.legend(fontsize=7, loc="best")
        ax.set_xlabel(_param_label(doc["x"], doc.get("x_unit")))
        ax.set_ylabel(_param_label(doc["y"], doc.get("y_unit")))
    ax.set_title(f"{doc['case']}: {doc['objective']} map ({doc['evaluation']})", fontsize=9)
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p)
    plt.close(fig)
    return p
