"""Design-vector spaces: a design vector (edge units: deg, µm) <-> kernel rows (SI) and DESIGN files.

docs/theory.md#design-variables. Three spaces share one interface (:class:`DesignSpace`):

``"8"`` — the method's 8 variables, in the order of its bit string::

    tip_start_pinion [deg], tip_mag_pinion [µm], root_start_pinion [deg], root_mag_pinion [µm],
    tip_start_gear   [deg], tip_mag_gear   [µm], root_start_gear   [deg], root_mag_gear   [µm]

  Bounds from the case's geometry: a tip start between the operating pitch roll angle tan α_w
  and that gear's tip roll; a root start between the case's root end roll (``pair.baseline``'s
  ``end_roll``, else the form roll) and the pitch roll; magnitudes 0–40 µm. The root end roll
  is fixed at the case's value, lead crowning at the baseline's.

``"10"`` — the same plus ``root_end_pinion``, ``root_end_gear`` [deg], free between the form
  roll and the pitch roll. A root end above the root start is clamped to the start (a
  zero-length relief: no relief, docs/theory.md#design-variables), so every in-bound vector is a valid design.

``"reparam"`` — 6 variables removing the pinion-tip/gear-root degeneracy (docs/theory.md#closed-form-checks: in a
  rigid-contact model only the *sum* of the pinion tip relief and the gear root relief acts on
  the recess end of the path, and the sum of gear tip and pinion root on the approach end)::

    recess_start   [deg]  pinion roll angle where the recess-end relief starts (pitch..tip),
    recess_mag     [µm]   total C_a,pinion + C_f,gear (0..80 µm),
    recess_split   [-]    fraction of recess_mag carried by the pinion tip relief (0..1),
    approach_start [deg]  gear roll angle where the approach-end relief starts (pitch..tip),
    approach_mag   [µm]   total C_a,gear + C_f,pinion (0..80 µm),
    approach_split [-]    fraction of approach_mag carried by the gear tip relief (0..1).

  Both reliefs of an end start at the same line-of-action point (the mating root start is the
  conjugate roll angle, ε2 = (L − r_b1 ε1)/r_b2, clamped to at least the case's root end), so
  the positions of each end are one variable and the degenerate direction is isolated in the
  ``*_split`` variable, which acts only through what differs between the two reliefs (the part
  of the root relief below the start of active profile, i.e. extended contact). Fixing the
  splits (``ReparamSpace(split=1.0)``: all tip relief, the common practice) removes the
  degeneracy completely and leaves 4 variables. The inverse map from an arbitrary 8-variable
  design is a projection (the gear root start is replaced by the conjugate of the pinion tip
  start); this is stated in :meth:`ReparamSpace.from_modifications`.

``"lead"`` — 16 variables: the 8 above, then per gear (pinion, gear) ``crowning_<g>`` [µm]
  (0–40), ``end_relief_<g>`` [µm] (0–40) and ``end_relief_length_<g>`` [mm] (0 to half the
  gear's face width) of one end relief acting at both face ends, ``helix_slope_<g>`` [µm]
  (f_Hβ, −40..40). Only the difference of the two helix slopes and (nearly) the sum of the two
  crownings act on the mesh (docs/theory.md#lead-design-spaces): degenerate directions, as
  the pinion tip / gear root pair of the 8 variables.

``"lead-pinion"`` — 14 variables: the 8, then the pinion's ``crowning_pinion``,
  ``end_relief_I_pinion``, ``end_relief_I_length_pinion``, ``end_relief_II_pinion``,
  ``end_relief_II_length_pinion`` and ``helix_slope_pinion`` (same bounds; ends I and II
  separate, so a signed misalignment can be answered by one end); the gear's lead is the
  baseline's. No degenerate lead direction.

Kernel rows follow :mod:`gearmod.modifications` (``ROW_FIELDS``, pinion first, SI); kinds are
``[tip_p, root_p, tip_g, root_g]`` with 1 = linear, 2 = parabolic (per study: all four equal,
from ``relief``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import units
from ..design_batch import GEAR_FIELDS, ROW_LENGTH, gear_column, widen_kinds
from ..errors import GearmodInputError
from ..geometry import pair_geometry
from ..modifications import design_row, row_to_modifications
from ..spec import RELIEF_TYPES, GearPair, Modifications, design_to_toml

MAG_MAX_UM = 40.0  # docs/theory.md#design-variables: magnitudes 0–40 µm

NAMES_8 = (
    "tip_start_pinion",
    "tip_mag_pinion",
    "root_start_pinion",
    "root_mag_pinion",
    "tip_start_gear",
    "tip_mag_gear",
    "root_start_gear",
    "root_mag_gear",
)
NAMES_10 = NAMES_8 + ("root_end_pinion", "root_end_gear")
NAMES_REPARAM = (
    "recess_start",
    "recess_mag",
    "recess_split",
    "approach_start",
    "approach_mag",
    "approach_split",
)

# the six fields of one gear's columns of a kernel row, by their gearmod.design_batch names
_TS, _TA, _RS, _RM, _RE, _CB = GEAR_FIELDS[:6]
_LEAD = GEAR_FIELDS[6:]  # lead fields (end reliefs, helix slope): the baseline's in these spaces
_c = gear_column  # _c(g, field): the kernel-row column of field of gear g (0 pinion, 1 gear)


def _user(field: str, v: float) -> str:
    """A kernel-row field of one gear in the DESIGN file's units (deg, µm, mm)."""
    if field.endswith("_rad"):
        return f"{field[:-4]} {float(v) / units.DEG:.4g} deg"
    if field.endswith("_len_m"):
        return f"{field[:-2]} {float(v) * 1e3:.4g} mm"
    return f"{field[:-2]} {float(v) * 1e6:.4g} um"


def _deg(rad):
    return np.asarray(rad, dtype=float) / units.DEG


def _rad(deg):
    return np.asarray(deg, dtype=float) * units.DEG


def _um(m):
    return np.asarray(m, dtype=float) * 1e6


def _m(um):
    return np.asarray(um, dtype=float) / 1e6


def relief_kinds(relief: str | None, baseline_kinds: np.ndarray) -> np.ndarray:
    """Kinds array (6,) for a study's relief type (``None``: the baseline's own kinds).

    ``relief`` sets the four profile-relief kinds; the end-relief kinds stay the baseline's.
    """
    base = widen_kinds(np.asarray(baseline_kinds, dtype=np.int64)).copy()
    if relief is None:
        return base
    if relief not in RELIEF_TYPES:
        raise GearmodInputError("--relief", f"must be 'linear' or 'parabolic', got {relief!r}")
    base[:4] = RELIEF_TYPES[relief]
    return base


@dataclass(frozen=True)
class Landmarks:
    """Roll angles [rad] and line-of-action constants of a pair used by the spaces."""

    pitch: float
    tip_p: float
    tip_g: float
    form_p: float
    form_g: float
    end_p: float  # case's root end roll (fixed in the 8-variable space)
    end_g: float
    rb1: float
    rb2: float
    loa: float

    @classmethod
    def of(cls, pair: GearPair) -> Landmarks:
        geo = pair_geometry(pair)
        ra = geo.roll_angles()

        def end(which):
            r = pair.baseline.of(which).root
            if r is not None and r.end_roll_rad is not None:
                return float(r.end_roll_rad)
            return float(ra[which]["form"])

        return cls(
            pitch=float(ra["pinion"]["pitch"]),
            tip_p=float(ra["pinion"]["tip"]),
            tip_g=float(ra["gear"]["tip"]),
            form_p=float(ra["pinion"]["form"]),
            form_g=float(ra["gear"]["form"]),
            end_p=end("pinion"),
            end_g=end("gear"),
            rb1=geo.pinion.rb,
            rb2=geo.gear_.rb,
            loa=geo.loa_length_m,
        )


class DesignSpace:
    """Base class: names, units, bounds and the maps vector <-> rows <-> Modifications.

    Subclasses implement :meth:`decode` (vectorised, (n, n_var) -> (n, 12) SI rows) and
    :meth:`from_modifications`.
    """

    key: str = ""
    names: tuple[str, ...] = ()
    units: tuple[str, ...] = ()  # "deg" | "um" | "1" per variable

    def __init__(self, pair: GearPair, relief: str | None = "linear"):
        self.pair = pair
        self.geo = pair_geometry(pair)
        self.lm = Landmarks.of(pair)
        base_row, base_kinds = design_row(pair.baseline, self.geo)
        self.baseline_row = base_row
        self.kinds = relief_kinds(relief, base_kinds)
        self.relief = relief
        self.crowning_m = (float(base_row[_c(0, _CB)]), float(base_row[_c(1, _CB)]))

    # ---- bounds
    @property
    def n_var(self) -> int:
        return len(self.names)

    @property
    def xl(self) -> np.ndarray:
        return self._bounds()[0]

    @property
    def xu(self) -> np.ndarray:
        return self._bounds()[1]

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def index(self, name: str, field: str = "parameter") -> int:
        """Position of a parameter; ``field`` names the user's flag in the error (``--x``, ``--y``)."""
        if name not in self.names:
            raise GearmodInputError(
                field, f"unknown parameter {name!r} (this space has: {', '.join(self.names)})"
            )
        return self.names.index(name)

    def bound_errors(self, X, rtol: float = 1e-9) -> list[str | None]:
        """Per design vector: None inside the bounds, else why not, in the parameter's own units.

        A vector beyond the bounds (a tip-relief start above the tip, a root-relief start below the
        form point, ...) is not a design of this space (issue 12): the problems turn it into a
        constraint violation with this reason, and :meth:`design_toml` refuses it. ``rtol`` (of each
        range) absorbs rounding of vectors placed on a bound.
        """
        X = self._check_X(X)
        xl, xu = self._bounds()
        tol = rtol * np.maximum(1.0, np.abs(xu - xl))
        out: list[str | None] = [None] * len(X)
        with np.errstate(invalid="ignore"):
            bad = ~np.isfinite(X) | (X < xl - tol) | (X > xu + tol)
        for i in np.flatnonzero(bad.any(axis=1)):
            j = int(np.flatnonzero(bad[i])[0])
            unit = {"1": ""}.get(self.units[j], f" {self.units[j]}")
            out[i] = (f"{self.names[j]} = {X[i, j]:g}{unit} is outside the design space "
                      f"[{xl[j]:g}, {xu[j]:g}]{unit}")
        return out

    # ---- maps
    def decode(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Kernel rows (n, 12) [SI] and kinds (4,) of design vectors X (n, n_var) [deg, µm, -]."""
        raise NotImplementedError

    def _check_X(self, X) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.ndim != 2 or X.shape[1] != self.n_var:
            raise GearmodInputError(
                "design vector",
                f"expected {self.n_var} values ({', '.join(self.names)}), got shape {X.shape}",
            )
        return X

    def fixed_lead_row(self) -> np.ndarray | None:
        """The row (ROW_LENGTH,) whose lead columns (end reliefs, helix slope) every row of :meth:`decode`
        has, when this space's decode never writes them (the 8, 10 and reparametrised spaces' own
        decode: the template of :meth:`_empty_rows`); None for a space that decodes lead variables
        (or a subclass with its own decode). Do not modify."""
        if type(self).decode not in _DECODES_KEEPING_LEAD:
            return None
        template = self.__dict__.get("_row_template")
        if template is None:
            self._empty_rows(0)
            template = self._row_template
        return template

    def linear_decode(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """``(template, cols, mul, div)`` when :meth:`decode` is, bit for bit, "every row is ``template``
        (ROW_LENGTH,), then column ``cols[j]`` is ``X[:, j] * mul[j] / div[j]`` for every variable j"
        (the form the problems' compiled decode takes, ``gearmod._ext.problem_path``), else None (the
        base class, and any space whose decode is not of that form). Do not modify the arrays."""
        return None

    def _empty_rows(self, n: int) -> np.ndarray:
        """Rows (n, ROW_LENGTH): the fixed root end rolls, crowning and lead columns (others to fill)."""
        template = self.__dict__.get("_row_template")
        if template is None:
            template = np.zeros(ROW_LENGTH)
            template[_c(0, _RE)] = self.lm.end_p
            template[_c(1, _RE)] = self.lm.end_g
            template[_c(0, _CB)] = self.crowning_m[0]
            template[_c(1, _CB)] = self.crowning_m[1]
            for g in range(2):
                for f in _LEAD:
                    template[_c(g, f)] = self.baseline_row[_c(g, f)]
            self._row_template = template
        rows = np.empty((n, ROW_LENGTH))
        rows[:] = template
        return rows

    def to_modifications(self, x, label: str = "design") -> Modifications:
        """The Modifications of one design vector (reliefs always present)."""
        rows, kinds = self.decode(x)
        return row_to_modifications(rows[0], kinds, label=label)

    def from_modifications(self, mods: Modifications) -> np.ndarray:
        """Design vector of ``mods`` (clipped into the bounds)."""
        raise NotImplementedError

    def held_changes(self, mods: Modifications, tol_m: float = 1e-9) -> list[str]:
        """What of the design ``mods`` this space does not vary and holds at other values: one line per gear and
        part (root-relief end roll, relief kinds of ``--relief``, crowning, end reliefs, helix slope, end-relief
        type), empty when a run can start from ``mods`` as it is, up to its variables' own projection (clipping
        into the bounds; the means of two ends in ``lead``; ``reparam``'s shared starts).

        The held parts are the rows' columns that no design vector changes (decoded at the bounds and at random
        vectors) and the space's relief kinds. A field counts only when it changes the gear's removal: the profile
        removal over form .. tip or the lead removal over the face, by more than ``tol_m`` [m] (so a relief of
        zero magnitude, whose start or kind does not act, is not reported)."""
        from ..modifications import lead_removal, profile_removal

        row_d, kinds_d = design_row(mods, self.geo)
        rng = np.random.default_rng(0)
        X = np.vstack([self.xl, self.xu, self.xl + (self.xu - self.xl) * rng.random((6, self.n_var))])
        rows, kinds = self.decode(X)
        held = np.all(rows == rows[0], axis=0)
        row_h = np.where(held, rows[0], row_d)
        kinds = np.array(kinds, dtype=np.int64)  # the profile reliefs' kinds: --relief's; the end reliefs': the case's
        mods_h = row_to_modifications(row_h, kinds)
        out = []
        for g, (which, gg) in enumerate((("pinion", self.geo.pinion), ("gear", self.geo.gear_))):
            a, b = mods.of(which), mods_h.of(which)
            eps = np.linspace(gg.roll_form_rad, gg.roll_tip_rad, 401)
            z = np.linspace(-0.5, 0.5, 201) * float(gg.gear.face_width_m)
            w = float(gg.gear.face_width_m)
            dp = np.max(np.abs(profile_removal(eps, a, gg.roll_tip_rad, gg.roll_form_rad)
                               - profile_removal(eps, b, gg.roll_tip_rad, gg.roll_form_rad)))
            dl = np.max(np.abs(lead_removal(z, a, w, 1.0) - lead_removal(z, b, w, 1.0)))
            for part, d, fields in (("profile", dp, (_RE,)), ("lead", dl, (_CB, *_LEAD))):
                if d <= tol_m:
                    continue
                what = [f"{_user(f, row_d[_c(g, f)])} where the run holds {_user(f, row_h[_c(g, f)])}"
                        for f in fields if row_d[_c(g, f)] != row_h[_c(g, f)]]
                name = {v: k for k, v in RELIEF_TYPES.items()}
                if part == "profile":
                    what += [f"{r} relief {name[int(kinds_d[2 * g + i])]} where the run holds "
                             f"{name[int(kinds[2 * g + i])]} (--relief)" for i, r in enumerate(("tip", "root"))
                             if int(kinds_d[2 * g + i]) != int(kinds[2 * g + i])]
                if part == "lead" and int(kinds_d[4 + g]) != int(kinds[4 + g]):
                    what.append(f"end_relief_type {name[int(kinds_d[4 + g])]} where the run holds "
                                f"{name[int(kinds[4 + g])]}")
                out.append(f"the {which}'s {part} modification differs from what --variables {self.key} holds, by up "
                           f"to {d * 1e6:.3g} um: {', '.join(what)}")
        return out

    def baseline_x(self) -> np.ndarray:
        """The case's baseline design as a vector (clipped into the bounds)."""
        return self.from_modifications(self.pair.baseline)

    def params(self, x) -> dict[str, float]:
        """``{name: value}`` in the space's edge units (deg, µm, -)."""
        x = np.asarray(x, dtype=float).reshape(-1)
        return {n: float(v) for n, v in zip(self.names, x, strict=True)}

    def design_toml(self, x, label: str = "design") -> str:
        """A DESIGN file (docs/contract.md) for one design vector inside the bounds (else GearmodInputError)."""
        err = self.bound_errors(x, rtol=1e-6)[0]
        if err is not None:
            raise GearmodInputError(err.split(" = ", 1)[0], "the design " + err.split(" = ", 1)[1]
                                    .replace(" is outside", " lies outside") + ": no DESIGN file is written")
        x = np.clip(np.asarray(x, dtype=float).reshape(-1), self.xl, self.xu)  # rounding onto a bound: on it
        return design_to_toml(self.to_modifications(x, label), self.pair.name)

    def _row_of(self, mods: Modifications) -> np.ndarray:
        row, _ = design_row(mods, self.geo)
        return row

    def describe(self) -> list[dict]:
        """Names, units and bounds of each variable (for run records)."""
        xl, xu = self._bounds()
        return [
            {"name": n, "unit": un, "lower": float(a), "upper": float(b)}
            for n, un, a, b in zip(self.names, self.units, xl, xu, strict=True)
        ]


# the kernel-row columns of the method's 8 variables, and each variable's factor and divisor: x [deg] · DEG
# and x [µm] / 1e6, exactly as _rad and _m (multiplying by 1.0 and dividing by 1.0 are exact)
_COLS8 = np.array([_c(g, f) for g in range(2) for f in (_TS, _TA, _RS, _RM)])
_MUL8 = np.array([units.DEG, 1.0, units.DEG, 1.0] * 2)
_DIV8 = np.array([1.0, 1e6, 1.0, 1e6] * 2)


class MethodSpace(DesignSpace):
    """The method's 8 variables (root end roll fixed at the case's value)."""

    key = "8"
    names = NAMES_8
    units = ("deg", "um", "deg", "um", "deg", "um", "deg", "um")

    def _bounds(self):
        lm = self.lm
        xl = np.array([lm.pitch, 0.0, lm.end_p, 0.0, lm.pitch, 0.0, lm.end_g, 0.0])
        xu = np.array(
            [lm.tip_p, MAG_MAX_UM, lm.pitch, MAG_MAX_UM, lm.tip_g, MAG_MAX_UM, lm.pitch, MAG_MAX_UM]
        )
        deg = np.array([u == "deg" for u in MethodSpace.units])
        xl[deg] = _deg(xl[deg])
        xu[deg] = _deg(xu[deg])
        return xl, xu

    @staticmethod
    def _fill8(X, rows) -> None:
        """The method's 8 variables (per gear: tip start, tip magnitude, root start, root magnitude) into rows.

        Whole-array (one product, one quotient, one scatter): the same numbers as converting each
        column with ``_rad``/``_m``.
        """
        rows[:, _COLS8] = X[:, :8] * _MUL8 / _DIV8

    @staticmethod
    def _x8(row) -> list[float]:
        """Inverse of :meth:`_fill8` for one design row [deg, µm]."""
        return [f(row[_c(g, col)]) for g in range(2)
                for f, col in ((_deg, _TS), (_um, _TA), (_deg, _RS), (_um, _RM))]

    def decode(self, X):
        X = self._check_X(X)
        rows = self._empty_rows(len(X))
        self._fill8(X, rows)
        return rows, self.kinds.copy()

    def linear_decode(self):
        """The template and :meth:`_fill8`'s columns, factors and divisors (:meth:`DesignSpace.linear_decode`);
        None for a subclass with its own decode."""
        if type(self).decode is not MethodSpace.decode:
            return None
        return self.fixed_lead_row(), _COLS8, _MUL8, _DIV8

    def from_modifications(self, mods):
        x = np.array(self._x8(self._row_of(mods)), dtype=float)
        return np.clip(x, self.xl, self.xu)


class MethodSpace10(MethodSpace):
    """The method's 8 variables plus the two root end rolls (form .. pitch)."""

    key = "10"
    names = NAMES_10
    units = MethodSpace.units + ("deg", "deg")

    def _bounds(self):
        xl8, xu8 = MethodSpace._bounds(self)
        lm = self.lm
        # a root start may now go down to the form roll
        xl8[2], xl8[6] = _deg(lm.form_p), _deg(lm.form_g)
        xl = np.concatenate([xl8, _deg([lm.form_p, lm.form_g])])
        xu = np.concatenate([xu8, _deg([lm.pitch, lm.pitch])])
        return xl, xu

    def decode(self, X):
        X = self._check_X(X)
        rows = self._empty_rows(len(X))
        self._fill8(X, rows)
        for g in range(2):  # end above start: clamp to the start (zero-length relief = no relief)
            rows[:, _c(g, _RE)] = np.minimum(_rad(X[:, 8 + g]), rows[:, _c(g, _RS)])
        return rows, self.kinds.copy()

    def from_modifications(self, mods):
        row = self._row_of(mods)
        x = np.array(self._x8(row) + [_deg(row[_c(0, _RE)]), _deg(row[_c(1, _RE)])], dtype=float)
        return np.clip(x, self.xl, self.xu)


class ReparamSpace(DesignSpace):
    """Per-end total relief and split (module docstring): 6 variables, or 4 with fixed splits."""

    key = "reparam"

    def __init__(self, pair: GearPair, relief: str | None = "linear", split: float | None = None):
        super().__init__(pair, relief)
        if split is not None and not (isinstance(split, (int, float)) and 0.0 <= split <= 1.0):
            raise GearmodInputError("split", f"must be in [0, 1], got {split!r}")
        self.split = None if split is None else float(split)
        if self.split is None:
            self.names = NAMES_REPARAM
            self.units = ("deg", "um", "1", "deg", "um", "1")
        else:
            self.names = ("recess_start", "recess_mag", "approach_start", "approach_mag")
            self.units = ("deg", "um", "deg", "um")

    def _bounds(self):
        lm = self.lm
        lo = {
            "recess_start": _deg(lm.pitch),
            "recess_mag": 0.0,
            "recess_split": 0.0,
            "approach_start": _deg(lm.pitch),
            "approach_mag": 0.0,
            "approach_split": 0.0,
        }
        hi = {
            "recess_start": _deg(lm.tip_p),
            "recess_mag": 2 * MAG_MAX_UM,
            "recess_split": 1.0,
            "approach_start": _deg(lm.tip_g),
            "approach_mag": 2 * MAG_MAX_UM,
            "approach_split": 1.0,
        }
        return (np.array([float(lo[n]) for n in self.names]), np.array([float(hi[n]) for n in self.names]))

    def _conj_g(self, eps_p):
        """Gear roll angle at the line-of-action point of pinion roll ``eps_p`` [rad]."""
        return (self.lm.loa - self.lm.rb1 * eps_p) / self.lm.rb2

    def _conj_p(self, eps_g):
        return (self.lm.loa - self.lm.rb2 * eps_g) / self.lm.rb1

    def _columns(self, X):
        cols = {n: X[:, i] for i, n in enumerate(self.names)}
        if self.split is not None:
            cols["recess_split"] = np.full(len(X), self.split)
            cols["approach_split"] = np.full(len(X), self.split)
        return cols

    def decode(self, X):
        X = self._check_X(X)
        c = self._columns(X)
        lm = self.lm
        rows = self._empty_rows(len(X))
        ts_p = _rad(c["recess_start"])
        ts_g = _rad(c["approach_start"])
        rows[:, _c(0, _TS)] = ts_p
        rows[:, _c(1, _TS)] = ts_g
        rows[:, _c(1, _RS)] = np.maximum(self._conj_g(ts_p), lm.end_g)
        rows[:, _c(0, _RS)] = np.maximum(self._conj_p(ts_g), lm.end_p)
        rows[:, _c(0, _TA)] = _m(c["recess_split"] * c["recess_mag"])
        rows[:, _c(1, _RM)] = _m((1.0 - c["recess_split"]) * c["recess_mag"])
        rows[:, _c(1, _TA)] = _m(c["approach_split"] * c["approach_mag"])
        rows[:, _c(0, _RM)] = _m((1.0 - c["approach_split"]) * c["approach_mag"])
        return rows, self.kinds.copy()

    def from_modifications(self, mods):
        """Projection of an arbitrary design: the starts are the tip starts, the totals the sums
        of the magnitudes, the splits the tip shares (0.5 when an end has no relief). The root
        starts of the design are not represented (they become the conjugates of the tip starts)."""
        row = self._row_of(mods)
        rec = _um(row[_c(0, _TA)] + row[_c(1, _RM)])
        app = _um(row[_c(1, _TA)] + row[_c(0, _RM)])
        vals = {
            "recess_start": _deg(row[_c(0, _TS)]),
            "recess_mag": rec,
            "recess_split": _um(row[_c(0, _TA)]) / rec if rec > 0 else 0.5,
            "approach_start": _deg(row[_c(1, _TS)]),
            "approach_mag": app,
            "approach_split": _um(row[_c(1, _TA)]) / app if app > 0 else 0.5,
        }
        x = np.array([float(vals[n]) for n in self.names])
        return np.clip(x, self.xl, self.xu)


CROWNING_MAX_UM = 40.0  # docs/theory.md#lead-design-spaces: crowning 0–40 µm
END_RELIEF_MAX_UM = 40.0  # end-relief magnitudes 0–40 µm
HELIX_SLOPE_MAX_UM = 40.0  # helix slope modification −40..40 µm (signed)
_GEAR_NAMES = ("pinion", "gear")


def _lead_names(gears, ends: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(names, units) of the lead variables of ``gears`` (0 pinion, 1 gear); ``ends`` "sym" or "sep"."""
    names, unit = [], []
    for g in gears:
        w = _GEAR_NAMES[g]
        if ends == "sym":
            per = (("crowning", "um"), ("end_relief", "um"), ("end_relief_length", "mm"), ("helix_slope", "um"))
        else:
            per = (("crowning", "um"), ("end_relief_I", "um"), ("end_relief_I_length", "mm"),
                   ("end_relief_II", "um"), ("end_relief_II_length", "mm"), ("helix_slope", "um"))
        for n, un in per:
            names.append(f"{n}_{w}")
            unit.append(un)
    return tuple(names), tuple(unit)


# the decodes that write only profile columns (rows start from _empty_rows' template): fixed_lead_row
_DECODES_KEEPING_LEAD = (MethodSpace.decode, MethodSpace10.decode, ReparamSpace.decode)


class LeadSpace(MethodSpace):
    """The method's 8 profile variables plus lead variables (docs/theory.md#lead-design-spaces).

    Per modified gear (``gears``): crowning C_β [µm] (0–40), end relief magnitude [µm] (0–40) and
    length [mm] (0 to half the gear's face width, so b_I + b_II never exceeds the face), and the
    helix slope modification f_Hβ [µm] (−40..40, signed). ``ends`` "sym": one end relief acting
    at both ends (C_I = C_II, b_I = b_II); "sep": end I and end II separately. The lead of a gear
    not in ``gears`` stays the baseline's. The end-relief kind is the baseline's (linear unless
    the case says parabolic). :meth:`from_modifications` of a design with unequal ends in a
    symmetric space takes the means of the two ends (a projection).
    """

    gears: tuple[int, ...] = (0, 1)
    ends: str = "sym"

    def __init__(self, pair: GearPair, relief: str | None = "linear"):
        super().__init__(pair, relief)
        self.names = NAMES_8 + _lead_names(self.gears, self.ends)[0]
        self.units = MethodSpace.units + _lead_names(self.gears, self.ends)[1]
        fw = (pair.pinion.face_width_m, pair.gear.face_width_m)
        self.half_face_mm = tuple(0.5 * float(b) / units.MM for b in fw)

    def _lead_bounds(self, g: int) -> tuple[list[float], list[float]]:
        half = self.half_face_mm[g]
        if self.ends == "sym":
            return [0.0, 0.0, 0.0, -HELIX_SLOPE_MAX_UM], [CROWNING_MAX_UM, END_RELIEF_MAX_UM, half,
                                                            HELIX_SLOPE_MAX_UM]
        return ([0.0, 0.0, 0.0, 0.0, 0.0, -HELIX_SLOPE_MAX_UM],
                [CROWNING_MAX_UM, END_RELIEF_MAX_UM, half, END_RELIEF_MAX_UM, half, HELIX_SLOPE_MAX_UM])

    def _bounds(self):
        xl8, xu8 = MethodSpace._bounds(self)
        lo, hi = [], []
        for g in self.gears:
            a, b = self._lead_bounds(g)
            lo += a
            hi += b
        return np.concatenate([xl8, lo]), np.concatenate([xu8, hi])

    def _per_gear(self) -> int:
        return 4 if self.ends == "sym" else 6

    def decode(self, X):
        X = self._check_X(X)
        rows = self._empty_rows(len(X))
        self._fill8(X, rows)
        k = self._per_gear()
        for i, g in enumerate(self.gears):
            c = 8 + k * i
            rows[:, _c(g, _CB)] = _m(X[:, c])
            if self.ends == "sym":
                ends = ((X[:, c + 1], X[:, c + 2]), (X[:, c + 1], X[:, c + 2]))
            else:
                ends = ((X[:, c + 1], X[:, c + 2]), (X[:, c + 3], X[:, c + 4]))
            rows[:, _c(g, "end_I_mag_m")] = _m(ends[0][0])
            rows[:, _c(g, "end_I_len_m")] = np.asarray(ends[0][1], dtype=float) * units.MM
            rows[:, _c(g, "end_II_mag_m")] = _m(ends[1][0])
            rows[:, _c(g, "end_II_len_m")] = np.asarray(ends[1][1], dtype=float) * units.MM
            rows[:, _c(g, "helix_slope_m")] = _m(X[:, c + k - 1])
        return rows, self.kinds.copy()

    def from_modifications(self, mods):
        row = self._row_of(mods)
        x = self._x8(row)
        for g in self.gears:
            cb = _um(row[_c(g, _CB)])
            eI, lI = _um(row[_c(g, "end_I_mag_m")]), row[_c(g, "end_I_len_m")] / units.MM
            eII, lII = _um(row[_c(g, "end_II_mag_m")]), row[_c(g, "end_II_len_m")] / units.MM
            hs = _um(row[_c(g, "helix_slope_m")])
            if self.ends == "sym":
                x += [cb, 0.5 * (eI + eII), 0.5 * (lI + lII), hs]
            else:
                x += [cb, eI, lI, eII, lII, hs]
        return np.clip(np.array([float(v) for v in x]), self.xl, self.xu)


class LeadSpaceBoth(LeadSpace):
    """16 variables: the method's 8 plus crowning, a symmetric end relief (magnitude, length) and
    the helix slope of each gear."""

    key = "lead"
    gears = (0, 1)
    ends = "sym"


class LeadSpacePinion(LeadSpace):
    """14 variables: the method's 8 plus the pinion's crowning, end reliefs I and II (magnitude,
    length each) and helix slope; the gear's lead stays the baseline's."""

    key = "lead-pinion"
    gears = (0,)
    ends = "sep"


NAMES_LEAD = NAMES_8 + _lead_names((0, 1), "sym")[0]
NAMES_LEAD_PINION = NAMES_8 + _lead_names((0,), "sep")[0]

SPACES = {"8": MethodSpace, "10": MethodSpace10, "reparam": ReparamSpace, "lead": LeadSpaceBoth,
          "lead-pinion": LeadSpacePinion}


def make_space(pair: GearPair, variables: str | int = "8", relief: str | None = "linear") -> DesignSpace:
    """A design space by name: ``"8"`` (the method's), ``"10"`` (root ends free), ``"reparam"``,
    ``"lead"`` (8 + lead of both gears, 16), ``"lead-pinion"`` (8 + the pinion's lead, 14)."""
    key = str(variables)
    if key not in SPACES:
        raise GearmodInputError("--variables", f"must be one of {', '.join(SPACES)}, got {variables!r}")
    return SPACES[key](pair, relief)


__all__ = [
    "DesignSpace",
    "MethodSpace",
    "MethodSpace10",
    "ReparamSpace",
    "make_space",
    "NAMES_8",
    "NAMES_10",
    "NAMES_REPARAM",
    "NAMES_LEAD",
    "NAMES_LEAD_PINION",
    "LeadSpace",
    "LeadSpaceBoth",
    "LeadSpacePinion",
    "MAG_MAX_UM",
    "SPACES",
    "relief_kinds",
]
