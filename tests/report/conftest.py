"""Run folders for the report tests (made once per session by the real commands) and the ``browser`` marker."""

from __future__ import annotations

import base64
import contextlib
import gzip
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest


def pytest_configure(config):
    config.addinivalue_line("markers", "browser: opens the report in headless Chromium (Playwright)")


def gearmod(*argv) -> str:
    """``gearmod ARGV`` in this process; its stdout (the command must succeed)."""
    from gearmod.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    assert rc == 0, err.getvalue()
    return out.getvalue()


# a small two-objective run with a front of several designs (kahraman1997 gives 6 with seed 1)
NSGA_ARGS = ("optimize", "kahraman1997", "--objective", "both", "--algorithm", "nsga2", "--pop", "30",
             "--generations", "15", "--samples", "15", "--seed", "1", "--json")


@pytest.fixture(scope="session")
def nsga_run(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("runs") / "nsga"
    gearmod(*NSGA_ARGS, "--out", d)
    rec = json.loads((d / "record.json").read_text())
    assert len(rec["front"]) >= 3, "the fixture needs a front of at least three designs (knee and extremes)"
    return d


@pytest.fixture(scope="session")
def ga_run(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("runs") / "ga"
    gearmod("optimize", "kahraman1997", "--pop", "8", "--generations", "3", "--samples", "15", "--json", "--out", d)
    return d


@pytest.fixture(scope="session")
def json_runs(tmp_path_factory) -> dict:
    """map, dynamics and analyze folders: their --json documents saved with save_run_json."""
    from gearmod.report import save_run_json

    root = tmp_path_factory.mktemp("jsonruns")
    docs = {
        "map": gearmod("map", "kahraman1997", "--grid", "5", "--samples", "15", "--json"),
        "harris": gearmod("map", "kahraman1997", "--x", "torque", "--grid", "4", "--samples", "15", "--json"),
        "dynamics": gearmod("dynamics", "kahraman1997", "--points", "4", "--serial", "--no-progress", "--json"),
        "analyze": gearmod("analyze", "kahraman1997", "--samples", "15", "--slices", "1", "--json"),
    }
    out = {}
    for kind, text in docs.items():
        out[kind] = root / kind
        save_run_json(json.loads(text), out[kind], command="map" if kind == "harris" else kind)
    return out


# --------------------------------------------------------------------------- the embedded Bokeh document

def _decode(v):
    if isinstance(v, dict):
        t = v.get("type")
        if t == "ndarray":
            arr = v["array"]
            if isinstance(arr, dict) and arr.get("type") == "bytes":
                raw = base64.b64decode(arr["data"])
                if raw[:2] == b"\x1f\x8b":
                    raw = gzip.decompress(raw)
                return np.frombuffer(raw, dtype=np.dtype(v["dtype"]).newbyteorder("<")).reshape(v["shape"])
            return np.asarray(_decode(arr), dtype=v["dtype"])
        if t == "map":
            return {k: _decode(x) for k, x in v.get("entries", [])}
        if t == "number":  # NaN / infinities
            return {"nan": np.nan, "-inf": -np.inf, "+inf": np.inf}.get(v.get("value"), np.nan)
        return {k: _decode(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_decode(x) for x in v]
    return v


def document(html: str) -> dict:
    """The document JSON (the one <script type="application/json"> of file_html)."""
    m = re.search(r'<script type="application/json" id="[^"]+">\s*(.*?)\s*</script>', html, re.S)
    assert m, "no embedded Bokeh document"
    docs = json.loads(m.group(1))
    assert len(docs) == 1
    return next(iter(docs.values()))


def models_by_name(html: str) -> dict:
    """{name: attributes} of every named model of the document (data decoded to NumPy)."""
    out = {}

    def walk(o):
        if isinstance(o, dict):
            if o.get("type") == "object" and "attributes" in o:
                attrs = o["attributes"]
                if isinstance(attrs.get("name"), str):
                    out[attrs["name"]] = {"_model": o.get("name"), **{k: _decode(v) for k, v in attrs.items()}}
            for v in o.values():
                walk(v)
        elif isinstance(o, list):
            for v in o:
                walk(v)

    walk(document(html)["roots"])
    return out


@pytest.fixture
def bokeh_models():
    """models_by_name(html) -> {name: attributes} of the report's Bokeh document."""
    return models_by_name


@pytest.fixture(scope="session")
def dynamic_run(tmp_path_factory) -> Path:
    """A (tiny) run of the dynamic objective: its record has no settings and a list history."""
    d = tmp_path_factory.mktemp("runs") / "dynamic"
    gearmod("optimize", "kahraman1997", "--objective", "dynamic", "--algorithm", "de", "--pop", "4",
            "--generations", "1", "--points", "3", "--json", "--out", d)
    return d
