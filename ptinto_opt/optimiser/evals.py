"""Dense function evaluations of an NLP for :mod:`ptinto_opt.optimiser.ipm`, compiled once.

From the problem's CasADi expressions this builds two functions (values, dense first
derivatives and the dense Hessian of the Lagrangian in one pass; values only, for line
searches)
and, where a C compiler is available, generates their C code and compiles it into a
shared library cached on disk: CasADi's interpreted SX evaluations are ~4x slower and
were half the time of a solve. The cache is keyed by a hash of the generated code, so a
change of the problem can never load a stale library; it lives in ``$PTINTO_OPT_CACHE``
(default ``~/.cache/ptinto-opt``). ``PTINTO_OPT_COMPILE=0`` keeps the interpreted
functions (same numbers, slower); so does a missing or failing compiler, with one warning.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import casadi as ca
import numpy as np

# Bumped whenever the derived functions below change, so old libraries are not loaded.
_DERIVATION = "dense-evals-2"
_POOL = ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1))  # compiler runs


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
    """``derivatives(x, p, lam) -> (f, g, grad f, dg/dx, d2(f + lam.g)/dx2)`` and
    ``fg(x, p) -> (f, g)`` as numpy arrays (dense)."""

    def __init__(self, name: str, x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX,
                 compile: bool | None = None):
        fg = ca.Function(f"{name}_fg", [x, p], [f, g], {"cse": True})
        self.compiled = False
        self._names = [f"{name}_{k}" for k in ("all", "fg")]
        self._lib: Path | None = None
        self._pending: Future | None = None
        self._funcs: list[ca.Function] | None = None
        self._calls: list[_Call] | None = None
        if compile_enabled() if compile is None else compile:
            # The values function determines the derived ones: its serialisation keys
            # the cache, so a cached library loads without differentiating anything.
            digest = hashlib.sha256(fg.serialize().encode() + _DERIVATION.encode()
                                    + ca.__version__.encode()).hexdigest()[:20]
            self._lib = cache_dir() / f"{name}-{digest}.so"
            if not self._lib.exists():
                self._funcs = _derived(name, x, p, f, g, fg)
                # Compiled in the background: the problems built next compile alongside.
                self._pending = _POOL.submit(_compile, self._funcs, self._lib)
        else:
            self._funcs = _derived(name, x, p, f, g, fg)

    def _ready(self) -> list[_Call]:
        if self._calls is None:
            if self._pending is not None:
                self._pending.result()
            if self._lib is not None and self._lib.exists():
                funcs = [ca.external(n, str(self._lib)) for n in self._names]
                self.compiled = True
            else:  # compilation failed (warned): interpreted evaluations
                funcs = self._funcs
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


def _derived(name: str, x, p, f, g, fg: ca.Function) -> list[ca.Function]:
    lam = ca.SX.sym("lam", g.numel())
    # One function for everything an iteration needs: the Hessian's passes share the
    # values' and the Jacobian's subexpressions.
    return [
        ca.Function(f"{name}_all", [x, p, lam],
                    [f, g, ca.densify(ca.gradient(f, x)), ca.densify(ca.jacobian(g, x)),
                     ca.densify(ca.hessian(f + ca.dot(lam, g), x)[0])], {"cse": True}),
        fg,
    ]


def _compiler() -> str | None:
    cc = os.environ.get("CC")
    return cc if cc and shutil.which(cc) else shutil.which("gcc") or shutil.which("cc")


def _compile(funcs: list[ca.Function], lib: Path) -> None:
    """Generate C for ``funcs`` and compile it to ``lib`` (a warning when it cannot)."""
    cc = _compiler()
    if cc is None:
        warnings.warn("no C compiler found: the optimiser uses interpreted evaluations "
                      "(slower)", stacklevel=4)
        return
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator("evals.c", {"with_header": False})
        for fn in funcs:
            cg.add(fn)
        cg.generate(tmp + os.sep)
        try:
            lib.parent.mkdir(parents=True, exist_ok=True)
            part = lib.with_suffix(f".{os.getpid()}.part")
            subprocess.run([cc, "-O1", "-shared", "-fPIC", os.path.join(tmp, "evals.c"),
                            "-o", str(part)], check=True, capture_output=True, timeout=900)
            os.replace(part, lib)  # atomic: a concurrent process sees all or nothing
        except (OSError, subprocess.SubprocessError) as exc:
            warnings.warn(f"compiling the optimiser's evaluations failed ({exc}); using "
                          "interpreted evaluations (slower)", stacklevel=4)
