//! Fixed-order four-lane loops: reductions split over four interleaved accumulators (no
//! floating-point add-latency chain, and vectorisable) and combined in one fixed order, so that
//! the result has the same bits on every run, thread count and instruction set.

/// Calls `f(lane, j)` for every `j < n` in order: lane `j % 4` in the whole groups of four, lane
/// 0 for the tail. Accumulating per lane gives four independent chains (no add-latency chain)
/// combined in a fixed order by the caller: the same bits on every run.
#[inline(always)]
pub(crate) fn for_lanes(n: usize, mut f: impl FnMut(usize, usize)) {
    let mut j = 0;
    while j + 4 <= n {
        for l in 0..4 {
            f(l, j + l);
        }
        j += 4;
    }
    while j < n {
        f(0, j);
        j += 1;
    }
}

/// `K` sums of `f(j)` over `j < n` in four interleaved lanes, combined in a fixed order: the same
/// bits on every run and thread count, without the latency chain of one running sum (the loops of
/// an iteration are otherwise bound by floating-point add latency).
#[inline(always)]
pub(crate) fn sums<const K: usize>(n: usize, mut f: impl FnMut(usize) -> [f64; K]) -> [f64; K] {
    let mut acc = [[0.0; K]; 4];
    for_lanes(n, |l, j| {
        let v = f(j);
        for k in 0..K {
            acc[l][k] += v[k];
        }
    });
    let mut out = [0.0; K];
    for (k, o) in out.iter_mut().enumerate() {
        *o = (acc[0][k] + acc[1][k]) + (acc[2][k] + acc[3][k]);
    }
    out
}
