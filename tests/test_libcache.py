"""The compiled cache: a damaged, planted, untrusted or foreign library is never loaded.

Each case leaves the run going, with compiled evaluations rebuilt or interpreted ones and
one warning. "A later run" is simulated in-process by forgetting what this process has
verified and loaded (``later_run``); files are always replaced under fresh names, since a
library this process has loaded is never looked at again (which is the point).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ptinto_opt.planners.optimiser.solvers import evals, libcache
from ptinto_opt.planners.optimiser.solvers.evals import DenseEvals

ROOT = Path(__file__).resolve().parent.parent
pytestmark = pytest.mark.skipif(evals.compiler() is None, reason="needs a C compiler")
PLANTED_C = r"""
#include <stdio.h>
#include <stdlib.h>
__attribute__((constructor)) static void planted(void) {
    const char *mark = getenv("PTINTO_TEST_PLANTED");
    FILE *f = mark ? fopen(mark, "w") : NULL;
    if (f) { fputs("the planted constructor ran", f); fclose(f); }
}
"""


def small_nlp():
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p", 2)
    f = (x[0] - p[0]) ** 2 + ca.sin(x[1]) * x[2] + p[1] * x[2] ** 3
    g = ca.vertcat(x[0] * x[1], ca.exp(x[2]) - x[0], ca.atan2(x[1], 1 + x[0] ** 2))
    return x, p, f, g


def small(**kw) -> DenseEvals:
    return DenseEvals("small", *small_nlp(), compile=True, **kw)


def loaded(**kw) -> DenseEvals:
    ev = small(**kw)
    ev.wait()
    return ev


def values(ev: DenseEvals) -> list[np.ndarray]:
    x, p, lam = np.array([0.3, -0.2, 0.5]), np.array([0.1, 0.7]), np.array([1.0, -2.0, 0.5])
    return [np.atleast_1d(v) for v in ev.derivatives(x, p, lam) + ev.fg(x, p)]


def same_values(ev: DenseEvals) -> bool:
    ref = DenseEvals("small", *small_nlp(), compile=False)
    return all(np.allclose(a, b, atol=1e-12) for a, b in zip(values(ev), values(ref),
                                                              strict=True))


@pytest.fixture
def later_run():
    """Forget what this process verified and loaded, as a later run starts (and once more
    after the test, so that no test sees another's cache as checked)."""
    evals.reset()
    yield evals.reset
    evals.reset()


@pytest.fixture
def cache(tmp_path, monkeypatch, later_run) -> Path:
    """A cache holding the small problem's library, as a later run finds it."""
    path = tmp_path / "cache"
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(path))
    assert small().wait()
    later_run()
    return path


def recorded(cache: Path) -> tuple[Path, Path]:
    """(the digest record, the library it names) of the small problem."""
    (record,) = cache.glob("small-*.sha256")
    return record, cache / record.read_text().split()[1]


def plant(where: Path, tmp_path: Path, monkeypatch) -> Path:
    """A library whose constructor leaves a mark, compiled to ``where``; the mark."""
    source = tmp_path / "planted.c"
    source.write_text(PLANTED_C)
    subprocess.run([evals.compiler(), "-shared", "-fPIC", str(source), "-o", str(where)],
                   check=True)
    mark = tmp_path / "planted-ran"
    monkeypatch.setenv("PTINTO_TEST_PLANTED", str(mark))
    return mark


def forge(record: Path, lib: Path) -> None:
    """Record ``lib``'s true digest for ``record``'s problem (what an intruder can do)."""
    import hashlib

    record.write_text(f"{hashlib.sha256(lib.read_bytes()).hexdigest()}  {lib.name}\n")


def fresh_name(record: Path) -> Path:
    return record.with_name(record.name.replace(".sha256", ".planted.so"))


def caught(fn):
    with warnings.catch_warnings(record=True) as found:
        warnings.simplefilter("always")
        out = fn()
    return out, [str(w.message) for w in found]


DAMAGED = """
import json, sys, warnings
warnings.simplefilter("always")
sys.path.insert(0, "tests")
from test_libcache import small, same_values
found = []
for cache in sys.argv[1:]:
    import os
    os.environ["PTINTO_OPT_CACHE"] = cache
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        ev = small()
        found.append([ev.wait(), same_values(ev), [str(m.message) for m in w]])
print(json.dumps(found))
"""


def test_a_truncated_or_bit_flipped_library_is_rebuilt_in_a_fresh_file(cache, tmp_path):
    _, lib = recorded(cache)
    size = lib.stat().st_size
    caches = []
    for damage in ("4k", "half", "flip"):
        copy = tmp_path / damage
        shutil.copytree(cache, copy)
        target = copy / lib.name
        if damage == "flip":  # one byte in the code, past the ELF header
            data = bytearray(target.read_bytes())
            data[size // 2] ^= 0xFF
            target.write_bytes(bytes(data))
        else:
            os.truncate(target, 4096 if damage == "4k" else size // 2)
        caches.append(copy)
    # A later run in its own process: a damaged library loaded would die of SIGBUS or
    # SIGSEGV here.
    proc = subprocess.run([sys.executable, "-c", DAMAGED, *map(str, caches)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for copy, (compiled, same, messages) in zip(caches, json.loads(proc.stdout),
                                                strict=True):
        assert compiled and same
        assert messages == [f"not loading {copy / lib.name}: its bytes differ from the "
                            "digest recorded when it was built (damaged or altered); "
                            "rebuilding it"]
        record, rebuilt = recorded(copy)
        assert rebuilt.name != lib.name and not (copy / lib.name).exists()
        assert sorted(p.name for p in copy.iterdir()) == sorted([record.name, rebuilt.name])


def test_a_library_without_a_digest_record_is_never_loaded(cache, tmp_path, monkeypatch):
    record, lib = recorded(cache)
    record.unlink()
    # Planted under the predictable name and under the name the record gave.
    predictable = cache / (record.name.removesuffix(".sha256") + ".so")
    mark = plant(predictable, tmp_path, monkeypatch)
    lib.unlink()
    shutil.copy(predictable, lib)
    ev, messages = caught(loaded)
    assert ev.compiled and same_values(ev) and messages == []
    assert not mark.exists()
    assert recorded(cache)[1] not in (lib, predictable)  # built afresh


@pytest.mark.parametrize("mode", [0o777, 0o1777, 0o770, 0o775])
def test_a_cache_others_can_write_is_never_loaded_from(cache, tmp_path, monkeypatch, mode):
    record, lib = recorded(cache)
    planted = fresh_name(record)
    mark = plant(planted, tmp_path, monkeypatch)
    forge(record, planted)
    os.chmod(cache, mode)
    try:
        (a, b), messages = caught(lambda: (small(), small(no_curvature=(1,))))
        assert not a.wait() and not b.wait() and same_values(a)
    finally:
        os.chmod(cache, 0o700)
    who = "group and others" if mode & 0o002 else "group"
    assert messages == [f"not using the compiled-evaluation cache {cache}: it is writable "
                        f"by {who}; the optimiser uses interpreted evaluations (slower)"]
    assert (a.fallbacks, b.fallbacks) == (1, 1)
    assert not mark.exists() and len(list(cache.glob("*.so"))) == 2  # nothing built there


@pytest.mark.skipif(os.geteuid() != 0, reason="simulating another owner needs root")
@pytest.mark.parametrize("which", ["directory", "record", "library"])
def test_a_cache_or_file_owned_by_another_user_is_never_loaded(cache, tmp_path, monkeypatch,
                                                               which):
    record, lib = recorded(cache)
    planted = fresh_name(record)
    mark = plant(planted, tmp_path, monkeypatch)
    forge(record, planted)
    path = {"directory": cache, "record": record, "library": planted}[which]
    os.chown(path, 12345, -1)
    ev, messages = caught(loaded)
    assert not ev.compiled and ev.fallbacks == 1 and same_values(ev)
    owned = f"it is owned by uid 12345, not by you (uid {os.geteuid()})"
    assert messages == [f"not using the compiled-evaluation cache {cache}: {owned}; the "
                        "optimiser uses interpreted evaluations (slower)"
                        if which == "directory" else
                        f"not loading {path}: {owned}; the optimiser uses interpreted "
                        "evaluations (slower)"]
    assert not mark.exists()


@pytest.mark.parametrize("which", ["record", "library"])
def test_a_group_writable_library_or_record_is_never_loaded(cache, which):
    record, lib = recorded(cache)
    path = record if which == "record" else lib
    os.chmod(path, 0o620 if which == "record" else 0o770)
    ev, messages = caught(loaded)
    assert not ev.compiled and ev.fallbacks == 1 and same_values(ev)
    assert messages == [f"not loading {path}: it is writable by group; the optimiser uses "
                        "interpreted evaluations (slower)"]


def test_a_library_reached_through_a_symbolic_link_is_never_loaded(cache, tmp_path):
    record, lib = recorded(cache)
    elsewhere = tmp_path / "elsewhere.so"
    lib.rename(elsewhere)
    lib.symlink_to(elsewhere)
    ev, messages = caught(loaded)
    assert not ev.compiled and ev.fallbacks == 1
    assert messages == [f"not loading {lib}: it is a symbolic link; the optimiser uses "
                        "interpreted evaluations (slower)"]


def test_a_cache_named_through_a_link_is_used_at_its_real_place(tmp_path, monkeypatch,
                                                                 later_run):
    real = tmp_path / "real"
    link = tmp_path / "link"
    real.mkdir(mode=0o700)
    link.symlink_to(real)
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(link))
    assert small().wait()
    link.unlink()  # turned elsewhere: this process keeps to where it checked
    link.symlink_to(tmp_path / "elsewhere")
    assert libcache.usable_dir(link) == real and recorded(real)[1].exists()


def test_the_cache_is_created_private_whatever_the_umask(tmp_path, monkeypatch, later_run):
    path = tmp_path / "new" / "cache"
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(path))
    old = os.umask(0o002)
    try:
        assert small().wait()
    finally:
        os.umask(old)
    record, lib = recorded(path)
    assert [p.stat().st_mode & 0o777 for p in (path, lib, record)] == [0o700, 0o700, 0o600]
    later_run()  # and a later run trusts what this one built
    ev, messages = caught(loaded)
    assert ev.compiled and messages == []


def foreign_c(directory: Path, name: str) -> Path:
    """C of functions with the problem's names but other shapes (x of 2, not 3)."""
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 2)
    cg = ca.CodeGenerator("foreign.c", {"with_header": False})
    lam = ca.SX.sym("lam", 3)
    cg.add(ca.Function(f"{name}_all", [x, p, lam], [ca.sumsqr(x), x, x, x @ x.T, x @ x.T]))
    cg.add(ca.Function(f"{name}_fg", [x, p], [ca.sumsqr(x), x]))
    cg.generate(str(directory) + os.sep)
    return directory / "foreign.c"


def test_a_foreign_library_with_the_right_names_but_other_shapes_is_refused(cache, tmp_path):
    record, lib = recorded(cache)
    foreign = fresh_name(record)
    source = foreign_c(tmp_path, "small")
    subprocess.run([evals.compiler(), "-shared", "-fPIC", str(source), "-o", str(foreign)],
                   check=True)
    forge(record, foreign)  # its digest is right: only its shapes tell
    ev, messages = caught(loaded)
    assert not ev.compiled and ev.fallbacks == 1 and same_values(ev)
    assert messages == [f"not using {foreign}: input 0 of its small_all is 2x1 with 2 "
                        "nonzeros, not 3x1 with 3, so it was built for another problem; the "
                        "optimiser uses interpreted evaluations (slower), and the next run "
                        "rebuilds it"]
    assert not record.exists() and not foreign.exists()
    assert small().wait()  # rebuilt for the problem


def test_the_expected_shapes_are_those_of_the_derived_functions():
    x, p, f, g = small_nlp()
    fg = ca.Function("small_fg", [x, p], [f, g])
    funcs = evals._derived("small", x, p, f, g, fg)
    assert evals._misfit(funcs, fg, 3) is None
    assert evals._misfit(funcs, fg, 4).startswith("input 2 of its small_all is 3x1")


def test_the_digest_is_checked_once_per_library_per_process(cache, later_run):
    record, lib = recorded(cache)
    assert small().wait()
    # Read again, either would be refused: a damaged record, a library replaced by junk.
    record.write_text("damaged\n")
    junk = lib.with_name("junk")
    junk.write_bytes(b"not a library")
    os.replace(junk, lib)  # a fresh file: the loaded library keeps its mapping
    again, messages = caught(lambda: [small() for _ in range(3)])
    assert all(ev.wait() for ev in again) and messages == []
    later_run()
    ev, messages = caught(loaded)
    assert messages == [f"the digest record {record} is damaged; rebuilding its library"]
    assert ev.compiled and same_values(ev)


def test_the_loader_reason_is_the_true_one_and_names_the_file_once(tmp_path):
    lib = tmp_path / "junk.so"
    lib.write_bytes(b"junk")
    with pytest.raises(RuntimeError) as exc:
        ca.external("f", str(lib))
    assert libcache.load_error(exc.value, lib) == "file too short"


def test_a_library_the_loader_refuses_is_named_once_with_the_loader_reason(cache):
    record, lib = recorded(cache)
    junk = fresh_name(record)
    junk.write_bytes(b"not a library")
    forge(record, junk)
    ev, messages = caught(loaded)
    assert not ev.compiled and ev.fallbacks == 1 and same_values(ev)
    assert messages == [f"cannot load {junk}: file too short; the optimiser uses interpreted "
                        "evaluations (slower), and the next run rebuilds it"]


def test_a_failed_build_names_its_library_once_with_the_compiler_reason(tmp_path, monkeypatch,
                                                                       later_run):
    monkeypatch.setenv("PTINTO_OPT_CACHE", str(tmp_path))
    monkeypatch.setenv("CC", "false")  # a compiler that fails without a word
    ev, messages = caught(loaded)
    assert not ev.compiled and ev.fallbacks == 1 and same_values(ev)
    assert len(messages) == 1 and re.fullmatch(
        rf"compiling {tmp_path}/small-\w+ failed \(the compiler exited with status 1\); the "
        r"optimiser uses interpreted evaluations \(slower\)", messages[0]), messages
    assert list(tmp_path.iterdir()) == []  # no build left behind
