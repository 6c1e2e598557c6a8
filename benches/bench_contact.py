"""Side-by-side benchmark of the normal contact solve (run: python benches/bench_contact.py).

Hertz gap of the physics reference (R_wheel = 0.5 m, R_rail = 0.3 m, steel, F = 100 kN) on a PCA of
1.3 Hertz half-widths, solved by wheelflat_rs and, in the same process and at the same relative
tolerance, by
  - a plain numpy Polonsky-Keer loop (written here: two zero-padded FFT convolutions per iteration);
  - ContactMechanics' non-periodic FFT solver (FreeFFTElasticHalfSpace, constrained CG);
  - tamaas' Polonsky-Keer-Rey solver with its non-periodic 'dcfft' integral operator.
The peers are the optional ``bench`` extra. Prints medians, ratios and each solution's error
against Hertz (so that equal accuracy can be checked).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np
import wheelflat_rs as wf

E, NU = 210e9, 0.3
E_STAR = wf.combined_modulus(E, NU, E, NU)
FORCE = 100e3


def hertz_gap(n: int, force: float = FORCE, margin: float = 1.3):
    h = wf.hertz(force, 0.5, 0.3)
    dx, dy = 2 * margin * h.a / n, 2 * margin * h.b / n
    x = (np.arange(n) - (n - 1) / 2) * dx
    y = (np.arange(n) - (n - 1) / 2) * dy
    gap = x[:, None] ** 2 / (2 * 0.5) + y[None, :] ** 2 / (2 * 0.3)
    return gap, dx, dy, h


def median_time(fn, reps: int) -> tuple[float, object]:
    out = fn()  # warm-up (plans, caches)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


# --- plain numpy Polonsky-Keer -------------------------------------------------------------------


def love_kernel(nx: int, ny: int, dx: float, dy: float, e_star: float) -> np.ndarray:
    """Real spectrum of the zero-padded circulant embedding of Love's coefficients."""

    def g(x, y):
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = np.where(x == 0, 0.0, x * np.arcsinh(y / np.abs(x)))
            t2 = np.where(y == 0, 0.0, y * np.arcsinh(x / np.abs(y)))
        return t1 + t2

    i = np.arange(2 * nx)
    j = np.arange(2 * ny)
    oi = np.where(i < nx, i, 2 * nx - i)[:, None] * dx
    oj = np.where(j < ny, j, 2 * ny - j)[None, :] * dy
    a, b = dx / 2, dy / 2
    k = (g(oi + a, oj + b) - g(oi + a, oj - b) - g(oi - a, oj + b) + g(oi - a, oj - b)) / (
        math.pi * e_star
    )
    k[nx, :] = 0.0
    k[:, ny] = 0.0
    return np.fft.rfft2(k)


def numpy_pk(gap, dx, dy, force, tol, kernel_hat, max_iter=10000):
    nx, ny = gap.shape
    area = dx * dy

    def conv(p):
        return np.fft.irfft2(np.fft.rfft2(p, s=(2 * nx, 2 * ny)) * kernel_hat)[:nx, :ny]

    p = np.full(gap.shape, force / (area * gap.size))
    t = np.zeros_like(p)
    g_old, restart = 1.0, True
    for it in range(1, max_iter + 1):
        c = p > 0
        u = conv(p)
        g = u + gap
        g = g - g[c].mean()
        gg = float((g[c] ** 2).sum())
        t = np.where(c, g + (0.0 if restart else gg / g_old) * t, 0.0)
        g_old = gg
        r = conv(t)
        r = r - r[c].mean()
        tau = float((g[c] * t[c]).sum() / (r[c] * t[c]).sum())
        p_old = p.copy()
        p = np.where(c, p - tau * t, p)
        p[p < 0] = 0.0
        ol = (p == 0) & (g < 0)
        restart = bool(ol.any())
        p[ol] -= tau * g[ol]
        p *= force / (area * p.sum())
        if np.abs(p - p_old).sum() / p.sum() < tol:
            u = conv(p)
            return p, float((u + gap)[p > 0].mean()), it
    raise RuntimeError("numpy PK did not converge")


# --- peers ----------------------------------------------------------------------------------------


def contactmechanics_solver(gap, dx, dy, force, tol, approach_scale):
    from ContactMechanics import FreeFFTElasticHalfSpace
    from ContactMechanics.Systems import NonSmoothContactSystem
    from ContactMechanics.Tools.Logger import quiet
    from SurfaceTopography import Topography

    nx, ny = gap.shape
    sizes = (nx * dx, ny * dy)
    substrate = FreeFFTElasticHalfSpace((nx, ny), E_STAR, physical_sizes=sizes)
    topo = Topography(-gap, physical_sizes=sizes)
    system = NonSmoothContactSystem(substrate, topo)

    def run():
        sol = system.minimize_proxy(
            external_force=force,
            pentol=tol * approach_scale,
            forcetol=tol,
            thermotol=tol,
            logger=quiet,
        )
        if not sol.success:
            raise RuntimeError(f"ContactMechanics: {sol.message}")
        return sol.jac / (dx * dy), float(sol.offset)

    return run


def tamaas_solver(gap, dx, dy, force, tol):
    import tamaas as tm

    tm.set_log_level(tm.LogLevel.error)
    nx, ny = gap.shape
    sizes = [nx * dx, ny * dy]
    model = tm.ModelFactory.createModel(tm.model_type.basic_2d, sizes, [nx, ny])
    model.E, model.nu = E_STAR, 0.0  # tamaas' E / (1 - nu^2) is the contact modulus
    tm.ModelFactory.registerNonPeriodic(model, "dcfft")
    surface = np.ascontiguousarray(-gap)

    def run():
        solver = tm.PolonskyKeerRey(model, surface, tol)
        solver.setIntegralOperator("dcfft")
        solver.max_iter = 100000
        solver.solve(force / (sizes[0] * sizes[1]))
        return np.array(model.traction, copy=True).reshape(nx, ny), None

    return run


def approach_of(p, gap, kernel_hat):
    """Approach implied by a pressure field: mean of h + A p over the contact (same kernel)."""
    nx, ny = gap.shape
    u = np.fft.irfft2(np.fft.rfft2(p, s=(2 * nx, 2 * ny)) * kernel_hat)[:nx, :ny]
    return float((gap + u)[p > 0].mean())


def report(name, t, p, approach, h, base_t):
    ep = p.max() / h.p0 - 1
    ea = approach / h.approach - 1
    ratio = t / base_t
    print(
        f"  {name:34s} {t * 1e3:10.3f} ms   x{ratio:8.2f} of wheelflat_rs"
        f"   p0 err {ep:+.2e}  approach err {ea:+.2e}"
    )


def single(n: int, tol: float, reps: int, peer_reps: int, peers: bool) -> None:
    gap, dx, dy, h = hertz_gap(n)
    print(f"\n== one {n}x{n} Hertz solve at 100 kN (tol {tol:g})")
    t_ours, s = median_time(
        lambda: wf.solve_normal_contact(gap, dx, dy, force=FORCE, tol=tol), reps
    )
    report(
        f"wheelflat_rs ({s.method}, {s.iterations} it)", t_ours, s.pressure, s.approach, h, t_ours
    )
    kh = love_kernel(n, n, dx, dy, E_STAR)
    t_np, (p, d, it) = median_time(lambda: numpy_pk(gap, dx, dy, FORCE, tol, kh), peer_reps)
    report(f"numpy Polonsky-Keer ({it} it)", t_np, p, d, h, t_ours)
    best = t_np
    if peers:
        for name, make in (
            (
                "ContactMechanics FreeFFT",
                lambda: contactmechanics_solver(gap, dx, dy, FORCE, tol, h.approach),
            ),
            ("tamaas PKR dcfft", lambda: tamaas_solver(gap, dx, dy, FORCE, tol)),
        ):
            try:
                run = make()
                t, (p, d) = median_time(run, peer_reps)
            except Exception as exc:  # a peer that cannot run here is reported, not fatal
                print(f"  {name:34s} unavailable: {type(exc).__name__}: {exc}")
                continue
            report(name, t, p, approach_of(p, gap, kh), h, t_ours)
            best = min(best, t)
    print(f"  fastest peer / wheelflat_rs: {best / t_ours:.1f}x")


def batch(count: int, n: int, tol: float, reps: int) -> None:
    gap, dx, dy, _ = hertz_gap(n, force=150e3)
    forces = np.linspace(20e3, 150e3, count)
    gaps = np.broadcast_to(gap, (count, n, n))
    threads = os.environ.get("RAYON_NUM_THREADS", str(os.cpu_count()))
    print(
        f"\n== {count} independent {n}x{n} solves, forces 20-150 kN, batch API ({threads} threads)"
    )
    t, sols = median_time(
        lambda: wf.solve_normal_contact_batch(gaps, dx, dy, forces=forces, tol=tol), reps
    )
    print(f"  wheelflat_rs batch             {t:8.3f} s  ({t / count * 1e6:.0f} us a solve)")
    kh = love_kernel(n, n, dx, dy, E_STAR)
    sample = forces[:: max(1, count // 10)]
    per = []
    for f in sample:
        t0 = time.perf_counter()
        numpy_pk(gap, dx, dy, f, tol, kh)
        per.append(time.perf_counter() - t0)
    t_np = statistics.median(per) * count
    print(f"  numpy Polonsky-Keer (from {len(sample)} solves) {t_np:8.3f} s   x{t_np / t:.1f}")
    assert len(sols) == count


def measured_gap(nx: int = 250, ny: int = 60, dx: float = 2e-4, dy: float = 2e-4):
    """A measured wheel's gap on a fine grid: the round wheel (R_x 0.5 m) on a rail of R_y 0.3 m,
    a worn dip 20 um deep and 12 mm long, 2 mm off the running line across the tread, and 2 um
    of waviness (3 mm wavelength), 0.2 mm elements over 50 x 12 mm. Not symmetric across the
    tread (a measured wheel is not), so that no solver's half-grid path takes it."""
    x = (np.arange(nx) - (nx - 1) / 2) * dx
    y = (np.arange(ny) - (ny - 1) / 2) * dy
    X, Y = np.meshgrid(x, y, indexing="ij")
    h = X**2 / (2 * 0.5) + Y**2 / (2 * 0.3)
    h -= 20e-6 * np.exp(-((X / 6e-3) ** 2)) * np.exp(-(((Y - 2e-3) / 8e-3) ** 2))
    h += 2e-6 * np.sin(2 * np.pi * X / 3e-3) * np.cos(2 * np.pi * (Y - 7e-4) / 5e-3)
    return h - h.min(), dx, dy


def surface(tol: float, reps: int, peers: bool) -> None:
    """The fine-grid case of a measured surface against tamaas at the same tolerance, in
    interleaved rounds (one solve of each per round: the machine's drift hits both), with the
    median of the per-round ratios. Single-threaded: run the script with RAYON_NUM_THREADS=1
    OMP_NUM_THREADS=1."""
    gap, dx, dy = measured_gap()
    nx, ny = gap.shape
    threads = os.environ.get("RAYON_NUM_THREADS", str(os.cpu_count()))
    print(
        f"\n== a measured surface, {nx}x{ny} elements of 0.2 mm, 100 kN (tol {tol:g}, "
        f"{threads} threads, {reps} interleaved rounds)"
    )

    def ours():
        return wf.solve_normal_contact(gap, dx, dy, force=FORCE, tol=tol)

    s = ours()
    run = None
    if peers:
        try:
            run = tamaas_solver(gap, dx, dy, FORCE, tol)
            p, _ = run()
        except Exception as exc:  # a peer that cannot run here is reported, not fatal
            print(f"  tamaas unavailable: {type(exc).__name__}: {exc}")
            run = None
    t_ours, t_peer = [], []
    for _ in range(reps):
        t0 = time.perf_counter()
        ours()
        t_ours.append(time.perf_counter() - t0)
        if run is not None:
            t0 = time.perf_counter()
            run()
            t_peer.append(time.perf_counter() - t0)
    med = statistics.median(t_ours)
    print(f"  wheelflat_rs ({s.method}, {s.iterations} it)   median {med * 1e3:8.3f} ms")
    if run is None:
        return
    kh = love_kernel(nx, ny, dx, dy, E_STAR)
    d = approach_of(p, gap, kh)
    ratios = [b / a for a, b in zip(t_ours, t_peer, strict=True)]
    print(
        f"  tamaas PKR dcfft               median {statistics.median(t_peer) * 1e3:8.3f} ms   "
        f"approach {d / s.approach - 1:+.1e}, peak pressure {p.max() / s.pressure.max() - 1:+.1e}"
        " relative to wheelflat_rs"
    )
    print(
        f"  tamaas / wheelflat_rs: median of rounds {statistics.median(ratios):.2f}x "
        f"(range {min(ratios):.2f}-{max(ratios):.2f})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tol", type=float, default=1e-8)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--no-peers", action="store_true")
    args = ap.parse_args()
    q = args.quick
    single(64, args.tol, reps=20 if q else 100, peer_reps=3 if q else 7, peers=not args.no_peers)
    single(256, args.tol, reps=3 if q else 9, peer_reps=1 if q else 3, peers=not args.no_peers)
    surface(args.tol, reps=3 if q else 9, peers=not args.no_peers)
    batch(2000, 50, args.tol, reps=1 if q else 5)


if __name__ == "__main__":
    main()
