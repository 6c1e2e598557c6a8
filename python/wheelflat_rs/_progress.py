"""Progress bars for long computations, drawn by tqdm (``tqdm.auto``: a widget in a notebook).

Shown on stderr only when it is a terminal or a notebook (or when forced), so logs and pipes stay
clean. Use as a context manager and call ``update(n)`` as work completes.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

from tqdm.auto import tqdm as _tqdm

# tqdm.auto draws the notebook widget inside Jupyter, whose stderr is no terminal
_IN_NOTEBOOK = any(c.__module__ == "tqdm.notebook" for c in _tqdm.__mro__)


class Progress:
    """Progress over ``total`` units of work, labelled ``desc``.

    ``enabled=None`` shows the bar only when the stream is a terminal (or in a notebook).
    """

    def __init__(
        self,
        total: int,
        desc: str = "",
        enabled: bool | None = None,
        stream: TextIO | None = None,
        min_interval: float = 0.1,
    ) -> None:
        self.total = max(int(total), 0)
        self.desc = desc
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty()) or _IN_NOTEBOOK
        self.enabled = enabled
        self.min_interval = min_interval
        self.done = 0
        self._bar: _tqdm | None = None
        self._start = time.perf_counter()

    def __enter__(self) -> Progress:
        self._start = time.perf_counter()
        self._bar = _tqdm(
            total=self.total,
            desc=self.desc,
            file=self.stream,
            disable=not self.enabled,
            mininterval=self.min_interval,
            ascii=" #",
            dynamic_ncols=True,
            # "desc [#####     ] 3/10 00:04<00:06": the layout of the earlier bar
            bar_format="{desc} [{bar}] {n_fmt}/{total_fmt} {elapsed}<{remaining}",
        )
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._bar is not None:
            self._bar.close()

    def update(self, n: int = 1) -> None:
        """Record ``n`` more units of work as done."""
        n = min(n, self.total - self.done)
        self.done += n
        if self._bar is not None:
            self._bar.update(n)

    @property
    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self._start
