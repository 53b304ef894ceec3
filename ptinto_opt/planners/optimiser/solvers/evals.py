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
from pathlib import Path

import casadi as ca
import numpy as np

from ptinto_opt.errors import EvaluationError
from ptinto_opt.notices import notice
from ptinto_opt.planners.optimiser.solvers import libcache
from ptinto_opt.planners.optimiser.solvers.buffers import BufferedCall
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
        cc = compiler()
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
        self.values_function = fg  # f and g of (x, p), as CasADi builds them
        self._symbols = (name, x, p, f, g, fg, tuple(no_curvature))
        self.compiled = False
        self._failed = 0  # compiled evaluations that failed
        self._names = [f"{name}_{k}" for k in ("all", "fg")]
        self._calls: list[BufferedCall] | None = None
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

    def _ready(self) -> list[BufferedCall]:
        if self._calls is None:
            funcs = self._library.load(self._open, self._misfit)
            self.compiled = funcs is not None
            self._calls = [BufferedCall(fn) for fn in funcs or self._interpreted()]
        return self._calls

    def _open(self, lib: Path) -> list[ca.Function]:
        return [ca.external(n, str(lib)) for n in self._names]

    def _misfit(self, funcs: list[ca.Function]) -> str | None:
        return _misfit(funcs, self._symbols[5], self._symbols[4].numel())

    def _eval(self, which: int, *args: np.ndarray, copy: bool = True) -> list[np.ndarray]:
        calls = self._calls or self._ready()
        try:
            return calls[which](*args, copy=copy)
        except EvaluationError as exc:
            if not self.compiled:
                raise
            warnings.warn(f"the compiled evaluations in {self._library.lib} failed ({exc}); "
                          "the optimiser uses interpreted evaluations from here on (slower)",
                          stacklevel=3)
            self._failed += 1
            self.compiled = False
            self._calls = [BufferedCall(fn) for fn in self._interpreted()]
            return self._calls[which](*args, copy=copy)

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

    def compiled_calls(self) -> tuple[Path, list[str], list[BufferedCall]] | None:
        """The compiled library, its functions' names and their :class:`BufferedCall` buffers
        (derivatives, values), for C code that calls them itself; None without compiled
        evaluations (not built, refused, or fallen back)."""
        calls = self._calls or self._ready()
        if not self.compiled or self._library.lib is None:
            return None
        return self._library.lib, self._names, calls

    def derivatives_raw(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray
                        ) -> list[np.ndarray]:
        """What :meth:`derivatives` computes, in place: the outputs f, g, grad f, dg/dx
        and H flat in CasADi's column-major order (dg/dx: ng x nx), valid until the next
        evaluation of this kind (no copies)."""
        return self._eval(0, x, p, lam, copy=False)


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


def compiler() -> str | None:
    """The C compiler: ``$CC`` where it exists, else gcc or cc on the path, else None."""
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
