"""Parsers of command-line option values shared by the ``gearmod`` subcommands.

Used by :mod:`gearmod.cli` (``analyze``), :mod:`gearmod.problems.cli` (``optimize``, ``map``) and
the dynamics CLI, so that no CLI module borrows another's helpers. Every bad value raises
:class:`~gearmod.errors.GearmodInputError` naming the option. No NumPy here (the CLI's start-up
path imports this module).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re

from .errors import GearmodInputError

__all__ = ["torques_of", "parse_range", "add_misalignment_argument", "with_misalignment", "slices_value",
           "add_slices_argument"]

MISALIGNMENT_MAX_UM = 1000.0  # |f_ma| bound: a micro-geometry deviation (as the modifications' 1 mm)


def add_misalignment_argument(parser) -> None:
    """``--misalignment-um UM`` (analyze, map, optimize): overrides the case's ``[pair] misalignment_um``."""
    parser.add_argument("--misalignment-um", dest="misalignment_um", type=float, default=None, metavar="UM",
                        help="mesh misalignment f_ma [µm] over the common face width in the plane of action, "
                             "signed relative to the pinion's hand (default: the case's, else 0)")


def with_misalignment(pair, args):
    """``pair`` with ``--misalignment-um`` applied (the pair itself when the flag is absent)."""
    v = getattr(args, "misalignment_um", None)
    if v is None:
        return pair
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v) \
            or abs(v) > MISALIGNMENT_MAX_UM:
        shown = "'--'" if isinstance(v, list) else repr(v)  # argparse turns `--misalignment-um=--` into []
        raise GearmodInputError("--misalignment-um", f"must be a finite number of at most "
                                                     f"{MISALIGNMENT_MAX_UM:g} µm in magnitude, got {shown}")
    if "misalignment_m" not in getattr(type(pair), "__dataclass_fields__", {}):
        raise GearmodInputError("--misalignment-um", "this case type has no misalignment field")
    return dataclasses.replace(pair, misalignment_m=float(v) * 1e-6)


def torques_of(args) -> tuple | None:
    """Load list [N m] from ``--torques A,B,...`` (string or list) or ``--torque`` (None: nominal)."""
    raw = getattr(args, "torques", None)
    if raw is not None and raw != "":
        items = raw.split(",") if isinstance(raw, str) else list(raw)
        if any(str(v).strip() == "" for v in items):  # '1,,2' or '1,': a lost value, not silently dropped
            raise GearmodInputError("--torques", f"has an empty item: {raw!r} (numbers separated by commas)")
        try:
            vals = tuple(float(v) for v in items)
        except ValueError:
            raise GearmodInputError(
                "--torques", f"must be numbers separated by commas, got {raw!r}"
            ) from None
        if not vals or any(not math.isfinite(v) or v <= 0 for v in vals):
            raise GearmodInputError("--torques", f"each torque must be > 0 [N m], got {raw!r}")
        return vals
    t = getattr(args, "torque", None)
    if t is not None:
        t = float(t)
        if not math.isfinite(t) or t <= 0:
            raise GearmodInputError("--torque", f"must be > 0 [N m], got {t}")
        return (t,)
    return None


def parse_range(text: str, option: str) -> tuple[float, float]:
    """'A:B' → (A, B) with 0 < A < B, both finite; else GearmodInputError(option, ...)."""
    parts = str(text).split(":")
    if len(parts) != 2:
        raise GearmodInputError(option, f"expected A:B, got {text!r}")
    try:
        a, b = float(parts[0]), float(parts[1])
    except ValueError as exc:
        raise GearmodInputError(option, f"expected two numbers A:B, got {text!r}") from exc
    if not (math.isfinite(a) and math.isfinite(b)) or a <= 0 or b <= a:
        raise GearmodInputError(option, f"needs finite 0 < A < B, got {text!r}")
    return a, b


# --------------------------------------------------------------------------- argument builders
# The parser of every sub-command is built without NumPy, pymoo or CasADi (start-up of ``gearmod
# cases``/``show``, docs/contract.md#start-up): the choices below are plain names, checked against
# the registries they mirror by tests/unit/test_startup.py.


def objective_names() -> tuple[str, ...]:
    """The registered single objectives' names, read from gearmod/objectives/*.py without importing them.

    The objective registry (gearmod.objectives.registry) imports NumPy; the parser must not. Each
    objective file registers ``Objective(name=..., order=...)``: those two literals are read with
    ``ast`` in the registry's listing order (order, then name), so a new objective file shows up in
    ``--objective`` without touching this module (tests/unit/test_startup.py compares with the registry).
    """
    import ast
    from pathlib import Path

    found = []
    for path in sorted((Path(__file__).resolve().parent / "objectives").glob("*.py")):
        if path.name.startswith("_") or path.stem in ("registry", "fourier"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "Objective":
                kw = {k.arg: k.value for k in node.keywords}
                if isinstance(kw.get("name"), ast.Constant):
                    order = kw["order"].value if isinstance(kw.get("order"), ast.Constant) else 0
                    found.append((order, kw["name"].value))
    return tuple(n for _, n in sorted(found))


def problem_objectives() -> tuple[str, ...]:
    """``optimize --objective`` names besides ``dynamic``: the single objectives and the pair ``both``."""
    return objective_names() + ("both",)

ALGORITHM_NAMES = ("ga", "nsga2", "sweep", "de", "cmaes", "pso")  # problems.algorithms.ALGORITHMS
SPACE_NAMES = ("8", "10", "reparam", "lead", "lead-pinion")  # problems.variables.SPACES
SMOOTHING_NAMES = ("tanh", "exact")  # gearmod.dynamics.mesh.SMOOTHING_KINDS
DEFAULT_OMEGA = (0.5, 1.3)
DYNAMICS_METHODS = ("sweep", "continuation", "both")
DYNAMICS_SWEEPS = ("up", "down", "both")
RELIEF_SCALE = "relief_scale"  # Harris-map family: all relief magnitudes of the base design × s


def add_optimize_arguments(parser) -> None:
    """Options of ``gearmod optimize`` that gearmod.problems owns (see gearmod.problems.cli)."""
    add_misalignment_argument(parser)
    parser.add_argument(
        "--objective", default="ppte", help=f"objective: {'|'.join(problem_objectives() + ('dynamic',))} (default ppte)"
    )
    parser.add_argument(
        "--algorithm", default="ga", help=f"optimiser: {'|'.join(ALGORITHM_NAMES)} (ga = the method's)"
    )
    parser.add_argument(
        "--encoding", default=None, help="binary|real (ga, nsga2); default binary for ga, real else"
    )
    parser.add_argument("--variables", default="8", help=f"design variables: {'|'.join(SPACE_NAMES)} (default 8)")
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
    add_slices_argument(parser)
    add_robust_arguments(parser)
    parser.add_argument("--trust-checkpoint", dest="trust_checkpoint", action="store_true",
                        help="with --resume: accept a checkpoint signed by another user or machine (unpickling "
                             "it runs code: only for a folder whose author you trust)")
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


def add_map_arguments(parser) -> None:
    """Options of ``gearmod map`` that gearmod.problems owns."""
    add_misalignment_argument(parser)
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
    parser.add_argument("--objective", default="ppte",
                        help=f"objective: {'|'.join(objective_names())} (default ppte)")
    parser.add_argument("--variables", default="8", help=f"design variables: {'|'.join(SPACE_NAMES)}")
    parser.add_argument("--relief", default="linear", help="relief type: linear|parabolic")
    add_slices_argument(parser)


def add_dynamics_arguments(parser):
    """The ``dynamics`` options (not CASE/--design/--json/--plot/--out/--torque: the main CLI's)."""
    g = parser.add_argument_group("dynamics")
    rng = g.add_mutually_exclusive_group()
    rng.add_argument("--rpm", metavar="A:B", help="pinion speed range [rpm]")
    rng.add_argument("--omega", metavar="A:B",
                     help=f"range of Ω = ω_m/ω_n [-] (default {DEFAULT_OMEGA[0]}:{DEFAULT_OMEGA[1]})")
    g.add_argument("--points", type=int, default=100, metavar="N", help="speeds per sweep (default 100)")
    g.add_argument("--sweep", choices=DYNAMICS_SWEEPS, default="both", help="sweep direction(s) (default both)")
    g.add_argument("--method", choices=DYNAMICS_METHODS, default="sweep",
                   help="sweep, continuation of periodic orbits, or both (default sweep)")
    g.add_argument("--zeta", type=float, default=0.01, metavar="Z", help="mesh damping ratio (default 0.01)")
    g.add_argument("--harmonics", type=int, default=None, metavar="N",
                   help="stiffness harmonics kept in k(t) (default: the case's [analysis] n_harmonics, else 7)")
    g.add_argument("--sigma", type=float, default=1e8, metavar="S",
                   help="backlash smoothing σ [1/m], σ̄ = σ·b (default 1e8, the method's)")
    g.add_argument("--smoothing", choices=SMOOTHING_NAMES, default="tanh",
                   help="tanh-smoothed backlash or the exact piecewise dead zone (default tanh)")
    g.add_argument("--serial", action="store_true", help="run the sweeps in this process (no worker pool)")
    g.add_argument("--table", action="store_true", help="print the table of every speed after the summary")
    add_slices_argument(g)
    if not any("--no-progress" in a.option_strings for a in parser._actions):
        g.add_argument("--no-progress", action="store_true", help="no progress bars on stderr")
    return parser


def add_new_case_arguments(parser) -> None:
    """Options of ``gearmod new-case`` (gearmod.new_case; one value, or one per gear: pinion gear)."""
    parser.add_argument("--teeth", type=int, nargs="+", required=True, metavar="Z", help="teeth of pinion and gear")
    parser.add_argument("--module", type=float, required=True, metavar="MM", help="module [mm]")
    parser.add_argument("--pressure-angle", type=float, default=20.0, metavar="DEG",
                        help="reference pressure angle [deg] (default 20)")
    parser.add_argument("--shift", type=float, nargs="+", default=[0.0], metavar="X",
                        help="profile-shift coefficients x [-] (default 0)")
    parser.add_argument("--helix-angle", type=float, default=0.0, metavar="DEG",
                        help="helix angle [deg] (default 0: spur); module, pressure angle, shifts are then normal")
    parser.add_argument("--hand", default=None, metavar="right|left", help="the pinion's hand (helical pairs)")
    parser.add_argument("--face-width", type=float, nargs="+", required=True, metavar="MM", help="face widths [mm]")
    parser.add_argument("--torque", type=float, required=True, metavar="NM", help="nominal pinion torque [N m]")
    parser.add_argument("--backlash", type=float, default=0.1, metavar="MM",
                        help="normal backlash [mm] set by the centre distance, at least 1e-5 (default 0.1)")
    parser.add_argument("--bore", type=float, nargs="+", default=None, metavar="MM",
                        help="bore diameters [mm] (default: half the root diameter)")
    parser.add_argument("--name", default=None, help="case name (default: the file's stem)")
    parser.add_argument("--out", required=True, metavar="FILE.toml", help="the spec file to write")
    parser.add_argument("--force", action="store_true", help="overwrite an existing file")
    parser.add_argument("--json", action="store_true", help="print {case_file, toml} as JSON")


#: a negative number as Python's float() reads it, for :class:`Parser`
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


def slices_value(text: str):
    """``--slices``: an integer (its range is checked with the other size flags and by ContactSettings) or
    ``auto`` (gearmod.slicing.auto_slices)."""
    if text.strip().lower() == "auto":
        return "auto"
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer in 1..200 or auto, got {text!r}") from None


def add_slices_argument(parser) -> None:
    """``--slices S|auto`` of ``optimize``, ``map`` and ``dynamics`` (analyze has its own, default 10): None = the
    model's 10."""
    parser.add_argument("--slices", type=slices_value, default=None, metavar="S|auto",
                        help="face slices of every evaluation (default 10); auto: the smallest of 10, 20, 40, 80 whose "
                             "PPTE changes by at most max(2 %% of the PPTE, 0.02 um) at twice the slices, resolved "
                             "once on the start or first design (the baseline unless --design) at the first load")


class Parser(argparse.ArgumentParser):
    """argparse with the one-line error contract: a usage error is a GearmodInputError naming the command.

    Negative numbers in any notation (``-1e9``, ``-.5E-3``, ``-inf``, ``-nan``) are values, not options, so they
    reach the flag's own check (argparse's own pattern knows only ``-1`` and ``-1.5``, and reported ``-1e9`` as
    "expected one argument"). No gearmod option looks like a negative number."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):  # noqa: D401 - argparse hook
        raise GearmodInputError(self.prog.split()[-1] if " " in self.prog else "arguments", message)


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


def add_report_arguments(p):
    """The options of ``gearmod report`` (gearmod.report) on an argparse parser."""
    p.add_argument("run_dir", metavar="RUN_DIR", nargs="?", default=None,
                   help="folder of a run: optimize/analyze/map/dynamics --out, or a --json document "
                        "saved as record.json")
    p.add_argument("--out", default=None, metavar="FILE.html", help="the report (default RUN_DIR/report.html)")
    p.add_argument("--dynamics", action="store_true",
                   help="compute amplitude-frequency curves of the marked designs (extremes, knee, best) and the "
                        "baseline (coarse sweeps; optimize runs)")
    p.add_argument("--case", default=None, metavar="CASE",
                   help="the case (built-in name or TOML spec) when the run's case is not built-in")
    p.add_argument("--slices", type=int, default=None, metavar="S",
                   help="face slices of the re-analysis (default: the run's, else 10 as optimize uses)")
    p.add_argument("--json", action="store_true", help="print one JSON document (path, size, kind) on stdout")
    return p
