"""``impactpb configs`` and ``impactpb robots``: list what impactpb ships and can load."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from impactpb.cli.exit_codes import EXIT_OK
from impactpb.errors import InputError

__all__ = ["configs_command", "robots_command"]


def _section(raw: dict[str, Any], key: str) -> dict[str, Any]:
    """``raw[key]`` when it is a mapping, else an empty one (a listing never fails on it)."""
    value = raw.get(key)
    return value if isinstance(value, dict) else {}


def _config_row(name: str, path: Path) -> tuple[str, str, str, str]:
    """``(name, robot, surface type, controller type)`` of one shipped config."""
    from impactpb.config import read_config_file

    try:
        raw, _ = read_config_file(path)
    except InputError as err:  # a shipped file should never fail; say so, keep listing
        return (name, f"(unreadable: {err})", "", "")
    robot, surface, controller = (_section(raw, key) for key in ("robot", "surface", "controller"))
    urdf = robot.get("urdf")
    arm = Path(str(urdf)).stem if urdf else str(robot.get("example_robot_data", "?"))
    return (name, arm, str(surface.get("type", "?")), str(controller.get("type", "?")))


def configs_command(args: argparse.Namespace) -> int:
    """Run ``impactpb configs``: a table of the shipped configs and where they are."""
    from impactpb import shipped

    names = shipped.shipped_configs(groups=True)
    rows = [_config_row(name, shipped.config_path(name)) for name in names]
    width = max((len(r[0]) for r in rows), default=4)
    arm_width = max((len(r[1]) for r in rows), default=5)
    print(f"{'name':<{width}}  {'robot':<{arm_width}}  {'surface':<12}  controller")
    for name, arm, surface_type, controller_type in rows:
        print(f"{name:<{width}}  {arm:<{arm_width}}  {surface_type:<12}  {controller_type}")
    print()
    print(f"in {shipped.config_path(rows[0][0]).parent}" if rows else "no shipped configs")
    print("run one by name: impactpb run NAME (a file of that name, if any, wins)")
    return EXIT_OK


def robots_command(args: argparse.Namespace) -> int:
    """Run ``impactpb robots``: the loadable example-robot-data arms and their tip frames."""
    from impactpb.robot import Robot

    infos = Robot.available_example_robots()
    width = max((len(i.name) for i in infos), default=4)
    print(f"{'name':<{width}}   n  default tip frame        description")
    for info in infos:
        print(f"{info.name:<{width}}  {info.n:>2}  {info.tip_frame:<23}  {info.description}")
    print()
    print("tip frames usable with robot.tip_frame (frames that move with the arm):")
    for info in infos:
        print(f"  {info.name}: {', '.join(info.frames)}")
    return EXIT_OK
