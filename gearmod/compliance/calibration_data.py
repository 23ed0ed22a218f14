"""FE calibration coefficients of the fast compliance model, as data (issue 11, item 7): reading and resolving.

The validity check and the fit helpers live in :mod:`gearmod.compliance.calibration` (which builds on
:mod:`gearmod.compliance.analytical`); this module is what the analytical model itself reads.

The fast model (:mod:`gearmod.compliance.analytical`) multiplies three of its terms by factors
fitted against gearmod's own whole-gear plane-strain FE reference (:mod:`gearmod.compliance.fe`):

- the potential-energy beam terms (bending, shear, axial) by β(h_f) = a0 + a1/h_f; the split-beam
  calibration (block ``split_beam``, the elastic face coupling's: :func:`for_coupling`) has its own factor
  β_b(h_f) on bending and β_s(h_f) on shear and axial, and its own foundation coefficients (issue 17);
- Sainsot's fillet-foundation term by b(h_f, z, s_R/m) = max(c0 + c1/h_f + c2/z + c3/(s_R/m), 0)
  (β and b one joint least squares; the earlier three-term b and constant β are still read);
- the shared body term gains a rim part ρ(h_f, z)/(E L), ρ = max(c0 + c1/h_f² + c2/z, 0),
- outside the fit's range, the population extension (:class:`Extension`: few teeth; its thin-rim hinge is
  0 since the joint refit),

with h_f = r_f / r_i (root over bore radius, dimensionless), z the number of teeth and s_R/m the rim
thickness below the root circle in modules. The
coefficients, the fit set (gears, FE settings, the FE reference values the fit used),
residuals per gear, validity range and provenance live in ``data/calibration.json``
(schema described in ``data/README.md``); ``studies/fit_calibration.py`` re-derives the
coefficients from the uncalibrated model and that FE reference.

All calibrated terms are dimensionless (E·q of a plane-strain body is invariant under a
uniform scaling of its shape), so the fit's range is stated in module-normalised quantities
and the module itself is not limited.

This module imports only the standard library at import time; the JSON is read once
(:func:`current`), lazily.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path

DATA_FILE = Path(__file__).with_name("data") / "calibration.json"
SCHEMA = "gearmod-compliance-calibration"
SCHEMA_VERSION = 1
NONE = "none"  # the switch value of the uncalibrated model
_REL_TOL = 1e-9  # range comparisons: float noise only


@dataclass(frozen=True)
class Calibration:
    """The coefficients of the FE calibration (module docstring).

    beam_factor : a0 of the beam factor β(h_f) = a0 + a1/h_f, multiplies the PE bending, shear and axial
        compliances [-] (``beam_hf`` = a1; a1 = 0: the constant β of the first fit)
    foundation : (c0, c1, c2[, c3]) of b(h_f, z, s_R/m) = c0 + c1/h_f + c2/z [+ c3/(s_R/m)] [-]
    shared_rim : (c0, c1, c2) of ρ(h_f, z) = max(c0 + c1/h_f² + c2/z, 0) [-]
    extension : the population extension outside the fit's range (issue 17; ``population_extension``
        of ``data/calibration.json``, :class:`Extension`); None: none (the terms above alone)
    beam_hf : a1 of β(h_f) [-]
    shear_factor, shear_hf : a2, a3 of the split beam's shear-and-axial factor β_s(h_f) = a2 + a3/h_f [-]
        (``split_beam`` of ``data/calibration.json``); None: shear and axial take β(h_f) as bending does
    """

    beam_factor: float
    foundation: tuple[float, ...]
    shared_rim: tuple[float, float, float]
    extension: Extension | None = None
    beam_hf: float = 0.0
    shear_factor: float | None = None
    shear_hf: float = 0.0

    def beam_factor_at(self, h_f: float) -> float:
        """β(h_f) = a0 + a1/h_f [-] (h_f = r_f/r_i): the factor of the PE bending term (and of shear and axial
        unless the calibration is split)."""
        return self.beam_factor + self.beam_hf / h_f

    def shear_factor_at(self, h_f: float) -> float:
        """The factor of the PE shear and axial terms [-]: β_s(h_f) = a2 + a3/h_f of a split calibration, else
        β(h_f)."""
        if self.shear_factor is None:
            return self.beam_factor_at(h_f)
        return self.shear_factor + self.shear_hf / h_f

    def foundation_factor(self, h_f: float, z: int, rim_modules: float | None = None) -> float:
        """b [-]; ``rim_modules`` s_R/m (needed when the foundation form has its rim-thickness terms c3, c4)."""
        c0, c1, c2 = self.foundation[:3]
        b = c0 + c1 / h_f + c2 / z
        if len(self.foundation) > 3:
            if rim_modules is None:
                raise ValueError("this calibration's foundation factor needs the rim thickness s_R/m")
            b += self.foundation[3] / rim_modules
        if self.extension is not None:
            b = b + self.extension.foundation_hinge(h_f)
        return max(b, 0.0)  # ≥ 0: the fitted forms extrapolated to h_f → 1

    def rim_term(self, h_f: float, z: int, rim_modules: float | None = None) -> float:
        """ρ [-]; ``rim_modules`` s_R/m = (r_f − r_i)/m, the rim thickness in modules (the extension's rim
        floor for z below the fit's range needs it; None: no floor)."""
        c0, c1, c2 = self.shared_rim
        rho = c0 + c1 / h_f**2 + c2 / z
        if self.extension is not None and rim_modules is not None:
            rho = max(rho, self.extension.rim_floor(z, rim_modules))
        return max(rho, 0.0)


@dataclass(frozen=True)
class Extension:
    """The population extension of the calibration (issue 17, docs/theory.md#calibration-population-extension):
    two terms fitted on the fit half of the 2-D FE population (docs/REPRODUCTION.md, Study 14), each zero
    inside the range of the original fit, so every gear inside it keeps its compliance bit for bit.

    - thin rims, h_f < h_f0 (h_f0 = 1.262, the fit set's smallest): b += c_h (1/h_f − 1/h_f0), continuous at
      h_f0. Sainsot's formula (fitted for h_f ≥ 1.4) keeps the foundation of a thick body while a rim
      clamped at the bore stiffens as it thins (2-D FE: b 0.57 at h_f 1.26, 0.23–0.27 at h_f 1.04);
    - few teeth, z < z0 (z0 = 28, the fit set's smallest): ρ ≥ k s_R/m, a rim coupling at least
      proportional to the rim thickness in modules (2-D FE: ρ/(s_R/m) = 0.10–0.16 on the population; the
      c2/z term of ρ, fitted on z = 28–50, falls to ≈ 0 at z = 18 where the FE has 0.31–0.33). A step at
      z0: at z = 28 the floor exceeds the fitted ρ only on thin rims (recorded in the data: ``z0_jump_max``).
    """

    h_f0: float
    c_h: float
    z0: int
    k: float

    def foundation_hinge(self, h_f: float) -> float:
        return self.c_h * max(0.0, 1.0 / h_f - 1.0 / self.h_f0)

    def rim_floor(self, z: int, rim_modules: float) -> float:
        return self.k * rim_modules if z < self.z0 else 0.0


#: the uncalibrated model: β = 1, b = 1, ρ = 0 (``calibration=None`` or ``"none"``)
UNCALIBRATED = Calibration(1.0, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def read(path: Path | str = DATA_FILE) -> dict:
    """The calibration document (JSON) at ``path``, schema checked."""
    doc = json.loads(Path(path).read_text(encoding="utf-8"))
    if doc.get("schema") != SCHEMA or doc.get("schema_version") != SCHEMA_VERSION:
        raise ValueError(f"{path}: not a {SCHEMA} document of schema_version {SCHEMA_VERSION} "
                         f"(schema {doc.get('schema')!r}, version {doc.get('schema_version')!r})")
    return doc


def from_document(doc: dict) -> Calibration:
    co = doc["coefficients"]
    ext = doc.get("population_extension")
    extension = None
    if ext is not None:
        v = ext["values"]
        extension = Extension(float(v["h_f0"]), float(v["c_h"]), int(v["z0"]), float(v["k"]))
    beam = co["beam_factor"]
    a0, a1 = (float(beam["value"]), 0.0) if "values" not in beam else (float(v) for v in beam["values"])
    return Calibration(a0, tuple(float(v) for v in co["foundation"]["values"]),
                       tuple(float(v) for v in co["shared_rim"]["values"]), extension, a1)


#: the block of ``data/calibration.json`` with the split-beam calibration (issue 17)
SPLIT_BLOCK = "split_beam"


def split_from_document(doc: dict) -> Calibration | None:
    """The split-beam calibration of ``doc`` (its ``split_beam`` block: bending factor β_b = a0 + a1/h_f, shear and
    axial factor β_s = a2 + a3/h_f, foundation c0..c3; the rim term and the population extension those of the
    joint calibration), or None when the document has no such block."""
    blk = doc.get(SPLIT_BLOCK)
    if blk is None:
        return None
    base = from_document(doc)
    v = blk["values"]
    (a0, a1), (a2, a3) = (tuple(float(x) for x in v[k]) for k in ("bending", "shear_axial"))
    return Calibration(a0, tuple(float(x) for x in v["foundation"]), base.shared_rim, base.extension, a1, a2, a3)


#: the split-beam calibration in use when not None, for every face coupling (True / False: studies' before/after
#: and the fits in one process: worker processes import this module afresh and use the shipped choice); the
#: shipped choice is per coupling (:func:`split_enabled`)
SPLIT_OVERRIDE: bool | None = None


def split_enabled(coupling: str = "independent") -> bool:
    """True when the fast model with face ``coupling`` (``ContactSettings.face_coupling``) uses the split-beam
    calibration: :data:`SPLIT_OVERRIDE` when set, else ``coupling`` listed in the shipped block's ``couplings``
    (the elastic coupling's since 2026-12-17; the independent slices, the default, keep the joint calibration and
    every built-in result). Why per coupling: docs/theory.md, Calibration: the split beam."""
    if SPLIT_OVERRIDE is not None:
        return bool(SPLIT_OVERRIDE)
    blk = document().get(SPLIT_BLOCK) or {}
    return coupling in (blk.get("couplings") or ())


@functools.lru_cache(maxsize=1)
def current_split() -> Calibration:
    """The shipped split-beam calibration (``split_beam`` of ``data/calibration.json``, read once)."""
    cal = split_from_document(document())
    if cal is None:
        raise RuntimeError(f"{DATA_FILE.name}: no {SPLIT_BLOCK} block")
    return cal


def for_coupling(coupling: str = "independent") -> Calibration:
    """The shipped calibration the fast model with face ``coupling`` uses (:func:`split_enabled`)."""
    return current_split() if split_enabled(coupling) else current()


@functools.lru_cache(maxsize=1)
def document() -> dict:
    """The shipped calibration document (read once)."""
    return read(DATA_FILE)


@functools.lru_cache(maxsize=1)
def current() -> Calibration:
    """The shipped calibration (read once from ``data/calibration.json``)."""
    return from_document(document())


def resolve(calibration) -> Calibration:
    """The Calibration a compliance function's ``calibration`` argument names.

    ``"fe"`` (default): the shipped FE calibration; ``None`` or ``"none"``: the uncalibrated
    model (β = 1, b = 1, ρ = 0); a :class:`Calibration`: itself.
    """
    if isinstance(calibration, Calibration):
        return calibration
    if calibration is None or calibration == NONE:
        return UNCALIBRATED
    if calibration == "fe":
        return current()
    from ..errors import GearmodInputError

    raise GearmodInputError("calibration", f"must be 'fe', 'none', None or a Calibration, got {calibration!r}")


