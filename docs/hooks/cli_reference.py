"""An MkDocs hook: the CLI reference, generated from the ``ptinto-opt`` argument parser.

``docs/cli.md`` holds the line ``<!-- cli-reference -->``; on every build this hook replaces
it with each subcommand's usage and options, read from the parser that
``ptinto_opt.cli.build_parser()`` returns. Nothing of the reference is written by hand.
"""

from __future__ import annotations

import argparse

MARKER = "<!-- cli-reference -->"
WIDTH = 88  # usage lines wrapped as on an 88-column terminal, the same on every machine


def subcommands(parser: argparse.ArgumentParser) -> dict[str, tuple[str, argparse.ArgumentParser]]:
    """Each subcommand of ``parser``: name -> (its one-line help, its parser), in order."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {choice.dest: choice.help or "" for choice in action._choices_actions}
            return {name: (helps.get(name, ""), sub) for name, sub in action.choices.items()}
    return {}


def usage(parser: argparse.ArgumentParser) -> str:
    """The usage text of ``parser``, wrapped at :data:`WIDTH` columns."""
    formatter = argparse.HelpFormatter(parser.prog, width=WIDTH)
    formatter.add_usage(parser.usage, parser._actions, parser._mutually_exclusive_groups)
    return formatter.format_help().strip()


def cell(text: str) -> str:
    """``text`` made safe for one cell of a Markdown table."""
    return " ".join(text.split()).replace("|", "\\|")


def options_table(parser: argparse.ArgumentParser) -> list[str]:
    """A Markdown table of the arguments and options of ``parser`` (``--help`` left out)."""
    rows = ["| argument | value | default | description |", "|---|---|---|---|"]
    for action in parser._actions:
        if isinstance(action, argparse._HelpAction) or action.help == argparse.SUPPRESS:
            continue
        names = ", ".join(f"`{o}`" for o in action.option_strings) or f"`{action.dest}`"
        if action.required and action.option_strings:
            names += " (required)"
        if action.choices is not None:
            value = " \\| ".join(f"`{c}`" for c in action.choices)
        elif action.nargs == 0:
            value = ""
        else:
            value = f"`{action.metavar or action.dest.upper()}`"
        default = action.default
        shown = "" if default in (None, False) or not action.option_strings else f"`{default}`"
        rows.append(f"| {names} | {value} | {cell(shown)} | {cell(action.help or '')} |")
    return rows


def reference(parser: argparse.ArgumentParser) -> str:
    """The CLI reference in Markdown: one section per subcommand of ``parser``."""
    lines = ["```text", usage(parser), "```", ""]
    for name, (summary, sub) in subcommands(parser).items():
        lines += [f"## `{parser.prog} {name}`", "", f"{summary[:1].upper()}{summary[1:]}.", ""]
        lines += ["```text", usage(sub), "```", ""]
        lines += options_table(sub) + [""]
    return "\n".join(lines)


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Replace :data:`MARKER` in ``docs/cli.md`` with the generated reference."""
    if MARKER not in markdown:
        return markdown
    from ptinto_opt.cli import build_parser

    return markdown.replace(MARKER, reference(build_parser()))
