"""Benchmark: the compiled contact engine against main's kernel (built from git) in the same run.

main's kernel (``cython_ext/lsa_kernel.pyx`` and the ``.pxi`` files it includes, at
``--baseline-ref``, default cbe0ba7, main before issue 13) is extracted with ``git show``,
compiled once with the same flags as setup.py into a cache folder under the system temp
directory (``lsa_kernel_base``, ~30 s the first time; without libmvec, so a baseline that had glibc's
vector log runs its scalar log), and timed interleaved with the current kernel on the same
designs, meshes and arguments:

(a) the method's 15 samples, 1 face slice; (b) the converged evaluation, 10 slices;
(c) 15 samples, 10 slices.

Per setting and case: median process CPU time of ``--repeats`` (default 11) single-threaded
runs each (time spent descheduled by other processes does not count) of four calls: the new
kernel without harmonics (``harmonics=False``: what a PPTE objective asks for since issue 13) and
with them, main's kernel with them (what main's PPTE path computed: it always asked for the
harmonics) and without. Ratios new/main of the medians: ``ppte`` (new without / main with: the
PPTE objective's cost before and after; the headline, issue-13 targets (a) >= 2, (b) >= 2,
(c) >= 2.5), ``harm`` (both with harmonics) and ``noharm`` (both without: the same work), and
the largest relative difference of the outputs (the new kernel's logarithms are its own, lsa_kernel
``gm_log1`` / ``gm_vlog4``, within 1 ulp of the C library's: last-bit differences).
With ``--instructions`` the instructions per design of both kernels' batch loops (the OpenMP
bodies ``evaluate_batch._omp_fn.0`` and, for the lockstep springs solver, ``_batch_lanes._omp_fn.0``)
with and without harmonics are counted by callgrind
(deterministic; valgrind needed, ~1 min per setting) on ``--cg-designs`` designs of
tractor28x43 (the libm/libmvec logarithms a former kernel calls included).
With ``--baseline-so PATH`` the baseline is instead a kernel already built with setup.py (e.g. from
``git archive REF cython_ext setup.py gearmod pyproject.toml`` unpacked and built in place: the same
flags as this build, and libmvec where that revision linked it: a fair A/B of two revisions of the
current kernel).
With ``--twin`` the NumPy twin is also timed (issue-3 target: kernel >= 20x the twin).
Writes ``studies/out/bench_kernel.json``.

Designs: seeded random tip/root reliefs (0–40 µm, anywhere on the profile) and crowning
(0–20 µm) on both built-in cases; mesh data are built before timing.

Run: ``python studies/benchmarks/bench_kernel.py [--scale F] [--repeats R] [--twin] [--instructions]`` (~2 min;
``taskset -c 0`` pins it to one core)
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from gearmod import _lsa_twin as twin  # noqa: E402
from gearmod._ext import load  # noqa: E402
from gearmod.contact import ContactModel, ContactSettings  # noqa: E402
from gearmod.design_batch import LEGACY_GEAR_FIELDS, gear_column  # noqa: E402
from gearmod.modifications import random_designs  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
CASES = ("tractor28x43", "kahraman1997")
SETTINGS = {"a": ContactSettings(samples=15, slices=1), "b": ContactSettings(slices=10),
            "c": ContactSettings(samples=15, slices=10)}
LABELS = {"a": "(a) 15 samples, 1 slice", "b": "(b) converged, 10 slices", "c": "(c) 15 samples, 10 slices"}
DESIGNS = {"a": 20000, "b": 1000, "c": 8000}  # ~50 ms per run on one core
RATIO_TARGET = {"a": 2.0, "b": 2.0, "c": 2.5}  # issue 13: new / main throughput
TWIN_TARGET = 20.0
KEYS = ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
        "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction")

_SETUP = '''
from Cython.Build import cythonize
from setuptools import Extension, setup
setup(ext_modules=cythonize([Extension("lsa_kernel_base", ["lsa_kernel_base.pyx"],
      extra_compile_args=["-O3", "-fopenmp"], extra_link_args=["-fopenmp"])], language_level=3,
      compiler_directives={"boundscheck": False, "wraparound": False, "cdivision": True,
                           "initializedcheck": False}), script_args=["build_ext", "--inplace", "-q"])
'''


def baseline_kernel(ref: str):
    """The former kernel at git ``ref``, compiled once into <tmp>/gearmod_bench_base_<commit> and imported."""
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=12", ref], check=True,
                            capture_output=True, text=True).stdout.strip()
    d = Path(tempfile.gettempdir()) / f"gearmod_bench_base_{commit}"
    if not list(d.glob("lsa_kernel_base*.so")):
        d.mkdir(parents=True, exist_ok=True)
        names = subprocess.run(["git", "-C", str(ROOT), "ls-tree", "--name-only", commit, "cython_ext/"],
                               check=True, capture_output=True, text=True).stdout.split()
        # the kernel and every file it includes (_lsa_common.pxi before the kernels were unified,
        # _full_solver.pxi, _lanes.pxi since)
        for src in ["cython_ext/lsa_kernel.pyx"] + [x for x in names if x.endswith(".pxi")]:
            dst = "lsa_kernel_base.pyx" if src.endswith("lsa_kernel.pyx") else Path(src).name
            got = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:{src}"],
                                 check=True, capture_output=True, text=True)
            (d / dst).write_text(got.stdout)
        (d / "setup_base.py").write_text(_SETUP)
        print(f"compiling the former kernel at {commit} in {d} ...", flush=True)
        subprocess.run([sys.executable, "setup_base.py"], cwd=d, check=True, capture_output=True)
    so = next(d.glob("lsa_kernel_base*.so"))
    spec = importlib.util.spec_from_file_location("lsa_kernel_base", so)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod, commit


def prebuilt_kernel(path: str):
    """A kernel extension built elsewhere by setup.py (``--baseline-so``), imported beside this one."""
    new = load("lsa_kernel")  # this tree's first (its module name is the same)
    name = "gearmod._ext.lsa_kernel"
    keep = sys.modules.pop(name)
    try:
        spec = importlib.util.spec_from_file_location(name, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
    finally:
        sys.modules[name] = keep
    if mod is new:
        raise SystemExit(f"--baseline-so {path} is this tree's own kernel")
    p = Path(path).resolve()
    return mod, p.parents[2].name if len(p.parents) > 2 else p.name  # <tree>/gearmod/_ext/lsa_kernel*.so


def random_rows(model: ContactModel, n: int, seed: int):
    return random_designs(model.geo, model.pair.baseline, n, seed)


_LEGACY_COLS = np.array([gear_column(g, f) for g in range(2) for f in LEGACY_GEAR_FIELDS])


def base_args(base, args):
    """``args`` for the former kernel: its own row layout (12 columns and 4 kinds before issue 16;
    the random designs have no lead modifications besides crowning, so both see the same designs)."""
    try:
        base.evaluate_batch(*args[:2], args[2][:1], *args[3:], threads=1)
        return args
    except ValueError:
        return (args[0], args[1], np.ascontiguousarray(args[2][:, _LEGACY_COLS]), args[3][:4].copy(), *args[4:])


def cpu(fn) -> float:
    c = time.process_time()
    fn()
    return time.process_time() - c


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=float, default=1.0,
                    help="designs per case: scale x (a) 20000, (b) 1000, (c) 8000 (default 1)")
    ap.add_argument("--repeats", type=int, default=11, help="timing repeats, median taken (default 11)")
    ap.add_argument("--baseline-ref", default="cbe0ba7", help="git ref of main's kernel (default cbe0ba7)")
    ap.add_argument("--baseline-so", default=None,
                    help="instead: a kernel extension (.so) already built by setup.py, e.g. of another revision")
    ap.add_argument("--instructions", action="store_true", help="also count instructions per design (callgrind)")
    ap.add_argument("--cg-designs", type=int, default=200, help="designs per callgrind run (default 200)")
    ap.add_argument("--cg-child", nargs=3, metavar=("SETTING", "N", "HARMONICS"), help=argparse.SUPPRESS)
    ap.add_argument("--twin", action="store_true", help="also time the NumPy twin (slow)")
    ap.add_argument("--out", type=Path, default=ROOT / "studies" / "out" / "bench_kernel.json")
    a = ap.parse_args(argv)
    if a.cg_child:
        return _cg_child(a.cg_child[0], int(a.cg_child[1]), a.cg_child[2] == "1", a.baseline_ref, a.baseline_so)
    new = load("lsa_kernel")
    base, commit = prebuilt_kernel(a.baseline_so) if a.baseline_so else baseline_kernel(a.baseline_ref)
    reps = a.repeats
    print(f"designs per case {', '.join(f'({k}) {round(v * a.scale)}' for k, v in DESIGNS.items())}; "
          f"median of {reps} CPU times, threads=1; former kernel: {commit}")
    print(f"block logarithms (gm_vlog4) in the new kernel's scalar solver: {'on' if new._vector_log() else 'off'}; "
          f"lockstep ISA: {_isa(new)} (GEARMOD_KERNEL_ISA)")
    print(f"{'setting':28s} {'case':14s} {'new/s':>9s} {'main/s':>9s} {'ppte':>6s} {'harm':>6s} {'noharm':>6s}"
          f" {'max rel':>8s}" + (f" {'twin/s':>8s} {'kernel/twin':>11s}" if a.twin else ""))
    records = []
    for key, st in SETTINGS.items():
        n = max(4, round(DESIGNS[key] * a.scale))
        for case in CASES:
            m = ContactModel(case, st)
            b = random_rows(m, n, seed=2026)
            inp = m.kernel_inputs()
            args = (inp.coarse, inp.fine, b.rows, b.kinds, *inp.args())
            bargs = base_args(base, args)
            new.evaluate_batch(*args[:2], b.rows[:4], *args[3:])  # warm up (page in meshes)
            base.evaluate_batch(*bargs[:2], bargs[2][:4], *bargs[3:])
            calls = {"new": (new, args, False), "new_h": (new, args, True), "main_h": (base, bargs, True),
                     "main": (base, bargs, False)}
            t = {c: [] for c in calls}
            order = list(calls)
            for rep in range(reps):  # interleaved, alternating order, so a load burst hits all alike
                for c in (order if rep % 2 == 0 else order[::-1]):
                    k, x, h = calls[c]
                    t[c].append(cpu(lambda k=k, x=x, h=h: k.evaluate_batch(*x, threads=1, harmonics=h)))
            med = {c: float(np.median(v)) for c, v in t.items()}
            rn, rb = new.evaluate_batch(*args), base.evaluate_batch(*bargs)
            rel = max(float(np.max(np.abs(rn[k] - rb[k]) / np.maximum(np.abs(rb[k]), 1e-300))) for k in KEYS)
            same_status = bool(np.array_equal(rn["status"], rb["status"]))
            ratio = {"ppte": med["main_h"] / med["new"], "harm": med["main_h"] / med["new_h"],
                     "noharm": med["main"] / med["new"]}
            rec = {"setting": key, "label": LABELS[key], "case": case, "designs": n, "repeats": reps,
                   "cpu_median_s": med, "new_designs_per_s": n / med["new"],
                   "new_with_harmonics_designs_per_s": n / med["new_h"],
                   "former_designs_per_s": n / med["main_h"], "former_without_harmonics_designs_per_s": n / med["main"],
                   "ratio_new_over_former": ratio["ppte"], "ratio_with_harmonics": ratio["harm"],
                   "ratio_without_harmonics": ratio["noharm"], "max_rel_diff": rel,
                   "status_identical": same_status, "former_commit": commit, "vector_log": bool(new._vector_log()),
                   "kernel_isa": _isa(new)}
            line = (f"{LABELS[key]:28s} {case:14s} {n / med['new']:9.0f} {n / med['main_h']:9.0f} "
                    f"{ratio['ppte']:6.3f} {ratio['harm']:6.3f} {ratio['noharm']:6.3f} {rel:8.1e}")
            if a.twin:
                nt = min(n, 200)
                targs = (inp.coarse, inp.fine, b.rows[:nt], b.kinds, *inp.args())
                tt = cpu(lambda x=targs: twin.evaluate_batch(*x))
                rec.update(twin_designs_per_s=nt / tt, ratio_kernel_over_twin=(tt / nt) / (med["new_h"] / n))
                line += f" {nt / tt:8.0f} {rec['ratio_kernel_over_twin']:11.1f}"
            records.append(rec)
            print(line, flush=True)
    print()
    ok = True
    for key in SETTINGS:
        rs = [r for r in records if r["setting"] == key]
        worst = min(r["ratio_new_over_former"] for r in rs)
        good = worst >= RATIO_TARGET[key] and all(r["status_identical"] for r in rs)
        ok &= good
        print(f"{LABELS[key]}: smallest ratio new/main, PPTE objective (new without harmonics, main with) "
              f"{worst:.3f} (target >= {RATIO_TARGET[key]}), both with harmonics "
              f"{min(r['ratio_with_harmonics'] for r in rs):.3f}, both without "
              f"{min(r['ratio_without_harmonics'] for r in rs):.3f}; largest output difference "
              f"{max(r['max_rel_diff'] for r in rs):.1e}: {'met' if good else 'NOT met'}")
    instr = {}
    if a.instructions:
        print(f"\ninstructions per design (callgrind, tractor28x43, {a.cg_designs} designs, batch loop only)")
        for key in SETTINGS:
            instr[key] = _instructions(key, a.cg_designs, a.baseline_ref, a.baseline_so)
            i = instr[key]
            print(f"{LABELS[key]:28s} without harmonics: new {i['new']:9.0f} main {i['main']:9.0f}; "
                  f"with: new {i['new_h']:9.0f} main {i['main_h']:9.0f}; main with / new without "
                  f"{i['main_h'] / i['new']:.3f}", flush=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps({"records": records, "targets_met": bool(ok), "cpu_count": os.cpu_count(),
                                 "instructions_per_design": instr}, indent=2))
    print(f"wrote {a.out}")


def _isa(kernel) -> str:
    """The lockstep solver's instruction set ('avx2' | 'baseline'; 'none' before it existed)."""
    return kernel._kernel_isa() if hasattr(kernel, "_kernel_isa") else "none"


def _cg_child(key: str, n: int, harmonics: bool, ref: str, so: str | None = None):
    """Under callgrind: one call of each kernel on n designs of tractor28x43 at setting ``key``."""
    new = load("lsa_kernel")
    base, _ = prebuilt_kernel(so) if so else baseline_kernel(ref)
    m = ContactModel("tractor28x43", SETTINGS[key])
    b = random_rows(m, n, seed=2026)
    inp = m.kernel_inputs()
    args = (inp.coarse, inp.fine, b.rows, b.kinds, *inp.args())
    bargs = base_args(base, args)
    for k, x in ((new, args), (base, bargs)):
        k.evaluate_batch(*x, threads=1, harmonics=harmonics)


def _instructions(key: str, n: int, ref: str, so: str | None = None) -> dict:
    """Instructions per design of both kernels' OpenMP batch bodies (inclusive callgrind costs),
    without harmonics (keys new, main) and with them (new_h, main_h)."""
    if not so:
        baseline_kernel(ref)  # build outside valgrind
    got = {}
    for harm in (False, True):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "cg.out"
            env = dict(os.environ, PYTHONPATH=str(ROOT))
            subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                            "--toggle-collect=*evaluate_batch._omp_fn.0", "--toggle-collect=*_batch_lanes._omp_fn.0",
                            sys.executable, __file__,
                            "--cg-child", key, str(n), "1" if harm else "0", "--baseline-ref", ref]
                           + (["--baseline-so", so] if so else []),
                           check=True, capture_output=True, env=env, cwd=str(ROOT))
            ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", str(out)], check=True,
                                 capture_output=True, text=True).stdout
        seen = {}  # (kernel, function) -> inclusive Ir (callgrind_annotate may list a function twice)
        for line in ann.splitlines():  # a kernel's batch loop: its evaluate_batch body + its lockstep body
            for fn in ("evaluate_batch._omp_fn.0", "_batch_lanes._omp_fn.0"):
                if fn in line:
                    kern = "main" if "lsa_kernel_base" in line or (so and str(Path(so).resolve()) in line) else "new"
                    ir = float(line.split()[0].replace(",", ""))
                    seen[(kern, fn)] = max(seen.get((kern, fn), 0.0), ir)
        for (kern, _), ir in seen.items():
            k = kern + ("_h" if harm else "")
            got[k] = got.get(k, 0.0) + ir / n
    return got


if __name__ == "__main__":
    main()
