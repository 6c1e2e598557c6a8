"""Output files that appear complete or not at all.

Writers go through :func:`atomic_open`: the data goes to a temporary file beside the target, which
replaces the target only once it is fully written; on an error the temporary file is removed, so a
failed or interrupted write never leaves a partial file under the target's name.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from typing import IO, Any


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", **kwargs: Any) -> Iterator[IO]:
    """Opens a temporary file for writing (``mode`` "w" or "wb") that becomes ``path`` on a
    clean exit of the ``with`` block."""
    if mode not in ("w", "wb"):
        raise ValueError(f"invalid mode: got {mode!r}, expected 'w' or 'wb'")
    target = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(target))
    # A unique name opened exclusively: unlike mkstemp's private 0600 file, it gets the
    # permissions the target would get (the process umask).
    tmp = os.path.join(folder, f".partial-{os.getpid()}-{secrets.token_hex(6)}")
    try:
        with open(tmp, mode.replace("w", "x"), **kwargs) as fh:
            yield fh
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
