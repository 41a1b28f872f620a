//! Run-time choice of the instruction set a lane kernel is compiled for.
//!
//! A [`Kernel`]'s `run` is monomorphised inside one `#[target_feature]`
//! function per [`Level`]; everything it calls that is `#[inline(always)]`
//! (the lane types, the transcendental functions, the model's ported stages)
//! is compiled into that function with that level's instructions. One binary
//! thus uses AVX-512 where the CPU has it, AVX2 where not, and SSE2 (every
//! x86-64) otherwise, without `-C target-cpu`. On aarch64 NEON is part of the
//! base instruction set, so the kernel runs as compiled.

/// An instruction-set level a kernel can be compiled for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// The architecture's baseline (SSE2 on x86-64, NEON on aarch64, scalar elsewhere).
    Baseline,
    /// AVX2 (256-bit vectors), x86-64.
    Avx2,
    /// AVX-512 F (512-bit vectors), x86-64.
    Avx512,
}

impl Level {
    /// Its name as the benches and logs print it.
    pub fn name(self) -> &'static str {
        match self {
            Level::Baseline if cfg!(target_arch = "x86_64") => "sse2",
            Level::Baseline if cfg!(target_arch = "aarch64") => "neon",
            Level::Baseline => "baseline",
            Level::Avx2 => "avx2",
            Level::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run kernels of this level.
    pub fn is_available(self) -> bool {
        match self {
            Level::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The best level this CPU has.
    pub fn detect() -> Level {
        Self::available()
            .into_iter()
            .max()
            .unwrap_or(Level::Baseline)
    }

    /// Every level this CPU can run, lowest first.
    pub fn available() -> Vec<Level> {
        [Level::Baseline, Level::Avx2, Level::Avx512]
            .into_iter()
            .filter(|l| l.is_available())
            .collect()
    }
}

/// Work to run at a dispatch level. `run` must be `#[inline(always)]`, as
/// must everything it calls that should use the level's instructions.
pub trait Kernel {
    type Output;
    fn run(self) -> Self::Output;
}

/// Run `k` compiled for `level`.
///
/// # Panics
/// If this CPU lacks `level` ([`Level::is_available`]).
#[inline]
pub fn dispatch<K: Kernel>(level: Level, k: K) -> K::Output {
    assert!(
        level.is_available(),
        "the CPU lacks the instruction set {}",
        level.name()
    );
    match level {
        Level::Baseline => k.run(),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX2 (checked above).
        Level::Avx2 => unsafe { x86::run_avx2(k) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX-512 F (checked above).
        Level::Avx512 => unsafe { x86::run_avx512(k) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => unreachable!("only the baseline is available off x86-64"),
    }
}

/// Run the kernel of `level` among one per level (they may differ, e.g. in
/// lane width): each is compiled at its own level only.
///
/// # Panics
/// If this CPU lacks `level` ([`Level::is_available`]).
#[inline]
pub fn dispatch_per_level<O, B, A, X>(level: Level, baseline: B, avx2: A, avx512: X) -> O
where
    B: Kernel<Output = O>,
    A: Kernel<Output = O>,
    X: Kernel<Output = O>,
{
    assert!(
        level.is_available(),
        "the CPU lacks the instruction set {}",
        level.name()
    );
    match level {
        Level::Baseline => baseline.run(),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX2 (checked above).
        Level::Avx2 => unsafe { x86::run_avx2(avx2) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the CPU has AVX-512 F (checked above).
        Level::Avx512 => unsafe { x86::run_avx512(avx512) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => {
            let _ = (avx2, avx512);
            unreachable!("only the baseline is available off x86-64")
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Kernel;

    #[target_feature(enable = "avx2")]
    pub(super) fn run_avx2<K: Kernel>(k: K) -> K::Output {
        k.run()
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn run_avx512<K: Kernel>(k: K) -> K::Output {
        k.run()
    }
}
