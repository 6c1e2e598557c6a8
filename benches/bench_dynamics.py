"""Side-by-side benchmark of one coupled vehicle-track run.

Case A, fresh flat (Lo = 50 mm on R = 0.5 m), Hertz contact, 50 km/h, rail modes up to 5 kHz,
sleeper modes up to 3 kHz, Dormand-Prince RK45 (rtol 1e-6, displacement atol 1e-10 m, step
ceiling 1e-4 s), from static equilibrium through the impact and 25 ms of its decay.

1. wheelflat_rs.simulate (Rust core, GIL released);
2. the same model (same modes, same coordinates, same initial state, same tolerances)
   integrated by scipy.integrate.solve_ivp(method="RK45") with a vectorised numpy right-hand
   side written here;
3. the same run with the in-loop Kalker contact (wheelflat_rs.geometry.FreshFlat, default
   24 x 24 fitted PCA, warm-started), against the Hertz run (target: under 10x);
4. the same run under a two-axle bogie (wheelflat_rs.vehicles.Bogie: four wheels on the same
   modal track, the flat on the leading left wheel), against the single-wheelset run (target:
   at most 2.5x).

Prints the medians, the ratios and the peak forces (1 and 2 must agree), and the ratios again
from interleaved rounds (each pair measured back to back, so that the shared machine's load
drifts hit both sides alike: the more robust figure).
Run: python benches/bench_dynamics.py [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import wheelflat_rs as wf
from scipy.integrate import solve_ivp
from wheelflat_rs import _core
from wheelflat_rs.dynamics import _prepare


class FreshFlat:
    length = 0.05
    wheel_radius = 0.5

    def irregularity(self, s):
        s = np.asarray(s, dtype=float)
        h = 0.5 * self.length
        return np.where(np.abs(s) < h, (h - np.abs(s)) ** 2 / (2 * self.wheel_radius), 0.0)


#: The benchmarked run: 50 km/h, Hertz, RK45 at the default tolerances.
INTEGRATOR = wf.Integrator("rk45", rtol=1e-6, atol=1e-10, max_step=1e-4)
RUN = dict(speed_kmh=50.0, contact="hertz", integrator=INTEGRATOR)
#: The same run in the keywords of the set-up the numpy model reads its modal data from.
_SETUP = dict(
    speed_kmh=50.0,
    contact="hertz",
    integrator="rk45",
    rtol=INTEGRATOR.rtol,
    atol=INTEGRATOR.atol,
    max_step=INTEGRATOR.max_step,
)


def numpy_model(track, vehicle, flat):
    """The coupled model's right-hand side in numpy, from the core's modal data."""
    model, veh, spec, irr_arg, radius, settings = _prepare(track, vehicle, flat, **_SETUP)
    y0, times, atol, x0, xf = _core.dyn_initial_state(
        model, veh.to_dict(), spec, irr_arg, radius, settings
    )
    a = model.arrays()
    w_r, amp, kr = (np.asarray(a[k]) for k in ("rail_omega", "rail_amplitude", "rail_wavenumber"))
    nr = w_r.size
    phi = np.asarray(a["rail_at_sleepers"]).reshape(-1, nr)
    ns = phi.shape[0]
    w_s = np.asarray(a["sleeper_omega"])
    z_s = np.asarray(a["sleeper_damping_ratio"])
    nm = w_s.size
    seat = np.asarray(a["sleeper_seat"])  # (2, nm)
    bal = np.asarray(a["sleeper_ballast"])  # (nb, nm)
    kp, cp = a["railpad"]
    kb, cb = a["ballast_point"]
    # With linear supports the core's state holds each sleeper in the real coordinates of its
    # damped modes on the ballast (pairs (a, b) in the q and p slots): the same equations in
    # other coordinates, which the baseline integrates too, so that both sides step alike.
    pairs = a["sleeper_pairs"]
    if pairs is not None:
        pm = np.asarray(pairs["m"])  # (nm, 4): [[m11, m12], [m21, m22]] per pair
        pg = np.asarray(pairs["g"])  # (nm, 2)
        sym = np.arange(w_s.size) < pairs["n_sym"]
        # Sleeper side of the pad forces, left and right seats: (2, nm) weights of a and of b.
        sgn = np.where(sym, 1.0, -1.0)
        h = kp * np.asarray(pairs["disp"]) + cp * np.asarray(pairs["vel"])  # (nm, 2)
        ha = np.stack([h[:, 0], sgn * h[:, 0]])
        hb = np.stack([h[:, 1], sgn * h[:, 1]])
    r2zw = 2 * a["rail_damping_ratio"] * w_r
    s2zw = 2 * z_s * w_s
    m = veh.system_matrices()
    minv = np.linalg.inv(m["mass"])
    mk, mc, mf = minv @ m["stiffness"], minv @ m["damping"], minv @ m["force"]
    bmap = m["wheel_map"]
    mbt = minv @ bmap.T
    nv = mf.size
    kh = spec["k_hertz"]
    s_grid, r_grid = (np.asarray(v) for v in irr_arg)
    v = settings["speed"]
    o_rp, o_sq = 2 * nr, 4 * nr
    o_sp = o_sq + ns * nm
    o_vw = o_sp + ns * nm
    o_vv = o_vw + nv

    rail = track.rail
    length = np.pi / kr[0]
    ei = rail.young * rail.inertia
    kga = rail.shear_coefficient * rail.shear_modulus * rail.area
    inv_w2 = 1.0 / w_r**2

    def contact(t, y):
        xc = x0 + v * t
        phic = amp * np.sin(kr * xc)
        qr = y[:o_rp].reshape(2, nr)
        wr = qr @ phic
        ww = bmap @ y[o_vw:o_vv]
        s = xf - xc
        rr = np.array([np.interp(s, s_grid, r_grid, left=0.0, right=0.0), 0.0])
        d0 = np.maximum(ww - wr - rr, 0.0)
        # Residual flexibility of the truncated rail modes at the contact (closed-form simply
        # supported Timoshenko flexibility minus the kept modes'), in series with Hertz:
        # delta + g kh delta^1.5 = d0, by Newton on both wheels at once.
        b = length - xc
        g = xc * b * (length**2 - b**2 - xc**2) / (6 * ei * length) + xc * b / (kga * length)
        g -= np.dot(phic * phic, inv_w2)
        delta = d0 / (1.0 + 1.5 * g * kh * np.sqrt(d0))
        for _ in range(20):
            sq = np.sqrt(delta)
            r = delta + g * kh * delta * sq - d0
            if np.all(np.abs(r) <= 1e-12 * np.maximum(d0, 1e-300)):
                break
            delta = np.maximum(delta - r / (1.0 + 1.5 * g * kh * sq), 0.0)
        return kh * delta**1.5, phic

    def rhs(t, y):
        qr = y[:o_rp].reshape(2, nr)
        pr = y[o_rp:o_sq].reshape(2, nr)
        # Sleeper coordinates are mode-major in the state: (nm, ns).
        qs = y[o_sq:o_sp].reshape(nm, ns)
        ps = y[o_sp:o_vw].reshape(nm, ns)
        w, wd = y[o_vw:o_vv], y[o_vv:]
        qdr = -r2zw * qr + pr
        ur, vr = qr @ phi.T, qdr @ phi.T  # (2, ns)
        if pairs is None:
            qds = -s2zw[:, None] * qs + ps
            us, vs = seat @ qs, seat @ qds  # (2, ns)
            pad = kp * (ur - us) + cp * (vr - vs)  # (2, ns)
            bf = kb * (bal @ qs) + cb * (bal @ qds)  # (nb, ns)
            a_s = -(w_s**2)[:, None] * qs + seat.T @ pad - bal.T @ bf
        else:
            pad = kp * ur + cp * vr - (ha @ qs + hb @ ps)  # (2, ns)
            u = np.where(sym[:, None], pad[0] + pad[1], pad[0] - pad[1])  # (nm, ns)
            qds = pm[:, 0:1] * qs + pm[:, 1:2] * ps + pg[:, 0:1] * u
            a_s = pm[:, 2:3] * qs + pm[:, 3:4] * ps + pg[:, 1:2] * u
        ar = -(w_r**2) * qr - pad @ phi
        f, phic = contact(t, y)
        ar += np.outer(f, phic)
        acc = mf - mc @ wd - mk @ w - mbt @ f
        return np.concatenate([qdr.ravel(), ar.ravel(), qds.ravel(), a_s.ravel(), wd, acc])

    return rhs, contact, np.asarray(y0), np.asarray(times), np.asarray(atol)


def scipy_run(rhs, y0, times, atol):
    """The baseline: the numpy model integrated by scipy's RK45 at the run's tolerances."""
    return solve_ivp(
        rhs,
        (times[0], times[-1]),
        y0,
        method="RK45",
        t_eval=times,
        rtol=INTEGRATOR.rtol,
        atol=atol,
        max_step=INTEGRATOR.max_step,
        first_step=1e-6,
    )


def paired_ratios(fast, slow, rounds, fast_repeat=3):
    """Per-round ratios slow/fast, the two measured one after the other in each round (fast as
    the median of ``fast_repeat`` runs): drifts of a shared machine's load hit both sides of a
    pair alike."""
    ratios = []
    for _ in range(rounds):
        t_fast, _ = median_time(fast, fast_repeat)
        t_slow, _ = median_time(slow, 1)
        ratios.append(t_slow / t_fast)
    return ratios


def median_time(fn, repeat):
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def print_paired(label: str, fast, slow, rounds: int, digits: int = 1) -> None:
    """Prints the median and range of the interleaved ratios slow / fast."""
    r = paired_ratios(fast, slow, rounds)
    print(
        f"{label}, {rounds} interleaved rounds: median {statistics.median(r):.{digits}f}x "
        f"(range {min(r):.{digits}f}-{max(r):.{digits}f}x)"
    )


def bench_bogie(track, vehicle, flat, args) -> None:
    """Part 4: the bogie run against the single-wheelset run, in this process."""
    from wheelflat_rs.vehicles import Bogie

    bogie = Bogie().to_vehicle()
    t_1, r1 = median_time(lambda: wf.simulate(track, vehicle, flat, **RUN), args.repeat)
    t_b, rb = median_time(lambda: wf.simulate(track, bogie, flat, **RUN), args.repeat)
    print(
        f"bogie, 4 wheels       : median {t_b * 1e3:8.1f} ms, peak {rb.peak_force / 1e3:.2f} kN "
        f"({rb.stats['rhs_evaluations']} RHS evaluations); one wheelset {t_1 * 1e3:.1f} ms, "
        f"peak {r1.peak_force / 1e3:.2f} kN: {t_b / t_1:.2f}x"
    )
    print_paired(
        "bogie / wheelset",
        lambda: wf.simulate(track, vehicle, flat, **RUN),
        lambda: wf.simulate(track, bogie, flat, **RUN),
        args.rounds,
        digits=2,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--baseline-repeat", type=int, default=1)
    ap.add_argument("--kalker-repeat", type=int, default=3)
    ap.add_argument("--no-kalker", action="store_true", help="skip the Kalker run")
    ap.add_argument("--no-bogie", action="store_true", help="skip the bogie run")
    ap.add_argument(
        "--rounds", type=int, default=3, help="interleaved rounds for the paired ratios"
    )
    args = ap.parse_args()
    track, vehicle, flat = wf.Track.case_a(), wf.Vehicle.default(), FreshFlat()
    t0 = time.perf_counter()
    track.model()
    build = time.perf_counter() - t0
    t_rs, res = median_time(lambda: wf.simulate(track, vehicle, flat, **RUN), args.repeat)
    rhs, contact, y0, times, atol = numpy_model(track, vehicle, flat)

    def baseline():
        return scipy_run(rhs, y0, times, atol)

    t_np, sol = median_time(baseline, args.baseline_repeat)
    f_np = np.array([contact(t, sol.y[:, i])[0][0] for i, t in enumerate(sol.t)])
    print(
        f"state size {y0.size}, rail modes {res.settings['n_rail_modes']}, sleeper modes "
        f"{res.settings['n_sleeper_modes']}, simulated {times[-1] * 1e3:.1f} ms"
    )
    print(f"track modes built once: {build * 1e3:.1f} ms (cached, not in the run times)")
    print(
        f"wheelflat_rs.simulate : median {t_rs * 1e3:8.1f} ms over {args.repeat} runs "
        f"({res.stats['rhs_evaluations']} RHS evaluations, {res.stats['accepted_steps']} steps)"
    )
    print(
        f"scipy solve_ivp RK45  : median {t_np * 1e3:8.1f} ms over {args.baseline_repeat} runs "
        f"({sol.nfev} RHS evaluations)"
    )
    print(f"ratio                 : {t_np / t_rs:8.1f}x")
    run_rs = lambda: wf.simulate(track, vehicle, flat, **RUN)  # noqa: E731
    pr = paired_ratios(run_rs, baseline, args.rounds)
    print(
        f"ratio, {args.rounds} interleaved rounds: median {statistics.median(pr):.1f}x "
        f"(range {min(pr):.1f}-{max(pr):.1f}x)"
    )
    print(
        f"peak force            : {res.peak_force / 1e3:.2f} kN (wheelflat_rs), "
        f"{f_np.max() / 1e3:.2f} kN (scipy, at output samples), "
        f"{res.force.max() / 1e3:.2f} kN (wheelflat_rs, at output samples)"
    )
    if not args.no_bogie:
        bench_bogie(track, vehicle, flat, args)
    if not args.no_kalker:
        geo = wf.FreshFlat(length=0.05)
        t_h, rh = median_time(lambda: wf.simulate(track, vehicle, geo, **RUN), args.repeat)
        kal = {**RUN, "contact": "kalker"}
        t_k, rk = median_time(lambda: wf.simulate(track, vehicle, geo, **kal), args.kalker_repeat)
        print(
            f"geometry FreshFlat    : Hertz {t_h * 1e3:8.1f} ms, peak {rh.peak_force / 1e3:.2f} kN"
        )
        print(
            f"in-loop Kalker        : {t_k * 1e3:8.1f} ms (median of {args.kalker_repeat}), "
            f"peak {rk.peak_force / 1e3:.3f} kN "
            f"({rk.stats['contact_solves']} solves, {rk.stats['contact_refits']} PCA refits), "
            f"{t_k / t_h:.1f}x the Hertz run"
        )
        print_paired(
            "Kalker / Hertz",
            lambda: wf.simulate(track, vehicle, geo, **RUN),
            lambda: wf.simulate(track, vehicle, geo, **kal),
            args.rounds,
        )


if __name__ == "__main__":
    main()
