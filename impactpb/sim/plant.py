"""The plant: a robot, the surface its tip strikes and the impact law between them.

The plant is the only part of a simulation that knows the model (docs/architecture.md); the
controller and the reference see only joint states.
"""

from __future__ import annotations

from typing import Any

from impactpb.impact import ImpactLaw
from impactpb.robot import Robot
from impactpb.sim.perturbations import PlantPerturbations
from impactpb.surfaces import Surface

__all__ = ["Plant"]


class Plant:
    """Robot + surface + frictionless Newton impact law (eqs. (3)-(7)).

    Attributes:
        robot: The robot (dynamics (3), tip kinematics (1)-(2)).
        surface: The surface ``f_wall`` (eq. (4)), ``f > 0`` in free space.
        restitution: Newton restitution coefficient e in [0, 1].
        impact_law: ``ImpactLaw(robot, surface, restitution)`` (eq. (6)).
        perturbations: How the plant differs from what the controller and the reference
            assume (:mod:`~impactpb.sim.perturbations`: per-impact restitution, torque
            limit, measurement delay and noise, Coulomb friction), or None.
    """

    __slots__ = ("robot", "surface", "restitution", "impact_law", "perturbations")
    robot: Robot
    surface: Surface
    restitution: float
    impact_law: ImpactLaw
    perturbations: PlantPerturbations | None

    def __init__(
        self, robot: Robot, surface: Surface, restitution: float,
        perturbations: PlantPerturbations | None = None,
    ) -> None:
        """Assemble the plant.

        Args:
            robot: The robot.
            surface: The surface.
            restitution: Restitution coefficient e in [0, 1] [-].
            perturbations: The plant's perturbations (None: none).

        Raises:
            ConfigError: ``restitution`` outside [0, 1] (field ``impact.restitution``), or a
                perturbation vector does not fit the robot.
            InputError: ``robot`` is not a Robot.
            SurfaceError: ``surface`` is not a Surface.
        """
        law = ImpactLaw(robot, surface, restitution)
        object.__setattr__(self, "robot", robot)
        object.__setattr__(self, "surface", surface)
        object.__setattr__(self, "restitution", law.restitution)
        object.__setattr__(self, "impact_law", law)
        if perturbations is not None:
            perturbations.check_joints(int(robot.n))
        object.__setattr__(self, "perturbations", perturbations)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Plant is immutable (cannot set {name!r})")

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.robot.n)

    def __repr__(self) -> str:
        return f"Plant(robot={self.robot!r}, surface={self.surface!r}, e={self.restitution})"
