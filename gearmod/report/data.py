"""The numbers of a report, computed when the report is made (no kernel in the browser).

For each design shown (the Pareto front, the best design, the case's baseline) the contact
analysis is re-run with the run's settings (:meth:`gearmod.contact.ContactModel.analyze`):
STE and k(t) = W/STE over one mesh cycle, the load of every tooth pair, and the relief of
each gear over its roll angle (:func:`gearmod.modifications.profile_removal`). With
``dynamics=True`` the amplitude–frequency curves of the marked designs come from coarse speed
sweeps of :mod:`gearmod.dynamics` (up and down).

Knee of a two-objective front (the definition used here): with both objectives scaled to
[0, 1] over the front, the member farthest from the straight line through the two extremes
(the least-PPTE and the least-harmonic design). Fronts of fewer than three designs have no knee.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import units as u
from ..errors import GearmodInputError
from ..limits import MAX_SAMPLES
from ..spec import GearPair, Modifications, builtin_cases, design_to_toml, load_case, load_design

RELIEF_POINTS = 121  # roll-angle samples of a relief chart per gear
DISPLAY_POSITIONS = 128  # mesh positions of a converged evaluation's STE panel
MAX_PANEL_DESIGNS = 300  # at most this many front designs get click panels (evenly spread, marks kept)
#: coarse sweep of ``--dynamics`` (the frequency ratio range of ``gearmod dynamics``)
DYN_POINTS = 25
DYN_SETTINGS = {"samples_per_period": 32, "record_periods": 8, "max_periods": 400}
UNIT_LABEL = {"deg": "deg", "um": "µm", "1": "-", "mm": "mm"}


# --------------------------------------------------------------------------- the case
def resolve_case(name: str, case_opt, digest: str | None = None) -> GearPair:
    """The run's case: ``--case`` when given (its name must match), else the built-in case. With the run's
    ``case_digest`` (analyze, map and dynamics documents since 2026-12-18) the case must be the run's, not only
    of its name: a spec file named like a built-in case (``gearmod show tractor28x43`` edited) was drawn as the
    built-in, its geometry, spec and reliefs, silently."""
    if case_opt is not None:
        pair = load_case(case_opt)
        if pair.name != name:
            raise GearmodInputError("--case", f"{case_opt} is case {pair.name!r}, the run is of case {name!r}")
    elif name not in builtin_cases():
        raise GearmodInputError("--case", f"the run's case {name!r} is not built-in: give its TOML spec with --case")
    else:
        pair = load_case(name)
    if isinstance(digest, str):
        from ..spec import case_digest

        if case_digest(pair) != digest:
            what = (f"{case_opt} is not the run's case {name!r}" if case_opt is not None else
                    f"the run's case {name!r} is not the built-in case of that name")
            raise GearmodInputError("--case", f"{what} (its content differs): give the run's own TOML spec with "
                                              "--case")
    return pair


def space_key_of(names) -> str:
    """The design space whose variables are ``names`` (a record without ``settings.variables``)."""
    from ..problems.variables import NAMES_8, NAMES_10, NAMES_LEAD, NAMES_LEAD_PINION, NAMES_REPARAM

    names = tuple(names)
    spaces = (("8", NAMES_8), ("10", NAMES_10), ("reparam", NAMES_REPARAM), ("lead", NAMES_LEAD),
              ("lead-pinion", NAMES_LEAD_PINION))
    for key, ref in spaces:
        if names == ref:
            return key
    raise GearmodInputError(f"{'record.json'}:baseline.params",
                            f"variables {', '.join(names)} are none of the design spaces "
                            f"{', '.join(k for k, _ in spaces)}")


@dataclass
class Context:
    """What the analyses of one run share: case, design space, contact settings, load."""

    pair: GearPair
    space: object
    samples: int | None
    stiffness: str
    slices: int
    torque_Nm: float
    notes: list = field(default_factory=list)
    face_coupling: str = "independent"  # the run's --face-coupling (record settings; absent: independent)

    def model(self):
        from ..contact import ContactModel, ContactSettings

        if not hasattr(self, "_model"):
            self._model = ContactModel(self.pair, ContactSettings(samples=self.samples, stiffness=self.stiffness,
                                                                  slices=self.slices,
                                                                  face_coupling=self.face_coupling))
        return self._model


def optimize_context(run, case_opt, slices_opt) -> Context:
    from ..problems.variables import make_space

    rec = run.record
    st = rec.get("settings") or {}
    spec = run.spec or {}
    pair = resolve_case(rec["case"], case_opt)
    names = tuple(rec["baseline"]["params"])
    key = str(st.get("variables") or spec.get("variables") or space_key_of(names))
    relief = st.get("relief", spec.get("relief", "linear"))
    try:
        space = make_space(pair, key, relief)
    except GearmodInputError as e:
        raise GearmodInputError("record.json:settings", f"{e.field}: {e.reason}") from None
    if tuple(space.names) != names:
        raise GearmodInputError("record.json:baseline.params", f"keys differ from design space {key!r}")
    samples = rec.get("samples_per_cycle", st.get("samples_per_cycle", spec.get("samples")))
    if samples is not None and (isinstance(samples, bool) or not isinstance(samples, int)
                                or not 3 <= samples <= MAX_SAMPLES):  # 10**9 ran out of memory
        raise GearmodInputError("record.json:samples_per_cycle",
                                f"must be an integer in 3..{MAX_SAMPLES} or null, got {samples!r:.40}")
    stiffness = st.get("stiffness", spec.get("stiffness", "analytical"))
    if stiffness not in ("analytical", "fe"):
        raise GearmodInputError("record.json:settings.stiffness", f"must be 'analytical' or 'fe', got {stiffness!r}")
    slices = _slices(slices_opt, st)
    torques = st.get("torques_Nm") or spec.get("torques_Nm") or [pair.torque_Nm]
    torque = float(torques[0]) if torques and isinstance(torques[0], (int, float)) else pair.torque_Nm
    coupling = st.get("face_coupling", spec.get("face_coupling", "independent"))
    if coupling not in ("independent", "elastic"):
        raise GearmodInputError("record.json:settings.face_coupling",
                                f"must be 'independent' or 'elastic', got {coupling!r}")
    ctx = Context(pair, space, samples, stiffness, slices, torque, face_coupling=coupling)
    if len(torques) > 1:
        ctx.notes.append(f"the run aggregates {len(torques)} loads ({st.get('robust', 'mean')}); the design panels "
                         f"show the first, T1 = {torque:g} N m")
    return ctx


def _slices(slices_opt, settings: dict) -> int:
    s = slices_opt if slices_opt is not None else settings.get("slices", 10)
    if isinstance(s, bool) or not isinstance(s, int) or not 1 <= s <= 200:
        raise GearmodInputError("--slices", f"must be an integer in 1..200, got {s!r}")
    return s


# --------------------------------------------------------------------------- designs
@dataclass
class Design:
    """One design of the report with its record values and (after :func:`analyse`) its panels."""

    label: str
    params: dict
    record: dict  # the record's entry (objectives, pressure, extended-contact load, status)
    marks: list = field(default_factory=list)  # "knee", "least PPTE", "best", ...
    mods: Modifications | None = None
    toml: str = ""
    panels: dict | None = None
    dynamics: dict | None = None


def knee_and_extremes(F: np.ndarray) -> tuple[int | None, int | None, int | None]:
    """(knee, least-first-objective, least-second-objective) indices of a two-objective front (module doc)."""
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or len(F) == 0 or F.shape[1] != 2:
        return None, None, None
    e1 = int(np.lexsort((F[:, 1], F[:, 0]))[0])
    e2 = int(np.lexsort((F[:, 0], F[:, 1]))[0])
    if len(F) < 3 or e1 == e2:
        return None, e1, e2
    lo, hi = F.min(axis=0), F.max(axis=0)
    S = (F - lo) / np.where(hi > lo, hi - lo, 1.0)
    a, b = S[e1], S[e2]
    d = b - a
    dist = np.abs(d[0] * (S[:, 1] - a[1]) - d[1] * (S[:, 0] - a[0])) / math.hypot(*d)
    dist[[e1, e2]] = -1.0
    k = int(np.argmax(dist))
    return (k if dist[k] > 0 else None), e1, e2


def optimize_designs(run, ctx: Context) -> tuple[list[Design], Design]:
    """The designs of an optimize record (front, else the best) and the baseline."""
    rec = run.record
    space = ctx.space
    out = []
    if rec.get("front") is not None:
        for i, e in enumerate(rec["front"]):
            out.append(Design(f"front {i}", e["params"], e))
        F = np.array([[_num(d.record.get("ppte_um")), _num(d.record.get("harmonic_objective_um"))] for d in out],
                     dtype=float).reshape(-1, 2)
        ok = np.all(np.isfinite(F), axis=1)
        idx = np.flatnonzero(ok)
        knee, e1, e2 = knee_and_extremes(F[ok]) if len(idx) else (None, None, None)
        if e1 is not None:
            out[idx[e1]].marks.append("least PPTE")
        if e2 is not None:
            out[idx[e2]].marks.append("least harmonics")
        if knee is not None:
            out[idx[knee]].marks.append("knee")
        if out:
            out[0].marks.insert(0, "best")  # the record's best is the front's least-PPTE member
    elif rec.get("best") is not None:
        out.append(Design("best", rec["best"]["params"], rec["best"], ["best"]))
    base = Design("baseline", rec["baseline"]["params"], rec["baseline"], ["baseline"])
    for i, d in enumerate([*out, base]):
        x = np.array([d.params[n] for n in space.names], dtype=float)
        try:
            d.mods = space.to_modifications(x, label=d.label.replace(" ", "-"))
        except GearmodInputError as e:
            where = "baseline" if d is base else ("best" if rec.get("front") is None else f"front[{i}]")
            raise GearmodInputError(f"record.json:{where}.params", f"not a design of this case ({e})") from None
        d.toml = design_to_toml(d.mods, ctx.pair.name)
    # the record's baseline is the case's design as a vector of the run's space (clipped into the
    # bounds, the run's relief type): analysed through the space like the others, as the runner did
    return out, base


def _num(v) -> float:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def panel_indices(designs: list[Design]) -> list[int]:
    """Indices of the designs that get click panels (all, or MAX_PANEL_DESIGNS evenly spread plus marks)."""
    n = len(designs)
    if n <= MAX_PANEL_DESIGNS:
        return list(range(n))
    keep = set(np.linspace(0, n - 1, MAX_PANEL_DESIGNS).round().astype(int).tolist())
    keep |= {i for i, d in enumerate(designs) if d.marks}
    return sorted(keep)


def analyse(ctx: Context, design: Design) -> dict:
    """Panels of one design: STE [µm], k [N/µm] and pair loads over the mesh cycle, reliefs [µm]."""
    from ..modifications import profile_removal

    model = ctx.model()
    an = model.analyze(design.mods, ctx.torque_Nm, n_positions=DISPLAY_POSITIONS)
    b = an.batch
    W = an.W
    loads = np.asarray(an.loads_N, dtype=float)  # (M, J), summed over the face slices
    geo = model.geo
    rel = {}
    for which, g in (("pinion", geo.pinion), ("gear", geo.gear_)):
        eps = relief_grid(g)
        rel[which] = u.m_to_um(1.0) * profile_removal(eps, design.mods.of(which), g.roll_tip_rad, g.roll_form_rad)
    return {
        "ste_um": np.asarray(an.ste_m, dtype=float) * 1e6,
        "k_N_per_um": W / np.asarray(an.ste_m, dtype=float) / 1e6,
        "share": loads / W,  # (M, J)
        # the kernel's own fraction: on a helical pair the kind is per slice (M, J, S), the loads per slot; it
        # equals the sum of the extended slots' loads / W on spur pairs (checked to 0 on the built-in cases)
        "extended_share": np.asarray(an.detail["extended_load_fraction"], dtype=float),
        "relief_pinion_um": rel["pinion"],
        "relief_gear_um": rel["gear"],
        "ppte_um": float(b.ppte_m[0]) * 1e6,
        "harmonic_objective_um": float(b.harmonic_objective_m[0]) * 1e6,
        "max_contact_pressure_MPa": float(b.max_pressure_Pa[0]) / 1e6,
        "extended_contact_load_fraction": float(b.extended_load_fraction[0]),
        "status": int(b.status[0]),
    }


def relief_grid(g) -> np.ndarray:
    """Roll angles [rad] of a relief chart: the gear's form point to its tip."""
    return np.linspace(g.roll_form_rad, g.roll_tip_rad, RELIEF_POINTS)


def positions_mm(ctx: Context) -> np.ndarray:
    model = ctx.model()
    M = ctx.samples if ctx.samples is not None else DISPLAY_POSITIONS
    return np.asarray(model.mesh_data(M).positions_m, dtype=float) * 1e3


def roll_landmarks_deg(pair: GearPair) -> dict:
    from ..geometry import pair_geometry

    ra = pair_geometry(pair).roll_angles()
    return {w: {k: (None if v is None else math.degrees(v)) for k, v in ra[w].items()} for w in ra}


# --------------------------------------------------------------------------- dynamics
def dynamic_settings(run) -> dict:
    """Sweep settings of ``--dynamics``: the run's own (dynamic objective) or the coarse default."""
    dyn = run.record.get("dynamic") if run.kind == "optimize" else None
    from ..dynamics.cli import DEFAULT_OMEGA

    if isinstance(dyn, dict):
        rpm, om = dyn.get("rpm_range"), dyn.get("omega_range")
        if not rpm and not om:
            rpm = [500.0, 22000.0]  # make_dynamic_problem's default: the method's 500-22000 rpm
        n = dyn.get("n_points")
        return {"rpm_range": rpm, "omega_range": om,
                "n_points": max(int(n) if isinstance(n, int) else 0, DYN_POINTS),
                "zeta": float(dyn.get("zeta") or 0.01), "n_harmonics": dyn.get("n_harmonics"),
                "source": "the run's dynamic-objective range, ζ and harmonics"}
    return {"rpm_range": None, "omega_range": list(DEFAULT_OMEGA), "n_points": DYN_POINTS, "zeta": 0.01,
            "n_harmonics": None, "source": "coarse default sweep"}


def sweep_designs(ctx: Context, designs: list[Design], settings: dict) -> None:
    """Amplitude–frequency curves (semi-amplitude of x/b against pinion speed, up and down) of ``designs``."""
    from ..contact import ContactSettings
    from ..dynamics.inputs import dynamic_inputs
    from ..dynamics.model import DynamicModel
    from ..dynamics.sweep import SweepSettings, run_sweeps

    pair = ctx.pair
    nh = settings["n_harmonics"] or (5 if pair.name == "kahraman1997" else 7)
    samples = max(20, 2 * nh + 1)
    models = []
    for d in designs:
        inp = dynamic_inputs(pair, d.mods, n_harmonics=nh, samples=samples, torque_Nm=ctx.torque_Nm,
                             settings=ContactSettings(samples=samples, stiffness=ctx.stiffness,
                                                      face_coupling=ctx.face_coupling), label=d.label)
        models.append(DynamicModel(inp, zeta=settings["zeta"]))
    n = int(settings["n_points"])
    if settings.get("rpm_range"):
        grids = [m.omega_from_rpm(np.linspace(*settings["rpm_range"], n)) for m in models]
    else:
        grids = [np.linspace(*settings["omega_range"], n) for _ in models]
    res = run_sweeps(models, grids, ("up", "down"), SweepSettings(**DYN_SETTINGS), parallel=False, progress=False)
    for k, d in enumerate(designs):
        curves = {}
        for s in res[2 * k: 2 * k + 2]:
            pts = sorted(s.points, key=lambda p: p.omega)
            curves[s.direction] = {
                "rpm": [float(p.rpm) for p in pts],
                "Omega": [float(p.omega) for p in pts],
                "semi_amplitude": [float(p.semi_amplitude) if p.success else math.nan for p in pts],
            }
        d.dynamics = curves


def dynamics_curves_of_record(doc: dict) -> dict:
    """{design label: {direction: {rpm, Omega, semi_amplitude}}} from a ``dynamics --json`` document."""
    out: dict = {}
    for p in doc["points"]:
        c = out.setdefault(p["design"], {}).setdefault(p["direction"], {"rpm": [], "Omega": [], "semi_amplitude": []})
        c["rpm"].append(_num(p.get("rpm")))
        c["Omega"].append(_num(p.get("Omega")))
        c["semi_amplitude"].append(_num(p.get("semi_amplitude")))
    for dirs in out.values():
        for c in dirs.values():
            order = np.argsort(c["Omega"], kind="stable")
            for k in c:
                c[k] = [c[k][i] for i in order]
    return out


# --------------------------------------------------------------------------- geometry figure
def geometry_figure_data(pair: GearPair, position_m: float = 0.0) -> dict:
    """Outlines [mm] of the meshing teeth, base/tip/root circles, the line of action and its landmarks.

    The same construction as :func:`gearmod.plots.plot_mesh` (pinion centre at the origin, gear
    centre at (a, 0), each gear rotated so that its slot-0 flank passes through the line of
    action at pinion roll distance ρ_SAP1 + position).
    """
    from ..geometry import pair_geometry

    geo = pair_geometry(pair)
    aw, L = geo.alpha_w, geo.loa_length_m
    rho1 = geo.rho_sap1 + position_m
    gears = []
    for name, g, centre, gam in (
        ("pinion", geo.pinion, (0.0, 0.0), aw - rho1 / geo.pinion.rb),
        ("gear", geo.gear_, (geo.a, 0.0), math.pi + aw - (L - rho1) / geo.gear_.rb),
    ):
        ang = gam - (math.pi / 2 - g.psi_base)
        c, s = math.cos(ang), math.sin(ang)
        out = g.gear_outline(n_fillet=20, n_involute=30, n_round=6) @ np.array([[c, s], [-s, c]]) + np.asarray(centre)
        t = np.linspace(0, 2 * math.pi, 400)
        circles = {k: ((centre[0] + r * np.cos(t)) * 1e3, (centre[1] + r * np.sin(t)) * 1e3)
                   for k, r in (("base", g.rb), ("tip", g.ra), ("root", g.rf))}
        gears.append({"name": name, "x": out[:, 0] * 1e3, "y": out[:, 1] * 1e3, "circles": circles})
    t1 = np.array([geo.pinion.rb * math.cos(aw), geo.pinion.rb * math.sin(aw)])
    uu = np.array([math.sin(aw), -math.cos(aw)])
    line = np.array([t1, t1 + L * uu]) * 1e3
    marks = {"SAP": geo.rho_sap1, "EAP": geo.rho_tip1, "pitch": geo.rw1 * math.sin(aw)}
    if geo.contact_ratio < 2:
        marks["LPSTC"] = geo.rho_tip1 - geo.base_pitch_m
        marks["HPSTC"] = geo.rho_sap1 + geo.base_pitch_m
    pts = {k: (t1 + rho * uu) * 1e3 for k, rho in marks.items()}
    pitch = pts["pitch"]
    span = 1e3 * max(1.3 * geo.path_of_contact_m, 3.0 * geo.pinion.m)
    return {
        "gears": gears, "line": line, "landmarks": pts,
        "x_range": (pitch[0] - span, pitch[0] + span), "y_range": (pitch[1] - span, pitch[1] + span),
        "contact_ratio": geo.contact_ratio, "alpha_w_deg": math.degrees(aw),
    }


def analyze_design_mods(run, pair: GearPair) -> Modifications | None:
    """The DESIGN file saved beside an analyze record (``design.toml``), or the case's baseline
    when the record analysed it, else None."""
    doc = run.record
    if run.design_toml is not None:
        import tempfile
        from pathlib import Path

        with tempfile.TemporaryDirectory() as tmp:
            p = Path(tmp) / "design.toml"
            p.write_text(run.design_toml, encoding="utf-8")
            try:
                return load_design(p, pair)
            except GearmodInputError as e:
                raise GearmodInputError("design.toml", f"{e.field}: {e.reason}") from None
    if doc.get("design") == pair.baseline.label:
        return pair.baseline
    return None
