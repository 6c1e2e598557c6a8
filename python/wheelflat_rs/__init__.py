"""wheelflat_rs: what a wheel flat does to the track.

Wheel-flat geometry, Hertzian and non-Hertzian (Kalker) wheel-rail normal contact, and the coupled
vehicle-track model of Baeza et al. (Nonlinear Dynamics 45, 2006), on a Rust numerical core.
SI units everywhere (m, N, Pa, s, kg) unless a name says otherwise (``speed_kmh``).
"""

from . import dynamics as _dynamics
from ._core import (
    ConvergenceError,
    IntegrationError,
    PcaTooSmallError,
    WheelflatError,
)
from ._core import __version__ as __version__
from .contact import *  # noqa: F403
from .contact import __all__ as _contact_all
from .dynamics import *  # noqa: F403
from .dynamics import __all__ as _dynamics_all
from .geometry import *  # noqa: F403
from .geometry import __all__ as _geometry_all
from .out_of_round import *  # noqa: F403
from .out_of_round import __all__ as _out_of_round_all
from .rail import RailIrregularity
from .sweeps import SweepTable, sweep
from .tables import *  # noqa: F403
from .tables import __all__ as _tables_all

# ``wheelflat_rs.dynamics.sweep`` and ``.SweepTable`` from before sweeps had a module of their own,
# set here rather than imported by ``dynamics``: ``sweeps`` imports ``dynamics``, not the reverse.
_dynamics.sweep = sweep  # type: ignore[attr-defined]
_dynamics.SweepTable = SweepTable  # type: ignore[attr-defined]

__all__ = [
    "WheelflatError",
    "ConvergenceError",
    "PcaTooSmallError",
    "IntegrationError",
    *_contact_all,
    *_geometry_all,
    *_out_of_round_all,
    *_tables_all,
    *_dynamics_all,
    "RailIrregularity",
    "SweepTable",
    "sweep",
]
