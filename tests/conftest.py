"""Shared fixtures: the robots every test module uses (session-scoped, loaded once).

- ``paper_robot``: the 2-link arm of the paper's Section V (``robots/uemura_2link.urdf``),
  gravity (0, -9.81, 0) in the plane of motion, no damping — the ``paper_2link`` config.
- ``pendulum``: the 1-link pendulum (``robots/pendulum_1link.urdf``), gravity (0, -9.81, 0).
- ``ur5``: UR5 from example-robot-data, tip ``tool0``, gravity (0, 0, -9.81).
- ``panda``: Franka Panda from example-robot-data, fingers locked (n = 7), tip
  ``panda_hand_tcp``, gravity (0, 0, -9.81).

Treat them as read-only: they are shared by every test of the session.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from impactpb.robot import Robot

REPO_ROOT = Path(__file__).resolve().parent.parent
ROBOTS_DIR = REPO_ROOT / "robots"
TEST_DATA_DIR = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def robots_dir() -> Path:
    """The shipped ``robots/`` folder."""
    return ROBOTS_DIR


@pytest.fixture(scope="session")
def test_data_dir() -> Path:
    """``tests/data/`` (broken URDFs, the user 3-link arm)."""
    return TEST_DATA_DIR


@pytest.fixture(scope="session")
def paper_robot() -> Robot:
    """The paper's 2-link arm, gravity in the plane, no damping."""
    return Robot.from_urdf(
        ROBOTS_DIR / "uemura_2link.urdf",
        tip_frame="tip",
        gravity=(0.0, -9.81, 0.0),
        damping=(0.0, 0.0),
    )


@pytest.fixture(scope="session")
def pendulum() -> Robot:
    """A uniform 0.5 m, 1 kg rod hinged about z, gravity (0, -9.81, 0), no damping."""
    return Robot.from_urdf(
        ROBOTS_DIR / "pendulum_1link.urdf",
        tip_frame="tip",
        gravity=(0.0, -9.81, 0.0),
        damping=(0.0,),
    )


@pytest.fixture(scope="session")
def ur5() -> Robot:
    """UR5 (example-robot-data), tip ``tool0``."""
    return Robot.from_example_robot_data("ur5", tip_frame="tool0")


@pytest.fixture(scope="session")
def panda() -> Robot:
    """Franka Panda (example-robot-data), fingers locked, tip ``panda_hand_tcp``."""
    return Robot.from_example_robot_data("panda", tip_frame="panda_hand_tcp")
