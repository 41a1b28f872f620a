//! The wgpu context: one device, queue, pipeline and set of buffers, reused
//! for every chunk until it fails.
//!
//! A chunk is uploaded once (models, initial states and accumulators), then
//! advanced by a series of dispatches of at most [`MAX_STEPS_PER_DISPATCH`]
//! steps with the state kept in storage buffers, and its outcomes read back at
//! the end. The steps per dispatch adapt to the measured time so that no
//! dispatch runs longer than the time budget (a desktop GPU's watchdog resets
//! the device after about two seconds).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::layout::{self, Accumulator, Dispatch, Model, Outcome, State, WORKGROUP_SIZE};
use super::pipeline::Pipelines;
use super::{shaders, AdapterSummary, GpuError};
use diffsweep_reference::road::ROUGH_BANDS;

/// Mesa's lavapipe (22.x) stops a shader invocation after this many loop
/// iterations, all loops together, silently: no error, no device loss, just an
/// early exit (found in a trial with Mesa 22.3.6).
pub const LOOP_BUDGET: u32 = 65_535;

/// Loop iterations one step of `shaders/step.wgsl` can take, counting each
/// executed loop's final (exiting) test as one more iteration:
/// - the step loop of the entry point: 1;
/// - wheel loops of 4 in the step's stages (`normal_loads`, `slips`, `tires`,
///   the traction-control cut, `wheel_update`, `quarter_cars`) and metrics
///   (peaks): 7 × (4 + 1);
/// - the patch scan, per wheel: 4 × (`n_patches` + 1);
/// - the roughness bands under each wheel (quarter cars on a rough road;
///   their wheel loop `ride_loads` replaces `normal_loads`'):
///   4 × (`ROUGH_BANDS` + 1);
/// - Newton: (`newton` + 1) outer, each with a wheel loop of 4 + 1;
/// - only where the layout has a coupling element (`coupled`):
///   - the torque passes of torque-dependent capacities: `TORQUE_PASSES` + 1;
///   - the active-set iteration of `active_set`, `ACTIVE_SET_ITERATIONS` + 1,
///     run at most twice (two attempts) in each call of `finish_driveline`:
///     the first solve, the traction control's re-solve, one per Newton
///     iteration and one per torque pass, 2 + `newton` + `TORQUE_PASSES` calls.
///
/// The 4×4 and 3×3 solves and the loops over the three places are written out,
/// and so are the powertrain's table lookups (motor map, BSFC map, OCV curve:
/// sums of comparisons) and the drive cycle's segment search (16 halvings), so
/// the powertrain and drive-cycle port adds no loop.
pub const fn loop_iterations_per_step(newton: u32, n_patches: u32, coupled: bool) -> u32 {
    let open =
        1 + 7 * 5 + 4 * (n_patches + 1) + 4 * (ROUGH_BANDS as u32 + 1) + (newton + 1) + newton * 5;
    if coupled {
        let solves = 2 + newton + layout::TORQUE_PASSES;
        open + (layout::TORQUE_PASSES + 1) + solves * 2 * (layout::ACTIVE_SET_ITERATIONS + 1)
    } else {
        open
    }
}

/// Newton iterations allowed by the parameter table (`sim.newton_iterations` ≤ 8).
pub const MAX_NEWTON: u32 = 8;

/// Loop iterations of the entry point outside the steps, at most once per
/// dispatch: the NaN fill of a diverged variant's metrics, or the finish over
/// the metric table of one that finished (never both).
pub const LOOP_ITERATIONS_PER_DISPATCH: u32 = diffsweep_reference::N_METRICS as u32 + 1;

/// Steps per dispatch such that even the worst step of an all-open layout (8
/// patches, 8 Newton iterations) uses at most half of the loop budget: the
/// other half is margin for loops a compiler might add or count differently.
pub const MAX_STEPS_PER_DISPATCH: u32 = (LOOP_BUDGET / 2 - LOOP_ITERATIONS_PER_DISPATCH)
    / loop_iterations_per_step(MAX_NEWTON, diffsweep_reference::MAX_PATCHES as u32, false);

/// The same for a chunk holding a layout with a coupling element (every
/// friction solve at its iteration limit, both attempts): `run_chunk` caps
/// such a chunk's steps per dispatch at this.
pub const MAX_STEPS_PER_DISPATCH_COUPLED: u32 = (LOOP_BUDGET / 2 - LOOP_ITERATIONS_PER_DISPATCH)
    / loop_iterations_per_step(MAX_NEWTON, diffsweep_reference::MAX_PATCHES as u32, true);

/// The steps-per-dispatch controller: keeps each dispatch near a fraction of
/// the time budget, never above the loop-budget cap.
#[derive(Clone, Copy, Debug)]
pub struct Pacer {
    pub steps: u32,
    pub cap: u32,
    pub budget: Duration,
    /// Variants of the chunk the step count was measured on.
    pub variants: usize,
}

impl Pacer {
    pub fn new(cap: u32, budget: Duration) -> Self {
        // Start small: the first dispatch measures the device.
        Pacer {
            steps: cap.min(8),
            cap,
            budget,
            variants: 0,
        }
    }

    /// A chunk of `variants` begins: a step count measured on fewer
    /// variants is scaled down in proportion (a dispatch's time grows with
    /// the variants once the device is full), so a large chunk after a small
    /// one does not start with a dispatch many times the budget.
    pub fn start_chunk(&mut self, variants: usize) {
        if self.variants > 0 && variants > self.variants {
            let scaled = u64::from(self.steps) * self.variants as u64 / variants as u64;
            self.steps = scaled.clamp(1, u64::from(self.cap)) as u32;
        }
        self.variants = variants;
    }

    /// Adjust after a dispatch of `variants × steps` that took `elapsed`.
    /// Aims at half the budget; grows at most 4× per dispatch.
    pub fn update(&mut self, elapsed: Duration, steps: u32) {
        let target = self.budget.as_secs_f64() * 0.5;
        let per_step = elapsed.as_secs_f64() / f64::from(steps.max(1));
        let want = if per_step > 0.0 {
            (target / per_step).floor()
        } else {
            f64::from(self.cap)
        };
        let grown = f64::from(self.steps) * 4.0;
        self.steps = want.min(grown).clamp(1.0, f64::from(self.cap)) as u32;
    }
}

/// What one chunk uploads: a model, an initial state and an accumulator per
/// variant, and the side data the models point into.
pub struct Chunk<'a> {
    pub models: &'a [Model],
    pub states: &'a [State],
    pub accumulators: &'a [Accumulator],
    /// The drive-cycle samples of the chunk ((time, speed) pairs) that the
    /// models' `cycle_offset`/`cycle_len` point into.
    pub cycles: &'a [f32],
    /// The user tables the models' `pt.*_table` descriptors point into.
    pub tables: &'a [f32],
}

struct Buffers {
    capacity: usize,
    models: wgpu::Buffer,
    states: wgpu::Buffer,
    accumulators: wgpu::Buffer,
    outcomes: wgpu::Buffer,
    readback: wgpu::Buffer,
    dispatch: wgpu::Buffer,
    /// Drive-cycle samples of the chunk.
    cycles: SideBuffer,
    /// User tables of the chunk (tables.rs).
    tables: SideBuffer,
    bind_group: wgpu::BindGroup,
}

/// A storage buffer of f32 shared by the whole chunk (not one record per
/// variant), with how many f32 it holds.
struct SideBuffer {
    buffer: wgpu::Buffer,
    capacity: usize,
}

impl SideBuffer {
    /// Room for `floats` f32 rounded up to a power of two, at least one pair
    /// (a binding may not be empty).
    fn new(device: &wgpu::Device, label: &str, floats: usize) -> SideBuffer {
        let capacity = floats.max(2).next_power_of_two();
        let buffer = device_buffer(
            device,
            label,
            size_of::<f32>() * capacity,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        );
        SideBuffer { buffer, capacity }
    }

    /// Write `data` at the start of the buffer (nothing when empty).
    fn write(&self, queue: &wgpu::Queue, data: &[f32]) {
        if !data.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(data));
        }
    }
}

/// A buffer of `bytes` bytes, not mapped at creation.
fn device_buffer(
    device: &wgpu::Device,
    label: &str,
    bytes: usize,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes as u64,
        usage,
        mapped_at_creation: false,
    })
}

/// Errors the device reported through callbacks.
#[derive(Default)]
struct Health {
    lost: AtomicBool,
    message: Mutex<Option<String>>,
}

impl Health {
    fn fail(&self, msg: String) {
        self.lost.store(true, Ordering::SeqCst);
        let mut m = self.message.lock().unwrap_or_else(|e| e.into_inner());
        if m.is_none() {
            *m = Some(msg);
        }
    }

    fn check(&self) -> Result<(), GpuError> {
        if self.lost.load(Ordering::SeqCst) {
            let m = self.message.lock().unwrap_or_else(|e| e.into_inner());
            return Err(GpuError::DeviceLost(
                m.clone().unwrap_or_else(|| "device lost".into()),
            ));
        }
        Ok(())
    }
}

/// What one chunk took.
#[derive(Clone, Copy, Debug, Default)]
pub struct ChunkStats {
    pub dispatches: u32,
    pub longest_dispatch: Duration,
    pub max_steps_per_dispatch: u32,
    /// Wall time of the uploads and dispatches (submit to idle, summed).
    pub compute: Duration,
    /// Wall time of the outcome readback (copy, map, copy out).
    pub readback: Duration,
}

pub struct Context {
    pub device: wgpu::Device,
    queue: wgpu::Queue,
    pipelines: Pipelines,
    layout: wgpu::BindGroupLayout,
    /// The shader's bindings (naga), in binding order.
    bindings: Vec<shaders::Binding>,
    buffers: Option<Buffers>,
    health: Arc<Health>,
    pub capacity: usize,
    pub pacer: Pacer,
    timeout: Duration,
}

/// The names of the buffers the host binds, each to the WGSL variable of the
/// same name (`Context::buffers` matches them).
pub const BUFFER_NAMES: [&str; 7] = [
    "models",
    "states",
    "accumulators",
    "outcomes",
    "dispatch",
    "cycles",
    "tables",
];

/// Check the shader's bindings against the host's buffers: every binding
/// backed by a buffer of its name and every buffer bound, the uniform of
/// `Dispatch`'s size.
pub fn check_bindings(bindings: &[shaders::Binding]) -> Vec<String> {
    let mut problems = Vec::new();
    for b in bindings {
        if !BUFFER_NAMES.contains(&b.name.as_str()) {
            problems.push(format!(
                "the shader binds `{}` (binding {}), for which the host has no buffer",
                b.name, b.binding
            ));
        }
        if let shaders::BindingKind::Uniform { size } = b.kind {
            if size != size_of::<Dispatch>() as u64 {
                problems.push(format!(
                    "uniform `{}` is {size} bytes in WGSL, Dispatch {} in Rust",
                    b.name,
                    size_of::<Dispatch>()
                ));
            }
        }
    }
    for name in BUFFER_NAMES {
        if !bindings.iter().any(|b| b.name == name) {
            problems.push(format!(
                "the host's buffer `{name}` is bound to nothing in the shader"
            ));
        }
    }
    problems
}

/// Variants per chunk that the device's limits allow.
pub fn capacity_from_limits(l: &wgpu::Limits, max_chunk: usize) -> usize {
    let biggest = [
        size_of::<Model>(),
        size_of::<State>(),
        size_of::<Accumulator>(),
        size_of::<Outcome>(),
    ]
    .into_iter()
    .max()
    .unwrap_or(1) as u64;
    let per_binding = l.max_storage_buffer_binding_size.min(l.max_buffer_size) / biggest;
    let per_dispatch =
        u64::from(l.max_compute_workgroups_per_dimension) * u64::from(WORKGROUP_SIZE);
    per_binding.min(per_dispatch).min(max_chunk as u64).max(1) as usize
}

/// The adapter must allow the kernel's workgroup and its storage buffers.
fn check_adapter_limits(al: &wgpu::Limits, info: &AdapterSummary) -> Result<(), GpuError> {
    let storage = BUFFER_NAMES.len() as u32 - 1; // all but the uniform
    if al.max_compute_invocations_per_workgroup < WORKGROUP_SIZE
        || al.max_compute_workgroup_size_x < WORKGROUP_SIZE
        || al.max_storage_buffers_per_shader_stage < storage
    {
        return Err(GpuError::Unsupported(format!(
            "adapter {} allows {} invocations per workgroup (x ≤ {}) and {} storage buffers per stage; \
             the step kernel needs {} and {storage}",
            info.name,
            al.max_compute_invocations_per_workgroup,
            al.max_compute_workgroup_size_x,
            al.max_storage_buffers_per_shader_stage,
            WORKGROUP_SIZE
        )));
    }
    Ok(())
}

/// Open the device with the adapter's limits; its loss and errors go to `health`.
fn open_device(
    adapter: &wgpu::Adapter,
    info: &AdapterSummary,
    health: &Arc<Health>,
) -> Result<(wgpu::Device, wgpu::Queue), GpuError> {
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("diffsweep"),
        required_features: wgpu::Features::empty(),
        required_limits: adapter.limits(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }))
    .map_err(|e| GpuError::RequestDevice(format!("{}: {e}", info.name)))?;
    let h = health.clone();
    device.set_device_lost_callback(move |reason, msg| {
        h.fail(format!("device lost ({reason:?}): {msg}"));
    });
    let h = health.clone();
    device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
        h.fail(format!("device error: {e}"));
    }));
    Ok((device, queue))
}

/// The composed shader, checked by naga first (errors name the file and
/// line; a layout drift is caught before anything runs), and its bindings.
fn checked_shader() -> Result<(String, Vec<shaders::Binding>), GpuError> {
    let composed = shaders::composed();
    let (module, _) = shaders::parse_and_validate(&composed).map_err(GpuError::Shader)?;
    let mut problems = shaders::check_layout(&module);
    let bindings = shaders::bindings(&module).map_err(GpuError::Shader)?;
    problems.extend(check_bindings(&bindings));
    if !problems.is_empty() {
        return Err(GpuError::Layout(problems));
    }
    Ok((composed.source, bindings))
}

impl Context {
    pub fn new(
        adapter: &wgpu::Adapter,
        info: &AdapterSummary,
        opts: &super::GpuOptions,
    ) -> Result<Self, GpuError> {
        check_adapter_limits(&adapter.limits(), info)?;
        let health = Arc::new(Health::default());
        let (device, queue) = open_device(adapter, info, &health)?;
        let (source, bindings) = checked_shader()?;
        let (pipelines, layout) = Pipelines::new(&device, source, &bindings)?;
        health.check()?;

        let capacity = capacity_from_limits(&device.limits(), opts.max_chunk);
        let cap = opts.max_steps_per_dispatch.max(1);
        Ok(Context {
            device,
            queue,
            pipelines,
            layout,
            bindings,
            buffers: None,
            health,
            capacity,
            pacer: Pacer::new(
                cap,
                if info.software {
                    opts.software_dispatch_budget
                } else {
                    opts.dispatch_budget
                },
            ),
            timeout: opts.dispatch_timeout,
        })
    }

    fn buffers(&mut self, n: usize, cycle_floats: usize, table_floats: usize) {
        let need = self.buffers.as_ref().is_none_or(|b| {
            b.capacity < n || b.cycles.capacity < cycle_floats || b.tables.capacity < table_floats
        });
        if need {
            // Grow to the chunk capacity at once: chunks after the first reuse it.
            let capacity = n.max(self.capacity.min(n.next_power_of_two()));
            let d = &self.device;
            let copy_dst = wgpu::BufferUsages::COPY_DST;
            let storage = |label: &str, size: usize, extra: wgpu::BufferUsages| {
                device_buffer(
                    d,
                    label,
                    size * capacity,
                    wgpu::BufferUsages::STORAGE | copy_dst | extra,
                )
            };
            let none = wgpu::BufferUsages::empty();
            let models = storage("models", size_of::<Model>(), none);
            let states = storage("states", size_of::<State>(), none);
            let accumulators = storage("accumulators", size_of::<Accumulator>(), none);
            let outcomes = storage(
                "outcomes",
                size_of::<Outcome>(),
                wgpu::BufferUsages::COPY_SRC,
            );
            let readback = device_buffer(
                d,
                "outcomes readback",
                size_of::<Outcome>() * capacity,
                wgpu::BufferUsages::MAP_READ | copy_dst,
            );
            let dispatch = device_buffer(
                d,
                "dispatch parameters",
                size_of::<Dispatch>(),
                wgpu::BufferUsages::UNIFORM | copy_dst,
            );
            let cycles = SideBuffer::new(d, "drive-cycle samples", cycle_floats);
            let tables = SideBuffer::new(d, "user tables", table_floats);
            let by_name = |name: &str| match name {
                "models" => &models,
                "states" => &states,
                "accumulators" => &accumulators,
                "outcomes" => &outcomes,
                "dispatch" => &dispatch,
                "cycles" => &cycles.buffer,
                "tables" => &tables.buffer,
                other => unreachable!("`{other}` passed check_bindings without a buffer"),
            };
            let entries: Vec<wgpu::BindGroupEntry> = self
                .bindings
                .iter()
                .map(|b| wgpu::BindGroupEntry {
                    binding: b.binding,
                    resource: by_name(&b.name).as_entire_binding(),
                })
                .collect();
            let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("step bind group"),
                layout: &self.layout,
                entries: &entries,
            });
            self.buffers = Some(Buffers {
                capacity,
                models,
                states,
                accumulators,
                outcomes,
                readback,
                dispatch,
                cycles,
                tables,
                bind_group,
            });
        }
    }

    fn wait(&self, index: wgpu::SubmissionIndex) -> Result<(), GpuError> {
        match self.device.poll(wgpu::PollType::Wait {
            submission_index: Some(index),
            timeout: Some(self.timeout),
        }) {
            Ok(_) => self.health.check(),
            Err(wgpu::PollError::Timeout) => {
                self.health.check()?;
                Err(GpuError::Timeout(self.timeout))
            }
            Err(e) => {
                self.health.check()?;
                Err(GpuError::DeviceLost(format!("poll failed: {e}")))
            }
        }
    }

    /// Run one chunk to its end; returns one outcome per model, in order.
    pub fn run_chunk(&mut self, chunk: &Chunk<'_>) -> Result<(Vec<Outcome>, ChunkStats), GpuError> {
        let t_chunk = Instant::now();
        let n = chunk.models.len();
        assert!(n == chunk.states.len() && n == chunk.accumulators.len());
        let mut stats = ChunkStats::default();
        if n == 0 {
            return Ok((Vec::new(), stats));
        }
        self.health.check()?;
        let max_steps = chunk.models.iter().map(|m| m.n_steps).max().unwrap_or(0);
        // The loop budget of the chunk's worst layout.
        let loop_cap = if chunk.models.iter().any(|m| m.driveline.has_couplings != 0) {
            MAX_STEPS_PER_DISPATCH_COUPLED
        } else {
            MAX_STEPS_PER_DISPATCH
        };
        let user_tables = !chunk.tables.is_empty();
        self.pipelines.prepare(&self.device, user_tables)?;
        self.pacer.start_chunk(n);
        self.upload(chunk);
        self.dispatch_to_end(n, max_steps, loop_cap, user_tables, &mut stats)?;
        stats.compute = t_chunk.elapsed();
        let t_readback = Instant::now();
        let out = self.read_outcomes(n)?;
        stats.readback = t_readback.elapsed();
        self.health.check()?;
        let unfinished = out
            .iter()
            .filter(|o| o.status != layout::STATUS_OK && o.status != layout::STATUS_DIVERGED)
            .count();
        if unfinished > 0 {
            return Err(GpuError::Incomplete { unfinished, of: n });
        }
        Ok((out, stats))
    }

    /// Write a chunk's models, initial states, accumulators, cycle samples
    /// and user tables.
    fn upload(&mut self, chunk: &Chunk<'_>) {
        self.buffers(chunk.models.len(), chunk.cycles.len(), chunk.tables.len());
        let b = self.buffers.as_ref().expect("buffers exist");
        b.tables.write(&self.queue, chunk.tables);
        b.cycles.write(&self.queue, chunk.cycles);
        let q = &self.queue;
        q.write_buffer(&b.models, 0, bytemuck::cast_slice(chunk.models));
        q.write_buffer(&b.states, 0, bytemuck::cast_slice(chunk.states));
        q.write_buffer(&b.accumulators, 0, bytemuck::cast_slice(chunk.accumulators));
    }

    /// Dispatch until every variant of the chunk (`n`) has integrated
    /// `max_steps`, each dispatch at most `loop_cap` steps (the pacer sets
    /// how many); the first clears the outcomes.
    fn dispatch_to_end(
        &mut self,
        n: usize,
        max_steps: u32,
        loop_cap: u32,
        user_tables: bool,
        stats: &mut ChunkStats,
    ) -> Result<(), GpuError> {
        let mut done: u32 = 0;
        let mut first = true;
        while first || done < max_steps {
            let steps = self.pacer.steps.min(loop_cap).min(max_steps - done);
            let t0 = Instant::now();
            self.dispatch(n, steps, first, user_tables)?;
            let elapsed = t0.elapsed();
            stats.dispatches += 1;
            stats.longest_dispatch = stats.longest_dispatch.max(elapsed);
            stats.max_steps_per_dispatch = stats.max_steps_per_dispatch.max(steps);
            if steps > 0 {
                self.pacer.update(elapsed, steps);
            }
            done += steps;
            first = false;
        }
        Ok(())
    }

    /// One dispatch of `steps` steps over the chunk's `n` variants, waited
    /// for, by the pipeline with or without `user_tables`.
    fn dispatch(
        &self,
        n: usize,
        steps: u32,
        clear_outcomes: bool,
        user_tables: bool,
    ) -> Result<(), GpuError> {
        let b = self.buffers.as_ref().expect("buffers exist");
        self.queue.write_buffer(
            &b.dispatch,
            0,
            bytemuck::bytes_of(&Dispatch {
                count: n as u32,
                steps,
                zero: 0,
                pad1: 0,
            }),
        );
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("step dispatch"),
            });
        if clear_outcomes {
            // Outcomes start as STATUS_RUNNING (all zero).
            enc.clear_buffer(&b.outcomes, 0, Some((size_of::<Outcome>() * n) as u64));
        }
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("step"),
                timestamp_writes: None,
            });
            pass.set_pipeline(self.pipelines.for_chunk(user_tables));
            pass.set_bind_group(0, &b.bind_group, &[]);
            pass.dispatch_workgroups((n as u32).div_ceil(WORKGROUP_SIZE), 1, 1);
        }
        let index = self.queue.submit([enc.finish()]);
        self.wait(index)
    }

    /// Copy the chunk's `n` outcomes to the readback buffer and read them.
    fn read_outcomes(&self, n: usize) -> Result<Vec<Outcome>, GpuError> {
        let out_bytes = (size_of::<Outcome>() * n) as u64;
        let b = self.buffers.as_ref().expect("buffers exist");
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("outcome readback"),
            });
        enc.copy_buffer_to_buffer(&b.outcomes, 0, &b.readback, 0, out_bytes);
        let index = self.queue.submit([enc.finish()]);
        let slice = b.readback.slice(0..out_bytes);
        let mapped: Arc<Mutex<Option<Result<(), wgpu::BufferAsyncError>>>> = Arc::default();
        {
            let mapped = mapped.clone();
            slice.map_async(wgpu::MapMode::Read, move |r| {
                *mapped.lock().unwrap_or_else(|e| e.into_inner()) = Some(r);
            });
        }
        self.wait(index)?;
        let status = mapped.lock().unwrap_or_else(|e| e.into_inner()).take();
        match status {
            Some(Ok(())) => {}
            Some(Err(e)) => return Err(GpuError::DeviceLost(format!("readback failed: {e}"))),
            None => {
                return Err(GpuError::DeviceLost(
                    "readback did not complete after the device went idle".into(),
                ))
            }
        }
        let out: Vec<Outcome> = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| GpuError::DeviceLost(format!("readback mapping failed: {e}")))?;
            bytemuck::cast_slice::<u8, Outcome>(&view).to_vec()
        };
        b.readback.unmap();
        Ok(out)
    }

    /// Destroy the device (fault injection in tests: a real loss mid-sweep).
    pub fn destroy(&self) {
        self.device.destroy();
    }
}

#[cfg(test)]
mod tests {
    use super::{check_bindings, shaders, Pacer, BUFFER_NAMES};
    use std::time::Duration;

    fn shader_bindings() -> Vec<shaders::Binding> {
        let c = shaders::composed();
        let (module, _) = shaders::parse_and_validate(&c).expect("the shader validates");
        shaders::bindings(&module).expect("buffer bindings")
    }

    #[test]
    fn the_shader_binds_exactly_the_host_buffers() {
        let b = shader_bindings();
        assert_eq!(check_bindings(&b), Vec::<String>::new());
        assert_eq!(b.len(), BUFFER_NAMES.len());
        let kind = |name: &str| b.iter().find(|x| x.name == name).map(|x| x.kind);
        assert_eq!(
            kind("models"),
            Some(shaders::BindingKind::Storage { read_only: true })
        );
        assert_eq!(
            kind("states"),
            Some(shaders::BindingKind::Storage { read_only: false })
        );
        assert!(matches!(
            kind("dispatch"),
            Some(shaders::BindingKind::Uniform { .. })
        ));
    }

    #[test]
    fn a_binding_the_host_lacks_or_a_buffer_left_unbound_is_reported() {
        let mut b = shader_bindings();
        b[0].name = "extra".into();
        let problems = check_bindings(&b);
        assert!(
            problems.iter().any(|p| p.contains("`extra`")),
            "{problems:?}"
        );
        assert!(
            problems.iter().any(|p| p.contains("bound to nothing")),
            "{problems:?}"
        );
    }

    #[test]
    fn pacer_scales_down_for_a_larger_chunk() {
        let mut p = Pacer::new(270, Duration::from_millis(200));
        p.start_chunk(1_000);
        // 8 steps of 1000 variants in 1 ms: the count grows 4× per dispatch to the cap.
        for _ in 0..4 {
            let steps = p.steps;
            p.update(Duration::from_micros(u64::from(steps) * 125), steps);
        }
        assert_eq!(p.steps, 270);
        // Ten times the variants: a tenth of the steps (270 × 1000 / 10 000).
        p.start_chunk(10_000);
        assert_eq!(p.steps, 27);
        // A smaller chunk keeps the count (the next update grows it).
        p.start_chunk(5_000);
        assert_eq!(p.steps, 27);
    }
}
