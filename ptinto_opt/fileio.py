"""Atomic outputs: a file through a temporary file beside it, a run's output set through a
temporary directory beside it that is swapped in as a unit (docs/reliability.md)."""

from __future__ import annotations

import errno
import os
import re
import secrets
import shutil
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, suppress
from fnmatch import fnmatchcase
from pathlib import Path, PurePosixPath

from ptinto_opt.errors import PtintoError
from ptinto_opt.interrupts import held_interrupts


def _hidden(target: Path, kind: str, suffix: str = "") -> Path:
    """A fresh hidden sibling of ``target`` tagged with ``kind`` and this process's id."""
    stem = target.name[:len(target.name) - len(suffix)] if suffix else target.name
    return target.with_name(f".{stem}.{kind}-{os.getpid()}-{secrets.token_hex(4)}{suffix}")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def _leftovers(target: Path, kind: str, suffix: str = "") -> list[Path]:
    """Hidden siblings of ``target`` tagged ``kind`` whose process has ended."""
    stem = target.name[:len(target.name) - len(suffix)] if suffix else target.name
    pattern = re.compile(rf"\.{re.escape(stem)}\.{kind}-(\d+)-[0-9a-f]{{8}}{re.escape(suffix)}")
    try:
        entries = list(os.scandir(target.parent))
    except (FileNotFoundError, NotADirectoryError):
        return []
    found = []
    for entry in entries:
        m = pattern.fullmatch(entry.name)
        if m and not _alive(int(m.group(1))):
            found.append(Path(entry.path))
    return found


def _naming(exc: OSError, tmp: Path, out: Path) -> OSError:
    """``exc`` naming ``out`` where it named the temporary ``tmp`` (or a file in it) or no
    file at all (a full disk while writing): the user asked for ``out``."""
    if exc.filename is None:
        return OSError(exc.errno, exc.strerror or str(exc), str(out))
    rel = os.path.relpath(os.path.abspath(exc.filename), os.path.abspath(tmp))
    if rel == os.pardir or rel.startswith(os.pardir + os.sep):
        return exc
    return OSError(exc.errno, exc.strerror, str(out if rel == os.curdir else out / rel))


@contextmanager
def atomic_path(out: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``out`` (same suffix); rename it to ``out`` on success.

    The temporary file keeps ``out``'s suffix so that writers choosing the format from the
    file name (matplotlib, Pillow) pick the right one. On any error it is removed, ``out``
    is left untouched and an :class:`OSError` names ``out``, not the temporary file.
    Temporaries of ``out`` left by killed processes are removed first.
    """
    out = Path(out)
    if out.is_dir():
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(out))
    out.parent.mkdir(parents=True, exist_ok=True)
    for stale in _leftovers(out, "tmp", out.suffix):
        stale.unlink(missing_ok=True)
    tmp = _hidden(out, "tmp", out.suffix)
    try:
        os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))  # mode as open()
        yield tmp
        os.replace(tmp, out)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise _naming(exc, tmp, out) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(text)


# --- output sets -----------------------------------------------------------------------

def _real(out: str | Path) -> Path:
    """The directory ``out`` stands for: absolute, through a symlink at ``out`` itself."""
    out = Path(os.path.abspath(out))
    return out.resolve() if out.is_symlink() else out


def _patterns(names: Sequence[str]) -> list[tuple[str, ...]]:
    """``names`` as path parts, with the hidden temporaries :func:`atomic_path` makes."""
    found = []
    for name in names:
        parts = PurePosixPath(name).parts
        stem, dot, suffix = parts[-1].rpartition(".")
        hidden = f".{stem}.tmp-*.{suffix}" if dot else f".{parts[-1]}.tmp-*"
        found += [parts, parts[:-1] + (hidden,)]
    return found


def _matches(parts: tuple[str, ...], pattern: tuple[str, ...]) -> bool:
    return all(fnmatchcase(a, b) for a, b in zip(parts, pattern, strict=False))


def foreign_entry(out: str | Path, names: Sequence[str]) -> Path | None:
    """The first entry of directory ``out`` that none of ``names`` (glob patterns of paths
    relative to ``out``, such as ``*/summary.json``) allows, or None."""
    patterns = _patterns(names)
    out = Path(out)
    pending: list[tuple[str, ...]] = [()]
    while pending:  # level by level, so a large foreign tree stops at its first entry
        rel = pending.pop()
        for entry in sorted(os.scandir(out.joinpath(*rel)), key=lambda e: e.name):
            parts = rel + (entry.name,)
            if entry.is_dir(follow_symlinks=False):
                if any(len(p) > len(parts) and _matches(parts, p) for p in patterns):
                    pending.append(parts)
                    continue
            elif any(len(p) == len(parts) and _matches(parts, p) for p in patterns):
                continue
            return Path(*parts)
    return None


def check_output_dir(out: str | Path, names: Sequence[str]) -> None:
    """Refuse (:class:`PtintoError`) an ``out`` that an output set may not replace.

    ``out`` must not exist yet, or be a directory that holds nothing but ``names`` (what
    ptinto-opt writes there): replacing it deletes whatever it holds.
    """
    given = Path(out)
    real = _real(out)
    if not os.path.lexists(real):
        return
    if not real.is_dir():
        raise PtintoError(f"{given}: exists and is not a directory")
    cwd = Path.cwd()
    if real == cwd or real in cwd.parents:
        raise PtintoError(f"{given}: is the current directory or holds it, and would be "
                          "replaced as a whole; give a directory below it")
    foreign = foreign_entry(real, names)
    if foreign is not None:
        raise PtintoError(f"{given}: holds {foreign}, which ptinto-opt does not write there; "
                          "the directory is replaced as a whole, so give a new or empty one "
                          "(or move that file)")


def recover_output_dir(out: str | Path) -> None:
    """Undo what a killed swap of ``out`` left behind: the previous set is put back where
    ``out`` is missing, and temporary directories of ended processes are removed."""
    out = _real(out)
    olds = _leftovers(out, "old")
    if olds and not os.path.lexists(out):
        last = max(olds, key=lambda p: p.stat().st_ctime)
        olds.remove(last)
        with suppress(FileNotFoundError):  # another process put it back first
            os.rename(last, out)
    for path in olds + _leftovers(out, "tmp"):
        shutil.rmtree(path, ignore_errors=True)


def _swap_in(stage: Path, out: Path) -> None:
    """Put the complete set ``stage`` at ``out``, the previous ``out`` removed after.

    A Ctrl-C before the new set is in place puts the previous one back (and is raised); one
    while the previous set is removed comes after the run's outputs are complete, and is
    dropped.
    """
    old = None
    with held_interrupts() as interrupted:
        if os.path.lexists(out):
            old = _hidden(out, "old")
            os.rename(out, old)
        try:
            os.rename(stage, out)
        except BaseException:
            if old is not None:
                os.rename(old, out)
            raise
        if interrupted():
            os.rename(out, stage)
            if old is not None:
                os.rename(old, out)
            return
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        interrupted.forget()


@contextmanager
def output_set(out: str | Path, names: Sequence[str]) -> Iterator[Path]:
    """Yield a new empty directory to write the output set of directory ``out`` into.

    When the block ends without an error the directory replaces ``out`` as a unit;
    otherwise (an error, Ctrl-C) it is removed and ``out`` is left as it was. ``names``
    are the files ``out`` may hold (:func:`check_output_dir`). What a killed earlier swap
    left is recovered first (:func:`recover_output_dir`). An :class:`OSError` names the
    file in ``out``, not in the temporary directory.
    """
    given = Path(out)
    real = _real(out)
    recover_output_dir(real)
    check_output_dir(given, names)
    real.parent.mkdir(parents=True, exist_ok=True)
    stage = _hidden(real, "tmp")
    os.mkdir(stage)
    try:
        try:
            yield stage
            _swap_in(stage, real)
        except OSError as exc:
            raise _naming(exc, stage, given) from None
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise


def read_input_bytes(path: str | Path, what: str, error: type[PtintoError],
                     max_bytes: int | None = None) -> bytes:
    """The bytes of the input file ``path``, or ``error`` with one line naming it.

    Args:
        path: the file.
        what: the kind of file in the messages ("terrain file", "summary").
        error: the :class:`PtintoError` subclass raised.
        max_bytes: a larger file is an error [bytes]; at most one byte more is read, so an
            endless one (``/dev/zero``) stops at once.

    Returns:
        The file's bytes, at most ``max_bytes`` of them.
    """
    path = Path(path)
    if not path.exists():
        raise error(f"{path}: {what} not found")
    if path.is_dir():
        raise error(f"{path}: is a directory, not a {what}")
    try:
        with open(path, "rb") as fh:
            data = fh.read(-1 if max_bytes is None else max_bytes + 1)
    except OSError as exc:
        raise error(f"{path}: cannot read {what} ({exc})") from None
    if max_bytes is not None and len(data) > max_bytes:
        raise error(f"{path}: {what} larger than the limit of {max_bytes} bytes")
    return data


def read_text_file(path: str | Path, what: str, error: type[PtintoError],
                   max_bytes: int | None = None) -> str:
    """The text of the input file ``path`` (UTF-8, a byte-order mark dropped, universal
    newlines), or ``error`` with one line naming it; the arguments are
    :func:`read_input_bytes`'s."""
    data = read_input_bytes(path, what, error, max_bytes)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: cannot read {what} ({exc})") from None
    return text.replace("\r\n", "\n").replace("\r", "\n")
