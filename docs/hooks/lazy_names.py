"""A Griffe extension for the API reference: the names a package imports on first use.

``ptinto_opt/__init__.py`` (and ``ptinto_opt/planners/optimiser/__init__.py``) map each
public name
to its submodule in ``_HOMES`` and import it lazily (PEP 562, ``ptinto_opt.lazy``), so a
static reading of the package sees none of them. This extension reads each such map and
adds the names to their package as aliases of their definitions, so that the docs can say
``::: ptinto_opt.plan`` wherever ``plan`` is defined.
"""

from __future__ import annotations

import ast

import griffe


class LazyNames(griffe.Extension):
    """Adds the names of a package's ``_HOMES`` map to the package as aliases."""

    def on_module_members(self, *, mod: griffe.Module, **kwargs) -> None:
        homes = mod.members.get("_HOMES")
        if homes is None or "lazy_exports" not in mod.members:
            return
        for name, home in ast.literal_eval(str(homes.value)).items():
            if name not in mod.members:
                target = f"{mod.path}.{home}.{name}"
                mod.set_member(name, griffe.Alias(name, target, parent=mod))
