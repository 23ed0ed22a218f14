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

from ..cli_args import parse_range  # noqa: F401 - re-exported: the one parser of A:B ranges
from ..errors import GearmodInputError
from .inputs import DynamicInputs
from .model import SMOOTHING_KINDS, DynamicModel
from .orbits import continuation
from .sweep import run_sweeps

DEFAULT_OMEGA = (0.5, 1.3)
METHODS = ("sweep", "continuation", "both")
SWEEPS = ("up", "down", "both")


def add_arguments(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Add the ``dynamics`` options (not CASE/--design/--json/--plot/--out/--torque: the main CLI's)."""
    g = parser.add_argument_group("dynamics")
    rng = g.add_mutually_exclusive_group()
    rng.add_argument("--rpm", metavar="A:B", help="pinion speed range [rpm]")
    rng.add_argument("--omega", metavar="A:B",
                     help=f"range of Ω = ω_m/ω_n [-] (default {DEFAULT_OMEGA[0]}:{DEFAULT_OMEGA[1]})")
    g.add_argument("--points", type=int, default=100, metavar="N", help="speeds per sweep (default 100)")
    g.add_argument("--sweep", choices=SWEEPS, default="both", help="sweep direction(s) (default both)")
    g.add_argument("--method", choices=METHODS, default="sweep",
                   help="sweep, continuation of periodic orbits, or both (default sweep)")
    g.add_argument("--zeta", type=float, default=0.01, metavar="Z", help="mesh damping ratio (default 0.01)")
    g.add_argument("--harmonics", type=int, default=None, metavar="N",
                   help="stiffness harmonics kept in k(t) (default: all the analysis provides)")
    g.add_argument("--sigma", type=float, default=1e8, metavar="S",
                   help="backlash smoothing σ [1/m], σ̄ = σ·b (default 1e8, the method's)")
    g.add_argument("--smoothing", choices=SMOOTHING_KINDS, default="tanh",
                   help="tanh-smoothed backlash or the exact piecewise dead zone (default tanh)")
    g.add_argument("--serial", action="store_true", help="run the sweeps in this process (no worker pool)")
    g.add_argument("--no-progress", action="store_true", help="no progress bars on stderr")
    return parser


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
    else:
        lo, hi = parse_range(args.omega, "--omega") if args.omega is not None else DEFAULT_OMEGA
        grids = [np.linspace(lo, hi, int(args.points)) for _ in models]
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
                                 x_axis="rpm" if args.rpm is not None else "Omega")
    return {
        "case": None,
        "omega_n_rad_per_s": models[0].omega_n_rad_per_s,
        "zeta": float(args.zeta),
        "points": points,
        "seconds": time.perf_counter() - t0,
        "designs": designs,
        "plot": str(plot_path) if plot_path else None,
    }
