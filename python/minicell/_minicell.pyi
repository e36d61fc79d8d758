"""Type stubs of the extension module ``minicell._minicell``."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]

__version__: str
GIT_HASH: str

class SceneError(ValueError):
    """Invalid input (scene, VTU file, checkpoint): the runner's one-line
    message naming the file, the key, the value and the allowed range."""

class RunError(RuntimeError):
    """The simulation itself failed, or another Simulation is running in
    this process."""

class State:
    """One frozen state of a simulation; the arrays of
    :class:`Simulation` are views into it and keep it alive."""

class Simulation:
    """A run of the ``minicell`` runner in its run directory.

    Build one with :meth:`from_scene`, :meth:`load_checkpoint` or
    :meth:`open`; advance it with :meth:`run`. Every sweep is made by the
    runner's run loop, which writes the runner's outputs (frames, snapshots,
    CSV tables, checkpoint) into :attr:`directory`.
    """

    @staticmethod
    def from_scene(
        scene: Union[_Path, str],
        out: Optional[_Path] = None,
        *,
        force: bool = False,
        source: Optional[_Path] = None,
    ) -> Simulation:
        """Builds a simulation from a scene of the runner.

        ``scene`` is a path (a ``PathLike``, or a one-line ``str`` ending in
        ``.toml`` or naming an existing file) or the TOML text itself. The
        scene is validated by the runner; an invalid one raises
        :class:`SceneError` with the message ``minicell run`` prints.
        ``source`` names TOML text in messages (default ``<scene>``) and
        anchors a relative ``mesh.input``; text without it resolves
        ``mesh.input`` against the current directory.

        ``out`` is the run directory (default: a new temporary directory,
        removed with the object); a non-empty one is refused unless
        ``force``, which removes only minicell's own outputs. Frame 0 and
        the checkpoint are written before this returns.
        """

    @staticmethod
    def open(dir: _Path) -> Simulation:
        """Continues the run in an existing run directory (written by
        ``minicell run`` or a Simulation), in place."""

    @staticmethod
    def load_checkpoint(path: _Path, out: Optional[_Path] = None, *, force: bool = False) -> Simulation:
        """Starts a new run directory ``out`` (default: temporary) from a
        checkpoint file or a run directory's checkpoint. The new directory's
        tables start at the checkpoint; the trajectory continues exactly."""

    def run(self, sweeps: Optional[int] = None, progress: bool = True) -> int:
        """Runs ``sweeps`` more sweeps (all remaining ones when ``None``,
        never past the scene's last stage) and returns how many were made.

        The GIL is released while the runner works. ``progress`` draws a
        bar (tqdm's when installed, else a text line on stderr). Ctrl-C
        stops the run at the next sweep, after the runner has written its
        checkpoint, and raises ``KeyboardInterrupt``; the simulation then
        holds that checkpoint's state and ``run`` continues it exactly.
        One Simulation runs at a time per process (:class:`RunError`).
        """

    @property
    def directory(self) -> Path:
        """The run directory."""
    @property
    def state(self) -> State:
        """The current state (frozen; :meth:`run` replaces it)."""
    @property
    def sweep(self) -> int:
        """Sweeps done so far."""
    @property
    def total_sweeps(self) -> int:
        """Sweeps of all stages of the scene."""
    @property
    def finished(self) -> bool:
        """True once every stage has run."""
    @property
    def stage(self) -> int:
        """Index of the current stage (the last one once finished)."""
    @property
    def stage_name(self) -> str:
        """Name of the current stage."""
    @property
    def seed(self) -> int:
        """The scene's seed."""
    @property
    def rng_state(self) -> Tuple[int, int, int, int]:
        """The generator state: the four 64-bit words of xoshiro256++."""
    @property
    def scene(self) -> Dict[str, Any]:
        """The resolved scene, every default filled in."""
    @property
    def positions(self) -> npt.NDArray[np.float64]:
        """Vertex positions ``(N, 3)``, a read-only view of the state (no copy)."""
    @property
    def triangles(self) -> npt.NDArray[np.uint32]:
        """Triangles ``(T, 3)``, outward-oriented vertex indices; a read-only view."""
    @property
    def protein(self) -> npt.NDArray[np.bool_]:
        """Protein flags ``(N,)``; a read-only view."""
    @property
    def vertex_ids(self) -> npt.NDArray[np.uint32]:
        """Original id of every vertex ``(N,)``: the identity unless the scene
        renumbers vertices (``moves.renumber_every``); a read-only view."""
    @property
    def spontaneous_curvature(self) -> npt.NDArray[np.float64]:
        """Spontaneous curvature ``c_i`` per vertex ``(N,)`` (a copy)."""
    @property
    def curvature(self) -> npt.NDArray[np.float64]:
        """Discrete total curvature ``C_i = C_1 + C_2`` per vertex ``(N,)`` (a copy)."""
    @property
    def vertex_area(self) -> npt.NDArray[np.float64]:
        """Mixed (Voronoi) vertex area ``A_i`` ``(N,)``; sums to the total area (a copy)."""
    @property
    def normals(self) -> npt.NDArray[np.float64]:
        """Outward unit vertex normals ``(N, 3)`` (a copy)."""

    def energies(self) -> Dict[str, float]:
        """Energy of each conservative term of the current stage, in k_BT
        (``bending``, ``binding``, ``adhesion``; active force and shear do
        work and have none)."""
    def observables(self) -> Dict[str, Any]:
        """The observables of ``observables.csv`` for the current state: at
        a frame, the frame's row; between frames, measured now (CoM velocity
        and acceptance rates since the last frame)."""
    def acceptance(self) -> Dict[str, Dict[str, int]]:
        """Move counters since the start of the run: ``vertex``, ``flip``
        (with ``degree_cap``) and ``exchange``, each with ``attempted``,
        ``accepted``, ``invalid`` and ``forbidden``."""
    def save_checkpoint(self, path: _Path) -> None:
        """Writes the run's checkpoint (the runner's format) to ``path``."""
    def write_vtu(self, path: _Path) -> None:
        """Writes the current state as a VTU snapshot with the runner's
        fields; at a snapshot frame the file equals the run's own."""

def read_vtu(path: _Path) -> Dict[str, Any]:
    """Reads a VTU file with the runner's reader: ``positions`` ``(N, 3)``,
    ``triangles`` ``(T, 3)``, ``spontaneous_curvature`` and ``protein``
    (``None`` when absent) and the header values ``sweep``, ``stage``,
    ``frame``, ``flow`` (``None`` when absent)."""

def _read_observables_json(path: _Path) -> str: ...
def _read_pvd(path: _Path) -> List[Tuple[float, str]]: ...
