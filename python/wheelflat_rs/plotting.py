"""Figures of the paper's sections 3 and 5 (matplotlib; each function returns a Figure).

Built on ``matplotlib.figure.Figure`` without pyplot, so they work under any backend (Agg
included) and never open a window; save with ``fig.savefig(path)``.

- :func:`irregularity_figure`: Fig. 2, irregularity functions of the fresh and rounded flats;
- :func:`approach_position_figure`: Fig. 5, approach at a force vs flat position, with Hertz;
- :func:`table_figure`: Figs. 6 and 7, approach vs force and position;
- :func:`table_map_figure`: Figs. 6 and 7 as a colour map over position and force, with a colour
  bar (the approach, or the contact area or peak pressure of the same solves);
- :func:`fit_figure`: the fitted exponent ``a(s)`` and constant ``K(s)`` of eq. 10.

Lengths are plotted in mm, approaches in µm, forces in kN.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from .geometry import FreshFlat, RoundedFlat
from .tables import ContactTable

__all__ = [
    "irregularity_figure",
    "approach_position_figure",
    "table_figure",
    "table_map_figure",
    "fit_figure",
    "approach_at_force",
]


def irregularity_figure(flats: Mapping[str, object] | None = None, s=None) -> Figure:
    """Fig. 2: ``r(s)`` of the fresh flat ``Lo = 50 mm`` and its rounded form (``L = 4 sqrt(R
    d)``) on a 1000 mm wheel, or of the given ``{label: flat}``."""
    if flats is None:
        fresh = FreshFlat(length=0.05, wheel_radius=0.5)
        flats = {
            "fresh, Lo = 50 mm": fresh,
            f"rounded, L = {RoundedFlat.from_fresh(fresh).length * 1e3:.1f} mm": (
                RoundedFlat.from_fresh(fresh)
            ),
        }
    if s is None:
        half = max(f.length for f in flats.values()) * 0.75
        s = np.linspace(-half, half, 1201)
    s = np.asarray(s, dtype=float)
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for label, flat in flats.items():
        ax.plot(s * 1e3, np.asarray(flat.irregularity(s)) * 1e3, label=label)
    ax.set_xlabel("flat position s (mm)")
    ax.set_ylabel("irregularity r (mm)")
    ax.set_title("Irregularity functions (Fig. 2)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def approach_at_force(table: ContactTable, force: float) -> np.ndarray:
    """Approach (m) at ``force`` for every position of ``table``: the tabulated column when the
    force is in the table, else log-log interpolation along the force axis."""
    f = table.forces
    if not (f[0] <= force <= f[-1]):
        raise ValueError(
            f"invalid force: got {force!r}, expected a force in the table's range "
            f"[{f[0]!r}, {f[-1]!r}]"
        )
    k = np.nonzero(np.isclose(f, force, rtol=1e-12, atol=0.0))[0]
    if k.size:
        return table.approach[:, k[0]].copy()
    lf = np.log(f)
    x = np.log(force)
    return np.array([np.exp(np.interp(x, lf, np.log(row))) for row in table.approach])


def approach_position_figure(
    tables: Mapping[str, ContactTable], force: float = 100e3, hertz: bool = True
) -> Figure:
    """Fig. 5: approach at ``force`` (N) vs flat position for each ``{label: table}``, with the
    Hertz approach of the round wheel as a horizontal line."""
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    first = None
    for label, t in tables.items():
        first = first or t
        ax.plot(t.positions * 1e3, approach_at_force(t, force) * 1e6, label=label)
    if hertz and first is not None:
        from .contact import hertz as hertz_solution

        fp = first.flat_params
        m = first.metadata["material"]
        h = hertz_solution(
            force,
            fp["wheel_radius"],
            fp["rail_radius"],
            m["E"],
            m["nu"],
            E_rail=m["E_rail"],
            nu_rail=m["nu_rail"],
        )
        ax.axhline(h.approach * 1e6, color="k", ls="--", lw=1, label="Hertz")
    ax.set_xlabel("flat position s (mm)")
    ax.set_ylabel(f"approach at {force / 1e3:g} kN (µm)")
    ax.set_title("Approach vs flat position (Fig. 5)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def table_figure(table: ContactTable, title: str | None = None, surface: bool = True) -> Figure:
    """Figs. 6 and 7: approach vs force and flat position, as a surface (``surface=True``) or
    as one curve per force."""
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    s_mm = table.positions * 1e3
    f_kn = table.forces / 1e3
    if surface:
        ax = fig.add_subplot(projection="3d")
        S, F = np.meshgrid(s_mm, f_kn, indexing="ij")
        ax.plot_surface(S, F, table.approach * 1e6, cmap="viridis", linewidth=0)
        ax.set_xlabel("flat position s (mm)")
        ax.set_ylabel("force (kN)")
        ax.set_zlabel("approach (µm)")
    else:
        ax = fig.add_subplot()
        for j, f in enumerate(f_kn):
            ax.plot(s_mm, table.approach[:, j] * 1e6, lw=1, label=f"{f:g} kN")
        ax.set_xlabel("flat position s (mm)")
        ax.set_ylabel("approach (µm)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", ncol=2)
    kind = table.flat_params["kind"]
    ax.set_title(title or f"Approach of the {kind} flat vs force and position")
    return fig


#: What :func:`table_map_figure` can show: table attribute, factor to the plotted unit, label.
MAP_QUANTITIES = {
    "approach": ("approach", 1e6, "approach (µm)"),
    "contact_area": ("contact_area", 1e6, "contact area (mm²)"),
    "peak_pressure": ("peak_pressure", 1e-6, "peak pressure (MPa)"),
}


def table_map_figure(
    table: ContactTable,
    quantity: str = "approach",
    title: str | None = None,
    contours: int | Sequence[float] | None = 10,
    cmap: str = "viridis",
) -> Figure:
    """Figs. 6 and 7 as a map: ``quantity`` (``"approach"``, ``"contact_area"`` or
    ``"peak_pressure"``, see :data:`MAP_QUANTITIES`) of every solve of ``table`` in colour over
    the flat position (mm, x axis) and the force (kN, y axis, logarithmic like the table's
    forces), with a colour bar.

    The colours are the table's values themselves, placed at the table's positions and forces
    and shaded in between (``pcolormesh`` with Gouraud shading: no resampling, no smoothing).
    ``contours``: the number of labelled contour lines drawn over the map, or their levels, or
    None for none.
    """
    if quantity not in MAP_QUANTITIES:
        raise ValueError(
            f"invalid quantity: got {quantity!r}, expected one of {', '.join(MAP_QUANTITIES)}"
        )
    attr, scale, label = MAP_QUANTITIES[quantity]
    s_mm = table.positions * 1e3
    f_kn = table.forces / 1e3
    z = np.asarray(getattr(table, attr), dtype=float).T * scale  # (forces, positions)
    fig = Figure(figsize=(6.8, 4.4), layout="constrained")
    ax = fig.add_subplot()
    mesh = ax.pcolormesh(s_mm, f_kn, z, shading="gouraud", cmap=cmap)
    if contours is not None and f_kn.size > 1 and s_mm.size > 1:
        cs = ax.contour(s_mm, f_kn, z, levels=contours, colors="k", linewidths=0.6)
        ax.clabel(cs, fontsize="x-small", fmt="%g")
    fig.colorbar(mesh, ax=ax, label=label)
    if f_kn.size > 1 and f_kn[0] > 0:
        ax.set_yscale("log")
    ax.set_xlabel("flat position s (mm)")
    ax.set_ylabel("force (kN)")
    kind = table.flat_params["kind"]
    ax.set_title(title or f"{label.split(' (')[0].capitalize()} of the {kind} flat")
    return fig


def fit_figure(tables: Mapping[str, ContactTable] | Sequence[ContactTable]) -> Figure:
    """Fitted exponent ``a(s)`` (1) and constant ``K(s)`` (N/m^a) of ``F = K delta^a`` (eq.
    10) of each table."""
    if not isinstance(tables, Mapping):
        tables = {t.flat_params["kind"]: t for t in tables}
    fig = Figure(figsize=(6.4, 5.6), layout="constrained")
    ax_a, ax_k = fig.subplots(2, 1, sharex=True)
    for label, t in tables.items():
        ft = t.fit()
        ax_a.plot(t.positions * 1e3, ft.a, label=label)
        ax_k.semilogy(t.positions * 1e3, ft.K, label=label)
    ax_a.axhline(1.5, color="k", ls="--", lw=1, label="Hertz, a = 1.5")
    ax_a.set_ylabel("exponent a")
    ax_k.set_ylabel("K (N/m^a)")
    ax_k.set_xlabel("flat position s (mm)")
    ax_a.set_title("Fit F = K delta^a per position (eq. 10)")
    for ax in (ax_a, ax_k):
        ax.grid(True, alpha=0.3)
    ax_a.legend()
    return fig
