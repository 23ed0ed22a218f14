"""Study 14 diagnostic: what a fast model's coupling between slots has to carry of the 3-D reference's neighbour-tooth
blocks (issue 17 item 6; docs/REPRODUCTION.md Study 14, *What a coupling between slots has to carry*).

The reference (``--stiffness fe3d``, its cached tables: no FE solve) with every slot's own block the fast model's
(the elastic coupling, as ``s14_fe3d_population.py --slot-coupling``'s ``fast_within``), and its neighbour-tooth tables
``cross_q[T + k]`` (k ≠ 0; load on tooth 0 at profile position a, face cell j; measured on tooth k at b, cell l) as
built or transformed (:data:`VARIANTS`):

* ``as_built``: as built (``--slot-coupling``'s ``fast_within`` again, the same run's baseline);
* ``translation_invariant``: every entry the mean over the cell pairs of its offset l − j along the face, per pair of
  profile positions (:func:`translation_invariant`): the coupling a function of the distance along the face only,
  no face ends;
* ``separable``: that table's best rank-1 approximation P_k(a, b) F_k(l − j) per tooth offset (:func:`separable`): a
  profile part times a face part;
* ``toeplitz_hankel``: every neighbour block's best approximation T(l − j) + H(l + j) per pair of profile positions
  (:func:`toeplitz_hankel`): a kernel of the distance along the face plus one of the distance to the face ends (where
  the image of a load at a free end lands; the own tooth's kernel has such a part too, its images of the same kernel);
* ``separable_toeplitz_hankel``: that approximation's best rank-1 approximation over the profile pairs per tooth
  offset (:func:`separable_toeplitz_hankel`): a profile part P_k(a, b) times a face part T_k(l − j) + H_k(l + j);
* ``donor_shape``: the tables of a donor gear, another gear of the fit half with the same β and b/m
  (:func:`donor_of`), each tooth offset's block normalised by its mean and scaled by the gear's own block mean
  (:func:`donor_shape`): the donor's shape with the gear's size;
* ``spur_twin``: the neighbour-tooth tables of the gear's spur twin (:func:`twin_of`: β = 0, otherwise the same) as
  they are, on both gears of the pair (:func:`spur_twin_tables`): a spur gear's neighbour teeth, with their face ends,
  in place of the helical gear's;
* ``spur_twin_shifted``: the same moved along the face by the normal section's offset k π m_n sin β (tooth k; the sign
  of the gear's hand, as the helical tables have it: docs/REPRODUCTION.md, *The neighbour teeth*);
* ``spur_twin_translation_invariant``, ``spur_twin_toeplitz_hankel``: the twin's tables through
  :func:`translation_invariant` (no face ends) and :func:`toeplitz_hankel` (a kernel of the distance along the face
  plus one of the distance to the ends);
* ``spur_twin_uniform``: the twin's blocks each uniform over the face cells (its mean over the cell pairs, per pair of
  profile positions, ``s14_fe3d_population.neighbour_blocks_face_uniform``): a face-blind coupling of the twin's size
  and profile dependence.
* ``spur_twin_kernel``: the twin's blocks each its profile part times the fitted face kernel
  (:func:`spur_kernel_tables`: a Gaussian along the face with images at the free ends, its width from the rim and z,
  fitted on the fit half's 16 spur gears by ``studies/fit_spur_neighbour_kernel.py``, :func:`kernel_coeffs`): the
  twin's size and profile dependence with a fast face shape.

Each at the row's two loads, unmodified and relieved (k0 and PPTE), against the row's fe3d entries; the misses are
counted with the study's targets (k0 3 %, PPTE max(5 % of the unmodified PPTE, 0.1 µm)). Per gear also the
single-gear sizes (:func:`neighbour_over_own`): the mean coefficient of tooth ±1, ±2 over the mean own-tooth
coefficient, both at equal profile positions, of the gear's pinion table and of its spur twin (the same gear with
β = 0, :func:`twin_of`: an undercut spur tooth takes the spur population's shift; its table built when absent,
seconds); and
the pair's block means per slot offset, fast model and reference (``pair_block_means``, as ``--slot-coupling``'s),
of the gear and of its spur twin.

Run (the Study 14 rows in --out, as the study's other diagnostics): ``GEARMOD_CACHE=... PYTHONPATH=. python
studies/s14_neighbour_shape.py IDS|helical [--axial C,N] [--fast-face-ends on|off] [--out DIR]``; writes
``neighbour_shape<tail>.json`` in --out (tail ``_axial_C_N``, ``_ends<on|off>``). With cached tables 1.5–3 min a
gear on a core shared with other work (2026-12-18; about 50 s without the spur-twin variants); a spur twin's table
not cached adds seconds. Shipped run: ``studies/data/s14_neighbour_shape_axial_0.35_2_endson.json`` (the 12 β = 30°
gears).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import s14_fe3d_population as s14  # noqa: E402
from _common import axial_pair, write_json  # noqa: E402

NAME = "s14_neighbour_shape"
#: the reference's neighbour-tooth tables under the fast model's own blocks (module docstring)
VARIANTS = ("as_built", "translation_invariant", "separable", "toeplitz_hankel", "separable_toeplitz_hankel",
            "donor_shape", "spur_twin", "spur_twin_shifted", "spur_twin_translation_invariant",
            "spur_twin_toeplitz_hankel", "spur_twin_uniform", "spur_twin_kernel")
#: the hands of the study's helical pairs (s14_fe3d_population.spur_pair): the pinion right-hand (+1), the gear left
HANDS = (1, -1)


def _offset_classes(nf: int) -> np.ndarray:
    """(nf, nf) the offset l − j of face cells (load j, measured l), shifted to 0 .. 2 nf − 2."""
    return np.arange(nf)[None, :] - np.arange(nf)[:, None] + nf - 1


def _face_profile(block: np.ndarray) -> np.ndarray:
    """(n_a, n_b, 2 nf − 1): the mean of ``block`` [a, j, b, l] over the cell pairs of each offset l − j."""
    na, nf, nb, _ = block.shape
    D = _offset_classes(nf)
    moved = block.transpose(0, 2, 1, 3)  # (a, b, j, l)
    return np.stack([moved[:, :, D == d].mean(axis=-1) for d in range(2 * nf - 1)], axis=-1)


def _spread(F: np.ndarray, nf: int) -> np.ndarray:
    """The block [a, j, b, l] = F[a, b, l − j] of a face profile F (:func:`_face_profile`)."""
    return F[:, :, _offset_classes(nf)].transpose(0, 2, 1, 3)


def translation_invariant(cross_q: np.ndarray) -> np.ndarray:
    """``cross_q`` (2T + 1, n_a, nf, n_a, nf) [m/N] with every neighbour block (k ≠ T) the mean over the cell pairs of
    equal offset l − j, per pair of profile positions: the sum of each offset class is kept, and so is reciprocity
    between tooth offsets k and −k (C_k[a, j, b, l] = C_−k[b, l, a, j]) where the tables have it. Row T (the loaded
    tooth, NaN in the tables) is left as it is."""
    C = np.array(cross_q, dtype=float, copy=True)
    T, nf = (C.shape[0] - 1) // 2, C.shape[2]
    for k in range(C.shape[0]):
        if k != T:
            C[k] = _spread(_face_profile(C[k]), nf)
    return C


def separable(cross_q: np.ndarray) -> np.ndarray:
    """:func:`translation_invariant` with each neighbour block's face profile F[a, b, d] replaced by its best rank-1
    approximation P(a, b) F(d) (the first singular triple of F reshaped (n_a n_b, 2 nf − 1)). Reciprocity is kept:
    the profile of offset −k is offset k's with rows and columns permuted, and so is its first singular triple."""
    C = np.array(cross_q, dtype=float, copy=True)
    T, nf = (C.shape[0] - 1) // 2, C.shape[2]
    for k in range(C.shape[0]):
        if k != T:
            F = _face_profile(C[k])
            U, s, Vt = np.linalg.svd(F.reshape(-1, F.shape[-1]), full_matrices=False)
            C[k] = _spread((s[0] * np.outer(U[:, 0], Vt[0])).reshape(F.shape), nf)
    return C


def toeplitz_hankel(cross_q: np.ndarray) -> np.ndarray:
    """``cross_q`` (2T + 1, n_a, nf, n_a, nf) [m/N] with every neighbour block (k ≠ T) replaced, per pair of profile
    positions (a, b), by its least-squares approximation T_ab(l − j) + H_ab(l + j) over the face cells (j load, l
    measured): a Toeplitz part, a function of the distance along the face, plus a Hankel part, a function of the
    distance of the load's image at a face end (l + j: the lower end; a function of l + j also serves the upper end,
    2 nf − 2 − (l + j)). The basis is closed under j ↔ l, so reciprocity between k and −k is kept; a table of that form
    is unchanged (the minimum-norm solution only splits a constant between the parts)."""
    C = np.array(cross_q, dtype=float, copy=True)
    T, na, nf = (C.shape[0] - 1) // 2, C.shape[1], C.shape[2]
    j, l_ = np.meshgrid(np.arange(nf), np.arange(nf), indexing="ij")
    X = np.zeros((nf * nf, 4 * nf - 2))
    rows = np.arange(nf * nf)
    X[rows, (l_ - j).ravel() + nf - 1] = 1.0
    X[rows, (l_ + j).ravel() + 2 * nf - 1] = 1.0
    P = X @ np.linalg.pinv(X)  # the projection onto the Toeplitz + Hankel matrices
    for k in range(C.shape[0]):
        if k != T:
            Y = C[k].transpose(1, 3, 0, 2).reshape(nf * nf, na * na)  # rows (j, l), columns (a, b)
            C[k] = (P @ Y).reshape(nf, nf, na, na).transpose(2, 0, 3, 1)
    return C


def separable_toeplitz_hankel(cross_q: np.ndarray) -> np.ndarray:
    """:func:`toeplitz_hankel` with each neighbour block [a, j, b, l] replaced by its best rank-1 approximation over the
    profile pairs (a, b) against the cell pairs (j, l) (the first singular triple): P(a, b) G(j, l), G of the Toeplitz
    + Hankel form (the right singular vector lies in the block's row space, which is of that form). Reciprocity is
    kept: offset −k's matrix is offset k's with rows and columns permuted, and so is its first singular triple."""
    C = toeplitz_hankel(cross_q)
    T, na, nf = (C.shape[0] - 1) // 2, C.shape[1], C.shape[2]
    for k in range(C.shape[0]):
        if k != T:
            Y = C[k].transpose(0, 2, 1, 3).reshape(na * na, nf * nf)  # rows (a, b), columns (j, l)
            U, s, Vt = np.linalg.svd(Y, full_matrices=False)
            C[k] = (s[0] * np.outer(U[:, 0], Vt[0])).reshape(na, na, nf, nf).transpose(0, 2, 1, 3)
    return C


def donor_shape(cross_q: np.ndarray, donor_cross_q: np.ndarray) -> np.ndarray:
    """``cross_q``'s neighbour blocks with the shape of ``donor_cross_q``'s at the same tooth offset k − T (aligned
    by offset: the two tables may have other T), each scaled so that its mean is ``cross_q``'s: the donor's shape,
    the gear's own size. A tooth offset the donor does not have, or whose mean is not positive in either table,
    keeps the gear's own block. Refuses (ValueError) tables over other flank grids."""
    C = np.array(cross_q, dtype=float, copy=True)
    D = np.asarray(donor_cross_q, dtype=float)
    if C.shape[1:] != D.shape[1:]:
        raise ValueError(f"the donor's flank grid {D.shape[1:]} is not the gear's {C.shape[1:]}")
    T, Td = (C.shape[0] - 1) // 2, (D.shape[0] - 1) // 2
    for k in range(-T, T + 1):
        if k == 0 or abs(k) > Td:
            continue
        own, don = float(C[T + k].mean()), float(D[Td + k].mean())
        if own > 0.0 and don > 0.0:
            C[T + k] = D[Td + k] * (own / don)
    return C


def spur_twin_tables(cross_q: np.ndarray, z_edges_m, twin_cross_q: np.ndarray, twin_z_edges_m, *,
                     shift_m: float = 0.0) -> np.ndarray:
    """``cross_q`` (2T + 1, n_a, nf, n_a, nf) [m/N] with every neighbour block (k ≠ T) the spur twin's at the same tooth
    offset k (aligned by offset: the tables may have other T; an offset the twin does not have is 0), at equal profile
    indices (the two tables' profile grids span their own active flanks), moved along the face by k ``shift_m`` [m]:
    entry [a, j, b, l] = twin[a, z_j + k s/2, b, z_l − k s/2] (bilinear in the cell centres, clamped at the first and
    last cell), so the response to a load at z_j is centred at z_j + k s where the twin's is at z_j, and reciprocity
    (C_k[a, j, b, l] = C_−k[b, l, a, j]) is kept. Refuses (ValueError) tables over other face cells or profile
    counts."""
    C = np.array(cross_q, dtype=float, copy=True)
    D = np.asarray(twin_cross_q, dtype=float)
    ze, zt = np.asarray(z_edges_m, dtype=float), np.asarray(twin_z_edges_m, dtype=float)
    if C.shape[1:] != D.shape[1:] or ze.shape != zt.shape or not np.allclose(ze, zt, rtol=0.0, atol=1e-12):
        raise ValueError(f"the twin's flank grid {D.shape[1:]} (face edges {zt.round(6).tolist()}) is not the "
                         f"gear's {C.shape[1:]} ({ze.round(6).tolist()})")
    T, Td, nf = (C.shape[0] - 1) // 2, (D.shape[0] - 1) // 2, C.shape[2]
    zc = 0.5 * (ze[1:] + ze[:-1])
    cells = np.arange(nf)

    def weights(zq):  # (nf, nf): row i the interpolation weights of the cells at zq[i]
        x = np.clip(np.interp(zq, zc, cells), 0.0, nf - 1.0)
        i0 = np.minimum(np.floor(x).astype(int), nf - 2)
        W = np.zeros((nf, nf))
        W[cells, i0] = 1.0 - (x - i0)
        W[cells, i0 + 1] += x - i0
        return W

    for k in range(-T, T + 1):
        if k == 0:
            continue
        if abs(k) > Td:
            C[T + k] = 0.0
            continue
        Wj, Wl = weights(zc + k * shift_m / 2.0), weights(zc - k * shift_m / 2.0)
        C[T + k] = np.einsum("jp,apbq,lq->ajbl", Wj, D[Td + k], Wl)
    return C


def profile_face_parts(block: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(P [n_a, n_b], G [nf, nf]) of a neighbour block [a, j, b, l]: the first singular triple of the block reshaped
    (profile pairs (a, b), cell pairs (j, l)), scaled so that G's mean row sum is 1 (G the face shape, P the size
    per pair of profile positions: P[a, b] G[j, l] ≈ block[a, j, b, l]). The sign is the one with G's sum
    positive."""
    na, nf = block.shape[0], block.shape[1]
    Y = block.transpose(0, 2, 1, 3).reshape(na * na, nf * nf)
    U, s, Vt = np.linalg.svd(Y, full_matrices=False)
    G = Vt[0].reshape(nf, nf)
    scale = G.sum() / nf
    return (s[0] * scale * U[:, 0]).reshape(na, na), G / scale


def spur_kernel_tables(cross_q: np.ndarray, z_edges_m, module_m: float, z: int, rim_modules: float,
                       coeffs: dict) -> np.ndarray:
    """``cross_q`` (2T + 1, n_a, nf, n_a, nf) [m/N] of a spur gear with every neighbour block (k ≠ T)
    P_k(a, b) G_k(j, l): its own profile part (:func:`profile_face_parts`, the size) times the fitted face kernel
    (gearmod.compliance.face_coupling.neighbour_image_kernel with σ = neighbour_kernel_sigma × ``module_m`` and the
    weight w of ``coeffs[str(min(|k|, 2))]``, the block ``neighbour_kernel``'s classes; the tooth after next and
    beyond take the class 2 kernel, an assumption). The row T (the loaded tooth) is left as it is."""
    from gearmod.compliance.face_coupling import neighbour_image_kernel, neighbour_kernel_sigma

    C = np.array(cross_q, dtype=float, copy=True)
    T = (C.shape[0] - 1) // 2
    ze = np.asarray(z_edges_m, dtype=float) / float(module_m)
    for k in range(-T, T + 1):
        if k == 0:
            continue
        if not np.any(C[T + k]):  # an offset the tables do not have (spur_twin_tables: 0)
            continue
        c = coeffs[str(min(abs(k), 2))]
        P, _ = profile_face_parts(C[T + k])
        G = neighbour_image_kernel(ze, neighbour_kernel_sigma(c, z, rim_modules), float(c["w"]))
        C[T + k] = P[:, None, :, None] * G[None, :, None, :]
    return C


def kernel_coeffs() -> dict:
    """The fitted classes of the shipped block ``neighbour_kernel`` (gearmod/compliance/data/face_coupling.json,
    studies/fit_spur_neighbour_kernel.py): {"1": {a, b, c, w, …}, "2": …}."""
    from gearmod.compliance import face_coupling

    return face_coupling.data()["neighbour_kernel"]["classes"]


def twin_of(p: dict) -> tuple[dict, str | None]:
    """(the spur twin of helical gear ``p``, a note or None): the same gear with β = 0; when the geometry refuses its
    shift (undercut: the spur tooth has fewer virtual teeth than the helical one's z/cos³β), the shift the spur
    population gives that z, h_f and lattice level (``s14_fe3d_population.spur_shift``), with a note saying so."""
    from gearmod.errors import GearmodInputError
    from gearmod.geometry import pair_geometry

    twin = dict(p, beta_deg=0.0)
    try:
        pair_geometry(s14.spur_pair(twin))
        return twin, None
    except GearmodInputError as exc:
        x = s14.spur_shift(int(p["z"]), float(p["hf"]), float(p.get("x_level", p["x"])))
        return dict(twin, x=x), (f"x = {p['x']:g} refused ({exc}); the spur population's shift x = {x:g} for z "
                                 f"{p['z']}, h_f {p['hf']:g} m")


def neighbour_over_own(tab) -> dict:
    """Single-gear sizes of a 3-D table (gearmod.compliance.fe3d.SegmentInfluence): for tooth offsets k = ±1, ±2 (the
    ones it has) the mean of ``cross_q[T + k, a, j, a, l]`` over profile positions a and cell pairs (j, l), over the
    same mean of the own tooth's ``self_q[a, j, a, l]`` (keys ``"-2"`` … ``"2"``): how much 1 N spread over the face
    at one profile position moves the neighbour tooth against the loaded one."""
    na = tab.self_q.shape[0]
    ii = np.arange(na)
    own = float(tab.self_q[ii, :, ii, :].mean())
    T = tab.T
    return {str(k): float(tab.cross_q[T + k][ii, :, ii, :].mean()) / own for k in (-2, -1, 1, 2) if abs(k) <= T}


def donor_of(p: dict, pop: list, done: dict) -> dict | None:
    """The donor of gear ``p`` for ``donor_shape``: the first gear of the fit half (by index) other than ``p`` with the
    same β and b/m and a finished row in ``done``; None when there is none (the variant is then left out)."""
    for q in pop:
        row = done.get(s14.pop_id(q))
        if (q["i"] != p["i"] and q["half"] == "fit" and row is not None and "error" not in row
                and q.get("beta_deg", 0.0) == p.get("beta_deg", 0.0) and q["b_over_m"] == p["b_over_m"]):
            return q
    return None


def _symmetric_ends(tabs) -> tuple:
    """The (pinion, gear) 3-D tables with their own tooth's face ends made alike (``--slot-coupling``'s reference)."""
    return tuple(dataclasses.replace(t, self_q=s14.tooth_block_symmetric_ends(t.self_q)) for t in tabs)


def _pair_means(pair, S: int, tabs, row: dict) -> dict:
    """``s14.pair_block_means`` of ``pair`` (the elastic coupling; the reference with ``tabs``, face ends made alike,
    as ``--slot-coupling``) with the fast model's wind-up ``shared_m_per_N`` [m/N]."""
    from gearmod.contact import ContactModel, ContactSettings

    ref_at = s14.references_at(pair, S, {"symmetric_ends": _symmetric_ends(tabs)}, "symmetric_ends")
    means, shared = s14.pair_block_means(ContactModel(pair, ContactSettings(slices=S, face_coupling="elastic")),
                                         ref_at, row)
    return {**means, "shared_m_per_N": shared}


def _twin(p: dict, S: int, row: dict):
    """(the spur twin's 3-D tables or None, :func:`neighbour_over_own`, :func:`_pair_means`, its note) of gear ``p``
    (:func:`twin_of`); the sizes ``{"refused": reason}`` when even the population's shift is refused
    (gearmod.errors.GearmodInputError)."""
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.errors import GearmodInputError

    twin, note = twin_of(p)
    try:
        pair = s14.spur_pair(twin)
        tabs = fe3d_pair.fe3d_tables(ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d")))
    except GearmodInputError as exc:
        return None, {"refused": str(exc)}, {"refused": str(exc)}, note
    return tabs, neighbour_over_own(tabs[0]), _pair_means(pair, S, tabs, {"id": f"{row['id']} (spur twin)"}), note


def neighbour_shape(p: dict, row: dict, donor: tuple[dict, dict] | None) -> dict:
    """The variants (module docstring) of helical gear ``p`` with its Study 14 ``row``; ``donor`` (population entry,
    row) for ``donor_shape`` or None. The fast model is the process's (``face_coupling``'s overrides)."""
    from gearmod.compliance import fe3d_pair
    from gearmod.contact import ContactModel, ContactSettings

    pair = s14.spur_pair(p)
    S = int(row["slices"])
    tabs = fe3d_pair.fe3d_tables(ContactModel(pair, ContactSettings(slices=S, stiffness="fe3d")))
    tables = {"as_built": tabs,
              "translation_invariant": tuple(dataclasses.replace(t, cross_q=translation_invariant(t.cross_q))
                                             for t in tabs),
              "separable": tuple(dataclasses.replace(t, cross_q=separable(t.cross_q)) for t in tabs),
              "toeplitz_hankel": tuple(dataclasses.replace(t, cross_q=toeplitz_hankel(t.cross_q)) for t in tabs),
              "separable_toeplitz_hankel": tuple(dataclasses.replace(t, cross_q=separable_toeplitz_hankel(t.cross_q))
                                                 for t in tabs)}
    if donor is not None:
        if int(donor[1]["slices"]) != S:
            raise RuntimeError(f"{row['id']}: the donor {donor[1]['id']} has {donor[1]['slices']} slices, not {S}")
        dtabs = fe3d_pair.fe3d_tables(ContactModel(s14.spur_pair(donor[0]), ContactSettings(slices=S,
                                                                                             stiffness="fe3d")))
        tables["donor_shape"] = tuple(dataclasses.replace(t, cross_q=donor_shape(t.cross_q, d.cross_q))
                                      for t, d in zip(tabs, dtabs, strict=True))
    twin_tabs, twin_sizes, twin_means, twin_note = _twin(p, S, row)
    if twin_tabs is not None:
        tw = twin_tabs[0]  # pinion = gear: one table
        shift = np.pi * pair.pinion.module_m * np.sin(np.radians(float(p["beta_deg"])))  # π m_n sin β [m]

        def from_twin(shift_m=0.0, then=None):
            out_ = []
            for t, hand in zip(tabs, HANDS, strict=True):
                C = spur_twin_tables(t.cross_q, t.z_edges_m, tw.cross_q, tw.z_edges_m, shift_m=hand * shift_m)
                out_.append(dataclasses.replace(t, cross_q=C if then is None else then(C)))
            return tuple(out_)

        tables.update(spur_twin=from_twin(), spur_twin_shifted=from_twin(shift),
                      spur_twin_translation_invariant=from_twin(then=translation_invariant),
                      spur_twin_toeplitz_hankel=from_twin(then=toeplitz_hankel),
                      spur_twin_uniform=from_twin(then=s14.neighbour_blocks_face_uniform),
                      spur_twin_kernel=from_twin(then=lambda C: spur_kernel_tables(
                          C, tabs[0].z_edges_m, pair.pinion.module_m, int(p["z"]), float(p["sR"]), kernel_coeffs())))
    ref_at = s14.references_at(pair, S, tables, "as_built")
    el = ContactModel(pair, ContactSettings(slices=S, face_coupling="elastic"))
    parts = s14._elastic_parts_in_matrix(el, row, ref_at)
    out = {"id": row["id"], "half": row["half"], "beta_deg": float(row.get("beta_deg", 0.0)),
           "b_over_m": row.get("b_over_m"), "slices": S, "donor": None if donor is None else donor[1]["id"],
           "spur_twin_note": twin_note,
           "single_gear": {"helical": neighbour_over_own(tabs[0]), "spur_twin": twin_sizes},
           "pair_block_means": {"helical": _pair_means(pair, S, tabs, row), "spur_twin": twin_means},
           "variants": {}}
    for name in VARIANTS:
        if name not in tables:
            out["variants"][name] = None
            continue
        out["variants"][name] = s14._slot_coupling_fast(
            pair, S, row, lambda Cf, sh, idx, M, name=name: s14.fast_within_slots(Cf, ref_at(idx, M, name)[1], S, sh),
            parts)
    return out


def misses(rows: dict, results: list[dict]) -> dict:
    """:func:`s14_fe3d_population.target_misses` of every variant (:data:`VARIANTS`)."""
    return s14.target_misses(rows, results, VARIANTS)


def main(argv=None) -> int:
    from gearmod.compliance import face_coupling

    ap = argparse.ArgumentParser(prog=f"studies/{NAME}.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=None, help=f"the Study 14 folder with its rows.jsonl, where the result is written "
                                                f"(default studies/out/{s14.NAME})")
    ap.add_argument("gears", metavar="IDS|helical",
                    help="population indices of helical gears with a Study 14 row in --out ('helical': all)")
    ap.add_argument("--axial", default=None, metavar="C,N", help="the fast model's helical axial factor (C, n)")
    ap.add_argument("--fast-face-ends", choices=("on", "off"), default=None,
                    help="the fast model with (on: the fitted a, o of face_coupling.json helical_face_ends) or without "
                         "(off) the acute and obtuse face ends (default: the shipped choice, off)")
    args = ap.parse_args(argv)
    axial = axial_pair(ap, args.axial) if args.axial else None  # checked before the rows are read
    out, pop, done, ids = s14._diagnostic_run(args, ap, "IDS", args.gears)
    spur = [str(i) for i in ids if not pop[i].get("beta_deg")]
    if spur:
        ap.error(f"IDS: {', '.join(spur)} {'is a spur gear' if len(spur) == 1 else 'are spur gears'}; "
                 "this diagnostic is of helical pairs")
    keep = face_coupling.AXIAL_OVERRIDE, face_coupling.FACE_ENDS_OVERRIDE
    try:
        if axial is not None:
            face_coupling.AXIAL_OVERRIDE = axial
        if args.fast_face_ends:
            face_coupling.FACE_ENDS_OVERRIDE = (face_coupling.fitted_face_end_coefficients()
                                                if args.fast_face_ends == "on" else (0.0, 0.0))
        res = []
        for p, row in s14._finished(ids, pop, done):
            d = donor_of(p, pop, done)
            res.append(neighbour_shape(p, row, None if d is None else (d, done[s14.pop_id(d)])))
            print(json.dumps({"id": row["id"][:3], "donor": None if d is None else res[-1]["donor"][:3],
                              "single_gear": res[-1]["single_gear"],
                              **s14._higher_load_ppte(row, {k: v for k, v in res[-1]["variants"].items() if v})}),
                  flush=True)
    finally:
        face_coupling.AXIAL_OVERRIDE, face_coupling.FACE_ENDS_OVERRIDE = keep
    counts = misses(done, res)
    print(json.dumps({"misses (fit, held-out)": {k: [v["fit"], v["held-out"]] for k, v in counts.items()}}))
    tail = s14._fast_options_tail(args)
    write_json(out / f"neighbour_shape{tail}.json", {
        "study": NAME, "variants": list(VARIANTS), "fast_options": {"axial": args.axial,
                                                                    "fast_face_ends": args.fast_face_ends},
        "misses": counts, "rows": res})
    return 0


if __name__ == "__main__":
    sys.exit(main())
