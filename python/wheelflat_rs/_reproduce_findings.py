"""The paper's findings as numbers: relative errors, agreement of histories, the checks.

Private to :mod:`wheelflat_rs.reproduce` (which re-exports these functions): plain functions of
the tables, the runs and the summary of a reproduction, with no output of their own.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: The track cases of the study (:meth:`wheelflat_rs.Track.case_a` and ``case_b``).

CASES = ("A", "B")


def position_at(result: Any, t: float) -> float:
    """Flat position ``s`` (m) at time ``t`` of a run."""
    return float(np.interp(t, np.asarray(result.time), np.asarray(result.flat_position)))


def relative_error(f_hertz: np.ndarray, f_ref: np.ndarray) -> np.ndarray:
    """Eq. 11: ``(F_H - F_NH) / F_NH * 100`` (percent)."""
    f_hertz = np.asarray(f_hertz, dtype=float)
    f_ref = np.asarray(f_ref, dtype=float)
    return (f_hertz - f_ref) / f_ref * 100.0


def history_agreement(
    t: np.ndarray,
    s: np.ndarray,
    f_h: np.ndarray,
    f_nh: np.ndarray,
    support: float,
    static: float,
    settle: float = 0.01,
    margin: float = 0.01,
) -> dict[str, float]:
    """How closely two force histories of the same run agree away from the impact.

    The impact window is from when the flat's support, grown by ``margin`` (m) for the size of
    the contact patch (``|s| <= support/2 + margin``), reaches the contact until ``settle`` s
    after it has left; outside it the largest difference is compared
    with the largest difference inside it, both relative to the static load."""
    t = np.asarray(t)
    s = np.asarray(s)
    # the flat changes the contact from about one contact half-length before its support
    on = np.abs(s) <= 0.5 * support + margin
    if not np.any(on):
        return {"impact_diff": 0.0, "outside_diff": 0.0, "outside_rms_diff": 0.0}
    t_in, t_out = float(t[on][0]), float(t[on][-1])
    impact = (t >= t_in) & (t <= t_out + settle)
    d = np.abs(np.asarray(f_h) - np.asarray(f_nh)) / static
    outside = ~impact
    return {
        "impact_diff": float(np.max(d[impact])),
        "outside_diff": float(np.max(d[outside])) if np.any(outside) else 0.0,
        "outside_rms_diff": float(np.sqrt(np.mean(d[outside] ** 2))) if np.any(outside) else 0.0,
    }


def table_findings(tables: dict[str, Any], hertz_approach_100kn: float) -> dict[str, Any]:
    """Fitted exponents and softness of the tables: the paper's Section 5 statements."""
    from .contact import hertz as hertz_solution
    from .plotting import approach_at_force

    out: dict[str, Any] = {}
    for kind, t in tables.items():
        ft = t.fit()
        support = float(t.flat_params.get("length") or 0.0)
        # far from the flat: its support stays out of the largest Hertz contact of the table
        # (semi-axis along x at the largest force, with a 20 % margin)
        fp = t.flat_params
        a_max = hertz_solution(float(t.forces[-1]), fp["wheel_radius"], fp["rail_radius"]).a
        far = np.abs(t.positions) >= 0.5 * support + 1.2 * a_max
        i0 = int(np.argmin(np.abs(t.positions)))
        d100 = approach_at_force(t, 100e3)
        ratio = d100 / hertz_approach_100kn
        imax = int(np.argmax(ratio))
        out[kind] = {
            "a_far_min": float(np.min(ft.a[far])) if np.any(far) else float("nan"),
            "a_far_max": float(np.max(ft.a[far])) if np.any(far) else float("nan"),
            "a_centre": float(ft.a[i0]),
            "a_min": float(np.min(ft.a)),
            "position_a_min": float(t.positions[int(np.argmin(ft.a))]),
            "fit_rms_max": float(np.max(ft.rms)),
            "approach_ratio_max": float(ratio[imax]),
            "position_approach_ratio_max": float(t.positions[imax]),
            "approach_ratio_centre": float(ratio[i0]),
            "approach_ratio_far": float(np.median(ratio[far])) if np.any(far) else float("nan"),
        }
    return out


def sweep_findings(
    peaks: dict[tuple[str, str, str], np.ndarray],
    speeds: np.ndarray,
    s_peak: dict[tuple[str, str, str], np.ndarray] | None = None,
    tables: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Largest errors per flat and case and where Hertz under- or overestimates (eq. 11)."""
    out: dict[str, Any] = {}
    n_over = n_all = 0
    for case in CASES:
        for kind in ("fresh", "rounded"):
            h = peaks.get((case, kind, "hertz"))
            nh = peaks.get((case, kind, "table"))
            if h is None or nh is None:
                continue
            eps = relative_error(h, nh)
            i = int(np.argmax(np.abs(eps)))
            under = speeds[eps < 0]
            n_over += int(np.sum(eps > 0))
            n_all += eps.size
            out[f"{kind}/{case}"] = {
                "max_abs_error_pct": float(eps[i]),
                "speed_max_abs_error_kmh": float(speeds[i]),
                "max_error_pct": float(np.max(eps)),
                "speed_max_error_kmh": float(speeds[int(np.argmax(eps))]),
                "min_error_pct": float(np.min(eps)),
                "speed_min_error_kmh": float(speeds[int(np.argmin(eps))]),
                "fraction_hertz_higher": float(np.mean(eps > 0)),
                "speeds_hertz_lower_kmh": [float(v) for v in under],
                "peak_table_max_kn": float(np.max(nh) / 1e3),
                "peak_hertz_max_kn": float(np.max(h) / 1e3),
            }
            if s_peak is not None and (case, kind, "table") in s_peak:
                sp = s_peak[(case, kind, "table")]
                entry = out[f"{kind}/{case}"]
                entry["flat_position_at_peak_mm"] = [float(x * 1e3) for x in sp]
                if under.size:
                    sel = sp[eps < 0]
                    entry["hertz_lower_position_mm"] = [
                        float(np.min(sel) * 1e3),
                        float(np.max(sel) * 1e3),
                    ]
                    if tables is not None and kind in tables:
                        from .plotting import approach_at_force

                        t = tables[kind]
                        d = approach_at_force(t, 100e3)
                        far = d[np.argmax(np.abs(t.positions))]
                        ratio = np.interp(sel, t.positions, d) / far
                        entry["hertz_lower_approach_ratio"] = [
                            float(np.min(ratio)),
                            float(np.max(ratio)),
                        ]
    out["overall_fraction_hertz_higher"] = n_over / n_all if n_all else float("nan")
    return out


def checks(summary: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """The paper's qualitative findings, each as (holds, what was measured)."""
    tf = summary["table_findings"]
    sf = summary["sweep_findings"]
    ha = summary["history_agreement"]
    out: dict[str, dict[str, Any]] = {}
    far = [(k, v["a_far_min"], v["a_far_max"]) for k, v in tf.items()]
    out["a_far_is_1.5"] = {
        "holds": all(abs(lo - 1.5) <= 0.01 and abs(hi - 1.5) <= 0.01 for _, lo, hi in far),
        "measured": "; ".join(f"{k}: a in [{lo:.4f}, {hi:.4f}]" for k, lo, hi in far),
        "paper": "a = 1.5 where the flat is out of contact (Hertz)",
    }
    ac = tf["fresh"]["a_centre"]
    out["a_centre_fresh_near_1"] = {
        "holds": bool(ac < 1.2),
        "measured": f"fresh flat centred: a = {ac:.3f}",
        "paper": "a tends to 1 with the flat on the rail, especially for fresh flats",
    }
    soft = {k: v["approach_ratio_max"] for k, v in tf.items()}
    out["edge_softer_than_hertz"] = {
        "holds": all(r > 1.0 for r in soft.values()),
        "measured": "; ".join(
            f"{k}: approach at 100 kN up to {100 * (r - 1):+.1f} % vs Hertz at s = "
            f"{1e3 * tf[k]['position_approach_ratio_max']:+.1f} mm"
            for k, r in soft.items()
        ),
        "paper": "reduced stiffness of the real contact at the flat vertex",
    }
    frac = sf["overall_fraction_hertz_higher"]
    out["hertz_overestimates_most_speeds"] = {
        "holds": bool(frac > 0.5),
        "measured": f"Hertz peak higher at {100 * frac:.0f} % of (speed, flat, case) points; "
        + "; ".join(
            f"{key}: {100 * v['fraction_hertz_higher']:.0f} %"
            for key, v in sf.items()
            if isinstance(v, dict)
        ),
        "paper": "the peak force is overestimated in most of the calculations by Hertz",
    }
    worst = max(v["outside_diff"] for v in ha.values())
    worst_in = min(v["impact_diff"] for v in ha.values())
    out["agree_away_from_impact"] = {
        "holds": bool(worst < 0.05 and worst < worst_in),
        "measured": "; ".join(
            f"{k}: away {100 * v['outside_diff']:.2f} %, at the impact "
            f"{100 * v['impact_diff']:.1f} % of the static load"
            for k, v in ha.items()
        ),
        "paper": "outside the impact the response hardly depends on the contact model",
    }
    return out


@dataclass
class _Sweep:
    """Peak force, loss of contact and flat position at the peak per (case, flat, contact)
    curve, over ``speeds`` (``kalker_speeds`` for the Kalker curves)."""

    speeds: np.ndarray
    kalker_speeds: np.ndarray
    peaks: dict[tuple[str, str, str], Any] = field(default_factory=dict)
    lost: dict[tuple[str, str, str], Any] = field(default_factory=dict)
    s_peak: dict[tuple[str, str, str], Any] = field(default_factory=dict)

    def collect(self, jobs, results) -> None:
        _collect(jobs, results, self.peaks, self.lost, self.s_peak)


def _collect(jobs, results, peaks: dict, lost: dict, s_peak: dict) -> None:
    """Adds each curve of ``(case, flat, contact, speed)`` jobs to the peak force, lost-contact
    and peak-position arrays (NaN for a run that failed)."""
    new: dict[tuple[str, str, str], list[tuple[float, float, float]]] = {}
    for (c, k, m, _v), r in zip(jobs, results, strict=True):
        if isinstance(r, Exception):
            row = (float("nan"),) * 3
        else:
            row = (r.peak_force, r.lost_contact_duration, position_at(r, r.peak_time))
        new.setdefault((c, k, m), []).append(row)
    for key, rows in new.items():
        a = np.asarray(rows, dtype=float).reshape(-1, 3)
        peaks[key], lost[key], s_peak[key] = a[:, 0], a[:, 1], a[:, 2]


def _kalker_findings(sweep: _Sweep) -> dict[str, Any]:
    """Largest differences of the table and Hertz peaks from the in-loop Kalker ones."""
    speeds, kalker_speeds, peaks = sweep.speeds, sweep.kalker_speeds, sweep.peaks
    kd = {}
    for c in CASES:
        for k in ("fresh", "rounded"):
            kal = peaks.get((c, k, "kalker"))
            if kal is None:
                continue
            idx = [int(np.argmin(np.abs(speeds - v))) for v in kalker_speeds]
            e = relative_error(peaks[(c, k, "table")][idx], kal)
            eh = relative_error(peaks[(c, k, "hertz")][idx], kal)
            ok = np.isfinite(e)
            if not np.any(ok):
                continue
            i = int(np.nanargmax(np.abs(e)))
            j = int(np.nanargmax(np.abs(eh)))
            kd[f"{k}/{c}"] = {
                "max_abs_table_vs_kalker_pct": float(e[i]),
                "speed_kmh": float(kalker_speeds[i]),
                "max_abs_hertz_vs_kalker_pct": float(eh[j]),
                "speed_hertz_kmh": float(kalker_speeds[j]),
                "runs": int(np.sum(ok)),
            }
    return kd
