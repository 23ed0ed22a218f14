"""A case or DESIGN file saved with a UTF-8 byte-order mark (some Windows editors write one) is read as without it; it
was refused with tomllib's bare "invalid statement"."""

from __future__ import annotations

import gearmod
from gearmod.cli import main


def test_a_byte_order_mark_is_not_content(tmp_path, capsys):
    assert main(["show", "kahraman1997"]) == 0
    text = capsys.readouterr().out
    plain, bom = tmp_path / "k.toml", tmp_path / "kbom.toml"
    plain.write_text(text, encoding="utf-8")
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    assert gearmod.load_case(bom) == gearmod.load_case(plain)
