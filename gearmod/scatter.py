"""Scatter of a design and its assumptions: the ``--scatter SPEC`` grammar, common random draws, evaluation.

docs/theory.md#scatter. A :class:`ScatterSpec` names the quantities that scatter and how; its
:meth:`~ScatterSpec.draws` are the common random numbers (they depend on the spec, the number of
draws N and the seed only — never on the designs), so every design of a population sees the same
N perturbations and a comparison between designs is fair.

Grammar (``SPEC``: items separated by commas, no spaces needed)::

    SPEC  := ITEM ("," ITEM)*
    ITEM  := NAME "=" VALUE UNIT? ("~" OPTION)*   |   "variants=" INT
    VALUE := X            (± half-width X about the nominal value)
           | A ":" B      (a range; see below)
    UNIT  := um | mm | m | deg | rad | MPa | GPa | %
    OPTION:= uniform (default) | normal | shared   (each at most once; uniform or normal, not both)

- ``X`` with a unit is an absolute ± half-width; ``X%`` a relative one (± X % of the nominal value).
  With ``~normal`` the value is the standard deviation instead (no range allowed).
- ``A:B`` is, for a design quantity (``magnitude``, ``start``, ``crowning``, ``helix_slope``), a
  range of the *offset* added to the design's value; for an assumption or operating condition
  (``edge``, ``bore``, ``E``, ``face``, ``misalignment``) the range of the *value itself* (it
  replaces the nominal); for ``torque`` the range of the load *factor*.
- ``misalignment`` is the pair's mesh misalignment f_ma (signed, µm over the common face width,
  as ``[pair] misalignment_um`` and ``--misalignment-um``): ``misalignment=-20:20um`` uniform
  over [−20, 20] µm, ``misalignment=20um`` ± 20 µm about the case's (or the flag's) value,
  ``misalignment=10um~normal`` a σ of 10 µm about it. One component (the pair's); no ``%``
  (the nominal is often zero).
- ``torque`` is always a factor on the nominal torque (no unit): ``torque=0.2`` is a factor
  uniform in [0.8, 1.2], ``torque=0.8:1.2`` the same.
- Components are independent unless ``~shared``: every relief (pinion tip, pinion root, gear tip,
  gear root) draws its own magnitude and start offset, every gear its own edge, bore, E and face
  width; ``~shared`` draws one number for all components of that quantity.
- Draws that leave a quantity's domain are clipped to it (a magnitude or start roll below zero
  is zero, a misalignment beyond ±1 mm is ±1 mm); a clipped draw is still counted as a draw.
  The signed helix-slope columns are not clipped at zero.

Two classes of quantity (the cost model):

- *row* quantities (``magnitude``, ``start``, ``crowning``, ``helix_slope``) perturb the design row only: each
  draw is an extra row through the kernel (cost: N kernel rows per design);
- *variant* quantities (``torque``, ``edge``, ``bore``, ``E``, ``face``, ``misalignment``) change
  the load, the geometry/compliance or the mesh data (the misalignment's separation
  h f_ma z/b_c is design-independent mesh data, docs/theory.md#helical-contact). They take V
  distinct values (``variants=V``; default 8 when a geometry
  quantity is present, else V = N), drawn by Latin-hypercube stratification of their
  distribution; draw i uses variant i mod V. Each geometry variant is its own
  :class:`~gearmod.contact.ContactModel` (built once: tooth compliance tables and mesh data,
  about 0.1 s each for the built-in cases), each torque level one kernel call.

A new quantity is one more :class:`Quantity` in :data:`QUANTITIES`: a row quantity gives its
columns, a variant quantity the field of each gear (``gear_field``) or of the pair
(``pair_field``, as ``misalignment``) that :func:`variant_pair` sets.
"""

from __future__ import annotations

import math
import re
import zlib
from dataclasses import dataclass, field, replace

import numpy as np

from . import units as u
from .design_batch import ROW_LENGTH, SIGNED_COLUMNS, gear_column
from .errors import GearmodInputError
from .spec_types import MAX_MISALIGNMENT_M

FIELD = "--scatter"
DEFAULT_GEOMETRY_VARIANTS = 8
MAX_DRAWS = 100_000
UNITS = {"length": {"um": u.UM, "mm": u.MM, "m": 1.0}, "angle": {"deg": u.DEG, "rad": 1.0},
         "modulus": {"MPa": 1e6, "GPa": 1e9}, "factor": {"": 1.0}}


@dataclass(frozen=True)
class Quantity:
    """One named scattering quantity.

    ``kind`` "row" (design-row columns ``columns``, one component each) or "variant" (``gear_field``
    of each gear's :class:`~gearmod.spec_types.Gear`, ``pair_field`` of the
    :class:`~gearmod.spec_types.GearPair`, or the torque factor); ``dimension`` selects the
    accepted units; ``lower``/``upper`` the domain (draws are clipped to it).
    """

    name: str
    kind: str
    dimension: str
    meaning: str
    columns: tuple[int, ...] = ()
    gear_field: str | None = None
    lower: float = 0.0
    pair_field: str | None = None
    upper: float = math.inf

    @property
    def n_components(self) -> int:
        if self.kind == "row":
            return len(self.columns)
        return 1 if (self.name == "torque" or self.pair_field is not None) else 2


def _cols(field_name):
    return tuple(gear_column(g, field_name) for g in (0, 1))


QUANTITIES: dict[str, Quantity] = {q.name: q for q in (
    Quantity("magnitude", "row", "length", "relief magnitudes (pinion tip, pinion root, gear tip, gear root)",
             columns=(gear_column(0, "tip_mag_m"), gear_column(0, "root_mag_m"),
                      gear_column(1, "tip_mag_m"), gear_column(1, "root_mag_m"))),
    Quantity("start", "row", "angle", "relief start roll angles (pinion tip, pinion root, gear tip, gear root)",
             columns=(gear_column(0, "tip_start_roll_rad"), gear_column(0, "root_start_roll_rad"),
                      gear_column(1, "tip_start_roll_rad"), gear_column(1, "root_start_roll_rad"))),
    Quantity("crowning", "row", "length", "lead crowning (pinion, gear)", columns=_cols("crowning_m")),
    Quantity("helix_slope", "row", "length", "helix slope modification f_Hbeta (pinion, gear; signed)",
             columns=_cols("helix_slope_m"), lower=-MAX_MISALIGNMENT_M, upper=MAX_MISALIGNMENT_M),
    Quantity("torque", "variant", "factor", "factor on the nominal torque", lower=1e-3),
    Quantity("edge", "variant", "length", "tip-edge size: round radius, or a chamfer's leg (pinion, gear)",
             gear_field="tip_round_radius_m",
             lower=1e-6),
    Quantity("bore", "variant", "length", "bore diameter (pinion, gear)", gear_field="bore_diameter_m", lower=1e-4),
    Quantity("E", "variant", "modulus", "Young's modulus (pinion, gear)", gear_field="youngs_modulus_Pa",
             lower=1e8),
    Quantity("face", "variant", "length", "face width (pinion, gear)", gear_field="face_width_m", lower=1e-5),
    Quantity("misalignment", "variant", "length", "mesh misalignment f_ma over the common face width (pair; signed)",
             pair_field="misalignment_m", lower=-MAX_MISALIGNMENT_M, upper=MAX_MISALIGNMENT_M),
)}
_SIGNED = frozenset(n for n, q in QUANTITIES.items() if q.lower < 0)


@dataclass(frozen=True)
class Item:
    """One parsed SPEC item (SI values): ``half`` (± half-width / σ) or ``lo``/``hi`` (range)."""

    quantity: Quantity
    half: float | None = None
    lo: float | None = None
    hi: float | None = None
    relative: bool = False
    dist: str = "uniform"
    shared: bool = False
    text: str = ""


@dataclass(frozen=True)
class ScatterSpec:
    """A parsed ``--scatter`` SPEC: its items and the number of variants (None: default)."""

    items: tuple[Item, ...]
    variants: int | None = None
    text: str = ""

    @property
    def row_items(self) -> tuple[Item, ...]:
        return tuple(i for i in self.items if i.quantity.kind == "row")

    @property
    def variant_items(self) -> tuple[Item, ...]:
        return tuple(i for i in self.items if i.quantity.kind == "variant")

    @property
    def geometry(self) -> bool:
        """True when a quantity changes the geometry or compliance (a model per variant)."""
        return any(i.quantity.kind == "variant" and i.quantity.name != "torque" for i in self.items)

    def n_variants(self, n_draws: int) -> int:
        if not self.variant_items:
            return 1
        v = self.variants if self.variants is not None else (
            DEFAULT_GEOMETRY_VARIANTS if self.geometry else n_draws)
        return max(1, min(v, n_draws))

    def canonical(self) -> str:
        """A normalised SPEC text (the run identity)."""
        parts = [i.text for i in self.items]
        if self.variants is not None:
            parts.append(f"variants={self.variants}")
        return ",".join(parts)

    def draws(self, n_draws: int, seed: int) -> ScatterDraws:
        return make_draws(self, n_draws, seed)


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_ITEM = re.compile(rf"^(?P<a>{_NUM})(?::(?P<b>{_NUM}))?(?P<unit>[A-Za-z%]*)$")


def parse_scatter(text: str, field_name: str = FIELD) -> ScatterSpec:
    """Parse a SPEC (module docstring); GearmodInputError(field_name, reason) on any error."""
    if not isinstance(text, str) or not text.strip():
        raise GearmodInputError(field_name, "must be a non-empty SPEC like 'magnitude=2um,start=0.5deg'")
    items, seen, variants = [], set(), None
    for raw in text.split(","):
        raw = raw.strip()
        if "=" not in raw:
            raise GearmodInputError(field_name, f"item {raw!r} is not NAME=VALUE")
        name, value = (s.strip() for s in raw.split("=", 1))
        if name == "variants":
            if not re.fullmatch(r"\d+", value) or not 1 <= int(value) <= 1000:
                raise GearmodInputError(field_name, f"variants must be an integer in 1..1000, got {value!r}")
            variants = int(value)
            continue
        if name not in QUANTITIES:
            raise GearmodInputError(field_name, f"unknown quantity {name!r}; known: {', '.join(QUANTITIES)}, "
                                                "variants")
        if name in seen:
            raise GearmodInputError(field_name, f"{name} given twice")
        seen.add(name)
        q = QUANTITIES[name]
        value, *opts = value.split("~")
        dist, shared = "uniform", False
        for i, o in enumerate(opts):
            if o in opts[:i]:  # ~normal~normal: a repeated option is a typo, not ignored
                raise GearmodInputError(field_name, f"{name}: {raw!r} gives ~{o} twice")
            if o in ("uniform", "normal"):
                other = next((p for p in opts[:i] if p in ("uniform", "normal")), None)
                if other is not None:  # ~normal~uniform: the last one must not silently win
                    raise GearmodInputError(field_name, f"{name}: {raw!r} gives two distributions (~{other} and "
                                                        f"~{o}): give one")
                dist = o
            elif o == "shared":
                shared = True
            else:
                raise GearmodInputError(field_name, f"{name}: unknown option ~{o} (uniform, normal, shared)")
        m = _ITEM.match(value.replace(" ", ""))
        if not m:
            raise GearmodInputError(field_name, f"{name}: {value!r} is not X<unit> or A:B<unit>")
        unit = m["unit"]
        relative = unit == "%"
        if relative:
            if q.name == "torque":
                raise GearmodInputError(field_name, "torque is a factor already: write torque=0.2 or 0.8:1.2")
            if q.name in _SIGNED:
                raise GearmodInputError(field_name, f"{name} is signed and often zero: give an absolute "
                                                    f"half-width or range (e.g. {name}=-20:20um), not %")
            scale = 0.01
        else:
            units = UNITS[q.dimension]
            if unit not in units:
                want = ", ".join(k for k in units if k) or "no unit (a factor)"
                raise GearmodInputError(field_name, f"{name}: unit {unit!r} not accepted ({want}, or %)")
            scale = units[unit]
        a = float(m["a"]) * scale
        b = None if m["b"] is None else float(m["b"]) * scale
        if not math.isfinite(a) or (b is not None and not math.isfinite(b)):
            raise GearmodInputError(field_name, f"{name}: values must be finite")
        if b is None:
            if a < 0:
                raise GearmodInputError(field_name, f"{name}: a half-width must be >= 0, got {m['a']}")
            if q.name == "torque" and a >= 1:
                raise GearmodInputError(field_name, f"torque: a factor half-width must be < 1, got {a:g}")
            item = Item(q, half=a, relative=relative, dist=dist, shared=shared, text=raw)
        else:
            if dist == "normal":
                raise GearmodInputError(field_name, f"{name}: a range is uniform; ~normal takes a σ")
            if relative:
                raise GearmodInputError(field_name, f"{name}: a range takes a unit, not %")
            if not b > a:
                raise GearmodInputError(field_name, f"{name}: range {m['a']}:{m['b']} must have A < B")
            if q.kind == "variant" and (a < q.lower or b > q.upper):
                raise GearmodInputError(field_name, f"{name}: range {m['a']}:{m['b']}{unit} leaves the quantity's "
                                                    f"domain [{q.lower / scale:g}, {q.upper / scale:g}]"
                                                    f"{unit or ' (a factor)'}")
            item = Item(q, lo=a, hi=b, dist=dist, shared=shared, text=raw)
        items.append(item)
    if not items:
        raise GearmodInputError(field_name, "names no scattering quantity")
    return ScatterSpec(tuple(items), variants, text)


def check_draws(n: int, field_name: str = "--draws") -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_DRAWS:
        raise GearmodInputError(field_name, f"must be an integer in 1..{MAX_DRAWS}, got {n!r}")
    return int(n)


# --------------------------------------------------------------------------- draws
@dataclass(frozen=True)
class ScatterDraws:
    """The common random numbers of N draws.

    ``row_add`` (N, 22) SI offsets and ``row_mul`` (N, 22) factors on the design rows (the perturbed
    row is clip(row × mul + add)); ``variant_of`` (N,) the variant of each draw; ``variant_values``
    {name: (V, components)} the values of the variant quantities (SI values, or factors for torque
    and relative items: see :attr:`variant_relative`).
    """

    spec: ScatterSpec
    n: int
    seed: int
    row_add: np.ndarray
    row_mul: np.ndarray
    variant_of: np.ndarray
    variant_values: dict = field(default_factory=dict)
    variant_relative: dict = field(default_factory=dict)

    @property
    def n_variants(self) -> int:
        return int(self.variant_of.max()) + 1 if self.n else 0


def _rng(seed: int, name: str, purpose: int) -> np.random.Generator:
    # one independent stream per quantity: adding a quantity to a SPEC leaves the others' draws alone
    return np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(name.encode()), purpose]))


def _standard(item: Item, n: int, rng, stratified: bool) -> np.ndarray:
    """(n, components) standardised draws: uniform on [-1, 1] / [0, 1] for a range, or N(0, 1)."""
    k = 1 if item.shared else item.quantity.n_components
    if stratified:  # Latin hypercube: one draw per stratum, strata permuted per component
        uu = (np.column_stack([rng.permutation(n) for _ in range(k)]) + rng.random((n, k))) / n
    else:
        uu = rng.random((n, k))
    if item.dist == "normal":
        from scipy.stats import norm

        z = norm.ppf(np.clip(uu, 1e-12, 1 - 1e-12))
    else:
        z = 2.0 * uu - 1.0 if item.lo is None else uu
    if item.shared:
        z = np.repeat(z, item.quantity.n_components, axis=1)
    return z


def make_draws(spec: ScatterSpec, n: int, seed: int) -> ScatterDraws:
    """The N common random draws of ``spec`` with ``seed`` (module docstring)."""
    n = check_draws(n)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise GearmodInputError("--seed", f"must be an integer >= 0, got {seed!r}")
    add = np.zeros((n, ROW_LENGTH))
    mul = np.ones((n, ROW_LENGTH))
    for it in spec.row_items:
        z = _standard(it, n, _rng(seed, it.quantity.name, 0), stratified=False)
        cols = list(it.quantity.columns)
        if it.lo is not None:
            add[:, cols] += it.lo + (it.hi - it.lo) * z
        elif it.relative:
            mul[:, cols] *= 1.0 + it.half * z
        else:
            add[:, cols] += it.half * z
    V = spec.n_variants(n)
    values, relative = {}, {}
    for it in spec.variant_items:
        z = _standard(it, V, _rng(seed, it.quantity.name, 1), stratified=V > 1)
        q = it.quantity
        if it.lo is not None:
            values[q.name], relative[q.name] = it.lo + (it.hi - it.lo) * z, q.name == "torque"
        elif it.relative or q.name == "torque":
            values[q.name], relative[q.name] = 1.0 + it.half * z, True
        else:
            values[q.name], relative[q.name] = it.half * z, False  # an absolute offset on the nominal
            relative[q.name] = "offset"
    return ScatterDraws(spec, n, int(seed), add, mul, np.arange(n) % V, values, relative)


def perturb_rows(rows: np.ndarray, draws: ScatterDraws) -> np.ndarray:
    """(n·N, 22) rows: every design under every draw, design-major (row d·N + i)."""
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    out = rows[:, None, :] * draws.row_mul[None, :, :] + draws.row_add[None, :, :]
    # magnitudes, crowning, lengths and roll angles are >= 0 (the kernel's domain); the signed
    # helix-slope columns keep their sign
    unsigned = np.setdiff1d(np.arange(ROW_LENGTH), SIGNED_COLUMNS)
    out[:, :, unsigned] = np.maximum(out[:, :, unsigned], 0.0)
    mags = [gear_column(g, f) for g in (0, 1) for f in ("tip_mag_m", "root_mag_m", "crowning_m")]
    out[:, :, mags] = np.minimum(out[:, :, mags], 0.999e-3)  # the kernel's domain: below 1 mm
    out[:, :, list(SIGNED_COLUMNS)] = np.clip(out[:, :, list(SIGNED_COLUMNS)], -0.999e-3, 0.999e-3)
    return np.ascontiguousarray(out.reshape(-1, ROW_LENGTH))


def variant_pair(pair, draws: ScatterDraws, v: int):
    """(pair, torque factor) of variant v: the pair with its geometry/compliance quantities set.

    GearmodInputError("--scatter", ...) when the variant leaves the case's domain."""
    try:
        return _variant_pair(pair, draws, v)
    except GearmodInputError as e:
        if e.field == FIELD:
            raise
        raise GearmodInputError(FIELD, f"variant {v} leaves the case's domain ({e.field}: {e.reason})") from None


def _variant_pair(pair, draws: ScatterDraws, v: int):
    factor = 1.0
    gears = {"pinion": pair.pinion, "gear": pair.gear}
    pair_fields = {}
    for name, vals in draws.variant_values.items():
        q = QUANTITIES[name]
        rel = draws.variant_relative[name]
        if name == "torque":
            factor = max(float(vals[v, 0]), q.lower)
            continue
        if q.pair_field is not None:  # a pair quantity (misalignment): one component
            x = float(vals[v, 0])
            nominal = float(getattr(pair, q.pair_field))
            value = nominal + x if rel == "offset" else x
            pair_fields[q.pair_field] = min(max(value, q.lower), q.upper)
            continue
        for gi, w in enumerate(("pinion", "gear")):
            g = gears[w]
            if q.gear_field == "youngs_modulus_Pa":
                nominal = g.material.youngs_modulus_Pa
            elif q.gear_field == "tip_round_radius_m":
                nominal = g.tip_round_m if g.tip_edge == "round" else g.chamfer_leg_m
            else:
                nominal = getattr(g, q.gear_field)
            x = float(vals[v, gi])
            value = nominal * x if rel is True else (nominal + x if rel == "offset" else x)
            value = max(value, q.lower)
            if q.gear_field == "youngs_modulus_Pa":
                g = replace(g, material=replace(g.material, youngs_modulus_Pa=value))
            elif q.gear_field == "tip_round_radius_m" and g.tip_edge == "chamfer":
                g = replace(g, chamfer_leg_m=value)  # a chamfer's size: its leg
            else:
                g = replace(g, **{q.gear_field: value})
            gears[w] = g
    return replace(pair, pinion=gears["pinion"], gear=gears["gear"], **pair_fields), factor


# --------------------------------------------------------------------------- evaluation
class ScatterEvaluator:
    """Evaluate designs under the common draws of a SPEC (module docstring for the cost model).

    ``pair`` the case, ``settings`` the :class:`~gearmod.contact.ContactSettings`, ``model`` an
    optional prebuilt model of the nominal pair (reused for a variant without geometry change).
    """

    def __init__(self, pair, spec: ScatterSpec | str, n_draws: int, seed: int, settings=None, model=None):
        from .contact import ContactModel, ContactSettings
        from .spec import load_case

        self.pair = load_case(pair)
        self.spec = parse_scatter(spec) if isinstance(spec, str) else spec
        self.settings = settings or (model.settings if model is not None else ContactSettings())
        self.draws = make_draws(self.spec, n_draws, seed)
        self._models = {}
        self.variants = []
        for v in range(self.draws.n_variants):
            pv, factor = variant_pair(self.pair, self.draws, v)
            if pv not in self._models:
                try:
                    self._models[pv] = (model if (model is not None and pv == self.pair)
                                        else ContactModel(pv, self.settings))
                except GearmodInputError as e:
                    raise GearmodInputError(FIELD, f"variant {v} leaves the case's domain ({e.field}: "
                                                   f"{e.reason})") from None
            self.variants.append((self._models[pv], factor))
        self.n_models = len(self._models)

    @property
    def n(self) -> int:
        return self.draws.n

    def evaluate(self, rows, kinds, torque_Nm: float | None = None, **kw):
        """Per-draw results of n designs: a :class:`~gearmod.contact.BatchResult` of n·N rows
        (design-major: row d·N + i is design d under draw i). ``kw`` go to ``evaluate_rows``."""
        from .contact import BatchResult

        rows = np.atleast_2d(np.asarray(rows, dtype=float))
        n, N = len(rows), self.n
        big = perturb_rows(rows, self.draws)
        T0 = self.pair.torque_Nm if torque_Nm is None else float(torque_Nm)
        parts = []
        for v, (model, factor) in enumerate(self.variants):
            idx = np.flatnonzero(self.draws.variant_of == v)
            sel = (np.arange(n)[:, None] * N + idx[None, :]).ravel()
            parts.append((sel, model.evaluate_rows(np.ascontiguousarray(big[sel]), kinds,
                                                   torque_Nm=T0 * factor, **kw)))
        first = parts[0][1]
        merged = {}
        for f in BatchResult.__dataclass_fields__:
            a = getattr(first, f)
            if isinstance(a, np.ndarray) and a.ndim >= 1 and a.shape[0] == len(parts[0][0]):
                full = np.empty((n * N,) + a.shape[1:], dtype=a.dtype)
                for sel, res in parts:
                    full[sel] = getattr(res, f)
                merged[f] = full
            elif a is None:
                merged[f] = None
        W = np.array([self.variants[v][0].load_N(T0 * self.variants[v][1]) for v in range(len(self.variants))])
        return BatchResult(W=float(W.mean()), n_harmonics=first.n_harmonics, evaluation=first.evaluation,
                           messages=first.messages, **merged)


STATISTICS = ("mean", "q50", "q95", "max")


def statistic(values: np.ndarray, stat: str, axis: int = -1) -> np.ndarray:
    """mean, median (q50), 95th percentile (q95, linear interpolation) or max along ``axis``."""
    if stat == "mean":
        return np.mean(values, axis=axis)
    if stat == "q50":
        return np.quantile(values, 0.5, axis=axis)
    if stat == "q95":
        return np.quantile(values, 0.95, axis=axis)
    if stat == "max":
        return np.max(values, axis=axis)
    raise GearmodInputError("--robust-stat", f"must be one of {', '.join(STATISTICS)}, got {stat!r}")


def summary(values_um: np.ndarray) -> dict:
    """{mean, q50, q95, min, max, std} of the finite values of one design's draws [µm]."""
    v = np.asarray(values_um, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return {k: None for k in ("mean", "q50", "q95", "min", "max", "std")}
    return {"mean": float(v.mean()), "q50": float(np.quantile(v, 0.5)), "q95": float(np.quantile(v, 0.95)),
            "min": float(v.min()), "max": float(v.max()), "std": float(v.std(ddof=1)) if v.size > 1 else 0.0}


def analyze_scatter(pair, mods, spec, n_draws: int, seed: int, *, settings=None, model=None,
                    torque_Nm: float | None = None) -> dict:
    """The ``analyze --scatter`` keys of one design: ``scatter_ppte_um``, ``scatter_harmonic_objective_um``
    (each {mean, q50, q95, min, max, std} over the unflagged draws) and ``scatter`` (settings, counts)."""
    from .contact import status_message

    ev = ScatterEvaluator(pair, spec, n_draws, seed, settings=settings, model=model)
    base = model or ev.variants[0][0]
    rows, kinds = base.rows_of(mods)
    res = ev.evaluate(rows, kinds, torque_Nm)
    ppte = res.ppte_m * 1e6
    harm = res.harmonic_objective_m * 1e6
    bad = (res.status != 0) | ~np.isfinite(ppte) | ~np.isfinite(harm)
    reasons = {}
    for i in np.flatnonzero(bad):
        r = status_message(int(res.status[i])) if res.status[i] != 0 else "non-finite result"
        reasons[r] = reasons.get(r, 0) + 1
    ok = ~bad
    return {
        "scatter_ppte_um": summary(ppte[ok]),
        "scatter_harmonic_objective_um": summary(harm[ok]),
        "scatter": {"spec": ev.spec.canonical(), "draws": ev.n, "seed": int(seed), "variants": ev.draws.n_variants,
                    "models": ev.n_models, "flagged_draws": int(bad.sum()), "flagged_reasons": reasons,
                    "method": describe_method(ev.spec)},
    }


def describe_method(spec: ScatterSpec) -> str:
    rows = [i.quantity.name for i in spec.row_items]
    var = [i.quantity.name for i in spec.variant_items]
    parts = []
    if rows:
        parts.append(f"{'/'.join(rows)}: one kernel row per draw")
    if var:
        parts.append(f"{'/'.join(var)}: V variants (Latin-hypercube levels; draw i uses variant i mod V), "
                     "a contact model per geometry variant, a kernel call per variant")
    return "; ".join(parts)
