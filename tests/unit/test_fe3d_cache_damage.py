"""A damaged 3-D FE cache file is refused and removed, never read into a result (found by a hostile-input review:
a truncated, empty, foreign or reshaped ``fe3d_*.npz`` ended in an internal error, and one with its numbers scaled
x10 gave k0 58.5 instead of 252.8 N/um with exit 0). Uses the shipped coarse table (tests/data/fe3d/), no meshing."""

from __future__ import annotations

import importlib.util
import io
import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from gearmod.compliance import fe3d
from gearmod.compliance.fe import DamagedTable

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "fe3d"


def _script():
    spec = importlib.util.spec_from_file_location("fe3d_fixture", ROOT / "studies" / "fe3d_fixture.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _arrays(path):
    with np.load(path, allow_pickle=False) as d:
        return {k: d[k] for k in d.files}


def _write(path, arrays):
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())


def _table_file():
    return next(DATA.glob("fe3d_*.npz"))


def _scaled_with_digest(path):
    """The table as save_influence writes it now (with its digest), then its numbers scaled x10 by hand."""
    tab = fe3d.load_influence(path)
    fe3d.save_influence(tab, path)
    a = _arrays(path)
    a["self_q"] = a["self_q"] * 10.0
    a["cross_q"] = a["cross_q"] * 10.0
    _write(path, a)


def _damage(kind, path):
    data = path.read_bytes()
    if kind == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "random":
        path.write_bytes(np.random.default_rng(1).bytes(4096))
    elif kind == "foreign":
        _write(path, {"a": np.arange(3.0)})
    elif kind == "reshaped":
        a = _arrays(path)
        a["self_q"] = a["self_q"][:2]
        _write(path, a)
    elif kind == "nan":
        a = _arrays(path)
        a["self_q"] = np.full_like(a["self_q"], np.nan)
        _write(path, a)
    elif kind == "scaled":
        _scaled_with_digest(path)
    elif kind == "pickled":
        a = _arrays(path)
        buf = io.BytesIO()
        np.savez(buf, **{**a, "meta": np.array([{"x": 1}], dtype=object)})
        path.write_bytes(buf.getvalue())
    else:
        raise AssertionError(kind)


KINDS = ("truncated", "empty", "random", "foreign", "reshaped", "nan", "scaled", "pickled")


@pytest.mark.parametrize("kind", KINDS)
def test_a_damaged_table_is_refused_by_the_reader(kind, tmp_path):
    path = tmp_path / _table_file().name
    shutil.copy(_table_file(), path)
    _damage(kind, path)
    with pytest.raises(DamagedTable):
        fe3d.load_influence(path)


def test_the_shipped_and_a_rewritten_table_are_read(tmp_path):
    path = tmp_path / _table_file().name
    shutil.copy(_table_file(), path)
    a = fe3d.load_influence(path)  # an earlier gearmod's file: no digest, its shapes and values checked
    fe3d.save_influence(a, path)
    assert "arrays_sha256" in json.loads(str(np.load(path)["meta"]))  # written with its digest, checked on reading
    b = fe3d.load_influence(path)
    assert b.meta == a.meta and np.array_equal(a.self_q, b.self_q)


@pytest.mark.parametrize("kind", ["truncated", "scaled"])
def test_the_cache_drops_a_damaged_file_and_says_so(kind, tmp_path, monkeypatch, capsys):
    mod = _script()
    shutil.copytree(DATA, tmp_path / "cache")
    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))
    path = tmp_path / "cache" / _table_file().name
    _damage(kind, path)
    g, st, eps_a = mod.fixture_inputs()
    with pytest.raises(FileNotFoundError):  # build=False: not rebuilt here, and not read
        fe3d.influence(g, mod.FACE_WIDTH_M, st, contact_ratio=eps_a, build=False, **mod.GRID)
    assert not path.exists()
    assert "is damaged" in capsys.readouterr().err


def test_a_damaged_body_table_is_refused(tmp_path):
    from gearmod.compliance.fe3d_pair import _load_body_table

    src = next(DATA.glob("fe3dbody_*.npz"))
    path = tmp_path / src.name
    shutil.copy(src, path)
    _load_body_table(path, "k")  # as shipped
    a = _arrays(path)
    a["cross_q"] = a["cross_q"][:, :1]
    _write(path, a)
    with pytest.raises(DamagedTable):
        _load_body_table(path, "k")
    shutil.copy(src, path)
    a = _arrays(path)
    digest = fe3d.arrays_digest(a["roll_rad"], a["self_q"], a["cross_q"], a["depth_m"])
    _write(path, {**a, "self_q": a["self_q"] * 10.0, "meta": np.array(json.dumps({"arrays_sha256": digest}))})
    with pytest.raises(DamagedTable, match="digest"):
        _load_body_table(path, "k")
    assert zipfile.is_zipfile(path)


def test_a_cache_that_cannot_be_written_is_said(tmp_path, monkeypatch, capsys):
    """A cache folder that cannot be written (here: below a regular file) was dropped silently, every run paying the
    build; the table is still returned, and one line says it is kept for this run only."""
    mod = _script()
    tab = fe3d.load_influence(_table_file())
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("GEARMOD_CACHE", str(blocker / "cache"))
    monkeypatch.setattr(fe3d, "build_influence", lambda *a, **k: tab)  # no meshing: the fixture stands for a build
    g, st, eps_a = mod.fixture_inputs()
    got = fe3d.influence(g, mod.FACE_WIDTH_M, st, contact_ratio=eps_a, **mod.GRID)
    assert got is tab
    err = capsys.readouterr().err
    assert "gearmod: cannot write the cache file" in err and "kept for this run only" in err
