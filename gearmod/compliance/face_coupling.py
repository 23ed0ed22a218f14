"""Elastic coupling of a tooth along its face for the fast model (issue 17, item 4): the influence
function and the slice coupling matrix (docs/theory.md#elastic-coupling-along-the-face).

Used by the contact model with ``ContactSettings.face_coupling = "elastic"`` (``--face-coupling
elastic``, opt-in: the population validation of issue 17 item 6 is not done, so "independent" stays
the default): :func:`elastic_mesh_data` builds the full (slot × slice) spring matrix from the
analytical per-width compliances and :func:`coupling_matrix`, solved by the compiled kernel's
full-matrix solver (SOLVER_FULL, cython_ext/_full_solver.pxi; its NumPy twin
``gearmod._lsa_twin._solve_full_one`` is the test oracle), as ``--stiffness fe3d``.

Model. The deflection of the tooth, measured where the kernel's FE tables measure it (the
normal displacement at the reference depth d, the tooth half-thickness, below the contact line),
under a load q(z') [N/m] along the face is

    u(z) = c(ε) ∫ k(z − z') q(z') dz',   ∫ k(s) ds = 1,

with c(ε) [m²/N] the plane-strain (per unit face width) compliance the fast model already has,
so a uniform load over a wide face gives u = c q. The kernel is fitted to the 3-D FE reference
(:mod:`gearmod.compliance.fe3d`, ``studies/fe3d_face_coupling.py``) in the documented form

    k(s) = (1 − β) e^{−|s|/λ₁}/(2 λ₁) + β (1 + |s|/λ₂) e^{−|s|/λ₂}/(4 λ₂),   λᵢ = ℓᵢ m,

each part normalised to ∫ = 1: an exponential (cusped at s = 0) and a Matérn-3/2 shape (smooth
at s = 0, as the depth response under a load is). An assumed form, not taken from a source:
chosen because it fits the 3-D response (rms 1–2 % of the peak, the data's ``residuals``) where a
single exponential leaves 2–4 %, a single Matérn 2–3.5 % and Hetényi's beam on an elastic
foundation (e^{−|s|/λ}(cos + sin), Hetényi 1946) 5–7 %. The fit is not unique (the two parts
trade off); the parameters β, ℓ₁, ℓ₂ depend on the profile position (the fraction
f = (ε − ε_lo)/(ε_hi − ε_lo) of the roll grid, root 0 → tip 1); between fitted positions the
kernels (not the parameters) are blended linearly in f.

Face ends. The end faces are traction-free; the kernel is reflected at z = 0 and z = b (images
z' → −z', 2b − z', … ), so a uniform load gives a uniform deflection u = c q up to the ends. The
3-D end / mid-face ratio under a uniform load (0.96–1.03, docs/theory.md) is the error of this
assumption.

Slices. For slices [z_i, z_{i+1}] of widths L_i carrying forces F_j = q_j L_j (uniform on each
slice) the slice-averaged deflection is u_i = c Σ_j A_ij F_j with

    A_ij = 1/(L_i L_j) ∫_i ∫_j k_b(z, z') dz' dz   [1/m],

symmetric, positive definite; uncoupled slices are A = diag(1/L_i) (the present fast model:
slice compliance c/L_i). The double integrals are closed-form (:func:`_box2`).

Helical pairs: a contact line ends inside the face where it leaves the path of contact; each slot's tooth block
is (1 − r) the kernel over the whole face + r the kernel over the slot's slices on the path of contact, reflected
at that part's ends (:func:`helical_line_blocks`, :func:`line_end_reflection`; r fitted on Study 14's helical fit
half, ``helical_line_ends`` in the data; docs/theory.md#in-the-contact-model). Spur pairs do not use it. Two slices
of a helical contact line at different profile positions couple along the tooth's normal sections: the kernel's
direct term at z_s − z_t − (c_s − c_t) (:func:`skew_offsets_m`, :func:`skew_correction`; ``helical_section_skew``).

Data: ``gearmod/compliance/data/face_coupling.json`` (schema ``gearmod-face-coupling``), with the
fit's provenance, residuals and its range (gear, b/m, profile positions); :func:`params` flags
use outside the range via ``in_range``.

The ``*_OVERRIDE`` module variables are switches of studies and tests inside one process: worker processes
(a multiprocessing Pool, Dask workers) import this module afresh and use the shipped data.
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path

import numpy as np

from .. import limits
from ..errors import GearmodInputError

DATA_FILE = Path(__file__).with_name("data") / "face_coupling.json"
SCHEMA = "gearmod-face-coupling"
SCHEMA_VERSION = 1


@functools.lru_cache(maxsize=1)
def data() -> dict:
    """The shipped fit (``data/face_coupling.json``), read once."""
    d = json.loads(DATA_FILE.read_text())
    if d.get("schema") != SCHEMA or d.get("schema_version") != SCHEMA_VERSION:
        raise RuntimeError(f"{DATA_FILE.name}: expected schema {SCHEMA} v{SCHEMA_VERSION}")
    return d


def params(profile_fraction: float, *, fit: dict | None = None) -> dict:
    """The fitted positions bracketing a profile position (fraction of the roll grid, 0 root … 1
    tip): ``lo``/``hi`` parameter dicts (β, ℓ₁, ℓ₂) and the blend weight ``t`` of ``hi``
    (constant beyond the fitted positions); ``in_range`` False outside them."""
    f = float(profile_fraction)
    if not math.isfinite(f):
        raise GearmodInputError("profile_fraction", f"must be a finite number, got {profile_fraction!r}")
    fit = fit or data()["fit"]
    x = np.asarray(fit["profile_fraction"], dtype=float)
    i = int(np.clip(np.searchsorted(x, f) - 1, 0, len(x) - 2))
    t = float(np.clip((f - x[i]) / (x[i + 1] - x[i]), 0.0, 1.0))

    def at(j):
        return {k: float(fit[k][j]) for k in ("beta", "l1_over_m", "l2_over_m")}

    return {"lo": at(i), "hi": at(i + 1), "t": t, "in_range": bool(x[0] - 1e-9 <= f <= x[-1] + 1e-9)}


def kernel(s_over_m, beta: float, l1: float, l2: float) -> np.ndarray:
    """k(s)·m (dimensionless) at s/m: the normalised influence function of an infinite face."""
    s = np.abs(np.asarray(s_over_m, dtype=float))
    return (1 - beta) / (2 * l1) * np.exp(-s / l1) + beta / (4 * l2) * (1 + s / l2) * np.exp(-s / l2)


def _parts(beta: float, l1: float, l2: float, m: float):
    """(weight, shape, λ [m]) of the kernel's two parts."""
    return ((1.0 - beta, "exp", l1 * m), (beta, "matern", l2 * m))


def _g(x: np.ndarray, lam: float, shape: str = "exp") -> np.ndarray:
    """First antiderivative ∫_0^x k_part(s) ds (odd): exp sign(x)(1 − e^{−|x|/λ})/2; Matérn
    sign(x)(2 − (2 + |x|/λ) e^{−|x|/λ})/4."""
    a = np.abs(x)
    e = np.exp(-a / lam)
    if shape == "exp":
        return 0.5 * np.sign(x) * (1.0 - e)
    return 0.25 * np.sign(x) * (2.0 - (2.0 + a / lam) * e)


def _h(x: np.ndarray, lam: float, shape: str = "exp") -> np.ndarray:
    """Second antiderivative (even, H(0) = 0): exp (|x| − λ + λ e^{−|x|/λ})/2; Matérn
    (2|x| − 3λ + (3λ + |x|) e^{−|x|/λ})/4."""
    a = np.abs(x)
    e = np.exp(-a / lam)
    if shape == "exp":
        return 0.5 * (a - lam + lam * e)
    return 0.25 * (2.0 * a - 3.0 * lam + (3.0 * lam + a) * e)


def _box2(a1, a2, b1, b2, lam: float, shape: str = "exp") -> np.ndarray:
    """∫_{a1}^{a2} ∫_{b1}^{b2} k_part(z − z') dz' dz (closed form, broadcasting)."""
    return (_h(a2 - b1, lam, shape) - _h(a2 - b2, lam, shape) - _h(a1 - b1, lam, shape)
            + _h(a1 - b2, lam, shape))


def _n_images(b: float, lam: float) -> int:
    return int(math.ceil(12.0 * lam / b)) + 1  # images beyond 12 λ weigh < 13 e^-12


def coupling_matrix(z_edges_m, module_m: float, profile_fraction: float = 0.5, *, fit: dict | None = None,
                    beta: float | None = None, l1_over_m: float | None = None,
                    l2_over_m: float | None = None, ends: tuple[float, float] = (1.0, 1.0)) -> np.ndarray:
    """(S, S) slice coupling matrix A [1/m] (module docstring) for slice edges ``z_edges_m``
    (S + 1 increasing values, the face from z_edges[0] to z_edges[-1]) of a tooth of module
    ``module_m`` at a profile position; from the shipped fit (the matrices of the two bracketing
    fitted positions blended linearly: the fit is not unique, so parameters are not interpolated)
    unless all three parameters are given. u_i = c Σ_j A_ij F_j; A = diag(1/L_i) would be
    uncoupled slices.

    ``ends`` (ρ₀, ρ₁): the weights of the kernel's first images at the face ends z_edges[0] and z_edges[-1] (1, 1:
    the free end faces of the module docstring; a helical tooth's acute and obtuse ends, :func:`face_end_weights`):
    the free ends' images plus (ρ − 1) times the first image at that end (of a load at z' on a face 0 … b: −z' at
    the first end, 2b − z' at the other), so A stays symmetric and, unlike weights on every image, bounded for any
    face width. A uniform load on a wide face then deflects it by c q (1 + (ρ − 1) G(d)) at the distance d from an
    end, G(d) = ∫_d^∞ k the kernel's tail (G(0) = 1/2): an end with ρ > 1 is softer, ρ < 1 stiffer."""
    r0, r1 = (float(v) for v in ends)
    if not (0.0 <= r0 <= 3.0 and 0.0 <= r1 <= 3.0):
        raise GearmodInputError("face_coupling", f"end weights must lie in 0 .. 3, got {ends!r}")
    z = np.asarray(z_edges_m, dtype=float)
    if z.ndim != 1 or z.size < 2 or not np.all(np.isfinite(z)) or not np.all(np.diff(z) > 0):
        raise GearmodInputError("z_edges_m", "slice edges must be at least two finite, increasing values")
    if not (math.isfinite(module_m) and module_m > 0):
        raise GearmodInputError("module_m", f"must be > 0, got {module_m!r}")
    if None in (beta, l1_over_m, l2_over_m):
        if not (beta is None and l1_over_m is None and l2_over_m is None):
            raise GearmodInputError("face_coupling", "give all of beta, l1_over_m, l2_over_m or none")
        p = params(profile_fraction, fit=fit)  # blend of the bracketing fits' matrices (kernels)
        return ((1.0 - p["t"]) * coupling_matrix(z, module_m, **p["lo"], ends=(r0, r1))
                + p["t"] * coupling_matrix(z, module_m, **p["hi"], ends=(r0, r1)))
    beta, l1, l2 = float(beta), float(l1_over_m), float(l2_over_m)
    if not (0.0 <= beta <= 1.0 and l1 > 0 and l2 > 0):
        raise GearmodInputError("face_coupling", f"need 0 ≤ β ≤ 1 and ℓ₁, ℓ₂ > 0, got {beta}, {l1}, {l2}")
    z0, b = z[0], z[-1] - z[0]
    x = z - z0
    a1, a2 = x[:-1, None], x[1:, None]
    L = np.diff(x)
    A = np.zeros((L.size, L.size))
    for w, shape, lam in _parts(beta, l1, l2, module_m):
        if w == 0.0:
            continue
        n = _n_images(b, lam)
        for k in range(-n, n + 1):  # images of the load slices under the reflections at 0 and b
            for sgn in (1.0, -1.0):
                lo, hi = (x[:-1] + 2 * k * b, x[1:] + 2 * k * b) if sgn > 0 else (2 * k * b - x[1:], 2 * k * b - x[:-1])
                A += w * _box2(a1, a2, lo[None, :], hi[None, :], lam, shape)
        for rho, (lo, hi) in ((r0, (-x[1:], -x[:-1])), (r1, (2 * b - x[1:], 2 * b - x[:-1]))):
            if rho != 1.0:  # the excess (or deficit) of the first image at that end
                A += (rho - 1.0) * w * _box2(a1, a2, lo[None, :], hi[None, :], lam, shape)
    return A / (L[:, None] * L[None, :])


def line_response(z_m, load_lo_m: float, load_hi_m: float, face_width_m: float, module_m: float, beta: float,
                  l1_over_m: float, l2_over_m: float) -> np.ndarray:
    """u(z)/(c F) [1/m] at points z of a face [0, b] under a force F spread uniformly over
    [load_lo, load_hi] (the reflected kernel, module docstring): what the fit compares with the
    3-D FE's depth response."""
    z = np.asarray(z_m, dtype=float)
    b, w = float(face_width_m), float(load_hi_m - load_lo_m)
    out = np.zeros_like(z)
    for wt, shape, lam in _parts(beta, l1_over_m, l2_over_m, module_m):
        n = _n_images(b, lam)
        for k in range(-n, n + 1):
            shift = 2 * k * b
            for lo, hi in ((load_lo_m + shift, load_hi_m + shift), (shift - load_hi_m, shift - load_lo_m)):
                # ∫_lo^hi e^{−|z−z'|/λ}/(2λ) dz' = first antiderivative differences
                out += wt * (_g(z - lo, lam, shape) - _g(z - hi, lam, shape))
    return out / w


# --------------------------------------------------------------------------- the contact model's use ("elastic")
def profile_fraction(g, roll_rad) -> np.ndarray:
    """The fit's profile coordinate f = (ε − ε_lo)/(ε_hi − ε_lo) of roll angles ``roll_rad`` on gear ``g``:
    ε_lo, ε_hi the ends of the 3-D tables' roll grid (:func:`gearmod.compliance.fe.roll_grid`, root 0 … tip 1),
    the grid the fit's positions are fractions of (``studies/fe3d_face_coupling.py``)."""
    from .fe import roll_grid

    lo, hi = roll_grid(g, 2)
    return (np.asarray(roll_rad, dtype=float) - lo) / (hi - lo)


#: True/False: the kernel's lengths along the face of a helical gear with/without the helix (:func:`kernel_module_m`)
#: in use when not None (studies: the before/after); the shipped choice is
#: ``data()["helical_kernel_length"]["enabled"]``
KERNEL_LENGTH_OVERRIDE: bool | None = None


def helix_kernel_length_enabled() -> bool:
    """True when :func:`kernel_module_m` takes the helix into account: :data:`KERNEL_LENGTH_OVERRIDE` when set, else the
    shipped block ``helical_kernel_length``'s ``enabled`` (False when the block is absent)."""
    if KERNEL_LENGTH_OVERRIDE is not None:
        return bool(KERNEL_LENGTH_OVERRIDE)
    return bool((data().get("helical_kernel_length") or {}).get("enabled", False))


def kernel_module_m(g) -> float:
    """The length unit [m] of gear ``g``'s kernel along the face (axial) coordinate z: the kernel's lengths are
    λᵢ = ℓᵢ × this. Spur: the module. Helical (:func:`helix_kernel_length_enabled`): m_n cos β, β the reference helix
    angle (docs/theory.md#elastic-coupling-along-the-face, *Helical teeth: the kernel along the tooth*).

    Why: the kernel is the spur fit, a function of the distance along a straight tooth in units of its module. A
    helical tooth is that tooth in its normal section (module m_n) swept along its helix, so two points of one
    profile position a face distance Δz apart are Δz / cos β apart along the tooth, and the kernel's decay lengths,
    ℓᵢ m_n along the tooth, are ℓᵢ m_n cos β in z. The normal-section tooth compliance takes the same 1/cos β for the
    tooth line's length per face width (:func:`section_tooth_compliance`). No parameter is fitted; the radius at
    which to take the helix angle (reference β, not β_b or the local β_r) is an assumption: at β = 30° cos β is
    0.866, cos β_b 0.883. Effect on Study 14 (docs/REPRODUCTION.md Study 14, *The kernel along the helical tooth*):
    the β = 30° gears' elastic k0 falls by 0.5–1.1 points with C and r not refitted."""
    m = float(g.normal_module_m)
    b = float(getattr(g, "helix_angle_rad", 0.0) or 0.0)
    return m * math.cos(b) if b and helix_kernel_length_enabled() else m


#: (a, o) of :func:`face_end_weights` in use when not None (studies: before/after and the fit; (0, 0): free ends as
#: spur); the shipped values are ``data()["helical_face_ends"]["values"]``
FACE_ENDS_OVERRIDE: tuple[float, float] | None = None


def face_end_coefficients() -> tuple[float, float]:
    """(a, o) of :func:`face_end_weights`: :data:`FACE_ENDS_OVERRIDE` when set, else the shipped fit (``face_coupling.
    json`` ``helical_face_ends``) when its ``enabled`` is true, else (0, 0), free ends. Shipped: fitted, not enabled
    (the block's ``why_not_enabled``; docs/REPRODUCTION.md Study 14, *Acute and obtuse face ends*); a study switches
    it on with ``FACE_ENDS_OVERRIDE = fitted_face_end_coefficients()``."""
    if FACE_ENDS_OVERRIDE is not None:
        a, o = FACE_ENDS_OVERRIDE
    elif (data().get("helical_face_ends") or {}).get("enabled", False):
        a, o = fitted_face_end_coefficients()
    else:
        a, o = 0.0, 0.0
    a, o = float(a), float(o)
    if not (math.isfinite(a) and math.isfinite(o) and a >= 0.0 and o >= 0.0):
        raise GearmodInputError("face_coupling", f"the face-end coefficients must be finite and ≥ 0, got {(a, o)!r}")
    return a, o


def fitted_face_end_coefficients() -> tuple[float, float]:
    """(a, o) of the shipped block ``helical_face_ends`` whether enabled or not ((0, 0) when absent)."""
    v = (data().get("helical_face_ends") or {}).get("values") or {}
    return float(v.get("acute", 0.0)), float(v.get("obtuse", 0.0))


def face_end_weights(g, hand_sign: int, which: int) -> tuple[float, float]:
    """(ρ₀, ρ₁): the image weights of :func:`coupling_matrix` at gear ``g``'s face ends z = −b/2 and +b/2 (its own face
    coordinate, the pair's direction), ``which`` 0 the pinion, 1 the gear, ``hand_sign`` the pair's
    (:attr:`gearmod.geometry.PairGeometry.hand_sign`, +1 a right-hand pinion). Spur: (1, 1), the free ends.

    Helical (docs/theory.md#elastic-coupling-along-the-face, *Helical teeth: acute and obtuse face ends*): the loaded
    flank of a helical tooth meets one end face at an acute angle and the other at an obtuse one, the acute end the
    one the tooth's axial load points to. ρ = 1 + a tan β at the acute end (softer), 1 − o tan β at the obtuse end
    (stiffer), β the reference helix angle, (a, o) :func:`face_end_coefficients` fitted to the 3-D reference's
    single-tooth tables (``studies/fit_helical_ends.py``; shipped not enabled, so (1, 1) unless a study sets
    :data:`FACE_ENDS_OVERRIDE`). Which end: the pinion's acute end is +b/2 for a
    right-hand pinion (the axial load on it, hand_sign sin β_b F along +z for the model's drive flank), the gear's
    the other; found so in the 3-D tables of Study 14 (right-hand pinions: the pinion's table cell 0, which is the
    model's slice S − 1, is the softer end, the gear's the stiffer)."""
    b = float(getattr(g, "helix_angle_rad", 0.0) or 0.0)
    if b == 0.0:
        return 1.0, 1.0
    a, o = face_end_coefficients()
    t = math.tan(abs(b))
    acute, obtuse = min(1.0 + a * t, 3.0), max(1.0 - o * t, 0.0)
    plus = (hand_sign >= 0) == (which == 0)  # the acute end at +b/2: a right-hand pinion, or a left-hand pinion's gear
    return (obtuse, acute) if plus else (acute, obtuse)


#: True/False: the helical tooth's coupling across profile positions along its normal sections (:func:`skew_offsets_m`)
#: in use when not None (studies: the before/after); the shipped choice is ``data()["helical_section_skew"]["enabled"]``
SKEW_OVERRIDE: bool | None = None


def helix_skew_enabled() -> bool:
    """True when the elastic coupling of a helical tooth couples its profile positions along the tooth's normal
    sections (:func:`skew_offsets_m`): :data:`SKEW_OVERRIDE` when set, else the shipped block
    ``helical_section_skew``'s ``enabled`` (False when the block is absent)."""
    if SKEW_OVERRIDE is not None:
        return bool(SKEW_OVERRIDE)
    return bool((data().get("helical_section_skew") or {}).get("enabled", False))


def skew_offsets_m(g, roll_rad, hand_sign: int, which: int) -> np.ndarray:
    """c(ε) [m] of gear ``g``'s contact points at roll angles ``roll_rad`` (any shape): the kernel along the face acts
    on ζ = z − c(ε), so a load at face position z' and profile position ε' deflects the tooth at profile position ε
    most at z = z' + c(ε) − c(ε') (docs/theory.md#elastic-coupling-along-the-face, *Helical teeth: the normal
    sections*). Zero for spur gears and when :func:`helix_skew_enabled` is false.

        c(ε) = s_g r sin β cos β ψ(r(ε)),   r(ε) = r_b √(1 + ε²),

    r the reference radius, β the reference helix angle, ψ the flank's polar half-angle (transverse section,
    :meth:`gearmod.geometry.GearGeometry.half_angle`), s_g = −h for the pinion and +h for the gear, h the pair's
    ``hand_sign`` (+1 a right-hand pinion), z the model's face coordinate.

    Why (geometry, no fit): a tooth bends in its normal sections, the planes normal to its helix; the normal section
    through a flank point contains the radial line there, so a second flank point of the same section at another
    radius lies where r Δθ sin β + Δz cos β = 0 along the flank, θ = θ_c(z) + ψ(r) with the tooth's centre line
    θ_c = z tan β / r (to first order in the offsets, at the reference radius: an assumption, as is leaving the
    kernel's end images undisplaced, :func:`skew_correction`; no source): Δz = −r sin β cos β Δψ. The 3-D
    tables of Study 14 show this offset as the centroid of a cross-profile response (docs/REPRODUCTION.md Study 14,
    *What the helical PPTE misses and the tooth's normal sections*; ``studies/s14_fe3d_population.py
    --section-skew``): on its five gears with b/m = 20 (β 15° and 30°) the centroid of the response three quarters up
    the roll grid to a load a quarter up lies 0.061–0.28 normal modules along the face, the formula 0.084–0.22
    (0.76–1.38 × the tables); from the grid's second position, near the root, to its next-to-last the formula gives
    0.59–0.92 × the tables' shift. The sign s_g is the 3-D tables' (their face cells in the model's order)."""
    b = float(getattr(g, "helix_angle_rad", 0.0) or 0.0)
    eps = np.asarray(roll_rad, dtype=float)
    if b == 0.0 or not helix_skew_enabled():
        return np.zeros_like(eps)
    sign = (1.0 if which == 1 else -1.0) * (1.0 if hand_sign >= 0 else -1.0)
    r = float(g.rb) * np.sqrt(1.0 + eps * eps)
    return sign * float(g.r) * math.sin(abs(b)) * math.cos(b) * g.half_angle(r)


def skew_correction(f_s, c_s, x_lo, x_hi, module_m: float, *, fit: dict | None = None) -> np.ndarray:
    """(..., n, n) [1/m]: what the normal sections add to a helical tooth's coupling matrix (:func:`blend` of
    :func:`coupling_matrix`) of n slices with cells [x_lo, x_hi] (n,) [m] along the face, at the slices' profile
    fractions ``f_s`` (..., n) and normal-section offsets ``c_s`` (..., n) [m] (:func:`skew_offsets_m`): the kernel's
    direct term between the slices at the distance z_s − z_t − (c_s − c_t) in place of z_s − z_t,

        ΔA_st = Σ_p w_p(f_st) [D_p(c_s − c_t) − D_p(0)]_st,   D_p(δ)_st = ∫_s ∫_t k_p(z − z' − δ) dz' dz / (L_s L_t),

    k_p the kernel at the fit's profile position p, w_p the weights of :func:`blend`. The kernel's images at the end
    faces are not displaced (a load's image about an end plane lying between the two sections' ends, at ζ = −(c_s +
    c_t)/2, is the distance z_s + z_t from the response, as without the offsets), nor are its translations by 2kb (a
    change below e^{−2b/λ} δ/λ of the direct term's: 0.6 % of it at b/m = 3 with the kernel's longest λ, 1.7 m, and
    δ = 0.3 m). Symmetric: entry (t, s) is the same integral with the cells exchanged and δ reversed. Zero where
    c_s = c_t (one profile position: a spur slot)."""
    fit = fit or data()["fit"]
    x = np.asarray(fit["profile_fraction"], dtype=float)
    f = np.asarray(f_s, dtype=float)
    c = np.asarray(c_s, dtype=float)
    fst = 0.5 * (f[..., :, None] + f[..., None, :])
    d = c[..., :, None] - c[..., None, :]
    x_lo, x_hi = np.asarray(x_lo, dtype=float), np.asarray(x_hi, dtype=float)
    a1, a2, b1, b2 = x_lo[:, None], x_hi[:, None], x_lo[None, :], x_hi[None, :]
    L = x_hi - x_lo
    out = 0.0
    for p in range(x.shape[0]):
        moved = 0.0
        for w, shape, lam in _parts(fit["beta"][p], fit["l1_over_m"][p], fit["l2_over_m"][p], module_m):
            if w != 0.0:
                moved = moved + w * (_box2(a1, a2, b1 + d, b2 + d, lam, shape) - _box2(a1, a2, b1, b2, lam, shape))
        out = out + np.interp(fst, x, np.eye(x.shape[0])[p]) * moved
    return out / (L[:, None] * L[None, :])


def gear_face_matrices(face_pos_m, slice_width_m: float, face_width_m: float, module_m: float, *,
                       fit: dict | None = None, ends: tuple[float, float] = (1.0, 1.0)) -> np.ndarray:
    """(P, S, S) coupling matrices A [1/m] of one gear at each of the fit's P profile positions, for its S
    loaded slices of width ``slice_width_m`` centred at ``face_pos_m`` (S,) on its own face [−b/2, b/2]
    (b = ``face_width_m``). Where the gear's face is wider than the contact width the unloaded overhang
    is part of the face: it is cut as extra slices that carry no load, and A is the block of the loaded
    ones (exact for slice-averaged deflections: an unloaded slice adds nothing to the sums). ``ends``: the image
    weights at the gear's face ends −b/2, +b/2 (:func:`coupling_matrix`, :func:`face_end_weights`)."""
    fit = fit or data()["fit"]
    zc = np.asarray(face_pos_m, dtype=float)
    S, L, half = zc.shape[0], float(slice_width_m), 0.5 * float(face_width_m)
    edges = zc[0] - 0.5 * L + np.arange(S + 1) * L
    tol = 1e-9 * face_width_m
    if edges[0] < -half - tol or edges[-1] > half + tol:
        raise GearmodInputError("face_coupling", f"the slices [{edges[0]:g}, {edges[-1]:g}] m lie outside the "
                                                 f"gear's face [{-half:g}, {half:g}] m")
    lo, hi = edges[0] > -half + tol, edges[-1] < half - tol
    full = np.concatenate([[-half] if lo else [], edges, [half] if hi else []])
    sl = slice(int(lo), int(lo) + S)
    out = [coupling_matrix(full, module_m, beta=fit["beta"][p], l1_over_m=fit["l1_over_m"][p],
                           l2_over_m=fit["l2_over_m"][p], ends=ends)[sl, sl]
           for p in range(len(fit["profile_fraction"]))]
    return np.array(out)


def blend(mats: np.ndarray, f_s: np.ndarray, *, fit: dict | None = None) -> np.ndarray:
    """(..., S, S) coupling matrices at profile fractions ``f_s`` (..., S) of the slices: entry (s, t) is
    the linear blend in f of the fit's matrices ``mats`` (P, S, S) at f_st = (f_s + f_t)/2, constant beyond
    the fitted positions (as :func:`coupling_matrix`: matrices, not parameters, are blended). A slot of a
    spur pair has one f for all its slices, so this is :func:`coupling_matrix` at that f; on a helical
    pair every slice has its own profile position, and the mean f_st keeps A symmetric (an assumption:
    the fit is of a straight contact line, one profile position)."""
    fit = fit or data()["fit"]
    x = np.asarray(fit["profile_fraction"], dtype=float)
    f = np.asarray(f_s, dtype=float)
    fst = 0.5 * (f[..., :, None] + f[..., None, :])
    out = 0.0
    for p in range(x.shape[0]):
        out = out + np.interp(fst, x, np.eye(x.shape[0])[p]) * mats[p]
    return out


#: the reflection r of the kernel at the ends of a helical contact line's part on the path of contact in use when not
#: None (studies: the before/after and the fit, 0 = the whole face as before, 1 = fully reflected); the shipped value
#: is ``data()["helical_line_ends"]["values"]["reflection"]`` (:func:`line_end_reflection`)
LINE_ENDS_OVERRIDE: float | None = None


def line_end_reflection() -> float:
    """r ∈ [0, 1] of :func:`helical_line_blocks`: :data:`LINE_ENDS_OVERRIDE` when set, else the shipped fit
    (``face_coupling.json`` ``helical_line_ends``; 0, the whole face, when the block is absent)."""
    blk = data().get("helical_line_ends")
    r = float(LINE_ENDS_OVERRIDE) if LINE_ENDS_OVERRIDE is not None else (
        float(blk["values"]["reflection"]) if blk else 0.0)
    if not 0.0 <= r <= 1.0:
        raise GearmodInputError("face_coupling", f"the contact-line end reflection must lie in 0 .. 1, got {r!r}")
    return r


def line_face_matrices(face_pos_m, slice_width_m: float, face_width_m: float, module_m: float, *,
                       fit: dict | None = None, ends: tuple[float, float] = (1.0, 1.0)) -> dict:
    """{(lo, hi): (P, n, n)} coupling matrices A [1/m] of one gear for the loaded slices lo..hi (n = hi − lo + 1)
    of its S slices (as :func:`gear_face_matrices`: width ``slice_width_m``, centres ``face_pos_m`` on its own
    face [−b/2, b/2]), at each of the fit's P profile positions, for every contiguous range lo ≤ hi. The kernel is
    reflected at the ends of the range where they lie inside the face (lo > 0, hi < S − 1), as it is at the free end
    faces; at an end where the range reaches the end slice the face end and its unloaded overhang are those of
    :func:`gear_face_matrices`. lo = 0, hi = S − 1 is :func:`gear_face_matrices` itself. ``ends``: the image
    weights at the gear's face ends (:func:`coupling_matrix`); a range's end inside the face keeps weight 1."""
    S = np.asarray(face_pos_m).shape[0]
    return {(lo, hi): _line_matrix(face_pos_m, slice_width_m, face_width_m, module_m, lo, hi, fit=fit, ends=ends)
            for lo in range(S) for hi in range(lo, S)}


def _line_matrix(face_pos_m, slice_width_m, face_width_m, module_m, lo: int, hi: int, *, fit=None,
                 ends: tuple[float, float] = (1.0, 1.0)) -> np.ndarray:
    """(P, n, n) of :func:`line_face_matrices` for one range lo..hi (the shipped fit's cached)."""
    zc = tuple(float(v) for v in np.asarray(face_pos_m, dtype=float))
    args = (zc, float(slice_width_m), float(face_width_m), float(module_m), int(lo), int(hi),
            float(ends[0]), float(ends[1]))
    return _line_matrix_cached(*args) if fit is None else _line_matrix_of(*args, fit)


@functools.lru_cache(maxsize=512)
def _line_matrix_cached(zc, L, b, m, lo, hi, r0, r1) -> np.ndarray:
    out = _line_matrix_of(zc, L, b, m, lo, hi, r0, r1, data()["fit"])
    out.flags.writeable = False
    return out


def _line_matrix_of(zc, L, b, m, lo, hi, r0, r1, fit) -> np.ndarray:
    zc = np.asarray(zc, dtype=float)
    S, half = zc.shape[0], 0.5 * b
    edges = zc[0] - 0.5 * L + np.arange(S + 1) * L
    tol = 1e-9 * b
    if edges[0] < -half - tol or edges[-1] > half + tol:
        raise GearmodInputError("face_coupling", f"the slices [{edges[0]:g}, {edges[-1]:g}] m lie outside the "
                                                 f"gear's face [{-half:g}, {half:g}] m")
    if not 0 <= lo <= hi < S:
        raise GearmodInputError("face_coupling", f"slice range {lo}..{hi} outside 0..{S - 1}")
    left = lo == 0 and edges[0] > -half + tol  # the gear's own face end beyond the first slice
    right = hi == S - 1 and edges[-1] < half - tol
    full = np.concatenate([[-half] if left else [], edges[lo:hi + 2], [half] if right else []])
    sl = slice(int(left), int(left) + hi - lo + 1)
    ends = (r0 if lo == 0 else 1.0, r1 if hi == S - 1 else 1.0)  # a contact line's end inside the face: weight 1
    return np.array([coupling_matrix(full, m, beta=fit["beta"][p], l1_over_m=fit["l1_over_m"][p],
                                     l2_over_m=fit["l2_over_m"][p], ends=ends)[sl, sl]
                     for p in range(len(fit["profile_fraction"]))])


def _face_cells(face_pos_m, slice_width_m: float, face_width_m: float):
    """(x_lo, x_hi): the cells of all S slices on the gear's face [−b/2, b/2] (b = ``face_width_m``), measured from
    −b/2 (what :func:`skew_correction` takes)."""
    zc = np.asarray(face_pos_m, dtype=float)
    L, half = float(slice_width_m), 0.5 * float(face_width_m)
    edges = zc[0] - 0.5 * L + np.arange(zc.shape[0] + 1) * L + half
    return edges[:-1], edges[1:]


def helical_line_blocks(mesh, q, roll, gears, slice_width_m: float, *, fit: dict | None = None,
                        skew=None) -> np.ndarray:
    """(M, J, S, S) tooth part [m/N] of the elastic spring matrix of a helical pair before the transverse projection
    (the sum over both gears of √(q_s q_t) A_st, docs/theory.md#in-the-contact-model), each slot j at each position
    coupled over the part of its contact line on the path of contact only; :func:`elastic_mesh_data` takes the share
    r = :func:`line_end_reflection` of it and 1 − r of the kernel over the whole face.

    The part: the slices of slot j whose contact point lies on the involutes of both gears (``mesh.kind`` 0 inside
    the window), a contiguous range lo..hi since the roll angle grows along the slices. Its slices are coupled by
    :func:`line_face_matrices` (lo, hi): the kernel reflected at the range's ends inside the face, so a load uniform
    along that part deflects each of its slices by c q, as the free end faces do for a spur face. The slot's other
    slices (corner contacts past a tip, outside the window) stay uncoupled, q/L (the independent slices).

    Why (docs/REPRODUCTION.md Study 14, "Elastic coupling on helical pairs", from the cached ``--stiffness fe3d``
    tables of the population's 22 helical gears): a helical contact line ends inside the face where it leaves the
    path of contact (at a tip, at the start of active profile). Under a uniform load along its part on the path,
    the 3-D tooth pair's block of the reference deflects as the per-length 2-D compliance at each slice (its row
    sums within ±4 % of the independent slices' q/L) while the kernel reflected only at the face ends lost 2–9 % to
    the unloaded slices beyond the line's ends; one slot's stiffness under a uniform approach was 3–10 % above the
    reference's, the independent slices' within ±4 %, and so the elastic k0 of the helical gears 4–11 % too stiff.
    With the kernel reflected at those ends the slot stiffness is within −3.1 … +0.6 % of the reference's on every
    helical gear with b/m ≥ 6. The reflection at an end inside the face is an assumption (no source) that the 3-D
    tables support; the kernel itself is still the spur fit (its helical extrapolation)."""
    fit = fit or data()["fit"]
    M, J, S = mesh.gap0.shape
    from ..engine import BIG_GAP_M

    on = (np.asarray(mesh.gap0) < 0.5 * BIG_GAP_M) & (np.asarray(mesh.kind) == 0)  # (M, J, S) on the path of contact
    has = on.any(axis=-1)
    lo = np.argmax(on, axis=-1)
    hi = S - 1 - np.argmax(on[..., ::-1], axis=-1)
    s = np.arange(S)
    inside = has[..., None] & (s >= lo[..., None]) & (s <= hi[..., None])
    B = np.zeros((M, J, S, S))
    ii = np.arange(S)
    ranges = sorted({(int(a), int(b)) for a, b in zip(lo[has], hi[has], strict=True)})
    for g, (qg, rg, gg, fp) in enumerate(zip(q, roll, gears, mesh.face_pos_m, strict=True)):
        f = profile_fraction(gg, rg)
        ends = face_end_weights(gg, int(getattr(mesh, "hand_sign", 1)), g)
        for l_, h_ in ranges:  # only the ranges that occur
            A = _line_matrix(fp, slice_width_m, gg.gear.face_width_m, kernel_module_m(gg), l_, h_,
                             fit=None if fit is data()["fit"] else fit, ends=ends)
            kk, jj = np.nonzero(has & (lo == l_) & (hi == h_))
            r = np.arange(l_, h_ + 1)
            qs = qg[kk[:, None], jj[:, None], r[None, :]]  # (n, w)
            Ab = blend(A, f[kk[:, None], jj[:, None], r[None, :]], fit=fit)
            if skew is not None:  # the normal sections' correction of the whole face's slices (skew_correction)
                Ab = Ab + skew[g][kk[:, None, None], jj[:, None, None], r[None, :, None], r[None, None, :]]
            blk = np.sqrt(qs[:, :, None] * qs[:, None, :]) * Ab
            B[kk[:, None, None], jj[:, None, None], r[None, :, None], r[None, None, :]] += blk
        B[:, :, ii, ii] += np.where(inside, 0.0, qg / slice_width_m)  # the rest uncoupled: q/L
    return B


def _gib(nbytes: float) -> str:
    """A byte count for a message: GiB from 1 GiB up, else MiB."""
    return f"{nbytes / 1024**3:.1f} GiB" if nbytes >= 1024**3 else f"{nbytes / 1024**2:.2f} MiB"


def elastic_mesh_data(model, M: int, *, gear_matrices=None):
    """The mesh data of ``ContactSettings.face_coupling = "elastic"`` at M positions
    (docs/theory.md#elastic-coupling-along-the-face): the analytical mesh data with every slice
    solved and the full spring matrix ``C_full`` (M, J·S, J·S) [m/N] (flat index j·S + s) of the
    kernel's full-matrix solve (SOLVER_FULL; twin ``gearmod._lsa_twin._solve_full_one``), as
    ``--stiffness fe3d``.
    Slot j's block is

        C_j[s, t] = (√(q¹_s q¹_t) A¹_st + √(q²_s q²_t) A²_st) / cos²β_b + δ_st H_s,

    q^g_s [m²/N] the analytical per-unit-width tooth + local foundation compliance of gear g
    (``ToothCompliance.q_local``) at slice s's contact point (helical: each slice at its own profile
    position), A^g [1/m] the gear's coupling matrix on its own face (:func:`gear_face_matrices` blended by
    :func:`blend` at the slices' profile fractions), H_s the rest of the analytical diagonal λ0 (the Hertz
    constant part; helical: with the transverse projection, docs/theory.md#helical-contact), β_b = 0 for spur.
    Different slots are not coupled (the analytical model has no neighbour-tooth term besides the shared
    body term, which stays the separate series term ``windup_m_per_N``), unless the coupling between slots along the
    face is on (:func:`neighbour_kernel_enabled`, not shipped): then the wind-up is in the matrix, within a slot on
    every entry and between slots as :func:`slot_coupling_blocks`, and ``windup_m_per_N`` is 0. With
    A = diag(1/L_s) (uncoupled slices) C_j = diag(λ0), the independent model. ``gear_matrices`` (2, P, S, S):
    matrices to use in place of :func:`gear_face_matrices` (tests)."""
    from .fe3d_pair import FE3DMeshData

    fields, fill = _elastic_parts(model, M, gear_matrices, full=True)
    return FE3DMeshData(**fields, C_full=np.ascontiguousarray(fill(np.arange(M))))


def elastic_partial_mesh_data(model, M: int):
    """:func:`elastic_mesh_data` as a :class:`gearmod.engine.PartialFullMatrix`: ``C_full`` built only at the
    positions its ``ensure`` is given (converged mode's golden brackets), the same entries there (bit for bit:
    every operation is per position)."""
    from ..engine import PartialFullMatrix
    from .fe3d_pair import FE3DMeshData, _zeros_c_full

    fields, fill = _elastic_parts(model, M, None, full=False)
    n = fields["gap0"].shape[1] * fields["crown_z_m"].shape[0]
    return PartialFullMatrix(FE3DMeshData(**fields, C_full=_zeros_c_full(M, n, "--face-coupling")), fill,
                             "--face-coupling")


def _elastic_parts(model, M: int, gear_matrices, *, full: bool):
    """(the FE3DMeshData fields but ``C_full``, fill) of :func:`elastic_mesh_data`; ``fill(idx)`` the spring
    matrices (len(idx), J·S, J·S) [m/N] at positions ``idx``; ``full``: refuse a whole C_full above
    MAX_ESTIMATE_BYTES first."""
    from ..engine import take_positions

    geo = model.geo
    mesh_all = model.unmirrored(model.mesh_data(M))
    t1, t2 = model.tooth_tables
    beta_b, _, phased = model.helix
    cb2 = math.cos(beta_b) ** 2 if phased else 1.0
    S = mesh_all.crown_z_m.shape[0]
    J = mesh_all.gap0.shape[1]
    need = 8.0 * M * (J * S) ** 2  # bytes of C_full, dense (M, J·S, J·S) float64
    if full and need > limits.MAX_ESTIMATE_BYTES:
        raise GearmodInputError("--face-coupling", f"'elastic' at {S} slices and {M} positions needs a "
                                                   f"{_gib(need)} spring matrix (positions × (slots·slices)², "
                                                   f"{J} slots; limit {_gib(limits.MAX_ESTIMATE_BYTES)}): "
                                                   "use fewer --slices or --samples")
    Ls = geo.contact_width_m / S
    gears = (geo.pinion, geo.gear_)
    refl = line_end_reflection() if phased and gear_matrices is None else 0.0
    own_matrices = gear_matrices is None  # the normal sections' offsets need the shipped kernel's matrices
    if gear_matrices is None:
        gear_matrices = [gear_face_matrices(mesh_all.face_pos_m[g], Ls, gg.gear.face_width_m, kernel_module_m(gg),
                                            ends=face_end_weights(gg, int(mesh_all.hand_sign), g) if phased
                                            else (1.0, 1.0))
                         for g, gg in enumerate(gears)]
    f1, f2 = model.axial_factors  # helical narrow faces: the tooth term as the independent model's (axial_factor)
    windup = float(mesh_all.windup_m_per_N)
    slots = None  # the coupling between slots along the face (slot_coupling_blocks), in place of the series wind-up
    if own_matrices and model.settings.body_coupling and neighbour_kernel_enabled("elastic"):
        slots = slot_coupling_blocks(geo, S, plane=model.settings.plane, calibration=model.calibration)

    def fill(idx):
        mesh = take_positions(mesh_all, idx)
        K = len(idx)

        def per_slice(a):  # (K, J) or (K, J, S) -> (K, J, S)
            a = np.asarray(a, dtype=float)
            return a if a.ndim == 3 else np.broadcast_to(a[:, :, None], (K, J, S))

        r1 = np.clip(per_slice(mesh.roll1), t1.roll_rad[0], t1.roll_rad[-1])
        r2 = np.clip(per_slice(mesh.roll2), t2.roll_rad[0], t2.roll_rad[-1])
        q1, q2 = f1 * t1.at(r1), f2 * t2.at(r2)
        H = per_slice(mesh.lam0) - (q1 + q2) / (Ls * cb2)
        B = np.zeros((K, J, S, S))
        fr = [profile_fraction(gg, r) for gg, r in zip(gears, (r1, r2), strict=True)]
        skew = None  # helical: the normal sections' correction (K, J, S, S) per gear, when any offset is non-zero
        if phased and own_matrices:
            cs = [skew_offsets_m(gg, r, int(mesh_all.hand_sign), g) for g, (gg, r) in enumerate(zip(gears, (r1, r2),
                                                                                                strict=True))]
            if any(np.any(c) for c in cs):
                skew = tuple(skew_correction(fr[g], cs[g], *_face_cells(mesh_all.face_pos_m[g], Ls,
                                                                          gg.gear.face_width_m), kernel_module_m(gg))
                             for g, gg in enumerate(gears))
        if refl < 1.0:  # the kernel over the whole face (spur always; helical with r < 1: its share 1 − r)
            for g_, (q, mats) in enumerate(((q1, gear_matrices[0]), (q2, gear_matrices[1]))):
                f = fr[g_]
                if not phased:  # one profile position per slot: blend once per (K, J), not per slice pair
                    B += q[:, :, :, None] * blend(mats, f[:, :, :1])  # (K, J, 1, 1) blend x (S, S) matrices
                else:
                    A = blend(mats, f) if skew is None else blend(mats, f) + skew[g_]
                    B += np.sqrt(q[:, :, :, None] * q[:, :, None, :]) * A
        if refl > 0.0:  # helical: the share r of the kernel reflected at the contact line's ends (helical_line_blocks)
            B = (1.0 - refl) * B + refl * helical_line_blocks(mesh, (q1, q2), (r1, r2), gears, Ls, skew=skew)
        B /= cb2
        ii = np.arange(S)
        B[:, :, ii, ii] += H
        Cf = np.zeros((K, J, S, J, S))
        for j in range(J):
            Cf[:, j, :, j, :] = B[:, j]
        if slots is not None:  # the wind-up in the matrix within a slot; between slots c_t + R[|d|]
            ct, R = slots
            for j in range(J):
                Cf[:, j, :, j, :] += windup
                for c in range(J):
                    if c != j:
                        Cf[:, j, :, c, :] = ct + R[min(abs(c - j), 2)]
        return Cf.reshape(K, J * S, J * S)

    fields = {f_: getattr(mesh_all, f_) for f_ in mesh_all.__dataclass_fields__}
    fields.update(C=np.zeros((M, J, J)), slice_width_m=float(Ls))
    if slots is not None:
        fields.update(windup_m_per_N=0.0)  # in the matrix (fill)
    return fields, fill


# --------------------------------------------------------------------------- the neighbour teeth along the face
#: True / False: the coupling between slots along the face (:func:`slot_coupling_blocks`) on / off for the elastic
#: coupling when not None (studies: before/after and the fits); the shipped choice is ``data()["neighbour_kernel"]``:
#: ``enabled`` or the coupling listed in its ``couplings``
NEIGHBOUR_KERNEL_OVERRIDE: bool | None = None


def neighbour_kernel_enabled(coupling: str = "independent") -> bool:
    """True when the fast model with face ``coupling`` couples its slots along the face (:func:`slot_coupling_blocks`):
    :data:`NEIGHBOUR_KERNEL_OVERRIDE` when set (the elastic coupling only: the independent slices have no matrix of
    their own), else the shipped block ``neighbour_kernel`` (its ``couplings``); False when the block is absent."""
    if coupling != "elastic":
        return False
    if NEIGHBOUR_KERNEL_OVERRIDE is not None:
        return bool(NEIGHBOUR_KERNEL_OVERRIDE)
    blk = data().get("neighbour_kernel") or {}
    return bool(blk.get("enabled", False)) or coupling in (blk.get("couplings") or ())


def _cell_mean_gauss(d, h: float, sigma: float):
    """The mean over two cells of width ``h`` whose centres lie ``d`` apart of a unit-integral Gaussian of the
    distance along the face with standard deviation ``sigma`` (one length unit; result 1/length): (I(d + h) − 2 I(d)
    + I(d − h)) / h², I the second antiderivative, I(u) = u Φ(u/σ) + σ φ(u/σ) (Φ, φ the standard normal's
    distribution and density)."""
    from scipy.special import erf

    def second(u):
        return (u * 0.5 * (1.0 + erf(u / (sigma * math.sqrt(2.0))))
                + sigma * np.exp(-0.5 * (u / sigma) ** 2) / math.sqrt(2.0 * math.pi))

    return (second(d + h) - 2.0 * second(d) + second(d - h)) / h ** 2


def neighbour_image_kernel(z_edges, sigma: float, w: float) -> np.ndarray:
    """(nf, nf) the face shape G[j, l] (load in cell j, response in cell l) of the coupling between slots: a Gaussian
    of the distance along the face with standard deviation ``sigma`` plus its images at the two free face ends with
    weight ``w``,

        G[j, l] ∝ g(z_l − z_j) + w [g(z_l + z_j) + g(2 b − z_l − z_j)],

    each term the mean over the two cells (:func:`_cell_mean_gauss`), z from one face end, b the face width (the cell
    edges ``z_edges`` and ``sigma`` in one length unit), scaled to a mean row sum of 1: G is the shape along the
    face, not the size (a face-uniform coupling is G = 1/nf). Symmetric in j ↔ l and under the face's mirror. The
    form is an assumption read off the spur gears' 3-D neighbour tables (their decay along the face is a Gaussian's
    to 3–4 % rms of the peak, their free ends an image of weight 1; docs/REPRODUCTION.md Study 14, *A fast face
    kernel of the spur neighbour teeth*), not taken from a source."""
    ze = np.asarray(z_edges, dtype=float)
    z = 0.5 * (ze[1:] + ze[:-1]) - ze[0]
    b, h = float(ze[-1] - ze[0]), float(ze[1] - ze[0])
    zj, zl = z[:, None], z[None, :]
    G = _cell_mean_gauss(zl - zj, h, sigma) + w * (_cell_mean_gauss(zl + zj, h, sigma)
                                                   + _cell_mean_gauss(2.0 * b - zl - zj, h, sigma))
    return G * (len(z) / G.sum())


def neighbour_kernel_sigma(coeff: dict, z: int, rim_modules: float) -> float:
    """σ/m_n of :func:`neighbour_image_kernel` for one tooth-offset class ``coeff`` (keys a, b, c of the
    ``neighbour_kernel`` block's ``classes``) of a gear with ``z`` teeth and rim s_R/m_n = ``rim_modules``:
    σ/m_n = a + b min(s_R/m_n, 3) + c 18/z. The rim is taken to 3 modules because the 3-D segment the kernel is
    fitted to is clamped 3 modules below the root circle (:func:`axial_lever_m`). The form is an assumption;
    a, b, c are fitted on the 16 spur gears of Study 14's fit half (studies/fit_spur_neighbour_kernel.py)."""
    return float(coeff["a"]) + float(coeff["b"]) * min(float(rim_modules), 3.0) + float(coeff["c"]) * 18.0 / float(z)


def gear_neighbour_kernels(g, z_edges_m, classes: dict | None = None) -> dict[int, np.ndarray]:
    """{1: G₁, 2: G₂} (nf, nf) the face shapes (:func:`neighbour_image_kernel`) of gear ``g`` (a GearGeometry) over
    the face cells with edges ``z_edges_m`` [m]: tooth offset ±1 and |k| ≥ 2 (the tooth after next and beyond take
    class 2's, an assumption), σ of :func:`neighbour_kernel_sigma` at the gear's z and rim (r_f − r_i)/m_n, in normal
    modules. ``classes``: the block's ``classes`` (default the shipped ones)."""
    cls = data()["neighbour_kernel"]["classes"] if classes is None else classes
    mn = float(g.normal_module_m)
    ze = np.asarray(z_edges_m, dtype=float) / mn
    rim = (float(g.rf) - float(g.ri)) / mn
    return {k: neighbour_image_kernel(ze, neighbour_kernel_sigma(cls[str(k)], int(g.z), rim), float(cls[str(k)]["w"]))
            for k in (1, 2)}


def slot_coupling_blocks(geo, S: int, plane: str = "strain", calibration="fe") -> tuple[float, np.ndarray]:
    """(c_t [m/N], R (3, S, S) [m/N]): the elastic coupling's compliance between two slots whose teeth are d apart,
    c_t + R[min(|d|, 2)] (R[0] unused, zeros), in the place of the shared wind-up between slots
    (docs/theory.md#the-neighbour-teeth-along-the-face):

    * c_t = Σ_g c_w,g, the gears' annulus torsion (:func:`gearmod.compliance.analytical.torsion_compliance`): the
      body's rigid rotation, the same at every contact point, face-blind;
    * R[k][s, t] = Σ_g S G_g,k[s, t] r_g / cos²β_b: each gear's rim part r_g of the shared term, of its normal section
      (:func:`gearmod.compliance.analytical.normal_section_rim_compliance`: the neighbour teeth's share of the 2-D
      calibration), projected onto the transverse line of action (÷ cos²β_b, as the 3-D tables' normal compliances
      are, gearmod.compliance.fe3d_pair; spur 1), spread along the face by the gear's kernel
      (:func:`gear_neighbour_kernels` over the S slices of the contact width). A face-uniform G (1/S) gives back
      the rim part of the series wind-up, unchanged for a spur pair, whose neighbour coupling the 2-D calibration
      carries (Study 14: face-blind on spur pairs).

    Within a slot the shared term stays the series wind-up (torsion and the transverse section's rim part: the 2-D
    calibration's own-slot share, with which the elastic coupling's own blocks and the axial factor are fitted)."""
    from .analytical import normal_section_rim_compliance, torsion_compliance

    b = float(geo.contact_width_m)
    cb2 = math.cos(float(geo.base_helix_angle_rad)) ** 2
    ze = np.linspace(-0.5 * b, 0.5 * b, S + 1)
    ct = 0.0
    R = np.zeros((3, S, S))
    for g in (geo.pinion, geo.gear_):
        ct += torsion_compliance(g, b)
        r = normal_section_rim_compliance(g, b, calibration=calibration, plane=plane) / cb2
        for k, G in gear_neighbour_kernels(g, ze).items():
            R[k] += S * r * G
    return ct, R


# --------------------------------------------------------------------------- helical narrow faces: axial deflection
#: (C, n) of :func:`axial_factor` in use when not None (studies: before/after and the fit); the shipped values
#: are ``data()["helical_axial_deflection"]["values"]``
AXIAL_OVERRIDE: tuple[float, float] | None = None
#: rim modules k of :func:`axial_lever_m` in use when not None (studies/fit_helical_axial.py fits with the
#: reference's own, ``fe3d_mesh.SegmentMeshSettings().rim``); the shipped value is the block's ``lever.rim_modules``
AXIAL_LEVER_OVERRIDE: float | None = None


#: the face couplings with their own (C, n) in the shipped block (``helical_axial_deflection.<coupling>.values``);
#: any other coupling (the independent slices, the default model) takes the block's ``values``
AXIAL_OWN_COUPLINGS = ("elastic",)


def axial_coefficients(coupling: str = "independent") -> tuple[float, float]:
    """(C, n) of :func:`axial_factor` for the fast model with face coupling ``coupling`` (``independent`` or
    ``elastic``, as ``ContactSettings.face_coupling``): :data:`AXIAL_OVERRIDE` when set (for either coupling),
    else the shipped fit (``face_coupling.json`` ``helical_axial_deflection``: its ``values`` for the independent
    slices, its ``elastic.values`` for the elastic coupling when that entry is there; C = 0 when the block is
    absent). Why a factor per coupling: the factor is fitted to the 3-D reference's k0 through the model it
    corrects, and the two couplings carry the face differently
    (docs/theory.md#helical-narrow-faces-axial-deflection)."""
    if AXIAL_OVERRIDE is not None:
        return float(AXIAL_OVERRIDE[0]), float(AXIAL_OVERRIDE[1])
    blk = data().get("helical_axial_deflection")
    if not blk:
        return 0.0, 1.0
    vals = (blk.get(coupling) or {}).get("values", blk["values"]) if coupling in AXIAL_OWN_COUPLINGS else blk["values"]
    return float(vals["C"]), float(vals["n"])


def axial_lever_m(g) -> float:
    """The lever of :func:`axial_factor` [m]: r_a − r_in, from the tip radius r_a down to where the 3-D reference's
    segment is clamped, r_in = max(r_i, r_f − k m) (k = ``lever.rim_modules`` of the shipped block, 3: the
    segment's rim of ``gearmod.compliance.fe3d_mesh.rim_radius`` with ``fe3d_pair.TABLE_MESH``, m the module of the
    gear's transverse section; a gear on a web: its hub radius, as rim_radius; outside the fit). Why: the
    reference's body below r_in is its 2-D body term, which takes no axial load
    (docs/theory.md#helical-pairs-with-fe3d), so the reference has no axial deflection below r_in and a factor
    fitted to it must not have one either (Study 14: with the lever to the bore the thick rims, s_R = 5 m, were
    too soft, g35 −5.7 %). A real gear's body below r_in does deflect axially: a limitation shared with the
    reference. Without the ``lever`` entry (an older block) r_in = r_i, the bore."""
    blk = data().get("helical_axial_deflection") or {}
    k = AXIAL_LEVER_OVERRIDE if AXIAL_LEVER_OVERRIDE is not None else (blk.get("lever") or {}).get("rim_modules")
    if g.gear.has_web and k is not None:
        r_in = float(g.r_hub)
    else:
        r_in = float(g.ri) if k is None else max(float(g.ri), float(g.rf) - float(k) * float(g.m))
    return max(float(g.ra) - r_in, 0.0)


def axial_factor(g, beta_b_rad: float, face_width_m: float, coeff: tuple[float, float] | None = None,
                 coupling: str = "independent") -> float:
    """φ (dimensionless) of a helical gear's narrow face: the fast model's tooth compliance is multiplied by
    1 + φ (docs/theory.md#helical-narrow-faces-axial-deflection),

        φ = C sin²β_b (L / b)ⁿ,   L = r_a − r_in (:func:`axial_lever_m`),

    r_a the tip radius, r_in = max(r_i, r_f − 3 m) the radius where the 3-D reference clamps its segment (the
    bore r_i for rims up to 3 modules), b the gear's face width [m], β_b the base helix angle [rad]. Zero for
    spur gears.

    What the 3-D FE shows (docs/REPRODUCTION.md Study 14, helical narrow faces): under the normal load of a
    face cell, the axial part u_z n_z of the normal displacement at the reference depth is sin²β_b of it on
    wide faces (b/m = 20: 0.20–0.25 at β = 30°, sin²β_b = 0.22), as for a tooth deflecting along its flank
    normal — the transverse projection of the fast model (docs/theory.md#helical-contact) — and grows on
    narrow faces (b/m = 3: 0.34–0.56 at β = 30°, 0.14 at 15°), nearly the same share at every profile
    position: the narrow tooth (and the body under it) deflects axially under the axial load component
    F_n sin β_b more than a wide one. That excess multiplies the tooth compliance. The form (the share
    ∝ sin²β_b, the axial load's work on the axial displacement, and a power of the lever L over the
    face width, the axial bending of the body between the clamped radius and the tip as a plate of thickness b)
    is an assumption, not taken from a source; C and n are fitted to the 3-D FE reference's k0 on the fit half of
    Study 14 (``helical_axial_deflection`` in face_coupling.json, with its range; studies/fit_helical_axial.py),
    one pair per face ``coupling`` (:func:`axial_coefficients`: the independent slices n = 2 fixed, the elastic
    coupling its own; docs/theory.md, *A factor per face coupling*) unless ``coeff`` gives them.
    With the shipped coefficients, L/b above the fit's largest (``range.lever_over_b``) is held at it — a face
    narrower than the fit's gears gets the factor of the narrowest fitted one, not a power-law extrapolation
    (φ would grow without bound as b → 0); :func:`axial_range_warnings` names such a pair."""
    c, n = axial_coefficients(coupling) if coeff is None else (float(coeff[0]), float(coeff[1]))
    sb = math.sin(float(beta_b_rad))
    if c == 0.0 or sb == 0.0:
        return 0.0
    ratio = axial_lever_m(g) / float(face_width_m)
    blk = data().get("helical_axial_deflection")
    if blk and coeff is None:  # beyond the fit's largest lever / face width: held at it (not extrapolated)
        ratio = min(ratio, float(blk["range"]["lever_over_b"][1]))
    return c * sb * sb * ratio ** n


#: (C₀, n₀) of :func:`narrow_face_factor` in use when not None, for every face coupling (studies: before/after and the
#: fit); else the shipped values ``data()["narrow_face"]["values"]`` for the couplings the block lists (``couplings``:
#: the elastic coupling) or every coupling when it is ``enabled`` (it is not), C₀ = 0 otherwise
NARROW_OVERRIDE: tuple[float, float] | None = None


def narrow_enabled(coupling: str = "independent") -> bool:
    """True when the shipped narrow-face factor applies to the fast model with face ``coupling``
    (``ContactSettings.face_coupling``): the ``narrow_face`` block ``enabled`` (every coupling) or ``coupling`` listed
    in its ``couplings`` (since 2026-12-17 the elastic coupling's; False when the block is absent). Why per coupling:
    docs/theory.md#narrow-faces-the-plane-strain-constraint."""
    blk = data().get("narrow_face") or {}
    return bool(blk.get("enabled", False)) or coupling in (blk.get("couplings") or ())


def narrow_coefficients(coupling: str = "independent") -> tuple[float, float]:
    """(C₀, n₀) of :func:`narrow_face_factor` for the fast model with face ``coupling``: :data:`NARROW_OVERRIDE` when
    set, else the shipped fit when :func:`narrow_enabled` (``face_coupling.json`` ``narrow_face``: the elastic
    coupling); else C₀ = 0 (no factor: the independent slices, the default model, keep the built-in results until they
    are re-blessed with it, docs/theory.md#narrow-faces-the-plane-strain-constraint)."""
    if NARROW_OVERRIDE is not None:
        return float(NARROW_OVERRIDE[0]), float(NARROW_OVERRIDE[1])
    if not narrow_enabled(coupling):
        return 0.0, 1.0
    blk = data()["narrow_face"]
    return float(blk["values"]["C0"]), float(blk["values"]["n0"])


def narrow_fit_coefficients() -> tuple[float, float]:
    """(C₀, n₀) of the shipped ``narrow_face`` block, enabled or not ((0, 1) when absent): for studies that switch
    the factor on (:data:`NARROW_OVERRIDE`)."""
    blk = data().get("narrow_face")
    return (float(blk["values"]["C0"]), float(blk["values"]["n0"])) if blk else (0.0, 1.0)


def narrow_face_factor(g, face_width_m: float, coeff: tuple[float, float] | None = None, *,
                       coupling: str = "independent") -> float:
    """φ₀ (dimensionless) of any gear's narrow face, spur or helical: the fast model's tooth compliance is
    multiplied by 1 + φ₀ (+ the helical :func:`axial_factor`; docs/theory.md#narrow-faces-the-plane-strain-constraint),

        φ₀ = C₀ (L / b)^n₀,   L = r_a − r_in (:func:`axial_lever_m`),

    b the gear's face width [m]. What the 3-D FE shows (docs/REPRODUCTION.md Study 14, *Narrow faces: the
    plane-strain constraint*): on narrow spur faces the fast model, calibrated against the plane-strain 2-D FE, is
    too stiff against the 3-D reference (b/m = 3: +1.8 … +3.2 % in k0 on all 8 population gears), and the
    plane-strain 2-D FE itself is as much stiffer (+0.6 … +3.2 %), while both agree with it on wide faces
    (b/m = 20: fast −2.5 … +0.8 %, 2-D FE −1.4 … 0.0 %): the 2-D model's constraint ε_z = 0 does not hold across a
    face about as wide as the tooth is high. The form (a power of the same lever over the face width as the axial
    factor, a factor on the tooth compliance) is an assumption, not from a source; C₀ and n₀ are fitted to the 3-D
    reference's k0 on the spur gears of the fit half of Study 14 (``narrow_face`` in face_coupling.json, with its
    range; studies/fit_narrow_face.py). L/b above the fit's largest (``range.lever_over_b``) is held at it. Shipped
    for the elastic coupling only (:func:`narrow_coefficients` of ``coupling``; ``coeff`` given: those)."""
    c, n = narrow_coefficients(coupling) if coeff is None else (float(coeff[0]), float(coeff[1]))
    if c == 0.0:
        return 0.0
    ratio = axial_lever_m(g) / float(face_width_m)
    blk = data().get("narrow_face")
    if blk:  # beyond the fit's largest lever / face width: held at it (not extrapolated)
        ratio = min(ratio, float(blk["range"]["lever_over_b"][1]))
    return c * ratio ** n


def narrow_range_warnings(geo, coupling: str = "independent") -> list[str]:
    """Messages for a pair (``PairGeometry``, spur or helical) outside the range of the shipped narrow-face fit
    (``narrow_face.range``: b/m and L/b (:func:`axial_lever_m`) of Study 14's spur gears; L/b above it is held at its
    largest, :func:`narrow_face_factor`; a gear on a web is outside: the fit is of solid discs clamped at r_in), when
    the model with face ``coupling`` takes the factor (:func:`narrow_coefficients`: the elastic coupling); empty
    otherwise and inside the range."""
    blk = data().get("narrow_face")
    if not blk or narrow_coefficients(coupling)[0] == 0.0:
        return []
    rng, out = blk["range"], []
    for which, g in (("pinion", geo.pinion), ("gear", geo.gear_)):
        b = float(g.gear.face_width_m)
        for key, v in (("b_over_m", b / float(g.normal_module_m)), ("lever_over_b", axial_lever_m(g) / b)):
            lo, hi = rng[key]
            if not lo - 1e-9 <= v <= hi + 1e-9:
                held = " (held at its largest)" if key == "lever_over_b" and v > hi else ""
                out.append(f"{which}: {key} = {v:.3g} outside the narrow-face factor's fit range {lo:g} .. {hi:g}"
                           f"{held}")
        if g.gear.has_web:
            out.append(f"{which}: on a web; the narrow-face factor was fitted on solid discs clamped at the bore")
    return out


def axial_range_warnings(geo) -> list[str]:
    """Messages for a helical pair (``PairGeometry``) outside the range of the shipped axial-factor fit
    (``helical_axial_deflection.range``: β, b/m and L/b (:func:`axial_lever_m`) of its fit gears; a gear on a web is
    outside: the fit is of solid discs clamped at the bore); empty for spur pairs and inside the range."""
    beta_b = float(geo.base_helix_angle_rad)
    blk = data().get("helical_axial_deflection")
    if beta_b == 0.0 or not blk:
        return []
    rng, out = blk["range"], []
    beta = math.degrees(float(geo.pinion.helix_angle_rad))
    lo, hi = rng["beta_deg"]
    if not lo - 1e-9 <= beta <= hi + 1e-9:
        out.append(f"helix angle {beta:.3g} deg outside the axial factor's fit range {lo:g} .. {hi:g} deg")
    for which, g in (("pinion", geo.pinion), ("gear", geo.gear_)):
        b = float(g.gear.face_width_m)
        for key, v in (("b_over_m", b / float(g.normal_module_m)), ("lever_over_b", axial_lever_m(g) / b)):
            lo, hi = rng[key]
            if not lo - 1e-9 <= v <= hi + 1e-9:
                out.append(f"{which}: {key} = {v:.3g} outside the axial factor's fit range {lo:g} .. {hi:g}")
        if g.gear.has_web:
            out.append(f"{which}: on a web; the axial factor was fitted on solid discs clamped at the bore")
    return out


# --------------------------------------------------------------------------- helical teeth: the normal section
#: the normal-section tooth (:func:`section_tooth_compliance`) in use when not None, for every face coupling (True /
#: False: studies' before/after and the fits); the shipped choice is per coupling (:func:`normal_section_enabled`)
SECTION_OVERRIDE: bool | None = None


def normal_section_enabled(coupling: str = "independent") -> bool:
    """True when the helical tooth compliance of the fast model with face ``coupling`` (``ContactSettings.
    face_coupling``) is that of the normal section (:func:`section_tooth_compliance`): :data:`SECTION_OVERRIDE` when
    set, else the shipped block ``helical_normal_section``: ``enabled`` (every coupling) or ``coupling`` listed in
    its ``couplings`` (since 2026-12-17 the elastic coupling's; False when the block is absent). Why per coupling:
    docs/theory.md, Helical teeth: the normal section."""
    if SECTION_OVERRIDE is not None:
        return bool(SECTION_OVERRIDE)
    blk = data().get("helical_normal_section") or {}
    return bool(blk.get("enabled", False)) or coupling in (blk.get("couplings") or ())


def section_tooth_compliance(g, tc, *, plane: str = "strain", calibration="fe"):
    """The tooth compliance table ``tc`` (:class:`gearmod.compliance.analytical.ToothCompliance` of gear ``g``'s
    transverse section, per unit face width [m²/N]) of a helical gear with its beam and local foundation parts
    those of the normal section (:func:`gearmod.compliance.analytical.normal_section_parts`, cos β of the gear's
    reference helix angle): a profile-dependent helical factor on the parts (docs/theory.md, Helical teeth: the
    normal section). Bending takes ≈ 1/cos²β (tip-dominated: 1.13 at β = 15°, 1.6–1.7 at 30°), shear ≈ 1, the
    local foundation (Sainsot's term minus the shared wind-up c_w L) the ratio f_f of Sainsot's term on the
    normal section over the transverse one (0.88 … 1.1 root → tip at 30°); the shared body term c_w, the half
    thickness (Weber's depth) and the roll grid are unchanged. ``q_foundation`` is stored as
    c_w L + f_f (q_f − c_w L) where q_f ≥ c_w L (else unchanged: the local part stays clipped at 0), so
    ``q_local`` = q_tooth' + f_f max(q_f − c_w L, 0). Units of every array [m²/N]. ``plane`` and ``calibration``
    are ``tc``'s (f_f divides by ``tc.q_foundation``). Spur gears (β = 0) get ``tc`` itself."""
    import dataclasses

    from .analytical import normal_section_parts

    beta = float(g.helix_angle_rad)
    if beta == 0.0:
        return tc
    qb, qs, qa, qf_n = normal_section_parts(g, tc.roll_rad, math.cos(beta), plane=plane, calibration=calibration)
    w = float(tc.windup_q)
    ff = qf_n / tc.q_foundation  # Sainsot's term on the normal section over the transverse one (tc's, same grid)
    qf = np.where(tc.q_foundation >= w, w + ff * (tc.q_foundation - w), tc.q_foundation)
    return dataclasses.replace(tc, q_bending=qb, q_shear=qs, q_axial=qa, q_foundation=qf)


def section_range_warnings(geo, coupling: str = "independent") -> list[str]:
    """Messages for a helical pair (``PairGeometry``) outside the range over which the normal-section tooth was
    evaluated against the 3-D reference (``helical_normal_section.range``: β and b/m of Study 14's helical gears),
    when the model with face ``coupling`` uses it (:func:`normal_section_enabled`); empty for spur pairs, with it
    off, or inside the range. The term has no fitted parameter: the range is that of its check, not of a fit."""
    if float(geo.base_helix_angle_rad) == 0.0 or not normal_section_enabled(coupling):
        return []
    rng = (data().get("helical_normal_section") or {}).get("range")
    if not rng:
        return []
    out = []
    beta = math.degrees(float(geo.pinion.helix_angle_rad))
    lo, hi = rng["beta_deg"]
    if not lo - 1e-9 <= beta <= hi + 1e-9:
        out.append(f"helix angle {beta:.3g} deg outside the range checked against the 3-D FE, {lo:g} .. {hi:g} deg")
    for which, g in (("pinion", geo.pinion), ("gear", geo.gear_)):
        v = float(g.gear.face_width_m) / float(g.normal_module_m)
        lo, hi = rng["b_over_m"]
        if not lo - 1e-9 <= v <= hi + 1e-9:
            out.append(f"{which}: b_over_m = {v:.3g} outside the range checked against the 3-D FE, {lo:g} .. {hi:g}")
    return out

__all__ = ["AXIAL_LEVER_OVERRIDE", "AXIAL_OVERRIDE", "AXIAL_OWN_COUPLINGS", "DATA_FILE", "FACE_ENDS_OVERRIDE",
           "KERNEL_LENGTH_OVERRIDE", "LINE_ENDS_OVERRIDE", "NARROW_OVERRIDE", "NEIGHBOUR_KERNEL_OVERRIDE",
           "SECTION_OVERRIDE", "axial_coefficients", "axial_factor", "axial_lever_m", "axial_range_warnings", "blend",
           "coupling_matrix", "data", "elastic_mesh_data", "elastic_partial_mesh_data", "face_end_coefficients",
           "face_end_weights", "fitted_face_end_coefficients", "gear_face_matrices", "gear_neighbour_kernels",
           "helical_line_blocks", "helix_kernel_length_enabled", "kernel", "kernel_module_m", "line_end_reflection",
           "line_face_matrices", "line_response", "narrow_coefficients", "narrow_enabled", "narrow_face_factor",
           "narrow_fit_coefficients", "narrow_range_warnings", "neighbour_image_kernel", "neighbour_kernel_enabled",
           "neighbour_kernel_sigma", "normal_section_enabled", "params", "profile_fraction", "section_range_warnings",
           "section_tooth_compliance", "slot_coupling_blocks"]
