"""Track outputs of a run (Output.fields): railpad and ballast forces at every sleeper."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import wheelflat_rs as wf
import xarray as xr
from test_dynamics_static import fe_static
from wheelflat_rs.cli import main

BOTH = ("pad_force", "ballast_force")


def static_supports(track):
    out = wf.Output(time_before=0.0, time_after=2e-5, fields=BOTH)
    return wf.simulate(track, None, None, speed_kmh=50, output=out)


@pytest.mark.parametrize("case", ["a", "b"])
def test_static_pad_and_ballast_forces_carry_the_load(case):
    track = wf.Track.case_a() if case == "a" else wf.Track.case_b()
    r = static_supports(track)
    assert r.pad_force.shape == (2, track.n_bays, r.time.size)
    assert r.ballast_force.shape == (track.n_bays, r.time.size)
    np.testing.assert_allclose(
        r.sleeper_position, (np.arange(track.n_bays) + 0.5) * track.sleeper_spacing
    )
    pads, ballast = r.pad_force[:, :, 0], r.ballast_force[:, 0]
    # Each rail's pads carry its wheel's load (the rail modes' truncation leaves 1e-5) and each
    # sleeper's ballast carries its two pads.
    np.testing.assert_allclose(pads.sum(axis=1), r.static_force, rtol=3e-5)
    np.testing.assert_allclose(ballast, pads.sum(axis=0), rtol=1e-9, atol=1e-6)
    # Against the independent finite-element track: pad by pad.
    xc = r.settings["start_position"]
    fe = fe_static(track, [(0, xc, r.static_force[0]), (1, xc, r.static_force[1])]).pad_forces
    np.testing.assert_allclose(pads, fe, rtol=0, atol=1e-2 * np.abs(fe).max())


def test_the_load_balance_converges_with_the_rail_modes():
    base = wf.Track.case_a()
    errors = []
    for hz in (2500.0, 5000.0, 10000.0):
        r = static_supports(dataclasses.replace(base, rail_max_frequency=hz))
        errors.append(abs(r.pad_force[0, :, 0].sum() / r.static_force[0] - 1))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-6, errors


def test_pads_under_a_passing_flat_and_the_dataset():
    out = wf.Output(fields=BOTH)
    r = wf.simulate(wf.Track.case_a(), None, wf.FreshFlat(length=0.05), speed_kmh=50, output=out)
    # The impact (the contact force 2.4 times its static value) raises the force of the pad
    # nearest the flat's meeting point by 31 % (the rail spreads and filters it).
    x_flat = r.settings["flat_rail_position"]
    near = np.argmin(np.abs(r.sleeper_position - x_flat))
    assert r.pad_force[0, near].max() > 1.2 * r.pad_force[0, near, 0]
    assert r.pad_force[0, near].max() < r.peak_force
    ds = r.to_xarray()
    assert ds["pad_force"].dims == ("rail", "sleeper", "time")
    assert ds["pad_force"].attrs["units"] == "N"
    assert ds.coords["sleeper_position"].attrs["units"] == "m"
    plain = wf.simulate(wf.Track.case_a(), None, wf.FreshFlat(length=0.05), speed_kmh=50)
    assert plain.pad_force is None and "pad_force" not in plain.to_xarray()
    np.testing.assert_array_equal(plain.contact_force, r.contact_force)


def test_track_output_names_are_checked():
    with pytest.raises(ValueError, match="Output.fields: got 'rail_bending'"):
        wf.Output(fields=("rail_bending",))


def test_command_line_writes_pad_forces_to_netcdf(tmp_path, capsys):
    out = tmp_path / "run.nc"
    argv = ["simulate", "--speed", "50", "--outputs", "pad_force,ballast_force", "--out"]
    assert main([*argv, str(out)]) == 0, capsys.readouterr().err
    ds = xr.open_dataset(out, engine="scipy")
    assert ds["pad_force"].shape[0] == 2 and "ballast_force" in ds
    assert main([*argv, str(tmp_path / "run.csv")]) != 0
    err = capsys.readouterr().err
    assert "--outputs" in err and ".nc or .npz" in err
    assert not (tmp_path / "run.csv").exists()


def test_track_outputs_with_the_in_loop_kalker_contact():
    # The Kalker law samples on a second thread: the track outputs are evaluated there too, and
    # the run itself is unchanged by them.
    flat = wf.FreshFlat(length=0.05)
    out = wf.Output(fields=("pad_force",))
    with_pads = wf.simulate(
        wf.Track.case_a(), None, flat, speed_kmh=50, contact="kalker", output=out
    )
    plain = wf.simulate(wf.Track.case_a(), None, flat, speed_kmh=50, contact="kalker")
    np.testing.assert_array_equal(with_pads.contact_force, plain.contact_force)
    assert with_pads.pad_force.shape == (2, 40, plain.time.size)
    assert with_pads.ballast_force is None
    np.testing.assert_allclose(
        with_pads.pad_force[:, :, 0].sum(axis=1), plain.static_force, rtol=3e-5
    )
