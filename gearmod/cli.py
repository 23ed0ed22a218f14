"""The ``gearmod`` command line (docs/contract.md).

Human-readable output by default; ``--json`` prints one JSON document on stdout and
nothing else there (progress bars go to stderr). Bad input ends with exit status 2 and
one line ``gearmod: error: <field>: <reason>`` on stderr.
"""

from __future__ import annotations

import argparse
import sys
import time

from . import __version__, cli_args
from .cli_args import Parser as _Parser  # noqa: E402 - argparse with the one-line error contract
from .cli_args import torques_of
from .errors import GearmodInputError
from .exit_status import GearmodExit
from .io import dumps
from .spec_errors import SpecErrors


def _common(p: argparse.ArgumentParser, *, case=True, design=True, torque=True, multi_design=False,
            samples_help="the method's M samples per mesh cycle (default: converged evaluation)"):
    if case:
        p.add_argument("case", metavar="CASE", help="built-in case name or path to a TOML spec")
    if torque:
        p.add_argument("--torque", type=float, default=None, metavar="NM", help="pinion torque [N m]")
        p.add_argument("--torques", default=None, metavar="A,B,...", help="load list [N m]")
        p.add_argument("--robust", default=None, metavar="mean|max", help="aggregate over --torques")
    p.add_argument("--samples", type=int, default=None, metavar="M", help=samples_help)
    p.add_argument("--stiffness", default="analytical", metavar="analytical|fe|fe3d")
    p.add_argument("--face-coupling", dest="face_coupling", default="independent", metavar="independent|elastic",
                   help="elastic coupling of the face slices (default independent; elastic: analytical stiffness, "
                        "full-matrix solve; its measured accuracy against the 3-D reference is printed with each "
                        "analysis, docs/theory.md#fast-model-accuracy)")
    if design and multi_design:  # several designs compared in one run, in the order baseline, unmodified, files
        p.add_argument("--design", action="append", default=None, metavar="FILE",
                       help="DESIGN file (TOML); repeatable, combinable with --baseline/--unmodified")
        p.add_argument("--baseline", action="store_true", help="the case's own modifications (default)")
        p.add_argument("--unmodified", action="store_true", help="no modifications")
    elif design:
        g = p.add_mutually_exclusive_group()
        g.add_argument("--design", default=None, metavar="FILE", help="DESIGN file (TOML)")
        g.add_argument("--baseline", action="store_true", help="the case's own modifications (default)")
        g.add_argument("--unmodified", action="store_true", help="no modifications")
    p.add_argument("--seed", type=int, default=None, metavar="S")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="directory for the JSON document, figures (and an optimisation's checkpoints)")
    p.add_argument("--plot", default=None, metavar="FILE.png")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    p.add_argument("--no-progress", action="store_true", help="no progress output on stderr")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every sub-command; imports neither NumPy, pymoo nor CasADi (docs/contract.md#start-up)."""
    from . import cli_args

    ap = _Parser(prog="gearmod", description="Spur-gear profile-modification design (gearmod)")
    ap.add_argument("--version", action="version", version=f"gearmod {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=_Parser)
    p = sub.add_parser("cases", help="list the built-in cases")
    p.add_argument("--json", action="store_true")
    p = sub.add_parser("show", help="print a case as an editable TOML spec")
    p.add_argument("case", metavar="CASE")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="meshing teeth with contact landmarks")
    p.add_argument("--json", action="store_true", help="geometry summary as JSON instead of TOML")
    p = sub.add_parser("new-case", help="write a consistent case spec from teeth, module, shifts, face widths")
    cli_args.add_new_case_arguments(p)
    p = sub.add_parser("analyze", help="geometry, STE and mesh stiffness over one mesh cycle")
    _common(p, multi_design=True)
    p.add_argument("--slices", type=cli_args.slices_value, default=10, metavar="S|auto",
                   help="face slices (default 10); auto: the smallest of 10, 20, 40, 80 whose PPTE changes by at "
                        "most max(2 %% of the PPTE, 0.02 um) at twice the slices")
    p.add_argument("--hertz", default="weber", metavar="weber|constant")
    p.add_argument("--plane", default="strain", metavar="strain|stress",
                   help="2-D elastic terms: plane strain or stress (default strain)")
    cli_args.add_misalignment_argument(p)
    _scatter_arguments(p, sensitivity=True)
    p = sub.add_parser("map", help="two-parameter design map or Harris map")
    _common(p)
    cli_args.add_map_arguments(p)
    _scatter_arguments(p)
    p = sub.add_parser("optimize", help="design optimisation (pymoo)")
    _common(p)
    cli_args.add_optimize_arguments(p)
    p = sub.add_parser("dynamics", help="amplitude-frequency diagram of the dynamic model")
    _common(p, multi_design=True, samples_help="samples per mesh cycle of the static analysis k(t) is taken from "
                                               "(default max(20, 2 N + 1), N the --harmonics)")
    cli_args.add_dynamics_arguments(p)
    p = sub.add_parser("report", help="a run as one self-contained interactive HTML page")
    cli_args.add_report_arguments(p)
    return ap


def _scatter_arguments(p, sensitivity=False):
    """``--scatter SPEC --draws N`` (analyze, map; docs/contract.md#scatter) and ``--sensitivity`` (analyze)."""
    g = p.add_argument_group("scatter (gearmod.scatter)")
    g.add_argument("--scatter", default=None, metavar="SPEC",
                   help="evaluate under scatter, e.g. magnitude=2um,start=0.5deg,edge=0.1:0.5mm,torque=0.8:1.2")
    g.add_argument("--draws", type=int, default=None, metavar="N", help="scatter draws (default 200; map 32)")
    if sensitivity:
        g.add_argument("--sensitivity", action="store_true",
                       help="dPPTE/dx of every design variable and assumption (central differences)")
    else:
        g.add_argument("--robust-stat", dest="robust_stat", default=None, metavar="mean|q50|q95|max",
                       help="statistic of the map values under --scatter (default q95)")


# --------------------------------------------------------------------------- helpers
def _uses_baseline(args) -> bool:
    """True when the run uses the case's own reliefs (so they are validated with the case)."""
    if args.command == "optimize":
        return True  # the record compares with the baseline
    return bool(getattr(args, "baseline", False)) or (not getattr(args, "unmodified", False)
                                                      and not getattr(args, "design", None))


def _load_case(args):
    from .spec import load_case

    return cli_args.with_misalignment(load_case(args.case, baseline=_uses_baseline(args)), args)


def _load_designs(args, pair):
    """args.design -> Modifications (map, optimize); None means the baseline."""
    from .spec import Modifications, load_design

    if getattr(args, "unmodified", False):
        return Modifications(label="unmodified")
    d = getattr(args, "design", None)
    if d is None:
        return None
    if isinstance(d, list):
        if len(d) != 1:
            raise GearmodInputError("--design", f"{args.command} takes one design, got {len(d)}")
        d = d[0]
    return load_design(d, pair)


def _design_list(args, pair) -> list:
    """--baseline, --unmodified, --design FILE ... (in that order) as Modifications; none: the baseline."""
    from dataclasses import replace

    from .spec import Modifications, load_design

    out = []
    if getattr(args, "baseline", False):
        out.append(pair.baseline)
    if getattr(args, "unmodified", False):
        out.append(Modifications(label="unmodified"))
    from .spec_errors import ErrorCollector

    c = ErrorCollector()
    for f in getattr(args, "design", None) or []:
        with c:
            out.append(load_design(f, pair))
    c.check()
    if not out:
        out.append(pair.baseline)
    seen: dict[str, int] = {}
    labelled = []
    for m in out:  # unique labels: the comparison is keyed by them
        n = seen.get(m.label, 0)
        seen[m.label] = n + 1
        labelled.append(m if n == 0 else replace(m, label=f"{m.label}#{n + 1}"))
    return labelled


def _emit(args, doc: dict, text: str):
    if args.json:
        sys.stdout.write(dumps(doc, indent=1))  # strict JSON: a non-finite number is null
    else:
        sys.stdout.write(text.rstrip() + "\n")


def _out_dir(args):
    """``--out DIR`` as a Path (created), or None."""
    out = getattr(args, "out", None)
    if not out:
        return None
    from pathlib import Path

    from .paths import prepare_out_dir

    existed = Path(out).exists()
    path = prepare_out_dir(out)  # a file, device or uncreatable path: one line naming --out, status OS
    if not existed:  # refused input later leaves no empty folder behind (_drop_empty_out)
        args._created_out = path
    return path


def _drop_empty_out(args) -> None:
    """After an input error: remove the ``--out`` folder :func:`_out_dir` created if the run wrote nothing there."""
    path = getattr(args, "_created_out", None) if args is not None else None
    if path is not None:
        try:
            path.rmdir()  # only an empty folder
        except OSError:
            pass


def _figure_path(args, out, name: str):
    """--plot FILE, else DIR/<name>.png with --out DIR, else None (checked before the run)."""
    from .plots import _check_path

    if getattr(args, "plot", None):
        return _check_path(args.plot)
    if out is not None:
        return out / f"{name}.png"
    return None


def _case_digest(case) -> str | None:
    """sha256 of the CASE's canonical TOML as a report loads it (by name or spec, no flags: ``gearmod.report`` checks
    that the case it draws is the run's); None when the case loads only with the run's flags."""
    from .spec import case_digest

    try:
        return case_digest(case)
    except GearmodInputError:
        return None


def _write_doc(out, name: str, doc: dict) -> None:
    if out is not None:
        from .io import write_json

        doc["json_file"] = str(out / f"{name}.json")
        write_json(out / f"{name}.json", doc)


def _finish(doc: dict) -> None:
    """Exit status after the output is written (gearmod/exit_status.py): 4 infeasible, 5 outside validity."""
    from . import exit_status as es

    if doc.get("infeasible"):
        raise es.GearmodExit(es.INFEASIBLE, "no feasible result: " + "; ".join(doc.get("infeasible_reasons") or []))
    if doc.get("outside_validity"):
        raise es.GearmodExit(es.OUTSIDE_VALIDITY,
                             "outside the model's validity: " + "; ".join(doc.get("outside_validity_reasons") or []))


def _validity(docs) -> list[str]:
    """Reasons an analysis lies outside the model: kernel status flags, then calibration warnings."""
    reasons = []
    for d in docs:
        tag = f"{d['design']} at T1 = {d['torque_Nm']:.6g} N m"
        if d.get("status"):
            reasons.append(f"{tag}: {d['status_message']} (status {d['status']})")
        for w in d.get("model_warnings") or []:
            if w not in reasons:
                reasons.append(w)
    return reasons


# --------------------------------------------------------------------------- commands
def _wrap(head: str, text: str, width: int = 100) -> str:
    """``head`` then ``text`` wrapped at word boundaries to ``width`` columns, continuation lines indented."""
    import textwrap

    return textwrap.fill(text or "-", width=width, initial_indent=head, subsequent_indent=" " * len(head),
                         break_long_words=False, break_on_hyphens=False)


def cmd_cases(args):
    import tomllib
    from importlib import resources

    from .spec import builtin_cases

    cases = []
    for n in builtin_cases():  # name and source only: no geometry, no NumPy (start-up)
        data = tomllib.loads(resources.files("gearmod.cases").joinpath(f"{n}.toml").read_text(encoding="utf-8"))
        cases.append({"name": n, "source": data.get("source", "")})
    _emit(args, {"cases": cases},
          "\n".join(_wrap(f"{c['name']:16s} ", c["source"]) for c in cases))


def cmd_show(args):
    from .spec import case_to_toml, load_case

    if not args.json and not args.plot:  # TOML only: a built-in case needs no geometry (no NumPy)
        sys.stdout.write(case_to_toml(load_case(args.case, geometry=False)))
        return
    from .analysis import geometry_summary
    from .geometry import pair_geometry
    from .plots import plot_mesh

    pair = load_case(args.case)
    doc = geometry_summary(pair)
    if args.plot:
        doc["plot"] = str(plot_mesh(pair_geometry(pair), args.plot))
    if args.json:
        _emit(args, doc, "")
    else:
        sys.stdout.write(case_to_toml(pair))


def cmd_new_case(args):
    from pathlib import Path

    from .io import atomic_write_text
    from .new_case import new_case_toml

    out = Path(args.out)
    if out.suffix.lower() != ".toml":
        raise GearmodInputError("--out", f"{args.out}: use a .toml file name")
    if out.is_dir():  # --force replaces a file, never a folder
        raise GearmodInputError("--out", f"{args.out} is a folder: give a file name ending in .toml")
    if out.exists() and not args.force:
        raise GearmodInputError("--out", f"{args.out} exists (give --force to overwrite)")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():  # a file's folder is not created (as report --out FILE.html; docs/contract.md)
        raise GearmodInputError("--out", f"{parent} is not a folder" if parent.exists()
                                else f"folder {parent} does not exist")
    text = new_case_toml(teeth=args.teeth, module_mm=args.module, pressure_angle_deg=args.pressure_angle,
                         shift=args.shift, face_width_mm=args.face_width, torque_Nm=args.torque,
                         name=args.name or out.stem, backlash_mm=args.backlash, bore_diameter_mm=args.bore,
                         helix_angle_deg=args.helix_angle, hand=args.hand)
    try:
        atomic_write_text(out, text)
    except OSError as e:  # the error names the hidden temporary file: name the user's path and flag instead
        from .exit_status import OS, GearmodExit

        raise GearmodExit(OS, f"--out: cannot write {args.out}: {e.strerror or e}") from None
    if args.json:
        _emit(args, {"case_file": str(out), "toml": text}, "")
    else:
        sys.stdout.write(f"wrote {out} (check it with: gearmod analyze {out})\n")


_ROBUST = ("mean", "max")


def cmd_analyze(args):
    from .analysis import analyze
    from .contact import ContactModel, ContactSettings

    pair = _load_case(args)
    designs = _design_list(args, pair)
    torques = _torque_list(args)
    if args.draws is not None and args.scatter is None:
        raise GearmodInputError("--draws", "applies only with --scatter")
    if args.robust is not None and args.robust not in _ROBUST:
        raise GearmodInputError("--robust", f"must be mean or max, got {args.robust!r}")
    auto = args.slices == "auto"
    st = ContactSettings(samples=args.samples, stiffness=args.stiffness, slices=10 if auto else args.slices,
                         hertz=args.hertz, plane=args.plane, face_coupling=args.face_coupling)
    out = _out_dir(args)
    fig = _figure_path(args, out, "analyze")
    tried = None
    if auto:  # resolved once, on the first design at the first load (gearmod.slicing.auto_slices)
        from .slicing import auto_slices, check_resolved_size

        st, tried = auto_slices(pair, designs[0], torques[0], st)
        check_resolved_size(args, st.slices)
    model = None
    per_design = []
    for i, mods in enumerate(designs):
        docs = []
        for k, t in enumerate(torques):
            check = tried[-1] if tried and i == 0 and k == 0 else True
            d = analyze(pair, mods, torque_Nm=t, settings=st, model=model, slice_check=check)
            docs.append(d)
            if model is None:
                model = ContactModel(pair, st)
        per_design.append(docs)
    doc = _analyze_doc(per_design, args.robust)
    if tried is not None:
        doc["slices_auto"] = tried
    if args.scatter is not None:  # the first design under scatter (docs/contract.md#scatter)
        from .scatter import analyze_scatter

        doc.update(analyze_scatter(pair, designs[0], args.scatter, 200 if args.draws is None else args.draws,
                                   1 if args.seed is None else args.seed, settings=st, torque_Nm=torques[0]))
    if args.sensitivity:
        from .sensitivity import sensitivity

        doc["sensitivity"] = sensitivity(pair, designs[0], settings=st, torque_Nm=torques[0])
    if fig is not None:
        from .plots import plot_analysis

        doc["plot"] = str(plot_analysis(doc, fig, others=[d[0] for d in per_design[1:]]))
    doc["case_digest"] = _case_digest(args.case)
    if out is not None and designs[0] is not pair.baseline:  # the report draws this design's reliefs, not the
        from .io import atomic_write_text  # case's baseline of the same label (a design labelled "baseline")
        from .spec import design_to_toml

        atomic_write_text(out / "design.toml", design_to_toml(designs[0], pair.name))
    _write_doc(out, "analyze", doc)
    _emit(args, doc, _format_analyze(doc))
    _finish(doc)


def _analyze_doc(per_design, robust) -> dict:
    keys = ("torque_Nm", "ppte_um", "harmonic_objective_um", "k0_N_per_m", "max_contact_pressure_MPa",
            "extended_contact_load_fraction", "status", "slice_convergence")

    def one(docs):
        d = dict(docs[0])
        if len(docs) > 1:
            d["load_range"] = [{k: x[k] for k in keys} for x in docs]
            agg = {"aggregate": robust or "mean"}
            for k in ("ppte_um", "harmonic_objective_um"):
                vals = [x[k] for x in docs]
                agg[k] = max(vals) if agg["aggregate"] == "max" else sum(vals) / len(vals)
                agg[f"{k}_max"] = max(vals)
                agg[f"{k}_mean"] = sum(vals) / len(vals)
                agg[f"{k}_max_at_torque_Nm"] = docs[vals.index(max(vals))]["torque_Nm"]
            d["robust"] = agg
        return d

    designs = [one(docs) for docs in per_design]
    doc = dict(designs[0])
    if len(designs) > 1:
        doc["designs"] = designs
    reasons = _validity([x for docs in per_design for x in docs])
    numerical = []
    for x in (x for docs in per_design for x in docs):  # every design and load, tagged as _validity does
        numerical += [f"{x['design']} at T1 = {x['torque_Nm']:.6g} N m: {w}" for w in x["numerical_warnings"]]
    doc["numerical_warnings"] = numerical
    doc["outside_validity"] = bool(reasons)
    doc["outside_validity_reasons"] = reasons
    return doc


def _torque_list(args):
    t = torques_of(args)
    return list(t) if t else [None]


def _helical_lines(d: dict) -> list[str]:
    """The helical geometry lines of the analyze text (gearmod.analysis.format_helical_geometry)."""
    from .analysis import format_helical_geometry

    return format_helical_geometry(d)


def _format_analyze(d: dict) -> str:
    ra = d["roll_angles_deg"]
    lines = [
        f"case {d['case']}  design {d['design']}  T1 = {d['torque_Nm']:.2f} N m  (W = {d['normal_load_N']:.1f} N)",
        f"contact ratio {d['contact_ratio']:.4f}   operating pressure angle "
        f"{d['operating_pressure_angle_deg']:.3f} deg",
        f"backlash along LOA 2b = {d['backlash_loa_um']:.1f} um   equivalent mass {d['equivalent_mass_kg']:.4f} kg",
        *_helical_lines(d),
        "roll angles [deg]      form     SAP   LPSTC   pitch   HPSTC     tip",
    ]
    for w in ("pinion", "gear"):
        vals = "".join(f"{ra[w][k]:8.2f}" if ra[w][k] is not None else "       -"
                       for k in ("form", "sap", "lpstc", "pitch", "hpstc", "tip"))
        lines.append(f"  {w:18s}{vals}")
    ev = d["evaluation"] + (f", {d['samples_per_cycle']} samples" if d["samples_per_cycle"] else "")
    lines += [
        f"evaluation: {ev}; stiffness {d['stiffness_model']}, {d['slices']} slices, Hertz {d['hertz']}",
        f"PPTE {d['ppte_um']:.3f} um   STE mean {d['ste_mean_um']:.3f} um   harmonic objective "
        f"{d['harmonic_objective_um']:.4f} um",
        "STE harmonics 1..7 [um]: " + " ".join(f"{v:.4f}" for v in d["ste_harmonics_um"]),
        f"k0 {d['k0_N_per_m'] / 1e6:.2f} N/um   k p-p {d['k_pp_N_per_m'] / 1e6:.2f} N/um   "
        f"omega_n {d['omega_n_rad_per_s']:.0f} rad/s",
        f"mesh stiffness per face width {d['mesh_stiffness_per_width_N_per_mm_um']:.2f} N/(mm um)  (ISO 6336-1 B: "
        f"c' {d['iso6336_c_prime_N_per_mm_um']:.2f}, c_ga {d['iso6336_c_gamma_alpha_N_per_mm_um']:.2f})",
        f"bore diameters (assumption-sensitive): pinion {d['gears']['pinion']['bore_diameter_mm']:.1f} mm, "
        f"gear {d['gears']['gear']['bore_diameter_mm']:.1f} mm",
        f"max contact pressure {d['max_contact_pressure_MPa']:.0f} MPa   load in extended contact "
        f"{100 * d['extended_contact_load_fraction']:.2f} %   status: {d['status_message']}",
    ]
    if "face_load_factor_KHbeta" in d:
        iso = d.get("face_load_factor_KHbeta_iso6336_C")
        inp = d["iso6336_C_inputs"]
        lines.append(f"face load factor K_Hbeta {d['face_load_factor_KHbeta']:.4f} (cycle mean; instantaneous "
                     f"max {d['face_load_factor_KHbeta_instant_max']:.4f})   misalignment f_ma "
                     f"{d['misalignment_um']:.2f} um")
        lines.append(f"  ISO 6336-1 method C: K_Hbeta {iso:.4f} ({inp['branch']}) from F_m/b "
                     f"{inp['F_m_per_b_N_per_mm']:.1f} N/mm, F_betax {inp['F_betax_um']:.2f} um, f_sh 0, y_beta 0, "
                     f"F_betay {inp['F_betay_um']:.2f} um, c_gamma_beta {inp['c_gamma_beta_N_per_mm_um']:.2f} "
                     f"N/(mm um) (0.85 x {inp['c_gamma_alpha_N_per_mm_um']:.2f})")
        w = d["face_load_per_width"]
        lines.append("  load per face width, cycle mean [N/mm] at z [mm]: "
                     + " ".join(f"{z:.1f}:{v:.0f}" for z, v in zip(w["z_mm"], w["w_mean_N_per_mm"], strict=True)))
    for w in d.get("model_warnings", []):
        lines.append(f"warning: {w}")
    conv = d.get("slice_convergence") or {}
    if conv.get("checked"):
        lines.append(f"slice check: PPTE {conv['ppte_um_check']:.3f} um at {conv['slices_check']} slices (step "
                     f"{conv['ppte_step_um']:+.3f} um, tolerance {conv['tolerance_um']:.3f} um: "
                     f"{'converged' if conv['converged'] else 'NOT converged'}), k0 step "
                     f"{100 * conv['k0_step_rel']:+.3f} %" + ("   (--slices auto)" if d.get("slices_auto") else ""))
    elif conv:
        lines.append(f"slice check: not made ({conv['reason']})")
    for w in d.get("numerical_warnings", []):
        lines.append(f"warning: {w}")
    from .compliance.accuracy import text_lines

    lines.extend(text_lines(d.get("fast_model_accuracy") or {}))
    for r in d.get("load_range", []):
        lines.append(f"  T1 {r['torque_Nm']:9.2f} N m: PPTE {r['ppte_um']:.3f} um, harmonics "
                     f"{r['harmonic_objective_um']:.4f} um, max pressure {r['max_contact_pressure_MPa']:.0f} MPa"
                     + ("" if not r.get("status") else "  OUTSIDE THE MODEL"))
    if d.get("robust"):
        lines.append(_robust_line(d["robust"], len(d["load_range"])))
    if d.get("designs"):
        lines.append("comparison of designs (first load):")
        lines.append(f"  {'design':16s} {'PPTE [um]':>10s} {'harmonic [um]':>14s} {'k0 [N/um]':>10s} "
                     f"{'p_max [MPa]':>12s}" + (f" {'robust PPTE [um]':>17s}" if d.get("robust") else "")
                     + "  status")
        for x in d["designs"]:
            rob = f" {x['robust']['ppte_um']:17.3f}" if x.get("robust") else ""
            lines.append(f"  {str(x['design'])[:16]:16s} {x['ppte_um']:10.3f} {x['harmonic_objective_um']:14.4f} "
                         f"{x['k0_N_per_m'] / 1e6:10.2f} {x['max_contact_pressure_MPa']:12.0f}{rob}  "
                         f"{x['status_message']}")
    if d.get("outside_validity"):
        lines.append("OUTSIDE THE MODEL'S VALIDITY (exit status 5):")
        lines += [f"  - {r}" for r in d["outside_validity_reasons"]]
    lines += _format_extras(d)
    if "plot" in d:
        lines.append(f"figure: {d['plot']}")
    if d.get("json_file"):
        lines.append(f"JSON: {d['json_file']}")
    return "\n".join(lines)


def _robust_line(r: dict, n: int) -> str:
    return (f"over {n} loads ({r['aggregate']}): PPTE {r['ppte_um']:.3f} um, harmonic objective "
            f"{r['harmonic_objective_um']:.4f} um   [PPTE max {r['ppte_um_max']:.3f} um at T1 = "
            f"{r['ppte_um_max_at_torque_Nm']:.2f} N m, mean {r['ppte_um_mean']:.3f} um]")


def _g4(v) -> str:
    """``v`` as %.4g, or "n/a" for a value the sensitivity could not give (a step outside the domain,
    e.g. the backward step of a lead-modification depth of 0)."""
    return "n/a" if v is None else f"{v:.4g}"


def _format_extras(d: dict) -> list:
    """Lines of the scatter and sensitivity keys (gearmod.scatter, gearmod.sensitivity)."""
    out = []
    if "scatter" in d:
        sc, p, h = d["scatter"], d["scatter_ppte_um"], d["scatter_harmonic_objective_um"]
        out.append(f"scatter {sc['spec']} ({sc['draws']} draws, seed {sc['seed']}, {sc['variants']} variants, "
                   f"{sc['flagged_draws']} flagged):")
        if p["mean"] is not None:
            out.append(f"  PPTE mean {p['mean']:.3f}  q50 {p['q50']:.3f}  q95 {p['q95']:.3f}  max {p['max']:.3f} um")
            out.append(f"  harmonic objective mean {h['mean']:.4f}  q95 {h['q95']:.4f} um")
    if "sensitivity" in d:
        out.append("sensitivity of PPTE (central difference; one-sided - / + where they differ):")
        for name, e in d["sensitivity"].items():
            side = "" if e["smooth"] else f"   (- {_g4(e['backward'])}, + {_g4(e['forward'])})"
            out.append(f"  {name:24s} {_g4(e['central']):>10s} {e['unit']}{side}")
    return out


def cmd_map(args):
    from .problems import cli as prob_cli

    digest = _case_digest(args.case)
    args.case = _load_case(args)
    args.design = _load_designs(args, args.case)
    out = _out_dir(args)
    fig = _figure_path(args, out, "map")
    if fig is not None:
        args.plot = str(fig)
    doc = prob_cli.run_map(args)
    doc["case_digest"] = digest
    _write_doc(out, "map", doc)
    _emit(args, doc, prob_cli.format_map(doc))
    _finish(doc)


def cmd_optimize(args):
    from .problems import cli as prob_cli

    args.case = _load_case(args)
    args.design = _load_designs(args, args.case)
    doc = prob_cli.run_optimize(args)
    _emit(args, doc, prob_cli.format_optimize(doc))
    _finish(doc)


def cmd_dynamics(args):
    from .contact import ContactSettings
    from .dynamics import cli as dyn_cli
    from .dynamics.inputs import dynamic_inputs

    pair = _load_case(args)
    designs = _design_list(args, pair)
    nh = args.harmonics if args.harmonics is not None else pair.dynamic_harmonics
    samples = args.samples or max(20, 2 * nh + 1)
    if args.samples and args.harmonics is None and nh > (samples - 1) // 2:  # the user's --samples is the short one
        raise GearmodInputError("--samples", f"{samples} samples resolve at most {(samples - 1) // 2} harmonics; the "
                                             f"case's {nh} need --samples >= {2 * nh + 1} (or give --harmonics)")
    torque = args.torque
    st = ContactSettings(samples=samples, stiffness=args.stiffness, face_coupling=args.face_coupling,
                         slices=args.slices if isinstance(args.slices, int) else 10)
    tried = None
    if args.slices == "auto":  # resolved once, on the first design (gearmod.slicing.auto_slices)
        from .slicing import auto_slices, check_resolved_size

        st, tried = auto_slices(pair, designs[0], torque, st)
        check_resolved_size(args, st.slices)
    out = _out_dir(args)
    fig = _figure_path(args, out, "af")
    if fig is not None:
        args.plot = str(fig)
    inputs = [dynamic_inputs(pair, d, n_harmonics=nh, samples=samples, torque_Nm=torque, settings=st,
                             label=d.label if d is not None else "baseline") for d in designs]
    t0 = time.perf_counter()
    args.title = pair.name
    doc = dyn_cli.run(args, inputs)
    doc["case"] = pair.name
    doc["face_coupling"] = st.face_coupling
    doc["slices"] = st.n_slices
    if tried is not None:
        doc["slices_auto"] = tried
    doc.setdefault("seconds", time.perf_counter() - t0)
    from .slicing import check_designs  # the static STE of each design at 2S (docs/theory.md#slice-convergence)

    checks, doc["numerical_warnings"] = check_designs(pair, designs, torque, st)
    doc["slice_convergence"] = checks[0]
    for entry, conv in zip(doc.get("designs") or [], checks, strict=False):
        if isinstance(entry, dict):
            entry["slice_convergence"] = conv
    doc["case_digest"] = _case_digest(args.case)
    _write_doc(out, "dynamics", doc)
    text = dyn_cli.format_summary(doc, table=getattr(args, "table", False))
    _emit(args, doc, "\n".join([text.rstrip(), *(f"warning: {w}" for w in doc["numerical_warnings"])]))


def cmd_report(args):
    from .report import cmd_report as run

    run(args)


COMMANDS = {"cases": cmd_cases, "show": cmd_show, "new-case": cmd_new_case, "analyze": cmd_analyze,
            "map": cmd_map, "optimize": cmd_optimize, "dynamics": cmd_dynamics, "report": cmd_report}


def _one_line(text) -> str:
    return " ".join(str(text).splitlines())  # ONE line: a key may hold \r, \v, \x1c, \u2028 ... (issue 8)


_DYNAMIC_FLAGS = {"dyn_rpm": "--rpm", "dyn_omega": "--omega", "dyn_points": "--points", "dyn_metric": "--metric",
                  "dyn_harmonics": "--harmonics", "dyn_zeta": "--zeta"}


#: the optimisers that start from a design (``optimize --design``: problems/algorithms.py builds the others without)
_START_DESIGN_ALGORITHMS = ("sweep", "cmaes")


def _check_flags_apply(args) -> None:
    """A flag written on the command line that the run would not use is refused, not ignored: ``--robust``
    without ``--torques``, ``dynamics --torques/--robust`` (a sweep is at one load, ``--torque``),
    ``optimize``'s dynamic-objective options without ``--objective dynamic``, ``optimize --design`` with an
    algorithm that takes no start design, ``--generations`` with ``--evals``, ``dynamics --sigma`` with ``--smoothing
    exact``, and an empty ``--out`` (docs/contract.md)."""
    given = getattr(args, "_given", frozenset())
    if args.command == "dynamics":
        for dest, flag in (("torques", "--torques"), ("robust", "--robust")):
            if dest in given:
                raise GearmodInputError(flag, "does not apply to dynamics: a speed sweep is at one load (--torque)")
    elif "robust" in given and "torques" not in given:
        raise GearmodInputError("--robust", "applies only with --torques (it aggregates over the loads)")
    if args.command == "optimize" and "resume" not in given and getattr(args, "objective", None) != "dynamic":
        for dest, flag in _DYNAMIC_FLAGS.items():
            if dest in given:
                raise GearmodInputError(flag, "applies only with --objective dynamic")
    if args.command == "optimize" and "resume" not in given:
        alg = getattr(args, "algorithm", None) or "ga"
        if "design" in given and alg not in _START_DESIGN_ALGORITHMS:
            raise GearmodInputError("--design", f"is the start design of {' and '.join(_START_DESIGN_ALGORITHMS)}; "
                                                f"--algorithm {alg} does not start from a design")
        if "generations" in given and "evals" in given:
            raise GearmodInputError("--generations", "give --generations or --evals, not both (one budget)")
    if args.command == "dynamics" and "sigma" in given and getattr(args, "smoothing", None) == "exact":
        raise GearmodInputError("--sigma", "sets the tanh smoothing; --smoothing exact has none")
    if "out" in given and getattr(args, "out", None) == "":
        raise GearmodInputError("--out", "is empty (give a path, or leave --out out for the default)")


#: the path options whose paths the JSON results name (json_file, plot, out_dir, case_file, report ...)
_NAMED_PATHS = (("out", "--out"), ("plot", "--plot"), ("resume", "--resume"))


def _check_paths_first(args) -> None:
    """Size flags (gearmod.limits), --plot and --out of every command are checked before any computation;
    a path the results name must be valid UTF-8 (gearmod.paths.check_utf8_path)."""
    from .limits import check_size_flags
    from .paths import check_plot_path, check_utf8_path

    named = list(_NAMED_PATHS)
    if args.command == "report" and not getattr(args, "out", None):  # the report is RUN_DIR/report.html
        named.append(("run_dir", "RUN_DIR"))
    for dest, flag in named:
        if getattr(args, dest, None):
            check_utf8_path(getattr(args, dest), flag)
    check_size_flags(args)
    if getattr(args, "plot", None):
        check_plot_path(args.plot)
    out = getattr(args, "out", None)
    if out and args.command == "report":  # report's --out is the FILE.html it writes: an existing file is replaced
        from .report.run import check_out_path

        check_out_path(out, getattr(args, "run_dir", None) or ".")
    elif out and args.command != "new-case":  # new-case's --out is the spec FILE it writes
        if "\x00" in str(out):
            raise GearmodInputError("--out", "the path contains a NUL character")
        from pathlib import Path

        if Path(out).exists() and not Path(out).is_dir():
            from .exit_status import OS, GearmodExit

            raise GearmodExit(OS, f"--out: {out} exists and is not a folder")


def _quiet_stdout() -> None:
    """After a failed write to stdout (closed pipe, /dev/full) send the rest to /dev/null, so that the
    interpreter's final flush does not fail again (Python docs, "Note on SIGPIPE")."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # captured stdout (tests): nothing to redirect
        pass


def given_dests(parser: argparse.ArgumentParser, argv: list[str]) -> frozenset[str]:
    """The destinations of the options written on the command line (a flag given at its parser
    default included), so that ``--resume`` can check them (problems.identity.check_resume_flags).
    Resolves ``--flag=value`` and unique prefixes as argparse does; values are not options."""
    p = parser
    for a in parser._actions:  # the sub-command's own parser holds its options
        if isinstance(a, argparse._SubParsersAction):
            p = next((a.choices[t] for t in argv if t in a.choices), parser)
    opts = p._option_string_actions
    dests = set()
    for tok in argv:
        if tok == "--":
            break
        if not tok.startswith("--"):
            continue
        name = tok.split("=", 1)[0]
        act = opts.get(name)
        if act is None:
            hits = [k for k in opts if k.startswith(name)]
            act = opts[hits[0]] if len(hits) == 1 else None
        if act is not None:
            dests.add(act.dest)
    return frozenset(dests)


def _internal(e: BaseException) -> int:
    """A bug: one line asking for a report (GEARMOD_DEBUG=1 re-raises, showing the traceback)."""
    import os

    from .exit_status import INTERNAL

    if os.environ.get("GEARMOD_DEBUG"):
        raise e
    sys.stderr.write(f"gearmod: internal error ({type(e).__name__}: {_one_line(e)[:300]}); please report it "
                     "(GEARMOD_DEBUG=1 shows the traceback)\n")
    return INTERNAL


def _as_given(e: GearmodInputError, args) -> GearmodInputError:
    """``e`` naming the flag the user gave: the library checks a load as ``--torque`` (one torque), so an error on
    one of ``--torques A,B,...`` names ``--torques``."""
    if e.field == "--torque" and getattr(args, "torques", None) not in (None, ""):
        return GearmodInputError("--torques", e.reason)
    return e


class _StatusSafeStderr:
    """stderr for the length of :func:`main`: a write that fails (stderr closed, ``2>/dev/full``) is dropped, so the
    exit status still says what happened (a script that reads only the status is not misled by an exit 1)."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except (OSError, ValueError):  # closed or full: nothing more can be said there
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except (OSError, ValueError):
            pass

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _raise_interrupt(signum, frame):  # noqa: ARG001 - the signal module's handler signature
    """SIGTERM as Ctrl-C: the same path out (checkpoint kept, worker pools closed, exit 130)."""
    raise KeyboardInterrupt


def main(argv=None) -> int:
    """Entry point of ``gearmod`` and ``python -m gearmod``; returns the exit status (gearmod.exit_status).

    For its length SIGTERM is handled as SIGINT (docs/contract.md: both exit 130, a resumable run keeping its
    checkpoint; worker processes are spawned, so they keep the default handlers), stderr writes cannot fail
    (:class:`_StatusSafeStderr`) and a closed stdout (file descriptor 1 not open) is refused before anything runs, as
    an OS error (exit 3)."""
    import os
    import signal
    import threading

    from .exit_status import OS

    keep_err, keep_term = sys.stderr, None
    sys.stderr = _StatusSafeStderr(sys.stderr if sys.stderr is not None else open(os.devnull, "w"))  # noqa: SIM115
    try:
        if threading.current_thread() is threading.main_thread():
            keep_term = signal.signal(signal.SIGTERM, _raise_interrupt)
        if sys.stdout is None:
            sys.stderr.write("gearmod: error: stdout: closed (file descriptor 1 is not open)\n")
            return OS
        return _main(argv)
    finally:
        if keep_term is not None:
            signal.signal(signal.SIGTERM, keep_term)
        sys.stderr = keep_err


def _main(argv=None) -> int:
    """:func:`main` without its stream and signal set-up."""
    from .exit_status import INPUT, INTERRUPTED, OS

    args = None
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        args._given = given_dests(parser, sys.argv[1:] if argv is None else list(argv))
        if not args.command:
            parser.print_help(sys.stderr)
            return INPUT
        _check_paths_first(args)
        _check_flags_apply(args)
        COMMANDS[args.command](args)
        try:
            sys.stdout.flush()  # a full disk or closed stdout is an OS error, not an exit-time traceback
        except BrokenPipeError:
            _quiet_stdout()
        except OSError as e:
            _quiet_stdout()
            sys.stderr.write(f"gearmod: error: stdout: {e.strerror or e}\n")
            return OS
        return 0
    except SpecErrors as e:  # every error of a spec at once: one line each
        _drop_empty_out(args)
        for x in e.errors:
            sys.stderr.write(f"gearmod: error: {_one_line(x)}\n")
        return INPUT
    except GearmodInputError as e:
        _drop_empty_out(args)
        sys.stderr.write(f"gearmod: error: {_one_line(_as_given(e, args))}\n")
        return INPUT
    except GearmodExit as e:  # outputs written; the status says infeasible / outside validity (exit_status.py)
        if e.message:
            prefix = "gearmod: error: " if e.status in (INPUT, OS) else "gearmod: "
            sys.stderr.write(f"{prefix}{_one_line(e.message)}\n")
        return e.status
    except SystemExit as e:  # argparse --help / --version: main(argv) returns the status, never raises
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    except KeyboardInterrupt:
        sys.stderr.write("gearmod: interrupted\n")
        return INTERRUPTED
    except BrokenPipeError:
        _quiet_stdout()
        return 0
    except ImportError as e:  # the compiled kernel missing or stale (an installation error): the fix, one line
        from ._ext import KernelNotBuilt

        if not isinstance(e, KernelNotBuilt):
            return _internal(e)
        sys.stderr.write(f"gearmod: error: {_one_line(e)}\n")
        return OS
    except OSError as e:  # an OS / output error: one line naming the path, its own status
        import errno

        # an error of a descriptor names no file: it is stdout's only if a write to stdout can give it
        # (a full disk or device, a closed descriptor), not e.g. ftruncate's EINVAL or a timed-out socket
        on_stdout = e.filename is None and e.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO,
                                                       errno.EBADF, errno.EPIPE)
        where = e.filename if e.filename is not None else ("stdout" if on_stdout else "operating-system error")
        if on_stdout:
            _quiet_stdout()
        sys.stderr.write(f"gearmod: error: {_one_line(where)}: {_one_line(e.strerror or e)}\n")
        return OS
    except MemoryError:
        sys.stderr.write("gearmod: error: out of memory (reduce --samples, --pop, --points or --harmonics)\n")
        return OS
    except Exception as e:  # a bug: one line asking for a report; GEARMOD_DEBUG=1 shows the traceback
        return _internal(e)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
