"""Parsers of command-line option values shared by the ``gearmod`` subcommands.

Used by :mod:`gearmod.cli` (``analyze``), :mod:`gearmod.problems.cli` (``optimize``, ``map``) and
the dynamics CLI, so that no CLI module borrows another's helpers. Every bad value raises
:class:`~gearmod.errors.GearmodInputError` naming the option. No NumPy here (the CLI's start-up
path imports this module).
"""

from __future__ import annotations

import argparse
import math

from .errors import GearmodInputError

__all__ = ["torques_of", "parse_range"]


def torques_of(args) -> tuple | None:
    """Load list [N m] from ``--torques A,B,...`` (string or list) or ``--torque`` (None: nominal)."""
    raw = getattr(args, "torques", None)
    if raw is not None and raw != "":
        items = raw.split(",") if isinstance(raw, str) else list(raw)
        try:
            vals = tuple(float(v) for v in items if str(v).strip() != "")
        except ValueError:
            raise GearmodInputError(
                "--torques", f"must be numbers separated by commas, got {raw!r}"
            ) from None
        if not vals or any(not math.isfinite(v) or v <= 0 for v in vals):
            raise GearmodInputError("--torques", f"each torque must be > 0 [N m], got {raw!r}")
        return vals
    t = getattr(args, "torque", None)
    if t is not None:
        t = float(t)
        if not math.isfinite(t) or t <= 0:
            raise GearmodInputError("--torque", f"must be > 0 [N m], got {t}")
        return (t,)
    return None


def parse_range(text: str, option: str) -> tuple[float, float]:
    """'A:B' → (A, B) with 0 < A < B, both finite; else GearmodInputError(option, ...)."""
    parts = str(text).split(":")
    if len(parts) != 2:
        raise GearmodInputError(option, f"expected A:B, got {text!r}")
    try:
        a, b = float(parts[0]), float(parts[1])
    except ValueError as exc:
        raise GearmodInputError(option, f"expected two numbers A:B, got {text!r}") from exc
    if not (math.isfinite(a) and math.isfinite(b)) or a <= 0 or b <= a:
        raise GearmodInputError(option, f"needs finite 0 < A < B, got {text!r}")
    return a, b


class Parser(argparse.ArgumentParser):
    """argparse with the one-line error contract: a usage error is a GearmodInputError naming the command."""

    def error(self, message):  # noqa: D401 - argparse hook
        raise GearmodInputError(self.prog.split()[-1] if " " in self.prog else "arguments", message)
