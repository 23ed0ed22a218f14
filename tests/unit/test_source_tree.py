"""Issue 11 item 9: a Python started in the repository root finds ``gearmod.problems`` and the kernel.

The source folder ``gearmod/`` shadows an installed gearmod when Python runs from the root;
:mod:`gearmod._source_tree` maps ``problems/`` into it and :func:`gearmod._ext.load` refuses a
compiled kernel built from other sources. CI (``.ci/run`` step 1c) runs the same check after a
non-editable ``pip install .``.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

SNIPPET = (
    "import gearmod, gearmod.problems as P; from gearmod.spec import load_case;"
    "pr = P.PPTEProblem(load_case('tractor28x43'), samples=15, slices=1);"
    "out = pr.evaluate(pr.space.baseline_x()[None, :], return_as_dictionary=True);"
    "print(gearmod.__file__, P.__file__, float(out['F'][0, 0]))"
)


def _run(cwd, code=SNIPPET):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=120)


def test_problems_import_and_evaluate_from_the_repository_root():
    r = _run(ROOT)
    assert r.returncode == 0, r.stderr
    gm_file, p_file, f = r.stdout.split()
    assert Path(gm_file).resolve().parent == ROOT / "gearmod"  # the source tree was imported ...
    assert Path(p_file).resolve().parent == ROOT / "problems"  # ... and problems/ is gearmod.problems
    assert 0.5 < float(f) < 50.0  # the baseline PPTE in micrometres (the problems report F in um)


def test_a_kernel_built_from_other_sources_is_refused(tmp_path):
    """Copy the checkout, edit a kernel source without rebuilding: loading the kernel must fail clearly."""
    dst = tmp_path / "src"
    shutil.copytree(ROOT, dst, ignore=shutil.ignore_patterns(".git", "*.c", "build", "gearmod-out", ".hypothesis",
                                                              "__pycache__", ".benchmarks"))
    if not any((dst / "gearmod" / "_ext").glob("lsa_kernel*.so")):
        pytest.fail("the compiled kernel is not built in place (pip install -e . builds it)")
    with open(dst / "cython_ext" / "lsa_kernel.pyx", "a") as fh:
        fh.write("\n# edited\n")
    r = _run(dst)
    assert r.returncode != 0
    assert "built from other sources" in r.stderr and "build_ext --inplace" in r.stderr


def test_the_finder_is_inactive_for_an_installed_layout(tmp_path):
    """A package folder that has its own problems/ (a wheel's layout) is not a source checkout."""
    from gearmod import _source_tree

    assert _source_tree.is_source_checkout()  # this checkout
    fake = tmp_path / "gearmod"
    (fake / "problems").mkdir(parents=True)
    (tmp_path / "setup.py").write_text("")
    (tmp_path / "problems").mkdir()
    (tmp_path / "problems" / "__init__.py").write_text("")
    orig = (_source_tree.PACKAGE_DIR, _source_tree.ROOT)
    try:
        _source_tree.PACKAGE_DIR, _source_tree.ROOT = fake, tmp_path
        assert not _source_tree.is_source_checkout()
    finally:
        _source_tree.PACKAGE_DIR, _source_tree.ROOT = orig


def test_the_source_digest_covers_every_kernel_source():
    """The digest must change when any .pyx/.pxi/.pxd changes (an empty glob once hashed nothing)."""
    import hashlib

    from gearmod import _source_tree

    sources = sorted(_source_tree.KERNEL_SOURCES.glob("*.p[xy][xid]"))
    assert any(p.suffix == ".pyx" for p in sources)
    assert _source_tree.source_hash() != hashlib.sha256(b"").hexdigest()[:16]
    assert len(sources) == len(list(_source_tree.KERNEL_SOURCES.glob("*.pyx"))) + len(
        list(_source_tree.KERNEL_SOURCES.glob("*.px[id]")))


def test_the_installed_kernel_is_found_behind_the_checkouts_own_egg_info(tmp_path, monkeypatch):
    """`pip install .` leaves gearmod.egg-info in the checkout (first on sys.path, no direct_url.json):
    the distribution that pip installed from this checkout is still the one whose kernel is used."""
    import importlib.metadata as md
    import json as _json

    from gearmod import _source_tree

    ext = tmp_path / "site" / "gearmod" / "_ext"
    ext.mkdir(parents=True)

    class Dist:
        def __init__(self, direct):
            self.direct = direct

        def read_text(self, name):
            return self.direct if name == "direct_url.json" else None

        def locate_file(self, rel):
            return tmp_path / "site" / rel

    egg = Dist(None)
    other = Dist(_json.dumps({"url": "file:///elsewhere", "dir_info": {}}))
    ours = Dist(_json.dumps({"url": f"file://{_source_tree.ROOT}", "dir_info": {}}))
    monkeypatch.setattr(md, "distributions", lambda name=None: [egg, other, ours])
    assert _source_tree.installed_ext_dir() == ext
    monkeypatch.setattr(md, "distributions", lambda name=None: [egg, other])
    assert _source_tree.installed_ext_dir() is None
