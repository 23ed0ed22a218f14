"""Partial fine data of the full-matrix models (gearmod.engine.PartialFullMatrix, ContactModel._run).

In converged mode the kernel refines each design's STE extrema by golden section inside brackets of one coarse
interval either side of its best coarse local extrema, so a full-matrix model (``face_coupling="elastic"``,
``stiffness="fe3d"``) builds its (slots·slices)² spring matrices only there. These tests check that the results are
those of the whole fine grid bit for bit, that the kernel never reads a position left unbuilt, that a single design
builds a small part of the grid, and that the refusals still name the option.
"""
from __future__ import annotations

import numpy as np
import pytest

from gearmod import engine, limits
from gearmod.contact import ContactModel, ContactSettings
from gearmod.errors import GearmodInputError
from gearmod.spec import load_case

FIELDS = ("ppte_m", "k_mean_N_per_m", "ste_max_m", "ste_min_m", "ste_mean_m", "max_pressure_Pa", "status",
          "ste_harmonics_m", "k_harmonics_N_per_m", "extended_load_fraction")


def _evaluate(case, monkeypatch, partial, rows_fn=None, **settings):
    monkeypatch.setattr(engine, "PARTIAL_FINE", partial)
    m = ContactModel(load_case(case), ContactSettings(**settings))
    rows, kinds = m.rows_of(None) if rows_fn is None else rows_fn(m)
    return m, m.evaluate_rows(rows, kinds)


def _equal(a, b):
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert np.array_equal(x, y), (f, x, y)


@pytest.mark.parametrize("case", ["kahraman1997", "helical28x45"])
def test_elastic_partial_fine_equals_the_whole_grid(case, monkeypatch):
    """One design, elastic face coupling, converged: every result field equal bit for bit with and without the
    partial fine data, and the partial grid built at fewer than a third of the fine positions (measured 9–19 %)."""
    m0, full = _evaluate(case, monkeypatch, False, slices=10, face_coupling="elastic")
    m1, part = _evaluate(case, monkeypatch, True, slices=10, face_coupling="elastic")
    _equal(full, part)
    p = m1._partial_fine()
    assert p is not None and 0.0 < p.filled.mean() < 1.0 / 3.0
    # switched off: the whole grid, as before (no partial entry; the full fine data in the cache)
    assert ("elastic_mesh_partial", engine.CONVERGED_FINE) not in m0.cache
    assert ("elastic_mesh", engine.CONVERGED_FINE) in m0.cache


@pytest.mark.parametrize("n", [2, 4])
def test_partial_fine_batches_equal_the_whole_grid(n, monkeypatch, tip_relief_batch):
    """Batches below and above the fill-everything threshold (3 designs at 64/4096 positions): equal results."""
    def rows(m):
        return tip_relief_batch(m, n)

    _, full = _evaluate("tractor28x43", monkeypatch, False, rows, slices=8, face_coupling="elastic")
    m1, part = _evaluate("tractor28x43", monkeypatch, True, rows, slices=8, face_coupling="elastic")
    _equal(full, part)
    p = m1._partial_fine()
    assert (p.filled.mean() < 1.0) == (n < 3)
    # a second call on the same model reuses what is built and gives the same results again
    again = m1.evaluate_rows(*tip_relief_batch(m1, n))
    _equal(full, again)


def test_kernel_never_reads_an_unbuilt_position(monkeypatch):
    """The positions left unbuilt are poisoned with NaN (a test-only fill): the converged results stay finite and
    equal to the whole grid's, so the golden search stayed inside golden_positions' brackets."""
    from gearmod.compliance import fe3d_pair

    _, full = _evaluate("helical28x45", monkeypatch, False, slices=10, face_coupling="elastic")

    def nan_zeros(M, n, field):
        return np.full((M, n, n), np.nan)

    monkeypatch.setattr(fe3d_pair, "_zeros_c_full", nan_zeros)
    m1, part = _evaluate("helical28x45", monkeypatch, True, slices=10, face_coupling="elastic")
    p = m1._partial_fine()
    assert np.isnan(p.mesh.C_full[~p.filled]).all() and p.filled.mean() < 0.5
    assert np.isfinite(part.ppte_m).all()
    _equal(full, part)


def test_golden_positions_are_the_brackets_of_the_best_extrema():
    """Two designs, a sine and a shifted sine over 8 coarse samples, 64 fine: the brackets k*·8 ± 8 around each
    design's coarse maximum and minimum, cyclic, once each."""
    M, Mf = 8, 64
    k = np.arange(M)
    ste = np.vstack([np.sin(2 * np.pi * k / M), np.sin(2 * np.pi * (k - 1) / M)])
    got = engine.golden_positions(ste, Mf)
    want = set()
    for kstar in (2, 6, 3, 7):  # maxima at 2 and 3, minima at 6 and 7
        want |= {(kstar * 8 + d) % Mf for d in range(-8, 9)}
    assert set(got.tolist()) == want and np.all(np.diff(got) > 0)


def test_partial_fine_refusal_names_the_option(monkeypatch):
    """The memory guard counts the positions built: a limit below one bracket's matrices refuses, naming
    --face-coupling, before anything is built."""
    monkeypatch.setattr(limits, "MAX_ESTIMATE_BYTES", 1024**2)  # 1 MiB
    monkeypatch.setattr(engine, "PARTIAL_FINE", True)
    m = ContactModel(load_case("kahraman1997"), ContactSettings(slices=10, face_coupling="elastic"))
    with pytest.raises(GearmodInputError) as e:
        m.evaluate_rows(*m.rows_of(None))
    assert e.value.field == "--face-coupling"


def test_pressure_split_with_partial_fine_equals_the_whole_grid(monkeypatch):
    """gearmod.pressures' three kernel calls (all springs, the nominal path's, the edge's) on the partial fine data
    filled for their designs and torque: the same maxima as on the whole grid, at the nominal torque and above."""
    from gearmod.pressures import pressure_split

    got = {}
    for partial in (False, True):
        monkeypatch.setattr(engine, "PARTIAL_FINE", partial)
        m = ContactModel(load_case("helical28x45"), ContactSettings(slices=10, face_coupling="elastic"))
        rows, kinds = m.rows_of(None)
        got[partial] = [pressure_split(m, rows, kinds, T) for T in (None, 1.5 * m.pair.torque_Nm)]
        if partial:
            assert not m._partial_fine().complete
    for a, b in zip(got[False], got[True], strict=True):
        for k in a:
            assert np.array_equal(a[k], b[k]), k
