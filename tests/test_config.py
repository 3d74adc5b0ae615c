"""Tests of impactpb.config / impactpb.config_schema: schema, YAML, overrides, build, replay."""

from __future__ import annotations

import copy
import os
import typing
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from config_data import DATA, PASSIVE, URDF, VALID, raw_valid
from pydantic import BaseModel

from impactpb import config_schema
from impactpb.config import (
    Experiment,
    apply_overrides,
    load_experiment,
    parse_overrides,
    read_config_file,
    resolve_config,
)
from impactpb.config_schema import ExperimentConfig
from impactpb.errors import ConfigError, InputError, PenetrationError, ReferenceError, URDFError
from impactpb.shipped import config_path, robot_path


def write(tmp_path: Path, raw: dict[str, Any], name: str = "exp.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(raw, sort_keys=False))
    return p


def config_error(raw: dict[str, Any]) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        Experiment.from_dict(raw)
    return info.value


# ================================================================================ loading


def test_load_valid_resolves_paths_and_defaults() -> None:
    exp = load_experiment(VALID)
    cfg = exp.config
    assert exp.name == "valid_2link"
    assert cfg.robot.urdf == str(URDF)  # relative to the config file, made absolute
    assert Path(cfg.robot.urdf).is_absolute()
    assert cfg.sim.control_rate == 1000.0 and cfg.sim.substeps == 1
    assert cfg.sim.threads is None and cfg.sim.event_tol == 1e-12
    assert cfg.reference is not None and cfg.reference.phi_hat == "exact"
    assert cfg.controller.type == "repetitive"
    assert cfg.initial.dq == [0.1, 0.1] and cfg.initial.ddq == [0.5, 1.0]
    assert exp.source == VALID


def test_paths_are_relative_to_the_config_file_not_the_cwd(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "sub" / "robots").mkdir(parents=True)
    (tmp_path / "sub" / "robots" / "arm.urdf").write_text(URDF.read_text())
    raw = raw_valid()
    raw["robot"]["urdf"] = "robots/arm.urdf"
    raw["robot"]["package_dirs"] = ["robots", "/abs/meshes"]
    path = write(tmp_path / "sub", raw)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    exp = load_experiment(Path(os.path.relpath(path, elsewhere)))
    assert exp.config.robot.urdf == str((tmp_path / "sub" / "robots" / "arm.urdf").resolve())
    assert exp.config.robot.package_dirs == [
        str((tmp_path / "sub" / "robots").resolve()),
        "/abs/meshes",
    ]


def test_load_a_shipped_config_by_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # no configs/ here: the name is looked up in the package
    for name in ("paper_2link", "paper_2link.yaml"):
        exp = load_experiment(name)
        assert exp.source == config_path("paper_2link")
        assert exp.name == "paper_2link"
        assert exp.config.robot.urdf == str(robot_path("uemura_2link").resolve())
    assert resolve_config("passive_2link") == config_path("passive_2link")
    import impactpb as ipb

    assert ipb.load_experiment("paper_2link_pd").config.controller.type == "pd"


def test_a_file_wins_over_a_shipped_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path, {**raw_valid(), "name": "local"}, "paper_2link.yaml")
    assert load_experiment("paper_2link.yaml").name == "local"
    assert load_experiment(Path("paper_2link.yaml")).source == Path("paper_2link.yaml")
    # the bare name is not a file here: the shipped config
    assert load_experiment("paper_2link").source == config_path("paper_2link")


def test_unknown_name_or_missing_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match=r"^nope: no such config file, nor a shipped config "
                                         r"of that name \(shipped configs: .*paper_2link"):
        load_experiment("nope")
    with pytest.raises(InputError, match=r"^sub/paper_2link\.yaml: no such config file$"):
        load_experiment("sub/paper_2link.yaml")  # a path, not a name: never a shipped config
    with pytest.raises(InputError, match=r"^paper_2link\.yml: no such config file$"):
        load_experiment("paper_2link.yml")


def test_damping_null_reads_the_urdf_and_armature(tmp_path: Path) -> None:
    user = DATA / "user_three_link_table.yaml"
    exp = load_experiment(user, overrides=["robot.damping=null"])
    assert exp.config.robot.damping is None and exp.config.robot.armature is None
    robot = exp.build_robot()
    np.testing.assert_array_equal(robot.damping, [0.0, 0.1, 0.05])  # the URDF's <dynamics>
    np.testing.assert_array_equal(robot.armature, [0.0, 0.0, 0.0])
    robot = load_experiment(user, overrides=["robot.damping=[0, 0, 0]"]).build_robot()
    np.testing.assert_array_equal(robot.damping, [0.0, 0.0, 0.0])  # no damping
    robot = load_experiment(VALID, overrides=["robot.armature=[0.02, 0.01]"]).build_robot()
    np.testing.assert_array_equal(robot.armature, [0.02, 0.01])
    np.testing.assert_array_equal(robot.model.armature, [0.02, 0.01])


def test_name_defaults_to_the_file_stem(tmp_path: Path) -> None:
    raw = raw_valid()
    del raw["name"]
    exp = load_experiment(write(tmp_path, raw, "my run (v2).yaml"))
    assert exp.name == "my_run__v2_"
    assert Experiment.from_dict(raw).name == "experiment"


def test_initial_missing_partner_is_zero() -> None:
    raw = raw_valid()
    raw["initial"] = {"dq": [0.2, -0.1]}
    assert Experiment.from_dict(raw).config.initial.ddq == [0.0, 0.0]
    raw = yaml.safe_load(PASSIVE.read_text())
    raw["robot"]["urdf"] = str(URDF)
    raw["initial"] = {"q": [-1.0, -1.0]}
    init = Experiment.from_dict(raw).config.initial
    assert init.v == [0.0, 0.0] and init.dq is None


def test_yaml_12_floats_and_duplicate_keys(tmp_path: Path) -> None:
    p = tmp_path / "exp.yaml"
    text = yaml.safe_dump(raw_valid(), sort_keys=False)
    p.write_text(text.replace("duration: 0.5", "duration: 5e-1"))
    assert load_experiment(p).config.sim.duration == 0.5  # YAML 1.1 would read a string
    p.write_text(text.replace("duration: 0.5", "duration: 0.5\n  duration: 2.0"))
    with pytest.raises(InputError, match=r"exp\.yaml, line \d+, column \d+: invalid YAML: "
                                         r"found the key 'duration' twice"):
        load_experiment(p)


@pytest.mark.parametrize(
    ("content", "pattern"),
    [
        (None, r"no such config file"),
        ("", r"the config file is empty"),
        ("- a\n- b\n", r"expected a mapping of sections .* got a list"),
        ("robot: {urdf: a.urdf\n", r"line 2, column 1: invalid YAML"),
        ("a: b: c\n", r"line 1, column 5: invalid YAML: mapping values are not allowed"),
        ("\tname: x\n", r"line 1, column 1: invalid YAML: found character '\\t'"),
    ],
)
def test_file_and_yaml_errors(tmp_path: Path, content: str | None, pattern: str) -> None:
    p = tmp_path / "c.yaml"
    if content is not None:
        p.write_text(content)
    with pytest.raises(InputError, match=pattern) as info:
        load_experiment(p)
    assert "\n" not in str(info.value)
    assert str(p) in str(info.value)


def test_directory_and_binary_files(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="is a directory"):
        read_config_file(tmp_path)
    p = tmp_path / "bin.yaml"
    p.write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(InputError, match="not a UTF-8 text file"):
        read_config_file(p)


def test_shipped_syntax_error_fixture_names_file_and_line() -> None:
    with pytest.raises(InputError) as info:
        load_experiment(DATA / "bad_yaml_syntax.yaml")
    assert str(info.value).startswith(f"{DATA / 'bad_yaml_syntax.yaml'}, line 7, column 7: "
                                      "invalid YAML")


# ============================================================================ schema errors

# (mutation of the raw config, expected field, expected message start)
SCHEMA_CASES: list[tuple[str, Any, str, str]] = [
    ("controller.kpp", [1, 2], "controller.kpp", "unknown key (did you mean 'kp'? allowed: "
                                                 "type, kv, kp, alpha, beta)"),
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
    ("reference.phi_hat", "bogus", "reference.phi_hat", "expected 'exact', got 'bogus'"),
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
    from impactpb.surfaces import Box, Cylinder, Intersection, Inverted, Plane, Sphere, Union

    rot = [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    return [
        Plane(point=(-0.2, 0, 0), normal=(1, 0, 0)),
        Sphere(center=(0.1, 0.2, 0.3), radius=0.25),
        Box(center=(0, 0.1, 0), half_extents=(0.1, 0.2, 0.3), rotation=rot),
        Cylinder(center=(0, 0, 0), axis=(0, 0, 1), radius=0.3),
        Cylinder(center=(0, 0, 0), axis=(0, 1, 0), radius=0.3, half_length=0.5),
        Union(Plane((0, 0, 0), (0, 0, 1)), Sphere((0, 0, 1), 0.2)),
        Intersection(Sphere((0, 0, 0), 1.0), Plane((0, 0, 0), (1, 0, 0))),
        Inverted(Sphere((0, 0, 0), 1.0)),
        Inverted(Union(Box((0, 0, 0), (1, 1, 1)), Inverted(Cylinder((0, 0, 0), (1, 0, 0),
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
    from impactpb import surfaces

    spec_types = set(surfaces._SPEC_KEYS)  # what make_surface builds
    assert spec_types == set(config_schema.SURFACE_TYPES)


# ============================================================================== overrides


def test_parse_overrides_yaml_values() -> None:
    parsed = parse_overrides([
        "sim.duration=5", "controller.kv=[5, 2]", "reference=null", "name=run-2",
        "initial.dq[1]=1e-3", "initial.ddq.0=-2", "surface.normal=[1,0,0]", "sim.threads=",
    ])
    assert parsed == [
        (("sim", "duration"), 5),
        (("controller", "kv"), [5, 2]),
        (("reference",), None),
        (("name",), "run-2"),
        (("initial", "dq", 1), 1e-3),
        (("initial", "ddq", 0), -2),
        (("surface", "normal"), [1, 0, 0]),
        (("sim", "threads"), None),
    ]


@pytest.mark.parametrize(
    ("item", "pattern"),
    [
        ("sim.duration", r"expected key=value"),
        ("=5", r"empty key"),
        ("sim..duration=5", r"malformed key"),
        ("sim.duration.=5", r"malformed key"),
        ("[0]=5", r"must start with a section name"),
        ("controller.kv=[5, 2", r"is not valid YAML"),
    ],
)
def test_parse_overrides_errors(item: str, pattern: str) -> None:
    with pytest.raises(InputError, match=pattern):
        parse_overrides([item])


def test_apply_overrides_copies_and_sets() -> None:
    raw = raw_valid()
    before = copy.deepcopy(raw)
    out = apply_overrides(raw, parse_overrides(
        ["initial.dq[0]=0.3", "sim.duration=2", "batch.size=3", "controller.kv=[1, 1]"]
    ))
    assert raw == before  # the input is not modified
    assert out["initial"]["dq"] == [0.3, 0.1]
    assert out["sim"]["duration"] == 2 and out["batch"] == {"size": 3}
    assert out["controller"]["kv"] == [1, 1]
    with pytest.raises(ConfigError, match=r"initial\.dq\[5\]: --set: index 5 out of range"):
        apply_overrides(raw, parse_overrides(["initial.dq[5]=1"]))
    with pytest.raises(ConfigError, match=r"robot\.urdf is a str, not a mapping"):
        apply_overrides(raw, parse_overrides(["robot.urdf.x=1"]))


def test_overrides_are_validated_like_the_file() -> None:
    exp = load_experiment(VALID, overrides=["sim.duration=2", "controller.kv=[1, 2]"])
    assert exp.config.sim.duration == 2.0
    assert exp.config.controller.model_dump()["kv"] == [1.0, 2.0]
    again = exp.with_overrides(["sim.substeps=2"])
    assert again.config.sim.substeps == 2 and again.config.sim.duration == 2.0
    with pytest.raises(ConfigError, match=r"^controller\.kv\[0\]: expected a number"):
        load_experiment(VALID, overrides=["controller.kv=[x, 2]"])


def test_set_controller_type_drops_the_other_types_parameters() -> None:
    exp = load_experiment(VALID, overrides=["controller.type=pd"])
    assert exp.config.controller.model_dump() == {"type": "pd", "kv": [5.0, 2.0],
                                                  "kp": [25.0, 4.0]}
    assert load_experiment(VALID, overrides=["controller.type=none"]).config.controller \
        .model_dump() == {"type": "none"}
    # a parameter given on the command line is kept, so still checked
    with pytest.raises(ConfigError, match=r"^controller\.alpha: unknown key .*\(from --set\)"):
        load_experiment(VALID, overrides=["controller.type=pd", "controller.alpha=3"])
    # in the file itself, a parameter of another type is an error
    raw = raw_valid()
    raw["controller"]["type"] = "pd"
    assert config_error(raw).field == "controller.alpha"


# ================================================================================ to_yaml


def test_to_yaml_is_resolved_and_a_fixed_point(tmp_path: Path) -> None:
    exp = load_experiment(VALID, overrides=["controller.kv=[[5, 0], [0, 2]]"])
    text = exp.to_yaml()
    assert text.startswith("# resolved by impactpb ")
    data = yaml.safe_load(text)
    assert data["robot"]["urdf"] == str(URDF)
    assert data["sim"] == {"duration": 0.5, "control_rate": 1000.0, "substeps": 1,
                           "threads": None, "contact_speed": 1e-3, "max_speed": 1e3,
                           "event_tol": 1e-12, "log_every": 1, "chatter_limit": 32,
                           "dip_margin": 1e-10, "arm_height": 1e-12}
    assert data["controller"]["kv"] == [[5.0, 0.0], [0.0, 2.0]]
    # written anywhere, it loads to the same config and writes the same YAML body
    other = tmp_path / "deep" / "dir"
    other.mkdir(parents=True)
    (other / "config.yaml").write_text(text)
    again = load_experiment(other / "config.yaml")
    assert again == exp
    assert again.to_yaml().split("\n", 1)[1] == text.split("\n", 1)[1]


def test_to_yaml_keeps_floats_exact() -> None:
    raw = raw_valid()
    raw["initial"]["dq"] = [0.2 * np.pi, 1 / 3]
    raw["sim"]["event_tol"] = 1.234567890123e-13
    exp = Experiment.from_dict(raw)
    data = yaml.safe_load(exp.to_yaml().replace("e-13", "e-13"))
    assert data["initial"]["dq"] == [0.2 * np.pi, 1 / 3]
    again = Experiment.from_dict(data)
    assert again.config.sim.event_tol == 1.234567890123e-13
    assert again.config.initial.dq == [0.2 * np.pi, 1 / 3]


def test_sim_defaults_are_the_simulator_defaults() -> None:
    from impactpb.sim import SimSettings

    ours = config_schema.SimConfig(duration=2.0).model_dump()
    theirs = SimSettings(duration=2.0).as_dict()
    theirs.pop("progress_interval")  # how often the progress bar updates: not physics
    assert ours == theirs


# ============================================================================ schema docs


def _numeric(annotation: Any) -> bool:
    origin = typing.get_origin(annotation)
    if annotation in (float, int):
        return True
    return any(_numeric(a) for a in typing.get_args(annotation)) if origin else False


def _models() -> list[type[BaseModel]]:
    found: list[type[BaseModel]] = []
    for name in dir(config_schema):
        obj = getattr(config_schema, name)
        if isinstance(obj, type) and issubclass(obj, BaseModel) and obj.__module__ == \
                config_schema.__name__ and not name.startswith("_"):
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


# ================================================================== build (needs the robot)


@pytest.fixture(scope="module")
def built() -> Any:
    return load_experiment(VALID).build()


def test_build_returns_inspectable_parts(built: Any) -> None:
    from impactpb.control import RepetitiveController
    from impactpb.reference import CubicImpactReference
    from impactpb.robot import Robot
    from impactpb.sim import Plant, SimSettings
    from impactpb.surfaces import Plane

    assert isinstance(built.robot, Robot) and built.n == 2
    assert isinstance(built.surface, Plane)
    assert isinstance(built.plant, Plant)
    assert isinstance(built.reference, CubicImpactReference)
    assert isinstance(built.controller, RepetitiveController)
    assert isinstance(built.settings, SimSettings)
    assert built.settings.duration == 0.5 and built.settings.control_rate == 1000.0
    assert built.design.reference is built.reference
    assert built.design.c_wmax > 0 and built.design.c_v > 0
    # q(0) = q_r(0) + dq, v(0) = q̇_r(0) + ddq
    q_r0, v_r0, _ = built.reference.evaluate(0.0)
    np.testing.assert_array_equal(np.asarray(built.initial.q).reshape(-1), q_r0 + [0.1, 0.1])
    np.testing.assert_array_equal(np.asarray(built.initial.v).reshape(-1), v_r0 + [0.5, 1.0])
    assert built.batch_size == 1 and built.initial_distance[0] > 0
    # the reference's impact point is the config's
    np.testing.assert_allclose(built.robot.tip_position(q_r0), [-0.2, -0.3, 0.0], atol=1e-9)


@pytest.mark.parametrize(
    ("overrides", "field", "message"),
    [
        (["controller.kv=[5, 2, 1]"], "controller.kv",
         "expected 2 values for a 2-joint robot, got 3 (from --set)"),
        (["controller.kp=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"], "controller.kp",
         "expected a scalar, 2 values or a 2x2 matrix for a 2-joint robot, got shape (3, 3)"),
        (["reference.q_seed=[0, 0, 0]"], "reference.q_seed",
         "expected 2 values for a 2-joint robot, got 3 (from --set)"),
        (["robot.damping=[0.1]"], "robot.damping",
         "expected 2 finite values >= 0 [N·m·s/rad] for a 2-joint robot, got [0.1]"),
        (["robot.armature=[0.1, 0, 0]"], "robot.armature",
         "expected 2 finite values >= 0 [kg·m^2] for a 2-joint robot, got [0.1, 0.0, 0.0]"),
        (["initial.dq=[0.1, 0.1, 0.1]", "initial.ddq=[0, 0, 0]"], "initial.dq",
         "expected 2 values for a 2-joint robot, got 3 (from --set)"),
        (["reference.phi_hat=[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"], "reference.phi_hat",
         "expected a 2x2 matrix for a 2-joint robot, got 3x3 (from --set)"),
        (["robot.tip_frame=tipp"], "robot.tip_frame", "unknown tip frame 'tipp'"),
        (["robot.locked_joints=[joint9]"], "robot.locked_joints",
         "unknown joint 'joint9'; movable joints: joint1, joint2"),
        (["batch={size: 2, vary: {initial.dq: {uniform: [[0, 0, 0], 1]}}}"],
         "batch.vary.initial.dq.uniform[0]", "expected a number or 2 values"),
    ],
)
def test_build_checks_sizes_against_the_robot(
    overrides: list[str], field: str, message: str
) -> None:
    exp = load_experiment(VALID, overrides=overrides)
    with pytest.raises(ConfigError) as info:
        exp.build()
    assert info.value.field == field
    assert info.value.message.startswith(message), info.value.message


def test_build_size_error_points_at_the_file_line(tmp_path: Path) -> None:
    raw = raw_valid()
    raw["controller"]["kv"] = [5, 2, 1]
    path = write(tmp_path, raw)
    line = next(i for i, text in enumerate(path.read_text().splitlines(), 1) if "kv:" in text)
    with pytest.raises(ConfigError) as info:
        load_experiment(path).build()
    assert str(info.value) == ("controller.kv: expected 2 values for a 2-joint robot, got 3 "
                               f"(exp.yaml, line {line})")


def test_unknown_robot_and_bad_urdf() -> None:
    raw = raw_valid()
    raw["robot"] = {"example_robot_data": "ur55"}
    with pytest.raises(ConfigError, match=r"^robot\.example_robot_data: unknown arm 'ur55' "
                                          r"\(known names: .*ur5.*\)"):
        Experiment.from_dict(raw).build()
    raw = raw_valid()
    raw["robot"]["urdf"] = str(DATA / "negative_mass_2link.urdf")
    with pytest.raises(URDFError, match=r"negative_mass_2link\.urdf: link 'link2' has a "
                                        r"negative mass -2\.0 kg"):
        Experiment.from_dict(raw).build()
    raw["robot"]["urdf"] = str(DATA / "missing.urdf")
    with pytest.raises(ConfigError, match=r"^robot\.urdf: .*missing\.urdf: file not found"):
        Experiment.from_dict(raw).build()


def test_reference_design_errors_name_the_field() -> None:
    with pytest.raises(ReferenceError, match=r"^reference\.impact_point: impact point "
                                             r"\[-0\.1, -0\.3, 0\.0\] m is not on the surface"):
        load_experiment(VALID, overrides=["reference.impact_point=[-0.1, -0.3, 0]"]).build()
    with pytest.raises(ReferenceError, match=r"^reference\.impact_point: .*cannot be reached"):
        load_experiment(VALID, overrides=["surface.point=[-2, 0, 0]",
                                          "reference.impact_point=[-2, 0, 0]"]).build()
    with pytest.raises(ReferenceError, match=r"^reference\.impact_velocity: .*does not enter"):
        load_experiment(VALID, overrides=["reference.impact_velocity=[0.6, 0, 0]"]).build()


def test_initial_state_inside_the_surface() -> None:
    with pytest.raises(PenetrationError, match=r"^initial\.dq: the initial tip is inside the "
                                               r"surface: f = -0\.\d+ m < 0"):
        load_experiment(VALID, overrides=["initial.dq=[-1.0, 0]"]).build()
    with pytest.raises(PenetrationError, match=r"^initial\.q: the initial tip is inside"):
        load_experiment(PASSIVE, overrides=["initial.q=[-2.5, 0]"]).build()


def test_passive_build_has_no_reference() -> None:
    from impactpb.control import ZeroTorque

    b = load_experiment(PASSIVE).build()
    assert b.reference is None and b.design is None
    assert isinstance(b.controller, ZeroTorque)
    np.testing.assert_array_equal(np.asarray(b.initial.q).reshape(-1), [-1.0, -1.0])


def test_batch_samples_are_seeded_and_in_bounds() -> None:
    sets = ["batch={size: 5, seed: 7, vary: {initial.dq: {uniform: [[0.05, 0], [0.1, 0.2]]}, "
            "initial.ddq: {normal: [0, 0.5]}}}"]
    b1 = load_experiment(VALID, overrides=sets).build()
    b2 = load_experiment(VALID, overrides=sets).build()
    assert b1.batch_size == 5
    q1, q2 = np.asarray(b1.initial.q), np.asarray(b2.initial.q)
    assert q1.shape == (5, 2)
    np.testing.assert_array_equal(q1, q2)
    np.testing.assert_array_equal(np.asarray(b1.initial.v), np.asarray(b2.initial.v))
    assert b1.reference is not None
    q_r0, _, _ = b1.reference.evaluate(0.0)
    dq = q1 - q_r0
    assert np.all(dq[:, 0] >= 0.05 - 1e-15) and np.all(dq[:, 0] <= 0.1 + 1e-15)
    assert np.all(dq[:, 1] >= -1e-15) and np.all(dq[:, 1] <= 0.2 + 1e-15)
    assert len({tuple(r) for r in dq}) == 5  # independent samples
    b3 = load_experiment(VALID, overrides=[sets[0].replace("seed: 7", "seed: 8")]).build()
    assert not np.array_equal(np.asarray(b3.initial.q), q1)


# ======================================================================= bit-for-bit replay


def _arrays(traj: Any) -> dict[str, np.ndarray]:
    names = ("t", "q", "v", "tau", "q_d", "v_d", "sdf", "impact_t", "impact_q",
             "impact_v_pre", "impact_v_post", "cycle_times")
    return {k: np.asarray(getattr(traj, k)) for k in names}


def test_written_config_reproduces_the_run_bit_for_bit(tmp_path: Path) -> None:
    exp = load_experiment(VALID, overrides=["sim.duration=1.2", "initial.dq=[0.2, -0.1]"])
    first = _arrays(exp.run())
    assert first["impact_t"].size >= 1  # the run includes an impact
    (tmp_path / "config.yaml").write_text(exp.to_yaml())
    second = _arrays(load_experiment(tmp_path / "config.yaml").run())
    for key, value in first.items():
        np.testing.assert_array_equal(second[key], value, err_msg=key)
