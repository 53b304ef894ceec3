"""Ctrl-C held back where it must not land: inside Ipopt, which turns it into a failed solve,
and between the renames that swap an output set in (docs/reliability.md)."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager


class Held:
    """Whether a SIGINT came while held (call it); :meth:`forget` drops it."""

    def __init__(self) -> None:
        self.noted = False

    def __call__(self) -> bool:
        return self.noted

    def forget(self) -> None:
        self.noted = False


@contextmanager
def held_interrupts() -> Iterator[Held]:
    """Within the block, SIGINT is only noted (:class:`Held`).

    On leaving, a noted SIGINT is raised as :class:`KeyboardInterrupt`, also in place of an
    exception the block raised (CasADi reports an interrupted solve as an error). Where
    Python's own handler is not the one in place (another thread, an ignored or custom
    SIGINT), the block runs as it is.
    """
    held = Held()
    if (threading.current_thread() is not threading.main_thread()
            or signal.getsignal(signal.SIGINT) is not signal.default_int_handler):
        yield held
        return

    def note(signum, frame) -> None:
        held.noted = True

    signal.signal(signal.SIGINT, note)
    try:
        yield held
    except Exception:
        if held.noted:
            raise KeyboardInterrupt from None
        raise
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if held.noted:
        raise KeyboardInterrupt
