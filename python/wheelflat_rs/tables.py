"""Non-Hertzian contact tables: approach vs force and flat position (paper, section 5).

:func:`contact_table` solves Kalker's normal contact problem for every (flat position, force) pair
on a potential contact area of ``grid`` elements fitted to the contact area (the paper's 50 x 50),
in parallel over positions on the Rust core, warm-started along the force axis. The approach
``delta`` is measured from the first contact of the rigid bodies (``min h = 0``), so in the
dynamics it adds to the irregularity ``r(s)``.

:meth:`ContactTable.fit` fits ``F = K(s) delta^a(s)`` per position (eq. 10) by linear least squares
on ``log F = log K + a log delta``: the power law is linear there, and equal weights in log space
are equal relative errors in the force over the 10-250 kN range (ordinary least squares on ``F``
would fit the largest forces only). :meth:`ContactTable.force` is the inverse used by the dynamics,
from the fit or by interpolation of the tabulated values.

Tables are saved as ``.npz`` with a JSON metadata record (flat, material, grid, tolerance, package
version); loading never unpickles, and loading with a different flat or material is an error. A
loaded file is checked as a table: every array present with the shape the positions and forces
give, finite, with the signs and the ordering a solve produces (see :meth:`ContactTable.load`).
"""

from __future__ import annotations

import json
import math
import os
import stat
import zipfile
import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from ._files import atomic_open
from ._progress import Progress
from .contact import _material as _checked_material

__all__ = ["ContactTable", "FlatContact", "TableFit", "contact_table", "flat_contact"]

_FORMAT = "wheelflat_rs.contact_table/1"


def _e_star(E: float, nu: float, E_rail: float | None, nu_rail: float | None) -> float:
    E, nu, e2, n2 = _checked_material(E, nu, E_rail, nu_rail)
    return 1.0 / ((1.0 - nu**2) / E + (1.0 - n2**2) / e2)


def _vector(name: str, values: Any, increasing: bool) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64)
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"invalid {name}: got shape {a.shape}, expected a non-empty 1-D array")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"invalid {name}: got non-finite values, expected finite numbers")
    if increasing and a.size > 1 and not np.all(np.diff(a) > 0):
        raise ValueError(f"invalid {name}: got {a!r}, expected strictly increasing values")
    return np.ascontiguousarray(a)


@dataclass(frozen=True)
class FlatContact:
    """Contact of a flat at one position and force on a PCA fitted to the contact area.

    ``position`` (m), ``force`` (N), ``approach`` (m), ``contact_area`` (m^2),
    ``peak_pressure`` (Pa); ``pressure`` (Pa) and ``gap`` (m) have shape ``(nx, ny)``; element
    centres at ``x0 + (i - (nx-1)/2) dx``, ``y0 + (j - (ny-1)/2) dy`` (all m). ``iterations`` of
    the last solve; ``solves`` counts the normal solves spent fitting the PCA.
    """

    position: float
    force: float
    approach: float
    contact_area: float
    peak_pressure: float
    pressure: np.ndarray
    gap: np.ndarray
    dx: float
    dy: float
    x0: float
    y0: float
    iterations: int
    solves: int


@dataclass(frozen=True)
class TableFit:
    """Least-squares fit ``F = K delta^a`` per position (eq. 10), in log space.

    ``positions`` (m); ``K`` (N/m^a) and the exponent ``a`` (1), one per position; ``residual``
    holds the relative force residuals ``K delta^a / F - 1`` (n_positions, n_forces); ``rms``
    their root mean square per position.
    """

    positions: np.ndarray
    K: np.ndarray
    a: np.ndarray
    residual: np.ndarray
    rms: np.ndarray


class ContactTable:
    """Approach ``delta(s, F)`` of a flat (m), with the contact areas, peak pressures and the PCA
    of every solve, and the provenance of the table (``metadata``).

    ``positions`` (m) and ``forces`` (N) are 1-D; ``approach`` (m), ``contact_area`` (m^2),
    ``peak_pressure`` (Pa), ``pca_dx``, ``pca_dy`` (element size, m), ``pca_x0``, ``pca_y0``
    (PCA centre, m), ``iterations`` and ``solves`` have shape (positions, forces).
    """

    def __init__(self, positions, forces, arrays: dict[str, np.ndarray], metadata: dict):
        self.positions = np.asarray(positions, dtype=np.float64)
        self.forces = np.asarray(forces, dtype=np.float64)
        self.approach = arrays["approach"]
        self.contact_area = arrays["contact_area"]
        self.peak_pressure = arrays["peak_pressure"]
        self.pca_dx = arrays["pca_dx"]
        self.pca_dy = arrays["pca_dy"]
        self.pca_x0 = arrays["pca_x0"]
        self.pca_y0 = arrays["pca_y0"]
        self.iterations = arrays["iterations"]
        self.solves = arrays["solves"]
        self.metadata = metadata
        self._fit: TableFit | None = None

    @property
    def grid(self) -> tuple[int, int]:
        """Elements of the PCA (nx, ny)."""
        return tuple(self.metadata["grid"])

    @property
    def flat_params(self) -> dict[str, Any]:
        return dict(self.metadata["flat"])

    def __repr__(self) -> str:
        return (
            f"ContactTable({self.metadata['flat']['kind']} flat, {self.positions.size} positions "
            f"x {self.forces.size} forces, grid {self.grid})"
        )

    # -- fit and inverse ----------------------------------------------------------------------

    def fit(self) -> TableFit:
        """``F = K delta^a`` per position by least squares on ``log F = log K + a log delta``
        (needs at least two forces)."""
        if self._fit is not None:
            return self._fit
        if self.forces.size < 2:
            raise ValueError("invalid table: got 1 force, expected at least 2 to fit eq. 10")
        x = np.log(self.approach)  # (n_p, n_f)
        y = np.log(self.forces)[None, :]
        xm = x.mean(axis=1, keepdims=True)
        ym = y.mean(axis=1, keepdims=True)
        a = ((x - xm) * (y - ym)).sum(axis=1) / ((x - xm) ** 2).sum(axis=1)
        log_k = ym[:, 0] - a * xm[:, 0]
        K = np.exp(log_k)
        residual = K[:, None] * self.approach ** a[:, None] / self.forces[None, :] - 1.0
        rms = np.sqrt(np.mean(residual**2, axis=1))
        self._fit = TableFit(self.positions.copy(), K, a, residual, rms)
        return self._fit

    def force(
        self,
        approach: Any,
        position: Any,
        method: str = "fit",
        outside: str = "error",
    ) -> np.ndarray | float:
        """Contact force (N) at ``approach`` (m) and flat ``position`` (m), vectorised.

        ``method="fit"``: ``K(s) delta^a(s)`` with ``K`` and ``a`` interpolated linearly between
        the table's positions. ``method="interp"``: at each of the two neighbouring positions, the
        tabulated ``F(delta)`` interpolated linearly in ``log F`` vs ``log delta`` (extended by the
        end segments' power laws beyond the tabulated approaches; Hertz's exponent 1.5 for a
        table of one force), then linearly in ``s``.
        ``approach <= 0`` gives 0 (no contact: the contact never pulls). A position outside the
        table is an error unless ``outside="nearest"`` (the end column, e.g. Hertz far from the
        flat).

        Beyond the tabulated approaches the force is extrapolated by these power laws, which stay
        finite up to absurd approaches (about 1e200 m for Hertz's exponent); an approach whose
        force would exceed the floating-point range is a ``ValueError`` naming it. The result is
        always finite: never ``inf`` or NaN.
        """
        if method not in ("fit", "interp"):
            raise ValueError(f"invalid method: got {method!r}, expected 'fit' or 'interp'")
        if outside not in ("error", "nearest"):
            raise ValueError(f"invalid outside: got {outside!r}, expected 'error' or 'nearest'")
        d = np.asarray(approach, dtype=np.float64)
        s = np.asarray(position, dtype=np.float64)
        d, s = np.broadcast_arrays(d, s)
        shape = d.shape
        d = d.ravel()
        s = s.ravel()
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(s))):
            raise ValueError("invalid approach/position: got non-finite values")
        p = self.positions
        if outside == "error" and (np.any(s < p[0]) or np.any(s > p[-1])):
            bad = s[(s < p[0]) | (s > p[-1])][0]
            raise ValueError(
                f"invalid position: got {bad!r}, expected a position in the table's range "
                f"[{p[0]!r}, {p[-1]!r}] (or outside='nearest')"
            )
        s = np.clip(s, p[0], p[-1])
        if p.size == 1:
            i0 = np.zeros(s.shape, dtype=np.intp)
            w = np.zeros(s.shape)
        else:
            i0 = np.clip(np.searchsorted(p, s, side="right") - 1, 0, p.size - 2)
            w = (s - p[i0]) / (p[i0 + 1] - p[i0])
        i1 = np.minimum(i0 + 1, p.size - 1)
        out = np.zeros(d.shape)
        pos = d > 0
        # An overflow shows as inf (checked below); at a table position (w = 0 or 1) only that
        # column counts, so that an overflowing neighbour cannot turn 0 * inf into NaN.
        with np.errstate(over="ignore", invalid="ignore"):
            if method == "fit":
                ft = self.fit()
                K = (1 - w) * ft.K[i0] + w * ft.K[i1]
                a = (1 - w) * ft.a[i0] + w * ft.a[i1]
                out[pos] = K[pos] * d[pos] ** a[pos]
            else:
                f0 = self._interp_column(i0[pos], d[pos])
                f1 = self._interp_column(i1[pos], d[pos])
                wp = w[pos]
                out[pos] = np.where(wp == 0.0, f0, np.where(wp == 1.0, f1, (1 - wp) * f0 + wp * f1))
        if not np.all(np.isfinite(out)):
            k = int(np.flatnonzero(~np.isfinite(out))[0])
            raise ValueError(
                f"invalid approach: got {float(d[k])!r} m at position {float(s[k])!r} m, where "
                "the table's power law gives a force beyond the floating-point range"
            )
        out = out.reshape(shape)
        return float(out) if shape == () else out

    def _interp_column(self, rows: np.ndarray, d: np.ndarray) -> np.ndarray:
        ld = np.log(self.approach[rows])  # (n, n_f), increasing along the force axis
        lf = np.log(self.forces)
        x = np.log(d)
        nf = lf.size
        if nf == 1:
            return self.forces[0] * (d / self.approach[rows, 0]) ** 1.5
        # Segment of each point along its own row (rows are increasing).
        k = np.clip((ld < x[:, None]).sum(axis=1) - 1, 0, nf - 2)
        idx = np.arange(x.size)
        x0, x1 = ld[idx, k], ld[idx, k + 1]
        t = (x - x0) / (x1 - x0)
        return np.exp(lf[k] + t * (lf[k + 1] - lf[k]))

    # -- storage ------------------------------------------------------------------------------

    def save(self, path: str | os.PathLike) -> None:
        """Writes the table as ``.npz`` (arrays + a JSON metadata record; no pickles). As with
        ``np.savez``, ``.npz`` is appended to a path without it."""
        target = os.fspath(path)
        if not target.endswith(".npz"):
            target += ".npz"
        with atomic_open(target, "wb") as fh:
            np.savez(
                fh,
                positions=self.positions,
                forces=self.forces,
                **{k: getattr(self, k) for k in _ARRAYS},
                metadata=np.array(json.dumps(self.metadata, sort_keys=True)),
            )

    @classmethod
    def load(
        cls,
        path: str | os.PathLike,
        flat=None,
        E: float | None = None,
        nu: float | None = None,
        E_rail: float | None = None,
        nu_rail: float | None = None,
    ) -> ContactTable:
        """Reads a table written by :meth:`save`. With ``flat`` (and the material: ``E``,
        ``E_rail`` in Pa), the file must have been computed for that flat and material: anything
        else is a ``ValueError``.

        The file is checked as a table before it is used, and anything else is a ``ValueError``
        naming the file and what is wrong with it (a missing file or one that cannot be read is
        the ``OSError``): a regular, non-empty ``.npz`` archive, not truncated (``.npy`` and
        pickles are refused); a JSON object as metadata with this ``format``, a ``flat`` with its
        ``kind``, a ``material`` and a ``grid`` of two integers >= 4; ``positions`` (m) and
        ``forces`` (N) non-empty, 1-D, finite and strictly increasing, forces > 0; every
        per-entry array (:data:`_ARRAYS`) of shape (positions, forces), real and finite, with
        ``approach`` > 0 and strictly increasing along the force axis (a larger load presses
        further), ``contact_area``, ``peak_pressure``, ``pca_dx`` and ``pca_dy`` > 0, and
        ``iterations`` and ``solves`` whole numbers >= 0.
        """
        try:
            positions, forces, arrays, meta = _read_table(path)
        except _BadTable as e:
            raise ValueError(f"invalid table file {os.fspath(path)!r}: {e}") from None
        if flat is not None:
            _check_same(meta["flat"], flat.params(), "flat", path)
        if E is not None or nu is not None or E_rail is not None or nu_rail is not None:
            mat = _material(210e9 if E is None else E, 0.3 if nu is None else nu, E_rail, nu_rail)
            _check_same(meta["material"], mat, "material", path)
        return cls(positions, forces, arrays, meta)


# The per-entry arrays of a table file, besides its positions and forces: those the core's
# table solve returns.
_ARRAYS = tuple(_core.TABLE_COLUMNS)
# Per-entry arrays that are > 0 in every solved entry, and those that count.
_POSITIVE = ("approach", "contact_area", "peak_pressure", "pca_dx", "pca_dy")
_COUNTS = ("iterations", "solves")


class _BadTable(Exception):
    """What is wrong with a table file (becomes a ValueError naming the file)."""


def _read_table(path) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], dict]:
    """The checked contents of a table file (see :meth:`ContactTable.load`)."""
    mode = os.stat(path).st_mode  # a missing or unreadable file is the OSError
    if not stat.S_ISREG(mode):
        raise _BadTable("not a regular file")  # (and a FIFO would block the read)
    # Opened here, not by np.load: numpy leaks its own handle when the zip is unreadable.
    with open(path, "rb") as fh:
        magic = fh.read(6)
        fh.seek(0)
        return _read_open_table(fh, magic)


def _read_open_table(fh, magic: bytes) -> tuple[np.ndarray, np.ndarray, dict, dict]:
    """:func:`_read_table` on the open file ``fh``, whose first bytes are ``magic``."""
    if not magic:
        raise _BadTable("the file is empty")
    if magic == b"\x93NUMPY":
        raise _BadTable(
            "it is a single .npy array, expected a .npz table (written by ContactTable.save "
            "or 'wheelflat table')"
        )
    if not magic.startswith(b"PK"):
        raise _BadTable("not a .npz archive (expected a table written by ContactTable.save)")
    names = ("metadata", "positions", "forces", *_ARRAYS)
    try:
        with np.load(fh, allow_pickle=False) as z:
            missing = [k for k in names if k not in z.files]
            if missing:
                raise _BadTable(f"it has no {', '.join(missing)} array(s)")
            raw = {k: z[k] for k in names}
    except (zipfile.BadZipFile, EOFError, zlib.error) as e:
        raise _BadTable(f"the archive is damaged or truncated ({e})") from None
    except ValueError as e:  # numpy's: a pickle, a bad array header, an array cut short
        raise _BadTable(" ".join(str(e).split())) from None
    meta = _check_metadata(raw.pop("metadata"))
    positions = _checked_vector("positions", raw.pop("positions"))
    forces = _checked_vector("forces", raw.pop("forces"))
    if np.any(forces <= 0):
        raise _BadTable(f"forces: got {float(forces[forces <= 0][0])!r}, expected forces > 0")
    shape = (positions.size, forces.size)
    arrays = {}
    for k in _ARRAYS:
        a = raw[k]
        if a.dtype.kind not in "fiu":
            raise _BadTable(f"{k}: got dtype {a.dtype}, expected real numbers")
        if a.shape != shape:
            raise _BadTable(
                f"{k}: got shape {a.shape}, expected {shape} (positions x forces)"
                + (", it is transposed" if a.shape == shape[::-1] else "")
            )
        a = np.ascontiguousarray(a, dtype=np.float64)
        if not np.all(np.isfinite(a)):
            raise _BadTable(f"{k}: got non-finite values, expected finite numbers")
        if k in _POSITIVE and np.any(a <= 0):
            raise _BadTable(f"{k}: got {float(a[a <= 0][0])!r}, expected values > 0")
        if k in _COUNTS and np.any((a < 0) | (a != np.round(a))):
            raise _BadTable(
                f"{k}: got {float(a[(a < 0) | (a != np.round(a))][0])!r}, "
                "expected whole numbers >= 0"
            )
        arrays[k] = a
    if forces.size > 1 and not np.all(np.diff(arrays["approach"], axis=1) > 0):
        i = int(np.flatnonzero(~np.all(np.diff(arrays["approach"], axis=1) > 0, axis=1))[0])
        raise _BadTable(
            f"approach: not strictly increasing with the force at position "
            f"{float(positions[i])!r} m (a larger load always presses further)"
        )
    return positions, forces, arrays, meta


def _checked_vector(name: str, a: np.ndarray) -> np.ndarray:
    if a.dtype.kind not in "fiu":
        raise _BadTable(f"{name}: got dtype {a.dtype}, expected real numbers")
    try:
        return _vector(name, a, True)
    except ValueError as e:
        raise _BadTable(str(e).removeprefix("invalid ")) from None


def _check_metadata(m: np.ndarray) -> dict:
    if m.shape != () or m.dtype.kind != "U":
        raise _BadTable(
            f"metadata: got a {m.dtype} array of shape {m.shape}, expected one JSON text"
        )
    try:
        meta = json.loads(str(m[()]))
    except ValueError as e:
        raise _BadTable(f"metadata: not JSON ({e})") from None
    if not isinstance(meta, dict):
        raise _BadTable(f"metadata: got a JSON {type(meta).__name__}, expected an object")
    if meta.get("format") != _FORMAT:
        raise _BadTable(f"format {meta.get('format')!r}, expected {_FORMAT!r}")
    flat = meta.get("flat")
    if not (isinstance(flat, dict) and isinstance(flat.get("kind"), str)):
        raise _BadTable(f"metadata: flat: got {flat!r}, expected the flat's parameters and kind")
    mat = meta.get("material")
    if not (isinstance(mat, dict) and set(mat) >= {"E", "nu", "E_rail", "nu_rail", "e_star"}):
        raise _BadTable(f"metadata: material: got {mat!r}, expected E, nu, E_rail, nu_rail, e_star")
    grid = meta.get("grid")
    if not (
        isinstance(grid, list)
        and len(grid) == 2
        and all(isinstance(g, int) and not isinstance(g, bool) and g >= 4 for g in grid)
    ):
        raise _BadTable(f"metadata: grid: got {grid!r}, expected [nx, ny], integers >= 4")
    return meta


def _material(E, nu, E_rail, nu_rail) -> dict[str, float]:
    return {
        "E": float(E),
        "nu": float(nu),
        "E_rail": float(E if E_rail is None else E_rail),
        "nu_rail": float(nu if nu_rail is None else nu_rail),
        "e_star": _e_star(E, nu, E_rail, nu_rail),
    }


def _check_same(stored: dict, asked: dict, what: str, path) -> None:
    def same(a, b):
        if isinstance(a, float) or isinstance(b, float):
            try:
                return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=0.0)
            except (TypeError, ValueError):
                return False
        if isinstance(a, list) and isinstance(b, list):
            return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
        return a == b

    keys = set(stored) | set(asked)
    diff = [k for k in sorted(keys) if not same(stored.get(k), asked.get(k))]
    if diff:
        k = diff[0]
        raise ValueError(
            f"invalid table file {os.fspath(path)!r}: it was computed for a different {what} "
            f"({k} = {stored.get(k)!r} in the file, {asked.get(k)!r} asked for)"
        )


def _core_flat(flat):
    core = getattr(flat, "_core", None)
    if not isinstance(core, _core.FlatGeometry):
        raise ValueError(f"invalid flat: got {flat!r}, expected a wheelflat_rs flat object")
    return core


def _grid(grid) -> tuple[int, int]:
    if len(grid) != 2:
        raise ValueError(f"invalid grid: got {grid!r}, expected (nx, ny)")
    nx, ny = (int(g) for g in grid)
    if nx < 4 or ny < 4 or nx != grid[0] or ny != grid[1]:
        raise ValueError(f"invalid grid: got {grid!r}, expected two integers >= 4")
    return nx, ny


def flat_contact(
    flat,
    position: float,
    force: float | None = None,
    grid: tuple[int, int] = (50, 50),
    *,
    approach: float | None = None,
    E: float = 210e9,
    nu: float = 0.3,
    E_rail: float | None = None,
    nu_rail: float | None = None,
    tol: float = 1e-7,
    method: str = "auto",
    max_iter: int = 2000,
    margin: float = 0.04,
) -> FlatContact:
    """Kalker's normal contact of ``flat`` at ``position`` (m) under ``force`` (N), or at the
    rigid ``approach`` (m), on a ``grid`` PCA fitted to the contact area (see
    :func:`contact_table`; ``E`` and ``E_rail`` in Pa)."""
    core = _core_flat(flat)
    nx, ny = _grid(grid)
    mat = _material(E, nu, E_rail, nu_rail)
    if (force is None) == (approach is None):
        raise ValueError(
            f"invalid force, approach: got {force!r}, {approach!r}, expected exactly one"
        )
    d = _core.flat_contact(
        core,
        float(position),
        None if force is None else float(force),
        None if approach is None else float(approach),
        nx,
        ny,
        mat["e_star"],
        tol,
        method,
        max_iter,
        margin,
    )
    return FlatContact(position=float(position), **d)


def contact_table(
    flat,
    positions: Any,
    forces: Any,
    grid: tuple[int, int] = (50, 50),
    *,
    E: float = 210e9,
    nu: float = 0.3,
    E_rail: float | None = None,
    nu_rail: float | None = None,
    tol: float = 1e-7,
    method: str = "auto",
    max_iter: int = 2000,
    margin: float = 0.04,
    progress: bool | None = None,
    chunk_size: int | None = None,
) -> ContactTable:
    """The contact table of ``flat``: approach for every (position, force) pair (m).

    ``positions`` (m, flat centre relative to the nominal contact point) and ``forces`` (N) must
    be strictly increasing. Each problem is solved on a ``grid = (nx, ny)`` PCA fitted to its
    contact area (bounding box of the contact grown by ``margin`` plus one element; a PCA that
    clips the contact is rejected and enlarged, never used), warm-started from the previous
    force at the same position; positions run in parallel. ``tol`` is the relative tolerance of
    each normal solve. ``E`` (Pa) and ``nu`` are the wheel's (and the rail's unless ``E_rail``
    (Pa) and ``nu_rail`` are given); ``margin`` is a fraction of the contact's size.
    ``progress`` shows a terminal bar (default: when stderr is a terminal); the work goes to
    the core in chunks of ``chunk_size`` positions.
    """
    core = _core_flat(flat)
    positions = _vector("positions", positions, True)
    forces = _vector("forces", forces, True)
    if np.any(forces <= 0):
        raise ValueError(f"invalid forces: got {forces!r}, expected forces > 0")
    nx, ny = _grid(grid)
    mat = _material(E, nu, E_rail, nu_rail)
    # The chunks' columns and their concatenation, before any problem is solved.
    _core.check_memory(
        "positions x forces",
        f"{positions.size} x {forces.size} contacts",
        2.0 * 8 * len(_core.TABLE_COLUMNS) * positions.size * forces.size,
        "compute the table in parts over the positions",
    )
    if chunk_size is None:
        chunk_size = max(1, min(16, positions.size // 20 or 1)) * 2
    chunk_size = int(chunk_size)
    if chunk_size < 1:
        raise ValueError(f"invalid chunk_size: got {chunk_size!r}, expected an integer >= 1")
    parts: list[dict[str, np.ndarray]] = []
    with Progress(positions.size * forces.size, "contact table", enabled=progress) as bar:
        for k in range(0, positions.size, chunk_size):
            chunk = np.ascontiguousarray(positions[k : k + chunk_size])
            parts.append(
                _core.flat_contact_table(
                    core, chunk, forces, nx, ny, mat["e_star"], tol, method, max_iter, margin
                )
            )
            bar.update(chunk.size * forces.size)
    arrays = {key: np.concatenate([p[key] for p in parts], axis=0) for key in parts[0]}
    metadata = {
        "format": _FORMAT,
        "flat": flat.params(),
        "material": mat,
        "grid": [nx, ny],
        "tol": float(tol),
        "method": method,
        "margin": float(margin),
        "package_version": _core.__version__,
    }
    return ContactTable(positions, forces, arrays, metadata)
