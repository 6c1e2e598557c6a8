# Type stubs of the compiled module wheelflat_rs._core.
# Sections are kept apart by topic; keep each in sync with crates/wheelflat-py/src/<topic>.rs.

__version__: str
# Dispatch level of the vector kernels in force (WHEELFLAT_SIMD, else the widest the CPU has).
SIMD_LEVEL: str
# Levels this CPU has, narrowest first.
SIMD_LEVELS: list[str]
TABLE_COLUMNS: list[str]

def check_memory(what: str, cause: str, bytes: float, hint: str) -> None: ...

class WheelflatError(Exception): ...
class ConvergenceError(WheelflatError): ...
class PcaTooSmallError(WheelflatError): ...
class IntegrationError(WheelflatError): ...

# --- contact (crates/wheelflat-py/src/contact.rs) ---

import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402

def combined_modulus(e1: float, nu1: float, e2: float, nu2: float) -> float: ...
def hertz(
    force: float, curvature_x: float, curvature_y: float, e_star: float
) -> tuple[float, float, float, float, float, float]:
    """(a, b, approach) in m, p0 in Pa, stiffness_constant in N/m^1.5, eccentricity; for
    ``force`` (N), gap curvatures (1/m) and ``e_star`` (Pa)."""

def influence_matrix(
    nx: int, ny: int, dx: float, dy: float, e_star: float
) -> npt.NDArray[np.float64]: ...
def solve_normal(
    gap: npt.NDArray[np.float64],
    dx: float,
    dy: float,
    e_star: float,
    force: float | None = None,
    approach: float | None = None,
    method: str = "auto",
    tol: float = 1e-10,
    max_iter: int = 2000,
    initial_pressure: npt.NDArray[np.float64] | None = None,
) -> dict[str, object]: ...
def solve_normal_batch(
    gaps: list[npt.NDArray[np.float64]],
    dxs: npt.NDArray[np.float64],
    dys: npt.NDArray[np.float64],
    e_star: float,
    forces: npt.NDArray[np.float64] | None = None,
    approaches: npt.NDArray[np.float64] | None = None,
    method: str = "auto",
    tol: float = 1e-10,
    max_iter: int = 2000,
    initial_pressures: list[npt.NDArray[np.float64] | None] | None = None,
) -> list[dict[str, object] | BaseException]: ...

# --- geometry (crates/wheelflat-py/src/geometry.rs) ---

from typing import Any  # noqa: E402

class FlatGeometry:
    """A wheel flat on a crowned rail; kind: fresh, rounded, intermediate, cosine, sampled,
    surface; lateral: True, False, "scaled", "uniform" or "ground"."""

    def __init__(
        self,
        kind: str,
        depth: float | None = None,
        length: float | None = None,
        wheel_radius: float = 0.5,
        rail_radius: float = 0.3,
        lateral: bool | str | None = None,
        xi: npt.NDArray[np.float64] | None = None,
        z: npt.NDArray[np.float64] | None = None,
        eta: npt.NDArray[np.float64] | None = None,
        removal: npt.NDArray[np.float64] | None = None,
    ) -> None: ...
    def on_profiles(
        self, y0: float, step: float, g: npt.NDArray[np.float64], lateral_radius: float
    ) -> FlatGeometry: ...
    @property
    def on_real_profiles(self) -> bool: ...
    @property
    def depth(self) -> float: ...
    @property
    def length(self) -> float: ...
    @property
    def wheel_radius(self) -> float: ...
    @property
    def rail_radius(self) -> float: ...
    @property
    def lateral(self) -> bool: ...
    @property
    def lateral_law(self) -> str: ...
    def surface_arrays(
        self,
    ) -> (
        tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]] | None
    ): ...
    @property
    def lateral_half_width(self) -> float: ...
    def irregularity(self, s: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def first_contact(self, s: float) -> tuple[float, float, float]: ...
    def profile(self, xi: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def removed(self, u: npt.NDArray[np.float64], eta: float) -> npt.NDArray[np.float64]: ...
    def depth_at(self, eta: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]: ...
    def contact_window(self, s: float, approach: float) -> tuple[float, float, float, float]: ...
    def gap(
        self, s: float, nx: int, ny: int, x_min: float, x_max: float, y_min: float, y_max: float
    ) -> tuple[npt.NDArray[np.float64], float, float, float, float]: ...

def flat_contact_table(
    flat: FlatGeometry,
    positions: npt.NDArray[np.float64],
    forces: npt.NDArray[np.float64],
    nx: int,
    ny: int,
    e_star: float,
    tol: float,
    method: str,
    max_iter: int,
    margin: float,
) -> dict[str, npt.NDArray[np.float64]]: ...
def flat_contact(
    flat: FlatGeometry,
    s: float,
    force: float | None,
    approach: float | None,
    nx: int,
    ny: int,
    e_star: float,
    tol: float,
    method: str,
    max_iter: int,
    margin: float,
) -> dict[str, Any]: ...

# --- dynamics (crates/wheelflat-py/src/dynamics.rs) ---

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
    flat_geometry: FlatGeometry | None = None,
) -> dict[str, Any]: ...
def dyn_initial_state(
    track: DynTrackModel,
    vehicle_params: dict[str, Any],
    contact: dict[str, Any],
    irregularity: tuple[list[float], list[float]] | None,
    wheel_radius: float,
    settings: dict[str, Any],
) -> tuple[list[float], list[float], list[float], float, float]: ...
