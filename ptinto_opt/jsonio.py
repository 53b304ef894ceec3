"""The one reader of the JSON files ptinto-opt reads (a run's summary.json, a sweep's
sweep.json): bounded in size and nesting before anything is parsed (docs/reliability.md,
"Input limits"), every failure one :class:`~ptinto_opt.errors.PtintoError`."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from ptinto_opt.errors import PtintoError
from ptinto_opt.fileio import read_input_bytes
from ptinto_opt.input_limits import MAX_JSON_DEPTH

# A JSON string, escapes included: its brackets are text, not nesting.
_STRING = re.compile(rb'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_OPEN, _CLOSE = np.frombuffer(b"[{", np.uint8), np.frombuffer(b"]}", np.uint8)


def json_depth(data: bytes) -> int:
    """The deepest nesting of arrays and objects in the JSON text ``data``, brackets inside
    strings ignored; found without parsing, so Python's recursion limit plays no part.

    Args:
        data: JSON text (UTF-8 or ASCII).

    Returns:
        The number of brackets open at the deepest point (0 for a bare number or string).
    """
    code = np.frombuffer(_STRING.sub(b'""', data), dtype=np.uint8)
    step = np.isin(code, _OPEN).astype(np.int32) - np.isin(code, _CLOSE)
    return int(np.cumsum(step).max(initial=0))


def parse_json(data: bytes, source: str, what: str, error: type[PtintoError]) -> object:
    """The value of the JSON text ``data``, or ``error`` with one line naming ``source``.

    Args:
        data: the text, UTF-8 (a byte-order mark dropped).
        source: what the messages name (a path).
        what: the kind of file in the messages ("summary", "sweep record").
        error: the :class:`PtintoError` subclass raised.

    Returns:
        The parsed value (a dict, list, str, number, bool or None).
    """
    depth = json_depth(data)
    if depth > MAX_JSON_DEPTH:
        raise error(f"{source}: {what} nests {depth} levels deep, beyond the limit of "
                    f"{MAX_JSON_DEPTH}")
    try:
        return json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError) as exc:  # JSONDecodeError, 4300-digit integers
        raise error(f"{source}: not a readable {what} ({exc})") from None


def read_json(path: str | Path, what: str, error: type[PtintoError], max_bytes: int) -> object:
    """The value of the JSON file ``path``: at most ``max_bytes`` [bytes] are accepted (one
    more is read), then :func:`parse_json`."""
    return parse_json(read_input_bytes(path, what, error, max_bytes), str(path), what, error)
