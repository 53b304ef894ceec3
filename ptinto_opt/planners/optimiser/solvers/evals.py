"""Compiled function evaluations of an NLP, cached on disk: dense ones for :mod:`.ipm`.

From the problem's CasADi expressions :class:`DenseEvals` builds two functions (values,
dense first derivatives and the dense Hessian of the Lagrangian, without the constraints
declared curvature-free, in one pass; values only, for line searches);
:class:`.ipopt_evals.IpoptEvals` takes those a CasADi Ipopt solver of it evaluates. Where
a C compiler is available, each (:class:`CompiledLibrary`) generates their C code and
compiles it into a shared library cached on disk: with CasADi's
interpreted SX evaluations an interior-point solve takes 2-3 times as long, an Ipopt one
1.2-1.3 times (its own work weighs more: benchmarks/ipopt_compiled.py). The cache is keyed
by a hash of the serialised problem (with, for DenseEvals, the curvature-free
constraints), a tag of this module's derivation, the CasADi version, the platform and the
compiler, so a changed problem never loads a stale library; it lives in
``$PTINTO_OPT_CACHE`` (default ``~/.cache/ptinto-opt``), trusted as :mod:`.libcache` says.
``PTINTO_OPT_COMPILE=0`` keeps the interpreted functions of the same problems
(``PTINTO_OPT_COMPILE_VARIANTS=0``: of the problem variants only); so does a
missing compiler, a failed compilation, a refused cache, or a library that cannot be
loaded or does not fit the problem, each with a warning (counted in ``fallbacks``). A
compiled dense evaluation that fails falls back to the interpreted one once, with a
warning (counted too); an interpreted one that fails raises EvaluationError.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import signal
import subprocess
import sys
import warnings
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import casadi as ca
import numpy as np

from ptinto_opt.errors import EvaluationError
from ptinto_opt.notices import notice
from ptinto_opt.planners.optimiser.solvers import libcache
from ptinto_opt.planners.optimiser.solvers.libcache import cache_dir

# Bumped whenever the derived functions below change, so old libraries are not loaded.
_DERIVATION = "dense-evals-3"
_PENDING: dict[Path, Future] = {}  # compilations in flight (the library or None), per stem
_LOADED: dict[Path, list[ca.Function] | None] = {}  # per library: loaded or refused
_POOLS: list[ThreadPoolExecutor] = []  # the compilers' pool, made on first use
_SLOW = "the optimiser uses interpreted evaluations (slower)"
_PR_SET_PDEATHSIG = 1  # prctl(2)


def _pool() -> ThreadPoolExecutor:
    if not _POOLS:
        _POOLS.append(ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)))
    return _POOLS[0]


def reset() -> None:
    """Forget the libraries this process has loaded or refused, the compilations it has
    started and what :mod:`.libcache` has checked, as a new process starts: evaluations
    built afterwards look their library up in the cache again. Evaluations built before
    keep theirs (a compilation still running finishes for those waiting on it)."""
    _PENDING.clear()
    _LOADED.clear()
    libcache.reset()


def compile_enabled(variant: bool = False) -> bool:
    """Whether evaluations are compiled: not with ``PTINTO_OPT_COMPILE=0``, nor, for a
    problem variant (a formulation beyond the plain walk along +x), with
    ``PTINTO_OPT_COMPILE_VARIANTS=0`` (the test suite's setting: each variant compiles
    for minutes on a machine without it cached)."""
    if os.environ.get("PTINTO_OPT_COMPILE", "1") == "0":
        return False
    return not variant or os.environ.get("PTINTO_OPT_COMPILE_VARIANTS", "1") != "0"


class _Call:
    """A CasADi function evaluated in place on preallocated numpy buffers (no copies
    into DM matrices: those conversions cost more than the compiled evaluation)."""

    def __init__(self, fn: ca.Function):
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        # CasADi stores dense matrices column-major: a (cols, rows) array, transposed.
        self.res = [np.zeros((fn.size2_out(i), fn.size1_out(i))) for i in range(fn.n_out())]
        self._buf, self._run = fn.buffer()
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self._buf.set_res(i, memoryview(r.reshape(-1)))
        self.fn = fn
        # The outputs flat, in CasADi's column-major order, and their addresses (C code
        # reads them in place).
        self.flat = [r.reshape(-1) for r in self.res]
        self.addresses = [r.ctypes.data for r in self.res]

    def run(self, *args: np.ndarray) -> None:
        """Evaluate into the result buffers."""
        for buf, a in zip(self.args, args, strict=True):
            buf[:] = a
        try:
            self._run()
        except RuntimeError as exc:
            raise EvaluationError(f"{self.fn.name()}: "
                                  f"{str(exc).strip().splitlines()[-1]}") from None
        if self._buf.ret():
            raise EvaluationError(f"{self.fn.name()} returned status {self._buf.ret()}")

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        self.run(*args)
        return [r.T.copy() for r in self.res]


class CompiledLibrary:
    """One problem's library of compiled functions: a verified one from the cache, else one
    generated here from ``derive()`` and compiled in the background, waited for only when
    it is loaded. ``key()`` names what the library is made of (the cache key adds CasADi's
    version, the platform and the compiler). ``fallbacks``: 1 where compilation was wanted
    but there is no library (a refused cache or file, a failed build), plus one for each
    library refused on loading; ``derived``: what was derived for a build (reusable as the
    interpreted functions), else None."""

    def __init__(self, name: str, key: Callable[[], str],
                 derive: Callable[[], list[ca.Function]], compile: bool | None):
        self.fallbacks = 0
        self.stem: Path | None = None  # cache_dir() / NAME-KEY, with compilation wanted
        self.lib: Path | None = None  # the library to load, verified or just built
        self.pending: Future | None = None
        self.derived: list[ca.Function] | None = None
        if not (compile_enabled() if compile is None else compile):
            return
        cc = _compiler()
        if cc is None:
            warnings.warn(f"no C compiler found: {_SLOW}", stacklevel=3)
            return
        cache = libcache.usable_dir(cache_dir())
        if cache is None:  # warned there, once per directory
            self.fallbacks = 1
            return
        full = "|".join([key(), ca.__version__, sys.platform, platform.machine(), cc])
        self.stem = cache / f"{name}-{hashlib.sha256(full.encode()).hexdigest()[:20]}"
        self.pending = _PENDING.get(self.stem)
        if self.pending is not None:
            return
        found = libcache.lookup(self.stem)
        if found.lib is not None or not found.rebuild:
            self.lib = found.lib
            self.fallbacks = int(found.lib is None)  # a file in the way, not ours: warned
            return
        self.derived = derive()
        try:  # C generated here: CasADi's symbolics are not safe across threads
            source = _generate(self.derived, self.stem)
        except (RuntimeError, OSError) as exc:
            warnings.warn(f"generating the C code of {self.stem} failed ({_reason(exc)}); "
                          f"{_SLOW}", stacklevel=3)
            self.fallbacks = 1
            return
        # Only gcc runs in the background: the problems built next compile alongside.
        self.pending = _PENDING[self.stem] = _pool().submit(_compile, cc, source, self.stem)

    @property
    def compiling(self) -> bool:
        return self.pending is not None and not self.pending.done()

    def load(self, open_lib: Callable[[Path], list], misfit: Callable[[list], str | None]
             ) -> list | None:
        """The library's functions (``open_lib``), waiting for a compilation still running;
        loaded once per process and checked by ``misfit`` (how they differ from the
        problem's, or None). None when there is no library, or, with a warning, when it
        cannot be used (it is then removed, so that the next run builds it)."""
        if self.pending is not None:
            if not self.pending.done():  # minutes, perhaps, with nothing else to show
                done = sum(f.done() for f in _PENDING.values())
                notice(f"compiling the optimiser's evaluations for this machine (once): "
                       f"{done} of {len(_PENDING)} libraries done, waiting for "
                       f"{self.stem.name}")
            self.lib = self.pending.result()
            self.fallbacks = int(self.lib is None)  # the build failed: warned
            self.pending = None
        lib = self.lib
        if lib is None:
            return None
        if lib in _LOADED:  # checked and, if refused, warned about already
            self.fallbacks += _LOADED[lib] is None
            return _LOADED[lib]
        try:
            funcs = open_lib(lib)
        except RuntimeError as exc:
            why = f"cannot load {lib}: {libcache.load_error(exc, lib)}"
        else:
            bad = misfit(funcs)
            if bad is None:
                _LOADED[lib] = funcs
                return funcs
            why = f"not using {lib}: {bad}, so it was built for another problem"
        self.fall_back(why, ", and the next run rebuilds it", stacklevel=5)
        _LOADED[lib] = None
        libcache.forget(self.stem, lib)
        return None

    def fall_back(self, why: str, then: str = "", stacklevel: int = 3) -> None:
        """Warn that interpreted evaluations are used instead (``why``), and count it."""
        warnings.warn(f"{why}; {_SLOW}{then}", stacklevel=stacklevel)
        self.fallbacks += 1


class DenseEvals:
    """``derivatives(x, p, lam) -> (f, g, grad f, dg/dx, H)`` with H the Hessian of
    f + lam.g over the constraints not in ``no_curvature``, and
    ``fg(x, p) -> (f, g)`` as numpy arrays (dense).

    ``no_curvature``: indices of constraints whose second derivatives the Hessian leaves out
    (their multipliers still weigh everything else): for the planner, the stability
    margins, whose curvature is most of the Hessian's cost and changes no iterate count
    measurably.

    ``fallbacks``: how often compiled evaluations were wanted but interpreted ones are used
    because something failed (a refused or unfit library, a failed build or evaluation).
    """

    def __init__(self, name: str, x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX,
                 compile: bool | None = None, no_curvature: tuple[int, ...] = ()):
        fg = ca.Function(f"{name}_fg", [x, p], [f, g], {"cse": True})
        self._symbols = (name, x, p, f, g, fg, tuple(no_curvature))
        self.compiled = False
        self._failed = 0  # compiled evaluations that failed
        self._names = [f"{name}_{k}" for k in ("all", "fg")]
        self._calls: list[_Call] | None = None
        self._native: Native | bool | None = None  # None: not looked up; False: none
        # The values function determines the derived ones: its serialisation (with what
        # else shapes the library) keys the cache, so a cached library loads without
        # differentiating anything.
        self._library = CompiledLibrary(
            name, lambda: "|".join([fg.serialize(), ",".join(map(str, no_curvature)),
                                    _DERIVATION]),
            lambda: _derived(*self._symbols), compile)

    @property
    def fallbacks(self) -> int:
        return self._library.fallbacks + self._failed

    @property
    def built(self) -> bool:
        """Whether this process derived the functions to build the library (False for a
        library loaded from the cache, or none wanted)."""
        return self._library.derived is not None

    def _interpreted(self) -> list[ca.Function]:
        return self._library.derived or _derived(*self._symbols)

    def _ready(self) -> list[_Call]:
        if self._calls is None:
            funcs = self._library.load(self._open, self._misfit)
            self.compiled = funcs is not None
            self._calls = [_Call(fn) for fn in funcs or self._interpreted()]
        return self._calls

    def _open(self, lib: Path) -> list[ca.Function]:
        return [ca.external(n, str(lib)) for n in self._names]

    def _misfit(self, funcs: list[ca.Function]) -> str | None:
        return _misfit(funcs, self._symbols[5], self._symbols[4].numel())

    def _eval(self, which: int, *args: np.ndarray, raw: bool = False):
        """Function ``which``'s outputs as copies, or with ``raw`` its :class:`_Call`
        holding them."""
        calls = self._calls or self._ready()
        try:
            return _evaluate(calls[which], args, raw)
        except EvaluationError as exc:
            if not self.compiled:
                raise
            warnings.warn(f"the compiled evaluations in {self._library.lib} failed ({exc}); "
                          "the optimiser uses interpreted evaluations from here on (slower)",
                          stacklevel=3)
            self._failed += 1
            self.compiled = False
            self._calls = [_Call(fn) for fn in self._interpreted()]
            return _evaluate(self._calls[which], args, raw)

    @property
    def compiling(self) -> bool:
        """Whether a compilation of these evaluations is still running."""
        return self._library.compiling

    def wait(self) -> bool:
        """Block until the evaluations are loaded; whether they are compiled."""
        self._ready()
        return self.compiled

    def derivatives(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray):
        f, g, gf, j, h = self._eval(0, x, p, lam)
        return float(f[0, 0]), g.ravel(), gf.ravel(), j, h

    def fg(self, x: np.ndarray, p: np.ndarray):
        f, g = self._eval(1, x, p)
        return float(f[0, 0]), g.ravel()

    def native(self) -> Native | None:
        """The compiled functions' C entry points for C code that evaluates them itself
        (:mod:`.ipm_kernel`), their results in the buffers :meth:`derivatives_raw` (and
        the values function's own); None without compiled evaluations."""
        calls = self._calls or self._ready()
        if not self.compiled:
            return None
        if self._native is None:
            self._native = _native(self._library.lib, self._names, calls) or False
        return self._native or None

    @cached_property
    def jacobian_pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """The structural nonzeros of dg/dx by rows (CasADi's sparsity propagation, no
        differentiation): row i's columns, ascending, at ``cols[ptr[i]:ptr[i + 1]]``;
        (ptr, cols) as int64 arrays. Entries outside are exactly zero."""
        ptr, cols = self._symbols[5].jac_sparsity(1, 0).get_crs()
        return np.array(ptr, dtype=np.int64), np.array(cols, dtype=np.int64)

    def derivatives_raw(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray
                        ) -> tuple[list[np.ndarray], list[int]]:
        """What :meth:`derivatives` computes, in place: the outputs f, g, grad f, dg/dx
        and H flat in CasADi's column-major order (dg/dx: ng x nx) and their addresses,
        valid until the next evaluation of this kind (no copies)."""
        call = self._eval(0, x, p, lam, raw=True)
        return call.flat, call.addresses


@dataclass(frozen=True)
class Native:
    """C entry points of a library's derivatives and values functions (CasADi codegen's
    signature ``int f(const double **arg, double **res, casadi_int *iw, double *w, int
    mem)``) and, for each, its tables of argument and result pointers (int64; the
    results point into the :class:`_Call` buffers, the arguments are the caller's to set)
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


def _native(lib: Path | None, names: list[str], calls: list[_Call]) -> Native | None:
    """The entry points of ``names`` in ``lib`` with results in ``calls``' buffers; None
    where the library's number types are not int64 and double."""
    if lib is None:
        return None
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


def _evaluate(call: _Call, args: tuple, raw: bool):
    if raw:
        call.run(*args)
        return call
    return call(*args)


def _derived(name: str, x, p, f, g, fg: ca.Function, no_curvature: tuple[int, ...] = ()
             ) -> list[ca.Function]:
    lam = ca.SX.sym("lam", g.numel())
    skip = set(no_curvature)
    curved = [i for i in range(g.numel()) if i not in skip]
    lagrangian = f + ca.dot(lam[curved], g[curved]) if curved else f
    # One function for everything an iteration needs: the Hessian's passes share the
    # values' and the Jacobian's subexpressions.
    return [
        ca.Function(f"{name}_all", [x, p, lam],
                    [f, g, ca.densify(ca.gradient(f, x)), ca.densify(ca.jacobian(g, x)),
                     ca.densify(ca.hessian(lagrangian, x)[0])], {"cse": True}),
        fg,
    ]


def _signature(fg: ca.Function, ng: int) -> list[tuple[list, list]]:
    """(input, output) sparsities of the functions of :func:`_derived`, known without
    differentiating anything."""
    nx = fg.size1_in(0)
    dense = ca.Sparsity.dense
    ins = [fg.sparsity_in(0), fg.sparsity_in(1)]
    outs = [fg.sparsity_out(0), fg.sparsity_out(1)]
    return [(ins + [dense(ng, 1)], outs + [dense(nx, 1), dense(ng, nx), dense(nx, nx)]),
            (ins, outs)]


def _misfit(funcs: list[ca.Function], fg: ca.Function, ng: int) -> str | None:
    """How loaded functions differ in shape from the problem's, or None."""
    for fn, (ins, outs) in zip(funcs, _signature(fg, ng), strict=True):
        if (fn.n_in(), fn.n_out()) != (len(ins), len(outs)):
            return (f"its {fn.name()} has {fn.n_in()} inputs and {fn.n_out()} outputs, not "
                    f"{len(ins)} and {len(outs)}")
        sides = (("input", fn.sparsity_in, ins), ("output", fn.sparsity_out, outs))
        for kind, have, want in sides:
            for i, sp in enumerate(want):
                if have(i) != sp:
                    return (f"{kind} {i} of its {fn.name()} is {have(i).dim()} with "
                            f"{have(i).nnz()} nonzeros, not {sp.dim()} with {sp.nnz()}")
    return None


def _compiler() -> str | None:
    cc = os.environ.get("CC")
    return cc if cc and shutil.which(cc) else shutil.which("gcc") or shutil.which("cc")


def _generate(funcs: list[ca.Function], stem: Path) -> Path:
    """The C source of ``funcs``, in a fresh directory next to ``stem``."""
    tmp = str(libcache.build_dir(stem))
    try:
        cg = ca.CodeGenerator("evals.c", {"with_header": False})
        for fn in funcs:
            cg.add(fn)
        cg.generate(tmp + os.sep)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return Path(tmp) / "evals.c"


def _compile(cc: str, source: Path, stem: Path) -> Path | None:
    """Compile ``source`` into the cache as a library of ``stem`` (:func:`.libcache.install`
    renames it into place, so a concurrent process sees all or nothing); its path, or
    None with a warning when it fails."""
    part = source.parent / "evals.so"
    try:
        subprocess.run([cc, "-O1", "-shared", "-fPIC", str(source), "-o", str(part)],
                       check=True, capture_output=True, timeout=900,
                       preexec_fn=_ends_with_parent())
        return libcache.install(part, stem)
    except (OSError, subprocess.SubprocessError) as exc:
        warnings.warn(f"compiling {stem} failed ({_reason(exc)}); {_SLOW}", stacklevel=2)
        return None
    finally:
        shutil.rmtree(source.parent, ignore_errors=True)


def _ends_with_parent() -> Callable[[], None] | None:
    """A ``preexec_fn`` by which the kernel kills the compiler when the thread that started
    it ends (Linux's PR_SET_PDEATHSIG), so that a compiler does not outlive a run killed
    outright; None where that is not available (the compiler then finishes its file)."""
    if not sys.platform.startswith("linux"):
        return None
    try:  # looked up here: the child, forked from a threaded process, only makes the call
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    parent, kill = os.getpid(), int(signal.SIGKILL)

    def set_death_signal() -> None:
        prctl(_PR_SET_PDEATHSIG, kill)
        if os.getppid() != parent:  # the run ended before the call
            os._exit(1)

    return set_death_signal


def _reason(exc: Exception) -> str:
    """The last line of what went wrong, without the paths and commands around it."""
    if isinstance(exc, subprocess.CalledProcessError):
        lines = (exc.stderr or b"").decode(errors="replace").strip().splitlines()
        return lines[-1] if lines else f"the compiler exited with status {exc.returncode}"
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    lines = str(exc).strip().splitlines()
    return lines[-1] if lines else type(exc).__name__
