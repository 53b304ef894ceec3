"""Ipopt's evaluations of an NLP, compiled like the interior-point method's.

The functions a CasADi Ipopt solver of the problem evaluates (what its
``generate_dependencies`` writes: the problem, the gradient, the Jacobian, the exact
Hessian of the Lagrangian) go into one library made, cached and trusted by
:class:`.evals.CompiledLibrary`, and are handed to ``ca.nlpsol`` as external functions.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca

from ptinto_opt.planners.optimiser.solvers.evals import CompiledLibrary

# Bumped whenever the derived functions change, so old libraries are not loaded.
_DERIVATION = "ipopt-evals-1"
# The functions an Ipopt nlpsol evaluates, by CasADi's names (a test checks them).
FUNCTIONS = ("nlp", "nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_hess_l", "nlp_jac_g")


class IpoptEvals:
    """Ipopt's evaluations of an NLP ``{x, p, f, g}`` (CasADi's own: f, g, their
    derivatives and the exact Hessian of the Lagrangian, what ``generate_dependencies``
    writes), compiled once into a library cached like :class:`.evals.DenseEvals`'s.
    :meth:`nlpsol` is Ipopt on them, :attr:`compiling` says whether that has to wait.

    ``fallbacks``: as :attr:`.evals.DenseEvals.fallbacks` (no evaluation falls back: inside
    Ipopt a failed one is a failed solve, whichever evaluations made it).
    """

    def __init__(self, name: str, nlp: dict, compile: bool | None = None):
        self._nlp = nlp
        self._oracle = ca.Function("nlp", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
        self.compiled = False
        # The problem determines the derived functions: its serialisation keys the cache.
        self._library = CompiledLibrary(
            name, lambda: f"{self._oracle.serialize()}|{_DERIVATION}", self._derived, compile)

    @property
    def fallbacks(self) -> int:
        return self._library.fallbacks

    @property
    def built(self) -> bool:
        """Whether this process derived the functions to build the library (False for a
        library loaded from the cache, or none wanted)."""
        return self._library.derived is not None

    @property
    def compiling(self) -> bool:
        """Whether the compilation of the library is still running."""
        return self._library.compiling

    def _derived(self) -> list[ca.Function]:
        solver = ca.nlpsol("nlp", "ipopt", self._nlp)  # Ipopt's options shape none of them
        return [solver.oracle()] + [solver.get_function(n) for n in solver.get_function()]

    def _open(self, lib: Path) -> list[ca.Function | None]:
        found = ca.Importer(str(lib), "dll")
        return [ca.external(n, found) if found.has_function(n) else None for n in FUNCTIONS]

    def _misfit(self, funcs: list[ca.Function | None]) -> str | None:
        return misfit(funcs, self._oracle)

    def wait(self) -> bool:
        """Block until the library is loaded; whether :meth:`nlpsol` runs on it."""
        return self._load() is not None

    def _load(self) -> ca.Function | None:
        funcs = self._library.load(self._open, self._misfit)
        self.compiled = funcs is not None
        return funcs[0] if funcs else None

    def nlpsol(self, name: str, options: dict) -> ca.Function | None:
        """Ipopt with ``options`` on the compiled evaluations (waiting for a compilation
        still running); None where there are none (not wanted, or warned and counted)."""
        oracle = self._load()
        if oracle is None:
            return None
        try:  # its derivatives come from the same library (CasADi looks them up by name)
            return ca.nlpsol(name, "ipopt", oracle, options)
        except RuntimeError as exc:
            reason = str(exc).strip().splitlines()[-1]
            self._library.fall_back(f"Ipopt cannot run on {self._library.lib} ({reason})")
            self.compiled = False
            return None


def _signature(oracle: ca.Function) -> dict[str, tuple[list, list]]:
    """(input, output) sizes of each function of :data:`FUNCTIONS` for the problem
    ``oracle`` (x, p) -> (f, g), known without differentiating anything."""
    nx, ng = oracle.size1_in(0), oracle.size1_out(1)
    x, p, f, g = (oracle.size_in(0), oracle.size_in(1), oracle.size_out(0),
                  oracle.size_out(1))
    lam = [(1, 1), (ng, 1)]
    return {"nlp": ([x, p], [f, g]), "nlp_f": ([x, p], [f]), "nlp_g": ([x, p], [g]),
            "nlp_grad": ([x, p, *lam], [f, g, x, p]), "nlp_grad_f": ([x, p], [f, x]),
            "nlp_jac_g": ([x, p], [g, (ng, nx)]), "nlp_hess_l": ([x, p, *lam], [(nx, nx)])}


def misfit(funcs: list[ca.Function | None], oracle: ca.Function) -> str | None:
    """How the functions loaded for an Ipopt library differ from the problem's: a missing
    one, other sizes, or a problem function ``nlp`` of other sparsity; or None."""
    want = _signature(oracle)
    for name, fn in zip(FUNCTIONS, funcs, strict=True):
        if fn is None:
            return f"it has no function {name}"
        ins, outs = want[name]
        if (fn.n_in(), fn.n_out()) != (len(ins), len(outs)):
            return (f"its {name} has {fn.n_in()} inputs and {fn.n_out()} outputs, not "
                    f"{len(ins)} and {len(outs)}")
        for kind, have, sizes in (("input", fn.size_in, ins), ("output", fn.size_out, outs)):
            for i, size in enumerate(sizes):
                if have(i) != size:
                    return (f"{kind} {i} of its {name} is {have(i)[0]}x{have(i)[1]}, not "
                            f"{size[0]}x{size[1]}")
    nlp = funcs[0]
    for kind, n, have, want_sp in (("input", 2, nlp.sparsity_in, oracle.sparsity_in),
                                   ("output", 2, nlp.sparsity_out, oracle.sparsity_out)):
        for i in range(n):
            if have(i) != want_sp(i):
                return (f"{kind} {i} of its nlp has {have(i).nnz()} nonzeros, not "
                        f"{want_sp(i).nnz()}")
    return None
