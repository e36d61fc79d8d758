"""Scene errors: the runner's validation and messages, raised as SceneError."""

from __future__ import annotations

from pathlib import Path

import pytest

import minicell
from conftest import run_cli, small_scene

BAD = {
    "nshell_zero": ("[mesh]\nnshell = 5", "[mesh]\nnshell = 0"),
    "orient_choice": ('orient = "polarity"', 'orient = "sideways"'),
    "negative_kappa": ("bending_rigidity = 20.0", "bending_rigidity = -1.0"),
    "long_step": ("step_size = 0.15", "step_size = 0.9"),
    "toml_syntax": ("count = 10", "count = = 10"),
    "unknown_key": ("count = 10", "count = 10\ncolour = 3"),
}


def _bad_scene(tmp_path: Path, name: str) -> Path:
    old, new = BAD[name]
    text = small_scene()
    assert old in text
    p = tmp_path / f"{name}.toml"
    p.write_text(text.replace(old, new))
    return p


@pytest.mark.parametrize("name", sorted(BAD))
def test_scene_error_is_the_cli_message(tmp_path: Path, cli: Path, name: str) -> None:
    p = _bad_scene(tmp_path, name)
    with pytest.raises(minicell.SceneError) as e:
        minicell.Simulation.from_scene(p, out=tmp_path / "py")
    r = run_cli(cli, "run", str(p), "-o", str(tmp_path / "cli"), "-q", check=False)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip() == f"minicell: error: {e.value}"


def test_scene_error_names_file_key_value_range(tmp_path: Path) -> None:
    p = _bad_scene(tmp_path, "nshell_zero")
    with pytest.raises(minicell.SceneError, match=r"nshell") as e:
        minicell.Simulation.from_scene(str(p))
    msg = str(e.value)
    assert msg.startswith(str(p) + ": ")
    assert "mesh.nshell = 0" in msg and "1 ..= 300" in msg
    assert "\n" not in msg
    assert isinstance(e.value, ValueError)


def test_text_scene_is_named_by_source(tmp_path: Path) -> None:
    text = small_scene().replace("bending_rigidity = 20.0", "bending_rigidity = -1.0")
    with pytest.raises(minicell.SceneError) as e:
        minicell.Simulation.from_scene(text)
    assert str(e.value).startswith("<scene>: physics.bending_rigidity = -1")
    with pytest.raises(minicell.SceneError) as e:
        minicell.Simulation.from_scene(text, source="mine.toml")
    assert str(e.value).startswith("mine.toml: physics.bending_rigidity = -1")


def test_missing_scene_file_is_an_os_error(tmp_path: Path) -> None:
    with pytest.raises(OSError, match="cannot read the scene file"):
        minicell.Simulation.from_scene(tmp_path / "nope.toml")


def test_non_empty_output_directory_is_refused(tmp_path: Path, scene_file: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("user file")
    with pytest.raises(minicell.SceneError, match="not empty"):
        minicell.Simulation.from_scene(scene_file, out=out)
    # force replaces a minicell run only: a directory without one is refused
    with pytest.raises(minicell.SceneError, match="holds no minicell run"):
        minicell.Simulation.from_scene(scene_file, out=out, force=True)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]
    (out / "keep.txt").unlink()
    minicell.Simulation.from_scene(scene_file, out=out)
    (out / "keep.txt").write_text("user file")
    sim = minicell.Simulation.from_scene(scene_file, out=out, force=True)
    assert (out / "keep.txt").read_text() == "user file"
    assert (out / "checkpoint").is_file() and sim.sweep == 0
