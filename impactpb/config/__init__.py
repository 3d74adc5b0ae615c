"""Experiments from YAML configs: read, override, validate, build, run (``docs/architecture.md``).

:func:`load_experiment` reads a config file (or a shipped config by name) into an
:class:`Experiment`: a validated config with absolute paths and explicit defaults.
:meth:`Experiment.build` makes the inspectable parts (:class:`BuiltExperiment`) and
:meth:`BuiltExperiment.run` simulates them. Every problem in a config is an
:class:`~impactpb.errors.InputError` whose one-line message names the field or the file
and line.

Modules, in the order a config flows through them:

================== =======================================================================
yaml_io             YAML reading with the line of every key, and writing
keys                key paths (``initial.dq[0]``) and where each key was written
overrides           ``--set key=value`` overrides of the raw mapping
schema_base         the strict base model and 3-vectors of the schema
schema_robot        schema of ``robot``
schema_surface      schema of ``surface`` (recursive) and ``impact``
schema_control      schema of ``reference`` and ``controller``
schema_run          schema of ``initial``, ``sim`` and ``batch``
schema_sweep        schema of a sweep file's ``sweep:`` block (``impactpb sweep``)
schema              :class:`ExperimentConfig`, the whole config
messages            one-line messages for schema errors (did you mean ...?)
validate            raw mapping → validated, resolved config
joint_counts        sizes of the joint-space vectors against the robot
build_plant         robot and surface
build_reference     the cubic reference design
build_controller    the model-free controller
build_initial       the initial state (batch samples), checked outside the surface
experiment          :class:`Experiment`: construction, views, build
built               :class:`BuiltExperiment`: the parts, run
load                :func:`load_experiment` from a file or a shipped name
================== =======================================================================

Pinocchio-heavy modules (robot, reference, sim) are imported only inside the functions that
need them, so importing this package (and starting the CLI) stays fast.
"""

from __future__ import annotations

from impactpb.config.built import BuiltExperiment
from impactpb.config.experiment import Experiment
from impactpb.config.load import load_experiment, resolve_config
from impactpb.config.overrides import apply_overrides, parse_overrides
from impactpb.config.schema import SCHEMA_TAGS, ExperimentConfig
from impactpb.config.schema_control import (
    ControllerConfig,
    CubicReferenceConfig,
    NoControllerConfig,
    PDControllerConfig,
    PhiHatRestitution,
    RepetitiveControllerConfig,
)
from impactpb.config.schema_robot import RobotConfig
from impactpb.config.schema_run import (
    BATCH_VARIABLE_KEYS,
    BatchConfig,
    DistributionConfig,
    InitialConfig,
    SimConfig,
)
from impactpb.config.schema_surface import (
    BoxSurfaceConfig,
    CylinderSurfaceConfig,
    ImpactConfig,
    IntersectionSurfaceConfig,
    InvertedSurfaceConfig,
    PlaneSurfaceConfig,
    SphereSurfaceConfig,
    SurfaceConfig,
    UnionSurfaceConfig,
)
from impactpb.config.yaml_io import read_config_file

__all__ = [
    "BATCH_VARIABLE_KEYS",
    "SCHEMA_TAGS",
    "BatchConfig",
    "BoxSurfaceConfig",
    "BuiltExperiment",
    "ControllerConfig",
    "CubicReferenceConfig",
    "CylinderSurfaceConfig",
    "DistributionConfig",
    "Experiment",
    "ExperimentConfig",
    "ImpactConfig",
    "InitialConfig",
    "IntersectionSurfaceConfig",
    "InvertedSurfaceConfig",
    "NoControllerConfig",
    "PDControllerConfig",
    "PhiHatRestitution",
    "PlaneSurfaceConfig",
    "RepetitiveControllerConfig",
    "RobotConfig",
    "SimConfig",
    "SphereSurfaceConfig",
    "SurfaceConfig",
    "UnionSurfaceConfig",
    "apply_overrides",
    "load_experiment",
    "parse_overrides",
    "read_config_file",
    "resolve_config",
]
