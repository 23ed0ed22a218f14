"""How far a result depends on the face slices: the check beside every analysis, and ``--slices auto``.

The contact model cuts the common face into S equal slices, each a spring at its cell's centre
(docs/theory.md#face-slices). On a spur pair every slice enters the mesh at the same instant, so S only
resolves the load along the face (crowning, lead modifications, misalignment). On a helical pair slice s
has its own mesh phase h z_s tan β_b (docs/theory.md#helical-contact): a face cell of length Δz spans
Δz tan β_b of the path of contact, and its contact starts and ends at the cell's centre instead of
sweeping in. That midpoint rule makes a ripple at S times the mesh frequency whose size falls with S,
and the PPTE carries it.

Measured with the fast model (``gearmod analyze CASE --unmodified --slices S``, 2026-12-18):
helical28x45 (β = 15°, 30 mm face) PPTE 1.368 / 1.012 / 0.951 / 0.936 / 0.931 µm at S = 5 / 10 / 20 / 40 /
80 (k0 within 0.02 %); tractor28x43 with its own design (spur, crowned) 8.124 / 8.108 / 8.081 / 8.080 µm at
S = 10 / 20 / 40 / 80; kahraman1997 (spur, no lead modification) the same at every S. On the β = 30° gears of
Study 14 the step from S = 10 to 40 is 0.2–3.0 µm (docs/REPRODUCTION.md, *The PPTE misses split*).

So every analysis states it (:func:`slice_convergence`, the ``slice_convergence`` key of analyze's JSON): the
same design at 2S, the PPTE and k0 steps, and whether the PPTE step is within :func:`tolerance_um`. The step
S → 2S is an indication, not a bound: on tractor28x43 the step 20 → 40 (0.027 µm) exceeds the step 10 → 20
(0.016 µm). ``--slices auto`` (:func:`auto_slices`) takes the smallest S of 10, 20, 40, 80 whose own check
passes.
"""

from __future__ import annotations

import dataclasses

from . import units as u
from .errors import GearmodInputError
from .limits import BYTES_PER_SAMPLE_SLICE, MAX_ESTIMATE_BYTES, MAX_SLICES

#: the tolerance of the PPTE step S → 2S: this fraction of the PPTE ...
REL_TOLERANCE = 0.02
#: ... or this many µm, whichever is larger (a choice: a fifth of the 0.1 µm PPTE target the fast model is
#: validated to against the 3-D FE in issue 17, and 2 % of the PPTE a design is ranked by)
ABS_TOLERANCE_UM = 0.02
#: the slice counts ``--slices auto`` tries, in order (each checked against twice its slices)
AUTO_SEQUENCE = (10, 20, 40, 80)


def tolerance_um(ppte_um: float) -> float:
    """The largest PPTE step S → 2S [µm] counted as converged: max(2 % of the PPTE, 0.02 µm) (a choice)."""
    return max(REL_TOLERANCE * abs(ppte_um), ABS_TOLERANCE_UM)


def _not_checked(slices: int, reason: str) -> dict:
    return {"checked": False, "slices": slices, "reason": reason}


def _refusal(model, slices_check: int) -> str | None:
    """Why the model cannot be evaluated at ``slices_check`` slices, or None."""
    st = model.settings
    if st.oracle:
        return "the oracle mode has one slice"
    if st.stiffness == "fe3d":
        return ("not checked with --stiffness fe3d: its 3-D tables are built per slice count (minutes each); "
                f"rerun with --slices {slices_check} to check")
    if slices_check > MAX_SLICES:
        return f"{slices_check} slices are above the limit {MAX_SLICES}"
    if st.samples is not None and st.samples * slices_check * BYTES_PER_SAMPLE_SLICE > MAX_ESTIMATE_BYTES:
        return f"{st.samples} samples × {slices_check} slices exceed the memory estimate's limit"
    return None


def _objectives(model, mods, torque_Nm: float | None) -> tuple[float, float]:
    """(PPTE [µm], k0 [N/m]) of one design and load, kept in the model's cache (``--slices auto`` evaluates each
    count's model twice: as the finer model of one check and as the coarser of the next)."""
    def build():
        rows, kinds = model.rows_of(mods)
        b = model.evaluate_rows(rows, kinds, torque_Nm, harmonics=False)
        return u.m_to_um(float(b.ppte_m[0])), float(b.k_mean_N_per_m[0])

    return model.cache.get(("slice_objectives", mods, torque_Nm), build)


def _fine_model(model):
    """The model at twice the slices, kept in the model's cache (one per analysis model, not one per design or
    load: analyze over several loads and the report's marked designs share it)."""
    from .contact import ContactModel

    S = model.settings.n_slices
    return model.cache.get(("slice_check_model", 2 * S),
                           lambda: ContactModel(model.pair, dataclasses.replace(model.settings, slices=2 * S)))


def slice_convergence(model, mods, torque_Nm: float | None, ppte_um: float, k0_N_per_m: float | None = None) -> dict:
    """The ``slice_convergence`` of one analysis: the same design and load at twice the slices.

    ``model`` the :class:`~gearmod.contact.ContactModel` of the analysis, ``ppte_um`` and ``k0_N_per_m`` its
    results (``k0_N_per_m`` None: ``k0_step_rel`` None). Returns ``checked`` False with a ``reason`` when 2S
    cannot be evaluated (fe3d, the oracle, a limit, a spring matrix refused by its memory guard), else
    ``slices``, ``slices_check``,
    ``ppte_um_check``, ``ppte_step_um`` (2S minus S), ``k0_step_rel``, ``tolerance_um`` and ``converged``
    (the step within the tolerance, in magnitude).
    """
    S = model.settings.n_slices
    why = _refusal(model, 2 * S)
    if why is not None:
        return _not_checked(S, why)
    fine = _fine_model(model)
    try:
        ppte2, k2 = _objectives(fine, mods, torque_Nm)
    except GearmodInputError as e:  # the elastic coupling's spring-matrix guard at 2S
        return _not_checked(S, f"{2 * S} slices not evaluated: {e.field}: {e.reason}")
    step = ppte2 - ppte_um
    tol = tolerance_um(ppte_um)
    return {"checked": True, "slices": S, "slices_check": 2 * S, "ppte_um_check": ppte2, "ppte_step_um": step,
            "k0_step_rel": None if k0_N_per_m is None else k2 / k0_N_per_m - 1.0, "tolerance_um": tol,
            "converged": abs(step) <= tol}


def check_designs(pair, designs, torque_Nm: float | None, settings) -> tuple[list[dict], list[str]]:
    """The slice check of each design of a run that is not an ``analyze`` (``dynamics``): per design its
    :func:`slice_convergence` at ``torque_Nm`` with ``settings`` (one model, shared), tagged with ``design`` (its
    label), and the warnings of the unconverged ones, each prefixed with the design and load as analyze's are."""
    from .contact import ContactModel

    model = ContactModel(pair, settings)
    T = pair.torque_Nm if torque_Nm is None else torque_Nm
    checks, warnings = [], []
    for d in designs:
        label = d.label if d is not None else "baseline"
        ppte, k0 = _objectives(model, d, T)
        conv = {"design": label, **slice_convergence(model, d, T, ppte, k0)}
        checks.append(conv)
        w = warning(conv)
        if w:
            warnings.append(f"{label} at T1 = {T:.6g} N m: {w}")
    return checks, warnings


def warning(conv: dict) -> str | None:
    """The one-line warning of an unconverged check (analyze's ``numerical_warnings``), or None."""
    if not conv.get("checked") or conv["converged"]:
        return None
    return (f"the PPTE changes by {conv['ppte_step_um']:+.3f} um from {conv['slices']} to {conv['slices_check']} "
            f"face slices, more than the tolerance {conv['tolerance_um']:.3f} um (max(2 % of the PPTE, 0.02 um)): "
            f"the slices do not resolve the contact lines; give more slices (--slices auto tries up to "
            f"{AUTO_SEQUENCE[-1]}) (docs/theory.md#slice-convergence)")


def auto_slices(pair, mods, torque_Nm: float | None, settings) -> tuple[object, list[dict]]:
    """``--slices auto``: the settings with the smallest S of :data:`AUTO_SEQUENCE` whose check passes.

    Each candidate S is evaluated at S and 2S (:func:`slice_convergence`); the first converged one is taken, else
    the last that could be checked, with its check unconverged (the analysis then warns). Returns the settings
    and the list of checks made (``slices_auto`` of analyze's JSON). Refused with ``--stiffness fe3d``, whose
    tables are built per slice count.
    """
    from .contact import ContactModel

    if settings.stiffness == "fe3d":
        raise GearmodInputError("--slices", "'auto' does not apply to --stiffness fe3d: its 3-D tables are built "
                                            "per slice count (minutes each); give the slices")
    tried: list[dict] = []
    chosen = model = None
    for S in AUTO_SEQUENCE:
        st = dataclasses.replace(settings, slices=S)
        # the sequence doubles: the previous check's finer model (and its objectives) is this count's
        model = _fine_model(model) if model is not None and 2 * model.settings.n_slices == S else ContactModel(pair, st)
        if _refusal(model, 2 * S) is not None:
            break
        try:
            ppte, k0 = _objectives(model, mods, torque_Nm)
        except GearmodInputError:
            break  # S itself refused (a spring-matrix guard): keep the last that ran
        conv = slice_convergence(model, mods, torque_Nm, ppte, k0)
        tried.append(conv)
        chosen = st
        if not conv.get("checked") or conv["converged"]:
            break
    if chosen is None:
        raise GearmodInputError("--slices", f"'auto' could not evaluate {AUTO_SEQUENCE[0]} slices with these "
                                            "settings; give the slices")
    return chosen, tried


def check_resolved_size(args, slices: int) -> None:
    """The CLI's size-flag memory estimate (gearmod.limits.check_size_flags: samples × slices × pop) again, with
    the slices ``--slices auto`` resolved to; before, it was made with 10."""
    from types import SimpleNamespace

    from .limits import check_size_flags

    try:
        check_size_flags(SimpleNamespace(**{**vars(args), "slices": slices}))
    except GearmodInputError as e:
        raise GearmodInputError(e.field, f"{e.reason} (--slices auto resolved to {slices})") from None


__all__ = ["ABS_TOLERANCE_UM", "AUTO_SEQUENCE", "REL_TOLERANCE", "auto_slices", "check_resolved_size",
           "slice_convergence", "tolerance_um", "warning"]
