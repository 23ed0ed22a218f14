"""Red team, classes 4 (output paths) and 5 (bounded inputs) of issue 12."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest
from hypothesis import strategies as st

from gearmod.exit_status import OS

from .conftest import PROFILES, PY, builtin_toml, fuzz, redteam, subprocess_env, to_toml
from .redteam import assert_unchanged, cli_case, digest_tree, sub_case

TINY = ["--samples", "15", "--pop", "4", "--generations", "1"]


# --------------------------------------------------------------------------- class 4: output paths
@pytest.mark.parametrize("name", ["../escape", "/tmp/absolute-escape", "a/../../b", ".hidden", "..", "ok"])
def test_default_output_folder_stays_in_gearmod_out(tmp_path, capsys, monkeypatch, name):
    """Issue: the default folder was built from the spec's `name`; `../` or an absolute path wrote outside."""
    d = builtin_toml("tractor28x43")
    d["name"] = name
    case = tmp_path / "case.toml"
    case.write_text(to_toml(d))
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    cli_case(capsys, "4", ["optimize", case, *TINY, "--json"], refuse=False)
    made = [p for p in work.rglob("*") if p.is_dir()]
    top = {p.relative_to(work).parts[0] for p in made}
    inside = top == {"gearmod-out"} and len(list((work / "gearmod-out").iterdir())) == 1
    outside = [p for p in (tmp_path / "escape", tmp_path / "b") if p.exists()]
    ok = inside and not outside and not os.path.exists("/tmp/absolute-escape-ppte-ga-s1")
    redteam("4", "accepted" if ok else "silent_wrong")
    assert ok, (made, outside)


@pytest.mark.parametrize("name, why", [("a\x00b", "control"), ("tab\there", "control"), ("bell\x07", "control"),
                                       ("x" * 300, "bytes"), ("é" * 200, "bytes")])
def test_unusable_names_are_refused(tmp_path, capsys, name, why):
    """Issue: names with NUL, control characters or over 255 bytes gave tracebacks or unreadable TOML."""
    d = builtin_toml("tractor28x43")
    d["name"] = name
    case = tmp_path / "case.toml"
    case.write_text(to_toml(d))
    _, _, err = cli_case(capsys, "4", ["show", case], field="name")
    assert why in err


def test_two_runs_on_one_folder(tmp_path, capsys):
    """Issue: two runs with the same --out deleted each other's temporary files and mixed results."""
    from gearmod.paths import RunLock

    out = tmp_path / "R"
    out.mkdir()
    (out / ".record.json.x.tmp").write_text("the other run's write in progress")
    with RunLock(out):
        before = digest_tree(out)
        _, _, err = cli_case(capsys, "4", ["optimize", "tractor28x43", *TINY, "--out", out], field="--out")
        assert "in use" in err and f"pid {os.getpid()}" in err
        assert_unchanged("4", before, out)
    cli_case(capsys, "4", ["optimize", "tractor28x43", *TINY, "--out", out, "--json"], refuse=False)


def test_lock_of_a_killed_run_is_not_stale(tmp_path, capsys):
    """A SIGKILLed holder releases its flock (the kernel closes its descriptors): no stale lock."""
    out = tmp_path / "R"
    out.mkdir()
    code = ("import sys, time; sys.path.insert(0, sys.argv[2]); from gearmod.paths import RunLock; "
            "RunLock(sys.argv[1]).acquire(); print('locked', flush=True); time.sleep(600)")
    from .conftest import ROOT

    p = subprocess.Popen([PY, "-c", code, str(out), str(ROOT)], stdout=subprocess.PIPE, env=subprocess_env())
    assert p.stdout.readline().strip() == b"locked"
    cli_case(capsys, "4", ["optimize", "tractor28x43", *TINY, "--out", out], field="--out")
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=60)
    p.stdout.close()
    cli_case(capsys, "4", ["optimize", "tractor28x43", *TINY, "--out", out, "--json"], refuse=False)


@pytest.mark.parametrize("cmd", [["optimize", "tractor28x43", *TINY], ["analyze", "tractor28x43", "--samples", "15"],
                                 ["map", "tractor28x43", "--samples", "15", "--grid", "3"],
                                 ["dynamics", "kahraman1997", "--points", "2"]])
def test_out_is_a_file_or_a_device(tmp_path, capsys, cmd):
    """Issue: --out being a file or /dev/null was a traceback; now one line naming --out and the OS
    status, on every command with --out (analyze, map and dynamics used to name only the path, or
    give the input status for a file, 2026-12-16)."""
    f = tmp_path / "file"
    f.write_text("x")
    for out in (f, "/dev/null", f / "sub"):
        _, _, err = cli_case(capsys, "4", [*cmd, "--out", out], field="--out", status=OS)
        assert str(out) in err


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_stdout_to_a_full_device(tmp_path):
    """Issue: stdout to /dev/full was a traceback."""
    with open("/dev/full", "wb") as full:
        _, _, err = sub_case("4", ["cases", "--json"], tmp_path, stdout=full, field="stdout", status=OS)
    assert "No space left" in err


@pytest.mark.parametrize("cmd", [["show", "tractor28x43"], ["analyze", "tractor28x43", "--samples", "15"],
                                 ["map", "tractor28x43", "--samples", "15", "--grid", "3"],
                                 ["optimize", "tractor28x43", *TINY], ["dynamics", "kahraman1997", "--points", "2"]])
@pytest.mark.parametrize("plot", ["fig.txt", "afile/fig.png", "."])
def test_plot_paths_are_checked_first_everywhere(tmp_path, capsys, monkeypatch, cmd, plot):
    """Issue: --plot was checked by some commands only, and only after the whole computation."""
    import gearmod.contact as contact

    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")  # a --plot "folder" that is a file (a missing folder is created)

    def no_computation(*a, **k):  # the refusal must come before any contact analysis
        raise AssertionError("computed before checking --plot")

    monkeypatch.setattr(contact.ContactModel, "__init__", no_computation)
    cli_case(capsys, "4", [*cmd, "--plot", plot], field="--plot")
    assert not (tmp_path / "gearmod-out").exists()


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_case_names(slow, tractor):
    """Class-4 fuzzer: any text as a case name is refused naming `name`, or accepted; then its default
    folder is ONE safe component inside gearmod-out and its TOML reads back to the same name."""
    import dataclasses
    import tomllib

    from gearmod.errors import GearmodInputError
    from gearmod.paths import MAX_COMPONENT_BYTES, folder_component
    from gearmod.spec import case_to_toml, parse_case

    base = builtin_toml("tractor28x43")

    def body(name):
        d = dict(base)
        d["name"] = name
        try:
            pair = parse_case(d)
        except GearmodInputError as e:
            redteam("4", "refused" if e.field == "name" else "silent_wrong")
            assert e.field == "name", e
            return
        comp = folder_component(f"{pair.name}-ppte-ga-s1")
        safe = ("/" not in comp and "\x00" not in comp and comp not in (".", "..") and not comp.startswith(".")
                and len(comp.encode()) <= MAX_COMPONENT_BYTES)
        back = tomllib.loads(case_to_toml(dataclasses.replace(tractor, name=pair.name)))["name"] == name
        redteam("4", "accepted" if safe and back else "silent_wrong")
        assert safe and back, (name, comp)

    names = st.one_of(st.text(min_size=1, max_size=80),
                      st.text(alphabet=st.sampled_from("./\\\x00\n\r\t é\u2028"), min_size=1, max_size=300))
    ran = fuzz("redteam case names", 80, names, body, slow=slow)
    assert ran >= 80


# --------------------------------------------------------------------------- class 5: bounded inputs
def test_fifo_case_and_design_do_not_block(tmp_path):
    """Issue: a FIFO as CASE or --design blocked forever (bounded here by HANG_S)."""
    fifo = tmp_path / "case.fifo"
    os.mkfifo(fifo)
    sub_case("5", ["show", fifo], tmp_path, field="CASE")
    sub_case("5", ["analyze", "tractor28x43", "--samples", "15", "--design", fifo], tmp_path, field="--design")


@pytest.mark.parametrize("dev", ["/dev/zero", "/dev/urandom"])
def test_character_device_is_not_read(tmp_path, dev):
    """Issue: a character device as CASE filled memory at 0.5 GB/s."""
    sub_case("5", ["show", dev], tmp_path, field="CASE")  # a read of the device would exceed HANG_S (a hang)


def test_folder_large_file_and_deep_nesting_are_refused(tmp_path, capsys):
    from gearmod.paths import MAX_INPUT_BYTES

    cli_case(capsys, "5", ["show", tmp_path], field="CASE")
    big = tmp_path / "big.toml"
    big.write_text("# padding\n" * (MAX_INPUT_BYTES // 10 + 10))
    _, _, err = cli_case(capsys, "5", ["show", big], field="CASE")
    assert "limit" in err
    deep = tmp_path / "deep.toml"
    deep.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")  # issue: RecursionError
    _, _, err = cli_case(capsys, "5", ["show", deep], field="CASE")
    assert "deeply" in err
    deep.write_text("x = " + "{a = " * 3000 + "1" + "}" * 3000 + "\n")
    cli_case(capsys, "5", ["analyze", "tractor28x43", "--design", deep], field="--design")


@pytest.mark.parametrize("argv, field", [
    (["analyze", "tractor28x43", "--samples", "1000000000"], "--samples"),
    (["analyze", "tractor28x43", "--slices", "1000000"], "--slices"),
    (["analyze", "tractor28x43", "--samples", "60000", "--slices", "100"], "--samples"),
    (["optimize", "tractor28x43", "--pop", "1000000000"], "--pop"),
    (["optimize", "tractor28x43", "--samples", "20000", "--pop", "1000"], "--samples"),
    (["optimize", "tractor28x43", "--generations", "10000000000"], "--generations"),
    (["optimize", "kahraman1997", "--objective", "dynamic", "--points", "1000000000"], "--points"),
    (["optimize", "kahraman1997", "--objective", "dynamic", "--harmonics", "1000000"], "--harmonics"),
    (["dynamics", "kahraman1997", "--points", "1000000000"], "--points"),
    (["dynamics", "kahraman1997", "--harmonics", "1000000"], "--harmonics"),
])
def test_size_flags_are_bounded(tmp_path, capsys, monkeypatch, argv, field):
    """Issue: --samples, --pop, --harmonics and --points had no upper bound (tracebacks or > 4 GB)."""
    monkeypatch.chdir(tmp_path)
    cli_case(capsys, "5", argv, field=field)
    assert not (tmp_path / "gearmod-out").exists()


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_size_flags(slow):
    """Class-5 fuzzer: random size flags; refused iff a value is above its bound or the memory estimate
    exceeds the limit (gearmod.limits), accepted otherwise."""
    import argparse

    from gearmod import limits as L
    from gearmod.errors import GearmodInputError

    bounds = {"samples": L.MAX_SAMPLES, "slices": L.MAX_SLICES, "pop": L.MAX_POP, "points": L.MAX_POINTS,
              "harmonics": L.MAX_HARMONICS}
    values = st.one_of(st.none(), st.integers(1, 10**12), st.integers(1, 3000))

    def body(kw):
        ns = argparse.Namespace(**kw)
        over = any(kw[k] is not None and kw[k] > bounds[k] for k in bounds)
        if not over and kw["samples"] is not None:
            est = kw["samples"] * (kw["slices"] or 10) * (kw["pop"] or 1) * L.BYTES_PER_SAMPLE_SLICE
            over = est > L.MAX_ESTIMATE_BYTES
        try:
            L.check_size_flags(ns)
            outcome = "silent_wrong" if over else "accepted"
        except GearmodInputError:
            outcome = "refused" if over else "silent_wrong"
        redteam("5", outcome)
        assert outcome in ("refused", "accepted"), kw

    ran = fuzz("redteam size flags", 80, st.fixed_dictionaries({k: values for k in
                                                                  ("samples", "slices", "pop", "points", "harmonics")}),
               body, slow=slow)
    assert ran >= 80


def test_reading_is_bounded_in_size_and_kind(tmp_path):
    """gearmod.paths.read_input_text reads regular files only, never more than the limit."""
    from gearmod.errors import GearmodInputError
    from gearmod.paths import read_input_text

    f = tmp_path / "a.toml"
    f.write_text("x = 1\n")
    assert read_input_text(f, "CASE") == "x = 1\n"
    with pytest.raises(GearmodInputError, match="limit"):
        read_input_text(f, "CASE", max_bytes=3)
    if sys.platform.startswith("linux"):
        with pytest.raises(GearmodInputError, match="regular file"):
            read_input_text("/dev/zero", "CASE")


@pytest.mark.parametrize("err", [(28, "No space left on device"), (13, "Permission denied"),
                                 (30, "Read-only file system")])
def test_full_disk_or_unwritable_folder_is_one_line(tmp_path, capsys, monkeypatch, err):
    """Issue: a full disk or an unwritable folder was a traceback. (Running as root, the tests cannot make a
    folder unwritable; the OSError the system raises is injected at the record write.)"""
    from gearmod.problems import records

    def fail(path, text):
        raise OSError(err[0], err[1], str(path))

    monkeypatch.setattr(records, "atomic_write_text", fail)
    out = tmp_path / "R"
    _, _, msg = cli_case(capsys, "4", ["optimize", "tractor28x43", *TINY, "--out", out, "--json"], field=str(out),
                         status=OS)
    assert err[1] in msg


def test_plot_into_a_folder_that_does_not_exist_yet_is_created(tmp_path, capsys):
    """The README's main job plots into gearmod-out/ before the run folder exists: a missing folder
    under a writable one is created (as for --out); a path under a FILE is refused up front."""
    from gearmod.cli import main

    fig = tmp_path / "new" / "sub" / "mesh.png"
    assert main(["show", "tractor28x43", "--plot", str(fig)]) == 0
    assert fig.stat().st_size > 1000
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    assert main(["show", "tractor28x43", "--plot", str(blocker / "mesh.png")]) == 2
    assert "--plot" in capsys.readouterr().err
