"""The ``ptinto-opt`` command line: the parser and the dispatch.

Every error the package raises on purpose (:class:`PtintoError`) and every bad argument
becomes one line on stderr and exit code 2; ``check`` exits 1 when an invariant breaks;
Ctrl-C is one line and exit code 130, with --out as it was (docs/reliability.md).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence

from ptinto_opt.cli import (
    animate,
    baseline,
    check,
    compare,
    export,
    plan,
    run,
    show,
    survey,
    sweep,
    view,
)
from ptinto_opt.errors import PtintoError
from ptinto_opt.input_limits import MAX_QUOTED, quote
from ptinto_opt.notices import show_notices

DESCRIPTION = "The ``ptinto-opt`` command line."
# In --help order.
COMMANDS = (baseline, check, view, animate, show, plan, compare, run, sweep, export, survey)


PROG = "ptinto-opt"
# A quoted argument in argparse's own messages ("invalid choice: '...'").
_QUOTED = re.compile(rf"'([^']{{{MAX_QUOTED + 1},}})'")


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are a :class:`PtintoError` (one line, exit 2): the
    command's name, then argparse's message with each argument quoted shortened."""

    def error(self, message: str) -> None:
        command = self.prog.removeprefix(PROG).strip()
        message = _QUOTED.sub(lambda m: quote(m.group(1)), message)
        raise PtintoError(f"{command + ': ' if command else ''}{message} (see {self.prog} "
                          "--help)")

    def parse_args(self, args=None, namespace=None):
        """As argparse's, with unrecognised arguments quoted shortened."""
        found, extra = self.parse_known_args(args, namespace)
        if extra:
            self.error("unrecognized arguments: " + " ".join(
                a if len(a) <= MAX_QUOTED else quote(a) for a in extra))
        return found


def build_parser() -> argparse.ArgumentParser:
    """The ``ptinto-opt`` parser with every command's subparser (the docs' CLI reference is
    generated from it)."""
    parser = Parser(prog=PROG, description=DESCRIPTION)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.register(sub)
    return parser


def _notice(text: str) -> None:
    """A notice on a line of its own, over the pace progress line (drawn with ``\r``)."""
    print(f"\rptinto-opt: {text}", file=sys.stderr, flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ptinto-opt`` with ``argv`` (default ``sys.argv[1:]``); the exit code."""
    try:
        args = build_parser().parse_args(argv)
        show_notices(None if getattr(args, "quiet", False) else _notice)
        return int(args.func(args))
    except PtintoError as exc:
        print(f"ptinto-opt: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # stdout closed by a reader (``| head``): nothing to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:  # an output path that cannot be written, a full disk, ...
        where = f": {exc.filename}" if exc.filename else ""
        print(f"ptinto-opt: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ptinto-opt: interrupted", file=sys.stderr)
        return 130
    finally:
        show_notices(None)  # the command's: not for what the process does next
