"""Benchmark of the 3-D FE solvers (issue 17 groundwork): SuperLU vs AMG-CG (pyamg) vs CHOLMOD (scikit-sparse).

Problem: the kahraman1997 pinion segment (gearmod.compliance.fe3d_mesh, T = 2, rim clamped),
P2 tetrahedra, the influence right-hand sides of a 3 × 3 flank grid (9 cell line loads). Two
meshes: ``coarse`` (the test mesh: b = 20 mm, 2-D section extruded in 4 layers) and ``medium``
(b = 20 mm, unstructured tetrahedra with the default sizes). Each solver runs in its own
subprocess so that its peak memory (``resource.getrusage(RUSAGE_SELF).ru_maxrss``, which includes
meshing and assembly, measured alone as the ``none`` row) is its own. Times: factorisation (or
AMG setup) and the solve of all right-hand sides; the ratio column is the total against SuperLU
measured in the same run.

``--convergence``: instead, the mesh-convergence rows (refine 1, 1.5, 2 of the coarse mesh, layers
4 × refine; ``--refines`` to choose): the mid-face compliance under a uniform line load at three
profile positions and its change against the previous refinement.

``--table GEAR:S:LAYERS``: instead, the linear system of one ``--stiffness fe3d`` table of Study 14's population
gear GEAR (studies/s14_fe3d_population.py; the pinion's table, TABLE_MESH with LAYERS layers along the face, S face
cells, TABLE_GRID: 9 × S cells, 2 × 9 × S right-hand sides with the Betti check), captured where
:func:`gearmod.compliance.fe3d.build_influence` calls ``solve_spd``; each solver of ``--solvers`` in its own
subprocess solves its first ``--rhs`` right-hand sides (default all; AMG-CG costs per right-hand side, so give it a
few) and reports its factor/setup time, time per right-hand side, peak RSS and the whole table's solve time
extrapolated to all right-hand sides (measured when ``--rhs`` covers them), with the ratio to the first solver's.

Run: ``PYTHONPATH=. python studies/benchmarks/bench_fe3d.py [--meshes coarse medium] [--convergence]
[--table 41:20:10 --solvers cholmod amg --rhs 8] [--json FILE]``.
Wall times depend on the machine and its load; nothing here is a test.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import numpy as np

MESHES = {
    "coarse": dict(b=0.02, st=dict(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)),
    "medium": dict(b=0.02, st=dict()),
}

CHILD = r"""
import json, resource, sys, time
import numpy as np
from gearmod.contact import ContactModel
from gearmod.compliance import fe3d
from gearmod.compliance.fe3d_mesh import SegmentMeshSettings, build_segment
cfg = json.loads(sys.argv[1]); method = sys.argv[2]
g = ContactModel("kahraman1997").geo.pinion
st = SegmentMeshSettings(**cfg["st"])
p, t, info = build_segment(g, cfg["b"], st, 2)
t0 = time.perf_counter()
basis, K = fe3d.assemble(p, t, g.gear.material.youngs_modulus_Pa, g.gear.material.poisson_ratio)
t_asm = time.perf_counter() - t0
r_in = info["r_in_m"]
D = basis.get_dofs(facets=basis.mesh.facets_satisfying(lambda x: np.hypot(x[0], x[1]) < r_in * (1 + 1e-6),
                                                        boundaries_only=True)).all()
I = basis.complement_dofs(D)
KII = K[I][:, I]
rng = np.random.default_rng(0)
eps = fe3d.roll_grid(g, 3)
P, n = fe3d.flank_points(g, eps, 0.02 * info["h_load_m"])
z = np.linspace(0, cfg["b"], 5)[1:-1]
pts = np.array([[[*P[a], zz]] for a in range(3) for zz in z])
dirs = np.array([[*n[a], 0.0] for a in range(3) for zz in z])
F = fe3d.functionals(basis, pts, dirs, np.ones(1))
B = np.asarray(F[:, I].T.todense())
out = {"n_dofs": int(basis.N), "n_free": int(len(I)), "t_assemble_s": t_asm, "n_rhs": B.shape[1]}
if method != "none":
    comp = np.zeros(basis.N, dtype=np.int64)
    for c in range(3):
        comp[basis.nodal_dofs[c]] = c
        comp[basis.edge_dofs[c]] = c
    X, si = fe3d.solve_spd(KII, B, method, near_null=fe3d._rigid_modes(basis.doflocs[:, I], comp[I]))
    out.update(si)
    out["residual_rel"] = float(np.linalg.norm(KII @ X - B) / np.linalg.norm(B))
out["maxrss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


TABLE_CHILD = r"""
import json, resource, sys, time
from pathlib import Path
import numpy as np
sys.path.insert(0, str(Path("studies").resolve()))
import s14_fe3d_population as s14
from gearmod.compliance import fe3d, fe3d_pair
from gearmod.contact import ContactModel, ContactSettings
gid, S, layers = (int(v) for v in sys.argv[1].split(":"))
method, n_rhs = sys.argv[2], int(sys.argv[3])
fe3d_pair.TABLE_MESH = dict(fe3d_pair.TABLE_MESH, n_layers=layers)
m = ContactModel(s14.spur_pair(s14.population()[gid]), ContactSettings(slices=S, stiffness="fe3d"))
geo = m.geo
got = {}


class Captured(Exception):
    pass


def capture(A, B, method="auto", *, near_null=None, rtol=1e-10):
    got.update(A=A, B=B, near_null=near_null)
    raise Captured


fe3d.solve_spd, solve = capture, fe3d.solve_spd
from gearmod.compliance.fe3d_mesh import SegmentMeshSettings, gear_hand_sign
t0 = time.perf_counter()
try:
    fe3d.build_influence(geo.pinion, geo.contact_width_m, SegmentMeshSettings(**fe3d_pair.TABLE_MESH),
                         T=fe3d.n_measured_for(geo.total_contact_ratio), n_face=S,
                         hand=gear_hand_sign(geo, "pinion"), **fe3d_pair.TABLE_GRID)
except Captured:
    pass
A, B = got["A"], got["B"]
out = {"n_free": int(A.shape[0]), "nnz_K": int(A.nnz), "n_rhs_table": int(B.shape[1]),
       "t_mesh_assemble_s": time.perf_counter() - t0}
if method != "none":
    k = B.shape[1] if n_rhs <= 0 else min(n_rhs, B.shape[1])
    c0 = time.process_time()  # CPU time of this process: less sensitive than wall time to a shared core
    X, si = solve(A, B[:, :k], method, near_null=got["near_null"])
    out.update(si, n_rhs_solved=k, t_per_rhs_s=si["t_solve_s"] / k, cpu_solve_call_s=time.process_time() - c0,
               residual_rel=float(np.linalg.norm(A @ X - B[:, :k]) / np.linalg.norm(B[:, :k])))
    out["t_table_solve_s"] = si["t_factor_s"] + out["t_per_rhs_s"] * B.shape[1]
out["maxrss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(out))
"""


def table_bench(spec: str, solvers: list[str], n_rhs: int, timeout: float) -> list[dict]:
    """``--table``: the solvers on one population table's system (module docstring); ratios to the first."""
    rows, base = [], None
    for s in solvers:
        try:
            k = n_rhs or (8 if s == "amg" else 0)  # AMG-CG: 8 right-hand sides unless told
            r = subprocess.run([sys.executable, "-c", TABLE_CHILD, spec, s, str(k)], capture_output=True, text=True,
                               timeout=timeout)
        except subprocess.TimeoutExpired:
            rows.append({"table": spec, "solver": s, "error": f"timeout {timeout:.0f} s"})
            print(json.dumps(rows[-1]), flush=True)
            continue
        if r.returncode != 0:
            rows.append({"table": spec, "solver": s, "error": (r.stderr.strip().splitlines() or ["?"])[-1]})
            print(json.dumps(rows[-1]), flush=True)
            continue
        row = {"table": spec, "solver": s, **json.loads(r.stdout.strip().splitlines()[-1])}
        if s != "none":
            base = base or row["t_table_solve_s"]
            row["ratio_vs_first"] = row["t_table_solve_s"] / base
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def convergence(refines=(1.0, 1.5, 2.0)) -> list[dict]:
    """Mesh convergence of the line-load compliance (the tooth's k0 = 1/c per unit face width).

    kahraman1997 pinion segment, b = 20 mm, T = 2, coarse mesh sizes divided by ``refine`` and
    4 × refine layers; a uniform line load over the face at three profile positions (root, middle,
    tip of the roll grid), the depth response averaged over the middle third of the face
    (:func:`gearmod.compliance.fe3d.depth_line_load_compliance`, 3 right-hand sides). Solver: auto.
    """
    import time

    from gearmod.compliance import fe3d
    from gearmod.contact import ContactModel

    g = ContactModel("kahraman1997").geo.pinion
    eps = fe3d.roll_grid(g, 3)
    rows = []
    for r in refines:
        st = fe3d.SegmentMeshSettings(**{**MESHES["coarse"]["st"], "n_layers": round(4 * r), "refine": r})
        t0 = time.perf_counter()
        c, info = fe3d.depth_line_load_compliance(g, 0.02, st, 2, eps, n_face=3, return_info=True)
        mid = c[:, 1]
        rows.append({"refine": r, "n_layers": st.n_layers, "n_dofs": info["n_dofs"], "solver": info["solver"],
                     "mid_face_m2_per_N": mid.tolist(), "k0_N_per_m2": (1.0 / mid).tolist(),
                     "t_build_s": time.perf_counter() - t0})
        if len(rows) > 1:
            prev = np.asarray(rows[-2]["mid_face_m2_per_N"])
            rows[-1]["change_vs_previous"] = (mid / prev - 1.0).tolist()
        print(json.dumps(rows[-1]), flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", nargs="+", default=list(MESHES), choices=list(MESHES))
    ap.add_argument("--solvers", nargs="+", default=["none", "superlu", "amg", "cholmod"])
    ap.add_argument("--timeout", type=float, default=600.0, help="per solver run [s]")
    ap.add_argument("--json", help="write the rows here")
    ap.add_argument("--convergence", action="store_true", help="mesh-convergence rows instead")
    ap.add_argument("--refines", nargs="+", type=float, default=[1.0, 1.5, 2.0], help="with --convergence")
    ap.add_argument("--table", metavar="GEAR:S:LAYERS", help="one Study 14 population table's system instead")
    ap.add_argument("--rhs", type=int, default=0, help="with --table: right-hand sides to solve (0: all; amg: "
                    "the first N, default 8)")
    args = ap.parse_args(argv)
    rows = []
    if args.table:
        rows = table_bench(args.table, args.solvers, args.rhs or 0, args.timeout)
        args.meshes = []
    if args.convergence:
        rows = convergence(args.refines)
        args.meshes = []
    for mname in args.meshes:
        base = None
        for s in args.solvers:
            try:
                r = subprocess.run([sys.executable, "-c", CHILD, json.dumps(MESHES[mname]), s], capture_output=True,
                                   text=True, timeout=args.timeout)
            except subprocess.TimeoutExpired:
                rows.append({"mesh": mname, "solver": s, "error": f"timeout {args.timeout:.0f} s"})
                print(rows[-1], flush=True)
                continue
            if r.returncode != 0:
                rows.append({"mesh": mname, "solver": s, "error": r.stderr.strip().splitlines()[-1]})
                print(rows[-1], flush=True)
                continue
            row = {"mesh": mname, "solver": s, **json.loads(r.stdout.strip().splitlines()[-1])}
            if s != "none":
                row["t_total_s"] = row["t_factor_s"] + row["t_solve_s"]
                if s == "superlu":
                    base = row["t_total_s"]
                if base:
                    row["ratio_vs_superlu"] = row["t_total_s"] / base
            rows.append(row)
            print(json.dumps(row), flush=True)
    if args.json:
        from gearmod.io import write_json

        write_json(args.json, rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
