"""Every validation error of a spec at once: :class:`SpecErrors` and :class:`ErrorCollector`.

spec.py's parsers check independent parts of a case or DESIGN file (each gear, the pair table, each
relief) inside ``with collector:`` blocks; the collector records each refusal and raises them all
together at the end, so a user who edits teeth or module sees every stale relief in one run. The
CLI prints one line ``gearmod: error: <field>: <reason>`` per error (exit status 2).
"""

from __future__ import annotations

from .errors import GearmodInputError

__all__ = ["ErrorCollector", "SpecErrors"]


class SpecErrors(GearmodInputError):
    """Several input errors of one spec or DESIGN file, reported together (``errors``: the list).

    ``field``/``reason`` are those of the first error; the CLI prints one line per error.
    """

    def __init__(self, errors):
        self.errors = list(errors)
        super().__init__(self.errors[0].field, self.errors[0].reason)
        self.args = ("\n".join(str(e) for e in self.errors),)

    def __str__(self) -> str:
        return "\n".join(str(e) for e in self.errors)

    def __reduce__(self):
        return (type(self), (self.errors,))


class ErrorCollector:
    """Collects the errors of several independent checks: ``with c: check()`` records a
    GearmodInputError (or every error of a SpecErrors) instead of raising; :meth:`check` raises
    them all at the end (one error as itself, several as :class:`SpecErrors`)."""

    def __init__(self):
        self.errors: list[GearmodInputError] = []

    def __enter__(self):
        return self

    def __exit__(self, et, ev, tb):
        if isinstance(ev, GearmodInputError):
            self.errors.extend(getattr(ev, "errors", None) or [ev])
            return True
        return False

    def check(self) -> None:
        if len(self.errors) == 1:
            raise self.errors[0]
        if self.errors:
            raise SpecErrors(self.errors)
