"""Measured wheels given as profile slices: reading and writing them as a sampled wheel surface.

A scan (laser, profilometer) gives the tread's transverse profile at a series of wheel angles.
Each slice is a two-column text file ``y z`` in mm: ``y`` the lateral coordinate (+ towards the
field side, e.g. from the taping line), ``z`` the radial offset of the measured surface from the
nominal profile, **positive outwards** (a larger radius: material added; the sign of the S1002
standard's ``F``, and of CONTACT's wheel files). A defect removes material, so its offsets are
negative, and the removal is ``removal = -z`` (m, >= 0). Offsets that add material beyond
``tolerance`` (default 10 um, the noise floor of a good scan) are refused; smaller ones are taken
as zero removal. ``z_positive="inward"`` reads files whose ``z`` is the removal itself. If the
files hold the whole measured profile instead of offsets, pass the nominal profile
(``nominal=profiles.s1002()``, in the :mod:`wheelflat_rs.profiles` convention ``z = -F``): the
offset is then ``z_file + nominal(y)`` (outward files, the measured ``F``), or ``z_file -
nominal(y)`` for inward ones (the measured profile in the profiles convention).

Two index layouts list the slices, their file names relative to the index's directory:

- CONTACT's ``.slcw`` slices file (E. Vollebregt, CONTACT user guide, "slices" wheel profiles):
  ``%`` starts a comment; four header lines ``TH_OFFSET TH_SCALE``, ``NSLC``, ``NFEAT NKINK
  NACCEL`` and ``TH_METHOD`` (1 interpolate, 2 approximate; read, not used: the surface has its
  own interpolation), then ``NSLC`` lines ``TH_SLC 'file'``, the slice angle being ``theta =
  TH_SCALE (TH_SLC + TH_OFFSET)`` in rad. Feature information (``NFEAT > 1``) is not supported.
- a CSV file with a header naming the columns ``theta_deg`` or ``theta_rad`` and ``file``, one
  row per slice (``#`` starts a comment); a directory stands for its ``slices.csv`` (or its only
  ``.slcw``, or else its only ``.csv`` file).

Angles must be strictly increasing and span at most one revolution; every slice must cover the
same lateral range (to 1 um; slices sampled at other ``y`` inside it are interpolated linearly
onto the first slice's ``y``). The surface's arc coordinate is ``xi = R (theta - theta_centre)``,
``R`` the wheel radius, with the defect centre ``theta_centre`` by default the angle of the slice
holding the largest removal, and its lateral coordinate is ``eta = y - y_contact``, from the
wheel's line of contact on the rail crown (``y_contact``, default 0: the files' ``y = 0``, e.g.
the taping line).

:func:`read_slices` returns a :class:`wheelflat_rs.geometry.SampledSurface`;
:func:`slices_to_surface_arrays` is the array-level step it is built on. :func:`write_slices`
writes a surface (or arrays, :func:`write_slice_arrays`) in either layout, every file atomically
(the index last, so that an index never lists a slice that is not there).
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from ._files import atomic_open
from .profiles import Profile, _finite, read_two_columns

__all__ = [
    "read_slices",
    "read_slice_arrays",
    "slices_to_surface_arrays",
    "surface_to_slice_arrays",
    "write_slices",
    "write_slice_arrays",
    "DEFAULT_TOLERANCE",
]

DEFAULT_TOLERANCE = 1e-5
"""Largest added material (m) taken as zero removal rather than refused."""

_Y_TOL = 1e-6  # m: slices of the same lateral extent agree to 1 um at their ends


def _sign(z_positive: str) -> float:
    """Removal per unit file offset: -1 for outward offsets, +1 for inward ones."""
    if z_positive == "outward":
        return -1.0
    if z_positive == "inward":
        return 1.0
    raise ValueError(f"invalid z_positive: got {z_positive!r}, expected 'outward' or 'inward'")


# -- arrays ----------------------------------------------------------------------------------------


def slices_to_surface_arrays(
    theta: Any,
    y: Any,
    offsets: Any,
    wheel_radius: float = 0.5,
    *,
    theta_centre: float | None = None,
    y_contact: float = 0.0,
    z_positive: str = "outward",
    tolerance: float = DEFAULT_TOLERANCE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(xi, eta, removal)`` of a sampled wheel surface from slices: angles ``theta`` (n,) in
    rad, strictly increasing, over at most one revolution; lateral ``y`` (m,) in m, strictly
    increasing; radial ``offsets`` (n, m) in m (positive outwards, or inwards with
    ``z_positive="inward"``). ``xi = R (theta - theta_centre)`` with ``R = wheel_radius`` (m)
    and ``theta_centre`` (rad) by default the angle of the slice with the largest removal;
    ``eta = y - y_contact``, ``y_contact`` (m) the files' ``y`` of the wheel's line of contact
    on the rail crown; ``removal = -offsets`` (outward) clipped at 0 where it is above
    ``-tolerance`` (m); more added material is a ``ValueError``."""
    th = np.asarray(theta, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    off = np.asarray(offsets, dtype=np.float64)
    r = _finite("wheel_radius", wheel_radius)
    if r <= 0.0:
        raise ValueError(f"invalid wheel_radius: got {wheel_radius!r}, expected a number > 0")
    tol = _finite("tolerance", tolerance)
    if tol < 0.0:
        raise ValueError(f"invalid tolerance: got {tolerance!r}, expected a number >= 0 (m)")
    if th.ndim != 1 or ya.ndim != 1 or off.shape != (th.size, ya.size):
        raise ValueError(
            f"invalid theta, y, offsets: got shapes {th.shape}, {ya.shape}, {off.shape}, "
            "expected (n,), (m,) and (n, m)"
        )
    if th.size < 2 or ya.size < 2:
        raise ValueError(
            f"invalid slices: got {th.size} slices of {ya.size} points, expected at least 2 "
            "slices of at least 2 points"
        )
    for name, a in (("theta", th), ("y", ya), ("offsets", off)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"invalid {name}: got non-finite values, expected finite numbers")
    _increasing("theta", th, "rad")
    _increasing("y", ya, "m")
    if th[-1] - th[0] > 2.0 * math.pi * (1.0 + 1e-12):
        raise ValueError(
            f"invalid theta: the slices span {th[-1] - th[0]:.6g} rad, expected at most one "
            "revolution (2 pi)"
        )
    removal = _sign(z_positive) * off
    worst = np.unravel_index(int(np.argmin(removal)), removal.shape)
    if removal[worst] < -tol:
        i, j = int(worst[0]), int(worst[1])
        raise ValueError(
            f"invalid offsets: slice {i} (theta = {th[i]:.9g} rad) at y = {ya[j]:.6g} m lies "
            f"{-removal[worst]:.3g} m outside the nominal profile, expected a removal of material"
            f" only (offsets within {tol:g} m of the nominal at most; z_positive={z_positive!r})"
        )
    removal = np.maximum(removal, 0.0)
    if theta_centre is None:
        centre = float(th[int(np.argmax(removal.max(axis=1)))])
    else:
        centre = _finite("theta_centre", theta_centre)
    return r * (th - centre), ya - _finite("y_contact", y_contact), removal


def surface_to_slice_arrays(
    xi: Any,
    eta: Any,
    removal: Any,
    wheel_radius: float = 0.5,
    *,
    theta_centre: float = 0.0,
    y_contact: float = 0.0,
    z_positive: str = "outward",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The inverse of :func:`slices_to_surface_arrays`: ``(theta, y, offsets)`` in rad, m, m
    with ``theta = xi / R + theta_centre``, ``y = eta + y_contact`` and ``offsets = -removal``
    (outward)."""
    r = _finite("wheel_radius", wheel_radius)
    if r <= 0.0:
        raise ValueError(f"invalid wheel_radius: got {wheel_radius!r}, expected a number > 0")
    xa = np.asarray(xi, dtype=np.float64)
    rem = np.asarray(removal, dtype=np.float64)
    theta = xa / r + _finite("theta_centre", theta_centre)
    y = np.asarray(eta, dtype=np.float64) + _finite("y_contact", y_contact)
    return theta, y, _sign(z_positive) * rem


def _increasing(name: str, a: np.ndarray, unit: str) -> None:
    d = np.diff(a)
    if np.any(d <= 0.0):
        k = int(np.flatnonzero(d <= 0.0)[0])
        raise ValueError(
            f"invalid {name}: {name}[{k + 1}] = {a[k + 1]!r} {unit} does not follow {name}[{k}] "
            f"= {a[k]!r} {unit}, expected strictly increasing values"
        )


# -- reading ---------------------------------------------------------------------------------------


def _strip(line: str, comment: str) -> str:
    return line.split(comment, 1)[0].strip()


def _read_slcw(path: Path) -> tuple[np.ndarray, list[str], list[int]]:
    """Angles (rad), file names and the index's line numbers of a CONTACT ``.slcw`` file."""
    lines = [
        (n, s)
        for n, raw in enumerate(path.read_text(encoding="utf-8-sig").splitlines(), start=1)
        if (s := _strip(raw, "%"))
    ]
    form = (
        "a CONTACT slices file: 'TH_OFFSET TH_SCALE', 'NSLC', 'NFEAT NKINK NACCEL', "
        "'TH_METHOD', then NSLC lines \"TH_SLC 'file'\""
    )
    if len(lines) < 4:
        raise ValueError(
            f"invalid slices file {str(path)!r}: got {len(lines)} non-comment lines, expected "
            f"{form}"
        )

    def numbers(k: int, count: int, what: str) -> list[float]:
        n, s = lines[k]
        vals = []  # the leading numbers; a label may follow them, as in CONTACT's examples
        for token in s.replace(",", " ").split():
            v = _to_float(token)
            if v is None:
                break
            vals.append(v)
        if len(vals) < count:
            raise ValueError(
                f"invalid slices file {str(path)!r}, line {n}: got {s!r}, expected {what} ({form})"
            )
        return vals

    offset, scale = numbers(0, 2, "two numbers TH_OFFSET TH_SCALE")[:2]
    nslc = numbers(1, 1, "the number of slices NSLC")[0]
    if nslc != int(nslc) or nslc < 2:
        raise ValueError(
            f"invalid slices file {str(path)!r}, line {lines[1][0]}: got NSLC = {nslc:g}, "
            "expected an integer >= 2"
        )
    nfeat = numbers(2, 1, "NFEAT NKINK NACCEL")[0]
    if nfeat > 1:
        raise ValueError(
            f"invalid slices file {str(path)!r}, line {lines[2][0]}: got NFEAT = {nfeat:g}, "
            "expected 0 or 1 (feature information is not supported)"
        )
    method = numbers(3, 1, "TH_METHOD 1 or 2")[0]
    if method not in (1.0, 2.0):
        raise ValueError(
            f"invalid slices file {str(path)!r}, line {lines[3][0]}: got TH_METHOD = "
            f"{method:g}, expected 1 or 2"
        )
    body = lines[4:]
    if len(body) != int(nslc):
        raise ValueError(
            f"invalid slices file {str(path)!r}: got {len(body)} slice lines, expected NSLC = "
            f"{int(nslc)} lines \"TH_SLC 'file'\""
        )
    angles, names, rows = [], [], []
    for n, s in body:
        m = re.fullmatch(r"""(\S+)\s+(['"])(.+?)\2""", s)
        value = _to_float(m.group(1)) if m else None
        if value is None:
            raise ValueError(
                f'invalid slices file {str(path)!r}, line {n}: got {s!r}, expected "TH_SLC '
                "'file'\" (a number and a quoted file name)"
            )
        angles.append(scale * (value + offset))
        names.append(m.group(3))
        rows.append(n)
    return np.asarray(angles), names, rows


def _to_float(s: str) -> float | None:
    try:
        v = float(s)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def _read_csv(path: Path) -> tuple[np.ndarray, list[str], list[int]]:
    """Angles (rad), file names and line numbers of a CSV index (``theta_deg``/``theta_rad``,
    ``file``)."""
    text = path.read_text(encoding="utf-8-sig")
    form = "a header 'theta_deg,file' (or 'theta_rad,file') and one row 'angle,file' per slice"
    rows = [(n, _strip(raw, "#")) for n, raw in enumerate(text.splitlines(), start=1)]
    rows = [(n, s) for n, s in rows if s]
    if not rows:
        raise ValueError(f"invalid slice index {str(path)!r}: it is empty, expected {form}")
    header = [h.strip().lower() for h in next(csv.reader([rows[0][1]]))]
    angle_col = next((h for h in header if h in ("theta_deg", "theta_rad")), None)
    if angle_col is None or "file" not in header:
        raise ValueError(
            f"invalid slice index {str(path)!r}, line {rows[0][0]}: got header {rows[0][1]!r}, "
            f"expected {form}"
        )
    ia, ifile = header.index(angle_col), header.index("file")
    factor = math.pi / 180.0 if angle_col == "theta_deg" else 1.0
    angles, names, lines = [], [], []
    for n, s in rows[1:]:
        fields = [f.strip() for f in next(csv.reader([s]))]
        value = _to_float(fields[ia]) if len(fields) == len(header) else None
        if value is None or not fields[ifile]:
            raise ValueError(
                f"invalid slice index {str(path)!r}, line {n}: got {s!r}, expected a row "
                f"'{angle_col},file' (a number and a file name)"
            )
        angles.append(value * factor)
        names.append(fields[ifile])
        lines.append(n)
    return np.asarray(angles), names, lines


def _index_path(path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    if p.is_dir():
        if (p / "slices.csv").is_file():
            return p / "slices.csv"
        for pattern in ("*.slcw", "*.csv"):
            found = sorted(p.glob(pattern))
            if len(found) == 1:
                return found[0]
        raise ValueError(
            f"invalid slices: directory {str(p)!r} holds no slices.csv and no single .slcw or "
            ".csv file, expected a .slcw file, a CSV index, or a directory holding slices.csv "
            "or one index"
        )
    if not p.is_file():
        raise FileNotFoundError(f"slice index {str(p)!r} does not exist")
    return p


def read_slice_arrays(
    path: str | os.PathLike[str], *, nominal: Profile | None = None, z_positive: str = "outward"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(theta, y, offsets)`` (rad, m, m; offsets in the files' sign) of the slices listed by
    the index ``path`` (``.slcw``, CSV, or a directory; see the module docstring), with the
    files' mm converted to m. With ``nominal`` (a wheel :class:`~wheelflat_rs.profiles.Profile`)
    the files hold whole profiles, and the offsets are ``z_file + nominal(y)`` for outward
    files (``z_positive="outward"``: the measured ``F``), ``z_file - nominal(y)`` for inward
    ones (the measured profile in the :mod:`wheelflat_rs.profiles` convention)."""
    nominal_sign = -_sign(z_positive)  # +1 outward, -1 inward
    index = _index_path(path)
    reader = _read_slcw if index.suffix.lower() == ".slcw" else _read_csv
    theta, names, lines = reader(index)
    for k in range(1, theta.size):
        if not theta[k] > theta[k - 1]:
            raise ValueError(
                f"invalid slice index {str(index)!r}, line {lines[k]}: angle {theta[k]:.9g} rad "
                f"does not follow {theta[k - 1]:.9g} rad (line {lines[k - 1]}), expected strictly"
                " increasing slice angles"
            )
    ys: list[np.ndarray] = []
    zs: list[np.ndarray] = []
    for name, line in zip(names, lines, strict=True):
        f = index.parent / name
        if not f.is_file():
            raise ValueError(
                f"invalid slice index {str(index)!r}, line {line}: slice file {str(f)!r} does "
                "not exist, expected a two-column 'y z' file (mm) relative to the index"
            )
        rows = read_two_columns(f, what="slice")
        if len(rows) < 2:
            raise ValueError(
                f"invalid slice file {str(f)!r}: got {len(rows)} rows, expected at least 2 rows "
                "'y z' (mm)"
            )
        y, z = rows[:, 0] * 1e-3, rows[:, 1] * 1e-3
        if y[-1] < y[0]:
            y, z = y[::-1], z[::-1]
        if np.any(np.diff(y) <= 0.0):
            raise ValueError(
                f"invalid slice file {str(f)!r}: its y is not strictly monotonic, expected "
                "strictly increasing or strictly decreasing y (mm)"
            )
        if nominal is not None:
            if y[0] < nominal.y_min - _Y_TOL or y[-1] > nominal.y_max + _Y_TOL:
                raise ValueError(
                    f"invalid slice file {str(f)!r}: it spans [{y[0]:.6g}, {y[-1]:.6g}] m, beyond"
                    f" the nominal profile's [{nominal.y_min:.6g}, {nominal.y_max:.6g}] m"
                )
            z = z + nominal_sign * np.asarray(nominal(np.clip(y, nominal.y_min, nominal.y_max)))
        if ys and (abs(y[0] - ys[0][0]) > _Y_TOL or abs(y[-1] - ys[0][-1]) > _Y_TOL):
            raise ValueError(
                f"invalid slice file {str(f)!r}: it spans y in [{y[0] * 1e3:.6g}, "
                f"{y[-1] * 1e3:.6g}] mm, the first slice {names[0]!r} [{ys[0][0] * 1e3:.6g}, "
                f"{ys[0][-1] * 1e3:.6g}] mm, expected every slice over the same lateral range"
            )
        ys.append(y)
        zs.append(z)
    y0 = ys[0]
    offsets = np.empty((len(zs), y0.size))
    for i, (y, z) in enumerate(zip(ys, zs, strict=True)):
        same = y.size == y0.size and np.max(np.abs(y - y0)) <= 1e-9
        offsets[i] = z if same else np.interp(y0, y, z)
    return theta, y0.copy(), offsets


def read_slices(
    path: str | os.PathLike[str],
    *,
    wheel_radius: float = 0.5,
    rail_radius: float = 0.3,
    theta_centre: float | None = None,
    y_contact: float = 0.0,
    nominal: Profile | None = None,
    z_positive: str = "outward",
    tolerance: float = DEFAULT_TOLERANCE,
):
    """A measured wheel from its slices (module docstring) as a
    :class:`wheelflat_rs.geometry.SampledSurface` on a wheel of radius ``wheel_radius`` (m) and a
    rail head of transverse radius ``rail_radius`` (m). ``theta_centre`` (rad; default: the
    slice with the largest removal), ``y_contact`` (m), ``nominal``, ``z_positive`` and
    ``tolerance`` (m) as in :func:`read_slice_arrays` and :func:`slices_to_surface_arrays`."""
    return read_slices_centred(
        path,
        wheel_radius=wheel_radius,
        rail_radius=rail_radius,
        theta_centre=theta_centre,
        y_contact=y_contact,
        nominal=nominal,
        z_positive=z_positive,
        tolerance=tolerance,
    )[0]


def read_slices_centred(
    path: str | os.PathLike[str],
    *,
    wheel_radius: float = 0.5,
    rail_radius: float = 0.3,
    theta_centre: float | None = None,
    y_contact: float = 0.0,
    nominal: Profile | None = None,
    z_positive: str = "outward",
    tolerance: float = DEFAULT_TOLERANCE,
):
    """:func:`read_slices`, with the slice angle (rad) the surface is centred on: its
    ``theta_centre``, or the angle of the slice with the largest removal."""
    from .geometry import SampledSurface

    theta, y, offsets = read_slice_arrays(path, nominal=nominal, z_positive=z_positive)
    try:
        xi, eta, removal = slices_to_surface_arrays(
            theta,
            y,
            offsets,
            wheel_radius,
            theta_centre=theta_centre,
            y_contact=y_contact,
            z_positive=z_positive,
            tolerance=tolerance,
        )
    except ValueError as e:
        raise ValueError(f"invalid slices {str(path)!r}: {e}") from None
    surface = SampledSurface(xi, eta, removal, wheel_radius=wheel_radius, rail_radius=rail_radius)
    return surface, float(theta[0]) - float(xi[0]) / wheel_radius


# -- writing ---------------------------------------------------------------------------------------


def write_slice_arrays(
    path: str | os.PathLike[str],
    theta: Any,
    y: Any,
    offsets: Any,
    *,
    folder: str | None = None,
    title: str = "wheel slices",
) -> list[Path]:
    """Writes slices (``theta`` rad, ``y`` m, ``offsets`` (n, m) m, as read by
    :func:`read_slice_arrays`) under the index ``path``: CONTACT's layout for a ``.slcw`` suffix,
    the CSV index otherwise (``theta_rad,file``). The slice files go to ``folder`` beside the
    index (default: the index's name without its suffix). Returns the files written, index
    last."""
    th = np.asarray(theta, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    off = np.asarray(offsets, dtype=np.float64)
    if th.ndim != 1 or ya.ndim != 1 or off.shape != (th.size, ya.size) or th.size < 2:
        raise ValueError(
            f"invalid theta, y, offsets: got shapes {th.shape}, {ya.shape}, {off.shape}, "
            "expected (n,), (m,) and (n, m) with n >= 2"
        )
    if not (np.all(np.isfinite(th)) and np.all(np.isfinite(ya)) and np.all(np.isfinite(off))):
        raise ValueError("invalid slices: got non-finite values, expected finite numbers")
    _increasing("theta", th, "rad")
    _increasing("y", ya, "m")
    index = Path(path)
    contact = index.suffix.lower() == ".slcw"
    sub = folder if folder is not None else index.stem
    (index.parent / sub).mkdir(parents=True, exist_ok=True)
    mark = "%" if contact else "#"
    written: list[Path] = []
    names: list[str] = []
    for i in range(th.size):
        name = f"{sub}/slice_{i + 1:04d}.txt"
        target = index.parent / name
        with atomic_open(target, "w", encoding="utf-8") as fh:
            fh.write(f"{mark} {title}: slice {i + 1}, theta = {th[i]:.17g} rad\n")
            fh.write(f"{mark} y (mm)  z (mm, radial offset from the nominal, + outwards)\n")
            for yv, zv in zip(ya, off[i], strict=True):
                fh.write(f"{yv * 1e3:.12f} {zv * 1e3:.12f}\n")
        written.append(target)
        names.append(name)
    buf = io.StringIO()
    if contact:
        buf.write(f"% {title}\n\n")
        buf.write("   0.0   1.0        TH_OFFSET [rad], TH_SCALE [rad/rad]\n")
        buf.write(f"   {th.size:d}                NSLC\n")
        buf.write("   0    0    0      NFEAT, NKINK, NACCEL\n")
        buf.write("   1                TH_METHOD (1=intpol, 2=approx)\n\n")
        buf.write("%  - slice positions TH_SLC [rad] and filenames WFNAME per slice\n\n")
        for t, name in zip(th, names, strict=True):
            buf.write(f"   {t:.17g}   '{name}'\n")
    else:
        buf.write(f"# {title}: slice angles (rad) and two-column y z files (mm)\n")
        buf.write("theta_rad,file\n")
        for t, name in zip(th, names, strict=True):
            buf.write(f"{t:.17g},{name}\n")
    with atomic_open(index, "w", encoding="utf-8") as fh:
        fh.write(buf.getvalue())
    written.append(index)
    return written


def write_slices(
    surface: Any,
    path: str | os.PathLike[str],
    *,
    theta_centre: float = 0.0,
    y_contact: float = 0.0,
    folder: str | None = None,
) -> list[Path]:
    """Writes a sampled wheel surface (``.xi``, ``.eta``, ``.removal``, ``.wheel_radius``, as a
    :class:`wheelflat_rs.geometry.SampledSurface` has them) as slices under the index ``path``
    (:func:`write_slice_arrays`), the slice at ``xi`` at the angle ``xi / R + theta_centre``
    (rad) and ``y = eta + y_contact`` (m) with outward offsets ``-removal``. Reading them back
    with ``read_slices(path, wheel_radius=R, theta_centre=theta_centre, y_contact=y_contact)``
    gives the same surface."""
    try:
        xi, eta, removal, r = surface.xi, surface.eta, surface.removal, surface.wheel_radius
    except AttributeError:
        raise ValueError(
            f"invalid surface: got {type(surface).__name__}, expected a SampledSurface (with xi, "
            "eta, removal and wheel_radius)"
        ) from None
    theta, y, offsets = surface_to_slice_arrays(
        xi, eta, removal, r, theta_centre=theta_centre, y_contact=y_contact, z_positive="outward"
    )
    return write_slice_arrays(path, theta, y, offsets, folder=folder)
