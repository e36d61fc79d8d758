"""Checkpoints, VTU snapshots and read_run."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import minicell


def test_checkpoint_round_trip(tmp_path: Path, scene_file: Path) -> None:
    sim = minicell.Simulation.from_scene(scene_file)
    sim.run(97, progress=False)  # between frames, in stage 0
    ck = tmp_path / "at97.ckpt"
    sim.save_checkpoint(ck)
    sim.run(progress=False)

    again = minicell.Simulation.load_checkpoint(ck, out=tmp_path / "again")
    assert again.sweep == 97 and not again.finished
    assert again.seed == sim.seed
    again.run(progress=False)
    assert np.array_equal(again.positions, sim.positions)
    assert again.rng_state == sim.rng_state
    assert again.acceptance() == sim.acceptance()
    # the frames after the checkpoint, row for row
    full = minicell.read_run(sim.directory).observables
    part = minicell.read_run(again.directory).observables
    sweeps = np.asarray(full["sweep"])
    tail = {k: np.asarray(v)[sweeps > 97] for k, v in full.items()}
    assert len(np.asarray(part["sweep"])) == len(tail["sweep"]) > 0
    for k, v in tail.items():
        assert np.array_equal(np.asarray(part[k]), v, equal_nan=v.dtype.kind == "f"), k


def test_corrupt_checkpoint_is_refused(tmp_path: Path, scene_file: Path) -> None:
    sim = minicell.Simulation.from_scene(scene_file)
    ck = tmp_path / "ck"
    sim.save_checkpoint(ck)
    b = bytearray(ck.read_bytes())
    b[len(b) // 2] ^= 0xFF
    ck.write_bytes(bytes(b))
    with pytest.raises(minicell.SceneError, match=str(ck)):
        minicell.Simulation.load_checkpoint(ck)


def test_write_vtu_equals_the_runs_snapshot(tmp_path: Path, scene_file: Path) -> None:
    sim = minicell.Simulation.from_scene(scene_file)
    sim.run(240, progress=False)  # frame 6, a snapshot frame (snapshot_every = 2), shear on
    mine = tmp_path / "mine.vtu"
    sim.write_vtu(mine)
    theirs = Path(sim.directory) / "snapshots" / "frame_000006.vtu"
    assert mine.read_bytes() == theirs.read_bytes()
    back = minicell.read_vtu(mine)
    assert np.array_equal(back["positions"], sim.positions)
    assert np.array_equal(back["triangles"], sim.triangles)
    assert np.array_equal(back["protein"], sim.protein)
    assert back["sweep"] == 240 and back["stage"] == 1


def test_read_run(tmp_path: Path, scene_file: Path) -> None:
    sim = minicell.Simulation.from_scene(scene_file, out=tmp_path / "r")
    sim.run(progress=False)
    run = minicell.read_run(tmp_path / "r")
    header = (tmp_path / "r" / "observables.csv").read_text().splitlines()[0].split(",")
    assert list(run.observables.keys()) == header
    assert len(np.asarray(run.observables["sweep"])) == 9  # frames 0, 40, ..., 320
    assert [s.time for s in run.snapshots] == [0.0, 0.04, 0.08, 0.12, 0.16]
    last = run.snapshots[-1]
    assert last.sweep == 320 and np.array_equal(last.positions, sim.positions)
    assert run.summary is not None and run.summary["status"] == "finished"


def test_read_run_without_pandas(tmp_path: Path, scene_file: Path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)
    sim = minicell.Simulation.from_scene(scene_file)
    sim.run(80, progress=False)
    obs = minicell.read_run(sim.directory).observables
    assert isinstance(obs, dict)
    assert obs["sweep"].dtype == np.int64 and list(obs["sweep"]) == [0, 40, 80]
    assert obs["vcm"].dtype == np.float64 and np.isnan(obs["vcm"][0]) and not np.isnan(obs["vcm"][1])


def test_read_run_with_pandas(tmp_path: Path, scene_file: Path) -> None:
    pd = pytest.importorskip("pandas")
    sim = minicell.Simulation.from_scene(scene_file)
    sim.run(80, progress=False)
    df = minicell.read_run(sim.directory).observables
    assert isinstance(df, pd.DataFrame) and len(df) == 3
    assert df["phi"].notna().all()
