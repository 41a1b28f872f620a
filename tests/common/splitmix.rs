//! SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014): a small seeded generator for test fixtures,
//! reproducible everywhere. Included by path by the fixture modules that
//! draw (`agreement_sets`, `compare_common`, the lanes tests and bench).

// Not every test binary that includes this module uses every draw.
#![allow(dead_code)]

use diffsweep::reference::Surface;

pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1), 53 bits.
    pub fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// ± 10^u with u uniform in [lo_exp, hi_exp] (the sign from the next draw).
    pub fn signed_log(&mut self, lo_exp: f64, hi_exp: f64) -> f64 {
        let m = 10f64.powf(self.range(lo_exp, hi_exp));
        if self.next() & 1 == 0 {
            m
        } else {
            -m
        }
    }
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    pub fn surface(&mut self) -> Surface {
        Surface::ALL[self.below(Surface::ALL.len())].0
    }
    /// Roughly normal (sum of 12 uniforms − 6), scaled.
    pub fn normal(&mut self, mean: f64, sd: f64) -> f64 {
        let s: f64 = (0..12).map(|_| self.unit()).sum();
        mean + sd * (s - 6.0)
    }
    pub fn normals(&mut self, n: usize, mean: f64, sd: f64) -> Vec<f64> {
        (0..n).map(|_| self.normal(mean, sd)).collect()
    }
    /// Values rounded to `step`, so there are ties.
    pub fn rounded(&mut self, n: usize, mean: f64, sd: f64, step: f64) -> Vec<f64> {
        (0..n)
            .map(|_| (self.normal(mean, sd) / step).round() * step)
            .collect()
    }
}
