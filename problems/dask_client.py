"""Connecting to a user's Dask scheduler (``--dask ADDRESS``), with the failures named by the flag.

``dask.distributed.Client(address)`` raises whatever its transport meets: a ValueError for an address
it cannot parse, an OSError or TimeoutError when nothing answers within its connect timeout
(``distributed.comm.timeouts.connect``, 30 s by default; dask's configuration is respected), and, when
something that is not a Dask scheduler answers, anything its deserialiser raises (measured: a numpy
MemoryError for a 3 EiB frame); a service that accepts the connection and never answers (an HTTP server) would
hold ``Client`` for ever, so a ``tcp://`` address is first probed for the scheduler's handshake within the connect
timeout (:func:`probe_tcp`). :func:`connect` turns a bad address into a GearmodInputError and
every other failure to connect into a ConnectionError naming ``--dask`` (the CLI's one line, exit status 3).
"""

from __future__ import annotations

import errno

from ..errors import GearmodInputError


def _connect_timeout_s() -> float:
    import dask
    from dask.utils import parse_timedelta

    return float(parse_timedelta(dask.config.get("distributed.comm.timeouts.connect", "30s"), default="seconds"))


def probe_tcp(address: str, seconds: float) -> None:
    """For a ``tcp://`` address: a Dask scheduler writes its handshake as soon as it accepts a connection; a service
    that accepts and stays silent (an HTTP server) would hold ``Client(address)`` for ever (its timeout does not bound
    that wait). TimeoutError when the connection is accepted and nothing arrives within ``seconds``; any other
    failure (refused, unreachable, an address it cannot parse) is left to ``Client``, whose errors :func:`connect`
    names."""
    import socket

    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, loc = parse_address(address)
        if scheme != "tcp":
            return
        host, port = parse_host_port(loc)
        sock = socket.create_connection((host, port), timeout=seconds)
    except (ValueError, TypeError, OSError):
        return
    with sock:
        sock.settimeout(seconds)
        try:
            got = sock.recv(1)
        except TimeoutError:
            got = None
        except OSError:
            return
    if not got:
        raise TimeoutError(f"the service there accepted the connection but sent no Dask handshake within "
                           f"{seconds:g} s: not a Dask scheduler")


def connect(address: str):
    """A ``dask.distributed.Client`` connected to the scheduler at ``address`` (a silent service refused within
    dask's connect timeout: :func:`probe_tcp`)."""
    from dask.distributed import Client

    try:
        probe_tcp(address, _connect_timeout_s())
        return Client(address)
    except ValueError as e:
        raise GearmodInputError("--dask", f"{address!r} is not a scheduler address ({e}); give e.g. "
                                          "tcp://HOST:8786, or --dask alone for a local cluster") from None
    except Exception as e:  # noqa: BLE001 - any failure to connect (see the module docstring)
        reason = " ".join(str(e).split())[:200]
        raise ConnectionError(errno.ECONNREFUSED, f"cannot connect to a Dask scheduler at {address} "
                                                  f"({type(e).__name__}: {reason})", "--dask") from None


def _lost(address: str, e: BaseException) -> ConnectionError:
    reason = " ".join(str(e).split())[:200]
    return ConnectionError(errno.ECONNRESET, f"lost the Dask scheduler at {address} during the run "
                                             f"({type(e).__name__}: {reason}); the checkpoint of the last "
                                             "completed generation, if any, is kept: --resume continues it", "--dask")


def _is_lost(client, e: BaseException) -> bool:
    """Whether ``e`` from a Dask future means the scheduler (or the connection to it) is gone, not a design's own
    error: cancelled futures, a closed comm, an OS-level failure, or a client no longer running."""
    import concurrent.futures

    names = {c.__name__ for c in type(e).__mro__}
    return bool(isinstance(e, (concurrent.futures.CancelledError, OSError, TimeoutError))
                or names & {"FutureCancelledError", "CancelledError", "CommClosedError"}
                or getattr(client, "status", "running") != "running")


def _guarded_runner_class():
    from pymoo.parallelization.dask import DaskParallelization

    class GuardedDaskParallelization(DaskParallelization):
        """pymoo's DaskParallelization whose evaluation turns a lost scheduler into :func:`_lost`'s error
        (module-level class, pickled without its client as its base is)."""

        def __init__(self, client, address: str):
            super().__init__(client)
            self.address = address

        def __call__(self, f, X):
            try:
                return super().__call__(f, X)
            except Exception as e:  # noqa: BLE001 - classified by _is_lost
                if _is_lost(self.client, e):
                    raise _lost(self.address, e) from None
                raise

    GuardedDaskParallelization.__module__ = __name__
    GuardedDaskParallelization.__qualname__ = "GuardedDaskParallelization"
    return GuardedDaskParallelization


def __getattr__(name):  # the runner class, built on first use (pymoo is imported lazily)
    if name == "GuardedDaskParallelization":
        cls = _guarded_runner_class()
        globals()[name] = cls
        return cls
    raise AttributeError(name)


def guarded_runner(client, address: str):
    """(runner, submit): pymoo's ``DaskParallelization(client)`` and a ``submit(fn, *args) -> result getter``
    whose results turn a lost scheduler (cancelled futures, a closed comm, a client no longer running) into a
    ConnectionError naming ``--dask`` (the CLI's one line, exit status 3) instead of an internal error; an
    exception a design's evaluation raised passes unchanged."""
    runner = __getattr__("GuardedDaskParallelization")(client, address)

    def submit(fn, *args):
        fut = client.submit(fn, *args, pure=False)

        def result():
            try:
                return fut.result()
            except Exception as e:  # noqa: BLE001 - classified by _is_lost
                if _is_lost(client, e):
                    raise _lost(address, e) from None
                raise

        return result

    return runner, submit
