"""Whole wheels: several defects at their angles and out-of-round perimeters, against the
wheel-rail geometry worked out here (closed forms, brute-force minimisation in numpy, the exact
rigid-wheel outline) and against the flats they are built from."""

import json
import math
import pickle

import numpy as np
import pytest
import wheelflat_rs as wf
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import minimize_scalar

R, RR = 0.5, 0.3
FRESH = wf.FreshFlat(length=0.05)
COSINE = wf.CosineFlat(1e-3, 0.08)


def circle(x, radius=R):
    """The round wheel's rise at x, written here."""
    return radius - np.sqrt(radius * radius - np.asarray(x, dtype=float) ** 2)


def polygon_removal(theta, polygons):
    """Removal from the largest radius of a sum of polygons, the largest radius found here by a
    dense sample and a bounded scalar search."""

    def rho(t):
        return sum(a * np.cos(n * t + p) for n, a, p in polygons)

    t = np.linspace(0.0, 2 * np.pi, 200_001)
    k = int(np.argmax(rho(t)))
    best = minimize_scalar(
        lambda u: -rho(u),
        bounds=(t[k] - 1e-4, t[k] + 1e-4),
        method="bounded",
        options={"xatol": 1e-12},
    )
    return -best.fun - rho(np.asarray(theta)), best.x


def wheel_of(polygons, **kw):
    return wf.WheelSurface(out_of_round=[wf.Polygon(n, a, p) for n, a, p in polygons], **kw)


# -- a pure polygon -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("order", "amplitude", "phase"),
    [(1, 2e-3, 0.0), (3, 1e-3, 0.4), (8, 5e-4, -1.0), (20, 1e-3, 2.0)],
)
def test_a_long_polygon_gives_its_period_and_twice_its_amplitude(order, amplitude, phase):
    # Below the wheel's curvature (A n^2 < R) the wheel touches the polygon under its centre at
    # the crests and troughs: r = 0 at a crest and 2A at a trough, and r never exceeds the
    # removal under the centre.
    assert amplitude * order**2 < R
    wheel = wheel_of([(order, amplitude, phase)])
    period = 2 * np.pi * R / order
    s = np.linspace(-0.3, 0.3, 601)
    r = wheel.irregularity(s)
    np.testing.assert_allclose(wheel.irregularity(s + period), r, rtol=0, atol=1e-12)
    np.testing.assert_allclose(wheel.irregularity(s + 2 * np.pi * R), r, rtol=0, atol=1e-12)
    under_centre = amplitude * (1 - np.cos(order * s / R + phase))
    assert np.all(r >= 0.0) and np.all(r <= under_centre + 1e-12)
    crests = R * (2 * np.pi * np.arange(order) - phase) / order
    troughs = crests + 0.5 * period
    np.testing.assert_allclose(wheel.irregularity(crests), 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(wheel.irregularity(troughs), 2 * amplitude, rtol=1e-9)
    assert wheel.out_of_round_peak_to_peak == pytest.approx(2 * amplitude, rel=1e-9)


def bridged_drop(order, amplitude):
    """The drop over a trough of a polygon that the wheel bridges, by brute force on a dense
    grid, refined by a bounded scalar search: min over x of c(x) + A (1 + cos(n x / R))."""

    def f(x):
        return circle(x) + amplitude * (1 + np.cos(order * np.asarray(x) / R))

    x = np.linspace(-0.08, 0.08, 400_001)
    k = int(np.argmin(f(x)))
    res = minimize_scalar(
        f, bounds=(x[k - 1], x[k + 1]), method="bounded", options={"xatol": 1e-13}
    )
    return float(res.fun)


def rigid_outline_drop(order, amplitude):
    """The same drop for the rigid wheel outline rho(phi) = R - A (1 + cos(n phi)) in polar
    coordinates about its centre: the centre sits at max over phi of rho cos(phi)."""
    phi = np.linspace(-0.2, 0.2, 800_001)
    rho = R - amplitude * (1 + np.cos(order * phi))
    return R - float(np.max(rho * np.cos(phi)))


@pytest.mark.parametrize(("order", "amplitude"), [(40, 1e-3), (60, 5e-4)])
def test_a_short_polygon_is_bridged_by_the_wheel(order, amplitude):
    # Above the wheel's curvature (A n^2 > R) the wheel rests on the two crests beside a trough
    # and does not reach its bottom: the peak-to-peak r is below 2A.
    assert amplitude * order**2 > R
    wheel = wheel_of([(order, amplitude, 0.0)])
    period = 2 * np.pi * R / order
    expected = bridged_drop(order, amplitude)
    assert expected < 0.9 * 2 * amplitude
    # The rigid outline differs from the small-angle form by far less than the bridging does.
    assert rigid_outline_drop(order, amplitude) == pytest.approx(expected, rel=5e-3)
    s = np.linspace(0.0, period, 801)  # s = period / 2 is a trough
    r = wheel.irregularity(s)
    assert r[400] == pytest.approx(expected, rel=1e-7, abs=1e-12)
    assert r.max() == pytest.approx(expected, rel=1e-7)
    assert r.min() == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(wheel.irregularity(s + 3 * period), r, rtol=0, atol=1e-12)


def test_a_measured_roundness_sampled_from_a_polygon_gives_the_polygon():
    theta = np.linspace(0.0, 2 * np.pi, 181, endpoint=False) + 0.3
    dev = 8e-4 * np.cos(5 * theta + 0.7) + 1e-3  # any reference radius
    measured = wf.MeasuredRoundness(theta, dev)
    t = np.linspace(-7.0, 7.0, 3001)
    # A cubic spline's error on a cosine of wavenumber k: about 5 (k h)^4 A / 384 = 9.5e-9 m.
    np.testing.assert_allclose(measured.deviation(t), 8e-4 * np.cos(5 * t + 0.7) + 1e-3, atol=1e-8)
    # Periodic all round, also across the seam between the last sample and the first.
    np.testing.assert_allclose(measured.deviation(t + 2 * np.pi), measured.deviation(t), atol=1e-15)
    seam = theta[0] + np.array([-1e-7, 1e-7])
    assert abs(np.diff(measured.deviation(seam))[0]) < 1e-9
    s = np.linspace(0.0, 2 * np.pi * R, 997)
    a = wf.WheelSurface(out_of_round=measured).irregularity(s)
    b = wheel_of([(5, 8e-4, 0.7)]).irregularity(s)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-8)


# -- several defects --------------------------------------------------------------------------


def test_two_flats_half_a_turn_apart_each_give_their_own_irregularity():
    wheel = wf.WheelSurface(defects=[(FRESH, 0.0), (COSINE, np.pi)])
    half = np.pi * R
    near = np.linspace(-0.045, 0.045, 361)
    np.testing.assert_allclose(wheel.irregularity(near), FRESH.irregularity(near), atol=1e-9)
    np.testing.assert_allclose(
        wheel.irregularity(half + near), COSINE.irregularity(near), atol=1e-9
    )
    # The closed form of the fresh flat: (Lo/2 - |s|)-wide chord under the wheel.
    lo = FRESH.length
    inside = near[np.abs(near) < lo / 2]
    np.testing.assert_allclose(
        wheel.irregularity(inside), circle(lo / 2 - np.abs(inside)), rtol=0, atol=1e-9
    )
    between = np.concatenate([np.linspace(0.05, half - 0.06, 200), -np.linspace(0.05, 1.5, 50)])
    np.testing.assert_array_equal(wheel.irregularity(between), 0.0)


def test_a_defect_at_an_angle_keeps_its_orientation_along_the_rail():
    # An asymmetric defect: its own xi runs along the rail, and it is centred on the contact at
    # s = R * angle, so the wheel's r(s) is the defect's own r(s - R angle).
    lopsided = wf.SampledPerimeter(
        [-0.02, -0.01, 0.0, 0.005, 0.01],
        circle([-0.02, -0.01, 0.0, 0.005, 0.01]) + [0.0, 2e-4, 4e-4, 1e-4, 0.0],
    )
    s = np.linspace(-0.03, 0.03, 241)
    own = lopsided.irregularity(s)
    assert np.abs(own - own[::-1]).max() > 1e-5
    angle = 1.0
    wheel = wf.WheelSurface(defects=[(lopsided, angle + 4 * np.pi)])
    assert wheel.defects[0][1] == pytest.approx(angle)
    np.testing.assert_allclose(wheel.irregularity(R * angle + s), own, rtol=0, atol=1e-9)


def test_overlapping_defects_remove_the_larger_of_the_two():
    small = wf.CosineFlat(2e-4, 0.06)
    wheel = wf.WheelSurface(defects=[(FRESH, 0.0), (small, 0.02 / R)])
    theta = np.linspace(-0.12, 0.12, 2001)
    expected = np.maximum(FRESH.removed(-R * theta), small.removed(R * (0.02 / R - theta)))
    np.testing.assert_allclose(wheel.removal(theta), expected, rtol=0, atol=1e-15)
    s = np.linspace(-0.06, 0.08, 281)
    r = wheel.irregularity(s)
    assert np.all(r >= np.maximum(FRESH.irregularity(s), small.irregularity(s - 0.02)) - 1e-12)


def test_a_flat_on_a_polygonised_wheel_drops_at_least_as_far_as_each_alone():
    polygon = [(3, 5e-4, 0.2), (12, 2e-4, 1.0)]
    alone = wheel_of(polygon)
    flat = wf.WheelSurface(defects=[(COSINE, 0.5)])
    both = wf.WheelSurface(defects=[(COSINE, 0.5)], out_of_round=[wf.Polygon(*p) for p in polygon])
    theta = np.linspace(0.0, 2 * np.pi, 4001)
    # The defect is cut into the out-of-round surface: the removals add.
    expected = polygon_removal(theta, polygon)[0] + COSINE.removed(R * (0.5 - theta))
    np.testing.assert_allclose(both.removal(theta), expected, rtol=0, atol=1e-12)
    s = np.linspace(0.0, 2 * np.pi * R, 1501)
    rb = both.irregularity(s)
    assert np.all(rb >= alone.irregularity(s) - 1e-12)
    assert np.all(rb >= flat.irregularity(s) - 1e-12)
    near = R * 0.5 + np.linspace(-0.03, 0.03, 61)
    assert np.all(both.irregularity(near) > flat.irregularity(near) + 1e-5)


def test_round_wheel_has_no_irregularity():
    wheel = wf.WheelSurface()
    np.testing.assert_array_equal(wheel.irregularity(np.linspace(-1, 1, 11)), 0.0)
    assert wheel.irregularity(0.3) == 0.0


# -- any polygon set ------------------------------------------------------------------------

polygons = st.lists(
    st.tuples(st.integers(1, 40), st.floats(0.0, 5e-4), st.floats(-np.pi, np.pi)),
    min_size=1,
    max_size=4,
)


@given(polygons)
def test_any_polygon_set_touches_at_its_largest_radius_and_never_lifts(polys):
    wheel = wheel_of(polys)
    s = np.linspace(0.0, 2 * np.pi * R, 512, endpoint=False)
    r = wheel.irregularity(s)
    assert np.all(r >= 0.0)
    removal, crest = polygon_removal(s / R, polys)
    assert np.all(r <= removal + 1e-12)  # never below the point under the centre
    assert wheel.irregularity(R * crest) == pytest.approx(0.0, abs=1e-11)
    assert r.max() <= 2 * sum(a for _, a, _ in polys) + 1e-12


# -- regions for the contact ----------------------------------------------------------------


def test_a_single_flats_region_reproduces_its_irregularity():
    # The sampling of tests/test_surface.py for the cosine flat: 0.3 mm along, 0.5 mm across.
    angle = 2.0
    wheel = wf.WheelSurface(defects=[(COSINE, angle), (FRESH, angle + np.pi)])
    # The scaled flat reaches sqrt(2 Rr d) = 24.5 mm across the tread.
    assert wheel.lateral_reach == pytest.approx(math.sqrt(2 * RR * 1e-3), rel=0.05)
    xi = np.linspace(-0.042, 0.042, 281)
    eta = np.linspace(-0.026, 0.026, 105)
    surface = wheel.to_surface(xi, eta, angle=angle)
    assert isinstance(surface, wf.SampledSurface)
    np.testing.assert_allclose(surface.removal[:, 52], COSINE.removed(xi), atol=1e-15)
    s = np.linspace(-0.05, 0.05, 401)
    np.testing.assert_allclose(surface.irregularity(s), COSINE.irregularity(s), rtol=0, atol=1e-6)
    np.testing.assert_allclose(
        surface.irregularity(s), wheel.irregularity(R * angle + s), rtol=0, atol=1e-6
    )
    perimeter = wheel.to_perimeter(np.linspace(-0.042, 0.042, 841), angle=angle)
    np.testing.assert_allclose(perimeter.irregularity(s), COSINE.irregularity(s), atol=1e-6)


def test_a_region_of_a_polygonised_wheel_holds_where_it_covers_the_contact_reach():
    wheel = wf.WheelSurface(
        defects=[(COSINE, 0.0)], out_of_round=[wf.Polygon(4, 5e-4), wf.Polygon(15, 1e-4, 0.3)]
    )
    reach = wheel.contact_reach
    assert reach == pytest.approx(math.sqrt(2 * R * (1e-3 + 2 * 5e-4 + 2 * 1e-4)), rel=0.05)
    half = 0.12
    xi = np.arange(-half, half + 1e-9, 3e-4)
    # The out-of-round removal covers the whole tread: the grid must reach across as far as
    # the wheel can touch the crowned rail, or the round tread beyond it holds the wheel up.
    side = wheel.lateral_reach
    assert side == pytest.approx(math.sqrt(2 * RR * 2.2e-3), rel=0.05)
    s = np.linspace(-(half - reach), half - reach, 301)
    narrow = wheel.to_surface(xi, np.linspace(-0.3 * side, 0.3 * side, 41))
    assert np.abs(narrow.irregularity(s) - wheel.irregularity(s)).max() > 1e-5
    eta = np.linspace(-1.05 * side, 1.05 * side, 81)
    surface = wheel.to_surface(xi, eta)
    np.testing.assert_allclose(surface.irregularity(s), wheel.irregularity(s), rtol=0, atol=1e-6)
    # Nearer the grid's edge the round wheel outside the region holds the wheel up.
    edge = np.linspace(half - 0.2 * reach, half, 20)
    assert np.any(np.abs(surface.irregularity(edge) - wheel.irregularity(edge)) > 1e-5)


def test_wheel_params_pickle_and_repr():
    wheel = wf.WheelSurface(
        defects=[(FRESH, 1.0)],
        out_of_round=[wf.Polygon(2, 1e-4), wf.MeasuredRoundness([0, 1, 2, 3], [0, 1e-5, 0, 2e-5])],
    )
    json.dumps(wheel.params())
    back = pickle.loads(pickle.dumps(wheel))
    assert back == wheel
    s = np.linspace(0, 1, 7)
    np.testing.assert_array_equal(back.irregularity(s), wheel.irregularity(s))
    assert "WheelSurface(" in repr(wheel) and "Polygon(order=2" in repr(wf.Polygon(2, 1e-4))


# -- bad input ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0, 1e-4), r"order: got 0, expected an integer >= 1"),
        ((2.5, 1e-4), r"order: got 2.5"),
        ((True, 1e-4), r"order: got True"),
        ((3, -1e-4), r"amplitude: got -0.0001, expected .*\[0, 0.005\]"),
        ((3, float("nan")), r"amplitude: got nan"),
        ((3, 0.02), r"amplitude: got 0.02.*small compared with the wheel radius"),
        ((3, 1e-4, float("inf")), r"phase: got inf"),
    ],
)
def test_bad_polygons_are_refused_by_name(args, match):
    with pytest.raises(ValueError, match=match):
        wf.Polygon(*args)


@pytest.mark.parametrize(
    ("angles", "dev", "match"),
    [
        ([0.0, 1.0, 0.5, 2.0], [0, 0, 0, 0], r"angles\[2\]: got 0.5 after 1.0, expected strictly"),
        ([0.0, 1.0, 1.0, 2.0], [0, 0, 0, 0], r"angles\[2\]"),
        ([0.0, 2.0, 4.0, 6.3], [0, 0, 0, 0], r"angles: .*within one revolution"),
        ([0.0, 1.0, 2.0], [0, 0, 0], r"at least 4"),
        ([0.0, 1.0, 2.0, 3.0], [0, 0, 0], r"radius_deviation: got 3 values"),
        ([0.0, 1.0, 2.0, 3.0], [0, np.nan, 0, 0], r"radius_deviation\[1\]"),
        ([[0.0, 1.0], [2.0, 3.0]], [0, 0, 0, 0], r"angles: .*1-D"),
    ],
)
def test_bad_roundness_is_refused_by_name(angles, dev, match):
    with pytest.raises(ValueError, match=match):
        wf.MeasuredRoundness(angles, dev)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"defects": [FRESH]}, r"defects\[0\]: .*expected a pair"),
        ({"defects": [("flat", 0.0)]}, r"defects\[0\]: got str, expected a flat"),
        ({"defects": [(FRESH, float("nan"))]}, r"defects\[0\] angle"),
        ({"defects": [(wf.FreshFlat(length=0.05, wheel_radius=0.46), 0.0)]}, r"wheel_radius"),
        ({"defects": [(FRESH, 0.0)], "rail_radius": 0.5}, r"defects\[0\]: .*rail_radius"),
        ({"out_of_round": [3]}, r"out_of_round\[0\]: got int"),
        (
            {"out_of_round": [wf.Polygon(2, 2e-3), wf.Polygon(5, 2e-3)]},
            r"out_of_round: .*peak-to-peak .* at most 0.005",
        ),
        ({"wheel_radius": -0.5}, r"wheel_radius: got -0.5"),
    ],
)
def test_bad_wheels_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        wf.WheelSurface(**kwargs)
