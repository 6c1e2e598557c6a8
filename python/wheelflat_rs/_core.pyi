# Type stubs of the compiled module wheelflat_rs._core.
# Sections are kept apart by topic; keep each in sync with crates/wheelflat-py/src/<topic>.rs.

__version__: str

class WheelflatError(Exception): ...
class ConvergenceError(WheelflatError): ...
class PcaTooSmallError(WheelflatError): ...
class IntegrationError(WheelflatError): ...

# --- contact (crates/wheelflat-py/src/contact.rs) ---

# --- geometry (crates/wheelflat-py/src/geometry.rs) ---

# --- dynamics (crates/wheelflat-py/src/dynamics.rs) ---

from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

class DynTrackModel:
    """The modal track built from a parameter dict (see wheelflat_rs.dynamics.Track.to_dict)."""

    def __init__(self, params: dict[str, Any]) -> None: ...
    def rail_frequencies(self) -> np.ndarray: ...
    def sleeper_frequencies(self) -> np.ndarray: ...
    def named_position(self, name: str) -> float: ...
    def default_flat_position(self) -> float: ...
    def arrays(self) -> dict[str, Any]: ...
    def receptance(self, frequencies: list[float], x: float) -> tuple[np.ndarray, np.ndarray]: ...

def dyn_vehicle_matrices(
    params: dict[str, Any],
) -> tuple[
    list[list[float]], list[list[float]], list[list[float]], list[float], list[list[float]]
]: ...
def dyn_hertz_constant(
    wheel_radius: float,
    rail_radius: float,
    young: float,
    poisson: float,
    young_rail: float,
    poisson_rail: float,
) -> float: ...
def dyn_simulate(
    track: DynTrackModel,
    vehicle_params: dict[str, Any],
    contact: dict[str, Any],
    irregularity: tuple[list[float], list[float]] | None,
    wheel_radius: float,
    settings: dict[str, Any],
) -> dict[str, Any]: ...
def dyn_initial_state(
    track: DynTrackModel,
    vehicle_params: dict[str, Any],
    contact: dict[str, Any],
    irregularity: tuple[list[float], list[float]] | None,
    wheel_radius: float,
    settings: dict[str, Any],
) -> tuple[list[float], list[float], list[float], float, float]: ...
