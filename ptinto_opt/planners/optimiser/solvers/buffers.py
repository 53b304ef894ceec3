"""A CasADi function evaluated in place on preallocated numpy buffers, for
:mod:`.evals` (and, through their addresses, C code that reads the results)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ptinto_opt.errors import EvaluationError


class BufferedCall:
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

    def __call__(self, *args: np.ndarray, copy: bool = True) -> list[np.ndarray]:
        """Evaluate at ``args``: the outputs as (rows, cols) copies, or with ``copy``
        False the flat buffers themselves (valid until the next call)."""
        for buf, a in zip(self.args, args, strict=True):
            buf[:] = a
        try:
            self._run()
        except RuntimeError as exc:
            raise EvaluationError(f"{self.fn.name()}: "
                                  f"{str(exc).strip().splitlines()[-1]}") from None
        if self._buf.ret():
            raise EvaluationError(f"{self.fn.name()} returned status {self._buf.ret()}")
        return [r.T.copy() for r in self.res] if copy else self.flat
