"""minicell: Monte Carlo simulations of the minimal-cell vesicle model from Python.

A :class:`Simulation` is a run of the ``minicell`` runner: it reads the
runner's scene files (same format, same validation, same error messages,
raised as :class:`SceneError`), advances with the runner's own run loop and
writes the runner's outputs (VTU snapshots, ``observables.csv``,
``clusters.csv``, the checkpoint) into its run directory. The same scene
and seed give the same trajectory, bit for bit, as ``minicell run``.

>>> import minicell
>>> sim = minicell.Simulation.from_scene("scenes/demo.toml")   # doctest: +SKIP
>>> sim.run(2000)                                               # doctest: +SKIP
>>> sim.positions.shape                                         # doctest: +SKIP
(1447, 3)

:func:`read_run` reads a run directory (one written by ``minicell run`` or by
a :class:`Simulation`) into a DataFrame of observables and a list of
snapshots.
"""

from __future__ import annotations

from ._minicell import (
    GIT_HASH,
    RunError,
    SceneError,
    Simulation,
    State,
    __version__,
    read_vtu,
)
from ._run import RunData, Snapshot, read_run

__all__ = [
    "GIT_HASH",
    "RunData",
    "RunError",
    "SceneError",
    "Simulation",
    "Snapshot",
    "State",
    "__version__",
    "read_run",
    "read_vtu",
]
