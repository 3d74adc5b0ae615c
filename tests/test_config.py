"""Tests of impactpb.config: loading (files, shipped names, YAML), to_yaml, replay."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from config_data import DATA, PASSIVE, URDF, VALID, raw_valid, write

from impactpb.config import Experiment, load_experiment, read_config_file, resolve_config
from impactpb.errors import InputError
from impactpb.shipped import config_path, robot_path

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
                           "dip_margin": 1e-10, "arm_height": 1e-12, "accuracy": "warn"}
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
