"""One study run as a simulation: build the track, vehicle and flat from a run's parameters."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .study import Run


def attach_tables(runs: list[Run]) -> tuple[list[Run], dict[str, Any]]:
    """Runs with the shared objects they need (none yet), and those objects."""
    return runs, {}


def simulate_run(params: dict[str, Any], shared: Mapping[str, Any]) -> dict[str, Any]:
    """Run one simulation described by ``params``; its scalar outputs."""
    from . import dynamics

    simulate = getattr(dynamics, "simulate", None)
    if simulate is None:
        raise NotImplementedError("wheelflat_rs.simulate is not available in this build")
    raise NotImplementedError
