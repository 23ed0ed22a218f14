"""Runs by name: records, files, resume = uninterrupted, Dask = serial (real kernel, M = 15)."""

import json

import numpy as np
import pytest
from gearmod.problems.runner import (
    RunInterrupted,
    RunSpec,
    comparable,
    resume_run,
    run_many,
    run_optimisation,
)

from gearmod.errors import GearmodInputError
from gearmod.spec import load_design

KEYS = {
    "case",
    "algorithm",
    "objective",
    "n_evals",
    "seconds",
    "seed",
    "best",
    "front",
    "history",
    "design_file",
    "settings",
    "versions",
    "baseline",
    "evaluation",
    "samples_per_cycle",
}


def test_record_and_files(tractor, real_model, tmp_path):
    spec = RunSpec(case="tractor28x43", algorithm="ga", samples=15, generations=6, seed=3)
    rec = run_optimisation(spec, out_dir=tmp_path)
    assert KEYS <= set(rec)
    assert rec["n_evals"] == 300 and rec["encoding"] == "binary" and rec["evaluation"] == "sampled"
    assert set(rec["versions"]) >= {"gearmod", "pymoo", "numpy"}
    assert list(rec["best"]["params"]) == [
        "tip_start_pinion",
        "tip_mag_pinion",
        "root_start_pinion",
        "root_mag_pinion",
        "tip_start_gear",
        "tip_mag_gear",
        "root_start_gear",
        "root_mag_gear",
    ]
    assert rec["best"]["ppte_um"] == pytest.approx(rec["history"]["best"][-1], rel=1e-12)
    assert rec["history"]["n_evals"] == [50, 100, 150, 200, 250, 300]
    assert np.all(np.diff(rec["history"]["best"]) <= 0)
    for f in ("record.json", "history.csv", "designs.csv", "best_design.toml", "checkpoint.pkl", "spec.json"):
        assert (tmp_path / f).exists()
    assert json.loads((tmp_path / "record.json").read_text())["n_evals"] == 300
    mods = load_design(rec["design_file"], tractor)  # accepted as analyze/dynamics accept it
    assert mods.pinion.tip.magnitude_m == pytest.approx(
        rec["best"]["params"]["tip_mag_pinion"] * 1e-6, rel=1e-11
    )


def test_two_objective_record_has_front_and_hypervolume(real_model, tmp_path):
    spec = RunSpec(algorithm="nsga2", objective="both", samples=15, generations=4, pop=20, seed=2)
    rec = run_optimisation(spec, out_dir=tmp_path)
    h = rec["history"]
    assert len(h["reference_point"]) == 2 and len(h["hypervolume"]) == 4
    assert np.all(np.diff(h["hypervolume"]) >= 0) and h["hypervolume"][-1] > 0
    pp = [e["ppte_um"] for e in rec["front"]]
    hh = [e["harmonic_objective_um"] for e in rec["front"]]
    assert pp == sorted(pp) and all(b <= a + 1e-12 for a, b in zip(hh, hh[1:], strict=False))
    assert rec["best"] == rec["front"][0]


@pytest.mark.parametrize(
    "algorithm, objective, budget",
    [
        ("ga", "ppte", {"generations": 8, "pop": 20}),
        ("nsga2", "both", {"generations": 8, "pop": 20}),
        ("de", "ppte", {"evals": 200}),
        ("pso", "ppte", {"evals": 200}),
        ("cmaes", "ppte", {"evals": 200}),
        ("sweep", "ppte", {}),
    ],
)
def test_resume_equals_uninterrupted(real_model, tmp_path, algorithm, objective, budget):
    spec = RunSpec(algorithm=algorithm, objective=objective, samples=15, seed=11, **budget)
    full = run_optimisation(spec)
    with pytest.raises(RunInterrupted):
        run_optimisation(spec, out_dir=tmp_path, _stop_after=1)
    with pytest.raises(RunInterrupted):  # interrupted twice
        resume_run(tmp_path, _stop_after=3)
    resumed = resume_run(tmp_path)
    assert comparable(resumed) == comparable(full)


def test_dask_equals_serial(real_model):
    specs = [RunSpec(algorithm="ga", samples=15, generations=4, pop=10, seed=s) for s in (1, 2)] + [
        RunSpec(algorithm="de", samples=15, evals=60, seed=3)
    ]
    serial = [run_optimisation(s) for s in specs]
    # the default LocalCluster(processes=True, n_workers=2, threads_per_worker=1); the worker
    # setup gives the workers the gearmod.problems alias when gearmod is not pip-installed
    remote = run_many(specs)
    assert [comparable(r) for r in remote] == [comparable(r) for r in serial]


def test_bad_run_options():
    with pytest.raises(GearmodInputError, match="--algorithm"):
        RunSpec(algorithm="annealing")
    with pytest.raises(GearmodInputError, match="--encoding"):
        RunSpec(algorithm="de", encoding="binary")
    with pytest.raises(GearmodInputError, match="--pop"):
        RunSpec(pop=0)
    with pytest.raises(GearmodInputError, match="--resume"):
        resume_run("/nonexistent/dir")


@pytest.mark.parametrize("address, field, status", [
    ("nonsense", "--dask: 'nonsense' is not a scheduler address", 2),
    ("tcp://127.0.0.1:1", "--dask: cannot connect to a Dask scheduler", 3),
])
def test_bad_dask_address_is_one_line_naming_the_flag(capsys, address, field, status):
    """--dask nonsense was an internal error (distributed's ValueError); an unreachable scheduler was
    reported as 'stdout: Timed out ...' (an OSError without a file name)."""
    import dask

    from gearmod.cli import main

    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):  # not distributed's 30 s
        code = main(["optimize", "tractor28x43", "--samples", "15", "--generations", "1", "--pop", "4",
                     "--no-progress", "--dask", address])
    err = capsys.readouterr().err
    assert code == status and err.startswith(f"gearmod: error: {field}") and err.count("\n") == 1, err


def test_a_service_that_never_answers_the_handshake_is_exit_3(capsys):
    """A TCP service that accepts the connection but is not a Dask scheduler (an HTTP server) held
    ``Client(address)`` for ever: the address is now probed for the scheduler's handshake within dask's connect
    timeout (here 1 s), one line naming --dask, exit status 3."""
    import socket
    import threading

    import dask

    from gearmod.cli import main

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    held = []

    def accept():
        while True:
            try:
                held.append(srv.accept()[0])  # accept and never answer
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    try:
        with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
            code = main(["optimize", "tractor28x43", "--samples", "15", "--generations", "1", "--pop", "4",
                         "--no-progress", "--dask", f"tcp://127.0.0.1:{srv.getsockname()[1]}"])
    finally:
        srv.close()
        for c in held:
            c.close()
    err = capsys.readouterr().err
    assert code == 3 and err.startswith("gearmod: error: --dask: cannot connect to a Dask scheduler") \
        and "sent no Dask handshake within 1 s: not a Dask scheduler" in err and err.count("\n") == 1, err


def test_a_lost_scheduler_is_a_connection_error_naming_the_flag():
    """A scheduler that dies mid-run cancelled the futures: 'internal error (FutureCancelledError ...)', exit 1,
    with distributed's tracebacks. The guarded runner names --dask (exit status 3); a design's own error passes."""
    import pickle

    from gearmod.problems import dask_client

    class FutureCancelledError(Exception):
        pass

    class Future:
        def __init__(self, exc):
            self.exc = exc

        def result(self):
            raise self.exc

    class Client:
        status = "running"

        def __init__(self, exc):
            self.exc = exc

        def submit(self, f, *a, **k):
            return Future(self.exc)

    runner, submit = dask_client.guarded_runner(Client(FutureCancelledError("scheduler-connection-lost")), "tcp://h:1")
    with pytest.raises(ConnectionError) as e:
        runner(len, [1, 2])
    assert e.value.filename == "--dask" and "lost the Dask scheduler at tcp://h:1" in e.value.strerror
    with pytest.raises(ConnectionError):
        submit(len, 1)()
    runner, submit = dask_client.guarded_runner(Client(ValueError("a design's own error")), "tcp://h:1")
    with pytest.raises(ValueError, match="own error"):
        runner(len, [1])
    assert "client" not in pickle.loads(pickle.dumps(runner)).__dict__  # sent to workers without the client
