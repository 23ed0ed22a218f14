"""The two error types of gearmod.

Every bad input raises :class:`GearmodInputError` naming the offending field; the CLI
turns it into one line ``gearmod: error: <field>: <reason>`` and exit status 2.
"""

from __future__ import annotations


class GearmodInputError(ValueError):
    """Bad input: names the field and the reason.

    Parameters
    ----------
    field : str
        Dotted name of the offending input (``"pinion.teeth"``, ``"--torque"``).
    reason : str
        Why it is refused, in words a user can act on.
    """

    def __init__(self, field: str, reason: str):
        self.field = field
        self.reason = reason
        super().__init__(f"{field}: {reason}")

    def __reduce__(self):
        # picklable with its two arguments: an error raised in a Dask or process-pool worker reaches
        # the client as itself (one line), not as an unpickling failure with worker traceback text
        return (type(self), (self.field, self.reason))


class GearmodSolverError(RuntimeError):
    """A numerical solver failed on input that passed validation."""
