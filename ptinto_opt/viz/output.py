"""Atomic figure output (through :func:`ptinto_opt.fileio.atomic_path`)."""

from __future__ import annotations

from pathlib import Path

from ptinto_opt.fileio import atomic_path


def save_figure(fig, out: str | Path, dpi: int = 110) -> Path:
    """Save a matplotlib figure as PNG atomically; returns ``out``."""
    out = Path(out)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, format="png", dpi=dpi)
    return out
