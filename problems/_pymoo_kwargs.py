"""Keyword checks for gearmod's pymoo algorithms (MethodGA, HeuristicSweep).

pymoo's ``Algorithm.__init__`` takes ``**kwargs`` and ignores a keyword it does not know, so a typo
(``MethodGA(n_bit=8)``) would run silently with the defaults. gearmod's algorithms accept pymoo's own
``Algorithm`` options (read from its signature, so they follow the installed pymoo) plus the ones a
class names, and refuse anything else the way Python refuses an unknown keyword.
"""

from __future__ import annotations

import inspect
from functools import cache


@cache
def _algorithm_options() -> frozenset[str]:
    from pymoo.core.algorithm import Algorithm

    return frozenset(p.name for p in inspect.signature(Algorithm.__init__).parameters.values()
                     if p.kind is p.KEYWORD_ONLY or p.kind is p.POSITIONAL_OR_KEYWORD) - {"self"}


def check_keywords(owner: str, kwargs: dict, extra: tuple[str, ...] = ()) -> None:
    """TypeError naming the first keyword of ``kwargs`` that neither pymoo's Algorithm nor ``extra`` takes."""
    allowed = _algorithm_options() | set(extra)
    unknown = sorted(set(kwargs) - allowed)
    if unknown:
        raise TypeError(f"{owner}() got an unexpected keyword argument {unknown[0]!r} (it takes its own options "
                        f"and pymoo's Algorithm options: {', '.join(sorted(allowed))})")
