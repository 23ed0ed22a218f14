"""Loaded tooth contact analysis over one mesh cycle (docs/theory.md#loaded-contact).

Mesh position s ∈ [0, p_b) is the pinion roll distance travelled since a pair entered at
the start of active profile (phase 0). Candidate tooth pairs ("slots") j have their
nominal contact at pinion roll distance ρ1 = ρ_SAP1 + s + j p_b, for every j whose point
lies in the *extended* window: beyond the path ends the tip-round corner of one gear can
still touch the mating flank when deflection closes its kinematic gap (docs/theory.md#extended-contact).

Kinematic gap of a tip corner (round of radius r_t, centre C) against the mating involute
flank: in world coordinates (pinion centre at the origin, gear centre at (a, 0), line of
action through T1 = r_b1(cos α_w, sin α_w) with direction u = (sin α_w, −cos α_w)), each
flank family satisfies γ(P) = χ_P − inv α(P), χ the polar angle about the gear's centre;
the pinion flank of slot j has γ1 = α_w − ρ1/r_b1, the gear flank γ2 = π + α_w − ρ2/r_b2,
ρ2 = L − ρ1. Parallel involutes lie r_b Δγ apart along their common normal, so the gap of
the corner is r_b(γ_flank − γ(C)) − r_t, exactly; it is zero where the round meets the
involute and grows roughly with the square of the distance past the path end.

Equilibrium at each position: each slot × face slice is a spring with initial
separation e = kinematic gap + pinion relief + gear relief + crowning (docs/theory.md#profile-modifications) and
secant compliance λ = q_local/L_s + A − κ ln F (load-dependent Weber Hertz term; see
:mod:`gearmod.compliance.analytical`). The body compliance c_w of both gears (annulus
wind-up plus the FE-calibrated rim term, :func:`~gearmod.compliance.analytical.windup_compliance`)
is shared by all loaded teeth: all contacts act (to within the angle of a corner contact's normal to the
line of action, < 2°, neglected) along the line of action, so its effect is the common
series term c_w ΣF = c_w W and the complementarity problem

    F ≥ 0,   δ − e − λF ≥ ... (gap ≥ 0),   F·gap = 0,   ΣF = W

reduces to the monotone piecewise-linear equation Σ max(0, δ_loc − e)/λ = W, solved
exactly by Newton from the right (active set); the Hertz load dependence by a fixed-point
iteration on λ until the loads change by less than 1e-10 W. STE δ = δ_loc + c_w W along
the line of action [m]; secant stiffness k = W/δ; tangent stiffness 1/(c_w + 1/Σ 1/λ_t).

Slices: the contact width (overlap of the faces, aligned at their centres) is cut into
S equal slices; crowning acts per slice on each gear's own face. By default (face_coupling
"independent") slices are coupled only through the shared body wind-up (a documented choice: against
the 3-D FE it under-concentrates misaligned loads); "elastic" couples them through the tooth's influence
function along the face (gearmod.compliance.face_coupling.elastic_mesh_data, a full spring matrix
solved by the compiled kernel's full-matrix solver; docs/theory.md#in-the-contact-model).

Sampling: ``samples=M`` evaluates the method's M equally spaced positions (phase 0 = a pair
at the SAP). ``samples=None`` (default) is the converged evaluation: a uniform coarse grid
of 64 positions (harmonics from it) plus golden-section refinement, on a fine grid of 4096
positions per cycle, around each of the three best coarse local maxima and minima of the STE
(a spacing of p_b/4096 bounds the PPTE error at a kink by slope × p_b/8192).

Coarse grid size, evidence (2026-12, 100 random designs per case: tip/root reliefs
0–40 µm anywhere on the profile, crowning 0–20 µm, 10 slices; against a brute-force
evaluation at all 4096 positions): with 64 coarse points the STE harmonics 1..7 are
within 0.44 % (tractor28x43) / 0.30 % (kahraman1997) of the dense ones relative to the
largest harmonic, the mean-harmonic objective within 0.43 % / 0.24 %; with 32 points
1.6 % / 1.5 % and 1.9 % / 1.8 %, beyond the 1 % bound, so 64 is kept. PPTE: mean error
0.0005 µm for both sizes, but one tractor design had 0.050 µm (64 and 32 alike) when only
the two best coarse extrema were refined: its global STE minimum is a narrow kink whose
coarse neighbours lie above two other coarse local minima. Refining the best three removes
it: on 100 other random designs per case (4 slices) the converged PPTE is within 0.002 µm
of the 4096-position brute force (max 2e-14 µm tractor28x43, 0.0019 µm kahraman1997), at
~10 % more cost. A search beyond the first of its kind is skipped when its coarse extremum
trails the best value so far by more than 1.5 × the largest change between adjacent coarse
samples (an assumption: no search gained more than 0.54 × that change on 1000 random designs
per case, 10 slices). A running search stops before a step once its best value trails the
best so far by more than 1.5 × that change × its bracket width / two coarse intervals (the
same margin at the first step, shrinking with the bracket; an assumption: no running search
gained more than 0.42 × that scale after any step, same designs), a further 26-38 % of the
searches. Re-measured with both (2026-12-16, commit 4ab0b80, studies/benchmarks/bench_golden_skip.py,
100 random designs per case, 4 slices, seed 77): against the brute force max 0.0011 µm
(tractor28x43) and 0.022 µm (kahraman1997), mean 1.1e-5 / 3.1e-4 µm, the same as with every
search run to its end; main before the stop (f4e914c) gives the same 0.022 µm, where d036ea2
had measured 0.0010 µm. That design's (one of 100) STE maximum is a cusp where a loaded tooth's
separation has a kink (a linear relief's boundary), between two coarse samples on a rising stretch
(no coarse local maximum near it, so no search brackets it); the next worst (0.0097 µm) has a cusp
where end slices come into contact, inside a bracket beside a smooth local maximum, to which the
golden section converges. The 0.002 µm bound stated above no longer
holds for every design (docs/theory.md, converged evaluation).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from . import engine as _engine
from . import units as u
from .compliance import fe as _fe
from .compliance.analytical import (
    hertz_constant_q,
    hertz_pressure_factor,
    tooth_compliance,
    weber_terms,
    windup_compliance,
)
from .design_batch import (
    COLUMN_NAMES,
    GEAR_FIELDS,
    MAGNITUDE_COLUMNS,
    N_GEAR_FIELDS,
    SIGNED_COLUMNS,
    gear_column,
)
from .engine import (  # noqa: F401 - BIG_GAP_M .. MeshData re-exported (defined in gearmod.engine)
    BIG_GAP_M,
    CONVERGED_COARSE,
    CONVERGED_FINE,
    N_HARMONICS,
    KernelInputs,
    MeshData,
    as_batch,
    n_harmonics,
    run_batch,
    run_positions,
)
from .errors import GearmodInputError
from .geometry import PairGeometry, inv, pair_geometry
from .modifications import design_row
from .spec import GearPair, Modifications
from .status import (  # noqa: F401 - re-exported: the flags are defined in gearmod.status
    STATUS_ALLOC,
    STATUS_HERTZ,
    STATUS_LCP,
    STATUS_MESSAGES,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_PL_MAXIT,
    STATUS_WINDOW,
    status_message,
)

#: face-slice coupling models (ContactSettings.face_coupling / --face-coupling): "independent" slices
#: (default) or "elastic" (gearmod.compliance.face_coupling, opt-in until the population validation)
FACE_COUPLINGS = ("independent", "elastic")
STIFFNESS_MODELS = ("analytical", "fe", "fe3d")  # ContactSettings.stiffness / --stiffness


def _is_integer(v) -> bool:
    """An integer, Python's or numpy's, not a bool."""
    return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))


def _is_real(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


@dataclass(frozen=True)
class ContactSettings:
    """Settings of the contact model.

    samples : M positions per mesh cycle (method), or None for the converged evaluation.
    slices : face slices S (crowning acts only with S > 1).
    hertz : "weber" (load dependent, default) or "constant" (Yang & Lin).
    plane : "strain" (default) or "stress" for the 2-D elastic terms of the tooth compliance (beam,
        foundation, rim; gearmod.compliance.analytical.plane_factor).
    extended_contact : include tip-corner contacts outside the nominal path.
    body_coupling : split Sainsot's foundation into local + shared wind-up.
    stiffness : "analytical", "fe" (2-D finite-element compliances, issue 4) or "fe3d" (3-D FE
        flank-grid tables with along-face coupling, gearmod.compliance.fe3d_pair; spur and helical;
        the kernel's full-matrix solver).
    window_gap_um : kinematic gap [µm] that bounds the extended-contact window.
    oracle_stiffness_N_per_m : if set, the kernel's oracle mode: constant pair stiffness
        (per pair, whole width), nominal path only, no coupling, one slice (docs/theory.md#loaded-contact).
    face_coupling : elastic coupling of the face slices besides the shared body term (``--face-coupling``):
        "independent" (default: slices are independent springs, docs/theory.md#face-slices) or
        "elastic" (the tooth's influence function along the face fitted to the 3-D FE,
        gearmod.compliance.face_coupling; analytical stiffness only, solved by the compiled kernel's
        full-matrix solver; opt-in: not yet validated on a population of gears).
    """

    samples: int | None = None
    slices: int = 10
    hertz: str = "weber"
    plane: str = "strain"
    extended_contact: bool = True
    body_coupling: bool = True
    stiffness: str = "analytical"
    window_gap_um: float = 150.0
    oracle_stiffness_N_per_m: float | None = None
    face_coupling: str = "independent"

    def __post_init__(self):
        from .limits import MAX_SAMPLES, MAX_SLICES

        if self.samples is not None:
            if not _is_integer(self.samples) or not 2 <= self.samples <= MAX_SAMPLES:
                raise GearmodInputError("--samples", f"must be an integer in 2..{MAX_SAMPLES}, got {self.samples!r}")
            object.__setattr__(self, "samples", int(self.samples))  # a numpy integer: the int it is
        if not _is_integer(self.slices) or not 1 <= self.slices <= MAX_SLICES:
            raise GearmodInputError("--slices", f"must be an integer in 1..{MAX_SLICES}, got {self.slices!r}")
        object.__setattr__(self, "slices", int(self.slices))
        if self.hertz not in ("weber", "constant"):
            raise GearmodInputError("hertz", f"must be 'weber' or 'constant', got {self.hertz!r}")
        if self.plane not in ("strain", "stress"):
            raise GearmodInputError("plane", f"must be 'strain' or 'stress', got {self.plane!r}")
        if self.stiffness not in STIFFNESS_MODELS:
            raise GearmodInputError("--stiffness", f"must be 'analytical', 'fe' or 'fe3d', got {self.stiffness!r}")
        if self.face_coupling not in FACE_COUPLINGS:
            raise GearmodInputError("--face-coupling", f"must be one of {', '.join(FACE_COUPLINGS)}, got "
                                                       f"{self.face_coupling!r}")
        if self.face_coupling == "elastic" and self.stiffness != "analytical":
            raise GearmodInputError("--face-coupling", f"'elastic' applies to --stiffness analytical, not "
                                                       f"{self.stiffness!r} (fe3d couples the face through its 3-D "
                                                       f"tables; the 2-D fe tables have no face coupling)")
        if self.face_coupling == "elastic" and self.oracle_stiffness_N_per_m is not None:
            raise GearmodInputError("--face-coupling", "'elastic' does not apply to the oracle mode (one slice, "
                                                       "constant pair stiffness)")
        if not (_is_real(self.window_gap_um) and math.isfinite(self.window_gap_um) and self.window_gap_um > 0):
            raise GearmodInputError("window_gap_um", f"must be a finite number > 0, got {self.window_gap_um!r}")
        if self.oracle_stiffness_N_per_m is not None and not (
                _is_real(self.oracle_stiffness_N_per_m) and math.isfinite(self.oracle_stiffness_N_per_m)
                and self.oracle_stiffness_N_per_m > 0):
            raise GearmodInputError("oracle_stiffness_N_per_m",
                                    f"must be a finite number > 0, got {self.oracle_stiffness_N_per_m!r}")
        for name in ("extended_contact", "body_coupling"):
            if not isinstance(getattr(self, name), bool):
                raise GearmodInputError(name, f"must be true or false, got {getattr(self, name)!r}")

    @property
    def oracle(self) -> bool:
        return self.oracle_stiffness_N_per_m is not None

    @property
    def n_slices(self) -> int:
        return 1 if self.oracle else self.slices

    @property
    def evaluation(self) -> str:
        return "converged" if self.samples is None else "sampled"


# --------------------------------------------------------------------------- mesh data
class ModelCache:
    """Design-independent data memoised on a :class:`ContactModel` (public, documented cache).

    Keys in use: ``("mesh", M)`` the analytical :class:`MeshData` at M positions
    (:meth:`ContactModel.mesh_data`); ``("fe_tables", fe_settings)`` the pinion and gear FE
    tables and ``("fe_mesh", M, fe_settings)`` the FE mesh data (:mod:`gearmod.compliance.fe`);
    ``("kernel_inputs", torque)`` the analytical kernel inputs of :meth:`ContactModel.evaluate_rows`;
    ``("elastic_mesh", M)`` the full-matrix mesh data of the elastic face coupling
    (:meth:`ContactModel.elastic_mesh_data`);
    ``("unmirrored", id(mesh))`` a mesh with every slice solved, ``("run_inputs", torque, symmetric)``
    the inputs (and work per design) of a batch of that lead symmetry.
    :meth:`get` returns an entry, building and storing it on first use; an entry may be replaced
    (``cache[key] = value``, e.g. a test's modified MeshData) or the cache cleared. It is not
    pickled with the model (a worker rebuilds what it needs).
    """

    def __init__(self):
        self._data: dict = {}

    def get(self, key, build):
        """The entry ``key``; ``build()`` makes and stores it when absent."""
        try:
            return self._data[key]
        except KeyError:
            value = self._data[key] = build()
            return value

    def __getitem__(self, key):
        return self._data[key]

    def __setitem__(self, key, value):
        self._data[key] = value

    def __contains__(self, key) -> bool:
        return key in self._data

    def __len__(self) -> int:
        return len(self._data)

    def clear(self) -> None:
        self._data.clear()


def _corner_gaps(geo: PairGeometry, rho1: np.ndarray):
    """Kinematic corner gaps and touch roll angles for slots at pinion roll distances ρ1.

    Returns (gap_approach, roll1_touch, gap_recess, roll2_touch) [m, rad] (module docstring).
    """
    p, g = geo.pinion, geo.gear_
    aw, L, a = geo.alpha_w, geo.loa_length_m, geo.a
    rho2 = L - rho1
    g1 = aw - rho1 / p.rb
    g2 = math.pi + aw - rho2 / g.rb
    # approach: gear tip round centre C2 against the pinion flank
    tr2 = g.tip_round
    Rc2, rt2 = tr2["centre_radius"], tr2["radius"]
    chi2 = g2 + rt2 / g.rb + float(inv(math.acos(g.rb / Rc2)))
    cx, cy = a + Rc2 * np.cos(chi2), Rc2 * np.sin(chi2)
    R1 = np.hypot(cx, cy)
    v1 = np.sqrt(np.maximum((R1 / p.rb) ** 2 - 1.0, 0.0))
    gam1 = np.arctan2(cy, cx) - (v1 - np.arctan(v1))
    gap_a = p.rb * (g1 - gam1) - rt2
    roll1_touch = v1 - (gap_a + rt2) / p.rb
    # recess: pinion tip round centre C1 against the gear flank
    tr1 = p.tip_round
    Rc1, rt1 = tr1["centre_radius"], tr1["radius"]
    chi1 = g1 + rt1 / p.rb + float(inv(math.acos(p.rb / Rc1)))
    dx, dy = Rc1 * np.cos(chi1) - a, Rc1 * np.sin(chi1)
    R2 = np.hypot(dx, dy)
    v2 = np.sqrt(np.maximum((R2 / g.rb) ** 2 - 1.0, 0.0))
    chi2p = math.pi + np.arctan2(-dy, -dx)
    gam2 = chi2p - (v2 - np.arctan(v2))
    gap_r = g.rb * (g2 - gam2) - rt1
    roll2_touch = v2 - (gap_r + rt1) / g.rb
    if tr2.get("kind") == "chamfer" or tr1.get("kind") == "chamfer":  # the whole edge (gearmod.tip_edge)
        from .tip_edge import edge_contact

        if tr2.get("kind") == "chamfer":
            gap_a, roll1_touch, _ = edge_contact(geo, rho1, "approach")
        if tr1.get("kind") == "chamfer":
            gap_r, roll2_touch, _ = edge_contact(geo, rho1, "recess")
    return gap_a, roll1_touch, gap_r, roll2_touch


def _mirror_symmetric(face_pos: np.ndarray, tol: float = 1e-12) -> bool:
    """True when each gear's slice positions are mirror images (slice s at −ζ of slice S−1−s)."""
    fp = np.asarray(face_pos, dtype=float)
    return bool(np.all(np.abs(fp + fp[:, ::-1]) <= tol * max(1.0, float(np.abs(fp).max(initial=0.0)))))


def _slice_weights(zc: np.ndarray, width_m: float, symmetric: bool = True) -> np.ndarray:
    """Multiplicity of each face slice in the equilibrium sums (2, 1, or 0 for a mirror).

    Every per-slice term of the model is even in the face coordinate z measured from the
    contact-width centre: the faces are aligned at their centres, crowning is C_b (2z/b)²
    on each gear's own face, and the compliances (q_local/L_s + A − κ ln F) do not depend
    on z. Slices at ±z therefore have identical separations, compliances and loads, and
    slice S−1−s is solved as a second copy of slice s (weight 2, the mirror weight 0).
    Slices without a mirror (the centre one for odd S) keep weight 1. A future term that
    is not even in z must give every slice weight 1 here: ``symmetric`` False (a helical
    phase, a misalignment, faces offset against each other; lead modifications that are not
    even are handled per batch by :meth:`ContactModel.evaluate_rows`, which then takes the
    unmirrored mesh data).
    """
    S = len(zc)
    w = np.ones(S)
    if not symmetric:
        return w
    tol = 1e-9 * width_m
    for s in range(S // 2):
        m = S - 1 - s
        if abs(zc[s] + zc[m]) <= tol:
            w[s], w[m] = 2.0, 0.0
    return w


def _smoothstep(x):
    """C¹ step 0 → 1 on [0, 1] (3x² − 2x³), clipped outside."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _column_masks(ncol: int) -> tuple[np.ndarray, np.ndarray]:
    """(magnitude mask, signed mask) over the columns of the current layout."""
    mags = np.zeros(ncol, dtype=bool)
    signed = np.zeros(ncol, dtype=bool)
    mags[list(MAGNITUDE_COLUMNS)] = True
    signed[list(SIGNED_COLUMNS)] = True
    return mags, signed


_MASKS = None
_LEN_I = np.array([gear_column(g, "end_I_len_m") for g in range(2)])
_LEN_II = np.array([gear_column(g, "end_II_len_m") for g in range(2)])
MAX_MOD_M = 1e-3  # micro-geometry: a modification of more than 1 mm is not one


# per-column domain bounds of the current layout: lo <= value <= hi is the whole test of
# rows_outside_domain but the face widths (NaN fails both comparisons; +-inf fails one)
_DOMAIN_LO = np.zeros(len(COLUMN_NAMES))
_DOMAIN_LO[list(SIGNED_COLUMNS)] = -MAX_MOD_M
_DOMAIN_HI = np.full(len(COLUMN_NAMES), np.finfo(float).max)
_DOMAIN_HI[list(MAGNITUDE_COLUMNS + SIGNED_COLUMNS)] = MAX_MOD_M


def rows_outside_domain(rows: np.ndarray, face_widths_m=None) -> np.ndarray:
    """(n,) bool: True for a design row outside the kernel's domain (see :func:`row_domain_errors`).

    Whole-array test (a few µs for a population): finite, non-negative (but the signed helix
    slope columns), magnitudes, crowning and |helix slope| at most 1 mm, and with
    ``face_widths_m`` (pinion, gear) [m] the end-relief lengths b_I + b_II within each face.
    In the current layout the first part is two comparisons with per-column bounds
    (``_DOMAIN_LO`` <= value <= ``_DOMAIN_HI``: 0 or −1 mm, and 1 mm or the largest float).
    """
    global _MASKS
    rows = np.atleast_2d(rows)
    ncol = rows.shape[1] if rows.ndim == 2 else 0
    if rows.size and ncol == len(COLUMN_NAMES):
        ok = rows >= _DOMAIN_LO
        ok &= rows <= _DOMAIN_HI
        # count_nonzero: the cheapest whole-array test in NumPy (no per-row reduction when all are in)
        out = np.zeros(len(rows), dtype=bool) if np.count_nonzero(ok) == ok.size else ~ok.all(axis=1)
    else:
        if _MASKS is None or _MASKS[0].shape[0] != ncol:
            _MASKS = _column_masks(ncol)
        mags, signed = _MASKS
        with np.errstate(invalid="ignore"):
            ok = (signed | (rows >= 0)) & (~(mags | signed) | (np.abs(rows) <= MAX_MOD_M))
            ok &= np.isfinite(rows)
        out = ~ok.all(axis=1)
    if face_widths_m is not None and ncol == len(COLUMN_NAMES) and rows.size:
        lens = rows[:, _LEN_I] + rows[:, _LEN_II]
        with np.errstate(invalid="ignore"):
            out |= ~(lens <= np.asarray(face_widths_m, dtype=float) * (1.0 + 1e-12)).all(axis=1)
    return out


def row_domain_errors(rows: np.ndarray, face_widths_m=None) -> list:
    """Per design row: None if inside the kernel's domain, else a GearmodInputError saying why.

    The domain: finite numbers; non-negative roll angles, magnitudes, crowning, end-relief
    magnitudes and lengths (a modification removes material); magnitudes, crowning, end
    reliefs and |helix slope| (the one signed column) at most 1 mm (micro-geometry); with
    ``face_widths_m`` (pinion, gear) [m] the end-relief lengths b_I + b_II within the gear's face.
    """
    rows = np.atleast_2d(rows)
    out = [None] * len(rows)
    outside = rows_outside_domain(rows, face_widths_m)
    if not outside.any():
        return out
    mags, signed = _column_masks(rows.shape[1])
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(rows) | (~signed & (rows < 0)) | ((mags | signed) & (np.abs(rows) > MAX_MOD_M))
    for i in np.flatnonzero(outside):
        if not bad[i].any():
            g = int(np.flatnonzero(~(rows[i, _LEN_I] + rows[i, _LEN_II]
                                     <= np.asarray(face_widths_m) * (1.0 + 1e-12)))[0])
            gear = ("pinion", "gear")[g]
            out[i] = GearmodInputError(
                f"design[{i}].{gear}.end_relief_I_length + end_relief_II_length",
                f"{rows[i, _LEN_I[g]] + rows[i, _LEN_II[g]]:g} m is beyond the {gear}'s face width "
                f"{float(face_widths_m[g]):g} m (the reliefs overlap past the face)")
            continue
        c = int(np.flatnonzero(bad[i])[0])
        v = rows[i, c]
        name = f"design[{i}].{COLUMN_NAMES[c]}"
        if not np.isfinite(v):
            reason = f"must be finite, got {v}"
        elif v < 0 and not signed[c]:
            reason = f"must be >= 0 (a modification removes material), got {v:g}"
        else:
            reason = f"{v:g} m is not a micro-geometry modification (|value| > 1 mm)"
        out[i] = GearmodInputError(name, reason)
    return out


_EI = np.array([gear_column(g, f) for g in range(2) for f in ("end_I_mag_m", "end_I_len_m")])
_EII = np.array([gear_column(g, f) for g in range(2) for f in ("end_II_mag_m", "end_II_len_m")])
_HS = np.array([gear_column(g, "helix_slope_m") for g in range(2)])
# per-gear field slices of a row viewed as (n, 2, N_GEAR_FIELDS): end relief I (mag, len), II, helix slope
_F_EI = slice(GEAR_FIELDS.index("end_I_mag_m"), GEAR_FIELDS.index("end_I_len_m") + 1)
_F_EII = slice(GEAR_FIELDS.index("end_II_mag_m"), GEAR_FIELDS.index("end_II_len_m") + 1)
_F_HS = GEAR_FIELDS.index("helix_slope_m")
_F_LEN_I, _F_LEN_II = GEAR_FIELDS.index("end_I_len_m"), GEAR_FIELDS.index("end_II_len_m")


def rows_lead_symmetric(rows: np.ndarray) -> bool:
    """True when every row's lead modifications are even in the face coordinate (end relief I =
    end relief II on each gear, no helix slope): the mirrored slices may then be solved once."""
    rows = np.atleast_2d(rows)
    if rows.shape[1] != len(COLUMN_NAMES):
        return True
    v = rows.reshape(rows.shape[0], 2, N_GEAR_FIELDS)  # a view of contiguous rows: no gather
    return bool((v[:, :, _F_EI] == v[:, :, _F_EII]).all() and not v[:, :, _F_HS].any())


def _validate_rows(rows: np.ndarray, face_widths_m=None) -> None:
    """Raise the first :func:`row_domain_errors` error, if any."""
    if not rows_outside_domain(rows, face_widths_m).any():
        return
    for e in row_domain_errors(rows, face_widths_m):
        if e is not None:
            raise e


class ContactModel:
    """Contact analysis of one pair under one set of settings (compliances cached).

    Modifications never change the compliances: build once per geometry, then evaluate
    any number of designs with :meth:`evaluate_rows` (the Cython kernel) or
    :meth:`analyze` (full per-position output).

    Public kernel-input API (nothing outside the engine needs private state):
    :meth:`load_N` (torque → normal load), :attr:`kernel_args`, :meth:`kernel_inputs`
    (a :class:`~gearmod.engine.KernelInputs`), :meth:`mesh_data` / :meth:`fe_mesh_data`, and
    :attr:`cache` (a :class:`ModelCache` of the design-independent data).
    """

    def __init__(self, pair: GearPair | str, settings: ContactSettings | None = None):
        from .spec import load_case

        self.pair = load_case(pair)
        self.settings = settings or ContactSettings()
        self.geo = pair_geometry(self.pair)
        self.cache = ModelCache()
        if self.settings.stiffness in ("fe", "fe3d"):
            self._refuse_fe()
        if self.settings.stiffness == "fe3d":
            from .compliance import fe3d_pair

            n = fe3d_pair.max_face_cells(self.geo, self._hertz_half_width())
            if self.settings.slices > n:  # cells of >= 2.5 Hertz half-widths (the near-field correction's limit);
                # shown as the slices used
                self.settings = dataclasses.replace(self.settings, slices=n)

    def __getstate__(self):
        d = self.__dict__.copy()
        d.pop("cache", None)
        d.pop("_lead_row_cache", None)
        return d

    def __setstate__(self, state):
        self.__dict__.update(state)
        self.cache = ModelCache()

    # ---- compliance tables
    @cached_property
    def tooth_tables(self):
        """(pinion, gear) :class:`~gearmod.compliance.analytical.ToothCompliance` per unit face width. A helical
        pair with the normal-section tooth (:func:`gearmod.compliance.face_coupling.normal_section_enabled` of the
        settings' ``face_coupling``: the elastic coupling's since 2026-12-17) gets
        each gear's beam and local foundation parts of its normal section
        (:func:`~gearmod.compliance.face_coupling.section_tooth_compliance`, docs/theory.md, Helical teeth: the
        normal section); spur pairs and the oracle the transverse tables."""
        s = self.settings
        cal = self.calibration
        out = (tooth_compliance(self.geo.pinion, plane=s.plane, shared_windup=s.body_coupling, calibration=cal),
               tooth_compliance(self.geo.gear_, plane=s.plane, shared_windup=s.body_coupling, calibration=cal))
        if self.geo.helix_angle_rad and not s.oracle:
            from .compliance import face_coupling

            if face_coupling.normal_section_enabled(s.face_coupling):
                out = tuple(face_coupling.section_tooth_compliance(g, t, plane=s.plane, calibration=cal)
                            for g, t in zip((self.geo.pinion, self.geo.gear_), out, strict=True))
        return out

    @cached_property
    def calibration(self):
        """The FE calibration of the fast tooth tables (:class:`~gearmod.compliance.calibration_data.Calibration`):
        that of the settings' face coupling (:func:`~gearmod.compliance.calibration_data.for_coupling`: the
        split-beam calibration with the elastic coupling, the joint one with the independent slices;
        docs/theory.md, Calibration: the split beam)."""
        from .compliance.calibration_data import for_coupling

        return for_coupling(self.settings.face_coupling)

    @cached_property
    def window(self) -> tuple[int, int, float, float]:
        """(j_lo, j_hi, ρ1_min, ρ1_max): slots and extended window on the pinion roll distance."""
        geo = self.geo
        pb = geo.base_pitch_m
        lo, hi = geo.rho_sap1, geo.rho_tip1
        if not self.settings.extended_contact or self.settings.oracle:
            rmin, rmax = lo, hi
        else:
            gcut = u.um_to_m(self.settings.window_gap_um)
            t1, t2 = self.tooth_tables
            grid = np.linspace(0.0, 1.5 * pb, 3001)
            ga, r1t, _, _ = _corner_gaps(geo, lo - grid)
            ok = (ga < gcut) & (r1t > t1.roll_rad[0])
            na = int(np.argmin(ok)) if not ok.all() else len(grid) - 1
            _, _, gr, r2t = _corner_gaps(geo, hi + grid)
            ok = (gr < gcut) & (r2t > t2.roll_rad[0])
            nr = int(np.argmin(ok)) if not ok.all() else len(grid) - 1
            rmin, rmax = lo - grid[max(na - 1, 0)], hi + grid[max(nr - 1, 0)]
        j_lo = -int(math.ceil((lo - rmin) / pb)) - 1
        j_hi = int(math.ceil((rmax - lo) / pb)) + 1
        return j_lo, j_hi, rmin, rmax

    def mesh_data(self, n_positions: int) -> MeshData:
        """Design-independent data at ``n_positions`` equally spaced positions (cached: ``cache[("mesh", M)]``)."""
        return self.cache.get(("mesh", n_positions), lambda: self._build_mesh(n_positions))

    @property
    def elastic(self) -> bool:
        """True for ``face_coupling = "elastic"`` (the full-matrix mesh data of :meth:`elastic_mesh_data`)."""
        return self.settings.face_coupling == "elastic"

    def elastic_mesh_data(self, n_positions: int):
        """Mesh data with the full (slot × slice) spring matrix of the elastic face coupling at ``n_positions``
        (:func:`gearmod.compliance.face_coupling.elastic_mesh_data`; cached: ``cache[("elastic_mesh", M)]``)."""
        from .compliance import face_coupling

        return self.cache.get(("elastic_mesh", n_positions),
                              lambda: face_coupling.elastic_mesh_data(self, n_positions))

    def fe_mesh_data(self, n_positions: int, fe_settings=None):
        """MeshData with the coupled FE compliance at ``n_positions`` (gearmod.compliance.fe.fe_mesh_data)."""
        self._refuse_fe("fe")
        return _fe.fe_mesh_data(self, n_positions, fe_settings)

    def _refuse_fe(self, stiffness: str | None = None) -> None:
        """The pairs the FE tables cannot serve (``--stiffness``): helical for the 2-D ``fe`` tables (``fe3d``
        has helical tables, gearmod.compliance.fe3d_pair), a chamfered tip edge for both."""
        stiffness = self.settings.stiffness if stiffness is None else stiffness
        if self.helix[2] and stiffness != "fe3d":
            raise GearmodInputError("--stiffness", f"--stiffness {stiffness}: the 2-D FE tables are of a spur tooth "
                                                   "and do not serve a helical pair: use --stiffness fe3d (the 3-D "
                                                   "tables of a helical segment) or analytical")
        if "chamfer" in (self.pair.pinion.tip_edge, self.pair.gear.tip_edge):
            # the FE table cache key (compliance/fe.table_key) does not hold the chamfer's leg and angle yet
            raise GearmodInputError("--stiffness", "FE compliances of a chamfered tip edge are not supported yet: "
                                                   "use --stiffness analytical")

    @cached_property
    def helix(self) -> tuple[float, float, bool]:
        """(β_b [rad], hand sign h, phased): the base helix angle, the pinion's hand (+1 right / spur,
        −1 left) and whether the slices have their own mesh phase (helical, β_b > 0)."""
        beta_b = float(self.geo.base_helix_angle_rad)
        h = float(self.geo.hand_sign)
        return beta_b, h, beta_b > 0.0 and not self.settings.oracle

    def _slice_layout(self):
        """(zc (S,), face_pos (2, S), lead_gap (S,)): slice centres in the pair frame (origin the
        common-face centre), on each gear's own face, and the misalignment separation h f_ma z/b_c."""
        geo, S = self.geo, self.settings.n_slices
        bc = geo.contact_width_m
        Ls = bc / S
        zc = (np.arange(S) + 0.5) * Ls - bc / 2.0
        off = geo.face_centre_offsets_m
        fp = np.vstack([zc - float(off[0]), zc - float(off[1])])
        _, h, _ = self.helix
        fma = float(self.pair.misalignment_m)
        # + |f_ma|/2: the separation is counted from the first contact of the tilted faces (zero at the
        # leading face end), as the helix slope's |f_Hβ|/2 (docs/theory.md#helical-geometry); without it the
        # STE falls by ~f_ma/2 and k = W/STE is no mesh stiffness (negative beyond f_ma ≈ 2 STE)
        lead_gap = h * fma * zc / bc + abs(fma) / 2.0
        return zc, fp, lead_gap

    def _lead_frame(self) -> np.ndarray:
        """MeshData.lead_frame_m: (z_lo, z_hi, off1, off2, slope, intercept), the common face ±b_c/2, the gears'
        face centres in the pair frame and the misalignment line h f_ma / b_c, |f_ma|/2 of :meth:`_slice_layout`."""
        geo = self.geo
        bc = geo.contact_width_m
        off = geo.face_centre_offsets_m
        fma = float(self.pair.misalignment_m)
        return np.array([-bc / 2.0, bc / 2.0, float(off[0]), float(off[1]), self.helix[1] * fma / bc,
                         abs(fma) / 2.0])

    def _phase_slots(self, zc) -> int:
        """Slots added at each end of the window of a helical pair for its slices' phases h z_s tan β_b
        (0 for spur or one slice); ``zc`` the slice centres of :meth:`_slice_layout`."""
        beta_b, hand, phased = self.helix
        if not phased or self.settings.n_slices <= 1:
            return 0
        shift = hand * zc * math.tan(beta_b)  # roll distance of each slice's phase [m]
        return int(math.ceil(np.abs(shift).max() / self.geo.base_pitch_m))

    @property
    def n_slots(self) -> int:
        """The slots J of this model's mesh data, without building them (the window's slots plus
        :meth:`_phase_slots` at each end): memory checks before a dense (slot·slice)² matrix."""
        j_lo, j_hi, _, _ = self.window
        return j_hi - j_lo + 1 + 2 * self._phase_slots(self._slice_layout()[0])

    def _build_mesh(self, M: int) -> MeshData:
        """Mesh data at M positions (module docstring; helical: docs/theory.md#helical-contact).

        Helical pairs (β_b > 0): slice s at pair coordinate z_s is a transverse spur slice whose
        contact is shifted along the transverse path of contact by h z_s tan β_b (roll distance),
        so every array gets a slice axis (``phased``); its compliance and Hertz terms are the
        normal ones projected on the transverse line of action (:meth:`_project_helical`).
        """
        geo, st = self.geo, self.settings
        p, g = geo.pinion, geo.gear_
        pb, L = geo.base_pitch_m, geo.loa_length_m
        j_lo, j_hi, rmin, rmax = self.window
        beta_b, hand, phased = self.helix
        S = st.n_slices
        zc, face_pos, lead_gap = self._slice_layout()
        s = np.arange(M) * pb / M
        if phased:
            shift = hand * zc * math.tan(beta_b)  # roll distance of each slice's phase [m]
            extra = self._phase_slots(zc)
            j = np.arange(j_lo - extra, j_hi + extra + 1)
            J = j.shape[0]
            # (M, J, S) flattened to (M, J*S): every step below is elementwise
            rho1 = ((geo.rho_sap1 + s[:, None] + j[None, :] * pb)[:, :, None] + shift[None, None, :]).reshape(M, J * S)
        else:
            j = np.arange(j_lo, j_hi + 1)
            rho1 = geo.rho_sap1 + s[:, None] + j[None, :] * pb
        rho2 = L - rho1
        eps_t1, eps_t2 = p.tip_round["tangency_roll"], g.tip_round["tangency_roll"]
        roll1 = rho1 / p.rb
        roll2 = rho2 / g.rb
        kind = np.zeros(rho1.shape, dtype=np.int64)
        gap0 = np.zeros(rho1.shape)
        in_window = (rho1 >= rmin - 1e-12) & (rho1 <= rmax + 1e-12)
        if st.oracle:
            nominal = (rho1 >= geo.rho_sap1) & (rho1 <= geo.rho_tip1)
            gap0[~nominal] = BIG_GAP_M
            k_pair = st.oracle_stiffness_N_per_m
            lam0 = np.full(rho1.shape, 1.0 / k_pair)
            pfac = np.zeros(rho1.shape)
            return MeshData(s, np.ascontiguousarray(gap0), np.ascontiguousarray(roll1),
                            np.ascontiguousarray(roll2), np.ascontiguousarray(lam0), pfac,
                            kind, np.zeros(rho1.shape, dtype=bool), np.zeros(1), np.ones(1), 0.0, 0.0,
                            BIG_GAP_M)
        ga, r1t, gr, r2t = _corner_gaps(geo, rho1)
        appr = roll2 > eps_t2
        rec = roll1 > eps_t1
        kind[appr] = 1
        kind[rec] = 2
        gap0[appr] = ga[appr]
        gap0[rec] = gr[rec]
        roll1 = np.where(appr, r1t, np.where(rec, eps_t1, roll1))
        roll2 = np.where(rec, r2t, np.where(appr, eps_t2, roll2))
        t1, t2 = self.tooth_tables
        valid = in_window & (roll1 >= t1.roll_rad[0]) & (roll2 >= t2.roll_rad[0]) & (gap0 >= -1e-9)
        if not st.extended_contact:
            valid &= kind == 0
        gap0 = np.where(valid, np.maximum(gap0, 0.0), BIG_GAP_M)
        below_form = valid & ((roll1 < p.roll_form_rad) | (roll2 < g.roll_form_rad))
        r1c = np.clip(roll1, t1.roll_rad[0], t1.roll_rad[-1])
        r2c = np.clip(roll2, t2.roll_rad[0], t2.roll_rad[-1])
        S = st.n_slices
        Ls = geo.contact_width_m / S
        f1, f2 = self.axial_factors  # helical narrow faces (docs/theory.md#helical-narrow-faces-axial-deflection)
        q = f1 * t1.at(r1c) + f2 * t2.at(r2c)
        m1, m2 = p.gear.material, g.gear.material
        E1, n1, E2, n2 = m1.youngs_modulus_Pa, m1.poisson_ratio, m2.youngs_modulus_Pa, m2.poisson_ratio
        # Curvature radii: involute roll distances; the tip round radius at a corner. The
        # curvature jumps where the round meets the involute; a Hertz contact straddles
        # that point over its width, so 1/R is blended smoothly over ±a_ref (the Hertz
        # half-width of the full load on one pair at the pitch point) around it.
        a_ref = self._hertz_half_width()
        past1 = rho1 - p.rb * eps_t1  # roll distance past the pinion round tangency
        past2 = rho2 - g.rb * eps_t2
        w1 = _smoothstep((past1 + a_ref) / (2 * a_ref))
        w2 = _smoothstep((past2 + a_ref) / (2 * a_ref))
        inv1 = p.rb * np.maximum(np.minimum(r1c, eps_t1), 1e-6)
        inv2 = g.rb * np.maximum(np.minimum(r2c, eps_t2), 1e-6)
        R1 = 1.0 / ((1 - w1) / inv1 + w1 / p.tip_round["radius"])
        R2 = 1.0 / ((1 - w2) / inv2 + w2 / g.tip_round["radius"])
        if p.tip_round.get("kind") == "chamfer" or g.tip_round.get("kind") == "chamfer":
            from .tip_edge import chamfer_radii

            R1, R2 = chamfer_radii(geo, rho1, roll1, roll2, appr, rec, a_ref, R1, R2)
        Reff = R1 * R2 / (R1 + R2)
        cb = math.cos(beta_b) if phased else 1.0
        if phased:
            Reff = Reff / cb  # normal radii of curvature rho_n = rho_t / cos(beta_b)
        Lh = Ls / cb if phased else Ls  # contact-line length of one slice, dz / cos(beta_b)
        if st.hertz == "weber":
            h1 = t1.at(r1c, "half_thickness_m")
            h2 = t2.at(r2c, "half_thickness_m")
            A, kappa = weber_terms(h1, h2, Reff, E1, n1, E2, n2, Lh)
        else:
            A, kappa = hertz_constant_q(E1, n1, E2, n2) / Lh * np.ones_like(q), 0.0
        lam0 = q / Ls + A
        pfac = hertz_pressure_factor(Reff, E1, n1, E2, n2, Lh)
        if phased:
            # transverse projection (docs/theory.md#helical-contact): F_n = F_t / cos(beta_b),
            # delta_t = delta_n / cos(beta_b); Weber's law delta_n = F_n (lam0_n - kappa_n ln F_n) in F_t:
            # lam0_t = (lam0_n + kappa_n ln cos(beta_b)) / cos^2, kappa_t = kappa_n / cos^2,
            # pressure p = P sqrt(F_n) = (P / sqrt(cos(beta_b))) sqrt(F_t)
            lam0 = (lam0 + kappa * math.log(cb)) / cb**2
            kappa = kappa / cb**2
            pfac = pfac / math.sqrt(cb)
        cw = (windup_compliance(p, geo.contact_width_m, plane=st.plane, calibration=self.calibration)
              + windup_compliance(g, geo.contact_width_m, plane=st.plane, calibration=self.calibration)
              if st.body_coupling else 0.0)
        edge = u.um_to_m(st.window_gap_um) if st.extended_contact else BIG_GAP_M
        c = np.ascontiguousarray
        if phased:
            def c(a):  # (M, J*S) -> (M, J, S)
                return np.ascontiguousarray(np.asarray(a).reshape(M, J, S))
            below_form = c(below_form)
        symmetric = not phased and not np.any(lead_gap) and _mirror_symmetric(face_pos)
        return MeshData(s, c(gap0), c(roll1), c(roll2), c(lam0), c(pfac), c(kind), below_form,
                        np.ascontiguousarray(zc), _slice_weights(zc, geo.contact_width_m, symmetric),
                        float(kappa), float(cw), float(edge), phased=phased,
                        face_pos_m=np.ascontiguousarray(face_pos), lead_gap_m=np.ascontiguousarray(lead_gap),
                        hand_sign=hand, lead_frame_m=self._lead_frame())

    @cached_property
    def axial_factors(self) -> tuple[float, float]:
        """(1 + φ₁, 1 + φ₂): the factors on the pinion's and the gear's tooth compliance for narrow faces: with the
        analytical stiffness the loss of the plane-strain constraint across a narrow face, spur or helical
        (:func:`gearmod.compliance.face_coupling.narrow_face_factor`,
        docs/theory.md#narrow-faces-the-plane-strain-constraint; not for the 2-D FE tables of ``fe``, a plane-strain
        reference, nor the oracle; shipped for the elastic coupling only), plus for a helical pair the excess axial
        deflection of narrow helical teeth (:func:`~gearmod.compliance.face_coupling.axial_factor`,
        docs/theory.md#helical-narrow-faces-axial-deflection); 1.0 for a spur pair otherwise. ``--stiffness fe3d``
        removes the factored tooth term (the 3-D tables hold the tooth's 3-D response); ``--face-coupling elastic``
        couples it."""
        beta_b, _, phased = self.helix
        narrow = self.settings.stiffness == "analytical" and not self.settings.oracle
        if not phased and not narrow:
            return 1.0, 1.0
        from .compliance.face_coupling import axial_factor, narrow_face_factor

        coupling = self.settings.face_coupling
        return tuple(1.0 + (narrow_face_factor(g, g.gear.face_width_m, coupling=coupling) if narrow else 0.0)
                     + (axial_factor(g, beta_b, g.gear.face_width_m, coupling=coupling)
                        if phased else 0.0)
                     for g in (self.geo.pinion, self.geo.gear_))

    def _hertz_half_width(self) -> float:
        """Hertz half-width [m] of the nominal load W on one pair at the pitch point."""
        geo = self.geo
        m1, m2 = geo.pinion.gear.material, geo.gear_.gear.material
        Es = 1.0 / ((1 - m1.poisson_ratio**2) / m1.youngs_modulus_Pa + (1 - m2.poisson_ratio**2) / m2.youngs_modulus_Pa)
        rp1 = geo.rw1 * math.sin(geo.alpha_w)
        rp2 = geo.rw2 * math.sin(geo.alpha_w)
        R = rp1 * rp2 / (rp1 + rp2)
        return math.sqrt(4.0 * geo.normal_load_N * R / (math.pi * geo.contact_width_m * Es))

    # ---- design encoding
    def rows_of(self, mods: Modifications | None) -> tuple[np.ndarray, np.ndarray]:
        row, kinds = design_row(mods, self.geo)
        return row[None, :], kinds

    @property
    def face_widths_m(self) -> tuple[float, float]:
        """(pinion, gear) face widths [m]: the bound of each gear's end-relief lengths."""
        return (self.geo.pinion.gear.face_width_m, self.geo.gear_.gear.face_width_m)

    @property
    def kernel_args(self) -> np.ndarray:
        """(4,) the per-pair numbers of the kernel: pinion and gear tip roll angle [rad], face widths [m]."""
        geo = self.geo
        return np.array([geo.pinion.roll_tip_rad, geo.gear_.roll_tip_rad,
                         geo.pinion.gear.face_width_m, geo.gear_.gear.face_width_m])

    def kernel_inputs(self, torque_Nm: float | None = None, *, stiffness: str | None = None,
                      fe_settings=None) -> KernelInputs:
        """Everything the kernel needs besides the designs, at ``torque_Nm`` (default: the pair's).

        ``stiffness`` 'analytical' (springs solver) or 'fe' (coupled solver on the FE mesh data),
        default the settings'; ``fe_settings`` the FE mesh settings (default mesh).
        """
        st = self.settings
        stiffness = st.stiffness if stiffness is None else stiffness
        if stiffness not in STIFFNESS_MODELS:
            raise GearmodInputError("--stiffness", f"must be 'analytical', 'fe' or 'fe3d', got {stiffness!r}")
        W = self.load_N(torque_Nm)
        if stiffness == "fe3d":
            self._refuse_fe("fe3d")
            from .compliance import fe3d_pair

            def md(M):
                return fe3d_pair.fe3d_mesh_data(self, M)
        elif stiffness == "fe":
            self._refuse_fe("fe")
            def md(M):
                return _fe.fe_mesh_data(self, M, fe_settings)
        elif self.elastic:
            md = self.elastic_mesh_data
        else:
            md = self.mesh_data
        if st.samples is None:
            coarse, fine = md(CONVERGED_COARSE), md(CONVERGED_FINE)
        else:
            coarse = fine = md(st.samples)
        return KernelInputs(coarse, fine, self.kernel_args, W, n_harmonics(st.samples), st.samples is None,
                            "springs" if stiffness == "analytical" and not self.elastic else "coupled")

    def _kernel_inputs_cached(self, torque_Nm) -> KernelInputs:
        """:meth:`kernel_inputs` at ``torque_Nm`` for the settings' analytical stiffness, kept in
        :attr:`cache` (key ``("kernel_inputs", torque_Nm)``) while its mesh data are still the
        cache's entries (a replaced ``("mesh", M)`` entry rebuilds it)."""
        st = self.settings
        try:
            hash(torque_Nm)
        except TypeError:
            return self.kernel_inputs(torque_Nm)  # raises the input error
        if st.stiffness != "analytical" or self.elastic:
            return self.kernel_inputs(torque_Nm)
        mc, mf = (CONVERGED_COARSE, CONVERGED_FINE) if st.samples is None else (st.samples, st.samples)
        key = ("kernel_inputs", torque_Nm)
        inp = self.cache._data.get(key)
        if inp is None or inp.coarse is not self.cache._data.get(("mesh", mc)) \
                or inp.fine is not self.cache._data.get(("mesh", mf)):
            inp = self.kernel_inputs(torque_Nm)
            self.cache[key] = inp
        return inp

    # ---- evaluation
    def evaluate_rows(self, rows, kinds=None, torque_Nm: float | None = None, *, backend: str = "cython",
                      harmonics: bool = True, ste_samples: bool = False, threads: int | None = None) -> BatchResult:
        """Objectives of a batch of designs: a BatchResult.

        ``rows`` a :class:`~gearmod.design_batch.DesignBatch` (then no ``kinds``), or rows (n, 12)
        SI in its layout with ``kinds`` (4,). ``harmonics`` False skips the STE and stiffness
        harmonics (their fields are None); ``ste_samples`` True adds ``ste_samples_m`` (n, M),
        the STE at the M coarse positions. ``threads`` OpenMP threads of the compiled kernel
        (default None: :func:`gearmod.engine.auto_threads` chooses; results do not depend on it).
        """
        batch = as_batch(rows, kinds)
        _validate_rows(batch.rows, self.face_widths_m)
        return self._run(batch.rows, batch.kinds, torque_Nm, backend, harmonics, ste_samples, threads)

    def _evaluate_inside(self, rows: np.ndarray, kinds: np.ndarray, torque_Nm: float | None = None, *,
                         backend: str = "cython", harmonics: bool = True, ste_samples: bool = False,
                         threads: int | None = None, lead_row: np.ndarray | None = None) -> BatchResult:
        """:meth:`evaluate_rows` for rows a caller built and checked itself (the problems' path,
        :meth:`gearmod.problems.problems.GearDesignProblem.metrics`): ``rows`` C-contiguous float64
        (n, ROW_LENGTH) of which none is outside :func:`rows_outside_domain` without face widths,
        ``kinds`` (N_KINDS,) int64 in {1, 2} (as :func:`gearmod.engine.as_batch` returns them). Only
        the end-relief lengths are checked here (against the face widths; the error of
        :meth:`evaluate_rows` if one is beyond). ``lead_row`` (ROW_LENGTH,): a row whose lead columns
        every row of ``rows`` has bit for bit (a design space that never decodes lead variables,
        ``DesignSpace.fixed_lead_row``); the lengths and the lead symmetry are then those of this one
        row (kept per row object). Same results as :meth:`evaluate_rows`."""
        if lead_row is not None:
            got = self.__dict__.get("_lead_row_cache")
            if got is None or got[0] is not lead_row:
                one = lead_row[None, :]
                ok = bool((one[:, _LEN_I] + one[:, _LEN_II] <= self._face_bounds_m).all())
                got = (lead_row, ok, rows_lead_symmetric(one))
                self._lead_row_cache = got
            if got[1]:
                return self._run(rows, kinds, torque_Nm, backend, harmonics, ste_samples, threads, got[2])
        v = rows.reshape(rows.shape[0], 2, N_GEAR_FIELDS)  # (n, 2 gears, fields): a view
        if not (v[:, :, _F_LEN_I] + v[:, :, _F_LEN_II] <= self._face_bounds_m).all():
            _validate_rows(rows, self.face_widths_m)  # raises the error naming the design and field
        return self._run(rows, kinds, torque_Nm, backend, harmonics, ste_samples, threads)

    @cached_property
    def _face_bounds_m(self) -> np.ndarray:
        """(2,) the face widths with the tolerance of :func:`rows_outside_domain` [m]."""
        return np.asarray(self.face_widths_m, dtype=float) * (1.0 + 1e-12)

    def _run(self, rows, kinds, torque_Nm, backend, harmonics, ste_samples, threads,
             symmetric: bool | None = None) -> BatchResult:
        """The kernel call on valid rows and kinds: the kernel inputs of :meth:`_prepared_inputs`, the
        threads of :func:`gearmod.engine.auto_threads`."""
        inputs, impl, kw = self._prepared_inputs(rows, kinds, torque_Nm, backend, threads, symmetric)
        out = impl.evaluate_batch(inputs.coarse, inputs.fine, rows, kinds, inputs.kargs, inputs.W,
                                  inputs.n_harmonics, inputs.converged, solver=inputs.solver,
                                  harmonics=harmonics, ste_samples=ste_samples, **kw)
        return BatchResult(W=inputs.W, n_harmonics=inputs.n_harmonics, evaluation=self.settings.evaluation, **out)

    def inputs_for_batch(self, rows, kinds, torque_Nm: float | None = None) -> KernelInputs:
        """The kernel inputs the evaluation of design ``rows`` (valid rows and kinds, the model's layout) uses at
        ``torque_Nm``: :meth:`inputs_for_rows` of :meth:`kernel_inputs`, except that a full-matrix model in
        converged mode gets its fine spring matrices built where these designs' golden search can go
        (:meth:`_fill_partial`; the rest of the fine grid left unbuilt). For callers that run the kernel on the
        designs themselves (gearmod.pressures)."""
        return self._prepared_inputs(rows, kinds, torque_Nm, "cython", None, None)[0]

    def _prepared_inputs(self, rows, kinds, torque_Nm, backend, threads, symmetric):
        """(inputs, kernel implementation, its keyword arguments) for ``rows``: the kernel inputs of (torque, lead
        symmetry) from :meth:`_inputs_and_work` (``symmetric`` None: :func:`rows_lead_symmetric` of ``rows``), or,
        for a full-matrix model in converged mode, the partial fine data filled for ``rows``
        (:meth:`_partial_fine`); the threads of :func:`gearmod.engine.auto_threads` when ``threads`` is None."""
        if symmetric is None:
            symmetric = rows_lead_symmetric(rows)
        partial = self._partial_fine()
        if partial is None:
            inputs, work = self._inputs_and_work(torque_Nm, symmetric)
        else:  # a full-matrix model, converged: its fine spring matrices only where the golden search can go
            inputs = self._partial_inputs(partial, torque_Nm)
            work = _engine.design_work(inputs)
        impl = _engine.kernel(backend)
        if backend == "cython":
            if threads is None:  # auto_threads without its per-call work sum when the batch is small
                n = rows.shape[0]
                threads = 1 if n * work < _engine.AUTO_THREADS_MIN_WORK else _engine.auto_threads(n, inputs)
            kw = {"threads": threads}
        else:
            kw = {}
        if partial is not None:
            self._fill_partial(partial, impl, inputs, rows, kinds, kw)
        return inputs, impl, kw

    def _partial_fine(self):
        """The :class:`gearmod.engine.PartialFullMatrix` of the fine grid when the evaluation is converged and the
        model's mesh data carry a full spring matrix (``stiffness`` 'fe3d', ``face_coupling`` 'elastic') and
        :data:`gearmod.engine.PARTIAL_FINE` is on; else None (the fine data built whole, as before). Cached."""
        st = self.settings
        full_matrix = st.stiffness == "fe3d" or (st.stiffness == "analytical" and self.elastic)
        if not _engine.PARTIAL_FINE or st.samples is not None or not full_matrix:
            return None
        if st.stiffness == "fe3d":
            self._refuse_fe("fe3d")
            from .compliance import fe3d_pair

            return fe3d_pair.fe3d_partial_mesh_data(self, CONVERGED_FINE)
        from .compliance import face_coupling

        return self.cache.get(("elastic_mesh_partial", CONVERGED_FINE),
                              lambda: face_coupling.elastic_partial_mesh_data(self, CONVERGED_FINE))

    def _partial_inputs(self, partial, torque_Nm) -> KernelInputs:
        """The converged kernel inputs with ``partial``'s mesh data as the fine grid (filled by
        :meth:`_fill_partial` before the kernel call) and the coarse grid whole."""
        st = self.settings
        if st.stiffness == "fe3d":
            from .compliance import fe3d_pair

            coarse = fe3d_pair.fe3d_mesh_data(self, CONVERGED_COARSE)
        else:
            coarse = self.elastic_mesh_data(CONVERGED_COARSE)
        return KernelInputs(coarse, partial.mesh, self.kernel_args, self.load_N(torque_Nm), n_harmonics(None), True,
                            "coupled")

    def _fill_partial(self, partial, impl, inputs: KernelInputs, rows, kinds, kw) -> None:
        """Build ``partial``'s spring matrices where the converged evaluation of ``rows`` can look: at every fine
        position when the batch's brackets would cover most of them anyway (2·NTOP brackets of 2·stride + 1
        positions per design, at least half the grid), else at the brackets of the designs' coarse extrema
        (:func:`gearmod.engine.golden_positions`) from one coarse pass of the kernel (the pass the converged call
        repeats, the same values). Once half the grid is built the rest is too, so repeated calls stop paying
        the extra coarse pass. Nothing to do once every position is built."""
        from ._lsa_twin import NTOP

        if partial.complete:
            return
        Mf, Mc = inputs.fine.n_positions, inputs.coarse.n_positions
        stride = Mf // Mc
        if 2 * NTOP * (2 * stride + 1) * rows.shape[0] >= Mf // 2 or partial.filled.mean() >= 0.5:
            partial.ensure(None)
            return
        r = impl.evaluate_batch(inputs.coarse, inputs.coarse, rows, kinds, inputs.kargs, inputs.W, inputs.n_harmonics,
                                False, solver=inputs.solver, harmonics=False, ste_samples=True, **kw)
        partial.ensure(_engine.golden_positions(r["ste_samples_m"], Mf))

    def _inputs_and_work(self, torque_Nm, symmetric: bool) -> tuple[KernelInputs, int]:
        """(:meth:`inputs_for_rows` of :meth:`_kernel_inputs_cached` at ``torque_Nm`` for rows whose lead
        symmetry is ``symmetric``, :func:`gearmod.engine.design_work` of them), kept in :attr:`cache`
        (key ``("run_inputs", torque_Nm, symmetric)``) while the kernel inputs entry it came from
        is still the cache's (analytical stiffness; the FE inputs are rebuilt per call as before)."""
        data = self.cache._data
        try:
            key = ("run_inputs", torque_Nm, symmetric)
            got = data.get(key)
        except TypeError:  # an unhashable torque: the kernel-input path raises its input error
            got = key = None
        if got is not None and got[0] is data.get(got[1]) and got[2] is data.get(got[3]) \
                and got[4] is data.get(got[5]):
            return got[6], got[7]
        base = self._kernel_inputs_cached(torque_Nm)
        inputs = base if symmetric else dataclasses.replace(base, coarse=self.unmirrored(base.coarse),
                                                               fine=self.unmirrored(base.fine))
        work = _engine.design_work(inputs)
        kkey = ("kernel_inputs", torque_Nm)
        if key is not None and self.settings.stiffness == "analytical" and not self.elastic \
                and data.get(kkey) is base:
            mc, mf = (("mesh", CONVERGED_COARSE), ("mesh", CONVERGED_FINE)) if self.settings.samples is None \
                else (("mesh", self.settings.samples),) * 2
            data[key] = (base, kkey, base.coarse, mc, base.fine, mf, inputs, work)
        return inputs, work

    def inputs_for_rows(self, inputs: KernelInputs, rows) -> KernelInputs:
        """``inputs`` as they must be for design ``rows``: the unmirrored mesh data (every slice
        solved) when the rows' lead modifications are not even in z (:func:`rows_lead_symmetric`)."""
        if rows_lead_symmetric(rows):
            return inputs
        return dataclasses.replace(inputs, coarse=self.unmirrored(inputs.coarse), fine=self.unmirrored(inputs.fine))

    def unmirrored(self, mesh: MeshData) -> MeshData:
        """``mesh`` with every slice solved (weight 1): for designs whose lead modifications are
        not even in z (see :func:`rows_lead_symmetric`). Cached per mesh data object."""
        if not (np.asarray(mesh.slice_weight) == 0.0).any():
            return mesh
        key = ("unmirrored", id(mesh))
        hit = self.cache._data.get(key)
        if hit is None or hit[0] is not mesh:
            hit = (mesh, dataclasses.replace(mesh, slice_weight=np.ones(mesh.slice_weight.shape[0])))
            self.cache[key] = hit
        return hit[1]

    def load_N(self, torque_Nm: float | None = None) -> float:
        """Normal load W [N] along the line of action for a pinion torque [N m] (default: the pair's)."""
        t = self.pair.torque_Nm if torque_Nm is None else torque_Nm
        if not _is_real(t) or not math.isfinite(t) or t <= 0:
            raise GearmodInputError("--torque", f"must be a finite number > 0, got {t!r}")
        W = float(t) / self.geo.pinion.rb
        if W > self.max_load_N:
            raise GearmodInputError("--torque", f"{float(t):.4g} N m is beyond the range of the contact model "
                                                f"(Weber's Hertz approach stays physical up to "
                                                f"{self.max_load_N * self.geo.pinion.rb:.4g} N m)")
        return W

    @cached_property
    def max_load_N(self) -> float:
        """Largest normal load [N] for which every spring's Weber compliance stays positive.

        λ_t = λ0 − κ(ln F + 1) > 0 ⇔ F < exp(λ0/κ − 1) per slice; the whole load W on one slice
        is the worst case. (Orders of magnitude above any gear load: a guard against nonsense.)
        """
        mesh = self.mesh_data(self.settings.samples or CONVERGED_COARSE)
        if mesh.kappa == 0.0:
            return math.inf
        lam = mesh.lam0[mesh.gap0 < 0.5 * BIG_GAP_M]
        x = float(lam.min()) / mesh.kappa - 1.0
        # beyond exp's range (a gear of thousands of teeth): no load limit in float64, the limit inf,
        # without numpy's overflow warning
        return math.exp(x) if x < 709.0 else math.inf

    def analyze(self, mods: Modifications | None = None, torque_Nm: float | None = None,
                *, backend: str = "cython", n_positions: int | None = None) -> Analysis:
        """Full per-position output of one design (STE, k, loads, pressure) and objectives.

        Positions: the method's M samples when ``settings.samples`` is set, else a uniform
        grid of ``n_positions`` (default 256) for display, and the converged objectives.
        """
        rows, kinds = self.rows_of(mods)
        W = self.load_N(torque_Nm)
        M = self.settings.samples if self.settings.samples is not None else (n_positions or 256)
        if self.settings.stiffness == "fe3d":
            from .compliance import fe3d_pair

            self._refuse_fe()
            mesh = fe3d_pair.fe3d_mesh_data(self, M)
        elif self.elastic:
            mesh = self.elastic_mesh_data(M)
        else:
            mesh = self.fe_mesh_data(M) if self.settings.stiffness == "fe" else self.mesh_data(M)
        if not rows_lead_symmetric(rows):
            mesh = self.unmirrored(mesh)
        det = run_positions(mesh, rows[0], kinds, self.kernel_args, W, backend=backend)
        batch = self.evaluate_rows(rows, kinds, torque_Nm, backend=backend)
        return Analysis(self, mods, W, mesh, det, batch)


@dataclass
class BatchResult:
    """Objectives of n designs (SI). ``status`` 0 = ok, else bit flags (STATUS_MESSAGES).

    ``ste_harmonics_m``/``k_harmonics_N_per_m`` (n, n_harmonics) are None when evaluated with
    ``harmonics=False``; ``ste_samples_m`` (n, M) is set only with ``ste_samples=True``.
    """

    W: float
    n_harmonics: int
    evaluation: str
    ppte_m: np.ndarray
    ste_max_m: np.ndarray
    ste_min_m: np.ndarray
    ste_mean_m: np.ndarray
    ste_harmonics_m: np.ndarray
    k_mean_N_per_m: np.ndarray
    k_harmonics_N_per_m: np.ndarray
    max_pressure_Pa: np.ndarray
    extended_load_fraction: np.ndarray
    status: np.ndarray
    messages: dict = field(default_factory=lambda: dict(STATUS_MESSAGES))
    ste_samples_m: np.ndarray | None = None  # (n, M) STE at the coarse positions, on request

    @property
    def harmonic_objective_m(self) -> np.ndarray:
        """Mean amplitude of STE harmonics 1..7 [m] (docs/theory.md#objectives)."""
        return _computed(self.ste_harmonics_m, "ste_harmonics_m").mean(axis=1)

    @property
    def k_harmonic_objective_N_per_m(self) -> np.ndarray:
        return _computed(self.k_harmonics_N_per_m, "k_harmonics_N_per_m").mean(axis=1)


def _computed(a, name):
    if a is None:
        raise ValueError(f"{name} was not computed: evaluate_rows(..., harmonics=True)")
    return a


@dataclass
class Analysis:
    """One design analysed at every position of a grid, plus its objectives."""

    model: ContactModel
    mods: Modifications | None
    W: float
    mesh: MeshData
    detail: dict
    batch: BatchResult

    @property
    def ste_m(self) -> np.ndarray:
        return self.detail["ste_m"]

    @property
    def k_N_per_m(self) -> np.ndarray:
        return self.W / self.detail["ste_m"]

    @property
    def loads_N(self) -> np.ndarray:
        return self.detail["loads_N"]
