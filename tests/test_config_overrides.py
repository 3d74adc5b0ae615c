"""Tests of impactpb.config.overrides: ``--set key=value`` parsing and application."""

from __future__ import annotations

import copy

import pytest
from config_data import VALID, config_error, raw_valid

from impactpb.config import apply_overrides, load_experiment, parse_overrides
from impactpb.errors import ConfigError, InputError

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


def test_a_batch_varied_key_is_one_dotted_key() -> None:
    """``batch.vary`` keys are config keys themselves: ``initial.dq`` is one of them."""
    [(path, value)] = parse_overrides(["batch.vary.initial.dq.uniform=[0.01, 0.02]"])
    assert path == ("batch", "vary", "initial.dq", "uniform") and value == [0.01, 0.02]
    exp = load_experiment(VALID, overrides=[
        "batch.size=3", "batch.vary.initial.dq.uniform=[0.01, 0.02]"])
    assert exp.config.batch is not None and exp.config.batch.size == 3
    assert exp.config.batch.vary["initial.dq"].uniform == [0.01, 0.02]
    assert parse_overrides(["initial.dq.0=1"])[0][0] == ("initial", "dq", 0)  # elsewhere: a path


def test_set_controller_type_drops_the_other_types_parameters() -> None:
    exp = load_experiment(VALID, overrides=["controller.type=pd"])
    assert exp.config.controller.model_dump() == {"type": "pd", "kv": [5.0, 2.0],
                                                  "kp": [25.0, 4.0], "torque_limit": "none"}
    assert load_experiment(VALID, overrides=["controller.type=none"]).config.controller \
        .model_dump() == {"type": "none"}
    # a parameter given on the command line is kept, so still checked
    with pytest.raises(ConfigError, match=r"^controller\.alpha: unknown key .*\(from --set\)"):
        load_experiment(VALID, overrides=["controller.type=pd", "controller.alpha=3"])
    # in the file itself, a parameter of another type is an error
    raw = raw_valid()
    raw["controller"]["type"] = "pd"
    assert config_error(raw).field == "controller.alpha"
