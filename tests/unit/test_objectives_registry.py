"""The objective registry (gearmod.objectives): contents, evaluation labels, kernel needs, and the
problems, run records, CSV columns and CLI choices that are derived from it (real kernel, M = 15)."""

from __future__ import annotations

import csv
import dataclasses
import types

import numpy as np
import pytest

from gearmod import objectives as registry
from gearmod.errors import GearmodInputError
from gearmod.objectives import Objective, ObjectiveUnavailable
from gearmod.objectives.registry import _REGISTRY
from gearmod.spec import load_case


@pytest.fixture(scope="module")
def tractor():
    return load_case("tractor28x43")


@pytest.fixture(scope="module")
def model15(tractor):
    from gearmod.problems.problems import contact_model

    return contact_model(tractor, 15, "analytical")


def _ste_pp(result):
    """A test objective computed from the optional STE samples (peak-to-peak of the samples) [µm]."""
    s = np.asarray(result.ste_samples_m, dtype=float)
    return (s.max(axis=1) - s.min(axis=1)) * 1e6


EXTRA = Objective(
    name="test-ste-pp",
    key="test_ste_pp_um",
    unit="um",
    description="peak-to-peak of the STE samples (test objective)",
    needs=("ste_samples_m",),
    computed_from="uniform samples",
    compute=_ste_pp,
    order=1000,
)


@pytest.fixture
def extra_objective(monkeypatch):
    """EXTRA registered for one test only (the registry is restored afterwards)."""
    monkeypatch.setitem(_REGISTRY, EXTRA.name, EXTRA)
    return EXTRA


class SamplesModel:
    """The real kernel, recording whether the optional ``ste_samples_m`` field was requested."""

    def __init__(self, model):
        self.inner = model
        self.settings = model.settings
        self.requests = []

    def evaluate_rows(self, rows, kinds, torque_Nm=None, *, ste_samples=False):
        self.requests.append(ste_samples)
        return self.inner.evaluate_rows(rows, kinds, torque_Nm=torque_Nm, ste_samples=ste_samples)


class LegacyModel:
    """A kernel whose ``evaluate_rows`` has no ``ste_samples`` keyword (an older kernel)."""

    def __init__(self, model):
        self.inner, self.settings = model, model.settings

    def evaluate_rows(self, rows, kinds, torque_Nm=None):
        return self.inner.evaluate_rows(rows, kinds, torque_Nm=torque_Nm)


class StrippedModel:
    """The real kernel whose results lack some fields (an older or partial kernel)."""

    def __init__(self, model, drop):
        self.inner, self.drop, self.settings = model, set(drop), model.settings

    def evaluate_rows(self, rows, kinds, torque_Nm=None):
        res = self.inner.evaluate_rows(rows, kinds, torque_Nm=torque_Nm)
        return _with(res, **{f: None for f in self.drop})


def _with(res, **fields):
    ns = types.SimpleNamespace(**{f.name: getattr(res, f.name) for f in dataclasses.fields(res)})
    for k, v in fields.items():
        setattr(ns, k, v)
    return ns


# --------------------------------------------------------------------------- contents
def test_registry_holds_the_named_objectives_with_their_json_keys():
    by_name = {o.name: o for o in registry.objectives()}
    assert registry.names()[:3] == ("ppte", "harmonics", "harmonics-k")
    assert by_name["ppte"].key == "ppte_um" and by_name["ppte"].unit == "um"
    assert by_name["harmonics"].key == "harmonic_objective_um"
    assert by_name["harmonics-k"].key == "k_harmonic_objective_N_per_um"
    assert by_name["harmonics-k"].unit == "N_per_um"
    assert by_name["ppte"].needs == ("ppte_m",)
    assert by_name["harmonics"].needs == ("ste_harmonics_m",)
    assert by_name["harmonics-k"].needs == ("k_harmonics_N_per_m",)
    assert by_name["ppte"].computed_from == "refined extrema"
    assert by_name["harmonics"].computed_from == by_name["harmonics-k"].computed_from == "uniform samples"
    assert registry.COMBINATIONS["both"] == ("ppte", "harmonics")
    assert registry.problem_names() == registry.names() + ("both",)
    assert len(set(registry.keys())) == len(registry.keys())
    for o in registry.objectives():
        assert o.key.endswith("_" + o.unit) and o.computed_from in registry.registry.SOURCES and o.needs


def test_fourier_tools_stay_importable_from_gearmod_objectives():
    from gearmod.objectives import FourierSeries, fourier_series, harmonic_amplitudes, peak_to_peak

    theta = 2 * np.pi * np.arange(16) / 16
    y = 1.0 + 0.5 * np.cos(theta - 0.3) + 0.25 * np.cos(3 * theta)
    fs = fourier_series(y, 3)
    assert isinstance(fs, FourierSeries)
    assert fs.mean == pytest.approx(1.0) and fs.amplitudes == pytest.approx([0.5, 0.0, 0.25], abs=1e-12)
    assert harmonic_amplitudes(y, 3) == pytest.approx([0.5, 0.0, 0.25], abs=1e-12)
    assert peak_to_peak(y) == pytest.approx(y.max() - y.min())


def test_register_refuses_inconsistent_objectives(monkeypatch):
    monkeypatch.setattr(registry.registry, "_REGISTRY", dict(_REGISTRY))
    base = dict(name="x", key="x_um", unit="um", description="x", needs=("ppte_m",),
                computed_from="uniform samples", compute=lambda r: r.ppte_m)
    with pytest.raises(ValueError, match="computed_from"):
        registry.register(Objective(**{**base, "computed_from": "somehow"}))
    with pytest.raises(ValueError, match="must end with its unit"):
        registry.register(Objective(**{**base, "key": "x_mm"}))
    with pytest.raises(ValueError, match="already the key of ppte"):
        registry.register(Objective(**{**base, "key": "ppte_um"}))
    with pytest.raises(ValueError, match="reserved"):
        registry.register(Objective(**{**base, "name": "both"}))
    with pytest.raises(ValueError, match="at least one"):
        registry.register(Objective(**{**base, "needs": ()}))
    with pytest.raises(GearmodInputError, match="--objective"):
        registry.get("no-such-objective")


# --------------------------------------------------------------------------- evaluation labels
def test_evaluation_label_per_objective():
    ppte, harm, hk = (registry.get(n) for n in ("ppte", "harmonics", "harmonics-k"))
    assert ppte.evaluation("converged") == "converged" and ppte.evaluation("sampled") == "sampled"
    # a harmonic of the coarse grid is a sampled value even in a converged run
    assert harm.evaluation("converged") == "sampled" and hk.evaluation("converged") == "sampled"
    with pytest.raises(ValueError):
        ppte.evaluation("exact")


def test_run_records_report_evaluation_per_objective(tractor):
    from gearmod.problems.runner import RunSpec, run_optimisation

    conv = run_optimisation(RunSpec(case=tractor, objective="harmonics", algorithm="pso", evals=25, seed=1))
    assert conv["evaluation"] == "converged"
    assert conv["objective_evaluation"]["ppte_um"] == "converged"
    assert conv["objective_evaluation"]["harmonic_objective_um"] == "sampled"
    assert conv["objective_evaluation"]["k_harmonic_objective_N_per_um"] == "sampled"
    assert set(conv["objective_evaluation"]) == set(registry.keys())
    sampled = run_optimisation(RunSpec(case=tractor, objective="ppte", algorithm="pso", evals=25, samples=15))
    assert set(sampled["objective_evaluation"].values()) == {"sampled"}


# --------------------------------------------------------------------------- needs
def test_objective_whose_need_the_result_lacks_raises_a_clear_error(tractor, model15):
    from gearmod.problems import make_problem

    stripped = StrippedModel(model15, drop=["ste_harmonics_m"])
    p = make_problem(tractor, "harmonics", samples=15, model=stripped)
    with pytest.raises(ObjectiveUnavailable, match=r"--objective: harmonics needs the STE harmonic amplitudes"):
        p.metrics(np.atleast_2d(p.space.baseline_x()))
    # another problem on the same kernel skips the objective it cannot compute
    q = make_problem(tractor, "ppte", samples=15, model=stripped)
    m = q.metrics(np.atleast_2d(q.space.baseline_x()))
    assert "harmonic_objective_um" not in m and np.isfinite(m["ppte_um"]).all()


def test_optional_kernel_field_is_requested_only_when_needed(tractor, model15, extra_objective):
    from gearmod.problems import make_problem
    from gearmod.problems.records import entries

    wrapped = SamplesModel(model15)
    p = make_problem(tractor, extra_objective.name, samples=15, model=wrapped)
    X = np.vstack([p.space.baseline_x(), 0.5 * (p.xl + p.xu)])
    m = p.metrics(X)
    assert wrapped.requests == [True]
    # peak-to-peak of the samples = the kernel's PPTE at M samples (same samples)
    assert m[extra_objective.key] == pytest.approx(m["ppte_um"], rel=1e-9)
    wrapped.requests.clear()
    q = make_problem(tractor, "ppte", samples=15, model=wrapped)
    e = entries(q, q.space.baseline_x())[0]
    assert wrapped.requests == [False]
    assert e[extra_objective.key] is None and e["ppte_um"] is not None  # not asked for: skipped, not wrong
    # a kernel without the keyword: a clear error naming the objective, not a TypeError
    r = make_problem(tractor, extra_objective.name, samples=15, model=LegacyModel(model15))
    with pytest.raises(ObjectiveUnavailable, match="test-ste-pp needs the kernel option ste_samples=True"):
        r.metrics(np.atleast_2d(r.space.baseline_x()))


# --------------------------------------------------------------------------- derived: problems, records, CLI
@pytest.mark.parametrize("name", registry.names())
def test_every_registered_objective_builds_a_problem_through_make_problem(tractor, model15, name):
    from gearmod.problems import make_problem
    from gearmod.problems.conformance import check_problem

    p = make_problem(tractor, name, samples=15, model=model15)
    assert p.n_obj == 1 and p.objective_names == (registry.get(name).key,)
    check_problem(p, n_samples=4, run=False)
    F = p.evaluate(np.atleast_2d(p.space.baseline_x()), return_values_of=["F"])
    m = p.metrics(np.atleast_2d(p.space.baseline_x()))
    assert F[0, 0] == m[registry.get(name).key][0] and np.isfinite(F).all()


def test_minimum_samples_come_from_the_objective(tractor, model15):
    from gearmod.problems import make_problem

    for name in registry.names():
        o = registry.get(name)
        if o.min_samples > 2:
            with pytest.raises(GearmodInputError, match=f"--samples: the {name} objective needs"):
                make_problem(tractor, name, samples=o.min_samples - 1, model=model15)
            make_problem(tractor, name, samples=o.min_samples, model=model15)


def test_record_and_csv_columns_follow_the_registry(tractor, model15, extra_objective, tmp_path):
    from gearmod.problems.records import design_columns
    from gearmod.problems.runner import RunSpec, run_optimisation

    spec = RunSpec(case=tractor, objective="ppte", algorithm="de", pop=6, evals=6, samples=15, seed=2)
    rec = run_optimisation(spec, out_dir=tmp_path, model=SamplesModel(model15))
    assert design_columns() == (*registry.keys(), "max_pressure_MPa", "extended_load_fraction", "status")
    assert extra_objective.key in design_columns()
    for e in (rec["best"], rec["baseline"]):
        assert set(registry.keys()) <= set(e)
        assert e[extra_objective.key] is None  # a ppte run does not ask the kernel for STE samples
    with open(tmp_path / "designs.csv", newline="") as f:
        header = next(csv.reader(f))
    names = list(rec["best"]["params"])
    assert header == ["rank", *names, *design_columns()]
    assert rec["objective_evaluation"][extra_objective.key] == "sampled"


def test_cli_choices_follow_the_registry():
    import argparse

    from gearmod.problems import cli

    assert cli.MAP_OBJECTIVES == registry.names()[: len(cli.MAP_OBJECTIVES)]
    assert set(cli.MAP_VALUE_KEYS) == set(cli.MAP_OBJECTIVES)
    assert all(cli.MAP_VALUE_KEYS[n] == registry.get(n).key for n in cli.MAP_OBJECTIVES)
    p = argparse.ArgumentParser()
    cli.add_optimize_arguments(p)
    (action,) = [a for a in p._actions if a.dest == "objective"]
    assert action.help.split()[1].split("|") == [*registry.problem_names(), "dynamic"]
