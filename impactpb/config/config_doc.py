"""``docs/config.md``: every config key with its type, default and description, from the schema.

Generated from the pydantic models of :class:`~impactpb.config.ExperimentConfig` (the
``batch:`` block and every surface / controller type included), so it cannot drift from
what the loader accepts: ``tests/test_config_doc.py`` compares the file with
:func:`config_markdown`. Regenerate with ``python -m impactpb.config.config_doc >
docs/config.md``.
"""

from __future__ import annotations

import re
import types
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from impactpb.config.schema import ExperimentConfig

__all__ = ["config_markdown"]

HEADER = """# Config reference

Generated from the schema (`python -m impactpb.config.config_doc > docs/config.md`;
`tests/test_config_doc.py` keeps it current). Every key, its type, its default and its
description with units. A section or key whose type is a choice of models lists each
model's keys under `section (type: name)`. See `docs/architecture.md` section 4 for the
overview and `docs/gains.md` for the gains derived from the arm.

Joint-space units are those of a revolute joint. For a prismatic joint read m for rad and
N for N·m: its q is in [m], q̇ in [m/s], τ in [N], damping and Kv in [N·s/m], Kp in [N/m],
armature in [kg] (`impactpb check` prints each joint's own units).
"""


def _models(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models inside a field's annotation (unions, lists, dicts, Annotated)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[type[BaseModel]] = []
    for arg in get_args(annotation):
        for model in _models(arg):
            if model not in out:
                out.append(model)
    return out


def _type_name(annotation: Any) -> str:
    """A short, readable name of a type annotation."""
    origin = get_origin(annotation)
    if origin is Annotated:
        return _type_name(get_args(annotation)[0])
    if origin in (Union, types.UnionType):
        return " | ".join(_type_name(a) for a in get_args(annotation))
    if origin in (list, dict, tuple):
        return f"{origin.__name__}[{', '.join(_type_name(a) for a in get_args(annotation))}]"
    if isinstance(annotation, type):
        return "null" if annotation is type(None) else annotation.__name__
    text = str(annotation).replace("typing.", "")
    return re.sub(r"impactpb\.[\w.]+\.", "", text)


def _default(field: Any) -> str:
    """The field's default as YAML-ish text, ``required`` when it has none."""
    if field.default is PydanticUndefined and field.default_factory is None:
        return "required"
    value = field.default_factory() if field.default is PydanticUndefined else field.default
    if isinstance(value, BaseModel):
        return "(section defaults)"
    return "null" if value is None else f"`{value}`".replace("|", "\\|")


def _rows(model: type[BaseModel], prefix: str, seen: dict[type, str]) -> list[str]:
    """Table rows of ``model``'s fields under ``prefix``, then of the models inside them."""
    rows: list[str] = []
    nested: list[tuple[str, type[BaseModel], bool]] = []
    for name, field in model.model_fields.items():
        key = f"{prefix}{name}"
        text = (field.description or "").replace("|", "\\|").replace("\n", " ")
        kind = _type_name(field.annotation).replace("|", "\\|")
        rows.append(f"| `{key}` | {kind} | {_default(field)} | {text} |")
        models = _models(field.annotation)
        nested.extend((key, m, len(models) > 1) for m in models)
    expand = []
    again: dict[str, set[str]] = {}
    for key, sub, choice in nested:  # breadth first: a model is documented at its first key
        if sub in seen:
            again.setdefault(key, set()).add(seen[sub])
        else:
            seen[sub] = key
            expand.append((key, sub, choice))
    for key, firsts in again.items():
        where = ", ".join(f"`{k}`" for k in sorted(firsts))
        rows.append(f"| `{key}` (nested) | | | the models documented under {where} |")
    for key, sub, choice in expand:
        type_field = sub.model_fields.get("type")
        label = key
        if choice and type_field is not None and type_field.default is not PydanticUndefined:
            label = f"{key} (type: {type_field.default})"
        elif choice:
            label = f"{key} ({sub.__name__})"
        rows.append(f"| **{label}** | | | {(sub.__doc__ or '').strip().splitlines()[0]} |")
        rows.extend(_rows(sub, f"{key}.", seen))
    return rows


def config_markdown() -> str:
    """The text of ``docs/config.md``."""
    lines = [HEADER, "| key | type | default | description |", "|---|---|---|---|"]
    lines.extend(_rows(ExperimentConfig, "", {}))
    return "\n".join(lines) + "\n"


if __name__ == "__main__":  # pragma: no cover - the regeneration command
    print(config_markdown(), end="")
