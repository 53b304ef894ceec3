"""Atomic output files: write to a temporary file beside the target, then rename."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import PtintoError


@contextmanager
def atomic_path(out: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``out`` (same suffix); rename it to ``out`` on success.

    The temporary file keeps ``out``'s suffix so that writers choosing the format from the
    file name (matplotlib, Pillow) pick the right one. On any error it is removed and
    ``out`` is left untouched. The result gets the mode an ordinary ``open()`` would give
    (``mkstemp`` creates files 0600).
    """
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.stem}.", suffix=out.suffix)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, out)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(text)


def read_text_file(path: str | Path, what: str, error: type[PtintoError],
                   max_bytes: int | None = None) -> str:
    """The text of the input file ``path`` (UTF-8, a byte-order mark dropped), or ``error``
    with one line naming it.

    ``what`` names the kind of file in the messages ("terrain file", "movement list").
    ``max_bytes``: a larger file is an error; at most one byte more is read, so an endless
    one (``/dev/zero``) stops at once.
    """
    path = Path(path)
    if not path.exists():
        raise error(f"{path}: {what} not found")
    if path.is_dir():
        raise error(f"{path}: is a directory, not a {what}")
    try:
        with open(path, "rb") as fh:
            data = fh.read(-1 if max_bytes is None else max_bytes + 1)
        if max_bytes is not None and len(data) > max_bytes:
            raise error(f"{path}: {what} larger than the limit of {max_bytes} bytes")
        # As read_text() did: universal newlines.
        return data.decode("utf-8-sig").replace("\r\n", "\n").replace("\r", "\n")
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"{path}: cannot read {what} ({exc})") from None
