"""Values of a vectorized function of time on a fixed time grid, computed a window at a time.

The motion generator reads the body reference and the gait at its own 500 Hz ticks and at
the K + 1 points of every MPC horizon, which lie on the same grid when the MPC's dt and
period are multiples of the tick. One vectorized evaluation per window of grid points
(the same operations at the same times, so the same numbers) replaces a call per read;
what lies off the grid is the caller's to evaluate directly.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: A time within this of a grid point reads that grid point [s].
GRID_TOLERANCE = 1e-9


class GridWindow:
    """``fn`` on the grid ``j * period``, held for ``window`` consecutive grid points.

    Args:
        fn: ``fn(times) -> (n, c)`` for (n,) times, row-wise (row i depends on times[i]).
        period: grid spacing [s], > 0.
        window: grid points evaluated at once (at least what one read spans).
    """

    def __init__(self, fn: Callable[[np.ndarray], np.ndarray], period: float,
                 window: int = 500) -> None:
        if not period > 0.0:
            raise ValueError(f"period must be > 0, got {period}")
        self._fn = fn
        self._period = float(period)
        self._size = int(window)
        self._start = 0
        self._rows: np.ndarray | None = None
        self.windows_evaluated = 0

    def index(self, t: float) -> int | None:
        """Grid index of t, or None if t is off the grid (or before 0)."""
        j = round(t / self._period)
        return j if j >= 0 and abs(j * self._period - t) <= GRID_TOLERANCE else None

    def _window(self, first: int, last: int) -> np.ndarray:
        """The held rows, re-evaluated from ``first`` unless they cover ``first .. last``."""
        rows = self._rows
        if rows is None or first < self._start or last >= self._start + len(rows):
            n = max(self._size, last - first + 1)
            rows = np.asarray(self._fn(self._period * (first + np.arange(n))))
            rows.setflags(write=False)
            self._start, self._rows = first, rows
            self.windows_evaluated += 1
        return rows

    def row(self, t: float) -> np.ndarray | None:
        """The read-only row at t, or None if t is off the grid."""
        j = self.index(t)
        if j is None:
            return None
        return self._window(j, j)[j - self._start]

    def rows(self, times: np.ndarray) -> np.ndarray | None:
        """Read-only rows at (n,) increasing, evenly spaced times on the grid (a strided
        view), or None if they are not."""
        n = len(times)
        if n == 0:
            return None
        first, last = self.index(float(times[0])), self.index(float(times[-1]))
        if first is None or last is None:
            return None
        if n == 1:
            return self._window(first, first)[first - self._start:][:1]
        step, rest = divmod(last - first, n - 1)
        if rest or step <= 0:
            return None
        j = first + step * np.arange(n)
        if np.abs(j * self._period - np.asarray(times, dtype=float)).max() > GRID_TOLERANCE:
            return None
        rows = self._window(first, last)
        i = first - self._start
        return rows[i:i + step * (n - 1) + 1:step]
