"""The contact tables of :func:`wheelflat_rs.reproduce.reproduce`, cached by content hash.

Private to :mod:`wheelflat_rs.reproduce` (which re-exports ``get_table`` and ``table_key``): a
table is named by a hash of everything it depends on, read from the first cache directory with
a valid copy and otherwise computed, and stored atomically where it is missing or damaged.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._files import remove_stale


def table_key(flat, positions, forces, grid, material: dict[str, float], tol: float) -> str:
    """Content hash of everything a contact table depends on (16 hex digits)."""
    doc = {
        "flat": flat.params(),
        "positions": [repr(float(p)) for p in positions],
        "forces": [repr(float(f)) for f in forces],
        "grid": list(grid),
        "material": {k: repr(float(v)) for k, v in sorted(material.items())},
        "tol": repr(float(tol)),
        "version": _core.__version__,
    }
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def get_table(
    flat,
    positions,
    forces,
    grid,
    *,
    cache_dirs: Sequence[Path],
    store_dir: Path | None,
    progress: bool | None = None,
    tol: float = 1e-8,
    fill_dirs: Sequence[Path] = (),
    log: Callable[[str], None] | None = None,
    on_reuse: Callable[[Path], None] | None = None,
) -> tuple[Any, str, bool]:
    """The contact table of ``flat``: loaded from the first cache directory that has a valid
    copy (by content hash), else computed. Stored in ``store_dir`` and in every ``fill_dirs``
    directory (a shared cache) that does not hold a valid copy yet, atomically, replacing a
    damaged one. Returns (table, file name, reused).

    A file under the table's name that cannot be used (truncated, empty, invalid, or computed for
    something else) is never used: it is reported through ``log`` (a ``UserWarning`` without
    one) and the table recomputed. ``on_reuse(path)`` is told the file a reused table was read
    from."""
    from .tables import contact_table

    mat = _mat()
    key = table_key(flat, positions, forces, grid, mat, tol)
    name = f"{flat.kind}-{key}.npz"
    say = log if log is not None else (lambda msg: warnings.warn(msg, stacklevel=3))
    checked: dict[Path, bool] = {}  # cache file -> holds this table
    table = None
    for d in cache_dirs:
        p = Path(d) / name
        if not os.path.lexists(p):
            continue
        t, problem = _cached_table(p, flat, mat, positions, forces)
        checked[p] = t is not None
        if t is not None:
            table = t
            if on_reuse is not None:
                on_reuse(p)
            break
        say(f"cached contact table {str(p)!r} is unusable ({problem}); recomputing it")
    reused = table is not None
    if table is None:
        table = contact_table(flat, positions, forces, grid=tuple(grid), tol=tol, progress=progress)
    for d in [*([store_dir] if store_dir is not None else []), *fill_dirs]:
        d = Path(d)
        target = d / name
        remove_stale(d)  # temporaries of killed writers (see _files)
        good = checked.get(target)
        if good is None and os.path.lexists(target):
            good = _cached_table(target, flat, mat, positions, forces)[0] is not None
        if not good:
            d.mkdir(parents=True, exist_ok=True)
            table.save(target)  # written whole or not at all, replacing a damaged file
    return table, name, reused


def _cached_table(path: Path, flat, mat, positions, forces) -> tuple[Any, str]:
    """The table in ``path`` if it is a valid table of exactly this flat, material, positions
    and forces, else (None, what is wrong)."""
    from .tables import ContactTable

    try:
        t = ContactTable.load(path, flat=flat, E=mat["E"], nu=mat["nu"])
    except (ValueError, OSError) as e:
        # the path is in the message that reports the problem
        return None, _one_line(e).removeprefix(f"invalid table file {str(path)!r}: ")
    if not (
        np.array_equal(t.positions, np.asarray(positions))
        and np.array_equal(t.forces, np.asarray(forces))
    ):
        return None, "it holds other positions or forces"
    return t, ""


def _one_line(e: BaseException) -> str:
    return " ".join((str(e) or e.__class__.__name__).split())


def _mat() -> dict[str, float]:
    """The built-in material (steel on steel), as the tables record it."""
    from .tables import _material

    return _material(210e9, 0.3, None, None)
