"""Connecting to a user's Dask scheduler (``--dask ADDRESS``), with the failures named by the flag.

``dask.distributed.Client(address)`` raises whatever its transport meets: a ValueError for an address
it cannot parse, an OSError or TimeoutError when nothing answers within its connect timeout
(``distributed.comm.timeouts.connect``, 30 s by default; dask's configuration is respected), and, when
something that is not a Dask scheduler answers, anything its deserialiser raises (measured: a numpy
MemoryError for a 3 EiB frame). :func:`connect` turns a bad address into a GearmodInputError and every
other failure to connect into a ConnectionError naming ``--dask`` (the CLI's one line, exit status 3).
"""

from __future__ import annotations

import errno

from ..errors import GearmodInputError


def connect(address: str):
    """A ``dask.distributed.Client`` connected to the scheduler at ``address``."""
    from dask.distributed import Client

    try:
        return Client(address)
    except ValueError as e:
        raise GearmodInputError("--dask", f"{address!r} is not a scheduler address ({e}); give e.g. "
                                          "tcp://HOST:8786, or --dask alone for a local cluster") from None
    except Exception as e:  # noqa: BLE001 - any failure to connect (see the module docstring)
        reason = " ".join(str(e).split())[:200]
        raise ConnectionError(errno.ECONNREFUSED, f"cannot connect to a Dask scheduler at {address} "
                                                  f"({type(e).__name__}: {reason})", "--dask") from None
