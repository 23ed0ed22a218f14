"""Whole optimisation runs on a Dask cluster (``dask.distributed``, the optional ``distributed`` extra).

Each run is a pure function of its :class:`~gearmod.problems.runspec.RunSpec`, so the records
equal the serial ones (up to ``seconds``).
"""

from __future__ import annotations

from ..errors import GearmodInputError
from .dask_client import connect
from .optimise import run_optimisation
from .runspec import RunSpec


def _run_remote(spec: RunSpec, out_dir=None) -> dict:
    return run_optimisation(spec, out_dir=out_dir, progress=False)


def run_many(
    specs, address: str | None = None, *, out_dirs=None, n_workers: int = 2, worker_setup=None
) -> list[dict]:
    """Run whole optimisations on a Dask cluster; records in the order of ``specs``.

    ``address=None`` starts a ``LocalCluster(processes=True, n_workers=2, threads_per_worker=1)``
    for the duration of the call; otherwise connects to the scheduler at ``address``.
    ``out_dirs`` (one per spec, or None) must be visible to the workers (a shared file system).
    ``worker_setup``: a callable run once on every worker before the runs (``Client.run``).
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:  # pragma: no cover - the optional extra
        raise GearmodInputError(
            "--dask", "needs the 'distributed' extra: pip install gearmod[distributed]"
        ) from None
    specs = list(specs)
    dirs = [None] * len(specs) if out_dirs is None else [None if d is None else str(d) for d in out_dirs]
    if len(dirs) != len(specs):
        raise GearmodInputError("out_dirs", f"need one per run ({len(specs)}), got {len(dirs)}")

    def dispatch(client):
        if worker_setup is not None:
            client.run(worker_setup)
        return client.gather(client.map(_run_remote, specs, dirs, pure=False))

    if address is None:
        with (
            LocalCluster(
                processes=True, n_workers=n_workers, threads_per_worker=1, dashboard_address=":0"
            ) as cluster,
            Client(cluster) as client,
        ):
            return dispatch(client)
    with connect(address) as client:
        return dispatch(client)
