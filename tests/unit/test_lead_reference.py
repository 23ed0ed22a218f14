"""The lead separation is counted from the faces' first touch: its minimum over the common face
(docs/theory.md#helical-geometry, *Lead modifications and misalignment*; the kernel's _lead_min, the twin's lead_min).

Before 2026-12-18 each lead term (misalignment, each gear's helix slope) carried its own constant so that *it* was
zero at its own minimum; when the terms oppose each other, or crowning meets a misalignment, the sum's minimum is
above zero and the STE carried that free play: a misalignment cancelled by a pinion helix slope gave the aligned PPTE
but k0 123 instead of 253 N/um on kahraman1997 (found by a physics-invariant sweep).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gearmod import _lsa_twin as twin
from gearmod.analysis import analyze
from gearmod.contact import ContactModel, ContactSettings
from gearmod.design_batch import N_GEAR_FIELDS as ROW_FIELDS
from gearmod.modifications import GearModifications, Modifications
from gearmod.spec import load_case


def with_misalignment(pair, fma_m):
    return dataclasses.replace(pair, misalignment_m=fma_m)


def _k0_ste(pair, mods=None):
    d = analyze(pair, mods, settings=ContactSettings(samples=16), slice_check=False)
    return d["k0_N_per_m"], d["ste_mean_um"], d["ppte_um"]


def test_a_cancelled_misalignment_is_the_aligned_pair():
    # spur kahraman1997 (equal faces): f_ma = +20 um and a pinion helix slope of -20 um leave every slice's separation
    # the aligned one; k0, the STE and the PPTE are the aligned pair's (1e-9 relative: rounding only)
    base = load_case("kahraman1997")
    k0, ste, ppte = _k0_ste(base, Modifications())
    mods = Modifications(GearModifications(helix_slope_m=-20e-6), GearModifications())
    k1, ste1, ppte1 = _k0_ste(with_misalignment(base, 20e-6), mods)
    assert k1 == pytest.approx(k0, rel=1e-9) and ste1 == pytest.approx(ste, rel=1e-9)
    assert ppte1 == pytest.approx(ppte, rel=1e-9)


def test_equal_slopes_on_both_helical_gears_change_nothing():
    # helical28x45: the gears have opposite hands, so equal helix slopes per face width on both gears cancel
    # (pinion 20 um over 32 mm, gear 18.75 um over 30 mm): the unmodified pair's k0 and STE (was k0 224 vs 542 N/um)
    pair = load_case("helical28x45")
    k0, ste, ppte = _k0_ste(pair, Modifications())
    mods = Modifications(GearModifications(helix_slope_m=20e-6), GearModifications(helix_slope_m=18.75e-6))
    k1, ste1, ppte1 = _k0_ste(pair, mods)
    assert k1 == pytest.approx(k0, rel=1e-9) and ste1 == pytest.approx(ste, rel=1e-9)
    assert ppte1 == pytest.approx(ppte, rel=1e-9)


def _lead_on_grid(lf, row, kinds, kargs, h, n=200001):
    lo, hi, o1, o2, a, c = lf
    z = np.linspace(lo, hi, n)
    P1, P2 = row[None, :ROW_FIELDS], row[None, ROW_FIELDS:]
    return (twin._lead_gear(z - o1, P1, kargs[2], int(kinds[4]), h)
            + twin._lead_gear(z - o2, P2, kargs[3], int(kinds[5]), -h))[0] + a * z + c


@pytest.mark.parametrize("seed", range(6))
def test_lead_min_is_the_minimum_over_the_face(seed):
    # random lead designs (crowning, end reliefs of either kind, helix slopes) on unequal, offset faces with a
    # misalignment: the closed-form minimum equals a 200 001-point grid's to the grid's resolution (the function's
    # slope times half a grid step, < 1e-12 m here), and it is never above it
    rng = np.random.default_rng(seed)
    b1, b2 = 32e-3, 30e-3
    off = rng.uniform(-1e-3, 1e-3, 2)
    lf = np.array([-14e-3, 14e-3, off[0], off[1], rng.uniform(-1, 1) * 40e-6 / 28e-3, 20e-6])
    row = np.zeros(2 * ROW_FIELDS)
    for g, b in ((0, b1), (1, b2)):
        o = g * ROW_FIELDS
        row[o + 5] = rng.uniform(0, 20e-6)  # crowning
        row[o + 6], row[o + 7] = rng.uniform(0, 15e-6), rng.uniform(0, 0.3 * b)  # end I
        row[o + 8], row[o + 9] = rng.uniform(0, 15e-6), rng.uniform(0, 0.3 * b)  # end II
        row[o + 10] = rng.uniform(-25e-6, 25e-6)  # helix slope
    kinds = np.array([1, 1, 1, 1, int(rng.integers(1, 3)), int(rng.integers(1, 3))])
    kargs = np.array([0.5, 0.5, b1, b2])
    h = float(rng.choice([-1.0, 1.0]))
    grid = _lead_on_grid(lf, row, kinds, kargs, h).min()
    got = twin.lead_min(lf, row[None, :], kinds, kargs, h)[0]
    assert got <= grid + 1e-15 and got == pytest.approx(grid, abs=1e-12)


def test_kernel_and_twin_count_the_lead_from_the_same_minimum():
    # tractor28x43 is crowned; with a misalignment the crowning's and the misalignment's zeros are at different face
    # positions, so the minimum of the sum is above both: the compiled kernel and the NumPy twin agree to rounding
    pair = with_misalignment(load_case("tractor28x43"), 40e-6)
    m = ContactModel(pair, ContactSettings(samples=16))
    rows, kinds = m.rows_of(pair.baseline)
    a = m.evaluate_rows(rows, kinds, backend="cython")
    b = m.evaluate_rows(rows, kinds, backend="numpy")
    assert a.k_mean_N_per_m[0] == pytest.approx(b.k_mean_N_per_m[0], rel=1e-12)
    md = m.mesh_data(16)
    ref = twin.lead_min(md.lead_frame_m, rows, kinds, m.kernel_args, md.hand_sign)[0]
    assert ref > 5e-6  # a free play of more than 5 um was counted in the STE before
