"""Ctrl-C during Simulation.run: KeyboardInterrupt, a consistent state, an
exact continuation."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import minicell
from conftest import small_scene

SCRIPT = r"""
import json, signal, sys
# A shell starts background jobs with SIGINT ignored, and Python then installs
# no handler for it, so a CI run launched in the background would never see the
# interrupt: restore Python's default (KeyboardInterrupt), as in a terminal.
signal.signal(signal.SIGINT, signal.default_int_handler)
import minicell
sim = minicell.Simulation.from_scene(sys.argv[1], out=sys.argv[2])
print("started", flush=True)
try:
    sim.run(progress=False)
    print(json.dumps({"interrupted": False, "sweep": sim.sweep}), flush=True)
except KeyboardInterrupt:
    print(json.dumps({"interrupted": True, "sweep": sim.sweep, "finished": sim.finished}), flush=True)
"""


def test_ctrl_c_stops_with_a_consistent_state(tmp_path: Path) -> None:
    scene = tmp_path / "long.toml"
    # far longer than the test waits: the interrupt always lands mid-run
    scene.write_text(small_scene(s1=1_000_000, s2=1_000_000))
    out = tmp_path / "run"
    p = subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(scene), str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "started"
    # interrupt once the run is under way (a few frames written), however
    # fast or slow the machine is
    deadline = time.monotonic() + 120
    while len((out / "observables.csv").read_text().splitlines()) < 4:
        assert time.monotonic() < deadline, "the run did not get going"
        time.sleep(0.01)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=120)
    assert p.returncode == 0, stderr
    r = json.loads(stdout.strip().splitlines()[-1])
    assert r["interrupted"] and not r["finished"], r
    k = r["sweep"]
    assert 0 < k < 2_000_000

    # the directory holds the state at sweep k; continuing it gives the
    # uninterrupted run exactly
    sim = minicell.Simulation.open(out)
    assert sim.sweep == k
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["sweeps_done"] == k
    ref = minicell.Simulation.from_scene(scene)
    ref.run(k, progress=False)
    assert np.array_equal(ref.positions, sim.positions)
    assert ref.rng_state == sim.rng_state
    ref.run(300, progress=False)
    sim.run(300, progress=False)
    assert np.array_equal(ref.positions, sim.positions)
    assert (out / "observables.csv").read_bytes() == (Path(ref.directory) / "observables.csv").read_bytes()


class _FailingBar:
    """A progress display that raises on its second update."""

    def __init__(self, total: int) -> None:
        self.calls = 0

    def update(self, done: int) -> None:
        self.calls += 1
        if self.calls == 2:
            raise RuntimeError("display broke")

    def close(self) -> None:
        pass


def test_an_error_in_the_progress_display_stops_the_run(monkeypatch) -> None:
    import minicell._progress

    monkeypatch.setattr(minicell._progress, "Bar", _FailingBar)
    sim = minicell.Simulation.from_scene(small_scene(s1=2000, s2=2000))
    try:
        sim.run()
    except RuntimeError as e:
        assert str(e) == "display broke"
    else:
        raise AssertionError("the display's error was swallowed")
    k = sim.sweep
    assert k < 4000 and not sim.finished
    # the loop has stopped: nothing moves on behind the caller's back
    time.sleep(0.5)
    assert minicell.Simulation.open(sim.directory).sweep == k
    monkeypatch.undo()
    assert sim.run(40, progress=False) == 40
