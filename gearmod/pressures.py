"""Contact pressures that mean something: the nominal path and the tip edge apart, and a σ_H check.

docs/theory.md#pressures. The kernel reports one ``max_pressure_Pa``: the largest Hertz peak
pressure p0 = P·sqrt(F) over every spring of the mesh cycle (P the spring's pressure factor
``MeshData.pfac``, F its load), tip-edge (corner) springs included. The two are split here without
changing the kernel: the pressure factor enters the kernel only in that output, so two more kernel
calls on the same mesh data with the corner springs' factors zeroed (``kind != 0``: the nominal
path's maximum) and with the nominal springs' zeroed (the edge's maximum) give the two maxima with
the same loads (one call per part; a kernel returning the two maxima by spring kind would make it
one call).

The edge pressure is an *elastic* Hertz pressure for the edge's corner radius; real corners
yield and wear in, so it is reported with the edge's load fraction and a plasticity flag, never
held against an allowable: ``edge_plastic`` is true when it exceeds :data:`PLASTIC_CAP_FACTOR`
times the allowable σ_HP (without a ``[rating]``: 1500 MPa). Both numbers are assumptions (a
plasticity cap of the order of the allowable's static limit; no source quoted), stated in the
output as ``edge_plastic_cap_MPa``.

The nominal-path pressure is an LTCA result (loads from the contact model, Hertz line contact per
face slice), not ISO 6336-2's σ_H (which is built from the nominal tangential load and the
Z_H Z_E Z_ε Z_β factors): it is the number gearmod can compute, and the check
σ_H,max(T·K_A) ≤ σ_HP = σ_Hlim Z_NT Z_L Z_v Z_R Z_W Z_X / S_Hmin holds it against the allowable
formed as ISO does from the case's ``[rating]`` table (the factors other than Z_NT 1 unless given).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .engine import as_batch, run_batch
from .errors import GearmodInputError

PLASTIC_CAP_FACTOR = 1.7  # assumption (module docstring)
DEFAULT_ALLOWABLE_PA = 1500e6  # assumption: σ_HP of a case-hardened steel when the case has no [rating]


def _masked(inputs, keep_kind_zero: bool):
    def mask(md):
        nominal = md.kind == 0
        pf = np.where(nominal if keep_kind_zero else ~nominal, md.pfac, 0.0)
        return replace(md, pfac=np.ascontiguousarray(pf))

    return replace(inputs, coarse=mask(inputs.coarse), fine=mask(inputs.fine))


def pressure_split(model, rows, kinds, torque_Nm: float | None = None) -> dict:
    """Nominal-path and edge maxima of the Hertz pressure of designs ``rows`` at ``torque_Nm``: arrays [Pa].

    Returns {nominal_max_pressure_Pa, edge_max_pressure_Pa, max_pressure_Pa, extended_load_fraction}.
    """
    batch = as_batch(rows, kinds)
    inputs = model.inputs_for_batch(batch.rows, batch.kinds, torque_Nm)
    full = run_batch(inputs, batch, harmonics=False)
    nom = run_batch(_masked(inputs, True), batch, harmonics=False)
    edge = run_batch(_masked(inputs, False), batch, harmonics=False)
    return {"nominal_max_pressure_Pa": np.asarray(nom["max_pressure_Pa"], dtype=float),
            "edge_max_pressure_Pa": np.asarray(edge["max_pressure_Pa"], dtype=float),
            "max_pressure_Pa": np.asarray(full["max_pressure_Pa"], dtype=float),
            "extended_load_fraction": np.asarray(full["extended_load_fraction"], dtype=float)}


def pressure_summary(model, mods, torque_Nm: float | None = None) -> dict:
    """The ``pressures`` key of ``analyze --json`` (docs/contract.md#pressures) for one design [MPa]."""
    pair = model.pair
    T = pair.torque_Nm if torque_Nm is None else float(torque_Nm)
    rows, kinds = model.rows_of(mods)
    at_T = pressure_split(model, rows, kinds, T)
    rating = pair.rating
    out = {
        "nominal_path_max_MPa": float(at_T["nominal_max_pressure_Pa"][0] / 1e6),
        "edge_max_MPa": float(at_T["edge_max_pressure_Pa"][0] / 1e6),
        "edge_load_fraction": float(at_T["extended_load_fraction"][0]),
        "note": "LTCA Hertz peak pressures (elastic), not ISO 6336-2 sigma_H; the edge value is for the "
                "edge's corner radius and is not compared with an allowable",
    }
    allowable = rating.allowable_Pa if rating is not None else DEFAULT_ALLOWABLE_PA
    out["edge_plastic"] = bool(at_T["edge_max_pressure_Pa"][0] > PLASTIC_CAP_FACTOR * allowable)
    out["edge_plastic_cap_MPa"] = PLASTIC_CAP_FACTOR * allowable / 1e6
    if rating is not None:
        out.update(rating_check(model, rows, kinds, T))
    return out


def rating_check(model, rows, kinds, torque_Nm: float) -> dict:
    """σ_H,max on the nominal path at T·K_A against σ_HP (module docstring): values [MPa], ``sigma_H_ok``."""
    r = model.pair.rating
    if r is None:
        raise GearmodInputError("rating", "the case has no [rating] table (sigma_Hlim_MPa, K_A, Z_NT, S_Hmin)")
    s = pressure_split(model, rows, kinds, torque_Nm * r.K_A)["nominal_max_pressure_Pa"]
    return {"sigma_H_max_MPa": float(s[0] / 1e6), "sigma_HP_MPa": r.allowable_Pa / 1e6,
            "K_A": r.K_A, "sigma_H_ok": bool(s[0] <= r.allowable_Pa),
            "sigma_H_utilisation": float(s[0] / r.allowable_Pa)}
