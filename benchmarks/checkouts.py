"""A checkout of ptinto-opt planning in a long-lived child process, driven by JSON lines
over stdin/stdout: the benchmarks that compare checkouts (compare_commits.py, speed.py)
start one per checkout, with PYTHONPATH = the checkout, so each imports its own package.

The child is the benchmark script itself run as ``SCRIPT --child ROOT``; it calls
:func:`serve`, and the parent talks to it through :class:`CheckoutChild`.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path


def serve(root: str, warm_up: Callable[[], str], answer: Callable[[dict], dict]) -> int:
    """The child's loop: check that ``ptinto_opt`` is the one in ``root``, run the untimed
    ``warm_up`` (its return value is added to the ready line), then answer each request
    line with one reply line. Whatever the package prints goes to stderr.

    Args:
        root: the checkout whose package must be the one imported.
        warm_up: builds what the timed requests should not (the pace problems).
        answer: one reply (a JSON object) per request.

    Returns:
        The exit code (0).
    """
    import ptinto_opt

    pkg = Path(ptinto_opt.__file__).resolve()
    assert pkg.is_relative_to(Path(root).resolve()), f"{pkg} is not inside {root}"
    proto, sys.stdout = sys.stdout, sys.stderr  # nothing the package prints reaches the pipe
    note = warm_up()
    proto.write(json.dumps({"ready": f"{pkg}{note}"}) + "\n")
    proto.flush()
    for line in sys.stdin:
        proto.write(json.dumps(answer(json.loads(line))) + "\n")
        proto.flush()
    return 0


class CheckoutChild:
    """A child process serving requests with the checkout at ``root`` (``script --child
    root``); ``package`` is the ready line: where its package lives."""

    def __init__(self, label: str, root: Path, script: str | Path):
        self.label, self.root = label, root
        env = {**os.environ, "PYTHONPATH": str(root), "PYTHONDONTWRITEBYTECODE": "1"}
        self.proc = subprocess.Popen(
            [sys.executable, str(Path(script).resolve()), "--child", str(root)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, cwd=root)
        self.package = self._read()["ready"]

    def _read(self) -> dict:
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the {self.label} child ({self.root}) exited: see above")
        return json.loads(line)

    def ask(self, request: dict) -> dict:
        """Send one request and wait for its reply."""
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        return self._read()

    def close(self) -> None:
        self.proc.stdin.close()
        self.proc.wait(timeout=60)
