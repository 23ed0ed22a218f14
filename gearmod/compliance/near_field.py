"""Half-space near field along a contact line: the correction of the 3-D FE tables for face cells shorter
than the reference depth (issue 17 item 2; docs/theory.md#near-field-of-short-face-cells).

Why. The fe3d tables (:mod:`gearmod.compliance.fe3d`) measure the loaded tooth at the reference depth d
below each cell; the contact model adds the kernel's per-length (2-D, Weber) Hertz term of each cell's
own load, W2D/L. The approach of cell j (surface relative to the depth point) under the loads F_i of
all cells on the same contact line is, in the half-space near field, Σ_i A_ij F_i; the model's is
W2D F_j / L. For L ≫ d the two agree (A_ij → 0 for i ≠ j, A_jj → W2D/L); for L ≲ d they do not: a
short cell's own load sees less of the line than an infinite one and its neighbours' loads reach it.
The correction added to the loaded tooth's entries of one contact line is

    N_ij = A_ij − δ_ij W2D/L,

with the width of the Hertz strip taken negligible against L and d except in the self term, where it
cancels: W2D/L is the approach of the infinite uniform line load of density 1/L averaged over cell i,
so N_ii = −(the approach from the part of that line outside cell i, averaged over cell i), and
N_ij (i ≠ j) = the approach at cell j (averaged) of the uniform load of cell i. A uniform load on an
infinite line is unchanged (row sums 0) and N → 0 as L/d → ∞ (tests/unit/test_fe3d_near_field.py).

Point-load solution (the standard Boussinesq point-load solution, written here, not quoted from a
numbered equation): a normal point load P on the surface of an elastic half-space (E [Pa], ν) moves the
point at horizontal distance r and depth z normally by

    u_z = P (1 + ν) / (2π E) · [2(1 − ν)/R + z²/R³],   R = √(r² + z²),

at the surface u_z = P (1 − ν²)/(π E r). Along the line (offset x between the load and the measuring
point, depth point d below the line): the approach kernel is
K(x) = c [2(1 − ν)(1/|x| − 1/√(x² + d²)) − d²/(x² + d²)^{3/2}] [m/N per newton of point load],
c = (1 + ν)/(2π E), and with G'' = K (derived here)

    G(x) = c [2(1 − ν)(|x| ln|x| − |x| − x asinh(x/d) + √(x² + d²)) − √(x² + d²)]

(lengths in metres; the ln of a length cancels in every combination below). 1 N spread uniformly over
a cell of length L, averaged over a cell m cells away: (G((m+1)L) − 2 G(mL) + G((m−1)L)) / L²; the
part of the uniform line of density 1/L beyond one edge of a cell, averaged over the cell:
(G(0) − G(L) + L G'(∞)) / L², G'(∞) = c [2(1 − ν) ln(d/2) − 1] (the limit of G' as x → ∞: the ln x of
the two terms cancel there).

Depth: the self term takes the cell's own d; two cells at different depths (a helical line crosses the
profile, d varies along it) take the mean (d_i + d_j)/2 (assumption: symmetric, and the table's d at
the two cells' roll angles differ by a few per cent over the cells that couple).

Face ends (an assumption): the half-space has no free ends. ``ends="mirror"`` (the default) subtracts in
N_ii only the outside part on the sides where the face continues (the Weber term's line is cut at the
face end, as if the end were a plane of symmetry: a roller end, between the half-space's continued
material and a free end), so with one cell (S = 1) nothing changes and every row of a long face sums to
≈ 0 (the tail beyond the face ends only); ``ends="half_space"`` subtracts both sides for every cell
(the half-space's own value: a face end is then stiffer than mid face by the missing outside part).
docs/REPRODUCTION.md (Study 14, near field) measures the difference on k0 and PPTE.

Units: lengths [m], E [Pa]; the matrix is [m/N] per newton of cell load (the tables' unit), a normal
compliance (normal load, normal approach).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import GearmodInputError

ENDS = ("mirror", "half_space")


def _G(x, d, nu):
    """G(x)/c: the second antiderivative of the approach kernel K/c (module docstring); even in x."""
    ax = np.abs(x)
    R = np.sqrt(x * x + d * d)
    with np.errstate(divide="ignore", invalid="ignore"):
        xlog = np.where(ax > 0.0, ax * np.log(np.where(ax > 0.0, ax, 1.0)), 0.0)
    return 2.0 * (1.0 - nu) * (xlog - ax - x * np.arcsinh(x / d) + R) - R


def _Gp_inf(d, nu):
    """lim_{x→∞} G'(x)/c = 2(1 − ν) ln(d/2) − 1 (module docstring)."""
    return 2.0 * (1.0 - nu) * np.log(0.5 * d) - 1.0


def pair_approach(m, L, d, E: float, nu: float):
    """Cell-averaged approach [m/N] at the cell m cells away (m ≠ 0, integer, any sign) of 1 N spread
    uniformly over a cell of length L [m], depth point d [m] below the line (module docstring)."""
    m = np.asarray(m, dtype=float)
    if np.any(m == 0):
        raise ValueError("pair_approach: m = 0 is the self term (outside_approach)")
    c = (1.0 + nu) / (2.0 * math.pi * E)
    return c * (_G((m + 1) * L, d, nu) - 2.0 * _G(m * L, d, nu) + _G((m - 1) * L, d, nu)) / (L * L)


def outside_approach(L, d, E: float, nu: float):
    """Cell-averaged approach [m/N] at a cell of length L of the part of the uniform line load of density
    1/L [N/m] beyond one of its edges (to infinity): the half of −N_ii of an interior cell."""
    c = (1.0 + nu) / (2.0 * math.pi * E)
    L = np.asarray(L, dtype=float)
    return c * (_G(0.0 * L, d, nu) - _G(L, d, nu) + L * _Gp_inf(d, nu)) / (L * L)


def near_field_matrix(L: float, depth, E: float, nu: float, *, ends: str = "mirror") -> np.ndarray:
    """N (…, S, S) [m/N] of S collinear cells of length L [m] along one contact line, ``depth`` (…, S) the
    reference depth d [m] at each cell (module docstring: N_ij = A_ij − δ_ij W2D/L; off-diagonal depth
    the mean of the two cells'); ``ends`` the face-end assumption (``mirror`` or ``half_space``).
    Symmetric in the last two axes."""
    if ends not in ENDS:
        raise GearmodInputError("ends", f"must be one of {', '.join(ENDS)}, got {ends!r}")
    if not (math.isfinite(L) and L > 0.0):
        raise GearmodInputError("L", f"cell length must be > 0, got {L!r}")
    d = np.asarray(depth, dtype=float)
    if not np.all(np.isfinite(d) & (d > 0.0)):
        raise GearmodInputError("depth", "reference depths must be finite and > 0")
    S = d.shape[-1]
    ii = np.arange(S)
    m = ii[None, :] - ii[:, None]  # measure − load
    dm = 0.5 * (d[..., :, None] + d[..., None, :])
    off = m != 0
    N = np.zeros(d.shape + (S,))
    mm = np.where(off, np.abs(m), 1)  # G is even: |m| makes N exactly symmetric
    N[...] = np.where(off, pair_approach(mm, L, dm, E, nu), 0.0)
    out = outside_approach(L, d, E, nu)  # (…, S)
    if ends == "half_space":
        sides = np.full(S, 2.0)
    else:
        sides = (ii > 0).astype(float) + (ii < S - 1).astype(float)
    N[..., ii, ii] = -sides * out
    return N


__all__ = ["ENDS", "near_field_matrix", "outside_approach", "pair_approach"]
