"""The worked CLI outputs in the user guides are what gearmod prints (docs stay true when numbers move).

Every ```text block of docs/guide/*.md that starts with ``$ gearmod ...`` is run in a scratch folder
through :func:`gearmod.cli.main` and its shown lines are compared with the real output: a line ``...``
stands for any number of lines, a line ending in ``...`` for any continuation of its beginning, and a
wall-clock time (``in 0.51 s``) for any time. DESIGN files a command names come from the guide's own
```toml block headed ``# NAME.toml``, or, for the two the guide describes in words, from ``DESIGNS``
below (each the file the guide's comment describes).
"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
GUIDES = sorted((ROOT / "docs" / "guide").glob("*.md"))
TEXT_BLOCK = re.compile(r"^```text\n(.*?)^```", re.S | re.M)
TOML_BLOCK = re.compile(r"^```toml\n# (\S+\.toml)\n(.*?)^```", re.S | re.M)
TIME = re.compile(r"in \d+(?:\.\d+)? s\b")

# DESIGN files the helical guide describes in a comment instead of a block (its comment in brackets)
DESIGNS = {
    # "# [pinion] helix_slope_um = -21.333"
    "slope.toml": 'case = "helical28x45"\nlabel = "helix slope"\n\n[pinion]\nhelix_slope_um = -21.333\n',
    # "# [gear] end reliefs of 16 + 16 mm"
    "beyond.toml": ('case = "helical28x45"\nlabel = "beyond the face"\n\n[gear]\nend_relief_I_um = 5.0\n'
                    'end_relief_I_length_mm = 16.0\nend_relief_II_um = 5.0\nend_relief_II_length_mm = 16.0\n'),
}


def _examples():
    for guide in GUIDES:
        text = guide.read_text(encoding="utf-8")
        tomls = {name: body for name, body in TOML_BLOCK.findall(text)}
        for block in TEXT_BLOCK.findall(text):
            lines = block.rstrip("\n").split("\n")
            # a block may hold several commands, each followed by its output
            cmd, shown = None, []
            for line in lines + ["$ END"]:
                if line.startswith("$ "):
                    if cmd is not None and cmd.startswith("gearmod "):
                        yield pytest.param(guide.name, cmd, shown, tomls, id=f"{guide.stem}: {cmd[:60]}")
                    cmd, shown = line[2:].split("    #", 1)[0].strip(), []
                else:
                    shown.append(line)


EXAMPLES = list(_examples())


def _matches(shown: list[str], actual: list[str]) -> str | None:
    """None when ``shown`` (with ``...`` elisions) is a faithful excerpt of ``actual``, else the first
    shown line that is not found in order."""
    pos, gap = 0, False
    for want in shown:
        if want.strip() == "...":
            gap = True
            continue
        want = TIME.sub("in <t> s", want.rstrip())
        pattern = re.escape(want[:-3].rstrip()) + ".*" if want.endswith("...") else re.escape(want)
        rx = re.compile(pattern)
        found = None
        for j in range(pos, len(actual)):
            if rx.fullmatch(TIME.sub("in <t> s", actual[j].rstrip())):
                found = j
                break
            if not gap:
                break
        if found is None:
            return want
        pos, gap = found + 1, False
    return None


def test_the_guides_have_worked_outputs():
    assert len(EXAMPLES) >= 6, [e.id for e in EXAMPLES]


@pytest.mark.parametrize(("guide", "cmd", "shown", "tomls"), EXAMPLES)
def test_guide_output_is_what_gearmod_prints(guide, cmd, shown, tomls, tmp_path, monkeypatch, capsys):
    from gearmod.cli import main

    monkeypatch.chdir(tmp_path)
    argv = shlex.split(cmd)[1:]
    for name, body in {**DESIGNS, **tomls}.items():
        if name in argv:
            (tmp_path / name).write_text(body, encoding="utf-8")
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as e:  # argparse errors exit through SystemExit
        code = e.code
    out, err = capsys.readouterr()
    actual = (out + err).splitlines()
    miss = _matches(shown, actual)
    assert miss is None, (f"docs/guide/{guide}: `{cmd}` (exit {code}) does not print\n  {miss!r}\n"
                          "it prints:\n" + "\n".join(actual))
