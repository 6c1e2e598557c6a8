# Type stubs of the compiled module wheelflat_rs._core.
# Sections are kept apart by topic; keep each in sync with crates/wheelflat-py/src/<topic>.rs.

__version__: str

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
    """(a, b, approach, p0, stiffness_constant, eccentricity)."""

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

# --- dynamics (crates/wheelflat-py/src/dynamics.rs) ---
