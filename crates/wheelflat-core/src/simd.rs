//! The run-time instruction-set dispatch of the explicit-vector kernels (pulp), and small helpers
//! of those kernels: the lane count of an instruction set and unaligned whole-vector loads and
//! stores on `f64` slices.
//!
//! Every kernel of this crate dispatches through [`arch`]: the widest instruction set the CPU has
//! (AVX-512, else AVX2 with FMA, else scalar code), unless the environment variable
//! [`SIMD_ENV`] (`WHEELFLAT_SIMD`) names one: `scalar`, `avx2`, `avx512` or `auto` (the
//! default). A level the CPU lacks, or an unknown name, is an error ([`configured_level`]) and
//! never silently replaced by another. The level is read once per process.
//!
//! The vector kernels sum in fixed lanes, so that their results have the same bits on every
//! level (tested on every level the CPU has); what can differ between CPUs is named in
//! `docs/testing.md`.

use std::sync::OnceLock;

/// Environment variable that forces the dispatch level.
pub const SIMD_ENV: &str = "WHEELFLAT_SIMD";

/// An instruction-set level of the dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// Portable scalar code.
    Scalar,
    /// x86-64-v3: AVX2 and FMA, 4 `f64` lanes.
    Avx2,
    /// x86-64-v4: AVX-512F and friends, 8 `f64` lanes.
    Avx512,
}

impl SimdLevel {
    /// The level's name as `WHEELFLAT_SIMD` spells it.
    pub fn name(self) -> &'static str {
        match self {
            SimdLevel::Scalar => "scalar",
            SimdLevel::Avx2 => "avx2",
            SimdLevel::Avx512 => "avx512",
        }
    }

    /// Parses a name of `WHEELFLAT_SIMD` (`None` for `auto`).
    fn parse(s: &str) -> Result<Option<SimdLevel>, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "" | "auto" => Ok(None),
            "scalar" => Ok(Some(SimdLevel::Scalar)),
            "avx2" => Ok(Some(SimdLevel::Avx2)),
            "avx512" => Ok(Some(SimdLevel::Avx512)),
            other => Err(format!(
                "{SIMD_ENV}={other:?} is not a dispatch level; expected one of auto, scalar, \
                 avx2, avx512"
            )),
        }
    }

    /// The pulp dispatcher of this level, if the CPU has it.
    pub fn arch(self) -> Option<pulp::Arch> {
        match self {
            SimdLevel::Scalar => Some(pulp::Arch::Scalar),
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx2 => pulp::x86::V3::try_new().map(pulp::Arch::V3),
            #[cfg(target_arch = "x86_64")]
            SimdLevel::Avx512 => pulp::x86::V4::try_new().map(pulp::Arch::V4),
            #[cfg(not(target_arch = "x86_64"))]
            _ => None,
        }
    }
}

/// The levels this CPU has, narrowest first (scalar always).
pub fn available_levels() -> Vec<SimdLevel> {
    [SimdLevel::Scalar, SimdLevel::Avx2, SimdLevel::Avx512]
        .into_iter()
        .filter(|l| l.arch().is_some())
        .collect()
}

/// The level of pulp's own choice (the widest the CPU has).
fn widest() -> SimdLevel {
    match pulp::Arch::new() {
        #[cfg(target_arch = "x86_64")]
        pulp::Arch::V4(_) => SimdLevel::Avx512,
        #[cfg(target_arch = "x86_64")]
        pulp::Arch::V3(_) => SimdLevel::Avx2,
        _ => SimdLevel::Scalar,
    }
}

/// Resolves a `WHEELFLAT_SIMD` value against this CPU.
fn resolve(value: Option<&str>) -> Result<(SimdLevel, pulp::Arch), String> {
    let level = match value {
        None => None,
        Some(v) => SimdLevel::parse(v)?,
    };
    let level = level.unwrap_or_else(widest);
    let arch = level.arch().ok_or_else(|| {
        let have: Vec<&str> = available_levels().iter().map(|l| l.name()).collect();
        format!(
            "{SIMD_ENV}={} asks for an instruction set this CPU does not have; it has: {}",
            level.name(),
            have.join(", ")
        )
    })?;
    Ok((level, arch))
}

static CONFIGURED: OnceLock<Result<(SimdLevel, pulp::Arch), String>> = OnceLock::new();

fn configured() -> &'static Result<(SimdLevel, pulp::Arch), String> {
    CONFIGURED.get_or_init(|| {
        let value = std::env::var(SIMD_ENV).ok();
        resolve(value.as_deref())
    })
}

/// The dispatch level in force, or the error of an unusable `WHEELFLAT_SIMD` (the Python module
/// checks this when it is imported, so that the error reaches the user as an exception).
pub fn configured_level() -> Result<SimdLevel, String> {
    configured().as_ref().map(|(l, _)| *l).map_err(Clone::clone)
}

/// The dispatcher of every vector kernel: the level in force.
///
/// # Panics
/// If `WHEELFLAT_SIMD` is unusable (see [`configured_level`], which the Python module checks
/// first).
#[inline]
pub fn arch() -> pulp::Arch {
    match configured() {
        Ok((_, a)) => *a,
        Err(e) => panic!("{e}"),
    }
}

/// Number of `f64` lanes of `S`.
#[inline(always)]
pub(crate) fn lanes<S: pulp::Simd>() -> usize {
    std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>()
}

/// The vector at `x[o..o + lanes]`.
#[inline(always)]
pub(crate) fn vload<S: pulp::Simd>(x: &[f64], o: usize) -> S::f64s {
    S::as_simd_f64s(&x[o..o + lanes::<S>()]).0[0]
}

/// Stores `v` at `x[o..o + lanes]`.
#[inline(always)]
pub(crate) fn vstore<S: pulp::Simd>(x: &mut [f64], o: usize, v: S::f64s) {
    S::as_mut_simd_f64s(&mut x[o..o + lanes::<S>()]).0[0] = v;
}

/// The instruction sets of the run-time dispatch that this CPU has (scalar always, then AVX2
/// and AVX-512), for the tests that check the same bits on every one.
#[cfg(test)]
pub(crate) fn dispatch_arches() -> Vec<pulp::Arch> {
    available_levels()
        .into_iter()
        .filter_map(SimdLevel::arch)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_unknown_is_an_error() {
        assert_eq!(SimdLevel::parse("AVX2"), Ok(Some(SimdLevel::Avx2)));
        assert_eq!(SimdLevel::parse(" scalar "), Ok(Some(SimdLevel::Scalar)));
        assert_eq!(SimdLevel::parse("avx512"), Ok(Some(SimdLevel::Avx512)));
        assert_eq!(SimdLevel::parse("auto"), Ok(None));
        let e = SimdLevel::parse("sse4").unwrap_err();
        assert!(e.contains("WHEELFLAT_SIMD") && e.contains("avx512"), "{e}");
        for l in available_levels() {
            assert_eq!(SimdLevel::parse(l.name()), Ok(Some(l)));
        }
    }

    #[test]
    fn resolve_picks_the_named_level_or_refuses() {
        for l in [SimdLevel::Scalar, SimdLevel::Avx2, SimdLevel::Avx512] {
            match resolve(Some(l.name())) {
                Ok((got, _)) => {
                    assert_eq!(got, l);
                    assert!(available_levels().contains(&l));
                }
                Err(e) => {
                    assert!(!available_levels().contains(&l));
                    assert!(e.contains("does not have"), "{e}");
                }
            }
        }
        assert_eq!(resolve(None).map(|r| r.0), Ok(widest()));
        assert_eq!(resolve(Some("auto")).map(|r| r.0), Ok(widest()));
    }

    /// The level in force is the one the environment of this test process names (the test
    /// script runs the suite once per level).
    #[test]
    fn level_in_force_follows_the_environment() {
        let want = std::env::var(SIMD_ENV).ok();
        let got = configured_level().expect("usable level");
        match want.as_deref().map(SimdLevel::parse) {
            Some(Ok(Some(l))) => assert_eq!(got, l),
            _ => assert_eq!(got, widest()),
        }
    }
}
