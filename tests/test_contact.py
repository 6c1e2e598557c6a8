"""Contact core against closed forms: Love's coefficients, Hertz, and the grid solve."""

import math

import numpy as np
import pytest
import wheelflat_rs as wf
from contact_cases import E_STAR, hertz_case, quadric_gap


def test_combined_modulus_steel():
    assert wf.combined_modulus(210e9, 0.3, 210e9, 0.3) == pytest.approx(115.3846e9, rel=1e-6)
    # Rigid rail: E* = E / (1 - nu^2) of the wheel.
    assert wf.combined_modulus(1e9, 0.0, 1e30, 0.0) == pytest.approx(1e9, rel=1e-12)


def test_hertz_physics_reference_values():
    h = wf.hertz(100e3, wheel_radius=0.5, rail_radius=0.3)
    assert h.stiffness_constant == pytest.approx(9.626e10, rel=1e-3)
    assert h.approach == pytest.approx(102.57e-6, rel=1e-4)
    assert h.a == pytest.approx(7.458e-3, rel=1e-3)
    assert h.b == pytest.approx(5.308e-3, rel=1e-3)
    assert h.p0 == pytest.approx(1.206e9, rel=1e-3)
    assert h.p0 == pytest.approx(3 * 100e3 / (2 * math.pi * h.a * h.b), rel=1e-12)
    assert 100e3 == pytest.approx(h.stiffness_constant * h.approach**1.5, rel=1e-12)


def test_hertz_b_smaller_than_a_swaps_axes():
    h1 = wf.hertz(5e4, wheel_radius=0.5, rail_radius=0.3)
    h2 = wf.hertz(5e4, wheel_radius=0.3, rail_radius=0.5)
    assert h2.a == pytest.approx(h1.b, rel=1e-13) and h2.b == pytest.approx(h1.a, rel=1e-13)
    assert h2.approach == pytest.approx(h1.approach, rel=1e-13)
    assert h2.eccentricity == pytest.approx(h1.eccentricity, rel=1e-12)


def test_hertz_circle():
    # Gap x^2/(2R) + y^2/(2R): circle, a^3 = 3 F R / (4 E*), delta = a^2 / R (Johnson 4.22).
    h = wf.hertz(1e4, wheel_radius=0.4, rail_radius=0.4)
    a = (3 * 1e4 * 0.4 / (4 * E_STAR)) ** (1 / 3)
    assert h.a == pytest.approx(a, rel=1e-12) and h.b == pytest.approx(a, rel=1e-12)
    assert h.approach == pytest.approx(a * a / 0.4, rel=1e-12)


def test_influence_matrix_love_centre_value_and_spd():
    dx = 2e-3
    a_mat = wf.influence_matrix(4, 5, dx, dx)
    assert a_mat.shape == (20, 20)
    centre = 8 * (dx / 2) * math.asinh(1) / (math.pi * E_STAR)
    assert np.allclose(np.diag(a_mat), centre, rtol=1e-13)
    assert np.array_equal(a_mat, a_mat.T)
    assert np.linalg.eigvalsh(a_mat).min() > 0


@pytest.mark.parametrize("method", ["cg", "norm"])
def test_hertz_50x50_physics_case(method):
    gap, dx, dy, h = hertz_case(50)
    s = wf.solve_normal_contact(gap, dx, dy, force=1e5, method=method)
    assert s.method == method
    assert abs(s.approach / h.approach - 1) < 1e-3
    assert abs(s.pressure.max() / h.p0 - 1) < 1e-2
    assert s.force == pytest.approx(1e5, rel=1e-12)
    assert s.pressure.shape == (50, 50) and s.contact_mask.dtype == bool
    assert s.residual["complementarity"] <= 1e-10
    assert s.residual["force_balance"] <= 1e-10
    # Contact area close to the Hertz ellipse's.
    assert s.contact_area == pytest.approx(math.pi * h.a * h.b, rel=0.03)
    # The pressure field follows the Hertz ellipsoid.
    x = (np.arange(50) - 24.5) * dx
    y = (np.arange(50) - 24.5) * dy
    rho = 1 - (x[:, None] / h.a) ** 2 - (y[None, :] / h.b) ** 2
    ph = h.p0 * np.sqrt(np.clip(rho, 0, None))
    assert np.abs(s.pressure - ph).max() < 0.05 * h.p0


@pytest.mark.parametrize(
    "wheel_radius, rail_radius",
    [(0.5, 0.3), (0.3, 0.5), (0.5, 0.5), (0.5, 0.08), (0.05, 0.6)],
)
def test_hertz_other_curvature_ratios(wheel_radius, rail_radius):
    gap, dx, dy, h = hertz_case(50, force=3e4, wheel_radius=wheel_radius, rail_radius=rail_radius)
    s = wf.solve_normal_contact(gap, dx, dy, force=3e4)
    assert abs(s.approach / h.approach - 1) < 1e-3
    assert abs(s.pressure.max() / h.p0 - 1) < 1e-2


def test_grid_convergence_toward_hertz():
    errors = []
    for n in (12, 24, 48, 96):
        gap, dx, dy, h = hertz_case(n)
        s = wf.solve_normal_contact(gap, dx, dy, force=1e5, method="cg")
        errors.append(abs(s.approach / h.approach - 1))
    assert all(e2 < e1 for e1, e2 in zip(errors, errors[1:], strict=False)), errors
    assert errors[-1] < 0.25 * errors[0]


def test_prescribed_approach_matches_prescribed_force():
    gap, dx, dy, h = hertz_case(40)
    sf = wf.solve_normal_contact(gap, dx, dy, force=1e5)
    sa = wf.solve_normal_contact(gap, dx, dy, approach=sf.approach)
    assert sa.force == pytest.approx(1e5, rel=1e-8)
    assert np.allclose(sa.pressure, sf.pressure, rtol=0, atol=1e-7 * sf.pressure.max())
    none = wf.solve_normal_contact(gap, dx, dy, approach=-1e-6)
    assert none.force == 0 and not none.contact_mask.any()


def test_warm_start_gives_same_answer_in_fewer_iterations():
    gap, dx, dy, _ = hertz_case(64)
    cold = wf.solve_normal_contact(gap, dx, dy, force=1e5, method="cg")
    near = wf.solve_normal_contact(gap, dx, dy, force=1.05e5, method="cg")
    warm = wf.solve_normal_contact(
        gap, dx, dy, force=1e5, method="cg", initial_pressure=near.pressure
    )
    assert warm.iterations < cold.iterations
    assert np.allclose(warm.pressure, cold.pressure, rtol=0, atol=1e-7 * cold.pressure.max())
    small, sdx, sdy = quadric_gap(20, 6e-3, 6e-3, 1.0, 1.0)
    nwarm = wf.solve_normal_contact(small, sdx, sdy, force=1e4, method="norm")
    again = wf.solve_normal_contact(
        small, sdx, sdy, force=1e4, method="norm", initial_pressure=nwarm.pressure
    )
    assert again.iterations == 1
    assert np.allclose(again.pressure, nwarm.pressure, rtol=1e-10, atol=1e-6)


def test_auto_method_and_batch_api():
    gap, dx, dy, _ = hertz_case(30)
    forces = np.linspace(5e4, 1.2e5, 6)
    batch = wf.solve_normal_contact_batch(np.stack([gap] * 6), dx, dy, forces=forces)
    assert len(batch) == 6
    for f, s in zip(forces, batch, strict=True):
        one = wf.solve_normal_contact(gap, dx, dy, force=f)
        assert s.method == one.method
        assert np.array_equal(s.pressure, one.pressure)
        assert s.approach == one.approach
    # Per-problem spacings, different shapes, and approaches.
    g2, dx2, dy2, _ = hertz_case(20)
    mixed = wf.solve_normal_contact_batch(
        [gap, g2], dxs=[dx, dx2], dys=[dy, dy2], approaches=[1e-4, 1e-4]
    )
    assert mixed[0].pressure.shape == (30, 30) and mixed[1].pressure.shape == (20, 20)
    assert wf.solve_normal_contact_batch([], dx, dy, forces=[]) == []


def test_batch_stacked_array_and_list_give_the_same_results():
    # Different gaps (a shifted approach field) and warm starts: the (n, nx, ny) array and the
    # list of its slices are the same problems, so every field of every result is the same.
    gap, dx, dy, _ = hertz_case(20)
    gaps = np.stack([gap * (1 + 0.05 * k) for k in range(5)])
    forces = np.linspace(4e4, 1e5, 5)
    warm = np.stack([s.pressure for s in wf.solve_normal_contact_batch(gaps, dx, dy, forces=5e4)])
    stacked = wf.solve_normal_contact_batch(gaps, dx, dy, forces=forces, initial_pressures=warm)
    listed = wf.solve_normal_contact_batch(
        [g.copy() for g in gaps], dx, dy, forces=forces, initial_pressures=[p.copy() for p in warm]
    )
    for s, t in zip(stacked, listed, strict=True):
        assert np.array_equal(s.pressure, t.pressure)
        assert np.array_equal(s.contact_mask, t.contact_mask)
        assert (s.approach, s.force, s.contact_area) == (t.approach, t.force, t.contact_area)
        assert (s.iterations, s.residual, s.method) == (t.iterations, t.residual, t.method)
    assert not np.array_equal(stacked[0].pressure, stacked[1].pressure)


def test_batch_hands_each_problem_over_in_an_array_of_its_own():
    # The binding's borrow check costs O(n^2) for n views of one base; each problem must reach it
    # with a base of its own, with the values unchanged and the caller's array untouched.
    from wheelflat_rs.contact import _base, _own_bases

    stacked = np.arange(24.0).reshape(4, 2, 3)
    before = stacked.copy()
    own = _own_bases(list(stacked))
    assert len({id(_base(a)) for a in own}) == 4
    for a, b in zip(own, stacked, strict=True):
        assert np.array_equal(a, b)
    assert np.array_equal(stacked, before)
    separate = [np.zeros((2, 2)), np.ones((2, 2))]
    assert all(a is b for a, b in zip(_own_bases(separate), separate, strict=True))


@pytest.mark.parametrize("shape", [(48, 48), (50, 36), (64, 20)])
def test_symmetric_gap_half_grid_matches_the_whole_grid(shape):
    # A gap exactly symmetric across y is solved on the half grid; the same gap with one
    # element off by a few ulps is solved on the whole grid: the answers agree.
    nx, ny = shape
    h = wf.hertz(1e5, 0.5, 0.3)
    gap, dx, dy = quadric_gap(nx, h.a, h.b, 1.0, 1 / 0.6, margin=1.4, ny=ny)
    assert np.array_equal(gap, gap[:, ::-1])
    broken = gap.copy()
    broken[nx // 3, 1] *= 1 + 4e-16
    assert not np.array_equal(broken, broken[:, ::-1])
    for load in ({"force": 1e5}, {"approach": h.approach}):
        half = wf.solve_normal_contact(gap, dx, dy, method="cg", **load)
        whole = wf.solve_normal_contact(broken, dx, dy, method="cg", **load)
        peak = whole.pressure.max()
        assert np.abs(half.pressure - whole.pressure).max() < 1e-7 * peak
        assert half.force == pytest.approx(whole.force, rel=1e-8)
        assert half.approach == pytest.approx(whole.approach, rel=1e-8)
        assert np.array_equal(half.pressure, half.pressure[:, ::-1])


def test_default_solver_does_not_stall_on_a_contact_of_a_few_elements():
    # A Hertz gap whose contact covers 6 elements: CG stalled on it ("did not converge"), NORM
    # solves it exactly; the default method now falls back to NORM. Hertz gives the reference.
    import math

    nx, ny = 33, 31
    dx = float(np.geomspace(0.02e-3, 0.3e-3, 30)[28])
    R, Rr = 0.5, 0.3
    x = (np.arange(nx) - (nx - 1) / 2 - 0.5) * dx
    y = (np.arange(ny) - (ny - 1) / 2) * dx
    h = x[:, None] ** 2 / (2 * R) + y[None, :] ** 2 / (2 * Rr)
    h -= h.min()
    s = wf.solve_normal_contact(h, dx, dx, force=10.0)
    n = wf.solve_normal_contact(h, dx, dx, force=10.0, method="norm")
    assert s.method == "norm" and s.force == pytest.approx(10.0, rel=1e-9)
    assert np.array_equal(s.pressure, n.pressure)
    assert 2 <= s.contact_mask.sum() <= 8
    # On so coarse a grid the approach is Hertz's only roughly; the order must be right.
    hz = wf.hertz(10.0, wheel_radius=R, rail_radius=Rr)
    assert 0.3 < s.approach / hz.approach < 3.0
    assert math.isfinite(s.approach)
    with pytest.raises(wf.ConvergenceError):
        wf.solve_normal_contact(h, dx, dx, force=10.0, method="cg")
