"""The input data types of gearmod: frozen, typed, self-validating dataclasses [SI].

:class:`Material`, :class:`Gear`, :class:`Relief`, :class:`GearModifications`,
:class:`Modifications`, :class:`GearPair` and their plausibility bounds. They depend on nothing
but the units and the error type, so that :mod:`gearmod.geometry` (which derives the geometry of
a pair) and :mod:`gearmod.spec` (which reads, validates and writes case and DESIGN files, and
re-exports these names) both build on them without importing each other in a cycle.
:func:`is_finite_number` is the number test of their checks (also of ``problems.runspec.check_stored``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from .errors import GearmodInputError
from .spec_errors import ErrorCollector

RELIEF_TYPES = {"linear": 1, "parabolic": 2}
RELIEF_NAMES = {v: k for k, v in RELIEF_TYPES.items()}

# Plausibility bounds (issue 8 fuzzing: 5e-324 MPa / kg/mm³ or 1e308 N m passed the "finite, > 0"
# checks and overflowed downstream). Generous: polymers (E ≈ 1–3 GPa, ρ ≈ 1000–1500 kg/m³) to
# carbides (E ≈ 700 GPa, ρ ≈ 15 000 kg/m³); the largest gearboxes carry ~1e7 N m.
# Young's modulus: from soft engineering polymers (UHMW-PE ≈ 0.7 GPa; POM, PA66 ≈ 3 GPa) to diamond
# (≈ 1200 GPa). The lower bound 500 MPa refuses a steel's 206 GPa typed in GPa into the MPa field
# (issue 12: "E = 206" passed as 206 MPa).
YOUNGS_RANGE_PA = (5e8, 1.5e12)
# a stated mass / rotary inertia against a solid disc of the tip diameter and face width (issue 12:
# implausible values gave absurd natural frequencies marked ok). Generous: a rim gear can weigh a
# small fraction of its disc, a gear shrunk on a shaft with a hub several times it.
MASS_RANGE_OF_DISC = (0.02, 50.0)
DENSITY_RANGE_KG_PER_M3 = (10.0, 1e5)
MAX_TORQUE_NM = 1e9
MIN_TORQUE_NM = 1e-6  # 5e-324 N m made the Hertz half-width 0 (0/0 in the contact mesh)
MAX_ADDENDUM_MODIFICATION_MODULES = 5.0
MODULE_RANGE_M = (1e-5, 1.0)  # 0.01 mm .. 1000 mm; a 1e297 mm module overflowed (OverflowError)
FACE_WIDTH_RANGE_MODULES = (0.01, 1000.0)  # b/m; a 1e-300 mm face overflowed the Hertz terms
DEFAULT_N_HARMONICS = 7  # k(t) harmonics of the dynamic model without a case value (docs/theory.md#dynamics: "≥ 7")
N_HARMONICS_RANGE = (1, 50)  # assumption: generous; the dynamic model needs 2n + 1 samples per mesh cycle
MIN_TIP_ROUND_MODULES = 1e-3  # a 1e-300 mm tip round overflowed 1/R (a sharp corner is refused anyway)


def is_finite_number(value) -> bool:
    """A real number that is finite as a float (an integer beyond the float range is not: OverflowError)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def _finite_field(obj, name: str, value: float, *, positive: bool, allow_zero: bool = False):
    if not is_finite_number(value):
        raise GearmodInputError(name, f"must be a finite number, got {value!r:.60}")
    if positive and (value < 0 or (value == 0 and not allow_zero)):
        raise GearmodInputError(name, f"must be {'>= 0' if allow_zero else '> 0'}, got {value:g}")


class _FieldChecks:
    """The independent checks of one table's fields, every error collected (a spec reports every error it
    holds at once, docs/contract.md#exit-status). ``if k.ok(*fields):`` guards a check by the fields it
    reads; ``with k.of(field):`` records its error (in order) and marks ``field`` invalid, so that a check
    that depends on an invalid field is skipped rather than reported as a second, derived error. ``bad``:
    fields already invalid (a key of a spec that could not be read); a set given is updated with the fields
    found invalid. :meth:`check` raises them all."""

    def __init__(self, bad=()):
        self.errors = ErrorCollector()
        self.bad = bad if isinstance(bad, set) else set(bad)
        self._field = ""

    def ok(self, *fields: str) -> bool:
        return self.bad.isdisjoint(fields)

    def of(self, field: str) -> _FieldChecks:
        self._field = field
        return self

    def __enter__(self):
        return self

    def __exit__(self, et, ev, tb):
        if self.errors.__exit__(et, ev, tb):
            self.bad.add(self._field)
            return True
        return False

    def check(self) -> None:
        self.errors.check()


def check_material_fields(m, bad=()) -> None:
    """The checks of :class:`Material` on any object with its fields (``bad``: fields not to check; a set is
    updated with those found invalid); each field's errors are independent of the others'."""
    k = _FieldChecks(bad)
    for f, name in (("youngs_modulus_Pa", "youngs_modulus"), ("density_kg_per_m3", "density"),
                    ("poisson_ratio", "poisson_ratio")):
        if k.ok(f):
            with k.of(f):
                _finite_field(m, name, getattr(m, f), positive=f != "poisson_ratio")
    if k.ok("poisson_ratio"):
        with k.of("poisson_ratio"):
            if not 0.0 <= m.poisson_ratio < 0.5:
                raise GearmodInputError("poisson_ratio", f"must be in [0, 0.5), got {m.poisson_ratio}")
    if k.ok("youngs_modulus_Pa"):
        with k.of("youngs_modulus_Pa"):
            lo, hi = YOUNGS_RANGE_PA
            if not lo <= m.youngs_modulus_Pa <= hi:
                hint = " (a steel is about 206000 MPa: was it given in GPa?)" if m.youngs_modulus_Pa < lo else ""
                raise GearmodInputError("youngs_modulus", f"{m.youngs_modulus_Pa / 1e6:g} MPa is not a gear "
                                                          f"material (allowed {lo / 1e6:g} .. {hi / 1e6:g} MPa){hint}")
    if k.ok("density_kg_per_m3"):
        with k.of("density_kg_per_m3"):
            lo, hi = DENSITY_RANGE_KG_PER_M3
            if not lo <= m.density_kg_per_m3 <= hi:
                raise GearmodInputError("density", f"{m.density_kg_per_m3:g} kg/m^3 is not a gear material "
                                                   f"(allowed {lo:g} .. {hi:g} kg/m^3)")
    k.check()


def check_gear_fields(g, bad=()) -> None:
    """The checks of :class:`Gear` on any object with its fields (``bad``: fields not to check, e.g. keys of
    a spec that could not be read; a set is updated with those found invalid), every independent error
    reported. Skipped, as derived from another invalid field: the ranges in modules (face width, addendum
    modification, tip round) when the module is invalid, root < tip and bore < root when a diameter is
    invalid, the tip edge and the web (each one check over its own fields) when a field they read is invalid."""
    k = _FieldChecks(bad)
    if k.ok("teeth"):
        with k.of("teeth"):
            if isinstance(g.teeth, bool) or not isinstance(g.teeth, int) or g.teeth < 6:
                raise GearmodInputError("teeth", f"must be an integer >= 6, got {g.teeth!r}")
    for name in ("module_m", "face_width_m", "thickness_m", "tip_diameter_m", "root_diameter_m",
                 "bore_diameter_m", "hob_tip_radius_m"):
        if k.ok(name):
            with k.of(name):
                _finite_field(g, name, getattr(g, name), positive=True, allow_zero=name == "hob_tip_radius_m")
    if k.ok("module_m"):
        with k.of("module_m"):
            if not MODULE_RANGE_M[0] <= g.module_m <= MODULE_RANGE_M[1]:
                raise GearmodInputError("module_m", f"{g.module_m * 1e3:g} mm is outside "
                                                    f"{MODULE_RANGE_M[0] * 1e3:g} .. {MODULE_RANGE_M[1] * 1e3:g} mm")
    if k.ok("module_m", "face_width_m"):
        with k.of("face_width_m"):
            lo, hi = FACE_WIDTH_RANGE_MODULES
            if not lo * g.module_m <= g.face_width_m <= hi * g.module_m:
                raise GearmodInputError("face_width_m", f"{g.face_width_m * 1e3:g} mm is outside {lo:g} .. "
                                                        f"{hi:g} modules")
    if k.ok("pressure_angle_rad"):
        with k.of("pressure_angle_rad"):
            _finite_field(g, "pressure_angle", g.pressure_angle_rad, positive=True)
            if not math.radians(5) < g.pressure_angle_rad < math.radians(40):
                raise GearmodInputError("pressure_angle_deg", "must be between 5 and 40 degrees")
    if g.addendum_modification_m is not None and k.ok("addendum_modification_m", "module_m"):
        with k.of("addendum_modification_m"):
            _finite_field(g, "addendum_modification", g.addendum_modification_m, positive=False)
            if abs(g.addendum_modification_m) > MAX_ADDENDUM_MODIFICATION_MODULES * g.module_m:
                raise GearmodInputError("addendum_modification_mm",
                                        f"|x m| = {abs(g.addendum_modification_m) * 1e3:g} mm exceeds "
                                        f"{MAX_ADDENDUM_MODIFICATION_MODULES:g} modules")
    for name in ("tip_round_radius_m", "mass_kg", "inertia_kg_m2"):
        v = getattr(g, name)
        if v is not None and k.ok(name):
            with k.of(name):
                _finite_field(g, name, v, positive=True, allow_zero=name == "tip_round_radius_m")
    rt = g.tip_round_radius_m
    if rt is not None and k.ok("tip_round_radius_m", "module_m"):
        with k.of("tip_round_radius_m"):
            if 0 < rt < MIN_TIP_ROUND_MODULES * g.module_m:
                raise GearmodInputError("tip_round_radius_m", f"{rt * 1e3:g} mm is below {MIN_TIP_ROUND_MODULES:g} "
                                                              "module: effectively a sharp corner")
    if k.ok("root_diameter_m", "tip_diameter_m"):
        with k.of("root_diameter_m"):
            if g.root_diameter_m >= g.tip_diameter_m:
                raise GearmodInputError("root_diameter_mm", "must be smaller than the tip diameter")
    if k.ok("bore_diameter_m", "root_diameter_m"):
        with k.of("bore_diameter_m"):
            if g.bore_diameter_m >= g.root_diameter_m:
                raise GearmodInputError("bore_diameter_mm", "must be smaller than the root diameter")
    if k.ok("tip_edge", "chamfer_leg_m", "chamfer_angle_rad", "chamfer_corner_radius_m", "tip_round_radius_m",
            "module_m"):
        with k.of("tip_edge"):
            _check_tip_edge(g)
    if k.ok("web_thickness_m", "web_offset_m", "hub_diameter_m", "face_width_m", "bore_diameter_m"):
        with k.of("web_thickness_m"):
            _check_web(g)
    k.check()


def _chamfer_corner(g) -> float:
    return 0.05 * g.module_m if g.chamfer_corner_radius_m is None else g.chamfer_corner_radius_m


# --------------------------------------------------------------------------- dataclasses
@dataclass(frozen=True)
class Material:
    """Linear-elastic isotropic material [SI]."""

    youngs_modulus_Pa: float
    poisson_ratio: float
    density_kg_per_m3: float = 7850.0

    def __post_init__(self):
        check_material_fields(self)


@dataclass(frozen=True)
class Gear:
    """One external involute spur gear, hob-generated (docs/theory.md#geometry). SI units.

    ``thickness_m`` is the tooth thickness on the reference circle; the generating
    (rack) shift follows from it, s = m(π/2 + 2 x_E tan α). ``tip_round_radius_m``
    defaults to 0.1·m (not given by the cases; a common edge-break size).
    ``mass_kg``/``inertia_kg_m2`` are ``None`` when they are to be computed from the
    generated section.
    """

    teeth: int
    module_m: float
    pressure_angle_rad: float
    face_width_m: float
    thickness_m: float
    tip_diameter_m: float
    root_diameter_m: float
    bore_diameter_m: float
    hob_tip_radius_m: float
    material: Material
    addendum_modification_m: float | None = None
    tip_round_radius_m: float | None = None
    mass_kg: float | None = None
    inertia_kg_m2: float | None = None
    tip_edge: str = "round"  # "round" (tip_round_radius_m) or "chamfer" (gearmod.tip_edge)
    chamfer_leg_m: float | None = None
    chamfer_angle_rad: float | None = None
    chamfer_corner_radius_m: float | None = None
    web_thickness_m: float | None = None  # a web below the rim (docs/cases.md#web-and-hub); None: solid disc
    web_offset_m: float | None = None
    hub_diameter_m: float | None = None

    def __post_init__(self):
        check_gear_fields(self)

    @property
    def has_web(self) -> bool:
        """True when the gear body is a rim on a web (``web_thickness_m`` given), not a solid disc."""
        return self.web_thickness_m is not None

    @property
    def chamfer_corner_m(self) -> float:
        """Corner radius of both corners of a chamfer [m]; default 0.05·m (an assumption)."""
        return _chamfer_corner(self)

    @property
    def tip_round_m(self) -> float:
        """Tip edge round radius [m]; default 0.1·m (documented assumption)."""
        return 0.1 * self.module_m if self.tip_round_radius_m is None else self.tip_round_radius_m


WEB_KEYS = ("web_thickness_mm", "web_offset_mm", "hub_diameter_mm")


def _check_web(g) -> None:
    """The web fields (docs/cases.md#web-and-hub): a web of axial thickness t_w (0 < t_w <= b) whose
    mid-plane lies ``web_offset_m`` from the face centre (the web inside the face: |e| + t_w/2 <= b/2),
    from the rim's inner diameter (``bore_diameter_m``) down to the hub diameter (< the bore)."""
    given = {n: getattr(g, n) for n in ("web_thickness_m", "web_offset_m", "hub_diameter_m")}
    if g.web_thickness_m is None:
        for n, key in (("hub_diameter_m", "hub_diameter_mm"), ("web_offset_m", "web_offset_mm")):
            if given[n] is not None:
                raise GearmodInputError(key, "applies only with web_thickness_mm (a rim on a web); a solid "
                                             "disc has neither")
        return
    for n, key in (("web_thickness_m", "web_thickness_mm"), ("web_offset_m", "web_offset_mm"),
                   ("hub_diameter_m", "hub_diameter_mm")):
        v = given[n]
        if v is None:
            if key == "hub_diameter_mm":
                raise GearmodInputError(key, "missing: a web (web_thickness_mm) needs the hub diameter it ends at")
            continue
        _finite_field(g, key, v, positive=key != "web_offset_mm")
    b, tw = g.face_width_m, g.web_thickness_m
    if tw > b * (1.0 + 1e-12):
        raise GearmodInputError("web_thickness_mm", f"{tw * 1e3:g} mm is thicker than the face width "
                                                    f"{b * 1e3:g} mm")
    if g.hub_diameter_m >= g.bore_diameter_m:
        raise GearmodInputError("hub_diameter_mm", f"{g.hub_diameter_m * 1e3:g} mm must be smaller than "
                                                   f"bore_diameter_mm ({g.bore_diameter_m * 1e3:g} mm), which with "
                                                   "a web is the rim's inner diameter: the hub lies inside the rim")
    e = g.web_offset_m or 0.0
    if abs(e) + tw / 2 > b / 2 * (1.0 + 1e-12):
        raise GearmodInputError("web_offset_mm", f"an offset of {e * 1e3:g} mm puts the {tw * 1e3:g} mm web outside "
                                                 f"the {b * 1e3:g} mm face (|offset| + thickness/2 must be at most "
                                                 "half the face width)")


TIP_EDGES = ("round", "chamfer")
CHAMFER_ANGLE_RANGE_DEG = (1.0, 80.0)  # assumption: a break of the edge, neither the flank (0) nor the tip (90)


def _check_tip_edge(g) -> None:
    """The tip-edge fields (docs/cases.md#tip-edge): a round, or a chamfer with its leg, angle and corner radius."""
    if g.tip_edge not in TIP_EDGES:
        raise GearmodInputError("tip_edge", f"must be 'round' or 'chamfer', got {g.tip_edge!r}")
    given = [n for n in ("chamfer_leg_m", "chamfer_angle_rad", "chamfer_corner_radius_m") if getattr(g, n) is not None]
    if g.tip_edge == "round":
        if given:
            raise GearmodInputError(given[0], "applies only with tip_edge = \"chamfer\"")
        return
    if g.tip_round_radius_m is not None:
        raise GearmodInputError("tip_round_radius_m", "is for tip_edge = \"round\" (a chamfer has a corner radius)")
    for n in ("chamfer_leg_m", "chamfer_angle_rad"):
        if getattr(g, n) is None:
            raise GearmodInputError(n, "missing: a chamfer needs its leg length and angle")
    for n in given:
        _finite_field(g, n, getattr(g, n), positive=True)
    lo, hi = (math.radians(x) for x in CHAMFER_ANGLE_RANGE_DEG)
    if not lo <= g.chamfer_angle_rad <= hi:
        lo_d, hi_d = CHAMFER_ANGLE_RANGE_DEG
        raise GearmodInputError("chamfer_angle_rad", f"{math.degrees(g.chamfer_angle_rad):g} deg is outside "
                                                     f"{lo_d:g} .. {hi_d:g}")
    m = g.module_m
    if g.chamfer_corner_radius_m is not None and g.chamfer_corner_radius_m < MIN_TIP_ROUND_MODULES * m:
        raise GearmodInputError("chamfer_corner_radius_m", "is below 0.001 module: effectively a sharp corner")
    corner = _chamfer_corner(g)
    if g.chamfer_leg_m < 2.5 * corner:
        raise GearmodInputError("chamfer_leg_m", f"{g.chamfer_leg_m * 1e3:g} mm is too short for corners of "
                                                 f"{corner * 1e3:g} mm (at least 2.5 corner radii)")


@dataclass(frozen=True)
class Relief:
    """Tip or root relief of one gear (docs/theory.md#profile-modifications). Roll angles [rad], magnitude [m].

    kind 1 = linear (C·u), 2 = parabolic (C·u²). For a tip relief ``end_roll_rad`` is
    unused (it is the tip); for a root relief it is the roll angle ε_re below which the
    relief stays at its full magnitude.
    """

    kind: int
    start_roll_rad: float
    magnitude_m: float
    end_roll_rad: float | None = None

    def __post_init__(self):
        if isinstance(self.kind, bool) or not isinstance(self.kind, int) or self.kind not in RELIEF_NAMES:
            raise GearmodInputError("type", f"must be 'linear' or 'parabolic', got {self.kind!r}")
        _finite_field(self, "start_roll_deg", self.start_roll_rad, positive=True, allow_zero=True)
        _finite_field(self, "magnitude_um", self.magnitude_m, positive=True, allow_zero=True)
        if self.end_roll_rad is not None:
            _finite_field(self, "end_roll_deg", self.end_roll_rad, positive=True, allow_zero=True)




@dataclass(frozen=True)
class GearModifications:
    """Micro-geometry of one gear: tip relief, root relief, lead modifications [SI].

    Lead (docs/cases.md#lead-modifications; ISO 21771 names): crowning C_β ``crowning_m``; end
    reliefs C_I / C_II of depth ``end_I_mag_m`` / ``end_II_mag_m`` over the lengths b_I / b_II
    ``end_I_len_m`` / ``end_II_len_m`` from end I (ζ = −b/2) and end II (ζ = +b/2) of this gear's
    face, of shape ``end_kind`` (1 linear, 2 parabolic, both ends); helix slope modification f_Hβ
    ``helix_slope_m`` (signed: positive = a larger helix angle). Zero everywhere = none. The checks
    against the face width and the depth limit are :func:`gearmod.spec.validate_gear_modifications`'s.
    """

    tip: Relief | None = None
    root: Relief | None = None
    crowning_m: float = 0.0
    end_I_mag_m: float = 0.0
    end_I_len_m: float = 0.0
    end_II_mag_m: float = 0.0
    end_II_len_m: float = 0.0
    end_kind: int = 1
    helix_slope_m: float = 0.0

    def __post_init__(self):
        _finite_field(self, "crowning_um", self.crowning_m, positive=True, allow_zero=True)
        for name, key in LEAD_KEYS.items():
            if name != "helix_slope_m":
                _finite_field(self, key, getattr(self, name), positive=True, allow_zero=True)
        _finite_field(self, "helix_slope_um", self.helix_slope_m, positive=False)
        if isinstance(self.end_kind, bool) or not isinstance(self.end_kind, int) or self.end_kind not in RELIEF_NAMES:
            raise GearmodInputError("end_relief_type", f"must be 'linear' or 'parabolic', got {self.end_kind!r}")

    @property
    def has_lead(self) -> bool:
        """Any end relief or helix slope (crowning aside)."""
        return any(getattr(self, n) != 0.0 for n in LEAD_KEYS)


#: the lead-modification fields of :class:`GearModifications` and their spec keys (docs/cases.md)
LEAD_KEYS = {"end_I_mag_m": "end_relief_I_um", "end_I_len_m": "end_relief_I_length_mm",
             "end_II_mag_m": "end_relief_II_um", "end_II_len_m": "end_relief_II_length_mm",
             "helix_slope_m": "helix_slope_um"}


@dataclass(frozen=True)
class Modifications:
    """Profile modifications of a pair (a DESIGN): pinion and gear."""

    pinion: GearModifications = field(default_factory=GearModifications)
    gear: GearModifications = field(default_factory=GearModifications)
    label: str = "design"

    def of(self, which: str) -> GearModifications:
        return self.pinion if which == "pinion" else self.gear


RATING_FACTORS = ("K_A", "Z_NT", "S_Hmin", "Z_L", "Z_v", "Z_R", "Z_W", "Z_X")


@dataclass(frozen=True)
class Rating:
    """Contact-stress rating inputs of a pair (the case file's ``[rating]``; docs/cases.md#rating).

    ``sigma_Hlim_Pa`` the allowable stress number σ_Hlim; ``K_A`` application factor, ``Z_NT`` life
    factor, ``S_Hmin`` minimum safety factor, ``Z_L Z_v Z_R Z_W Z_X`` the other influence factors
    (1 unless given). Allowable σ_HP = σ_Hlim Z_NT Z_L Z_v Z_R Z_W Z_X / S_Hmin.
    """

    sigma_Hlim_Pa: float
    K_A: float = 1.0
    Z_NT: float = 1.0
    S_Hmin: float = 1.0
    Z_L: float = 1.0
    Z_v: float = 1.0
    Z_R: float = 1.0
    Z_W: float = 1.0
    Z_X: float = 1.0

    def __post_init__(self):
        _finite_field(self, "rating.sigma_Hlim_MPa", self.sigma_Hlim_Pa, positive=True)
        for n in RATING_FACTORS:
            _finite_field(self, f"rating.{n}", getattr(self, n), positive=True)
            if not 0.1 <= getattr(self, n) <= 10.0:  # assumption: generous bounds of a rating factor
                raise GearmodInputError(f"rating.{n}", f"{getattr(self, n):g} is outside 0.1 .. 10")

    @property
    def allowable_Pa(self) -> float:
        return (self.sigma_Hlim_Pa * self.Z_NT * self.Z_L * self.Z_v * self.Z_R * self.Z_W * self.Z_X
                / self.S_Hmin)


HANDS = ("right", "left")
MAX_HELIX_ANGLE_DEG = 45.0  # exclusive: issue 16's range of the helix angle (a design decision, no source)
MAX_MISALIGNMENT_M = 1e-3  # the kernel's micro-geometry domain ends at 1 mm (as the relief depths)


@dataclass(frozen=True)
class GearPair:
    """A spur or helical pair: pinion (driver) and gear, centre distance, nominal torque [SI].

    Helical pairs (docs/theory.md#helical-geometry): ``helix_angle_rad`` β at the reference circle
    (0 = spur), ``pinion_hand`` "right" or "left" (the gear's is the opposite: an external pair);
    the gears' ``module_m``, ``pressure_angle_rad``, ``thickness_m`` are then the normal m_n, α_n,
    s_n. ``axial_offset_m`` is the axial position of the pinion's face centre minus the gear's along
    z (end I → end II); ``misalignment_m`` the mesh misalignment f_ma over the common face width in
    the plane of action, signed (docs/cases.md#helical-pairs).
    """

    name: str
    pinion: Gear
    gear: Gear
    centre_distance_m: float
    torque_Nm: float
    baseline: Modifications = field(default_factory=Modifications)
    source: str = ""
    assumptions: tuple[str, ...] = ()
    stated_backlash_m: float | None = None
    n_harmonics: int | None = None  # the case file's optional [analysis] n_harmonics
    rating: Rating | None = None  # the case file's optional [rating] (gearmod.pressures)
    helix_angle_rad: float = 0.0  # [pair] helix_angle_deg
    pinion_hand: str = "right"  # [pinion] hand
    axial_offset_m: float = 0.0  # [pair] axial_offset_mm
    misalignment_m: float = 0.0  # [pair] misalignment_um

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:  # also the cache key of pair_geometry
            raise GearmodInputError("name", f"must be a non-empty string, got {self.name!r}")
        for which in ("pinion", "gear"):
            if not isinstance(getattr(self, which), Gear):
                raise GearmodInputError(which, f"must be a Gear, got {type(getattr(self, which)).__name__}")
        if not isinstance(self.baseline, Modifications):
            raise GearmodInputError("modifications", f"must be Modifications, got {type(self.baseline).__name__}")
        _finite_field(self, "pair.centre_distance_mm", self.centre_distance_m, positive=True)
        if not is_finite_number(self.torque_Nm) or self.torque_Nm <= 0:
            raise GearmodInputError("pair.torque_Nm", f"must be a finite number > 0, got {self.torque_Nm!r:.60}")
        if not MIN_TORQUE_NM <= self.torque_Nm <= MAX_TORQUE_NM:
            raise GearmodInputError("pair.torque_Nm", f"{self.torque_Nm:g} N m is not a gear load (allowed "
                                                      f"{MIN_TORQUE_NM:g} .. {MAX_TORQUE_NM:g} N m)")

        _check_helical(self)
        if self.rating is not None and not isinstance(self.rating, Rating):
            raise GearmodInputError("rating", f"must be a Rating, got {type(self.rating).__name__}")
        if self.n_harmonics is not None:
            lo, hi = N_HARMONICS_RANGE
            if isinstance(self.n_harmonics, bool) or not isinstance(self.n_harmonics, int) \
                    or not lo <= self.n_harmonics <= hi:
                raise GearmodInputError("analysis.n_harmonics", f"must be an integer in {lo}..{hi}, "
                                                                f"got {self.n_harmonics!r}")

    @property
    def dynamic_harmonics(self) -> int:
        """Harmonics of k(t) the dynamic model uses by default for this case: the case file's
        ``[analysis] n_harmonics`` (5 for kahraman1997, the method's), else :data:`DEFAULT_N_HARMONICS`."""
        return DEFAULT_N_HARMONICS if self.n_harmonics is None else self.n_harmonics

    def with_torque(self, torque_Nm: float) -> GearPair:
        return replace(self, torque_Nm=torque_Nm)


def _check_helical(p: GearPair) -> None:
    """The helical and face-position fields of a pair (docs/cases.md#helical-pairs)."""
    _finite_field(p, "pair.helix_angle_deg", p.helix_angle_rad, positive=False)
    if not 0.0 <= p.helix_angle_rad < math.radians(MAX_HELIX_ANGLE_DEG):
        raise GearmodInputError("pair.helix_angle_deg", f"{math.degrees(p.helix_angle_rad):g} deg is outside "
                                                        f"0 .. {MAX_HELIX_ANGLE_DEG:g} deg (45 excluded)")
    if not isinstance(p.pinion_hand, str) or p.pinion_hand not in HANDS:
        raise GearmodInputError("pinion.hand", f"must be \"right\" or \"left\", got {p.pinion_hand!r}")
    _finite_field(p, "pair.axial_offset_mm", p.axial_offset_m, positive=False)
    half = (p.pinion.face_width_m + p.gear.face_width_m) / 2.0
    if abs(p.axial_offset_m) >= half:
        raise GearmodInputError("pair.axial_offset_mm", f"{p.axial_offset_m * 1e3:g} mm leaves no common face: "
                                                        f"the faces ({p.pinion.face_width_m * 1e3:g} and "
                                                        f"{p.gear.face_width_m * 1e3:g} mm) overlap only for "
                                                        f"|offset| < {half * 1e3:g} mm")
    b1, b2, o = p.pinion.face_width_m, p.gear.face_width_m, p.axial_offset_m
    common = min(o + b1 / 2.0, b2 / 2.0) - max(o - b1 / 2.0, -b2 / 2.0)
    b_min = FACE_WIDTH_RANGE_MODULES[0] * min(p.pinion.module_m, p.gear.module_m)
    if common < b_min:  # the face width's own lower bound: a sliver of common face is no mesh
        raise GearmodInputError("pair.axial_offset_mm", f"{o * 1e3:g} mm leaves a common face of "
                                                        f"{common * 1e3:.3g} mm, less than "
                                                        f"{FACE_WIDTH_RANGE_MODULES[0]:g} module "
                                                        f"({b_min * 1e3:g} mm, the face width's lower bound)")
    _finite_field(p, "pair.misalignment_um", p.misalignment_m, positive=False)
    if abs(p.misalignment_m) > MAX_MISALIGNMENT_M:
        raise GearmodInputError("pair.misalignment_um", f"|f_ma| = {p.misalignment_m * 1e6:g} um exceeds "
                                                        f"{MAX_MISALIGNMENT_M * 1e6:g} um (the model's 1 mm domain)")
