"""Kernel threads: results independent of the thread count, the automatic policy, idle threads sleep.

Every design is solved by one thread from its own work space, so a batch's results must be
bitwise the same for any number of threads (docs/architecture.md#kernel-threads).
"""

import os
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from gearmod import engine
from gearmod.contact import ContactModel, ContactSettings
from gearmod.design_batch import DesignBatch
from gearmod.modifications import random_designs

ROOT = Path(__file__).resolve().parents[2]
FIELDS = ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
          "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction", "status", "ste_samples_m")


def _batch(model: ContactModel, n: int, seed: int) -> DesignBatch:
    """Seeded random tip/root reliefs and crowning on both members (gearmod.modifications.random_designs)."""
    return random_designs(model.geo, model.pair.baseline, n, seed)


@pytest.mark.parametrize("settings", [ContactSettings(samples=15, slices=10), ContactSettings(slices=3)],
                         ids=["sampled", "converged"])
def test_results_bitwise_identical_for_any_thread_count(settings):
    m = ContactModel("tractor28x43", settings)
    b = _batch(m, 70 if settings.samples else 24, seed=11)  # not a multiple of the OpenMP chunk
    ref = m.evaluate_rows(b, threads=1, ste_samples=True)
    for threads in (2, 3, None):  # None: the automatic choice
        out = m.evaluate_rows(b, threads=threads, ste_samples=True)
        for f in FIELDS:
            np.testing.assert_array_equal(getattr(out, f), getattr(ref, f), err_msg=f"{f}, threads={threads}")


def _inputs():
    return ContactModel("tractor28x43", ContactSettings(samples=15, slices=10)).kernel_inputs()


def test_auto_threads_small_batches_get_one_thread(monkeypatch):
    monkeypatch.setattr(engine, "available_cores", lambda: 8)
    inp = _inputs()
    assert engine.auto_threads(1, inp) == 1
    assert engine.auto_threads(100, inp) == 1
    assert engine.auto_threads(20000, inp) == 8


def test_full_matrix_batches_count_their_heavier_solve(monkeypatch):
    """An elastic batch's work carries FULL_MATRIX_WORK_FACTOR (its solver costs 4.75-11x the springs
    solver per work unit, engine.py): 20 converged kahraman1997 designs, 1.74x faster on 2 threads when
    measured, get 2 threads; without the factor they were below the threshold and got 1."""
    monkeypatch.setattr(engine, "available_cores", lambda: 2)
    el = ContactModel("kahraman1997", ContactSettings(face_coupling="elastic")).kernel_inputs()
    ind = ContactModel("kahraman1997", ContactSettings(slices=el.coarse.crown_z_m.shape[0])).kernel_inputs()
    c = el.coarse
    units = c.n_positions * c.n_slots * int((c.slice_weight > 0).sum()) * 2
    assert engine.design_work(el) == engine.FULL_MATRIX_WORK_FACTOR * units
    assert 20 * units < engine.AUTO_THREADS_MIN_WORK <= 20 * engine.design_work(el)
    assert engine.auto_threads(20, el) == 2
    assert engine.auto_threads(1, el) == 1
    assert engine.design_work(ind) < engine.design_work(el)


def test_auto_threads_respects_affinity_and_omp_num_threads(monkeypatch):
    inp = _inputs()
    if not hasattr(os, "sched_getaffinity"):
        pytest.skip("no CPU affinity on this OS")
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1, 2})
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert engine.available_cores() == 3
    assert engine.auto_threads(100000, inp) == 3
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    assert engine.available_cores() == 2
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {5})
    assert engine.available_cores() == 1
    assert engine.auto_threads(100000, inp) == 1


def test_auto_threads_one_inside_a_dask_worker(monkeypatch):
    monkeypatch.setattr(engine, "available_cores", lambda: 4)
    inp = _inputs()
    fake = types.ModuleType("distributed")

    def not_a_worker():
        raise ValueError("No worker found")

    fake.get_worker = not_a_worker
    monkeypatch.setitem(sys.modules, "distributed", fake)
    assert engine.auto_threads(100000, inp) == 4
    fake.get_worker = lambda: object()
    assert engine.auto_threads(100000, inp) == 1


def _wait_policy(env_extra: dict) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
    env.update(env_extra, PYTHONPATH=str(ROOT))
    code = "import os, gearmod._ext; print(os.environ.get('OMP_WAIT_POLICY', 'unset'))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                         timeout=120, cwd=str(ROOT))
    return out.stdout.strip()


def test_idle_threads_sleep_unless_the_user_chose():
    assert _wait_policy({}) == "passive"
    assert _wait_policy({"OMP_WAIT_POLICY": "active"}) == "active"
    assert _wait_policy({"GOMP_SPINCOUNT": "10000"}) == "unset"
