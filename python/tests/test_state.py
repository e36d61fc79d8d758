"""State as NumPy arrays: shapes, dtypes, read-only views, consistency."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

import minicell
from conftest import small_scene


@pytest.fixture
def sim(scene_file: Path) -> minicell.Simulation:
    s = minicell.Simulation.from_scene(scene_file)
    s.run(100, progress=False)
    return s


def test_shapes_and_dtypes(sim: minicell.Simulation) -> None:
    n = 127
    assert sim.positions.shape == (n, 3) and sim.positions.dtype == np.float64
    t = sim.triangles
    assert t.shape == (2 * n - 4, 3) and t.dtype == np.uint32
    assert t.min() == 0 and t.max() == n - 1
    assert sim.protein.shape == (n,) and sim.protein.dtype == np.bool_
    assert sim.protein.sum() == 10
    for a in (sim.curvature, sim.vertex_area, sim.spontaneous_curvature):
        assert a.shape == (n,) and a.dtype == np.float64
    assert sim.normals.shape == (n, 3)
    np.testing.assert_allclose(np.linalg.norm(sim.normals, axis=1), 1.0, rtol=1e-12)
    assert np.array_equal(sim.spontaneous_curvature != 0.0, sim.protein)


def test_views_are_read_only_and_not_copies(sim: minicell.Simulation) -> None:
    for name in ("positions", "triangles", "protein", "vertex_ids"):
        a, b = getattr(sim, name), getattr(sim, name)
        assert not a.flags.writeable
        assert not a.flags.owndata
        assert a.flags.c_contiguous
        # two reads share one buffer: the state's memory, not copies
        assert np.shares_memory(a, b)
        with pytest.raises(ValueError):
            a[0] = a[1]


def test_views_keep_their_state_alive(scene_file: Path) -> None:
    sim = minicell.Simulation.from_scene(scene_file)
    before = sim.positions
    kept = before.copy()
    sim.run(40, progress=False)
    after = sim.positions
    # the old view still shows the old state; the new one has moved
    assert np.array_equal(before, kept)
    assert not np.array_equal(before, after)
    del sim
    assert np.array_equal(before, kept)


def test_geometry_and_energies_agree(sim: minicell.Simulation) -> None:
    e = sim.energies()
    assert set(e) == {"bending", "binding", "adhesion"}
    kappa = sim.scene["stages"][sim.stage]["physics"]["bending_rigidity"]
    a, c, c0 = sim.vertex_area, sim.curvature, sim.spontaneous_curvature
    wb = kappa * np.sum(0.5 * a * (c - c0) ** 2)
    assert wb == pytest.approx(e["bending"], rel=1e-10)
    obs = sim.observables()
    assert np.sum(a) == pytest.approx(obs["area"], rel=1e-12)
    assert obs["w_b"] == pytest.approx(e["bending"], rel=1e-12)
    assert obs["w_ad"] == pytest.approx(e["adhesion"], rel=1e-12)
    com = sim.positions.mean(axis=0)
    assert [obs["com_x"], obs["com_y"], obs["com_z"]] == pytest.approx(list(com), abs=1e-12)


def test_counters_seed_and_generator(scene_file: Path) -> None:
    sim = minicell.Simulation.from_scene(scene_file)
    assert sim.seed == 7 and sim.sweep == 0 and sim.total_sweeps == 320
    acc0 = sim.acceptance()
    assert acc0["vertex"]["attempted"] == 0
    rng0 = sim.rng_state
    assert len(rng0) == 4 and all(isinstance(w, int) and 0 <= w < 2**64 for w in rng0)
    assert sim.run(60, progress=False) == 60
    acc = sim.acceptance()
    assert acc["vertex"]["attempted"] == 60 * 127
    assert 0 < acc["vertex"]["accepted"] < acc["vertex"]["attempted"]
    assert acc["flip"]["attempted"] > 0 and "degree_cap" in acc["flip"]
    assert sim.rng_state != rng0
    # the same scene and seed start from the same generator state
    assert minicell.Simulation.from_scene(scene_file).rng_state == rng0


def test_stages_and_end(scene_file: Path) -> None:
    sim = minicell.Simulation.from_scene(scene_file)
    assert (sim.stage, sim.stage_name) == (0, "equilibrate")
    sim.run(200, progress=False)
    assert (sim.stage, sim.stage_name) == (1, "shear")
    assert "shear" not in sim.energies()  # shear does work, it has no energy
    assert sim.observables()["fsh_x"] != 0.0
    assert sim.run(progress=False) == 120
    assert sim.finished and sim.sweep == 320
    assert sim.run(10, progress=False) == 0


def test_observables_at_a_frame_are_the_runs_row(sim: minicell.Simulation) -> None:
    sim.run(20, progress=False)  # sweep 120: a frame (frame_sweeps = 40)
    row = minicell.read_run(sim.directory).observables
    last = {k: (v.iloc[-1] if hasattr(v, "iloc") else v[-1]) for k, v in row.items()}
    obs = sim.observables()
    assert obs["sweep"] == 120 == last["sweep"]
    assert obs["vcm"] is not None and obs["vcm"] == last["vcm"]
    assert obs["acc_vertex"] == last["acc_vertex"]


def test_run_releases_the_gil() -> None:
    # a few seconds of sweeps, so that the threshold below is far above
    # scheduling noise on a loaded machine
    sim = minicell.Simulation.from_scene(small_scene(s1=2000, s2=2000))
    t = threading.Thread(target=sim.run, kwargs={"sweeps": None, "progress": False})
    stamps = [time.monotonic()]
    t.start()
    while t.is_alive():
        sum(range(2000))
        stamps.append(time.monotonic())
    t.join()
    wall = stamps[-1] - stamps[0]
    assert sim.finished and wall > 0.2
    # Python kept running beside the run: no gap near the run's length
    assert max(np.diff(stamps)) < 0.5 * wall, (max(np.diff(stamps)), wall)
    assert len(stamps) > 20


def test_one_run_at_a_time(scene_file: Path) -> None:
    a = minicell.Simulation.from_scene(small_scene(s1=2000, s2=2000))
    b = minicell.Simulation.from_scene(scene_file)
    t = threading.Thread(target=a.run, kwargs={"progress": False})
    t.start()
    time.sleep(0.1)
    try:
        assert t.is_alive()
        with pytest.raises(minicell.RunError, match="another Simulation is running"):
            b.run(progress=False)
    finally:
        t.join()
    assert a.finished and b.sweep == 0
    assert b.run(40, progress=False) == 40


def test_progress_bar_draws_on_stderr(scene_file: Path, capsys: pytest.CaptureFixture[str], monkeypatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    sim = minicell.Simulation.from_scene(scene_file)
    sim.run(80)
    err = capsys.readouterr().err
    assert "80/80 sweeps" in err and err.endswith("\n")
    sim.run(40, progress=False)
    assert capsys.readouterr().err == ""


def test_text_scene_runs(tmp_path: Path) -> None:
    sim = minicell.Simulation.from_scene(small_scene(s1=40, s2=40), out=tmp_path / "r")
    sim.run(progress=False)
    assert sim.finished and Path(sim.directory) == tmp_path / "r"
    assert (tmp_path / "r" / "scene.toml").read_text() == small_scene(s1=40, s2=40)


def test_vertex_ids_follow_a_spatial_renumbering(tmp_path: Path) -> None:
    plain = minicell.Simulation.from_scene(small_scene(s1=40, s2=40), out=tmp_path / "plain")
    plain.run(progress=False)
    n = plain.positions.shape[0]
    assert plain.vertex_ids.dtype == np.uint32
    assert np.array_equal(plain.vertex_ids, np.arange(n))
    text = small_scene(s1=40, s2=40).replace("[moves]\n", "[moves]\nrenumber_every = 20\n")
    sim = minicell.Simulation.from_scene(text, out=tmp_path / "renumbered")
    sim.run(progress=False)
    ids = sim.vertex_ids
    assert sorted(ids.tolist()) == list(range(n)) and not np.array_equal(ids, np.arange(n))
    # a reopened run names its vertices the same way
    again = minicell.Simulation.open(tmp_path / "renumbered")
    assert np.array_equal(again.vertex_ids, ids)
