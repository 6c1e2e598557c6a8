"""In-loop Kalker contact at the speeds where the wheel leaves the rail and lands again."""

import pytest
import wheelflat_rs as wf


@pytest.fixture(scope="module")
def flat():
    return wf.FreshFlat(length=0.05)


@pytest.mark.slow
@pytest.mark.parametrize(("case", "kmh"), [("a", 80), ("a", 110), ("a", 170), ("b", 140)])
def test_kalker_runs_through_loss_of_contact(flat, case, kmh):
    # These runs lose contact and land on the flat's edge; the in-loop solves there start from
    # warm pressures far from the new solution, or from approaches below every element's gap.
    track = wf.Track.case_a() if case == "a" else wf.Track.case_b()
    vehicle = wf.Vehicle.default()
    kalker = wf.simulate(track, vehicle, flat, speed_kmh=kmh, contact="kalker")
    hertz = wf.simulate(track, vehicle, flat, speed_kmh=kmh, contact="hertz")
    assert kalker.lost_contact, "the fresh flat should lose contact at this speed"
    # The flat's edge is softer than Hertz: the impact is lower, but of the same order.
    assert 0.7 * hertz.peak_force < kalker.peak_force < hertz.peak_force


@pytest.mark.parametrize("approach", [1e-12, 1e-10, 1e-9])
def test_flat_contact_at_vanishing_approach(flat, approach):
    # At approaches this small the PCA fitted to {h < approach} may have no element centre below
    # the approach: the discrete bodies do not touch and the force is zero, not an error. Either
    # way the force stays within the Hertz order of magnitude of that approach.
    c = wf.flat_contact(flat, 0.02, approach=approach)
    k_h = wf.hertz(100e3).stiffness_constant
    assert 0.0 <= c.force <= 10 * k_h * approach**1.5


def test_kalker_in_the_loop_on_a_non_convex_cosine_flat():
    # These speeds stopped with "PCA fit did not converge" (the refits of a non-convex contact
    # did not settle); the in-loop contact must agree with a table of the same flat.
    import numpy as np

    flat = wf.geometry.CosineFlat(5e-4, 0.05)
    track = wf.Track.case_a()
    table = wf.contact_table(
        flat, np.linspace(-0.03, 0.03, 41), np.geomspace(1e3, 5e5, 13), grid=(24, 24)
    )
    for kmh in (29.5, 44.1, 63.6):
        k = wf.simulate(track, None, flat, speed_kmh=kmh, contact="kalker")
        t = wf.simulate(track, None, flat, speed_kmh=kmh, contact="table", table=table)
        assert k.peak_force == pytest.approx(t.peak_force, rel=0.05), kmh
