"""Figures of the paper's Section 6 (matplotlib; each function returns a Figure).

Built on ``matplotlib.figure.Figure`` without pyplot, so they work under any backend and never
open a window; save with ``fig.savefig(path)``.

- :func:`fig8_figure`: Fig. 8, contact force histories at 50 km/h for the fresh, rounded and
  intermediate flats (non-Hertzian, table contact), one panel per track case;
- :func:`fig9_figure`: Fig. 9, peak contact force vs speed, Hertz vs non-Hertz (and the in-loop
  Kalker contact when given), fresh and rounded flats, Cases A and B;
- :func:`fig10_figure`: Fig. 10, the relative error of eq. 11 vs speed;
- :func:`fig11_figure`: Fig. 11, force histories of both contact models at 40 km/h (fresh) and
  70 km/h (rounded), both cases;
- :func:`history_figure` and :func:`peak_figure`: the same plots for any runs (used by the
  command line).

Time is plotted in ms from the moment the flat's centre is at the contact point (``s = 0``,
``SimulationResult.time_from_flat``), and every time axis says so; forces in kN, speeds in km/h.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

__all__ = [
    "centre_time",
    "fig8_figure",
    "fig9_figure",
    "fig10_figure",
    "fig11_figure",
    "history_figure",
    "peak_figure",
    "write_histories_csv",
]

_STYLE = {
    "hertz": {"color": "C3", "ls": "--", "label": "Hertz"},
    "table": {"color": "C0", "ls": "-", "label": "non-Hertz (table, eq. 10)"},
    "kalker": {
        "color": "C2",
        "ls": ":",
        "marker": "o",
        "ms": 3,
        "label": "non-Hertz (in-loop Kalker)",
    },
}
_FLAT_COLOR = {"fresh": "C0", "rounded": "C1", "intermediate": "C2"}

#: The label of the figures' time axes: the time from the flat centre at the contact point.
TIME_AXIS_LABEL = "time from the flat centre at the contact point, s = 0 (ms)"


def centre_time(result: Any) -> float:
    """Time (s, from the start of the run) at which the flat centre is at the contact point
    (``s = 0``): the result's ``flat_time``; for other result-like objects (``time`` and
    ``flat_position`` arrays) ``s`` interpolated to 0."""
    t0 = getattr(result, "flat_time", None)
    if t0 is not None:
        return float(t0)
    return _interpolated_centre_time(result)


def _interpolated_centre_time(result: Any) -> float:
    """The time at which ``flat_position`` interpolates to 0 (s from the start of the run)."""
    s = np.asarray(result.flat_position, dtype=float)
    t = np.asarray(result.time, dtype=float)
    if s.size == 0 or not (s.min() <= 0.0 <= s.max()):
        return float(t[0]) if t.size else 0.0
    # s decreases with time (positive while the flat is ahead)
    order = np.argsort(-s)
    return float(np.interp(0.0, -s[order], t[order]))


def _t_ms(result: Any) -> np.ndarray:
    return (np.asarray(result.time) - centre_time(result)) * 1e3


def _flat_force(result: Any) -> np.ndarray:
    return np.asarray(result.force) / 1e3


def history_figure(results: Mapping[str, Any], title: str = "Contact force") -> Figure:
    """Force of the flat wheel vs time for each ``{label: SimulationResult}``."""
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    for label, r in results.items():
        ax.plot(_t_ms(r), _flat_force(r), lw=1.0, label=label)
    ax.set_xlabel(TIME_AXIS_LABEL)
    ax.set_ylabel("contact force (kN)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def fig8_figure(results: Mapping[tuple[str, str], Any], speed_kmh: float = 50.0) -> Figure:
    """Fig. 8: ``{(case, flat kind): result}`` (table contact), one panel per case; ``speed_kmh``
    (km/h) for the title."""
    cases = sorted({c for c, _ in results})
    fig = Figure(figsize=(6.4, 2.8 * len(cases) + 0.6), layout="constrained")
    axes = fig.subplots(len(cases), 1, sharex=True, squeeze=False)[:, 0]
    for ax, case in zip(axes, cases, strict=True):
        for (c, kind), r in results.items():
            if c != case:
                continue
            ax.plot(_t_ms(r), _flat_force(r), lw=1.0, color=_FLAT_COLOR.get(kind), label=kind)
        ax.set_ylabel("contact force (kN)")
        ax.set_title(f"Case {case}", fontsize="medium")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    axes[-1].set_xlabel(TIME_AXIS_LABEL)
    fig.suptitle(f"Fig. 8: contact force at {speed_kmh:g} km/h, non-Hertzian contact")
    return fig


def fig9_figure(
    speeds_kmh: Sequence[float],
    peaks: Mapping[tuple[str, str, str], np.ndarray],
    kalker_speeds_kmh: Sequence[float] | None = None,
) -> Figure:
    """Fig. 9: peak force (kN) vs speed; ``peaks[(case, flat, contact)]`` in N, one value per
    speed of ``speeds_kmh`` (km/h; ``kalker_speeds_kmh`` for the ``"kalker"`` entries)."""
    speeds = np.asarray(speeds_kmh, dtype=float)
    cases = sorted({k[0] for k in peaks})
    kinds = [k for k in ("fresh", "rounded") if any(p[1] == k for p in peaks)]
    fig = Figure(figsize=(7.6, 2.9 * len(cases) + 0.6), layout="constrained")
    axes = fig.subplots(len(cases), len(kinds), sharex=True, squeeze=False)
    for i, case in enumerate(cases):
        for j, kind in enumerate(kinds):
            ax = axes[i, j]
            for contact in ("hertz", "table", "kalker"):
                v = peaks.get((case, kind, contact))
                if v is None:
                    continue
                sp = speeds if contact != "kalker" else np.asarray(kalker_speeds_kmh)
                ax.plot(sp, np.asarray(v) / 1e3, lw=1.2, **_STYLE[contact])
            ax.set_title(f"{kind} flat, Case {case}", fontsize="medium")
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel("peak contact force (kN)")
            if i == len(cases) - 1:
                ax.set_xlabel("speed (km/h)")
    axes[0, 0].legend(fontsize="x-small")
    fig.suptitle("Fig. 9: peak contact force vs speed")
    return fig


def fig10_figure(
    speeds_kmh: Sequence[float],
    peaks: Mapping[tuple[str, str, str], np.ndarray],
    kalker_speeds_kmh: Sequence[float] | None = None,
) -> Figure:
    """Fig. 10: relative error of the Hertz peak, eq. 11 (%), vs speed, one panel per case; with
    the in-loop Kalker runs, also the error against them (dotted). Arguments as for
    :func:`fig9_figure` (speeds in km/h, peaks in N)."""
    speeds = np.asarray(speeds_kmh, dtype=float)
    cases = sorted({k[0] for k in peaks})
    fig = Figure(figsize=(6.4, 2.8 * len(cases) + 0.6), layout="constrained")
    axes = fig.subplots(len(cases), 1, sharex=True, squeeze=False)[:, 0]
    for ax, case in zip(axes, cases, strict=True):
        for kind in ("fresh", "rounded"):
            h = peaks.get((case, kind, "hertz"))
            nh = peaks.get((case, kind, "table"))
            if h is None or nh is None:
                continue
            eps = (np.asarray(h) - np.asarray(nh)) / np.asarray(nh) * 100.0
            ax.plot(speeds, eps, color=_FLAT_COLOR[kind], lw=1.2, label=f"{kind} (vs table)")
            k = peaks.get((case, kind, "kalker"))
            if k is not None and kalker_speeds_kmh is not None:
                ks = np.asarray(kalker_speeds_kmh, dtype=float)
                hk = np.interp(ks, speeds, np.asarray(h))
                ax.plot(
                    ks,
                    (hk - np.asarray(k)) / np.asarray(k) * 100.0,
                    color=_FLAT_COLOR[kind],
                    ls=":",
                    marker="o",
                    ms=3,
                    label=f"{kind} (vs in-loop Kalker)",
                )
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylabel("relative error (%)")
        ax.set_title(f"Case {case}", fontsize="medium")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    axes[-1].set_xlabel("speed (km/h)")
    fig.suptitle("Fig. 10: error of the Hertz peak force, eq. 11")
    return fig


def fig11_figure(
    results: Mapping[tuple[str, str, str], Any], speeds_kmh: Mapping[str, float]
) -> Figure:
    """Fig. 11: ``{(case, flat, contact): result}``, Hertz vs table, panels case x flat;
    ``speeds_kmh[flat]`` the speed (km/h) of each flat's runs, for the titles."""
    cases = sorted({k[0] for k in results})
    kinds = [k for k in ("fresh", "rounded") if any(r[1] == k for r in results)]
    fig = Figure(figsize=(7.6, 2.9 * len(cases) + 0.6), layout="constrained")
    axes = fig.subplots(len(cases), len(kinds), squeeze=False)
    for i, case in enumerate(cases):
        for j, kind in enumerate(kinds):
            ax = axes[i, j]
            for contact in ("hertz", "table", "kalker"):
                r = results.get((case, kind, contact))
                if r is None:
                    continue
                st = {k: v for k, v in _STYLE[contact].items() if k not in ("marker", "ms")}
                ax.plot(_t_ms(r), _flat_force(r), lw=1.0, **st)
            ax.set_title(f"{kind}, {speeds_kmh[kind]:g} km/h, Case {case}", fontsize="medium")
            ax.grid(True, alpha=0.3)
            if j == 0:
                ax.set_ylabel("contact force (kN)")
            if i == len(cases) - 1:
                ax.set_xlabel(TIME_AXIS_LABEL)
    axes[0, 0].legend(fontsize="x-small")
    fig.suptitle("Fig. 11: contact force, Hertz vs non-Hertz")
    return fig


def peak_figure(rows: Any, title: str = "Peak contact force") -> Figure:
    """Peak force vs speed from a sweep's DataFrame or rows (dicts): ``speed_kmh``,
    ``peak_force`` in N, ``contact``."""
    if hasattr(rows, "to_dict") and hasattr(rows, "columns"):
        rows = rows.to_dict("records")
    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    groups: dict[str, list[tuple[float, float]]] = {}
    for r in rows:
        groups.setdefault(str(r.get("contact", "")), []).append(
            (float(r["speed_kmh"]), float(r["peak_force"]))
        )
    for contact, pts in groups.items():
        pts.sort()
        sp, pk = zip(*pts, strict=True)
        ax.plot(sp, np.asarray(pk) / 1e3, lw=1.2, **_STYLE.get(contact, {"label": contact}))
    ax.set_xlabel("speed (km/h)")
    ax.set_ylabel("peak contact force (kN)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def write_histories_csv(
    path: str | Path, items: Sequence[tuple[tuple[str, str, str, float], Any]]
) -> None:
    """Long-format CSV of force histories: one row per (run, time sample), for ``items`` of
    ``((case, flat, contact, speed_kmh), result)``; the unit is in each column's name (time in
    s from the start of the run and ms from the flat centre at the contact point, flat position
    in mm, forces in kN)."""
    import csv

    from ._files import atomic_open

    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(
            [
                "case",
                "flat",
                "contact",
                "speed_kmh",
                "time_s",
                "time_from_centre_ms",
                "flat_position_mm",
                "force_flat_wheel_kN",
                "force_other_wheel_kN",
            ]
        )
        for (case, kind, contact, v), r in items:
            fw = r.settings["flat_wheel"]
            t = np.asarray(r.time)
            # The files of 'wheelflat reproduce' keep their values from one version to the next:
            # this column counts from the time s interpolates to 0, the result's flat_time to
            # within 1e-16 s (which can flip the sign of a printed zero).
            tm = (t - _interpolated_centre_time(r)) * 1e3
            s = np.asarray(r.flat_position) * 1e3
            f0 = np.asarray(r.contact_force[fw]) / 1e3
            f1 = np.asarray(r.contact_force[fw ^ 1]) / 1e3
            for n in range(t.size):
                w.writerow(
                    [
                        case,
                        kind,
                        contact,
                        v,
                        f"{t[n]:.9g}",
                        f"{tm[n]:.6f}",
                        f"{s[n]:.6f}",
                        f"{f0[n]:.6f}",
                        f"{f1[n]:.6f}",
                    ]
                )
