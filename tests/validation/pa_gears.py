"""Gear pairs at pressure angles beyond the FE calibration's 20 deg (the helical case's transverse section).

The fast model's FE calibration (gearmod/compliance/data/calibration.json) was fitted on 19 bore
variants of the built-in spur gears, all at α = 20°. A helical gear is modelled by thin slices of its
TRANSVERSE section (docs/theory.md#helical-geometry), an involute spur gear of α_t (20.647° for
helical28x45, tan α_t = tan α_n / cos β). These pairs compare the fast model with gearmod's own
whole-gear plane-strain FE (gearmod.compliance.fe, default coarse mesh, 36 roll angles) at α = 20,
20.65, 22.5 and 25°:

- ``hel28x45_t``: helical28x45's transverse section as a spur pair (m_t, α_t, s_t = s_n / cos β,
  ρ_t = ρ_n / cos² β, the case's diameters, bores, shifts and tip round 0.1 m_n: the gears the thin-slice
  model meshes; :func:`transverse_case_dict`);
- ``pa28x45_aNN``: a pair like it (z 28/45, m 3 mm, x 0.25/0.14, bores 40/60 mm) cut by a rack of
  α = NN with the proportions of tests/validation/oos_gears.py's ISO 53 A rack (a choice at α ≠ 20°, not a
  standard rack): s = m(π/2 + 2x tan α),
  d_a = m(z + 2 + 2x), d_f = m(z − 2.5 + 2x); hob tip radius 0.30 m, the top of the fit set's recorded
  0.25–0.30 m); α = 20° is the control of the same construction;
- ``pa50x50_aNN``: kahraman1997-like (z 50/50, m 3 mm, x 0) on a thin rim, h_f = 1.5 (bore 95 mm), the
  region of the fit set's largest residuals, same rack construction;
- ``pa30x43_aNN``: z 30/43, x 0.5/0.8 (near the top of the fit set's shifts, 0.916), bores 30/50 mm, same
  rack construction.

The centre distance is the zero-backlash one plus 0.05 mm; torque 400 N m, face 20 mm (30 mm common for
hel28x45_t, as the case). These are choices of this test set, not data of a source. The FE tables of
``SHIPPED`` are in tests/data/fe_pa/ (``python tests/validation/pa_gears.py --build``); the ``CONTROLS``
(20° and the other 25° pairs) are built on demand into a cache folder and only reported (their numbers are
recorded in calibration.json ``validity.extended``).
"""

from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import oos_gears  # noqa: E402  (the rack construction and the relieved design are oos_gears')

DATA = Path(__file__).resolve().parents[1] / "data" / "fe_pa"
TORQUE_NM, WIDTH_MM = 400.0, 20.0

#: family -> (module [mm], (z1, x1, bore1 [mm]), (z2, x2, bore2 [mm]))
FAMILIES = {
    "pa28x45": (3.0, (28, 0.25, 40.0), (45, 0.14, 60.0)),
    "pa50x50": (3.0, (50, 0.0, 95.0), (50, 0.0, 95.0)),
    "pa30x43": (3.0, (30, 0.5, 30.0), (43, 0.8, 50.0)),
}
ALPHAS = {"a20": 20.0, "a225": 22.5, "a25": 25.0}
#: the pairs whose FE tables are shipped (tests/data/fe_pa/) and checked by the tests
SHIPPED = ("hel28x45_t", "pa28x45_a225", "pa50x50_a225", "pa30x43_a225", "pa50x50_a25", "pa30x43_a25")
CONTROLS = ("pa28x45_a20", "pa50x50_a20", "pa30x43_a20", "pa28x45_a25")
PAIRS = SHIPPED + CONTROLS


def transverse_case_dict(case: str = "helical28x45") -> dict:
    """A built-in helical case's transverse section as a spur case (a TOML-shaped dict).

    The inverse of gearmod.helical_variant: m_t = m_n / cos β, tan α_t = tan α_n / cos β,
    s_t = s_n / cos β, ρ_t = ρ_n / cos² β (gearmod.geometry's transverse conversions); diameters,
    bores, the radial shift x m and materials unchanged; the tip round 0.1 m_n (the helical gear's
    default, in its transverse section)."""
    import gearmod.cases

    d = tomllib.loads((Path(gearmod.cases.__file__).parent / f"{case}.toml").read_text())
    beta = math.radians(d["pair"].pop("helix_angle_deg"))
    cb = math.cos(beta)
    for k in ("pinion", "gear"):
        t = d[k]
        t.pop("hand", None)
        t.setdefault("tip_round_radius_mm", 0.1 * t["module_mm"])
        t["module_mm"] = t["module_mm"] / cb
        t["pressure_angle_deg"] = math.degrees(math.atan(math.tan(math.radians(t["pressure_angle_deg"])) / cb))
        t["thickness_mm"] = t["thickness_mm"] / cb
        t["hob_tip_radius_mm"] = t["hob_tip_radius_mm"] / cb**2
    d["name"] = "hel28x45_t"
    for k in ("source", "assumptions"):
        d.pop(k, None)
    return d


def case_dict(name: str) -> dict:
    """The case (a TOML-shaped dict for gearmod.spec.parse_case) of one pair of this set."""
    if name == "hel28x45_t":
        return transverse_case_dict()
    family, a_key = name.rsplit("_", 1)
    m, g1, g2 = FAMILIES[family]
    return oos_gears.rack_pair(name, m, g1, g2, ALPHAS[a_key], TORQUE_NM, WIDTH_MM, 0.30)


def pair(name: str):
    from gearmod.spec import parse_case

    return parse_case(case_dict(name))


def relief(model, magnitude_um: float = 15.0, fraction: float = 0.35):
    """The relieved design of tests/validation/oos_gears.py: linear tip relief on both gears over the last
    ``fraction`` of each tip's roll range, ``magnitude_um`` deep (a choice of the test)."""
    return oos_gears.tip_relieved(case_dict(model.pair.name), model, magnitude_um, fraction)


def gears(name: str):
    """The distinct GearGeometry of a pair (one for identical gears)."""
    from gearmod.geometry import pair_geometry

    geo = pair_geometry(pair(name))
    return [geo.pinion] if geo.pinion.gear == geo.gear_.gear else [geo.pinion, geo.gear_]


def fixture_names(name: str) -> list[str]:
    from gearmod.compliance import fe

    return [f"fe_{fe.table_key(g, fe.FEMeshSettings(), fe.N_ROLL, 'strain')}.npz" for g in gears(name)]


def build(names=None, folder: Path = DATA) -> None:
    """Build the FE tables of ``names`` (default: the shipped pairs) into ``folder`` (skips existing ones)."""
    from gearmod.compliance import fe

    folder.mkdir(parents=True, exist_ok=True)
    for name in names or SHIPPED:
        for g, f in zip(gears(name), fixture_names(name), strict=True):
            if (folder / f).exists():
                continue
            tab = fe.build_gear_table(g)
            fe.save_table(tab, folder / f)
            print(name, g.name, f, f"{tab.meta['t_total_s']:.1f} s", flush=True)


if __name__ == "__main__":
    if "--build" in sys.argv:
        args = [a for a in sys.argv[1:] if a != "--build"]
        build(args or None)
