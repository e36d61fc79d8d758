"""A Simulation run from Python is the runner's run: bit-identical outputs."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import minicell
from conftest import run_cli, small_scene, strip_header


def _outputs(d: Path) -> dict[str, bytes]:
    out = {name: (d / name).read_bytes() for name in ("observables.csv", "clusters.csv", "series.pvd", "scene.toml")}
    for s in sorted((d / "snapshots").glob("*.vtu")):
        out[f"snapshots/{s.name}"] = strip_header(s.read_bytes())
    return out


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint64)


def test_python_run_is_bit_identical_to_minicell_run(tmp_path: Path, cli: Path, scene_file: Path) -> None:
    run_cli(cli, "run", str(scene_file), "-o", str(tmp_path / "cli"), "-q")
    sim = minicell.Simulation.from_scene(scene_file, out=tmp_path / "py")
    # in uneven pieces, across the stage boundary (sweep 160) and frames
    for n in (1, 57, 130, None):
        sim.run(n, progress=False)
    assert sim.finished
    a, b = _outputs(tmp_path / "cli"), _outputs(tmp_path / "py")
    assert sorted(a) == sorted(b) and len(a) > 5
    for k in a:
        assert a[k] == b[k], k
    ref = minicell.Simulation.load_checkpoint(tmp_path / "cli" / "checkpoint")
    assert np.array_equal(_bits(ref.positions), _bits(sim.positions))
    assert np.array_equal(ref.triangles, sim.triangles)
    assert np.array_equal(ref.protein, sim.protein)
    assert ref.rng_state == sim.rng_state
    assert ref.acceptance() == sim.acceptance()


def test_different_seed_differs(tmp_path: Path, cli: Path) -> None:
    # negative control: the comparison above can fail
    p = tmp_path / "s8.toml"
    p.write_text(small_scene(seed=8, s1=40, s2=40))
    q = tmp_path / "s7.toml"
    q.write_text(small_scene(seed=7, s1=40, s2=40))
    run_cli(cli, "run", str(q), "-o", str(tmp_path / "cli"), "-q")
    sim = minicell.Simulation.from_scene(p, out=tmp_path / "py")
    sim.run(progress=False)
    a = (tmp_path / "cli" / "observables.csv").read_bytes()
    b = (tmp_path / "py" / "observables.csv").read_bytes()
    assert a.splitlines()[0] == b.splitlines()[0]
    assert a != b


def test_cli_resumes_a_python_run_and_python_resumes_a_cli_run(tmp_path: Path, cli: Path, scene_file: Path) -> None:
    run_cli(cli, "run", str(scene_file), "-o", str(tmp_path / "ref"), "-q")
    sim = minicell.Simulation.from_scene(scene_file, out=tmp_path / "py")
    sim.run(130, progress=False)
    del sim
    run_cli(cli, "resume", str(tmp_path / "py"), "-q")
    run_cli(cli, "run", str(scene_file), "-o", str(tmp_path / "cli"), "-q", "--stop-after", "210")
    sim = minicell.Simulation.open(tmp_path / "cli")
    assert sim.sweep == 210
    sim.run(progress=False)
    ref = _outputs(tmp_path / "ref")
    for d in ("py", "cli"):
        got = _outputs(tmp_path / d)
        for k in ref:
            assert ref[k] == got[k], (d, k)
