"""Rail and sleeper bending, rail shear and the vehicle's accelerations as track outputs.

The static rail moment is checked against an independent static solution written here: the
simply supported Timoshenko rail on discrete elastic supports (closed-form flexibilities, no
modes), each rail seat a railpad in series with a rigid sleeper's share of the ballast. The
sleeper moment of a stiff sleeper is checked against the statics of a rigid beam on its ballast
points; accelerations against the second difference of the displacements.
"""

from __future__ import annotations

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs.dynamics import Output, Sleeper, Track, Vehicle, simulate

STATIC = Output(time_before=0.0, time_after=0.0002)


def _static(track, fields, positions=(), vehicle=None):
    out = Output(time_before=0.0, time_after=0.0002, fields=fields, rail_positions=positions)
    return simulate(track, vehicle, None, speed_kmh=50, output=out)


def _ss_flexibility(rail, length, x, a):
    """Deflection of the simply supported Timoshenko beam at x per unit load at a."""
    lo, hi = np.minimum(x, a), np.maximum(x, a)
    b = length - hi
    ei = rail.young * rail.inertia
    kga = rail.shear_coefficient * rail.shear_modulus * rail.area
    return b * lo * (length**2 - b**2 - lo**2) / (6 * ei * length) + lo * b / (kga * length)


def _ss_moment(length, x, a):
    lo, hi = np.minimum(x, a), np.maximum(x, a)
    return lo * (length - hi) / length


def _discrete_supports(track, x, a, q):
    """Pad forces, rail moments and deflections at x of one rail under the load q at a."""
    n, spacing = track.n_bays, track.sleeper_spacing
    xs = _sleeper_positions(track)
    length = n * spacing
    k = 1.0 / (1.0 / track.railpad.stiffness + 1.0 / track.ballast.stiffness)
    # u_j = g(x_j, a) Q - sum_i g(x_j, x_i) P_i and P_j = k u_j (symmetric loading).
    g = _ss_flexibility(track.rail, length, xs[:, None], xs[None, :])
    ga = _ss_flexibility(track.rail, length, xs, a)
    p = np.linalg.solve(np.eye(xs.size) / k + g, ga * q)
    m = q * _ss_moment(length, x, a) - _ss_moment(length, x[:, None], xs[None, :]) @ p
    u = q * _ss_flexibility(track.rail, length, x, a) - (
        _ss_flexibility(track.rail, length, x[:, None], xs[None, :]) @ p
    )
    return p, m, u


def _sleeper_positions(track):
    r = _static(track, ("ballast_force",))
    return r.sleeper_position


def test_static_rail_moment_equals_a_beam_on_discrete_supports():
    x = np.array([11.7, 11.9, 12.0, 12.1, 12.3, 12.6, 13.2])
    errors = []
    for fmax in (5000.0, 12000.0):
        track = Track(sleeper=Sleeper(model="rigid"), rail_max_frequency=fmax)
        r = _static(track, ("rail_moment", "rail_deflection", "pad_force"), tuple(x))
        p, m, u = _discrete_supports(track, x, r.settings["start_position"], r.static_force[0])
        errors.append(
            (
                np.abs(r.pad_force[0, :, 0] - p).max() / p.max(),
                np.abs(r.rail_moment[0, :, 0] - m).max() / m.max(),
                np.abs(r.rail_deflection[0, :, 0] - u).max() / u.max(),
            )
        )
        # Both rails alike; the largest moment under the wheel, sagging.
        np.testing.assert_allclose(r.rail_moment[1], r.rail_moment[0])
        assert r.rail_moment[0, 3, 0] > 1e4
    # The model's pads read the modal rail deflection (the truncated modes' share under their
    # own load is left out): within 1 % at the default 5 kHz of modes, closer with more.
    assert max(errors[0]) < 1e-2, errors
    assert all(e1 < e0 for e0, e1 in zip(*errors, strict=True)), errors


def test_shear_is_the_slope_of_the_moment():
    # In statics V = dM/dx exactly (in motion the rotary inertia adds rho I psi_tt).
    x = np.array([11.95, 12.0, 12.05, 12.25, 12.3, 12.35])
    r = _static(Track(), ("rail_moment", "rail_shear", "pad_force"), tuple(x))
    m, v = r.rail_moment[0, :, 0], r.rail_shear[0, :, 0]
    assert abs(v[1]) > 1e4
    assert (m[2] - m[0]) / 0.1 == pytest.approx(v[1], rel=1e-9)
    assert (m[5] - m[3]) / 0.1 == pytest.approx(0.5 * (v[3] + v[5]), rel=1e-9)
    # Across the sleeper (12.3 m) the shear jumps by the pad force.
    j = int(np.argmin(np.abs(r.sleeper_position - 12.3)))
    assert v[5] - v[3] == pytest.approx(r.pad_force[0, j, 0], rel=1e-6)


@pytest.mark.parametrize("field", ["rail_moment", "sleeper_moment"])
def test_moments_converge_with_the_mode_count(field):
    # The peak moment under the impact from the default mode counts (5 kHz of rail modes,
    # 3 kHz of sleeper modes) against twice and four times as many (benches/moment_study.py
    # gives the full tables): both within 0.5 % of the finest (the rail's peak at the sleeper
    # settles by +-0.3 %, not monotonically).
    flat = wf.FreshFlat(0.05)
    peaks = []
    for scale in (1.0, 2.0, 4.0):
        track = Track(
            rail_max_frequency=5000.0 * scale, sleeper=Sleeper(max_frequency=3000.0 * scale)
        )
        positions = ("sleeper",) if field.startswith("rail") else ()
        out = Output(fields=(field,), rail_positions=positions)
        r = simulate(track, None, flat, speed_kmh=50, output=out)
        peaks.append(np.abs(getattr(r, field)).max())
    assert abs(peaks[0] - peaks[2]) < 5e-3 * peaks[2], peaks
    assert abs(peaks[1] - peaks[2]) < 5e-3 * peaks[2], peaks


def test_stiff_sleeper_moment_is_the_rigid_beams_statics():
    track = Track(sleeper=Sleeper(young=1e14, shear_modulus=1e14 / 14))
    r = _static(track, ("sleeper_moment", "pad_force", "ballast_force"))
    j = int(np.argmax(r.pad_force[0, :, 0]))
    p = r.pad_force[:, j, 0]
    n = track.ballast.n_points
    length, gauge = track.sleeper.length, track.gauge
    seats = np.array([(length - gauge) / 2, (length + gauge) / 2])
    points = (np.arange(n) + 0.5) * length / n
    b = np.full(n, p.sum() / n)  # a rigid sleeper under symmetric load: uniform heave

    def moment(x):
        left = points < x
        return np.sum(b[left] * (x - points[left])) - np.sum(p[seats < x] * (x - seats[seats < x]))

    ref = [moment(seats[0]), moment(length / 2), moment(seats[1])]
    np.testing.assert_allclose(r.sleeper_moment[j, :, 0], ref, rtol=2e-3)
    assert r.ballast_force[j, 0] == pytest.approx(p.sum(), rel=1e-9)


def test_sleeper_seat_deflection_is_the_rail_minus_the_pad():
    # Seat = rail - pad compression; the rail output carries the truncated modes' share under
    # the pad's own load, which the model's pad force leaves out: the gap closes with the modes.
    gaps = []
    for fmax in (5000.0, 12000.0):
        track = Track(rail_max_frequency=fmax)
        r = _static(track, ("sleeper_deflection", "pad_force", "rail_deflection"), ("sleeper",))
        j = int(np.argmin(np.abs(r.sleeper_position - r.rail_position[0])))
        seat = r.sleeper_deflection[j, 0, 0]
        pad = r.pad_force[0, j, 0] / track.railpad.stiffness
        gaps.append(abs(seat - (r.rail_deflection[0, 0, 0] - pad)) / seat)
        # A symmetric sleeper under symmetric load: equal seats.
        assert r.sleeper_deflection[j, 2, 0] == pytest.approx(seat, rel=1e-9)
    assert gaps[1] < 0.5 * gaps[0]
    assert gaps[1] < 5e-3


def test_accelerations_are_the_second_difference_of_the_displacements():
    flat = wf.FreshFlat(0.05)
    out = Output(fields=("wheel_acceleration", "axle_box_acceleration"), output_step=2e-6)
    r = simulate(Track(), None, flat, speed_kmh=50, output=out)
    dt = r.time[1] - r.time[0]
    w = r.wheel_displacement
    fd = (w[:, 2:] - 2 * w[:, 1:-1] + w[:, :-2]) / dt**2
    acc = r.wheel_acceleration[:, 1:-1]
    scale = np.sqrt(np.mean(acc**2))
    assert scale > 10.0
    assert np.sqrt(np.mean((fd - acc) ** 2)) < 1e-2 * scale
    # The axle box of the default vehicle is at the primary springs: bounce + a_s roll.
    v = Vehicle()
    z = 0.5 * (r.wheel_acceleration[0] + r.wheel_acceleration[1])
    roll = (r.wheel_acceleration[0] - r.wheel_acceleration[1]) / (2 * v.contact_half_spacing)
    np.testing.assert_allclose(
        r.axle_box_acceleration[0], z + v.suspension_half_spacing * roll, atol=1e-9 * scale
    )


def test_bad_output_requests_are_named():
    with pytest.raises(ValueError, match="rail output position"):
        _static(Track(), ("rail_moment",), (100.0,))
    with pytest.raises(ValueError, match="rail_positions"):
        Output(rail_positions=(12.0,))  # fine alone ...
        _static(Track(), ("pad_force",), (12.0,))  # ... but not without a rail field
    with pytest.raises(ValueError, match="flexible sleeper"):
        _static(Track(sleeper=Sleeper(model="rigid")), ("sleeper_moment",))
    m = Vehicle().system_matrices()
    user = Vehicle.from_matrices(
        m["mass"], m["damping"], m["stiffness"], m["force"], m["wheel_map"]
    )
    with pytest.raises(ValueError, match="axle_box_map"):
        _static(Track(), ("axle_box_acceleration",), vehicle=user)
    with pytest.raises(ValueError, match="Output.fields"):
        Output(fields=("rail_bending",))


def test_outputs_in_the_dataset_and_on_the_command_line(tmp_path):
    xr = pytest.importorskip("xarray")
    r = _static(Track(), ("rail_moment", "sleeper_moment", "axle_box_acceleration"), (12.0,))
    ds = r.to_xarray()
    assert ds["rail_moment"].dims == ("rail", "rail_position", "time")
    assert ds["rail_moment"].attrs["units"] == "N m"
    assert list(ds["sleeper_point"].values) == ["left_seat", "centre", "right_seat"]
    assert ds["axle_box_acceleration"].dims == ("wheel", "time")
    from wheelflat_rs.cli import main

    out = tmp_path / "run.nc"
    code = main(
        [
            "simulate",
            "--speed",
            "50",
            "--vehicle",
            "bogie",
            "--outputs",
            "pad_force,rail_moment",
            "--rail-positions",
            "12.0,sleeper",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    with xr.open_dataset(out) as ds:
        assert ds["rail_moment"].shape[:2] == (2, 2)
        assert ds["contact_force"].shape[0] == 4
        assert float(np.abs(ds["rail_moment"]).max()) > 1e4
