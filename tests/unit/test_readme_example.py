"""The README's Python example runs as written (a doctest of its ``python`` block, outputs compared)."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def test_readme_python_example_runs_as_written(tmp_path, monkeypatch):
    blocks = BLOCK.findall((ROOT / "README.md").read_text(encoding="utf-8"))
    examples = [b for b in blocks if ">>>" in b]
    assert examples, "README.md has no Python example"
    monkeypatch.chdir(tmp_path)  # the example writes best_design.toml in the working directory
    parser, runner = doctest.DocTestParser(), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for i, text in enumerate(examples):
        test = parser.get_doctest(text, {}, f"README.md python block {i + 1}", str(ROOT / "README.md"), 0)
        runner.run(test)
    res = runner.summarize(verbose=False)
    assert res.attempted >= 8 and res.failed == 0
    assert (tmp_path / "best_design.toml").is_file()  # the example's DESIGN file was written


def test_readme_ci_command_blocks_are_kept():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for marker in ("<!-- ci:main-job -->", "<!-- ci:tests -->"):
        assert text.count(marker) == 1
        after = text.split(marker, 1)[1].lstrip("\n")
        assert after.startswith("```bash\n")
