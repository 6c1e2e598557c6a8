"""Contact tables: Hertz limit, complete contact on the flat, monotonicity, symmetry, no clipping,
fit and inverse, storage."""

import io
import json

import numpy as np
import pytest
import wheelflat_rs as wf
from hypothesis import given
from hypothesis import strategies as st

FORCES = np.array([10e3, 30e3, 60e3, 100e3, 160e3, 250e3])


@pytest.fixture(scope="module")
def fresh():
    return wf.FreshFlat(length=0.05)


@pytest.fixture(scope="module")
def small_table(fresh):
    positions = np.array([-0.06, -0.03, -0.02, -0.01, 0.0, 0.01, 0.02, 0.03, 0.06])
    return wf.contact_table(fresh, positions, FORCES, tol=1e-9)


def test_far_from_the_flat_is_hertz(small_table):
    t = small_table
    hz = [wf.hertz(f, 0.5, 0.3) for f in FORCES]
    d_h = np.array([h.approach for h in hz])
    for i in (0, len(t.positions) - 1):  # s = -60 and +60 mm: the flat is out of contact
        np.testing.assert_allclose(t.approach[i], d_h, rtol=1e-3)
    fit = t.fit()
    k_h = hz[0].stiffness_constant
    for i in (0, len(t.positions) - 1):
        assert fit.a[i] == pytest.approx(1.5, abs=0.01)
        assert fit.K[i] == pytest.approx(k_h, rel=5e-3)
        assert fit.rms[i] < 1e-3


def test_centred_fresh_flat_is_complete_contact(small_table):
    t = small_table
    i = int(np.argmin(np.abs(t.positions)))
    fit = t.fit()
    # The chord lies on the rail head: the contact area barely grows with the load (a -> 1).
    assert fit.a[i] == pytest.approx(1.0, abs=0.1)
    assert t.contact_area[i, -1] / t.contact_area[i, 0] < 1.3
    # ... and the centred flat is stiffer than the round wheel, softer near its edges.
    d_h100 = wf.hertz(100e3, 0.5, 0.3).approach
    j = int(np.nonzero(FORCES == 100e3)[0][0])
    assert t.approach[i, j] < d_h100
    edge = int(np.nonzero(np.isclose(t.positions, 0.02))[0][0])
    assert t.approach[edge, j] > d_h100


def test_monotone_and_symmetric(small_table):
    t = small_table
    assert np.all(np.diff(t.approach, axis=1) > 0)
    # s and -s mirror each other for the symmetric fresh flat.
    np.testing.assert_allclose(t.approach, t.approach[::-1], rtol=1e-6)
    np.testing.assert_allclose(t.pca_x0, -t.pca_x0[::-1], atol=1e-12)


@given(
    st.sampled_from(["fresh", "rounded", "intermediate"]),
    st.floats(0.0005, 0.05),
)
def test_monotone_in_force_and_mirror_symmetric_anywhere(kind, s):
    fresh = wf.FreshFlat(length=0.05)
    flat = {
        "fresh": fresh,
        "rounded": wf.RoundedFlat.from_fresh(fresh),
        "intermediate": wf.IntermediateFlat.from_fresh(fresh),
    }[kind]
    t = wf.contact_table(flat, [-s, s], [20e3, 80e3, 200e3], tol=1e-9)
    assert np.all(np.diff(t.approach, axis=1) > 0)
    assert np.all(t.approach > 0)
    # The flats are symmetric: s and -s are mirror images (to the solver tolerance).
    np.testing.assert_allclose(t.approach[0], t.approach[1], rtol=1e-6)


def _flat(name):
    fresh = wf.FreshFlat(length=0.05)
    return {
        "fresh": fresh,
        "rounded": wf.RoundedFlat.from_fresh(fresh),
        # Shorter than its convexity limit pi sqrt(2 R d) = 78.5 mm: two basins, two patches.
        "short_cosine": wf.CosineFlat(fresh.depth, 0.05),
    }[name]


@pytest.mark.parametrize(
    ("name", "s", "force"),
    [
        ("fresh", 0.0, 250e3),
        ("fresh", 0.02, 100e3),
        ("fresh", 0.024, 250e3),
        ("fresh", -0.026, 30e3),
        ("fresh", 0.03, 250e3),
        ("fresh", 0.012, 10e3),
        ("rounded", 0.02, 250e3),
        ("short_cosine", 0.0, 100e3),
        ("short_cosine", 0.003, 250e3),
    ],
)
def test_fitted_pca_never_clips(name, s, force):
    """The contact solved on a much larger PCA lies inside the table's fitted PCA."""
    _check_no_clip(_flat(name), s, force)


@given(
    st.sampled_from(["fresh", "rounded", "short_cosine"]),
    st.floats(-0.045, 0.045),
    st.floats(10e3, 250e3),
)
def test_fitted_pca_never_clips_anywhere(name, s, force):
    _check_no_clip(_flat(name), s, force)


def _check_no_clip(flat, s, force):
    t = wf.contact_table(flat, [s], [force], tol=1e-9)
    dx, dy, x0, y0 = (float(v[0, 0]) for v in (t.pca_dx, t.pca_dy, t.pca_x0, t.pca_y0))
    fitted = (x0 - 25 * dx, x0 + 25 * dx, y0 - 25 * dy, y0 + 25 * dy)
    big = (x0 - 45 * dx, x0 + 45 * dx, y0 - 45 * dy, y0 + 45 * dy)
    h, bdx, bdy, bx0, by0 = flat.gap(s, 90, 90, window=big)
    sol = wf.solve_normal_contact(h, bdx, bdy, force=force, tol=1e-9)
    ii, jj = np.nonzero(sol.contact_mask)
    x = bx0 + (ii - 44.5) * bdx
    y = by0 + (jj - 44.5) * bdy
    assert x.min() - bdx / 2 >= fitted[0] and x.max() + bdx / 2 <= fitted[1]
    assert y.min() - bdy / 2 >= fitted[2] and y.max() + bdy / 2 <= fitted[3]
    # Same elements (same size and alignment), only more of them: the fitted PCA lost nothing,
    # so the approach is the same to the solver tolerance.
    assert sol.approach == pytest.approx(t.approach[0, 0], rel=1e-6)


def test_fit_and_inverse(small_table):
    t = small_table
    fit = t.fit()
    assert fit.K.shape == fit.a.shape == t.positions.shape
    assert fit.residual.shape == t.approach.shape
    # Independent check of the log-space least squares: numpy's polyfit.
    for i in range(len(t.positions)):
        a, logk = np.polyfit(np.log(t.approach[i]), np.log(t.forces), 1)
        assert fit.a[i] == pytest.approx(a, rel=1e-10)
        assert fit.K[i] == pytest.approx(np.exp(logk), rel=1e-9)
    # Interpolation reproduces the table at its nodes; the fit to its residuals.
    S, F = np.meshgrid(t.positions, t.forces, indexing="ij")
    np.testing.assert_allclose(t.force(t.approach, S, method="interp"), F, rtol=1e-10)
    np.testing.assert_allclose(
        t.force(t.approach, S, method="fit"), F * (1 + fit.residual), rtol=1e-10
    )
    # Between positions: linear in s; no contact, no force.
    mid = t.force(t.approach[4, 3], 0.005, method="interp")
    assert min(F[4, 3], t.force(t.approach[4, 3], 0.01, method="interp")) <= mid
    assert t.force(-1e-6, 0.0) == 0.0 and t.force(0.0, 0.0, method="interp") == 0.0
    with pytest.raises(ValueError, match="position"):
        t.force(1e-4, 0.1)
    assert t.force(1e-4, 0.1, outside="nearest") == t.force(1e-4, 0.06)
    with pytest.raises(ValueError, match="method"):
        t.force(1e-4, 0.0, method="spline")


def test_save_load_round_trip_and_provenance(small_table, fresh, tmp_path):
    path = tmp_path / "fresh.npz"
    small_table.save(path)
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["metadata"][()]))
    assert meta["flat"]["kind"] == "fresh" and meta["grid"] == [50, 50]
    assert meta["package_version"] == wf.__version__ and meta["tol"] == 1e-9
    t = wf.ContactTable.load(path, flat=fresh, E=210e9, nu=0.3)
    np.testing.assert_array_equal(t.approach, small_table.approach)
    np.testing.assert_array_equal(t.positions, small_table.positions)
    with pytest.raises(ValueError, match="different flat"):
        wf.ContactTable.load(path, flat=wf.RoundedFlat.from_fresh(fresh))
    with pytest.raises(ValueError, match="different flat"):
        wf.ContactTable.load(path, flat=wf.FreshFlat(length=0.05, lateral=False))
    with pytest.raises(ValueError, match="different material"):
        wf.ContactTable.load(path, flat=fresh, E=200e9)
    # A file with an object array is refused (no unpickling).
    bad = tmp_path / "bad.npz"
    np.savez(bad, metadata=np.array([{"format": 1}], dtype=object))
    with pytest.raises(ValueError):
        wf.ContactTable.load(bad)


def test_progress_bar_and_bad_input(fresh, capsys):
    import sys

    buf = io.StringIO()
    old = sys.stderr
    sys.stderr = buf
    try:
        wf.contact_table(fresh, [0.05, 0.06], [50e3, 100e3], progress=True, chunk_size=1)
    finally:
        sys.stderr = old
    assert "contact table" in buf.getvalue() and "4/4" in buf.getvalue()
    with pytest.raises(ValueError, match="forces"):
        wf.contact_table(fresh, [0.0], [100e3, 50e3])
    with pytest.raises(ValueError, match="forces"):
        wf.contact_table(fresh, [0.0], [-1.0])
    with pytest.raises(ValueError, match="positions"):
        wf.contact_table(fresh, [0.0, np.nan], [1e3])
    with pytest.raises(ValueError, match="grid"):
        wf.contact_table(fresh, [0.0], [1e3], grid=(2, 50))
    with pytest.raises(ValueError, match="flat"):
        wf.contact_table("fresh", [0.0], [1e3])
    with pytest.raises(ValueError, match="method"):
        wf.contact_table(fresh, [0.0], [1e3], method="magic")
    with pytest.raises(ValueError, match="nu"):
        wf.contact_table(fresh, [0.0], [1e3], nu=0.7)


def test_gap_at_force_is_fitted_to_the_contact(fresh):
    h, dx, dy, x0, y0 = fresh.gap(0.06, 50, 50, force=100e3)
    hz = wf.hertz(100e3, 0.5, 0.3)
    assert hz.a < 25 * dx < 1.25 * hz.a
    assert hz.b < 25 * dy < 1.25 * hz.b
    assert h.min() >= 0.0


def test_same_bits_with_one_thread(small_table):
    """Positions run in parallel, each depending only on its own inputs: one thread gives the
    same bits."""
    import os
    import subprocess
    import sys

    code = (
        "import numpy as np, wheelflat_rs as wf, sys\n"
        "pos = np.array([-0.06, -0.03, -0.02, -0.01, 0.0, 0.01, 0.02, 0.03, 0.06])\n"
        "f = np.array([10e3, 30e3, 60e3, 100e3, 160e3, 250e3])\n"
        "t = wf.contact_table(wf.FreshFlat(length=0.05), pos, f, tol=1e-9)\n"
        "sys.stdout.write(t.approach.tobytes().hex())\n"
    )
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout
    assert out == small_table.approach.tobytes().hex()


@pytest.mark.parametrize("s", [0.005, 0.01, -0.005])
def test_small_forces_on_the_fresh_flats_edge_are_resolved(s):
    """At a few newtons the contact on the fresh flat's edge is micrometres wide. It stays on
    the edge (x = |s| - Lo/2 from the contact point, the first contact point) and its approach
    grows with the force all the way down (it used to jump to a coarse PCA over the whole flat,
    with approaches of micrometres at 2-10 N, larger than at 20 N)."""
    flat = wf.FreshFlat(length=0.05)
    _, x_edge, _ = flat.first_contact(s)
    forces = [2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 1000.0]
    approaches = []
    for f in forces:
        c = wf.flat_contact(flat, s, f)
        rows = np.nonzero((c.pressure > 0).any(axis=1))[0]
        xs = c.x0 + (rows - 0.5 * (c.pressure.shape[0] - 1)) * c.dx  # element centres
        assert np.all(np.abs(xs - x_edge) < 1e-3), (f, x_edge, xs)
        assert rows.size >= 10, f"F = {f} N resolved by {rows.size} rows only"
        approaches.append(c.approach)
    assert np.all(np.diff(approaches) > 0), approaches
