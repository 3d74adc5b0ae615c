"""Tests of the config schema (impactpb.config.schema*) and its one-line error messages."""

from __future__ import annotations

import copy
import typing
from pathlib import Path
from typing import Any

import pytest
import yaml
from config_data import PASSIVE, URDF, VALID, config_error, raw_valid, write
from pydantic import BaseModel

from impactpb.config import (
    ExperimentConfig,
    load_experiment,
    schema,
    schema_base,
    schema_control,
    schema_robot,
    schema_run,
    schema_surface,
)
from impactpb.errors import ConfigError

# ============================================================================ schema errors

# (mutation of the raw config, expected field, expected message start)
SCHEMA_CASES: list[tuple[str, Any, str, str]] = [
    ("controller.kpp", [1, 2], "controller.kpp", "unknown key (did you mean 'kp'? allowed: "
                                                 "type, gains, kv, kp, torque_limit, alpha, beta, "
                                                 "update, filter, filter_cutoff, leakage)"),
    ("controller.filter", "butterworth", "controller.filter",
     "expected 'none' or 'gaussian', got 'butterworth'"),
    ("controller.update", "exact", "controller.update",
     "expected 'causal' or 'literal', got 'exact'"),
    ("controller.filter_cutoff", 0, "controller.filter_cutoff", "expected a value > 0"),
    ("controller.leakage", 1, "controller.leakage", "expected a value < 1"),
    ("controller.leakage", -0.5, "controller.leakage", "expected a value >= 0"),
    ("extra", 1, "extra", "unknown key (allowed: name, robot, surface"),
    ("sim.duration", "long", "sim.duration", "expected a number, got 'long'"),
    ("sim.duration", True, "sim.duration", "expected a number, got True"),
    ("sim.duration", 0, "sim.duration", "expected a value > 0"),
    ("sim.duration", -1.0, "sim.duration", "expected a value > 0"),
    ("sim.control_rate", 0, "sim.control_rate", "expected a value > 0"),
    ("sim.control_rate", -1000, "sim.control_rate", "expected a value > 0"),
    ("sim.substeps", 0, "sim.substeps", "expected a value >= 1"),
    ("sim.substeps", 2.0, "sim.substeps", "expected an integer, got 2.0"),
    ("sim.threads", 0, "sim.threads", "expected a value >= 1"),
    ("sim.duration", float("nan"), "sim.duration", "expected a finite number"),
    ("impact.restitution", 1.5, "impact.restitution", "expected a value <= 1"),
    ("impact.restitution", -0.1, "impact.restitution", "expected a value >= 0"),
    ("impact", None, "impact", "expected a mapping"),
    ("controller.kp", [25, -4], "controller.kp", "expected non-negative gains, got -4 for "
                                                 "joint 1"),
    ("controller.kv", [[1, 2], [3, 4]], "controller.kv", "expected a symmetric matrix"),
    ("controller.kv", [[1, 0], [0, -1]], "controller.kv", "expected a positive (semi)definite"),
    ("controller.kv", 5, "controller.kv", "expected a list of n gains or an n x n matrix"),
    ("controller.kv", [5, "a"], "controller.kv[1]", "expected a number, got 'a'"),
    ("controller.alpha", -1, "controller.alpha", "expected a value >= 0"),
    ("controller.type", "pid", "controller.type", "unknown type 'pid' (expected one of: pd, "
                                                  "repetitive, none)"),
    ("surface.type", "plan", "surface.type", "unknown type 'plan'"),
    ("surface.normal", [0, 0, 0], "surface.normal", "normal must be a nonzero vector"),
    ("surface.point", [0, 0], "surface.point", "expected 3 values (x, y, z), got 2"),
    ("surface", {"type": "sphere", "center": [0, 0, 0]}, "surface.radius", "missing"),
    ("surface", {"type": "union", "parts": [{"type": "sphere", "center": [0, 0, 0],
                                              "radius": -1}]},
     "surface.parts[0].radius", "expected a value > 0"),
    ("surface", {"type": "inverted", "surface": {"type": "box", "center": [0, 0, 0],
                                                  "half_extents": [1, 1, 1], "size": 2}},
     "surface.surface.size", "unknown key (allowed: type, center, half_extents, rotation)"),
    ("surface", {"type": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1],
                 "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]},
     "surface.rotation", "rotation must be a proper rotation"),
    ("reference.phi_hat", "bogus", "reference.phi_hat",
     "expected 'exact' or 'adaptive', got 'bogus'"),
    ("reference.phi_hat", {"restitution": 2}, "reference.phi_hat.restitution",
     "expected a value <= 1"),
    ("reference.phi_hat", 3, "reference.phi_hat", "expected 'exact', {restitution: e} or an"),
    ("reference.period", 0, "reference.period", "expected a value > 0"),
    ("reference.type", "quintic", "reference.type", "expected 'cubic', got 'quintic'"),
    ("reference.impact_velocity", [1, 2, 3, 4], "reference.impact_velocity",
     "expected 3 values (x, y, z), got 4"),
    ("robot.example_robot_data", "ur5", "robot", "give exactly one of urdf or "
                                                 "example_robot_data"),
    ("robot.tip_frame", None, "robot", "tip_frame is required with urdf"),
    ("robot.damping", [0, -1], "robot.damping", "damping must be >= 0"),
    ("robot.armature", [0, -1], "robot.armature", "armature must be >= 0, got -1 at index 1"),
    ("robot.armature", ["0.1", 0], "robot.armature[0]", "expected a number, got '0.1'"),
    ("robot.armature", 0.1, "robot.armature", "expected a list, got 0.1"),
    ("robot.locked_joints", 5, "robot.locked_joints", "expected a list of joint names or a "
                                                      "mapping"),
    ("initial.q", [0, 0], "initial", "give either {dq, ddq}"),
    ("initial", {}, "initial", "give {dq, ddq}"),
    ("initial.ddq", [1, 2, 3], "initial", "dq and ddq must have the same length"),
    ("reference", None, "reference", "missing; required by controller type 'repetitive'"),
    ("name", "a/b", "name", "expected letters, digits"),
    ("batch", {"size": 0}, "batch.size", "expected a value >= 1"),
    ("batch", {"size": 4, "vary": {"controller.kp": {"uniform": [0, 1]}}}, "batch.vary",
     "cannot vary 'controller.kp'"),
    ("batch", {"size": 4, "vary": {"initial.q": {"uniform": [0, 1]}}},
     "batch.vary.initial.q", "the initial state is given as {dq, ddq}"),
    ("batch", {"size": 4, "vary": {"initial.dq": {"uniform": [1, 0]}}},
     "batch.vary.initial.dq", "uniform: lo must be <= hi"),
    ("batch", {"size": 4, "vary": {"initial.dq": {"uniform": [0, 1], "normal": [0, 1]}}},
     "batch.vary.initial.dq", "give exactly one of uniform"),
]


def _set(raw: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    out = copy.deepcopy(raw)
    node = out
    keys = dotted.split(".")
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    return out


@pytest.mark.parametrize(("key", "value", "field", "message"), SCHEMA_CASES,
                         ids=[f"{c[0]}={c[1]!r}"[:60] for c in SCHEMA_CASES])
def test_schema_errors_name_the_field(key: str, value: Any, field: str, message: str) -> None:
    err = config_error(_set(raw_valid(), key, value))
    assert err.field == field
    assert err.message.startswith(message), err.message
    assert "\n" not in str(err)
    assert str(err).startswith(f"{field}: ")


def test_schema_error_says_where_the_value_came_from(tmp_path: Path) -> None:
    raw = raw_valid()
    raw["sim"]["duration"] = -2
    path = write(tmp_path, raw)
    with pytest.raises(ConfigError) as info:
        load_experiment(path)
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1)
                if "duration" in text)
    assert str(info.value) == (f"sim.duration: expected a value > 0.0, got -2 "
                               f"(exp.yaml, line {line})")
    with pytest.raises(ConfigError) as info:
        load_experiment(VALID, overrides=["sim.control_rate=0"])
    assert str(info.value) == ("sim.control_rate: expected a value > 0.0, got 0 "
                               "(from --set)")


def test_several_errors_are_counted_on_one_line() -> None:
    raw = raw_valid()
    raw["sim"] = {"duration": -1, "control_rate": 0, "substeps": 0}
    err = config_error(raw)
    assert err.field == "sim.duration" and err.message.endswith("[+2 more errors]")


def test_passive_config_needs_no_reference() -> None:
    exp = load_experiment(PASSIVE)
    assert exp.config.reference is None and exp.config.controller.type == "none"
    raw = yaml.safe_load(PASSIVE.read_text())
    raw["robot"]["urdf"] = str(URDF)
    raw["initial"] = {"dq": [0, 0], "ddq": [0, 0]}
    err = config_error(raw)
    assert err.field == "reference" and "required by initial {dq, ddq}" in err.message


# ============================================================================ every surface


def surface_examples() -> list[Any]:
    from impactpb.surfaces import (
        Box,
        Cylinder,
        Intersection,
        Inverted,
        Plane,
        Sphere,
        SurfaceUnion,
    )

    rot = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    return [
        Plane(point=(-0.2, 0, 0), normal=(1, 0, 0)),
        Sphere(center=(0.1, 0.2, 0.3), radius=0.25),
        Box(center=(0, 0.1, 0), half_extents=(0.1, 0.2, 0.3), rotation=rot),
        Cylinder(center=(0, 0, 0), axis=(0, 0, 1), radius=0.3),
        Cylinder(center=(0, 0, 0), axis=(0, 1, 0), radius=0.3, half_length=0.5),
        SurfaceUnion(Plane((0, 0, 0), (0, 0, 1)), Sphere((0, 0, 1), 0.2)),
        Intersection(Sphere((0, 0, 0), 1.0), Plane((0, 0, 0), (1, 0, 0))),
        Inverted(Sphere((0, 0, 0), 1.0)),
        Inverted(SurfaceUnion(Box((0, 0, 0), (1, 1, 1)), Inverted(Cylinder((0, 0, 0), (1, 0, 0),
                                                                    0.1)))),
    ]


@pytest.mark.parametrize("surface", surface_examples(), ids=lambda s: type(s).__name__)
def test_every_surface_type_round_trips_through_the_config(
    tmp_path: Path, surface: Any
) -> None:
    raw = raw_valid()
    raw["surface"] = surface.describe()
    exp = load_experiment(write(tmp_path, raw))
    assert exp.build_surface() == surface
    again = load_experiment(write(tmp_path, yaml.safe_load(exp.to_yaml()), "again.yaml"))
    assert again.build_surface() == surface
    assert again.config == exp.config


def test_schema_covers_every_config_surface_type() -> None:
    from impactpb.surfaces import factory

    spec_types = set(factory._SPEC_KEYS)  # what make_surface builds
    assert spec_types == set(schema_surface.SURFACE_TYPES)


def test_sim_defaults_are_the_simulator_defaults() -> None:
    from impactpb.sim import SimSettings

    ours = schema_run.SimConfig(duration=2.0).model_dump()
    theirs = SimSettings(duration=2.0).as_dict()
    theirs.pop("progress_interval")  # how often the progress bar updates: not physics
    assert ours == theirs


# ============================================================================ schema docs


def _numeric(annotation: Any) -> bool:
    origin = typing.get_origin(annotation)
    if annotation in (float, int):
        return True
    return any(_numeric(a) for a in typing.get_args(annotation)) if origin else False


SCHEMA_MODULES = (schema, schema_base, schema_robot, schema_surface, schema_control, schema_run)


def _models() -> list[type[BaseModel]]:
    found: list[type[BaseModel]] = []
    for module in SCHEMA_MODULES:
        for name in dir(module):
            obj = getattr(module, name)
            if isinstance(obj, type) and issubclass(obj, BaseModel) and obj.__module__ == \
                    module.__name__ and not name.startswith("_"):
                found.append(obj)
    return found


def test_every_field_is_documented_with_a_unit() -> None:
    models = _models()
    assert len(models) >= 15
    for model in models:
        for name, info in model.model_fields.items():
            assert info.description, f"{model.__name__}.{name} has no description"
            if _numeric(info.annotation) and name != "type":
                assert "[" in info.description, (
                    f"{model.__name__}.{name}: numeric field without a unit in "
                    f"{info.description!r}"
                )
    schema = ExperimentConfig.model_json_schema()
    assert "robot" in schema["properties"]
