"""Inputs of gearmod: frozen, typed dataclasses, TOML loading/saving and validation.

Spec files (TOML) carry their units in the key names (``_mm``, ``_um``, ``_deg``, ``_Nm``,
``_MPa``); the dataclasses hold SI values with the unit in the attribute name. The one
conversion point is :mod:`gearmod.units`.

A case file has a top-level ``name``/``source``/``assumptions``, a ``[pair]`` table, a
``[pinion]`` and a ``[gear]`` table (geometry + material), and optional
``[modifications.pinion]`` / ``[modifications.gear]`` tables (the baseline design, same
schema as a DESIGN file) and an optional ``[analysis]`` table of per-case analysis defaults:
``n_harmonics`` (integer 1..50), the harmonics of k(t) the dynamic model uses when
``--harmonics`` is not given (default 7; ``GearPair.dynamic_harmonics``). A DESIGN file has
``case`` and ``[pinion]``/``[gear]`` tables with ``tip``/``root`` sub-tables, ``crowning_um`` and the
lead keys (docs/contract.md, docs/cases.md#lead-modifications). Helical pairs: ``[pair]
helix_angle_deg``, ``axial_offset_mm``, ``misalignment_um`` and ``[pinion] hand``
(docs/cases.md#helical-pairs); the new keys are written only when set, so a spur case prints as before.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import sys
import tomllib
from importlib import resources
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from . import units as u
from .errors import GearmodInputError
from .spec_errors import ErrorCollector as _Collect
from .spec_errors import SpecErrors
from .spec_types import (
    DEFAULT_N_HARMONICS,
    DENSITY_RANGE_KG_PER_M3,
    FACE_WIDTH_RANGE_MODULES,
    HANDS,
    LEAD_KEYS,
    MASS_RANGE_OF_DISC,
    MAX_ADDENDUM_MODIFICATION_MODULES,
    MAX_TORQUE_NM,
    MIN_TIP_ROUND_MODULES,
    MIN_TORQUE_NM,
    MODULE_RANGE_M,
    N_HARMONICS_RANGE,
    RELIEF_NAMES,
    RELIEF_TYPES,
    YOUNGS_RANGE_PA,
    Gear,
    GearModifications,
    GearPair,
    Material,
    Modifications,
    Rating,
    Relief,
    check_gear_fields,
    check_material_fields,
)

__all__ = [
    "DENSITY_RANGE_KG_PER_M3",
    "FACE_WIDTH_RANGE_MODULES",
    "MAX_ADDENDUM_MODIFICATION_MODULES",
    "MAX_TORQUE_NM",
    "MIN_TIP_ROUND_MODULES",
    "MIN_TORQUE_NM",
    "MODULE_RANGE_M",
    "RELIEF_NAMES",
    "RELIEF_TYPES",
    "YOUNGS_RANGE_PA",
    "Gear",
    "GearModifications",
    "GearPair",
    "Material",
    "Modifications",
    "Relief",
    "DEFAULT_N_HARMONICS",
    "N_HARMONICS_RANGE",
    "parse_case",
    "parse_modifications",
    "load_case",
    "load_design",
    "builtin_cases",
    "validate_gear_modifications",
    "case_to_toml",
    "design_to_toml",
    "SpecErrors",
]


def pair_geometry(pair):
    """:func:`gearmod.geometry.pair_geometry`, imported on first use (NumPy stays out of ``gearmod cases``)."""
    from .geometry import pair_geometry as _pair_geometry

    return _pair_geometry(pair)


# --------------------------------------------------------------------------- helpers
def _huge_integer(name: str, v: int) -> GearmodInputError:
    """The error of an integer beyond the float range (TOML allows ``torque_Nm = 1`` and 400 zeros:
    ``float()`` raised OverflowError, an internal error)."""
    return GearmodInputError(name, f"must be a finite number, got an integer too large for a float "
                                   f"(about {int(v.bit_length() * math.log10(2)) + 1} digits)")


def _number(table: dict, key: str, where: str, *, positive=True, allow_zero=False, default=None):
    """Read a finite real number from a TOML table, naming the field on error."""
    name = f"{where}.{key}" if where else key
    if key not in table:
        if default is not None:
            return default
        raise GearmodInputError(name, "missing")
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise GearmodInputError(name, f"must be a number, got {type(v).__name__} {v!r}")
    try:
        v = float(v)
    except OverflowError:
        raise _huge_integer(name, v) from None
    if not math.isfinite(v):
        raise GearmodInputError(name, f"must be finite, got {v}")
    if positive and (v < 0 or (v == 0 and not allow_zero)):
        raise GearmodInputError(name, f"must be {'>= 0' if allow_zero else '> 0'}, got {v:g}")
    return v


_MAX_FLOAT_INT = int(sys.float_info.max)  # the largest integer float() converts


def _integer(table: dict, key: str, where: str, lo: int):
    name = f"{where}.{key}"
    if key not in table:
        raise GearmodInputError(name, "missing")
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, int):
        raise GearmodInputError(name, f"must be an integer, got {v!r}")
    if abs(v) > _MAX_FLOAT_INT:  # the geometry computes with it as a float (OverflowError)
        raise _huge_integer(name, v)
    if v < lo:
        raise GearmodInputError(name, f"must be >= {lo}, got {v}")
    return int(v)


def _check_keys(table: Any, allowed: set[str], where: str):
    if not isinstance(table, dict):
        raise GearmodInputError(where, f"must be a table, got {type(table).__name__}")
    extra = sorted(set(table) - allowed)
    c = _Collect()
    for key in extra:
        c.errors.append(GearmodInputError(f"{where}.{key}", f"unknown key (allowed: {', '.join(sorted(allowed))})"))
    c.check()


# --------------------------------------------------------------------------- TOML parsing
_GEAR_KEYS = {
    "teeth", "module_mm", "pressure_angle_deg", "face_width_mm", "thickness_mm", "tip_diameter_mm",
    "root_diameter_mm", "bore_diameter_mm", "hob_tip_radius_mm", "addendum_modification_mm",
    "tip_round_radius_mm", "youngs_modulus_MPa", "poisson_ratio", "density_kg_per_mm3", "mass_kg",
    "inertia_kg_m2", "base_diameter_mm", "hand",
    "tip_edge", "chamfer_leg_mm", "chamfer_angle_deg", "chamfer_corner_radius_mm",  # gearmod.tip_edge
    "web_thickness_mm", "web_offset_mm", "hub_diameter_mm",  # a rim on a web (docs/cases.md#web-and-hub)
}
_PAIR_KEYS = {"centre_distance_mm", "torque_Nm", "backlash_mm", "helix_angle_deg", "axial_offset_mm",
              "misalignment_um"}
_CASE_KEYS = {"name", "source", "assumptions", "pair", "pinion", "gear", "modifications", "analysis", "rating"}
_RATING_KEYS = {"sigma_Hlim_MPa", "K_A", "Z_NT", "S_Hmin", "Z_L", "Z_v", "Z_R", "Z_W", "Z_X"}
_ANALYSIS_KEYS = {"n_harmonics"}
_GEARMOD_KEYS = {"tip", "root", "crowning_um", "end_relief_type", *LEAD_KEYS.values()}
_RELIEF_KEYS = {"type", "start_roll_deg", "magnitude_um", "end_roll_deg"}


def _parse_relief(t: Any, where: str, *, root: bool) -> Relief:
    _check_keys(t, _RELIEF_KEYS, where)
    kind_name = t.get("type", "linear")
    if not isinstance(kind_name, str) or kind_name not in RELIEF_TYPES:  # a list is unhashable
        raise GearmodInputError(f"{where}.type", f"must be 'linear' or 'parabolic', got {kind_name!r}")
    start = _number(t, "start_roll_deg", where, allow_zero=True)
    mag = _number(t, "magnitude_um", where, allow_zero=True)
    end = None
    if root:
        end = u.deg_to_rad(_number(t, "end_roll_deg", where, allow_zero=True))
    elif "end_roll_deg" in t:
        raise GearmodInputError(f"{where}.end_roll_deg", "a tip relief ends at the tip: remove this key")
    return Relief(RELIEF_TYPES[kind_name], u.deg_to_rad(start), u.um_to_m(mag), end)


def _parse_gear_mods(t: Any, where: str) -> GearModifications:
    c = _Collect()
    with c:
        _check_keys(t, _GEARMOD_KEYS, where)
    if not isinstance(t, dict):
        c.check()
    tip = root = None
    crown = 0.0
    with c:
        tip = _parse_relief(t["tip"], f"{where}.tip", root=False) if "tip" in t else None
    with c:
        root = _parse_relief(t["root"], f"{where}.root", root=True) if "root" in t else None
    with c:
        crown = u.um_to_m(_number(t, "crowning_um", where, allow_zero=True, default=0.0))
    lead = {}
    with c:
        lead = _parse_lead(t, where)
    c.check()
    return GearModifications(tip, root, crown, **lead)


def _parse_lead(t: dict, where: str) -> dict:
    """The lead-modification keys of a gear's modifications table (docs/cases.md#lead-modifications)."""
    c = _Collect()
    out = {}
    for name, key in LEAD_KEYS.items():
        with c:
            v = _number(t, key, where, positive=name != "helix_slope_m", allow_zero=True, default=0.0)
            out[name] = u.um_to_m(v) if key.endswith("_um") else u.mm_to_m(v)
    for end in ("I", "II"):
        mag, length = f"end_relief_{end}_um", f"end_relief_{end}_length_mm"
        if mag in t and length not in t:
            c.errors.append(GearmodInputError(f"{where}.{length}", f"missing: {mag} needs the relief's length "
                                                                   "(0 for none)"))
    kind = t.get("end_relief_type", "linear")
    if not isinstance(kind, str) or kind not in RELIEF_TYPES:
        c.errors.append(GearmodInputError(f"{where}.end_relief_type",
                                          f"must be 'linear' or 'parabolic', got {kind!r}"))
    else:
        out["end_kind"] = RELIEF_TYPES[kind]
    c.check()
    return out


def parse_modifications(t: Any, where: str = "", label: str = "design") -> Modifications:
    """Modifications from a table with ``pinion`` and ``gear`` sub-tables (DESIGN schema)."""
    prefix = f"{where}." if where else ""
    if not isinstance(t, dict):
        raise GearmodInputError(where or "design", f"must be a table, got {type(t).__name__}")
    c = _Collect()
    with c:
        pin = _parse_gear_mods(t.get("pinion", {}), f"{prefix}pinion")
    with c:
        gea = _parse_gear_mods(t.get("gear", {}), f"{prefix}gear")
    c.check()
    return Modifications(pin, gea, label)


def _parse_gear(t: Any, where: str, beta: float = 0.0) -> Gear:
    """A [pinion]/[gear] table; ``beta`` the pair's helix angle [rad] (the base-diameter check value is
    transverse: d_b = z m_n cos α_t / cos β).

    Every independent error of the table is reported at once (:class:`SpecErrors`): each key is read on its
    own, then the Material and Gear checks run on the keys that could be read
    (:func:`~gearmod.spec_types.check_gear_fields`). Skipped, as derived from an invalid key: the thickness
    computed from addendum_modification_mm when the module, pressure angle or shift is invalid, and the
    base_diameter_mm check value when the teeth, module or pressure angle is invalid."""
    c = _Collect()
    with c:
        _check_keys(t, _GEAR_KEYS, where)
    if not isinstance(t, dict):
        c.check()
    bad: set[str] = set()  # the Gear fields whose key could not be read

    def read(field, fn, *a, **kw):
        with c:
            return fn(*a, **kw)
        bad.add(field)  # reached only when fn raised (the collector recorded its error)

    def opt(key, field, conv=None, **kw):  # an optional key: None when not given or not read
        if key not in t:
            return None
        v = read(field, _number, t, key, where, **kw)
        return v if v is None or conv is None else conv(v)

    def req(key, field, **kw):  # a required length [mm -> m]: None when not read
        v = read(field, _number, t, key, where, **kw)
        return None if v is None else u.mm_to_m(v)

    teeth = read("teeth", _integer, t, "teeth", where, 6)
    m = read("module_m", _number, t, "module_mm", where)
    alpha = read("pressure_angle_rad", _number, t, "pressure_angle_deg", where)
    x_mm = read("addendum_modification_m", _number, t, "addendum_modification_mm", where, positive=False,
                default=math.nan)
    s = None
    if "thickness_mm" in t:
        s = read("thickness_m", _number, t, "thickness_mm", where)
    elif x_mm is not None and math.isfinite(x_mm):
        if m is not None and alpha is not None:
            # no thinning: s = m(π/2 + 2x tan α)
            s = m * (math.pi / 2) + 2 * x_mm * math.tan(math.radians(alpha))
            if s <= 0:
                c.errors.append(GearmodInputError(f"{where}.addendum_modification_mm",
                                                  "gives a non-positive tooth thickness"))
                s = None
    elif x_mm is not None:
        c.errors.append(GearmodInputError(f"{where}.thickness_mm", "missing (give it or addendum_modification_mm)"))
    if s is None:
        bad.add("thickness_m")
    e_mpa = read("youngs_modulus_Pa", _number, t, "youngs_modulus_MPa", where)
    nu = read("poisson_ratio", _number, t, "poisson_ratio", where, allow_zero=True)
    rho = read("density_kg_per_m3", _number, t, "density_kg_per_mm3", where, default=7.85e-6)
    mat_fields = {"youngs_modulus_Pa": None if e_mpa is None else u.mpa_to_pa(e_mpa), "poisson_ratio": nu,
                  "density_kg_per_m3": None if rho is None else rho * u.KG_PER_MM3}
    with c:  # the checks of the material keys that could be read (adds the invalid ones to bad)
        check_material_fields(SimpleNamespace(**mat_fields), bad)
    mat = Material(**mat_fields) if bad.isdisjoint(mat_fields) else None
    fields = dict(
        teeth=teeth,
        module_m=None if m is None else u.mm_to_m(m),
        pressure_angle_rad=None if alpha is None else u.deg_to_rad(alpha),
        face_width_m=req("face_width_mm", "face_width_m"),
        thickness_m=None if s is None else u.mm_to_m(s),
        tip_diameter_m=req("tip_diameter_mm", "tip_diameter_m"),
        root_diameter_m=req("root_diameter_mm", "root_diameter_m"),
        bore_diameter_m=req("bore_diameter_mm", "bore_diameter_m"),
        hob_tip_radius_m=req("hob_tip_radius_mm", "hob_tip_radius_m", allow_zero=True),
        material=mat,
        addendum_modification_m=u.mm_to_m(x_mm) if x_mm is not None and math.isfinite(x_mm) else None,
        tip_round_radius_m=opt("tip_round_radius_mm", "tip_round_radius_m", u.mm_to_m, allow_zero=True),
        mass_kg=opt("mass_kg", "mass_kg"),
        inertia_kg_m2=opt("inertia_kg_m2", "inertia_kg_m2"),
        **_tip_edge_fields(t, where, opt, c, bad),
        **_web_fields(t, opt),
    )
    defaults = {f.name: f.default for f in dataclasses.fields(Gear)}
    with c:  # the Gear checks of the keys that could be read (adds the fields found invalid to bad)
        check_gear_fields(SimpleNamespace(**{**defaults, **fields}), bad)
    if "base_diameter_mm" in t and bad.isdisjoint({"teeth", "module_m", "pressure_angle_rad"}):
        # a stated check value: must agree with z m cos α
        db = read("base_diameter", _number, t, "base_diameter_mm", where)
        calc = teeth * m * math.cos(math.radians(alpha))
        if beta != 0.0:  # transverse section (ISO 21771): m_t = m_n / cos β, tan α_t = tan α_n / cos β
            calc = teeth * m / math.cos(beta) * math.cos(math.atan(math.tan(math.radians(alpha)) / math.cos(beta)))
        if db is not None and abs(db - calc) > 0.01:
            c.errors.append(GearmodInputError(f"{where}.base_diameter_mm",
                                              f"stated {db} mm but z·m_t·cos α_t = {calc:.3f} mm"))
    c.check()
    return Gear(**fields)


def _check_mass_inertia(g: Gear, where: str) -> None:
    """A stated mass / inertia within :data:`MASS_RANGE_OF_DISC` of a solid disc (tip diameter × face width).

    Run after the geometry checks (parse_case), so that a tip diameter that does not fit the tooth is
    reported as such, not as an implausible mass; products, not powers, so that no size overflows."""
    r_a = g.tip_diameter_m / 2
    m_disc = g.material.density_kg_per_m3 * math.pi * r_a * r_a * g.face_width_m
    lo, hi = MASS_RANGE_OF_DISC
    for key, v, ref, unit in (("mass_kg", g.mass_kg, m_disc, "kg"),
                              ("inertia_kg_m2", g.inertia_kg_m2, m_disc * r_a**2 / 2, "kg m^2")):
        if v is not None and not lo * ref <= v <= hi * ref:
            raise GearmodInputError(f"{where}.{key}", f"{v:g} {unit} is implausible for this gear: a solid disc of "
                                                      f"its tip diameter and face width has {ref:.4g} {unit} "
                                                      f"(allowed {lo:g} .. {hi:g} times that)")


MAX_NAME_BYTES = 255  # a case name is a folder-name component and a TOML string


def _check_text(v: str, field: str, *, max_bytes: int = MAX_NAME_BYTES) -> None:
    """A name or label: no control characters (NUL included), at most ``max_bytes`` UTF-8 bytes."""
    bad = [c for c in v if ord(c) < 32 or 0x7F <= ord(c) < 0xA0 or c in "\u2028\u2029"]
    if bad:
        raise GearmodInputError(field, f"must not contain control characters (found U+{ord(bad[0]):04X})")
    try:
        n = len(v.encode("utf-8"))
    except UnicodeEncodeError:
        raise GearmodInputError(field, "is not valid Unicode text (a lone surrogate)") from None
    if n > max_bytes:
        raise GearmodInputError(field, f"is {n} bytes long; the limit is {max_bytes} bytes")


#: a stated backlash_mm must agree with the computed circumferential backlash j_t to within
#: max(BACKLASH_TOL_MM, BACKLASH_TOL_REL · j_t): stated values are rounded to ~0.01 mm
BACKLASH_TOL_MM = 0.01
BACKLASH_TOL_REL = 0.05


def _tip_edge_fields(t: dict, where: str, opt, c: _Collect, bad: set) -> dict:
    """``tip_edge`` and the chamfer keys of a [pinion]/[gear] table (docs/cases.md#tip-edge), only those given;
    ``opt`` reads an optional number (_parse_gear), errors go to ``c`` and the unread fields to ``bad``."""
    out = {}
    if "tip_edge" in t:
        if not isinstance(t["tip_edge"], str):
            c.errors.append(GearmodInputError(f"{where}.tip_edge",
                                              f"must be \"round\" or \"chamfer\", got {t['tip_edge']!r}"))
            bad.add("tip_edge")
        else:
            out["tip_edge"] = t["tip_edge"]
    for key, field, conv in (("chamfer_leg_mm", "chamfer_leg_m", u.mm_to_m),
                             ("chamfer_angle_deg", "chamfer_angle_rad", u.deg_to_rad),
                             ("chamfer_corner_radius_mm", "chamfer_corner_radius_m", u.mm_to_m)):
        if key in t:
            out[field] = opt(key, field, conv)
    return out


def _web_fields(t: dict, opt) -> dict:
    """The web keys of a [pinion]/[gear] table (docs/cases.md#web-and-hub), only those given (a solid
    disc's Gear has none set); ``opt`` reads an optional number (_parse_gear)."""
    out = {}
    for key, field, kw in (("web_thickness_mm", "web_thickness_m", {}),
                           ("web_offset_mm", "web_offset_m", {"positive": False}),
                           ("hub_diameter_mm", "hub_diameter_m", {})):
        if key in t:
            out[field] = opt(key, field, u.mm_to_m, **kw)
    return out


def _rename_field(err: GearmodInputError, where: str) -> GearmodInputError:
    """Map a dataclass field name back to the spec key."""
    names = {
        "module_m": "module_mm", "face_width_m": "face_width_mm", "thickness_m": "thickness_mm",
        "tip_diameter_m": "tip_diameter_mm", "root_diameter_m": "root_diameter_mm",
        "bore_diameter_m": "bore_diameter_mm", "hob_tip_radius_m": "hob_tip_radius_mm",
        "tip_round_radius_m": "tip_round_radius_mm", "youngs_modulus": "youngs_modulus_MPa",
        "density": "density_kg_per_mm3", "chamfer_leg_m": "chamfer_leg_mm",
        "chamfer_angle_rad": "chamfer_angle_deg", "chamfer_corner_radius_m": "chamfer_corner_radius_mm",
    }
    f = names.get(err.field, err.field)
    if not f.startswith(where):
        f = f"{where}.{f}"
    return GearmodInputError(f, err.reason)


def parse_case(data: Any, *, default_name: str = "case", geometry: bool = True, baseline: bool = True) -> GearPair:
    """Build a :class:`GearPair` from a parsed TOML document; geometry is validated.

    Every error of the document is reported at once (:class:`SpecErrors` when several).
    ``geometry=False`` skips the meshing checks (``gearmod show`` of a built-in case, which the tests
    validate); ``baseline=False`` skips the check of the case's own reliefs against the tooth (a run
    with ``--unmodified`` or ``--design`` does not use them).
    """
    c = _Collect()
    with c:
        _check_keys(data, _CASE_KEYS, "case")
    if not isinstance(data, dict):
        c.check()
    for tab in ("pair", "pinion", "gear"):
        if tab not in data:
            c.errors.append(GearmodInputError(tab, "missing table"))
    with c:
        if "pair" in data:
            _check_keys(data["pair"], _PAIR_KEYS, "pair")
    ptab = data.get("pair") if isinstance(data.get("pair"), dict) else None
    beta = 0.0
    with c:
        if ptab is not None:
            beta = u.deg_to_rad(_number(ptab, "helix_angle_deg", "pair", allow_zero=True, default=0.0))
    hand = "right"
    with c:
        hand = _parse_hands(data, beta)
    gears = {}
    for which in ("pinion", "gear"):
        with c:
            try:
                if which in data:
                    gears[which] = _parse_gear(data[which], which, beta)
            except SpecErrors as e:
                raise SpecErrors([_rename_field(x, which) for x in e.errors]) from None
            except GearmodInputError as e:
                raise _rename_field(e, which) from None
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name:
        c.errors.append(GearmodInputError("name", "must be a non-empty string"))
    else:
        with c:
            _check_text(name, "name")
    assumptions = data.get("assumptions", [])
    if not isinstance(assumptions, list) or not all(isinstance(a, str) for a in assumptions):
        c.errors.append(GearmodInputError("assumptions", "must be a list of strings"))
    source = data.get("source", "")
    if not isinstance(source, str):
        c.errors.append(GearmodInputError("source", "must be a string"))
    mods = None
    with c:
        if "modifications" in data:  # only pinion/gear tables: an extra key is a typo, not ignored
            _check_keys(data["modifications"], {"pinion", "gear"}, "modifications")
        mods = parse_modifications(data.get("modifications", {}), "modifications", label="baseline")
    backlash = n_harmonics = centre = torque = None
    offset = misalignment = 0.0
    if ptab is not None:
        with c:
            offset = u.mm_to_m(_number(ptab, "axial_offset_mm", "pair", positive=False, default=0.0))
        with c:
            misalignment = u.um_to_m(_number(ptab, "misalignment_um", "pair", positive=False, default=0.0))
        with c:
            backlash = _number(ptab, "backlash_mm", "pair") if "backlash_mm" in ptab else None
        with c:
            centre = u.mm_to_m(_number(ptab, "centre_distance_mm", "pair"))
        with c:
            torque = _number(ptab, "torque_Nm", "pair")
    with c:
        if "analysis" in data:
            _check_keys(data["analysis"], _ANALYSIS_KEYS, "analysis")
            if "n_harmonics" in data["analysis"]:
                n_harmonics = _integer(data["analysis"], "n_harmonics", "analysis", N_HARMONICS_RANGE[0])
    c.check()
    pair = GearPair(
        name=name,
        pinion=gears["pinion"],
        gear=gears["gear"],
        centre_distance_m=centre,
        torque_Nm=torque,
        baseline=mods,
        source=source,
        assumptions=tuple(assumptions),
        stated_backlash_m=u.mm_to_m(backlash) if backlash is not None else None,
        n_harmonics=n_harmonics,
        rating=_parse_rating(data["rating"]) if "rating" in data else None,
        helix_angle_rad=beta,
        pinion_hand=hand,
        axial_offset_m=offset,
        misalignment_m=misalignment,
    )
    if not geometry:
        _check_masses(pair, c)
        return pair
    # geometry validation (meshing) lives with the geometry; the masses are checked against the
    # validated tip diameters
    geo = pair_geometry(pair)
    _check_masses(pair, c)
    if baseline:
        for which in ("pinion", "gear"):
            _validate_each_relief(mods.of(which), geo.gear(which), f"modifications.{which}", c)
    if backlash is not None:  # a stated value is used: as a check of the geometry (like base_diameter_mm)
        jt = u.m_to_mm(geo.backlash_circumferential_m)
        if abs(backlash - jt) > max(BACKLASH_TOL_MM, BACKLASH_TOL_REL * jt):
            c.errors.append(GearmodInputError(
                "pair.backlash_mm", f"stated {backlash:g} mm but the tooth thicknesses and centre distance give a "
                                    f"circumferential backlash j_t = {jt:.4f} mm (gearmod's dynamics uses the computed "
                                    "one): correct the thicknesses or centre distance, or remove backlash_mm"))
    c.check()
    return pair


def _check_masses(pair: GearPair, c: _Collect) -> None:
    """Both gears' stated mass and inertia (_check_mass_inertia), each error collected in ``c``."""
    for which in ("pinion", "gear"):
        with c:
            _check_mass_inertia(getattr(pair, which), which)
    c.check()


def _parse_hands(data: dict, beta: float) -> str:
    """``[pinion] hand`` (required when helical, "right" by default for spur) and the optional check
    value ``[gear] hand``, which must be the opposite one for a helical pair (an external pair)."""
    hands = {}
    for which in ("pinion", "gear"):
        t = data.get(which)
        if isinstance(t, dict) and "hand" in t:
            v = t["hand"]
            if not isinstance(v, str) or v not in HANDS:
                raise GearmodInputError(f"{which}.hand", f"must be \"right\" or \"left\", got {v!r}")
            hands[which] = v
    if beta == 0.0:
        return hands.get("pinion", "right")
    if "pinion" not in hands:
        raise GearmodInputError("pinion.hand", "missing: a helical pair (pair.helix_angle_deg > 0) needs the "
                                               "pinion's hand, \"right\" or \"left\"")
    if hands.get("gear") == hands["pinion"]:
        raise GearmodInputError("gear.hand", f"is {hands['gear']!r} like the pinion's: the gear of an external "
                                             "helical pair has the opposite hand")
    return hands["pinion"]


def _parse_rating(t) -> Rating:
    """The ``[rating]`` table (docs/cases.md#rating): σ_Hlim [MPa] and the ISO 6336-2 style factors."""
    _check_keys(t, _RATING_KEYS, "rating")
    kw = {k: _number(t, k, "rating") for k in _RATING_KEYS - {"sigma_Hlim_MPa"} if k in t}
    return Rating(sigma_Hlim_Pa=u.mpa_to_pa(_number(t, "sigma_Hlim_MPa", "rating")), **kw)


def builtin_cases() -> list[str]:
    """Names of the built-in cases shipped in gearmod/cases/."""
    files = resources.files("gearmod.cases")
    return sorted(p.name[:-5] for p in files.iterdir() if p.name.endswith(".toml"))


def _read_toml(path: Path, field_name: str) -> dict:
    """A TOML file: a regular file of at most :data:`gearmod.paths.MAX_INPUT_BYTES` (docs/contract.md#file-limits)."""
    from .paths import read_input_text

    text = read_input_text(path, field_name)
    if text.startswith("\ufeff"):  # a UTF-8 byte-order mark (Windows editors): not TOML, but no content either
        text = text[1:]
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise GearmodInputError(field_name, f"malformed TOML in {path}: {e}") from None
    except ValueError as e:  # an integer longer than Python's int-string limit (4300 digits)
        raise _long_integer_error(text, path, field_name, e) from None
    except RecursionError:  # arrays/inline tables nested ~1000 deep
        raise GearmodInputError(field_name, f"{path} nests arrays or tables too deeply") from None


_TABLE_LINE = re.compile(r"^\s*\[\[?\s*([^\]\[]+?)\s*\]\]?\s*(#.*)?$")  # [table] or [[array]]
_INTEGER_LINE = re.compile(r"^\s*([A-Za-z0-9_\-.\"' ]+?)\s*=\s*[+-]?(\d(?:_?\d)*)\s*(#.*)?$")  # key = 123


def _long_integer_error(text: str, path, field_name: str, e: ValueError) -> GearmodInputError:
    """tomllib's ValueError for an integer of more digits than ``sys.get_int_max_str_digits()``, as an
    error naming the key (``pair.torque_Nm: must be a finite number``) when it is a plain ``key = value``
    line, else naming the file's flag (``CASE``/``--design``)."""
    limit = sys.get_int_max_str_digits()
    table = ""
    for line in text.splitlines():
        t = _TABLE_LINE.match(line)
        if t:
            table = t.group(1).replace(" ", "")
            continue
        m = _INTEGER_LINE.match(line)
        if m and len(m.group(2).replace("_", "")) > limit:
            key = m.group(1).strip().strip("\"'")
            digits = len(m.group(2).replace("_", ""))
            return GearmodInputError(f"{table}.{key}" if table else key,
                                     f"must be a finite number, got an integer of {digits} digits")
    what = " ".join(str(e).split())[:120]
    return GearmodInputError(field_name, f"malformed TOML in {path}: {what}")


def load_case(case: str | Path | GearPair, *, baseline: bool = True, geometry: bool = True) -> GearPair:
    """A built-in case by name, or a TOML spec file path; a GearPair passes through.

    ``baseline``/``geometry``: see :func:`parse_case` (``geometry=False`` applies to built-in cases only:
    a user's file is always checked)."""
    if isinstance(case, GearPair):
        return case
    if not isinstance(case, (str, os.PathLike)):
        raise GearmodInputError("CASE", f"must be a built-in case name, a TOML spec path or a GearPair, got "
                                        f"{type(case).__name__}")
    name = str(case)
    if not name.strip():
        raise GearmodInputError("CASE", f"empty name (built-in cases: {', '.join(builtin_cases())})")
    if name in builtin_cases():
        text = resources.files("gearmod.cases").joinpath(f"{name}.toml").read_text(encoding="utf-8")
        return parse_case(tomllib.loads(text), default_name=name, geometry=geometry, baseline=baseline)
    if "\x00" in name:
        raise GearmodInputError("CASE", "the name contains a NUL character")
    p = Path(name)
    if not p.exists():
        raise GearmodInputError("CASE", f"{name!r} is neither a built-in case ({', '.join(builtin_cases())}) "
                                        "nor an existing file")
    return parse_case(_read_toml(p, "CASE"), default_name=p.stem, baseline=baseline)


def load_design(path: str | Path, pair: GearPair | None = None) -> Modifications:
    """Read a DESIGN file (docs/contract.md); validated against ``pair`` when given."""
    if not isinstance(path, (str, os.PathLike)):
        raise GearmodInputError("--design", f"must be the path of a DESIGN file, got {type(path).__name__}")
    p = Path(path)
    data = _read_toml(p, "--design")
    _check_keys(data, {"case", "label", "pinion", "gear"}, "design")
    label = data.get("label", p.stem)
    if not isinstance(label, str):
        raise GearmodInputError("design.label", f"must be a string, got {label!r}")
    _check_text(label, "design.label")
    mods = parse_modifications(data, "", label=label)
    if pair is not None:
        if "case" in data and data["case"] != pair.name:
            raise GearmodInputError("design.case", f"design is for case {data['case']!r}, not {pair.name!r}")
        geo = pair_geometry(pair)
        c = _Collect()
        for which in ("pinion", "gear"):
            _validate_each_relief(mods.of(which), geo.gear(which), which, c)
        c.check()
    if "pinion" not in data and "gear" not in data:  # an empty file is no design (issue 12), not "unmodified"
        raise GearmodInputError("--design", f"{p} defines no modifications (no [pinion] or [gear] table); "
                                            "use --unmodified for the pair without modifications")
    return mods


# --------------------------------------------------------------------------- validation
def _validate_each_relief(m: GearModifications, g, where: str, c) -> None:
    """:func:`validate_gear_modifications` of the tip relief, the root relief and the crowning one at a
    time inside the collector ``c``, so that every refused relief of a gear is reported."""
    from dataclasses import replace

    no_lead = {n: 0.0 for n in LEAD_KEYS}
    parts = (replace(m, root=None, crowning_m=0.0, **no_lead), replace(m, tip=None, crowning_m=0.0, **no_lead),
             replace(m, tip=None, root=None, **no_lead), replace(m, tip=None, root=None, crowning_m=0.0))
    for part in parts:
        with c:
            validate_gear_modifications(part, g, where)


def validate_gear_modifications(m: GearModifications, g, where: str) -> None:
    """Refuse reliefs outside the tooth or ending above their start (docs/theory.md#profile-modifications).

    ``g`` is the :class:`gearmod.geometry.GearGeometry` of that gear. Roll angles are
    checked against the tooth's form point and tip; the root relief must satisfy
    form ≤ ε_re ≤ ε_rs ≤ tip, the tip relief form ≤ ε_ts ≤ tip.
    """
    tol = 1e-9
    lo, hi = g.roll_form_rad, g.roll_tip_rad
    # a removal deeper than a module is no profile modification (it removes the tooth); without
    # this bound 1e300 um overflowed the kernel's harmonics to inf (issue 8 fuzzing)
    limit_um = min(u.m_to_um(g.m), 1000.0)  # the kernel's micro-geometry domain ends at 1 mm
    for name, rel in (("tip", m.tip), ("root", m.root)):
        if rel is not None and u.m_to_um(rel.magnitude_m) > limit_um:
            raise GearmodInputError(f"{where}.{name}.magnitude_um",
                                    f"{u.m_to_um(rel.magnitude_m):g} um is deeper than "
                                    f"{limit_um:g} um (the module, at most 1 mm): not a profile modification")
    if u.m_to_um(m.crowning_m) > limit_um:
        raise GearmodInputError(f"{where}.crowning_um", f"{u.m_to_um(m.crowning_m):g} um is deeper than "
                                                        f"{limit_um:g} um (the module, at most 1 mm)")
    _validate_lead(m, g, where, limit_um)
    if m.tip is not None:
        if not lo - tol <= m.tip.start_roll_rad <= hi + tol:
            raise GearmodInputError(
                f"{where}.tip.start_roll_deg",
                f"{u.rad_to_deg(m.tip.start_roll_rad):.3f} deg lies outside the tooth "
                f"(form {u.rad_to_deg(lo):.3f} .. tip {u.rad_to_deg(hi):.3f} deg)")
    if m.root is not None:
        r = m.root
        if not lo - tol <= r.start_roll_rad <= hi + tol:
            raise GearmodInputError(
                f"{where}.root.start_roll_deg",
                f"{u.rad_to_deg(r.start_roll_rad):.3f} deg lies outside the tooth "
                f"(form {u.rad_to_deg(lo):.3f} .. tip {u.rad_to_deg(hi):.3f} deg)")
        end = r.end_roll_rad if r.end_roll_rad is not None else lo
        if end > r.start_roll_rad + tol:
            raise GearmodInputError(f"{where}.root.end_roll_deg",
                                    f"{u.rad_to_deg(end):.3f} deg ends above its start "
                                    f"{u.rad_to_deg(r.start_roll_rad):.3f} deg")
        if end < lo - 0.5:  # far below the form point is a typo, not a design
            raise GearmodInputError(f"{where}.root.end_roll_deg", "lies far below the form point")


def _validate_lead(m: GearModifications, g, where: str, limit_um: float) -> None:
    """End reliefs and helix slope against the gear's face (docs/cases.md#lead-modifications): depths and
    |f_Hβ| at most ``limit_um`` (the normal module, at most 1 mm), b_I + b_II within the face width."""
    for name in ("end_I_mag_m", "end_II_mag_m", "helix_slope_m"):
        v = abs(u.m_to_um(getattr(m, name)))
        if v > limit_um:
            raise GearmodInputError(f"{where}.{LEAD_KEYS[name]}", f"{v:g} um is deeper than {limit_um:g} um "
                                                                  "(the module, at most 1 mm)")
    b = g.gear.face_width_m
    if m.end_I_len_m + m.end_II_len_m > b * (1.0 + 1e-12):
        raise GearmodInputError(f"{where}.end_relief_I_length_mm",
                                f"b_I + b_II = {u.m_to_mm(m.end_I_len_m):g} + {u.m_to_mm(m.end_II_len_m):g} mm "
                                f"exceeds the face width {u.m_to_mm(b):g} mm: the reliefs reach beyond the face")


# --------------------------------------------------------------------------- TOML writing
def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
        r = repr(float(f"{v:.12g}"))  # 12 significant digits: unit round trips read back exactly
        return r if ("." in r or "e" in r or "inf" in r or "nan" in r) else r + ".0"
    if isinstance(v, str):  # every control character escaped: the TOML always reads back
        return '"' + "".join(_ESCAPES.get(c) or (f"\\u{ord(c):04X}" if ord(c) < 32 or ord(c) == 0x7F else c)
                             for c in v) + '"'
    if isinstance(v, (list, tuple)):
        return "[\n" + "".join(f"    {_fmt(x)},\n" for x in v) + "]"
    raise TypeError(type(v))


_ESCAPES = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\t": "\\t", "\r": "\\r"}


def _table(name: str, d: dict) -> str:
    lines = [f"[{name}]"] + [f"{k} = {_fmt(v)}" for k, v in d.items() if v is not None]
    return "\n".join(lines) + "\n"


def _gear_table(g: Gear) -> dict:
    return {
        "teeth": g.teeth,
        "module_mm": u.m_to_mm(g.module_m),
        "pressure_angle_deg": u.rad_to_deg(g.pressure_angle_rad),
        "face_width_mm": u.m_to_mm(g.face_width_m),
        "thickness_mm": u.m_to_mm(g.thickness_m),
        "tip_diameter_mm": u.m_to_mm(g.tip_diameter_m),
        "root_diameter_mm": u.m_to_mm(g.root_diameter_m),
        "bore_diameter_mm": u.m_to_mm(g.bore_diameter_m),
        "hob_tip_radius_mm": u.m_to_mm(g.hob_tip_radius_m),
        "addendum_modification_mm": (u.m_to_mm(g.addendum_modification_m)
                                     if g.addendum_modification_m is not None else None),
        "tip_round_radius_mm": u.m_to_mm(g.tip_round_radius_m) if g.tip_round_radius_m is not None else None,
        "youngs_modulus_MPa": u.pa_to_mpa(g.material.youngs_modulus_Pa),
        "poisson_ratio": g.material.poisson_ratio,
        "density_kg_per_mm3": g.material.density_kg_per_m3 / u.KG_PER_MM3,
        "mass_kg": g.mass_kg,
        "inertia_kg_m2": g.inertia_kg_m2,
        **({} if g.tip_edge == "round" else {
            "tip_edge": g.tip_edge, "chamfer_leg_mm": u.m_to_mm(g.chamfer_leg_m),
            "chamfer_angle_deg": u.rad_to_deg(g.chamfer_angle_rad),
            "chamfer_corner_radius_mm": (u.m_to_mm(g.chamfer_corner_radius_m)
                                         if g.chamfer_corner_radius_m is not None else None)}),
        **({} if not g.has_web else {
            "web_thickness_mm": u.m_to_mm(g.web_thickness_m), "hub_diameter_mm": u.m_to_mm(g.hub_diameter_m),
            "web_offset_mm": u.m_to_mm(g.web_offset_m) if g.web_offset_m is not None else None}),
    }


def _rating_table(r) -> dict:
    d = {"sigma_Hlim_MPa": u.pa_to_mpa(r.sigma_Hlim_Pa)}
    d.update({k: float(getattr(r, k)) for k in ("K_A", "Z_NT", "S_Hmin", "Z_L", "Z_v", "Z_R", "Z_W", "Z_X")})
    return d


def _relief_table(r: Relief, root: bool) -> dict:
    d = {"type": RELIEF_NAMES[r.kind], "start_roll_deg": u.rad_to_deg(r.start_roll_rad),
         "magnitude_um": u.m_to_um(r.magnitude_m)}
    if root and r.end_roll_rad is not None:
        d["end_roll_deg"] = u.rad_to_deg(r.end_roll_rad)
    return d


def _lead_table(gm: GearModifications) -> dict:
    """The lead keys of a gear's modifications (only those that are set: a spur design reads as before)."""
    d = {key: (u.m_to_um(getattr(gm, name)) if key.endswith("_um") else u.m_to_mm(getattr(gm, name)))
         for name, key in LEAD_KEYS.items() if getattr(gm, name) != 0.0}
    for end in ("I", "II"):  # a relief's depth and length go together
        mag, length = f"end_relief_{end}_um", f"end_relief_{end}_length_mm"
        if mag in d or length in d:
            d.setdefault(mag, 0.0)
            d.setdefault(length, 0.0)
    if gm.end_kind != 1 or any(k.startswith("end_relief") for k in d):
        d["end_relief_type"] = RELIEF_NAMES[gm.end_kind]
    return d


def _mods_tables(mods: Modifications, prefix: str) -> str:
    out = []
    for which in ("pinion", "gear"):
        gm = mods.of(which)
        out.append(_table(f"{prefix}{which}", {"crowning_um": u.m_to_um(gm.crowning_m), **_lead_table(gm)}))
        if gm.tip is not None:
            out.append(_table(f"{prefix}{which}.tip", _relief_table(gm.tip, False)))
        if gm.root is not None:
            out.append(_table(f"{prefix}{which}.root", _relief_table(gm.root, True)))
    return "\n".join(out)


def _pair_extra(pair: GearPair) -> dict:
    """The helical / face-position keys of [pair], written when set (a spur case reads as before)."""
    d = {}
    if pair.helix_angle_rad != 0.0:
        d["helix_angle_deg"] = u.rad_to_deg(pair.helix_angle_rad)
    if pair.axial_offset_m != 0.0:
        d["axial_offset_mm"] = u.m_to_mm(pair.axial_offset_m)
    if pair.misalignment_m != 0.0:
        d["misalignment_um"] = u.m_to_um(pair.misalignment_m)
    return d


def _hand(pair: GearPair, which: str) -> dict:
    """``hand`` of a helical pair's gears (the gear's is the opposite: a check value); of a spur pair only a
    stated left hand of the pinion (it has no effect there)."""
    if pair.helix_angle_rad == 0.0:
        return {"hand": pair.pinion_hand} if which == "pinion" and pair.pinion_hand != "right" else {}
    other = {"right": "left", "left": "right"}[pair.pinion_hand]
    return {"hand": pair.pinion_hand if which == "pinion" else other}


def case_digest(pair) -> str:
    """SHA-256 of the canonical TOML of a case (a GearPair, built-in name or spec path; :func:`case_to_toml`): the
    run identity's ``case_digest`` and the ``case_digest`` of analyze, map and dynamics documents."""
    import hashlib

    return hashlib.sha256(case_to_toml(load_case(pair)).encode("utf-8")).hexdigest()


def case_to_toml(pair: GearPair) -> str:
    """The case as a TOML spec that :func:`load_case` reads back to an identical pair."""
    head = [f"name = {_fmt(pair.name)}", f"source = {_fmt(pair.source)}"]
    if pair.assumptions:
        head.append(f"assumptions = {_fmt(list(pair.assumptions))}")
    parts = ["\n".join(head) + "\n",
             _table("pair", {"centre_distance_mm": u.m_to_mm(pair.centre_distance_m),
                             "torque_Nm": float(pair.torque_Nm),
                             "backlash_mm": (u.m_to_mm(pair.stated_backlash_m)
                                             if pair.stated_backlash_m is not None else None),
                             **_pair_extra(pair)}),
             *([_table("analysis", {"n_harmonics": pair.n_harmonics})] if pair.n_harmonics is not None else []),
             *([_table("rating", _rating_table(pair.rating))] if pair.rating is not None else []),
             _table("pinion", {**_gear_table(pair.pinion), **_hand(pair, "pinion")}),
             _table("gear", {**_gear_table(pair.gear), **_hand(pair, "gear")}),
             _mods_tables(pair.baseline, "modifications.")]
    return "\n".join(parts)


def design_to_toml(mods: Modifications, case_name: str) -> str:
    """A DESIGN file (docs/contract.md) for ``mods``."""
    head = f"case = {_fmt(case_name)}\nlabel = {_fmt(mods.label)}\n"
    return head + "\n" + _mods_tables(mods, "")
