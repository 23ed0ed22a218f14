"""Safe file handling of the CLI: bounded input files, safe output folders, run-folder locks (issue 12).

- :func:`read_input_text` reads a CASE or DESIGN file only if it is a regular file of at most
  :data:`MAX_INPUT_BYTES` (a FIFO would block forever, a character device fill memory): one
  :class:`~gearmod.errors.GearmodInputError` naming the flag otherwise. :func:`read_input_bytes` does the
  same for the files of a run folder (``--resume``, ``gearmod report``; bounded by
  :data:`gearmod.limits.MAX_RUN_FILE_BYTES`) and :func:`read_regular_bytes`, the check itself, for the
  checkpoint key.
- :func:`folder_component` turns a user-chosen name (a case's ``name``) into one safe path
  component for the default output folder ``gearmod-out/<...>``: no ``/``, ``..``, NUL, control
  characters, at most :data:`MAX_COMPONENT_BYTES` bytes; a changed name gets a short digest so that two
  different names never share a folder.
- :func:`prepare_out_dir` creates an output folder, refusing a path that is a file or a device with
  :class:`~gearmod.exit_status.GearmodExit` (status ``OS``) and one line naming the path.
- :class:`RunLock` holds an advisory ``fcntl.flock`` on ``<out>/.gearmod.lock`` for the life of a
  run: a second run on the same folder is refused (naming the pid and host of the holder); the
  kernel releases the lock when its holder dies (SIGKILL included), so a killed run leaves no stale lock.
  A lock file that is a symbolic link, a FIFO or anything but a regular file is refused, never followed
  (a copied folder's link would otherwise have the run truncate the file it points to).
- :func:`check_plot_path` validates a ``--plot`` path before any computation.
- :func:`check_utf8_path` refuses a path gearmod would name in its JSON results (``--out``, ``--plot``,
  ``--resume``, the report's file) when the path is not valid UTF-8.

Only the standard library is imported here (the CLI's start-up path).
"""

from __future__ import annotations

import hashlib
import os
import socket
import stat
from pathlib import Path

from .errors import GearmodInputError
from .exit_status import OS, GearmodExit

MAX_INPUT_BYTES = 1 << 20  # 1 MiB: the built-in cases are ~3 kB; a spec of a megabyte is not a gear pair
MAX_COMPONENT_BYTES = 100  # a folder name well under the 255-byte limit of common file systems
LOCK_FILE = ".gearmod.lock"
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


class RefusedFile(Exception):
    """A file :func:`read_regular_bytes` does not read (not a regular file, or above its size limit); the
    message names the path."""


def read_regular_bytes(path: str | os.PathLike, max_bytes: int) -> bytes:
    """The bytes of ``path`` if it is a regular file (a link to one is followed) of at most ``max_bytes``
    bytes, read without ever blocking: ``stat`` first, then ``open`` with ``O_NONBLOCK`` and ``fstat``
    (a FIFO would block forever, a character device fill memory; a file swapped in between is caught).

    Raises :class:`RefusedFile` for anything else, and ``OSError`` (``FileNotFoundError`` included) or
    ``ValueError`` (a NUL in the path) as the system gives them: callers turn both into their own line."""
    p = Path(path)
    st = os.stat(p)  # stat never blocks, unlike open() on a FIFO
    if not stat.S_ISREG(st.st_mode):
        raise RefusedFile(f"{p} is not a regular file (a FIFO, device or folder is not read)")
    if st.st_size > max_bytes:
        raise RefusedFile(f"{p} is {st.st_size} bytes; the limit is {max_bytes} bytes")
    fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):  # replaced between stat and open
            raise RefusedFile(f"{p} is not a regular file")
        data = f.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise RefusedFile(f"{p} is larger than the limit of {max_bytes} bytes")
    return data


def read_input_bytes(path: str | os.PathLike, flag: str, *, max_bytes: int = MAX_INPUT_BYTES) -> bytes:
    """:func:`read_regular_bytes`, every refusal or OS error as one ``GearmodInputError(flag, ...)`` naming
    the path (CASE and DESIGN files; the files of a run folder, gearmod.limits.MAX_RUN_FILE_BYTES)."""
    try:
        return read_regular_bytes(path, max_bytes)
    except RefusedFile as e:
        raise GearmodInputError(flag, str(e)) from None
    except (OSError, ValueError) as e:  # ValueError: a NUL in the path
        raise GearmodInputError(flag, f"cannot read {Path(path)}: {getattr(e, 'strerror', None) or e}") from None


def read_input_text(path: str | os.PathLike, flag: str, *, max_bytes: int = MAX_INPUT_BYTES) -> str:
    """UTF-8 text of a regular file of at most ``max_bytes`` bytes; ``GearmodInputError(flag, ...)`` else."""
    data = read_input_bytes(path, flag, max_bytes=max_bytes)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        p = Path(path)
        raise GearmodInputError(flag, f"cannot read {p}: not UTF-8 text ({e.reason} at byte {e.start})") from None


def folder_component(name: str) -> str:
    """One safe path component for ``name`` (see the module docstring); deterministic."""
    safe = "".join(c if (c.isascii() and (c.isalnum() or c in "-_.")) else "_" for c in str(name))
    safe = safe.lstrip(".") or "case"
    if safe != name or len(safe.encode()) > MAX_COMPONENT_BYTES:
        digest = hashlib.sha256(str(name).encode("utf-8", "surrogatepass")).hexdigest()[:8]
        safe = f"{safe[: MAX_COMPONENT_BYTES - 9]}-{digest}"
    return safe


def _os_exit(path, e: OSError, what: str) -> GearmodExit:
    return GearmodExit(OS, f"{what} {path}: {e.strerror or e}")


def prepare_out_dir(path: str | os.PathLike, flag: str = "--out") -> Path:
    """Create (if needed) and return the output folder; GearmodExit(OS) with one line on failure."""
    p = Path(path)
    try:
        if p.exists() and not p.is_dir():
            raise GearmodExit(OS, f"{flag}: {p} exists and is not a folder")
        if p.is_symlink() and not p.exists():  # mkdir would say "File exists" of a name that leads nowhere
            raise GearmodExit(OS, f"{flag}: {p} is a symbolic link that leads nowhere (a broken link or a link loop)")
        p.mkdir(parents=True, exist_ok=True)
    except GearmodExit:
        raise
    except ValueError as e:  # NUL in the path
        raise GearmodInputError(flag, f"{p!r}: {e}") from None
    except OSError as e:
        raise _os_exit(p, e, f"{flag}: cannot create") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise GearmodExit(OS, f"{flag}: {p} is not writable")
    return p


class RunLock:
    """Exclusive advisory lock of a run folder (module docstring); a context manager."""

    def __init__(self, out: str | os.PathLike, flag: str = "--out"):
        self.path = Path(out) / LOCK_FILE
        self.flag = flag
        self.fd = None

    def acquire(self) -> RunLock:
        import fcntl

        try:
            st = os.lstat(self.path)  # never follows a link, never blocks
        except FileNotFoundError:
            st = None
        except OSError as e:
            raise _os_exit(self.path, e, f"{self.flag}: cannot create the lock file") from None
        if st is not None and not stat.S_ISREG(st.st_mode):
            raise self._not_regular(st.st_mode)
        try:  # O_NOFOLLOW: a link put there between lstat and open is not followed (ELOOP)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0)
                         | getattr(os, "O_NONBLOCK", 0), 0o644)
        except OSError as e:
            if os.path.islink(self.path):
                raise self._not_regular(stat.S_IFLNK) from None
            raise _os_exit(self.path, e, f"{self.flag}: cannot create the lock file") from None
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):  # replaced between lstat and open
            os.close(fd)
            raise self._not_regular(mode)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            try:
                holder = os.read(fd, 200).decode("utf-8", "replace").strip() or "another process"
            finally:
                os.close(fd)
            raise GearmodInputError(self.flag, f"{self.path.parent} is in use by another gearmod run "
                                               f"({holder}); wait for it or choose another folder") from None
        try:
            os.ftruncate(fd, 0)
            os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        except OSError as e:  # a full disk: name the lock file (an OSError of a descriptor names no file)
            os.close(fd)
            raise _os_exit(self.path, e, f"{self.flag}: cannot write the lock file") from None
        self.fd = fd
        return self

    def _not_regular(self, mode: int) -> GearmodInputError:
        what = "a symbolic link" if stat.S_ISLNK(mode) else "not a regular file"
        return GearmodInputError(self.flag, f"{self.path} (the run folder's lock) is {what}; it is not opened: "
                                            "delete it and run again")

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor releases the flock
            self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
        return False


def check_utf8_path(path, flag: str) -> None:
    """Refuse ``path`` (GearmodInputError naming ``flag``) unless it is valid UTF-8 text.

    A file name whose bytes are not UTF-8 reaches Python as lone surrogates (``os.fsdecode(b"x\\xff")`` is
    ``"x\\udcff"``). The JSON results name the files gearmod writes, and JSON can hold such a name only as the
    escape ``"\\udcff"``: a lone surrogate, not Unicode text, which a reader refuses or reads as U+FFFD (not
    the file's name). The message shows the undecodable bytes as ``\\xff``."""
    text = str(path)
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        try:
            raw = text.encode("utf-8", "surrogateescape")  # the bytes os.fsencode gives on POSIX
        except UnicodeEncodeError:  # a surrogate no file name decodes to (built in Python)
            raw = text.encode("utf-8", "backslashreplace")
        shown = raw.decode("utf-8", "backslashreplace")
        raise GearmodInputError(flag, f"{shown} is not valid UTF-8; gearmod's JSON results name their files and "
                                      "must be able to write the path") from None


def check_plot_path(path, flag: str = "--plot") -> Path:
    """Refuse a ``--plot`` path before any computation: suffix, existing writable parent, not a folder."""
    p = Path(path)
    if "\x00" in str(path):
        raise GearmodInputError(flag, "the path contains a NUL character")
    if p.suffix.lower() not in PLOT_SUFFIXES:
        raise GearmodInputError(flag, f"{path}: use a .png, .pdf or .svg file name")
    parent = p.parent if str(p.parent) else Path(".")
    # a missing folder is created, as for --out (the README's main job plots into gearmod-out/ before
    # the run folder exists); the nearest existing ancestor must be a writable folder
    anc = parent
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise GearmodInputError(flag, f"{anc} is not a folder")
    if p.is_dir():
        raise GearmodInputError(flag, f"{p} is a folder")
    if not os.access(anc, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise GearmodExit(OS, f"{flag}: {p} is not writable")
    return p
