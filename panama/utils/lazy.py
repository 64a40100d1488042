"""Imports deferred to first use, in one form: ``"package.module:attribute"``.

Why: importing a numba kernel module compiles it, and the evaluation's runner pulls in torch;
a package that names such an object (a planner in the registry, a package's entry point) should
not pay for it until someone uses it. Every deferred import of ``panama`` goes through here.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def load(reference: str) -> Any:
    """The object ``"package.module:attribute"`` names, importing its module now."""
    module, sep, attribute = reference.partition(":")
    if not (sep and module and attribute):
        raise ValueError(f"{reference!r} is not of the form 'package.module:attribute'")
    return getattr(importlib.import_module(module), attribute)


def lazy_attributes(module: str, *references: str) -> Callable[[str], Any]:
    """A module ``__getattr__`` (PEP 562) that loads each ``"package.module:attribute"`` the
    first time ``module.attribute`` is read; other names raise AttributeError as usual.

    Assign it in the module: ``__getattr__ = lazy_attributes(__name__, "pkg.heavy:Thing")``.
    """
    by_name = {ref.partition(":")[2]: ref for ref in references}

    def __getattr__(name: str) -> Any:
        if name in by_name:
            return load(by_name[name])
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__


__all__ = ["lazy_attributes", "load"]
