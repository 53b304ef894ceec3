"""The ``ptinto-opt`` command: :mod:`.main` parses and dispatches, :mod:`.options` holds the
shared options and output, and each command has its own module."""

from ptinto_opt.cli.main import build_parser, main

__all__ = ["build_parser", "main"]
