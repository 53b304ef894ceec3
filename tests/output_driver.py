"""Run ``ptinto-opt`` with its writes counted and a real signal at one of them (for the
tests; not a test, and nothing of it ships).

    python tests/output_driver.py SPEC -- ARGV...

SPEC is JSON. With ``"pause": true``, the first progress report of a run prints
``paused`` on stderr and sleeps, so that the test can signal the process mid-planning.
Otherwise ``"runs"`` lists ``[root, k]`` pairs and ``"patch"`` names the output writer the
command enters (``module:name`` of its ``output_set``): on entering it the process forks,
once for each run after the first, and each process moves to its root (ARGV names paths
relative to it). From there every call under the root that changes the file system
(``os.mkdir``, ``os.open`` creating a file, ``os.replace``, ``os.rename``, ``os.unlink``,
``os.rmdir``, the calls ``shutil.rmtree`` makes included) is a write, and the process
sends itself ``"signal"`` (default SIGKILL) just before its k-th write (k = 0: never).
With ``"quick_pictures"``, ``compare`` writes placeholder pictures instead of drawing.
The first process writes ``"report"``: its exit code, its count of writes, and how each
forked process ended (``["signal", n]`` or ``["exit", code]``).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from contextlib import contextmanager
from importlib import import_module
from pathlib import Path

STATE = {"root": None, "kill_at": 0, "count": 0, "signal": signal.SIGKILL}


def _target(args, kwargs) -> str:
    path = args[0] if args else kwargs.get("src", kwargs.get("path"))
    if isinstance(path, int):
        return ""
    fd = kwargs.get("dir_fd")
    base = os.readlink(f"/proc/self/fd/{fd}") if fd is not None else os.getcwd()
    return os.path.normpath(os.path.join(base, os.fsdecode(path)))


def _counted(name: str) -> None:
    real = getattr(os, name)

    def write(*args, **kwargs):
        flags = args[1] if len(args) > 1 else kwargs.get("flags", 0)
        root = STATE["root"]
        if (root and (name != "open" or flags & os.O_CREAT)
                and _target(args, kwargs).startswith(root + os.sep)):
            STATE["count"] += 1
            if STATE["count"] == STATE["kill_at"]:
                os.kill(os.getpid(), STATE["signal"])
        return real(*args, **kwargs)

    setattr(os, name, write)


def _forking(module, name: str, runs: list, report: dict) -> None:
    real = getattr(module, name)

    @contextmanager
    def output_set(out, names):
        cpus = os.cpu_count() or 1
        for root, kill_at in runs[1:]:
            if len(report["children"]) - report["waited"] >= 2 * cpus:
                _wait_one(report)
            pid = os.fork()
            if pid == 0:
                report["child"] = True
                _enter(root, kill_at)
                break
            report["children"][pid] = root
        else:
            _enter(*runs[0])
        with real(out, names) as stage:
            yield stage

    setattr(module, name, output_set)


def _enter(root: str, kill_at: int) -> None:
    os.chdir(root)
    STATE.update(root=os.path.realpath(root), kill_at=kill_at, count=0)


def _wait_one(report: dict) -> None:
    pid, status = os.wait()
    how = (["signal", os.WTERMSIG(status)] if os.WIFSIGNALED(status)
           else ["exit", os.WEXITSTATUS(status)])
    report["ended"][report["children"][pid]] = how
    report["waited"] += 1


def _pause_on_progress() -> None:
    from ptinto_opt.cli import baseline, plan, run

    for module in (plan, baseline, run):
        def progress(quiet, label):
            def report(pace):
                print("paused", file=sys.stderr, flush=True)
                time.sleep(120)
            return report
        module.progress = progress


def _quick_pictures() -> None:
    """``compare``'s pictures as placeholders, written like the real ones (their content
    is tested elsewhere; drawing them would dominate the time of these runs)."""
    import ptinto_opt.viz
    from ptinto_opt.fileio import atomic_path

    def plot_comparison(runs, terrain, out_dir, cost_of_transport=None, routes=None):
        paths = [Path(out_dir) / f"compare_{n}.png"
                 for n in ("paths", "strides", "margins", "angles")]
        for path in paths:
            with atomic_path(path) as tmp:
                tmp.write_bytes(b"picture")
        return paths

    def plot_forces(traj, out, title=""):
        with atomic_path(out) as tmp:
            tmp.write_bytes(b"picture")
        return Path(out)

    ptinto_opt.viz.plot_comparison = plot_comparison
    ptinto_opt.viz.plot_forces = plot_forces


def main() -> int:
    spec = json.loads(sys.argv[1])
    argv = sys.argv[sys.argv.index("--") + 1:]
    from ptinto_opt.cli import main as ptinto_main

    if spec.get("pause"):
        _pause_on_progress()
        return ptinto_main(argv)
    if spec.get("quick_pictures"):
        _quick_pictures()
    STATE["signal"] = getattr(signal, spec.get("signal", "SIGKILL"))
    for name in ("mkdir", "open", "replace", "rename", "unlink", "rmdir"):
        _counted(name)
    report = {"children": {}, "ended": {}, "waited": 0, "child": False}
    module, name = spec["patch"].split(":")
    _forking(import_module(module), name, spec["runs"], report)
    code = ptinto_main(argv)
    if report["child"]:
        os._exit(code)
    while report["waited"] < len(report["children"]):
        _wait_one(report)
    with open(spec["report"], "w") as fh:
        json.dump({"code": code, "writes": STATE["count"], "ended": report["ended"]}, fh)
    return code


if __name__ == "__main__":
    sys.exit(main())
