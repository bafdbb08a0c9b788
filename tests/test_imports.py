"""The import rules of the layout: one-way flow between packages, no circles between modules.

Every import statement counts, also those inside functions and under ``TYPE_CHECKING``: a circle hidden in a
function is still a circle for the reader.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "studio"

LOWER = {
    "learn": set(),
    "demos": {"learn"},
    "sim": {"demos", "learn"},
    "arm": {"sim", "demos", "learn"},
    "tasks": {"arm", "sim", "demos", "learn"},
    "store": set(),
    "session": {"tasks", "arm", "sim", "demos", "learn", "store"},
}
"""What each inner package may import besides itself, :mod:`studio.exceptions` and :mod:`studio.resources`."""
FRONT_ENDS = {"api", "ui", "lab", "cli", "serve", "__main__", "client"}
"""They may import each other and every inner package but the store, which only the session reaches."""
EXCEPTIONS = {("demos", "studio.store.files")}
"""A demonstration is saved with the store's atomic write (``studio teach --out`` saves without a session)."""


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, module: str) -> set[str]:
    """The studio modules ``path`` imports (``from studio.x import y`` names y when it is a module)."""
    found: set[str] = set()
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names if alias.name.split(".")[0] == "studio"}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + [base]).strip(".")
            if base.split(".")[0] != "studio":
                continue
            for alias in node.names:
                child = f"{base}.{alias.name}"
                found.add(child if child in MODULES else base)
    return found - {module}


MODULES = {_module_name(p): p for p in ROOT.rglob("*.py")}
GRAPH = {name: _imports(path, name) for name, path in MODULES.items()}


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_the_walk_sees_the_layout() -> None:
    assert "studio.session.session" in MODULES and "studio.sim.world" in MODULES
    assert "studio.sim.world" in GRAPH["studio.session.state"]
    assert "studio.learn.improve.base" in GRAPH["studio.learn.improve.registry"]


@pytest.mark.parametrize("package", sorted(LOWER))
def test_inner_packages_import_only_below_them(package: str) -> None:
    allowed = LOWER[package] | {package, "exceptions", "resources", "lazy_imports", ""}
    wrong = sorted(
        (module, target)
        for module, targets in GRAPH.items()
        if _package(module) == package
        for target in targets
        if _package(target) not in allowed and (package, target) not in EXCEPTIONS
    )
    assert not wrong, f"{package} may import only {sorted(LOWER[package])}: {wrong}"


def test_the_store_is_reached_from_the_session_only() -> None:
    wrong = sorted(
        (module, target)
        for module, targets in GRAPH.items()
        for target in targets
        if _package(target) == "store"
        and _package(module) not in ("store", "session")
        and (_package(module), target) not in EXCEPTIONS
    )
    assert not wrong, wrong


def test_the_resources_lookup_is_a_leaf() -> None:
    """``studio.resources`` (where robots/ and frontend_assets/ are installed) imports only the exceptions."""
    assert GRAPH["studio.resources"] <= {"studio.exceptions"}, GRAPH["studio.resources"]


def test_front_ends_are_imported_by_front_ends_only() -> None:
    wrong = sorted(
        (module, target)
        for module, targets in GRAPH.items()
        for target in targets
        if _package(target) in FRONT_ENDS and _package(module) not in FRONT_ENDS
        and (module, target) != ("studio", "studio.client")  # the lazy re-export of the Python API
    )
    assert not wrong, wrong


def test_no_module_imports_in_a_circle() -> None:
    """Tarjan's strongly connected components of the module graph: each must be a single module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for target in GRAPH.get(node, ()):
            if target not in MODULES:
                continue
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for module in sorted(MODULES):
        if module not in index:
            visit(module)
    assert not circles, circles


def test_modules_stay_small() -> None:
    """One idea a module: none over about 300 lines."""
    long = {name: n for name, p in MODULES.items() if (n := len(p.read_text().splitlines())) > 320}
    assert not long, long
