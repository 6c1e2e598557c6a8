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


def _map_mesh(fig):
    """The colour map of a table_map_figure: the one QuadMesh of its main axes."""
    from matplotlib.collections import QuadMesh

    meshes = [c for c in fig.axes[0].collections if isinstance(c, QuadMesh)]
    assert len(meshes) == 1
    return meshes[0]


@pytest.mark.parametrize(
    ("quantity", "attr", "scale", "label"),
    [
        ("approach", "approach", 1e6, "approach (µm)"),
        ("contact_area", "contact_area", 1e6, "contact area (mm²)"),
        ("peak_pressure", "peak_pressure", 1e-6, "peak pressure (MPa)"),
    ],
)
def test_table_map_shows_the_table_with_a_colorbar(tables, quantity, attr, scale, label):
    t = tables["fresh"]
    fig = plotting.table_map_figure(t, quantity)
    mesh = _map_mesh(fig)
    # a colour bar, on an axes of its own, labelled with the quantity and its unit
    assert mesh.colorbar is not None
    assert len(fig.axes) == 2 and mesh.colorbar.ax is fig.axes[1]
    assert mesh.colorbar.ax.get_ylabel() == label
    # the colours are the table's values at the table's positions (mm) and forces (kN)
    nf, npos = t.forces.size, t.positions.size
    data = np.asarray(mesh.get_array()).reshape(nf, npos)
    np.testing.assert_array_equal(data, getattr(t, attr).T * scale)
    xy = mesh.get_coordinates()
    s_mm, f_kn = np.meshgrid(t.positions * 1e3, t.forces / 1e3)
    np.testing.assert_array_equal(xy[..., 0], s_mm)
    np.testing.assert_array_equal(xy[..., 1], f_kn)
    # the colour scale spans the data
    assert mesh.norm.vmin == data.min() and mesh.norm.vmax == data.max()
    ax = fig.axes[0]
    assert ax.get_xlabel() == "flat position s (mm)" and ax.get_ylabel() == "force (kN)"
    assert ax.get_yscale() == "log"
    render(fig)


def test_table_map_contours_and_bad_quantity(tables):
    t = tables["rounded"]
    fig = plotting.table_map_figure(t, contours=[100.0, 120.0])
    levels = [c for c in fig.axes[0].collections if hasattr(c, "levels")]
    assert len(levels) == 1 and list(levels[0].levels) == [100.0, 120.0]
    fig = plotting.table_map_figure(t, contours=None, title="Fig. 7")
    assert not [c for c in fig.axes[0].collections if hasattr(c, "levels")]
    assert fig.axes[0].get_title() == "Fig. 7"
    with pytest.raises(ValueError, match="quantity"):
        plotting.table_map_figure(t, "pressure")


def test_labels_write_micrometres_with_the_micro_sign(tables):
    fig = plotting.approach_position_figure(tables, force=100e3)
    assert fig.axes[0].get_ylabel() == "approach at 100 kN (µm)"
    fig = plotting.table_figure(tables["fresh"], surface=False)
    assert fig.axes[0].get_ylabel() == "approach (µm)"
    fig = plotting.table_figure(tables["fresh"])
    assert fig.axes[0].get_zlabel() == "approach (µm)"
