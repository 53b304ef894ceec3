"""The public API at the package root: every name imports, and ``import ptinto_opt`` is light."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import ptinto_opt

HEAVY = ("casadi", "pinocchio", "matplotlib", "dask", "distributed", "osqp", "meshcat")


@pytest.mark.parametrize("name", ptinto_opt.__all__)
def test_every_public_name_imports_from_the_root(name):
    namespace: dict = {}
    exec(f"from ptinto_opt import {name}", namespace)
    assert namespace[name] is getattr(ptinto_opt, name)
    assert name in dir(ptinto_opt)


def test_the_root_names_are_the_ones_of_their_modules():
    from ptinto_opt.movement import parse_movement_list
    from ptinto_opt.planners.optimiser.planner import plan

    assert ptinto_opt.plan is plan
    assert ptinto_opt.parse_movement_list is parse_movement_list


def test_an_unknown_name_is_an_attribute_error():
    with pytest.raises(AttributeError, match="no_such_name"):
        ptinto_opt.no_such_name  # noqa: B018


def test_importing_the_package_imports_no_heavy_library():
    code = ("import json, sys, ptinto_opt; "
            f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)
    assert json.loads(proc.stdout) == []


def test_movement_lists_parse_without_the_optimiser():
    code = ("import json, sys; from ptinto_opt import parse_movement_list; "
            "parse_movement_list('walk 2\\nraise\\nprogress\\nlower\\n', 'x'); "
            "print(json.dumps('casadi' in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60, check=True)
    assert json.loads(proc.stdout) is False
