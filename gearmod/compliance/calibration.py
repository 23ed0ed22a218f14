"""FE calibration of the fast compliance model: its validity check and fit helpers (issue 11, item 7).

The coefficients themselves are data (``data/calibration.json``), read by
:mod:`gearmod.compliance.calibration_data` (re-exported here); see that module for the model's
calibrated terms. ``studies/fit_calibration.py`` re-derives the coefficients with the helpers
below from the uncalibrated model and the FE reference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..status import STATUS_OK, STATUS_OUTSIDE_FIT
from .analytical import SAINSOT_HF_RANGE, SAINSOT_THETA_RANGE_DEG, rim_modules, tooth_compliance
from .calibration_data import (  # noqa: F401 - re-exported
    _REL_TOL,
    DATA_FILE,
    NONE,
    SCHEMA,
    SCHEMA_VERSION,
    SPLIT_BLOCK,
    UNCALIBRATED,
    Calibration,
    current,
    current_split,
    document,
    for_coupling,
    from_document,
    read,
    resolve,
    split_enabled,
    split_from_document,
)


# --------------------------------------------------------------------------- validity
def gear_quantities(g) -> dict:
    """The module-normalised quantities of a GearGeometry the validity range is stated in."""
    return {
        "teeth": int(g.z),
        "rim_ratio_h_f": g.rf / g.ri,
        "rim_modules": rim_modules(g),
        "pressure_angle_deg": math.degrees(g.alpha),
        "generating_shift_x": g.generating_shift_m / g.m,
        "poisson_ratio": float(g.gear.material.poisson_ratio),
    }


#: how each checked quantity is named to the user, and how its user value is shown
_DESCRIBE = {
    "teeth": ("number of teeth z", "{:d}", "{:g}"),
    "rim_ratio_h_f": ("rim ratio h_f = root diameter / bore diameter", "{:.3f}", "{:.3f}"),
    "rim_modules": ("rim thickness below the root circle s_R/m = (root diameter − bore diameter)/(2 m) [modules]",
                    "{:.2f}", "{:.2f}"),
    "pressure_angle_deg": ("pressure angle [deg]", "{:g}", "{:g}"),
    "generating_shift_x": ("generating profile shift x_E [modules]", "{:.3f}", "{:.3f}"),
    "poisson_ratio": ("Poisson's ratio", "{:g}", "{:g}"),
}


def _inside(v: float, lo: float, hi: float) -> bool:
    tol = _REL_TOL * max(abs(lo), abs(hi), 1.0)
    return lo - tol <= v <= hi + tol


@dataclass(frozen=True)
class GearValidity:
    """Validity of the fast model for one gear: inside the FE fit's range, inside Sainsot's."""

    gear: str  # "pinion" | "gear"
    quantities: dict
    inside_fit: bool
    inside_sainsot: bool
    reasons: tuple[str, ...]

    @property
    def status(self) -> int:
        return STATUS_OK if self.inside_fit and self.inside_sainsot else STATUS_OUTSIDE_FIT


def gear_validity(g, which: str, *, doc: dict | None = None, tooth_table=None) -> GearValidity:
    """Validity of one GearGeometry ``g`` (``which`` = "pinion"/"gear", used in the messages).

    ``tooth_table``: the gear's :class:`~gearmod.compliance.analytical.ToothCompliance` when the
    caller has it (its ``in_sainsot_range`` is read), else it is computed.
    """
    doc = doc or document()
    q = gear_quantities(g)
    reasons = []
    inside_fit = True
    rng = doc["validity"]["checked"]
    for key, (lo, hi) in rng.items():
        v = q[key]  # the document's checked quantities (rim_modules since the joint refit of issue 17)
        if not _inside(v, lo, hi):
            inside_fit = False
            name, fv, fr = _DESCRIBE[key]
            where = (f" (root diameter {g.rf * 2e3:g} mm, bore diameter {g.ri * 2e3:g} mm)"
                     if key in ("rim_ratio_h_f", "rim_modules") else "")
            span = f"{fr.format(lo)}" if lo == hi else f"{fr.format(lo)} .. {fr.format(hi)}"
            reasons.append(f"{which}: {name} = {fv.format(v)}{where} is outside the FE calibration's range "
                           f"{span}; the calibrated compliance is an extrapolation")
    tc = tooth_table if tooth_table is not None else tooth_compliance(g)
    inside_sainsot = bool(tc.in_sainsot_range)
    if not inside_sainsot:
        h_f = q["rim_ratio_h_f"]
        theta = math.degrees(g.root_half_angle)
        parts = []
        if not SAINSOT_HF_RANGE[0] <= h_f <= SAINSOT_HF_RANGE[1]:
            parts.append(f"rim ratio h_f = {h_f:.3f} (root diameter {g.rf * 2e3:g} mm, bore diameter "
                         f"{g.ri * 2e3:g} mm) outside {SAINSOT_HF_RANGE[0]:g} .. {SAINSOT_HF_RANGE[1]:g}")
        if not SAINSOT_THETA_RANGE_DEG[0] <= theta <= SAINSOT_THETA_RANGE_DEG[1]:
            parts.append(f"root half angle θ_f = {theta:.2f} deg outside {SAINSOT_THETA_RANGE_DEG[0]:g} .. "
                         f"{SAINSOT_THETA_RANGE_DEG[1]:g} deg")
        if not parts:
            parts.append("the foundation compliance falls below the shared body wind-up on part of the flank "
                         "(local part clipped at 0)")
        reasons.append(f"{which}: outside the range of Sainsot's foundation formula: " + "; ".join(parts))
    return GearValidity(which, q, inside_fit, inside_sainsot, tuple(reasons))


def validity(pair, tooth_tables=None) -> list[GearValidity]:
    """Validity of the fast model for each gear of a pair (a GearPair, case name or PairGeometry).

    A gear is outside when one of the fit's checked quantities (``validity.checked`` of
    ``data/calibration.json``: z, h_f, rim thickness s_R/m, pressure angle, generating shift, Poisson's
    ratio)
    lies outside the range of the fit set, or when Sainsot's formula is applied outside its
    own range (h_f, θ_f, or a foundation term below the shared wind-up:
    ``ToothCompliance.in_sainsot_range``). Identical gears are reported once ("pinion").
    ``tooth_tables``: (pinion, gear) ToothCompliance of the model in use (``ContactModel.tooth_tables``),
    else computed with the defaults.
    """
    from ..geometry import PairGeometry, pair_geometry
    from ..spec import load_case

    geo = pair if isinstance(pair, PairGeometry) else pair_geometry(load_case(pair))
    t1, t2 = tooth_tables if tooth_tables is not None else (None, None)
    out = [gear_validity(geo.pinion, "pinion", tooth_table=t1)]
    if geo.gear_.gear != geo.pinion.gear:
        out.append(gear_validity(geo.gear_, "gear", tooth_table=t2))
    return out


def validity_summary(pair, tooth_tables=None, coupling: str = "independent") -> dict:
    """``{"validity_status": 64 | 0, "model_warnings": [messages]}`` of :func:`validity`, and for a helical
    pair the range messages of the fast model's narrow-face axial factor (prefixed ``helical axial factor:``;
    gearmod.compliance.face_coupling.axial_range_warnings, docs/theory.md#helical-narrow-faces-axial-deflection) and,
    with the normal-section tooth in use by the model's face ``coupling``, its checked range (prefixed ``helical
    normal section:``; gearmod.compliance.face_coupling.section_range_warnings); spur or helical, with the
    narrow-face factor in use by that coupling, its fit range (prefixed ``narrow-face factor:``;
    gearmod.compliance.face_coupling.narrow_range_warnings)."""
    from ..geometry import PairGeometry, pair_geometry
    from ..spec import load_case
    from .face_coupling import axial_range_warnings, narrow_range_warnings, section_range_warnings

    geo = pair if isinstance(pair, PairGeometry) else pair_geometry(load_case(pair))
    warnings = [r for gv in validity(geo, tooth_tables) for r in gv.reasons]
    warnings += [f"helical axial factor: {w}" for w in axial_range_warnings(geo)]
    warnings += [f"helical normal section: {w}" for w in section_range_warnings(geo, coupling)]
    warnings += [f"narrow-face factor: {w}" for w in narrow_range_warnings(geo, coupling)]
    return {"validity_status": STATUS_OUTSIDE_FIT if warnings else STATUS_OK, "model_warnings": warnings}




# --------------------------------------------------------------------------- fit (studies/fit_calibration.py)
def fit_path(geo, which: str, n: int = 30):
    """Roll angles [rad] of ``which`` gear along the nominal path of contact, ``n`` points."""
    import numpy as np

    if which == "pinion":
        g = geo.pinion
        lo, hi = geo.rho_sap1 / g.rb, geo.rho_tip1 / g.rb
    else:
        g = geo.gear_
        lo, hi = (geo.loa_length_m - geo.rho_tip1) / g.rb, geo.rho_tip2 / g.rb
    return np.linspace(lo, hi, n)


def neighbour_coupling(cross_next_diag) -> float:
    """FE neighbour coupling N [m²/N]: mean over the mid half of the flank of g₊₁(ε → ε)."""
    import numpy as np

    d = np.asarray(cross_next_diag, dtype=float)
    return float(d[len(d) // 4: 3 * len(d) // 4].mean())


def fit_targets(g, roll_rad, self_q, cross_next_diag, eps, beam_factor: float) -> dict:
    """Per-gear targets of the fit from the uncalibrated model and the FE reference.

    b = least-squares factor of Sainsot's term in S_FE ≈ β B + b q_f along ``eps`` (B the
    uncalibrated PE beam terms, q_f Sainsot's uncalibrated term, S_FE the FE self term at the
    reference depth); ρ = (N − c_w) E, the rim part of the FE neighbour coupling N beyond the
    annulus torsion c_w (the uncalibrated shared term). Also β_ls, the joint least-squares
    (β, b) of S_FE ≈ β B + b q_f (a diagnostic of the fixed β).
    """
    import numpy as np

    tc = tooth_compliance(g, calibration=None)
    B, Qf = tc.at(eps, "q_tooth"), tc.at(eps, "q_foundation")
    S = np.interp(eps, roll_rad, self_q)
    E = g.gear.material.youngs_modulus_Pa
    N = neighbour_coupling(cross_next_diag)
    b = float(((S - beam_factor * B) @ Qf) / (Qf @ Qf))
    joint = np.linalg.lstsq(np.column_stack([B, Qf]), S, rcond=None)[0]
    return {"b": b, "rho": (N - tc.windup_q) * E, "beta_ls": float(joint[0]), "b_ls": float(joint[1]),
            "N_m2_per_N": N, "c_w_m2_per_N": float(tc.windup_q)}


#: which fit set entries the joint fit uses: the original 19 bore variants and the population's fit half
JOINT_FIT_HALVES = ("original", "fit")


def joint_terms(g, roll_rad, self_q, eps):
    """(B, Q_f, S, B_b) along ``eps``: the uncalibrated PE beam terms, Sainsot's uncalibrated term, the FE self
    term at the reference depth and the uncalibrated PE bending term alone (the split fit's B_b; B − B_b is shear +
    axial) [m²/N] (the inputs of :func:`fit_joint`), from one uncalibrated table."""
    import numpy as np

    tc = tooth_compliance(g, calibration=None)
    return (tc.at(eps, "q_tooth"), tc.at(eps, "q_foundation"), np.interp(eps, roll_rad, self_q),
            tc.at(eps, "q_bending"))


def _joint_design(e, split: bool = False):
    import numpy as np

    h, z, s = e["h_f"], e["z"], e["rim_modules"]
    B, Q, S = (np.asarray(e[k], dtype=float) for k in ("B", "Q", "S"))
    if split:
        Bb = np.asarray(e["Bb"], dtype=float)
        Bs = B - Bb
        cols = [Bb, Bb / h, Bs, Bs / h, Q, Q / h, Q / z, Q / s]
    else:
        cols = [B, B / h, Q, Q / h, Q / z, Q / s]
    return np.column_stack(cols) / S[:, None]


def fit_joint(entries, *, split: bool = False):
    """The joint least squares of the beam factor and the foundation factor (docs/theory.md, Calibration):

        S_FE ≈ β(h_f) B + b(h_f, z, s_R/m) Q_f,   β = a0 + a1/h_f,   b = c0 + c1/h_f + c2/z + c3/(s_R/m)

    relative residuals (each row divided by S_FE) along the path of every entry with ``half`` in
    :data:`JOINT_FIT_HALVES` (entries of other halves — the population's held-out half — are ignored);
    ``entries``: dicts with ``half``, ``h_f``, ``z``, ``rim_modules`` and the arrays ``B``, ``Q``, ``S`` of
    :func:`joint_terms`. Returns ((a0, a1), (c0, c1, c2, c3)), unrounded.

    ``split=True``: the split beam (block ``split_beam``), bending and shear + axial with factors of their own,

        S_FE ≈ β_b(h_f) B_b + β_s(h_f) (B − B_b) + b Q_f,   β_b = a0 + a1/h_f,   β_s = a2 + a3/h_f,

    ``B_b`` (the fourth array of :func:`joint_terms`) in each entry as ``Bb``; returns ((a0, a1), (a2, a3),
    (c0, c1, c2, c3))."""
    import numpy as np

    use = [e for e in entries if e["half"] in JOINT_FIT_HALVES]
    if not use:
        raise ValueError("fit_joint: no entry of the fit halves " + ", ".join(JOINT_FIT_HALVES))
    A = np.vstack([_joint_design(e, split) for e in use])
    p = [float(v) for v in np.linalg.lstsq(A, np.ones(len(A)), rcond=None)[0]]
    if split:
        return (p[0], p[1]), (p[2], p[3]), tuple(p[4:])
    return (p[0], p[1]), tuple(p[2:])


def fit_residual_rms(entries, calibration_values, *, split: bool = False, halves=JOINT_FIT_HALVES) -> float:
    """rms of the relative residual (β B + b Q_f)/S_FE − 1 along the path over the entries of ``halves``, for the
    coefficients ``calibration_values`` as :func:`fit_joint` returns them (rounded or not) [-]."""
    import numpy as np

    p = np.concatenate([np.asarray(v, dtype=float) for v in calibration_values])
    r = [(_joint_design(e, split) @ p) - 1.0 for e in entries if e["half"] in halves]
    return float(np.sqrt(np.mean(np.concatenate(r) ** 2)))


def fit_coefficients(h_f, z, b, rho) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Least squares of b on (1, 1/h_f, 1/z) and ρ on (1, 1/h_f², 1/z) over the fit set."""
    import numpy as np

    h_f, z = np.asarray(h_f, dtype=float), np.asarray(z, dtype=float)
    one = np.ones_like(h_f)
    cb = np.linalg.lstsq(np.column_stack([one, 1 / h_f, 1 / z]), np.asarray(b, dtype=float), rcond=None)[0]
    cr = np.linalg.lstsq(np.column_stack([one, 1 / h_f**2, 1 / z]), np.asarray(rho, dtype=float), rcond=None)[0]
    return tuple(float(v) for v in cb), tuple(float(v) for v in cr)


__all__ = ["Calibration", "UNCALIBRATED", "GearValidity", "current", "current_split", "document", "for_coupling",
           "read", "from_document", "split_enabled", "split_from_document",
           "resolve", "gear_quantities", "gear_validity", "validity", "validity_summary",
           "fit_path", "fit_targets", "fit_coefficients", "fit_joint", "fit_residual_rms", "joint_terms",
           "neighbour_coupling"]
