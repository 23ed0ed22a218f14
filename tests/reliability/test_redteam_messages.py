"""Class 8 of issue 12: messages name the user's field, also across process boundaries.

A GearmodInputError raised in a Dask or process-pool worker is pickled to the client: it must arrive
as itself (field and reason intact, one line) and not as an unpickling TypeError whose text carries
the worker's traceback. A pair that cannot mesh continuously names the spec key to change, not the
internal ``contact_ratio``.
"""

import pickle

import pytest

from gearmod.errors import GearmodInputError
from gearmod.exit_status import GearmodExit
from gearmod.spec_errors import SpecErrors


@pytest.mark.parametrize("err", [
    GearmodInputError("--zeta", "must be > 0"),
    SpecErrors([GearmodInputError("pinion.teeth", "must be >= 5"), GearmodInputError("pair.torque_Nm", "< 0")]),
    GearmodExit(4, "no feasible design"),
])
def test_errors_survive_pickling(err):
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is type(err) and str(back) == str(err)
    if isinstance(err, GearmodInputError):
        assert (back.field, back.reason) == (err.field, err.reason)
    if isinstance(err, SpecErrors):
        assert [str(e) for e in back.errors] == [str(e) for e in err.errors]
    if isinstance(err, GearmodExit):
        assert back.status == 4


def test_error_from_a_process_pool_worker_arrives_whole():
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(1) as ex:
        fut = ex.submit(_raise_input_error)
        with pytest.raises(GearmodInputError) as info:
            fut.result(timeout=120)
    assert info.value.field == "--points" and "\n" not in str(info.value)


def _raise_input_error():
    raise GearmodInputError("--points", "must be an integer >= 2")


def test_non_meshing_pair_names_the_spec_key():
    """Issue: `contact_ratio: -5.9` named an internal quantity; now the spec key and the tip diameters."""
    import dataclasses

    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    p = load_case("tractor28x43")
    short = dataclasses.replace(p.pinion, tip_diameter_m=0.0885)  # short tips: contact ratio 0.256 < 1
    short_g = dataclasses.replace(p.gear, tip_diameter_m=0.1355)
    with pytest.raises(GearmodInputError, match="contact ratio is .* < 1") as info:
        pair_geometry(dataclasses.replace(p, pinion=short, gear=short_g))
    assert info.value.field == "pair.centre_distance_mm" and "88.500 / 135.500 mm" in info.value.reason
    # 1 mm shorter still, the tips no longer reach each other (contact ratio <= 0): said so
    shorter = dataclasses.replace(p, pinion=dataclasses.replace(short, tip_diameter_m=0.0875),
                                  gear=dataclasses.replace(short_g, tip_diameter_m=0.1345))
    with pytest.raises(GearmodInputError, match="87.500 / 134.500 mm: the teeth never touch") as info:
        pair_geometry(shorter)
    assert info.value.field == "pair.centre_distance_mm"
