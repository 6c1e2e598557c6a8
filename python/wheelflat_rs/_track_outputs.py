"""The track and vehicle outputs of a run (:class:`wheelflat_rs.dynamics.Output` ``fields``):
what the core is asked to record, and the result's arrays shaped from what it returns."""

from __future__ import annotations

from typing import Any

import numpy as np

from ._dynamics_options import RAIL_FIELDS

#: Rail positions read when rail fields are asked for without positions.
DEFAULT_RAIL_POSITIONS = ("sleeper", "midspan")


def run_settings(window: Any, track: Any) -> dict[str, Any]:
    """The settings entries of a run's outputs: the rail positions (m), when asked for."""
    if not any(f in RAIL_FIELDS for f in window.fields):
        if window.rail_positions:
            raise ValueError(
                "invalid Output.rail_positions: given without a rail field, expected one of "
                f"{', '.join(RAIL_FIELDS)} in Output.fields"
            )
        return {}
    names = window.rail_positions or DEFAULT_RAIL_POSITIONS
    positions = [track.position(p) for p in names]
    return {"rail_positions": positions}


def axle_box_map(vehicle: Any) -> np.ndarray | None:
    """Rows mapping the vehicle's DOFs to each wheel's axle box (above it, at the primary
    suspension), or None when the vehicle does not say where its axle boxes are."""
    if vehicle.matrices is None:
        a = float(vehicle.suspension_half_spacing)
        return np.array([[1.0, a, 0.0, 0.0], [1.0, -a, 0.0, 0.0]])
    m = vehicle.matrices.get("axle_box_map")
    return None if m is None else np.asarray(m, dtype=float)


def shape(out: dict[str, Any], window: Any, vehicle: Any, settings: dict[str, Any]) -> dict:
    """The result's arrays of the fields asked for."""
    fields = window.fields
    if not fields:
        return {}
    ballast = np.asarray(out["ballast_force"])
    ns, n = ballast.shape
    res: dict[str, Any] = {"sleeper_position": np.asarray(out["sleeper_position"])}
    if "pad_force" in fields:
        res["pad_force"] = np.asarray(out["pad_force"]).reshape(2, ns, n)
    if "ballast_force" in fields:
        res["ballast_force"] = ballast
    if "sleeper_deflection" in fields:
        res["sleeper_deflection"] = np.asarray(out["sleeper_deflection"]).reshape(ns, 3, n)
    if "sleeper_moment" in fields:
        m = np.asarray(out["sleeper_moment"])
        if m.shape[0] == 0:
            raise ValueError(
                "invalid Output.fields: 'sleeper_moment' needs a flexible sleeper "
                "(Sleeper(model='flexible')): a rigid sleeper does not bend"
            )
        res["sleeper_moment"] = m.reshape(ns, 3, n)
    if any(f in RAIL_FIELDS for f in fields):
        pos = np.asarray(settings["rail_positions"], dtype=float)
        probes = np.asarray(out["rail_probes"]).reshape(2, pos.size, 3, n)
        res["rail_position"] = pos
        for k, name in enumerate(RAIL_FIELDS):
            if name in fields:
                res[name] = probes[:, :, k, :]
    acc = np.asarray(out["vehicle_acceleration"])
    if "wheel_acceleration" in fields:
        res["wheel_acceleration"] = vehicle.system_matrices()["wheel_map"] @ acc
    if "axle_box_acceleration" in fields:
        boxes = axle_box_map(vehicle)
        if boxes is None:
            raise ValueError(
                "invalid Output.fields: 'axle_box_acceleration' needs to know where the axle "
                "boxes are: a built-in vehicle, or Vehicle.from_matrices(..., axle_box_map=...)"
            )
        res["axle_box_acceleration"] = boxes @ acc
    return res
