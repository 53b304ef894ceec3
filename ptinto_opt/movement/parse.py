"""Movement lists as text: one frozen :class:`Command` a line, and the parser.

The format and its errors are documented in ``docs/movement-lists.md``. Every mistake is a
:class:`MovementListError` ``"SOURCE:LINE: message"``, raised before anything is computed.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

from ptinto_opt.errors import MovementListError
from ptinto_opt.input_limits import MAX_COORD_M, MAX_PACES, count_digits, quote

# --- commands ------------------------------------------------------------------------


@dataclass(frozen=True)
class Command:
    """One line of a movement list: where it is (``source``, 1-based ``line``)."""

    source: str
    line: int
    name: ClassVar[str] = ""

    @property
    def where(self) -> str:
        return f"{self.source}:{self.line}"


@dataclass(frozen=True)
class Walk(Command):
    """``walk N``: N optimiser paces."""

    paces: int
    name: ClassVar[str] = "walk"


@dataclass(frozen=True)
class Baseline(Command):
    """``baseline N [lift=CM]``: N paces of the paper's method."""

    paces: int
    lift_cm: float | None = None
    name: ClassVar[str] = "baseline"


@dataclass(frozen=True)
class Raise(Command):
    """``raise [lift=CM]``: begin a pace and raise its swing tripod (baseline section 1)."""

    lift_cm: float | None = None
    name: ClassVar[str] = "raise"


@dataclass(frozen=True)
class Progress(Command):
    """``progress``: baseline section 2 on the lifted tripod."""

    name: ClassVar[str] = "progress"


@dataclass(frozen=True)
class Lower(Command):
    """``lower``: baseline section 3 on the lifted tripod."""

    name: ClassVar[str] = "lower"


@dataclass(frozen=True)
class Angles(Command):
    """``angles``: baseline section 4 (body parallel to the next stance tripod)."""

    name: ClassVar[str] = "angles"


@dataclass(frozen=True)
class Height(Command):
    """``height``: baseline section 5 (mean local foot z to -H)."""

    name: ClassVar[str] = "height"


@dataclass(frozen=True)
class PlanTo(Command):
    """``plan-to X``: optimiser paces until the body centre x >= X [m]."""

    x_m: float
    name: ClassVar[str] = "plan-to"


@dataclass(frozen=True)
class Rotate(Command):
    """``rotate A [lift=CM]``: turn in place by A degrees, counter-clockwise positive, in
    rotating paces of the paper's method (PTINTO.md section 7)."""

    angle_deg: float
    lift_cm: float | None = None
    name: ClassVar[str] = "rotate"


@dataclass(frozen=True)
class Turn(Command):
    """``turn A``: turn in place by A degrees, counter-clockwise positive, in optimiser
    paces."""

    angle_deg: float
    name: ClassVar[str] = "turn"


@dataclass(frozen=True)
class WalkTo(Command):
    """``walk-to X Y [H]``: optimiser paces until the body centre is within 25 cm of the
    point (X, Y) [m] and, with a heading H [deg], within 5 deg of it (PTINTO.md section
    7)."""

    x_m: float
    y_m: float
    heading_deg: float | None = None
    name: ClassVar[str] = "walk-to"


USAGE = {
    "walk": "walk N",
    "baseline": "baseline N [lift=CM]",
    "raise": "raise [lift=CM]",
    "progress": "progress",
    "lower": "lower",
    "angles": "angles",
    "height": "height",
    "plan-to": "plan-to X",
    "rotate": "rotate A [lift=CM]",
    "turn": "turn A",
    "walk-to": "walk-to X Y [H]",
}
_CLASSES = {c.name: c for c in (Walk, Baseline, Raise, Progress, Lower, Angles, Height,
                                PlanTo, Rotate, Turn, WalkTo)}
# positional arguments: (least, most)
_POSITIONAL = {"walk": (1, 1), "baseline": (1, 1), "plan-to": (1, 1), "rotate": (1, 1),
               "turn": (1, 1), "walk-to": (2, 3)}
_OPTIONS = {"baseline": ("lift",), "raise": ("lift",), "rotate": ("lift",)}
MAX_ROTATE_DEG = 3600.0  # ten turns: more is surely a typo
MAX_HEADING_DEG = 360.0  # a goal heading, as --start-heading-deg
# ASCII digits only (\d and int() would take "١٠"), as the terrain parser does.
_INT = re.compile(r"\+?[0-9]+\Z")
_FLOAT = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?\Z")


# --- parsing -------------------------------------------------------------------------

def parse_movement_list(text: str, source: str = "<movements>") -> list[Command]:
    """The commands of a movement list (``source`` names it in messages), checked.

    One command a line; ``#`` starts a comment; blank lines are ignored. The sequence is
    checked statically: a tripod is lifted exactly between a ``raise`` and its ``lower``.

    Raises:
        MovementListError: ``"SOURCE:LINE: message"`` for an unknown command, a wrong
            number of arguments, a bad value, a command that cannot run where it stands
            (:func:`check_sequence`), or a list without commands.
    """
    commands: list[Command] = []
    lines = text.removeprefix("\ufeff").splitlines()  # a byte-order mark is no command
    for no, raw in enumerate(lines, start=1):
        words = raw.split("#", 1)[0].split()
        if words:
            commands.append(_parse_line(words[0], words[1:], source, no))
    if not commands:
        raise MovementListError(f"{source}:{max(len(lines), 1)}: the movement list has no "
                                "commands")
    check_sequence(commands)
    return commands


def _parse_line(name: str, args: list[str], source: str, line: int) -> Command:
    def fail(message: str) -> MovementListError:
        return MovementListError(f"{source}:{line}: {message}")

    if name not in _CLASSES:
        raise fail(f"unknown command {quote(name)} (expected one of: {', '.join(USAGE)})")
    usage = USAGE[name]
    positional = [a for a in args if "=" not in a]
    options: dict[str, str] = {}
    for a in args:
        if "=" in a:
            key, value = a.split("=", 1)
            if key not in _OPTIONS.get(name, ()):
                raise fail(f"{name}: unknown option {quote(a)} (usage: {usage})")
            if key in options:
                raise fail(f"{name}: option {key} given twice")
            options[key] = value
    least, most = _POSITIONAL.get(name, (0, 0))
    if not least <= len(positional) <= most:
        want = f"{least}" if least == most else f"{least} or {most}"
        s = "" if want == "1" else "s"
        raise fail(f"{name} takes {want} argument{s} (usage: {usage}), got "
                   f"{len(positional)}")
    fields: dict = {}
    if name in ("walk", "baseline"):
        tok = positional[0]
        # Digits counted before int(), which refuses more than 4300.
        if (not _INT.match(tok) or count_digits(tok) > len(str(MAX_PACES))
                or not 1 <= int(tok) <= MAX_PACES):
            raise fail(f"{name}: N (paces) must be an integer >= 1 and <= {MAX_PACES}, got "
                       f"{quote(tok)}")
        fields["paces"] = int(tok)
    if name in ("plan-to", "walk-to"):
        whats = ("X (body centre x [m])", "Y (body centre y [m])")
        for tok, key, what in zip(positional, ("x_m", "y_m"), whats, strict=False):
            v = _number(tok)
            if not (math.isfinite(v) and abs(v) <= MAX_COORD_M):
                raise fail(f"{name}: {what} must be a finite number within "
                           f"+-{MAX_COORD_M:g} m, got {quote(tok)}")
            fields[key] = v
    if name == "walk-to" and len(positional) == 3:
        tok = positional[2]
        h = _number(tok)
        if not (math.isfinite(h) and abs(h) <= MAX_HEADING_DEG):
            raise fail(f"walk-to: H (heading [deg]) must be a finite number within "
                       f"+-{MAX_HEADING_DEG:g}, got {quote(tok)}")
        fields["heading_deg"] = h
    if name in ("rotate", "turn"):
        tok = positional[0]
        a = _number(tok)
        if not (math.isfinite(a) and 0 < abs(a) <= MAX_ROTATE_DEG):
            raise fail(f"{name}: A (degrees, counter-clockwise positive) must be a finite "
                       f"number, not 0, within +-{MAX_ROTATE_DEG:g}, got {quote(tok)}")
        fields["angle_deg"] = a
    if "lift" in options:
        tok = options["lift"]
        lift = _number(tok)
        if not (math.isfinite(lift) and lift > 0):
            raise fail(f"{name}: lift (cm) must be a finite number > 0, got {quote(tok)}")
        fields["lift_cm"] = lift
    return _CLASSES[name](source, line, **fields)


def _number(tok: str) -> float:
    """A decimal number in ASCII (NaN for anything else)."""
    return float(tok) if _FLOAT.match(tok) else math.nan


def check_sequence(commands: Sequence[Command]) -> None:
    """Check that every command can run where it stands: ``progress`` and ``lower`` need
    the tripod of a ``raise`` lifted; every other command needs all six feet down."""
    lifted_at: int | None = None  # line of the raise whose tripod is up
    for c in commands:
        if type(c) not in _CLASSES.values():
            raise MovementListError(f"{c.where}: not a movement command: {c!r}")
        if isinstance(c, Progress | Lower):
            if lifted_at is None:
                raise MovementListError(f"{c.where}: {c.name}: no tripod is lifted; "
                                        "raise one first")
            if isinstance(c, Lower):
                lifted_at = None
        elif lifted_at is not None:
            what = ("a tripod is already lifted" if isinstance(c, Raise)
                    else "needs all six feet down, but a tripod is lifted")
            raise MovementListError(f"{c.where}: {c.name}: {what} (raise on line "
                                    f"{lifted_at}); lower it first")
        elif isinstance(c, Raise):
            lifted_at = c.line
