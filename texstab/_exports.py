"""Lazy re-exports for package ``__init__`` modules (PEP 562).

A package lists its public names and the module defining each; a name is imported
on first access, so importing the package costs nothing until a name is used (a
study worker imports only the modules its task needs).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(
    namespace: dict[str, Any], exports: Mapping[str, str], subpackages: tuple[str, ...] = ()
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """``(__getattr__, __dir__, __all__)`` for the package whose ``globals()`` is ``namespace``.

    ``exports`` maps each public name to the module it is defined in (absolute, or
    relative to the package when it starts with a dot). ``subpackages`` are
    sub-modules made reachable as attributes without an explicit import. Usage, in
    a package's ``__init__``::

        __getattr__, __dir__, __all__ = lazy_exports(globals(), {"solve": ".solver"})
    """
    package = namespace["__name__"]

    def __getattr__(name: str) -> Any:
        if name in exports:
            value = getattr(importlib.import_module(exports[name], package), name)
        elif name in subpackages:
            value = importlib.import_module(f"{package}.{name}")
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value  # later accesses skip __getattr__
        return value

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(exports) | set(subpackages))

    return __getattr__, __dir__, sorted(exports)
