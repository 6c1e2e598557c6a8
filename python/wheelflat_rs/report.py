"""The ``report.md`` of a reproduction run (see :mod:`wheelflat_rs.reproduce`).

Built from the run's summary only (the same numbers as ``summary.json``), so the report and the
data never disagree. It states which parameters are from the paper and which are
reconstructions, compares every qualitative finding of the paper with what this run measured,
and says plainly where they differ.
"""

from __future__ import annotations

import datetime as _dt
import os
import tomllib
from typing import Any

from ._files import atomic_open

__all__ = ["write_report", "render_report", "PARAMETER_STATUS"]

#: Status of every track and vehicle parameter: "standard" (textbook section or material
#: data), "estimate" (a typical value chosen so that the two cases differ the way the paper
#: says; the paper's Table 1 is lost) or "numerical" (a model setting, not a physical value).
PARAMETER_STATUS: dict[str, str] = {
    "track.n_bays": "estimate",
    "track.sleeper_spacing": "estimate",
    "track.gauge": "standard",
    "track.rail_max_frequency": "numerical",
    "rail.damping_ratio": "estimate",
    "sleeper.model": "numerical",
    "sleeper.max_frequency": "numerical",
    "sleeper.n_elements": "numerical",
    "sleeper.static_correction": "numerical",
    "vehicle.gravity": "standard",
    "vehicle.contact_half_spacing": "standard",
}
_SECTION_STATUS = {
    "rail": "standard",
    "sleeper": "estimate",
    "railpad": "estimate",
    "ballast": "estimate",
    "vehicle": "estimate",
}

_FIGURES = [
    (
        "fig02_irregularity.png",
        "Fig. 2: irregularity functions",
        "The drop r(s) of the wheel centre while the flat passes the contact (Tunna's improved "
        "model), for the fresh flat (Lo = 50 mm), its rounded form (eq. 7) and the "
        "intermediate flat. Data: `data/fig02_irregularity.csv`.",
    ),
    (
        "fig05_approach_100kN.png",
        "Fig. 5: approach at 100 kN vs flat position",
        "Kalker's non-Hertzian solution on a 50 x 50 grid fitted to the contact area; the dashed "
        "line is Hertz for the round wheel. Above the line the contact is softer than Hertz. "
        "Data: `data/fig05_approach_100kN.csv`.",
    ),
    (
        "fig06_table_fresh.png",
        "Fig. 6: approach vs force and position, fresh flat",
        "The contact table the non-Hertzian dynamics uses. Data: `data/fig06_table_fresh.csv`.",
    ),
    (
        "fig07_table_rounded.png",
        "Fig. 7: approach vs force and position, rounded flat",
        "Data: `data/fig07_table_rounded.csv`.",
    ),
    (
        "fig06_map_fresh.png",
        "Fig. 6 as a colour map",
        "The fresh flat's table over position and force (log scale), the approach in colour "
        "with contour lines. Data: `data/fig06_table_fresh.csv`.",
    ),
    (
        "fig07_map_rounded.png",
        "Fig. 7 as a colour map",
        "Data: `data/fig07_table_rounded.csv`.",
    ),
    (
        "fit_a_K.png",
        "Fitted exponent a(s) and constant K(s) of eq. 10",
        "Least-squares fit F = K delta^a per flat position; a = 1.5 is Hertz. Data: "
        "`data/fit_a_K.csv`.",
    ),
    (
        "fig08_force_50kmh.png",
        "Fig. 8: contact force at 50 km/h, three flat shapes",
        "Non-Hertzian (table) contact, both track cases. Data: `data/fig08_force_50kmh.csv`.",
    ),
    (
        "fig09_peak_force.png",
        "Fig. 9: peak contact force vs speed",
        "Hertz vs non-Hertz for the fresh and rounded flats on both cases. Data: "
        "`data/fig09_peak_force.csv`.",
    ),
    (
        "fig10_relative_error.png",
        "Fig. 10: relative error of the Hertz peak (eq. 11)",
        "Positive: Hertz overestimates the peak. Data: `data/fig10_relative_error.csv`.",
    ),
    (
        "fig11_force_histories.png",
        "Fig. 11: force histories, Hertz vs non-Hertz",
        "Fresh flat at 40 km/h and rounded flat at 70 km/h (the paper's choice), both cases. "
        "Data: `data/fig11_force_histories.csv`.",
    ),
]


def _status(section: str, key: str) -> str:
    return PARAMETER_STATUS.get(f"{section}.{key}", _SECTION_STATUS.get(section, "estimate"))


def _num(v: Any) -> str:
    if isinstance(v, bool) or not isinstance(v, int | float):
        return f"`{v}`"
    if isinstance(v, int):
        return str(v)
    return f"{v:.6g}"


def _checks_section(summary: dict[str, Any]) -> list[str]:
    lines = [
        "## The paper's findings, checked on this run's data",
        "",
        "| finding (paper) | measured here | holds |",
        "|---|---|---|",
    ]
    for c in summary.get("checks", {}).values():
        lines.append(f"| {c['paper']} | {c['measured']} | {'yes' if c['holds'] else '**no**'} |")
    return lines


def _key_numbers(summary: dict[str, Any]) -> list[str]:
    sf = summary["sweep_findings"]
    lines = [
        "## Key numbers",
        "",
        "Relative error of the Hertz peak force, eq. 11, eps = (F_H - F_NH) / F_NH x 100, with "
        "the table (non-Hertzian) peak as the reference, over "
        f"{_speed_range(summary)}.",
        "",
        "| flat / case | largest abs(eps) | at speed | largest eps | smallest eps | Hertz higher "
        "at | peak NH max | peak H max |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for key, v in sf.items():
        if not isinstance(v, dict):
            continue
        lines.append(
            f"| {key} | {v['max_abs_error_pct']:+.1f} % | {v['speed_max_abs_error_kmh']:g} km/h | "
            f"{v['max_error_pct']:+.1f} % ({v['speed_max_error_kmh']:g} km/h) | "
            f"{v['min_error_pct']:+.1f} % ({v['speed_min_error_kmh']:g} km/h) | "
            f"{100 * v['fraction_hertz_higher']:.0f} % of speeds | {v['peak_table_max_kn']:.0f} kN "
            f"| {v['peak_hertz_max_kn']:.0f} kN |"
        )
    kf = summary.get("kalker_findings")
    if kf:
        lines += [
            "",
            "How far the paper's table-and-fit shortcut is from the in-loop Kalker solve (peak "
            "force, (F_table - F_Kalker) / F_Kalker):",
            "",
            "| flat / case | table vs Kalker, largest | at speed | Hertz vs Kalker, largest | "
            "at speed | Kalker runs |",
            "|---|---|---|---|---|---|",
        ]
        for key, v in kf.items():
            lines.append(
                f"| {key} | {v['max_abs_table_vs_kalker_pct']:+.2f} % | {v['speed_kmh']:g} km/h | "
                f"{v['max_abs_hertz_vs_kalker_pct']:+.1f} % | {v['speed_hertz_kmh']:g} km/h | "
                f"{v['runs']} |"
            )
    fails = summary.get("kalker_failures") or []
    if fails:
        lines += [
            "",
            f"{len(fails)} of the in-loop Kalker runs failed and are missing from Figs. 9 and 10 "
            "("
            + ", ".join(f"{f['flat']}/{f['case']} at {f['speed_kmh']:g} km/h" for f in fails)
            + f"); the first error: {fails[0]['error']}",
        ]
    tf = summary["table_findings"]
    hz = summary["hertz"]
    lines += [
        "",
        f"Hertz, round wheel at 100 kN: approach {hz['approach_100kN_um']:.2f} µm, semi-axes "
        f"a = {hz['a_mm']:.3f} mm (rolling) and b = {hz['b_mm']:.3f} mm, p0 = "
        f"{hz['p0_MPa']:.0f} MPa, K_H = {hz['stiffness_constant']:.4g} N/m^1.5.",
        "",
        "| flat | a far from the flat | a at s = 0 | smallest a (at s) | approach at 100 kN, "
        "largest vs Hertz (at s) | at s = 0 vs Hertz | worst fit rms |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, v in tf.items():
        lines.append(
            f"| {k} | {v['a_far_min']:.4f} .. {v['a_far_max']:.4f} | {v['a_centre']:.3f} | "
            f"{v['a_min']:.3f} ({1e3 * v['position_a_min']:+.1f} mm) | "
            f"{100 * (v['approach_ratio_max'] - 1):+.1f} % "
            f"({1e3 * v['position_approach_ratio_max']:+.1f} mm) | "
            f"{100 * (v['approach_ratio_centre'] - 1):+.1f} % | {100 * v['fit_rms_max']:.2f} % |"
        )
    ha = summary["history_agreement"]
    lines += [
        "",
        "Force histories of Fig. 11, Hertz vs table, largest difference relative to the static "
        "load, at the impact (the flat on the rail and 10 ms after) and away from it:",
        "",
        "| flat / case | speed | at the impact | away from it | peak H | peak NH |",
        "|---|---|---|---|---|---|",
    ]
    for k, v in ha.items():
        lines.append(
            f"| {k} | {v['speed_kmh']:g} km/h | {100 * v['impact_diff']:.1f} % | "
            f"{100 * v['outside_diff']:.2f} % | {v['peak_hertz_kN']:.0f} kN | "
            f"{v['peak_table_kN']:.0f} kN |"
        )
    return lines


def _speed_range(summary: dict[str, Any]) -> str:
    sp = summary["settings"]["speeds_kmh"]
    if len(sp) > 1:
        return f"{sp[0]:g} to {sp[-1]:g} km/h in steps of {sp[1] - sp[0]:g} km/h ({len(sp)} speeds)"
    return f"{sp[0]:g} km/h"


def differences(summary: dict[str, Any]) -> list[str]:
    """Plain statements of where this run differs from the paper's description."""
    sf = summary["sweep_findings"]
    out: list[str] = []
    per = {k: v for k, v in sf.items() if isinstance(v, dict)}
    if per:
        top_key = max(per, key=lambda k: per[k]["max_error_pct"])
        top = per[top_key]
        e = top["max_error_pct"]
        if e <= 30.0:
            out.append(
                "The paper finds that Hertz can overestimate the peak force by more than 30 %; "
                f"with our reconstructed parameters it overestimates it by at most {e:+.1f} % "
                f"({top_key} at {top['speed_max_error_kmh']:g} km/h)."
            )
        else:
            out.append(
                "As in the paper (Hertz overestimates the peak by more than 30 % in some "
                f"cases), the largest overestimate here is {e:+.1f} % ({top_key} at "
                f"{top['speed_max_error_kmh']:g} km/h)."
            )
        for key, v in per.items():
            lower = v["speeds_hertz_lower_kmh"]
            if not lower:
                continue
            paper = (
                "the paper reports such an interval, with the non-Hertzian peak only slightly "
                "higher, for this case alone"
                if key == "rounded/A"
                else "the paper reports this only for the rounded flat on Case A, and only slightly"
            )
            text = (
                f"Hertz underestimates the peak for {key} at {_speeds(lower)}, by up to "
                f"{v['min_error_pct']:.1f} % ({v['speed_min_error_kmh']:g} km/h)"
            )
            pos = v.get("hertz_lower_position_mm")
            ratio = v.get("hertz_lower_approach_ratio")
            if pos is not None:
                text += (
                    f"; there the non-Hertzian peak occurs with the flat centre "
                    f"{_range(pos, 'mm')} from the contact point"
                )
                if ratio is not None:
                    kind_of = (
                        "stiffer"
                        if ratio[1] < 1.0
                        else "softer"
                        if ratio[0] > 1.0
                        else "partly stiffer, partly softer"
                    )
                    text += (
                        f", where the tabulated approach at 100 kN is {_range(ratio, '', 100)} %"
                        f" of the Hertz value (a {kind_of} contact than Hertz, Fig. 5)"
                    )
            out.append(f"{text}; {paper}.")
        ra = per.get("rounded/A")
        if ra is not None and not ra["speeds_hertz_lower_kmh"]:
            out.append(
                "The paper finds an interval of speeds where the non-Hertzian peak of the rounded "
                "flat on Case A is slightly higher than the Hertz one; here Hertz is higher at "
                f"every speed for rounded/A (smallest difference {ra['min_error_pct']:+.1f} % at "
                f"{ra['speed_min_error_kmh']:g} km/h)."
            )
        for kind, paper_v in (("fresh", 40.0), ("rounded", 70.0)):
            got = {
                k: v["speed_max_abs_error_kmh"] for k, v in per.items() if k.startswith(kind + "/")
            }
            if got and any(abs(v - paper_v) > 10.0 for v in got.values()):
                out.append(
                    f"The paper shows the {kind} flat at {paper_v:g} km/h in Fig. 11 as the speed "
                    "of the largest difference between the models; here the largest difference "
                    "is at "
                    + ", ".join(f"{v:g} km/h ({k})" for k, v in got.items())
                    + ". Fig. 11 is drawn at the paper's speeds."
                )
    for c in summary.get("checks", {}).values():
        if not c["holds"]:
            out.append(f"Not reproduced: {c['paper']} (measured: {c['measured']}).")
    return out


def _range(v: list[float], unit: str, scale: float = 1.0) -> str:
    lo, hi = v[0] * scale, v[1] * scale
    u = f" {unit}" if unit else ""
    if abs(hi - lo) < 0.05 * max(abs(lo), abs(hi), 1e-12):
        return f"{lo:+.1f}{u}" if unit == "mm" else f"{lo:.0f}{u}"
    if unit == "mm":
        return f"between {lo:+.1f} and {hi:+.1f}{u}"
    return f"{lo:.0f} to {hi:.0f}{u}"


def _speeds(v: list[float]) -> str:
    if len(v) > 6:
        return f"{len(v)} speeds between {v[0]:g} and {v[-1]:g} km/h"
    return ", ".join(f"{x:g}" for x in v) + " km/h"


def _parameters(summary: dict[str, Any]) -> list[str]:
    st = summary["settings"]
    flats = summary["flats_derived"]
    lines = [
        "## Parameters used",
        "",
        "From the paper (fixed by its text): wheel diameter 1000 mm; UIC60 rail with its head a "
        "cylinder of transverse radius 300 mm; GV40 tread as a 1:40 cone; fresh flat Lo = "
        f"{flats['fresh']['length_mm']:.1f} mm, depth {flats['fresh']['depth_mm'] * 1e3:.0f} µm; "
        f"rounded flat (eq. 7, taken literally) L = {flats['rounded']['length_mm']:.1f} mm of the "
        "same depth; intermediate flat the mean of the two; contact grid "
        f"{st['grid'][0]} x {st['grid'][1]} fitted to the contact area; Fig. 5 at 100 kN; the "
        "flat centre meets the rail at 1/sqrt(2) of a sleeper bay from a sleeper "
        + ", ".join(
            f"(Case {c}: {x:.4f} m along the rail)"
            for c, x in summary["flat_rail_position"].items()
        )
        + "; speeds 10 to 200 km/h, 50 km/h for Fig. 8, 40 and 70 km/h for Fig. 11; steel "
        "E = 210 GPa, nu = 0.3.",
        "",
        "**Reconstructions.** The paper's Table 1 (the track and vehicle parameters of Cases A "
        "and B) did not survive, and its sources are not available. Every track and vehicle "
        "value below is therefore a reconstruction: *standard* values are textbook section and "
        "material data; *estimate* values are typical ones chosen so that Case A is the stiffer, "
        "higher-frequency track (stiffer ballast, lighter wooden sleepers) and Case B the softer "
        "one (softer ballast, heavier concrete sleepers), as the paper says; *numerical* values "
        "are model settings. None was tuned to match the paper's results.",
        "",
        "| parameter (SI units) | Case A | Case B | status |",
        "|---|---|---|---|",
    ]
    docs = {c: tomllib.loads(t) for c, t in summary["tracks"].items()}
    a, b = docs.get("A", {}), docs.get("B", {})
    for section, body in a.items():
        if not isinstance(body, dict):
            continue
        for key, va in body.items():
            vb = b.get(section, {}).get(key, "")
            lines.append(f"| {section}.{key} | {_num(va)} | {_num(vb)} | {_status(section, key)} |")
    lines += [
        "",
        "| vehicle parameter (SI units, per wheel unless stated) | value | status |",
        "|---|---|---|",
    ]
    for key, v in summary["vehicle"].items():
        if v is None:
            continue
        lines.append(f"| vehicle.{key} | {_num(v)} | {_status('vehicle', key)} |")
    lines += [
        "",
        "Numerical settings: contact tables over "
        f"{len(st['positions'])} flat positions from {1e3 * st['positions'][0]:g} to "
        f"{1e3 * st['positions'][-1]:g} mm and {len(st['forces'])} forces from "
        f"{st['forces'][0] / 1e3:g} to {st['forces'][-1] / 1e3:g} kN (geometric spacing; the "
        "fit of eq. 10 extrapolates beyond the largest force; between table positions ln K "
        "and a are interpolated linearly, i.e. ln F at a fixed approach, because K's unit "
        "N/m^a changes with a); time integration by adaptive "
        "Dormand-Prince RK45 with the simulate() defaults; the flat is on the left wheel.",
    ]
    return lines


def render_report(summary: dict[str, Any]) -> str:
    """The report as Markdown text."""
    st = summary["settings"]
    now = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        "# wheelflat_rs: reproduction of Baeza et al. (2006)",
        "",
        "Railway train-track dynamics for wheel flats with improved contact models, Sections 5 "
        "and 6: Hertzian vs non-Hertzian (Kalker) wheel-rail contact for the fresh, rounded and "
        f"intermediate flats on track Cases A and B. wheelflat_rs {st['version']}, {now}; "
        f"{'quick run (coarser speed step and tables)' if st['quick'] else 'full run'}, "
        f"{st['jobs']} parallel jobs, total {summary['total_seconds']:.0f} s.",
        "",
    ]
    if not st["kalker"]:
        why = (
            "left out (--no-kalker)"
            if st["kalker_available"]
            else "not available in this build, so Figs. 9 and 10 show Hertz and the table only"
        )
        lines += [f"The in-loop Kalker contact (a third curve in Figs. 9 and 10) was {why}.", ""]
    checks = summary.get("checks", {})
    held = sum(1 for c in checks.values() if c["holds"])
    frac = summary["sweep_findings"].get("overall_fraction_hertz_higher", float("nan"))
    lines += [
        f"**In short:** {held} of the {len(checks)} qualitative findings of the paper checked "
        "below hold on this run's data. The Hertz peak force is higher than the non-Hertzian "
        f"one at {100 * frac:.0f} % of the (speed, flat, case) points.",
        "",
    ]
    diffs = differences(summary)
    lines += ["## Where this run differs from the paper", ""]
    if diffs:
        lines += [f"- {d}" for d in diffs]
    else:
        lines += ["- Nothing found: every checked finding holds."]
    lines += [
        "",
        "The track and vehicle parameters are reconstructions (see below); differences in the "
        "size of the effects are expected from them and are reported, not tuned away.",
        "",
    ]
    lines += _checks_section(summary)
    lines += [""]
    lines += _key_numbers(summary)
    lines += ["", "## Figures", ""]
    for name, title, text in _FIGURES:
        lines += [f"### {title}", "", f"![{title}](figures/{name})", "", text, ""]
    lines += _parameters(summary)
    lines += ["", "## Contact tables", ""]
    for k, v in summary["tables"].items():
        lines.append(
            f"- {k}: `{v['file']}` ({'reused from the cache' if v['reused'] else 'computed'})"
        )
    lines += [
        "",
        "A table file is named by a hash of everything it depends on (flat, positions, forces, "
        "grid, material, tolerance, package version) and is reused by the next run when nothing "
        "changed.",
        "",
        "## Time of each step",
        "",
        "| step | time | |",
        "|---|---|---|",
    ]
    for s in summary["steps"]:
        lines.append(f"| {s['name']} | {s['seconds']:.1f} s | {s['detail']} |")
    lines.append(f"| **total** | **{summary['total_seconds']:.1f} s** | |")
    if "sim_wall_time_median_s" in summary:
        lines += [
            "",
            f"Median time of one simulation: {summary['sim_wall_time_median_s']:.3f} s.",
        ]
    lines += [
        "",
        "## Files",
        "",
        "- `figures/`: the figures above (PNG);",
        "- `data/`: the data behind every figure (CSV, units in the column names);",
        "- `tables/`: the contact tables (`.npz`, loadable with `wheelflat_rs.ContactTable.load`);",
        "- `summary.json`: every number of this report.",
        "",
    ]
    return "\n".join(lines)


def write_report(path: str | os.PathLike, summary: dict[str, Any]) -> None:
    """Writes ``report.md`` (under a temporary name first, then renamed)."""
    with atomic_open(path, "w", encoding="utf-8") as fh:
        fh.write(render_report(summary))
