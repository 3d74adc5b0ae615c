"""Reading URDF XML: the file into an element tree, and the numbers in its attributes.

Neither Pinocchio nor yourdfpy reports a malformed file or a bad number clearly (urdfdom
raises a bare ``ValueError`` and prints to stderr), so the file is parsed here with
:mod:`xml.etree.ElementTree` and every problem becomes a :class:`~impactpb.errors.URDFError`
naming the place.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

from impactpb.errors import URDFError


def parse(path: Path) -> ET.Element:
    """Read and parse the file, turning I/O and XML errors into URDFError.

    Args:
        path: The URDF file.

    Returns:
        The ``<robot>`` root element.

    Raises:
        URDFError: Missing or unreadable file, malformed XML (with line and column), or a
            root element other than ``<robot>``.
    """
    if not path.exists():
        raise URDFError(path, "file not found")
    if not path.is_file():
        raise URDFError(path, "not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise URDFError(path, f"cannot read the file: {err}") from err
    try:
        root = ET.fromstring(text)
    except ET.ParseError as err:
        line, column = err.position
        reason = re.sub(r":\s*line \d+, column \d+$", "", str(err))
        where = f"line {line}, column {column + 1}"
        raise URDFError(path, f"malformed XML at {where}: {reason}") from err
    if root.tag != "robot":
        raise URDFError(path, f"root element is <{root.tag}>, expected <robot>")
    return root


def floats(path: Path, where: str, text: str | None, count: int, default: str) -> list[float]:
    """Parse ``count`` whitespace-separated finite numbers (URDF ``xyz``/``rpy`` style).

    Args:
        path: The URDF, for the error message.
        where: The element and attribute, for the error message.
        text: The attribute value, or None when absent.
        count: Number of values expected.
        default: The text used when the attribute is absent.

    Returns:
        The values.

    Raises:
        URDFError: Not numbers, not ``count`` of them, or not finite.
    """
    raw = default if text is None else text
    try:
        values = [float(token) for token in raw.split()]
    except ValueError as err:
        raise URDFError(path, f"{where}: expected {count} numbers, got {raw!r}") from err
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise URDFError(path, f"{where}: expected {count} finite numbers, got {raw!r}")
    return values


def float_attr(path: Path, where: str, element: ET.Element, key: str) -> float:
    """A required finite float attribute.

    Args:
        path: The URDF, for the error message.
        where: The element, for the error message.
        element: The element holding the attribute.
        key: Attribute name.

    Returns:
        The value.

    Raises:
        URDFError: Missing, not a number or not finite.
    """
    raw = element.get(key)
    if raw is None:
        raise URDFError(path, f"{where}: missing attribute {key!r}")
    try:
        value = float(raw)
    except ValueError as err:
        raise URDFError(path, f"{where}: {key}={raw!r} is not a number") from err
    if not math.isfinite(value):
        raise URDFError(path, f"{where}: {key}={raw!r} is not finite")
    return value
