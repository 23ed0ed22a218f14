"""The design batch: n designs as one contiguous (n, 12) float64 array with named columns.

The column layout is defined here once and used by the modifications (:mod:`gearmod.modifications`),
the design spaces (:mod:`gearmod.problems.variables`), the kernel inputs (:mod:`gearmod.contact`)
and the tests. Per gear (pinion first) six SI numbers:

======================  ====  ==============================================================
field                   unit  meaning
======================  ====  ==============================================================
``tip_start_roll_rad``  rad   roll angle where the tip relief starts (the tip's roll = none)
``tip_mag_m``           m     tip relief magnitude at the tip
``root_start_roll_rad`` rad   roll angle where the root relief starts (it grows towards the root)
``root_mag_m``          m     root relief magnitude at its end
``root_end_roll_rad``   rad   roll angle where the root relief reaches its magnitude
``crowning_m``          m     lead crowning at the face ends
======================  ====  ==============================================================

The relief kinds (1 linear, 2 parabolic) are one int64 array ``[tip_p, root_p, tip_g, root_g]``
per batch. :class:`DesignBatch` wraps the array without copying: ``batch.pinion.tip_mag_m``
is a (strided) NumPy view of column 1, writes go to the same memory the kernel reads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GEAR_FIELDS = ("tip_start_roll_rad", "tip_mag_m", "root_start_roll_rad", "root_mag_m",
               "root_end_roll_rad", "crowning_m")
GEARS = ("pinion", "gear")
N_GEAR_FIELDS = len(GEAR_FIELDS)
ROW_LENGTH = len(GEARS) * N_GEAR_FIELDS
#: (name, unit) of every column, in order: "pinion.tip_start_roll_rad", ...
COLUMNS = tuple((f"{g}.{f}", f.rsplit("_", 1)[1]) for g in GEARS for f in GEAR_FIELDS)
COLUMN_NAMES = tuple(n for n, _ in COLUMNS)
#: columns holding an amount of removed material [m] (magnitudes and crowning)
MAGNITUDE_COLUMNS = tuple(i for i, (n, unit) in enumerate(COLUMNS) if unit == "m")
KIND_NAMES = ("pinion.tip_kind", "pinion.root_kind", "gear.tip_kind", "gear.root_kind")
KIND_LINEAR, KIND_PARABOLIC = 1, 2


def column(name: str) -> int:
    """Index of a column by its full name ("gear.root_mag_m") or KeyError listing the names."""
    try:
        return COLUMN_NAMES.index(name)
    except ValueError:
        raise KeyError(f"no design column {name!r}; the columns are {', '.join(COLUMN_NAMES)}") from None


def gear_column(gear: int | str, field: str) -> int:
    """Index of ``field`` of gear 0/"pinion" or 1/"gear"."""
    g = GEARS.index(gear) if isinstance(gear, str) else int(gear)
    return g * N_GEAR_FIELDS + GEAR_FIELDS.index(field)


class _GearView:
    """Named column views of one gear's six fields."""

    __slots__ = ("_rows", "_base")

    def __init__(self, rows: np.ndarray, g: int):
        self._rows, self._base = rows, g * N_GEAR_FIELDS

    def __getattr__(self, name):
        try:
            i = GEAR_FIELDS.index(name)
        except ValueError:
            raise AttributeError(name) from None
        return self._rows[:, self._base + i]

    def __setattr__(self, name, value):
        if name in _GearView.__slots__:
            object.__setattr__(self, name, value)
        else:
            self._rows[:, self._base + GEAR_FIELDS.index(name)] = value


@dataclass(frozen=True)
class DesignBatch:
    """n designs: ``rows`` (n, 12) C-contiguous float64 and ``kinds`` (4,) int64 (zero-copy views).

    Construct with :meth:`of` (validates shapes, copies only when the input is not already a
    contiguous float64 array) or :meth:`zeros`.
    """

    rows: np.ndarray
    kinds: np.ndarray

    @classmethod
    def of(cls, rows, kinds) -> DesignBatch:
        r = np.ascontiguousarray(np.atleast_2d(np.asarray(rows, dtype=np.float64)))
        if r.ndim != 2 or r.shape[1] != ROW_LENGTH:
            raise ValueError(f"design rows must have shape (n, {ROW_LENGTH}), got {np.shape(rows)}")
        k = np.ascontiguousarray(np.asarray(kinds, dtype=np.int64))
        if k.shape != (4,):
            raise ValueError(f"relief kinds must be 4 integers {KIND_NAMES}, got shape {k.shape}")
        return cls(r, k)

    @classmethod
    def zeros(cls, n: int, kinds=(KIND_LINEAR,) * 4) -> DesignBatch:
        return cls.of(np.zeros((n, ROW_LENGTH)), kinds)

    def __len__(self) -> int:
        return self.rows.shape[0]

    @property
    def pinion(self) -> _GearView:
        return _GearView(self.rows, 0)

    @property
    def gear(self) -> _GearView:
        return _GearView(self.rows, 1)

    def __getitem__(self, name: str) -> np.ndarray:
        """Column view by full name, e.g. ``batch["gear.tip_mag_m"]``."""
        return self.rows[:, column(name)]
