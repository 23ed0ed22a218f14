"""The public Python API (issue 14 item 2): top-level names, light import, signatures, pymoo keywords, G sign."""

from __future__ import annotations

import doctest
import inspect
import json
import os
import pydoc
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gearmod
from gearmod.errors import GearmodInputError

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("numpy", "scipy", "pymoo", "casadi", "matplotlib")


def test_import_gearmod_imports_no_numerical_library():
    code = ("import json, sys, gearmod; "
            f"print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in {HEAVY!r})))")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=ROOT,
                         timeout=60, check=True)
    assert json.loads(out.stdout) == []


def test_lazy_names_are_the_defining_modules_objects():
    import gearmod.problems
    import gearmod.problems.dynamic_problem

    import gearmod.contact
    import gearmod.spec_types

    assert gearmod.PPTEProblem is gearmod.problems.PPTEProblem
    assert gearmod.HarmonicProblem is gearmod.problems.HarmonicProblem
    assert gearmod.MethodGA is gearmod.problems.MethodGA
    assert gearmod.HeuristicSweep is gearmod.problems.HeuristicSweep
    assert gearmod.GrayBinaryProblem is gearmod.problems.GrayBinaryProblem
    assert gearmod.DynamicDesignProblem is gearmod.problems.dynamic_problem.DynamicDesignProblem
    assert gearmod.ContactSettings is gearmod.contact.ContactSettings
    assert gearmod.GearPair is gearmod.spec_types.GearPair
    for name in gearmod.__all__:
        assert getattr(gearmod, name) is not None, name
        assert name in dir(gearmod)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        gearmod.nope  # noqa: B018


def test_py_typed_marker_is_shipped():
    assert (ROOT / "gearmod" / "py.typed").is_file()


@pytest.mark.parametrize("name", ["GearDesignProblem", "PPTEProblem", "HarmonicProblem",
                                  "StiffnessHarmonicProblem", "PPTEHarmonicProblem"])
def test_help_shows_the_real_parameters_not_pymoos(name):
    cls = getattr(gearmod, name)
    params = inspect.signature(cls).parameters
    assert list(params)[:1] == ["pair"]
    assert {"variables", "relief", "samples", "slices", "torques_Nm", "max_pressure_MPa", "kwargs"} <= set(params)
    assert params["samples"].default is None  # converged, as the CLI
    text = pydoc.render_doc(cls, renderer=pydoc.plaintext)
    assert "samples: 'int | None' = None" in text  # help() shows gearmod's signature ...
    assert "the parameters are those of the class docstring" in text  # ... and its own __init__ doc
    assert "samples : int or None" in gearmod.GearDesignProblem.__doc__  # the numpy Parameters section
    assert "n_var: Number of variables" not in text  # pymoo's constructor docstring no longer inherited


def test_pymoo_keywords_pass_through(tmp_path):
    from pymoo.core.problem import LoopedElementwiseEvaluation

    calls = []
    runner = LoopedElementwiseEvaluation()
    pr = gearmod.PPTEProblem(gearmod.load_case("tractor28x43"), samples=15, slices=1,
                             elementwise_runner=runner, callback=lambda X, out: calls.append(len(X)))
    assert pr.elementwise_runner is runner
    pr.evaluate(np.vstack([pr.space.baseline_x()] * 2))
    assert calls == [2]  # pymoo called the callback after the evaluation of the 2 designs
    with pytest.raises(GearmodInputError) as e:
        gearmod.PPTEProblem(gearmod.load_case("tractor28x43"), samples=15, n_var=3)
    assert e.value.field == "n_var"


def test_g_is_the_scaled_signed_slack_of_the_static_problem():
    pair = gearmod.load_case("tractor28x43")
    loose = gearmod.PPTEProblem(pair, samples=15, slices=1, max_pressure_MPa=1e5)
    tight = gearmod.PPTEProblem(pair, samples=15, slices=1, max_pressure_MPa=1.0)
    pair_x = loose.space.baseline_x()[None, :]
    x0 = loose.evaluate(pair_x, return_as_dictionary=True)
    x1 = tight.evaluate(pair_x, return_as_dictionary=True)
    p = float(loose.metrics(pair_x)["max_pressure_MPa"][0])
    assert x0["G"].shape == (1, 2) and x0["G"][0, 0] == 0.0  # evaluated: status slack 0
    assert x0["G"][0, 1] == pytest.approx(p / 1e5 - 1.0, rel=1e-12) and x0["G"][0, 1] < 0  # feasible margin
    assert x1["G"][0, 1] == pytest.approx(p / 1.0 - 1.0, rel=1e-12) and x1["G"][0, 1] > 0  # violated


def test_g_of_the_dynamic_problem_is_zero_when_every_point_succeeds():
    from gearmod.problems.dynamic_problem import SyntheticDesignFamily

    pr = gearmod.DynamicDesignProblem(SyntheticDesignFamily(), [0.0], [1.0], omega_range=(0.9, 1.0), n_points=2)
    out = pr.evaluate(np.array([[0.5]]), return_as_dictionary=True)
    assert np.all(np.isfinite(out["F"])) and out["G"].shape == (1, 1)
    assert out["G"][0, 0] == 0.0  # as the static problems' status column: 0 evaluated, > 0 flagged
    f, g, _ = pr.peak(np.array([0.5]))
    assert g == 0.0 and f == out["F"][0, 0]


def test_registry_default_evaluation_matches_the_classes_and_the_cli():
    from gearmod.problems.registry import BenchmarkProblem, get_benchmark, get_problem

    class_default = inspect.signature(gearmod.GearDesignProblem).parameters["samples"].default
    field_default = BenchmarkProblem.__dataclass_fields__["samples"].default
    assert field_default == class_default is None
    pr = get_problem("tractor28x43-ppte-8")
    assert pr.samples is None and pr.evaluation == gearmod.PPTEProblem(pr.pair).evaluation == "converged"
    assert get_problem("tractor28x43-ppte-8-m15").samples == 15
    assert get_benchmark("tractor28x43-ppte-8-converged").best_known == get_benchmark("tractor28x43-ppte-8").best_known
    assert get_benchmark("tractor28x43-ppte-8-m15").best_known != get_benchmark("tractor28x43-ppte-8").best_known


@pytest.mark.parametrize("obj", ["gearmod", "gearmod.problems.problems"])
def test_docstring_examples_run(obj):
    import importlib

    mod = importlib.import_module(obj)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS, verbose=False)
    assert res.attempted >= 2 and res.failed == 0
