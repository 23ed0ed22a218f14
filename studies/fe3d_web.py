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

Command: ``PYTHONPATH=. taskset -c 1 nice -n 10 python studies/fe3d_web.py [--quick]`` (from an empty
cache: 70 s wall, 55 s CPU on one core, 2026-12-16). ``--quick``: t_w = 22.5 and 8 mm and the 60 mm solid
disc only. Writes ``fe3d_web.json``.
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


def pair(tw, bore, off):
    from gearmod.spec import case_to_toml, load_case, parse_case

    d = tomllib.loads(case_to_toml(load_case("tractor28x43")))
    d["gear"]["bore_diameter_mm"] = bore
    if tw is not None:
        d["gear"].update(web_thickness_mm=tw, hub_diameter_mm=HUB_MM, web_offset_mm=off)
    return parse_case(d, default_name="tractor28x43-web")


def evaluate(p) -> dict:
    from gearmod.contact import ContactModel, ContactSettings

    row = {}
    for label, kw in (("fe3d", dict(stiffness="fe3d")), ("fe", dict(stiffness="fe")), ("analytical", {})):
        t0 = time.perf_counter()
        m = ContactModel(p, ContactSettings(samples=16, slices=3, **kw))
        for design, mods in (("unmodified", None), ("baseline", p.baseline)):
            b = m.evaluate_rows(*m.rows_of(mods))
            row[f"{label}_{design}"] = {"k0_N_per_m": float(b.k_mean_N_per_m[0]), "ppte_um": float(b.ppte_m[0] * 1e6),
                                        "status": int(b.status[0]), "t_s": time.perf_counter() - t0}
    return row


def main(argv=None) -> int:
    args = parser(NAME, __doc__.splitlines()[0]).parse_args(argv)
    out = out_dir(args, NAME)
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
    doc = {"rows": rows, "full_web_vs_solid_rel": k["web 22.5 mm"] / k["solid, bore 60 mm"] - 1.0}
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
