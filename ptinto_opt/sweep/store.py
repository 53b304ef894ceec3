"""A sweep directory as a resumable store (not a one-unit output set like a run's --out).

``sweep.json`` holds the sweep's options; ``sweep.csv`` its header and one line per
finished row, each appended whole (one ``write`` of the line, then ``fsync``) as its run
ends. On a rerun with the same options the rows found are kept and only the others run;
a last line without its newline (a kill mid-write) or any line that is not a row of this
sweep is dropped, and rows with status ``error`` (a run that raised, a worker that died)
are run again. When every row is in, sweep.csv is rewritten (atomically) in task order,
so a finished sweep's table does not depend on how or in how many goes it ran. Other
options on an existing sweep are an error unless ``restart``. The directory is locked
(``flock``) while a sweep writes to it.
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

from ptinto_opt.errors import SweepError
from ptinto_opt.fileio import atomic_write_text, read_input_bytes
from ptinto_opt.input_limits import MAX_SWEEP_CSV_BYTES, MAX_SWEEP_JSON_BYTES
from ptinto_opt.jsonio import read_json
from ptinto_opt.sweep.row import COLUMNS, ERROR, STATUSES, row_key
from ptinto_opt.sweep.tasks import NO_LOADS, SweepOptions, Task

try:
    import fcntl
except ImportError:  # not POSIX: no lock
    fcntl = None

SWEEP_JSON, SWEEP_CSV = "sweep.json", "sweep.csv"
REPORT_FILES = ("summary.md", "success.png", "time.png")
FORMAT = "ptinto-opt sweep 1"
HEADER = ",".join(COLUMNS)


def row_line(row: dict) -> str:
    """``row`` as one line of sweep.csv, newline included."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([row[c] for c in COLUMNS])
    return buf.getvalue()


def table_text(rows: list[dict]) -> str:
    return HEADER + "\n" + "".join(row_line(r) for r in rows)


class SweepStore:
    """The sweep directory ``out`` for ``options``: read and checked on construction
    (nothing written), opened for writing by :meth:`open`.

    Attributes:
        kept: the finished rows found, by task key (empty for a new or restarted sweep).
        dropped: lines of sweep.csv that were not whole rows of this sweep.
        retried: rows with status error found, to be run again.
    """

    def __init__(self, out: Path, options: SweepOptions, restart: bool = False) -> None:
        self.out, self.options, self.restart = Path(out), options, restart
        self.tasks = options.tasks()
        self._lock_fd: int | None = None
        self._fd: int | None = None
        self.kept: dict[tuple, dict] = {}
        self.dropped = self.retried = 0
        self.exists = False
        if self.out.exists():
            self._lock()  # another sweep writing here must not change it under us
            try:
                self._read()
            except BaseException:
                self.close()
                raise

    @property
    def todo(self) -> list[Task]:
        """The tasks whose rows are not in the store yet, in task order."""
        return [t for t in self.tasks if t.key not in self.kept]

    # --- reading -----------------------------------------------------------------------

    def _read(self) -> None:
        if not self.out.is_dir():
            raise SweepError(f"--out {self.out}: exists and is not a directory")
        meta = self.out / SWEEP_JSON
        if not meta.exists():
            if any(os.scandir(self.out)):
                raise SweepError(f"--out {self.out}: holds files but no {SWEEP_JSON}, so it "
                                 "is not a sweep; give a new or empty directory")
            return
        self.exists = True
        try:
            found = read_json(meta, "sweep record", SweepError, MAX_SWEEP_JSON_BYTES)
            same = found.pop("format") == FORMAT and found == self.options.as_json()
        except (SweepError, KeyError, AttributeError, TypeError):
            found, same = None, False
        if self.restart:
            return
        if found is None:
            raise SweepError(f"--out {self.out}: {SWEEP_JSON} is not a sweep's record (made "
                             "by another version?); give --restart to start it again")
        if not same:
            raise SweepError(f"--out {self.out}: holds another sweep ({_describe(found)}); "
                             "give the same options to resume it, or --restart to replace "
                             "it")
        self._read_rows()

    def _read_rows(self) -> None:
        path = self.out / SWEEP_CSV
        if not path.exists():
            return
        lines = read_input_bytes(path, "sweep table", SweepError,
                                 MAX_SWEEP_CSV_BYTES).split(b"\n")
        if lines.pop():  # the last line has no newline: cut off by a kill
            self.dropped += 1
        if not lines:
            return
        if lines[0].decode("utf-8", "replace") != HEADER:
            raise SweepError(f"{path}: its header is not {HEADER!r}; give --restart to "
                             "start the sweep again")
        wanted = {t.key for t in self.tasks}
        for raw in lines[1:]:
            row = _parse(raw)
            key = None if row is None else row_key(row)
            if (row is None or key not in wanted or key in self.kept
                    or row["family"] != self.options.family):
                self.dropped += 1
            elif row["status"] == ERROR:
                self.retried += 1
            else:
                self.kept[key] = row

    # --- writing -----------------------------------------------------------------------

    def open(self) -> None:
        """Create or take over the directory: sweep.json written, sweep.csv holding the
        kept rows only, ready for :meth:`add`."""
        if self._lock_fd is None:
            self.out.mkdir(parents=True, exist_ok=True)
            self._lock()
            self._read()  # as it is now that it is ours
        if self.restart:
            for name in (SWEEP_CSV, *REPORT_FILES):
                (self.out / name).unlink(missing_ok=True)
        record = {"format": FORMAT, **self.options.as_json()}
        atomic_write_text(self.out / SWEEP_JSON, json.dumps(record, indent=2) + "\n")
        self._rewrite(list(self.kept.values()))
        self._fd = os.open(self.out / SWEEP_CSV, os.O_WRONLY | os.O_APPEND)

    def add(self, row: dict) -> None:
        """Append ``row`` whole and make it durable."""
        data = row_line(row).encode("utf-8")
        written = os.write(self._fd, data)
        if written != len(data):
            raise OSError(f"wrote {written} of {len(data)} bytes", str(self.out / SWEEP_CSV))
        os.fsync(self._fd)

    def finish(self, rows: dict[tuple, dict]) -> list[dict]:
        """Every row, in task order, written as the final sweep.csv; returned."""
        ordered = [rows[t.key] for t in self.tasks]
        self._close_csv()
        self._rewrite(ordered)
        return ordered

    def _rewrite(self, rows: list[dict]) -> None:
        order = {t.key: k for k, t in enumerate(self.tasks)}
        rows = sorted(rows, key=lambda r: order[row_key(r)])
        atomic_write_text(self.out / SWEEP_CSV, table_text(rows))

    def _lock(self) -> None:
        fd = os.open(self.out, os.O_RDONLY)
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise SweepError(f"--out {self.out}: another sweep is writing to it") from None
        self._lock_fd = fd

    def _close_csv(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def close(self) -> None:
        """Close sweep.csv and release the directory."""
        self._close_csv()
        if self._lock_fd is not None:
            os.close(self._lock_fd)  # releases the lock
            self._lock_fd = None


def _parse(raw: bytes) -> dict | None:
    """A line of sweep.csv as a row, or None if it is not one."""
    try:
        cells = next(csv.reader([raw.decode("utf-8")]), [])
    except (UnicodeDecodeError, csv.Error):
        return None
    if len(cells) != len(COLUMNS):
        return None
    row = dict(zip(COLUMNS, cells, strict=True))
    return row if row["status"] in STATUSES else None


def _describe(found: dict) -> str:
    try:
        given = found.get("loads")
        loads = NO_LOADS if given is None else (given["payload_kg"],
                                                tuple(given["payload_at_m"]), given["mu"])
        return SweepOptions(found["family"], tuple(found["values"]), found["seeds"],
                            tuple(found["methods"]), loads).describe()
    except (KeyError, TypeError):
        return "other options"
