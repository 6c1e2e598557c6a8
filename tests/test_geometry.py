"""Wheel-flat geometry: closed forms, independent brute-force minima, properties, bad input."""

import math

import numpy as np
import pytest
import wheelflat_rs as wf
from hypothesis import given
from hypothesis import strategies as st

R, RR = 0.5, 0.3
LO = 0.05


def circle(r, x):
    x2 = np.asarray(x, dtype=float) ** 2
    return x2 / (r + np.sqrt(r * r - x2))


def all_flats(lateral=True):
    fresh = wf.FreshFlat(length=LO, lateral=lateral)
    return {
        "fresh": fresh,
        "rounded": wf.RoundedFlat.from_fresh(fresh),
        "intermediate": wf.IntermediateFlat.from_fresh(fresh),
        "cosine": wf.CosineFlat(fresh.depth, 0.08, lateral=lateral),
        "short_cosine": wf.CosineFlat(fresh.depth, 0.05, lateral=lateral),
    }


def test_eq5_and_paper_numbers():
    f = wf.FreshFlat(length=LO)
    # Eq. 5 exactly, and the paper's rounded value d = 0.625 mm to its small-angle accuracy.
    assert math.isclose(math.sqrt(8 * R * f.depth - 4 * f.depth**2), LO, rel_tol=1e-14)
    assert f.depth == pytest.approx(0.625e-3, rel=1e-3)
    assert wf.FreshFlat(depth=f.depth).length == pytest.approx(LO, rel=1e-14)
    assert wf.fresh_flat_length(wf.fresh_flat_depth(0.07)) == pytest.approx(0.07, rel=1e-14)
    r = wf.RoundedFlat(0.625e-3)
    assert r.length == pytest.approx(0.0707107, rel=1e-6)  # Fig. 5 caption: 70.7 mm
    # Eq. 7 literally removes L^2 / (2 pi^2 R) = 8 d / pi^2 at the centre.
    assert r.central_depth == pytest.approx(8 * 0.625e-3 / math.pi**2, rel=1e-12)
    # Lateral extent of the flat on the 300 mm rail head: 19.4 mm.
    assert f.lateral_half_width == pytest.approx(0.0194, abs=1e-4)
    eta = np.linspace(-0.03, 0.03, 61)
    expected = np.maximum(f.depth - circle(RR, eta), 0.0)
    np.testing.assert_allclose(f.depth_distribution(eta), expected, rtol=1e-12, atol=1e-18)


def test_profiles_are_the_paper_equations():
    f = wf.FreshFlat(length=LO)
    xi = np.linspace(-0.04, 0.04, 801)
    z6 = np.where(np.abs(xi) < LO / 2, f.depth, circle(R, xi))
    np.testing.assert_allclose(f.profile(xi), z6, rtol=1e-12, atol=1e-18)
    r = wf.RoundedFlat(f.depth)
    ln = r.length
    cos_term = ln**2 / (4 * R * math.pi**2) * (1 + np.cos(2 * np.pi * xi / ln))
    z7 = circle(R, xi) + np.where(np.abs(xi) <= ln / 2, cos_term, 0.0)
    np.testing.assert_allclose(r.profile(xi), z7, rtol=1e-12, atol=1e-18)
    i = wf.IntermediateFlat.from_fresh(f)
    np.testing.assert_allclose(i.profile(xi), 0.5 * (z6 + z7), rtol=1e-12, atol=1e-18)
    c = wf.CosineFlat(1e-3, 0.09)
    assert c.profile(0.0) == pytest.approx(1e-3, rel=1e-14)
    assert c.profile(0.045) == pytest.approx(float(circle(R, 0.045)), rel=1e-12)
    # Vectorised with shape kept, scalars in give floats out.
    assert f.profile(np.zeros((3, 4))).shape == (3, 4)
    assert isinstance(f.irregularity(0.01), float)


def test_fresh_irregularity_closed_form():
    f = wf.FreshFlat(length=LO)
    s = np.linspace(-0.06, 0.06, 1201)
    exact = np.where(np.abs(s) < LO / 2, circle(R, np.maximum(LO / 2 - np.abs(s), 0.0)), 0.0)
    np.testing.assert_allclose(f.irregularity(s), exact, rtol=1e-12, atol=1e-19)
    # The reference's small-angle form (Lo/2 - |s|)^2 / (2R): the two differ by c(x) - x^2/(2R),
    # largest at the chord end.
    small = np.maximum(LO / 2 - np.abs(s), 0.0) ** 2 / (2 * R)
    bound = float(circle(R, LO / 2)) - (LO / 2) ** 2 / (2 * R)
    assert np.max(np.abs(f.irregularity(s) - small)) <= bound
    assert bound / f.depth < 1e-3
    assert f.irregularity(0.0) == pytest.approx(f.depth, rel=1e-14)


def brute_min(f, half=0.08, n=40001):
    """Minimum of f on a grid, refined on a 2000x finer grid around the best sample. The minima
    sit at kinks (flat corners), where the error is the slope (< 0.2 here) times the spacing."""
    x = np.linspace(-half, half, n)
    k = int(np.argmin(f(x)))
    dx = x[1] - x[0]
    xf = np.linspace(x[k] - 2 * dx, x[k] + 2 * dx, 8001)
    return min(float(np.min(f(xf))), float(np.min(f(x))))


def brute_irregularity(flat, s):
    return brute_min(lambda x: circle(R, x) + flat.removed(x - s))


@pytest.mark.parametrize("name", ["fresh", "rounded", "intermediate", "cosine", "short_cosine"])
def test_irregularity_is_the_minimum(name):
    flat = all_flats()[name]
    for s in np.linspace(-0.05, 0.05, 23):
        r = flat.irregularity(s)
        b = brute_irregularity(flat, s)
        # Fine spacing 2e-9 m times slope < 0.2: 4e-10 m at worst.
        assert r <= b + 1e-15
        assert b - r <= 4e-10
        assert r >= 0.0
        assert r == pytest.approx(flat.irregularity(-s), abs=1e-16)
        if abs(s) >= flat.length / 2:
            assert r == 0.0


@given(
    st.lists(st.floats(1e-7, 2e-4), min_size=3, max_size=12),
    st.floats(-0.04, 0.04),
)
def test_sampled_perimeter_matches_brute_force(bumps, s):
    xi = np.linspace(-0.03, 0.03, len(bumps) + 2)
    removed = np.concatenate([[0.0], bumps, [0.0]])
    z = circle(R, xi) + removed
    flat = wf.SampledPerimeter(xi, z)
    brute = brute_min(
        lambda x: circle(R, x) + np.interp(x - s, xi, removed, left=0.0, right=0.0), half=0.1
    )
    r = flat.irregularity(s)
    assert r <= brute + 1e-15
    # Slopes < 0.2 + 2e-4 / 0.0027 (the steepest bump), fine spacing 2.5e-9 m.
    assert brute - r <= 1e-9
    if abs(s) >= flat.length / 2:
        assert r == 0.0


def centred_gap(flat, s, approach=100e-6, n=51):
    """Gap on an odd grid whose centre element sits on the first contact point."""
    r, x, y = flat.first_contact(s)
    w = flat.contact_window(s, approach)
    hx = min(max(w[1] - x, x - w[0]), 0.074 - abs(x))  # stay within |x| <= R_rail / 4
    hy = max(w[3] - y, y - w[2])
    return flat.gap(s, n, n, window=(x - hx, x + hx, y - hy, y + hy)), (r, x, y)


@given(
    st.sampled_from(["fresh", "rounded", "intermediate", "cosine", "short_cosine"]),
    st.floats(-0.06, 0.06),
    st.floats(5e-6, 150e-6),
    st.booleans(),
)
def test_gap_non_negative_with_zero_minimum(name, s, approach, lateral):
    flat = all_flats(lateral)[name]
    (h, dx, dy, x0, y0), (r, x, y) = centred_gap(flat, s, approach)
    assert h.shape == (51, 51)
    assert np.all(h >= 0.0)
    assert h[25, 25] <= 1e-15  # the first contact point is an element centre: min h = 0
    assert x0 == pytest.approx(x) and y0 == pytest.approx(y)
    assert r == pytest.approx(flat.irregularity(s), abs=0)


@given(
    st.sampled_from(["fresh", "rounded", "intermediate", "cosine"]),
    st.floats(-0.06, 0.06),
    st.floats(5e-6, 300e-6),
)
def test_window_holds_sublevel_set_and_mirror_symmetry(name, s, approach):
    flat = all_flats()[name]
    w = flat.contact_window(s, approach)
    # Evaluate on a window twice as large: every point below the approach is inside w.
    cx, hx = 0.5 * (w[0] + w[1]), (w[1] - w[0])
    big = (cx - hx, cx + hx, -2 * w[3], 2 * w[3])
    h, dx, dy, x0, y0 = flat.gap(s, 101, 81, window=big)
    xs = x0 + (np.arange(101) - 50) * dx
    ys = y0 + (np.arange(81) - 40) * dy
    ii, jj = np.nonzero(h < approach)
    tol = 1e-12
    assert np.all(xs[ii] >= w[0] - tol) and np.all(xs[ii] <= w[1] + tol)
    assert np.all(np.abs(ys[jj]) <= w[3] + tol)
    # The set is not trivially small: the window edges are where h crosses the approach.
    assert len(ii) > 0
    # s -> -s mirrors the gap in x (symmetric flats).
    wm = flat.contact_window(-s, approach)
    assert wm[0] == pytest.approx(-w[1], abs=1e-9) and wm[1] == pytest.approx(-w[0], abs=1e-9)
    hm = flat.gap(-s, 101, 81, window=(-big[1], -big[0], big[2], big[3]))[0]
    np.testing.assert_allclose(hm[::-1, :], h, rtol=0, atol=1e-15)


def test_centred_fresh_flat_is_flat_over_the_chord():
    f = wf.FreshFlat(length=LO)
    h, dx, dy, x0, y0 = f.gap(0.0, 50, 50, window=(-0.02, 0.02, -0.01, 0.01))
    # The chord and the rail head coincide (to round-off of d): complete contact.
    assert np.all(h <= 1e-18)
    # Without the lateral law the rail crown opens the gap away from the centre line instead.
    g = wf.FreshFlat(length=LO, lateral=False).gap(0.0, 50, 50, window=(-0.02, 0.02, -0.01, 0.01))
    np.testing.assert_allclose(
        g[0],
        np.broadcast_to(circle(RR, y0 + (np.arange(50) - 24.5) * dy), (50, 50)),
        rtol=1e-12,
        atol=1e-18,
    )


def test_far_from_the_flat_gap_is_the_round_wheel():
    f = wf.FreshFlat(length=LO)
    h, dx, dy, x0, y0 = f.gap(0.06, 50, 50, approach=100e-6)
    x = x0 + (np.arange(50) - 24.5) * dx
    y = y0 + (np.arange(50) - 24.5) * dy
    expected = circle(R, x)[:, None] + circle(RR, y)[None, :]
    np.testing.assert_allclose(h, expected, rtol=1e-12, atol=1e-19)
    # The window of {h < delta} of the quadric: half-widths sqrt(2 R delta), sqrt(2 Rr delta).
    assert x0 == pytest.approx(0.0, abs=1e-12)
    assert 25 * dx == pytest.approx(1.05 * math.sqrt(2 * R * 100e-6), rel=1e-4)
    assert 25 * dy == pytest.approx(1.05 * math.sqrt(2 * RR * 100e-6), rel=1e-4)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: wf.FreshFlat(), "length, depth"),
        (lambda: wf.FreshFlat(depth=-1e-3), "depth"),
        (lambda: wf.FreshFlat(depth=float("nan")), "depth"),
        (lambda: wf.FreshFlat(depth=0.01), "depth"),
        (lambda: wf.FreshFlat(length=0.05, depth=1e-3), "depth"),
        (lambda: wf.FreshFlat(length=0.05, wheel_radius=0.0), "wheel_radius"),
        (lambda: wf.FreshFlat(length=0.05, rail_radius=-0.3), "rail_radius"),
        (lambda: wf.FreshFlat(length=0.05, lateral="yes"), "lateral"),
        (lambda: wf.RoundedFlat(0.625e-3, length=0.04), "length"),
        (lambda: wf.IntermediateFlat(0.625e-3, length=0.04), "length"),
        (lambda: wf.CosineFlat(0.625e-3, length=0.0), "length"),
        (lambda: wf.SampledPerimeter([0.0, 0.01], [1e-4]), "z"),
        (lambda: wf.SampledPerimeter([0.01, 0.0], [1e-4, 0.0]), "xi"),
        (lambda: wf.SampledPerimeter([0.0, 0.01], [-1e-4, 0.0]), "z"),
        (lambda: wf.SampledPerimeter([0.0, 0.01], [0.0, float(circle(R, 0.01))]), "z"),
        (lambda: wf.FreshFlat(length=0.05).gap(0.0, 1, 50), "nx"),
        (lambda: wf.FreshFlat(length=0.05).gap(float("inf")), "s"),
        (lambda: wf.FreshFlat(length=0.05).gap(0.0, force=-1.0), "force"),
        (lambda: wf.FreshFlat(length=0.05).gap(0.0, window=(0.0, 0.0, -1e-3, 1e-3)), "window"),
        (lambda: wf.FreshFlat(length=0.05).gap(0.0, window=(-1.0, 1.0, -1e-3, 1e-3)), "window"),
        (lambda: wf.FreshFlat(length=0.05).irregularity([0.0, float("nan")]), "s"),
        (lambda: wf.FreshFlat(length=0.05).contact_window(0.0, 0.0), "approach"),
    ],
)
def test_bad_input_is_a_value_error(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize(
    "flat",
    [
        wf.FreshFlat(length=0.05),
        wf.RoundedFlat(depth=0.625e-3),
        wf.IntermediateFlat(depth=0.625e-3, length=0.08),
        wf.CosineFlat(depth=0.3e-3, length=0.09, lateral=False),
        wf.SampledPerimeter(np.linspace(-0.02, 0.02, 41), np.full(41, 0.5e-3)),
    ],
    ids=lambda f: type(f).__name__,
)
def test_flats_pickle_to_the_same_flat(flat):
    import pickle

    back = pickle.loads(pickle.dumps(flat))
    assert type(back) is type(flat)
    assert back.params() == flat.params()
    s = np.linspace(-0.06, 0.06, 241)
    np.testing.assert_array_equal(back.irregularity(s), flat.irregularity(s))
