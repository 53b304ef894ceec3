"""What a sweep runs: its options (family, values, seeds, methods), checked, and the tasks,
one per method x value x seed, in the order of the table."""

from __future__ import annotations

from dataclasses import dataclass

from ptinto_opt.errors import PtintoError, SweepError
from ptinto_opt.input_limits import MAX_HEIGHT_CM, count_digits, quote
from ptinto_opt.planners.methods import COMPARED
from ptinto_opt.terrain.families import AMP_STEP_CM, FAMILIES, parse_family, parse_random

RANDOM = "random"
SWEEP_FAMILIES = (*FAMILIES, RANDOM)
RANDOM_SHAPE = "20x10"  # [blocks] random terrains of a sweep (and of benchmarks/frontier.py)
RANDOM_GOAL_X = 8.0  # [m] their goal: body centre x >= 8 m (2 m before the far end)
MAX_RUNS = 1_000_000  # method x value x seed: a sweep's rows


NO_LOADS = (0.0, (0.0, 0.0, 0.0), 0.5)  # payload [kg], its local point [m], mu


@dataclass(frozen=True)
class Task:
    """One run of a sweep: ``method`` on the family's terrain for ``value`` [cm] (and
    ``seed``, random terrains only; None for the others), with ``loads`` (payload [kg],
    its local point [m], mu: PTINTO.md section 8)."""

    method: str
    family: str
    value: int
    seed: int | None
    loads: tuple = NO_LOADS

    @property
    def terrain_spec(self) -> str:
        if self.family == RANDOM:
            return f"{RANDOM}:{self.seed}:{RANDOM_SHAPE}:{self.value}"
        return f"{self.family}:{self.value}"

    @property
    def goal_x(self) -> float | None:
        """The goal given to the planner (None: the terrain's own, x >= 7 m)."""
        return RANDOM_GOAL_X if self.family == RANDOM else None

    @property
    def key(self) -> tuple[str, str, str]:
        """The row's identity as written in sweep.csv: method, value, seed ('' if none)."""
        return self.method, str(self.value), "" if self.seed is None else str(self.seed)


@dataclass(frozen=True)
class SweepOptions:
    """A sweep's identity: the same options resume it, others make a different sweep.

    ``values`` sorted and without repeats, ``methods`` in the order of
    :data:`~ptinto_opt.planners.methods.COMPARED`, ``seeds`` None for the families other than
    random (one terrain per value)."""

    family: str
    values: tuple[int, ...]
    seeds: int | None
    methods: tuple[str, ...]
    loads: tuple = NO_LOADS

    def tasks(self) -> list[Task]:
        """Every run, ordered by value, seed, method (the rows of the final sweep.csv)."""
        seeds = [None] if self.seeds is None else range(1, self.seeds + 1)
        return [Task(m, self.family, v, s, self.loads) for v in self.values for s in seeds
                for m in self.methods]

    def as_json(self) -> dict:
        """The record in sweep.json (the loads only where some are given, so a sweep
        made without them reads as one)."""
        out = {"family": self.family, "values": list(self.values), "seeds": self.seeds,
               "methods": list(self.methods)}
        if self.loads != NO_LOADS:
            payload, at, mu = self.loads
            out["loads"] = {"payload_kg": payload, "payload_at_m": list(at), "mu": mu}
        return out

    @property
    def value_name(self) -> str:
        """What the values are: the amplitude AMP of random terrains, else the height H."""
        return "AMP" if self.family == RANDOM else "H"

    def describe(self) -> str:
        """One line, e.g. ``random AMP 20,30 cm x 5 seeds, methods optimised,baseline``."""
        what = self.value_name
        seeds = f" x {self.seeds} seeds" if self.seeds is not None else ""
        payload, at, mu = self.loads
        loads = ("" if self.loads == NO_LOADS else f", payload {payload:g} kg at "
                 f"{','.join(f'{v:g}' for v in at)} m, mu {mu:g}")
        return (f"{self.family} {what} {','.join(map(str, self.values))} cm{seeds}, methods "
                f"{','.join(self.methods)}{loads}")


def parse_values(text: str) -> tuple[int, ...]:
    """``--values``: comma-separated integer cm, sorted, repeats dropped."""
    tokens = [t.strip() for t in text.split(",")]
    if not text.strip() or any(not t for t in tokens):
        raise SweepError(f"--values {quote(text)}: give integer cm separated by commas, "
                         "e.g. 10,20,30")
    bad = next((t for t in tokens if not (t.isascii() and t.isdigit())), None)
    if bad is not None:
        raise SweepError(f"--values: {quote(bad)} is not a non-negative integer (cm)")
    # Digits counted before int(), which refuses over 4300 of them.
    long = next((t for t in tokens if count_digits(t) > len(str(MAX_HEIGHT_CM))), None)
    if long is not None:
        raise SweepError(f"--values: {quote(long)} cm is beyond the limit of {MAX_HEIGHT_CM} "
                         "cm")
    return tuple(sorted({int(t) for t in tokens}))


def parse_methods(text: str) -> tuple[str, ...]:
    """``--methods``: comma-separated names of :data:`COMPARED`, put in that order."""
    names = [t.strip() for t in text.split(",")]
    if not text.strip() or any(not n for n in names):
        raise SweepError(f"--methods {quote(text)}: give methods separated by commas, from "
                         f"{','.join(COMPARED)}")
    unknown = next((n for n in names if n not in COMPARED), None)
    if unknown is not None:
        raise SweepError(f"--methods: unknown method {quote(unknown)}; the methods are "
                         f"{', '.join(COMPARED)}")
    return tuple(m for m in COMPARED if m in names)


def sweep_options(family: str, values: str, seeds: int | None, methods: str,
                  loads: tuple = NO_LOADS) -> SweepOptions:
    """The checked options of a sweep from what the user gave (``seeds`` None: not given;
    ``loads`` as :attr:`Task.loads`, checked by the caller); a :class:`SweepError` or
    :class:`TerrainError` naming the bad one."""
    if family not in SWEEP_FAMILIES:
        raise SweepError(f"--family: unknown family {quote(family)}; the families are "
                         f"{', '.join(SWEEP_FAMILIES)}")
    vals = parse_values(values)
    meths = parse_methods(methods)
    if family == RANDOM:
        seeds = 1 if seeds is None else seeds
        if seeds < 1:
            raise SweepError(f"--seeds must be at least 1, got {seeds}")
    elif seeds is not None:
        raise SweepError(f"--seeds applies to --family {RANDOM} only: {family} is one "
                         "terrain per value")
    options = SweepOptions(family, vals, seeds, meths, loads)
    runs = len(vals) * (seeds or 1) * len(meths)
    if runs > MAX_RUNS:
        raise SweepError(f"the sweep has {runs} runs, more than the limit of {MAX_RUNS}")
    what = options.value_name
    for v in vals:  # the family's own rules, before any run
        if v > MAX_HEIGHT_CM:
            raise SweepError(f"--values: {what} = {v} cm is beyond the limit of "
                             f"{MAX_HEIGHT_CM} cm")
        if family == RANDOM and v % AMP_STEP_CM:
            raise SweepError(f"--values: AMP = {v} cm is not a multiple of {AMP_STEP_CM} cm "
                             "(random heights come in 5 cm steps)")
        spec = Task(meths[0], family, v, 1 if family == RANDOM else None).terrain_spec
        try:
            parse_random(spec) if family == RANDOM else parse_family(spec)
        except PtintoError as exc:
            raise SweepError(f"--values: {exc}") from None
    return options
