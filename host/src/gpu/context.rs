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
use super::{shaders, AdapterSummary, GpuError};

/// Mesa's lavapipe (22.x) stops a shader invocation after this many loop
/// iterations, all loops together, silently: no error, no device loss, just an
/// early exit (found in a trial with Mesa 22.3.6).
pub const LOOP_BUDGET: u32 = 65_535;

/// Loop iterations one step of `shaders/step.wgsl` can take, counting each
/// executed loop's final (exiting) test as one more iteration:
/// - the step loop of the entry point: 1;
/// - wheel loops of 4 in step (loads, tires, slip check, traction-control
///   cut, body, quarter car) and metrics (peaks): 7 × (4 + 1);
/// - the patch scan, per wheel: 4 × (`n_patches` + 1);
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
    let open = 1 + 7 * 5 + 4 * (n_patches + 1) + (newton + 1) + newton * 5;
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

struct Buffers {
    capacity: usize,
    models: wgpu::Buffer,
    states: wgpu::Buffer,
    accumulators: wgpu::Buffer,
    outcomes: wgpu::Buffer,
    readback: wgpu::Buffer,
    dispatch: wgpu::Buffer,
    /// Drive-cycle samples of the chunk, and how many f32 the buffer holds.
    cycles: wgpu::Buffer,
    cycle_capacity: usize,
    bind_group: wgpu::BindGroup,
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
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    buffers: Option<Buffers>,
    health: Arc<Health>,
    pub capacity: usize,
    pub pacer: Pacer,
    timeout: Duration,
}

fn storage_entry(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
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

impl Context {
    pub fn new(
        adapter: &wgpu::Adapter,
        info: &AdapterSummary,
        opts: &super::GpuOptions,
    ) -> Result<Self, GpuError> {
        let al = adapter.limits();
        if al.max_compute_invocations_per_workgroup < WORKGROUP_SIZE
            || al.max_compute_workgroup_size_x < WORKGROUP_SIZE
            || al.max_storage_buffers_per_shader_stage < 5
        {
            return Err(GpuError::Unsupported(format!(
                "adapter {} allows {} invocations per workgroup (x ≤ {}) and {} storage buffers per stage; \
                 the step kernel needs {} and 5",
                info.name,
                al.max_compute_invocations_per_workgroup,
                al.max_compute_workgroup_size_x,
                al.max_storage_buffers_per_shader_stage,
                WORKGROUP_SIZE
            )));
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("diffsweep"),
            required_features: wgpu::Features::empty(),
            required_limits: al.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| GpuError::RequestDevice(format!("{}: {e}", info.name)))?;
        let health = Arc::new(Health::default());
        {
            let h = health.clone();
            device.set_device_lost_callback(move |reason, msg| {
                h.fail(format!("device lost ({reason:?}): {msg}"));
            });
            let h = health.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                h.fail(format!("device error: {e}"));
            }));
        }

        // Our own checks first: they name the file and line of a shader error
        // and catch a layout drift before anything runs.
        let composed = shaders::composed();
        let (module, _) = shaders::parse_and_validate(&composed).map_err(GpuError::Shader)?;
        let problems = shaders::check_layout(&module);
        if !problems.is_empty() {
            return Err(GpuError::Layout(problems));
        }

        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("step.wgsl (composed)"),
            source: wgpu::ShaderSource::Wgsl(composed.source.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("step bindings"),
            entries: &[
                storage_entry(0, true),
                storage_entry(1, false),
                storage_entry(2, false),
                storage_entry(3, false),
                storage_entry(5, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 4,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: wgpu::BufferSize::new(size_of::<Dispatch>() as u64),
                    },
                    count: None,
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("step pipeline layout"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("step pipeline"),
            layout: Some(&pipeline_layout),
            module: &shader,
            entry_point: Some(shaders::ENTRY_POINT),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Shader(format!(
                "the device rejected the shader: {e}"
            )));
        }
        health.check()?;

        let capacity = capacity_from_limits(&device.limits(), opts.max_chunk);
        let cap = opts.max_steps_per_dispatch.max(1);
        Ok(Context {
            device,
            queue,
            pipeline,
            layout,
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

    fn buffers(&mut self, n: usize, cycle_floats: usize) {
        let need = self
            .buffers
            .as_ref()
            .is_none_or(|b| b.capacity < n || b.cycle_capacity < cycle_floats);
        if need {
            // Grow to the chunk capacity at once: chunks after the first reuse it.
            let capacity = n.max(self.capacity.min(n.next_power_of_two()));
            // At least one pair: a binding may not be empty.
            let cycle_capacity = cycle_floats.max(2).next_power_of_two();
            let d = &self.device;
            let storage = |label: &str, size: usize, extra: wgpu::BufferUsages| {
                d.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: (size * capacity) as u64,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | extra,
                    mapped_at_creation: false,
                })
            };
            let models = storage("models", size_of::<Model>(), wgpu::BufferUsages::empty());
            let states = storage("states", size_of::<State>(), wgpu::BufferUsages::empty());
            let accumulators = storage(
                "accumulators",
                size_of::<Accumulator>(),
                wgpu::BufferUsages::empty(),
            );
            let outcomes = storage(
                "outcomes",
                size_of::<Outcome>(),
                wgpu::BufferUsages::COPY_SRC,
            );
            let readback = d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("outcomes readback"),
                size: (size_of::<Outcome>() * capacity) as u64,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let dispatch = d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("dispatch parameters"),
                size: size_of::<Dispatch>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let cycles = d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("drive-cycle samples"),
                size: (size_of::<f32>() * cycle_capacity) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("step bind group"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: models.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: states.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: accumulators.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: outcomes.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: dispatch.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: cycles.as_entire_binding(),
                    },
                ],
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
                cycle_capacity,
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
    /// `cycles` holds the drive-cycle samples of the chunk ((time, speed)
    /// pairs) that the models' `cycle_offset`/`cycle_len` point into.
    pub fn run_chunk(
        &mut self,
        models: &[Model],
        states: &[State],
        accumulators: &[Accumulator],
        cycles: &[f32],
    ) -> Result<(Vec<Outcome>, ChunkStats), GpuError> {
        let t_chunk = Instant::now();
        let n = models.len();
        assert!(n == states.len() && n == accumulators.len());
        let mut stats = ChunkStats::default();
        if n == 0 {
            return Ok((Vec::new(), stats));
        }
        self.health.check()?;
        let max_steps = models.iter().map(|m| m.n_steps).max().unwrap_or(0);
        // The loop budget of the chunk's worst layout.
        let loop_cap = if models.iter().any(|m| m.driveline.has_couplings != 0) {
            MAX_STEPS_PER_DISPATCH_COUPLED
        } else {
            MAX_STEPS_PER_DISPATCH
        };
        self.pacer.start_chunk(n);
        let groups = (n as u32).div_ceil(WORKGROUP_SIZE);
        let out_bytes = (size_of::<Outcome>() * n) as u64;
        self.buffers(n, cycles.len());
        {
            let b = self.buffers.as_ref().expect("buffers exist");
            if !cycles.is_empty() {
                self.queue
                    .write_buffer(&b.cycles, 0, bytemuck::cast_slice(cycles));
            }
            self.queue
                .write_buffer(&b.models, 0, bytemuck::cast_slice(models));
            self.queue
                .write_buffer(&b.states, 0, bytemuck::cast_slice(states));
            self.queue
                .write_buffer(&b.accumulators, 0, bytemuck::cast_slice(accumulators));
        }
        let mut done: u32 = 0;
        let mut first = true;
        while first || done < max_steps {
            let b = self.buffers.as_ref().expect("buffers exist");
            let steps = self.pacer.steps.min(loop_cap).min(max_steps - done);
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
            if first {
                // Outcomes start as STATUS_RUNNING (all zero).
                enc.clear_buffer(&b.outcomes, 0, Some(out_bytes));
            }
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("step"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&self.pipeline);
                pass.set_bind_group(0, &b.bind_group, &[]);
                pass.dispatch_workgroups(groups, 1, 1);
            }
            let t0 = Instant::now();
            let index = self.queue.submit([enc.finish()]);
            self.wait(index)?;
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

        // Read the outcomes back.
        stats.compute = t_chunk.elapsed();
        let t_readback = Instant::now();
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

    /// Destroy the device (fault injection in tests: a real loss mid-sweep).
    pub fn destroy(&self) {
        self.device.destroy();
    }
}

#[cfg(test)]
mod tests {
    use super::Pacer;
    use std::time::Duration;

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
