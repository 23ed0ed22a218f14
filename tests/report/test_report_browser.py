"""The report in a real browser: the distribution's headless Chromium driven by Playwright.

No browser is downloaded: Playwright launches /usr/bin/chromium (``.ci/install-browser`` installs
it). The tests skip only when that executable is absent and the ``CI`` environment variable is not
set; in CI they fail instead. A screenshot of the page after the click is kept in
tests/artifacts/ (git-ignored).
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

import numpy as np
import pytest

from gearmod.report import make_report

pytestmark = pytest.mark.browser

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--headless", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
ARTIFACTS = Path(__file__).resolve().parents[1] / "artifacts"
FIGURES = ("geometry", "convergence", "front", "ste_panel", "k_panel", "share_panel", "relief_pinion_panel",
           "relief_gear_panel", "dyn_panel")
IDLE = "() => window.Bokeh && Bokeh.documents.length > 0 && Bokeh.documents[0].is_idle"


def _require_browser():
    if not os.path.exists(CHROMIUM):
        if os.environ.get("CI"):
            pytest.fail(f"CI: {CHROMIUM} is missing (.ci/install-browser installs the distribution's chromium)")
        pytest.skip(f"{CHROMIUM} not installed (apt-get install chromium, or .ci/install-browser)")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        pytest.fail("playwright (the test extra) is not installed: pip install playwright (never 'playwright install')")


@pytest.fixture(scope="module")
def browser():
    _require_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def report(nsga_run, tmp_path_factory) -> Path:
    return make_report(nsga_run, tmp_path_factory.mktemp("browser") / "report.html")


class Page:
    """A page of the report with every console message, page error and request recorded."""

    def __init__(self, browser, path: Path):
        self.context = browser.new_context(viewport={"width": 1400, "height": 1000}, accept_downloads=True)
        self.errors, self.requests, self.blocked = [], [], []
        self.context.route("**/*", self._route)
        self.page = self.context.new_page()
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(f"page error: {e}"))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.goto(path.as_uri(), wait_until="load")
        self.page.wait_for_function(IDLE, timeout=30_000)

    def _route(self, route):
        url = route.request.url
        if url.startswith("file:"):
            route.continue_()
        else:  # never reaches the network: recorded and refused
            self.blocked.append(url)
            route.abort()

    def js(self, code, arg=None):
        return self.page.evaluate(code, arg)

    def point_xy(self, i: int) -> tuple[float, float]:
        """Viewport coordinates of front design i (from the figure's scales and its canvas position)."""
        return tuple(self.js("""(i) => {
            const doc = Bokeh.documents[0], fig = doc.get_model_by_name('front');
            const src = doc.get_model_by_name('designs'), v = Bokeh.index.get_one(fig);
            v.el.scrollIntoView({block: 'center'});
            const r = v.canvas_view.el.getBoundingClientRect();
            return [r.left + v.frame.x_scale.compute(src.data.ppte_um[i]),
                    r.top + v.frame.y_scale.compute(src.data.harmonic_objective_um[i])];
        }""", i))

    def close(self):
        self.context.close()


def _isolated_point(pg: Page, n: int) -> int:
    """A front design other than the selected one whose point lies > 15 px from every other point."""
    xy = np.array([pg.point_xy(i) for i in range(n)])
    for j in range(1, n):
        d = np.hypot(*(xy - xy[j]).T)
        d[j] = np.inf
        if d.min() > 15:
            return j
    pytest.fail(f"no isolated front point to click among {n}: {xy.tolist()}")


def test_page_renders_offline_and_a_click_on_the_front_changes_the_panels(browser, report, nsga_run):
    pg = Page(browser, report)
    try:
        # every figure rendered: a canvas of non-zero size per figure
        sizes = pg.js("""(names) => names.map((n) => {
            const m = Bokeh.documents[0].get_model_by_name(n);
            const r = Bokeh.index.get_one(m).canvas_view.el.getBoundingClientRect(); return [r.width, r.height]; })""",
                      list(FIGURES))
        assert all(w > 100 and h > 100 for w, h in sizes), dict(zip(FIGURES, sizes, strict=True))
        assert pg.page.locator("canvas").count() >= len(FIGURES)
        n = len(json.loads((nsga_run / "record.json").read_text())["front"])
        j = _isolated_point(pg, n)
        before = pg.js("() => Array.from(Bokeh.documents[0].get_model_by_name('ste_selected').data.y)")
        x, y = pg.point_xy(j)
        pg.page.mouse.move(x, y)  # hovering shows the design's variables with their units
        mag = json.loads((nsga_run / "record.json").read_text())["front"][j]["params"]["tip_mag_pinion"]
        pg.page.get_by_text("tip_mag_pinion").first.wait_for(timeout=5_000)
        pg.page.get_by_text(f"{mag:.3f} µm").first.wait_for(timeout=5_000)  # the value with its unit
        pg.page.mouse.click(x, y)
        pg.page.wait_for_function("(j) => Bokeh.documents[0].get_model_by_name('designs').selected.indices"
                                  ".includes(j)", arg=j, timeout=5_000)
        sel = pg.js("() => Bokeh.documents[0].get_model_by_name('designs').selected.indices[0]")
        after = pg.js("() => Array.from(Bokeh.documents[0].get_model_by_name('ste_selected').data.y)")
        want = pg.js("(i) => Array.from(Bokeh.documents[0].get_model_by_name('panels').data.ste[i])", sel)
        assert after == want  # the STE panel now shows the clicked design's curve
        assert not np.allclose(after, before)
        info = pg.js("() => Bokeh.documents[0].get_model_by_name('selected_info').text")
        assert f"Selected: front {sel}" in info
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        shot = ARTIFACTS / "report-front-clicked.png"
        pg.page.screenshot(path=str(shot), full_page=True)
        print(f"screenshot: {shot}")
        assert shot.stat().st_size > 10_000
        assert pg.errors == [], pg.errors
        assert pg.blocked == [], pg.blocked
        assert pg.requests and all(u.startswith("file:") for u in pg.requests), pg.requests
    finally:
        pg.close()


def test_downloads_of_the_table_and_of_a_design(browser, report, nsga_run, tmp_path):
    from gearmod.problems.variables import make_space

    from gearmod.spec import load_case, load_design

    rec = json.loads((nsga_run / "record.json").read_text())
    pg = Page(browser, report)
    try:
        with pg.page.expect_download() as dl:
            pg.page.get_by_role("button", name="Download the table (CSV)").click()
        rows = list(csv.DictReader(io.StringIO(Path(dl.value.path()).read_text())))
        assert [r["label"] for r in rows] == [f"front {i}" for i in range(len(rec["front"]))] + ["baseline"]
        assert float(rows[0]["ppte_um"]) == pytest.approx(rec["front"][0]["ppte_um"], rel=1e-12)
        # select the last front design through the table, then download it as a DESIGN file
        k = len(rec["front"]) - 1
        pg.page.get_by_text(f"front {k}", exact=True).first.click()
        pg.page.wait_for_function("(k) => Bokeh.documents[0].get_model_by_name('designs').selected.indices[0] === k",
                                  arg=k, timeout=5_000)
        with pg.page.expect_download() as dl:
            pg.page.get_by_role("button", name="Selected design as DESIGN file (TOML)").click()
        f = tmp_path / dl.value.suggested_filename
        dl.value.save_as(f)
        assert f.name == f"kahraman1997-front-{k}.toml"
        pair = load_case("kahraman1997")
        space = make_space(pair, "8", "linear")
        x = space.from_modifications(load_design(f, pair))
        np.testing.assert_allclose(x, [rec["front"][k]["params"][n] for n in space.names], rtol=1e-9, atol=1e-9)
        assert pg.errors == [], pg.errors
        assert pg.blocked == [], pg.blocked
    finally:
        pg.close()


def test_missing_browser_skips_only_outside_ci(monkeypatch, tmp_path):
    monkeypatch.setitem(globals(), "CHROMIUM", str(tmp_path / "no-chromium"))
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception):
        _require_browser()
    monkeypatch.setenv("CI", "1")
    with pytest.raises(pytest.fail.Exception, match="CI: .* is missing"):
        _require_browser()
