"""Shared pytest configuration: hypothesis profiles chosen by the CI variable, and the
built-in track and vehicle as fixtures."""

import os

import pytest
import wheelflat_rs as wf
from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci",
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", max_examples=15, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture(scope="module")
def track():
    """The built-in Case A track (its modes are built once per module that uses it)."""
    return wf.Track.case_a()


@pytest.fixture(scope="module")
def vehicle():
    """The default vehicle."""
    return wf.Vehicle.default()
