"""``gearmod report RUN_DIR [--out FILE.html]``: a run as one self-contained, interactive HTML page.

The page (Bokeh, inlined with its data: it opens without any network) shows

- the inputs: case and its spec with the assumptions, the run's settings, versions and
  provenance, and the meshing teeth with their landmarks;
- the convergence history (best so far against evaluations; the hypervolume for two objectives);
- for a two-objective run the Pareto front: hovering shows a design's variables with their units,
  clicking one shows its STE, k(t), load sharing and reliefs over the roll angle against the
  baseline; the knee and the two extremes are marked; the amplitude–frequency curves of the
  marked designs with ``--dynamics`` (coarse sweeps made with the report);
- a table of the designs (objectives, maximum contact pressure, extended-contact load), each
  downloadable from the page as CSV and as a DESIGN file.

The design data of the panels are computed when the report is made (the contact analysis of
every front design and of the baseline with the run's settings). Run folders of ``map``,
``dynamics`` and ``analyze`` are those commands' ``--out DIR`` (``DIR/<command>.json``), or the JSON
they print with ``--json`` saved as ``record.json`` (:func:`save_run_json`); see
:mod:`gearmod.report.run` and docs/guide/report.md.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

from ..errors import GearmodInputError
from .run import KINDS, RunFolder, check_out_path, load_run, save_run_json

__all__ = ["add_parser", "cmd_report", "main", "make_report", "save_run_json", "load_run", "RunFolder", "KINDS"]


# --------------------------------------------------------------------------- command line
def add_arguments(p):
    """The options of ``gearmod report`` on an argparse parser (defined in gearmod.cli_args, importable light)."""
    from ..cli_args import add_report_arguments

    return add_report_arguments(p)


def add_parser(sub):
    """Register ``report`` on the sub-parsers of the main CLI (``sub = ap.add_subparsers(...)``)."""
    p = sub.add_parser("report", help="a run as one self-contained interactive HTML page")
    return add_arguments(p)


def cmd_report(args) -> dict:
    """Make the report of ``args.run_dir``; prints one line (or JSON) and returns the summary."""
    t0 = time.perf_counter()
    path = make_report(args.run_dir, args.out, dynamics=bool(getattr(args, "dynamics", False)),
                       case=getattr(args, "case", None), slices=getattr(args, "slices", None))
    doc = {"report": str(path), "bytes": path.stat().st_size, "seconds": time.perf_counter() - t0}
    if getattr(args, "json", False):
        import json

        sys.stdout.write(json.dumps(doc) + "\n")
    else:
        sys.stdout.write(f"report: {path} ({doc['bytes'] / 1e6:.2f} MB, {doc['seconds']:.1f} s)\n")
    return doc


def main(argv=None) -> int:
    """``gearmod report`` on its own (tests, ``python -m``): exit status 0, or 2 (bad input) or 3 (an output
    error) with one error line."""
    from ..cli_args import Parser as _Parser
    from ..exit_status import GearmodExit

    try:
        ap = add_arguments(_Parser(prog="gearmod report", description="a run as one HTML page"))
        args = ap.parse_args(argv)
        cmd_report(args)
        return 0
    except GearmodInputError as e:
        sys.stderr.write("gearmod: error: " + " ".join(str(e).splitlines()) + "\n")
        return 2
    except GearmodExit as e:  # an output error (--out cannot be written): its own status
        sys.stderr.write("gearmod: error: " + " ".join(e.message.splitlines()) + "\n")
        return e.status
    except SystemExit as e:  # --help
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    except KeyboardInterrupt:
        sys.stderr.write("gearmod: interrupted\n")
        return 130


# --------------------------------------------------------------------------- the report
def make_report(run_dir, out=None, *, dynamics: bool = False, case=None, slices: int | None = None) -> Path:
    """Write the report of a run folder; returns the path of the HTML file (module docstring)."""
    run = load_run(run_dir)
    path = check_out_path(out, run.path)
    if slices is not None and (isinstance(slices, bool) or not isinstance(slices, int) or not 1 <= slices <= 200):
        raise GearmodInputError("--slices", f"must be an integer in 1..200, got {slices!r}")
    try:
        import bokeh  # noqa: F401
    except ImportError:  # pragma: no cover - a core dependency
        raise GearmodInputError("report", "needs Bokeh: pip install bokeh") from None
    if run.kind != "optimize":  # flags the report of this folder would not use are refused (docs/contract.md)
        for flag, given in (("--dynamics", dynamics), ("--slices", slices is not None)):
            if given:
                article = "an" if run.kind[0] in "aeiou" else "a"
                raise GearmodInputError(flag, f"applies to the report of an optimize run, whose designs it "
                                              f"re-analyses; {run.path} is {article} {run.kind} folder, shown as "
                                              f"recorded")
    builder = {"optimize": _optimize, "map": _map, "dynamics": _dynamics, "analyze": _analyze}[run.kind]
    layout, title = builder(run, case=case, slices=slices, dynamics=dynamics)
    from ..io import atomic_write_text
    from .page import render

    text = render(layout, title)
    try:
        atomic_write_text(path, text)
    except OSError as e:  # an output error (docs/contract.md#exit-status): exit 3
        from ..exit_status import OS, GearmodExit

        raise GearmodExit(OS, f"--out: cannot write {path}: {e.strerror or e}") from None
    return path


def _optimize(run: RunFolder, *, case, slices, dynamics):
    import numpy as np
    from bokeh.layouts import column

    from . import data as D
    from . import page

    rec = run.record
    ctx = D.optimize_context(run, case, slices)
    designs, base = D.optimize_designs(run, ctx)
    multi = rec.get("front") is not None
    if not designs:
        ctx.notes.append("the run found no feasible design: " + ("the front is empty" if multi else "no best design"))
    keep = set(D.panel_indices(designs))
    if len(keep) < len(designs):
        ctx.notes.append(f"the front has {len(designs)} designs: click panels for {len(keep)} of them "
                         f"(evenly spread, marked ones kept)")
    worst = 0.0
    for i, d in enumerate([*designs, base]):
        if i < len(designs) and i not in keep:
            continue
        try:
            d.panels = D.analyse(ctx, d)
        except GearmodInputError as e:
            ctx.notes.append(f"{d.label}: not analysed ({e})")
            continue
        # a record without them (the dynamic objective): the table takes the re-analysis' values
        fill = {"max_pressure_MPa": d.panels["max_contact_pressure_MPa"],
                "extended_load_fraction": d.panels["extended_contact_load_fraction"]}
        d.record = {**d.record, **{k: v for k, v in fill.items() if d.record.get(k) is None}}
        r = d.record.get("ppte_um")
        if r is not None and math.isfinite(d.panels["ppte_um"]):
            worst = max(worst, abs(r - d.panels["ppte_um"]) / max(abs(d.panels["ppte_um"]), 1e-12))
    note = _slice_note(ctx, [d for d in designs if d.marks and d.panels] + ([base] if base.panels else []))
    if note:
        ctx.notes.append(note)
    single_load = len((rec.get("settings") or {}).get("torques_Nm") or [None]) <= 1
    if worst > 1e-6 and single_load:
        ctx.notes.append(f"the re-analysis differs from the record (PPTE up to {100 * worst:.2g} % apart): the run "
                         f"used other contact settings than these (samples {ctx.samples}, {ctx.slices} slices, "
                         f"{ctx.stiffness}); give the run's --slices")
    dyn_note = ("No amplitude–frequency curves: make the report with --dynamics to compute them for the marked "
                "designs (extremes, knee, best) and the baseline.")
    if dynamics:
        st = D.dynamic_settings(run)
        marked = [d for d in designs if d.marks] + [base]
        D.sweep_designs(ctx, marked, st)
        rng = (f"{st['rpm_range'][0]:g}–{st['rpm_range'][1]:g} rpm" if st.get("rpm_range")
               else f"Ω = {st['omega_range'][0]:g}–{st['omega_range'][1]:g}")
        dyn_note = (f"Amplitude–frequency curves of the marked designs and the baseline ({st['source']}: {rng}, "
                    f"{st['n_points']} speeds up and down, ζ = {st['zeta']:g}); other designs have none.")
    st = rec.get("settings") or {}
    algo = ", ".join(str(v) for v in (rec.get("encoding"), st.get("algorithm_class")) if v)
    settings = {
        "algorithm": f"{rec['algorithm']} ({algo})",
        "objective": rec["objective"], "seed": rec.get("seed"), "evaluations": rec["n_evals"],
        "generations": rec.get("n_generations"), "wall time [s]": rec.get("seconds"),
        "evaluation": str(rec.get("evaluation")) + ("" if ctx.samples is None else f", {ctx.samples} samples/cycle"),
        "variables / relief": f"{ctx.space.key} / {ctx.space.relief}",
        "loads [N m]": st.get("torques_Nm") or ctx.torque_Nm, "robust": st.get("robust"),
        "stiffness": ctx.stiffness, "max pressure constraint [MPa]": st.get("max_pressure_MPa"),
        "re-analysis": f"{ctx.slices} face slices, T1 = {ctx.torque_Nm:g} N m",
        "kernel status counts": rec.get("status_counts") or "none flagged",
    }
    if rec.get("dynamic"):
        settings["dynamic objective"] = rec["dynamic"]
    bounds = st.get("bounds")
    extra = None
    if isinstance(bounds, list) and all(isinstance(b, dict) for b in bounds):  # informative only: shown as given
        extra = {f"{b.get('name')} [{page.UNITS.get(b.get('unit'), b.get('unit'))}]":
                 f"{page.fmt(b.get('lower'))} .. {page.fmt(b.get('upper'))}" for b in bounds}
    b = rec.get("best") or {}
    summary = (f"{page.esc(rec['algorithm'])} on <b>{page.esc(rec['objective'])}</b>, {rec['n_evals']} evaluations; "
               f"baseline PPTE {page.fmt(rec['baseline'].get('ppte_um'), '.4f')} µm, best PPTE "
               f"{page.fmt(b.get('ppte_um'), '.4f')} µm" + (f", {len(designs)} designs on the front" if multi else ""))
    pos = D.positions_mm(ctx)
    geo = ctx.model().geo
    relief_x = {w: np.degrees(D.relief_grid(g)) for w, g in (("pinion", geo.pinion), ("gear", geo.gear_))}
    sections = [
        page.header(f"gearmod report: {rec['case']}, {rec['algorithm']} on {rec['objective']}", summary, ctx.notes),
        page.inputs_section(run, ctx.pair, settings, extra),
        page.geometry_section(ctx.pair),
        page.div("<h2>Convergence</h2>"),
        page.convergence_figure(rec),
        page.explorer(ctx, designs, base, multi=multi, pos_mm=pos, relief_x=relief_x, dyn_note=dyn_note,
                      case=ctx.pair.name),
    ]
    return column(*sections), f"gearmod report: {rec['case']} {rec['algorithm']} {rec['objective']}"


def _slice_note(ctx, designs) -> str | None:
    """A note on the face slices of the re-analysis (gearmod.slicing): each design again at twice the slices.

    ``designs`` the marked designs and the baseline, analysed; None when none could be checked."""
    from ..slicing import slice_convergence

    parts, steps = [], []
    for d in designs:
        conv = slice_convergence(ctx.model(), d.mods, ctx.torque_Nm, d.panels["ppte_um"])
        if not conv.get("checked"):
            return f"slice check not made: {conv['reason']}"
        steps.append(abs(conv["ppte_step_um"]))
        if not conv["converged"]:
            parts.append(f"{d.label} {conv['ppte_step_um']:+.3f} µm (tolerance {conv['tolerance_um']:.3f} µm)")
    if not steps:
        return None
    S = ctx.slices
    if parts:
        return (f"slice check: from {S} to {2 * S} face slices the PPTE of " + ", ".join(parts) + " changes by more "
                "than its tolerance max(2 % of the PPTE, 0.02 µm): the run's slices do not resolve the contact lines "
                "(docs/theory.md#slice-convergence; rerun the optimisation with --slices auto)")
    return (f"slice check: from {S} to {2 * S} face slices the PPTE of the marked designs and the baseline moves by at "
            f"most {max(steps):.3f} µm, within its tolerance (docs/theory.md#slice-convergence)")


def _map(run: RunFolder, *, case, slices, dynamics):
    from bokeh.layouts import column

    from . import data as D
    from . import page

    doc = run.record
    pair = D.resolve_case(doc["case"], case, doc.get("case_digest"))
    b = doc.get("best") or {}
    settings = {k: doc.get(k) for k in ("x", "y", "objective", "value_key", "evaluation", "samples_per_cycle",
                                        "harris", "x_unit")}
    settings["grid"] = f"{len(doc['x_values'])} × {len(doc['y_values'])}"
    if doc.get("base_params"):
        settings["base design"] = doc["base_params"]
    summary = (f"{page.esc(doc['objective'])} map over {page.esc(doc['x'])} × {page.esc(doc['y'])}; best "
               f"{page.fmt(b.get('value_um'), '.4f')} at {page.esc(doc['x'])} = {page.fmt(b.get('x'))}, "
               f"{page.esc(doc['y'])} = {page.fmt(b.get('y'))}")
    notes = []
    sections = [page.header(f"gearmod report: {pair.name}, design map", summary, notes),
                page.inputs_section(run, pair, settings), page.geometry_section(pair),
                page.div("<h2>Map</h2>"), page.map_figure(doc)]
    if b.get("params"):
        sections.append(page.div("<p><b>Best point</b></p>" + page.kv_table(b["params"], ".4f")))
    return column(*sections), f"gearmod report: {pair.name} map"


def _dynamics(run: RunFolder, *, case, slices, dynamics):
    from bokeh.layouts import column

    from . import data as D
    from . import page

    doc = run.record
    pair = D.resolve_case(doc["case"], case, doc.get("case_digest"))
    curves = D.dynamics_curves_of_record(doc)
    has_rpm = all(all(math.isfinite(v) for v in c["rpm"]) for dirs in curves.values() for c in dirs.values())
    settings = {"zeta": doc["zeta"], "ω_n of the first design [rad/s]": doc.get("omega_n_rad_per_s"),
                "points": len(doc["points"]), "wall time [s]": doc.get("seconds")}
    for d in doc.get("designs") or []:
        if isinstance(d, dict) and "design" in d:
            settings[f"design {d['design']}"] = {k: v for k, v in d.items() if k != "design"}
    failed = sum(1 for p in doc["points"] if p.get("success") is False)
    notes = [f"{failed} of {len(doc['points'])} points failed (shown as gaps)"] if failed else []
    summary = f"{len(curves)} design(s): {page.esc(', '.join(curves))}"
    sections = [page.header(f"gearmod report: {pair.name}, dynamics", summary, notes),
                page.inputs_section(run, pair, settings), page.geometry_section(pair),
                page.div("<h2>Amplitude–frequency diagram</h2>"),
                page.dynamics_figure(curves, "rpm" if has_rpm else "Omega")]
    return column(*sections), f"gearmod report: {pair.name} dynamics"


def _accuracy_notes(acc) -> list[str]:
    """The record's ``fast_model_accuracy`` statement as notes (docs/theory.md#fast-model-accuracy); none when absent
    (a record of an older gearmod) or not applying, one saying so when it is not of the expected form."""
    from ..compliance.accuracy import text_lines

    if not isinstance(acc, dict):
        return []
    try:
        return [line.strip() for line in text_lines(acc)]
    except (KeyError, TypeError, ValueError, AttributeError, IndexError):
        return ["fast-model accuracy: the record's statement is not of the expected form (not shown)"]


def _analyze(run: RunFolder, *, case, slices, dynamics):
    from bokeh.layouts import column

    from . import data as D
    from . import page

    doc = run.record
    pair = D.resolve_case(doc["case"], case, doc.get("case_digest"))
    mods = D.analyze_design_mods(run, pair)
    keys = ("design", "torque_Nm", "normal_load_N", "evaluation", "samples_per_cycle", "stiffness_model", "slices",
            "hertz", "ppte_um", "ste_mean_um", "harmonic_objective_um", "k0_N_per_m", "k_pp_N_per_m",
            "max_contact_pressure_MPa", "extended_contact_load_fraction", "status_message")
    settings = {k: doc.get(k) for k in keys if k in doc}
    notes = [] if mods is not None else ["no design.toml beside the record: the relief charts are not drawn"]
    notes += [f"slice check: {w}" for w in doc.get("numerical_warnings") or [] if isinstance(w, str)]
    notes += _accuracy_notes(doc.get("fast_model_accuracy"))
    summary = (f"design {page.esc(doc['design'])} at T1 = {page.fmt(doc['torque_Nm'])} N m: PPTE "
               f"{page.fmt(doc['ppte_um'], '.4f')} µm, max contact pressure "
               f"{page.fmt(doc.get('max_contact_pressure_MPa'), '.0f')} MPa")
    sections = [page.header(f"gearmod report: {pair.name}, analysis", summary, notes),
                page.inputs_section(run, pair, settings), page.geometry_section(pair),
                page.div("<h2>Mesh cycle</h2>"), page.analyze_panels(doc, mods, pair)]
    return column(*sections), f"gearmod report: {pair.name} analysis"


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
