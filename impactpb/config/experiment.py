"""The experiment: a validated config with absolute paths and explicit defaults, and its build.

An :class:`Experiment` is a validated config (:class:`~impactpb.config.ExperimentConfig`)
whose paths are absolute and whose defaults are explicit. :meth:`Experiment.build` turns it
into the inspectable parts (:class:`~impactpb.config.BuiltExperiment`: robot, surface,
plant, reference design, controller, initial state, settings) and checks everything that
needs the robot: the number of joints of every vector, the reference design, and that the
initial tip is not inside the surface. :meth:`Experiment.run` simulates it.
:meth:`Experiment.to_yaml` writes the resolved config, which reproduces the run bit for bit.

Every problem in a config is an :class:`~impactpb.errors.InputError` whose one-line message
names the field (``controller.kv: expected 2 values for a 2-joint robot, got 3``); errors
also say where the value came from (``(paper.yaml, line 12)`` or ``(from --set)``).

Pinocchio-heavy modules (robot, reference, sim) are imported inside the methods that need
them, so importing this module (and starting the CLI) stays fast.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from impactpb.config.build_controller import build_controller
from impactpb.config.build_initial import build_initial_state, initial_tip_distance
from impactpb.config.build_perturbed import build_plant, run_reference
from impactpb.config.build_plant import build_surface, load_robot, robot_field_error
from impactpb.config.build_reference import design_reference
from impactpb.config.built import BuiltExperiment, ProgressCallback
from impactpb.config.joint_counts import check_joint_counts
from impactpb.config.keys import KeyPath, file_origins, locate, mark_overridden
from impactpb.config.overrides import (
    apply_overrides,
    drop_other_controller_keys,
    parse_overrides,
)
from impactpb.config.schema import ExperimentConfig
from impactpb.config.validate import resolve_paths_and_defaults, validate_config
from impactpb.config.yaml_io import dump_yaml
from impactpb.errors import ConfigError, URDFError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from impactpb.robot import Robot
    from impactpb.sim import Trajectory
    from impactpb.surfaces import Surface

__all__ = ["Experiment"]


class Experiment:
    """A validated experiment config with absolute paths and explicit defaults.

    Build with :func:`~impactpb.config.load_experiment` (from a file) or :meth:`from_dict`.

    Attributes:
        config: The resolved, validated config.
        source: The config file it was read from, or None.
        base_dir: Folder relative paths were resolved against.
    """

    def __init__(
        self,
        config: ExperimentConfig,
        source: Path | None = None,
        base_dir: Path | None = None,
        origins: Mapping[KeyPath, str] | None = None,
    ) -> None:
        """Wrap an already validated and resolved config (use the constructors instead).

        Args:
            config: The config.
            source: The file it came from.
            base_dir: Folder of relative paths.
            origins: Where each raw key came from (``"file, line 3"``, ``"--set"``), used
                to locate build-time errors.
        """
        self.config = config
        self.source = source
        self.base_dir = base_dir if base_dir is not None else Path.cwd()
        self._origins: dict[KeyPath, str] = dict(origins or {})
        self._unresolved: ExperimentConfig | None = None  # the config before 'auto' resolved

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_dict(
        cls,
        data: Mapping[str, Any],
        base_dir: str | Path | None = None,
        source: str | Path | None = None,
        overrides: Iterable[str] | None = None,
        lines: Mapping[KeyPath, int] | None = None,
    ) -> Experiment:
        """Validate a raw config mapping.

        Args:
            data: The mapping (e.g. parsed YAML).
            base_dir: Folder relative paths are resolved against (default: the folder of
                ``source``, else the current directory).
            source: The file the mapping came from (default name, messages).
            overrides: ``key=value`` strings applied before validation (``--set``).
            lines: Line of each key in ``source`` (``{("sim", "duration"): 12}``), so that
                messages say where a bad value was written.

        Returns:
            The experiment.

        Raises:
            ConfigError: A field is invalid (the message names it).
            InputError: An override is malformed.
        """
        src = None if source is None else Path(source)
        base = Path(base_dir) if base_dir is not None else (
            src.resolve().parent if src is not None else Path.cwd()
        )
        if not isinstance(data, Mapping):
            raise ConfigError("", f"expected a mapping of sections, got {type(data).__name__}")
        origins = file_origins(lines or {}, src.name if src is not None else "config")
        parsed = parse_overrides(overrides or ())
        raw = apply_overrides(data, parsed)
        drop_other_controller_keys(raw, parsed)
        mark_overridden(origins, [path for path, _ in parsed])
        config = validate_config(raw, origins)
        config = resolve_paths_and_defaults(config, base, src)
        return cls(config, source=src, base_dir=base, origins=origins)

    # ------------------------------------------------------------------- views
    @property
    def name(self) -> str:
        """The run name (``runs/<name>`` by default)."""
        return str(self.config.name)

    def to_dict(self) -> dict[str, Any]:
        """The resolved config as plain data (every default explicit)."""
        return self.config.model_dump(mode="python")

    def to_yaml(self) -> str:
        """The resolved config as YAML; running it reproduces this experiment bit for bit."""
        from impactpb import __version__

        header = f"# resolved by impactpb {__version__}"
        if self.source is not None:
            header += f" from {self.source.resolve()}"
        return header + "\n" + dump_yaml(self.to_dict())

    def with_overrides(self, overrides: Iterable[str]) -> Experiment:
        """A new experiment with ``key=value`` overrides applied to this resolved config."""
        base = (self._unresolved or self.config).model_dump(mode="python")
        return Experiment.from_dict(
            base, base_dir=self.base_dir, source=self.source, overrides=overrides
        )

    def __repr__(self) -> str:
        return f"Experiment(name={self.name!r}, source={self.source!r})"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Experiment) and self.config == other.config

    __hash__ = None  # type: ignore[assignment]

    # ------------------------------------------------------------------- build
    def build_robot(self) -> Robot:
        """Load the arm.

        Raises:
            URDFError: The URDF is missing or invalid, the tip frame or a locked joint is
                unknown, or the name is not an example-robot-data arm.
            ConfigError: The gravity, damping or armature vector does not fit the arm.
        """
        rc = self.config.robot
        try:
            return load_robot(rc)
        except URDFError as err:
            mapped = robot_field_error(err, rc.urdf is not None)
            if mapped is None:
                raise
            raise locate(mapped, self._origins) from err

    def build_surface(self) -> Surface:
        """Build the surface.

        Raises:
            SurfaceError: A surface parameter is invalid.
        """
        return build_surface(self.config)

    def build(self) -> BuiltExperiment:
        """Build every part and check the config against the robot.

        Returns:
            The parts, ready to :meth:`BuiltExperiment.run`.

        Errors that one config field causes while the robot loads (unknown tip frame,
        unknown example-robot-data arm, damping of the wrong size, unknown locked joint,
        URDF file not found) are raised as :class:`ConfigError` naming that field; problems
        inside the URDF (negative mass, malformed XML) stay :class:`URDFError` naming the
        file. Reference-design errors are prefixed with the reference field at fault.

        Raises:
            ConfigError: A vector has the wrong number of joints, or a value does not fit
                the robot (the message names the field).
            URDFError: The robot cannot be loaded.
            SurfaceError: The surface is invalid.
            ReferenceDesignError: The reference cannot be designed (IK onto the impact point
                fails, the impact point is not on the surface, the reference leaves the
                free side, ...).
            PenetrationError: The initial tip position is inside the surface.
        """
        try:
            return self._build()
        except ConfigError as err:
            located = locate(err, self._origins)
            if located is err:
                raise
            raise located from err

    def _build(self) -> BuiltExperiment:
        """The build steps: robot, sizes, surface, plant, reference, controller, state."""
        from impactpb.sim import SimSettings

        cfg = self.config
        robot = self.build_robot()
        n = int(robot.n)
        check_joint_counts(cfg, n)
        surface = self.build_surface()
        plant = build_plant(robot, surface, cfg)
        design = (
            None
            if cfg.reference is None
            else design_reference(robot, surface, cfg.reference, cfg.impact.restitution)
        )
        reference = None if design is None else run_reference(design, cfg)
        if cfg.sim.control_rate == "auto":
            cfg = self._resolve_rate(robot, reference)
        controller = build_controller(cfg, n, robot, reference)
        initial = build_initial_state(cfg, reference, n)
        distance = initial_tip_distance(plant, initial, cfg.initial, self._origins)
        return BuiltExperiment(
            experiment=self,
            robot=robot,
            surface=surface,
            plant=plant,
            design=design,
            reference=reference,
            controller=controller,
            initial=initial,
            settings=SimSettings(**cfg.sim.model_dump()),
            initial_distance=distance,
        )

    def _resolve_rate(self, robot: Robot, reference: Any) -> ExperimentConfig:
        """Replace ``sim.control_rate: auto`` by the rate the rule picks (docs/gains.md).

        The experiment's own config takes the rate, so that what it reports and writes
        (``to_yaml``) is the run that was made; :meth:`with_overrides` starts again from
        'auto'.
        """
        from impactpb.config.controller_gains import auto_control_rate

        rate = auto_control_rate(self.config, robot, reference)
        self._unresolved = self.config
        self.config = self.config.model_copy(
            update={"sim": self.config.sim.model_copy(update={"control_rate": rate})})
        return self.config

    # --------------------------------------------------------------------- run
    def run(self, progress: ProgressCallback | None = None) -> Trajectory:
        """Build and simulate.

        Args:
            progress: Forwarded to :func:`impactpb.sim.simulate`.

        Returns:
            The trajectory.

        Raises:
            InputError: See :meth:`build`.
            SimulationError: The simulation failed; ``err.trajectory`` is the partial run.
        """
        return self.build().run(progress)
