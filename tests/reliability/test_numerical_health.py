"""Numerical health of the test configuration (issue 8, item 6 / brief item 5).

- warnings are errors: pyproject's pytest ``filterwarnings`` starts with ``error`` and every
  exception is narrow (a message pattern, never a whole category or module); a numpy RuntimeWarning,
  a scipy/pymoo warning raised through ``warnings`` and a DeprecationWarning all fail a test;
- CasADi reports through its own C++ logger, not Python warnings: a dynamics run must print no
  ``WARNING`` on the process's real stdout/stderr (captured at the file-descriptor level);
- no test depends on wall time: no assert of any test module compares a wall-time quantity
  (``perf_counter``, ``monotonic``, ``seconds``, ``elapsed`` ...) with anything but 0, and every
  hypothesis test sets ``deadline=None`` (hypothesis' default 200 ms deadline is a wall-time check).
"""

from __future__ import annotations

import ast
import tomllib
import warnings

import numpy as np
import pytest

from .conftest import ROOT

WALL = {"perf_counter", "perf_counter_ns", "monotonic", "process_time", "elapsed", "duration", "seconds",
        "wall_time", "timeit", "time_ns"}


def test_pyproject_makes_warnings_errors():
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    fw = cfg["filterwarnings"]
    assert fw[0] == "error"
    for entry in fw[1:]:
        action, _, rest = entry.partition(":")
        assert action in ("ignore", "default", "error"), entry
        message = rest.split(":")[0]
        assert action != "ignore" or (message and message not in (".*", "")), f"blanket ignore: {entry}"


def test_warnings_raise_in_tests():
    with pytest.raises(RuntimeWarning):
        np.array([1.0]) / np.array([0.0])
    with pytest.raises(RuntimeWarning):
        np.log(np.array([-1.0]))
    with pytest.raises(DeprecationWarning):
        warnings.warn("x", DeprecationWarning, stacklevel=1)
    with pytest.raises(UserWarning):
        warnings.warn("a pymoo-style hint that is not the compiled-modules one", UserWarning, stacklevel=1)


def test_scipy_warning_is_an_error():
    from scipy import integrate

    with pytest.raises(integrate.IntegrationWarning):
        integrate.quad(lambda x: 1.0 / np.sqrt(abs(x - 0.3)) if x != 0.3 else 0.0, 0.0, 1.0, limit=3)


def test_casadi_dynamics_prints_no_warnings(capfd):
    """A short dynamics sweep of kahraman1997 (CasADi integrator): nothing on the real fds says WARNING."""
    from gearmod.cli import main

    code = main(["dynamics", "kahraman1997", "--points", "3", "--serial", "--no-progress", "--json"])
    out, err = capfd.readouterr()
    assert code == 0, err[-2000:]
    out = out.upper().replace('"WARNING"', "").replace('"NUMERICAL_WARNINGS"', "")  # the keys, not a warning
    assert "WARNING" not in out and "WARNING" not in err.upper(), err[-2000:]


# --------------------------------------------------------------------------- wall time
def _mentions_wall(node) -> bool:
    for n in ast.walk(node):
        if isinstance(n, ast.Name) and n.id in WALL:
            return True
        if isinstance(n, ast.Attribute) and n.attr in WALL:
            return True
        if isinstance(n, ast.Subscript) and isinstance(n.slice, ast.Constant) and n.slice.value in WALL:
            return True
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute) and n.func.attr == "time" and \
                isinstance(n.func.value, ast.Name) and n.func.value.id == "time":
            return True
    return False


def _zero(node) -> bool:
    return isinstance(node, ast.Constant) and node.value in (0, 0.0)


def _test_files():
    return sorted(p for p in (ROOT / "tests").rglob("*.py"))


def test_no_test_asserts_on_wall_time():
    bad = []
    for f in _test_files():
        tree = ast.parse(f.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Assert):
                continue
            for cmp in (n for n in ast.walk(node.test) if isinstance(n, ast.Compare)):
                sides = [cmp.left, *cmp.comparators]
                if any(_mentions_wall(s) for s in sides) and not any(_zero(s) for s in sides):
                    bad.append(f"{f.relative_to(ROOT)}:{node.lineno}: {ast.unparse(node.test)[:100]}")
    assert not bad, "\n".join(bad)


def test_every_hypothesis_test_has_no_deadline():
    bad = []
    for f in _test_files():
        tree = ast.parse(f.read_text(encoding="utf-8"))
        for fn in (n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))):
            names = [ast.unparse(d) for d in fn.decorator_list]
            if not any(d.startswith(("given", "hypothesis.given")) for d in names):
                continue
            ok = any(("deadline=None" in d) or d.startswith("fuzz_settings") for d in names)
            if not ok:
                bad.append(f"{f.relative_to(ROOT)}:{fn.lineno} {fn.name}")
    assert not bad, "hypothesis tests with the default (wall-time) deadline:\n" + "\n".join(bad)


def test_this_scan_sees_a_wall_time_assert():
    """The scanner itself flags `assert rec["seconds"] < 5` and accepts `>= 0`."""
    src = 'def t(rec):\n    assert rec["seconds"] < 5\n    assert rec["seconds"] >= 0\n'
    tree = ast.parse(src)
    flagged = []
    for node in (n for n in ast.walk(tree) if isinstance(n, ast.Assert)):
        cmp = node.test
        sides = [cmp.left, *cmp.comparators]
        flagged.append(any(_mentions_wall(s) for s in sides) and not any(_zero(s) for s in sides))
    assert flagged == [True, False]
