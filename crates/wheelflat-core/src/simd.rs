//! Small helpers of the explicit-vector kernels (pulp's run-time dispatch): the lane count of
//! an instruction set and unaligned whole-vector loads and stores on `f64` slices.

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
    let mut arches = vec![pulp::Arch::Scalar];
    #[cfg(target_arch = "x86_64")]
    {
        if let Some(v3) = pulp::x86::V3::try_new() {
            arches.push(pulp::Arch::V3(v3));
        }
        if let Some(v4) = pulp::x86::V4::try_new() {
            arches.push(pulp::Arch::V4(v4));
        }
    }
    arches
}
