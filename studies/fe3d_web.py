"""k0 and PPTE of a gear on a web against its web thickness and offset, ``--stiffness fe3d`` (issue 17
item 1; docs/REPRODUCTION.md#3-d-fe-web-and-hub, docs/theory.md#web-and-hub).

Case: tractor28x43 with its 43-tooth gear (b = 22.5 mm, root diameter 126.2 mm) made a rim of inner
diameter 108 mm (``bore_diameter_mm``, 3 modules below the root) on a web ending at a 60 mm hub
(``hub_diameter_mm``, rigid), web thickness t_w = 22.5 (= b), 16, 12, 8, 5 mm centred, and 8 mm offset
by 5 mm; references: the solid disc with a 60 mm bore (what t_w = b must reproduce) and with a 108 mm
bore (the rim clamped at its inner diameter: what ``--stiffness analytical`` assumes for every web).
Models: ``fe3d`` (the tables of gearmod.compliance.fe3d_pair.TABLE_MESH and TABLE_GRID, 3 slices, 16 samples)
``fe`` (2-D: the web in its plane only, a thickness field) and ``analytical`` (the fast model: ignores
the web); the last two say so in analyze's model_warnings. Unmodified and the case's own design (its
baseline reliefs and crowning), nominal torque; k0 is the kernel's mean mesh stiffness of the design.

Helical (``--helical``): helical28x45's gear (β = 15°, b = 30 mm) on a 115 mm rim and a 60 mm hub, t_w = 30
(= b) and 12 mm, against the solid disc with its 60 mm bore (fe3d only).

Mesh check (``--mesh-check``): the webbed variants' fe3d k0 and PPTE with the tables' mesh
(``fe3d_pair.TABLE_MESH`` and the web's ``fe3d_mesh.WEB_MESH``) refined 1.5× and 2× (all sizes / refine,
layers × refine), both gears; ``--refine 1,1.5`` limits the levels, ``--quick`` the variants to t_w = 8 mm.

Command: ``PYTHONPATH=. taskset -c 1 nice -n 10 python studies/fe3d_web.py [--quick] [--helical]
[--mesh-check [--refine 1,1.5,2]] [--former-web-mesh]`` (docs/REPRODUCTION.md#3-d-fe-web-and-hub has the times:
the main table with the default web mesh 776 s CPU, 2.2 GB, 2026-12-16).
``--quick``: t_w = 22.5 and 8 mm and the 60 mm solid disc only. Writes ``fe3d_web.json``.
"""

from __future__ import annotations

import time
import tomllib

from _common import check, out_dir, parser, write_json

NAME = "fe3d_web"
RIM_MM, HUB_MM = 108.0, 60.0
VARIANTS = [("solid, bore 60 mm", None, 60.0, 0.0), ("solid, bore 108 mm", None, RIM_MM, 0.0),
            ("web 22.5 mm", 22.5, RIM_MM, 0.0), ("web 16 mm", 16.0, RIM_MM, 0.0), ("web 12 mm", 12.0, RIM_MM, 0.0),
            ("web 8 mm", 8.0, RIM_MM, 0.0), ("web 5 mm", 5.0, RIM_MM, 0.0), ("web 8 mm, offset 5 mm", 8.0, RIM_MM, 5.0)]
QUICK = ("solid, bore 60 mm", "web 22.5 mm", "web 8 mm")
HELICAL_RIM_MM = 115.0
HELICAL = [("helical, solid, bore 60 mm", None, 60.0, 0.0), ("helical, web 30 mm", 30.0, HELICAL_RIM_MM, 0.0),
           ("helical, web 12 mm", 12.0, HELICAL_RIM_MM, 0.0)]
MESH_CHECK = ("web 22.5 mm", "web 8 mm", "web 5 mm", "web 8 mm, offset 5 mm")


def pair(tw, bore, off, case="tractor28x43"):
    from gearmod.spec import case_to_toml, load_case, parse_case

    d = tomllib.loads(case_to_toml(load_case(case)))
    d["gear"]["bore_diameter_mm"] = bore
    if tw is not None:
        d["gear"].update(web_thickness_mm=tw, hub_diameter_mm=HUB_MM, web_offset_mm=off)
    return parse_case(d, default_name=f"{case}-web")


def refined(refine: float):
    """A context: fe3d_pair.TABLE_MESH with every size / ``refine`` and the layers × ``refine`` (both gears;
    the web's WEB_MESH sizes scale with SegmentMeshSettings.refine), restored on exit."""
    import contextlib

    from gearmod.compliance import fe3d_pair

    @contextlib.contextmanager
    def ctx():
        saved = dict(fe3d_pair.TABLE_MESH)
        fe3d_pair.TABLE_MESH.update(refine=refine, n_layers=round(saved["n_layers"] * refine))
        try:
            yield
        finally:
            fe3d_pair.TABLE_MESH.clear()
            fe3d_pair.TABLE_MESH.update(saved)

    return ctx()


def table_meta(m) -> list[dict]:
    """DOFs and build time of the model's two fe3d tables (pinion, gear)."""
    from gearmod.compliance.fe3d_pair import fe3d_tables

    return [{"n_dofs": t.meta["n_dofs"], "t_total_s": t.meta["t_total_s"], "solver": t.meta.get("solver")}
            for t in fe3d_tables(m)]


def evaluate(p, models=("fe3d", "fe", "analytical")) -> dict:
    from gearmod.contact import ContactModel, ContactSettings

    row = {}
    for label, kw in (("fe3d", dict(stiffness="fe3d")), ("fe", dict(stiffness="fe")), ("analytical", {})):
        if label not in models:
            continue
        t0 = time.perf_counter()
        m = ContactModel(p, ContactSettings(samples=16, slices=3, **kw))
        for design, mods in (("unmodified", None), ("baseline", p.baseline)):
            b = m.evaluate_rows(*m.rows_of(mods))
            row[f"{label}_{design}"] = {"k0_N_per_m": float(b.k_mean_N_per_m[0]), "ppte_um": float(b.ppte_m[0] * 1e6),
                                        "status": int(b.status[0]), "t_s": time.perf_counter() - t0}
        if label == "fe3d":
            row["fe3d_tables"] = table_meta(m)
    return row


def helical_rows() -> dict:
    rows = {}
    for label, tw, bore, off in HELICAL:
        r = evaluate(pair(tw, bore, off, case="helical28x45"), models=("fe3d",))
        rows[label] = r
        f = r["fe3d_unmodified"]
        print(f"{label:28s} k0 fe3d {f['k0_N_per_m'] / 1e6:7.2f} N/um  PPTE {f['ppte_um']:7.4f} um  "
              f"tables {r['fe3d_tables']}", flush=True)
    k = [rows[lb]["fe3d_unmodified"]["k0_N_per_m"] for lb, *_ in HELICAL]
    print(f"helical: t_w = b against the solid disc {100 * (k[1] / k[0] - 1):+.2f} % in k0")
    check(abs(k[1] / k[0] - 1) < 0.04, "helical t_w = b reproduces the solid disc within 4 % (test_web_helical.py)")
    check(k[2] < k[1], "helical: k0 falls as the web thins")
    return rows


def mesh_check(levels, quick: bool) -> dict:
    rows = {}
    for label, tw, bore, off in VARIANTS:
        if label not in MESH_CHECK or (quick and label != "web 8 mm"):
            continue
        for refine in levels:
            with refined(refine):
                r = evaluate(pair(tw, bore, off), models=("fe3d",))
            rows[f"{label} x{refine:g}"] = r
            f, d = r["fe3d_unmodified"], r["fe3d_baseline"]
            print(f"mesh {label:24s} x{refine:<4g} k0 {f['k0_N_per_m'] / 1e6:7.2f} / {d['k0_N_per_m'] / 1e6:7.2f} "
                  f"N/um  PPTE {f['ppte_um']:7.4f} / {d['ppte_um']:7.4f} um (unmodified / design)  "
                  f"tables {r['fe3d_tables']}", flush=True)
    return rows


def main(argv=None) -> int:
    ap = parser(NAME, __doc__.splitlines()[0])
    ap.add_argument("--helical", action="store_true", help="also the helical28x45 gear on a web")
    ap.add_argument("--mesh-check", action="store_true", help="the webbed variants at 1.5x and 2x finer meshes")
    ap.add_argument("--refine", default="1,1.5,2", help="mesh-check refinement levels (comma-separated)")
    ap.add_argument("--only-checks", action="store_true", help="skip the main table (with --helical/--mesh-check)")
    ap.add_argument("--former-web-mesh", action="store_true",
                    help="the webbed tables without fe3d_mesh.WEB_MESH (the mesh before 2026-12-16, the CI tests')")
    args = ap.parse_args(argv)
    out = out_dir(args, NAME)
    from gearmod.compliance import fe3d_mesh

    if args.former_web_mesh:
        fe3d_mesh.WEB_MESH = dict.fromkeys(fe3d_mesh.WEB_MESH)
    extra = {"web_mesh": dict(fe3d_mesh.WEB_MESH)}
    if args.helical:
        extra["helical"] = helical_rows()
    if args.mesh_check:
        extra["mesh_check"] = mesh_check([float(x) for x in args.refine.split(",")], args.quick)
    if args.only_checks:
        write_json(out / f"{NAME}_checks.json", extra)
        return 0
    rows = {}
    for label, tw, bore, off in VARIANTS:
        if args.quick and label not in QUICK:
            continue
        r = evaluate(pair(tw, bore, off))
        r.update(web_thickness_mm=tw, bore_diameter_mm=bore, web_offset_mm=off, hub_diameter_mm=HUB_MM if tw else None)
        rows[label] = r
        for design in ("unmodified", "baseline"):
            f, e, a = (r[f"{lb}_{design}"] for lb in ("fe3d", "fe", "analytical"))
            print(f"{label:24s} {design:10s} k0 fe3d / fe / analytical {f['k0_N_per_m'] / 1e6:7.2f} / "
                  f"{e['k0_N_per_m'] / 1e6:7.2f} / {a['k0_N_per_m'] / 1e6:7.2f} N/um   PPTE {f['ppte_um']:7.4f} / "
                  f"{e['ppte_um']:7.4f} / {a['ppte_um']:7.4f} um", flush=True)
            check(f["status"] == 0, f"fe3d status {f['status']} for {label}")
    k = {lb: r["fe3d_unmodified"]["k0_N_per_m"] for lb, r in rows.items()}
    doc = {"rows": rows, "full_web_vs_solid_rel": k["web 22.5 mm"] / k["solid, bore 60 mm"] - 1.0, **extra}
    print(f"t_w = b against the solid disc (bore = hub): {100 * doc['full_web_vs_solid_rel']:+.2f} % in k0")
    check(abs(doc["full_web_vs_solid_rel"]) < 0.02, "t_w = b reproduces the solid disc within 2 %")
    webs = [k[lb] for lb in ("web 22.5 mm", "web 16 mm", "web 12 mm", "web 8 mm", "web 5 mm") if lb in k]
    check(all(x > y for x, y in zip(webs, webs[1:], strict=False)), f"k0 falls as the web thins: {webs}")
    if "web 8 mm, offset 5 mm" in k:
        check(k["web 8 mm, offset 5 mm"] < k["web 8 mm"], "an offset web is softer than a centred one")
    write_json(out / f"{NAME}.json", doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
