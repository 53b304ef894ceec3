"""Ctrl-C stops every command with exit 130 and one line, and leaves --out as it was; Ipopt
does not swallow it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pytest
from test_outputs import DRIVER, ENV, interruptible, snapshot

from ptinto_opt.interrupts import held_interrupts
from ptinto_opt.planners.optimiser.solvers import Ipopt, NLPBuilder


@pytest.fixture(autouse=True)
def ctrl_c_raises():
    """SIGINT raises KeyboardInterrupt in this process, as at a terminal, even when the suite
    was started with SIGINT ignored (in the background, ``nohup``); as it was afterwards."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def test_an_interrupt_in_a_held_block_is_raised_when_it_ends():
    ran_on = False
    with pytest.raises(KeyboardInterrupt):
        with held_interrupts() as interrupted:
            assert not interrupted()
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler runs here; it must not raise
            ran_on = interrupted()
    assert ran_on
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_an_interrupt_wins_over_the_error_it_caused():
    with pytest.raises(KeyboardInterrupt):
        with held_interrupts():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            raise RuntimeError("what CasADi raises when a solve is interrupted")


@dataclass(frozen=True)
class SlowIpopt(Ipopt):
    """Ipopt with a quasi-Newton Hessian: quick to build, many iterations to solve."""

    def options(self) -> dict:
        return {**super().options(), "ipopt.hessian_approximation": "limited-memory"}


def _chain(n: int = 100):
    nlp = NLPBuilder()
    x = nlp.variable("x", n, rules="free")
    nlp.minimize(100 * ca.sumsqr(x[1:] - x[:-1] ** 2) + ca.sumsqr(1 - x))
    nlp.constrain("first", x[0], rules="box")
    problem = nlp.build()
    problem.bound_constraint("first", -10, 10)
    problem.set_initial("x", np.where(np.arange(n) % 2, 1.0, -1.2))
    return problem


def _interrupt_when_solving(main: int) -> None:
    """SIGINT once the main thread is inside the Ipopt call of Ipopt.solve."""
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        frame = sys._current_frames().get(main)
        codes = []
        while frame is not None:
            codes.append(frame.f_code)
            frame = frame.f_back
        if Ipopt.solve.__code__ in codes[1:]:  # inside a call it makes: CasADi's
            os.kill(os.getpid(), signal.SIGINT)
            return
        time.sleep(0.002)


@pytest.mark.slow
def test_ctrl_c_during_an_ipopt_solve_is_a_keyboard_interrupt():
    problem, solver = _chain(), SlowIpopt(max_iter=400)
    started = time.perf_counter()
    assert solver.solve(problem).iterations == 400  # not converged: a feasible point anyway
    duration = time.perf_counter() - started
    assert duration > 0.1, "the solve is too quick to be interrupted in"
    watcher = threading.Thread(target=_interrupt_when_solving,
                               args=(threading.main_thread().ident,))
    watcher.start()
    try:
        # CasADi's Ipopt stops at Ctrl-C and returns its point as a failed (or, when it is
        # feasible, an accepted) solve: that must not reach the planner
        with pytest.raises(KeyboardInterrupt):
            solver.solve(problem)
    finally:
        watcher.join()


# --- the commands ----------------------------------------------------------------------

OLD_RUN = {"trajectory.csv": "old trajectory\n", "summary.json": '{"terrain": "old"}\n'}
OLD_COMPARE = {"comparison.csv": "old table\n", "optimised/summary.json": '{"old": 1}\n'}
COMMANDS = {
    "plan": (["plan", "--terrain", "flat", "--paces", "3"], OLD_RUN),
    "baseline": (["baseline", "--terrain", "flat", "--paces", "3"], OLD_RUN),
    "compare": (["compare", "--terrain", "flat", "--paces", "3"], OLD_COMPARE),
    "run": (["run", "walk.moves", "--terrain", "flat"], OLD_RUN),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_ctrl_c_mid_planning_exits_130_in_one_line_and_leaves_out_as_it_was(tmp_path,
                                                                            command):
    args, old = COMMANDS[command]
    (tmp_path / "walk.moves").write_text("walk 3\n")
    for name, text in old.items():
        (tmp_path / "out" / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / "out" / name).write_text(text)
    before = snapshot(tmp_path)
    # the driver holds the process at its first pace report, so the signal lands mid-run
    proc = subprocess.Popen([sys.executable, str(DRIVER), '{"pause": true}', "--", *args,
                             "--out", "out", "--quiet"], cwd=tmp_path, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=interruptible)
    try:
        assert proc.stderr.readline() == "paused\n"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert err == "ptinto-opt: interrupted\n"
    assert out == ""
    assert snapshot(tmp_path) == before
