"""The README's library example runs as written (the README snippet is a test)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_has_the_two_commands() -> None:
    text = (ROOT / "README.md").read_text()
    assert "make demo" in text
    assert "make test" in text


def test_readme_python_examples_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    blocks = _python_blocks((ROOT / "README.md").read_text())
    assert blocks, "the README has no python example"
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {"__name__": "__readme__"}
    for block in blocks:
        # outputs go to a temporary folder, not into the work tree
        code = block.replace('"runs/', f'"{tmp_path.as_posix()}/runs/')
        exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - the test's purpose
    assert os.path.isdir(tmp_path / "runs")
