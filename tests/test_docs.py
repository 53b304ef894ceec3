"""The docs site: ``mkdocs build --strict`` passes, the API page documents the public
functions, and the generated CLI reference lists every subcommand of the parser."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ptinto_opt.cli import build_parser

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTED = ("plan", "walk_stepwise", "load_terrain", "check_trajectory")

pytest.importorskip("mkdocs")
pytest.importorskip("mkdocstrings_handlers.python")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(out)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return out


def subcommands() -> list[str]:
    parser = build_parser()
    (sub,) = (a for a in parser._actions if a.dest == "command")
    return list(sub.choices)


@pytest.mark.slow
def test_api_page_documents_the_public_functions(site: Path) -> None:
    html = (site / "api" / "index.html").read_text(encoding="utf-8")
    for name in DOCUMENTED:
        assert f'id="ptinto_opt.{name}"' in html, name


@pytest.mark.slow
def test_cli_page_lists_every_subcommand(site: Path) -> None:
    html = (site / "cli" / "index.html").read_text(encoding="utf-8")
    names = subcommands()
    assert len(names) >= 9
    for name in names:
        assert f"ptinto-opt {name}</code>" in html, name
        assert f"usage: ptinto-opt {name} " in html, name
