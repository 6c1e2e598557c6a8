//! Limits checked before large allocations, so that an input too big for the machine is an
//! error naming the limit instead of an aborted process.
//!
//! Each constructor that allocates in proportion to its input (contact grids, the NORM solver's
//! dense matrices, the track's modal matrices, contact tables) estimates its memory first and
//! refuses more than the budget: 8 GiB, or the value of the environment variable
//! [`MEMORY_ENV`] (`WHEELFLAT_MAX_MEMORY`, bytes, with an optional `K`, `M`, `G` or `T` suffix
//! of powers of 1024). The estimates count the large arrays only; they are not exact, but they
//! grow as the real use does.

use crate::error::{Error, Result};
use std::sync::OnceLock;

/// Environment variable of the memory budget.
pub const MEMORY_ENV: &str = "WHEELFLAT_MAX_MEMORY";

/// Default memory budget of one allocation-heavy step (bytes): 8 GiB.
pub const DEFAULT_MAX_MEMORY: f64 = 8.0 * 1024.0 * 1024.0 * 1024.0;

/// A positive number with an optional unit of `units` (suffix, multiplier), matched
/// case-insensitively; the first matching suffix wins.
fn parse_scaled(s: &str, units: &[(&str, f64)]) -> std::result::Result<f64, String> {
    let t = s.trim();
    let lower = t.to_ascii_lowercase();
    let (num, mult) = units
        .iter()
        .find(|(u, _)| lower.ends_with(u))
        .map(|&(u, m)| (&t[..t.len() - u.len()], m))
        .unwrap_or((t, 1.0));
    if num.trim_end().ends_with(|c: char| c.is_ascii_alphabetic()) {
        return Err(format!("unknown unit in {t:?}"));
    }
    match num.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v * mult),
        _ => Err(format!("{num:?} is not a positive number")),
    }
}

/// Bytes, with an optional `K`, `M`, `G` or `T` of powers of 1024.
fn parse_bytes(s: &str) -> std::result::Result<f64, String> {
    let k = 1024f64;
    parse_scaled(
        s,
        &[("k", k), ("m", k * k), ("g", k.powi(3)), ("t", k.powi(4))],
    )
}

/// The value of the environment variable `var` parsed by `parse`, or `default` without it.
fn from_env(
    var: &str,
    default: f64,
    parse: fn(&str) -> std::result::Result<f64, String>,
    expected: &str,
) -> std::result::Result<f64, String> {
    match std::env::var(var) {
        Err(_) => Ok(default),
        Ok(v) => parse(&v).map_err(|e| format!("{var}={v:?}: {e}; expected {expected}")),
    }
}

fn budget() -> &'static std::result::Result<f64, String> {
    static BUDGET: OnceLock<std::result::Result<f64, String>> = OnceLock::new();
    BUDGET.get_or_init(|| {
        from_env(
            MEMORY_ENV,
            DEFAULT_MAX_MEMORY,
            parse_bytes,
            "bytes, e.g. 16G or 17179869184",
        )
    })
}

/// The memory budget in force (bytes), or the error of an unusable `WHEELFLAT_MAX_MEMORY`.
pub fn max_memory() -> Result<f64> {
    budget()
        .clone()
        .map_err(|e| Error::invalid(MEMORY_ENV, "unusable", e))
}

fn gib(bytes: f64) -> String {
    format!("{:.3} GiB", bytes / 1024f64.powi(3))
}

/// Refuses `bytes` (an estimate of what `what` would allocate) above the budget; `cause` names
/// the inputs that set the size, `hint` what to change.
pub fn check_memory(what: &str, cause: &str, bytes: f64, hint: &str) -> Result<()> {
    let limit = max_memory()?;
    if bytes.is_nan() || bytes > limit {
        return Err(Error::invalid(
            what,
            format!("{cause}, about {} of memory", gib(bytes)),
            format!(
                "at most {} ({MEMORY_ENV} raises the budget){}",
                gib(limit),
                if hint.is_empty() {
                    String::new()
                } else {
                    format!("; {hint}")
                }
            ),
        ));
    }
    Ok(())
}

/// Environment variable of the run-time budget of one simulation.
pub const RUN_TIME_ENV: &str = "WHEELFLAT_MAX_RUN_TIME";

/// Default run-time budget of one simulation (s): one hour.
pub const DEFAULT_MAX_RUN_TIME: f64 = 3600.0;

/// Seconds, with an optional unit `s`, `min` or `h`.
fn parse_seconds(s: &str) -> std::result::Result<f64, String> {
    parse_scaled(s, &[("min", 60.0), ("h", 3600.0), ("s", 1.0)])
}

fn run_time_budget() -> &'static std::result::Result<f64, String> {
    static BUDGET: OnceLock<std::result::Result<f64, String>> = OnceLock::new();
    BUDGET.get_or_init(|| {
        from_env(
            RUN_TIME_ENV,
            DEFAULT_MAX_RUN_TIME,
            parse_seconds,
            "seconds, e.g. 7200, 90min or 2h",
        )
    })
}

/// The run-time budget in force (s), or the error of an unusable `WHEELFLAT_MAX_RUN_TIME`.
pub fn max_run_time() -> Result<f64> {
    run_time_budget()
        .clone()
        .map_err(|e| Error::invalid(RUN_TIME_ENV, "unusable", e))
}

/// Refuses a run whose wall time, at least `projected` s (`basis` says how it was found),
/// exceeds `limit` s; `hint` says what to change.
pub fn check_run_time(projected: f64, basis: &str, limit: f64, hint: &str) -> Result<()> {
    if projected.is_nan() || projected > limit {
        return Err(Error::invalid(
            "run time",
            format!("at least {projected:.3e} s projected ({basis})"),
            format!("at most {limit} s ({RUN_TIME_ENV} raises the budget); {hint}"),
        ));
    }
    Ok(())
}

/// The wall time of a run so far and a lower bound on its total: the time so far plus the
/// rest of the run at the cheapest rate (wall seconds per simulated second) of any stretch of
/// it yet. The bound is taken once half the run has gone: a run's cost is front-loaded
/// when its impact comes early (small steps, in-loop contact solves), and its first stretches
/// carry one-off set-up work.
#[derive(Clone, Debug)]
pub struct RunClock {
    started: std::time::Instant,
    last: (f64, f64),
    cheapest: f64,
}

impl Default for RunClock {
    fn default() -> Self {
        RunClock {
            started: std::time::Instant::now(),
            last: (0.0, 0.0),
            cheapest: f64::INFINITY,
        }
    }
}

impl RunClock {
    /// `(wall time so far, projected total or None before half the run)` at simulated
    /// time `t` of a `duration` s run.
    pub fn lap(&mut self, t: f64, duration: f64) -> (f64, Option<f64>) {
        let wall = self.started.elapsed().as_secs_f64();
        self.record(wall, t, duration)
    }

    fn record(&mut self, wall: f64, t: f64, duration: f64) -> (f64, Option<f64>) {
        let (w0, t0) = self.last;
        if t > t0 {
            self.cheapest = self.cheapest.min((wall - w0) / (t - t0));
            self.last = (wall, t);
        }
        let projected =
            (t >= 0.5 * duration).then(|| wall + (duration - t).max(0.0) * self.cheapest);
        (wall, projected)
    }
}

/// Bytes of `count` values of 8 bytes, in floating point (no overflow whatever the count).
pub fn doubles(count: f64) -> f64 {
    8.0 * count
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_sizes_parse() {
        assert_eq!(parse_bytes("1024"), Ok(1024.0));
        assert_eq!(parse_bytes("16G"), Ok(16.0 * 1024f64.powi(3)));
        assert_eq!(parse_bytes(" 1.5 m"), Ok(1.5 * 1024f64.powi(2)));
        assert_eq!(parse_bytes("2T"), Ok(2.0 * 1024f64.powi(4)));
        for bad in ["", "G", "-1G", "0", "12Q", "nan", "inf"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn run_times_parse_and_refuse_above_the_budget() {
        assert_eq!(parse_seconds("7200"), Ok(7200.0));
        assert_eq!(parse_seconds("90min"), Ok(5400.0));
        assert_eq!(parse_seconds(" 2 h"), Ok(7200.0));
        assert_eq!(parse_seconds("0.5s"), Ok(0.5));
        for bad in ["", "h", "-1", "0", "12d", "nan", "inf"] {
            assert!(parse_seconds(bad).is_err(), "{bad}");
        }
        assert!(check_run_time(200.0, "rate", 250.0, "").is_ok());
        let e = check_run_time(200.0, "rate", 150.0, "lengthen max_step")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("2.000e2 s projected (rate)")
                && e.contains(RUN_TIME_ENV)
                && e.contains("max_step"),
            "{e}"
        );
        assert!(check_run_time(f64::NAN, "", 150.0, "").is_err());
    }

    #[test]
    fn the_projection_takes_the_cheapest_stretch_for_the_rest() {
        let mut c = RunClock::default();
        // 1 s of wall for the first 0.1 s (the impact): too early to project. Then 0.1 s for
        // the next 0.5 s: the rest, 0.4 s, at the cheaper rate 0.2 s/s.
        assert_eq!(c.record(1.0, 0.1, 1.0), (1.0, None));
        let (wall, total) = c.record(1.1, 0.6, 1.0);
        assert_eq!(wall, 1.1);
        assert!(
            (total.unwrap() - (1.1 + 0.4 * 0.2)).abs() < 1e-12,
            "{total:?}"
        );
        // A slower stretch later does not raise the bound; a stalled clock changes nothing.
        let (_, later) = c.record(3.1, 0.7, 1.0);
        assert!(
            (later.unwrap() - (3.1 + 0.3 * 0.2)).abs() < 1e-12,
            "{later:?}"
        );
        let (_, same) = c.record(3.2, 0.7, 1.0);
        assert!(
            (same.unwrap() - (3.2 + 0.3 * 0.2)).abs() < 1e-12,
            "{same:?}"
        );
    }

    #[test]
    fn budget_refuses_above_and_names_the_variable() {
        let limit = max_memory().expect("budget");
        assert!(check_memory("x", "n = 1", 0.5 * limit, "").is_ok());
        let e = check_memory(
            "nx*ny",
            "2 x 65536 elements",
            2.0 * limit,
            "use fewer elements",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("nx*ny") && e.contains(MEMORY_ENV) && e.contains("fewer"),
            "{e}"
        );
        assert!(check_memory("x", "?", f64::NAN, "").is_err());
        assert!(check_memory("x", "?", f64::INFINITY, "").is_err());
    }

    /// Inputs that used to abort the process (allocations of tens of GB, capacity overflows,
    /// wrapped products) are errors naming the limit, returned before anything of their size is
    /// allocated: each of these would take the test process down otherwise.
    #[test]
    fn oversized_inputs_are_errors_before_allocation() {
        use crate::contact::{check_grid_size, Grid, Load, Method, NormalSolver, SolveOptions};
        use crate::geometry::flat_contact::{contact_table, FlatContactOptions};
        use crate::geometry::{FlatShape, WheelFlat};
        use crate::geometry::{Pca, Window};
        use crate::track::{TrackModel, TrackParams};
        let huge = [
            (1usize << 31, 1usize << 31),
            (1 << 32, 1 << 32),
            (100_000, 100_000),
            (20_000, 20_000),
            (usize::MAX, 2),
        ];
        for (nx, ny) in huge {
            let e = check_grid_size(nx, ny).unwrap_err().to_string();
            assert!(
                e.contains("nx*ny") && e.contains("16777216"),
                "{nx} {ny}: {e}"
            );
            let w = Window {
                x_min: -0.01,
                x_max: 0.01,
                y_min: -0.01,
                y_max: 0.01,
            };
            assert!(Pca::from_window(&w, nx, ny).is_err());
            let opts = FlatContactOptions {
                nx,
                ny,
                ..FlatContactOptions::default()
            };
            assert!(crate::geometry::FlatContactSolver::new(opts).is_err());
        }
        // An even-ny grid of few rows and many columns: the FFT path, not a dense cosine table
        // of (ny/2) x ny (17 GB at 2 x 65536). Nothing touches: solved at once.
        let grid = Grid::new(2, 65536, 1e-4, 1e-4).unwrap();
        let solver = NormalSolver::new(grid, 1.1e11).expect("solver");
        assert!(!solver.has_mirror(), "mirrored operator on 65536 columns");
        // NORM on more elements than its dense solves can hold.
        let grid = Grid::new(65, 64, 1e-4, 1e-4).unwrap();
        let gap: Vec<f64> = (0..65 * 64)
            .map(|k| {
                let (x, y) = ((k / 64) as f64 - 32.0, (k % 64) as f64 - 31.5);
                1e-8 * (x * x + y * y)
            })
            .collect();
        let opts = SolveOptions {
            method: Method::Norm,
            ..SolveOptions::default()
        };
        let e = NormalSolver::new(grid, 1.1e11)
            .unwrap()
            .solve(&gap, Load::Force(100.0), &opts, None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("norm") && e.contains("4096"), "{e}");
        // Tracks in the wrong units or with absurd mode limits.
        let track_error = |edit: &dyn Fn(&mut TrackParams)| {
            let mut p = TrackParams::case_a();
            edit(&mut p);
            TrackModel::new(&p).unwrap_err().to_string()
        };
        let e = track_error(&|p| p.sleeper_spacing = 600.0);
        assert!(
            e.contains("sleeper_spacing") && e.contains("[0.1, 3] m"),
            "{e}"
        );
        let e = track_error(&|p| p.rail_max_frequency = 1e9);
        assert!(
            e.contains("rail_max_frequency") && e.contains("100000"),
            "{e}"
        );
        let e = track_error(&|p| {
            p.n_bays = 2000;
            p.rail_max_frequency = 5e4;
        });
        assert!(e.contains("rail modes") && e.contains(MEMORY_ENV), "{e}");
        // A table of 1e5 x 1e5 contacts, refused before any row is solved or stored.
        let flat = WheelFlat::new(
            FlatShape::fresh_from_length(0.05, 0.5).unwrap(),
            0.5,
            0.3,
            false,
        )
        .unwrap();
        let pos: Vec<f64> = (0..100_000).map(|i| -0.03 + 6e-7 * i as f64).collect();
        let forces: Vec<f64> = (1..=100_000).map(|i| i as f64).collect();
        let e = contact_table(&flat, &pos, &forces, &FlatContactOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("positions x forces"), "{e}");
        // A sampled perimeter a metre deep.
        let xi = [-0.02, 0.0, 0.02];
        let z: Vec<f64> = xi
            .iter()
            .zip([0.0, 1.0, 0.0])
            .map(|(&x, d)| crate::geometry::circle(0.5, x) + d)
            .collect();
        let shape = FlatShape::sampled(&xi, &z, 0.5).unwrap();
        let e = WheelFlat::new(shape, 0.5, 0.3, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("removed") && e.contains("0.003"), "{e}");
    }
}
