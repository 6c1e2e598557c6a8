"""Property tests of the normal contact solve on random smooth gaps (hypothesis)."""

import numpy as np
import pytest
import wheelflat_rs as wf
from hypothesis import given
from hypothesis import strategies as st


@st.composite
def smooth_problems(draw, max_n=28):
    """A random smooth convex-ish gap with min 0 on a PCA that fits its contact."""
    nx = draw(st.integers(10, max_n))
    ny = draw(st.integers(10, max_n))
    cx = draw(st.floats(0.2, 5.0))
    cy = draw(st.floats(0.2, 5.0))
    force = draw(st.floats(1e3, 2e5))
    amp = draw(st.floats(0.0, 0.15))
    kx = draw(st.floats(0.5, 2.0))
    ky = draw(st.floats(0.5, 2.0))
    phase = draw(st.floats(0.0, 2 * np.pi))
    h = wf.hertz(force, 0.5 / cx, 0.5 / cy)
    dx, dy = 2 * 1.7 * h.a / nx, 2 * 1.7 * h.b / ny
    x = (np.arange(nx) - (nx - 1) / 2) * dx
    y = (np.arange(ny) - (ny - 1) / 2) * dy
    q = cx * x[:, None] ** 2 + cy * y[None, :] ** 2
    # Smooth perturbation, small against the quadric over the contact (relative amplitude amp).
    wave = np.cos(kx * np.pi * x[:, None] / h.a + phase) * np.cos(ky * np.pi * y[None, :] / h.b)
    gap = q + amp * h.approach * wave
    gap -= gap.min()
    return gap, dx, dy, force


def dense_residuals(gap, dx, dy, s):
    a_mat = wf.influence_matrix(*gap.shape, dx, dy)
    g = gap.ravel() - s.approach + a_mat @ s.pressure.ravel()
    scale = s.approach - gap.min()
    on = s.pressure.ravel() > 0
    return np.abs(g[on]).max() / scale, max(0.0, -g[~on].min(initial=0.0)) / scale


@given(smooth_problems())
def test_invariants_and_norm_cg_agree(problem):
    gap, dx, dy, force = problem
    cg = wf.solve_normal_contact(gap, dx, dy, force=force, method="cg")
    nm = wf.solve_normal_contact(gap, dx, dy, force=force, method="norm")
    for s in (cg, nm):
        assert (s.pressure >= 0).all()
        assert dx * dy * s.pressure.sum() == pytest.approx(force, rel=1e-10)
        in_contact, penetration = dense_residuals(gap, dx, dy, s)
        assert in_contact < 1e-8 and penetration < 1e-8
        assert np.array_equal(s.contact_mask, s.pressure > 0)
    assert cg.approach == pytest.approx(nm.approach, rel=1e-8)
    assert np.abs(cg.pressure - nm.pressure).max() < 1e-6 * nm.pressure.max()


@given(smooth_problems(), st.sampled_from(["cg", "norm"]))
def test_mirror_and_transpose(problem, method):
    gap, dx, dy, force = problem
    base = wf.solve_normal_contact(gap, dx, dy, force=force, method=method)
    tol = 1e-7 * base.pressure.max()
    mx = wf.solve_normal_contact(gap[::-1, :], dx, dy, force=force, method=method)
    assert np.abs(mx.pressure - base.pressure[::-1, :]).max() < tol
    my = wf.solve_normal_contact(gap[:, ::-1], dx, dy, force=force, method=method)
    assert np.abs(my.pressure - base.pressure[:, ::-1]).max() < tol
    tr = wf.solve_normal_contact(gap.T, dy, dx, force=force, method=method)
    assert np.abs(tr.pressure - base.pressure.T).max() < tol
    assert tr.approach == pytest.approx(base.approach, rel=1e-9)


@given(smooth_problems(), st.floats(0.1, 10.0), st.floats(0.1, 10.0))
def test_length_and_modulus_scaling(problem, lam, s_e):
    """Lengths x lam and force x lam^2: same pressures, approach x lam. E x s, force x s: p x s."""
    gap, dx, dy, force = problem
    base = wf.solve_normal_contact(gap, dx, dy, force=force)
    big = wf.solve_normal_contact(lam * gap, lam * dx, lam * dy, force=lam**2 * force)
    assert big.approach == pytest.approx(lam * base.approach, rel=1e-8)
    assert np.abs(big.pressure - base.pressure).max() < 1e-7 * base.pressure.max()
    stiff = wf.solve_normal_contact(gap, dx, dy, force=s_e * force, E=s_e * 210e9)
    assert stiff.approach == pytest.approx(base.approach, rel=1e-8)
    assert np.abs(stiff.pressure - s_e * base.pressure).max() < 1e-7 * s_e * base.pressure.max()


@given(smooth_problems(max_n=20))
def test_approach_grows_with_force(problem):
    gap, dx, dy, force = problem
    forces = force * np.array([0.2, 0.4, 0.6, 0.8, 1.0])
    sols = wf.solve_normal_contact_batch(np.stack([gap] * 5), dx, dy, forces=forces)
    approaches = [s.approach for s in sols]
    assert all(b > a for a, b in zip(approaches, approaches[1:], strict=False))
    areas = [s.contact_area for s in sols]
    assert all(b >= a for a, b in zip(areas, areas[1:], strict=False))


@given(st.integers(1, 9), st.integers(1, 9), st.floats(1e-5, 1e-2), st.floats(0.2, 5.0))
def test_influence_matrix_symmetric_positive_definite(nx, ny, dx, aspect):
    a_mat = wf.influence_matrix(nx, ny, dx, aspect * dx)
    assert np.array_equal(a_mat, a_mat.T)
    assert np.linalg.eigvalsh(a_mat).min() > 0
    # All coefficients positive, largest on the diagonal.
    assert (a_mat > 0).all() and np.allclose(a_mat.max(axis=1), np.diag(a_mat))
    # E* scaling: A ~ 1/E*.
    a2 = wf.influence_matrix(nx, ny, dx, aspect * dx, E=2 * 210e9)
    assert np.allclose(a2, a_mat / 2, rtol=1e-13, atol=0)
    # Love's centre coefficient, 4 (a asinh(b/a) + b asinh(a/b)) / (pi E*) for half-sides a, b,
    # with the steel-on-steel E* computed here.
    a, b = dx / 2, aspect * dx / 2
    e_star = 1 / (2 * (1 - 0.3**2) / 210e9)
    centre = 4 * (a * np.arcsinh(b / a) + b * np.arcsinh(a / b)) / (np.pi * e_star)
    np.testing.assert_allclose(np.diag(a_mat), centre, rtol=1e-12)


@given(st.lists(st.floats(1e4, 2e5), min_size=1, max_size=6), st.sampled_from(["cg", "norm"]))
def test_batch_bitwise_equals_one_by_one(forces, method):
    h = wf.hertz(2e5)
    from contact_cases import quadric_gap

    gap, dx, dy = quadric_gap(16, h.a, h.b, 1.0, 1 / 0.6)
    batch = wf.solve_normal_contact_batch([gap] * len(forces), dx, dy, forces=forces, method=method)
    for f, s in zip(forces, batch, strict=True):
        one = wf.solve_normal_contact(gap, dx, dy, force=f, method=method)
        assert np.array_equal(s.pressure, one.pressure) and s.approach == one.approach
        assert s.iterations == one.iterations


def test_batch_same_bits_with_one_or_two_threads():
    """The rayon pool size (RAYON_NUM_THREADS, read at start-up) does not change a bit."""
    import os
    import subprocess
    import sys

    script = (
        "import numpy as np, wheelflat_rs as wf, sys\n"
        "sys.path.insert(0, 'tests')\n"
        "from contact_cases import hertz_case\n"
        "gap, dx, dy, _ = hertz_case(24)\n"
        "f = np.linspace(2e4, 1e5, 40)\n"
        "s = wf.solve_normal_contact_batch([gap] * 40, dx, dy, forces=f)\n"
        "sys.stdout.write(np.stack([x.pressure for x in s]).tobytes().hex())\n"
    )
    out = []
    for threads in ("1", "2"):
        env = {**os.environ, "RAYON_NUM_THREADS": threads}
        res = subprocess.run(
            [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
        )
        out.append(res.stdout)
    assert out[0] == out[1] and len(out[0]) > 0
