"""The command line's tables of runs: a sweep's or study's rows in the CSV files' units and
names, and their writing (CSV or Parquet, atomically)."""

from __future__ import annotations

from collections.abc import Callable

from ._cli_units import CliError

# The outputs of a sweep row (SI) as the CSV files give them: units in the column names, in the
# units of the 'simulate' history (forces in kN, times in s) and of 'reproduce' (loss of contact
# in ms); the speed once, in km/h (speed_kmh). The peak time also under names that say what it
# counts from (peak_time_s: from the start of the run).
_CSV_UNITS: dict[str, tuple[str, Callable[[float], float]]] = {
    "peak_force": ("peak_force_kN", lambda v: v / 1e3),
    "static_force": ("static_force_kN", lambda v: v / 1e3),
    "min_force": ("min_force_kN", lambda v: v / 1e3),
    "peak_time": ("peak_time_s", lambda v: v),
    "peak_time_from_flat": ("peak_time_from_flat_s", lambda v: v),
    "lost_contact_duration": ("lost_contact_ms", lambda v: v * 1e3),
    "wall_time": ("wall_time_s", lambda v: v),
}
_CSV_DROPPED = ["speed"]  # m/s, the same as speed_kmh
_CSV_NAMES = {k: name for k, (name, _) in _CSV_UNITS.items()}


def _in_csv_units(frame):
    """A sweep's (or study's) DataFrame with its outputs in the CSV files' units and names."""
    out = frame.drop(columns=_CSV_DROPPED, errors="ignore")
    for col, (_name, scale) in _CSV_UNITS.items():
        if col in out.columns:
            out[col] = out[col].map(scale)
    out = out.rename(columns=_CSV_NAMES)
    if "peak_time_s" in out.columns:
        at = list(out.columns).index("peak_time_s") + 1
        out.insert(at, "peak_time_from_start_s", out["peak_time_s"])
    out.attrs = {}  # the units are in the names now
    return out


def _is_parquet(path: str) -> bool:
    return path.endswith((".parquet", ".pq"))


def _parquet_engine(option: str) -> None:
    """Refuses a Parquet output, before any run, when pandas has no engine to write it."""
    from importlib.util import find_spec

    if find_spec("pyarrow") is None and find_spec("fastparquet") is None:
        raise CliError(
            f"invalid {option}: writing Parquet needs pyarrow (pip install wheelflat_rs"
            "[distributed], or pip install pyarrow); a name ending in .csv writes CSV"
        )


def _write_frame(frame, path: str) -> None:
    """``frame`` as Parquet (a name ending in .parquet) or CSV, written atomically."""
    from ._files import atomic_open

    if _is_parquet(path):
        with atomic_open(path, "wb") as fh:
            frame.to_parquet(fh, index=False)
    else:
        with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
            frame.to_csv(fh, index=False, lineterminator="\n")
