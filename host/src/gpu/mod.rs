//! The GPU backend: the model of `diffsweep-reference` in WGSL (`shaders/`),
//! run through wgpu on Vulkan, one variant per invocation, in f32.
//!
//! - [`layout`]: the structs and constants shared with the shaders (one
//!   source of truth; the WGSL declarations are generated from it);
//! - [`shaders`]: the WGSL files, their composition and naga checks;
//! - `context`: device, pipeline, buffers and the chunk/dispatch loop;
//! - this file: adapters, options, and [`GpuBackend::simulate`], which packs
//!   variants a chunk at a time (the next chunk while the device computes
//!   this one), runs the chunks, and recovers from a lost device.
//!
//! ```no_run
//! use diffsweep::gpu::{GpuBackend, GpuOptions};
//! # let variants: Vec<diffsweep::reference::Variant> = vec![];
//! let mut gpu = GpuBackend::new(GpuOptions::default())?;
//! eprintln!("using {}", gpu.adapter());
//! let results = gpu.simulate(&variants); // same order, same VariantResult as the reference
//! # Ok::<(), diffsweep::gpu::GpuError>(())
//! ```
//!
//! Every layout, maneuver and powertrain runs on the device. Traces are
//! CPU-only: a variant that asks for one (`RunOptions::trace_decimation`) is
//! simulated by the f64 reference, as are variants with a drive cycle of more
//! samples than the device's segment search covers and variants with more
//! steps than the device's u32 step counter holds. See docs/gpu.md.

mod context;
pub mod layout;
mod pipeline;
pub mod shaders;
mod tables;

use std::fmt;
use std::time::{Duration, Instant};

use diffsweep_reference::cycle::DriveCycle;
use diffsweep_reference::{
    plausibility, simulate, Model as RefModel, Status, Variant, VariantResult, N_METRICS,
};
use rayon::prelude::*;

pub use context::{
    capacity_from_limits, loop_iterations_per_step, Pacer, LOOP_BUDGET,
    LOOP_ITERATIONS_PER_DISPATCH, MAX_NEWTON, MAX_STEPS_PER_DISPATCH,
    MAX_STEPS_PER_DISPATCH_COUPLED,
};

/// Why the GPU backend could not start or run.
#[derive(Clone, Debug, PartialEq)]
pub enum GpuError {
    /// No Vulkan adapter (or none matching the request).
    NoAdapter(String),
    /// The adapter lacks a capability the kernel needs.
    Unsupported(String),
    /// The device could not be created.
    RequestDevice(String),
    /// A shader failed naga or device validation (names the file and line).
    Shader(String),
    /// A shared struct is laid out differently in WGSL and Rust.
    Layout(Vec<String>),
    /// The device was lost or reported an error.
    DeviceLost(String),
    /// A dispatch did not finish within the timeout.
    Timeout(Duration),
    /// Variants still running after all dispatches of their chunk.
    Incomplete { unfinished: usize, of: usize },
}

impl fmt::Display for GpuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GpuError::NoAdapter(m) => write!(
                f,
                "no GPU adapter: {m}; install a Vulkan driver (e.g. `apt-get install mesa-vulkan-drivers libvulkan1` \
                 for the software one) or use --backend cpu"
            ),
            GpuError::Unsupported(m) => write!(f, "GPU adapter unsupported: {m}"),
            GpuError::RequestDevice(m) => write!(f, "could not open the GPU device: {m}"),
            GpuError::Shader(m) => write!(f, "shader error: {m}"),
            GpuError::Layout(p) => write!(
                f,
                "shared struct layout differs between WGSL and Rust: {}",
                p.join("; ")
            ),
            GpuError::DeviceLost(m) => write!(f, "GPU device lost: {m}"),
            GpuError::Timeout(d) => write!(f, "GPU dispatch did not finish within {d:?}"),
            GpuError::Incomplete { unfinished, of } => write!(
                f,
                "{unfinished} of {of} variants unfinished after their dispatches (a shader loop stopped early?)"
            ),
        }
    }
}

impl std::error::Error for GpuError {}

/// An adapter as `diffsweep devices` lists it.
#[derive(Clone, Debug, PartialEq)]
pub struct AdapterSummary {
    pub name: String,
    /// `DiscreteGpu`, `IntegratedGpu`, `VirtualGpu`, `Cpu` or `Other`.
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    /// Always `Vulkan` (the only backend enabled).
    pub backend: String,
    pub vendor: u32,
    pub device: u32,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_compute_workgroups_per_dimension: u32,
    pub max_compute_invocations_per_workgroup: u32,
    /// Whether this is a software rasteriser (e.g. Mesa's lavapipe/llvmpipe).
    pub software: bool,
}

impl AdapterSummary {
    fn new(a: &wgpu::Adapter) -> Self {
        let i = a.get_info();
        let l = a.limits();
        AdapterSummary {
            name: i.name.clone(),
            device_type: format!("{:?}", i.device_type),
            driver: i.driver.clone(),
            driver_info: i.driver_info.clone(),
            backend: format!("{:?}", i.backend),
            vendor: i.vendor,
            device: i.device,
            max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
            max_buffer_size: l.max_buffer_size,
            max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
            max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            software: i.device_type == wgpu::DeviceType::Cpu,
        }
    }

    /// Variants per chunk this adapter's limits allow (before `GpuOptions::max_chunk`).
    pub fn chunk_capacity(&self) -> usize {
        let l = wgpu::Limits {
            max_storage_buffer_binding_size: self.max_storage_buffer_binding_size,
            max_buffer_size: self.max_buffer_size,
            max_compute_workgroups_per_dimension: self.max_compute_workgroups_per_dimension,
            ..wgpu::Limits::default()
        };
        capacity_from_limits(&l, usize::MAX)
    }
}

impl fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}, {}, driver {} {})",
            self.name, self.device_type, self.backend, self.driver, self.driver_info
        )
    }
}

fn instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    // Vulkan only: with the GL backend compiled out, a missing Vulkan driver
    // is an error instead of a silent fall-back to GL on llvmpipe.
    desc.backends = wgpu::Backends::VULKAN;
    wgpu::Instance::new(desc)
}

fn rank(t: wgpu::DeviceType) -> u8 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// Every Vulkan adapter, best first (discrete, integrated, virtual, software).
pub fn list_adapters() -> Vec<AdapterSummary> {
    let inst = instance();
    let mut v: Vec<wgpu::Adapter> =
        pollster::block_on(inst.enumerate_adapters(wgpu::Backends::VULKAN));
    v.sort_by_key(|a| rank(a.get_info().device_type));
    v.iter().map(AdapterSummary::new).collect()
}

/// Test-only fault injection (not part of the stable API).
#[doc(hidden)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FaultInjection {
    /// Destroy the device after this many chunks have completed (a real device loss).
    pub lose_device_after_chunks: Option<usize>,
    /// After a loss, pretend no fresh device can be opened (forces the CPU fallback).
    pub no_fresh_device: bool,
}

/// How the GPU backend chooses its adapter and paces its work.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuOptions {
    /// Use the first adapter whose name contains this (case-insensitive);
    /// None: the best one (discrete, integrated, virtual, software).
    pub adapter: Option<String>,
    /// Accept software adapters such as lavapipe (`--backend gpu` and tests:
    /// yes; `--backend auto`: no, it should mean a real GPU).
    pub allow_software: bool,
    /// Most variants per chunk (the adapter's limits may allow fewer).
    pub max_chunk: usize,
    /// Upper bound on steps per dispatch. The default keeps every dispatch
    /// below half of lavapipe's loop budget; larger values are for experiments.
    pub max_steps_per_dispatch: u32,
    /// Time a single dispatch should not exceed (a desktop watchdog resets the
    /// GPU after about 2 s); the steps per dispatch adapt to stay near half of it.
    pub dispatch_budget: Duration,
    /// The same on a software adapter (lavapipe), which has no watchdog but a
    /// fixed cost per dispatch of the order of a microsecond per variant
    /// (loading and storing each variant's model, state and accumulator):
    /// at 10⁵ variants the 200 ms budget left ~2 steps per dispatch and ran
    /// 3.8× slower than this one (`gpu_throughput -- --budget-ms`).
    pub software_dispatch_budget: Duration,
    /// A dispatch (or readback) that takes longer is treated as a lost device.
    pub dispatch_timeout: Duration,
    /// Fresh devices to try after a loss before the rest goes to the CPU.
    pub device_retries: u32,
    /// Print warnings to stderr as they happen (they are kept in any case).
    pub print_warnings: bool,
    #[doc(hidden)]
    pub fault: FaultInjection,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            adapter: None,
            allow_software: true,
            max_chunk: 1 << 18,
            max_steps_per_dispatch: MAX_STEPS_PER_DISPATCH,
            dispatch_budget: Duration::from_millis(200),
            software_dispatch_budget: Duration::from_secs(2),
            dispatch_timeout: Duration::from_secs(60),
            device_retries: 1,
            print_warnings: true,
            fault: FaultInjection::default(),
        }
    }
}

/// What the last [`GpuBackend::simulate`] call did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RunReport {
    /// Variants whose results came from the device.
    pub on_gpu: usize,
    /// Variants run by the CPU reference (traces, more steps than the device's
    /// step counter holds, drive cycles longer than its segment search,
    /// fallback after a failure).
    pub on_cpu: usize,
    /// Of those, variants that fell back because the device failed.
    pub fallback: usize,
    /// Variants rejected before simulating.
    pub invalid: usize,
    pub chunks: usize,
    pub dispatches: usize,
    /// Largest steps per dispatch used.
    pub max_steps_per_dispatch: u32,
    /// Longest single dispatch (wall time, microseconds).
    pub longest_dispatch_us: u64,
    /// Fresh devices opened after a failure.
    pub device_resets: u32,
    /// Host time (microseconds) deriving and packing the models, states and
    /// accumulators (all cores), summed over the windows; every window but
    /// the first is packed while the device computes the one before.
    pub prepare_us: u64,
    /// Upload and dispatches, to the device going idle.
    pub compute_us: u64,
    /// Outcome readback: copy, map, copy out.
    pub readback_us: u64,
    /// Outcomes turned into results (all cores).
    pub finish_us: u64,
    /// Variants run by the CPU reference.
    pub cpu_us: u64,
}

/// The GPU backend: an adapter, and a device context reused across chunks
/// until it fails.
pub struct GpuBackend {
    instance: wgpu::Instance,
    adapter: wgpu::Adapter,
    info: AdapterSummary,
    ctx: Option<context::Context>,
    opts: GpuOptions,
    warnings: Vec<String>,
    report: RunReport,
    chunks_total: usize,
}

type GpuPlan = (
    layout::Model,
    layout::State,
    layout::Accumulator,
    Option<&'static DriveCycle>,
    diffsweep_reference::maps::ComponentMaps,
);

/// The models of a chunk with their `cycle_offset` set, and the chunk's
/// cycle buffer: each distinct cycle (by address: cycles are interned) once.
fn chunk_cycles(chunk: &[GpuPlan]) -> (Vec<layout::Model>, Vec<f32>) {
    let mut table: Vec<(*const DriveCycle, u32)> = Vec::new();
    let mut samples: Vec<f32> = Vec::new();
    let models = chunk
        .iter()
        .map(|p| {
            let mut m = p.0;
            if let Some(c) = p.3 {
                let key: *const DriveCycle = c;
                let offset = match table.iter().find(|e| e.0 == key) {
                    Some(e) => e.1,
                    None => {
                        let offset = (samples.len() / 2) as u32;
                        samples.extend(layout::pack_cycle(c));
                        table.push((key, offset));
                        offset
                    }
                };
                m.cycle_offset = offset;
            }
            m
        })
        .collect();
    (models, samples)
}

/// What to do with one variant.
enum Plan {
    /// Packed for the device, with its drive cycle (if any).
    Gpu(Box<GpuPlan>),
    /// Run on the CPU reference, for this reason.
    Cpu(&'static str),
    Done(Box<VariantResult>),
}

fn pick_adapter(
    inst: &wgpu::Instance,
    opts: &GpuOptions,
) -> Result<(wgpu::Adapter, AdapterSummary), GpuError> {
    let mut all: Vec<wgpu::Adapter> =
        pollster::block_on(inst.enumerate_adapters(wgpu::Backends::VULKAN));
    if all.is_empty() {
        return Err(GpuError::NoAdapter(
            "wgpu found no Vulkan adapter (no Vulkan loader or driver installed?)".into(),
        ));
    }
    all.sort_by_key(|a| rank(a.get_info().device_type));
    let names: Vec<String> = all
        .iter()
        .map(|a| AdapterSummary::new(a).to_string())
        .collect();
    let chosen = all.into_iter().find(|a| {
        let s = AdapterSummary::new(a);
        let name_ok = opts
            .adapter
            .as_ref()
            .is_none_or(|want| s.name.to_lowercase().contains(&want.to_lowercase()));
        name_ok && (opts.allow_software || !s.software)
    });
    match chosen {
        Some(a) => {
            let s = AdapterSummary::new(&a);
            Ok((a, s))
        }
        None => Err(GpuError::NoAdapter(format!(
            "none of the Vulkan adapters [{}] matches{}{}",
            names.join("; "),
            opts.adapter
                .as_ref()
                .map(|n| format!(" the name `{n}`"))
                .unwrap_or_default(),
            if opts.allow_software {
                ""
            } else {
                " (software adapters excluded)"
            }
        ))),
    }
}

impl GpuBackend {
    /// Choose an adapter, open a device, compile the kernel (after checking
    /// the shaders and the shared layouts with naga).
    pub fn new(opts: GpuOptions) -> Result<Self, GpuError> {
        let instance = instance();
        let (adapter, info) = pick_adapter(&instance, &opts)?;
        let ctx = context::Context::new(&adapter, &info, &opts)?;
        Ok(GpuBackend {
            instance,
            adapter,
            info,
            ctx: Some(ctx),
            opts,
            warnings: Vec::new(),
            report: RunReport::default(),
            chunks_total: 0,
        })
    }

    /// The adapter in use.
    pub fn adapter(&self) -> &AdapterSummary {
        &self.info
    }

    /// Variants per chunk (from the device's limits and `max_chunk`).
    pub fn chunk_capacity(&self) -> usize {
        self.ctx
            .as_ref()
            .map_or_else(|| self.opts.max_chunk.max(1), |c| c.capacity)
    }

    /// Warnings since the last call (device losses, fallbacks, CPU-only variants).
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// What the last `simulate` did.
    pub fn last_report(&self) -> &RunReport {
        &self.report
    }

    fn warn(&mut self, msg: String) {
        if self.opts.print_warnings {
            eprintln!("warning: {msg}");
        }
        self.warnings.push(msg);
    }

    /// Run the device-bound variants of one window (`gpu_idx`, packed in
    /// `packed`), filling their result slots; a chunk that did not finish
    /// goes to `cpu_idx`. Where the device fails and no fresh one can be
    /// had, returns the variants it did not run (the rest of the window).
    fn run_window<'a>(
        &mut self,
        variants: &[Variant],
        gpu_idx: &'a [usize],
        packed: &[GpuPlan],
        results: &mut [Option<VariantResult>],
        cpu_idx: &mut Vec<usize>,
        resets_left: &mut u32,
    ) -> &'a [usize] {
        let mut start = 0usize;
        while start < gpu_idx.len() {
            if self.ctx.is_none() {
                let attempt = if *resets_left == 0 {
                    Err(GpuError::DeviceLost("no device retries left".into()))
                } else {
                    *resets_left -= 1;
                    self.report.device_resets += 1;
                    self.fresh_context()
                };
                if let Err(e) = attempt {
                    self.warn(format!("no fresh GPU device ({e})"));
                    return &gpu_idx[start..];
                }
            }
            let ctx = self.ctx.as_mut().expect("context exists");
            let end = (start + ctx.capacity).min(gpu_idx.len());
            let chunk = &packed[start..end];
            let (mut models, cycles) = chunk_cycles(chunk);
            let maps: Vec<_> = chunk.iter().map(|p| p.4).collect();
            let user_tables = tables::chunk_tables(&mut models, &maps);
            let states: Vec<layout::State> = chunk.iter().map(|p| p.1).collect();
            let accs: Vec<layout::Accumulator> = chunk.iter().map(|p| p.2).collect();
            let input = context::Chunk {
                models: &models,
                states: &states,
                accumulators: &accs,
                cycles: &cycles,
                tables: &user_tables,
            };
            match ctx.run_chunk(&input) {
                Ok((outcomes, stats)) => {
                    let t_finish = Instant::now();
                    let idx = &gpu_idx[start..end];
                    let unpacked: Vec<VariantResult> = outcomes
                        .par_iter()
                        .zip(idx)
                        .map(|(o, &i)| unpack(o, &variants[i]))
                        .collect();
                    for (r, &i) in unpacked.into_iter().zip(idx) {
                        let slot = &mut results[i];
                        assert!(slot.is_none(), "variant {i} simulated twice");
                        *slot = Some(r);
                    }
                    self.report.finish_us += t_finish.elapsed().as_micros() as u64;
                    self.report.compute_us += stats.compute.as_micros() as u64;
                    self.report.readback_us += stats.readback.as_micros() as u64;
                    self.report.on_gpu += end - start;
                    self.report.chunks += 1;
                    self.report.dispatches += stats.dispatches as usize;
                    self.report.max_steps_per_dispatch = self
                        .report
                        .max_steps_per_dispatch
                        .max(stats.max_steps_per_dispatch);
                    self.report.longest_dispatch_us = self
                        .report
                        .longest_dispatch_us
                        .max(stats.longest_dispatch.as_micros() as u64);
                    self.chunks_total += 1;
                    start = end;
                    if self.opts.fault.lose_device_after_chunks == Some(self.chunks_total) {
                        ctx.destroy();
                    }
                }
                Err(GpuError::Incomplete { unfinished, of }) => {
                    // Deterministic: a fresh device would do the same. Run the chunk on the CPU.
                    self.warn(format!(
                        "{unfinished} of {of} variants did not finish on the GPU; the chunk is re-run on the CPU reference"
                    ));
                    cpu_idx.extend_from_slice(&gpu_idx[start..end]);
                    self.report.fallback += end - start;
                    start = end;
                }
                Err(e) => {
                    self.warn(format!(
                        "GPU failed on a chunk of {} variants ({e}); {} finished variant(s) kept, the chunk is re-run",
                        end - start,
                        self.report.on_gpu,
                    ));
                    self.ctx = None;
                }
            }
        }
        &gpu_idx[gpu_idx.len()..]
    }

    fn fresh_context(&mut self) -> Result<(), GpuError> {
        if self.opts.fault.no_fresh_device {
            return Err(GpuError::RequestDevice(
                "fresh device refused (fault injection)".into(),
            ));
        }
        // A lost device may have taken its adapter with it: ask again.
        let (adapter, info) = pick_adapter(&self.instance, &self.opts)?;
        let ctx = context::Context::new(&adapter, &info, &self.opts)?;
        self.adapter = adapter;
        self.info = info;
        self.ctx = Some(ctx);
        Ok(())
    }

    /// Simulate every variant; result `i` belongs to variant `i` (same
    /// `VariantResult` as the reference: status, metrics in METRICS order,
    /// steps; no trace). Never fails: where the device fails, the rest is run
    /// on a fresh device, else on the CPU reference, with a warning.
    pub fn simulate(&mut self, variants: &[Variant]) -> Vec<VariantResult> {
        self.report = RunReport::default();
        let n = variants.len();
        let mut results: Vec<Option<VariantResult>> = vec![None; n];
        let mut cpu_idx = Vec::new();
        let mut cpu_reasons: std::collections::BTreeMap<&'static str, usize> = Default::default();
        // Variants are derived and packed a window (one device chunk) at a
        // time, the next window on all cores while the device computes this
        // one: host memory for packed models stays at one or two chunks, and
        // the device does not wait for the packing of the whole call.
        let window = self.chunk_capacity().max(1);
        let prepare = |lo: usize| -> (Vec<Plan>, Duration) {
            let t = Instant::now();
            let hi = (lo + window).min(n);
            let plans = variants[lo..hi].par_iter().map(plan).collect();
            (plans, t.elapsed())
        };
        let mut resets_left = self.opts.device_retries;
        // Variants bound for the device that it could not run (no fresh device).
        let mut failed: Vec<usize> = Vec::new();
        let mut next = (n > 0).then(|| prepare(0));
        let mut lo = 0usize;
        while let Some((plans, took)) = next.take() {
            self.report.prepare_us += took.as_micros() as u64;
            let hi = lo + plans.len();
            let mut gpu_idx = Vec::new();
            let mut packed = Vec::new();
            for (k, p) in plans.into_iter().enumerate() {
                let i = lo + k;
                match p {
                    Plan::Done(r) => {
                        self.report.invalid += 1;
                        results[i] = Some(*r);
                    }
                    Plan::Cpu(why) => {
                        *cpu_reasons.entry(why).or_default() += 1;
                        cpu_idx.push(i);
                    }
                    Plan::Gpu(p) => {
                        gpu_idx.push(i);
                        packed.push(*p);
                    }
                }
            }
            let prepare = &prepare;
            next = std::thread::scope(|scope| {
                let following = (hi < n).then(|| scope.spawn(move || prepare(hi)));
                if failed.is_empty() {
                    let rest = self.run_window(
                        variants,
                        &gpu_idx,
                        &packed,
                        &mut results,
                        &mut cpu_idx,
                        &mut resets_left,
                    );
                    failed.extend_from_slice(rest);
                } else {
                    failed.extend_from_slice(&gpu_idx);
                }
                following.map(|h| h.join().expect("the packing thread panicked"))
            });
            lo = hi;
        }
        for (why, count) in cpu_reasons {
            self.warn(format!(
                "{count} variant(s) with {why} run on the CPU reference (f64)"
            ));
        }
        if !failed.is_empty() {
            self.warn(format!(
                "{} variant(s) re-run on the CPU reference (f64) after the GPU failed",
                failed.len()
            ));
            self.report.fallback += failed.len();
            cpu_idx.extend_from_slice(&failed);
        }
        if !cpu_idx.is_empty() {
            let t_cpu = Instant::now();
            let cpu: Vec<(usize, VariantResult)> = cpu_idx
                .par_iter()
                .map(|&i| {
                    let v = &variants[i];
                    (i, simulate::<f64>(&v.params, &v.config, &v.options))
                })
                .collect();
            self.report.on_cpu += cpu.len();
            self.report.cpu_us = t_cpu.elapsed().as_micros() as u64;
            for (i, r) in cpu {
                let slot = &mut results[i];
                assert!(slot.is_none(), "variant {i} simulated twice");
                *slot = Some(r);
            }
        }
        results
            .into_iter()
            .enumerate()
            .map(|(i, r)| r.unwrap_or_else(|| panic!("variant {i} was not simulated")))
            .collect()
    }
}

/// Why a variant with a very long drive cycle runs on the CPU.
const CPU_LONG_CYCLE: &str =
    "a drive cycle of more samples than the GPU's segment search covers (layout::MAX_CYCLE_SAMPLES)";

fn plan(v: &Variant) -> Plan {
    let m = match RefModel::<f32>::new(&v.params, &v.config) {
        Ok(m) => m,
        Err(e) => {
            return Plan::Done(Box::new(VariantResult {
                status: Status::Invalid,
                metrics: [f64::NAN; N_METRICS],
                message: Some(e.to_string()),
                steps: 0,
                trace: None,
            }))
        }
    };
    if v.options.trace_decimation.is_some() {
        return Plan::Cpu("a trace (traces are CPU-only)");
    }
    match layout::pack_model(&m) {
        Ok(pm) => Plan::Gpu(Box::new((
            pm,
            layout::pack_state(&m),
            layout::pack_accumulator(&m),
            if m.drive_cycle { m.driver.cycle } else { None },
            m.pt.maps,
        ))),
        Err(layout::PackError::TooManySteps(_)) => {
            Plan::Cpu("more steps than the device's u32 step counter")
        }
        Err(layout::PackError::CycleTooLong(_)) => Plan::Cpu(CPU_LONG_CYCLE),
    }
}

fn unpack(o: &layout::Outcome, v: &Variant) -> VariantResult {
    if o.status == layout::STATUS_OK {
        let mut r = VariantResult {
            status: Status::Ok,
            metrics: o.metrics.map(f64::from),
            message: None,
            steps: u64::from(o.steps),
            trace: None,
        };
        // The same plausibility rules as the reference's `simulate`.
        plausibility::classify(&v.params, &v.config, &mut r);
        r
    } else {
        // The reference reports the start time of the step that diverged.
        let t = (u64::from(o.steps).saturating_sub(1)) as f64 * v.params.sim.dt_s;
        VariantResult {
            status: Status::Diverged,
            metrics: [f64::NAN; N_METRICS],
            message: Some(format!("state left its bounds at t = {t:.4} s")),
            steps: u64::from(o.steps),
            trace: None,
        }
    }
}

impl crate::backend::Backend for GpuBackend {
    fn name(&self) -> &'static str {
        "gpu"
    }

    fn device(&self) -> String {
        self.info.to_string()
    }

    fn run(&mut self, variants: &[Variant]) -> anyhow::Result<Vec<VariantResult>> {
        tables::check_limits(variants)?;
        Ok(self.simulate(variants))
    }

    fn preferred_chunk(&self) -> usize {
        self.chunk_capacity()
    }
}
