"""The dependency rules of DESIGN §9, checked on the source (every import, also inside functions).

* ``hbm`` is generic: it imports no other texstab package (it knows no bearing,
  no rotor, no configuration);
* ``film`` and ``rotor`` do not import each other, nor the configuration;
* ``plots`` reads stored results and never solves: it imports only ``store`` (and
  ``config`` for its units), no solving package (film, rotor, hbm, system, studies);
* nothing in ``texstab`` imports the command layer (``cli``, installed as ``texstab.cli``);
* only ``config`` reads YAML.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "texstab"

#: Sub-package -> the texstab sub-packages it may import (besides itself and the
#: package-level helpers texstab._exports / texstab.process / texstab.__version__).
ALLOWED = {
    "hbm": set(),
    "film": set(),
    "rotor": set(),
    "plots": {"store", "config"},
}
HELPERS = {"_exports", "process", "testing"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path``, relative ones resolved."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                name = ".".join([*base, node.module] if node.module else base)
            else:
                name = node.module or ""
            found.append((node.lineno, name))
            # ``from texstab import film`` imports the sub-package film
            if name == "texstab":
                found += [(node.lineno, f"texstab.{alias.name}") for alias in node.names]
    return found


def _sources() -> list[Path]:
    return sorted(PACKAGE.rglob("*.py"))


def _subpackage(name: str) -> str | None:
    parts = name.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "texstab" else None


def test_the_scanner_sees_relative_and_function_level_imports() -> None:
    """The scan itself: imports known to be in the sources are reported."""
    store = {name for _, name in imports(PACKAGE / "store" / "__init__.py")}
    assert "texstab.store.hdf5" in store  # ``from .hdf5 import ...`` in a package
    studies = {name for _, name in imports(PACKAGE / "plots" / "studies.py")}
    assert "texstab.config.units" in studies  # inside a function
    runner = {name for _, name in imports(PACKAGE / "studies" / "runner.py")}
    assert "texstab.studies.branch" in runner  # inside run_study


@pytest.mark.parametrize("subpackage", sorted(ALLOWED))
def test_restricted_packages_import_only_what_they_may(subpackage: str) -> None:
    allowed = ALLOWED[subpackage] | {subpackage} | HELPERS
    bad = [
        f"{path.relative_to(ROOT)}:{line}: {name}"
        for path in sorted((PACKAGE / subpackage).rglob("*.py"))
        for line, name in imports(path)
        if _subpackage(name) is not None and _subpackage(name) not in allowed
    ]
    assert bad == [], f"texstab.{subpackage} may import only {sorted(allowed)}"


def test_the_library_never_imports_the_command_layer() -> None:
    bad = [
        f"{path.relative_to(ROOT)}:{line}: {name}"
        for path in _sources()
        for line, name in imports(path)
        if name.split(".")[0] == "cli" or name.startswith("texstab.cli")
    ]
    assert bad == []


def test_only_config_reads_yaml() -> None:
    bad = [
        f"{path.relative_to(ROOT)}:{line}: {name}"
        for path in _sources()
        for line, name in imports(path)
        if name.split(".")[0] == "yaml" and path.parent.name != "config"
    ]
    assert bad == []
