//! Backends: what simulates a chunk of variants. The runner hands each
//! backend chunks of [`Variant`]s and writes what comes back, so a backend only
//! has to turn a slice of variants into the same number of results, in order.
//! The CPU backend runs the model on SIMD lanes (`lanes::backend`: f64, or
//! f32 with `--backend cpu-f32`), or the scalar f64 oracle itself
//! (`--backend reference`), on a rayon pool; the GPU backend
//! (`crate::gpu::GpuBackend`, WGSL through wgpu) is the other implementation.

use anyhow::{bail, Result};
use diffsweep_reference::lanes::backend::{simulate_lanes, simulate_lanes_f32};
use diffsweep_reference::{simulate_batch, Variant, VariantResult};

/// Something that simulates variants.
pub trait Backend {
    /// The name recorded in the results (`diffsweep.backend`).
    fn name(&self) -> &'static str;
    /// The device, in words (`diffsweep.device`).
    fn device(&self) -> String;
    /// Simulate `variants`; the result `i` belongs to variant `i`. A variant
    /// that fails numerically comes back with status `diverged` or `invalid`;
    /// an `Err` means the backend itself failed and the run stops.
    fn run(&mut self, variants: &[Variant]) -> Result<Vec<VariantResult>>;
    /// A good number of variants per call (enough to keep every worker busy).
    fn preferred_chunk(&self) -> usize;
}

/// The `--backend` choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    /// A hardware GPU adapter when there is one, else the CPU (says which).
    Auto,
    /// The model on the CPU over SIMD lanes (f64), in parallel.
    Cpu,
    /// The model on the CPU over f32 SIMD lanes (twice as many per
    /// instruction), in parallel: agrees with the oracle to the GPU's
    /// tolerances, not to 1e-9.
    CpuF32,
    /// The scalar f64 oracle on the CPU, in parallel: the model the lanes and
    /// the GPU are tested against, one variant at a time.
    Reference,
    /// The WGSL compute backend on the best Vulkan adapter (software ones included).
    Gpu,
}

/// What the CPU backend runs the model on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum CpuKind {
    /// f64 SIMD lanes (`cpu`).
    Lanes,
    /// f32 SIMD lanes (`cpu-f32`).
    LanesF32,
    /// The scalar f64 oracle (`reference`).
    Reference,
}

/// The names the CPU backends record (`diffsweep.backend`).
pub const CPU_BACKEND_NAMES: [&str; 3] = ["cpu", "cpu-f32", "reference"];

/// Whether a recorded backend name is one of the CPU's.
pub fn is_cpu_backend(name: &str) -> bool {
    CPU_BACKEND_NAMES.contains(&name)
}

/// The model on a dedicated rayon pool: over SIMD lanes (f64 or f32), or the
/// scalar oracle.
pub struct CpuBackend {
    pool: rayon::ThreadPool,
    threads: usize,
    kind: CpuKind,
}

impl CpuBackend {
    /// The f64 lane backend; `threads`: worker count (None: one per logical CPU).
    pub fn new(threads: Option<usize>) -> Result<Self> {
        Self::of_kind(threads, CpuKind::Lanes)
    }

    /// The f32 lane backend (`--backend cpu-f32`).
    pub fn f32_lanes(threads: Option<usize>) -> Result<Self> {
        Self::of_kind(threads, CpuKind::LanesF32)
    }

    /// The scalar oracle (`--backend reference`).
    pub fn reference(threads: Option<usize>) -> Result<Self> {
        Self::of_kind(threads, CpuKind::Reference)
    }

    fn of_kind(threads: Option<usize>, kind: CpuKind) -> Result<Self> {
        let threads = match threads {
            Some(0) => bail!("--threads must be at least 1"),
            Some(n) => n,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .thread_name(|i| format!("diffsweep-cpu-{i}"))
            .build()?;
        Ok(CpuBackend {
            pool,
            threads,
            kind,
        })
    }

    pub fn threads(&self) -> usize {
        self.threads
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> &'static str {
        match self.kind {
            CpuKind::Lanes => CPU_BACKEND_NAMES[0],
            CpuKind::LanesF32 => CPU_BACKEND_NAMES[1],
            CpuKind::Reference => CPU_BACKEND_NAMES[2],
        }
    }

    fn device(&self) -> String {
        crate::output::cpu_device()
    }

    fn run(&mut self, variants: &[Variant]) -> Result<Vec<VariantResult>> {
        let simulate = match self.kind {
            CpuKind::Lanes => simulate_lanes,
            CpuKind::LanesF32 => simulate_lanes_f32,
            CpuKind::Reference => simulate_batch,
        };
        Ok(self.pool.install(|| simulate(variants)))
    }

    /// The lanes group a chunk's variants by their discrete settings: a
    /// larger chunk fills more lanes of each group.
    fn preferred_chunk(&self) -> usize {
        if self.kind != CpuKind::Reference {
            (self.threads * 128).clamp(512, 16384)
        } else {
            (self.threads * 64).clamp(256, 8192)
        }
    }
}

crate::message_error!(
    /// The error of a backend that cannot be had on this machine (no adapter).
    BackendUnavailable
);

/// The backend for a `--backend` choice, with a note for the user when
/// `auto` had to pick.
pub fn select(
    choice: BackendChoice,
    threads: Option<usize>,
) -> Result<(Box<dyn Backend>, Option<String>)> {
    use crate::gpu::{GpuBackend, GpuOptions};
    match choice {
        BackendChoice::Cpu => Ok((Box::new(CpuBackend::new(threads)?), None)),
        BackendChoice::CpuF32 => Ok((Box::new(CpuBackend::f32_lanes(threads)?), None)),
        BackendChoice::Reference => Ok((Box::new(CpuBackend::reference(threads)?), None)),
        BackendChoice::Auto => {
            let opts = GpuOptions {
                allow_software: false,
                ..GpuOptions::default()
            };
            match GpuBackend::new(opts) {
                Ok(gpu) => {
                    let note = format!("backend auto: using gpu {}", gpu.adapter());
                    Ok((Box::new(gpu), Some(note)))
                }
                Err(e) => {
                    let cpu = CpuBackend::new(threads)?;
                    let note = format!(
                        "backend auto: using cpu ({} threads), no hardware GPU: {e}",
                        cpu.threads()
                    );
                    Ok((Box::new(cpu), Some(note)))
                }
            }
        }
        BackendChoice::Gpu => match GpuBackend::new(GpuOptions::default()) {
            Ok(gpu) => {
                let note = format!("backend gpu: {}", gpu.adapter());
                Ok((Box::new(gpu), Some(note)))
            }
            Err(e) => Err(BackendUnavailable(format!(
                "--backend gpu: no usable GPU adapter: {e}; use --backend cpu (or auto)"
            ))
            .into()),
        },
    }
}
