"""The ``impactpb`` command line (also ``python -m impactpb``).

Commands::

    impactpb run CONFIG [--out DIR] [--set key=value ...] [--html] [--no-figures]
                        [--quiet] [--viz] [--debug]
    impactpb check CONFIG [--set key=value ...]
    impactpb configs
    impactpb robots
    impactpb view RUN_DIR [--speed X]

CONFIG is a YAML file, or the name of a config shipped with the package (``paper_2link``;
``impactpb configs`` lists them) when no file of that name exists.

Exit codes (``docs/architecture.md``): 0 success; 2 bad input (any
:class:`~impactpb.errors.InputError`: config, file, YAML, URDF, infeasible reference,
initial state inside the surface, bad arguments), reported as one line
``error: <message>`` on stderr naming the field or file, without a traceback unless
``--debug``; 1 a simulation failure (its cause is printed, the partial trajectory and the
metrics are saved) or an internal error; 130 / 143 interrupted by SIGINT / SIGTERM.

Only the standard library, numpy, pydantic and PyYAML are imported at start-up; Pinocchio and
matplotlib are imported by the commands that need them.

Modules (one concept each): :mod:`~.entry` (``main``: parse, dispatch), :mod:`~.parser`
(the argument parser, one function per subcommand), :mod:`~.exit_codes` (exit codes and
the ``error:`` line), :mod:`~.signals` (SIGTERM as an interrupt), one module per command
family — :mod:`~.run` (with :mod:`~.progress`, :mod:`~.live` for ``--viz`` and
:mod:`~.run_visuals` for figures and scene.html), :mod:`~.check`, :mod:`~.view`,
:mod:`~.listings` (``configs``, ``robots``).
"""

from impactpb.cli.entry import main
from impactpb.cli.parser import build_parser

__all__ = ["build_parser", "main"]
