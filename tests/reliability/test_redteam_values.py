"""Red team, classes 6 (values accepted but wrong), 7 (API bounds) and 8 (messages) of issue 12."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hypothesis import strategies as st

from gearmod.errors import GearmodInputError

from .conftest import PROFILES, builtin_toml, fuzz, redteam, run_cli
from .redteam import cli_case


def _refused(cls, fn, field, *, unit=None):
    """Count and assert: ``fn()`` raises GearmodInputError naming ``field`` (and the unit, when given)."""
    try:
        fn()
    except GearmodInputError as e:
        ok = field in e.field and (unit is None or unit in e.reason)
        redteam(cls, "refused" if ok else "silent_wrong")
        assert ok, (e.field, e.reason)
        return e
    except Exception as e:  # noqa: BLE001 - the traceback a user would see
        redteam(cls, "traceback")
        raise AssertionError(f"{type(e).__name__}: {e}") from e
    redteam(cls, "silent_wrong")
    pytest.fail(f"accepted; expected a refusal naming {field}")


def _accepted(cls, fn):
    try:
        v = fn()
    except Exception as e:  # noqa: BLE001
        redteam(cls, "silent_wrong" if isinstance(e, GearmodInputError) else "traceback")
        raise
    redteam(cls, "accepted")
    return v


# --------------------------------------------------------------------------- class 6: values accepted but wrong
def _case(name="tractor28x43", edits=None):
    d = copy.deepcopy(builtin_toml(name))
    for (table, key), v in (edits or {}).items():
        d[table][key] = v
    return d


def test_youngs_modulus_in_gpa_is_refused_polymers_accepted():
    """Issue: E typed as 206 (GPa into the MPa field) passed."""
    from gearmod.spec import parse_case

    for which in ("pinion", "gear"):
        e = _refused("6", lambda w=which: parse_case(_case(edits={(w, "youngs_modulus_MPa"): 206.0})),
                     f"{which}.youngs_modulus_MPa", unit="MPa")
        assert "GPa" in e.reason
    for E in (3000.0, 700.0, 206000.0, 1.2e6):  # POM/PA66, UHMW-PE, steel, diamond
        _accepted("6", lambda E=E: parse_case(_case(edits={("gear", "youngs_modulus_MPa"): E})))


@pytest.mark.parametrize("key, value, unit", [("mass_kg", 1e-6, "kg"), ("mass_kg", 500.0, "kg"),
                                              ("inertia_kg_m2", 1e-9, "kg m^2"), ("inertia_kg_m2", 10.0, "kg m^2")])
def test_implausible_mass_or_inertia_is_refused(key, value, unit):
    """Issue: implausible inertias or masses gave absurd natural frequencies marked ok."""
    from gearmod.spec import parse_case

    _refused("6", lambda: parse_case(_case("kahraman1997", {("pinion", key): value})), f"pinion.{key}", unit=unit)


def test_stated_backlash_is_used_as_a_check():
    """Issue: `backlash_mm` was parsed and never used. It must agree with the computed j_t."""
    from gearmod.geometry import pair_geometry
    from gearmod.spec import parse_case

    pair = _accepted("6", lambda: parse_case(_case("kahraman1997")))  # stated 0.1447 mm, computed 0.1448 mm
    assert abs(pair.stated_backlash_m - pair_geometry(pair).backlash_circumferential_m) < 1e-6
    _refused("6", lambda: parse_case(_case("kahraman1997", {("pair", "backlash_mm"): 0.35})), "pair.backlash_mm",
             unit="mm")
    _refused("6", lambda: parse_case(_case(edits={("pair", "backlash_mm"): 0.1})), "pair.backlash_mm", unit="mm")


def test_empty_design_file_is_not_unmodified(tmp_path, capsys):
    """Issue: an empty DESIGN file was taken as unmodified."""
    for text in ("", 'label = "x"\n', 'case = "tractor28x43"\n'):
        f = tmp_path / "d.toml"
        f.write_text(text)
        _, _, err = cli_case(capsys, "6", ["analyze", "tractor28x43", "--samples", "15", "--design", f],
                             field="--design")
        assert "--unmodified" in err


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_plausibility_bounds(slow):
    """Class-6 fuzzer: E, density-given mass and inertia scaled over 18 decades. Accepted iff inside the
    documented bounds (spec_types.YOUNGS_RANGE_PA, MASS_RANGE_OF_DISC); refused naming the field with
    its unit otherwise. An accepted value outside the bounds is a silent wrong result."""
    from gearmod.spec import MASS_RANGE_OF_DISC, YOUNGS_RANGE_PA, parse_case

    d0 = builtin_toml("kahraman1997")
    g = d0["pinion"]
    r_a = g["tip_diameter_mm"] / 2e3
    m_disc = g["density_kg_per_mm3"] * 1e9 * math.pi * r_a**2 * g["face_width_mm"] / 1e3
    refs = {"youngs_modulus_MPa": None, "mass_kg": m_disc, "inertia_kg_m2": m_disc * r_a**2 / 2}

    def body(ex):
        key, exp = ex
        base = g[key]
        v = base * 10.0**exp
        d = copy.deepcopy(d0)
        d["pinion"][key] = v
        if key == "youngs_modulus_MPa":
            inside = YOUNGS_RANGE_PA[0] <= v * 1e6 <= YOUNGS_RANGE_PA[1]
        else:
            inside = MASS_RANGE_OF_DISC[0] * refs[key] <= v <= MASS_RANGE_OF_DISC[1] * refs[key]
        try:
            parse_case(d)
            outcome = "accepted" if inside else "silent_wrong"
        except GearmodInputError as e:
            unit = {"youngs_modulus_MPa": "MPa", "mass_kg": "kg", "inertia_kg_m2": "kg m^2"}[key]
            named = e.field == f"pinion.{key}" and unit in e.reason
            outcome = "refused" if (not inside and named) else "silent_wrong"  # a value inside: wrongly refused
        except Exception:  # noqa: BLE001
            outcome = "traceback"
        redteam("6", outcome)
        assert outcome in ("refused", "accepted"), (key, v)

    ex = st.tuples(st.sampled_from(sorted(refs)), st.floats(-9, 9, allow_nan=False))
    ran = fuzz("redteam plausibility", 60, ex, body, slow=slow)
    assert ran >= 60


# --------------------------------------------------------------------------- class 7: API bounds
@pytest.fixture(scope="module")
def problem(tractor):
    from gearmod.problems import PPTEProblem

    return PPTEProblem(tractor, samples=15)


def test_vectors_beyond_the_bounds_are_named_and_not_written(problem, tmp_path):
    """Issue: a tip-relief start above the tip, a root start below the form point, were scored and
    `write_design` wrote a file `load_design` refused."""
    x = problem.space.baseline_x()
    above_tip = x.copy()
    above_tip[problem.space.index("tip_start_pinion")] = problem.xu[0] + 3.0
    below_form = x.copy()
    i = problem.space.index("root_start_gear")
    below_form[i] = problem.xl[i] - 3.0
    errs = problem.space.bound_errors(np.vstack([x, above_tip, below_form]))
    assert errs[0] is None and "tip_start_pinion" in errs[1] and "deg" in errs[1] and "root_start_gear" in errs[2]
    for bad, name in ((above_tip, "tip_start_pinion"), (below_form, "root_start_gear")):
        _refused("7", lambda b=bad: problem.write_design(b, tmp_path / "d.toml"), name)
        assert not (tmp_path / "d.toml").exists()
    nan = x.copy()
    nan[1] = math.nan
    _refused("7", lambda: problem.write_design(nan, tmp_path / "d.toml"), "tip_mag_pinion")


def test_vectors_beyond_the_bounds_are_constraint_violations(problem):
    """Issue: vectors beyond the bounds were scored feasible with a PPTE better than the baseline.
    Now they get G > 0, the penalty and a reason naming the parameter in its units; the in-bounds
    rows of the same population are unaffected (same F as evaluated alone)."""
    x = problem.space.baseline_x()
    above_tip = x.copy()
    above_tip[problem.space.index("tip_start_pinion")] = problem.xu[0] + 3.0
    X = np.vstack([x, above_tip])
    out = problem.evaluate(X, return_as_dictionary=True)
    alone = problem.evaluate(x[None, :], return_as_dictionary=True)
    assert out["G"][0, 0] <= 0 and out["G"][1, 0] > 0
    assert out["F"][0, 0] == alone["F"][0, 0] and out["F"][1, 0] > out["F"][0, 0]
    m = problem.metrics(X)
    assert m["status"][1] == -2 and "tip_start_pinion" in m["reasons"][1] and "deg" in m["reasons"][1]
    redteam("7", "refused")


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_design_vectors(slow, problem, tmp_path):
    """Class-7 fuzzer: vectors around and beyond the bounds. Inside: the DESIGN file written reads back
    (load_design) to the same vector; outside: bound_errors names a parameter and nothing is written."""
    from gearmod.spec import load_design

    xl, xu = problem.xl, problem.xu
    n = len(xl)
    vec = st.lists(st.floats(-0.5, 1.5, allow_nan=False), min_size=n, max_size=n)
    f = tmp_path / "fz.toml"

    def body(u):
        x = xl + np.asarray(u) * (xu - xl)
        tol = 1e-6 * np.maximum(1.0, xu - xl)  # design_toml's rounding allowance (variables.bound_errors)
        inside = bool(np.all(x >= xl - tol) and np.all(x <= xu + tol))
        if f.exists():
            f.unlink()
        try:
            problem.write_design(x, f)
            back = problem.space.from_modifications(load_design(f, problem.pair))
            outcome = "accepted" if inside and np.allclose(back, np.clip(x, xl, xu), rtol=0, atol=1e-6) \
                else "silent_wrong"  # 1e-6: the DESIGN file's 12 significant digits
        except GearmodInputError as e:
            outcome = "refused" if (not inside and e.field in problem.space.names
                                    and not f.exists()) else "silent_wrong"
        except Exception:  # noqa: BLE001
            outcome = "traceback"
        redteam("7", outcome)
        assert outcome in ("refused", "accepted"), x

    ran = fuzz("redteam design vectors", 40, vec, body, slow=slow)
    assert ran >= 40


# --------------------------------------------------------------------------- class 8: messages
def test_messages_name_the_users_flags(tmp_path, capsys):
    """Issue: messages named internal fields (`parameter`, `omega_range`, `zeta`)."""
    _, _, err = cli_case(capsys, "8", ["map", "tractor28x43", "--samples", "15", "--grid", "3", "--x", "nonsense"],
                         field="--x")
    cli_case(capsys, "8", ["map", "tractor28x43", "--samples", "15", "--grid", "3", "--y", "nonsense"], field="--y")
    for flag, v in (("--omega", "2:1"), ("--zeta", "-1"), ("--points", "0")):
        _, _, err = cli_case(capsys, "8", ["optimize", "kahraman1997", "--objective", "dynamic", "--samples", "20",
                                           flag, v, "--out", tmp_path / "D"], field=flag)
        assert "omega_range" not in err and "zeta:" not in err.replace("--zeta:", "")


def test_unexpected_errors_are_one_line(capsys, monkeypatch):
    """Any exception escaping a command is one line with status 1 (INTERNAL), not a traceback."""
    import gearmod.cli as cli

    def boom(args):
        raise ZeroDivisionError("deep inside")

    monkeypatch.setitem(cli.COMMANDS, "cases", boom)
    monkeypatch.delenv("GEARMOD_DEBUG", raising=False)
    code, out, err = run_cli(capsys, ["cases"])
    ok = code == 1 and len(err.strip().splitlines()) == 1 and "internal error" in err and "Traceback" not in err
    redteam("8", "refused" if ok else "traceback")
    assert ok, err


def test_corrupt_fe_cache_is_rebuilt_or_refused(tmp_path, monkeypatch, tractor):
    """Issue: a corrupt FE cache gave a BadZipFile traceback (or blamed the torque)."""
    from gearmod.compliance import fe
    from gearmod.exit_status import OS, GearmodExit
    from gearmod.geometry import pair_geometry

    g = pair_geometry(tractor).pinion
    st_ = fe.FEMeshSettings()
    name = f"fe_{fe.table_key(g, st_, fe.N_ROLL, 'strain')}.npz"
    shipped, cache = tmp_path / "shipped", tmp_path / "cache"
    shipped.mkdir()
    cache.mkdir()
    monkeypatch.setattr(fe, "DATA_DIR", shipped)
    monkeypatch.setattr(fe, "cache_dir", lambda: cache)
    (cache / name).write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(FileNotFoundError):  # build=False: the damaged cache is dropped, not read
        fe.gear_table(g, st_, build=False)
    gone = not (cache / name).exists()
    redteam("8", "refused" if gone else "silent_wrong")
    assert gone
    (shipped / name).write_bytes(b"garbage")
    with pytest.raises(GearmodExit) as e:
        fe.gear_table(g, st_, build=False)
    ok = e.value.status == OS and "reinstall" in e.value.message
    redteam("8", "refused" if ok else "silent_wrong")
    assert ok


def test_no_backlash_names_the_users_field():
    """Issue: with no backlash the dynamics failed naming an internal field (`backlash_half_m`)."""
    import argparse

    from gearmod.problems.dynamic_problem import SyntheticDesignFamily

    from gearmod.dynamics.cli import build_models

    inp = SyntheticDesignFamily(backlash_half_m=0.0)([0.5])
    args = argparse.Namespace(zeta=0.01, sigma=1e8, harmonics=None, smoothing="tanh")
    e = _refused("8", lambda: build_models(args, [inp]), "pair.centre_distance_mm")
    assert "backlash" in e.reason and "backlash_half_m" not in str(e)
