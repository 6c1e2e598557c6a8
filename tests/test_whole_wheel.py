"""A whole wheel in one run: ``simulate(track, vehicle, WheelSurface(...))`` over whole turns."""

from __future__ import annotations

import json

import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs import _whole_wheel
from wheelflat_rs.dynamics import HertzContact, Output, Track, hertz_constant, simulate

FLAT = wf.FreshFlat(0.05)
R = FLAT.wheel_radius
TURN = 2 * np.pi * R


def test_a_defect_on_a_whole_wheel_is_that_flat_run_from_the_same_start():
    track = Track()
    x_f = track.default_flat_position()
    angle = 2.0
    # The defect at angle theta meets the rail R theta before the wheel angle 0 does.
    wheel = wf.WheelSurface(defects=[(FLAT, angle)])
    r = simulate(track, None, wheel, speed_kmh=50, flat_position=x_f + R * angle)
    v = r.settings["speed"]
    assert r.settings["revolutions"] == 1
    assert json.loads(r.settings["wheel_surface"]) == wheel.params()
    assert "whole_wheel_revolutions" not in r.settings
    # The same flat alone, its run started where the wheel's starts (its leading edge
    # reaches the contact time_before after the start).
    x0 = r.settings["start_position"]
    tb = (x_f - 0.5 * FLAT.length - x0) / v
    assert tb > 0.05
    one = simulate(track, None, FLAT, speed_kmh=50, output=Output(time_before=tb))
    assert one.settings["start_position"] == pytest.approx(x0, abs=1e-9)
    assert r.peak_force == pytest.approx(one.peak_force, rel=1e-4)
    n = min(r.time.size, one.time.size)
    scale = one.peak_force
    np.testing.assert_allclose(r.contact_force[:, :n], one.contact_force[:, :n], atol=2e-3 * scale)
    # Run alone, the flat peaks higher or lower, not the same to 1e-4: the start matters.
    assert r.peak_force != pytest.approx(simulate(track, None, FLAT, speed_kmh=50).peak_force)


def test_the_run_covers_its_turns_and_follows_the_wheel():
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)], out_of_round=[wf.Polygon(3, 5e-5, 0.4)])
    out = Output(revolutions=2, output_step=1e-4)
    r = simulate(Track(), None, wheel, speed_kmh=100, output=out)
    v = r.settings["speed"]
    span = r.time[-1] - r.time[0]
    assert span >= 2 * TURN / v + 0.002 + 0.025 - 1e-4
    # The irregularity at the contact is the wheel's r(s) at the run's positions s(t).
    s = r.flat_position
    assert s[0] - s[-1] == pytest.approx(v * span, rel=1e-9)
    got = r.irregularity
    want = wheel.irregularity(s)
    assert np.abs(got - want).max() < 1e-6
    # Each turn passes the defect once: two impacts one turn apart in time.
    f = r.contact_force[0]
    big = np.flatnonzero(f > 0.5 * (f.max() + r.static_force[0]))
    groups = np.split(big, np.flatnonzero(np.diff(big) > 10) + 1)
    peaks = [r.time[g[np.argmax(f[g])]] for g in groups]
    assert len(peaks) == 2
    assert peaks[1] - peaks[0] == pytest.approx(TURN / v, abs=3e-4)


def test_a_polygonal_wheel_loads_the_rail_at_its_order_times_the_turn_frequency():
    order = 10
    wheel = wf.WheelSurface(out_of_round=[wf.Polygon(order, 1e-4)])
    r = simulate(Track(), None, wheel, speed_kmh=50, output=Output(output_step=1e-4))
    v = r.settings["speed"]
    # One whole turn from the start: its harmonics are the turn frequency's multiples.
    t0 = r.time[0] + 0.002
    sel = (r.time >= t0) & (r.time < t0 + TURN / v)
    f = r.contact_force[0][sel] - r.contact_force[0][sel].mean()
    spectrum = np.abs(np.fft.rfft(f * np.hanning(f.size)))
    assert int(np.argmax(spectrum[1:])) + 1 == order
    # The wheel's drop follows the polygon: peak to peak 2 A.
    assert np.ptp(r.irregularity) == pytest.approx(2e-4, rel=0.02)


def test_both_wheels_of_a_locked_wheelset_carry_the_same_wheel():
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)])
    r = simulate(Track(), None, wheel, speed_kmh=50, flat_wheel="both")
    np.testing.assert_allclose(
        r.contact_force[0], r.contact_force[1], rtol=0, atol=1e-6 * r.peak_force
    )
    one = simulate(Track(), None, wheel, speed_kmh=50)
    assert r.peak_force != pytest.approx(one.peak_force, rel=1e-3)


def test_the_run_starts_at_the_largest_radius_whatever_its_margin():
    wheel = wf.WheelSurface(defects=[(FLAT, 0.0)], out_of_round=wf.Polygon(5, 1e-4, 0.3))
    top = R * _whole_wheel.largest_radius_angle(wheel)
    turn_s, turn_r = _whole_wheel._turn(wheel, 2001)
    for tb in (0.0, 0.002, 0.05):
        r = simulate(
            Track(), None, wheel, speed_kmh=100, output=Output(time_before=tb, output_step=1e-4)
        )
        v = r.settings["speed"]
        assert np.angle(np.exp(1j * (r.flat_position[0] - top) / R)) == pytest.approx(0, abs=1e-9)
        assert r.irregularity[0] < 1e-3 * 2e-4
        # The cut samples are the turn's interpolant, one circumference on.
        s, rr = _whole_wheel.samples(wheel, 2001, v * tb)
        assert s[-1] - s[0] == pytest.approx(TURN, rel=1e-12) and np.all(np.diff(s) > 0)
        assert rr[0] == rr[-1]
        x = np.linspace(s[0], s[-1], 5001)
        wrapped = turn_s[0] + np.mod(x - turn_s[0], TURN)
        np.testing.assert_allclose(
            np.interp(x, s, rr), np.interp(wrapped, turn_s, turn_r), rtol=0, atol=1e-15
        )


def test_the_samples_follow_a_polygon_to_the_stated_bound():
    # 100 samples a wavelength, linear between them: within h^2 max|r''| / 8 of r, where the
    # wheel centre's drop curves by A n^2 / R^2 / (1 - A n^2 / R) at the troughs (the polygon's
    # curvature, raised as the wheel's own circle closes on it): (2 pi / 100)^2 / 8 A / 0.64
    # for a 30th-order polygon of 0.2 mm (3000 samples, not the 2000 of a round wheel).
    amp, order = 2e-4, 30
    wheel = wf.WheelSurface(out_of_round=wf.Polygon(order, amp))
    s, r = _whole_wheel.samples(wheel, 2001, 0.0)
    assert s.size >= 100 * order
    x = np.linspace(s[0], s[-1], 60001)
    err = np.abs(np.interp(x, s, r) - wheel.irregularity(x)).max()
    bound = (2 * np.pi / 100) ** 2 / 8 * amp / (1 - amp * order**2 / R)
    assert err < 1.03 * bound, err / bound
    assert err > 0.9 * bound  # and it is the interpolation's error, met


def test_the_largest_radius_start_is_away_from_the_defects():
    wheel = wf.WheelSurface(defects=[(FLAT, 0.0)])
    theta = _whole_wheel.largest_radius_angle(wheel)
    assert abs(np.angle(np.exp(1j * theta))) == pytest.approx(np.pi, abs=1e-3)
    s, r = _whole_wheel.samples(wheel, 2001, 0.0)
    assert s[-1] - s[0] == pytest.approx(TURN, rel=1e-12)
    assert r[0] == r[-1] and r[-1] < 1e-12
    assert np.all(np.diff(s) > 0)
    # The flat's own samples are among the wheel's: the same r there.
    near = np.abs(s - np.round(s / TURN) * TURN) <= 0.5 * FLAT.length
    np.testing.assert_allclose(
        r[near], FLAT.irregularity(s[near] - np.round(s[near] / TURN) * TURN), atol=1e-9
    )


def test_every_defect_gets_its_own_samples_wherever_it_lies():
    # A fresh flat's kinked edges need its own 2001 samples: on the turn's 1.6 mm grid alone
    # r would miss by tens of um. At angles on either side of the start and across 2 pi.
    for angle in (0.3, 2.0, 4.0, 6.2):
        wheel = wf.WheelSurface(defects=[(FLAT, angle)])
        s, r = _whole_wheel.samples(wheel, 2001, 0.0)
        c = R * angle
        c = c + TURN * np.round((s[-1] - c) / TURN - 0.5)  # the copy inside the samples
        assert s[0] <= c <= s[-1]
        inside = np.abs(s - c) <= 0.5 * FLAT.length
        assert inside.sum() >= 2001, angle
        x = np.linspace(c - 0.03, c + 0.03, 4001)
        err = np.abs(np.interp(x, s, r) - FLAT.irregularity(x - c)).max()
        assert err < 1e-7, (angle, err)


def test_the_start_is_at_the_largest_radius_even_with_defects_beside_every_crest():
    # Three crests of a 3rd-order polygon, each 0.5 rad from a defect: the start is on a crest
    # (the least removal), not at the point farthest from the defects.
    polygon = wf.Polygon(3, 1e-4)
    wheel = wf.WheelSurface(
        defects=[(FLAT, 0.5), (FLAT, 0.5 + 2 * np.pi / 3), (FLAT, 0.5 + 4 * np.pi / 3)],
        out_of_round=polygon,
    )
    theta = _whole_wheel.largest_radius_angle(wheel)
    assert wheel.removal(theta) < 1e-3 * 2e-4
    # within the band of 1e-3 of the peak-to-peak about a crest: A 9/2 d^2 <= 2e-7, d <= 0.021
    crest = np.min(np.abs(np.angle(np.exp(1j * (theta - 2 * np.pi / 3 * np.arange(3))))))
    assert crest <= 0.0211
    r = simulate(Track(), None, wheel, speed_kmh=100, output=Output(time_before=0.0))
    assert r.irregularity[0] < 1e-3 * 2e-4


@pytest.mark.parametrize("n", [5, 10, 11.0, True])
def test_a_whole_wheel_takes_a_whole_number_of_samples_per_defect(n):
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)])
    with pytest.raises(ValueError, match="irregularity_samples"):
        simulate(Track(), None, wheel, speed_kmh=50, irregularity_samples=n)


def test_the_rail_radius_of_hertz_defaults_to_the_flats():
    flat = wf.FreshFlat(0.05, rail_radius=0.15)
    r = simulate(Track(), None, flat, speed_kmh=50)
    assert r.settings["k_hertz"] == pytest.approx(hertz_constant(0.5, 0.15), rel=1e-12)
    assert r.settings["k_hertz"] != pytest.approx(hertz_constant(0.5, 0.3), rel=1e-3)
    wheel = wf.WheelSurface(rail_radius=0.2, out_of_round=wf.Polygon(2, 1e-5))
    r = simulate(Track(), None, wheel, speed_kmh=200, output=Output(output_step=1e-4))
    assert r.settings["k_hertz"] == pytest.approx(hertz_constant(0.5, 0.2), rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"contact": "table"}, "needs one table per defect"),
        ({"output": Output(revolutions=0)}, "revolutions: got 0"),
        ({"output": Output(revolutions=21)}, "from 1 to 20"),
        ({"output": Output(revolutions=1.5)}, "whole number"),
        ({"output": Output(revolutions=True)}, "whole number"),
        ({"flats": {"right": (FLAT, 0.5)}}, "every wheel's defects are a WheelSurface"),
        ({"flats": {"right": wf.WheelSurface(wheel_radius=0.46)}}, "a radius of 0.46 m"),
        ({"wheel_radius": 0.46}, "expected the WheelSurface's 0.5 m"),
    ],
)
def test_bad_whole_wheel_runs_are_refused(kwargs, match):
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)])
    with pytest.raises(ValueError, match=match):
        simulate(Track(), None, wheel, speed_kmh=50, **kwargs)


def test_two_whole_wheels_of_a_wheelset_each_strike_once_a_turn():
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)])
    # The same wheel on both sides at the same angle is the locked wheelset.
    both = simulate(Track(), None, wheel, speed_kmh=50, flat_wheel="both")
    pair = simulate(Track(), None, None, speed_kmh=50, flats={"left": wheel, "right": wheel})
    np.testing.assert_allclose(
        pair.contact_force, both.contact_force, rtol=0, atol=1e-6 * both.peak_force
    )
    # The right wheel 0.5 rad behind, over two turns: each wheel strikes twice, the right one
    # R 0.5 / v after the left one each turn.
    angle = 0.5
    r = simulate(
        Track(),
        None,
        wheel,
        speed_kmh=100,
        flats={"right": (wheel, angle)},
        output=Output(revolutions=2, output_step=1e-4),
    )
    v = r.settings["speed"]
    times = []
    for f in r.contact_force:
        big = np.flatnonzero(f > 0.5 * (f.max() + r.static_force[0]))
        groups = np.split(big, np.flatnonzero(np.diff(big) > 10) + 1)
        times.append([r.time[g[np.argmax(f[g])]] for g in groups])
    assert len(times[0]) == len(times[1]) == 2
    for left, right in zip(*times, strict=True):
        assert right - left == pytest.approx(R * angle / v, abs=3e-4)
    assert times[0][1] - times[0][0] == pytest.approx(TURN / v, abs=3e-4)
    # A flat beside a whole wheel, or a whole wheel beside a flat, is refused.
    with pytest.raises(ValueError, match="every wheel's defects are a WheelSurface"):
        simulate(Track(), None, FLAT, speed_kmh=50, flats={"right": (wheel, 0.0)})


def test_a_cut_anywhere_keeps_the_turns_interpolant():
    # Ends on the turn's own samples, whole turns away, a hair beside them, and far off: strictly
    # increasing samples over one circumference, equal ends, the turn's interpolant.
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)], out_of_round=wf.Polygon(3, 1e-4))
    s, r = _whole_wheel._turn(wheel, 2001)
    ends = [*(s[::97] + TURN * np.arange(-3, 3).repeat(11)[: s[::97].size]), *(s[5::113] + 1e-15)]
    for end in [*ends, -1000.0, 1000.0, s[0], s[-1]]:
        a, b = _whole_wheel.samples_ending(wheel, 2001, end)
        assert np.all(np.diff(a) > 0) and b[0] == b[-1], end
        assert a[-1] - a[0] == pytest.approx(TURN, rel=1e-12) and a[-1] == pytest.approx(end)
        x = np.linspace(a[0], a[-1], 2001)
        np.testing.assert_allclose(
            np.interp(x, a, b), np.interp(s[0] + np.mod(x - s[0], TURN), s, r), atol=1e-13
        )


def test_other_wheels_roll_from_any_start_on_any_vehicle():
    # No time before the first turn, angles on and off the turn's samples: every run is taken.
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)])
    other = wf.WheelSurface(defects=[(FLAT, 2.5)], out_of_round=wf.Polygon(2, 2e-5))
    for angle in (0.538, 2 * np.pi * 502 / 2000, 0.0):
        for tb in (0.0, 0.25 * TURN / (150 / 3.6)):
            r = simulate(
                Track(),
                None,
                wheel,
                speed_kmh=150,
                flats={"right": (other, angle)},
                output=Output(time_before=tb, time_after=0.0, output_step=1e-4),
            )
            assert r.peak_force > r.static_force[0]
    # A bogie: the same wheel on both wheelsets' left wheels, the trailing one 0.9 rad behind,
    # strikes R 0.9 / v after the leading one.
    from wheelflat_rs.vehicles import Bogie

    r = simulate(
        Track(),
        Bogie(),
        wheel,
        speed_kmh=100,
        flat_wheel=(0, "left"),
        flats={(1, "left"): (wheel, 0.9)},
        output=Output(output_step=1e-4),
    )
    v = r.settings["speed"]
    lead, trail = (r.time[np.argmax(r.contact_force[w])] for w in (0, 2))
    assert trail - lead == pytest.approx(R * 0.9 / v, abs=3e-4)


def test_a_threaded_sweep_samples_its_wheel_once(monkeypatch):
    calls = []
    real = _whole_wheel._sample_turn
    monkeypatch.setattr(
        _whole_wheel, "_sample_turn", lambda *a: calls.append(1) or real(*a), raising=True
    )
    wheel = wf.WheelSurface(defects=[(FLAT, 0.7)], out_of_round=wf.Polygon(7, 3e-5))
    wf.sweep(Track(), None, wheel, speeds_kmh=[120, 150, 180, 200], workers=4)
    assert len(calls) == 1


def test_revolutions_are_for_a_whole_wheel_only():
    with pytest.raises(ValueError, match="turns of a whole wheel"):
        simulate(Track(), None, FLAT, speed_kmh=50, output=Output(revolutions=2))
    with pytest.raises(ValueError, match="needs one table per defect"):
        simulate(Track(), None, wf.WheelSurface(), speed_kmh=50, contact="table")
    # Hertz as an option object is Hertz.
    r = simulate(Track(), None, wf.WheelSurface(), speed_kmh=200, contact=HertzContact())
    s = simulate(Track(), None, wf.WheelSurface(), speed_kmh=200, contact="hertz")
    np.testing.assert_array_equal(r.contact_force, s.contact_force)
    # A perfect wheel over a turn feels only the sleepers' passing: a few percent.
    assert r.peak_force == pytest.approx(r.static_force[0], rel=0.05)


def test_more_turns_than_the_track_holds_are_refused_before_the_run():
    # Any count up to 20 is taken; the track then holds six turns.
    for n in (8, 20):
        with pytest.raises(ValueError, match="run window"):
            simulate(Track(), None, wf.WheelSurface(), speed_kmh=50, output=Output(revolutions=n))


def test_a_sweep_rolls_the_whole_wheel_at_each_speed():
    wheel = wf.WheelSurface(defects=[(FLAT, 1.0)], out_of_round=wf.Polygon(4, 5e-5))
    rows = wf.sweep(Track(), None, wheel, speeds_kmh=[60, 90], workers=1)
    for row in rows.itertuples():
        one = simulate(Track(), None, wheel, speed_kmh=row.speed_kmh)
        assert row.peak_force == pytest.approx(one.peak_force, rel=1e-12)
