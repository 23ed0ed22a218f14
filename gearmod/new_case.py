"""``gearmod new-case``: a consistent case spec from a few inputs (docs/contract.md#gearmod-new-case).

From the teeth z, the module m, the pressure angle α, the profile-shift coefficients x and the face
widths b of a spur pair it derives every other geometric field of a case file:

- tip and root diameters from the basic rack, d_a = m(z + 2 + 2x), d_f = m(z − 2.5 + 2x)
  (addendum h_aP = 1.0 m, dedendum h_fP = 1.25 m, hob tip radius ρ_fP = 0.25 m: the usual ISO 53
  basic-rack proportions, **an assumption** written into the spec's ``assumptions``; no tip
  shortening);
- tooth thickness at the reference circle without thinning, s = m(π/2 + 2x tan α) (spec.py);
- the operating pressure angle from the no-backlash meshing condition,
  inv α_w = inv α + 2 tan α (x₁ + x₂)/(z₁ + z₂), inv φ = tan φ − φ, and the centre distance
  a = a₀ cos α / cos α_w with a₀ = m(z₁ + z₂)/2 (textbook involute geometry, e.g. ISO 21771's
  relations for external spur gears), plus Δa = j_n / (2 sin α_w) for a normal backlash j_n;
- no profile modifications (a new case has no stale reliefs).

Helical pairs (``--helix-angle`` β > 0, ``--hand`` of the pinion; ISO 21771 conventions,
docs/cases.md#helical-pairs): the module, pressure angle and shifts given are the normal ones m_n,
α_n, x (x m_n); the reference diameter is d = z m_n / cos β, the tip and root diameters
d_a = d + 2 m_n (1 + x), d_f = d − 2 m_n (1.25 − x), the normal thickness s_n = m_n (π/2 + 2x tan α_n),
and the centre distance follows from the transverse operating pressure angle,
inv α_wt = inv α_t + 2 tan α_n (x₁ + x₂)/(z₁ + z₂) with tan α_t = tan α_n / cos β,
a = a₀ cos α_t / cos α_wt, a₀ = m_n (z₁ + z₂)/(2 cos β), plus Δa = j_n / (2 sin α_wt cos β_b)
(sin β_b = sin β cos α_n) for a normal backlash j_n. With β = 0 every number is the spur one.

Material defaults (steel: E = 206 000 MPa, ν = 0.3, ρ = 7.85e-6 kg/mm³) and the bore (half the
root diameter when not given) are assumptions, listed in the spec. The spec is parsed and validated
(:func:`gearmod.spec.parse_case`) before it is written, so ``gearmod analyze`` accepts it.
"""

from __future__ import annotations

import math

from .errors import GearmodInputError

__all__ = ["involute", "inverse_involute", "operating_pressure_angle", "new_case_toml"]

ADDENDUM = 1.0  # h_aP / m (basic rack, assumption)
DEDENDUM = 1.25  # h_fP / m (basic rack, assumption)
HOB_TIP_RADIUS = 0.25  # ρ_fP / m (basic rack, assumption)
#: the smallest ``--backlash`` [mm]: the spec writes the centre distance to 6 decimals (1e-6 mm) and the
#: thicknesses to 12 digits, so a smaller one (zero included) could be written as a negative backlash,
#: which every command refuses; 1e-5 mm moves the centre distance by 5e-6 mm or more, five rounding steps
MIN_BACKLASH_MM = 1e-5


def involute(phi: float) -> float:
    """inv φ = tan φ − φ [rad]."""
    return math.tan(phi) - phi


def inverse_involute(v: float) -> float:
    """φ with inv φ = v (0 ≤ v < inv 80°), by Newton's method on tan φ − φ − v (d/dφ = tan²φ)."""
    if not (math.isfinite(v) and 0 <= v < involute(math.radians(80))):
        raise GearmodInputError("--shift", f"gives an involute function {v!r} outside 0 .. inv 80 deg")
    phi = (3 * v) ** (1 / 3) if v > 0 else 0.0  # inv φ ≈ φ³/3 for small φ
    phi = min(max(phi, 1e-6), math.radians(79.9))
    for _ in range(60):
        f = involute(phi) - v
        step = f / math.tan(phi) ** 2
        phi -= step
        if abs(step) < 1e-15:
            break
    return phi


def operating_pressure_angle(z1: int, z2: int, alpha: float, x1: float, x2: float) -> float:
    """α_w [rad] of a no-backlash external spur mesh: inv α_w = inv α + 2 tan α (x₁+x₂)/(z₁+z₂)."""
    return inverse_involute(involute(alpha) + 2 * math.tan(alpha) * (x1 + x2) / (z1 + z2))


def _pair_values(name, option, values, n=2):
    vals = list(values)
    if len(vals) == 1:
        vals = vals * n
    if len(vals) != n:
        raise GearmodInputError(option, f"give one value or one per gear (pinion gear), got {len(vals)}")
    for v in vals:
        try:
            finite = math.isfinite(float(v))
        except OverflowError:  # an integer beyond the float range (--teeth 1 followed by 400 zeros)
            raise GearmodInputError(option, "must be a finite number, got an integer too large for a float "
                                            f"(about {int(abs(int(v)).bit_length() * math.log10(2)) + 1} "
                                            "digits)") from None
        if not finite:
            raise GearmodInputError(option, f"must be finite, got {v!r}")
    return vals


def case_document(*, teeth, module_mm, pressure_angle_deg=20.0, shift=(0.0,), face_width_mm, torque_Nm,
                  name="new-case", backlash_mm=0.1, bore_diameter_mm=None, youngs_modulus_MPa=206000.0,
                  poisson_ratio=0.3, density_kg_per_mm3=7.85e-6, helix_angle_deg=0.0, hand=None) -> dict:
    """The TOML document (a dict in spec.py's schema) of the new case; see the module docstring."""
    z = [int(v) for v in _pair_values("teeth", "--teeth", teeth)]
    x = [float(v) for v in _pair_values("shift", "--shift", shift)]
    b = [float(v) for v in _pair_values("face_width", "--face-width", face_width_mm)]
    bores = None if bore_diameter_mm is None else [float(v) for v in _pair_values("bore", "--bore", bore_diameter_mm)]
    m = float(module_mm)
    if not (math.isfinite(m) and m > 0):
        raise GearmodInputError("--module", f"must be > 0 [mm], got {module_mm!r}")
    a_deg = float(pressure_angle_deg)
    if not (math.isfinite(a_deg) and 10.0 <= a_deg <= 35.0):
        raise GearmodInputError("--pressure-angle", f"must be within 10 .. 35 deg, got {pressure_angle_deg!r}")
    if any(v < 6 for v in z):
        raise GearmodInputError("--teeth", f"each gear needs at least 6 teeth, got {z}")
    if not (math.isfinite(float(backlash_mm)) and float(backlash_mm) >= MIN_BACKLASH_MM):
        raise GearmodInputError("--backlash", f"must be at least {MIN_BACKLASH_MM:g} mm, got {backlash_mm!r} (the "
                                              "centre distance is written to 1e-6 mm: a smaller backlash, zero "
                                              "included, can be written as a negative one)")
    b_deg = float(helix_angle_deg)
    if not (math.isfinite(b_deg) and 0.0 <= b_deg < 45.0):
        raise GearmodInputError("--helix-angle", f"must be within 0 .. 45 deg (45 excluded), got {helix_angle_deg!r}")
    if hand is not None and hand not in ("right", "left"):
        raise GearmodInputError("--hand", f"must be 'right' or 'left', got {hand!r}")
    if b_deg > 0.0 and hand is None:
        raise GearmodInputError("--hand", "missing: a helical pair (--helix-angle > 0) needs the pinion's hand, "
                                          "right or left")
    alpha, beta = math.radians(a_deg), math.radians(b_deg)
    # transverse section (ISO 21771): m_t = m_n / cos β, tan α_t = tan α_n / cos β; β = 0: the spur values
    mt = m / math.cos(beta)
    alpha_t = math.atan(math.tan(alpha) / math.cos(beta)) if b_deg else alpha
    aw = inverse_involute(involute(alpha_t) + 2 * math.tan(alpha) * (x[0] + x[1]) / (z[0] + z[1]))
    cos_bb = math.sqrt(1.0 - (math.sin(beta) * math.cos(alpha)) ** 2)  # cos β_b, sin β_b = sin β cos α_n
    a0 = mt * (z[0] + z[1]) / 2
    a = a0 * math.cos(alpha_t) / math.cos(aw) + float(backlash_mm) / (2 * math.sin(aw) * cos_bb)
    assumptions = [
        f"Generated by gearmod new-case from z = {z[0]}/{z[1]}, m = {m:g} mm, alpha = {a_deg:g} deg, "
        f"x = {x[0]:g}/{x[1]:g}, b = {b[0]:g}/{b[1]:g} mm.",
        f"Basic rack (assumed, the usual ISO 53 proportions): addendum {ADDENDUM:g} m, dedendum {DEDENDUM:g} m, "
        f"hob tip radius {HOB_TIP_RADIUS:g} m; d_a = m(z + 2 + 2x), d_f = m(z - 2.5 + 2x), no tip shortening.",
        "Tooth thicknesses from the shifts without thinning, s = m(pi/2 + 2x tan alpha).",
        f"Centre distance from the operating pressure angle {math.degrees(aw):.4f} deg "
        f"(inv alpha_w = inv alpha + 2 tan alpha (x1 + x2)/(z1 + z2)) plus {float(backlash_mm):g} mm normal "
        "backlash as Delta a = j_n/(2 sin alpha_w).",
        f"Material assumed: E = {youngs_modulus_MPa:g} MPa, nu = {poisson_ratio:g}, "
        f"density {density_kg_per_mm3:g} kg/mm^3.",
        "No profile modifications.",
    ]
    if bores is None:
        assumptions.append("Bore diameters assumed: half the root diameter.")
    if b_deg:
        assumptions.insert(1, f"Helical, beta = {b_deg:g} deg, {hand}-hand pinion: module, pressure angle and shifts "
                              "are normal values (ISO 21771); d = z m_n / cos beta, d_a = d + 2 m_n (1 + x), "
                              "d_f = d - 2 m_n (1.25 - x), centre distance from the transverse operating pressure "
                              "angle, backlash as Delta a = j_n / (2 sin alpha_wt cos beta_b).")
    gears = {}
    for k, which in enumerate(("pinion", "gear")):
        da = mt * z[k] + m * (2 * ADDENDUM + 2 * x[k])
        df = mt * z[k] - m * (2 * DEDENDUM - 2 * x[k])
        gears[which] = {
            "teeth": z[k],
            "module_mm": m,
            "pressure_angle_deg": a_deg,
            "face_width_mm": b[k],
            "tip_diameter_mm": round(da, 6),
            "root_diameter_mm": round(df, 6),
            "bore_diameter_mm": round(df / 2, 3) if bores is None else bores[k],
            "hob_tip_radius_mm": HOB_TIP_RADIUS * m,
            "addendum_modification_mm": x[k] * m,
            "youngs_modulus_MPa": float(youngs_modulus_MPa),
            "poisson_ratio": float(poisson_ratio),
            "density_kg_per_mm3": float(density_kg_per_mm3),
        }
    pair = {"centre_distance_mm": round(a, 6), "torque_Nm": float(torque_Nm)}
    if b_deg:
        pair["helix_angle_deg"] = b_deg
        gears["pinion"]["hand"] = hand
    elif hand is not None:
        gears["pinion"]["hand"] = hand  # allowed on a spur pair, without effect (docs/cases.md)
    return {
        "name": name,
        "source": "gearmod new-case",
        "assumptions": assumptions,
        "pair": pair,
        "pinion": gears["pinion"],
        "gear": gears["gear"],
    }


# which new-case options set a spec value that the validation refuses (the spec field stays in the
# message, in parentheses): the user gave the options, not the derived diameters or centre distance
_OPTION_OF_KEY = {
    "face_width_mm": "--face-width", "bore_diameter_mm": "--bore", "torque_Nm": "--torque",
    "centre_distance_mm": "--shift/--backlash", "tip_diameter_mm": "--shift", "thickness_mm": "--shift",
    "addendum_modification_mm": "--shift", "root_diameter_mm": "--teeth/--shift", "teeth": "--teeth",
    "module_mm": "--module", "helix_angle_deg": "--helix-angle", "hand": "--hand", "name": "--name",
}


def _as_option(e: GearmodInputError) -> GearmodInputError:
    """The error with its field named by the option(s) that set it, e.g. ``--bore (pinion.bore_diameter_mm)``."""
    key = e.field.rsplit(".", 1)[-1]
    opt = _OPTION_OF_KEY.get(key)
    if opt is None:
        return e
    return GearmodInputError(f"{opt} ({e.field})", e.reason)


def new_case_toml(**kw) -> str:
    """The validated case spec (TOML text) of :func:`case_document`'s inputs; a validation error names
    the option that set the refused value, with the spec field in parentheses. The text is validated as
    written (its numbers rounded), so that ``gearmod analyze`` accepts what is written."""
    import tomllib

    from .spec import case_to_toml, parse_case
    from .spec_errors import SpecErrors

    doc = case_document(**kw)
    try:
        pair = parse_case(doc, default_name=kw.get("name", "new-case"))
        text = case_to_toml(pair)
        parse_case(tomllib.loads(text), default_name=kw.get("name", "new-case"))
    except SpecErrors as e:
        raise SpecErrors([_as_option(x) for x in e.errors]) from None
    except GearmodInputError as e:
        raise _as_option(e) from None
    return text
