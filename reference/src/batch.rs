//! Many variants in parallel on the CPU (rayon). Each variant is independent,
//! so results are identical whatever the thread count.

use rayon::prelude::*;

use crate::config::Config;
use crate::params::Params;
use crate::sim::{simulate, RunOptions, VariantResult};

/// One variant to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct Variant {
    pub params: Params,
    pub config: Config,
    pub options: RunOptions,
}

/// Simulate every variant (f64), in parallel on the current rayon pool.
pub fn simulate_batch(variants: &[Variant]) -> Vec<VariantResult> {
    variants
        .par_iter()
        .map(|v| simulate::<f64>(&v.params, &v.config, &v.options))
        .collect()
}

/// Simulate on a dedicated pool of `threads` threads.
pub fn simulate_batch_with_threads(variants: &[Variant], threads: usize) -> Vec<VariantResult> {
    match rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
    {
        Ok(pool) => pool.install(|| simulate_batch(variants)),
        Err(_) => simulate_batch(variants),
    }
}
