"""Module and function sizes of the impactpb package (issue: one concept per module).

Usage: ``python scripts/layout_report.py [--max-module 400] [--max-function 60]``

Prints every Python module of ``impactpb/`` over the module limit (lines) and every function
or method over the function limit (lines from ``def`` to its last line, docstring included),
then the module count and the average module length. Exit status 1 when a limit is broken.
"""

from __future__ import annotations

import argparse
import ast
import sys
from dataclasses import dataclass
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "impactpb"


@dataclass(frozen=True)
class Sizes:
    """Lines per module and per function of one package."""

    modules: dict[str, int]
    functions: dict[str, int]  # "module.py:Class.function" -> lines


def measure(package: Path = PACKAGE) -> Sizes:
    """Count the lines of every module and function under ``package``."""
    modules: dict[str, int] = {}
    functions: dict[str, int] = {}
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package.parent).as_posix()
        text = path.read_text()
        modules[rel] = len(text.splitlines())
        tree = ast.parse(text)

        def visit(node: ast.AST, prefix: str) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    name = f"{prefix}{child.name}"
                    assert child.end_lineno is not None
                    functions[f"{rel}:{name}"] = child.end_lineno - child.lineno + 1
                    visit(child, f"{name}.")
                elif isinstance(child, ast.ClassDef):
                    visit(child, f"{prefix}{child.name}.")

        visit(tree, "")
    return Sizes(modules, functions)


def main(argv: list[str] | None = None) -> int:
    """Print the modules and functions over the limits; 1 when any is."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-module", type=int, default=400)
    parser.add_argument("--max-function", type=int, default=60)
    args = parser.parse_args(argv)
    sizes = measure()
    long_modules = {k: v for k, v in sizes.modules.items() if v > args.max_module}
    long_functions = {k: v for k, v in sizes.functions.items() if v > args.max_function}
    for name, lines in sorted(long_modules.items(), key=lambda kv: -kv[1]):
        print(f"module   {lines:5d}  {name}")
    for name, lines in sorted(long_functions.items(), key=lambda kv: -kv[1]):
        print(f"function {lines:5d}  {name}")
    count = len(sizes.modules)
    average = sum(sizes.modules.values()) / count
    print(f"{count} modules, average {average:.0f} lines; "
          f"{len(long_modules)} over {args.max_module}, "
          f"{len(long_functions)} functions over {args.max_function}")
    return 1 if long_modules or long_functions else 0


if __name__ == "__main__":
    sys.exit(main())
