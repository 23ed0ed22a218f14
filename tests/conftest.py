"""Shared pytest fixtures of the test tree."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def load_study():
    """``load_study(name)``: the module of ``studies/<name>.py`` (studies are scripts, not a package; their
    sibling imports resolve while it loads)."""

    def load(name: str):
        spec = importlib.util.spec_from_file_location(name, ROOT / "studies" / f"{name}.py")
        mod = importlib.util.module_from_spec(spec)
        sys.path.insert(0, str(ROOT / "studies"))
        try:
            spec.loader.exec_module(mod)
        finally:
            sys.path.remove(str(ROOT / "studies"))
        return mod

    return load


@pytest.fixture
def tip_relief_batch():
    """A function (model, n) -> (rows, kinds): the unmodified pair and n − 1 designs with linear tip relief of
    4, 8, … µm on both gears over half of (ε_α − 1) p_b from the tip, with crowning of half that amount, so the
    designs' STE extrema sit at different mesh positions (tests of batched evaluations)."""
    import numpy as np

    from gearmod.spec import GearModifications, Modifications, Relief

    def batch(model, n):
        geo = model.geo
        rows, kinds = [], None
        for i in range(n):
            mods = None
            if i:
                def one(gg, a=4e-6 * i):
                    start = gg.roll_tip_rad - 0.5 * (geo.contact_ratio - 1.0) * geo.base_pitch_m / gg.rb
                    return GearModifications(tip=Relief(1, start, a), crowning_m=0.5 * a)

                mods = Modifications(one(geo.pinion), one(geo.gear_))
            r, kinds = model.rows_of(mods)
            rows.append(r[0])
        return np.vstack(rows), kinds

    return batch
