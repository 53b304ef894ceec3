"""Atomic output: draw to a temporary file in the target's directory, then rename."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(out: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``out`` (same suffix); rename it to ``out`` on success.

    The temporary file keeps ``out``'s suffix so that writers choosing the format from the
    file name (matplotlib, Pillow) pick the right one. On any error it is removed and
    ``out`` is left untouched.
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.stem}.", suffix=out.suffix)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, out)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def save_figure(fig, out: str | Path, dpi: int = 110) -> Path:
    """Save a matplotlib figure as PNG atomically; returns ``out``."""
    out = Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return out
