"""The report page: Bokeh figures, tables and a few CustomJS callbacks in one self-contained HTML file.

``bokeh.resources.INLINE`` puts BokehJS itself in the page and ``bokeh.embed.file_html`` the
document (data included, NumPy arrays as compressed typed arrays): the file opens without any
network. The charting is Bokeh's; the only scripts of gearmod's own are the CustomJS glue that
copies a selected design's precomputed curves into the panels and the download buttons.
"""

from __future__ import annotations

import csv
import html
import io
import math
from datetime import UTC, datetime

import numpy as np

from .. import __version__

PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
           "#bcbd22", "#17becf")
SEL, BASE = "#d62728", "#333333"
WIDE, NARROW, HEIGHT = 620, 410, 300
TOOLS = "pan,wheel_zoom,box_zoom,reset,save"
UNITS = {"deg": "deg", "um": "µm", "1": "-"}

# --------------------------------------------------------------------------- html helpers
CSS = ("<style>.gm{font-family:system-ui,sans-serif;font-size:13px;line-height:1.35} .gm h1{font-size:20px;"
       "margin:4px 0} .gm h2{font-size:16px;margin:14px 0 4px;border-bottom:1px solid #ccc} .gm table{"
       "border-collapse:collapse;margin:2px 0 8px} .gm td,.gm th{border:1px solid #ddd;padding:2px 6px;"
       "text-align:left;vertical-align:top} .gm th{background:#f3f3f3} .gm pre{background:#f7f7f7;padding:6px;"
       "max-height:300px;overflow:auto;font-size:11px} .gm .note{color:#8a5300}</style>")


def esc(x) -> str:
    return html.escape(str(x), quote=True)


def fmt(v, spec: str = ".4g") -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else format(v, spec)
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt(x, spec) for x in v)
    if isinstance(v, dict):
        return "; ".join(f"{k}: {fmt(x, spec)}" for k, x in v.items())
    return str(v)


def kv_table(d: dict, spec: str = ".6g") -> str:
    rows = "".join(f"<tr><th>{esc(k)}</th><td>{esc(fmt(v, spec))}</td></tr>" for k, v in d.items())
    return f"<table>{rows}</table>"


def div(text: str, width: int = 2 * WIDE, **kw):
    from bokeh.models import Div

    return Div(text=f'{CSS}<div class="gm">{text}</div>', width=width, **kw)


def _fig(title, xlabel, ylabel, width=NARROW, height=HEIGHT, name=None, **kw):
    from bokeh.plotting import figure

    p = figure(title=title, x_axis_label=xlabel, y_axis_label=ylabel, width=width, height=height,
               tools=kw.pop("tools", TOOLS), name=name, **kw)
    p.title.text_font_size = "12px"
    p.toolbar.logo = None
    return p


def _legend(p, loc="top_right"):
    if p.legend:
        p.legend.location = loc
        p.legend.label_text_font_size = "10px"
        p.legend.click_policy = "hide"
        p.legend.background_fill_alpha = 0.6


def f32(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float32)


# --------------------------------------------------------------------------- sections
def header(title: str, summary: str, notes: list) -> object:
    n = "".join(f'<p class="note">Note: {esc(x)}</p>' for x in notes)
    return div(f"<h1>{esc(title)}</h1><p>{summary}</p>{n}")


def inputs_section(run, pair, settings: dict, extra: dict | None = None) -> object:
    from ..spec import case_to_toml

    rec = run.record
    parts = ["<h2>Inputs</h2>"]
    parts.append(f"<p><b>Case</b> {esc(pair.name)}: {esc(pair.source)}</p>")
    if pair.assumptions:
        parts.append("<p><b>Assumptions of the case spec</b></p><ul>"
                     + "".join(f"<li>{esc(a)}</li>" for a in pair.assumptions) + "</ul>")
    parts.append("<details><summary>Case spec (TOML, as <code>gearmod show</code> prints it)</summary><pre>"
                 + esc(case_to_toml(pair)) + "</pre></details>")
    parts.append("<p><b>Settings</b></p>" + kv_table(settings))
    if run.spec:
        parts.append("<details><summary>Run spec (spec.json)</summary>" + kv_table(run.spec) + "</details>")
    if extra:
        parts.append(kv_table(extra))
    vers = dict(rec.get("versions") or {})
    import bokeh

    vers_now = {"gearmod (report)": __version__, "bokeh (report)": bokeh.__version__}
    parts.append("<p><b>Versions</b> (of the run; of the report)</p>" + kv_table({**vers, **vers_now}))
    prov = run.provenance()
    prov["report made"] = datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC")
    parts.append("<p><b>Provenance</b></p>" + kv_table(prov))
    return div("".join(parts))


def geometry_section(pair):
    """The meshing teeth with their landmarks (Bokeh) beside the geometry summary."""
    from bokeh.layouts import row
    from bokeh.models import ColumnDataSource, LabelSet

    from ..analysis import geometry_summary
    from .data import geometry_figure_data

    g = geometry_figure_data(pair)
    p = _fig(f"{pair.name}: meshing teeth, ε_α = {g['contact_ratio']:.3f}, α_w = {g['alpha_w_deg']:.2f}°",
             "x [mm]", "y [mm]", width=520, height=480, name="geometry", match_aspect=True,
             x_range=g["x_range"], y_range=g["y_range"])
    for k, gear in enumerate(g["gears"]):
        c = PALETTE[k]
        p.patch(f32(gear["x"]), f32(gear["y"]), fill_color=c, fill_alpha=0.2, line_color=c, line_width=0.8,
                legend_label=gear["name"])
        for ck, dash in (("base", "dotted"), ("tip", "solid"), ("root", "dashed")):
            xs, ys = gear["circles"][ck]
            p.line(f32(xs), f32(ys), line_color=c, line_width=0.5, line_dash=dash)
    p.line(g["line"][:, 0], g["line"][:, 1], line_color="black", line_width=1, legend_label="line of action")
    names = list(g["landmarks"])
    src = ColumnDataSource({"x": [g["landmarks"][n][0] for n in names], "y": [g["landmarks"][n][1] for n in names],
                            "name": names})
    p.scatter("x", "y", source=src, size=6, color="black")
    p.add_layout(LabelSet(x="x", y="y", text="name", source=src, x_offset=6, y_offset=4, text_font_size="10px"))
    _legend(p, "bottom_left")
    s = geometry_summary(pair)
    ra = s["roll_angles_deg"]
    rows = "".join(
        f"<tr><th>{w}</th>" + "".join(f"<td>{fmt(ra[w][k], '.3f')}</td>" for k in ("form", "sap", "lpstc", "pitch",
                                                                                    "hpstc", "tip")) + "</tr>"
        for w in ("pinion", "gear"))
    text = (
        "<h2>Geometry</h2>" + kv_table({
            "contact ratio": s["contact_ratio"], "operating pressure angle [deg]": s["operating_pressure_angle_deg"],
            "base pitch [mm]": s["base_pitch_mm"], "path of contact [mm]": s["path_of_contact_mm"],
            "backlash along the LOA [µm]": s["backlash_loa_um"], "equivalent mass [kg]": s["equivalent_mass_kg"],
        }) + "<p><b>Roll angles [deg]</b> (landmarks of the relief charts)</p><table><tr><th></th><th>form</th>"
        "<th>SAP</th><th>LPSTC</th><th>pitch</th><th>HPSTC</th><th>tip</th></tr>" + rows + "</table>"
    )
    return row(p, div(text, width=700))


def convergence_figure(rec: dict):
    """Best-so-far objective (one objective) or hypervolume (two) against evaluations."""
    from bokeh.models import Span

    h = rec["history"]
    if isinstance(h, list):  # dynamic objective
        n = [q["n_evals"] for q in h]
        y = [math.nan if q["best"] is None else q["best"] for q in h]
        key, label = "dynamic_peak", "best so far: dynamic peak [-]"
    elif "hypervolume" in h:
        n, y = h["n_evals"], [math.nan if v is None else v for v in h["hypervolume"]]
        key, label = None, "hypervolume of the front so far [µm²]"
    else:
        n, y = h["n_evals"], [math.nan if v is None else v for v in h["best"]]
        key = h.get("objective", "ppte_um")
        label = f"best so far: {key}"
    p = _fig(f"Convergence: {rec['algorithm']} on {rec['objective']}", "evaluations", label, width=WIDE,
             name="convergence", tools=TOOLS + ",hover")
    if key is None:
        p.line(n, y, line_width=1.5)
        p.scatter(n, y, size=4)
        ref = h.get("reference_point")
        if ref:
            p.title.text += f" (reference point {fmt(ref, '.4g')})"
    else:
        p.step(n, y, mode="after", line_width=1.5, legend_label="best so far")
        b = (rec.get("baseline") or {}).get(key)
        if b is not None:
            p.add_layout(Span(location=b, dimension="width", line_dash="dashed", line_color=BASE))
            p.line([], [], line_dash="dashed", line_color=BASE, legend_label=f"baseline {b:.4g}")
        _legend(p)
    return p


# --------------------------------------------------------------------------- design explorer
def _csv_text(header, rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


TABLE_COLS = (("ppte_um", "PPTE [µm]", "0.0000"), ("harmonic_objective_um", "harmonic objective [µm]", "0.00000"),
              ("k_harmonic_objective_N_per_um", "k harmonics [N/µm]", "0.0000"),
              ("max_pressure_MPa", "max contact pressure [MPa]", "0.0"),
              ("extended_pct", "extended-contact load [%]", "0.000"))


def explorer(ctx, designs, base, *, multi: bool, pos_mm, relief_x, dyn_note: str, case: str):
    """Front (two objectives) or best design, the click panels and the table with downloads."""
    from bokeh.layouts import column, gridplot, row
    from bokeh.models import (
        Button,
        CDSView,
        ColumnDataSource,
        CustomJS,
        DataTable,
        HoverTool,
        IndexFilter,
        NumberFormatter,
        TableColumn,
        TapTool,
    )

    rows = [*designs, base]
    names = list(ctx.space.names)
    units = [UNITS.get(x, x) for x in ctx.space.units]
    data = {"label": [d.label for d in rows], "marks": [", ".join(d.marks) for d in rows]}
    for key, _, _ in TABLE_COLS:
        if key == "extended_pct":
            vals = [d.record.get("extended_load_fraction") for d in rows]
            data[key] = [math.nan if v is None else 100.0 * v for v in vals]
        else:
            data[key] = [math.nan if d.record.get(key) is None else float(d.record[key]) for d in rows]
    data["dynamic_peak"] = [math.nan if d.record.get("dynamic_peak") is None else d.record["dynamic_peak"]
                            for d in rows]
    data["status"] = [("ok" if not d.record.get("status") else str(d.record.get("reason") or d.record["status"]))
                      for d in rows]
    for n in names:
        data[n] = [float(d.params[n]) for d in rows]
    data["toml"] = [d.toml for d in rows]
    head = ["label", "marks", *[k for k, _, _ in TABLE_COLS], "dynamic_peak", "status",
            *[f"{n} [{un}]" for n, un in zip(names, units, strict=True)]]

    def csv_cells(i):
        return [data["label"][i], data["marks"][i], *[_cell(data[k][i]) for k, _, _ in TABLE_COLS],
                _cell(data["dynamic_peak"][i]), data["status"][i], *[repr(data[n][i]) for n in names]]

    data["csv"] = [_csv_text(head, [csv_cells(i)]) for i in range(len(rows))]
    all_csv = _csv_text(head, [csv_cells(i) for i in range(len(rows))])
    src = ColumnDataSource(data, name="designs")
    default = 0 if designs else len(rows) - 1
    src.selected.indices = [default]

    # panels of every design, aligned with the rows of src
    M = len(pos_mm)
    slots = _loaded_slots([d.panels for d in rows if d.panels is not None])
    pan = {"has": [], "ste": [], "k": [], "share": [], "ext": [], "rp": [], "rg": [], "up_x": [], "up_y": [],
           "dn_x": [], "dn_y": []}
    empty = f32([])
    for d in rows:
        P = d.panels
        pan["has"].append(P is not None)
        pan["ste"].append(f32(P["ste_um"]) if P else empty)
        pan["k"].append(f32(P["k_N_per_um"]) if P else empty)
        pan["share"].append(f32(P["share"][:, slots].T.ravel()) if P else empty)
        pan["ext"].append(f32(P["extended_share"]) if P else empty)
        pan["rp"].append(f32(P["relief_pinion_um"]) if P else empty)
        pan["rg"].append(f32(P["relief_gear_um"]) if P else empty)
        dyn = d.dynamics or {}
        for key, direction in (("up", "up"), ("dn", "down")):
            c = dyn.get(direction)
            pan[f"{key}_x"].append(f32(c["rpm"]) if c else empty)
            pan[f"{key}_y"].append(f32(c["semi_amplitude"]) if c else empty)
    panels = ColumnDataSource(pan, name="panels")

    bi = len(rows) - 1
    sel = designs[0] if designs else base

    def curve(P, key):
        return {"x": f32(pos_mm), "y": f32(P[key]) if P else empty}

    ste_src = ColumnDataSource(curve(sel.panels, "ste_um"), name="ste_selected")
    k_src = ColumnDataSource(curve(sel.panels, "k_N_per_um"), name="k_selected")
    ext_src = ColumnDataSource(curve(sel.panels, "extended_share"), name="ext_selected")
    share_src = ColumnDataSource(_share_data(sel.panels, slots, pos_mm), name="share_selected")
    rp_src = ColumnDataSource({"x": f32(relief_x["pinion"]), "y": f32(sel.panels["relief_pinion_um"])
                               if sel.panels else empty}, name="relief_pinion_selected")
    rg_src = ColumnDataSource({"x": f32(relief_x["gear"]), "y": f32(sel.panels["relief_gear_um"])
                               if sel.panels else empty}, name="relief_gear_selected")
    dyn_up = ColumnDataSource(_dyn_curve(sel.dynamics, "up"), name="dyn_up_selected")
    dyn_dn = ColumnDataSource(_dyn_curve(sel.dynamics, "down"), name="dyn_down_selected")

    # ---- the front (or the best design's objective)
    figs = []
    if multi:
        fp = _fig("Pareto front: click a design (hover for its variables)", "PPTE [µm]", "harmonic objective [µm]",
                  width=WIDE, height=420, name="front", tools="tap,pan,wheel_zoom,box_zoom,reset,save")
        order = sorted(range(len(designs)), key=lambda i: (data["ppte_um"][i], data["harmonic_objective_um"][i]))
        fp.line([data["ppte_um"][i] for i in order], [data["harmonic_objective_um"][i] for i in order],
                line_color="#999999", line_width=0.8)
        view = CDSView(filter=IndexFilter(list(range(len(designs)))))
        r = fp.scatter("ppte_um", "harmonic_objective_um", source=src, view=view, size=10, color=PALETTE[0],
                       alpha=0.8, selection_color=SEL, selection_alpha=1.0, nonselection_alpha=0.35,
                       legend_label="front", name="front_points")
        for mark, marker, color in (("knee", "star", "#2ca02c"), ("least PPTE", "triangle", "#9467bd"),
                                    ("least harmonics", "inverted_triangle", "#ff7f0e")):
            ii = [i for i, d in enumerate(designs) if mark in d.marks]
            if ii:
                fp.scatter([data["ppte_um"][i] for i in ii], [data["harmonic_objective_um"][i] for i in ii],
                           marker=marker, size=18, fill_alpha=0.0, line_color=color, line_width=2, legend_label=mark)
        if math.isfinite(data["ppte_um"][bi]) and math.isfinite(data["harmonic_objective_um"][bi]):
            fp.scatter([data["ppte_um"][bi]], [data["harmonic_objective_um"][bi]], marker="square", size=10,
                       color=BASE, legend_label=f"baseline ({data['ppte_um'][bi]:.3g}, "
                                                f"{data['harmonic_objective_um'][bi]:.3g})")
        tips = [("design", "@label"), ("marks", "@marks"), ("PPTE", "@ppte_um{0.0000} µm"),
                ("harmonic objective", "@harmonic_objective_um{0.00000} µm")]
        tips += [(n, f"@{{{n}}}{{0.000}} {un}") for n, un in zip(names, units, strict=True)]
        if designs:  # the view fits the front; the baseline may lie outside it (zoom out)
            fp.x_range.renderers = [r]
            fp.y_range.renderers = [r]
        fp.add_tools(HoverTool(renderers=[r], tooltips=tips))
        fp.select_one(TapTool).renderers = [r]
        _legend(fp)
        figs.append(fp)

    info = div(_info_html(data, default, names, units), width=NARROW + 60)
    info.name = "selected_info"

    # ---- panels
    ste = _fig("STE over one mesh cycle", "mesh position from SAP along the LOA [mm]", "STE along LOA [µm]",
               name="ste_panel")
    ste.line("x", "y", source=ste_src, line_color=SEL, line_width=2, legend_label="selected")
    _baseline_line(ste, pos_mm, base.panels, "ste_um")
    kk = _fig("Mesh stiffness k(t) = W/STE", "mesh position [mm]", "k [N/µm]", name="k_panel")
    kk.line("x", "y", source=k_src, line_color=SEL, line_width=2, legend_label="selected")
    _baseline_line(kk, pos_mm, base.panels, "k_N_per_um")
    sh = _fig("Load sharing per tooth pair", "mesh position [mm]", "load share [-]", name="share_panel")
    sh.multi_line("xs", "ys", source=share_src, line_color="color", line_width=2, legend_field="label")
    sh.line("x", "y", source=ext_src, line_color="black", line_dash="dotted", line_width=1.5,
            legend_label="extended contact")
    if base.panels is not None:
        bs = _share_data(base.panels, slots, pos_mm)
        sh.multi_line(bs["xs"], bs["ys"], line_color=BASE, line_dash="dashed", line_width=1, alpha=0.7,
                      legend_label="baseline")
    _legend(sh)
    rel = []
    marks = {w: _roll_marks(ctx, w) for w in ("pinion", "gear")}
    for w, rs in (("pinion", rp_src), ("gear", rg_src)):
        f = _fig(f"{w} relief over the roll angle", "roll angle [deg]", "removal [µm]", name=f"relief_{w}_panel")
        f.line("x", "y", source=rs, line_color=SEL, line_width=2, legend_label="selected")
        if base.panels is not None:
            f.line(f32(relief_x[w]), f32(base.panels[f"relief_{w}_um"]), line_color=BASE, line_dash="dashed",
                   legend_label="baseline")
        _roll_spans(f, marks[w])
        _legend(f, "top_left")
        rel.append(f)
    any_dyn = any(d.dynamics for d in rows)
    dy = _fig("Amplitude–frequency (semi-amplitude of x/b)", "pinion speed [rpm]", "semi-amplitude [-]",
              name="dyn_panel", **({} if any_dyn else {"x_range": (0.0, 1.0), "y_range": (0.0, 1.0)}))
    dy.line("x", "y", source=dyn_up, line_color=SEL, line_width=2, legend_label="selected, up")
    dy.line("x", "y", source=dyn_dn, line_color=SEL, line_width=2, line_dash="dashed", legend_label="selected, down")
    for direction, dash in (("up", "solid"), ("down", "dashed")):
        c = (base.dynamics or {}).get(direction)
        if c:
            dy.line(f32(c["rpm"]), f32(c["semi_amplitude"]), line_color=BASE, line_dash=dash, line_width=1,
                    legend_label=f"baseline, {direction}")
    _legend(dy)
    dy_note = div(f"<p>{esc(dyn_note)}</p>")

    # ---- table and downloads
    fmt_cols = [TableColumn(field="label", title="design", width=80), TableColumn(field="marks", title="marks")]
    fmt_cols += [TableColumn(field=k, title=t, formatter=NumberFormatter(format=f, nan_format="–"))
                 for k, t, f in TABLE_COLS]
    if any(math.isfinite(v) for v in data["dynamic_peak"]):
        fmt_cols.append(TableColumn(field="dynamic_peak", title="dynamic peak [-]",
                                    formatter=NumberFormatter(format="0.0000", nan_format="–")))
    fmt_cols.append(TableColumn(field="status", title="status"))
    table = DataTable(source=src, columns=fmt_cols, width=2 * WIDE, height=min(400, 30 + 26 * len(rows)),
                      index_position=None, name="designs_table", selectable=True, reorderable=False)
    save_js = ("function save(name, text, mime) {const blob = new Blob([text], {type: mime});"
               "const a = document.createElement('a'); a.href = URL.createObjectURL(blob); a.download = name;"
               "document.body.appendChild(a); a.click(); a.remove();"
               "setTimeout(() => URL.revokeObjectURL(a.href), 2000);}")
    pick = "const ix = src.selected.indices; const i = ix.length ? ix[0] : dflt; const lab = src.data.label[i];"
    b_all = Button(label="Download the table (CSV)", width=230, name="download_table_csv")
    b_all.js_on_event("button_click", CustomJS(args={"text": all_csv, "case_name": case},
                                               code=save_js + "save(case_name + '-designs.csv', text, 'text/csv');"))
    b_csv = Button(label="Selected design as CSV", width=200, name="download_design_csv")
    b_csv.js_on_event("button_click", CustomJS(
        args={"src": src, "dflt": default, "case_name": case},
        code=save_js + pick + "save(case_name + '-' + lab.replace(/ /g, '-') + '.csv', src.data.csv[i], 'text/csv');"))
    b_toml = Button(label="Selected design as DESIGN file (TOML)", width=260, name="download_design_toml")
    b_toml.js_on_event("button_click", CustomJS(
        args={"src": src, "dflt": default, "case_name": case},
        code=save_js + pick + "save(case_name + '-' + lab.replace(/ /g, '-') + '.toml', src.data.toml[i], "
                              "'application/toml');"))

    # ---- the glue: selection -> panels
    cb = CustomJS(args={"src": src, "panels": panels, "dflt": default, "ste": ste_src, "k": k_src, "ext": ext_src,
                        "share": share_src, "rp": rp_src, "rg": rg_src, "dup": dyn_up, "ddn": dyn_dn,
                        "info": info,
                        "nslots": len(slots), "M": M, "slot_labels": [f"pair {s}" for s in slots],
                        "colors": [PALETTE[j % len(PALETTE)] for j in range(len(slots))], "names": names,
                        "units": units, "css": CSS}, code=_JS_SELECT)
    src.selected.js_on_change("indices", cb)

    top = row(*figs, info) if figs else row(info)
    # one toolbar for the six panels (fewer toolbars: the page renders faster)
    grid = column(gridplot([[ste, kk, sh], [rel[0], rel[1], dy]], merge_tools=True, toolbar_location="right"),
                  dy_note)
    return column(div("<h2>" + ("Pareto front" if multi else "Best design") + " and the selected design against "
                      "the baseline</h2><p>Selected design in red, baseline dashed grey. " +
                      ("Click a front point or a table row." if multi else "Select a table row.") + "</p>"),
                  top, grid, div("<h2>Designs</h2><p>Objective values as recorded by the run; the maximum contact "
                                 "pressure and the extended-contact load (load carried by tip-corner contact outside "
                                 "the nominal path) over the mesh cycle.</p>"),
                  table, row(b_all, b_csv, b_toml))


_JS_SELECT = """
const ix = src.selected.indices;
const i = ix.length ? ix[0] : dflt;
const P = panels.data, D = src.data;
const x = ste.data.x;
const e = new Float32Array(0);
if (!P.has[i]) {
  ste.data = {x: [], y: []}; k.data = {x: [], y: []}; ext.data = {x: [], y: []};
  share.data = {xs: [], ys: [], color: [], label: []};
  rp.data = {x: rp.data.x, y: e}; rg.data = {x: rg.data.x, y: e};
} else {
  ste.data = {x: x, y: P.ste[i]};
  k.data = {x: x, y: P.k[i]};
  ext.data = {x: x, y: P.ext[i]};
  const f = P.share[i], xs = [], ys = [];
  for (let j = 0; j < nslots; j++) { xs.push(x); ys.push(f.slice(j * M, (j + 1) * M)); }
  share.data = {xs: xs, ys: ys, color: colors.slice(0, nslots), label: slot_labels.slice(0, nslots)};
  rp.data = {x: rp.data.x, y: P.rp[i]};
  rg.data = {x: rg.data.x, y: P.rg[i]};
}
dup.data = {x: P.up_x[i], y: P.up_y[i]};
ddn.data = {x: P.dn_x[i], y: P.dn_y[i]};
const f4 = (v, n) => (v === null || v === undefined || Number.isNaN(v)) ? '–' : Number(v).toFixed(n);
let h = '<h2>Selected: ' + D.label[i] + (D.marks[i] ? ' (' + D.marks[i] + ')' : '') + '</h2><table>';
h += '<tr><th>PPTE</th><td>' + f4(D.ppte_um[i], 4) + ' µm</td></tr>';
h += '<tr><th>harmonic objective</th><td>' + f4(D.harmonic_objective_um[i], 5) + ' µm</td></tr>';
h += '<tr><th>max contact pressure</th><td>' + f4(D.max_pressure_MPa[i], 1) + ' MPa</td></tr>';
h += '<tr><th>extended-contact load</th><td>' + f4(D.extended_pct[i], 3) + ' %</td></tr>';
for (let j = 0; j < names.length; j++) {
  h += '<tr><th>' + names[j] + '</th><td>' + f4(D[names[j]][i], 3) + ' ' + units[j] + '</td></tr>';
}
h += '</table>';
if (!P.has[i]) { h += '<p>No panels for this design (the front is thinned to the report limit).</p>'; }
info.text = css + '<div class="gm">' + h + '</div>';
"""


def _info_html(data, i, names, units) -> str:
    d = {"PPTE": f"{fmt(data['ppte_um'][i], '.4f')} µm",
         "harmonic objective": f"{fmt(data['harmonic_objective_um'][i], '.5f')} µm",
         "max contact pressure": f"{fmt(data['max_pressure_MPa'][i], '.1f')} MPa",
         "extended-contact load": f"{fmt(data['extended_pct'][i], '.3f')} %"}
    for n, un in zip(names, units, strict=True):
        d[n] = f"{data[n][i]:.3f} {un}"
    m = data["marks"][i]
    return f"<h2>Selected: {esc(data['label'][i])}{' (' + esc(m) + ')' if m else ''}</h2>" + kv_table(d)


def _cell(v) -> str:
    return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else repr(float(v))


def _loaded_slots(panels) -> list[int]:
    if not panels:
        return []
    loaded = np.zeros(panels[0]["share"].shape[1], dtype=bool)
    for P in panels:
        loaded |= (P["share"] > 0).any(axis=0)
    return [int(j) for j in np.flatnonzero(loaded)]


def _share_data(P, slots, pos_mm) -> dict:
    if P is None:
        return {"xs": [], "ys": [], "color": [], "label": []}
    return {"xs": [f32(pos_mm)] * len(slots), "ys": [f32(P["share"][:, j]) for j in slots],
            "color": [PALETTE[k % len(PALETTE)] for k in range(len(slots))], "label": [f"pair {j}" for j in slots]}


def _dyn_curve(dyn, direction) -> dict:
    cur = (dyn or {}).get(direction)
    return {"x": f32(cur["rpm"] if cur else []), "y": f32(cur["semi_amplitude"] if cur else [])}


def _baseline_line(p, x, P, key):
    if P is not None:
        p.line(f32(x), f32(P[key]), line_color=BASE, line_dash="dashed", legend_label="baseline")
    _legend(p)


def _roll_marks(ctx, which) -> dict:
    from .data import roll_landmarks_deg

    return {k: v for k, v in roll_landmarks_deg(ctx.pair)[which].items() if v is not None}


def _roll_spans(p, marks: dict):
    from bokeh.models import Label, Span

    for k, v in marks.items():
        p.add_layout(Span(location=v, dimension="height", line_color="#aaaaaa", line_dash="dotted", line_width=1))
        p.add_layout(Label(x=v, y=0, y_units="screen", text=k.upper() if k != "pitch" else "pitch",
                           text_font_size="9px", text_color="#777777", angle=math.pi / 2, x_offset=-2))


# --------------------------------------------------------------------------- other kinds
def map_figure(doc: dict):
    from bokeh.models import ColorBar, HoverTool, LinearColorMapper
    from bokeh.palettes import Viridis256

    V = np.array([[np.nan if v is None else v for v in r] for r in doc["values_um"]], dtype=float)
    xv, yv = np.array(doc["x_values"], dtype=float), np.array(doc["y_values"], dtype=float)
    key = doc.get("value_key", doc["objective"])
    if doc.get("harris"):
        p = _fig(f"Harris map: {key} against load", "pinion torque [N m]", key, width=WIDE, height=420, name="map",
                 tools=TOOLS + ",hover")
        for i, y in enumerate(yv):
            c = Viridis256[int(round(255 * i / max(1, len(yv) - 1)))]
            kw = {"legend_label": f"{doc['y']} = {y:.3g}"} if i in (0, len(yv) - 1) else {}
            p.line(xv, V[i], line_color=c, line_width=1.2, **kw)
        _legend(p)
        return p
    dx = (xv[-1] - xv[0]) / max(1, len(xv) - 1)
    dy = (yv[-1] - yv[0]) / max(1, len(yv) - 1)
    fin = V[np.isfinite(V)]
    cm = LinearColorMapper(palette=Viridis256, low=float(fin.min()) if fin.size else 0.0,
                           high=float(fin.max()) if fin.size else 1.0, nan_color=(0, 0, 0, 0))
    p = _fig(f"Design map: {key} over {doc['x']} × {doc['y']}", f"{doc['x']} [{doc.get('x_unit', '')}]", doc["y"],
             width=WIDE, height=480, name="map", x_range=(xv[0] - dx / 2, xv[-1] + dx / 2),
             y_range=(yv[0] - dy / 2, yv[-1] + dy / 2))
    r = p.image(image=[V.astype(np.float32)], x=xv[0] - dx / 2, y=yv[0] - dy / 2, dw=xv[-1] - xv[0] + dx,
                dh=yv[-1] - yv[0] + dy, color_mapper=cm)
    p.add_tools(HoverTool(renderers=[r], tooltips=[(doc["x"], "$x{0.000}"), (doc["y"], "$y{0.000}"),
                                                   (key, "@image{0.0000}")]))
    p.add_layout(ColorBar(color_mapper=cm, title=key), "right")
    b = doc.get("best")
    if b:
        p.scatter([b["x"]], [b["y"]], marker="star", size=16, color=SEL, legend_label=f"best {b['value_um']:.4g}")
        _legend(p)
    return p


def dynamics_figure(curves: dict, x_axis: str = "rpm"):
    p = _fig("Amplitude–frequency diagram (semi-amplitude of x/b; up solid, down dashed)",
             "pinion speed [rpm]" if x_axis == "rpm" else "Ω = ω_m/ω_n [-]", "semi-amplitude [-]", width=2 * WIDE,
             height=420, name="dynamics", tools=TOOLS + ",hover")
    for k, (label, dirs) in enumerate(curves.items()):
        c = PALETTE[k % len(PALETTE)]
        for direction, dash in (("up", "solid"), ("down", "dashed"), ("continuation", "dotdash")):
            cur = dirs.get(direction)
            if cur:
                p.line(cur[x_axis], cur["semi_amplitude"], line_color=c, line_dash=dash, line_width=1.8,
                       legend_label=f"{label} {direction}")
    _legend(p)
    return p


def analyze_panels(doc: dict, mods, pair):
    """STE, k(t) and load sharing of an ``analyze --json`` document (plus the reliefs when the design is known)."""
    from bokeh.layouts import column, row

    pos = doc["positions"]
    x = f32([q["position_mm"] for q in pos])
    ste = _fig("STE over one mesh cycle", "mesh position from SAP along the LOA [mm]", "STE [µm]", name="ste_panel")
    ste.line(x, f32([q["ste_um"] for q in pos]), line_color=SEL, line_width=2, legend_label=doc["design"])
    _legend(ste)
    kk = _fig("Mesh stiffness k(t) = W/STE", "mesh position [mm]", "k [N/µm]", name="k_panel")
    kk.line(x, f32([q["k_N_per_m"] / 1e6 for q in pos]), line_color=SEL, line_width=2, legend_label=doc["design"])
    _legend(kk)
    sh = _fig("Load sharing per tooth pair", "mesh position [mm]", "load share [-]", name="share_panel")
    slots = sorted({pr["slot"] for q in pos for pr in q["pairs"]})
    for k, s in enumerate(slots):
        y = [next((pr["share"] for pr in q["pairs"] if pr["slot"] == s), 0.0) for q in pos]
        sh.line(x, f32(y), line_color=PALETTE[k % len(PALETTE)], line_width=2, legend_label=f"pair {s}")
    _legend(sh)
    figs = [ste, kk, sh]
    rel = []
    if mods is not None:
        from ..geometry import pair_geometry
        from ..modifications import profile_removal
        from .data import relief_grid, roll_landmarks_deg

        geo = pair_geometry(pair)
        lm = roll_landmarks_deg(pair)
        for w, g in (("pinion", geo.pinion), ("gear", geo.gear_)):
            eps = relief_grid(g)
            f = _fig(f"{w} relief over the roll angle", "roll angle [deg]", "removal [µm]", name=f"relief_{w}_panel")
            f.line(f32(np.degrees(eps)), f32(1e6 * profile_removal(eps, mods.of(w), g.roll_tip_rad, g.roll_form_rad)),
                   line_color=SEL, line_width=2, legend_label=doc["design"])
            _roll_spans(f, {k: v for k, v in lm[w].items() if v is not None})
            _legend(f, "top_left")
            rel.append(f)
    return column(row(*figs), row(*rel)) if rel else row(*figs)


def render(layout, title: str) -> str:
    """The self-contained HTML page of a Bokeh layout."""
    from bokeh.embed import file_html
    from bokeh.resources import INLINE

    return file_html(layout, INLINE, title)
