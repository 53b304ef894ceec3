"""Dense function evaluations of an NLP for :mod:`.ipm`, compiled once.

From the problem's CasADi expressions this builds two functions (values, dense first
derivatives and the dense Hessian of the Lagrangian, without the constraints declared
curvature-free, in one pass; values only, for line searches) and, where a C compiler is
available, generates their C code and compiles it into a shared library cached on disk:
with CasADi's interpreted SX evaluations a solve takes 2-3 times as long. The cache is
keyed by a hash of the serialised values function and the curvature-free constraints
(which determine the derived ones), a tag of this module's derivation, the CasADi version,
the platform and the compiler, so a changed problem never loads a stale library; it lives
in ``$PTINTO_OPT_CACHE`` (default ``~/.cache/ptinto-opt``), trusted as :mod:`.libcache`
says. ``PTINTO_OPT_COMPILE=0`` keeps the interpreted functions of the same problems; so
does a missing compiler, a failed compilation, a refused cache, or a library that cannot
be loaded or does not fit the problem, each with a warning. A compiled evaluation that
fails falls back to the interpreted one once, with a warning (counted in
:attr:`DenseEvals.fallbacks`); an interpreted one that fails raises EvaluationError.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import warnings
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import casadi as ca
import numpy as np

from ...errors import EvaluationError
from . import libcache
from .libcache import cache_dir

# Bumped whenever the derived functions below change, so old libraries are not loaded.
_DERIVATION = "dense-evals-3"
_PENDING: dict[Path, Future] = {}  # compilations in flight (the library or None), per stem
_LOADED: dict[Path, list[ca.Function] | None] = {}  # per library: loaded or refused
_POOLS: list[ThreadPoolExecutor] = []  # the compilers' pool, made on first use
_SLOW = "the optimiser uses interpreted evaluations (slower)"


def _pool() -> ThreadPoolExecutor:
    if not _POOLS:
        _POOLS.append(ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)))
    return _POOLS[0]


def compile_enabled() -> bool:
    return os.environ.get("PTINTO_OPT_COMPILE", "1") != "0"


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

    def __call__(self, *args: np.ndarray) -> list[np.ndarray]:
        for buf, a in zip(self.args, args, strict=True):
            buf[:] = a
        try:
            self._run()
        except RuntimeError as exc:
            raise EvaluationError(f"{self.fn.name()}: "
                                  f"{str(exc).strip().splitlines()[-1]}") from None
        if self._buf.ret():
            raise EvaluationError(f"{self.fn.name()} returned status {self._buf.ret()}")
        return [r.T.copy() for r in self.res]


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
        self.fallbacks = 0
        self._names = [f"{name}_{k}" for k in ("all", "fg")]
        self._stem: Path | None = None  # cache_dir() / NAME-KEY, with compilation wanted
        self._lib: Path | None = None  # the library to load, verified or just built
        self._pending: Future | None = None
        self._funcs: list[ca.Function] | None = None
        self._calls: list[_Call] | None = None
        if not (compile_enabled() if compile is None else compile):
            return
        cc = _compiler()
        if cc is None:
            warnings.warn("no C compiler found: the optimiser uses interpreted evaluations "
                          "(slower)", stacklevel=2)
            return
        # The values function determines the derived ones: its serialisation (with what
        # else shapes the library) keys the cache, so a cached library loads without
        # differentiating anything.
        key = "|".join([fg.serialize(), ",".join(map(str, no_curvature)), _DERIVATION,
                        ca.__version__, sys.platform,
                        platform.machine(), cc])
        cache = libcache.usable_dir(cache_dir())
        if cache is None:  # warned there, once per directory
            self.fallbacks = 1
            return
        self._stem = cache / f"{name}-{hashlib.sha256(key.encode()).hexdigest()[:20]}"
        self._pending = _PENDING.get(self._stem)
        if self._pending is not None:
            return
        found = libcache.lookup(self._stem)
        if found.lib is not None or not found.rebuild:
            self._lib = found.lib
            self.fallbacks = int(found.lib is None)  # a file in the way, not ours: warned
            return
        self._funcs = _derived(*self._symbols)
        try:  # C generated here: CasADi's symbolics are not safe across threads
            source = _generate(self._funcs, self._stem)
        except (RuntimeError, OSError) as exc:
            warnings.warn(f"generating the C code of {self._stem} failed ({_reason(exc)}); "
                          f"{_SLOW}", stacklevel=2)
            self.fallbacks = 1
            return
        # Only gcc runs in the background: the problems built next compile alongside.
        self._pending = _PENDING[self._stem] = _pool().submit(_compile, cc, source,
                                                            self._stem)

    def _ready(self) -> list[_Call]:
        if self._calls is None:
            if self._pending is not None:
                self._lib = self._pending.result()
                self.fallbacks = int(self._lib is None)  # the build failed: warned
            funcs = self._load(self._lib) if self._lib is not None else None
            self.compiled = funcs is not None
            if funcs is None:
                funcs = self._funcs or _derived(*self._symbols)
            self._calls = [_Call(fn) for fn in funcs]
        return self._calls

    def _load(self, lib: Path) -> list[ca.Function] | None:
        """The library's functions, loaded once per process and checked against the
        problem; None, with a warning, when they cannot be used."""
        if lib in _LOADED:  # checked and, if refused, warned about already
            self.fallbacks += _LOADED[lib] is None
            return _LOADED[lib]
        try:
            funcs = [ca.external(n, str(lib)) for n in self._names]
        except RuntimeError as exc:
            why = f"cannot load {lib}: {libcache.load_error(exc, lib)}"
        else:
            misfit = _misfit(funcs, self._symbols[5], self._symbols[4].numel())
            if misfit is None:
                _LOADED[lib] = funcs
                return funcs
            why = f"not using {lib}: {misfit}, so it was built for another problem"
        warnings.warn(f"{why}; {_SLOW}, and the next run rebuilds it", stacklevel=4)
        self.fallbacks += 1
        _LOADED[lib] = None
        libcache.forget(self._stem, lib)
        return None

    def _eval(self, which: int, *args: np.ndarray) -> list[np.ndarray]:
        calls = self._calls or self._ready()
        try:
            return calls[which](*args)
        except EvaluationError as exc:
            if not self.compiled:
                raise
            warnings.warn(f"the compiled evaluations in {self._lib} failed ({exc}); the "
                          "optimiser uses interpreted evaluations from here on (slower)",
                          stacklevel=3)
            self.fallbacks += 1
            self.compiled = False
            self._calls = [_Call(fn) for fn in self._funcs or _derived(*self._symbols)]
            return self._calls[which](*args)

    @property
    def compiling(self) -> bool:
        """Whether a compilation of these evaluations is still running."""
        return self._pending is not None and not self._pending.done()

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
    tmp = tempfile.mkdtemp(prefix=stem.name + ".", suffix=".build", dir=stem.parent)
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
                       check=True, capture_output=True, timeout=900)
        return libcache.install(part, stem)
    except (OSError, subprocess.SubprocessError) as exc:
        warnings.warn(f"compiling {stem} failed ({_reason(exc)}); {_SLOW}", stacklevel=2)
        return None
    finally:
        shutil.rmtree(source.parent, ignore_errors=True)


def _reason(exc: Exception) -> str:
    """The last line of what went wrong, without the paths and commands around it."""
    if isinstance(exc, subprocess.CalledProcessError):
        lines = (exc.stderr or b"").decode(errors="replace").strip().splitlines()
        return lines[-1] if lines else f"the compiler exited with status {exc.returncode}"
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    lines = str(exc).strip().splitlines()
    return lines[-1] if lines else type(exc).__name__
