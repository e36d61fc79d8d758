"""The worked example of docs/PYTHON.md runs as printed."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT

DOC = ROOT / "docs" / "PYTHON.md"


def _example() -> tuple[str, str]:
    text = DOC.read_text()
    section = text.split("## Worked example", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    printed = re.search(r"It prints.*?```text\n(.*?)```", section, re.S)
    assert code and printed, "docs/PYTHON.md: worked example or its output not found"
    return code.group(1), printed.group(1)


def test_example_runs_as_printed(tmp_path: Path) -> None:
    pytest.importorskip("pandas")
    pytest.importorskip("matplotlib")
    code, printed = _example()
    polar = tmp_path / "data" / "phenotypes" / "polar"
    polar.mkdir(parents=True)
    for name in ("seed-0.json", "seed-0.vtu"):
        shutil.copy(ROOT / "data" / "phenotypes" / "polar" / name, polar / name)
    (tmp_path / "example.py").write_text(code)
    r = subprocess.run(
        [sys.executable, "example.py"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout == printed
    png = tmp_path / "out" / "python-polar" / "phi-and-com.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
    # the run directory is an ordinary run: 41 frames, finished
    assert (tmp_path / "out" / "python-polar" / "observables.csv").read_text().count("\n") == 42
