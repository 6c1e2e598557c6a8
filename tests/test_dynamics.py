"""Runs of the coupled model: equilibrium, integrators, physics, contact laws and bad input."""

import dataclasses
import math

import numpy as np
import pandas as pd
import pytest
import wheelflat_rs as wf


class FreshFlat:
    """Fresh flat of chord Lo on a wheel of radius R: r(s) = (Lo/2 - |s|)^2 / (2R)."""

    def __init__(self, length=0.05, wheel_radius=0.5):
        self.length = length
        self.wheel_radius = wheel_radius

    def irregularity(self, s):
        s = np.asarray(s, dtype=float)
        return np.where(
            np.abs(s) < 0.5 * self.length,
            (0.5 * self.length - np.abs(s)) ** 2 / (2 * self.wheel_radius),
            0.0,
        )


class CosineDip:
    """A smooth dip r(s) = d/2 (1 + cos(2 pi s / L)) for |s| < L/2 (no kink anywhere)."""

    def __init__(self, depth=0.2e-3, length=0.2):
        self.depth, self.length = depth, length

    def irregularity(self, s):
        s = np.asarray(s, dtype=float)
        return np.where(
            np.abs(s) < 0.5 * self.length,
            0.5 * self.depth * (1 + np.cos(2 * np.pi * s / self.length)),
            0.0,
        )


@pytest.fixture(scope="module")
def case_a():
    return wf.Track.case_a()


def test_perfect_wheel_stays_at_equilibrium(case_a):
    r = wf.simulate(
        case_a, None, None, speed_kmh=80, output=wf.Output(time_before=0.0, time_after=0.03)
    )
    f = r.contact_force
    np.testing.assert_allclose(r.static_force, 100e3, rtol=1e-9)
    # The run starts at rest: the first samples stay at the static force.
    assert abs(f[0, 0] - 100e3) < 1.0
    # Afterwards only the sleeper-passing ripple remains (a few per cent).
    assert np.max(np.abs(f - 100e3)) < 0.05 * 100e3
    assert r.lost_contact == []
    # Both wheels see the same thing on a symmetric track.
    np.testing.assert_allclose(f[0], f[1], rtol=1e-9)


def test_fresh_flat_impact_and_loss_of_contact(case_a):
    slow = wf.simulate(case_a, None, FreshFlat(), speed_kmh=20)
    fast = wf.simulate(case_a, None, FreshFlat(), speed_kmh=100)
    assert slow.lost_contact == []
    assert fast.lost_contact and all(w == 0 for (w, _, _) in fast.lost_contact)
    assert fast.peak_force > slow.peak_force > 100e3
    assert fast.peak_force > 2.5 * 100e3
    # Contact is lost while the wheel is still over the flat, and the impact follows it.
    (_, t0, t1) = fast.lost_contact[0]
    s0 = np.interp(t0, fast.time, fast.flat_position)
    assert abs(s0) < 0.5 * 0.05
    assert fast.peak_time > t1
    # Force is never negative; the wheel without the flat never leaves the rail.
    assert np.min(fast.contact_force) >= 0.0
    assert np.min(fast.contact_force[1]) > 50e3


def test_flat_on_right_wheel_is_mirror_image(case_a):
    left = wf.simulate(case_a, None, FreshFlat(), speed_kmh=60, integrator=wf.Integrator(rtol=1e-8))
    right = wf.simulate(
        case_a,
        None,
        FreshFlat(),
        speed_kmh=60,
        flat_wheel="right",
        integrator=wf.Integrator(rtol=1e-8),
    )
    # Equal to the integration tolerance (the two runs take different step sequences).
    tol = 1e-4 * left.peak_force
    np.testing.assert_allclose(right.contact_force[1], left.contact_force[0], atol=tol)
    np.testing.assert_allclose(right.contact_force[0], left.contact_force[1], atol=tol)
    # The roll of the wheelset couples the wheels: the other wheel feels the impact.
    assert np.ptp(left.contact_force[1]) > 1e3


@pytest.mark.slow
def test_low_speed_is_quasi_static(case_a):
    """At very low speed the force stays at the static load and the wheel follows r(s)."""
    dip = CosineDip()
    devs = []
    # Tight tolerances: over these long runs the default ones leave an integration noise of
    # some tens of newtons, the size of the increments compared here.
    for v in (2.0, 1.0):
        r = wf.simulate(
            case_a,
            None,
            dip,
            speed_kmh=v,
            integrator=wf.Integrator(rtol=1e-8, atol=1e-12),
            output=wf.Output(time_before=0.0, time_after=0.0, output_step=1e-3),
        )
        f = r.contact_force[0]
        devs.append(np.max(np.abs(f - r.static_force[0])))
        rel_wheel = (r.wheel_displacement[0] - r.static_wheel_displacement[0]) - (
            r.rail_displacement[0] - r.static_rail_displacement[0]
        )
        np.testing.assert_allclose(rel_wheel, r.irregularity, atol=0.02 * dip.depth)
    # The dynamic increment vanishes with the speed: halving v cuts it by more than 30 %.
    assert devs[1] < 0.7 * devs[0], devs
    assert devs[0] < 0.01 * 100e3


def test_rk4_and_rk45_agree_on_flat_run(case_a):
    a = wf.simulate(
        case_a, None, FreshFlat(), speed_kmh=70, integrator=wf.Integrator(method="rk45", rtol=1e-7)
    )
    b = wf.simulate(case_a, None, FreshFlat(), speed_kmh=70, integrator="rk4")
    assert b.settings["step"] > 0
    assert a.peak_force == pytest.approx(b.peak_force, rel=5e-3)
    assert np.max(np.abs(a.contact_force - b.contact_force)) < 0.01 * a.peak_force


def test_rk45_tolerance_convergence(case_a):
    ref = wf.simulate(
        case_a,
        None,
        FreshFlat(),
        speed_kmh=70,
        integrator=wf.Integrator(rtol=1e-9, atol=1e-13, max_step=2e-5),
    )
    errs = []
    for rtol in (1e-3, 1e-6):
        r = wf.simulate(
            case_a,
            None,
            FreshFlat(),
            speed_kmh=70,
            integrator=wf.Integrator(rtol=rtol, atol=rtol * 1e-6),
        )
        errs.append(np.max(np.abs(r.contact_force - ref.contact_force)) / ref.peak_force)
    assert errs[1] < errs[0]
    assert errs[1] < 2e-3, errs


def test_rk4_step_must_resolve_highest_mode(case_a):
    with pytest.raises(ValueError, match="step"):
        wf.simulate(
            case_a,
            None,
            FreshFlat(),
            speed_kmh=50,
            integrator=wf.Integrator(method="rk4", step=1e-4),
        )


def test_hertz_constant_value():
    assert wf.hertz_constant(0.5, 0.3) == pytest.approx(9.626e10, rel=1e-3)


class PowerTable:
    """A contact table object as the table builder provides it (duck-typed)."""

    def __init__(self, positions, k, a):
        self.positions = np.asarray(positions)
        self._k, self._a = np.asarray(k), np.asarray(a)

    def fit(self):
        return self._k, self._a


def test_table_contact_matches_hertz_away_from_flat(case_a):
    kh = wf.hertz_constant()
    s = np.linspace(-0.06, 0.06, 61)
    hertz_like = PowerTable(s, np.full_like(s, kh), np.full_like(s, 1.5))
    h = wf.simulate(case_a, None, FreshFlat(), speed_kmh=60)
    t = wf.simulate(case_a, None, FreshFlat(), speed_kmh=60, contact=wf.TableContact(hertz_like))
    np.testing.assert_allclose(t.contact_force, h.contact_force, rtol=1e-6, atol=1e-3)
    # A table softer on the flat changes the impact but not the approach to it.
    k = np.where(np.abs(s) < 0.025, 0.5 * kh, kh)
    soft = wf.simulate(
        case_a,
        None,
        FreshFlat(),
        speed_kmh=60,
        contact=wf.TableContact(PowerTable(s, k, np.full_like(s, 1.5))),
    )
    before = h.flat_position > 0.03
    np.testing.assert_allclose(soft.contact_force[:, before], h.contact_force[:, before], rtol=1e-6)
    assert soft.peak_force != pytest.approx(h.peak_force, rel=1e-3)


def test_table_interpolation_and_symmetric_half_table(case_a):
    kh = wf.hertz_constant()
    forces = np.geomspace(1e3, 1e6, 25)
    s = np.linspace(0.0, 0.06, 13)  # half table: mirrored to s < 0
    approach = np.tile((forces / kh) ** (2 / 3), (s.size, 1))
    table = {"positions": s, "forces": forces, "approach": approach}
    h = wf.simulate(case_a, None, FreshFlat(), speed_kmh=60)
    t = wf.simulate(case_a, None, FreshFlat(), speed_kmh=60, contact=wf.TableContact(table))
    np.testing.assert_allclose(t.contact_force, h.contact_force, rtol=1e-6, atol=1e-3)


def test_mode_count_convergence_of_peak(case_a):
    peaks = []
    for hz in (3000.0, 5000.0, 8000.0):
        t = dataclasses.replace(case_a, rail_max_frequency=hz)
        peaks.append(wf.simulate(t, None, FreshFlat(), speed_kmh=50).peak_force)
    assert abs(peaks[1] - peaks[2]) < abs(peaks[0] - peaks[2])
    assert peaks[1] == pytest.approx(peaks[2], rel=0.03), peaks


@pytest.mark.slow
def test_nonlinear_supports_run(case_a):
    t = dataclasses.replace(case_a)
    t.ballast = dataclasses.replace(case_a.ballast, law="tensionless")
    r = wf.simulate(t, None, FreshFlat(), speed_kmh=60, output=wf.Output(time_after=0.01))
    lin = wf.simulate(case_a, None, FreshFlat(), speed_kmh=60, output=wf.Output(time_after=0.01))
    assert r.static_force[0] == pytest.approx(100e3, rel=1e-8)
    # The ballast far from the wheel lifts off: the track is slightly softer statically.
    assert r.static_rail_displacement[0] >= lin.static_rail_displacement[0]
    assert r.peak_force == pytest.approx(lin.peak_force, rel=0.1)


@pytest.mark.parametrize("name", ["case_a", "case_b", "rigid"])
def test_pair_coordinates_equal_modal_coordinates(name):
    """With linear supports the sleepers are integrated in the coordinates of their damped
    modes on the ballast; a cubic ballast law with k3 = 0 (the same forces) takes the modal
    coordinates and the point-wise supports instead: the two runs agree to the tolerance."""
    track = wf.Track.case_b() if name == "case_b" else wf.Track.case_a()
    if name == "rigid":
        track.sleeper = dataclasses.replace(track.sleeper, model="rigid")
    assert track.model().arrays()["sleeper_pairs"] is not None
    modal = dataclasses.replace(track)
    modal.ballast = dataclasses.replace(track.ballast, law="cubic", k3=0.0)
    assert modal.model().arrays()["sleeper_pairs"] is None
    run = dict(
        speed_kmh=50,
        integrator=wf.Integrator(rtol=1e-9, atol=1e-13),
        output=wf.Output(time_after=0.01),
    )
    a = wf.simulate(track, None, FreshFlat(), **run)
    b = wf.simulate(modal, None, FreshFlat(), **run)
    assert a.static_force[0] == pytest.approx(b.static_force[0], rel=1e-9)
    assert a.static_rail_displacement[0] == pytest.approx(b.static_rail_displacement[0], rel=1e-9)
    np.testing.assert_allclose(a.contact_force, b.contact_force, atol=1e-5 * b.peak_force)
    # The sampled peak (the step-wise one depends on where each run's steps fall).
    assert a.contact_force[0].max() == pytest.approx(b.contact_force[0].max(), rel=5e-6)


def test_rigid_sleeper_option_and_case_b():
    a = wf.Track.case_a()
    a.sleeper = dataclasses.replace(a.sleeper, model="rigid")
    assert len(a.sleeper_frequencies()) == 2
    r = wf.simulate(a, None, FreshFlat(), speed_kmh=50)
    assert r.peak_force > 100e3
    b = wf.simulate(wf.Track.case_b(), None, FreshFlat(), speed_kmh=50)
    # Case B is the softer track: larger static deflection.
    assert b.static_rail_displacement[0] > r.static_rail_displacement[0]


def test_user_vehicle_matrices(case_a):
    veh = wf.Vehicle.default()
    m = veh.system_matrices()
    user = wf.Vehicle.from_matrices(**m)
    a = wf.simulate(case_a, veh, FreshFlat(), speed_kmh=40)
    b = wf.simulate(case_a, user, FreshFlat(), speed_kmh=40)
    np.testing.assert_array_equal(a.contact_force, b.contact_force)
    # Static load: the default matrices carry 100 kN per wheel.
    assert np.sum(m["force"]) == pytest.approx(200e3)


def test_sweep_frame_and_determinism(case_a, tmp_path):
    speeds = [30, 60, 90]
    t1 = wf.sweep(case_a, None, FreshFlat(), speeds, workers=1, progress=False)
    t2 = wf.sweep(case_a, None, FreshFlat(), speeds, workers=2, progress=False)
    assert isinstance(t1, pd.DataFrame) and len(t1) == 3
    np.testing.assert_array_equal(t1["peak_force"], t2["peak_force"])
    np.testing.assert_array_equal(t1["speed_kmh"], speeds)
    t1.to_csv(tmp_path / "sweep.csv", index=False)
    back = pd.read_csv(tmp_path / "sweep.csv")
    assert list(back.columns[:4]) == ["track", "contact", "speed_kmh", "vehicle"]
    assert set(back["vehicle"]) == {"wheelset"}
    np.testing.assert_array_equal(back["peak_force"], t1["peak_force"])
    single = wf.simulate(case_a, None, FreshFlat(), speed_kmh=60)
    assert t1.loc[t1["speed_kmh"] == 60.0, "peak_force"].item() == single.peak_force
    both = wf.sweep(
        case_a,
        None,
        FreshFlat(),
        [40],
        contact=["hertz", "table"],
        table=PowerTable([-0.1, 0.1], [wf.hertz_constant()] * 2, [1.5, 1.5]),
        progress=False,
    )
    assert list(both["contact"]) == ["hertz", "table"]
    with pytest.raises(KeyError):
        t1["nope"]


# ---- bad input -----------------------------------------------------------------------------


def test_bad_parameters_are_value_errors(case_a):
    with pytest.raises(ValueError, match="sprung_mass"):
        wf.Vehicle(sprung_mass=-650.0)
    with pytest.raises(ValueError, match="stiffness"):
        wf.Support(-1.0, 0.0)
    with pytest.raises(ValueError, match="rail.area"):
        wf.Rail(area=-1.0)
    t = dataclasses.replace(case_a)
    t.railpad = dataclasses.replace(case_a.railpad)
    t.railpad.stiffness = -5.0
    with pytest.raises(ValueError, match="stiffness"):
        wf.simulate(t, None, FreshFlat(), speed_kmh=50)
    with pytest.raises(ValueError, match="rail.density"):
        wf.Rail(density=float("nan"))
    with pytest.raises(ValueError, match="positive definite"):
        wf.Vehicle.from_matrices(-np.eye(2), np.zeros((2, 2)), np.eye(2), [0, 0], np.eye(2))
    # One ballast point cannot hold the sleeper's pitch: no static correction exists for it.
    t = dataclasses.replace(case_a, ballast=dataclasses.replace(case_a.ballast, n_points=1))
    with pytest.raises(ValueError, match=r"ballast\.n_points.*at least 2"):
        t.sleeper_frequencies()
    t.sleeper = dataclasses.replace(case_a.sleeper, static_correction=False)
    assert len(t.sleeper_frequencies()) == len(case_a.sleeper_frequencies()) - 2


def test_bad_run_inputs(case_a):
    with pytest.raises(ValueError, match="speed"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=0)
    with pytest.raises(ValueError, match="speed"):
        wf.simulate(case_a, None, FreshFlat(), speed_ms=-3.0)
    with pytest.raises(ValueError, match="exactly one"):
        wf.simulate(case_a, None, FreshFlat(), speed_ms=3.0, speed_kmh=10)
    with pytest.raises(ValueError, match="flat.length"):
        wf.simulate(case_a, None, FreshFlat(length=0.6), speed_kmh=50)

    class NanFlat(FreshFlat):
        def irregularity(self, s):
            r = super().irregularity(s)
            r[3] = math.nan
            return r

    with pytest.raises(ValueError, match="NaN"):
        wf.simulate(case_a, None, NanFlat(), speed_kmh=50)
    with pytest.raises(ValueError, match="contact"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=50, contact="magic")
    with pytest.raises(ValueError, match="table"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=50, contact="table")
    with pytest.raises(ValueError, match="run window"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=200, output=wf.Output(time_after=1.0))
    with pytest.raises(ValueError, match="integrator"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=50, integrator="euler")
    with pytest.raises(ValueError, match="flat_wheel"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=50, flat_wheel=2)
    with pytest.raises(ValueError, match=r"table\.a"):
        wf.simulate(
            case_a,
            None,
            FreshFlat(),
            speed_kmh=50,
            contact=wf.TableContact(PowerTable([0.0, 0.1], [1e10, 1e10], [1.5, -1.0])),
        )


def test_toml_cases_roundtrip_and_unknown_keys(tmp_path):
    a = wf.Track.case_a()
    assert a.name == "Case A" and a.sleeper.mass == pytest.approx(78.0)
    b = wf.Track.case_b()
    assert b.ballast.stiffness < a.ballast.stiffness and b.sleeper.mass > 200
    p = tmp_path / "t.toml"
    p.write_text(a.to_toml())
    assert wf.Track.from_toml(p) == a
    p.write_text(a.to_toml().replace("[rail]\n", "[rail]\nyoungs = 1.0\n"))
    with pytest.raises(ValueError, match="youngs"):
        wf.Track.from_toml(p)
    p.write_text("[trak]\nn_bays = 40\n")
    with pytest.raises(ValueError, match="trak"):
        wf.Track.from_toml(p)
    p.write_text("[ballast]\nstiffness = -1.0\n")
    with pytest.raises(ValueError, match="stiffness"):
        wf.Track.from_toml(p)


def test_kalker_contact_in_the_loop(case_a):
    """The in-loop Kalker solve: Hertz away from the flat, a softer contact near it."""
    flat = wf.FreshFlat(length=0.05)
    kw = dict(speed_kmh=50, output=wf.Output(time_after=0.004))
    h = wf.simulate(case_a, None, flat, **kw)
    k = wf.simulate(case_a, None, flat, contact=wf.KalkerContact(grid=(16, 16)), **kw)
    assert k.stats["contact_solves"] > 0
    before = h.flat_position > 0.5 * flat.length + 0.02
    # (to the tolerance: the step that crosses into the Kalker zone is shared by the samples)
    np.testing.assert_allclose(k.contact_force[:, before], h.contact_force[:, before], rtol=1e-6)
    # Near the flat's edges the contact is softer than Hertz: the impact is lower.
    assert k.peak_force < 0.95 * h.peak_force
    with pytest.raises(ValueError, match="geometry"):
        wf.simulate(case_a, None, FreshFlat(), contact="kalker", **kw)


def test_contact_table_object_from_the_tables_module(case_a):
    """The tables module's ContactTable plugs in as contact="table" (fit and interpolation)."""
    flat = wf.FreshFlat(length=0.05)
    pos = np.linspace(0.0, 0.045, 19)
    table = wf.contact_table(flat, pos, np.geomspace(5e3, 600e3, 8), grid=(16, 16))
    h = wf.simulate(case_a, None, flat, speed_kmh=50)
    fit = wf.simulate(case_a, None, flat, speed_kmh=50, contact=wf.TableContact(table))
    interp = wf.simulate(
        case_a, None, flat, speed_kmh=50, contact=wf.TableContact(table, method="interpolate")
    )
    assert fit.settings["contact"] == "table"
    assert fit.peak_force == pytest.approx(interp.peak_force, rel=0.05)
    assert fit.peak_force < h.peak_force


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(rtol=0.05), "rtol"),
        (dict(rtol=1.0), "rtol"),
        (dict(atol=1e-7), "atol"),
        (dict(atol=1e-6), "atol"),
    ],
)
def test_loose_tolerances_are_refused(case_a, kw, name):
    # These gave 543 kN, 1.2e48 N, 284 kN and 855 kN peaks against 240 kN converged.
    with pytest.raises(ValueError, match=rf"{name}.*\[.*converge"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=50, integrator=wf.Integrator(**kw))


def test_output_step_longer_than_run_is_refused_and_runs_are_not_cut_short(case_a):
    with pytest.raises(ValueError, match="output_step.*no longer than the run"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=50, output=wf.Output(output_step=1.0))
    with pytest.raises(ValueError, match="output_step"):
        wf.simulate(case_a, None, FreshFlat(), speed_kmh=50, output=wf.Output(output_step=1e-300))
    with pytest.raises(ValueError, match="speed"):
        wf.simulate(case_a, None, FreshFlat(), speed_ms=1e-20)
    fine = wf.simulate(case_a, None, FreshFlat(), speed_kmh=50)
    coarse = wf.simulate(
        case_a, None, FreshFlat(), speed_kmh=50, output=wf.Output(output_step=0.02)
    )
    # The run reaches the same end (or up to one step further), whatever the step.
    assert coarse.time[-1] >= fine.time[-1] - 1e-5
    assert coarse.time[-1] < fine.time[-1] + 0.02
    assert np.allclose(np.diff(coarse.time), 0.02)
    # The peak is tracked on every accepted step, not only on the samples.
    assert coarse.peak_force == pytest.approx(fine.peak_force, rel=1e-3)


def test_ctrl_c_stops_a_long_run_with_keyboard_interrupt():
    import signal
    import subprocess
    import sys
    import time

    code = (
        "import signal, sys\n"
        # A process started in the background of a non-interactive shell inherits SIGINT
        # ignored; Ctrl-C at a terminal reaches Python's own handler, which this restores.
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "import wheelflat_rs as wf\n"
        "from wheelflat_rs import geometry as g\n"
        "print('start', flush=True)\n"
        "try:\n"
        "    wf.simulate(wf.Track.case_a(), None, g.FreshFlat(length=0.05), speed_kmh=50,\n"
        "                max_step=1e-8, rtol=1e-12, atol=1e-16)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    time.sleep(3.0)  # well inside the run (it would take many minutes)
    p.send_signal(signal.SIGINT)
    try:
        out, _ = p.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise AssertionError("the run ignored SIGINT") from None
    assert p.returncode == 3 and "interrupted" in out


def test_step_ceiling_needing_too_many_steps_is_refused(case_a):
    with pytest.raises(ValueError, match=r"max_step.*at most 10000000 steps"):
        wf.simulate(
            case_a, None, FreshFlat(), speed_kmh=50, integrator=wf.Integrator(max_step=1e-9)
        )
    with pytest.raises(ValueError, match=r"step.*at most 10000000 steps"):
        wf.simulate(
            case_a,
            None,
            FreshFlat(),
            speed_kmh=50,
            integrator=wf.Integrator(method="rk4", step=1e-10),
        )
