"""The documentation stays in step with the code: README install section, docs/architecture.md.

- The README says how to install (``pip install .`` builds the C++ kernel) and runs a
  shipped config by name.
- ``docs/architecture.md`` lists every module of the package in its package map, and every
  config section of the schema.
- No file of the repository refers to documents outside it (``../shared/``, ``DESIGN.md``).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from impactpb.config import ExperimentConfig, RobotConfig

ROOT = Path(__file__).resolve().parents[1]
ARCHITECTURE = ROOT / "docs" / "architecture.md"


def test_readme_install_section() -> None:
    text = (ROOT / "README.md").read_text()
    assert "pip install ." in text and "C++17 compiler" in text
    assert "impactpb run paper_2link" in text
    assert "docs/architecture.md" in text


def test_architecture_maps_every_module() -> None:
    text = ARCHITECTURE.read_text()
    package = ROOT / "impactpb"
    modules = [p.name for p in package.glob("*.py") if p.name != "__main__.py"]
    modules += [f"{p.name}/" for p in package.iterdir()
                if p.is_dir() and (p / "__init__.py").exists()]
    missing = [m for m in modules if f"`{m}`" not in text]
    assert not missing, f"docs/architecture.md does not map {missing}"
    for name in ("simulate", "Trajectory", "SimSettings", "InitialState", "Plant",
                 "RobotKernel", "_kernel.cpp"):
        assert name in text
    for eq in ("(3)", "(6)", "(7)", "(8)", "(14)", "(20)", "(21)", "(32)", "(33)", "(34)"):
        assert eq in text, eq


def test_architecture_lists_every_config_key() -> None:
    text = ARCHITECTURE.read_text()
    for section in ExperimentConfig.model_fields:
        assert f"`{section}`" in text, section
    for key in RobotConfig.model_fields:
        assert f"`{key}`" in text, f"robot.{key}"


def _tracked_text_files() -> list[Path]:
    try:
        out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    files = []
    for name in out.splitlines():
        path = ROOT / name
        if path.is_file() and not path.is_symlink() and path.suffix in (
            ".py", ".md", ".ipynb", ".yaml", ".toml", ".txt", ".cpp", ".cfg", "",
        ):
            files.append(path)
    return files


def test_nothing_refers_outside_the_repository() -> None:
    this = Path(__file__).resolve()
    offenders = []
    for path in _tracked_text_files():
        if path.resolve() == this:
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        for needle in ("../shared/", "DESIGN.md", "DESIGN §", "docs/interfaces.md"):
            if needle in text:
                offenders.append(f"{path.relative_to(ROOT)}: {needle}")
    assert not offenders, offenders


def test_readme_where_is_what_names_real_functions() -> None:
    """Every `file` `name` pair of the README's "Where is what" table exists."""
    import ast
    import re

    text = (ROOT / "README.md").read_text()
    section = text.split("## Where is what", 1)[1].split("\n## ", 1)[0]
    pairs = re.findall(r"`(impactpb/[\w/]+\.py)` `(\w+)`", section)
    assert len(pairs) >= 17
    for path, name in pairs:
        tree = ast.parse((ROOT / path).read_text())
        defined = {n.name for n in ast.walk(tree)
                   if isinstance(n, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef))}
        assert name in defined, f"README: {path} has no {name}"
    for eq in ("(3)", "(6)", "(7)", "(8)", "(12)", "(13)", "(14)", "(19)", "(20)", "(21)",
               "(31)", "(32)", "(34)"):
        assert eq in section, eq
