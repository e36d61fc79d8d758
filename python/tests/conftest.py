"""Shared fixtures: the repository, the `minicell` binary, small scenes."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# A small two-stage scene (N = 127, 10 proteins): stage 2 turns the
# polarity to +x and switches the shear on, so the run exercises the
# start-of-stage rotation, the flow resolution and the terms rebuild.
SMALL_SCENE = """\
description = "python tests: small polar vesicle, shear in stage 2"
seed = {seed}

[mesh]
nshell = 5

[proteins]
count = 10
spontaneous_curvature = 1.0

[physics]
bending_rigidity = 20.0
binding_energy = 1.0
active_force = 2.0
adhesion_strength = 3.0
adhesion_cutoff = 1.0

[moves]
step_size = 0.15
max_bond_length = 1.7

[run]
frame_sweeps = 40
snapshot_every = 2

[[stage]]
name = "equilibrate"
sweeps = {s1}

[[stage]]
name = "shear"
sweeps = {s2}
orient = "polarity"
[stage.physics]
shear_rate = 0.01
shear_direction = "along"
"""


def small_scene(seed: int = 7, s1: int = 160, s2: int = 160) -> str:
    """Text of the small test scene."""
    return SMALL_SCENE.format(seed=seed, s1=s1, s2=s2)


@pytest.fixture
def scene_file(tmp_path: Path) -> Path:
    """The small scene written to a file."""
    p = tmp_path / "small.toml"
    p.write_text(small_scene())
    return p


def _find_cli() -> Path | None:
    env = os.environ.get("MINICELL_BIN")
    if env:
        return Path(env)
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / "minicell"
        if p.is_file():
            return p
    found = shutil.which("minicell")
    return Path(found) if found else None


@pytest.fixture(scope="session")
def cli() -> Path:
    """The `minicell` binary. CI sets MINICELL_BIN, and then a missing
    binary fails the tests instead of skipping them."""
    p = _find_cli()
    if p is None or not p.is_file():
        if os.environ.get("MINICELL_BIN"):
            pytest.fail(f"MINICELL_BIN={os.environ['MINICELL_BIN']} is not a file")
        pytest.skip("the minicell binary is not built (cargo build -p minicell-runner)")
    return p


def run_cli(cli: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    """Runs the `minicell` binary quietly."""
    r = subprocess.run([str(cli), *args], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"minicell {' '.join(args)} failed ({r.returncode}): {r.stderr}")
    return r


def strip_header(vtu: bytes) -> bytes:
    """A snapshot without its `<!-- written by minicell ... (git H) -->`
    line: the binary and the extension may be built from different commits."""
    lines = vtu.split(b"\n")
    return b"\n".join(l for l in lines if not l.startswith(b"<!-- written by minicell"))
