"""High-level analysis of a case and a design: the numbers ``gearmod analyze`` reports.

Ties geometry → compliance → contact → objectives together and converts to the edge
units of docs/contract.md (µm, mm, deg, MPa). The inputs of the dynamic model are built from
this analysis by :func:`gearmod.dynamics.inputs.dynamic_inputs` (this module does not import
the dynamics).
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from . import units as u
from .compliance.iso6336 import iso6336_stiffness
from .contact import ContactModel, ContactSettings, status_message
from .errors import GearmodInputError
from .spec import GearPair, Modifications, load_case

ROLL_KEYS = ("form", "sap", "lpstc", "pitch", "hpstc", "tip")


def geometry_summary(pair: GearPair) -> dict:
    """Geometry keys of ``analyze --json`` and ``show --json`` (docs/contract.md)."""
    from .geometry import pair_geometry

    model_geo = pair_geometry(pair)  # the contact model's geometry (geometry only: no mesh data)
    ra = model_geo.roll_angles()
    return {
        "case": pair.name,
        "contact_ratio": model_geo.contact_ratio,
        "operating_pressure_angle_deg": u.rad_to_deg(model_geo.alpha_w),
        "base_pitch_mm": u.m_to_mm(model_geo.base_pitch_m),
        "path_of_contact_mm": u.m_to_mm(model_geo.path_of_contact_m),
        "backlash_circumferential_mm": u.m_to_mm(model_geo.backlash_circumferential_m),
        "backlash_loa_um": u.m_to_um(model_geo.backlash_loa_m),
        "equivalent_mass_kg": model_geo.equivalent_mass_kg,
        "roll_angles_deg": {w: {k: (u.rad_to_deg(ra[w][k]) if ra[w][k] is not None else None) for k in ROLL_KEYS}
                            for w in ("pinion", "gear")},
        "single_contact_zone": model_geo.contact_ratio < 2.0,
        "misalignment_um": u.m_to_um(pair.misalignment_m),
        "gears": {w: _gear_summary(model_geo.gear(w)) for w in ("pinion", "gear")},
        **helical_geometry_summary(model_geo),
        "assumptions": list(pair.assumptions),
    }


def helical_geometry_summary(geo) -> dict:
    """The helical and face-position geometry keys (docs/contract.md#geometry-keys-of-helical-pairs), for
    every pair (a spur pair: β = 0, ε_β = 0, ε_γ = ε_α, transverse = the spur values)."""
    pin, gea = geo.face_centre_offsets_m
    return {
        "helix_angle_deg": u.rad_to_deg(geo.helix_angle_rad),
        "base_helix_angle_deg": u.rad_to_deg(geo.base_helix_angle_rad),
        "pinion_hand": geo.pair.pinion_hand,
        "transverse_module_mm": u.m_to_mm(geo.transverse_module_m),
        "transverse_pressure_angle_deg": u.rad_to_deg(geo.transverse_pressure_angle_rad),
        "overlap_ratio": geo.overlap_ratio,
        "total_contact_ratio": geo.total_contact_ratio,
        "common_face_width_mm": u.m_to_mm(geo.common_face_width_m),
        "face_centre_offsets_mm": {"pinion": u.m_to_mm(pin), "gear": u.m_to_mm(gea)},
        "geometry_warnings": geo.geometry_warnings,
    }


def format_helical_geometry(d: dict) -> list[str]:
    """Text lines of the helical geometry keys for ``analyze`` (none for a spur pair)."""
    if not d.get("helix_angle_deg"):
        return []
    return [f"helical: beta {d['helix_angle_deg']:.3f} deg ({d['pinion_hand']}-hand pinion), beta_b "
            f"{d['base_helix_angle_deg']:.3f} deg, m_t {d['transverse_module_mm']:.4f} mm, alpha_t "
            f"{d['transverse_pressure_angle_deg']:.3f} deg",
            f"overlap ratio {d['overlap_ratio']:.4f}   total contact ratio {d['total_contact_ratio']:.4f}   "
            f"common face {d['common_face_width_mm']:.2f} mm"]


def _gear_summary(g) -> dict:
    return {
        "generating_shift_mm": u.m_to_mm(g.generating_shift_m),
        "rack_addendum_mm": u.m_to_mm(g.rack_addendum_m),
        "form_diameter_mm": 2 * u.m_to_mm(g.r_form),
        "tip_thickness_mm": u.m_to_mm(g.thickness_at(g.ra)),
        "bore_diameter_mm": u.m_to_mm(g.gear.bore_diameter_m),
        "tip_round_radius_mm": u.m_to_mm(g.gear.tip_round_m) if g.gear.tip_edge == "round" else None,
        "tip_edge": g.gear.tip_edge,
        **({} if g.gear.tip_edge == "round" else {
            "chamfer_leg_mm": u.m_to_mm(g.gear.chamfer_leg_m),
            "chamfer_angle_deg": u.rad_to_deg(g.gear.chamfer_angle_rad),
            "chamfer_corner_radius_mm": u.m_to_mm(g.gear.chamfer_corner_m)}),
        "mass_kg": g.mass_kg,
        "inertia_kg_m2": g.inertia_kg_m2,
        "mass_source": "given" if g.gear.mass_kg is not None else "generated section",
        **({} if not g.gear.has_web else {  # docs/cases.md#web-and-hub
            "web_thickness_mm": u.m_to_mm(g.gear.web_thickness_m),
            "web_offset_mm": u.m_to_mm(g.gear.web_offset_m or 0.0),
            "hub_diameter_mm": u.m_to_mm(g.gear.hub_diameter_m)}),
    }


def analyze(pair: GearPair | str, mods: Modifications | None = None, *, torque_Nm: float | None = None,
            settings: ContactSettings | None = None, model: ContactModel | None = None,
            slice_check: bool | dict = True) -> dict:
    """Everything ``gearmod analyze --json`` prints (docs/contract.md keys), SI converted to edge units.

    ``slice_check``: True (default) evaluates the design again at twice the slices and reports the step
    (``slice_convergence``, :func:`gearmod.slicing.slice_convergence`; an unconverged step adds a line to
    ``numerical_warnings``); False skips it (``slice_convergence.checked`` False); a dict is a check already
    made of this design and load (``--slices auto``, :func:`gearmod.slicing.auto_slices`).
    """
    pair = load_case(pair)
    for name, v, kind in (("mods", mods, Modifications), ("settings", settings, ContactSettings),
                          ("model", model, ContactModel)):
        if v is not None and not isinstance(v, kind):  # was an AttributeError deep inside
            raise GearmodInputError(name, f"must be a {kind.__name__} or None, got {type(v).__name__}")
    if not isinstance(slice_check, (bool, dict)):
        raise GearmodInputError("slice_check", f"must be true, false or a check's dict, got "
                                               f"{type(slice_check).__name__}")
    if isinstance(slice_check, dict) and not {"checked", "slices"} <= set(slice_check):
        raise GearmodInputError("slice_check", "a check's dict has the keys 'checked' and 'slices' "
                                               "(gearmod.slicing.slice_convergence), got "
                                               f"{sorted(slice_check)!r}")
    if isinstance(torque_Nm, numbers.Real) and not isinstance(torque_Nm, bool):
        torque_Nm = float(torque_Nm)  # a numpy float32 or a Fraction: the number it is (checked by the model)
    model = model or ContactModel(pair, settings or ContactSettings())
    st = model.settings
    if st.samples is not None and st.samples < 3:
        # 2 samples resolve no harmonic: the harmonic objective was the mean of an empty array
        # (NaN and a RuntimeWarning; issue 8 fuzzing of `analyze --samples 2`)
        raise GearmodInputError("--samples", f"analyze needs at least 3 samples per mesh cycle (one STE "
                                             f"harmonic), got {st.samples}")
    if torque_Nm is None:
        torque_Nm = pair.torque_Nm
    an = model.analyze(mods, torque_Nm)
    b = an.batch
    _check_physical(an, torque_Nm)
    geo = model.geo
    iso = iso6336_stiffness(geo, torque_Nm)
    k0 = float(b.k_mean_N_per_m[0])
    hi, lo = float(b.ste_max_m[0]), float(b.ste_min_m[0])
    out = geometry_summary(pair)
    out.update({
        "torque_Nm": float(torque_Nm),
        "normal_load_N": an.W,
        "evaluation": st.evaluation,
        "samples_per_cycle": st.samples,
        "stiffness_model": st.stiffness,
        "face_coupling": st.face_coupling,
        "slices": st.n_slices,
        "hertz": st.hertz,
        "ppte_um": u.m_to_um(float(b.ppte_m[0])),
        "ste_mean_um": u.m_to_um(float(b.ste_mean_m[0])),
        "ste_max_um": u.m_to_um(hi),
        "ste_min_um": u.m_to_um(lo),
        "ste_harmonics_um": [u.m_to_um(float(v)) for v in b.ste_harmonics_m[0]],
        "harmonic_objective_um": u.m_to_um(float(b.harmonic_objective_m[0])),
        "k0_N_per_m": k0,
        "k_pp_N_per_m": an.W / lo - an.W / hi,
        "k_harmonics_N_per_m": [float(v) for v in b.k_harmonics_N_per_m[0]],
        "k_harmonic_objective_N_per_m": float(b.k_harmonic_objective_N_per_m[0]),
        "omega_n_rad_per_s": math.sqrt(k0 / geo.equivalent_mass_kg),
        "mesh_stiffness_per_width_N_per_mm_um": k0 / geo.contact_width_m / 1e9,
        "iso6336_c_prime_N_per_mm_um": iso["c_prime_N_per_mm_um"],
        "iso6336_c_gamma_alpha_N_per_mm_um": iso["c_gamma_alpha_N_per_mm_um"],
        "max_contact_pressure_MPa": u.pa_to_mpa(float(b.max_pressure_Pa[0])),
        "extended_contact_load_fraction": float(b.extended_load_fraction[0]),
        "status": int(b.status[0]),
        "status_message": status_message(int(b.status[0])),
        "design": mods.label if mods is not None else "unmodified",
    })
    det = an.detail
    pb = geo.base_pitch_m
    kind = an.mesh.kind if an.mesh.kind.ndim == 2 else (an.mesh.kind != 0).any(axis=2)
    out.update(face_load_summary(model, an, torque_Nm))
    positions = []
    for k in range(an.mesh.n_positions):
        loads = det["loads_N"][k]
        pairs = [{"slot": int(j), "load_N": float(loads[j]), "share": float(loads[j] / an.W),
                  "extended": bool(kind[k, j] != 0)}
                 for j in range(len(loads)) if loads[j] > 0.0]
        positions.append({
            "position_mm": u.m_to_mm(float(an.mesh.positions_m[k])),
            "phase_rad": 2 * math.pi * float(an.mesh.positions_m[k]) / pb,
            "ste_um": u.m_to_um(float(det["ste_m"][k])),
            "k_N_per_m": float(an.W / det["ste_m"][k]),
            "k_tangent_N_per_m": float(det["k_tangent_N_per_m"][k]),
            "max_contact_pressure_MPa": u.pa_to_mpa(float(det["max_pressure_Pa"][k])),
            "pairs": pairs,
        })
    # validity of the FE-calibrated fast model for this pair (issue 11 item 7): status 64 + messages, no
    # Python warning; the FE and oracle stiffness models do not use the calibration
    from .compliance.calibration import validity_summary

    fast = st.stiffness == "analytical" and not st.oracle
    out.update(validity_summary(geo, model.tooth_tables, st.face_coupling) if fast
               else {"validity_status": 0, "model_warnings": []})
    from .compliance.web_body import web_model_warnings  # a web the stiffness model ignores (docs/cases.md)

    out["model_warnings"] = list(out["model_warnings"]) + web_model_warnings(geo, st.stiffness)
    if st.stiffness == "analytical" and not st.oracle:  # fitted factors on the tooth compliance, stated with the result
        out["tooth_compliance_factors"] = tooth_compliance_factors(model)
    if st.stiffness == "analytical" and not st.oracle:  # nominal path and tip edge apart (gearmod.pressures)
        from .pressures import pressure_summary

        out["pressures"] = pressure_summary(model, mods, torque_Nm)
    from .compliance.accuracy import fast_model_accuracy  # the population's measured error (docs/theory.md)

    out["fast_model_accuracy"] = fast_model_accuracy(model, torque_Nm)
    from . import slicing

    if isinstance(slice_check, dict):
        conv = slice_check
    elif slice_check:
        conv = slicing.slice_convergence(model, mods, torque_Nm, out["ppte_um"], k0)
    else:
        conv = {"checked": False, "slices": st.n_slices, "reason": "not requested"}
    out["slice_convergence"] = conv
    out["numerical_warnings"] = [w for w in (slicing.warning(conv),) if w]
    out["positions"] = positions
    out["positions_note"] = ("the method's samples" if st.samples is not None else
                             f"{an.mesh.n_positions} display positions; objectives from the converged evaluation")
    return out


def tooth_compliance_factors(model) -> dict:
    """``tooth_compliance_factors`` of analyze's JSON (docs/contract.md): the factors 1 + φ the fast model puts on
    each gear's tooth compliance (``ContactModel.axial_factors``): the helical narrow-face axial factor
    (docs/theory.md#helical-narrow-faces-axial-deflection; its (C, n) those of the model's face coupling) and the
    plane-strain narrow-face factor (docs/theory.md#narrow-faces-the-plane-strain-constraint; its (C₀, n₀) those of
    the model's face coupling: the fitted ones with the elastic coupling, C₀ = 0 with the independent slices);
    ``helical_normal_section``: whether the tooth tables are the normal section's (a helical pair with the elastic
    coupling, docs/theory.md#helical-teeth-the-normal-section), not a factor but the tooth the factors multiply;
    ``split_beam``: whether the tooth tables take the split-beam calibration (separate bending and shear factors: the
    elastic coupling's, docs/theory.md#calibration-the-split-beam).
    Both are fits to the 3-D FE reference on Study 14's fit half, not values from a source, so the document names
    them beside the numbers they change. Dimensionless."""
    from .compliance import face_coupling

    f1, f2 = model.axial_factors  # a spur pair: the axial factor's φ = 0 (sin²β_b = 0) whatever its (C, n)
    return {"pinion": float(f1), "gear": float(f2),
            "helical_axial_C_n": list(face_coupling.axial_coefficients(model.settings.face_coupling)),
            "narrow_face_C0_n0": list(face_coupling.narrow_coefficients(model.settings.face_coupling)),
            "helical_normal_section": bool(model.geo.helix_angle_rad)
            and face_coupling.normal_section_enabled(model.settings.face_coupling),
            "split_beam": model.calibration.shear_factor is not None,
            "source": "fitted to the 3-D FE reference (Study 14's fit half; gearmod/compliance/data/face_coupling.json"
                      " helical_axial_deflection, narrow_face)"}


def face_load(an) -> dict:
    """Load per unit face width w(z, t) [N/m] and its statistics from a detailed analysis ``an``.

    w(z_s, t_k) = Σ_j F_kjs / L_s (the load of slice s summed over the teeth in contact, L_s the
    slice width); w̄(z) its mean over the M positions of the mesh cycle (equally spaced). Returns
    z [m] (S,), w (M, S), wbar (S,), K_Hβ = max_z w̄ / mean_z w̄ and the instantaneous maximum
    max_t (max_z w(z, t) / mean_z w(z, t)) (issue 16's definitions).
    """
    F = np.asarray(an.detail["slice_loads_N"])  # (M, J, S)
    z = np.asarray(an.mesh.crown_z_m, dtype=float)
    S = z.shape[0]
    Ls = an.model.geo.contact_width_m / S
    w = F.sum(axis=1) / Ls
    wbar = w.mean(axis=0)
    mean_t = w.mean(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        inst = float(np.max(w.max(axis=1) / mean_t))
    return {"z_m": z, "w_N_per_m": w, "wbar_N_per_m": wbar, "khbeta": float(wbar.max() / wbar.mean()),
            "khbeta_instant_max": inst}


def flank_load_map(an, n_roll: int = 60) -> dict:
    """Flank load distribution of the pinion (face × roll angle): load per unit face width [N/m]
    of every loaded spring, binned by the pinion roll angle of its contact (largest value per bin).

    Over one mesh cycle the slots j carry successive teeth, so (position, slot) pairs cover the
    whole engagement of one tooth: the map is that tooth's load history over its flank.
    """
    mesh = an.mesh
    F = np.asarray(an.detail["slice_loads_N"])  # (M, J, S)
    M, J, S = F.shape
    roll = np.asarray(mesh.roll1, dtype=float)
    roll = roll if roll.ndim == 3 else np.broadcast_to(roll[:, :, None], F.shape)
    Ls = an.model.geo.contact_width_m / S
    on = F > 0.0
    g = an.model.geo.pinion
    lo, hi = float(g.roll_form_rad), float(g.roll_tip_rad)
    if on.any():
        lo, hi = min(lo, float(roll[on].min())), max(hi, float(roll[on].max()))
    edges = np.linspace(lo, hi, n_roll + 1)
    grid = np.zeros((S, n_roll))
    idx = np.clip(np.searchsorted(edges, roll, side="right") - 1, 0, n_roll - 1)
    ss = np.broadcast_to(np.arange(S)[None, None, :], F.shape)
    np.maximum.at(grid, (ss[on], idx[on]), F[on] / Ls)
    return {"z_mm": [u.m_to_mm(float(v)) for v in mesh.crown_z_m],
            "roll_deg": [u.rad_to_deg(float(v)) for v in 0.5 * (edges[1:] + edges[:-1])],
            "load_N_per_mm": [[float(v) / 1e3 for v in row] for row in grid]}


def iso_khbeta(model, torque_Nm: float, k_mean_N_per_m: float) -> tuple[float, dict]:
    """ISO 6336-1 method C K_Hβ for comparison (:func:`gearmod.compliance.iso6336.khbeta_iso6336_c`) with
    gearmod's own mean mesh stiffness per common face width as c_γα (k_mean / b_c), and its inputs
    [N/mm, µm, N/(mm·µm)]: F_βx = |f_ma|, f_sh = 0, y_β = 0, c_γβ = 0.85 c_γα, K_A = K_v = 1."""
    from .compliance.iso6336 import khbeta_iso6336_c

    geo = model.geo
    r = khbeta_iso6336_c(geo, k_mean_N_per_m / geo.common_face_width_m, misalignment_m=model.pair.misalignment_m,
                         torque_Nm=torque_Nm)
    return float(r["K_Hbeta"]), {
        "F_m_per_b_N_per_mm": r["F_m_per_b_N_per_m"] / 1e3, "F_betax_um": u.m_to_um(r["F_betax_m"]),
        "f_sh_um": u.m_to_um(r["f_sh_m"]), "y_beta_um": u.m_to_um(r["y_beta_m"]),
        "F_betay_um": u.m_to_um(r["F_betay_m"]), "c_gamma_alpha_N_per_mm_um": r["c_gamma_alpha_N_per_m2"] / 1e9,
        "c_gamma_beta_N_per_mm_um": r["c_gamma_beta_N_per_m2"] / 1e9, "K_A": r["K_A"], "K_v": r["K_v"],
        "branch": r["branch"]}


def _pair_k_mean(model, torque_Nm: float) -> float:
    """Mean mesh stiffness [N/m] of the pair unmodified, with its faces aligned (f_ma = 0): ISO 6336-1's
    c_γα is the mesh stiffness of the pair in full-face contact, a property of the pair. gearmod's
    k = W/STE of a misaligned mesh carried at one end, or of a design whose helix slope adds the constant
    |f_Hβ|/2 to every separation, is lower and would make the method-C comparison depend on f_ma and on
    the design (docs/theory.md#face-load-distribution)."""
    import dataclasses

    pair_model = model
    if model.pair.misalignment_m:
        pair_model = ContactModel(dataclasses.replace(model.pair, misalignment_m=0.0), model.settings)
    rows, kinds = pair_model.rows_of(None)
    return float(pair_model.evaluate_rows(rows, kinds, torque_Nm, harmonics=False).k_mean_N_per_m[0])


def face_load_summary(model, an, torque_Nm: float) -> dict:
    """The face-load keys of ``analyze --json`` (docs/contract.md#analyze-json-keys)."""
    fl = face_load(an)
    iso, inp = iso_khbeta(model, torque_Nm, _pair_k_mean(model, torque_Nm))
    return {
        "face_load_factor_KHbeta": fl["khbeta"],
        "face_load_factor_KHbeta_instant_max": fl["khbeta_instant_max"],
        "face_load_factor_KHbeta_iso6336_C": iso,
        "iso6336_C_inputs": inp,
        "face_load_per_width": {"z_mm": [u.m_to_mm(float(v)) for v in fl["z_m"]],
                                "w_mean_N_per_mm": [float(v) / 1e3 for v in fl["wbar_N_per_m"]]},
        "flank_load": flank_load_map(an),
    }


def _check_physical(an, torque_Nm: float) -> None:
    """Refuse a result the contact model cannot give: non-finite or non-positive STE/stiffness.

    Issue 8 fuzzing: at T1 = 1e300 N m (kahraman1997) the kernel returned status 0 with a
    negative mean stiffness and infinite harmonics, and ``analyze`` crashed in sqrt(k0/m). The
    load is outside the model's range; the user gets the field and the reason instead.
    """
    b = an.batch
    vals = [an.detail["ste_m"], b.ste_min_m, b.ste_max_m, b.k_mean_N_per_m, b.ste_harmonics_m,
            b.k_harmonics_N_per_m, b.max_pressure_Pa]
    finite = all(np.all(np.isfinite(np.asarray(v, dtype=float))) for v in vals)
    if not finite or np.min(an.detail["ste_m"]) <= 0 or float(b.ste_min_m[0]) <= 0 or float(b.k_mean_N_per_m[0]) <= 0:
        raise GearmodInputError("torque_Nm", f"{torque_Nm:g} N m: the contact model gives a non-physical result "
                                             f"for this load and design (status: {status_message(int(b.status[0]))}; "
                                             "STE or stiffness non-finite or <= 0): outside the model's range")

