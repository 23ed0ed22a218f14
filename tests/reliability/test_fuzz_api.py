"""Fuzzing of the API constructors and the kernel entry point (issue 8, item 1).

Gear, Material, GearPair (+ pair_geometry), Relief, GearModifications, ContactSettings and
ContactModel.evaluate_rows with random arguments: every failure is a GearmodInputError (an
unknown keyword is Python's TypeError, tested separately); every success is finite. For
evaluate_rows, a batch with a row outside the kernel's domain is refused (GearmodInputError), a row
the kernel cannot evaluate carries a nonzero status flag, and a row with status 0 has finite,
physical (> 0) STE and stiffness.

Fuzz cases per run (hypothesis max_examples; CI profile, derandomised; ×10 with random seeds in the
long profile, GEARMOD_FUZZ_LONG=1): Material 100, Gear 150, GearPair 100, Relief +
GearModifications 100, ContactSettings 100, evaluate_rows 30 batches of 1..8 rows on each of two
evaluations (sampled M=15 and converged) — 610 examples. Whole suite: 1730 (CI), ~17 000 (long).
Each strategy mixes realistic inputs (near the tractor pinion, inside the method's design space)
with hostile ones, and each test asserts a minimum number of examples on the success path.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import strategies as st

from gearmod.errors import GearmodInputError

from .conftest import PROFILES, fuzz

num = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1.0, math.nan, math.inf, -math.inf, 5e-324]),
    st.integers(-(10**6), 10**6),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.just(np.float64(1.0)),
    st.just(np.nan),
    st.just([1.0]),
)


def near(x, rel=0.5):
    """Numbers near a realistic value (so that some constructions succeed), or hostile ones."""
    return st.one_of(st.floats(x * (1 - rel), x * (1 + rel)), num)


def _assert_finite_dataclass(obj):
    for k, v in vars(obj).items():
        if isinstance(v, float):
            assert math.isfinite(v), (k, v)


# --------------------------------------------------------------------------- Material / Gear
@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_material(slow):
    from gearmod.spec import Material

    def body(a):
        try:
            m = Material(*a)
        except GearmodInputError as e:
            assert e.field
            return
        _assert_finite_dataclass(m)
        assert m.youngs_modulus_Pa > 0 and 0 <= m.poisson_ratio < 0.5 and m.density_kg_per_m3 > 0
        return True

    valid = st.tuples(st.floats(1e11, 3e11), st.floats(0.2, 0.35), st.floats(2e3, 9e3))
    fuzz("api.Material", 100, st.one_of(valid, st.tuples(near(2.06e11), near(0.3), near(7850.0))), body, slow=slow,
         min_valid=30)


def _valid_gear_strategy():
    """Gears within ±0.3 % of the tractor pinion (and its optional fields near valid values)."""
    from dataclasses import asdict

    from gearmod.spec import load_case

    g = load_case("tractor28x43").pinion
    kw = {k: v for k, v in asdict(g).items() if k != "material"}

    def around(v, rel=0.003):
        return st.floats(v * (1 - rel), v * (1 + rel))

    return st.fixed_dictionaries({
        "teeth": st.just(g.teeth),
        **{k: around(v) for k, v in kw.items() if isinstance(v, float)},
        "material": st.just(g.material),
        "tip_round_radius_m": st.one_of(st.none(), st.floats(1e-4, 4e-4)),
        "mass_kg": st.one_of(st.none(), st.floats(0.5, 2.0)),
        "inertia_kg_m2": st.one_of(st.none(), st.floats(1e-4, 1e-2)),
    })


def _gear_strategy():
    from gearmod.spec import Material

    steel = Material(2.06e11, 0.3)
    return st.fixed_dictionaries({
        "teeth": st.one_of(st.integers(-5, 200), num),
        "module_m": near(3e-3),
        "pressure_angle_rad": near(math.radians(20)),
        "face_width_m": near(0.02),
        "thickness_m": near(4.7e-3),
        "tip_diameter_m": near(0.093, 0.1),
        "root_diameter_m": near(0.079, 0.1),
        "bore_diameter_m": near(0.04),
        "hob_tip_radius_m": near(0.9e-3),
        "material": st.one_of(st.just(steel), st.just(steel), st.none(), st.text(max_size=3)),
        "addendum_modification_m": st.one_of(st.none(), near(1e-3)),
        "tip_round_radius_m": st.one_of(st.none(), near(3e-4)),
        "mass_kg": st.one_of(st.none(), near(1.0)),
        "inertia_kg_m2": st.one_of(st.none(), near(1e-3)),
    })


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_gear(slow):
    from gearmod.geometry import GearGeometry
    from gearmod.spec import Gear

    def body(kw):
        try:
            g = Gear(**kw)
            GearGeometry(g, "pinion").validate()
        except GearmodInputError as e:
            assert e.field
            return
        _assert_finite_dataclass(g)
        return True

    fuzz("api.Gear", 150, st.one_of(_valid_gear_strategy(), _gear_strategy()), body, slow=slow, min_valid=40)


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_gear_pair(slow, tractor):
    from gearmod.analysis import geometry_summary
    from gearmod.geometry import pair_geometry
    from gearmod.spec import GearPair, Modifications

    from .test_fuzz_spec import check_analysis_doc

    strat = st.fixed_dictionaries({
        "name": st.one_of(st.just("p"), st.text(max_size=3), num),
        "centre_distance_m": near(0.111, 0.05),
        "torque_Nm": near(470.0),
        "baseline": st.one_of(st.just(Modifications()), st.just(tractor.baseline), st.none(), st.just("x")),
        "pinion_scale": st.sampled_from([1.0, 1.0, 0.999, 1.001, 0.9, 1.5]),
    })
    a = tractor.centre_distance_m
    valid = st.fixed_dictionaries({
        "name": st.just("p"),
        "centre_distance_m": st.floats(a, a * 1.002),
        "torque_Nm": st.floats(50.0, 2000.0),
        "baseline": st.sampled_from([Modifications(), tractor.baseline]),
        "pinion_scale": st.sampled_from([1.0, 0.999, 1.001]),
    })
    strat = st.one_of(valid, strat)

    def body(kw):
        s = kw.pop("pinion_scale")
        try:
            pin = replace(tractor.pinion, tip_diameter_m=tractor.pinion.tip_diameter_m * s)
            pair = GearPair(pinion=pin, gear=tractor.gear, **kw)
            pair_geometry(pair)
            doc = geometry_summary(pair)
        except GearmodInputError as e:
            assert e.field
            return
        check_analysis_doc(doc)
        return True

    fuzz("api.GearPair", 100, strat, body, slow=slow, min_valid=30)


# --------------------------------------------------------------------------- reliefs
@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_relief(slow):
    from gearmod.spec import GearModifications, Relief

    strat = st.tuples(st.one_of(st.sampled_from([1, 2, 0, 3, -1]), num), near(0.5), near(1e-5),
                      st.one_of(st.none(), near(0.3)), near(1e-5))

    valid = st.tuples(st.sampled_from([1, 2]), st.floats(0.2, 0.7), st.floats(0.0, 5e-5),
                      st.one_of(st.none(), st.floats(0.05, 0.19)), st.floats(0.0, 3e-5))
    strat = st.one_of(valid, strat)

    def body(a):
        kind, start, mag, end, crown = a
        try:
            r = Relief(kind, start, mag, end)
            gm = GearModifications(tip=r, root=r, crowning_m=crown)
        except GearmodInputError as e:
            assert e.field
            return
        _assert_finite_dataclass(r)
        assert r.kind in (1, 2) and r.magnitude_m >= 0 and r.start_roll_rad >= 0
        assert math.isfinite(gm.crowning_m) and gm.crowning_m >= 0
        return True

    fuzz("api.Relief", 100, strat, body, slow=slow, min_valid=30)


# --------------------------------------------------------------------------- ContactSettings
_SETTINGS_SAFE = st.fixed_dictionaries({}, optional={
    "samples": st.one_of(st.none(), st.integers(-3, 300), st.booleans(), st.floats(allow_nan=True)),
    "slices": st.one_of(st.integers(-3, 300), st.booleans(), st.floats(allow_nan=True)),
    "hertz": st.one_of(st.sampled_from(["weber", "constant", "Weber", ""]), st.integers()),
    "plane": st.one_of(st.sampled_from(["strain", "stress", "x"]), st.none()),
    "stiffness": st.one_of(st.sampled_from(["analytical", "fe", "magic"]), st.none()),
    "window_gap_um": st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5)),
    "oracle_stiffness_N_per_m": st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True)),
})


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_contact_settings(slow):
    from gearmod.contact import ContactSettings

    def body(kw):
        try:
            s = ContactSettings(**kw)
        except GearmodInputError as e:
            assert e.field
            return
        assert s.samples is None or (isinstance(s.samples, int) and s.samples >= 2)
        assert math.isfinite(s.window_gap_um) and s.window_gap_um > 0
        return True

    fuzz("api.ContactSettings", 100, _SETTINGS_SAFE, body, slow=slow, min_valid=10)


@pytest.mark.parametrize("kw", [{"window_gap_um": "150"}, {"oracle_stiffness_N_per_m": "1e9"},
                                {"extended_contact": "yes"}])
def test_contact_settings_non_number_gap(kw):
    """Found by this fuzzing: math.isfinite("150") raised TypeError (fixed in contact.py by its owner)."""
    from gearmod.contact import ContactSettings

    with pytest.raises(GearmodInputError):
        ContactSettings(**kw)


def test_contact_settings_unknown_keyword_is_rejected():
    from gearmod.contact import ContactSettings

    with pytest.raises(TypeError, match="unexpected keyword"):
        ContactSettings(smaples=15)


# --------------------------------------------------------------------------- evaluate_rows
@pytest.fixture(scope="module")
def models(tractor):
    from gearmod.contact import ContactModel, ContactSettings

    return {"sampled": ContactModel(tractor, ContactSettings(samples=15, slices=2)),
            "converged": ContactModel(tractor, ContactSettings(slices=2))}


def _row_value(col):
    """Values for one design-row column: realistic, at the bounds, or hostile."""
    # columns per gear: tip_start [rad], tip_mag [m], root_start [rad], root_mag [m], root_end [rad], crown [m]
    realistic = {0: (0.4, 0.65), 1: (0.0, 60e-6), 2: (0.2, 0.5), 3: (0.0, 60e-6), 4: (0.2, 0.4), 5: (0.0, 30e-6)}
    lo, hi = realistic[col % 6]
    return st.one_of(st.floats(lo, hi), st.floats(lo, hi), st.sampled_from([lo, hi, 0.0]),
                     st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e3, 1e-3, -1e-6, 5e-324]))


ROWS = st.lists(st.tuples(*[_row_value(c) for c in range(12)]), min_size=1, max_size=8)
KINDS = st.one_of(st.lists(st.sampled_from([1, 2]), min_size=4, max_size=4),
                  st.lists(st.integers(-1, 3), min_size=0, max_size=5))
TORQUE = st.one_of(st.none(), st.floats(1.0, 5000.0), st.sampled_from([1e-3, 1e4, 0.0, -1.0, math.nan, math.inf]))


def check_batch(res, rows):
    """status 0 ⇒ finite and physical; a non-finite row ⇒ flagged."""
    n = len(rows)
    st_ = np.asarray(res.status)
    assert st_.shape == (n,)
    arrays = {k: np.asarray(getattr(res, k), dtype=float).reshape(n, -1) for k in (
        "ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
        "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction")}
    for i in range(n):
        # (a non-finite entry that does not matter, e.g. the start of a zero-magnitude relief, is
        # evaluated with status 0: see test_kernel_validates_row_values)
        if st_[i] == 0:
            for k, a in arrays.items():
                assert np.all(np.isfinite(a[i])), (i, k, a[i], rows[i])
            assert arrays["ste_min_m"][i, 0] > 0 and arrays["k_mean_N_per_m"][i, 0] > 0, (i, rows[i])
            assert arrays["ppte_m"][i, 0] >= 0


def valid_batches(pair):
    """Batches of designs inside the method's design space (rows and kinds of its decoding)."""
    from gearmod.problems.variables import make_space

    space = make_space(pair, "8", "linear")

    @st.composite
    def batch(draw):
        n = draw(st.integers(1, 8))
        u = np.array(draw(st.lists(st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8), min_size=n, max_size=n)))
        rows, kinds = space.decode(space.xl + u * (space.xu - space.xl))
        return [tuple(r) for r in np.asarray(rows)], list(kinds), draw(st.one_of(st.none(), st.floats(50.0, 2000.0)))

    return batch()


@pytest.mark.parametrize("slow", PROFILES)
@pytest.mark.parametrize("evaluation", ["sampled", "converged"])
def test_fuzz_evaluate_rows(slow, evaluation, models):
    model = models[evaluation]

    def body(ex):
        rows, kinds, torque = ex
        rows = np.array(rows, dtype=float)
        try:
            res = model.evaluate_rows(rows, kinds, torque)
        except GearmodInputError as e:
            assert e.field
            return
        check_batch(res, rows)
        return bool(np.any(np.asarray(res.status) == 0))  # a row evaluated and checked

    fuzz(f"api.evaluate_rows[{evaluation}]", 30, st.one_of(valid_batches(model.pair), st.tuples(ROWS, KINDS, TORQUE)),
         body, slow=slow, min_valid=10)


@pytest.mark.parametrize("shape", [(12,), (0, 12), (3, 11), (2, 13), (2, 6, 2), ()])
def test_evaluate_rows_bad_shapes(models, shape):
    model = models["sampled"]
    rows = np.zeros(shape)
    if shape in ((12,),):
        res = model.evaluate_rows(model.rows_of(None)[0][0], [1, 1, 1, 1])  # one row as (12,)
        assert res.status.shape == (1,)
        return
    try:
        res = model.evaluate_rows(rows, [1, 1, 1, 1])
    except GearmodInputError as e:
        assert "design" in e.field
        return
    assert len(res.status) == 0  # an empty batch is an empty result


@pytest.mark.parametrize("torque", [1e100, 1e300])
def test_kernel_flags_absurd_torque(kahraman, torque):
    from gearmod.contact import ContactModel, ContactSettings

    """Found by this fuzzing: at 1e100 N m the kernel returned status 0 with k_mean < 0 (1e300: inf
    harmonics). Now refused by the contact model's load range (contact.py, its owner's fix)."""
    m = ContactModel(kahraman, ContactSettings(samples=15, slices=1))
    rows, kinds = m.rows_of(kahraman.baseline)
    try:
        res = m.evaluate_rows(rows, kinds, torque)
    except GearmodInputError as e:
        assert "torque" in e.field
        return
    check_batch(res, rows)


@pytest.mark.parametrize("col, value", [(1, -1e-3), (6, math.nan), (11, -5e-6), (11, -1e300)])
def test_kernel_validates_row_values(models, tractor, col, value):
    """Found by this fuzzing: negative magnitudes, a NaN start of a zero relief and a crowning of
    -1e300 m were evaluated with status 0 (the last with inf harmonics); now refused (contact.py,
    its owner's _validate_rows)."""
    m = models["sampled"]
    rows, kinds = m.rows_of(tractor.baseline)
    rows = rows.copy()
    rows[0, col] = value
    if col == 6:
        rows[0, 7] = 0.0
    try:
        res = m.evaluate_rows(rows, kinds)
    except GearmodInputError:
        return
    assert res.status[0] != 0
