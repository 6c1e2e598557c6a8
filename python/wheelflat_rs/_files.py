"""Output files that appear complete or not at all.

Writers go through :func:`atomic_open`: the data goes to a temporary file beside the target, which
replaces the target only once it is fully written; on an error the temporary file is removed, so a
failed or interrupted write never leaves a partial file under the target's name.

The target is the file a path names after following symbolic links: a link is written through
(the file it points to is replaced, in its own directory, and the link stays a link). Only regular
files are ever replaced: an existing directory, FIFO, socket or device under the target's name is
refused with an ``OSError`` naming the path and what it is. None of them can be replaced
atomically, and replacing a FIFO or a device (``/dev/null``, ``/dev/full``) with a regular file
would break everything else that uses it; streaming into them instead would give up the
all-or-nothing promise, so it is not offered.

Stale temporaries. A process killed while writing leaves its temporary file (``.partial-*``) or
directory (``reproduce``'s ``.<out>.partial-*``) behind. Each live writer holds an exclusive
``flock`` on its temporary for as long as it uses it; the kernel drops the lock when the process
ends, however it ends (``SIGKILL`` included), and a recycled process id does not inherit it.
:func:`remove_stale` removes a temporary only when that lock is free *and* the entry is older than
:data:`STALE_AGE` (the age covers writers that do not lock: an older version of this package, or a
file system without ``flock``, where nothing is ever removed).
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import shutil
import stat
import time
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no flock, so nothing is ever found stale
    fcntl = None  # type: ignore[assignment]

#: Names of :func:`atomic_open`'s temporary files (pid, random part).
TEMP_PATTERN = r"\.partial-\d+-[0-9a-f]{12}"

#: Minimum age (s, by modification time) of a temporary that :func:`remove_stale` may remove.
STALE_AGE = 600.0

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _check_target(target: str, given: str) -> None:
    """Refuses an existing ``target`` that is not a regular file (``given``: the path asked for)."""
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        return  # a new file
    if stat.S_ISREG(mode):
        return
    what = next((name for test, name in _KINDS if test(mode)), "not a regular file")
    via = f" (the target of {given!r})" if os.path.abspath(given) != target else ""
    msg = f"cannot write {target!r}{via}: it is {what}, and only regular files are replaced"
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(msg)
    raise OSError(msg)


def check_target(path: str | os.PathLike[str]) -> None:
    """Raises the ``OSError`` :func:`atomic_open` would for ``path`` (an existing target, after
    links, that is not a regular file), so that a command can refuse before it computes."""
    given = os.fspath(path)
    _check_target(os.path.realpath(given), given)


def try_lock(fd: int) -> bool:
    """Takes an exclusive ``flock`` on ``fd`` without waiting; False if it is held elsewhere or
    the file system has no locks."""
    if fcntl is None:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", **kwargs: Any) -> Iterator[IO]:
    """Opens a temporary file for writing (``mode`` "w" or "wb") that becomes ``path`` on a
    clean exit of the ``with`` block.

    A symbolic link is written through: the file it resolves to is replaced and the link kept.
    An existing target that is not a regular file (directory, FIFO, socket, device) is refused
    with an ``OSError`` (``IsADirectoryError`` for a directory) before anything is written, and
    checked again just before the rename; a device is never replaced.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"invalid mode: got {mode!r}, expected 'w' or 'wb'")
    given = os.fspath(path)
    target = os.path.realpath(given)
    _check_target(target, given)
    folder = os.path.dirname(target)
    # A unique name opened exclusively: unlike mkstemp's private 0600 file, it gets the
    # permissions the target would get (the process umask).
    tmp = os.path.join(folder, f".partial-{os.getpid()}-{secrets.token_hex(6)}")
    try:
        with open(tmp, mode.replace("w", "x"), **kwargs) as fh:
            try_lock(fh.fileno())  # marks the temporary as in use (see remove_stale)
            yield fh
        _check_target(target, given)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def lock_dir(path: str | os.PathLike[str]) -> int | None:
    """Opens the directory ``path`` and takes an exclusive ``flock`` on it, marking it as in use
    for :func:`remove_stale`; returns the descriptor to close when done (None if the file system
    has no locks)."""
    fd = os.open(path, os.O_RDONLY)
    if try_lock(fd):
        return fd
    os.close(fd)
    return None


def remove_stale(
    folder: str | os.PathLike[str], pattern: str = TEMP_PATTERN, min_age: float = STALE_AGE
) -> list[Path]:
    """Removes the temporaries in ``folder`` whose whole name matches the regular expression
    ``pattern`` (default: :func:`atomic_open`'s), that no live process holds (their ``flock`` is
    free) and that are older than ``min_age`` seconds; returns what was removed.

    Only regular files and directories are considered (never a link, FIFO or device); a folder
    that does not exist has nothing stale.
    """
    removed: list[Path] = []
    now = time.time()
    name_ok = re.compile(pattern).fullmatch
    try:
        entries = list(os.scandir(folder))
    except (FileNotFoundError, NotADirectoryError):
        return removed
    for entry in entries:
        if not name_ok(entry.name):
            continue
        try:
            st = entry.stat(follow_symlinks=False)
        except FileNotFoundError:
            continue
        is_dir = stat.S_ISDIR(st.st_mode)
        if not (is_dir or stat.S_ISREG(st.st_mode)) or now - st.st_mtime < min_age:
            continue
        try:
            fd = os.open(entry.path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
        except OSError:
            continue
        try:
            same = os.fstat(fd).st_ino == st.st_ino  # not replaced since the scan
            if not (same and try_lock(fd)):
                continue  # a live writer holds it (or there are no locks here)
            if is_dir:
                shutil.rmtree(entry.path, ignore_errors=True)
            else:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(entry.path)
            removed.append(Path(entry.path))
        finally:
            os.close(fd)
    return removed
