"""A compile killed outright leaves its build directory; the next run removes it (never one
a live compile uses), and the wait for a compile is a notice, shown unless ``--quiet``."""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from test_libcache import small

from ptinto_opt.notices import show_notices
from ptinto_opt.planners.optimiser.solvers import evals

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.skipif(evals.compiler() is None, reason="needs a C compiler")
COMPILE = """
import sys
sys.path.insert(0, "tests")
from test_libcache import small
print(small().wait())
"""
DAY_S = 86400.0


def compiler(tmp_path: Path, name: str, body: str) -> Path:
    """A shell script standing in for the C compiler (``$CC``)."""
    path = tmp_path / name
    path.write_text(f"#!/bin/sh\n{body}\n")
    path.chmod(0o700)
    return path


def compile_in_child(cache: Path, cc: Path, **kwargs) -> subprocess.Popen:
    env = {**os.environ, "PTINTO_OPT_CACHE": str(cache), "CC": str(cc),
           "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-c", COMPILE], cwd=ROOT, env=env,
                            start_new_session=True, **kwargs)


def builds(cache: Path) -> set[str]:
    return {p.name for p in cache.glob("*.build")} if cache.is_dir() else set()


def new_build(cache: Path, before: set[str], timeout_s: float = 60.0) -> str:
    """The build directory that appears in ``cache`` besides ``before``, once its source
    is written (the compiler is running)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for name in builds(cache) - before:
            if (cache / name / "evals.c").exists():
                return name
        time.sleep(0.05)
    raise AssertionError(f"no build directory appeared in {cache}")


def compiler_of(proc: subprocess.Popen, timeout_s: float = 60.0) -> psutil.Process:
    """The compiler ``proc`` runs, once it has started it."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        children = psutil.Process(proc.pid).children(recursive=True)
        if children:
            return children[0]
        time.sleep(0.05)
    raise AssertionError("no compiler started")


def kill_group(proc: subprocess.Popen) -> None:
    """End what is left of ``proc``'s session."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@pytest.mark.slow
def test_the_next_run_removes_what_killed_compiles_left_and_keeps_a_live_ones(tmp_path):
    cache = tmp_path / "cache"
    stuck = compiler(tmp_path, "stuck-cc", "exec sleep 120")
    killed = compile_in_child(cache, stuck)
    try:
        dead = new_build(cache, set())
        cc = compiler_of(killed)
        killed.kill()  # SIGKILL of the run only; its directory stays
        killed.wait()
        cc.wait(timeout=10)  # the compiler ends with it (psutil.TimeoutExpired if not)
    finally:
        kill_group(killed)
    assert builds(cache) == {dead}
    live = compile_in_child(cache, stuck)
    try:
        alive = new_build(cache, {dead})
        unowned_old, unowned_new = cache / "small-x.a1b2c3d4.build", cache / "small-y.e5.build"
        for path in (unowned_old, unowned_new):
            path.mkdir()
        os.utime(unowned_old, (time.time() - 2 * DAY_S,) * 2)
        # a process id in use by another process than the one that made the directory
        reused = cache / f"small-z.{os.getpid()}-1.q9w8e7r6.build"
        reused.mkdir()
        nxt = compile_in_child(cache, Path(evals.compiler()), stdout=subprocess.PIPE,
                               text=True)
        out, _ = nxt.communicate(timeout=300)
        assert nxt.returncode == 0 and out == "True\n"
        # what is left: the live compile's, and one without an owner that may be in use
        assert builds(cache) == {alive, unowned_new.name}
    finally:
        kill_group(live)


def test_waiting_for_a_compile_is_a_notice(tmp_path, monkeypatch):
    gcc = evals.compiler()
    monkeypatch.setenv("CC", str(compiler(tmp_path, "slow-cc", f'sleep 1; exec {gcc} "$@"')))
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(tmp_path / "cache"))
    seen: list[str] = []
    show_notices(seen.append)
    try:
        assert small().wait()
    finally:
        show_notices(None)
    assert len(seen) == 1 and re.fullmatch(
        r"compiling the optimiser's evaluations for this machine \(once\): \d+ of \d+ "
        r"libraries done, waiting for small-\w+", seen[0]), seen


@pytest.mark.slow
def test_a_commands_wait_for_its_compiles_is_on_stderr_unless_quiet(tmp_path):
    # a compiler that fails after a while: the command waits for it, then plans as it can
    failing = compiler(tmp_path, "failing-cc", "sleep 2; exit 1")
    env = {**os.environ, "PTINTO_OPT_CACHE": str(tmp_path / "cache"), "CC": str(failing),
           "PYTHONPATH": str(ROOT)}
    procs = {quiet: subprocess.Popen(
        [sys.executable, "-m", "ptinto_opt.cli", "plan", "--terrain", "flat", "--paces", "1",
         "--out", str(tmp_path / f"out{quiet}"), *["--quiet"] * quiet], cwd=ROOT, env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for quiet in (0, 1)}
    errs = {quiet: proc.communicate(timeout=600)[1] for quiet, proc in procs.items()}
    assert all(proc.returncode == 0 for proc in procs.values()), errs
    waits = {quiet: re.findall(r"^ptinto-opt: compiling the optimiser's evaluations for "
                               r"this machine \(once\): \d+ of \d+ libraries done, waiting "
                               r"for pace_[\w-]+$", err, re.M) for quiet, err in errs.items()}
    assert waits[0] and not waits[1], errs
    assert "compiling the optimiser" not in errs[1]
