"""Dense function evaluations of an NLP for :mod:`.ipm`, compiled once.

From the problem's CasADi expressions this builds two functions (values, dense first
derivatives and the dense Hessian of the Lagrangian, without the constraints declared
curvature-free, in one pass; values only, for line searches) and, where a C compiler is
available, generates their C code and compiles it into a shared library cached on disk:
with CasADi's interpreted SX evaluations a solve takes 2-3 times as long. The cache is
keyed by a hash of the serialised values function and the curvature-free constraints
(which determine the derived ones), a tag of this module's derivation, the CasADi version,
the platform and the compiler, so a changed problem never loads a stale library; it lives
in ``$PTINTO_OPT_CACHE`` (default ``~/.cache/ptinto-opt``).
``PTINTO_OPT_COMPILE=0`` keeps the interpreted functions of the same problems; so does a
missing compiler, a failed compilation or a library that cannot be loaded, each with a
warning.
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

# Bumped whenever the derived functions below change, so old libraries are not loaded.
_DERIVATION = "dense-evals-3"
_PENDING: dict[Path, Future] = {}  # compilations in flight, per library
_POOLS: list[ThreadPoolExecutor] = []  # the compilers' pool, made on first use


def _pool() -> ThreadPoolExecutor:
    if not _POOLS:
        _POOLS.append(ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)))
    return _POOLS[0]


def cache_dir() -> Path:
    env = os.environ.get("PTINTO_OPT_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    return Path(base) / "ptinto-opt"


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
        self._run()
        return [r.T.copy() for r in self.res]


class DenseEvals:
    """``derivatives(x, p, lam) -> (f, g, grad f, dg/dx, H)`` with H the Hessian of
    f + lam.g over the constraints not in ``no_curvature``, and
    ``fg(x, p) -> (f, g)`` as numpy arrays (dense).

    ``no_curvature``: indices of constraints whose second derivatives the Hessian leaves out
    (their multipliers still weigh everything else): for the planner, the stability
    margins, whose curvature is most of the Hessian's cost and changes no iterate count
    measurably.
    """

    def __init__(self, name: str, x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX,
                 compile: bool | None = None, no_curvature: tuple[int, ...] = ()):
        fg = ca.Function(f"{name}_fg", [x, p], [f, g], {"cse": True})
        self._symbols = (name, x, p, f, g, fg, tuple(no_curvature))
        self.compiled = False
        self._names = [f"{name}_{k}" for k in ("all", "fg")]
        self._lib: Path | None = None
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
        self._lib = cache_dir() / f"{name}-{hashlib.sha256(key.encode()).hexdigest()[:20]}.so"
        if self._lib.exists():
            return
        self._pending = _PENDING.get(self._lib)
        if self._pending is None:
            self._funcs = _derived(*self._symbols)
            try:  # C generated here: CasADi's symbolics are not safe across threads
                source = _generate(self._funcs, self._lib)
            except Exception as exc:  # any failure here: interpreted evaluations instead
                warnings.warn(f"generating the optimiser's C code failed ({exc}); using "
                              "interpreted evaluations (slower)", stacklevel=2)
                self._lib = None
                return
            # Only gcc runs in the background: the problems built next compile alongside.
            self._pending = _PENDING[self._lib] = _pool().submit(_compile, cc, source,
                                                               self._lib)

    def _ready(self) -> list[_Call]:
        if self._calls is None:
            if self._pending is not None:
                self._pending.result()
            funcs = None
            if self._lib is not None and self._lib.exists():
                try:
                    funcs = [ca.external(n, str(self._lib)) for n in self._names]
                    self.compiled = True
                except RuntimeError as exc:  # a damaged or foreign library in the cache
                    warnings.warn(f"cannot load {self._lib} ({str(exc).splitlines()[-1]}); "
                                  "using interpreted evaluations (slower)", stacklevel=3)
            if funcs is None:
                funcs = self._funcs or _derived(*self._symbols)
            self._calls = [_Call(fn) for fn in funcs]
        return self._calls

    @property
    def compiling(self) -> bool:
        """Whether a compilation of these evaluations is still running."""
        return self._pending is not None and not self._pending.done()

    def wait(self) -> bool:
        """Block until the evaluations are loaded; whether they are compiled."""
        self._ready()
        return self.compiled

    def derivatives(self, x: np.ndarray, p: np.ndarray, lam: np.ndarray):
        f, g, gf, j, h = self._ready()[0](x, p, lam)
        return float(f[0, 0]), g.ravel(), gf.ravel(), j, h

    def fg(self, x: np.ndarray, p: np.ndarray):
        f, g = self._ready()[1](x, p)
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


def _compiler() -> str | None:
    cc = os.environ.get("CC")
    return cc if cc and shutil.which(cc) else shutil.which("gcc") or shutil.which("cc")


def _generate(funcs: list[ca.Function], lib: Path) -> Path:
    """The C source of ``funcs``, in a fresh directory next to ``lib``."""
    lib.parent.mkdir(parents=True, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix=lib.stem + ".", dir=lib.parent)
    try:
        cg = ca.CodeGenerator("evals.c", {"with_header": False})
        for fn in funcs:
            cg.add(fn)
        cg.generate(tmp + os.sep)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return Path(tmp) / "evals.c"


def _compile(cc: str, source: Path, lib: Path) -> None:
    """Compile ``source`` to ``lib`` through a temporary file renamed into place (so a
    concurrent process sees all or nothing); a warning when it fails."""
    part = source.parent / "evals.so.part"
    try:
        subprocess.run([cc, "-O1", "-shared", "-fPIC", str(source), "-o", str(part)],
                       check=True, capture_output=True, timeout=900)
        os.replace(part, lib)
    except (OSError, subprocess.SubprocessError) as exc:
        warnings.warn(f"compiling the optimiser's evaluations failed ({exc}); using "
                      "interpreted evaluations (slower)", stacklevel=2)
    finally:
        shutil.rmtree(source.parent, ignore_errors=True)
