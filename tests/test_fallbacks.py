"""A broken evaluation is a logged fallback or an error, never a silently other plan.

A compiled evaluation that fails falls back to the interpreted one with a warning; foreign
libraries (the interior-point method's and Ipopt's) make the planner plan exactly as with
interpreted evaluations, with ``solver_fallbacks`` in summary.json (a foreign library must
not make every fast solve fail silently: another, worse plan, exit 0).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest
from test_libcache import ROOT, cache, caught, later_run, recorded, same_values, small, values

from ptinto_opt.planners.optimiser.solvers import evals

pytestmark = pytest.mark.skipif(evals.compiler() is None, reason="needs a C compiler")
__all__ = ["cache", "later_run"]  # fixtures, used by name


@pytest.mark.parametrize("failure", ["raises", "status"])
def test_a_failing_compiled_evaluation_falls_back_once_with_a_warning(cache, failure):
    ev = small()
    assert ev.wait()
    call = ev._calls[0]

    def broken():
        if failure == "raises":
            raise RuntimeError("out of memory")
        return None

    class Status:  # the compiled function ran but reported a failure
        def ret(self):
            return 3

    call._run = broken
    if failure == "status":
        call._buf = Status()
    got, messages = caught(lambda: values(ev))
    assert not ev.compiled and ev.fallbacks == 1 and same_values(ev)
    why = "small_all: out of memory" if failure == "raises" else (
        "small_all returned status 3")
    assert messages == [f"the compiled evaluations in {recorded(cache)[1]} failed ({why}); "
                        "the optimiser uses interpreted evaluations from here on (slower)"]


PLAN = """
import sys
from pathlib import Path
import tempfile
import ptinto_opt
from ptinto_opt.planners.optimiser.solvers import evals
assert ptinto_opt.__file__.startswith(sys.argv[3]), ptinto_opt.__file__
if sys.argv[2] == "foreign":  # every pace problem gets foreign libraries, digests and all
    sys.path.insert(0, "tests")
    from test_ipopt_evals import foreign_nlp_c
    from test_libcache import foreign_c

    def generate(funcs, stem):
        where = Path(tempfile.mkdtemp(dir=stem.parent))
        name = funcs[0].name()
        return foreign_nlp_c(where) if name == "nlp" else foreign_c(where,
                                                                    name.removesuffix("_all"))

    evals._generate = generate
from ptinto_opt.cli.main import main
sys.exit(main(["plan", "--terrain", "paper", "--paces", "2", "--quiet", "--out", sys.argv[1]]))
"""


@pytest.mark.slow
def test_a_foreign_library_leaves_the_plan_as_with_interpreted_evaluations(tmp_path):
    """It must not make every fast solve fail silently: another, worse plan, exit 0."""
    runs = {}
    for kind, env in (("foreign", {"PTINTO_OPT_CACHE": str(tmp_path / "cache")}),
                      ("interpreted", {"PTINTO_OPT_COMPILE": "0"})):
        out = tmp_path / kind
        runs[kind] = (out, subprocess.Popen(
            [sys.executable, "-c", PLAN, str(out), kind, str(ROOT)], cwd=ROOT, text=True,
            env={**os.environ, **env}, stdout=subprocess.PIPE, stderr=subprocess.PIPE))
    done = {kind: (out, *proc.communicate(timeout=300), proc.returncode)
            for kind, (out, proc) in runs.items()}
    for kind, (_, _, stderr, code) in done.items():
        assert code == 0, (kind, stderr)
    (fout, _, ferr, _), (iout, _, ierr, _) = done["foreign"], done["interpreted"]
    assert (fout / "trajectory.csv").read_bytes() == (iout / "trajectory.csv").read_bytes()
    fsum, isum = (json.loads((o / "summary.json").read_text()) for o in (fout, iout))
    # Four pace problems, each with the interior-point method's library and Ipopt's.
    assert (fsum["solver_fallbacks"], isum["solver_fallbacks"]) == (8, 0)
    assert fsum["paces"] == isum["paces"] == 2 and fsum["ipopt_solves"] == isum["ipopt_solves"]
    refused = [line for line in ferr.splitlines() if "built for another problem" in line]
    named = {re.search(r"not using (\S+\.so): ", line)[1] for line in refused}
    assert len(refused) == 8 and len(named) == 8, ferr  # one warning per library
    assert sum("_ipopt-" in name for name in named) == 4
    assert "warning" not in ierr.lower(), ierr
