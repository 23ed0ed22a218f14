"""The ``gearmod dynamics`` sub-command: options and execution (docs/contract.md).

The main CLI adds CASE, ``--design`` (repeatable), ``--torque``, ``--json``, ``--plot`` and ``--out``,
turns the case and designs into a list of :class:`DynamicInputs`, then calls :func:`run`, and fills in
``"case"`` of the returned JSON document. Bad option values raise :class:`GearmodInputError` naming
the option.

Methods: ``sweep`` (upward/downward speed sweeps, ``stable`` null), ``continuation`` (period-one
branches by pseudo-arclength continuation, ``direction`` "continuation", ``stable`` from the Floquet
multipliers), ``both``.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence

import numpy as np

from ..cli_args import (
    DEFAULT_OMEGA,
    DYNAMICS_METHODS,
    DYNAMICS_SWEEPS,
    add_dynamics_arguments,
    parse_range,  # noqa: F401 - re-exported: the one parser of A:B ranges
)
from ..errors import GearmodInputError
from .inputs import DynamicInputs
from .model import DynamicModel
from .orbits import continuation
from .sweep import check_speeds, run_sweeps

METHODS = DYNAMICS_METHODS
SWEEPS = DYNAMICS_SWEEPS


def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``dynamics`` options (not CASE/--design/--json/--plot/--out/--torque: the main CLI's).

    Defined in :mod:`gearmod.cli_args` (built without NumPy or CasADi, for the CLI's start-up)."""
    return add_dynamics_arguments(parser)


NO_BACKLASH = ("the pair has no backlash (j_t = 0 from the tooth thicknesses and the centre distance): the "
               "dynamic model needs a backlash b > 0")
_FIELD_TO_OPTION = {"zeta": "--zeta", "sigma_per_m": "--sigma", "n_harmonics": "--harmonics",
                    "smoothing": "--smoothing"}


def build_models(args, inputs_list: Sequence[DynamicInputs]) -> list[DynamicModel]:
    """One :class:`DynamicModel` per design; model-setting errors name the CLI option."""
    models = []
    for inp in inputs_list:
        try:
            models.append(DynamicModel(inp, zeta=args.zeta, sigma_per_m=args.sigma,
                                       n_harmonics=args.harmonics, smoothing=args.smoothing))
        except GearmodInputError as exc:
            if exc.field == "backlash_half_m":  # the user's field, not the model's (issue 12)
                raise GearmodInputError("pair.centre_distance_mm", NO_BACKLASH) from exc
            if exc.field in _FIELD_TO_OPTION:
                raise GearmodInputError(_FIELD_TO_OPTION[exc.field], exc.reason) from exc
            if exc.field == "stiffness" and "ripple" in exc.reason:  # the k(θ) series of this torque and design
                raise GearmodInputError("--torque/--harmonics", f"the mesh stiffness of this torque and design: "
                                        f"{exc.reason} (a torque at which the teeth stay in contact, or fewer "
                                        "--harmonics)") from exc
            raise
    return models


def run(args, inputs_list: Sequence[DynamicInputs]) -> dict:
    """Run the sweeps and/or the continuation for each design; write the plot if ``args.plot`` is set.

    Returns the ``dynamics --json`` document: {"case": None (the caller's), "omega_n_rad_per_s" (of the
    first design), "zeta", "points": [...], "seconds", "designs": [per-design ω_n, T̄, σ̄, harmonics,
    fold Ω], "plot"}.
    """
    t0 = time.perf_counter()
    if not inputs_list:
        raise GearmodInputError("--design", "no design to analyse")
    if int(args.points) < 2:
        raise GearmodInputError("--points", f"must be >= 2, got {args.points}")
    if args.rpm is not None and getattr(args, "omega", None) is not None:
        raise GearmodInputError("--rpm", "give either --rpm or --omega, not both")
    models = build_models(args, inputs_list)
    if args.rpm is not None:
        lo, hi = parse_range(args.rpm, "--rpm")
        rpm = np.linspace(lo, hi, int(args.points))
        grids = [m.omega_from_rpm(rpm) for m in models]
        for g in grids:
            check_speeds(g, "--rpm", rpm)
    else:
        lo, hi = parse_range(args.omega, "--omega") if args.omega is not None else DEFAULT_OMEGA
        grids = [np.linspace(lo, hi, int(args.points)) for _ in models]
        check_speeds(grids[0], "--omega")
    progress = not getattr(args, "no_progress", False)
    directions = ("up", "down") if args.sweep == "both" else (args.sweep,)

    sweeps_by_model = [[] for _ in models]
    if args.method in ("sweep", "both"):
        results = run_sweeps(models, grids, directions, parallel=not args.serial, progress=progress)
        for k in range(len(models)):
            sweeps_by_model[k] = results[k * len(directions) : (k + 1) * len(directions)]
    conts = [None] * len(models)
    if args.method in ("continuation", "both"):
        conts = [continuation(m, float(g[0]), float(g[-1])) for m, g in zip(models, grids, strict=True)]

    points = []
    designs = []
    for k, m in enumerate(models):
        for s in sweeps_by_model[k]:
            points.extend(s.to_dicts())
        if conts[k] is not None:
            points.extend(conts[k].to_dicts(m))
        designs.append({
            "design": m.label,
            "omega_n_rad_per_s": m.omega_n_rad_per_s,
            "static_load_ratio": m.static_load_ratio,
            "sigma_bar": m.sigma_bar,
            "n_harmonics": m.n_harmonics,
            "smoothing": m.smoothing,
            "fold_Omega": None if conts[k] is None else [f.omega for f in conts[k].folds],
        })
    plot_path = getattr(args, "plot", None)
    if plot_path:
        from .plots import plot_amplitude_frequency

        plot_amplitude_frequency(plot_path, models, sweeps_by_model, conts,
                                 x_axis="rpm" if args.rpm is not None else "Omega",
                                 title=getattr(args, "title", "") or "")
    return {
        "case": None,
        "omega_n_rad_per_s": models[0].omega_n_rad_per_s,
        "zeta": float(args.zeta),
        "points": points,
        "seconds": time.perf_counter() - t0,
        "designs": designs,
        "x_axis": "rpm" if args.rpm is not None else "Omega",
        "plot": str(plot_path) if plot_path else None,
    }


def _jump(pts):
    """Largest amplitude change between neighbouring speeds of one sweep: (Ω_from, Ω_to, a_from, a_to)."""
    ok = [q for q in pts if q["success"] and q["semi_amplitude"] is not None]
    best = None
    for p, q in zip(ok, ok[1:], strict=False):
        d = abs(q["semi_amplitude"] - p["semi_amplitude"])
        if best is None or d > best[0]:
            best = (d, p, q)
    return None if best is None else best[1:]


def _speed(q, rpm: bool) -> str:
    return f"{q['rpm']:.0f} rpm (Ω {q['Omega']:.3f})" if rpm and q.get("rpm") is not None else f"Ω {q['Omega']:.3f}"


def summary_lines(doc: dict) -> list[str]:
    """One line per design: peak semi-amplitude, the jumps of the up and down sweeps, the contact-loss range.

    The jump of a sweep is the largest change of semi-amplitude between neighbouring speeds (the
    jump-down of an upward sweep, the jump-up of a downward one, for a softening backlash resonance);
    the contact-loss range is the span of speeds with a contact-loss fraction above zero.
    """
    rpm = bool(doc.get("x_axis") == "rpm")
    lines = []
    designs = [d["design"] for d in doc.get("designs", [])] or sorted({q["design"] for q in doc.get("points", [])})
    for name in designs:
        pts = [q for q in doc.get("points", []) if q["design"] == name]
        ok = [q for q in pts if q["success"] and q["semi_amplitude"] is not None]
        if not ok:
            lines.append(f"{name}: no successful point ({len(pts)} tried)")
            continue
        pk = max(ok, key=lambda q: q["semi_amplitude"])
        parts = [f"peak semi-amplitude x/b {pk['semi_amplitude']:.3f} at {_speed(pk, rpm)} ({pk['direction']})"]
        for direction in ("up", "down", "continuation"):
            j = _jump([q for q in pts if q["direction"] == direction])
            if j is not None and direction != "continuation":
                p, q = j
                parts.append(f"{direction}-sweep jump {p['semi_amplitude']:.3f}→{q['semi_amplitude']:.3f} between "
                             f"{_speed(p, rpm)} and {_speed(q, rpm)}")
        loss = [q for q in ok if (q.get("contact_loss_fraction") or 0) > 0]
        if loss:
            lo = min(loss, key=lambda q: q["Omega"])
            hi = max(loss, key=lambda q: q["Omega"])
            parts.append(f"contact loss from {_speed(lo, rpm)} to {_speed(hi, rpm)} "
                         f"(max {100 * max(q['contact_loss_fraction'] for q in loss):.0f} % of the period)")
        else:
            parts.append("no contact loss")
        failed = len(pts) - len(ok)
        if failed:
            parts.append(f"{failed} of {len(pts)} points FAILED")
        lines.append(f"{name}: " + "; ".join(parts))
    return lines


def format_summary(doc: dict, *, table: bool = False) -> str:
    """Human-readable ``dynamics`` output: a head line, the summary line per design, the table on request."""
    pts = doc.get("points", [])
    lines = [f"case {doc['case']}  omega_n {doc.get('omega_n_rad_per_s', float('nan')):.0f} rad/s  "
             f"zeta {doc.get('zeta')}  {len(pts)} points  {doc.get('seconds', 0):.1f} s"]
    lines += summary_lines(doc)
    if table:
        lines.append("columns: rpm = pinion speed [rpm]; Omega = ω_m/ω_n [-]; semi-amp = semi-amplitude of x/b [-]; "
                     "loss = fraction of the period without contact [-]; back = fraction in back-side contact [-]; "
                     "DF = dynamic factor [-]")
        lines.append(f"{'design':14s} {'dir':12s} {'rpm':>9s} {'Omega':>7s} {'semi-amp':>9s} {'loss':>6s} "
                     f"{'back':>6s} {'DF':>6s} ok")
        for q in pts:
            amp = q["semi_amplitude"] if q["semi_amplitude"] is not None else float("nan")
            lines.append(f"{str(q['design'])[:14]:14s} {q['direction'][:12]:12s} {q['rpm'] or 0:9.0f} "
                         f"{q['Omega']:7.4f} {amp:9.4f} "
                         f"{q['contact_loss_fraction'] or 0:6.3f} {q['backside_fraction'] or 0:6.3f} "
                         f"{q['dynamic_factor'] if q['dynamic_factor'] is not None else float('nan'):6.3f} "
                         f"{'y' if q['success'] else 'FAIL ' + str(q['message'])}")
    else:
        lines.append("(the table of every speed: --table)")
    if doc.get("plot"):
        lines.append(f"figure: {doc['plot']}")
    if doc.get("json_file"):
        lines.append(f"JSON: {doc['json_file']}")
    return "\n".join(lines)
