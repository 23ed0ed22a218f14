"""Run identity and authenticated checkpoints (issue 12; docs/contract.md#resuming-a-run).

Identity. Every run folder holds ``identity.json``: the gearmod version, the digest of the fast model's fitted
data (:func:`model_data_digest`: a refit changes results without a new version), the algorithm, the run's
settings (the :class:`~gearmod.problems.runspec.RunSpec` fields but the case, plus the dynamic
objective's options), the case name and the case digest (SHA-256 of the canonical case TOML,
:func:`gearmod.spec.case_to_toml`), and ``spec_hash``, the SHA-256 of all of them. The hash is also
written into every checkpoint. ``--resume`` rebuilds the identity from ``spec.json`` and the CASE given
and refuses, in one line naming what differs, a folder whose identity, spec or checkpoint disagree.

Authentication. A checkpoint is a pickle (the pymoo algorithm is a large object graph); unpickling
runs code, so a checkpoint is signed: ``MAGIC``, one JSON header line ``{"spec_hash", "hmac"}``, then
the pickle; the HMAC-SHA256 covers the spec hash and the pickle and is keyed with a per-user key kept
outside every run folder, ``$GEARMOD_CHECKPOINT_KEY`` (a file path) or
``$XDG_CONFIG_HOME/gearmod/checkpoint.key`` (``~/.config/gearmod/checkpoint.key``), 32 random bytes
created with mode 0600 on first use. The signature is verified BEFORE anything is unpickled; a
checkpoint made by another user or on another machine (another key) is refused unless
``--trust-checkpoint`` is given, which states that the folder's author is trusted to run code as you.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
from pathlib import Path

from ..errors import GearmodInputError
from ..exit_status import OS, GearmodExit

MAGIC = b"gearmod-checkpoint-v1\n"
IDENTITY_FILE = "identity.json"
TRUST_FLAG = "--trust-checkpoint"
MAX_HEADER_BYTES = 4096


# --------------------------------------------------------------------------- identity
def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def case_digest(pair) -> str:
    """SHA-256 of the canonical TOML of a case (:func:`gearmod.spec.case_digest`)."""
    from ..spec import case_digest as digest

    return digest(pair)


def gearmod_version() -> str:
    from .records import versions

    return versions()["gearmod"]


def case_keys(pair) -> dict:
    """The case's canonical TOML (:func:`gearmod.spec.case_to_toml`) as flat ``table.key -> value``: kept
    in the identity (outside ``spec_hash``) to name which key of the case differs on ``--resume``, e.g.
    ``pair.misalignment_um`` (``--misalignment-um``), ``pair.helix_angle_deg`` or a lead modification."""
    import tomllib

    from ..spec import case_to_toml, load_case

    flat = {}

    def walk(d, prefix):
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}.")
            else:
                flat[f"{prefix}{k}"] = v

    walk(tomllib.loads(case_to_toml(load_case(pair))), "")
    return flat


#: the fast model's fitted data (gearmod/compliance/data): a refit changes results under the same gearmod version
MODEL_DATA_FILES = ("calibration.json", "face_coupling.json")


def model_data_digest() -> str:
    """SHA-256 over the shipped fast-model data files (:data:`MODEL_DATA_FILES`, their names and bytes): the FE
    calibration and the face coupling's fits. A run resumed under other data would mix two models' evaluations."""
    from ..compliance.calibration_data import DATA_FILE

    h = hashlib.sha256()
    for name in MODEL_DATA_FILES:
        h.update(name.encode("utf-8") + b"\0" + (DATA_FILE.parent / name).read_bytes() + b"\0")
    return h.hexdigest()


def run_identity(spec, extra: dict | None = None, pair=None) -> dict:
    """The identity of a run (module docstring); ``extra``: objective-specific options (dynamic)."""
    settings = {k: v for k, v in spec.to_json().items() if k not in ("case", "label")}
    if extra:
        settings["options"] = extra
    ident = {
        "gearmod": gearmod_version(),
        "model_data": model_data_digest(),
        "algorithm": spec.algorithm,
        "settings": settings,
        "case": spec.case_name,
        "case_digest": case_digest(spec.case if pair is None else pair),
    }
    ident["spec_hash"] = _sha256(json.dumps(ident, sort_keys=True, separators=(",", ":")))
    ident["case_keys"] = case_keys(spec.case if pair is None else pair)  # names a difference; not hashed
    return ident


def _differences(stored: dict, current: dict, prefix: str = ""):
    for k in sorted(set(stored) | set(current)):
        if k in ("spec_hash", "case_keys"):
            continue
        a, b = stored.get(k), current.get(k)
        if isinstance(a, dict) and isinstance(b, dict):
            yield from _differences(a, b, f"{prefix}{k}.")
        elif a != b:
            yield f"{prefix}{k}", a, b


def check_identity(stored: dict, current: dict, where: Path) -> None:
    """Refuse (one line naming the first difference) a run whose identity differs from ``current``."""
    diffs = list(_differences(stored, current))
    if not diffs:
        return
    key, a, b = diffs[0]
    if key == "case_digest" and isinstance(stored.get("case_keys"), dict):
        keys = list(_differences(stored["case_keys"], current.get("case_keys") or {}))
        if keys:  # name the case's own key(s) that differ (an identity older than case_keys cannot)
            names = ", ".join(f"{k} (stored {x!r}, now {y!r})" for k, x, y in keys)
            hint = ""
            for k, x, _ in keys:  # --misalignment-um changes the case's pair.misalignment_um and is not stored
                if k == "pair.misalignment_um":
                    hint = (f"; the run's mesh misalignment was {x!r} um (its case's or --misalignment-um): give "
                            f"--misalignment-um {x!r} with --resume" if x is not None else
                            "; the run had no mesh misalignment: resume without --misalignment-um")
            raise GearmodInputError("--resume", f"{where} belongs to another run: the CASE given is not the "
                                                f"case of this run: {names}{hint}")
    what = {"case_digest": "the CASE given is not the case of this run (its content differs)",
            "gearmod": "the run was made by another gearmod version",
            "model_data": "model_data differs, the run was made with other fast-model data (a refit of "
                          "gearmod/compliance/data/calibration.json or face_coupling.json, or a run older than this "
                          "check); start a new run"}.get(key, f"{key} differs")
    more = f" (and {len(diffs) - 1} more)" if len(diffs) > 1 else ""
    raise GearmodInputError("--resume", f"{where} belongs to another run: {what}: stored {a!r}, "
                                        f"now {b!r}{more}")


def write_identity(out: Path, ident: dict) -> Path:
    from ..io import atomic_write_text

    return atomic_write_text(Path(out) / IDENTITY_FILE, json.dumps(ident, indent=2, sort_keys=True))


def read_identity(out: Path) -> dict | None:
    """The run's ``identity.json`` (None when there is none); ``GearmodInputError('--resume', ...)`` when it
    is not a regular file, too large (gearmod.limits.MAX_RUN_SPEC_BYTES), damaged or not an identity."""
    from ..limits import MAX_RUN_SPEC_BYTES
    from ..paths import read_input_bytes

    p = Path(out) / IDENTITY_FILE
    if not p.exists() and not p.is_symlink():
        return None
    raw = read_input_bytes(p, "--resume", max_bytes=MAX_RUN_SPEC_BYTES)  # a FIFO or device is refused
    try:
        d = json.loads(raw.decode("utf-8"))
    except RecursionError:
        raise GearmodInputError("--resume", f"{p} is damaged (JSON nested too deeply)") from None
    except (UnicodeDecodeError, ValueError) as e:
        raise GearmodInputError("--resume", f"{p} is damaged ({type(e).__name__}: {e})") from None
    if not isinstance(d, dict) or not isinstance(d.get("spec_hash"), str):
        raise GearmodInputError("--resume", f"{p} is not a gearmod run identity")
    return d


# --------------------------------------------------------------------------- the key
def key_path() -> Path:
    env = os.environ.get("GEARMOD_CHECKPOINT_KEY")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CONFIG_HOME") or os.path.join(os.path.expanduser("~"), ".config")
    return Path(base) / "gearmod" / "checkpoint.key"


def user_key() -> bytes:
    """The per-user checkpoint key (created 0600 on first use); GearmodExit(OS) if it cannot be, or if the
    path is not a regular file of at most gearmod.limits.MAX_KEY_BYTES bytes (a FIFO or /dev/zero is never
    read: it would block or fill memory)."""
    from ..limits import MAX_KEY_BYTES
    from ..paths import RefusedFile, read_regular_bytes

    p = key_path()
    try:
        try:
            data = read_regular_bytes(p, MAX_KEY_BYTES)
        except FileNotFoundError:
            p.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
            try:
                fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            except FileExistsError:  # another run created it meanwhile
                fd = None
            if fd is not None:
                with os.fdopen(fd, "wb") as f:
                    f.write(secrets.token_bytes(32))
                    f.flush()
                    os.fsync(f.fileno())
            data = read_regular_bytes(p, MAX_KEY_BYTES)
    except RefusedFile as e:
        raise GearmodExit(OS, f"checkpoint key {e}: the key must be a small regular file (GEARMOD_CHECKPOINT_KEY "
                              "or XDG_CONFIG_HOME chooses where it is)") from None
    except (OSError, ValueError) as e:  # ValueError: a NUL in GEARMOD_CHECKPOINT_KEY
        raise GearmodExit(OS, f"checkpoint key {p}: {getattr(e, 'strerror', None) or e} (set XDG_CONFIG_HOME or "
                              "GEARMOD_CHECKPOINT_KEY to a writable place outside the run folder)") from None
    if len(data) < 16:
        raise GearmodExit(OS, f"checkpoint key {p} is too short ({len(data)} bytes): delete it to make a new one")
    return data


def _mac(key: bytes, spec_hash: str, payload: bytes) -> str:
    return hmac.new(key, spec_hash.encode("ascii") + b"\n" + payload, hashlib.sha256).hexdigest()


# --------------------------------------------------------------------------- signed blobs
def sign(payload: bytes, spec_hash: str) -> bytes:
    """The checkpoint file's bytes: MAGIC, header line, payload."""
    header = json.dumps({"spec_hash": spec_hash, "hmac": _mac(user_key(), spec_hash, payload)})
    return MAGIC + header.encode("ascii") + b"\n" + payload


def verify(blob: bytes, path: Path, spec_hash: str, *, trust: bool = False) -> bytes:
    """The payload of a signed checkpoint, verified BEFORE it is unpickled (module docstring)."""
    if not blob.startswith(MAGIC):
        if trust:
            return blob  # a foreign or older unsigned pickle, explicitly trusted
        raise GearmodInputError("--resume", f"{path} is not a signed gearmod checkpoint; it is not unpickled "
                                            f"(unpickling runs code): pass {TRUST_FLAG} only if you trust its "
                                            "author, or delete it to restart the run from its seed")
    rest = blob[len(MAGIC):]
    nl = rest.find(b"\n", 0, MAX_HEADER_BYTES)
    try:
        if nl < 0:
            raise ValueError("no header line")
        header = json.loads(rest[:nl].decode("ascii"))
        stored_hash, mac = str(header["spec_hash"]), str(header["hmac"])
    except (ValueError, KeyError, TypeError, UnicodeDecodeError, RecursionError) as e:
        raise GearmodInputError("--resume", f"{path} is damaged (bad header: {e}); delete it to restart the "
                                            "run from its seed") from None
    payload = rest[nl + 1:]
    if stored_hash != spec_hash:
        raise GearmodInputError("--resume", f"{path} belongs to another run (spec hash {stored_hash[:12]}…, "
                                            f"this run's is {spec_hash[:12]}…): it is not resumed")
    if not hmac.compare_digest(mac, _mac(user_key(), stored_hash, payload)):
        if trust:
            return payload
        raise GearmodInputError("--resume", f"{path}: signature does not match your checkpoint key ({key_path()}): "
                                            "made by another user or machine, or altered; it is not unpickled. "
                                            f"Pass {TRUST_FLAG} only if you trust its author to run code as you")
    return payload


# --------------------------------------------------------------------------- flags on --resume
#: flags that may be given with ``--resume`` and differ from the run's (docs/contract.md#resuming-a-run):
#: they change how the run is shown or where it computes, never what it computes
RESUME_FREE_FLAGS = ("--plot", "--json", "--no-progress", "--dask", "--trust-checkpoint")

# dest -> (flag, default of the parser, spec field | ("options", key))
_RESUME_CHECKED = {
    "objective": ("--objective", "ppte", "objective"),
    "algorithm": ("--algorithm", "ga", "algorithm"),
    "encoding": ("--encoding", None, "resolved_encoding"),
    "variables": ("--variables", "8", "variables"),
    "relief": ("--relief", "linear", "relief"),
    "robust": ("--robust", None, "robust"),
    "samples": ("--samples", None, "samples"),
    "stiffness": ("--stiffness", "analytical", "stiffness"),
    "face_coupling": ("--face-coupling", "independent", "face_coupling"),
    "slices": ("--slices", None, "slices"),
    "max_pressure": ("--max-pressure", None, "max_pressure_MPa"),
    "seed": ("--seed", None, "seed"),
    "pop": ("--pop", None, "pop"),
    "generations": ("--generations", None, "generations"),
    "evals": ("--evals", None, "evals"),
    "dyn_rpm": ("--rpm", None, ("options", "rpm")),
    "dyn_omega": ("--omega", None, ("options", "omega")),
    "dyn_points": ("--points", None, ("options", "points")),
    "dyn_metric": ("--metric", None, ("options", "metric")),
    "dyn_harmonics": ("--harmonics", None, ("options", "harmonics")),
    "dyn_zeta": ("--zeta", None, ("options", "zeta")),
}


def check_resume_flags(args, spec, options: dict | None, out: Path) -> None:
    """Refuse a flag given with ``--resume`` that differs from the run's own (one line naming it)."""
    from ..cli_args import torques_of

    free = ", ".join(RESUME_FREE_FLAGS)

    def refuse(flag, stored, given):
        raise GearmodInputError(flag, f"differs from the run being resumed ({out} was made with {stored!r}, "
                                      f"given {given!r}); with --resume only {free} may change")

    written = getattr(args, "_given", frozenset())  # options on the command line (gearmod.cli.given_dests)
    for dest, (flag, default, field) in _RESUME_CHECKED.items():
        given = getattr(args, dest, default)
        if given is None or (given == default and dest not in written):
            continue
        if dest == "slices":  # auto was resolved when the run started: the run's own count; none given = 10
            stored = spec.slices if spec.slices is not None else 10
            if given != "auto" and int(given) != stored:
                refuse(flag, stored, given)
            continue
        if isinstance(field, tuple):
            stored = (options or {}).get(field[1])
        else:
            stored = getattr(spec, field)
        if isinstance(stored, float) or isinstance(given, float):
            same = stored is not None and float(stored) == float(given)
        else:
            same = str(stored) == str(given)
        if not same:
            refuse(flag, stored, given)
    given_t = torques_of(args)
    if given_t and tuple(float(t) for t in given_t) != tuple(float(t) for t in (spec.torques_Nm or ())):
        refuse("--torques" if getattr(args, "torques", None) else "--torque", spec.torques_Nm, tuple(given_t))
    for dest, flag in (("design", "--design"), ("unmodified", "--unmodified"), ("baseline", "--baseline")):
        if getattr(args, dest, None):
            raise GearmodInputError(flag, "the start design belongs to the run: not with --resume")
    o = getattr(args, "out", None)
    if o is not None and Path(o).resolve() != Path(out).resolve():
        raise GearmodInputError("--out", f"--resume continues in its own folder {out}, not {o}")
