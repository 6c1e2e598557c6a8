"""Vehicles on several wheelsets: every wheel on the same modal track.

The static checks use two independent wheelsets (block-diagonal matrices) at a distance ``d``:
the rail under one wheel then carries the other's share, which superposes (the track is linear),
is reciprocal (Maxwell-Betti: the deflection under wheel 1 per unit force at wheel 2 equals that
under wheel 2 per unit force at wheel 1) and decays with distance as on an elastic foundation.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
import wheelflat_rs as wf
from scipy.linalg import block_diag
from wheelflat_rs.dynamics import Output, Track, Vehicle, simulate
from wheelflat_rs.vehicles import Bogie, FullCar

X_FLAT = 12.3
SHORT = Output(time_before=0.0, time_after=0.001)


def two_wheelsets(q1: float, q2: float, d: float) -> Vehicle:
    """Two independent default wheelsets (static wheel loads q1, q2), the second d behind."""
    a, b = (Vehicle(static_load=q).system_matrices() for q in (q1, q2))
    mats = [block_diag(a[k], b[k]) for k in ("mass", "damping", "stiffness", "wheel_map")]
    force = np.concatenate([a["force"], b["force"]])
    return Vehicle.from_matrices(mats[0], mats[1], mats[2], force, mats[3], axle_offsets=[0.0, d])


def static_rail(vehicle, x_flat: float) -> np.ndarray:
    r = simulate(Track(), vehicle, None, speed_kmh=50, flat_position=x_flat, output=SHORT)
    return r.static_rail_displacement, r.static_force


def test_static_forces_equal_the_static_loads():
    _, f = static_rail(two_wheelsets(80e3, 120e3, 2.5), X_FLAT)
    np.testing.assert_allclose(f, [80e3, 80e3, 120e3, 120e3], rtol=1e-3)
    _, f = static_rail(Bogie(static_load=90e3), X_FLAT)
    np.testing.assert_allclose(f, np.full(4, 90e3), rtol=1e-3)


@pytest.mark.parametrize("d", [1.0, 2.5])
def test_rail_deflection_superposes_and_is_reciprocal(d):
    q1, q2 = 80e3, 120e3
    u, _ = static_rail(two_wheelsets(q1, q2, d), X_FLAT)
    u1, _ = static_rail(Vehicle(static_load=q1), X_FLAT)
    u2, _ = static_rail(Vehicle(static_load=q2), X_FLAT - d)
    g11, g22 = u1[0] / q1, u2[0] / q2
    # The share of the other wheel in each wheel's deflection (superposition).
    g12 = (u[0] - g11 * q1) / q2
    g21 = (u[2] - g22 * q2) / q1
    assert g12 == pytest.approx(g21, rel=1e-6)
    # Left and right rails carry the same: the right wheels see the same.
    assert u[1] == pytest.approx(u[0], rel=1e-9)
    # Beam on an elastic foundation fitted to the point flexibility: g11 = 1 / (8 EI beta^3),
    # the deflection at distance d in ratio exp(-beta d) (cos beta d + sin beta d).
    rail = Track().rail
    beta = (1.0 / (8.0 * rail.young * rail.inertia * g11)) ** (1.0 / 3.0)
    bd = beta * d
    bef = math.exp(-bd) * (math.cos(bd) + math.sin(bd))
    ratio = g12 / g11
    assert np.sign(ratio) == np.sign(bef)
    assert ratio == pytest.approx(bef, rel=0.2), (ratio, bef)


def test_bogie_with_perfect_wheels_stays_near_its_static_load():
    # Rolling over discrete sleepers varies the load a little (parametric excitation), as
    # for one wheelset: the leading wheels as the single wheelset's, within 0.5 kN.
    r = simulate(Track(), Bogie(), None, speed_kmh=50, output=SHORT)
    one = simulate(Track(), None, None, speed_kmh=50, output=SHORT)
    f = r.contact_force
    assert f.shape[0] == 4
    np.testing.assert_array_equal(f[:, 0], r.static_force)
    np.testing.assert_allclose(f, 100e3, rtol=1e-2)
    np.testing.assert_allclose(f[0], one.contact_force[0], atol=500.0)


def test_trailing_wheel_feels_the_leading_wheels_flat():
    flat = wf.FreshFlat(0.05)
    out = Output(time_before=0.002, time_after=0.02)
    r = simulate(Track(), Bogie(), flat, speed_kmh=50, output=out)
    single = simulate(Track(), None, flat, speed_kmh=50, output=out)
    # The flat wheel's impact is close to the single wheelset's (a bogie frame above it, the
    # neighbours 2.5 m away): within 2 %.
    assert r.peak_force == pytest.approx(single.peak_force, rel=0.02)
    lead, trail = r.contact_force[0], r.contact_force[2]
    assert np.ptp(lead) > 1e5
    # The same bogie with perfect wheels from the same start position.
    v = r.settings["speed"]
    x_ref = r.settings["start_position"] + v * out.time_before
    ref = simulate(Track(), Bogie(), None, speed_kmh=50, output=out, flat_position=x_ref)
    assert ref.settings["start_position"] == pytest.approx(r.settings["start_position"])
    n = ref.time.size
    ref_trail = ref.contact_force[2]
    # Before the flat reaches the leading contact nothing differs.
    ahead = r.flat_position[:n] > flat.length / 2 + 1e-4
    assert ahead.sum() > 50
    np.testing.assert_allclose(trail[:n][ahead], ref_trail[ahead], atol=1.0)
    # After it, the trailing wheel responds, through the rail and the bogie frame.
    dev = np.abs(trail[:n] - ref_trail).max()
    assert dev > 1e4, dev


def test_flat_on_a_trailing_wheel_is_timed_at_its_own_contact():
    flat = wf.FreshFlat(0.05)
    lead = simulate(Track(), Bogie(), flat, speed_kmh=50)
    trail = simulate(Track(), Bogie(), flat, speed_kmh=50, flat_wheel=(1, "left"))
    assert trail.settings["flat_wheel"] == 2
    assert trail.peak_force == pytest.approx(lead.peak_force, rel=0.02)
    assert trail.peak_time_from_flat == pytest.approx(lead.peak_time_from_flat, abs=2e-4)
    # The flat passes at the same time from the start, and the flat wheel is the trailing one.
    assert trail.flat_time == pytest.approx(lead.flat_time, rel=1e-9)
    assert np.argmax(trail.contact_force.max(axis=1)) == 2
    assert trail.force is trail.contact_force[2] or np.array_equal(
        trail.force, trail.contact_force[2]
    )


def test_both_wheels_of_a_wheelset_of_a_bogie():
    flat = wf.FreshFlat(0.05)
    r = simulate(Track(), Bogie(), flat, speed_kmh=50, flat_wheel=(1, "both"))
    np.testing.assert_allclose(r.contact_force[2], r.contact_force[3], rtol=1e-9, atol=1e-6)
    assert r.contact_force[2].max() > 2e5 > r.contact_force[0].max()


def test_full_car_needs_a_track_long_enough():
    with pytest.raises(ValueError, match="run window.*lengthen the track"):
        simulate(Track(), FullCar(), wf.FreshFlat(0.05), speed_kmh=50)
    long = Track(n_bays=60)
    r = simulate(long, FullCar(), None, speed_kmh=50, flat_position=24.0, output=SHORT)
    assert r.contact_force.shape[0] == 8
    np.testing.assert_allclose(r.static_force, 100e3, rtol=1e-3)


def test_vehicle_matrices_are_what_the_module_says():
    v = Bogie().to_vehicle()
    m = v.system_matrices()
    assert m["mass"].shape == (8, 8)
    np.testing.assert_array_equal(m["axle_offsets"], [0.0, 2.5])
    # Total weight plus the body force carry four wheels of 100 kN.
    assert m["force"].sum() == pytest.approx(4 * 100e3)
    # Stiffness symmetric, and a rigid bounce of everything stretches no spring.
    k = m["stiffness"]
    np.testing.assert_allclose(k, k.T)
    bounce = np.zeros(8)
    bounce[[0, 2, 4, 7]] = 1.0
    np.testing.assert_allclose(k @ bounce, 0.0, atol=1e-6)
    fc = FullCar().to_vehicle()
    np.testing.assert_allclose(fc.axle_offsets, [0.0, 2.5, 17.5, 20.0])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"axles_per_bogie": 0}, "axles_per_bogie"),
        ({"axles_per_bogie": 1}, "from 2 to 4"),
        ({"axle_spacing": -1.0}, "axle_spacing"),
        ({"static_load": 1e3}, "static_load"),
        ({"primary_damping": float("nan")}, "primary_damping"),
    ],
)
def test_bad_bogies_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Bogie(**kwargs).to_vehicle()


def test_bad_axle_offsets_and_flat_wheels():
    a = Vehicle().system_matrices()
    with pytest.raises(ValueError, match="axle_offsets"):
        Vehicle.from_matrices(
            a["mass"], a["damping"], a["stiffness"], a["force"], a["wheel_map"], [0.5]
        )
    with pytest.raises(ValueError, match="two wheels per wheelset"):
        Vehicle.from_matrices(
            a["mass"], a["damping"], a["stiffness"], a["force"], a["wheel_map"], [0.0, 1.0]
        )
    with pytest.raises(ValueError, match="flat_wheel"):
        simulate(Track(), Bogie(), wf.FreshFlat(0.05), speed_kmh=50, flat_wheel=(2, "left"))
    with pytest.raises(ValueError, match="flat_wheel"):
        simulate(Track(), None, wf.FreshFlat(0.05), speed_kmh=50, flat_wheel=(1, "left"))


def test_bogie_result_as_xarray():
    pytest.importorskip("xarray")
    r = simulate(Track(), Bogie(), None, speed_kmh=50, output=SHORT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        ds = r.to_xarray()
    assert list(ds["wheel"].values) == ["w0_left", "w0_right", "w1_left", "w1_right"]
    np.testing.assert_array_equal(ds["axle_offset"].values, [0.0, 0.0, 2.5, 2.5])
    assert ds["contact_force"].shape == (4, r.time.size)


def test_case_file_names_the_vehicle_kind(tmp_path, capsys):
    from wheelflat_rs import vehicles
    from wheelflat_rs.cli import main

    b = Bogie(axle_spacing=2.6, static_load=95e3)
    text = vehicles.to_toml(b)
    assert vehicles.from_toml_string(text) == b
    assert isinstance(vehicles.from_toml_string("[vehicle]\nstatic_load = 9e4\n"), Vehicle)
    with pytest.raises(ValueError, match="vehicle.kind"):
        vehicles.from_toml_string('[vehicle]\nkind = "tram"\n')
    with pytest.raises(ValueError, match="unknown key vehicle.'sprung_mass' for kind 'bogie'"):
        vehicles.from_toml_string('[vehicle]\nkind = "bogie"\nsprung_mass = 1.0\n')
    case = tmp_path / "case.toml"
    case.write_text(Track().to_toml() + "\n" + text, encoding="utf-8")
    out = tmp_path / "run.csv"
    assert main(["simulate", "--case", str(case), "--speed", "40", "--out", str(out)]) == 0
    header = out.read_text(encoding="utf-8").splitlines()[0]
    assert "force_w1_right_kN" in header
    first = out.read_text(encoding="utf-8").splitlines()[1].split(",")
    assert float(first[header.split(",").index("force_w1_left_kN")]) == pytest.approx(95.0)
    # --vehicle wheelset over the file's bogie keeps its static load.
    assert (
        main(
            [
                "simulate",
                "--case",
                str(case),
                "--speed",
                "40",
                "--vehicle",
                "wheelset",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert "force_w1_left_kN" not in out.read_text(encoding="utf-8").splitlines()[0]
    capsys.readouterr()


def _suspension_energy(v, w, wheelsets, bogies, body_pitch):
    """Elastic energy of the suspension at displacements ``w`` (the module's DOF order), written
    from its description: a primary spring over each axle box between the wheelset point and
    the frame point above it, a secondary one per side between the frame and the body."""
    e = 0.0
    na_b = v.axles_per_bogie
    for bi, xc in enumerate(bogies):
        fz, fb, fr = (w[2 * wheelsets + 3 * bi + k] for k in range(3))
        for i in range(na_b):
            a = bi * na_b + i
            xi = v.axle_spacing * ((na_b - 1) / 2 - i)  # forward of the frame centre
            for y in (v.primary_half_spacing, -v.primary_half_spacing):
                stretch = (w[2 * a] + y * w[2 * a + 1]) - (fz + xi * fb + y * fr)
                e += 0.5 * v.primary_stiffness * stretch**2
        zc = w[2 * wheelsets + 3 * len(bogies)]
        bc = w[2 * wheelsets + 3 * len(bogies) + 1] if body_pitch else 0.0
        for y in (v.secondary_half_spacing, -v.secondary_half_spacing):
            stretch = (fz + y * fr) - (zc + xc * bc)
            e += 0.5 * v.secondary_stiffness * stretch**2
    return e


@pytest.mark.parametrize(
    "vehicle, bogies, pitch",
    [
        (Bogie(axles_per_bogie=3, axle_spacing=2.1, primary_half_spacing=1.05,
               secondary_half_spacing=0.9, primary_stiffness=1.3e6, secondary_stiffness=0.35e6,
               primary_damping=11e3, secondary_damping=23e3), [0.0], False),
        (FullCar(primary_half_spacing=1.05, secondary_half_spacing=0.9), [8.75, -8.75], True),
    ],
)  # fmt: skip
def test_suspension_matrices_are_the_energy_hessian(vehicle, bogies, pitch):
    # K is the Hessian of the suspension's energy (central differences are exact on a
    # quadratic); the dampers share the springs' geometry, so C = K * (c / k) spring by spring:
    # checked through the same energy with the damping constants.
    mats = vehicle.to_vehicle().system_matrices()
    n = mats["stiffness"].shape[0]
    wheelsets = mats["wheel_map"].shape[0] // 2
    energy = lambda w: _suspension_energy(vehicle, w, wheelsets, bogies, pitch)  # noqa: E731
    damped = dataclasses.replace(
        vehicle,
        primary_stiffness=vehicle.primary_damping,
        secondary_stiffness=vehicle.secondary_damping,
    )
    dissipation = lambda w: _suspension_energy(damped, w, wheelsets, bogies, pitch)  # noqa: E731
    eye = np.eye(n)
    for fn, got in ((energy, mats["stiffness"]), (dissipation, mats["damping"])):
        hess = np.array(
            [
                [
                    (fn(eye[i] + eye[j]) - fn(eye[i] - eye[j]) - fn(-eye[i] + eye[j])
                     + fn(-eye[i] - eye[j])) / 4.0
                    for j in range(n)
                ]
                for i in range(n)
            ]
        )  # fmt: skip
        np.testing.assert_allclose(got, hess, rtol=1e-12, atol=1e-9 * np.abs(hess).max())
    # The axle boxes sit over the primary springs: bounce plus a_p times roll.
    boxes = np.asarray(vehicle.to_vehicle().matrices["axle_box_map"])
    for a in range(wheelsets):
        np.testing.assert_array_equal(boxes[2 * a, 2 * a : 2 * a + 2], [1.0, 1.05])
        np.testing.assert_array_equal(boxes[2 * a + 1, 2 * a : 2 * a + 2], [1.0, -1.05])
    assert np.count_nonzero(boxes) == 4 * wheelsets


def test_a_static_load_below_the_weight_names_the_weight_per_wheel():
    v = Bogie(static_load=1e3)
    weight = v.gravity * (2 * v.wheelset_mass + v.frame_mass + v.body_mass) / 4
    with pytest.raises(ValueError, match=f"each wheel carries, {weight:.6g} N"):
        v.to_vehicle()


def test_a_sweep_row_names_its_vehicle():
    track = Track()
    rows = {
        name: wf.sweep(track, v, wf.FreshFlat(0.05), [80], workers=1, progress=False)
        for name, v in (("none", None), ("bogie", Bogie()), ("params", Vehicle.default()))
    }
    assert rows["none"]["vehicle"].item() == "wheelset"
    assert rows["params"]["vehicle"].item() == "wheelset"
    assert rows["bogie"]["vehicle"].item() == "bogie"
    # The bogie as its matrices: a vehicle of the user's matrices.
    own = wf.sweep(track, Bogie().to_vehicle(), wf.FreshFlat(0.05), [80], workers=1)
    assert own["vehicle"].item() == "matrices"
    assert own["peak_force"].item() == rows["bogie"]["peak_force"].item()
