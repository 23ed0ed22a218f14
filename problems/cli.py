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
from ..cli_args import parse_range, torques_of
from ..errors import GearmodInputError
from ..spec import GearPair, Modifications
from .algorithms import ALGORITHMS
from .distributed import run_many
from .optimise import resume_run, run_optimisation
from .problems import OBJECTIVES, make_problem
from .runspec import RunSpec
from .variables import SPACES

MAP_OBJECTIVES = registry.names()  # every registered objective; "both" is not a map
MAP_VALUE_KEYS = {o.name: o.key for o in registry.objectives()}
RELIEF_SCALE = "relief_scale"  # Harris-map family: all relief magnitudes of the base design × s


# --------------------------------------------------------------------------- shared parsing
def _opt(args, name, default=None):
    return getattr(args, name, default)


def _pair(args) -> GearPair:
    pair = _opt(args, "case")
    if not isinstance(pair, GearPair):
        from ..spec import load_case

        pair = load_case(pair)
    return pair


def _samples(args):
    s = _opt(args, "samples")
    return None if s is None else int(s)


# --------------------------------------------------------------------------- optimize
def add_optimize_arguments(parser) -> None:
    """Options of ``gearmod optimize`` that gearmod.problems owns (see the module docstring)."""
    parser.add_argument(
        "--objective", default="ppte", help=f"objective: {'|'.join(OBJECTIVES + ('dynamic',))} (default ppte)"
    )
    parser.add_argument(
        "--algorithm", default="ga", help=f"optimiser: {'|'.join(ALGORITHMS)} (ga = the method's)"
    )
    parser.add_argument(
        "--encoding", default=None, help="binary|real (ga, nsga2); default binary for ga, real else"
    )
    parser.add_argument("--variables", default="8", help=f"design variables: {'|'.join(SPACES)} (default 8)")
    parser.add_argument("--relief", default="linear", help="relief type: linear|parabolic (default linear)")
    parser.add_argument(
        "--generations", type=int, default=None, help="generations (default 50 for ga, nsga2)"
    )
    parser.add_argument("--pop", type=int, default=None, help="population size (default 50 for ga, nsga2)")
    parser.add_argument(
        "--evals", type=int, default=None, help="evaluation budget (default 2500 for de/cmaes/pso)"
    )
    parser.add_argument(
        "--max-pressure",
        dest="max_pressure",
        type=float,
        default=None,
        metavar="MPA",
        help="maximum contact pressure constraint [MPa]",
    )
    parser.add_argument("--resume", default=None, metavar="DIR", help="continue a checkpointed run in DIR")
    add_robust_arguments(parser)
    g = parser.add_argument_group("dynamic objective (--objective dynamic)")
    g.add_argument("--rpm", dest="dyn_rpm", default=None, metavar="A:B",
                   help="pinion speed range [rpm] (default 500:22000)")
    g.add_argument("--omega", dest="dyn_omega", default=None, metavar="A:B", help="range of Ω = ω_m/ω_n")
    g.add_argument("--points", dest="dyn_points", type=int, default=None, metavar="N", help="speeds per sweep (20)")
    g.add_argument("--metric", dest="dyn_metric", default=None, metavar="semi_amplitude|dynamic_factor")
    g.add_argument("--harmonics", dest="dyn_harmonics", type=int, default=None, metavar="N",
                   help="k(t) harmonics (default: the case's [analysis] n_harmonics, else 7)")
    g.add_argument("--zeta", dest="dyn_zeta", type=float, default=None, metavar="Z", help="damping ratio (0.01)")
    parser.add_argument(
        "--dask",
        nargs="?",
        const="local",
        default=None,
        metavar="ADDRESS",
        help="run on a Dask cluster (a local one without ADDRESS)",
    )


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
        max_pressure_MPa=_opt(args, "max_pressure"),
        seed=1 if seed is None else int(seed),
        pop=_opt(args, "pop"),
        generations=_opt(args, "generations"),
        evals=_opt(args, "evals"),
        start=start,
        **robust_from_args(args),
    )


def add_robust_arguments(parser) -> None:
    """``--robust-scatter SPEC --robust-stat mean|q50|q95|max --draws N`` (docs/contract.md#scatter)."""
    g = parser.add_argument_group("robust objective (a statistic under scatter, gearmod.scatter)")
    g.add_argument("--robust-scatter", dest="robust_scatter", default=None, metavar="SPEC",
                   help="objective = statistic of the objective under these scatter draws")
    g.add_argument("--robust-stat", dest="robust_stat", default=None, metavar="mean|q50|q95|max",
                   help="statistic over the draws (default q95)")
    g.add_argument("--sigma-h", dest="sigma_h", action="store_true",
                   help="constraint: nominal-path Hertz pressure at T*K_A <= sigma_HP of the case's [rating]")
    if not any(a.dest == "draws" for a in parser._actions):
        g.add_argument("--draws", dest="draws", type=int, default=None, metavar="N",
                       help="scatter draws (default 32 for optimize, 200 for analyze)")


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
    progress = not _opt(args, "json", False)
    model = _opt(args, "_model")
    if resume:
        rec = resume_run(resume, progress=progress, model=model, case=_pair(args))
        out = Path(resume)
    elif _opt(args, "objective") == "dynamic":
        from .dynamic import run_dynamic_optimisation

        if _opt(args, "max_pressure") is not None or (torques_of(args) or (None,))[1:]:
            raise GearmodInputError("--objective", "dynamic takes one --torque; --torques/--max-pressure do not apply")
        spec = spec_from_args(args)
        out = Path(_opt(args, "out") or Path("gearmod-out") / f"{spec.case_name}-dynamic-{spec.algorithm}-s{spec.seed}")
        rpm = _opt(args, "dyn_rpm")
        omega = _opt(args, "dyn_omega")
        rec = run_dynamic_optimisation(
            spec, rpm_range=parse_range(rpm, "--rpm") if rpm else None,
            omega_range=parse_range(omega, "--omega") if omega else None,
            n_points=int(_opt(args, "dyn_points") or 20), metric=_opt(args, "dyn_metric") or "semi_amplitude",
            n_harmonics=_opt(args, "dyn_harmonics"), zeta=float(_opt(args, "dyn_zeta") or 0.01),
            out_dir=out, progress=progress, dask=_opt(args, "dask"))
    else:
        spec = spec_from_args(args)
        out = Path(
            _opt(args, "out")
            or Path("gearmod-out") / f"{spec.case_name}-{spec.objective}-{spec.algorithm}-s{spec.seed}"
        )
        dask = _opt(args, "dask")
        if dask:
            rec = run_many([spec], address=None if dask == "local" else dask, out_dirs=[out])[0]
        else:
            rec = run_optimisation(spec, out_dir=out, progress=progress, model=model)
    plot = _opt(args, "plot")
    if plot:
        rec["plot_file"] = str(plot_optimize(rec, plot))
    rec["out_dir"] = str(out)
    return rec


def format_optimize(rec: dict) -> str:
    """Human-readable summary of an optimize record."""
    m = rec.get("samples_per_cycle")
    lines = [
        f"case {rec['case']}: {rec['algorithm']} ({rec.get('encoding')}) on {rec['objective']}, "
        f"{rec['n_evals']} evaluations in {rec['seconds']:.2f} s, seed {rec['seed']} "
        f"({rec.get('evaluation')}{'' if m is None else f' M={m}'})"
    ]

    def row(tag, e):
        if e is None:
            return f"  {tag:9s} (none feasible)"
        p = e.get("ppte_um")
        h = e.get("harmonic_objective_um")
        dyn = e.get("dynamic_peak")
        hist = rec.get("history")
        own = [hist.get("objective")] if isinstance(hist, dict) else []
        own += list(hist.get("objectives", [])) if isinstance(hist, dict) else []
        extra = "".join(f", {k} {e[k]:.4f}" for k in own
                        if k and k not in ("ppte_um", "harmonic_objective_um") and e.get(k) is not None)
        return (
            f"  {tag:9s} PPTE {p if p is None else f'{p:.3f}'} um, harmonic objective "
            f"{h if h is None else f'{h:.4f}'} um" + extra + ("" if dyn is None else f", dynamic peak {dyn:.4f}")
        )

    lines.append(row("baseline", rec.get("baseline")))
    lines.append(row("optimised", rec.get("best")))
    if rec.get("best"):
        lines.append("  " + ", ".join(f"{k}={v:.3f}" for k, v in rec["best"]["params"].items()))
    if rec.get("front"):
        lines.append(f"  Pareto front: {len(rec['front'])} designs")
    if rec.get("design_file"):
        lines.append(f"  design file: {rec['design_file']}")
    return "\n".join(lines)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _axis_label(key: str) -> str:
    """'<description> [<unit>]' of an objective key (the key itself for another one)."""
    try:
        o = registry.by_key(key)
    except KeyError:
        return key
    return f"{o.description} [{o.unit.replace('_per_', '/').replace('um', 'µm')}]"


def plot_optimize(rec: dict, path) -> Path:
    """Convergence curve (one objective) or Pareto front (two) of a run record."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    if rec.get("front") is not None:
        kx, ky = rec["history"].get("objectives", ["ppte_um", "harmonic_objective_um"])[:2]
        fr = [(e[kx], e[ky]) for e in rec["front"] if e.get(kx) is not None and e.get(ky) is not None]
        if fr:
            a = np.array(fr)
            ax.plot(a[:, 0], a[:, 1], "o-", ms=4, label="front")
        b = rec.get("baseline") or {}
        if b.get(kx) is not None and b.get(ky) is not None:
            ax.plot(b[kx], b[ky], "ks", label="baseline")
        ax.set_xlabel(_axis_label(kx))
        ax.set_ylabel(_axis_label(ky))
        ax.legend()
    else:
        h = rec["history"]
        y = [np.nan if v is None else v for v in h["best"]]
        ax.step(h["n_evals"], y, where="post", label=rec["algorithm"])
        b = rec.get("baseline") or {}
        key = h.get("objective", "ppte_um")
        if b.get(key) is not None:
            ax.axhline(b[key], color="k", ls="--", lw=0.8, label="baseline")
        ax.set_xlabel("evaluations")
        ax.set_ylabel(f"best so far: {key}")
        ax.legend()
    ax.set_title(
        f"{rec['case']}: {rec['algorithm']} on {rec['objective']} ({rec.get('evaluation')})", fontsize=9
    )
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p)
    plt.close(fig)
    return p


# --------------------------------------------------------------------------- map
def add_map_arguments(parser) -> None:
    """Options of ``gearmod map`` that gearmod.problems owns."""
    parser.add_argument(
        "--x",
        dest="x",
        default="tip_mag_pinion",
        help="parameter on the x axis (a design parameter name, or 'torque' for a Harris map)",
    )
    parser.add_argument(
        "--y",
        dest="y",
        default=None,
        help="parameter on the y axis (default: the gear counterpart of --x; "
        f"'{RELIEF_SCALE}' for a Harris map)",
    )
    parser.add_argument("--grid", type=int, default=21, help="grid points per axis (default 21)")
    parser.add_argument("--objective", default="ppte", help=f"objective: {'|'.join(MAP_OBJECTIVES)} (default ppte)")
    parser.add_argument("--variables", default="8", help=f"design variables: {'|'.join(SPACES)}")
    parser.add_argument("--relief", default="linear", help="relief type: linear|parabolic")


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
        "model": _opt(args, "_model"),
    }
    if yname == "torque":
        raise GearmodInputError("--y", "torque goes on the x axis (--x torque) of a Harris map")
    design = _opt(args, "design")
    key = MAP_VALUE_KEYS[objective]
    new_problem = _map_factory(args)  # make_problem, or the robust problem under --scatter
    if xname == "torque":
        T0 = pair.torque_Nm
        xv = (
            np.asarray(torques, dtype=float)
            if torques and len(torques) > 1
            else np.linspace(0.1, 2.0, n) * T0
        )
        prob = new_problem(pair, objective, torques_Nm=None, **kw)
        base = prob.space.baseline_x() if design is None else prob.space.from_modifications(design)
        yv, X = _family(prob, base, yname, n)
        vals = np.empty((len(yv), len(xv)))
        for j, T in enumerate(xv):
            prob_t = new_problem(pair, objective, torques_Nm=(float(T),), **kw)
            m = prob_t.metrics(X)
            vals[:, j] = np.where(m["status"] == 0, m[key], np.nan)
        x_unit = "N m"
    else:
        prob = new_problem(pair, objective, torques_Nm=torques, **kw)
        base = prob.space.baseline_x() if design is None else prob.space.from_modifications(design)
        ix, iy = prob.space.index(xname), prob.space.index(yname) if yname != RELIEF_SCALE else None
        if iy is None:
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
        x_unit = prob.space.units[ix]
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
        "evaluation": prob.evaluation,
        "samples_per_cycle": prob.samples,
        "harris": xname == "torque",
        "base_params": prob.params(base),
    }
    if hasattr(prob, "stat"):  # --scatter: the values are a statistic over the draws
        doc["scatter"] = {k: prob.settings()[k] for k in ("robust_scatter", "robust_stat", "draws", "scatter_seed",
                                                          "scatter_variants")}
    plot = _opt(args, "plot")
    if plot:
        doc["plot_file"] = str(plot_map(doc, plot))
    return doc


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
                   draws=_opt(args, "draws"), scatter_seed=1 if seed is None else int(seed))


def _family(prob, base, yname: str, n: int):
    """Family of reliefs of a Harris map: ``relief_scale`` s∈[0, 2] × every magnitude of the base
    design, or a design parameter over its bounds; returns (values, design vectors)."""
    if yname == RELIEF_SCALE:
        yv = np.linspace(0.0, 2.0, n)
        mags = np.array([u == "um" for u in prob.space.units])
        X = np.repeat(base[None, :], n, axis=0)
        X[:, mags] = np.clip(base[mags][None, :] * yv[:, None], prob.xl[mags], prob.xu[mags])
        return yv, X
    iy = prob.space.index(yname)
    yv = np.linspace(prob.xl[iy], prob.xu[iy], n)
    X = np.repeat(base[None, :], n, axis=0)
    X[:, iy] = yv
    return yv, X


def format_map(doc: dict) -> str:
    b = doc.get("best")
    head = (
        f"case {doc['case']}: {doc['objective']} map over {doc['x']} × {doc['y']} "
        f"({len(doc['x_values'])}×{len(doc['y_values'])}, {doc['evaluation']})"
    )
    if b is None:
        return head + "\n  no evaluable point"
    where = f"{doc['x']}={b['x']:.4g}, {doc['y']}={b['y']:.4g}"
    return head + f"\n  best {doc['value_key']} = {b['value_um']:.4f} at {where}"


def plot_map(doc: dict, path) -> Path:
    """Contour design map with its best point, or the Harris map (PPTE vs load per relief)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.5), dpi=120)
    V = np.array([[np.nan if v is None else v for v in r] for r in doc["values_um"]], dtype=float)
    xv, yv = np.array(doc["x_values"]), np.array(doc["y_values"])
    if doc.get("harris"):
        cmap = plt.get_cmap("viridis")
        for i, y in enumerate(yv):
            ax.plot(
                xv,
                V[i],
                color=cmap(i / max(1, len(yv) - 1)),
                lw=1.0,
                label=f"{doc['y']}={y:.3g}" if i in (0, len(yv) - 1) or len(yv) <= 6 else None,
            )
        ax.set_xlabel("pinion torque [N m]")
        ax.set_ylabel(doc["value_key"])
        ax.legend(fontsize=7)
    else:
        if np.any(np.isfinite(V)):
            cs = ax.contourf(xv, yv, np.ma.masked_invalid(V), levels=20, cmap="viridis")
            fig.colorbar(cs, ax=ax, label=doc["value_key"])
        b = doc.get("best")
        if b is not None:
            ax.plot(b["x"], b["y"], "r*", ms=12, label=f"best {b['value_um']:.3g}")
            ax.legend(fontsize=8)
        ax.set_xlabel(doc["x"])
        ax.set_ylabel(doc["y"])
    ax.set_title(f"{doc['case']}: {doc['objective']} ({doc['evaluation']})", fontsize=9)
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p)
    plt.close(fig)
    return p
