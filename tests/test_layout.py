"""The package's shape: module sizes, no import cycles, allowed import directions.

``docs/architecture.md`` (section 2) gives the map: each package, what it owns and which
impactpb packages it may import. This test reads every module's imports (at module level and
inside functions; ``if TYPE_CHECKING:`` blocks do not count, they never run) and checks them
against that map, that no two modules import each other through any chain, and that every
module and function stays small (``scripts/layout_report.py`` prints the same figures).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "impactpb"

#: Top-level unit (a module or a package of impactpb) -> the units it may import.
ALLOWED: dict[str, set[str]] = {
    "errors": set(),
    "threads": {"errors"},
    "shipped": {"errors"},
    "run_dir": {"errors"},
    "surfaces": {"errors"},
    "robot": {"errors", "threads"},
    "impact": {"errors", "surfaces"},
    "control": {"errors"},  # model-free: never robot, never pinocchio (test_control.py)
    "reference": {"errors", "impact", "surfaces"},
    "sim": {"errors", "threads", "robot", "surfaces", "impact", "reference", "control"},
    "analysis": {"errors"},
    "mujoco_engine": {"errors", "impact", "reference", "control", "sim"},
    "viz": {"errors"},
    "config": {"impactpb", "errors", "shipped", "robot", "surfaces", "impact", "reference",
               "control", "sim", "mujoco_engine"},
    "outputs": {"impactpb", "errors", "config", "sim", "analysis"},
    "reproduction": {"impactpb", "errors", "config", "analysis", "shipped", "outputs"},
    "sweep": {"impactpb", "errors", "config", "sim", "analysis", "outputs", "run_dir", "viz"},
    "cli": {"impactpb", "errors", "shipped", "robot", "control", "sim", "analysis", "viz",
            "config", "outputs", "run_dir", "reproduction", "sweep"},
    "impactpb": {"errors"},  # __init__.py: lazy re-exports only
    "__main__": {"cli"},
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _unit(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "impactpb"


def _type_checking_lines(tree: ast.AST) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for inner in node.body:
                for sub in ast.walk(inner):
                    if hasattr(sub, "lineno"):
                        lines.add(sub.lineno)
    return lines


def imports_of(path: Path) -> Iterator[str]:
    """The impactpb modules ``path`` imports (run-time imports only)."""
    tree = ast.parse(path.read_text())
    skip = _type_checking_lines(tree)
    own = _module_name(path)
    package = own if path.name == "__init__.py" else own.rpartition(".")[0]
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names if a.name.startswith("impactpb"))
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            if not base.startswith("impactpb"):
                continue
            for alias in node.names:  # `from impactpb import outputs` imports a module
                sub = f"{base}.{alias.name}"
                yield sub if sub in MODULES else base


MODULES = {_module_name(p) for p in PACKAGE.rglob("*.py")}


def test_every_import_goes_in_an_allowed_direction() -> None:
    wrong = []
    for path in sorted(PACKAGE.rglob("*.py")):
        unit = _unit(_module_name(path))
        for target in imports_of(path):
            other = _unit(target)
            if other != unit and other not in ALLOWED[unit]:
                wrong.append(f"{_module_name(path)} imports {target}")
    assert not wrong, "imports against docs/architecture.md section 2:\n" + "\n".join(wrong)


def test_every_unit_is_in_the_map() -> None:
    units = {_unit(m) for m in MODULES}
    assert units == set(ALLOWED), units ^ set(ALLOWED)
    text = (ROOT / "docs" / "architecture.md").read_text()
    for unit in units - {"impactpb", "__main__"}:
        assert f"`{unit}" in text, unit


def test_no_import_cycle_between_modules() -> None:
    graph = {m: set() for m in MODULES}
    for path in PACKAGE.rglob("*.py"):
        name = _module_name(path)
        for target in imports_of(path):
            if target in MODULES and target != name and not name.startswith(f"{target}."):
                graph[name].add(target)  # a module importing its own package is its init
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append([*stack[stack.index(nxt):], nxt] if nxt in stack else [node, nxt])
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    sys.setrecursionlimit(10_000)
    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_modules_and_functions_are_small() -> None:
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        from layout_report import measure
    finally:
        sys.path.pop(0)
    sizes = measure(PACKAGE)
    assert {m: n for m, n in sizes.modules.items() if n > 400} == {}
    assert {f: n for f, n in sizes.functions.items() if n > 60} == {}
    assert sum(sizes.modules.values()) / len(sizes.modules) <= 200
