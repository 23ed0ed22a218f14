"""Fast analytical tooth-pair compliance (docs/theory.md#tooth-compliance).

Per unit face width (q [m²/N]; a slice of width L_s has compliance q / L_s [m/N]):

- tooth bending, shear, axial compression by the potential-energy method integrated
  over the real generated tooth (trochoid + involute), the tooth a cantilever on its
  centreline fixed where the fillet meets the root circle (Yang & Lin 1987; Tian 2004;
  Ma, Song, Pang & Wen 2014, Eng. Fail. Anal. 44:179)::

      q_b = ∫ [cosβ (y_c − y) − x_c sinβ]² / (E' (2/3) h³) dy
      q_s = ∫ 1.2 cos²β / (G 2h) dy,       q_a = ∫ sin²β / (E' 2h) dy

  E' = E/(1−ν²) in plane strain (default; plane stress E' = E), G = E/(2(1+ν)).
- plane stress (``plane="stress"``, docs/theory.md#plane-strain-or-plane-stress): the 2-D problem in
  plane stress is the plane-strain one with Lamé's λ replaced by λ* = 2λμ/(λ + 2μ), μ unchanged
  (:func:`gearmod.compliance.fe.lame_plane`), so a term ∝ 1/E' = (1−ν²)/E takes the factor
  1/(1−ν²) and a term ∝ 1/G none (derived). Besides the beam's E', the FE-calibrated Sainsot
  foundation term and the rim part of the shared body term are multiplied by 1/(1−ν²)
  (:func:`plane_factor`): an assumption (their ν-dependence is not known; they are fitted to the
  plane-strain FE at ν = 0.3 and taken to scale as normal-modulus terms); the annulus torsion (∝ 1/G)
  and the Hertz term (a 3-D line contact) are unchanged. Checked against the plane-stress 2-D FE
  (tests/validation/test_plane_stress.py).
- fillet-foundation (body) compliance of Sainsot, Velex & Duverger 2004 (J. Mech. Des.
  126:748), with S_f = 2 r_f θ_f (arc) and u_f measured on the centreline from the root
  circle r_f to where the load line crosses it::

      q_f = cos²β / E · [L*(u_f/S_f)² + M*(u_f/S_f) + P*(1 + Q* tan²β)]

- the wind-up of the gear body between bore and root circle, *shared by all loaded
  teeth* (docs/theory.md#tooth-compliance): torsion of the plane annulus r_i..r_f under the torque F r_b,
  θ = F r_b (1/r_i² − 1/r_f²)/(4π G L), seen along the line of action as
  c_w = r_b² (1/r_i² − 1/r_f²) / (4π G L) [m/N]. Sainsot's formula was fitted to single
  loaded teeth on a body clamped at the bore, so it already contains this wind-up once;
  gearmod splits it into a local part (q_f − c_w L, per tooth) and the shared c_w acting
  on the sum of the loads. A single loaded tooth thus sees Sainsot exactly; two loaded
  teeth share the body rotation. Where q_f < c_w L the local part is clipped at 0 and a
  warning flag is set (outside Sainsot's fit).
- calibration against the whole-gear plane-strain FE reference (issue 4; the coefficients,
  fit set, residuals, validity range and provenance are data: ``data/calibration.json``,
  read by :mod:`gearmod.compliance.calibration`; ``studies/fit_calibration.py`` re-derives
  them from the uncalibrated model, ``calibration=None``; fitted corrections, the documented last resort — physics
  first: the FE showed the kernel's structure, local per-tooth terms in series with one
  body term shared by the loaded teeth, reproduces the fully coupled FE to 1–2 % in PPTE
  and mean stiffness once both terms have the FE values; what is wrong is their size):
  * PE beam terms × β(h_f) = 0.8342 + 0.2371/h_f and Sainsot's term × b(h_f, z, s_R/m) = max(1.0894 −
    0.6421/h_f + 1.0649/z − 0.4703/(s_R/m), 0) (:func:`rim_modules`), one joint least squares of the FE
    self term S_FE ≈ β B + b q_f along the path on 19 gear/bore variants of the built-in gears (z = 28/43/50,
    m = 3 mm, h_f = 1.26–4.69) and the fit half of the population study (z = 18–70, h_f = 1.04–1.46, rims
    1.2–5 modules; issue 17); the forms are assumptions (no source): the FE's per-gear β rises from 0.86 to
    1.11 as h_f falls, a constant β tilts the single-tooth compliance along the flank (docs/theory.md, FE
    calibration);
  * shared body term c_s = c_w + ρ(h_f, z)/E per unit width, ρ = 2.139 − 1.856/h_f² − 19.19/z
    (FE neighbour-tooth coupling; the annulus torsion c_w alone is 40–60 % of it — the rest
    is rim deformation under the loaded tooth felt by its neighbours; residual ≤ 8 % for
    h_f ≥ 1.5, 14 % at h_f = 1.33, z = 28);
  * for z < 28, the population extension's rim floor (issue 17; docs/theory.md, Calibration: population
    extension; :class:`gearmod.compliance.calibration_data.Extension`): ρ ≥ k s_R/m, k = 0.152, fitted on
    the fit half of the population's spur gears against the 2-D FE (an assumption in form, no source);
    its thin-rim hinge is 0 since the joint refit.
- Hertzian contact approach of Weber (Cornell 1981, J. Mech. Des. 103:447), load
  dependent, per body i: δ_H = Σ_i 2F(1−ν_i²)/(π E_i L) [ln(2h_i/a) − ν_i/(2(1−ν_i))],
  with h_i the tooth half-thickness at the contact point (the reference depth of the beam
  model) and a = sqrt(4 F R/(π L E*)) the Hertz half-width, 1/E* = Σ (1−ν_i²)/E_i,
  R the relative radius of curvature (roll distances of the involutes; the tip round
  radius at a tip corner). Written as δ_H = F (A − κ ln F) with κ = ½ Σ 2(1−ν_i²)/(π E_i L).
  Option ``hertz="constant"``: Yang & Lin's 1/k_h = 4(1−ν²)/(π E L) (load independent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import GearmodInputError
from ..geometry import GearGeometry
from .calibration_data import resolve as resolve_calibration

# Sainsot, Velex & Duverger 2004, Table 1: X* = A/θf² + B hf² + C hf/θf + D/θf + E hf + F
_SAINSOT = {
    "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
}
# Range of the fit [verify in FE, issue 4]: gearmod.compliance.calibration.validity reports it
SAINSOT_HF_RANGE = (1.4, 7.0)
SAINSOT_THETA_RANGE_DEG = (2.5, 12.0)
# FE calibration (issue 4, refitted for issue 17): coefficients in data/calibration.json (module docstring).
# The module constants BEAM_FE_FIT (a0, a1 of β = a0 + a1/h_f), FOUNDATION_FE_FIT (c0..c3 of
# b = c0 + c1/h_f + c2/z + c3/(s_R/m)) and SHARED_RIM_FIT (rho = c0 + c1/h_f² + c2/z) are readable (module
# __getattr__, from that file). The constant BEAM_FE_FACTOR = 0.90 of the first fit is gone (β depends on h_f).


def __getattr__(name):
    cal = resolve_calibration("fe") if name in ("BEAM_FE_FIT", "FOUNDATION_FE_FIT", "SHARED_RIM_FIT") else None
    if name == "BEAM_FE_FIT":
        return (cal.beam_factor, cal.beam_hf)
    if name == "FOUNDATION_FE_FIT":
        return cal.foundation
    if name == "SHARED_RIM_FIT":
        return cal.shared_rim
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def beam_fe_factor(h_f: float, calibration="fe") -> float:
    """Beam factor β(h_f) = a0 + a1/h_f of the PE beam terms [-] (1 for ``calibration=None``)."""
    return resolve_calibration(calibration).beam_factor_at(h_f)


def foundation_fe_factor(h_f: float, z: int, calibration="fe", rim_modules: float | None = None) -> float:
    """Factor b(h_f, z, s_R/m) = c0 + c1/h_f + c2/z + c3/(s_R/m) of Sainsot's term (1 for ``calibration=None``);
    ``rim_modules`` s_R/m (:func:`rim_modules`), needed by the shipped calibration."""
    return resolve_calibration(calibration).foundation_factor(h_f, z, rim_modules)


def shared_rim_term(h_f: float, z: int, calibration="fe", rim_modules: float | None = None) -> float:
    """Dimensionless rim part ρ of the shared body compliance (c_s = c_w + ρ/(E L)); 0 uncalibrated.
    ``rim_modules`` s_R/m (:func:`rim_modules`): the population extension's floor for z < 28 needs it."""
    return resolve_calibration(calibration).rim_term(h_f, z, rim_modules)


def sainsot_coefficients(theta_f: float, h_f: float) -> dict[str, float]:
    """L*, M*, P*, Q* of Sainsot et al. 2004 for θ_f [rad] and h_f = r_f / r_int [-]."""
    out = {}
    for k, (A, B, C, D, E, F) in _SAINSOT.items():
        out[k] = A / theta_f**2 + B * h_f**2 + C * h_f / theta_f + D / theta_f + E * h_f + F
    return out


@dataclass(frozen=True)
class ToothCompliance:
    """Per-unit-width compliances of one tooth along its flank, tabulated over roll angle.

    Arrays indexed like ``roll_rad`` (roll angle of the contact point on the involute,
    extended below the form point for corner contacts of the mate). Units: q_* [m²/N]
    (compliance × face width), ``half_thickness_m`` h at the contact point [m].
    """

    roll_rad: np.ndarray
    q_bending: np.ndarray
    q_shear: np.ndarray
    q_axial: np.ndarray
    q_foundation: np.ndarray
    half_thickness_m: np.ndarray
    windup_q: float  # c_w × L [m²/N], shared body wind-up per unit width
    in_sainsot_range: bool  # read by gearmod.compliance.calibration.validity (analyze's model_warnings)

    @property
    def q_tooth(self) -> np.ndarray:
        return self.q_bending + self.q_shear + self.q_axial

    @property
    def q_local(self) -> np.ndarray:
        """Tooth + local foundation (Sainsot minus the shared wind-up, clipped ≥ 0)."""
        return self.q_tooth + np.maximum(self.q_foundation - self.windup_q, 0.0)

    def at(self, roll, what: str = "q_local"):
        return np.interp(roll, self.roll_rad, getattr(self, what))


def tooth_compliance(g: GearGeometry, *, plane: str = "strain", n_roll: int = 240,
                     roll_lo: float | None = None, shared_windup: bool = True,
                     calibration="fe") -> ToothCompliance:
    """Tabulate the potential-energy + Sainsot compliances of one tooth (module docstring).

    Parameters
    ----------
    g : GearGeometry
    plane : "strain" | "stress"
    n_roll : number of roll-angle samples from ``roll_lo`` (default: 70 % of the form
        roll angle) to the tip-round tangency.
    shared_windup : split Sainsot's term into local + shared body wind-up (default) or
        keep it all local (``False``: the body coupling is then absent).
    calibration : ``"fe"`` (default) the shipped FE calibration (``data/calibration.json``);
        ``None`` or ``"none"`` the uncalibrated terms (beam × 1, Sainsot × 1, no rim term);
        or a :class:`gearmod.compliance.calibration.Calibration`.
    """
    cal = resolve_calibration(calibration)
    lo = 0.7 * g.roll_form_rad if roll_lo is None else roll_lo
    hi = g.tip_round["tangency_roll"]
    eps = np.linspace(lo, hi, n_roll)
    qb, qs, qa, qf, xc = _section_parts(g, eps, 1.0, plane, cal)
    theta_f = g.root_half_angle
    h_f = g.rf / g.ri
    L_unit = 1.0
    windup = windup_compliance(g, L_unit, calibration=cal, plane=plane) if shared_windup else 0.0
    in_range = (SAINSOT_HF_RANGE[0] <= h_f <= SAINSOT_HF_RANGE[1]
                and SAINSOT_THETA_RANGE_DEG[0] <= math.degrees(theta_f) <= SAINSOT_THETA_RANGE_DEG[1]
                and bool(np.all(qf >= windup)))
    return ToothCompliance(eps, qb, qs, qa, qf, xc, windup, in_range)


def plane_factor(nu: float, plane: str) -> float:
    """Factor [-] of the plane-strain normal-modulus terms (∝ (1−ν²)/E) in ``plane``: 1 in plane strain,
    1/(1−ν²) in plane stress (λ → λ* = 2λμ/(λ+2μ), module docstring); applied to the foundation and rim terms."""
    if plane not in ("strain", "stress"):
        raise GearmodInputError("--plane", f"must be 'strain' or 'stress', got {plane!r}")
    return 1.0 if plane == "strain" else 1.0 / (1.0 - nu**2)


def windup_compliance(g: GearGeometry, width_m: float, calibration="fe", plane: str = "strain") -> float:
    """Shared body compliance along the LOA [m/N]: annulus torsion c_w = r_b²(1/r_i² − 1/r_f²)/(4π G L)
    plus the FE-calibrated rim term ρ(h_f, z)/(E L) (module docstring; ρ = 0 for ``calibration=None``)."""
    return (_annulus_torsion(g) + _rim_part(g, g.rf / g.ri, rim_modules(g), calibration, plane)) / width_m


def _annulus_torsion(g: GearGeometry) -> float:
    """r_b²(1/r_i² − 1/r_f²)/(4π G) [m²/N]: the annulus torsion per unit width (module docstring)."""
    mat = g.gear.material
    G = mat.youngs_modulus_Pa / (2.0 * (1.0 + mat.poisson_ratio))
    return g.rb**2 * (1.0 / g.ri**2 - 1.0 / g.rf**2) / (4.0 * math.pi * G)


def _rim_part(g: GearGeometry, h_f: float, rim_mod: float, calibration, plane: str) -> float:
    """ρ(h_f, z, s_R/m)/E times the plane factor [m²/N]: the calibrated rim part per unit width (module docstring)."""
    mat = g.gear.material
    rim = resolve_calibration(calibration).rim_term(h_f, g.z, rim_mod) / mat.youngs_modulus_Pa
    rim *= plane_factor(mat.poisson_ratio, plane)
    return rim


def torsion_compliance(g: GearGeometry, width_m: float) -> float:
    """The annulus-torsion part c_w = r_b²(1/r_i² − 1/r_f²)/(4π G L) of :func:`windup_compliance` [m/N] (the
    module docstring; the body's rigid rotation, the same along the line of action at every contact point)."""
    return _annulus_torsion(g) / width_m


def normal_section_rim_compliance(g: GearGeometry, width_m: float, calibration="fe", plane: str = "strain") -> float:
    """The FE-calibrated rim part ρ/(E L) of :func:`windup_compliance` [m/N] of the gear's normal section: its spur
    twin, the gear with the same teeth z, normal module m_n, dedendum, shift and rim thickness r_f − r_i at β = 0
    (radii r − z (m_t − m_n)/2, m_t the transverse module; ρ(h_f, z, s_R/m) at h_f = r_f/r_i and s_R/m = (r_f −
    r_i)/m_n of that section). A spur gear's is its own rim part. The rim part is the neighbour teeth's share of
    the 2-D calibration's shared body term (the module docstring: "rim deformation under the loaded tooth felt by
    its neighbours"); on a helical gear the neighbour teeth are the normal section's (docs/REPRODUCTION.md Study 14,
    *The spur twin's neighbour teeth*: the spur twin's 3-D neighbour tables serve the helical pair about as well as
    its own). Per unit of the normal load along the flank normal: the caller projects it onto the transverse line
    of action (÷ cos²β_b, gearmod.compliance.face_coupling.slot_coupling_blocks)."""
    shift = 0.5 * g.z * (g.m - g.normal_module_m)
    rf, ri = g.rf - shift, g.ri - shift
    return _rim_part(g, rf / ri, (g.rf - g.ri) / g.normal_module_m, calibration, plane) / width_m


def rim_modules(g: GearGeometry) -> float:
    """Rim thickness below the root circle in modules, s_R/m = (r_f − r_i)/m [-] (m the module of the section
    the 2-D terms are of: transverse for a helical gear); the calibration's rim floor reads it."""
    return (g.rf - g.ri) / g.m


def hertz_constant_q(E1: float, nu1: float, E2: float, nu2: float) -> float:
    """Yang & Lin constant Hertz compliance per unit width, 4(1−ν²)/(πE) per body pair [m²/N].

    For dissimilar materials the mean of the two bodies' values is used.
    """
    return 0.5 * (4 * (1 - nu1**2) / (math.pi * E1) + 4 * (1 - nu2**2) / (math.pi * E2))


def weber_terms(h1, h2, R, E1, nu1, E2, nu2, width_m):
    """Coefficients (A, κ) of Weber's approach δ_H = F (A − κ ln F) for a width L [m].

    δ_H = Σ_i c_i F [ln(2h_i) − ½ ln(4R/(π E* L)) − ν_i/(2(1−ν_i))] − (½Σ c_i) F ln F,
    c_i = 2(1−ν_i²)/(π E_i L). F in newtons; A [m/N], κ [m/N].
    """
    Estar = 1.0 / ((1 - nu1**2) / E1 + (1 - nu2**2) / E2)
    c1 = 2 * (1 - nu1**2) / (math.pi * E1 * width_m)
    c2 = 2 * (1 - nu2**2) / (math.pi * E2 * width_m)
    half_log_a = 0.5 * np.log(4.0 * R / (math.pi * Estar * width_m))
    A = (c1 * (np.log(2 * h1) - half_log_a - nu1 / (2 * (1 - nu1)))
         + c2 * (np.log(2 * h2) - half_log_a - nu2 / (2 * (1 - nu2))))
    kappa = 0.5 * (c1 + c2)
    return A, kappa


def hertz_pressure_factor(R, E1, nu1, E2, nu2, width_m):
    """p0 = P sqrt(F): P = sqrt(E*/(π L R)) for two cylinders (Johnson 1985, §4.2) [Pa/√N]."""
    Estar = 1.0 / ((1 - nu1**2) / E1 + (1 - nu2**2) / E2)
    return np.sqrt(Estar / (math.pi * width_m * R))


def normal_section_parts(g: GearGeometry, roll_rad, cos_beta: float, *, plane: str = "strain",
                         calibration="fe") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(q_bending, q_shear, q_axial, q_foundation) [m²/N per unit face width] at the roll angles ``roll_rad``
    of a wide helical tooth taken as the prism of its normal section (docs/theory.md, Helical teeth: the
    normal section), ``cos_beta`` = cos β of the helix angle at the reference circle [-].

    The same potential-energy beam and Sainsot integrals as :func:`tooth_compliance` (and the same FE
    calibration factors), on the section normal to the tooth line: every thickness of the transverse section
    (the half-thickness h(y), the load point's offset x_c, Sainsot's root chord S_f) times cos β, heights
    unchanged, the load angle to the centreline normal tan β_L → tan β_L cos β (the flank normal seen in that
    section: tan α_n = tan α_t cos β), and the result times cos β, the tooth line's length dz / cos β per face
    width dz carrying the load (a section's compliance per unit length of tooth line q_n is q_n cos β per unit
    face width). Derived here from the thin-slice model's own terms; the prism (the normal section constant
    along the tooth line at its reference-circle helix angle, the helix angle's change with radius left out) is
    an assumption, the classical "virtual spur gear" view of a helical tooth, not quoted from a source. With
    ``cos_beta`` = 1 the arrays are :func:`tooth_compliance`'s, bit for bit (tests/unit/test_normal_section.py)."""
    c = float(cos_beta)
    if not 0.0 < c <= 1.0:
        raise GearmodInputError("pair.helix_angle_deg", f"cos(beta) must be in (0, 1] (|beta| < 90 deg), got {c!r}")
    return _section_parts(g, np.asarray(roll_rad, dtype=float), c, plane, resolve_calibration(calibration))[:4]


def _section_parts(g: GearGeometry, eps: np.ndarray, c: float, plane: str, cal):
    """(q_bending, q_shear, q_axial, q_foundation, x_c) of :func:`tooth_compliance` at the roll angles ``eps``
    [rad] on the section whose thicknesses are c times the transverse ones (c = 1: the transverse section; c =
    cos β: :func:`normal_section_parts`), with the calibration ``cal``."""
    mat = g.gear.material
    E, nu = mat.youngs_modulus_Pa, mat.poisson_ratio
    f2d = plane_factor(nu, plane)
    Ep = E / (1.0 - nu**2) if plane == "strain" else E
    G = E / (2.0 * (1.0 + nu))
    R = g.radius_at_roll(eps)
    psi = g.half_angle(R)
    xc, yc = R * np.sin(psi), R * np.cos(psi)
    beta = np.arctan(eps) - psi  # load angle to the normal of the centreline (transverse)
    xc_t = xc
    if c != 1.0:
        xc = xc * c
        beta = np.arctan(np.tan(beta) * c)
    yy, hh = g.half_thickness_table(600)
    if c != 1.0:
        hh = hh * c
    qb = np.empty_like(eps)
    qs = np.empty_like(eps)
    qa = np.empty_like(eps)
    cb, sb = np.cos(beta), np.sin(beta)
    for k in range(len(eps)):
        mask = yy <= yc[k]
        y = np.append(yy[mask], yc[k])
        h = np.interp(y, yy, hh)
        arm = cb[k] * (yc[k] - y) - xc[k] * sb[k]
        qb[k] = np.trapezoid(arm**2 / (Ep * (2.0 / 3.0) * h**3), y)
        qs[k] = np.trapezoid(1.2 * cb[k] ** 2 / (G * 2.0 * h) * np.ones_like(y), y)
        qa[k] = np.trapezoid(sb[k] ** 2 / (Ep * 2.0 * h) * np.ones_like(y), y)
    theta_f = g.root_half_angle
    h_f = g.rf / g.ri
    co = sainsot_coefficients(theta_f, h_f)
    S_f = 2.0 * g.rf * theta_f
    if c != 1.0:
        S_f = S_f * c
    u_f = yc - xc * np.tan(beta) - g.rf
    ratio = u_f / S_f
    qf = cb**2 / E * (co["L"] * ratio**2 + co["M"] * ratio + co["P"] * (1.0 + co["Q"] * np.tan(beta) ** 2))
    qf = f2d * cal.foundation_factor(h_f, g.z, rim_modules(g)) * qf
    beam, shear = cal.beam_factor_at(h_f), cal.shear_factor_at(h_f)
    qb, qs, qa = beam * qb, shear * qs, shear * qa
    if c != 1.0:
        qb, qs, qa, qf = qb * c, qs * c, qa * c, qf * c
    return qb, qs, qa, qf, xc_t
