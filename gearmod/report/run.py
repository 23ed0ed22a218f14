"""Reading and checking a run folder for ``gearmod report``.

A run folder holds ``record.json``, the JSON document of the command that made it:

- ``optimize --out DIR`` writes it itself (with ``history.csv``, ``designs.csv``,
  ``best_design.toml``, ``spec.json``, ``checkpoint.pkl``), for every algorithm and objective,
  the dynamic objective included;
- ``map``, ``dynamics`` and ``analyze`` write it with ``--out DIR`` (``DIR/<command>.json``), or
  print it with ``--json``, saved as ``record.json`` (:func:`gearmod.report.save_run_json`, or
  ``gearmod map ... --json > DIR/record.json``)
  the folder is a run folder too. An ``analyze`` folder may also hold the DESIGN file it
  analysed as ``design.toml`` (its relief chart is then drawn).

The kind of a record is its ``"command"`` key when present (written by ``save_run_json``),
else recognised by its keys. Every problem is a :class:`~gearmod.errors.GearmodInputError`
naming ``RUN_DIR`` (the folder) or ``record.json:<key path>`` (the damaged entry). The files read
(the record, ``spec.json``, ``design.toml``) must be regular files (a FIFO or a link to a device is
refused naming ``RUN_DIR``, never opened) within :mod:`gearmod.limits`'s bounds (``MAX_RUN_FILE_BYTES``,
``MAX_RUN_SPEC_BYTES``; a DESIGN file's ``gearmod.paths.MAX_INPUT_BYTES``).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from ..errors import GearmodInputError
from ..limits import MAX_RUN_FILE_BYTES, MAX_RUN_SPEC_BYTES
from ..paths import check_utf8_path, read_input_bytes, read_input_text

RECORD = "record.json"
KINDS = ("optimize", "map", "dynamics", "analyze")
#: keys that identify each kind of record (all must be present)
SIGNATURES = {
    "optimize": ("algorithm", "objective", "n_evals", "baseline"),
    "map": ("x", "y", "x_values", "y_values", "values_um"),
    "dynamics": ("points", "zeta"),
    "analyze": ("positions", "roll_angles_deg", "ppte_um"),
}


@dataclass
class RunFolder:
    """A checked run folder: its kind, record and the files beside it."""

    path: Path
    kind: str
    record: dict
    files: dict = field(default_factory=dict)  # name -> size [bytes]
    record_sha256: str = ""
    record_mtime_utc: str = ""
    spec: dict | None = None  # optimize: spec.json when present
    design_toml: str | None = None  # analyze: design.toml when present

    def provenance(self) -> dict:
        return {
            "run folder": str(self.path.resolve()),
            "record": f"{RECORD} (sha256 {self.record_sha256[:16]}…, modified {self.record_mtime_utc})",
            "files": ", ".join(f"{n} ({s} B)" for n, s in sorted(self.files.items())),
        }


def _bad(where: str, reason: str) -> GearmodInputError:
    return GearmodInputError(f"{RECORD}:{where}" if where else RECORD, reason)


def _is_num(v) -> bool:
    """A finite number; an integer too large for a float (JSON allows ``1`` and 400 zeros) is not."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def need(doc: dict, key: str, where: str, kinds, *, optional: bool = False, nullable: bool = False):
    """``doc[key]`` checked against ``kinds`` ("num", "int", "str", "dict", "list", "bool")."""
    path = f"{where}.{key}" if where else key
    if key not in doc:
        if optional:
            return None
        raise _bad(path, "missing")
    v = doc[key]
    if v is None and (nullable or optional):
        return None
    kinds = (kinds,) if isinstance(kinds, str) else kinds
    ok = {
        "num": _is_num,
        "int": lambda x: isinstance(x, int) and not isinstance(x, bool),
        "str": lambda x: isinstance(x, str),
        "dict": lambda x: isinstance(x, dict),
        "list": lambda x: isinstance(x, list),
        "bool": lambda x: isinstance(x, bool),
    }
    if not any(ok[k](v) for k in kinds):
        want = " or ".join({"num": "a finite number", "int": "an integer", "str": "a string", "dict": "an object",
                            "list": "a list", "bool": "true/false"}[k] for k in kinds)
        raise _bad(path, f"must be {want}{' or null' if nullable else ''}, got {_short(v)}")
    return v


def num_list(doc: dict, key: str, where: str, *, nullable_items: bool = True, optional: bool = False):
    v = need(doc, key, where, "list", optional=optional)
    if v is None:
        return None
    for i, x in enumerate(v):
        if not (_is_num(x) or (nullable_items and x is None)):
            raise _bad(f"{where}.{key}[{i}]" if where else f"{key}[{i}]", f"must be a number, got {_short(x)}")
    return v


def _short(v) -> str:
    if isinstance(v, int) and not isinstance(v, bool) and not _is_num(v):
        return f"an integer too large for a float (about {int(abs(v).bit_length() * math.log10(2)) + 1} digits)"
    s = repr(v)
    return s if len(s) <= 40 else s[:37] + "..."


def detect_kind(doc, name: str = RECORD) -> str:
    """The kind of a record (see the module docstring) or a GearmodInputError for a foreign file
    (``name``: the file read, for the message)."""
    if not isinstance(doc, dict):
        raise _bad("", f"must be a JSON object (a gearmod run record), got a {type(doc).__name__}")
    cmd = doc.get("command")
    if cmd is not None:
        if cmd not in KINDS:
            raise _bad("command", f"must be one of {', '.join(KINDS)}, got {_short(cmd)}")
        return cmd
    for kind, keys in SIGNATURES.items():
        if all(k in doc for k in keys):
            return kind
    raise GearmodInputError("RUN_DIR", f"{name} is not a gearmod run record (none of the keys of an optimize, "
                                       "map, dynamics or analyze record)")


# --------------------------------------------------------------------------- per-kind checks
def _check_entry(e, where: str, names: tuple | None) -> None:
    if not isinstance(e, dict):
        raise _bad(where, f"must be an object (a design entry), got {_short(e)}")
    params = need(e, "params", where, "dict")
    for k, v in params.items():
        if not _is_num(v):
            raise _bad(f"{where}.params.{k}", f"must be a number, got {_short(v)}")
    if names is not None and tuple(params) != tuple(names):
        raise _bad(f"{where}.params", f"keys {', '.join(params)} differ from the run's design variables "
                                      f"({', '.join(names)})")
    for k in ("ppte_um", "harmonic_objective_um", "k_harmonic_objective_N_per_um", "max_pressure_MPa",
              "extended_load_fraction", "dynamic_peak"):
        need(e, k, where, "num", optional=True, nullable=True)
    need(e, "status", where, "int", optional=True)


def _check_settings(st: dict) -> None:
    """The ``settings`` of an optimize record (docs/contract.md#optimize-json-keys): every key the report
    reads, of its type; the loads finite gear loads (inf, 0 or a negative load gave an empty report)."""
    from ..limits import MAX_TORQUES
    from ..spec_types import MAX_TORQUE_NM, MIN_TORQUE_NM, RELIEF_TYPES

    w = "settings"
    for k in ("objective", "robust", "evaluation", "stiffness", "face_coupling", "algorithm_class"):
        need(st, k, w, "str", optional=True)
    need(st, "variables", w, ("str", "int"), optional=True)
    relief = need(st, "relief", w, "str", optional=True)
    if relief is not None and relief not in RELIEF_TYPES:
        raise _bad(f"{w}.relief", f"must be one of {', '.join(RELIEF_TYPES)} or null, got {_short(relief)}")
    for k in ("samples_per_cycle", "slices", "pop", "generations", "evals"):
        need(st, k, w, "int", optional=True)
    for k in ("max_pressure_MPa", "misalignment_um"):
        need(st, k, w, "num", optional=True)
    torques = num_list(st, "torques_Nm", w, nullable_items=False, optional=True)
    if torques is not None:
        if not 1 <= len(torques) <= MAX_TORQUES:
            raise _bad(f"{w}.torques_Nm", f"must hold 1 to {MAX_TORQUES} loads, got {len(torques)}")
        for i, t in enumerate(torques):
            if not MIN_TORQUE_NM <= t <= MAX_TORQUE_NM:
                raise _bad(f"{w}.torques_Nm[{i}]", f"{t:g} N m is not a gear load (allowed {MIN_TORQUE_NM:g} .. "
                                                   f"{MAX_TORQUE_NM:g} N m)")
    units = need(st, "objective_units", w, "list", optional=True)
    for i, x in enumerate(units or ()):
        if not isinstance(x, str):
            raise _bad(f"{w}.objective_units[{i}]", f"must be a string, got {_short(x)}")
    bounds = need(st, "bounds", w, "list", optional=True)
    for i, b in enumerate(bounds or ()):
        where = f"{w}.bounds[{i}]"
        if not isinstance(b, dict):
            raise _bad(where, f"must be an object (name, unit, lower, upper), got {_short(b)}")
        need(b, "name", where, "str")
        need(b, "unit", where, "str", optional=True)
        need(b, "lower", where, "num", nullable=True)
        need(b, "upper", where, "num", nullable=True)


def check_optimize(doc: dict) -> None:
    for k in ("case", "algorithm", "objective"):
        need(doc, k, "", "str")
    need(doc, "n_evals", "", "int")
    need(doc, "seed", "", "int", optional=True)
    st = need(doc, "settings", "", "dict", optional=True)
    if st is not None:
        _check_settings(st)
    need(doc, "versions", "", "dict", optional=True)
    _check_entry(doc["baseline"], "baseline", None)
    names = tuple(doc["baseline"]["params"])
    best = need(doc, "best", "", "dict", nullable=True)
    if best is not None:
        _check_entry(best, "best", names)
    front = need(doc, "front", "", "list", optional=True, nullable=True)
    if front is not None:
        for i, e in enumerate(front):
            _check_entry(e, f"front[{i}]", names)
    h = need(doc, "history", "", ("dict", "list"))
    if isinstance(h, list):  # the dynamic objective: [{"n_evals", "best"}, ...]
        for i, p in enumerate(h):
            if not isinstance(p, dict):
                raise _bad(f"history[{i}]", f"must be an object, got {_short(p)}")
            if not _is_num(need(p, "n_evals", f"history[{i}]", "int")):  # plotted: within the float range
                raise _bad(f"history[{i}].n_evals", f"must be a finite number, got {_short(p['n_evals'])}")
            need(p, "best", f"history[{i}]", "num", nullable=True)
    else:
        n = num_list(h, "n_evals", "history", nullable_items=False)
        key = "hypervolume" if "hypervolume" in h else "best"
        v = num_list(h, key, "history")
        if len(v) != len(n):
            raise _bad(f"history.{key}", f"has {len(v)} values for {len(n)} evaluation counts")
    if doc["objective"] == "both" and front is None:
        raise _bad("front", "missing: a two-objective record holds its Pareto front")


def check_map(doc: dict) -> None:
    need(doc, "case", "", "str")
    for k in ("x", "y", "objective"):
        need(doc, k, "", "str")
    need(doc, "value_key", "", "str", optional=True)
    need(doc, "harris", "", "bool", optional=True)
    need(doc, "x_unit", "", "str", optional=True)
    xv = num_list(doc, "x_values", "", nullable_items=False)
    yv = num_list(doc, "y_values", "", nullable_items=False)
    for key, v in (("x_values", xv), ("y_values", yv)):
        if len(v) < 2 or any(b <= a for a, b in zip(v, v[1:], strict=False)) or not math.isfinite(v[-1] - v[0]):
            raise _bad(key, "must be at least 2 increasing numbers of finite span (the map's grid)")
    vals = need(doc, "values_um", "", "list")
    if len(vals) != len(yv):
        raise _bad("values_um", f"has {len(vals)} rows for {len(yv)} y values")
    for i, row in enumerate(vals):
        if not isinstance(row, list) or len(row) != len(xv):
            raise _bad(f"values_um[{i}]", f"must be a list of {len(xv)} numbers or nulls")
        for j, v in enumerate(row):
            if not (v is None or _is_num(v)):
                raise _bad(f"values_um[{i}][{j}]", f"must be a number or null, got {_short(v)}")
    best = need(doc, "best", "", "dict", optional=True, nullable=True)
    if best is not None:
        for k in ("x", "y", "value_um"):
            need(best, k, "best", "num")
        p = need(best, "params", "best", "dict", optional=True)
        for k, v in (p or {}).items():
            if not _is_num(v):
                raise _bad(f"best.params.{k}", f"must be a number, got {_short(v)}")


def check_dynamics(doc: dict) -> None:
    need(doc, "case", "", "str")
    need(doc, "zeta", "", "num")
    pts = need(doc, "points", "", "list")
    for i, p in enumerate(pts):
        w = f"points[{i}]"
        if not isinstance(p, dict):
            raise _bad(w, f"must be an object, got {_short(p)}")
        need(p, "design", w, "str")
        need(p, "direction", w, "str")
        need(p, "Omega", w, "num")
        for k in ("rpm", "semi_amplitude", "dynamic_factor", "contact_loss_fraction"):
            need(p, k, w, "num", optional=True, nullable=True)


def check_analyze(doc: dict) -> None:
    for k in ("case", "design"):
        need(doc, k, "", "str")
    for k in ("ppte_um", "torque_Nm", "normal_load_N"):
        need(doc, k, "", "num")
    need(doc, "roll_angles_deg", "", "dict")
    pos = need(doc, "positions", "", "list")
    if len(pos) < 2:
        raise _bad("positions", f"needs at least 2 mesh positions, got {len(pos)}")
    for i, q in enumerate(pos):
        w = f"positions[{i}]"
        if not isinstance(q, dict):
            raise _bad(w, f"must be an object, got {_short(q)}")
        for k in ("position_mm", "ste_um", "k_N_per_m"):
            need(q, k, w, "num")
        prs = need(q, "pairs", w, "list")
        for j, pr in enumerate(prs):
            if not isinstance(pr, dict):
                raise _bad(f"{w}.pairs[{j}]", f"must be an object, got {_short(pr)}")
            need(pr, "slot", f"{w}.pairs[{j}]", "int")
            need(pr, "share", f"{w}.pairs[{j}]", "num")


CHECKS = {"optimize": check_optimize, "map": check_map, "dynamics": check_dynamics, "analyze": check_analyze}


# --------------------------------------------------------------------------- loading
def load_run(run_dir) -> RunFolder:
    """Check and read a run folder (module docstring); GearmodInputError on any problem."""
    if run_dir is None or str(run_dir) == "":
        raise GearmodInputError("RUN_DIR", "missing: give the folder of a gearmod run")
    p = Path(run_dir)
    if not p.exists():
        raise GearmodInputError("RUN_DIR", f"{p} does not exist")
    if not p.is_dir():
        raise GearmodInputError("RUN_DIR", f"{p} is not a folder (give the folder that holds {RECORD})")
    rp = p / RECORD
    if rp.exists() and not rp.is_file():
        raise GearmodInputError("RUN_DIR", f"{rp} is not a regular file (a FIFO, device or folder is not read)")
    if not rp.is_file():  # `gearmod analyze|map|dynamics --out DIR` write DIR/<command>.json
        written = [p / f"{k}.json" for k in KINDS if k != "optimize" and (p / f"{k}.json").is_file()]
        if len(written) == 1:
            rp = written[0]
        elif len(written) > 1:
            raise GearmodInputError("RUN_DIR", f"{p} holds the output of several commands "
                                               f"({', '.join(w.name for w in written)}): give one folder per run")
        else:
            raise GearmodInputError("RUN_DIR", f"{p} is not a gearmod run folder (no {RECORD} and no "
                                               "analyze.json, map.json or dynamics.json; see docs/guide/report.md)")
    raw = read_input_bytes(rp, "RUN_DIR", max_bytes=MAX_RUN_FILE_BYTES)  # replaced by a FIFO since: refused
    try:
        try:
            doc = json.loads(raw.decode("utf-8"), parse_constant=_no_constant)
        except RecursionError:
            raise _bad("", f"damaged ({rp}: JSON nested too deeply)") from None
        except (UnicodeDecodeError, ValueError) as e:
            msg = " ".join(str(e).split())
            raise _bad("", f"damaged ({rp}: not valid JSON: {msg})") from None
        kind = detect_kind(doc, rp.name)
        try:
            CHECKS[kind](doc)
        except RecursionError:  # pragma: no cover - absurdly nested JSON
            raise _bad("", "damaged (nested too deeply)") from None
    except GearmodInputError as e:  # the checks name record.json: name the file read (analyze.json, ...)
        if rp.name == RECORD or not e.field.startswith(RECORD):
            raise
        raise GearmodInputError(rp.name + e.field[len(RECORD):], e.reason) from None
    files = {}
    for f in sorted(p.iterdir()):
        if f.is_file() and not f.name.startswith("."):
            try:
                files[f.name] = f.stat().st_size
            except OSError:
                pass
    st = rp.stat()
    run = RunFolder(
        path=p, kind=kind, record=doc, files=files, record_sha256=hashlib.sha256(raw).hexdigest(),
        record_mtime_utc=datetime.fromtimestamp(st.st_mtime, UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
    )
    sp = p / "spec.json"
    if kind == "optimize" and (sp.exists() or sp.is_symlink()):
        raw_spec = read_input_bytes(sp, "RUN_DIR", max_bytes=MAX_RUN_SPEC_BYTES)  # a FIFO or device: refused
        try:
            spec = json.loads(raw_spec.decode("utf-8"))
        except RecursionError:
            raise GearmodInputError("spec.json", f"damaged ({sp}: JSON nested too deeply)") from None
        except (UnicodeDecodeError, ValueError) as e:
            raise GearmodInputError("spec.json", f"damaged ({sp}: {' '.join(str(e).split())})") from None
        if not isinstance(spec, dict):
            raise GearmodInputError("spec.json", f"must be a JSON object, got a {type(spec).__name__}")
        run.spec = spec
    dp = p / "design.toml"
    if kind == "analyze" and (dp.exists() or dp.is_symlink()):
        run.design_toml = read_input_text(dp, "RUN_DIR")  # a DESIGN file's limits; a FIFO or device: refused
    return run


def _no_constant(name):
    raise ValueError(f"{name} is not valid strict JSON")


def save_run_json(doc: dict, folder, *, command: str | None = None) -> Path:
    """Save a command's ``--json`` document as ``folder/record.json`` (a run folder for the report).

    ``command`` ("map", "dynamics", "analyze", "optimize") is stored as the record's
    ``"command"`` key unless the document has one; strict JSON, written atomically
    (:func:`gearmod.io.write_json`). Returns the path of ``record.json``.
    """
    from ..io import write_json

    if not isinstance(doc, dict):
        raise GearmodInputError("doc", f"must be a JSON object (dict), got {type(doc).__name__}")
    if command is not None:
        if command not in KINDS:
            raise GearmodInputError("command", f"must be one of {', '.join(KINDS)}, got {command!r}")
        doc = {**doc, "command": doc.get("command", command)}
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise GearmodInputError("--out", f"{folder} exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return write_json(folder / RECORD, doc)
    except OSError as e:
        raise GearmodInputError("--out", f"cannot write {folder / RECORD}: {e.strerror or e}") from None


def check_out_path(out, run_dir: Path) -> Path:
    """The report's file name (default RUN_DIR/report.html), checked before any work is done.

    ``--out`` is a file, as ``--plot`` (:func:`gearmod.paths.check_plot_path`): an existing regular file is
    replaced (as ``RUN_DIR/report.html`` is); a folder at the path, a name without ``.html``, a path that is not
    valid UTF-8 (:func:`gearmod.paths.check_utf8_path`) or a missing folder is bad input (GearmodInputError,
    exit 2); a device, FIFO or socket at the path (it is never
    replaced) or a folder or file that cannot be written is an output error (GearmodExit, exit 3).
    """
    from ..exit_status import OS, GearmodExit

    if "\x00" in str(out if out is not None else run_dir):
        raise GearmodInputError("--out", "the path contains a NUL character")
    p = Path(out) if out is not None else Path(run_dir) / "report.html"
    check_utf8_path(p, "--out" if out is not None else "RUN_DIR")  # the JSON names the report
    if p.is_dir():
        raise GearmodInputError("--out", f"{p} is a folder: give a file name ending in .html")
    if p.suffix.lower() not in (".html", ".htm"):
        raise GearmodInputError("--out", f"{p}: use a file name ending in .html")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise GearmodInputError("--out", f"folder {parent} does not exist")
    if p.exists() and not p.is_file():  # follows links: a link to /dev/null is a device
        raise GearmodExit(OS, f"--out: {p} exists and is not a regular file (a device, FIFO or socket is not "
                              "replaced)")
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise GearmodExit(OS, f"--out: {p} is not writable")
    return p
