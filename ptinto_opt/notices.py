"""Notices of long phases that report no progress of their own (the optimiser waiting for
a compiler), shown where the command line says (stderr, unless ``--quiet``); a library
user sees none unless it asks with :func:`show_notices`."""

from __future__ import annotations

from collections.abc import Callable

_SHOW: list[Callable[[str], None]] = []  # where notices go; empty: nowhere


def show_notices(show: Callable[[str], None] | None) -> None:
    """Send every later notice to ``show`` (one line of text, without its newline), or
    nowhere with None."""
    _SHOW.clear()
    if show is not None:
        _SHOW.append(show)


def notice(text: str) -> None:
    """Tell the user ``text`` (a one-line notice), where :func:`show_notices` says."""
    for show in _SHOW:
        show(text)
