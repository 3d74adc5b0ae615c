"""How a run ends on an interrupt: with the trajectory it logged, not with nothing.

Both loops (:func:`impactpb.sim.simulate` and the MuJoCo plant's) run through
:func:`execute_interruptible`: Ctrl-C, or SIGTERM raised as
:class:`~impactpb.errors.Terminated` by the CLI, stops the run at the tick in progress and
raises :class:`~impactpb.errors.SimulationInterrupted` carrying the rows logged so far.
"""

from __future__ import annotations

from typing import Protocol

from impactpb.errors import SimulationInterrupted, Terminated
from impactpb.sim.recorder import Recorder
from impactpb.sim.trajectory import Trajectory

__all__ = ["Interruptible", "execute_interruptible"]


class Interruptible(Protocol):
    """A run that executes, and builds its trajectory up to any time."""

    recorder: Recorder

    def execute(self) -> Trajectory:
        """Run to the end; the trajectory."""
        ...

    def _build(self, t_final: float) -> Trajectory: ...


def execute_interruptible(run: Interruptible) -> Trajectory:
    """``run.execute()``, a KeyboardInterrupt turned into :class:`SimulationInterrupted`.

    Raises:
        SimulationInterrupted: On KeyboardInterrupt or Terminated, with the trajectory.
    """
    try:
        return run.execute()
    except KeyboardInterrupt as err:
        name = err.signal_name if isinstance(err, Terminated) else "SIGINT"
        t = run.recorder.last_time
        raise SimulationInterrupted(t, run._build(t), name) from err
