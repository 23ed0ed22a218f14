"""``gearmod-cli`` directive: the command-line reference generated from ``gearmod.cli.build_parser()``.

Every sub-command gets a section with its usage line, its help text and a table of its options
(flags, value, default, choices, help), read from the real argparse parser, so the reference
cannot drift from the code. The JSON keys stay documented in prose in docs/contract.md.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from docutils import nodes
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, tuple[argparse.ArgumentParser, str]]:
    out = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help or "" for a in action._choices_actions}
            for name, sub in action.choices.items():
                out[name] = (sub, helps.get(name, ""))
    return out


def _row(cells) -> nodes.row:
    row = nodes.row()
    for c in cells:
        entry = nodes.entry()
        entry += c if isinstance(c, nodes.Node) else nodes.paragraph("", str(c))
        row += entry
    return row


def _table(header, rows, widths) -> nodes.table:
    table = nodes.table(classes=["gearmod-cli-options"])
    group = nodes.tgroup(cols=len(header))
    table += group
    for w in widths:
        group += nodes.colspec(colwidth=w)
    thead = nodes.thead()
    thead += _row(header)
    group += thead
    body = nodes.tbody()
    for r in rows:
        body += _row(r)
    group += body
    return table


def _literal(text: str) -> nodes.paragraph:
    return nodes.paragraph("", "", nodes.literal(text, text)) if text else nodes.paragraph("", "")


def _default(action: argparse.Action) -> str:
    d = action.default
    if d is None or d is argparse.SUPPRESS or isinstance(action, (argparse._StoreTrueAction,
                                                                  argparse._StoreFalseAction)):
        return ""
    return repr(d) if isinstance(d, str) else str(d)


def _option_rows(parser: argparse.ArgumentParser):
    rows = []
    for a in parser._actions:
        if isinstance(a, (argparse._HelpAction, argparse._SubParsersAction)) or a.help is argparse.SUPPRESS:
            continue
        flags = ", ".join(a.option_strings) if a.option_strings else a.dest.upper()
        if a.nargs == 0:
            value = ""
        else:
            value = a.metavar if isinstance(a.metavar, str) else (a.dest.upper() if a.option_strings else "")
            if a.nargs in ("?", "*"):
                value = f"[{value}]"
        choices = ", ".join(str(c) for c in a.choices) if a.choices else ""
        help_text = (a.help or "") % {"default": a.default, "prog": parser.prog} if a.help else ""
        if a.option_strings and getattr(a, "required", False):
            help_text = f"(required) {help_text}"
        rows.append([_literal(flags), _literal(value), _literal(_default(a)), _literal(choices),
                     nodes.paragraph("", help_text)])
    return rows


class GearmodCli(SphinxDirective):
    """``{gearmod-cli}`` (the global options) or ``{gearmod-cli} COMMAND`` (one sub-command).

    The global form also checks that the page has a ``{gearmod-cli} COMMAND`` for every
    sub-command of the parser (a warning, an error under ``-W``, names the missing ones), so a new
    command cannot be left out of the reference.
    """

    has_content = False
    optional_arguments = 1

    def run(self):
        from gearmod.cli import build_parser

        parser = build_parser()
        parser.prog = "gearmod"
        subs = _subcommands(parser)
        header = ["option", "value", "default", "choices", "meaning"]
        widths = [18, 8, 8, 12, 40]
        if not self.arguments:
            source = Path(self.state.document.current_source).read_text(encoding="utf-8")
            documented = set(re.findall(r"\{gearmod-cli\}[ \t]+([\w-]+)", source))
            missing = sorted(set(subs) - documented)
            if missing:
                logger.warning("gearmod-cli: sub-commands without a section on this page: %s", ", ".join(missing),
                               location=(self.env.docname, self.lineno))
            return [nodes.literal_block("", parser.format_usage().strip(), language="text"),
                    _table(header, _option_rows(parser), widths)]
        name = self.arguments[0]
        if name not in subs:
            logger.warning("gearmod-cli: no sub-command %r in gearmod.cli.build_parser()", name,
                           location=(self.env.docname, self.lineno))
            return []
        sub, help_text = subs[name]
        sub.prog = f"gearmod {name}"
        out = []
        if help_text:
            out.append(nodes.paragraph("", help_text[:1].upper() + help_text[1:] + "."))
        out.append(nodes.literal_block("", sub.format_usage().strip(), language="text"))
        rows = _option_rows(sub)
        if rows:
            out.append(_table(header, rows, widths))
        return out


def setup(app):
    app.add_directive("gearmod-cli", GearmodCli)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
