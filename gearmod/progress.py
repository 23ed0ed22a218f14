"""Progress output of long runs on stderr: a tqdm bar on a terminal, plain lines otherwise.

A bar redraws itself with carriage returns and ANSI escape codes; in a log file or a pipe those
codes are noise. :func:`progress_bar` therefore returns a tqdm bar only when the stream is a
terminal (``isatty()``) and a :class:`PlainProgress` otherwise, which writes one plain line at
about every tenth of the work (and at the end). ``GEARMOD_PROGRESS=bar|plain|off`` overrides the
choice (``off``: nothing). The CLI's ``--no-progress`` turns progress off altogether.

Both objects offer the subset of tqdm's interface the runners use: ``update(n)``,
``set_postfix_str(s)``, ``close()``. No NumPy here.
"""

from __future__ import annotations

import os
import sys
import time

__all__ = ["PlainProgress", "progress_bar", "progress_mode"]


def progress_mode(stream=None) -> str:
    """'bar' (a terminal), 'plain' (a file or pipe) or 'off' (``GEARMOD_PROGRESS=off``)."""
    env = os.environ.get("GEARMOD_PROGRESS", "").strip().lower()
    if env in ("bar", "plain", "off"):
        return env
    stream = sys.stderr if stream is None else stream
    try:
        return "bar" if stream.isatty() else "plain"
    except (AttributeError, ValueError, OSError):  # closed or exotic stream
        return "plain"


class PlainProgress:
    """tqdm-like progress that writes plain lines ``desc: n/total unit [postfix]`` (no escape codes)."""

    def __init__(self, total=None, desc: str = "", unit: str = "it", file=None, initial: int = 0, **_ignored):
        self.total = total
        self.desc = desc
        self.unit = unit
        self.file = sys.stderr if file is None else file
        self.n = int(initial)
        self.postfix = ""
        self._t0 = time.monotonic()
        self._last_step = -1
        self._closed = False

    def _step(self) -> int:
        if not self.total:
            return self.n
        return int(10 * self.n / self.total)

    def _write(self):
        tot = f"/{self.total}" if self.total else ""
        post = f" {self.postfix}" if self.postfix else ""
        line = f"{self.desc}: {self.n}{tot} {self.unit} ({time.monotonic() - self._t0:.1f} s){post}\n"
        try:
            self.file.write(line)
            self.file.flush()
        except (OSError, ValueError):  # a closed stderr is no reason to fail the run
            pass

    def update(self, n: int = 1):
        self.n += int(n)
        step = self._step()
        if step != self._last_step:
            self._last_step = step
            self._write()

    def set_postfix_str(self, s: str = "", refresh: bool = True):
        self.postfix = str(s)

    def close(self):
        if not self._closed:
            self._closed = True
            if self.total is None or self.n != self.total or self._last_step != self._step():
                self._write()


class _Off:
    def update(self, n: int = 1):
        pass

    def set_postfix_str(self, s: str = "", refresh: bool = True):
        pass

    def close(self):
        pass


def progress_bar(total=None, desc: str = "", file=None, **kw):
    """A tqdm bar on a terminal, else :class:`PlainProgress` (see the module docstring)."""
    stream = sys.stderr if file is None else file
    mode = progress_mode(stream)
    if mode == "off":
        return _Off()
    if mode == "plain":
        return PlainProgress(total=total, desc=desc, file=stream, **kw)
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, file=stream, **kw)
