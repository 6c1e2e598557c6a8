"""The progress bar: drawn by tqdm when asked or on a terminal, silent in logs and pipes."""

from __future__ import annotations

import io

from wheelflat_rs._progress import Progress


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_silent_on_a_stream_that_is_not_a_terminal():
    buf = io.StringIO()
    with Progress(5, desc="quiet", stream=buf) as bar:
        bar.update(5)
    assert buf.getvalue() == "" and bar.done == 5


def test_drawn_on_a_terminal_and_when_forced():
    for buf, enabled in ((_Tty(), None), (io.StringIO(), True)):
        with Progress(3, desc="work", stream=buf, enabled=enabled) as bar:
            bar.update(2)
            bar.update(5)  # more than the total: counted up to the total
        last = buf.getvalue().strip().split("\r")[-1]
        assert last.startswith("work [") and " 3/3 " in last, last
        assert bar.done == 3 and bar.elapsed >= 0


def test_never_drawn_when_disabled():
    buf = _Tty()
    with Progress(3, desc="off", stream=buf, enabled=False) as bar:
        bar.update(3)
    assert buf.getvalue() == ""
