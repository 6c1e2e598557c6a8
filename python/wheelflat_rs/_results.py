"""A run's results as an ``xarray.Dataset`` (:meth:`wheelflat_rs.SimulationResult.to_xarray`).

Knows the result only through its attributes (it does not import the model), so that
:mod:`wheelflat_rs.dynamics` can use it without an import cycle. xarray is imported when a
dataset is made, not with the package.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: How the two time axes of a run count, as the results, files and figures state them.
TIME_FROM_START = "time from the start of the run"
TIME_FROM_FLAT = "time from the flat centre at the contact point (flat_position s = 0)"

WHEELS = ("left", "right")


def wheel_names(n_wheels: int) -> list[str]:
    """Names of a vehicle's wheels: "left", "right" for one wheelset, else "w0_left",
    "w0_right", "w1_left", ... (wheelset-major)."""
    if n_wheels <= 2:
        return list(WHEELS)[:n_wheels]
    return [f"w{w // 2}_{WHEELS[w % 2]}" for w in range(n_wheels)]


# name: (dimensions, units, long name) of every array of a result
_ARRAYS: dict[str, tuple[tuple[str, ...], str, str]] = {
    "contact_force": (("wheel", "time"), "N", "wheel-rail contact force"),
    "approach": (("wheel", "time"), "m", "contact approach (compression of the contact)"),
    "wheel_displacement": (("wheel", "time"), "m", "wheel displacement, down positive"),
    "rail_displacement": (
        ("wheel", "time"),
        "m",
        "rail displacement under the wheel, down positive",
    ),
    "flat_position": (
        ("time",),
        "m",
        "flat position s: flat centre relative to the contact point, positive ahead",
    ),
    "irregularity": (
        ("time",),
        "m",
        "irregularity at the contact: the wheel's r(s) plus the rail's z(x)",
    ),
    "static_force": (("wheel",), "N", "static contact force"),
    "static_rail_displacement": (("wheel",), "m", "static rail displacement, down positive"),
    "static_wheel_displacement": (("wheel",), "m", "static wheel displacement, down positive"),
}


def _attr(value: Any) -> Any:
    """A value as a netCDF attribute (a number or a string), or None if it has none."""
    if value is None:
        return None
    if isinstance(value, bool | np.bool_):
        return int(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value)
    if isinstance(value, str):
        return value
    if isinstance(value, list | tuple) and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in value
    ):
        return np.asarray(value, dtype=float) if value else None
    return str(value)


#: The sleeper points of the sleeper outputs.
SLEEPER_POINTS = ("left_seat", "centre", "right_seat")

#: The track and vehicle outputs: name -> (dims, units, long name).
_TRACK_ARRAYS = {
    "pad_force": (("rail", "sleeper", "time"), "N", "railpad force, compression positive"),
    "ballast_force": (("sleeper", "time"), "N", "ballast force under the sleeper"),
    "sleeper_deflection": (
        ("sleeper", "sleeper_point", "time"),
        "m",
        "sleeper deflection, down positive",
    ),
    "sleeper_moment": (
        ("sleeper", "sleeper_point", "time"),
        "N m",
        "sleeper bending moment, sagging positive",
    ),
    "rail_deflection": (("rail", "rail_position", "time"), "m", "rail deflection, down positive"),
    "rail_moment": (
        ("rail", "rail_position", "time"),
        "N m",
        "rail bending moment, sagging positive",
    ),
    "rail_shear": (("rail", "rail_position", "time"), "N", "rail shear force, dM/dx"),
    "wheel_acceleration": (("wheel", "time"), "m s-2", "wheel acceleration, down positive"),
    "axle_box_acceleration": (
        ("wheel", "time"),
        "m s-2",
        "axle-box acceleration above the wheel, down positive",
    ),
}


def _flat_name(settings: dict[str, Any], names: list[str], fw: int) -> str:
    if not settings.get("flat_both"):
        return names[fw]
    return "both" if len(names) <= 2 else f"w{fw // 2}_both"


def result_dataset(result: Any):
    """The ``xarray.Dataset`` of a :class:`wheelflat_rs.SimulationResult` (see its
    ``to_xarray``); the setting ``speed`` (m/s) is the attribute ``speed_ms``."""
    import xarray as xr

    from ._core import __version__

    t0 = result.flat_time
    time = np.asarray(result.time, dtype=float)
    data: dict[str, Any] = {}
    for name, (dims, units, long_name) in _ARRAYS.items():
        data[name] = xr.Variable(
            dims,
            np.asarray(getattr(result, name), dtype=float),
            {"units": units, "long_name": long_name},
        )
    fw = result.settings["flat_wheel"]
    n_wheels = int(np.shape(result.contact_force)[0])
    names = wheel_names(n_wheels)
    scalars = {
        "peak_force": (result.peak_force, "N", "peak contact force of the flat wheel(s)"),
        "peak_time": (result.peak_time, "s", f"peak time, {TIME_FROM_START}"),
        "peak_time_from_flat": (result.peak_time_from_flat, "s", f"peak time, {TIME_FROM_FLAT}"),
        "flat_time": (
            t0,
            "s",
            f"time at which the flat centre is at the contact point, {TIME_FROM_START}",
        ),
        "lost_contact_duration": (
            result.lost_contact_duration,
            "s",
            "total time without contact of the flat wheel",
        ),
    }
    for name, (value, units, long_name) in scalars.items():
        data[name] = xr.Variable((), float(value), {"units": units, "long_name": long_name})
    spans = list(result.lost_contact)
    wheel = np.asarray([w for (w, _, _) in spans], dtype=np.int32)
    start = np.asarray([a for (_, a, _) in spans], dtype=float)
    end = np.asarray([b for (_, _, b) in spans], dtype=float)
    data["lost_contact_wheel"] = xr.Variable(
        ("interval",),
        wheel,
        {"long_name": "wheel without contact in the interval (0 left, 1 right)", "units": "1"},
    )
    for name, values, ref in (
        ("lost_contact_start", start, TIME_FROM_START),
        ("lost_contact_end", end, TIME_FROM_START),
        ("lost_contact_start_from_flat", start - t0, TIME_FROM_FLAT),
        ("lost_contact_end_from_flat", end - t0, TIME_FROM_FLAT),
    ):
        edge = "start" if "start" in name else "end"
        data[name] = xr.Variable(
            ("interval",), values, {"units": "s", "long_name": f"{edge} of no contact, {ref}"}
        )
    # The track and vehicle outputs the run recorded (Output.fields).
    for name, (dims, units, long_name) in _TRACK_ARRAYS.items():
        value = getattr(result, name, None)
        if value is not None:
            data[name] = xr.Variable(
                dims, np.asarray(value, dtype=float), {"units": units, "long_name": long_name}
            )
    coords = {
        "time": ("time", time, {"units": "s", "long_name": TIME_FROM_START}),
        "time_from_flat": ("time", time - t0, {"units": "s", "long_name": TIME_FROM_FLAT}),
        "wheel": ("wheel", names, {"long_name": "wheel (left on rail 0, right on rail 1)"}),
    }
    if n_wheels > 2:
        coords["wheelset"] = ("wheel", np.arange(n_wheels) // 2, {"long_name": "wheelset"})
        offsets = result.settings.get("axle_offsets")
        if offsets is not None:
            coords["axle_offset"] = (
                "wheel",
                np.repeat(np.asarray(offsets, dtype=float), 2),
                {"units": "m", "long_name": "distance of the wheel's wheelset behind the first"},
            )
    sleepers = getattr(result, "sleeper_position", None)
    if sleepers is not None:
        coords["sleeper_position"] = (
            "sleeper",
            np.asarray(sleepers, dtype=float),
            {"units": "m", "long_name": "rail position of the sleeper"},
        )
        if any(v.dims[0] == "rail" for v in data.values() if v.dims):
            coords["rail"] = ("rail", list(WHEELS), {"long_name": "rail (left 0, right 1)"})
        if any("sleeper_point" in v.dims for v in data.values()):
            coords["sleeper_point"] = (
                "sleeper_point",
                list(SLEEPER_POINTS),
                {"long_name": "point of the sleeper (its rail seats and centre)"},
            )
    rail_pos = getattr(result, "rail_position", None)
    if rail_pos is not None:
        coords["rail_position"] = (
            "rail_position",
            np.asarray(rail_pos, dtype=float),
            {"units": "m", "long_name": "position along the rail of the rail outputs"},
        )
    attrs: dict[str, Any] = {
        "title": "wheelflat_rs simulation",
        "source": f"wheelflat_rs {__version__}",
        "time_reference": f"coordinate time: {TIME_FROM_START}; time_from_flat: {TIME_FROM_FLAT}",
        "flat_wheel_name": _flat_name(result.settings, names, fw),
    }
    for key, value in result.settings.items():
        v = _attr(value)
        if v is not None:
            # the speed under a name that gives its unit, as speed_kmh does
            attrs["speed_ms" if key == "speed" else key] = v
    for key, value in result.stats.items():
        v = _attr(value)
        if v is not None:
            attrs[f"stats_{key}"] = v
    return xr.Dataset(data, coords=coords, attrs=attrs)
