"""The built experiment: every part inspectable, ready to simulate."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.config.experiment import Experiment
    from impactpb.control import Controller
    from impactpb.reference import DesignedReference, Reference
    from impactpb.robot import Robot
    from impactpb.sim import InitialState, Plant, SimSettings, Trajectory
    from impactpb.surfaces import Surface

__all__ = ["BuiltExperiment", "ProgressCallback"]

FloatArray = np.ndarray[Any, np.dtype[np.float64]]

ProgressCallback = Callable[..., Any]
"""Whatever :func:`impactpb.sim.simulate` accepts as ``progress``."""


@dataclass(frozen=True)
class BuiltExperiment:
    """The inspectable parts of an experiment, ready to simulate.

    Attributes:
        experiment: The experiment this was built from.
        robot: The arm (Pinocchio model underneath).
        surface: The struck surface.
        plant: Robot + surface + impact law (the only part that knows the model).
        design: The reference design (conditions c_wmax, c_v, ...), or None without reference.
        reference: The reference q_r(s) handed to the simulator, or None.
        controller: The model-free controller.
        initial: The initial state ``q, v`` of shape ``(B, n)`` [rad], [rad/s].
        settings: The simulation settings.
        initial_distance: Signed distance of the initial tip position to the surface,
            ``(B,)`` [m] (> 0 in free space).
    """

    experiment: Experiment
    robot: Robot
    surface: Surface
    plant: Plant
    design: DesignedReference | None
    reference: Reference | None
    controller: Controller
    initial: InitialState
    settings: SimSettings
    initial_distance: FloatArray = field(repr=False)

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.robot.n)

    @property
    def batch_size(self) -> int:
        """Number of robots B simulated together (1 without a batch section)."""
        return int(np.asarray(self.initial_distance).size)

    def run(self, progress: ProgressCallback | None = None) -> Trajectory:
        """Simulate the experiment.

        Args:
            progress: Forwarded to :func:`impactpb.sim.simulate` (progress reporting).

        Returns:
            The trajectory.

        Raises:
            SimulationError: The simulation failed; ``err.trajectory`` holds the partial run.
        """
        plant_config = self.experiment.config.plant
        if plant_config is not None and plant_config.engine == "mujoco":
            return self._run_mujoco(plant_config.contact_time, progress)
        from impactpb.sim import simulate

        return simulate(
            self.plant,
            self.controller,
            self.reference,
            self.initial,
            self.settings,
            progress=progress,
        )

    def _run_mujoco(
        self, contact_time: float | None, progress: ProgressCallback | None
    ) -> Trajectory:
        """Simulate on MuJoCo's soft contact (``plant.engine: mujoco``).

        Raises:
            ConfigError: A part the MuJoCo plant does not support (a perturbation applied by
                the native loop, an adaptive Φ̂).
        """
        from impactpb.errors import ConfigError
        from impactpb.mujoco_engine import simulate_mujoco
        from impactpb.reference import AdaptiveCubicReference

        if self.plant.perturbations is not None:
            raise ConfigError("plant.engine", "engine mujoco takes plant.restitution, "
                              "plant.robot and viscous friction; not torque_limit, delay, "
                              "noise, Coulomb friction or a per-impact restitution")
        if isinstance(self.reference, AdaptiveCubicReference):
            raise ConfigError("plant.engine", "engine mujoco does not feed the impacts to "
                              "an adaptive phi_hat; use the native engine")
        return simulate_mujoco(self.plant, self.controller, self.reference, self.initial,
                               self.settings, contact_time=contact_time, progress=progress)
