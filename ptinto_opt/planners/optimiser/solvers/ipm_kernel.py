"""The interior-point iteration's array work compiled from C (``ipm_kernel.c``).

An iteration of :mod:`.ipm` is some sixty numpy calls on arrays of a few hundred
entries, whose per-call overhead, not their arithmetic, is its cost; on compiled
evaluations the kernel runs the whole loop, calling their C entry points itself, in one
call per solve. It is compiled once
per machine (under a second) into the cache of the compiled evaluations
(:mod:`.libcache`: the same trust rules), keyed by a hash of its source, the compiler
and the platform. Without a compiler, with ``PTINTO_OPT_COMPILE=0`` or where building or
loading fails (with a warning), :func:`kernel` is None and the method runs on numpy
alone, as it does on interpreted evaluations.
"""

from __future__ import annotations

import ctypes
import hashlib
import platform
import shutil
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

from ptinto_opt.planners.optimiser.solvers import libcache
from ptinto_opt.planners.optimiser.solvers.evals import _compiler, compile_enabled
from ptinto_opt.planners.optimiser.solvers.libcache import cache_dir

SOURCE = Path(__file__).with_name("ipm_kernel.c")
# No contraction into fused multiply-adds: each operation rounds as numpy's does.
FLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC")
_SLOW = "the interior-point method runs on numpy alone (slower)"

# The pointer table P of ipm_kernel.c, in order (m, nx, ng first), and the number table D.
POINTERS = ("idx", "sign", "off", "x", "s", "z", "xt", "st", "c", "a", "L", "rd", "rp",
            "sz", "sig", "sigrp", "dx", "ds", "dz", "rc", "tm", "tn", "lam", "K", "cols",
            "rows", "gptr", "gcol", "w")
NUMBERS = ("tol", "feas_tol", "slack_tol", "tau_min", "mu", "sd", "rdmax", "rpmax", "mu_t",
           "ap", "ad", "theta0", "phi0", "dphi", "delta", "cmin", "theta_max", "f_type")
D = {name: i for i, name in enumerate(NUMBERS)}
# ipm_solve's outcomes
CONVERGED, LAST, SINGULAR, NON_FINITE, LINE_SEARCH, EVALUATION = 1, 2, 3, 4, 5, 6

_LOADED: list[Kernel | None] = []  # per process: the kernel, or None once refused


@dataclass(frozen=True)
class Kernel:
    """The kernel's entry point (ctypes, arguments as ipm_kernel.c declares them)."""

    solve: ctypes._CFuncPtr


def kernel() -> Kernel | None:
    """The compiled kernel, built on first use in a process; None where compiled code is
    not wanted (``PTINTO_OPT_COMPILE=0``, read at each call) or not available (warned once
    per process)."""
    if not compile_enabled():
        return None
    if not _LOADED:
        _LOADED.append(_load())
    return _LOADED[0]


def reset() -> None:
    """Forget the kernel loaded or refused, as a new process starts."""
    _LOADED.clear()


def _load() -> Kernel | None:
    cc = _compiler()
    if cc is None:
        warnings.warn(f"no C compiler found: {_SLOW}", stacklevel=4)
        return None
    cache = libcache.usable_dir(cache_dir())
    if cache is None:  # warned there
        return None
    source = SOURCE.read_bytes()
    key = b"|".join([source, " ".join(FLAGS).encode(), sys.platform.encode(),
                     platform.machine().encode(), cc.encode()])
    stem = cache / f"ipm_kernel-{hashlib.sha256(key).hexdigest()[:20]}"
    found = libcache.lookup(stem)
    lib = found.lib
    if lib is None:
        if not found.rebuild:  # a file in the way, not ours: warned
            return None
        lib = _build(cc, stem)
        if lib is None:
            return None
    try:
        return _bind(ctypes.CDLL(str(lib)))
    except (OSError, AttributeError) as exc:
        warnings.warn(f"cannot load {lib} ({exc}); {_SLOW}", stacklevel=4)
        libcache.forget(stem, lib)
        return None


def _build(cc: str, stem: Path) -> Path | None:
    tmp = libcache.build_dir(stem)
    try:
        part = tmp / "ipm_kernel.so"
        subprocess.run([cc, *FLAGS, str(SOURCE), "-o", str(part), "-lm"], check=True,
                       capture_output=True, timeout=120)
        return libcache.install(part, stem)
    except (OSError, subprocess.SubprocessError) as exc:
        warnings.warn(f"compiling {SOURCE.name} failed ({exc}); {_SLOW}", stacklevel=5)
        return None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _bind(lib: ctypes.CDLL) -> Kernel:
    vp, i64 = ctypes.c_void_p, ctypes.c_int64
    solve = lib.ipm_solve
    solve.argtypes, solve.restype = [vp, vp, vp, i64, i64], ctypes.c_int
    return Kernel(solve)
