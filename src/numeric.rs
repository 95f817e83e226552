//! Small numeric helpers shared by the stages.

use rayon::prelude::*;

/// `Σ f(i)` for `i in 0..n`, in parallel but over fixed blocks added in order, so the result is
/// the same bit for bit however the work is scheduled.
pub fn ordered_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    const BLOCK: usize = 1 << 14;
    let blocks: Vec<f64> = (0..n.div_ceil(BLOCK))
        .into_par_iter()
        .map(|b| (b * BLOCK..((b + 1) * BLOCK).min(n)).map(&f).sum())
        .collect();
    blocks.iter().sum()
}
