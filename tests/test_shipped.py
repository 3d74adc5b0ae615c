"""Tests of impactpb.shipped: the configs and URDFs shipped inside the package."""

from __future__ import annotations

from pathlib import Path

import pytest

from impactpb import shipped
from impactpb.config import read_config_file
from impactpb.errors import InputError, UnknownShippedFileError

PACKAGE = Path(shipped.__file__).resolve().parent
REPO = Path(__file__).resolve().parent.parent


def test_the_shipped_configs_are_the_package_folder() -> None:
    names = shipped.shipped_configs()
    top = sorted(p.stem for p in (PACKAGE / "configs").glob("*.yaml"))
    assert names == top
    groups = [f"{g}/{p.stem}" for g in ("zoo", "studies")
              for p in sorted((PACKAGE / "configs" / g).glob("*.yaml"))]
    everything = shipped.shipped_configs(groups=True)
    assert everything == top + groups
    assert {"zoo/ur5", "zoo/panda", "studies/h_noise"} <= set(everything)
    assert not any(name.startswith("sweeps/") for name in everything)  # sweep files
    assert {"paper_2link", "paper_2link_pd", "passive_2link", "ur5_hammer_table",
            "panda_strike_sphere", "double_pendulum_wall"} <= set(names)
    assert shipped.shipped_robots() == ["pendulum_1link", "uemura_2link"]


def test_config_and_robot_path_with_or_without_suffix() -> None:
    path = shipped.config_path("paper_2link")
    assert path == PACKAGE / "configs" / "paper_2link.yaml"
    assert path.is_file()
    assert shipped.config_path("paper_2link.yaml") == path
    urdf = shipped.robot_path("uemura_2link")
    assert urdf == PACKAGE / "robots" / "uemura_2link.urdf"
    assert urdf.is_file()
    assert shipped.robot_path("uemura_2link.urdf") == urdf


def test_a_grouped_config_by_its_folder_and_stem() -> None:
    path = shipped.config_path("zoo/ur5")
    assert path == PACKAGE / "configs" / "zoo" / "ur5.yaml" and path.is_file()
    assert shipped.config_path("studies/h_noise.yaml").is_file()


@pytest.mark.parametrize("name", ["nope", "paper_2link.yml", "../configs/paper_2link",
                                  "configs/paper_2link", "", "zoo/nope", "zoo/../paper_2link",
                                  "sweeps/paper_gains_scale"])
def test_unknown_config_name_lists_the_available_ones(name: str) -> None:
    with pytest.raises(UnknownShippedFileError) as info:
        shipped.config_path(name)
    err = info.value
    assert isinstance(err, InputError)  # the CLI exits 2
    assert err.kind == "config" and err.name == name
    assert err.available == tuple(shipped.shipped_configs(groups=True))
    assert str(err).startswith(f"unknown shipped config {name!r} (available: ")
    assert "paper_2link, paper_2link_pd" in str(err)


def test_unknown_robot_name() -> None:
    pattern = r"unknown shipped robot 'ur5' \(available: pendulum_1link, uemura_2link\)"
    with pytest.raises(UnknownShippedFileError, match=pattern):
        shipped.robot_path("ur5")


@pytest.mark.parametrize("name", shipped.shipped_configs())
def test_config_relative_urdf_paths_resolve_inside_the_package(name: str) -> None:
    raw, _ = read_config_file(shipped.config_path(name))
    urdf = raw["robot"].get("urdf")
    if urdf is None:  # an example-robot-data arm
        return
    # relative to the config file: ../robots/<name>.urdf seen from impactpb/configs/
    resolved = (shipped.config_path(name).parent / urdf).resolve()
    assert resolved == shipped.robot_path(Path(urdf).name).resolve()
    assert resolved.is_file()


def test_checkout_links_point_into_the_package() -> None:
    for folder in ("configs", "robots"):
        link = REPO / folder
        if not link.exists():
            pytest.skip("not a checkout")
        assert link.is_symlink(), f"{link} should be a link to impactpb/{folder}"
        assert link.resolve() == (PACKAGE / folder).resolve()
    assert (REPO / "configs" / "paper_2link.yaml").resolve() == shipped.config_path(
        "paper_2link").resolve()
