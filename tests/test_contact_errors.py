"""Bad input to the contact functions: clear exceptions, never a panic or a silent answer."""

import numpy as np
import pytest
import wheelflat_rs as wf
from contact_cases import hertz_case

GAP, DX, DY, _ = hertz_case(24)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"force": 0.0}, "force"),
        ({"force": -1.0}, "force"),
        ({"force": float("nan")}, "force"),
        ({"force": 1e5, "E": -1.0}, "invalid E: "),
        ({"force": 1e5, "E": 0.0}, "invalid E: "),
        ({"force": 1e5, "nu": 0.7}, "invalid nu: "),
        ({"force": 1e5, "dx": 0.0}, "dx"),
        ({"force": 1e5, "dy": -1e-3}, "dy"),
        ({"force": 1e5, "dx": float("inf")}, "dx"),
        ({"force": 1e5, "approach": 1e-4}, "exactly one"),
        ({}, "exactly one"),
        ({"approach": float("nan")}, "approach"),
        ({"force": 1e5, "method": "magic"}, "method"),
        ({"force": 1e5, "tol": 0.0}, "tol"),
        ({"force": 1e5, "tol": float("nan")}, "tol"),
        ({"force": 1e5, "max_iter": 0}, "max_iter"),
    ],
)
def test_bad_scalars(kwargs, match):
    args = {"dx": DX, "dy": DY, **kwargs}
    with pytest.raises(ValueError, match=match):
        wf.solve_normal_contact(GAP, **args)


@pytest.mark.parametrize(
    "gap, match",
    [
        (np.zeros((0, 5)), "gap"),
        (np.zeros((5, 0)), "gap"),
        (np.zeros(10), "gap"),
        (np.zeros((2, 2, 2)), "gap"),
        (np.where(np.arange(24 * 24).reshape(24, 24) == 7, np.nan, GAP), r"gap\[7\]"),
        (np.where(np.arange(24 * 24).reshape(24, 24) == 3, np.inf, GAP), r"gap\[3\]"),
    ],
)
def test_bad_gap_arrays(gap, match):
    with pytest.raises(ValueError, match=match):
        wf.solve_normal_contact(gap, DX, DY, force=1e5)


def test_bad_initial_pressure():
    with pytest.raises(ValueError, match="initial_pressure"):
        wf.solve_normal_contact(GAP, DX, DY, force=1e5, initial_pressure=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="initial_pressure"):
        wf.solve_normal_contact(GAP, DX, DY, force=1e5, initial_pressure=-np.ones_like(GAP))
    bad = np.zeros_like(GAP)
    bad[1, 1] = np.nan
    with pytest.raises(ValueError, match="initial_pressure"):
        wf.solve_normal_contact(GAP, DX, DY, force=1e5, initial_pressure=bad)


@pytest.mark.parametrize("method", ["cg", "norm"])
def test_pca_too_small(method):
    gap, dx, dy, _ = hertz_case(20, margin=0.8)
    with pytest.raises(wf.PcaTooSmallError, match="too small"):
        wf.solve_normal_contact(gap, dx, dy, force=1e5, method=method)


@pytest.mark.parametrize("method", ["cg", "norm"])
def test_non_convergence(method):
    with pytest.raises(wf.ConvergenceError, match="did not converge"):
        wf.solve_normal_contact(GAP, DX, DY, force=1e5, method=method, max_iter=1)


def test_hertz_and_matrix_bad_input():
    with pytest.raises(ValueError, match="force"):
        wf.hertz(-1.0)
    with pytest.raises(ValueError, match="wheel_radius"):
        wf.hertz(1e5, wheel_radius=0.0)
    with pytest.raises(ValueError, match="rail_radius"):
        wf.hertz(1e5, rail_radius=float("nan"))
    with pytest.raises(ValueError, match="nx"):
        wf.influence_matrix(0, 3, 1e-3, 1e-3)
    with pytest.raises(ValueError, match="nx"):
        wf.influence_matrix(-2, 3, 1e-3, 1e-3)
    with pytest.raises(ValueError, match="dx"):
        wf.influence_matrix(3, 3, -1e-3, 1e-3)
    with pytest.raises(ValueError, match="nx\\*ny"):
        wf.influence_matrix(200, 200, 1e-3, 1e-3)
    with pytest.raises(ValueError, match="E2"):
        wf.combined_modulus(1e9, 0.3, 0.0, 0.3)


def test_batch_bad_input_and_errors():
    gaps = np.stack([GAP, GAP])
    with pytest.raises(ValueError, match="forces"):
        wf.solve_normal_contact_batch(gaps, DX, DY, forces=[1e5, 1e5, 1e5])
    with pytest.raises(ValueError, match="dxs"):
        wf.solve_normal_contact_batch(gaps, dxs=[DX], dys=[DY, DY], forces=1e5)
    with pytest.raises(ValueError, match="dx"):
        wf.solve_normal_contact_batch(gaps, forces=1e5)
    with pytest.raises(ValueError, match="exactly one"):
        wf.solve_normal_contact_batch(gaps, DX, DY)
    with pytest.raises(ValueError, match="gaps"):
        wf.solve_normal_contact_batch(np.zeros((2, 3)), DX, DY, forces=1e5)
    with pytest.raises(ValueError, match=r"gaps\[1\]"):
        wf.solve_normal_contact_batch([GAP, np.zeros((0, 3))], DX, DY, forces=1e5)
    with pytest.raises(ValueError, match="problem 1"):
        wf.solve_normal_contact_batch(gaps, DX, DY, forces=[1e5, -1.0])
    small, dx, dy, _ = hertz_case(20, margin=0.8)
    with pytest.raises(wf.PcaTooSmallError, match="problem 0"):
        wf.solve_normal_contact_batch([small], dx, dy, forces=[1e5])
    out = wf.solve_normal_contact_batch(
        [small, GAP], dxs=[dx, DX], dys=[dy, DY], forces=[1e5, 1e5], on_error="return"
    )
    assert isinstance(out[0], wf.PcaTooSmallError) and isinstance(out[1], wf.ContactSolution)


def test_every_returned_number_is_finite_or_an_error():
    # influence coefficients of a 1e-3 x 5e-324 element were NaN and inf
    with pytest.raises(ValueError, match=r"dx/dy.*aspect ratio"):
        wf.influence_matrix(3, 3, 1e-3, 5e-324)
    a = wf.influence_matrix(3, 3, 1e-3, 1e-3 / 9e5)
    assert np.all(np.isfinite(a))
    # the receptance at 1e160 Hz was NaN: the model has no modes there
    track = wf.Track.case_a()
    with pytest.raises(ValueError, match=r"frequencies.*rail_max_frequency"):
        track.receptance([1e160], "midspan")
    with pytest.raises(ValueError, match=r"frequencies"):
        track.receptance([track.rail_max_frequency * 1.01], "midspan")
    assert np.all(np.isfinite(track.receptance([track.rail_max_frequency], "midspan")))
    # a prescribed approach on an overflow-scale gap: an error, never a NaN force
    for method in ("norm", "cg", "auto"):
        h = np.full((5, 5), 1e300)
        h[2, 2] = 0.0
        try:
            s = wf.solve_normal_contact(h, 1e-4, 1e-4, approach=1e-5, method=method)
        except (ValueError, wf.WheelflatError):
            continue
        assert np.isfinite(s.force) and np.all(np.isfinite(s.pressure)), method
