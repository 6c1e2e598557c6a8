"""The figure functions return matplotlib Figures that render under Agg."""

import io

import matplotlib
import numpy as np
import pytest
import wheelflat_rs as wf
from wheelflat_rs import plotting

matplotlib.use("Agg")


def render(fig):
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    assert buf.getvalue()[:4] == b"\x89PNG"


def test_fig2_irregularity():
    fig = plotting.irregularity_figure()
    ax = fig.axes[0]
    assert len(ax.lines) == 2
    # Fresh flat peak r(0) = d = 0.625 mm.
    assert max(ax.lines[0].get_ydata()) == pytest.approx(0.6254, abs=1e-3)
    render(fig)


@pytest.fixture(scope="module")
def tables():
    fresh = wf.FreshFlat(length=0.05)
    pos = np.linspace(-0.04, 0.04, 5)
    forces = [50e3, 100e3, 150e3]
    return {
        "fresh": wf.contact_table(fresh, pos, forces),
        "rounded": wf.contact_table(wf.RoundedFlat.from_fresh(fresh), pos, forces),
    }


def test_fig5_6_7_and_fit(tables):
    fig = plotting.approach_position_figure(tables, force=100e3)
    assert len(fig.axes[0].lines) == 3  # two tables and Hertz
    render(fig)
    render(plotting.table_figure(tables["fresh"]))
    render(plotting.table_figure(tables["rounded"], surface=False))
    fig = plotting.fit_figure(tables)
    assert len(fig.axes) == 2
    render(fig)
    d = plotting.approach_at_force(tables["fresh"], 75e3)
    assert np.all(d > tables["fresh"].approach[:, 0]) and np.all(d < tables["fresh"].approach[:, 1])
    with pytest.raises(ValueError, match="force"):
        plotting.approach_at_force(tables["fresh"], 1e6)
