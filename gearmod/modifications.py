"""Profile modifications as material removal and separations along the line of action.

docs/theory.md#profile-modifications. A modification is material removed normal to the involute; along the line
of action it appears as an initial separation. For a contacting pair the separation is
the sum of the pinion and gear amounts at the two contact points.

- tip relief from roll angle ε_ts to the tip ε_tip: C_a u^k, u = (ε − ε_ts)/(ε_tip − ε_ts);
- root relief from ε_rs down to ε_re: C_f u^k, u = (ε_rs − ε)/(ε_rs − ε_re), C_f below ε_re;
- k = 1 linear, k = 2 parabolic; a zero-length relief is no relief;
- lead crowning C_b (2ζ/b)², ζ the face position from the gear's own face centre.

The design row (the kernel's input) holds, per gear (pinion first), six SI numbers; the
layout is defined once in :mod:`gearmod.design_batch`.
"""

from __future__ import annotations

import numpy as np

from .design_batch import GEAR_FIELDS as ROW_FIELDS  # noqa: F401 - re-exported; the layout is design_batch's
from .design_batch import N_GEAR_FIELDS, ROW_LENGTH, DesignBatch
from .errors import GearmodInputError
from .spec import GearModifications, Modifications, Relief


def tip_relief(eps, start_rad: float, mag_m: float, tip_rad: float, kind: int):
    """Tip relief amount [m] at roll angles ``eps`` [rad] (zero below the start)."""
    eps = np.asarray(eps, dtype=float)
    length = tip_rad - start_rad
    if length <= 0.0 or mag_m == 0.0:
        return np.zeros_like(eps)
    uu = np.clip((eps - start_rad) / length, 0.0, 1.0)
    return mag_m * uu**kind


def root_relief(eps, start_rad: float, mag_m: float, end_rad: float, kind: int):
    """Root relief amount [m] at roll angles ``eps`` [rad] (full magnitude below the end)."""
    eps = np.asarray(eps, dtype=float)
    length = start_rad - end_rad
    if length <= 0.0 or mag_m == 0.0:
        return np.zeros_like(eps)
    uu = np.clip((start_rad - eps) / length, 0.0, 1.0)
    return mag_m * uu**kind


def crowning(face_pos_m, crown_m: float, face_width_m: float):
    """Lead crowning removal [m] at face positions measured from the face centre [m]."""
    zz = np.asarray(face_pos_m, dtype=float)
    return crown_m * (2.0 * zz / face_width_m) ** 2


def gear_row(m: GearModifications, roll_tip_rad: float, roll_form_rad: float) -> tuple[list[float], int, int]:
    """Six-number row and the two kinds of one gear's modifications (absent relief = none)."""
    tip, root = m.tip, m.root
    ts, ta, tk = (tip.start_roll_rad, tip.magnitude_m, tip.kind) if tip else (roll_tip_rad, 0.0, 1)
    if root:
        end = root.end_roll_rad if root.end_roll_rad is not None else roll_form_rad
        rs, rm, rk = root.start_roll_rad, root.magnitude_m, root.kind
    else:
        rs, rm, end, rk = roll_form_rad, 0.0, roll_form_rad, 1
    return [ts, ta, rs, rm, end, m.crowning_m], tk, rk


def design_row(mods: Modifications | None, geo) -> tuple[np.ndarray, np.ndarray]:
    """Kernel row (12,) and kinds (4,) of a design; ``geo`` is a PairGeometry."""
    mods = mods or Modifications()
    rp, tkp, rkp = gear_row(mods.pinion, geo.pinion.roll_tip_rad, geo.pinion.roll_form_rad)
    rg, tkg, rkg = gear_row(mods.gear, geo.gear_.roll_tip_rad, geo.gear_.roll_form_rad)
    return np.array(rp + rg, dtype=float), np.array([tkp, rkp, tkg, rkg], dtype=np.int64)


def row_to_modifications(row, kinds, label: str = "design") -> Modifications:
    """Inverse of :func:`design_row` (reliefs always present, possibly of zero magnitude)."""
    row = np.asarray(row, dtype=float)
    if row.shape != (ROW_LENGTH,):
        raise GearmodInputError("design", f"a design row has {ROW_LENGTH} numbers, got shape {row.shape}")
    gm = []
    for g in range(2):
        ts, ta, rs, rm, re, cb = (float(v) for v in row[g * N_GEAR_FIELDS: (g + 1) * N_GEAR_FIELDS])
        gm.append(GearModifications(
            tip=Relief(int(kinds[2 * g]), ts, ta),
            root=Relief(int(kinds[2 * g + 1]), rs, rm, re),
            crowning_m=cb,
        ))
    return Modifications(gm[0], gm[1], label)


def profile_removal(eps, m: GearModifications, roll_tip_rad: float, roll_form_rad: float):
    """Tip + root relief of one gear at roll angles ``eps`` [m]."""
    row, tk, rk = gear_row(m, roll_tip_rad, roll_form_rad)
    ts, ta, rs, rm, re, _ = row
    return tip_relief(eps, ts, ta, roll_tip_rad, tk) + root_relief(eps, rs, rm, re, rk)


def random_designs(geo, baseline, n: int, seed: int):
    """n seeded random designs (a :class:`~gearmod.design_batch.DesignBatch`) around ``baseline``.

    Per gear: tip relief from a uniform roll between the pitch point and the tip, magnitude 0–40 µm;
    root relief from a uniform roll between the form point and the pitch point down to the form point,
    0–40 µm; crowning 0–20 µm; relief kinds from ``baseline``. The sample the kernel tests and
    benchmarks share (tests/unit/test_kernel_parity.py, test_threads.py, studies/benchmarks/bench_kernel.py).
    """
    rng = np.random.default_rng(seed)
    ra = geo.roll_angles()
    row0, kinds = design_row(baseline, geo)
    batch = DesignBatch.of(np.tile(row0, (n, 1)), kinds)
    for w in ("pinion", "gear"):
        gg, v = geo.gear(w), getattr(batch, w)
        v.tip_start_roll_rad = rng.uniform(ra[w]["pitch"], ra[w]["tip"], n)
        v.tip_mag_m = rng.uniform(0.0, 40e-6, n)
        v.root_end_roll_rad = gg.roll_form_rad
        v.root_start_roll_rad = rng.uniform(gg.roll_form_rad, ra[w]["pitch"], n)
        v.root_mag_m = rng.uniform(0.0, 40e-6, n)
        v.crowning_m = rng.uniform(0.0, 20e-6, n)
    return batch
