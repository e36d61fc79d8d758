"""Progress display for :meth:`minicell.Simulation.run`.

Uses ``tqdm.auto`` when tqdm is installed (a widget in Jupyter, a bar in a
terminal); otherwise a one-line text bar on ``sys.stderr`` that redraws in
place with a carriage return, which terminals and Jupyter both honour.
"""

from __future__ import annotations

import sys
import time


class Bar:
    """A progress bar over ``total`` sweeps; ``update(done)`` takes the
    number of sweeps done so far, ``close()`` ends the line."""

    def __init__(self, total: int) -> None:
        self.total = int(total)
        self.done = 0
        self._t0 = time.monotonic()
        self._last = 0.0
        try:
            from tqdm.auto import tqdm  # type: ignore[import-not-found]
        except ImportError:
            self._tqdm = None
        else:
            self._tqdm = tqdm(total=self.total, unit="sweep", smoothing=0.1)

    def update(self, done: int) -> None:
        done = min(int(done), self.total)
        if self._tqdm is not None:
            self._tqdm.update(done - self.done)
            self.done = done
            return
        self.done = done
        now = time.monotonic()
        if now - self._last >= 0.25:
            self._last = now
            self._draw()

    def _draw(self, end: str = "") -> None:
        width = 30
        frac = self.done / self.total if self.total else 1.0
        filled = int(frac * width)
        elapsed = time.monotonic() - self._t0
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        line = (
            f"\r[{'=' * filled}{'>' if filled < width else ''}{' ' * max(width - filled - 1, 0)}] "
            f"{self.done}/{self.total} sweeps  {rate:,.0f}/s  ETA {eta:,.0f} s"
        )
        sys.stderr.write(line + end)
        sys.stderr.flush()

    def close(self) -> None:
        if self._tqdm is not None:
            self._tqdm.close()
            return
        self._draw(end="\n")
