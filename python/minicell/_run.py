"""Reading a run directory: observables as a table, snapshots as arrays."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

import numpy as np

from ._minicell import _read_observables_json, _read_pvd, read_vtu


@dataclass
class Snapshot:
    """One VTU snapshot of a run, read lazily (``positions`` etc. load the
    file on first use)."""

    time: float
    """Time in τ (sweeps / 2000), from ``series.pvd``."""
    path: Path
    """The ``.vtu`` file."""
    _data: Optional[Dict[str, Any]] = field(default=None, repr=False)

    def load(self) -> Dict[str, Any]:
        """The snapshot's arrays and header values (see :func:`minicell.read_vtu`)."""
        if self._data is None:
            self._data = read_vtu(self.path)
        return self._data

    @property
    def positions(self) -> np.ndarray:
        """Vertex positions, ``(N, 3)`` float64."""
        return self.load()["positions"]

    @property
    def triangles(self) -> np.ndarray:
        """Triangles, ``(T, 3)`` uint32."""
        return self.load()["triangles"]

    @property
    def protein(self) -> Optional[np.ndarray]:
        """Protein flags, ``(N,)`` bool."""
        return self.load()["protein"]

    @property
    def sweep(self) -> Optional[int]:
        """Global sweep of the snapshot."""
        return self.load()["sweep"]


@dataclass
class RunData:
    """What :func:`read_run` returns."""

    observables: Any
    """One row per frame: a pandas DataFrame when pandas is installed, else a
    dict of NumPy arrays (column name → array; missing values are NaN)."""
    snapshots: List[Snapshot]
    """The run's snapshots in time order (from ``series.pvd``)."""
    summary: Optional[Dict[str, Any]]
    """``summary.json`` (status, seed, scene, timings), if present."""
    directory: Path
    """The run directory."""


def _columns(rows: List[Dict[str, Any]]) -> Dict[str, np.ndarray]:
    if not rows:
        return {}
    out: Dict[str, np.ndarray] = {}
    for key in rows[0]:
        values = [r[key] for r in rows]
        if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
            out[key] = np.asarray(values, dtype=np.int64)
        else:
            out[key] = np.asarray([math.nan if v is None else v for v in values], dtype=np.float64)
    return out


def read_run(directory: Union[str, "os.PathLike[str]"]) -> RunData:
    """Reads a run directory written by ``minicell run`` or a :class:`Simulation`.

    ``observables.csv`` is read with the runner's own reader (so a damaged
    file raises :class:`minicell.SceneError` with the runner's message); the
    snapshots listed in ``series.pvd`` are returned as :class:`Snapshot`
    objects that load their arrays on first use.
    """
    d = Path(directory)
    rows = json.loads(_read_observables_json(d / "observables.csv"))
    cols = _columns(rows)
    try:
        import pandas as pd  # type: ignore[import-not-found]
    except ImportError:
        table: Any = cols
    else:
        table = pd.DataFrame(cols)
    pvd = d / "series.pvd"
    snaps = [Snapshot(time=t, path=d / f) for t, f in _read_pvd(pvd)] if pvd.exists() else []
    summary_path = d / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.exists() else None
    return RunData(observables=table, snapshots=snaps, summary=summary, directory=d)
