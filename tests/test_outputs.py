"""A run's --out is one unit: a real SIGKILL at every write leaves the whole old set or the
whole new set, and the next run (or reader) cleans what the killed one left.

The commands run in child processes (tests/output_driver.py) that count their writes and
kill themselves at write k, for every k; they fork once the planning is done, so that the
planning is shared.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

# Every test kills or interrupts a command at each of its writes, a process each.
pytestmark = pytest.mark.slow
CHECKOUT = Path(__file__).resolve().parent.parent
DRIVER = Path(__file__).resolve().parent / "output_driver.py"
ENV = {**os.environ, "PYTHONPATH": str(CHECKOUT), "PYTHONDONTWRITEBYTECODE": "1"}


def interruptible() -> None:
    """``preexec_fn`` for a child that is to get SIGINT: it starts with SIGINT at its default
    even when this process has it ignored (started in the background, ``nohup``), since an
    ignored SIGINT is inherited and Python then installs no KeyboardInterrupt handler."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli(args: list[str], cwd: Path, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ptinto_opt.cli", *args], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=300, **kwargs)


def drive(spec: dict, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(DRIVER), json.dumps(spec), "--", *args],
                          cwd=cwd, env=ENV, capture_output=True, text=True, timeout=600,
                          preexec_fn=interruptible)


def snapshot(root: Path) -> dict[str, bytes | None]:
    """Every entry under ``root``, hidden ones included: file bytes, None for a directory."""
    return {p.relative_to(root).as_posix(): p.read_bytes() if p.is_file() else None
            for p in sorted(root.rglob("*"))}


def _timeless(name: str, data: bytes | None):
    """A file's content without its planning times (which differ from run to run)."""
    if data is None or name.endswith((".csv", ".png")) and "comparison" not in name:
        return data
    text = data.decode()
    if name.endswith(".json"):
        return {k: v for k, v in json.loads(text).items() if "time" not in k}
    if name.endswith("comparison.csv"):
        return [{k: v for k, v in r.items() if "time" not in k}
                for r in csv.DictReader(io.StringIO(text))]
    return [line.split()[:2] for line in text.splitlines()]  # comparison.txt


def which_set(out: Path, old: dict, new: dict) -> str:
    """``old`` or ``new`` as the set ``out`` holds now; anything else fails."""
    now = snapshot(out) if out.is_dir() else None
    if now == old:
        return "old"
    if now is not None and now.keys() == new.keys() and all(
            _timeless(k, now[k]) == _timeless(k, new[k]) for k in new):
        return "new"
    raise AssertionError(f"{out} holds neither the old nor the new set: {sorted(now or [])}")


def hidden(root: Path) -> list[str]:
    return sorted(p.name for p in root.iterdir() if p.name.startswith("."))


# command, the old run's arguments, the new run's, the output writer the command enters
CASES = {
    "plan": (["plan", "--terrain", "random:3", "--paces", "1"],
             ["plan", "--terrain", "flat", "--paces", "1"], "ptinto_opt.runs.export:output_set"),
    "compare": (["compare", "--terrain", "random:3", "--paces", "1"],
                ["compare", "--terrain", "flat", "--paces", "1"],
                "ptinto_opt.cli.compare:output_set"),
}


def run_counted(case: str, args: list[str], runs: list[tuple[Path, int]], report: Path,
                signal_name: str = "SIGKILL") -> dict:
    """Run ``case``'s command with ``args`` once per (root, k) of ``runs``, killed with
    ``signal_name`` at write k (0: never; the first run must not be killed)."""
    spec = {"patch": CASES[case][2], "runs": [[str(r), k] for r, k in runs],
            "report": str(report), "quick_pictures": True, "signal": signal_name}
    proc = drive(spec, [*args, "--out", "out", "--quiet"], report.parent)
    assert proc.returncode == 0, proc.stderr
    return json.loads(report.read_text())


@dataclass(frozen=True)
class Sets:
    """A command's old set (a run on another terrain) and new set, and the new run's count
    of writes."""

    case: str
    base: Path
    template: Path  # a root holding the old set in out/
    old: dict
    new: dict
    writes: int

    def root(self, name: str) -> Path:
        """A new root holding the old set."""
        shutil.copytree(self.template, self.base / name)
        return self.base / name


@pytest.fixture(scope="module", params=sorted(CASES))
def sets(request, tmp_path_factory) -> Sets:
    case = request.param
    old_args, new_args, _ = CASES[case]
    base = tmp_path_factory.mktemp(case)
    template = base / "template"
    template.mkdir()
    run_counted(case, old_args, [(template, 0)], base / "old.json")
    old = snapshot(template / "out")
    reference = base / "reference"
    shutil.copytree(template, reference)
    writes = run_counted(case, new_args, [(reference, 0)], base / "ref.json")["writes"]
    assert writes >= 8  # the set's files, the directory, the swap and the removal
    new = snapshot(reference / "out")
    assert new != old and hidden(reference) == []
    return Sets(case, base, template, old, new, writes)


@pytest.fixture(scope="module")
def killed(sets):
    """Roots killed with SIGKILL at every write of a run replacing the old set: (case, the
    old set, the new set, {k: root killed at write k})."""
    roots = {k: sets.root(f"k{k}") for k in range(1, sets.writes + 1)}
    report = run_counted(sets.case, CASES[sets.case][1],
                         [(sets.root("again"), 0), *((r, k) for k, r in roots.items())],
                         sets.base / "kills.json")
    assert report["writes"] == sets.writes
    assert all(report["ended"][str(r)] == ["signal", signal.SIGKILL] for r in roots.values())
    return sets.case, sets.old, sets.new, roots


def test_a_kill_at_any_write_leaves_the_old_or_the_new_set(killed):
    case, old, new, roots = killed
    seen = [which_set(r / "out", old, new) if (r / "out").exists() else "missing"
            for r in roots.values()]
    # old until the swap; new from then on; and at most the one point between the two
    # renames where out is missing (recovered by the next run, below)
    assert seen[0] == "old" and seen[-1] == "new", seen
    assert seen.count("missing") <= 1, seen
    kept = [s for s in seen if s != "missing"]
    assert kept == sorted(kept, key=("old", "new").index), seen


def test_the_next_run_restores_or_cleans_what_a_kill_left(killed):
    case, old, new, roots = killed
    left = {k: hidden(r) for k, r in roots.items()}
    assert any(left.values())  # kills leave temporaries (else this test proves nothing)
    missing = [k for k, r in roots.items() if not (r / "out").exists()]
    for k in missing:  # a reader puts the old set back
        proc = cli(["check", f"out/{'' if case == 'plan' else 'baseline/'}trajectory.csv",
                    "--terrain", "random:3"], roots[k])
        assert proc.returncode == 0, proc.stdout + proc.stderr
        assert which_set(roots[k] / "out", old, new) == "old"
    # the next run into the same place (for plan a quick baseline), in every root; the
    # runs fork from one process once planned, as above
    again = (["baseline", "--terrain", "flat", "--paces", "1"] if case == "plan"
             else CASES[case][1])
    first, *others = roots.values()
    report = run_counted(case, again, [(first, 0), *((r, 0) for r in others)],
                         first.parent / "next.json")
    assert report["code"] == 0
    assert all(how == ["exit", 0] for how in report["ended"].values()), report
    for k, r in roots.items():
        assert hidden(r) == [], (k, left[k])
        names = sorted(p.name for p in (r / "out").iterdir())
        assert names == (["summary.json", "trajectory.csv"] if case == "plan"
                         else sorted(n for n in new if "/" not in n)), k


def test_ctrl_c_at_any_write_exits_130_and_leaves_the_old_set(sets):
    roots = {k: sets.root(f"int{k}") for k in range(1, sets.writes + 1)}
    report = run_counted(sets.case, CASES[sets.case][1],
                         [(sets.root("int_again"), 0), *((r, k) for k, r in roots.items())],
                         sets.base / "interrupts.json", "SIGINT")
    assert report["writes"] == sets.writes
    codes = [report["ended"][str(r)] for r in roots.values()]
    for k, r in roots.items():
        if report["ended"][str(r)] == ["exit", 130]:  # the swap too: the old set put back
            assert snapshot(r) == snapshot(sets.template), k
        else:  # only while the old set is removed, after the swap: the run completes
            assert report["ended"][str(r)] == ["exit", 0], k
            assert which_set(r / "out", sets.old, sets.new) == "new" and hidden(r) == [], k
    assert codes[0] == ["exit", 130] and codes[-1] == ["exit", 0], codes  # last: removal
    assert codes == sorted(codes, key=lambda c: c[1] != 130), codes
