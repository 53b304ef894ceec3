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
import weakref
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from ptinto_opt.planners.optimiser.solvers import libcache
from ptinto_opt.planners.optimiser.solvers.evals import compile_enabled, compiler
from ptinto_opt.planners.optimiser.solvers.libcache import cache_dir

SOURCE = Path(__file__).with_name("ipm_kernel.c")
# No contraction into fused multiply-adds: each operation rounds as numpy's does.
FLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC")
_SLOW = "the interior-point method runs on numpy alone (slower)"

# The pointer table P of ipm_kernel.c, in order (m, nx, ng first), and the number table D.
POINTERS = ("idx", "sign", "off", "x", "s", "z", "xt", "st", "c", "a", "L", "rd", "rp",
            "sz", "sig", "sigrp", "dx", "ds", "dz", "rc", "tm", "tn", "lam", "K", "cols",
            "rows", "gptr", "gcol", "w", "gv")
NUMBERS = ("tol", "feas_tol", "slack_tol", "tau_min", "mu", "sd", "rdmax", "rpmax", "mu_t",
           "ap", "ad", "theta0", "phi0", "dphi", "delta", "cmin", "theta_max", "f_type")
D = {name: i for i, name in enumerate(NUMBERS)}
# ipm_solve's outcomes
CONVERGED, LAST, SINGULAR, NON_FINITE, LINE_SEARCH, EVALUATION = 1, 2, 3, 4, 5, 6

_LOADED: list[Kernel | None] = []  # per process: the kernel, or None once refused
# per evaluations: (the calls looked up, their entry points or None)
_NATIVE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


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


def _load() -> Kernel | None:
    cc = compiler()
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


def jacobian_pattern(fg) -> tuple[np.ndarray, np.ndarray]:
    """The structural nonzeros of dg/dx of the values function ``fg(x, p) -> (f, g)``
    by rows (CasADi's sparsity propagation, no differentiation): row i's columns,
    ascending, at ``cols[ptr[i]:ptr[i + 1]]``; (ptr, cols) as int64 arrays. Entries
    outside are exactly zero."""
    ptr, cols = fg.jac_sparsity(1, 0).get_crs()
    return np.array(ptr, dtype=np.int64), np.array(cols, dtype=np.int64)


def native(evals) -> Native | None:
    """The C entry points of a :class:`.evals.DenseEvals`'s compiled functions, looked up
    once per set of loaded functions; None without compiled evaluations."""
    entry = evals.compiled_calls()
    if entry is None:
        return None
    lib, names, calls = entry
    known = _NATIVE.get(evals)
    if known is None or known[0] is not calls:
        known = _NATIVE[evals] = (calls, _entry_points(lib, names, calls))
    return known[1]


@dataclass(frozen=True)
class Native:
    """C entry points of a library's derivatives and values functions (CasADi codegen's
    signature ``int f(const double **arg, double **res, casadi_int *iw, double *w, int
    mem)``) and, for each, its tables of argument and result pointers (int64; the
    results point into the evaluations' own buffers, as
    :meth:`.evals.DenseEvals.derivatives_raw` returns them; the arguments are the caller's
    to set)
    and its work arrays."""

    functions: tuple[int, int]
    args: tuple[np.ndarray, np.ndarray]
    results: tuple[np.ndarray, np.ndarray]
    iw: tuple[np.ndarray, np.ndarray]
    w: tuple[np.ndarray, np.ndarray]

    @cached_property
    def table(self) -> np.ndarray:
        """Both functions' entry point, argument and result tables and work arrays in
        turn, and a last entry for the caller (ipm_kernel.c's E table)."""
        return np.array([v for k in (0, 1) for v in (
            self.functions[k], self.args[k].ctypes.data, self.results[k].ctypes.data,
            self.iw[k].ctypes.data, self.w[k].ctypes.data)] + [0], dtype=np.int64)

    @cached_property
    def table_at(self) -> int:
        return self.table.ctypes.data


def _entry_points(lib: Path, names: list[str], calls: list) -> Native | None:
    """The entry points of ``names`` in ``lib`` with results in ``calls``' buffers; None
    where the library's number types are not int64 and double."""
    try:
        cdll = ctypes.CDLL(str(lib))
        sizes = (cdll.evals_casadi_int_size, cdll.evals_casadi_real_size)
        for size in sizes:
            size.restype = ctypes.c_int
        if [size() for size in sizes] != [8, 8]:
            return None
        fns, args, results, iws, ws = [], [], [], [], []
        for name, call in zip(names, calls, strict=True):
            work = getattr(cdll, name + "_work")
            work.argtypes = [ctypes.POINTER(ctypes.c_int64)] * 4
            n = [ctypes.c_int64() for _ in range(4)]
            if work(*n):
                return None
            n_arg, n_res, n_iw, n_w = (max(int(v.value), 1) for v in n)
            fns.append(ctypes.cast(getattr(cdll, name), ctypes.c_void_p).value)
            args.append(np.zeros(max(n_arg, len(call.args)), dtype=np.int64))
            res = np.zeros(max(n_res, len(call.addresses)), dtype=np.int64)
            res[:len(call.addresses)] = call.addresses
            results.append(res)
            iws.append(np.zeros(n_iw, dtype=np.int64))
            ws.append(np.zeros(n_w))
    except (OSError, AttributeError):
        return None
    return Native(tuple(fns), tuple(args), tuple(results), tuple(iws), tuple(ws))
