"""Benchmark: size and render time of the report of a 100 × 100 NSGA-II run (issue 18).

Targets: the report of a two-objective NSGA-II run with a population of 100 over 100 generations
is ≤ 8 MB, and in headless Chromium its plots are rendered within 3 s of the load event (median
of 3 page loads).

The run: tractor28x43, ``--objective both --algorithm nsga2 --pop 100 --generations 100
--samples 15``, seed 1, with ONE face slice (``slices=1``, for speed: the run and the report's
re-analysis use the same contact model, ``gearmod report --slices 1``).

Render time: each load opens the file in a fresh browser context of the distribution's Chromium
(/usr/bin/chromium, driven by Playwright; no network). A script installed before the page's own
records ``performance.now()`` at the load event and then, once per animation frame, checks that
Bokeh's document is idle and that every figure has a canvas of non-zero size; the first frame
where that holds is "rendered". The baseline measured in the same run is a minimal Bokeh page
(one scatter plot, the same inlined BokehJS); its render time and the ratio are printed too.

Run: ``python studies/benchmarks/bench_report.py [--loads 3] [--keep DIR]``. With these settings the
tractor front is small (PPTE and the harmonic objective hardly conflict at 15 samples); a larger
front: ``--case kahraman1997 --samples 0 --slices 10`` (converged evaluation, ~200 designs).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
SIZE_TARGET_MB, RENDER_TARGET_S = 8.0, 3.0

PROBE = """
(() => {
  window.__gm = {load: null, rendered: null};
  window.addEventListener('load', () => {
    window.__gm.load = performance.now();
    const tick = () => {
      const B = window.Bokeh;
      if (B && B.documents.length && B.documents[0].is_idle) {
        const figs = B.documents[0].all_models ? [...B.documents[0].all_models].filter(
          (m) => m.type === 'Figure' || (m.constructor && m.constructor.name === 'Figure')) : [];
        const ok = figs.length > 0 && figs.every((m) => {
          const v = B.index.get_one(m); if (!v) return false;
          const r = v.canvas_view.el.getBoundingClientRect(); return r.width > 0 && r.height > 0; });
        if (ok) { window.__gm.rendered = performance.now(); window.__gm.figures = figs.length; return; }
      }
      requestAnimationFrame(tick);
    };
    tick();
  });
})();
"""


def make_run(out: Path, case: str, samples: int | None, slices: int) -> tuple[dict, float]:
    from gearmod.problems.problems import contact_model
    from gearmod.problems.runner import RunSpec, run_optimisation

    from gearmod.spec import load_case

    pair = load_case(case)
    spec = RunSpec(case=pair, objective="both", algorithm="nsga2", pop=100, generations=100, samples=samples, seed=1)
    t0 = time.perf_counter()
    rec = run_optimisation(spec, out_dir=out, model=contact_model(pair, samples, "analytical", slices))
    return rec, time.perf_counter() - t0


def minimal_page(path: Path) -> Path:
    from bokeh.embed import file_html
    from bokeh.plotting import figure
    from bokeh.resources import INLINE

    p = figure(width=400, height=300)
    p.scatter([1, 2, 3], [3, 1, 2])
    path.write_text(file_html(p, INLINE, "baseline"), encoding="utf-8")
    return path


def render_times(browser, path: Path, loads: int) -> tuple[list[float], int, list[str]]:
    times, blocked = [], []
    figures = 0
    for _ in range(loads):
        ctx = browser.new_context(viewport={"width": 1400, "height": 1000})
        ctx.route("**/*", lambda r: r.continue_() if r.request.url.startswith("file:")
                  else (blocked.append(r.request.url), r.abort()))
        page = ctx.new_page()
        page.add_init_script(PROBE)
        page.goto(path.as_uri(), wait_until="load")
        page.wait_for_function("() => window.__gm && window.__gm.rendered !== null", timeout=60_000, polling=50)
        g = page.evaluate("() => window.__gm")
        times.append((g["rendered"] - g["load"]) / 1e3)
        figures = g["figures"]
        ctx.close()
    return times, figures, blocked


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--loads", type=int, default=3, help="page loads for the median (default 3)")
    ap.add_argument("--keep", default=None, metavar="DIR", help="keep the run folder and the report in DIR")
    ap.add_argument("--case", default="tractor28x43", help="the case (default tractor28x43)")
    ap.add_argument("--samples", type=int, default=15, help="samples per mesh cycle; 0 = converged (default 15)")
    ap.add_argument("--slices", type=int, default=1, help="face slices of run and report (default 1)")
    a = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    from gearmod.report import make_report

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(a.keep) if a.keep else Path(tmp)
        root.mkdir(parents=True, exist_ok=True)
        samples = a.samples or None
        rec, t_run = make_run(root / "run", a.case, samples, a.slices)
        t0 = time.perf_counter()
        html = make_report(root / "run", root / "report.html", slices=a.slices)
        t_rep = time.perf_counter() - t0
        size_mb = html.stat().st_size / 1e6
        base = minimal_page(root / "minimal.html")
        print(f"run: {a.case} nsga2 pop 100 x 100 generations, samples {samples or 'converged'}, {a.slices} "
              f"slice(s): {rec['n_evals']} evaluations "
              f"in {t_run:.1f} s, front of {len(rec['front'])} designs")
        print(f"report: {html} made in {t_rep:.1f} s")
        verdict = "PASS" if size_mb <= SIZE_TARGET_MB else "FAIL"
        print(f"size: {size_mb:.2f} MB (target <= {SIZE_TARGET_MB:g} MB): {verdict}")
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            try:
                t_base, _, bl0 = render_times(b, base, a.loads)
                t_page, nfig, bl1 = render_times(b, html, a.loads)
            finally:
                b.close()
        med, med0 = statistics.median(t_page), statistics.median(t_base)
        print(f"render after the load event, {nfig} figures: {', '.join(f'{t:.3f}' for t in t_page)} s; median "
              f"{med:.3f} s (target <= {RENDER_TARGET_S:g} s): {'PASS' if med <= RENDER_TARGET_S else 'FAIL'}")
        print(f"baseline (minimal Bokeh page, same run): median {med0:.3f} s; report / baseline = "
              f"{med / med0 if med0 > 0 else float('inf'):.1f}x")
        if bl0 or bl1:
            print(f"network requests refused: {bl0 + bl1}")
        ok = size_mb <= SIZE_TARGET_MB and med <= RENDER_TARGET_S and not (bl0 or bl1)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
