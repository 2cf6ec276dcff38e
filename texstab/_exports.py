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


# --------------------------------------------------------------------------------------
# Deprecated attribute names of the result types (docs/results.md)

#: The old attribute names of every result type, in one place: class (``module.Name``)
#: -> old name -> the new attribute it reads, or a function of the result for a name
#: that is not a plain rename. Each is a read-only property emitting
#: ``DeprecationWarning``; they are removed in the next release (docs/api.md).
DEPRECATED_ATTRIBUTES: dict[str, dict[str, str | Callable[[Any], Any]]] = {
    "texstab.hbm.solver.HBMResult": {
        "converged": "success",
        "iterations": "nit",
        "n_force_evaluations": "nfev",
        "time_total": "wall_s",
        "time_force": "force_wall_s",
    },
    "texstab.hbm.continuation.Branch": {
        "reason": "message",
        "critical_type": "bifurcation",
        "n_evaluations": "nfev",
        "n_corrector_iterations": "nit",
    },
    "texstab.hbm.threshold.ThresholdResult": {
        "converged": "success",
        "reason": "message",
        "n_evaluations": "nfev",
    },
    "texstab.hbm.threshold.Evaluation": {
        "ok": "success",
        "reason": "message",
    },
    "texstab.system.operating_point.OperatingPoint": {
        "ok": "success",
        "failure": lambda r: "" if r.success else r.message,
        "converged": lambda r: r.status in ("converged", "stability failed"),
        "critical_type": "bifurcation",
        "iterations": "nit",
    },
    "texstab.system.simulate.Simulation": {
        "ok": "success",
        "failure": "message",
    },
}


def deprecated_attributes(cls: type) -> type:
    """Class decorator: the read-only deprecated aliases of ``DEPRECATED_ATTRIBUTES``."""
    table = DEPRECATED_ATTRIBUTES[f"{cls.__module__}.{cls.__qualname__}"]
    for old, new in table.items():
        setattr(cls, old, _alias(cls.__name__, old, new))
    return cls


def _alias(owner: str, old: str, new: str | Callable[[Any], Any]) -> property:
    import warnings

    hint = f"use .{new}" if isinstance(new, str) else "see docs/results.md"

    def read(self: Any) -> Any:
        warnings.warn(
            f"{owner}.{old} is deprecated and removed in the next release: {hint}",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(self, new) if isinstance(new, str) else new(self)

    return property(read, doc=f"Deprecated: {hint} (removed in the next release).")
