"""Regenerate the shipped coarse 3-D FE fixture (tests/data/fe3d/): the kahraman1997 pinion segment
with the coarse test mesh, b = 20 mm, the profile grid of ``--stiffness fe3d`` (fe3d_pair.TABLE_GRID,
9 positions) × 3 face cells, Betti diagnostics on.

The files are written under their cache names: the 3-D table ``fe3d_<influence_key>.npz`` and the
2-D body/rim table of --stiffness fe3d ``fe3dbody_<key>.npz``, so pointing ``GEARMOD_CACHE`` at
(a copy of) tests/data/fe3d lets :func:`gearmod.compliance.fe3d.influence` read it with
``build=False``: CI exercises the 3-D tables without meshing. tests/validation/test_fe3d_fixture.py
fails when a code change alters the key (then re-run this script and commit the new file, deleting
the old one) and, when the mesher reproduces the fixture's mesh, compares a fresh build with it.

Command: ``PYTHONPATH=. nice -n 15 python studies/fe3d_fixture.py`` (≈ 30 s, one FE solve).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "tests" / "data" / "fe3d"

# the coarse mesh of tests/validation/test_fe3d.py (COARSE, B_COARSE)
MESH = dict(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)
FACE_WIDTH_M = 0.02
# the grid of --stiffness fe3d (fe3d_pair.TABLE_GRID: 9 profile positions, docs/REPRODUCTION.md Study 14) with
# 3 face cells, so `analyze kahraman1997 --stiffness fe3d --slices 3` reads the fixture without meshing
GRID = dict(n_profile=9, n_face=3, n_quad=6, order=2, betti_check=True)


def fixture_inputs():
    """(gear geometry, mesh settings, contact ratio) of the fixture; T = n_measured_for(contact ratio)."""
    from gearmod.compliance.fe3d_mesh import SegmentMeshSettings
    from gearmod.contact import ContactModel

    geo = ContactModel("kahraman1997").geo
    return geo.pinion, SegmentMeshSettings(**MESH), geo.contact_ratio


def fixture_key() -> str:
    from gearmod.compliance import fe3d
    from gearmod.compliance.fe3d_mesh import n_measured_for

    g, st, eps_a = fixture_inputs()
    T = n_measured_for(eps_a)
    return fe3d.influence_key(g, FACE_WIDTH_M, st, T, GRID["n_profile"], GRID["n_face"], GRID["n_quad"],
                              GRID["order"], GRID["betti_check"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=pathlib.Path, default=OUT, help="directory (default tests/data/fe3d)")
    args = ap.parse_args(argv)
    from gearmod.compliance import fe3d

    g, st, eps_a = fixture_inputs()
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["GEARMOD_CACHE"] = tmp
        tab = fe3d.influence(g, FACE_WIDTH_M, st, contact_ratio=eps_a, **GRID)
    args.out.mkdir(parents=True, exist_ok=True)
    for old in args.out.glob("fe3d_*.npz"):
        old.unlink()
    path = args.out / f"fe3d_{fixture_key()}.npz"
    fe3d.save_influence(tab, path)
    print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path} "
          f"({path.stat().st_size} bytes, {tab.meta['n_dofs']} DOFs, {tab.meta['t_total_s']:.1f} s)")
    # the 2-D body/rim table --stiffness fe3d adds (gearmod.compliance.fe3d_pair.body_table), written
    # into the same directory under its cache name (tests/unit/test_fe3d_pair.py reads it)
    from gearmod.compliance import fe3d_pair

    for old in args.out.glob("fe3dbody_*.npz"):
        old.unlink()
    os.environ["GEARMOD_CACHE"] = str(args.out)
    fe3d_pair.body_table(g, tab)
    print("wrote", ", ".join(p.name for p in args.out.glob("fe3dbody_*.npz")))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
