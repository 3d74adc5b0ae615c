"""Tests of impactpb.errors: the deprecated alias ReferenceError of ReferenceDesignError."""

from __future__ import annotations

import pytest

import impactpb
import impactpb.errors as errors
from impactpb.errors import InputError, ReferenceDesignError


@pytest.mark.parametrize("module", [impactpb, errors])
def test_reference_error_is_a_deprecated_alias(module: object) -> None:
    with pytest.warns(DeprecationWarning, match="ReferenceDesignError"):
        alias = getattr(module, "ReferenceError")
    assert alias is ReferenceDesignError
    assert issubclass(alias, InputError)
    assert alias is not ReferenceError  # the builtin is no longer shadowed


def test_reference_error_import_warns() -> None:
    with pytest.warns(DeprecationWarning, match=r"impactpb\.errors\.ReferenceError"):
        from impactpb.errors import ReferenceError as alias
    assert alias is ReferenceDesignError


def test_new_name_does_not_warn(recwarn: pytest.WarningsRecorder) -> None:
    assert impactpb.ReferenceDesignError is errors.ReferenceDesignError
    assert "ReferenceDesignError" in impactpb.__all__
    assert "ReferenceError" not in impactpb.__all__
    assert not [w for w in recwarn if issubclass(w.category, DeprecationWarning)]


def test_unknown_names_still_raise() -> None:
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        getattr(errors, "Nope")
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        getattr(impactpb, "Nope")
