"""A test helper: count the calls of a patched attribute (the wrapped callable still runs)."""

from __future__ import annotations

from typing import Any

import pytest


def count_calls(monkeypatch: pytest.MonkeyPatch, owner: Any, name: str) -> list[int]:
    """Replace ``owner.name`` by a wrapper that calls it and appends 1 per call.

    Returns:
        The list of the calls so far (its length is the count); ``monkeypatch`` undoes the
        patch after the test.
    """
    calls: list[int] = []
    original = getattr(owner, name)

    def counted(*args: Any, **kwargs: Any) -> Any:
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, counted)
    return calls
