"""The ``gearmod`` command line (docs/contract.md).

Human-readable output by default; ``--json`` prints one JSON document on stdout and
nothing else there (progress bars go to stderr). Bad input ends with exit status 2 and
one line ``gearmod: error: <field>: <reason>`` on stderr.
"""

from __future__ import annotations

import argparse
import sys
import time

from . import __version__
from .cli_args import torques_of
from .errors import GearmodInputError
from .io import dumps


class _Parser(argparse.ArgumentParser):
    """argparse with the one-line error contract."""

    def error(self, message):  # noqa: D401 - argparse hook
        raise GearmodInputError(self.prog.split()[-1] if " " in self.prog else "arguments", message)


def _common(p: argparse.ArgumentParser, *, case=True, design=True, torque=True, multi_design=False):
    if case:
        p.add_argument("case", metavar="CASE", help="built-in case name or path to a TOML spec")
    if torque:
        p.add_argument("--torque", type=float, default=None, metavar="NM", help="pinion torque [N m]")
        p.add_argument("--torques", default=None, metavar="A,B,...", help="load list [N m]")
        p.add_argument("--robust", default=None, metavar="mean|max", help="aggregate over --torques")
    p.add_argument("--samples", type=int, default=None, metavar="M",
                   help="the method's M samples per mesh cycle (default: converged evaluation)")
    p.add_argument("--stiffness", default="analytical", metavar="analytical|fe")
    if design:
        g = p.add_mutually_exclusive_group()
        g.add_argument("--design", action="append" if multi_design else "store", default=None, metavar="FILE",
                       help="DESIGN file (TOML)" + (" (repeatable)" if multi_design else ""))
        g.add_argument("--baseline", action="store_true", help="the case's own modifications (default)")
        g.add_argument("--unmodified", action="store_true", help="no modifications")
    p.add_argument("--seed", type=int, default=None, metavar="S")
    p.add_argument("--out", default=None, metavar="DIR", help="directory for files, figures, checkpoints")
    p.add_argument("--plot", default=None, metavar="FILE.png")
    p.add_argument("--json", action="store_true", help="print one JSON document on stdout")


def build_parser() -> argparse.ArgumentParser:
    from .dynamics import cli as dyn_cli
    from .problems import cli as prob_cli

    ap = _Parser(prog="gearmod", description="Spur-gear profile-modification design (gearmod)")
    ap.add_argument("--version", action="version", version=f"gearmod {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=_Parser)
    p = sub.add_parser("cases", help="list the built-in cases")
    p.add_argument("--json", action="store_true")
    p = sub.add_parser("show", help="print a case as an editable TOML spec")
    p.add_argument("case", metavar="CASE")
    p.add_argument("--plot", default=None, metavar="FILE.png", help="meshing teeth with contact landmarks")
    p.add_argument("--json", action="store_true", help="geometry summary as JSON instead of TOML")
    p = sub.add_parser("analyze", help="geometry, STE and mesh stiffness over one mesh cycle")
    _common(p)
    p.add_argument("--slices", type=int, default=10, metavar="S", help="face slices (default 10)")
    p.add_argument("--hertz", default="weber", metavar="weber|constant")
    p.add_argument("--plane", default="strain", metavar="strain|stress", help="tooth beam model (default strain)")
    _scatter_arguments(p, sensitivity=True)
    p = sub.add_parser("map", help="two-parameter design map or Harris map")
    _common(p)
    prob_cli.add_map_arguments(p)
    _scatter_arguments(p)
    p = sub.add_parser("optimize", help="design optimisation (pymoo)")
    _common(p)
    prob_cli.add_optimize_arguments(p)
    p = sub.add_parser("dynamics", help="amplitude-frequency diagram of the dynamic model")
    _common(p, multi_design=True)
    dyn_cli.add_arguments(p)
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
def _load_designs(args, pair):
    """args.design -> Modifications (or list for dynamics); None means the baseline."""
    from .spec import Modifications, load_design

    if getattr(args, "unmodified", False):
        return Modifications(label="unmodified")
    d = getattr(args, "design", None)
    if d is None:
        return None
    if isinstance(d, list):
        return [load_design(f, pair) for f in d]
    return load_design(d, pair)


def _emit(args, doc: dict, text: str):
    if args.json:
        sys.stdout.write(dumps(doc, indent=1))  # strict JSON: a non-finite number is null
    else:
        sys.stdout.write(text.rstrip() + "\n")


# --------------------------------------------------------------------------- commands
def cmd_cases(args):
    from .spec import builtin_cases, load_case

    cases = [{"name": n, "source": load_case(n).source} for n in builtin_cases()]
    _emit(args, {"cases": cases}, "\n".join(f"{c['name']:16s} {c['source'][:90]}" for c in cases))


def cmd_show(args):
    from .analysis import geometry_summary
    from .geometry import pair_geometry
    from .plots import plot_mesh
    from .spec import case_to_toml, load_case

    pair = load_case(args.case)
    doc = geometry_summary(pair)
    if args.plot:
        doc["plot"] = str(plot_mesh(pair_geometry(pair), args.plot))
    if args.json:
        _emit(args, doc, "")
    else:
        sys.stdout.write(case_to_toml(pair))


def cmd_analyze(args):
    from .analysis import analyze
    from .contact import ContactSettings
    from .plots import plot_analysis
    from .spec import load_case

    pair = load_case(args.case)
    mods = _load_designs(args, pair)
    if mods is None:
        mods = pair.baseline
    torques = _torque_list(args)
    st = ContactSettings(samples=args.samples, stiffness=args.stiffness, slices=args.slices, hertz=args.hertz,
                         plane=args.plane)
    if args.plot:
        from .plots import _check_path

        _check_path(args.plot)
    docs = [analyze(pair, mods, torque_Nm=t, settings=st) for t in torques]
    doc = docs[0]
    if len(docs) > 1:
        doc = dict(docs[0])
        doc["load_range"] = [{k: d[k] for k in ("torque_Nm", "ppte_um", "harmonic_objective_um", "k0_N_per_m",
                                                "max_contact_pressure_MPa", "extended_contact_load_fraction")}
                             for d in docs]
    if args.draws is not None and args.scatter is None:
        raise GearmodInputError("--draws", "applies only with --scatter")
    if args.scatter is not None:
        from .scatter import analyze_scatter

        doc.update(analyze_scatter(pair, mods, args.scatter, 200 if args.draws is None else args.draws,
                                   1 if args.seed is None else args.seed, settings=st, torque_Nm=torques[0]))
    if args.sensitivity:
        from .sensitivity import sensitivity

        doc["sensitivity"] = sensitivity(pair, mods, settings=st, torque_Nm=torques[0])
    if args.plot:
        doc["plot"] = str(plot_analysis(docs[0], args.plot))
    _emit(args, doc, _format_analyze(doc))


def _torque_list(args):
    t = torques_of(args)
    return list(t) if t else [None]


def _format_analyze(d: dict) -> str:
    ra = d["roll_angles_deg"]
    lines = [
        f"case {d['case']}  design {d['design']}  T1 = {d['torque_Nm']:.2f} N m  (W = {d['normal_load_N']:.1f} N)",
        f"contact ratio {d['contact_ratio']:.4f}   operating pressure angle "
        f"{d['operating_pressure_angle_deg']:.3f} deg",
        f"backlash along LOA 2b = {d['backlash_loa_um']:.1f} um   equivalent mass {d['equivalent_mass_kg']:.4f} kg",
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
    for w in d.get("model_warnings", []):
        lines.append(f"warning: {w}")
    for r in d.get("load_range", []):
        lines.append(f"  T1 {r['torque_Nm']:9.2f} N m: PPTE {r['ppte_um']:.3f} um, harmonics "
                     f"{r['harmonic_objective_um']:.4f} um")
    lines += _format_extras(d)
    if "plot" in d:
        lines.append(f"figure: {d['plot']}")
    return "\n".join(lines)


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
            side = "" if e["smooth"] else f"   (- {e['backward']:.4g}, + {e['forward']:.4g})"
            out.append(f"  {name:24s} {e['central']:10.4g} {e['unit']}{side}")
    return out


def cmd_map(args):
    from .problems import cli as prob_cli
    from .spec import load_case

    args.case = load_case(args.case)
    args.design = _load_designs(args, args.case)
    doc = prob_cli.run_map(args)
    _emit(args, doc, prob_cli.format_map(doc))


def cmd_optimize(args):
    from .problems import cli as prob_cli
    from .spec import load_case

    args.case = load_case(args.case)
    args.design = _load_designs(args, args.case)
    doc = prob_cli.run_optimize(args)
    _emit(args, doc, prob_cli.format_optimize(doc))


def cmd_dynamics(args):
    from .contact import ContactSettings
    from .dynamics import cli as dyn_cli
    from .dynamics.inputs import dynamic_inputs
    from .spec import load_case

    pair = load_case(args.case)
    designs = _load_designs(args, pair)
    if designs is None:
        designs = [pair.baseline]
    elif not isinstance(designs, list):
        designs = [designs]
    nh = args.harmonics if args.harmonics is not None else pair.dynamic_harmonics
    samples = args.samples or max(20, 2 * nh + 1)
    torque = args.torque
    st = ContactSettings(samples=samples, stiffness=args.stiffness)
    if args.plot:
        from .plots import _check_path

        _check_path(args.plot)
    inputs = [dynamic_inputs(pair, d, n_harmonics=nh, samples=samples, torque_Nm=torque, settings=st,
                             label=d.label if d is not None else "baseline") for d in designs]
    t0 = time.perf_counter()
    doc = dyn_cli.run(args, inputs)
    doc["case"] = pair.name
    doc.setdefault("seconds", time.perf_counter() - t0)
    _emit(args, doc, _format_dynamics(doc))


def _format_dynamics(doc: dict) -> str:
    pts = doc.get("points", [])
    lines = [f"case {doc['case']}  omega_n {doc.get('omega_n_rad_per_s', float('nan')):.0f} rad/s  "
             f"zeta {doc.get('zeta')}  {len(pts)} points  {doc.get('seconds', 0):.1f} s"]
    lines.append(f"{'design':14s} {'dir':12s} {'rpm':>9s} {'Omega':>7s} {'semi-amp':>9s} {'loss':>6s} "
                 f"{'back':>6s} {'DF':>6s} ok")
    for q in pts:
        amp = q["semi_amplitude"] if q["semi_amplitude"] is not None else float("nan")
        lines.append(f"{str(q['design'])[:14]:14s} {q['direction'][:12]:12s} {q['rpm'] or 0:9.0f} "
                     f"{q['Omega']:7.4f} {amp:9.4f} "
                     f"{q['contact_loss_fraction'] or 0:6.3f} {q['backside_fraction'] or 0:6.3f} "
                     f"{q['dynamic_factor'] if q['dynamic_factor'] is not None else float('nan'):6.3f} "
                     f"{'y' if q['success'] else 'FAIL ' + str(q['message'])}")
    if doc.get("plot"):
        lines.append(f"figure: {doc['plot']}")
    return "\n".join(lines)


COMMANDS = {"cases": cmd_cases, "show": cmd_show, "analyze": cmd_analyze, "map": cmd_map,
            "optimize": cmd_optimize, "dynamics": cmd_dynamics}


def main(argv=None) -> int:
    """Entry point of ``gearmod`` and ``python -m gearmod``; returns the exit status."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not args.command:
            parser.print_help(sys.stderr)
            return 2
        COMMANDS[args.command](args)
        return 0
    except GearmodInputError as e:
        msg = " ".join(str(e).splitlines())  # ONE line: a key may hold \r, \v, \x1c, \u2028 ... (issue 8)
        sys.stderr.write(f"gearmod: error: {msg}\n")
        return 2
    except SystemExit as e:  # argparse --help / --version: main(argv) returns the status, never raises
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    except KeyboardInterrupt:
        sys.stderr.write("gearmod: interrupted\n")
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
