"""The on-disk cache of compiled evaluations and when a library in it is trusted.

A library is loaded only from a cache directory owned by the user and writable by nobody
else, only if the library and its digest record (``STEM.sha256``, written atomically after
a successful build) pass the same test, and only if the library's bytes hash to the
recorded digest. The bytes are hashed before the loader sees the file, so a truncated or
altered library is rebuilt instead of crashing the process, and a planted one never runs.
Builds go to fresh file names: a file another process may have mapped is never rewritten.
Each library is verified once per process. Builds run in directories named for their
process; the first use of a cache in a process removes those of processes that are gone.
The rules: docs/reliability.md.
"""

from __future__ import annotations

import errno
import hashlib
import os
import re
import shutil
import stat
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

_DIRS: dict[Path, Path | None] = {}  # each cache directory's real path, None if refused
_VERIFIED: dict[Path, Path] = {}  # per stem, the library verified or built in this process
_SLOW = "the optimiser uses interpreted evaluations (slower)"
# A build directory without its owner in its name is left alone for this long [s], far
# beyond a compile's limit (evals.py: 15 min).
UNOWNED_BUILD_AGE_S = 86400.0
_BUILD = re.compile(r"\.(\d+)-(\d+)\.\w+\.build$")  # NAME-KEY.PID-START.RANDOM.build


def cache_dir() -> Path:
    env = os.environ.get("PTINTO_OPT_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    return Path(base) / "ptinto-opt"


def untrusted(st: os.stat_result) -> str | None:
    """Why a file or directory with status ``st`` must not be trusted, or None."""
    if st.st_uid != os.geteuid():
        return f"is owned by uid {st.st_uid}, not by you (uid {os.geteuid()})"
    by = [who for who, bit in (("group", stat.S_IWGRP), ("others", stat.S_IWOTH))
          if st.st_mode & bit]
    return f"is writable by {' and '.join(by)}" if by else None


def usable_dir(path: Path) -> Path | None:
    """The real path of ``path`` (created 0700 if missing) if compiled evaluations may be
    cached there, else None; the first refusal of each directory in a process is one
    warning. The real path: a symbolic link on the way cannot be turned elsewhere later."""
    if path not in _DIRS:
        refused = _dir_problem(path)
        _DIRS[path] = None if refused else Path(os.path.realpath(path))
        if refused:
            warnings.warn(f"not using the compiled-evaluation cache {path}: it {refused}; "
                          f"{_SLOW}", stacklevel=3)
        else:
            remove_dead_builds(_DIRS[path])
    return _DIRS[path]


def _started(pid: int) -> int:
    """When process ``pid`` started (clock ticks after boot, Linux), 0 where unknown."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            fields = fh.read().rpartition(b")")[2].split()
        return int(fields[19])  # field 22 of stat(5); 20 after the name
    except (OSError, ValueError, IndexError):
        return 0


def build_dir(stem: Path) -> Path:
    """A fresh private directory next to ``stem`` for one build, named for this process
    (``NAME-KEY.PID-START.RANDOM.build``), so that a later run can tell whether the
    process that made it is gone (killed mid-compile, it cannot remove it)."""
    owner = f"{os.getpid()}-{_started(os.getpid())}"
    return Path(tempfile.mkdtemp(prefix=f"{stem.name}.{owner}.", suffix=".build",
                                 dir=stem.parent))


def _gone(pid: int, started: int) -> bool:
    """Whether the process ``pid`` that started at ``started`` (0: unknown) has ended; a
    process id in use again by a later process counts as ended."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:  # alive, another user's
        return False
    now = _started(pid)
    return bool(started and now and now != started)


def remove_dead_builds(cache: Path) -> list[Path]:
    """Remove the build directories in ``cache`` of processes that have ended, and those
    without an owner in their name once older than :data:`UNOWNED_BUILD_AGE_S`; never one
    whose process is alive. Returns those removed."""
    removed = []
    try:
        entries = list(os.scandir(cache))
    except OSError:
        return removed
    for entry in entries:
        if not (entry.name.endswith(".build") and entry.is_dir(follow_symlinks=False)):
            continue
        owner = _BUILD.search(entry.name)
        try:
            dead = (_gone(int(owner[1]), int(owner[2])) if owner else
                    time.time() - entry.stat(follow_symlinks=False).st_mtime
                    > UNOWNED_BUILD_AGE_S)
        except OSError:  # removed meanwhile
            continue
        if dead:
            shutil.rmtree(entry.path, ignore_errors=True)
            removed.append(Path(entry.path))
    return removed


def _dir_problem(path: Path) -> str | None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.mkdir(mode=0o700)
        os.chmod(path, 0o700)  # the mode above is cut by the umask, not raised
    except FileExistsError:
        pass
    except OSError as exc:
        return f"cannot be created ({exc.strerror})"
    try:
        st = os.stat(path)
    except OSError as exc:
        return f"cannot be read ({exc.strerror})"
    return "is not a directory" if not stat.S_ISDIR(st.st_mode) else untrusted(st)


@dataclass(frozen=True)
class Found:
    """What the cache holds for a stem: ``lib``, a verified library to load; else whether
    to build one (``rebuild``; False: a file in the way is not ours, interpreted
    evaluations instead)."""

    lib: Path | None = None
    rebuild: bool = True


def record_of(stem: Path) -> Path:
    return stem.with_name(stem.name + ".sha256")


def lookup(stem: Path) -> Found:
    """The verified library of ``stem`` (``DIR/NAME-KEY``) in a usable directory, with a
    warning for anything found damaged or untrusted."""
    if stem in _VERIFIED:
        return Found(_VERIFIED[stem])
    record = record_of(stem)
    text, refused = _read(record, 4096)
    if refused is not None:
        warnings.warn(f"not loading {record}: it {refused}; {_SLOW}", stacklevel=3)
        return Found(rebuild=False)
    if text is None:  # never built (or built by a version without digests)
        return Found()
    match = re.fullmatch(rf"([0-9a-f]{{64}})  ({re.escape(stem.name)}\.\w+\.so)\n",
                         text.decode("ascii", "replace"))
    if match is None:
        warnings.warn(f"the digest record {record} is damaged; rebuilding its library",
                      stacklevel=3)
        return Found()
    lib = stem.with_name(match[2])
    data, refused = _read(lib)
    if refused is not None:
        warnings.warn(f"not loading {lib}: it {refused}; {_SLOW}", stacklevel=3)
        return Found(rebuild=False)
    if data is None:  # removed by hand: simply built again
        return Found()
    if hashlib.sha256(data).hexdigest() != match[1]:
        warnings.warn(f"not loading {lib}: its bytes differ from the digest recorded when it "
                      "was built (damaged or altered); rebuilding it", stacklevel=3)
        lib.unlink(missing_ok=True)  # a process that has it mapped keeps its copy
        return Found()
    _VERIFIED[stem] = lib
    return Found(lib)


def _read(path: Path, limit: int = -1) -> tuple[bytes | None, str | None]:
    """(the bytes of ``path`` or None if it is missing, why it is refused or None); read
    through one descriptor whose owner and mode are checked, so what is checked is what
    is read."""
    try:  # not through a symbolic link, and a FIFO planted here cannot block
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC)
    except FileNotFoundError:
        return None, None
    except OSError as exc:
        return None, ("is a symbolic link" if exc.errno == errno.ELOOP
                      else f"cannot be read ({exc.strerror})")
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            return None, "is not a regular file"
        refused = untrusted(st)
        return (None, refused) if refused else (fh.read(limit), None)


def install(built: Path, stem: Path) -> Path:
    """Move the library ``built`` into the cache under a fresh name next to ``stem`` and
    record its digest; the library's path."""
    digest = hashlib.sha256(built.read_bytes()).hexdigest()
    os.chmod(built, 0o700)  # not group-writable whatever the umask, or it is refused
    fd, name = tempfile.mkstemp(prefix=stem.name + ".", suffix=".so", dir=stem.parent)
    os.close(fd)
    lib = Path(name)
    try:
        os.replace(built, lib)
        _write_atomic(record_of(stem), f"{digest}  {lib.name}\n")
    except BaseException:
        lib.unlink(missing_ok=True)
        raise
    _VERIFIED[stem] = lib
    return lib


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="ascii") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def forget(stem: Path, lib: Path) -> None:
    """Remove ``lib`` (verified, yet unusable) and its record, so that ``stem`` is built
    again; a newer library recorded meanwhile is kept."""
    if _VERIFIED.get(stem) == lib:
        del _VERIFIED[stem]
    record = record_of(stem)
    text, refused = _read(record, 4096)
    if refused is None and text is not None and text.split()[-1:] == [lib.name.encode()]:
        record.unlink(missing_ok=True)
        lib.unlink(missing_ok=True)  # a process that has it mapped keeps its copy


def reset() -> None:
    """Forget which cache directories and libraries this process has checked, as a new
    process starts: each is checked again when next used."""
    _DIRS.clear()
    _VERIFIED.clear()


def load_error(exc: RuntimeError, lib: Path) -> str:
    """The loader's own reason in CasADi's long message (which ends with the misleading
    reason of a search-path candidate that does not exist)."""
    for line in str(exc).splitlines():
        head, _, reason = line.strip().partition(f"{lib}: ")
        if head == "Error code: " and reason:
            return reason
    return "CasADi could not load it"
