"""Atomic file writes and strict JSON: the one implementation used by the CLI, the runner, dynamics and studies.

- :func:`atomic_write_bytes` / :func:`atomic_write_text`: a temporary file in the target's
  folder, flushed and fsynced, then ``os.replace`` — a reader never sees a half-written file,
  and a writer killed midway leaves only a ``.<name>.<random>.tmp`` file behind. The file gets
  the mode ``0o666 & ~umask`` that ``open()`` would give it (not mkstemp's private 0600).
- :func:`to_json` converts NumPy scalars and arrays, paths, tuples and non-string keys to
  plain JSON values; non-finite floats become ``null`` (``nonfinite="null"``, run records and
  CLI output, where a missing value is documented as null) or raise (``nonfinite="error"``,
  studies, where a NaN is a bug). :func:`dumps` always writes strict JSON (``allow_nan=False``).

NumPy is never imported here (the CLI's start-up path imports this module): NumPy values are
recognised by their ``tolist``/``item`` methods.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import threading
from pathlib import Path, PurePath

__all__ = ["atomic_write_bytes", "atomic_write_text", "to_json", "dumps", "write_json"]


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same directory + os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        if hasattr(os, "fchmod"):  # mkstemp creates 0600; a run file gets the mode open() would give it
            os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(e, OSError) and e.filename is None:  # a write to the descriptor (full disk): name the file
            raise OSError(e.errno, e.strerror or str(e), str(path)) from e
        raise
    return path


def _umask() -> int:
    """The process umask. Read from /proc (Linux) without changing it; elsewhere set-and-restore
    ``os.umask`` under a lock (the only portable way to read it)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _UMASK_LOCK:
        old = os.umask(0o022)
        os.umask(old)
    return old


_UMASK_LOCK = threading.Lock()


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """:func:`atomic_write_bytes` of ``text`` encoded as UTF-8."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def to_json(x, *, nonfinite: str = "null"):
    """``x`` as plain JSON values (dict keys as strings; see the module docstring for ``nonfinite``)."""
    if nonfinite not in ("null", "error"):
        raise ValueError(f"nonfinite must be 'null' or 'error', got {nonfinite!r}")
    return _conv(x, nonfinite)


def _conv(x, nf):
    if isinstance(x, dict):
        return {str(k): _conv(v, nf) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_conv(v, nf) for v in x]
    if isinstance(x, (str, bool)) or x is None:
        return x
    if isinstance(x, PurePath):
        return str(x)
    if type(x).__module__ == "numpy":  # ndarray -> lists; numpy scalars -> Python scalars
        x = x.tolist() if hasattr(x, "shape") and getattr(x, "ndim", 0) > 0 else x.item()
        return _conv(x, nf)
    if isinstance(x, int):
        return int(x)
    if isinstance(x, float):
        if math.isfinite(x):
            return float(x)
        if nf == "error":
            raise ValueError(f"non-finite number in a JSON document: {x}")
        return None
    return x


def dumps(doc, *, nonfinite: str = "null", indent: int | None = 1) -> str:
    """Strict JSON text of ``doc`` (no NaN/Infinity tokens), with a trailing newline."""
    return json.dumps(to_json(doc, nonfinite=nonfinite), indent=indent, allow_nan=False) + "\n"


def write_json(path: str | os.PathLike, doc, *, nonfinite: str = "null") -> Path:
    """:func:`dumps` ``doc`` to ``path`` atomically."""
    return atomic_write_text(path, dumps(doc, nonfinite=nonfinite))
