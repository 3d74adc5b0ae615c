"""Building blocks shared by every section of the config schema.

:class:`StrictModel` is the base of every section: strict types (``"5"`` is not ``5``; a
YAML ``true`` is not ``1.0``), unknown keys are errors, NaN and infinity are rejected, and
validated sections are frozen. :data:`Vector3` is a 3-vector written as a YAML list.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict

__all__ = ["StrictModel", "Vector3", "nonzero_vector"]


class StrictModel(BaseModel):
    """Base of every config section: strict types, unknown keys forbidden, no NaN/inf."""

    model_config = ConfigDict(
        extra="forbid",
        strict=True,
        allow_inf_nan=False,
        frozen=True,
        validate_default=True,
    )


def _three(v: list[float]) -> list[float]:
    """Check that a vector has three components."""
    if len(v) != 3:
        raise ValueError(f"expected 3 values (x, y, z), got {len(v)}")
    return v


Vector3 = Annotated[list[float], AfterValidator(_three)]
"""A 3-vector given as a YAML list of three numbers."""


def nonzero_vector(name: str, v: list[float]) -> list[float]:
    """Check that the vector ``v`` (the field ``name``) is not (numerically) zero.

    Args:
        name: Field name, for the message.
        v: The vector.

    Returns:
        ``v`` unchanged.

    Raises:
        ValueError: The Euclidean norm of ``v`` is below 1e-12.
    """
    if math.sqrt(sum(c * c for c in v)) < 1e-12:
        raise ValueError(f"{name} must be a nonzero vector, got {v}")
    return v
