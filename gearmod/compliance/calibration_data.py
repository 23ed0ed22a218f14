"""FE calibration coefficients of the fast compliance model, as data (issue 11, item 7): reading and resolving.

The validity check and the fit helpers live in :mod:`gearmod.compliance.calibration` (which builds on
:mod:`gearmod.compliance.analytical`); this module is what the analytical model itself reads.

The fast model (:mod:`gearmod.compliance.analytical`) multiplies three of its terms by factors
fitted against gearmod's own whole-gear plane-strain FE reference (:mod:`gearmod.compliance.fe`):

- the potential-energy beam terms (bending, shear, axial) by a constant β;
- Sainsot's fillet-foundation term by b(h_f, z) = c0 + c1/h_f + c2/z;
- the shared body term gains a rim part ρ(h_f, z)/(E L), ρ = max(c0 + c1/h_f² + c2/z, 0),

with h_f = r_f / r_i (root over bore radius, dimensionless) and z the number of teeth. The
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

    beam_factor : β, multiplies the PE bending, shear and axial compliances [-]
    foundation : (c0, c1, c2) of b(h_f, z) = c0 + c1/h_f + c2/z [-]
    shared_rim : (c0, c1, c2) of ρ(h_f, z) = max(c0 + c1/h_f² + c2/z, 0) [-]
    """

    beam_factor: float
    foundation: tuple[float, float, float]
    shared_rim: tuple[float, float, float]

    def foundation_factor(self, h_f: float, z: int) -> float:
        c0, c1, c2 = self.foundation
        return c0 + c1 / h_f + c2 / z

    def rim_term(self, h_f: float, z: int) -> float:
        c0, c1, c2 = self.shared_rim
        return max(c0 + c1 / h_f**2 + c2 / z, 0.0)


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
    return Calibration(float(co["beam_factor"]["value"]),
                       tuple(float(v) for v in co["foundation"]["values"]),
                       tuple(float(v) for v in co["shared_rim"]["values"]))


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


